"""The simulation: exact conflict geometry, the scenarios, the Gymnasium environment, the
geometric baselines and the feasibility check."""
