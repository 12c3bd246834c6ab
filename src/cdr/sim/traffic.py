"""Traffic that does not fly straight, and traffic seen with noise (issue 25, part 1).

Today's traffic (the default, ``straight``) flies straight at constant speed and is seen
exactly, so a straight-line predictor such as the receding-horizon planner is exact. This module
defines the traffic kinds that break that, each frozen into its own test sets:

============  =================================================================================
kind          what differs from ``straight``
============  =================================================================================
manoeuvring   a share of the intruders turns or changes speed once, at a bounded rate
adsb          every intruder is seen with ADS-B-like noise on position, track and speed
radar         every intruder is seen with radar-like noise (a few px, a few degrees)
cooperative   every intruder resolves too: MVP on the four heading actions, against every other
              aircraft, back to its route when clear
============  =================================================================================

The scale is docs/vertical.md's: **8 px per NM** (the 40 px separation minimum as BlueSky's
5 NM zone) and **2.5 s per simulation step** (the 120-step look-ahead as BlueSky's 300 s), so
the default 2.5 px/step is 450 kt.

Manoeuvres (:class:`cdr.common.config.ManoeuvreConfig`)
-------------------------------------------------------
A share ``share`` (0.3) of the intruders manoeuvres once, at a step drawn uniformly in the part
of its stay on the canvas that overlaps the ownship's nominal flight (so that the manoeuvre can
matter). With probability ``p_turn`` (0.5) it turns by 20-90 degrees to either side at the
standard rate of 3 deg/s (ICAO's rate-one turn: 7.5 degrees per step); otherwise it changes its
speed by 10-30%, faster or slower, at BlueSky's default horizontal acceleration of 1 kt/s
(``bluesky/traffic/traffic.py``: ``ax = kts``), which is 0.0139 px/step per step here.

A manoeuvre of ``n`` steps (``ceil(change / rate per step)``) is flown as ``n`` straight legs of
one step each, every leg at the heading and speed halfway through its step (the chord of the
arc of a constant-rate turn; for a constant acceleration the exact distance of the step), so
that every track is piecewise straight with its bends at whole steps. The environment's exact
geometry (closest approach over a straight segment) then holds on every leg, and the events of a
decision are found on the legs it spans (:meth:`TrafficTracks.segments`).

Observation noise (:class:`cdr.common.config.NoiseConfig`)
---------------------------------------------------------
What the ownship sees of an intruder (its agent's observation and every baseline's traffic
picture) is the true state plus independent Gaussian errors, drawn anew at each decision:
position (per axis, ``position_sigma_px``), track (``track_sigma_deg``) and ground speed
(relative, ``speed_sigma_frac``). The events (losses of separation, collisions) stay exact on
the true states. The draw for decision ``k`` of a scenario comes from
``numpy.random.default_rng([noise_seed, k])``, ``noise_seed`` stored with the scenario, so an
episode's noise depends only on its scenario and the decision, not on how many environments run
or in which order.

============  ==========================  ===========  ==========  ===============================
level         position sigma              track sigma  speed sigma  source of the order of magnitude
============  ==========================  ===========  ==========  ===============================
adsb          0.2 px (0.025 NM, 46 m)     1 deg        1%          DO-260B NACp 8 (95% within 0.05
                                                                    NM) and NACv 1 (95% within 10
                                                                    m/s, 1.2 deg at 450 kt)
radar         2 px (0.25 NM, 463 m)       5 deg        5%          this study's choice of "a few
                                                                    px and a few degrees" (issue
                                                                    25), the order of an en-route
                                                                    secondary radar's tracker
============  ==========================  ===========  ==========  ===============================

Cooperative intruders (:class:`cdr.common.config.CooperativeConfig`)
--------------------------------------------------------------------
The classic case in which both aircraft of a conflict resolve, for every aircraft: each
intruder flies MVP (:func:`cdr.sim.mvp.choose_heading`, the function the ownship's ``mvp`` and
``mvp_turn`` baselines fly) on the ownship's four heading actions, relative to its own heading
and route, as :class:`CooperativeTraffic` says:

* **When.** At each of the ownship's decisions (every ``env.world.steps_per_action`` steps), every
  intruder on the canvas decides at the same instant as the ownship, from the same state: it
  sees every other aircraft (the ownship and the other intruders on the canvas) exactly, at its
  current position and velocity, the ownship's being the one it flew in the decision just ended
  (it does not know what the ownship is about to do, nor the ownship what it will do).
* **What.** MVP's detection over ``world.lookahead_steps`` and its resolution heading, snapped
  as ``mvp_turn`` snaps it (``turn_in_conflict: true``, the default: a 30-degree turn for every
  detected conflict; ``false``: the nearest of the four headings, as ``mvp``), with BlueSky's
  margin ``margin_factor`` (1.05) and, where ``erratum`` says so, its erratum factor. A turn is
  instantaneous, as the ownship's is, so that every track stays piecewise straight with its
  bends at decisions, and the environment's exact geometry holds on every leg.
* **Its route.** An intruder's route is its straight track across the canvas, and its target
  the point where that track leaves it. Clear of conflict, it flies ``DIRECT`` to that point
  when that heading is conflict-free (else it keeps its heading): MVP's resume rule, as the
  ownship's. Its speed never changes.
* **Nominal conflicts** are those of the straight tracks (the scenario as generated), so a
  cooperative set's episodes are classed, and their CRR counted, as the straight test set's.

Nothing is drawn: a cooperative episode depends only on its scenario and on what the ownship
does. The sets store no field of their own (the manoeuvre fields are those of no manoeuvre).
They go to a folder of their own, ``traffic.cooperative_out_dir``
(``data/scenarios_cooperative/cooperative/``), so that the stages that read
``data/scenarios_traffic`` keep their inputs.

Sets
----
A traffic set is a 2-D set drawn by the paper's generator from the same seed, byte for byte
(:func:`cdr.sim.scenarios.generate_scenarios`), with the kind's fields beside it from a stream
of their own: per intruder ``intruder_manoeuvre_step``, ``intruder_turn_deg`` (0: no turn) and
``intruder_speed_factor`` (1: no speed change), and per scenario ``noise_seed``. The kind and its
parameters are stored in the file (``cdr.traffic`` metadata) and read back with it, so a test set
stays frozen when params.yaml changes. Sets go to a folder of their own
(``data/scenarios_traffic/<kind>/``, the cooperative kind's ``data/scenarios_cooperative/``:
``traffic.out_dir`` and ``traffic.cooperative_out_dir``); a file of the straight 2-D sets asked for
as a traffic set is refused by name (:func:`load_traffic_set`). params.yaml's ``traffic`` section
(:class:`cdr.common.config.TrafficSetsConfig`) holds every parameter above; its sets fly the test
split's traffic (its seeds), so that a kind and the straight test set differ only in what the kind
changes.
"""

from __future__ import annotations

import bisect
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from cdr.common.atomic import atomic_path
from cdr.common.config import (
    ManoeuvreConfig,
    NoiseConfig,
    ScenarioConfig,
    TrafficConfig,
    WorldConfig,
)
from cdr.sim import geometry, mvp
from cdr.sim.scenarios import (
    Scenario,
    ScenarioFileError,
    ScenarioSet,
    append_columns,
    generate_scenarios,
    intruder_exit_step,
    load_scenarios,
    nominal_encounters,
    nominal_flight,
    one_scenario_set,
    read_columns,
    set_info,
    write_scenarios,
)

TRAFFIC_SCHEMA_VERSION = 1
_META_TRAFFIC = b"cdr.traffic"
#: Mixed into a set's seed for the kind's fields, so that the 2-D draw is the straight set's.
_TRAFFIC_STREAM = 5
_DECIMALS = 6


# --------------------------------------------------------------------------------------------
# Piecewise-straight tracks
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Leg:
    """One straight piece of a track: position ``(x0 + vx t, y0 + vy t)`` from step ``start``
    until the next leg's start (``x0, y0`` referred to ``t = 0``)."""

    start: float
    x0: float
    y0: float
    vx: float
    vy: float


def manoeuvre_legs(
    x: float,
    y: float,
    heading_deg: float,
    speed: float,
    spawn: float,
    manoeuvre_step: float,
    turn_deg: float,
    speed_factor: float,
    config: ManoeuvreConfig,
) -> list[Leg]:
    """Return the legs of one intruder seen at ``(x, y)`` at its ``spawn`` step: straight until
    ``manoeuvre_step``, then one leg per step of the manoeuvre, then straight on its new heading
    and speed. No manoeuvre (``turn_deg == 0`` and ``speed_factor == 1``): one leg."""
    x0, y0, vx, vy = (float(v) for v in geometry.straight_track(x, y, heading_deg, speed, spawn))
    legs = [Leg(-math.inf, x0, y0, vx, vy)]
    dv = speed * (speed_factor - 1.0)
    if turn_deg != 0.0:
        n = math.ceil(abs(turn_deg) / config.turn_deg_per_step - 1e-9)
    elif dv != 0.0:
        n = math.ceil(abs(dv) / config.acceleration_px_per_step2 - 1e-9)
    else:
        return legs
    if manoeuvre_step < spawn:
        raise ValueError(f"manoeuvre step {manoeuvre_step} precedes the spawn step {spawn}")
    px, py = x0 + vx * manoeuvre_step, y0 + vy * manoeuvre_step
    for k in range(n + 1):
        frac = 1.0 if k == n else (k + 0.5) / n
        lvx, lvy = geometry.heading_vector(heading_deg + turn_deg * frac)
        v = speed + dv * frac
        lvx, lvy = float(lvx) * v, float(lvy) * v
        t = manoeuvre_step + k
        legs.append(Leg(t, px - lvx * t, py - lvy * t, lvx, lvy))
        px, py = px + lvx, py + lvy
    return legs


@dataclass(frozen=True)
class TrafficTracks:
    """Every intruder's piecewise-straight track in one scenario, with its canvas window."""

    legs: tuple[tuple[Leg, ...], ...]
    spawn: NDArray[np.float64]
    exit: NDArray[np.float64]
    """The step at which each intruder leaves the canvas (it is gone afterwards)."""

    @property
    def n_intruders(self) -> int:
        """Return the number of intruders."""
        return len(self.legs)

    @functools.cached_property
    def _starts(self) -> tuple[tuple[float, ...], ...]:
        """Each intruder's leg start steps, increasing (the first is ``-inf``)."""
        return tuple(tuple(leg.start for leg in legs) for legs in self.legs)

    def _leg_at(self, i: int, t: float) -> Leg:
        """Return the leg intruder ``i`` flies at step ``t``: the last that starts by then."""
        return self.legs[i][bisect.bisect_right(self._starts[i], t) - 1]

    def positions(self, t: float) -> tuple[list[float], list[float], list[bool]]:
        """Return the intruders' positions at step ``t`` and whether each is on the canvas."""
        xs, ys = [], []
        for i in range(self.n_intruders):
            leg = self._leg_at(i, t)
            xs.append(leg.x0 + leg.vx * t)
            ys.append(leg.y0 + leg.vy * t)
        active = [bool(s <= t <= g) for s, g in zip(self.spawn, self.exit, strict=True)]
        return xs, ys, active

    def positions_at(self, times: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
        """Return each intruder's ``(x, y)`` at each of ``times`` and whether it is on the
        canvas: three ``(len(times), n_intruders)`` arrays, as
        :func:`cdr.sim.env.intruder_tracks` gives for straight traffic."""
        rows = [self.positions(float(t)) for t in np.asarray(times, dtype=np.float64)]
        x, y, active = (np.array([r[k] for r in rows]) for k in range(3))
        shape = (len(rows), self.n_intruders)
        return x.reshape(shape), y.reshape(shape), active.reshape(shape).astype(bool)

    def velocities(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the intruders' velocities (px/step) at step ``t`` (the leg that starts at a
        bend counts from it)."""
        legs = [self._leg_at(i, t) for i in range(self.n_intruders)]
        return np.array([leg.vx for leg in legs]), np.array([leg.vy for leg in legs])

    def segments(
        self, i: int, t0: float, x: float, y: float, vx: float, vy: float, horizon: float
    ) -> list[tuple[float, float, float, float, float, float]]:
        """Return intruder ``i``'s motion relative to an ownship at ``(x, y)`` at step ``t0``
        flying ``(vx, vy)`` for ``horizon`` steps: one ``(dx, dy, dvx, dvy, lo, hi)`` per leg
        it flies then, the separation being ``(dx, dy) + (dvx, dvy) tau`` for ``tau`` in
        ``[lo, hi]`` (steps since ``t0``), empty when it is off the canvas all that time."""
        lo_all = max(float(self.spawn[i]) - t0, 0.0)
        hi_all = min(float(self.exit[i]) - t0, horizon)
        out = []
        legs = self.legs[i]
        for k, leg in enumerate(legs):
            end = legs[k + 1].start if k + 1 < len(legs) else math.inf
            lo, hi = max(leg.start - t0, lo_all), min(end - t0, hi_all)
            if hi < lo or (hi == lo and out):
                continue
            out.append(
                (
                    leg.x0 + leg.vx * t0 - x,
                    leg.y0 + leg.vy * t0 - y,
                    leg.vx - vx,
                    leg.vy - vy,
                    lo,
                    hi,
                )
            )
        return out


def _exit_step(legs: list[Leg], spawn: float, world: WorldConfig) -> float:
    """Return the first step after ``spawn`` at which a piecewise track leaves the canvas."""
    for k, leg in enumerate(legs):
        start = max(leg.start, spawn)
        end = legs[k + 1].start if k + 1 < len(legs) else math.inf
        if end < start:
            continue
        x, y = leg.x0 + leg.vx * start, leg.y0 + leg.vy * start
        transit = float(geometry.time_to_exit_box(x, y, leg.vx, leg.vy, world.width, world.height))
        if start + transit <= end:
            return start + transit
    return math.inf


def traffic_tracks(
    s: Scenario, fields: TrafficFields | None, config: TrafficConfig, world: WorldConfig
) -> TrafficTracks:
    """Return the tracks of scenario ``s`` under its kind's ``fields`` (None: straight).

    A straight intruder's window is :func:`cdr.sim.scenarios.intruder_exit_step`'s, bit for bit.
    """
    straight_exit = intruder_exit_step(s, world).astype(np.float64)
    spawn = s.intruder_spawn.astype(np.float64)
    legs, exits = [], []
    for j in range(s.n_intruders):
        turn = 0.0 if fields is None else float(fields.turn_deg[j])
        factor = 1.0 if fields is None else float(fields.speed_factor[j])
        step = 0.0 if fields is None else float(fields.manoeuvre_step[j])
        track = manoeuvre_legs(
            float(s.intruder_x[j]),
            float(s.intruder_y[j]),
            float(s.intruder_heading_deg[j]),
            float(s.intruder_speed[j]),
            float(spawn[j]),
            step,
            turn,
            factor,
            config.manoeuvres,
        )
        legs.append(tuple(track))
        exits.append(straight_exit[j] if len(track) == 1 else _exit_step(track, spawn[j], world))
    return TrafficTracks(tuple(legs), spawn, np.array(exits, dtype=np.float64))


def nominal_first_los(
    s: Scenario, tracks: TrafficTracks, world: WorldConfig
) -> NDArray[np.float64]:
    """Return the step of each intruder's first loss of separation with the ownship flying its
    nominal route (straight to the target at its speed), ``inf`` if none: the exact first entry
    over every leg, within the time both fly."""
    own = geometry.heading_vector(s.own_heading_deg)
    ovx, ovy = float(own[0]) * s.own_speed, float(own[1]) * s.own_speed
    _, t_nom = nominal_flight(
        s.own_x, s.own_y, s.target_x, s.target_y, s.own_speed, world.target_radius_px
    )
    out = np.full(tracks.n_intruders, np.inf)
    for i in range(tracks.n_intruders):
        for dx, dy, dvx, dvy, lo, hi in tracks.segments(
            i, 0.0, s.own_x, s.own_y, ovx, ovy, float(t_nom)
        ):
            t = geometry.first_entry_on_interval(dx, dy, dvx, dvy, world.separation_px, lo, hi)
            if np.isfinite(t):
                out[i] = float(t)
                break
    return out


def nominal_los(
    given: Scenario | TrafficScenario, world: WorldConfig
) -> tuple[NDArray[np.float64], TrafficTracks | None]:
    """Return the step of each intruder's nominal loss of separation in a 2-D scenario (the
    ownship flying its nominal route; ``inf``: none), as :class:`cdr.sim.env.ConflictEnv`
    counts nominal conflicts, with the tracks it was found on: a traffic kind's scenario whose
    intruders manoeuvre on its manoeuvred tracks (:func:`traffic_tracks`), any other on the
    straight ones (``None``)."""
    if isinstance(given, TrafficScenario) and given.manoeuvres:
        tracks = traffic_tracks(given.horizontal, given.fields, given.config, world)
        return nominal_first_los(given.horizontal, tracks, world), tracks
    s = given.horizontal if isinstance(given, TrafficScenario) else given
    return nominal_encounters(one_scenario_set(s), world).t_los[0], None


# --------------------------------------------------------------------------------------------
# Observation noise
# --------------------------------------------------------------------------------------------


def observe(
    noise: NoiseConfig | None,
    noise_seed: int,
    decision: int,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    vx: NDArray[np.float64],
    vy: NDArray[np.float64],
) -> tuple[NDArray[np.float64], ...]:
    """Return the intruders' positions and velocities ``(x, y, vx, vy)`` as the ownship sees
    them at ``decision`` of the scenario with ``noise_seed`` (the true ones without noise).

    The draw is ``default_rng([noise_seed, decision])``: five normals per intruder (x, y, track,
    speed, in that order), whatever their values, so the stream does not depend on the state.
    """
    x, y, vx, vy = (np.asarray(a, dtype=np.float64) for a in (x, y, vx, vy))
    if noise is None:
        return x, y, vx, vy
    z = np.random.default_rng([noise_seed, decision]).standard_normal((x.shape[0], 4))
    speed = np.hypot(vx, vy) * np.maximum(1.0 + noise.speed_sigma_frac * z[:, 3], 0.0)
    track = np.arctan2(vy, vx) + math.radians(noise.track_sigma_deg) * z[:, 2]
    return (
        x + noise.position_sigma_px * z[:, 0],
        y + noise.position_sigma_px * z[:, 1],
        speed * np.cos(track),
        speed * np.sin(track),
    )


# --------------------------------------------------------------------------------------------
# Cooperative intruders
# --------------------------------------------------------------------------------------------


#: Steps after its spawn at which an intruder whose straight track never leaves the canvas has
#: its route's end: a point far along that track, so that "direct" keeps its heading.
_ROUTE_END_FAR_STEPS = 1e6


class CooperativeTraffic:
    """The intruders of one scenario of the kind ``cooperative``, resolving as they fly (the
    module docstring, "Cooperative intruders").

    :attr:`tracks` starts as the straight tracks; :meth:`decide`, called at each of the
    ownship's decisions, lets every intruder on the canvas choose its heading and returns the
    tracks with a new leg from then for each intruder that turned. ``turn_deg`` is the heading
    actions' turn (the environment's ``TURN_DEG``, which this module, below it, cannot import).
    """

    def __init__(
        self, s: Scenario, config: TrafficConfig, world: WorldConfig, turn_deg: float
    ) -> None:
        if config.cooperative is None:
            raise ValueError(
                f"traffic kind {config.kind!r} does not resolve: CooperativeTraffic flies the "
                "kind 'cooperative'"
            )
        self._rule = config.cooperative
        self._world = world
        self._turn_deg = float(turn_deg)
        self.tracks = traffic_tracks(s, None, config, world)
        self._legs = [list(legs) for legs in self.tracks.legs]
        self._exit = self.tracks.exit.copy()
        self._speed = [float(v) for v in s.intruder_speed]
        #: Each intruder's route target: where its straight track leaves the canvas.
        self.route_end = [
            (leg.x0 + leg.vx * gone, leg.y0 + leg.vy * gone)
            for (leg,), gone in zip(
                self._legs,
                np.where(
                    np.isfinite(self._exit), self._exit, self.tracks.spawn + _ROUTE_END_FAR_STEPS
                ).tolist(),
                strict=True,
            )
        ]
        #: The heading changes the intruders have made in the episode so far.
        self.heading_changes = 0

    def decide(
        self, t: float, own_x: float, own_y: float, own_vx: float, own_vy: float
    ) -> TrafficTracks:
        """Let every intruder on the canvas at step ``t`` choose its heading, the ownship at
        ``(own_x, own_y)`` flying ``(own_vx, own_vy)``; return the tracks from then."""
        xs, ys, active = self.tracks.positions(t)
        vxs, vys = self.tracks.velocities(t)
        # Everyone's picture: index 0 the ownship, 1 + j intruder j.
        x = np.array([own_x, *xs])
        y = np.array([own_y, *ys])
        vx = np.concatenate([[own_vx], vxs])
        vy = np.concatenate([[own_vy], vys])
        seen = np.array([True, *active])
        w, rule, turn = self._world, self._rule, self._turn_deg
        turned = []
        for j in (j for j, on in enumerate(active) if on):
            others = seen.copy()
            others[1 + j] = False
            heading = math.degrees(math.atan2(vys[j], vxs[j]))
            ex, ey = self.route_end[j]
            bearing = math.degrees(math.atan2(ey - ys[j], ex - xs[j]))
            choice = mvp.choose_heading(
                xs[j],
                ys[j],
                heading,
                self._speed[j],
                bearing,
                x[others],
                y[others],
                vx[others],
                vy[others],
                w.separation_px,
                w.lookahead_steps,
                turn,
                rule.margin_factor,
                rule.turn_in_conflict,
                rule.erratum,
            )
            new = mvp.choice_headings(heading, bearing, turn)[choice]
            # A change below geometry's tolerance makes no new leg: DIRECT on the route itself.
            if geometry.heading_changed(math.radians(new - heading)):
                turned.append((j, new))
        for j, new in turned:
            hx, hy = geometry.heading_vector(new)
            nvx, nvy = float(hx) * self._speed[j], float(hy) * self._speed[j]
            self._legs[j].append(Leg(t, xs[j] - nvx * t, ys[j] - nvy * t, nvx, nvy))
            self._exit[j] = _exit_step(self._legs[j], float(self.tracks.spawn[j]), w)
        if turned:
            self.heading_changes += len(turned)
            self.tracks = TrafficTracks(
                tuple(tuple(legs) for legs in self._legs), self.tracks.spawn, self._exit.copy()
            )
        return self.tracks


# --------------------------------------------------------------------------------------------
# Sets: generator and Parquet storage
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrafficFields:
    """One scenario's fields of its traffic kind (per intruder, and its noise seed)."""

    manoeuvre_step: NDArray[np.float64]
    turn_deg: NDArray[np.float64]
    speed_factor: NDArray[np.float64]
    noise_seed: int


@dataclass(frozen=True)
class TrafficSet:
    """A batch of scenarios of one traffic kind: a 2-D set, its kind's fields (``N x M``, the
    noise seeds ``N``) and the kind's parameters."""

    horizontal: ScenarioSet
    config: TrafficConfig
    intruder_manoeuvre_step: NDArray[np.float64]
    intruder_turn_deg: NDArray[np.float64]
    intruder_speed_factor: NDArray[np.float64]
    noise_seed: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.horizontal)

    @property
    def n_intruders(self) -> int:
        """Return the number of intruders per scenario."""
        return self.horizontal.n_intruders

    def head(self, n: int) -> TrafficSet:
        """Return the first ``n`` scenarios as a new set."""
        return TrafficSet(
            self.horizontal.head(n), self.config, *(getattr(self, k)[:n] for k in _FIELD_ARRAYS)
        )

    def __getitem__(self, i: int) -> TrafficScenario:
        fields = TrafficFields(
            self.intruder_manoeuvre_step[i].copy(),
            self.intruder_turn_deg[i].copy(),
            self.intruder_speed_factor[i].copy(),
            int(self.noise_seed[i]),
        )
        return TrafficScenario(self.horizontal[i], fields, self.config)


@dataclass(frozen=True)
class TrafficScenario:
    """One episode's initial conditions in a traffic kind: the 2-D scenario, its kind's fields
    and the kind's parameters (as the set stores them)."""

    horizontal: Scenario
    fields: TrafficFields
    config: TrafficConfig

    @property
    def n_intruders(self) -> int:
        """Return the number of intruders."""
        return self.horizontal.n_intruders

    @property
    def manoeuvres(self) -> bool:
        """Return whether any intruder manoeuvres (else every track is straight)."""
        f = self.fields
        return bool((f.turn_deg != 0).any() or (f.speed_factor != 1).any())


_FIELD_ARRAYS = (
    "intruder_manoeuvre_step",
    "intruder_turn_deg",
    "intruder_speed_factor",
    "noise_seed",
)


_LIST_COLUMNS = ("intruder_manoeuvre_step", "intruder_turn_deg", "intruder_speed_factor")


def _manoeuvre_windows(s: ScenarioSet, world: WorldConfig) -> tuple[NDArray, NDArray]:
    """Return each intruder's window for a manoeuvre: from its spawn step to the first of its
    straight exit and the ownship's nominal arrival (its spawn step when that is empty)."""
    spawn = s.intruder_spawn.astype(np.float64)
    _, t_nom = nominal_flight(
        s.own_x, s.own_y, s.target_x, s.target_y, s.own_speed, world.target_radius_px
    )
    end = np.minimum(intruder_exit_step(s, world), t_nom[:, None])
    return spawn, np.maximum(end, spawn)


def traffic_set_path(out_dir: str | Path, kind: str, n_intruders: int) -> Path:
    """Return the path of ``kind``'s test set for ``n_intruders``:
    ``<out>/<kind>/test_<n>.parquet``."""
    return Path(out_dir) / kind / f"test_{n_intruders}.parquet"


def generate_traffic(
    n_scenarios: int,
    n_intruders: int,
    seed: int,
    traffic: TrafficConfig,
    config: ScenarioConfig | None = None,
    world: WorldConfig | None = None,
) -> TrafficSet:
    """Return ``n_scenarios`` scenarios of ``traffic.kind`` drawn reproducibly from ``seed``.

    The 2-D part is :func:`~cdr.sim.scenarios.generate_scenarios` of the same arguments, byte
    for byte; the kind's fields come from a stream of their own (the module docstring). Only
    ``manoeuvring`` draws manoeuvres; every kind draws its noise seeds.
    """
    world = world or WorldConfig()
    horizontal = generate_scenarios(n_scenarios, n_intruders, seed, config=config, world=world)
    return draw_traffic(horizontal, seed, traffic, world)


def draw_traffic(
    horizontal: ScenarioSet, seed: int, traffic: TrafficConfig, world: WorldConfig
) -> TrafficSet:
    """Return ``horizontal`` (a 2-D set drawn from ``seed``) with ``traffic.kind``'s fields,
    drawn from ``seed``'s stream of their own: what :func:`generate_traffic` gives for the
    same set, so a stored split (a training set) gets the fields its test-set siblings would."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, _TRAFFIC_STREAM]))
    n, m = len(horizontal), horizontal.n_intruders
    mc = traffic.manoeuvres
    manoeuvres = rng.random((n, m)) < mc.share
    turns = rng.random((n, m)) < mc.p_turn
    side = np.where(rng.random((n, m)) < 0.5, -1.0, 1.0)
    turn = side * rng.uniform(mc.turn_min_deg, mc.turn_max_deg, (n, m))
    change = side * rng.uniform(mc.speed_change_min_frac, mc.speed_change_max_frac, (n, m))
    lo, hi = _manoeuvre_windows(horizontal, world)
    step = np.floor(lo + rng.random((n, m)) * (hi - lo))
    noise_seed = rng.integers(0, 2**62, n, dtype=np.int64)
    if traffic.kind != "manoeuvring":
        manoeuvres = np.zeros((n, m), dtype=bool)
    return TrafficSet(
        horizontal=horizontal,
        config=traffic,
        intruder_manoeuvre_step=np.where(manoeuvres, step, 0.0),
        intruder_turn_deg=np.round(np.where(manoeuvres & turns, turn, 0.0), _DECIMALS),
        intruder_speed_factor=np.round(np.where(manoeuvres & ~turns, 1.0 + change, 1.0), _DECIMALS),
        noise_seed=noise_seed,
    )


def write_traffic_set(s: TrafficSet, path: str | Path, info: dict | None = None) -> Path:
    """Write ``s`` to a Parquet file atomically: the 2-D columns as
    :func:`~cdr.sim.scenarios.write_scenarios` writes them, the kind's beside them."""
    path = Path(path)
    m = s.n_intruders
    with atomic_path(path) as tmp:
        write_scenarios(s.horizontal, tmp, info={**(info or {}), "traffic": s.config.kind})
        table = append_columns(
            pq.read_table(tmp),
            {"noise_seed": (s.noise_seed, pa.int64())},
            {name: getattr(s, name) for name in _LIST_COLUMNS},
            m,
        )
        meta = dict(table.schema.metadata or {})
        meta[_META_TRAFFIC] = json.dumps(
            {"version": TRAFFIC_SCHEMA_VERSION, "config": s.config.stored()},
            sort_keys=True,
        ).encode()
        pq.write_table(table.replace_schema_metadata(meta), tmp, compression="zstd")
    return path


def generate_traffic_set(
    n_scenarios: int,
    n_intruders: int,
    seed: int,
    out: str | Path,
    traffic: TrafficConfig,
    config: ScenarioConfig,
    world: WorldConfig,
) -> tuple[Path, TrafficSet]:
    """Generate one traffic set, write it atomically to ``out``; return the path and the set."""
    s = generate_traffic(n_scenarios, n_intruders, seed, traffic, config, world)
    return write_traffic_set(s, out, info=set_info(seed, n_scenarios, config, world)), s


def has_traffic_kind(metadata: dict[bytes, bytes]) -> bool:
    """Return whether a Parquet schema's ``metadata`` is a traffic kind's set's."""
    return _META_TRAFFIC in metadata


def load_traffic_set(path: str | Path, world: WorldConfig | None = None) -> TrafficSet:
    """Return the validated traffic set stored at ``path``, with the kind it was drawn for.

    The 2-D part is validated as :func:`~cdr.sim.scenarios.load_scenarios` does. Refused, with
    :class:`~cdr.sim.scenarios.ScenarioFileError` naming the file and the problem: a file of
    the straight 2-D sets (no traffic metadata), another schema version, a kind's parameters
    this cdr cannot read, a missing, mistyped or ragged column, a value that is not finite, a
    speed factor that is not positive and a manoeuvre before its intruder's spawn step.
    """
    path = Path(path)
    horizontal = load_scenarios(path, world)
    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    if _META_TRAFFIC not in meta:
        raise ScenarioFileError(
            f"{path}: a scenario file without a traffic kind (no {_META_TRAFFIC.decode()} "
            "metadata): the traffic kinds' sets are written by cdr.sim.traffic, in "
            "data/scenarios_traffic/<kind>/ (the cooperative kind's in data/scenarios_cooperative/)"
        )
    stored = json.loads(meta[_META_TRAFFIC])
    if stored.get("version") != TRAFFIC_SCHEMA_VERSION:
        raise ScenarioFileError(
            f"{path}: traffic schema version {stored.get('version')}, this cdr reads version "
            f"{TRAFFIC_SCHEMA_VERSION}"
        )
    try:
        config = TrafficConfig.model_validate(stored.get("config"))
    except ValueError as err:
        raise ScenarioFileError(f"{path}: unreadable traffic parameters ({err})") from None
    arrays = read_columns(
        table, path, {"noise_seed": pa.int64()}, _LIST_COLUMNS, horizontal.n_intruders
    )
    if (arrays["intruder_speed_factor"] <= 0).any():
        row = int(np.argwhere(arrays["intruder_speed_factor"] <= 0)[0][0])
        raise ScenarioFileError(f"{path}: intruder_speed_factor is not positive in scenario {row}")
    moves = (arrays["intruder_turn_deg"] != 0) | (arrays["intruder_speed_factor"] != 1)
    early = moves & (arrays["intruder_manoeuvre_step"] < horizontal.intruder_spawn)
    if early.any():
        row, j = (int(v) for v in np.argwhere(early)[0])
        raise ScenarioFileError(
            f"{path}: intruder {j} of scenario {row} manoeuvres at step "
            f"{arrays['intruder_manoeuvre_step'][row, j]:g}, before its spawn step "
            f"{horizontal.intruder_spawn[row, j]}"
        )
    return TrafficSet(horizontal, config, **arrays)


__all__ = [
    "CooperativeTraffic",
    "Leg",
    "TrafficFields",
    "TrafficScenario",
    "TrafficSet",
    "TrafficTracks",
    "draw_traffic",
    "generate_traffic",
    "generate_traffic_set",
    "has_traffic_kind",
    "load_traffic_set",
    "manoeuvre_legs",
    "nominal_first_los",
    "observe",
    "traffic_set_path",
    "traffic_tracks",
    "write_traffic_set",
]
