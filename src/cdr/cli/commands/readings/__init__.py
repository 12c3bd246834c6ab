"""The readings study of studies/readings: the paper's claims under each reading of what it
leaves open."""
