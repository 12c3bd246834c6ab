"""Speed benchmarks (numbers for the README; not tests)."""
