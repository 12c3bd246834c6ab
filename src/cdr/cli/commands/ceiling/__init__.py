"""The ceiling ablation (issue 25; studies/ceiling): its report.

The pipeline runs with `cdr repro studies/ceiling/dvc.yaml`.
"""
