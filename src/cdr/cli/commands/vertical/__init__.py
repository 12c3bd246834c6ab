"""The vertical study of studies/vertical: what altitude-corrective actions add."""
