"""What the studies' plans share (studies/vertical/plan.yaml, studies/ceiling/plan.yaml)."""

from __future__ import annotations

from cdr.common.config import StrictModel


class Rule(StrictModel):
    """A rule of a study's report, as text; one added after the data is labelled so."""

    text: str
    added_after_data: bool = False
