"""What the studies' plans share (studies/vertical/plan.yaml, studies/ceiling/plan.yaml), and
the combination of improving departures that the ablation's ``select`` and the ceiling's
rule ``next_best`` both make (:func:`combine`)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

from cdr.common.config import ConfigError, Params, StrictModel, flatten, merge, validate


class Rule(StrictModel):
    """A rule of a study's report, as text; one added after the data is labelled so."""

    text: str
    added_after_data: bool = False


def combine(
    departures: Iterable[tuple[str, Mapping[str, Any]]],
    params_of: Callable[[dict[str, Any]], dict[str, Any]],
    refusal: Callable[[dict[str, Any]], str | None] | None = None,
) -> tuple[dict[str, Any], list[str], dict[str, str]]:
    """Return ``(overrides, chosen, skipped)``: ``departures`` (name, overrides) merged one by
    one in the order given (the larger gain first). One is left out, with the reason under its
    name, when it sets a key that one merged before it set, when ``refusal`` of the merged
    params (``params_of(overrides)``, as data) gives a reason, or when
    :class:`cdr.common.config.Params` refuses them. A greedy, documented choice: combinations
    are not searched, and whether the merged ones add up is what the combined runs measure."""
    params: dict[str, Any] = {}
    chosen: list[str] = []
    skipped: dict[str, str] = {}
    for name, overrides in departures:
        shared = sorted(flatten(params).keys() & flatten(dict(overrides)).keys())
        if shared:
            skipped[name] = f"sets {', '.join(shared)}, as {', '.join(chosen)} did"
            continue
        merged = merge(params, dict(overrides))
        source = " + ".join([*chosen, name])
        data = params_of(merged)
        why = refusal(data) if refusal is not None else None
        if why is not None:
            skipped[name] = f"{source}: {why}"
            continue
        try:
            validate(Params, data, source=source)
        except ConfigError as err:
            skipped[name] = str(err)
            continue
        params, chosen = merged, [*chosen, name]
    return params, chosen, skipped
