"""The study: the figures, the report that puts each claim beside what was measured, and
the ablation."""
