"""Encounter geometry: head-on, crossing from the left or right, converging, overtaking.

Issue 25 asks the failures of every policy to be broken down by the geometry of the conflict
at its first detection, so that a policy blind on one side shows it there. The class of an
encounter comes from two angles, both relative to the ownship's heading:

* the relative track ``dpsi``: the intruder's track minus the ownship's, in (-180, 180];
* the bearing ``beta`` of the intruder seen from the ownship, in (-180, 180], positive to the
  left (counter-clockwise, the package's heading convention).

=====================  ============================================  ==========================
class                  rule                                          source
=====================  ============================================  ==========================
``head-on``            ``|dpsi| > 180 - SAME_TRACK_DEG``             ICAO Annex 2, 3.2.2.2:
                                                                     "head-on or approximately
                                                                     so"; the 45 degrees are
                                                                     this study's
``crossing-left``      otherwise, ``|dpsi| >= SAME_TRACK_DEG`` and   the side the intruder is
``crossing-right``     ``beta > 0`` (left) or ``beta <= 0`` (right)  on (ICAO's "converging",
                                                                     3.2.2.3, gives way to the
                                                                     right)
``overtaking``         ``|dpsi| < SAME_TRACK_DEG`` and the intruder  ICAO Annex 2, 3.2.2.4:
                       within ``OVERTAKING_DEG`` (70) of the         "from the rear on a line
                       ownship's axis, ahead or behind               forming an angle of less
                                                                     than 70 degrees"
``converging``         ``|dpsi| < SAME_TRACK_DEG``, from the side    this study: near-parallel
                                                                     tracks closing sideways
=====================  ============================================  ==========================
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

EncounterClass = Literal["head-on", "crossing-left", "crossing-right", "converging", "overtaking"]
ENCOUNTER_CLASSES: tuple[EncounterClass, ...] = (
    "head-on",
    "crossing-left",
    "crossing-right",
    "converging",
    "overtaking",
)
#: Tracks within this many degrees of each other (or of opposite) count as the same (or
#: opposite) direction.
SAME_TRACK_DEG = 45.0
#: ICAO Annex 2's overtaking sector: within 70 degrees of the other aircraft's axis.
OVERTAKING_DEG = 70.0


def _wrap_deg(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return angles in degrees wrapped to (-180, 180]."""
    w = np.mod(a + 180.0, 360.0) - 180.0
    return np.where(w == -180.0, 180.0, w)


def relative_angles(
    dx: ArrayLike, dy: ArrayLike, own_heading_deg: ArrayLike, intruder_heading_deg: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(dpsi, beta)`` in degrees: the intruder's track relative to the ownship's and
    its bearing from the ownship (positive to the left), both in (-180, 180]. ``(dx, dy)`` is
    the intruder's position minus the ownship's (world frame, y up)."""
    dx, dy, own, other = (
        np.asarray(a, dtype=np.float64) for a in (dx, dy, own_heading_deg, intruder_heading_deg)
    )
    dpsi = _wrap_deg(other - own)
    beta = _wrap_deg(np.degrees(np.arctan2(dy, dx)) - own)
    return dpsi, beta


def classify_encounters(
    dx: ArrayLike, dy: ArrayLike, own_heading_deg: ArrayLike, intruder_heading_deg: ArrayLike
) -> NDArray[np.str_]:
    """Return the class (one of :data:`ENCOUNTER_CLASSES`) of each encounter seen from the
    ownship: the module docstring's table, from :func:`relative_angles`."""
    dpsi, beta = relative_angles(dx, dy, own_heading_deg, intruder_heading_deg)
    track = np.abs(dpsi)
    along_axis = (np.abs(beta) < OVERTAKING_DEG) | (np.abs(beta) > 180.0 - OVERTAKING_DEG)
    return np.select(
        [
            track > 180.0 - SAME_TRACK_DEG,
            (track >= SAME_TRACK_DEG) & (beta > 0),
            track >= SAME_TRACK_DEG,
            along_axis,
        ],
        ["head-on", "crossing-left", "crossing-right", "overtaking"],
        default="converging",
    )


__all__ = [
    "ENCOUNTER_CLASSES",
    "OVERTAKING_DEG",
    "SAME_TRACK_DEG",
    "EncounterClass",
    "classify_encounters",
    "relative_angles",
]
