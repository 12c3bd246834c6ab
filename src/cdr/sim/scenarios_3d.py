"""Scenarios in three dimensions (issue 24): a 2-D scenario and each aircraft's vertical profile.

A 3-D scenario is a 2-D one, drawn by the paper's generator exactly as before
(:func:`cdr.sim.scenarios.generate_scenarios`, the same seed, the same bytes), and vertical
fields drawn from a stream of their own, so that the 3-D set's horizontal traffic *is* the 2-D
set of that seed. The 2-D and 3-D action sets can then be compared on the same traffic.

The vertical fields (heights in feet, vertical speeds in ft/min; docs/vertical.md fixes the
scale, 2.5 s per simulation step):

============================  =======  ==================================================
field                         shape    meaning
============================  =======  ==================================================
``own_altitude_ft``           N        the ownship's cruise level: it starts there, level
``intruder_altitude_ft``      N x M    each intruder's altitude at its spawn step
``intruder_vz_fpm``           N x M    its vertical speed (0 for level flight)
``intruder_level_ft``         N x M    the flight level it levels off at (its altitude
                                       when level)
============================  =======  ==================================================

The draw (:class:`VerticalScenarioConfig`):

* the ownship's cruise level is a flight level in ``[cruise_level_min_ft, cruise_level_max_ft]``;
* a share ``p_vertical`` of the intruders climbs or descends through the ownship's cruise level
  at a rate in ``[rate_min_fpm, rate_max_fpm]`` and levels off at a level on the far side
  (``level_offsets`` that lie in its direction). An aimed intruder crosses the cruise level at
  the middle of its horizontal conflict with the nominal route, so the aimed conflict is a 3-D
  one: at that moment both minima are broken. A free one crosses at a time drawn uniformly in
  its stay on the canvas;
* the other intruders fly level: an aimed one at the cruise level (the conflict it was aimed
  for), a free one at a level drawn from ``level_offsets``.

Sets go to Parquet files of their own folder (``data/scenarios_3d/``): the 2-D columns as
:mod:`cdr.sim.scenarios` writes them, the vertical columns beside them and a vertical schema
version in the metadata. A 2-D file asked for as 3-D is refused by name
(:func:`load_scenarios_3d`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from cdr.common.atomic import atomic_path
from cdr.common.config import (
    EnvConfig,
    ScenarioConfig,
    VerticalConfig,
    VerticalScenarioConfig,
    WorldConfig,
)
from cdr.sim import geometry, traffic, vertical
from cdr.sim.scenarios import (
    Scenario,
    ScenarioFileError,
    ScenarioSet,
    append_columns,
    generate_scenarios,
    load_scenarios,
    nominal_relative_motion,
    read_columns,
    set_info,
    write_scenarios,
)

VERTICAL_SCHEMA_VERSION = 1
_META_VERTICAL = b"cdr.vertical_schema_version"
#: Mixed into a set's seed for the vertical stream, so that the horizontal draw is the 2-D one.
_VERTICAL_STREAM = 3
_DECIMALS = 6


@dataclass(frozen=True)
class Scenario3D:
    """One episode's initial conditions in 3-D: the 2-D scenario and the vertical fields."""

    horizontal: Scenario
    own_altitude_ft: float
    intruder_altitude_ft: NDArray[np.float64]
    intruder_vz_fpm: NDArray[np.float64]
    intruder_level_ft: NDArray[np.float64]


@dataclass(frozen=True)
class ScenarioSet3D:
    """A batch of 3-D scenarios: a 2-D set and its vertical fields (``N`` or ``N x M``)."""

    horizontal: ScenarioSet
    own_altitude_ft: NDArray[np.float64]
    intruder_altitude_ft: NDArray[np.float64]
    intruder_vz_fpm: NDArray[np.float64]
    intruder_level_ft: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.horizontal)

    @property
    def n_intruders(self) -> int:
        """Return the number of intruders per scenario."""
        return self.horizontal.n_intruders

    def head(self, n: int) -> ScenarioSet3D:
        """Return the first ``n`` scenarios as a new set."""
        return ScenarioSet3D(
            self.horizontal.head(n), *(getattr(self, k)[:n] for k in _VERTICAL_FIELDS)
        )

    def __getitem__(self, i: int) -> Scenario3D:
        return Scenario3D(
            self.horizontal[i],
            float(self.own_altitude_ft[i]),
            *(getattr(self, k)[i].copy() for k in _VERTICAL_FIELDS[1:]),
        )


_VERTICAL_FIELDS = tuple(f.name for f in fields(ScenarioSet3D) if f.name != "horizontal")
_LIST_COLUMNS = _VERTICAL_FIELDS[1:]


# --------------------------------------------------------------------------------------------
# Nominal (no-manoeuvre) encounters in 3-D
# --------------------------------------------------------------------------------------------


def vertical_track(s: ScenarioSet3D, vworld: VerticalConfig) -> vertical.VerticalTrack:
    """Return each intruder's altitude relative to the level ownship, referred to ``t = 0``
    (an intruder's climb or descent extended back before its spawn step), with level-offs."""
    vz = vworld.per_step(np.asarray(s.intruder_vz_fpm, dtype=np.float64))
    z0 = s.intruder_altitude_ft - vz * s.horizontal.intruder_spawn
    own = s.own_altitude_ft[:, None]
    level = np.where(vz == 0.0, np.nan, s.intruder_level_ft)
    return vertical.VerticalTrack.of(own, 0.0, np.nan, z0, vz, level)


def nominal_conflicts_3d(
    s: ScenarioSet3D, world: WorldConfig, vworld: VerticalConfig
) -> NDArray[np.float64]:
    """Return the step of each intruder's first 3-D loss of separation with the ownship on
    its nominal route at its cruise level (``inf`` if none), ``N x M``."""
    dx, dy, dvx, dvy, spawn, end, _ = nominal_relative_motion(s.horizontal, world)
    track = vertical_track(s, vworld)
    return vertical.first_loss_on_interval(
        dx, dy, dvx, dvy, track, world.separation_px, vworld.vertical_separation_ft, spawn, end
    )


# --------------------------------------------------------------------------------------------
# Generator
# --------------------------------------------------------------------------------------------


def _crossing_steps(
    rng: np.random.Generator, s: ScenarioSet, world: WorldConfig
) -> NDArray[np.float64]:
    """Return when each intruder would cross the ownship's level if it climbed or descended:
    an aimed one at the middle of its horizontal conflict with the nominal route, a free one
    at a time drawn uniformly in its stay on the canvas."""
    dx, dy, dvx, dvy, spawn, end, _ = nominal_relative_motion(s, world)
    h_in, h_out = geometry.zone_crossing(dx, dy, dvx, dvy, world.separation_px)
    start, stop = np.maximum(h_in, spawn), np.minimum(h_out, end)
    aimed_ok = s.intruder_aimed & (start < stop)
    if (s.intruder_aimed & ~aimed_ok).any():  # the 2-D generator aims every one of them
        row = int(np.argwhere(s.intruder_aimed & ~aimed_ok)[0][0])
        raise ValueError(f"scenario {row}: an aimed intruder has no horizontal conflict")
    free = spawn + rng.random(spawn.shape) * np.maximum(end - spawn, 0.0)
    middle = 0.5 * (np.where(aimed_ok, start, 0.0) + np.where(aimed_ok, stop, 0.0))
    return np.where(s.intruder_aimed, middle, free)


def generate_scenarios_3d(
    n_scenarios: int,
    n_intruders: int,
    seed: int,
    config: ScenarioConfig | None = None,
    vertical_config: VerticalScenarioConfig | None = None,
    world: WorldConfig | None = None,
    vertical_world: VerticalConfig | None = None,
) -> ScenarioSet3D:
    """Return ``n_scenarios`` 3-D scenarios drawn reproducibly from ``seed``.

    The horizontal part is :func:`~cdr.sim.scenarios.generate_scenarios` of the same
    arguments, byte for byte; the vertical fields come from a stream of their own (the module
    docstring gives the draw). Values are rounded to 1e-6 as the 2-D ones are.
    """
    world = world or WorldConfig()
    vcfg = vertical_config or VerticalScenarioConfig()
    vworld = vertical_world or VerticalConfig()
    horizontal = generate_scenarios(n_scenarios, n_intruders, seed, config=config, world=world)
    rng = np.random.default_rng(np.random.SeedSequence([seed, _VERTICAL_STREAM]))
    n, m = n_scenarios, n_intruders
    spacing = vworld.level_spacing_ft
    first = math.ceil(vcfg.cruise_level_min_ft / spacing - 1e-9)
    last = math.floor(vcfg.cruise_level_max_ft / spacing + 1e-9)
    if first > last:
        raise ValueError(
            f"no flight level (every {spacing:g} ft) lies in [{vcfg.cruise_level_min_ft:g}, "
            f"{vcfg.cruise_level_max_ft:g}] ft"
        )
    cruise = rng.integers(first, last, n, endpoint=True) * spacing
    mover = rng.random((n, m)) < vcfg.p_vertical
    climbs = rng.random((n, m)) < 0.5
    rate = rng.uniform(vcfg.rate_min_fpm, vcfg.rate_max_fpm, (n, m))
    offsets = np.asarray(vcfg.level_offsets)
    up, down = offsets[offsets > 0], offsets[offsets < 0]
    pick = rng.random((n, m))  # one uniform draw picks the offset among the allowed ones

    def choose(options: np.ndarray) -> np.ndarray:
        if options.size == 0:
            return np.zeros((n, m))
        return options[np.minimum((pick * options.size).astype(int), options.size - 1)]

    level_offset = np.where(
        mover,
        np.where(climbs, choose(up), choose(down)),
        np.where(horizontal.intruder_aimed, 0, choose(offsets)),
    )
    crossing = _crossing_steps(rng, horizontal, world)
    vz_fpm = np.where(mover, np.where(climbs, rate, -rate), 0.0)
    level = cruise[:, None] + level_offset * spacing
    # A mover is at the cruise level at its crossing step: back from there to its spawn.
    since_spawn = crossing - horizontal.intruder_spawn
    start = np.where(mover, cruise[:, None] - vworld.per_step(vz_fpm) * since_spawn, level)

    def r(a: np.ndarray) -> np.ndarray:
        return np.round(a, _DECIMALS)

    return ScenarioSet3D(
        horizontal=horizontal,
        own_altitude_ft=r(cruise.astype(np.float64)),
        intruder_altitude_ft=r(start),
        intruder_vz_fpm=r(vz_fpm),
        intruder_level_ft=r(level.astype(np.float64)),
    )


# --------------------------------------------------------------------------------------------
# Parquet storage
# --------------------------------------------------------------------------------------------


def write_scenarios_3d(s: ScenarioSet3D, path: str | Path, info: dict | None = None) -> Path:
    """Write ``s`` to a Parquet file atomically: the 2-D columns as
    :func:`~cdr.sim.scenarios.write_scenarios` writes them, the vertical ones beside them."""
    path = Path(path)
    m = s.n_intruders
    with atomic_path(path) as tmp:
        write_scenarios(s.horizontal, tmp, info={**(info or {}), "dimensions": 3})
        table = append_columns(
            pq.read_table(tmp),
            {"own_altitude_ft": (s.own_altitude_ft, pa.float64())},
            {name: getattr(s, name) for name in _LIST_COLUMNS},
            m,
        )
        meta = dict(table.schema.metadata or {})
        meta[_META_VERTICAL] = str(VERTICAL_SCHEMA_VERSION).encode()
        pq.write_table(table.replace_schema_metadata(meta), tmp, compression="zstd")
    return path


def load_scenarios_3d(path: str | Path, world: WorldConfig | None = None) -> ScenarioSet3D:
    """Return the validated 3-D scenarios stored at ``path``.

    The 2-D part is validated as :func:`~cdr.sim.scenarios.load_scenarios` does. Refused, with
    :class:`~cdr.sim.scenarios.ScenarioFileError` naming the file and the problem: a 2-D file
    (no vertical columns), another vertical schema version, a missing, mistyped or ragged
    vertical column, a value that is not finite, and an intruder whose vertical speed points
    away from its level (it would never level off).
    """
    path = Path(path)
    horizontal = load_scenarios(path, world)
    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    if _META_VERTICAL not in meta:
        raise ScenarioFileError(
            f"{path}: a 2-D scenario file (no {_META_VERTICAL.decode()} metadata and no "
            f"vertical columns); a 3-D world reads the 3-D sets (data/scenarios_3d/, written "
            f"by cdr.sim.scenarios_3d)"
        )
    version = meta[_META_VERTICAL].decode()
    if version != str(VERTICAL_SCHEMA_VERSION):
        raise ScenarioFileError(
            f"{path}: vertical schema version {version}, this cdr reads version "
            f"{VERTICAL_SCHEMA_VERSION}"
        )
    arrays = read_columns(
        table, path, {"own_altitude_ft": pa.float64()}, _LIST_COLUMNS, horizontal.n_intruders
    )
    s = ScenarioSet3D(horizontal, **arrays)
    moving = s.intruder_vz_fpm != 0.0
    toward = np.sign(s.intruder_level_ft - s.intruder_altitude_ft) == np.sign(s.intruder_vz_fpm)
    at_level = s.intruder_level_ft == s.intruder_altitude_ft
    bad = np.where(moving, ~(toward | at_level), ~at_level)
    if bad.any():
        row, j = (int(v) for v in np.argwhere(bad)[0])
        raise ScenarioFileError(
            f"{path}: intruder {j} of scenario {row} (altitude {s.intruder_altitude_ft[row, j]:g} "
            f"ft, vertical speed {s.intruder_vz_fpm[row, j]:g} ft/min) does not fly toward its "
            f"level {s.intruder_level_ft[row, j]:g} ft"
        )
    return s


def generate_set_3d(
    n_scenarios: int,
    n_intruders: int,
    seed: int,
    out: str | Path,
    config: ScenarioConfig,
    vertical_config: VerticalScenarioConfig,
    world: WorldConfig,
    vertical_world: VerticalConfig,
) -> tuple[Path, ScenarioSet3D]:
    """Generate one 3-D set, write it atomically to ``out``; return the path and the set."""
    s = generate_scenarios_3d(
        n_scenarios, n_intruders, seed, config, vertical_config, world, vertical_world
    )
    info = {
        **set_info(seed, n_scenarios, config, world),
        "vertical_generator": vertical_config.model_dump(mode="json"),
        "vertical_world": vertical_world.model_dump(mode="json"),
    }
    return write_scenarios_3d(s, out, info=info), s


def load_scenario_set(
    path: str | Path, env: EnvConfig
) -> ScenarioSet | ScenarioSet3D | traffic.TrafficSet:
    """Return the stored set at ``path`` for the world of ``env``: a 2-D set in the 2-D world
    (a traffic kind's, :func:`cdr.sim.traffic.load_traffic_set`, where the file is one), a 3-D
    one (:func:`load_scenarios_3d`) where ``env.vertical`` is set. Either refuses a file of the
    other dimensions by name (a traffic kind's set is a 2-D file)."""
    if env.vertical is None:
        s = load_scenarios(path, env.world)
        meta = pq.read_schema(path).metadata or {}
        if _META_VERTICAL in meta:
            raise ScenarioFileError(
                f"{path}: a 3-D scenario file, but the world is 2-D: set env.vertical "
                "(docs/vertical.md), or read the 2-D sets (data/scenarios/)"
            )
        return traffic.load_traffic_set(path, env.world) if traffic.has_traffic_kind(meta) else s
    return load_scenarios_3d(path, env.world)


__all__ = [
    "Scenario3D",
    "ScenarioSet3D",
    "generate_scenarios_3d",
    "generate_set_3d",
    "load_scenario_set",
    "load_scenarios_3d",
    "nominal_conflicts_3d",
    "vertical_track",
    "write_scenarios_3d",
]
