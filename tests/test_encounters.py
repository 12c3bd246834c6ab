"""Tests of cdr.sim.encounters: the encounter classes from the relative track and bearing."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cdr.sim.encounters import ENCOUNTER_CLASSES, classify_encounters, relative_angles


@pytest.mark.parametrize(
    ("dx", "dy", "own", "other", "expected"),
    [
        # ownship east-bound (0 deg) at the origin
        (200.0, 0.0, 0.0, 180.0, "head-on"),  # ahead, flying west
        (200.0, 10.0, 0.0, 150.0, "head-on"),  # 30 degrees off reciprocal
        (100.0, 100.0, 0.0, 270.0, "crossing-left"),  # ahead-left, flying south
        (100.0, -100.0, 0.0, 90.0, "crossing-right"),  # ahead-right, flying north
        (0.0, 150.0, 0.0, 20.0, "converging"),  # abeam left, nearly parallel
        (200.0, 5.0, 0.0, 0.0, "overtaking"),  # ahead on the same track (the ownship overtakes)
        (-200.0, 0.0, 0.0, 10.0, "overtaking"),  # behind, from the rear
    ],
)
def test_hand_checked_encounters(dx, dy, own, other, expected):
    assert classify_encounters(dx, dy, own, other)[()] == expected


def test_angles_are_relative_to_the_ownship_and_wrap():
    dpsi, beta = relative_angles([0.0], [100.0], [350.0], [10.0])
    assert dpsi[0] == pytest.approx(20.0)
    assert beta[0] == pytest.approx(100.0)  # north seen from a heading of 350 is 100 left
    dpsi, _ = relative_angles([1.0], [0.0], [0.0], [180.0])
    assert dpsi[0] == 180.0  # (-180, 180]: the reciprocal is +180


@given(
    dx=st.floats(-500, 500),
    dy=st.floats(-500, 500),
    own=st.floats(0, 360),
    other=st.floats(0, 360),
    turn=st.floats(-720, 720),
)
def test_the_class_does_not_depend_on_the_frame(dx, dy, own, other, turn):
    # Rotating the whole encounter (positions and headings) keeps its class; mirroring it
    # swaps left and right.
    if abs(dx) + abs(dy) < 1e-3:
        return
    c = np.radians(turn)
    rx, ry = dx * np.cos(c) - dy * np.sin(c), dx * np.sin(c) + dy * np.cos(c)
    a = str(classify_encounters(dx, dy, own, other)[()])
    b = str(classify_encounters(rx, ry, own + turn, other + turn)[()])
    dpsi, beta = relative_angles(dx, dy, own, other)
    near_edge = (
        np.min(
            np.abs(
                np.abs([dpsi, beta]) - np.array([[45.0], [70.0], [110.0], [135.0], [0.0], [180.0]])
            )
        )
        < 1e-6
    )
    if not near_edge:
        assert a == b
        mirrored = str(classify_encounters(dx, -dy, -own, -other)[()])
        swap = {"crossing-left": "crossing-right", "crossing-right": "crossing-left"}
        assert mirrored == swap.get(a, a)
    assert a in ENCOUNTER_CLASSES
