"""Scenarios: the record an episode replays, the paper's synthetic generator, Parquet storage.

A scenario holds everything an episode needs to be replayed exactly: the ownship's start
position, heading and speed, its target, and each intruder's start position, heading, speed and
spawn step (the paper's adjustable "time of action during the episode").

The generator follows the paper (sections 3.2.1 and 4): the ownship starts at a random position
and heading with its target ahead on its nominal straight route; intruders start at random
positions in the outer band of the canvas; with probability ``p_conflict`` an intruder is *aimed*:
its heading, speed and spawn step are set so that, if nobody manoeuvres, it passes within a
fraction of the separation minimum of the ownship somewhere along the middle of the ownship's
route. Non-aimed intruders fly a random heading into the airspace. Every scenario has at least
``min_conflicts`` aimed intruders.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
from numpy.typing import NDArray

from cdr.common.atomic import atomic_path
from cdr.common.config import ScenarioConfig, WorldConfig
from cdr.sim import geometry

SCHEMA_VERSION = 1
_META_VERSION = b"cdr.schema_version"
_META_INFO = b"cdr.info"
#: Stored values are rounded to this many decimals, so that last-bit differences between libm
#: implementations of sin/cos on different machines cannot change the bytes of a dataset.
_DECIMALS = 6
_MAX_REJECTION_ROUNDS = 200
_ROUNDS_PER_INTRUDER = 8
_CANDIDATES_PER_ROUND = 16


class ScenarioFileError(ValueError):
    """A scenario file that cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class Scenario:
    """One episode's initial conditions (world frame, px, steps, degrees)."""

    own_x: float
    own_y: float
    own_heading_deg: float
    own_speed: float
    target_x: float
    target_y: float
    intruder_x: NDArray[np.float64]
    intruder_y: NDArray[np.float64]
    intruder_heading_deg: NDArray[np.float64]
    intruder_speed: NDArray[np.float64]
    intruder_spawn: NDArray[np.int64]

    @property
    def n_intruders(self) -> int:
        """Return the number of intruders."""
        return int(self.intruder_x.shape[0])


@dataclass(frozen=True)
class ScenarioSet:
    """A batch of scenarios with the same intruder count, as arrays (``N`` or ``N x M``)."""

    own_x: NDArray[np.float64]
    own_y: NDArray[np.float64]
    own_heading_deg: NDArray[np.float64]
    own_speed: NDArray[np.float64]
    target_x: NDArray[np.float64]
    target_y: NDArray[np.float64]
    intruder_x: NDArray[np.float64]
    intruder_y: NDArray[np.float64]
    intruder_heading_deg: NDArray[np.float64]
    intruder_speed: NDArray[np.float64]
    intruder_spawn: NDArray[np.int64]
    intruder_aimed: NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.own_x.shape[0])

    @property
    def n_intruders(self) -> int:
        """Return the number of intruders per scenario."""
        return int(self.intruder_x.shape[1])

    def head(self, n: int) -> ScenarioSet:
        """Return the first ``n`` scenarios as a new set."""
        return ScenarioSet(**{f.name: getattr(self, f.name)[:n] for f in fields(self)})

    def __getitem__(self, i: int) -> Scenario:
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"scenario index {i} out of range for a set of {n}")
        names = [f.name for f in fields(Scenario)]
        return Scenario(**{k: _scalar_or_row(getattr(self, k)[i]) for k in names})


def _scalar_or_row(v: np.ndarray | np.generic) -> float | np.ndarray:
    return v.copy() if isinstance(v, np.ndarray) else float(v)


# --------------------------------------------------------------------------------------------
# Nominal (no-manoeuvre) encounter geometry
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NominalEncounters:
    """What happens to each intruder if the ownship flies its nominal route (``N x M``)."""

    conflict: NDArray[np.bool_]
    """A loss of separation would occur."""
    min_separation: NDArray[np.float64]
    """Smallest distance to the ownship while both fly (px)."""
    t_los: NDArray[np.float64]
    """Step at which separation would first be lost (``inf`` if never)."""
    flight_time: NDArray[np.float64]
    """Nominal flight time of the ownship, start to target radius (steps, shape ``N``)."""


def nominal_flight(
    own_x: np.ndarray,
    own_y: np.ndarray,
    target_x: np.ndarray,
    target_y: np.ndarray,
    own_speed: np.ndarray,
    target_radius: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(path_length, flight_time)`` of the straight route until the target radius."""
    length = np.maximum(np.hypot(target_x - own_x, target_y - own_y) - target_radius, 0.0)
    return length, length / own_speed


def intruder_exit_step(s: ScenarioSet | Scenario, world: WorldConfig) -> np.ndarray:
    """Return the step at which each intruder leaves the canvas (it is gone afterwards)."""
    vx, vy = geometry.heading_vector(s.intruder_heading_deg)
    vx, vy = vx * s.intruder_speed, vy * s.intruder_speed
    transit = geometry.time_to_exit_box(
        s.intruder_x, s.intruder_y, vx, vy, world.width, world.height
    )
    return s.intruder_spawn + transit


def nominal_relative_motion(s: ScenarioSet, world: WorldConfig) -> tuple[np.ndarray, ...]:
    """Return ``(dx, dy, dvx, dvy, t0, t1, t_nom)``: each intruder's position and velocity
    relative to the ownship on its nominal route, referred to ``t = 0``, the window
    ``[t0, t1]`` in which both fly (steps: its spawn, and the first of the ownship's arrival and
    its exit), and the nominal flight time of each scenario."""
    ovx, ovy = geometry.heading_vector(s.own_heading_deg)
    ovx, ovy = (ovx * s.own_speed)[:, None], (ovy * s.own_speed)[:, None]
    _, t_nom = nominal_flight(
        s.own_x, s.own_y, s.target_x, s.target_y, s.own_speed, world.target_radius_px
    )
    ivx, ivy = geometry.heading_vector(s.intruder_heading_deg)
    ivx, ivy = ivx * s.intruder_speed, ivy * s.intruder_speed
    spawn = s.intruder_spawn.astype(np.float64)
    # Intruder position at time t is p_i + v_i (t - spawn): refer it to t = 0.
    dx = s.intruder_x - ivx * spawn - s.own_x[:, None]
    dy = s.intruder_y - ivy * spawn - s.own_y[:, None]
    t1 = np.minimum(t_nom[:, None], intruder_exit_step(s, world))
    return dx, dy, ivx - ovx, ivy - ovy, spawn, t1, t_nom


def one_scenario_set(s: Scenario) -> ScenarioSet:
    """Return ``s`` as a set of one (its intruders not marked aimed: a scenario does not hold
    that)."""
    return ScenarioSet(
        own_x=np.array([s.own_x]),
        own_y=np.array([s.own_y]),
        own_heading_deg=np.array([s.own_heading_deg]),
        own_speed=np.array([s.own_speed]),
        target_x=np.array([s.target_x]),
        target_y=np.array([s.target_y]),
        intruder_x=s.intruder_x[None],
        intruder_y=s.intruder_y[None],
        intruder_heading_deg=s.intruder_heading_deg[None],
        intruder_speed=s.intruder_speed[None],
        intruder_spawn=s.intruder_spawn[None],
        intruder_aimed=np.zeros((1, s.n_intruders), dtype=bool),
    )


def nominal_encounters(s: ScenarioSet, world: WorldConfig) -> NominalEncounters:
    """Return the exact encounter geometry of every intruder against the nominal route."""
    dx, dy, dvx, dvy, t0, t1, t_nom = nominal_relative_motion(s, world)
    _, d_min = geometry.min_distance_on_interval(dx, dy, dvx, dvy, t0, t1)
    t_los = geometry.first_entry_on_interval(dx, dy, dvx, dvy, world.separation_px, t0, t1)
    return NominalEncounters(
        conflict=np.isfinite(t_los), min_separation=d_min, t_los=t_los, flight_time=t_nom
    )


# --------------------------------------------------------------------------------------------
# Generator
# --------------------------------------------------------------------------------------------


def _check_feasible(cfg: ScenarioConfig, world: WorldConfig, n_intruders: int) -> None:
    if n_intruders < 1:
        raise ValueError(f"n_intruders must be >= 1, got {n_intruders}")
    if cfg.min_conflicts > n_intruders:
        raise ValueError(f"min_conflicts ({cfg.min_conflicts}) exceeds n_intruders ({n_intruders})")
    inner_w = world.width - 2 * cfg.own_margin_px
    inner_h = world.height - 2 * cfg.own_margin_px
    if inner_w <= 0 or inner_h <= 0:
        raise ValueError(
            f"own_margin_px ({cfg.own_margin_px}) leaves no room in a "
            f"{world.width} x {world.height} canvas"
        )
    if cfg.target_distance_min_px > np.hypot(inner_w, inner_h):
        raise ValueError(
            f"target_distance_min_px ({cfg.target_distance_min_px}) does not fit inside the "
            f"canvas margins ({inner_w} x {inner_h} px)"
        )
    if 2 * cfg.outer_band_px >= min(world.width, world.height):
        raise ValueError(
            f"outer_band_px ({cfg.outer_band_px}) must be less than half the canvas side"
        )


def _first_valid(valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (rows with a valid candidate, index of the first valid candidate in each)."""
    ok = valid.any(axis=1)
    return ok, valid.argmax(axis=1)


def _sample_ownship(rng: np.random.Generator, n: int, cfg: ScenarioConfig, world: WorldConfig):
    out = {k: np.empty(n) for k in ("x", "y", "heading", "speed", "tx", "ty")}
    todo = np.arange(n)
    m = cfg.own_margin_px
    for _ in range(_MAX_REJECTION_ROUNDS):
        if todo.size == 0:
            return out
        shape = (todo.size, _CANDIDATES_PER_ROUND)
        x = rng.uniform(m, world.width - m, shape)
        y = rng.uniform(m, world.height - m, shape)
        heading = rng.uniform(0.0, 360.0, shape)
        dist = rng.uniform(cfg.target_distance_min_px, cfg.target_distance_max_px, shape)
        speed = rng.uniform(cfg.own_speed_min, cfg.own_speed_max, shape)
        hx, hy = geometry.heading_vector(heading)
        tx, ty = x + dist * hx, y + dist * hy
        valid = (tx >= m) & (tx <= world.width - m) & (ty >= m) & (ty <= world.height - m)
        ok, k = _first_valid(valid)
        rows = np.arange(todo.size)[ok]
        for key, arr in (
            ("x", x),
            ("y", y),
            ("heading", heading),
            ("speed", speed),
            ("tx", tx),
            ("ty", ty),
        ):
            out[key][todo[ok]] = arr[rows, k[ok]]
        todo = todo[~ok]
    raise ValueError(
        "could not place the ownship and target: relax own_margin_px or target distances"
    )


def _aimed_mask(rng: np.random.Generator, n: int, m: int, cfg: ScenarioConfig) -> np.ndarray:
    aimed = rng.random((n, m)) < cfg.p_conflict
    order = np.argsort(rng.random((n, m)), axis=1)
    short = aimed.sum(axis=1) < cfg.min_conflicts
    for slot in range(cfg.min_conflicts):
        aimed[np.nonzero(short)[0], order[short, slot]] = True
    return aimed


def _sample_intruders(
    rng: np.random.Generator,
    own: dict[str, np.ndarray],
    t_nom: np.ndarray,
    aimed: np.ndarray,
    cfg: ScenarioConfig,
    world: WorldConfig,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Return the intruders of each scenario and a mask of the scenarios where all were placed."""
    n, m = aimed.shape
    out = {k: np.zeros((n, m)) for k in ("x", "y", "heading", "speed")}
    out["spawn"] = np.zeros((n, m), dtype=np.int64)
    placed = np.ones(n, dtype=bool)
    ohx, ohy = geometry.heading_vector(own["heading"])
    band = cfg.outer_band_px
    cx, cy = world.width / 2, world.height / 2
    for j in range(m):
        todo = np.nonzero(placed)[0]
        for _ in range(_ROUNDS_PER_INTRUDER):
            if todo.size == 0:
                break
            shape = (todo.size, _CANDIDATES_PER_ROUND)
            x = rng.uniform(0.0, world.width, shape)
            y = rng.uniform(0.0, world.height, shape)
            spawn = rng.integers(0, cfg.spawn_max_steps, shape, endpoint=True)
            frac = rng.uniform(cfg.conflict_fraction_min, cfg.conflict_fraction_max, shape)
            miss = rng.uniform(-1.0, 1.0, shape) * cfg.miss_distance_max_frac * world.separation_px
            free_turn = rng.uniform(-90.0, 90.0, shape)
            free_speed = rng.uniform(cfg.intruder_speed_min, cfg.intruder_speed_max, shape)

            in_band = (x < band) | (x > world.width - band) | (y < band) | (y > world.height - band)
            sel = todo[:, None]
            ospeed = own["speed"][sel]
            # Aimed: reach the conflict point (on the route, offset by `miss` sideways) at the
            # moment the ownship passes it.
            t_c = frac * t_nom[sel]
            px = own["x"][sel] + ospeed * t_c * ohx[sel] - miss * ohy[sel]
            py = own["y"][sel] + ospeed * t_c * ohy[sel] + miss * ohx[sel]
            dt = t_c - spawn
            warned = dt >= cfg.min_warning_steps
            with np.errstate(divide="ignore", invalid="ignore"):
                aimed_speed = np.where(dt > 0, np.hypot(px - x, py - y) / dt, np.inf)
            aimed_heading = np.rad2deg(np.arctan2(py - y, px - x))
            # Free: a random heading within +-90 degrees of the way to the canvas centre.
            free_heading = np.rad2deg(np.arctan2(cy - y, cx - x)) + free_turn
            is_aimed = aimed[todo, j][:, None]
            heading = np.where(is_aimed, aimed_heading, free_heading) % 360.0
            speed = np.where(is_aimed, aimed_speed, free_speed)
            speed_ok = (speed >= cfg.intruder_speed_min) & (speed <= cfg.intruder_speed_max)
            speed_ok &= warned | ~is_aimed
            # Spawn clear of the ownship's nominal position at that moment.
            t_s = np.minimum(spawn, t_nom[sel])
            ox = own["x"][sel] + ospeed * t_s * ohx[sel]
            oy = own["y"][sel] + ospeed * t_s * ohy[sel]
            clear = np.hypot(x - ox, y - oy) >= cfg.min_start_separation_px
            ok, k = _first_valid(in_band & speed_ok & clear)
            rows, pick = np.nonzero(ok)[0], k[ok]
            for key, arr in (
                ("x", x),
                ("y", y),
                ("heading", heading),
                ("speed", speed),
                ("spawn", spawn),
            ):
                out[key][todo[ok], j] = arr[rows, pick]
            todo = todo[~ok]
        placed[todo] = False
    return out, placed


def generate_scenarios(
    n_scenarios: int,
    n_intruders: int,
    seed: int,
    config: ScenarioConfig | None = None,
    world: WorldConfig | None = None,
) -> ScenarioSet:
    """Return ``n_scenarios`` scenarios drawn reproducibly from ``seed``.

    The same seed and configuration give the same scenarios byte for byte on any machine (numpy's
    PCG64 stream, values rounded to 1e-6 before storage). A scenario whose intruders cannot be
    placed (an aimed intruder that could not reach the route in time from the outer band) is
    drawn again from scratch, ownship included.
    """
    cfg = config or ScenarioConfig()
    world = world or WorldConfig()
    if n_scenarios < 1:
        raise ValueError(f"n_scenarios must be >= 1, got {n_scenarios}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    _check_feasible(cfg, world, n_intruders)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    n, m = n_scenarios, n_intruders
    keys = ("x", "y", "heading", "speed", "tx", "ty")
    own = {k: np.empty(n) for k in keys}
    intr = {k: np.empty((n, m)) for k in ("x", "y", "heading", "speed")}
    intr["spawn"] = np.empty((n, m), dtype=np.int64)
    aimed = np.empty((n, m), dtype=bool)
    todo = np.arange(n)
    for _ in range(_MAX_REJECTION_ROUNDS):
        if todo.size == 0:
            break
        o = _sample_ownship(rng, todo.size, cfg, world)
        _, t_nom = nominal_flight(
            o["x"], o["y"], o["tx"], o["ty"], o["speed"], world.target_radius_px
        )
        a = _aimed_mask(rng, todo.size, m, cfg)
        i, placed = _sample_intruders(rng, o, t_nom, a, cfg, world)
        dest = todo[placed]
        for k in keys:
            own[k][dest] = o[k][placed]
        for k in intr:
            intr[k][dest] = i[k][placed]
        aimed[dest] = a[placed]
        todo = todo[~placed]
    if todo.size:
        raise ValueError(
            f"could not place the intruders of {todo.size} scenarios: the generator settings "
            "(speeds, spawn_max_steps, outer_band_px, min_start_separation_px) are infeasible"
        )

    def r(a: np.ndarray) -> np.ndarray:
        return np.round(a, _DECIMALS)

    return ScenarioSet(
        own_x=r(own["x"]),
        own_y=r(own["y"]),
        own_heading_deg=r(own["heading"]),
        own_speed=r(own["speed"]),
        target_x=r(own["tx"]),
        target_y=r(own["ty"]),
        intruder_x=r(intr["x"]),
        intruder_y=r(intr["y"]),
        intruder_heading_deg=r(intr["heading"]),
        intruder_speed=r(intr["speed"]),
        intruder_spawn=intr["spawn"],
        intruder_aimed=aimed,
    )


# --------------------------------------------------------------------------------------------
# Parquet storage
# --------------------------------------------------------------------------------------------

_SCALAR_COLUMNS = ("own_x", "own_y", "own_heading_deg", "own_speed", "target_x", "target_y")
_FLOAT_LIST_COLUMNS = ("intruder_x", "intruder_y", "intruder_heading_deg", "intruder_speed")
_SCHEMA = pa.schema(
    [pa.field("scenario_id", pa.int64(), nullable=False)]
    + [pa.field(c, pa.float64(), nullable=False) for c in _SCALAR_COLUMNS]
    + [pa.field(c, pa.list_(pa.float64()), nullable=False) for c in _FLOAT_LIST_COLUMNS]
    + [
        pa.field("intruder_spawn", pa.list_(pa.int64()), nullable=False),
        pa.field("intruder_aimed", pa.list_(pa.bool_()), nullable=False),
    ]
)


def write_scenarios(s: ScenarioSet, path: str | Path, info: dict | None = None) -> Path:
    """Write ``s`` to a Parquet file atomically (temporary name, then rename); return the path."""
    path = Path(path)
    n, m = len(s), s.n_intruders
    columns = {"scenario_id": pa.array(np.arange(n, dtype=np.int64))}
    for c in _SCALAR_COLUMNS:
        columns[c] = pa.array(getattr(s, c))
    for c, typ in [(c, pa.float64()) for c in _FLOAT_LIST_COLUMNS] + [
        ("intruder_spawn", pa.int64()),
        ("intruder_aimed", pa.bool_()),
    ]:
        flat = pa.array(np.ascontiguousarray(getattr(s, c)).reshape(-1), type=typ)
        columns[c] = pa.FixedSizeListArray.from_arrays(flat, m).cast(pa.list_(typ))
    meta = {
        _META_VERSION: str(SCHEMA_VERSION).encode(),
        _META_INFO: json.dumps({**(info or {}), "n_intruders": m}, sort_keys=True).encode(),
    }
    table = pa.table(columns, schema=_SCHEMA.with_metadata(meta))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return path


def append_columns(
    table: pa.Table,
    per_scenario: dict[str, tuple[np.ndarray, pa.DataType]],
    per_intruder: dict[str, np.ndarray],
    n_intruders: int,
) -> pa.Table:
    """Return ``table`` with the columns of an extended set appended (the 3-D sets' and the
    traffic kinds'): one value per scenario (``name: (values, type)``), then one float64 list
    of ``n_intruders`` per scenario."""
    for name, (values, typ) in per_scenario.items():
        table = table.append_column(pa.field(name, typ, nullable=False), pa.array(values, type=typ))
    for name, values in per_intruder.items():
        flat = pa.array(np.ascontiguousarray(values).reshape(-1), pa.float64())
        column = pa.FixedSizeListArray.from_arrays(flat, n_intruders).cast(pa.list_(pa.float64()))
        table = table.append_column(pa.field(name, pa.list_(pa.float64()), nullable=False), column)
    return table


def read_columns(
    table: pa.Table,
    path: Path,
    per_scenario: dict[str, pa.DataType],
    per_intruder: tuple[str, ...],
    n_intruders: int,
) -> dict[str, np.ndarray]:
    """Return the columns of an extended set (:func:`append_columns`) as arrays (``N`` or
    ``N x M``); :class:`ScenarioFileError` names a column that is missing, mistyped, ragged or
    not finite, with the file and the first bad scenario."""
    n = table.num_rows
    arrays: dict[str, np.ndarray] = {}
    wanted = {**per_scenario, **dict.fromkeys(per_intruder, pa.list_(pa.float64()))}
    for name, want in wanted.items():
        if name not in table.column_names:
            raise ScenarioFileError(f"{path}: missing column {name!r}")
        column = table.column(name).combine_chunks()
        if column.type != want:
            raise ScenarioFileError(
                f"{path}: column {name!r} has type {column.type}, expected {want}"
            )
        if name in per_scenario:
            values = column.to_numpy(zero_copy_only=False)
        else:
            lengths = column.value_lengths().to_numpy(zero_copy_only=False)
            if (lengths != n_intruders).any():
                raise ScenarioFileError(
                    f"{path}: column {name!r} must hold {n_intruders} intruders per row"
                )
            values = column.flatten().to_numpy(zero_copy_only=False).reshape(n, n_intruders)
        bad = ~np.isfinite(values.astype(np.float64))
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise ScenarioFileError(f"{path}: {name} is not finite in scenario {row}")
        arrays[name] = values
    return arrays


def read_info(path: str | Path) -> dict:
    """Return the generator information stored in a scenario file's metadata."""
    meta = _read_table(Path(path)).schema.metadata or {}
    return json.loads(meta.get(_META_INFO, b"{}"))


def count_scenarios(path: str | Path) -> int:
    """Return how many scenarios the file at ``path`` holds (from its metadata, unvalidated)."""
    path = Path(path)
    _check_exists(path)
    try:
        return pq.read_metadata(path).num_rows
    except (pa.ArrowException, OSError) as err:
        raise ScenarioFileError(f"{path}: not a readable Parquet file ({err})") from None


def _check_exists(path: Path) -> None:
    if not path.is_file():
        raise ScenarioFileError(
            f"{path}: scenario file not found; generate the study's sets with `cdr generate "
            "--params params.yaml` (the pipeline's stage: `dvc repro dvc.yaml:generate`)"
        )


def _read_table(path: Path) -> pa.Table:
    _check_exists(path)
    try:
        return pq.read_table(path)
    except (pa.ArrowException, OSError) as err:
        raise ScenarioFileError(f"{path}: not a readable Parquet file ({err})") from None


def load_scenarios(path: str | Path, world: WorldConfig | None = None) -> ScenarioSet:
    """Return the validated scenarios stored at ``path``.

    Refuses (with :class:`ScenarioFileError` naming the file and the problem) a file that is not
    Parquet, is truncated, has another schema version, misses or mistypes a column, has ragged
    intruder lists, or holds non-finite values, positions outside the canvas of ``world`` or
    non-positive speeds. Nothing is returned half-loaded.
    """
    path = Path(path)
    world = world or WorldConfig()
    table = _read_table(path)
    meta = table.schema.metadata or {}
    version = meta.get(_META_VERSION)
    if version is None:
        raise ScenarioFileError(f"{path}: no {_META_VERSION.decode()} metadata; not a cdr file")
    if version.decode() != str(SCHEMA_VERSION):
        raise ScenarioFileError(
            f"{path}: schema version {version.decode()}, this cdr reads version {SCHEMA_VERSION}"
        )
    for field in _SCHEMA:
        if field.name not in table.column_names:
            raise ScenarioFileError(f"{path}: missing column {field.name!r}")
        got = table.schema.field(field.name).type
        if got != field.type:
            raise ScenarioFileError(
                f"{path}: column {field.name!r} has type {got}, expected {field.type}"
            )
        column = table.column(field.name)
        nulls = column.null_count
        if pa.types.is_list(field.type):
            nulls += pc.list_flatten(column).null_count
        if nulls:
            raise ScenarioFileError(f"{path}: column {field.name!r} has missing values")
    n = table.num_rows
    if n == 0:
        raise ScenarioFileError(f"{path}: holds no scenarios")
    lengths = {
        c: table.column(c).combine_chunks().value_lengths().to_numpy()
        for c in (*_FLOAT_LIST_COLUMNS, "intruder_spawn", "intruder_aimed")
    }
    m = int(lengths["intruder_x"][0])
    for c, ln in lengths.items():
        if m < 1 or (ln != m).any():
            raise ScenarioFileError(f"{path}: column {c!r} must hold {max(m, 1)} intruders per row")
    arrays: dict[str, np.ndarray] = {}
    for c in _SCALAR_COLUMNS:
        arrays[c] = table.column(c).to_numpy()
    for c in (*_FLOAT_LIST_COLUMNS, "intruder_spawn", "intruder_aimed"):
        flat = table.column(c).combine_chunks().flatten().to_numpy(zero_copy_only=False)
        arrays[c] = flat.reshape(n, m)
    s = ScenarioSet(**arrays)
    _validate_values(s, world, path)
    return s


def _validate_values(s: ScenarioSet, world: WorldConfig, path: Path) -> None:
    for name in (*_SCALAR_COLUMNS, *_FLOAT_LIST_COLUMNS):
        bad = ~np.isfinite(getattr(s, name))
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise ScenarioFileError(f"{path}: {name} is not finite in scenario {row}")
    for xs, ys, what in (
        (s.own_x, s.own_y, "ownship start"),
        (s.target_x, s.target_y, "target"),
        (s.intruder_x, s.intruder_y, "intruder start"),
    ):
        out = (xs < 0) | (xs > world.width) | (ys < 0) | (ys > world.height)
        if out.any():
            row = int(np.argwhere(out)[0][0])
            raise ScenarioFileError(
                f"{path}: {what} outside the {world.width:g} x {world.height:g} canvas "
                f"in scenario {row}"
            )
    for name in ("own_speed", "intruder_speed"):
        bad = getattr(s, name) <= 0
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise ScenarioFileError(f"{path}: {name} must be > 0 (scenario {row})")
    if (s.intruder_spawn < 0).any():
        row = int(np.argwhere(s.intruder_spawn < 0)[0][0])
        raise ScenarioFileError(f"{path}: intruder_spawn must be >= 0 (scenario {row})")


# --------------------------------------------------------------------------------------------
# The study's datasets
# --------------------------------------------------------------------------------------------


def dataset_path(out_dir: str | Path, split: str, n_intruders: int) -> Path:
    """Return the path of the ``split`` set for ``n_intruders``: ``<out>/<split>_<n>.parquet``."""
    return Path(out_dir) / f"{split}_{n_intruders}.parquet"


def split_seed(base_seed: int, n_intruders: int) -> int:
    """Return the seed of one (split, intruder count) set.

    Each split has its own base seed in ``params.yaml``; the intruder count is mixed in through
    a ``SeedSequence`` so that every set draws from its own, non-overlapping stream.
    """
    return int(np.random.SeedSequence([base_seed, n_intruders]).generate_state(1)[0])


def generate_set(
    n_scenarios: int,
    n_intruders: int,
    seed: int,
    out: str | Path,
    config: ScenarioConfig,
    world: WorldConfig,
) -> tuple[Path, ScenarioSet]:
    """Generate one set, write it atomically to ``out``; return the path and the set."""
    s = generate_scenarios(n_scenarios, n_intruders, seed, config=config, world=world)
    return write_scenarios(s, out, info=set_info(seed, n_scenarios, config, world)), s


def set_info(seed: int, count: int, config: ScenarioConfig, world: WorldConfig) -> dict:
    """Return what a generated set's file records of its draw (its ``cdr.info`` metadata)."""
    return {
        "seed": seed,
        "count": count,
        "generator": config.model_dump(mode="json"),
        "world": world.model_dump(mode="json"),
    }
