"""The conflict-resolution environment of the paper (section 3.2.1), as a Gymnasium ``Env``."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from enum import IntEnum
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from cdr.common.config import (
    OBSERVATION_MODES,
    EnvConfig,
    ObservationConfig,
    ObservationMode,
    ScenarioConfig,
    VerticalConfig,
    VerticalScenarioConfig,
    WorldConfig,
    validate,
)
from cdr.sim import geometry
from cdr.sim.env.observations import (
    EgoImageObservation,
    EgoImageObservation3D,
    EgoPositionObservation,
    ImageObservation,
    ImageObservation3D,
    Motion,
    PositionObservation,
    PositionObservation3D,
    SsdObservation,
    SsdObservation3D,
    SsdSetObservation,
)
from cdr.sim.env.rendering import render_frame
from cdr.sim.env.vertical_motion import VerticalMotion
from cdr.sim.scenarios import (
    Scenario,
    ScenarioSet,
    generate_scenarios,
    intruder_exit_step,
    nominal_flight,
    one_scenario_set,
)
from cdr.sim.scenarios_3d import (
    Scenario3D,
    ScenarioSet3D,
    generate_scenarios_3d,
    nominal_conflicts_3d,
)
from cdr.sim.traffic import (
    CooperativeTraffic,
    TrafficScenario,
    TrafficSet,
    nominal_los,
    observe,
)

#: Heading change of the turn actions, degrees (the paper's +-30 degrees).
TURN_DEG = 30.0
_TURN_RAD = math.radians(TURN_DEG)
_TWO_PI = 2.0 * math.pi
REWARD_TERMS = (
    "proximity",
    "collision",
    "out_of_bounds",
    "target",
    "time",
    "progress",
    "los",
)
#: Scenarios drawn per batch when the environment generates its own traffic.
_GENERATED_POOL = 256


class Action(IntEnum):
    """The paper's four heading actions and two speed actions, applied at the start of a decision.

    Headings in the mathematical convention of :mod:`cdr.common.config`: counter-clockwise positive.
    ``SLOWER`` and ``FASTER`` exist only with ``env.actions = "heading_speed"``.
    """

    KEEP = 0
    """Keep the current heading."""
    LEFT = 1
    """Turn left: heading + :data:`TURN_DEG` (counter-clockwise)."""
    RIGHT = 2
    """Turn right: heading - :data:`TURN_DEG` (clockwise)."""
    DIRECT = 3
    """Head straight for the target."""
    SLOWER = 4
    """Slow down by ``speed.step_px_per_step``, not below ``speed.min_px_per_step``."""
    FASTER = 5
    """Speed up by ``speed.step_px_per_step``, not above ``speed.max_px_per_step``."""
    CLIMB = 6
    """Climb to the next flight level above the commanded one (3-D world only)."""
    DESCEND = 7
    """Descend to the next flight level below the commanded one (3-D world only)."""


_HEADING_ACTIONS = (Action.KEEP, Action.LEFT, Action.RIGHT, Action.DIRECT)
#: The actions of each ``env.actions`` set, in the order of the action space's indices.
ACTIONS_OF: dict[str, tuple[Action, ...]] = {
    "heading": _HEADING_ACTIONS,
    "heading_speed": (*_HEADING_ACTIONS, Action.SLOWER, Action.FASTER),
    "heading_altitude": (*_HEADING_ACTIONS, Action.CLIMB, Action.DESCEND),
    "heading_speed_altitude": tuple(Action),
}
#: Number of actions of each ``env.actions`` set.
ACTION_SETS = {name: len(actions) for name, actions in ACTIONS_OF.items()}


def action_index(action_set: str, action: Action) -> int:
    """Return the action space's index of ``action`` in ``action_set`` (a geometric policy
    answers with an :class:`Action`; in the heading sets the index is its value)."""
    try:
        return ACTIONS_OF[action_set].index(action)
    except ValueError:
        raise ValueError(f"action {action.name} is not in the {action_set!r} action set") from None


#: The observation modes of the 3-D world: every mode, each with its altitude (docs/vertical.md),
#: but ``ssd_set`` (the ceiling's, 2-D only).
OBSERVATIONS_3D: tuple[ObservationMode, ...] = tuple(m for m in OBSERVATION_MODES if m != "ssd_set")
#: Speed changes smaller than this (px/step) are not counted: a clipped action changes nothing.
_SPEED_TOL = 1e-9


_Segment = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class _DecisionEvents:
    """What happens during one decision: when it ends and why, and each intruder's window."""

    t_end: float
    """Steps flown: the decision's length, or the time of the event that ended the episode."""
    collided: bool
    reached: bool
    left: bool
    segments: list[list[_Segment]]
    """Per intruder its pieces ``(dx, dy, dvx, dvy, lo, hi)``: its relative track over the
    part ``[lo, hi]`` of the decision when it is on the canvas, one piece per straight leg it
    flies (one for straight traffic); none when it is off the canvas."""


class RewardTerms(dict):
    """One decision's reward terms (``info["reward_terms"]``), a plain ``dict`` of floats.

    A fresh one is made every step and never changed afterwards, so ``copy.deepcopy`` returns
    it as it is: SB3's ``DummyVecEnv`` deep-copies every info of every step, and copying the
    terms one by one cost more than the rest of the info handling of a training step.
    """

    __slots__ = ()

    def __deepcopy__(self, memo: dict) -> RewardTerms:
        return self


@dataclass
class EpisodeAccounting:
    """What one episode did, in the study's terms (definitions in the README, "Metrics")."""

    success: bool
    collision: bool
    out_of_bounds: bool
    timeout: bool
    n_intruders: int
    nominal_conflicts: int
    resolved_conflicts: int
    los_events: int
    los_intruders: int
    induced_los_intruders: int
    min_separation: float
    decisions: int
    flight_time: float
    nominal_flight_time: float
    path_length: float
    nominal_path_length: float
    extra_time_pct: float
    extra_path_pct: float
    heading_changes: int
    speed_changes: int
    episode_return: float
    reward_proximity: float
    reward_collision: float
    reward_out_of_bounds: float
    reward_target: float
    reward_time: float
    reward_progress: float
    reward_los: float

    def to_dict(self) -> dict[str, Any]:
        """Return the accounting as a flat dict of plain Python scalars."""
        return asdict(self)


@dataclass
class EpisodeAccounting3D(EpisodeAccounting):
    """A 3-D episode's accounting: the 2-D one and what the vertical adds (docs/vertical.md).
    ``success`` needs the target reached at the cruise level."""

    vertical_changes: int
    """CLIMB and DESCEND commands that changed the commanded flight level."""
    altitude_deviation_ft: float
    """The ownship's distance from its cruise level at the episode's end."""
    reached_off_level: bool
    """The target was reached away from the cruise level (or still climbing): not a success."""


@dataclass(frozen=True)
class Traffic:
    """The traffic picture at the current decision, for geometric policies such as MVP: the
    true one, or in a noisy traffic kind (:mod:`cdr.sim.traffic`) what the ownship sees."""

    own_x: float
    own_y: float
    own_heading_deg: float
    own_speed: float
    target_x: float
    target_y: float
    intruder_x: np.ndarray
    intruder_y: np.ndarray
    intruder_vx: np.ndarray
    intruder_vy: np.ndarray
    intruder_active: np.ndarray
    own_altitude_ft: float | None = None
    """3-D world only (None in 2-D), as the four fields below: feet, feet per step."""
    own_vertical_speed: float | None = None
    own_level_ft: float | None = None
    """The commanded flight level."""
    own_cruise_ft: float | None = None
    """The cruise level, where the target is."""
    intruder_altitude_ft: np.ndarray | None = None
    intruder_vertical_speed: np.ndarray | None = None
    intruder_level_ft: np.ndarray | None = None
    """The level each intruder is cleared to (its altitude when level): what a ground system
    knows; the state-based MVP ignores it, the planner predicts the level-offs with it."""


class ConflictEnv(gym.Env):
    """Steer the ownship to its target while keeping separation from 1 to N intruders.

    ## Description

    The paper's 2-D airspace: an 800 x 600 px canvas (world frame, y up) with the ownship, its
    target and ``n_intruders`` intruders that appear at their spawn step and fly straight at
    constant speed until they leave the canvas. Motion is integrated exactly: within a decision
    every aircraft flies a straight segment, so losses of separation, collisions, reaching the
    target and leaving the canvas are detected at the exact time they happen between decisions
    (closest point of approach over the segment), not only at sampled instants.

    ## Action Space

    ``Discrete(4)``, the paper's heading actions (:class:`Action`), applied at the start of a
    decision:

    | Num | :class:`Action` | Heading after the action                |
    |-----|-----------------|-----------------------------------------|
    | 0   | ``KEEP``        | the current heading                     |
    | 1   | ``LEFT``        | +30 degrees (counter-clockwise)         |
    | 2   | ``RIGHT``       | -30 degrees (clockwise)                 |
    | 3   | ``DIRECT``      | the bearing from the ownship to target  |

    ``config.actions = "heading_speed"`` (not the paper's): ``Discrete(6)``, the four above and

    | Num | :class:`Action` | Speed after the action                                    |
    |-----|-----------------|-----------------------------------------------------------|
    | 4   | ``SLOWER``      | speed - ``speed.step_px_per_step`` (0.5), at least        |
    |     |                 | ``speed.min_px_per_step`` (1.5 px/step)                   |
    | 5   | ``FASTER``      | speed + ``speed.step_px_per_step``, at most               |
    |     |                 | ``speed.max_px_per_step`` (3.5 px/step)                   |

    A speed action keeps the heading; a heading action keeps the speed.

    A decision lasts ``world.steps_per_action`` simulation steps (default 8): at the default
    speed a nominal flight takes 12-22 decisions, so the target's reward lies inside the
    ~20-decision horizon of the paper's discount (0.95^20 = 0.36).

    ## Observation Space

    ``observation="image"`` (the paper's CNN state): ``Box(0, 255, (n_frames, H, W), uint8)``,
    the current frame and the three before it, drawn directly at ``H x W`` (default 84 x 84):

    | Element  | Grey level (default) | Shape                       |
    |----------|----------------------|-----------------------------|
    | ownship  | 255                  | 3 x 3 px square, drawn last |
    | intruder | 170                  | 3 x 3 px square             |
    | target   | 85                   | 3 x 3 px square             |

    ``observation="positions"`` (the paper's baseline state):
    ``Box(-1, 1, (n_frames * (4 + 3 * max_intruders),), float32)``, per frame

    | Index          | Observation                                    |
    |----------------|------------------------------------------------|
    | 0, 1           | ownship x, y                                   |
    | 2, 3           | target x, y (a documented deviation: the paper |
    |                | lists only aircraft, but an agent cannot find a|
    |                | target it is not shown)                        |
    | 4 + 3i, 5 + 3i | intruder i x, y (0 when absent)                |
    | 6 + 3i         | intruder i present (1) or absent (0)           |

    with positions scaled to [-1, 1]. At reset the first frame is repeated to fill the stack.
    With ``config.observation.positions_frame = "relative"`` (not the paper's) the target's and
    intruders' entries are offsets from the ownship instead, scaled by the canvas size.

    Three ego-centric modes (not the paper's; the paper's future work, issue 11) use the
    ownship's frame, forward along its heading and left 90 degrees counter-clockwise of it
    (:mod:`cdr.sim.env.observations`), so an encounter looks the same wherever and in whatever
    direction it happens:

    | Mode              | Space                                   | Shows                        |
    |-------------------|-----------------------------------------|------------------------------|
    | ``ego_image``     | ``Box(0, 255, (n_frames, H, W), uint8)``| the ``image`` frames, ownship|
    |                   |                                         | at the centre heading up, at |
    |                   |                                         | min(H, W) / (2 x             |
    |                   |                                         | ``ego_view_radius_px`` = 400)|
    |                   |                                         | px per canvas px; off the    |
    |                   |                                         | canvas grey 40               |
    |                   |                                         | (``edge_intensity``); a      |
    |                   |                                         | target out of view on the    |
    |                   |                                         | border                       |
    | ``ssd``           | ``Box(0, 255, (n_frames, S, S), uint8)``| the solution space diagram:  |
    |                   | (S = ``ssd_size_px`` = 36)              | ownship velocities, forward  |
    |                   |                                         | up, over +-5 px/step         |
    |                   |                                         | (``max_speed_px_per_step``); |
    |                   |                                         | 170 where flying it loses    |
    |                   |                                         | separation within            |
    |                   |                                         | ``world.lookahead_steps``    |
    |                   |                                         | (:mod:`cdr.sim.env.ssd`), the|
    |                   |                                         | current velocity 255, the    |
    |                   |                                         | one towards the target 85    |
    | ``ego_positions`` | ``Box(-1, 1, (3 + 8 max_intruders,),    | bluesky-gym HorizontalCR's   |
    |                   | float32)``, one frame                   | state: target distance, cos, |
    |                   |                                         | sin of its bearing; per      |
    |                   |                                         | intruder, nearest first:     |
    |                   |                                         | present, forward, left,      |
    |                   |                                         | distance, cos, sin of the    |
    |                   |                                         | bearing, relative velocity   |
    |                   |                                         | (forward, left); lengths /   |
    |                   |                                         | canvas diagonal, velocities  |
    |                   |                                         | / (2 x 5 px/step)            |

    ``image``, ``ego_image`` and ``ssd`` are frame stacks for the CNN
    (:func:`cdr.sim.env.observations.is_image_observation`); ``positions`` and ``ego_positions``
    are vectors for the MLP. ``ssd_set`` (the ceiling's ``attention`` option, 2-D only) is the
    ``ssd`` frames divided by 255 and then the ``ego_positions`` vector, in one flat ``float32``
    Box (:class:`cdr.sim.env.observations.SsdSetSpace`, which names its layout), for the CNN
    with a set encoder beside it (:class:`cdr.agents.networks.SsdSetExtractor`).

    ## Rewards

    Per decision, each term reported in ``info["reward_terms"]``; the values in brackets are
    the defaults of :class:`cdr.common.config.RewardConfig`, which are ``params.yaml``'s:

    | Term            | Value                                                            |
    |-----------------|------------------------------------------------------------------|
    | `proximity`     | `reward.proximity_weight` (3) times the sum over intruders with  |
    |                 | d <= d_critical of -(d_critical - d) / d_critical (the paper's   |
    |                 | r(a)); d is the smallest separation during the decision (exact,  |
    |                 | so a pass between two decisions is seen), or with                |
    |                 | `reward.proximity_distance="end"` the separation at its end      |
    | `collision`     | `reward.collision` (-10) when d < collision radius; ends episode |
    | `out_of_bounds` | `reward.out_of_bounds` (-5) on leaving the canvas; ends episode  |
    | `target`        | `reward.target` (+10) on reaching the target; ends episode       |
    | `time`          | -`reward.time_penalty` (0.1) per decision past the nominal count |
    | `progress`      | not in the paper, on by default: `reward.progress_weight` (0.5)  |
    |                 | times the decrease of the distance to the target during the      |
    |                 | decision, in decisions' worth of flight (potential-based shaping:|
    |                 | over an episode it sums to the net progress, whatever the path)  |
    | `los`           | not in the paper, on by default: `reward.loss_of_separation` (-5)|
    |                 | for each loss of separation (d < R) that starts in the decision: |
    |                 | a step at R, which the metrics have and the proximity term lacks |

    ``progress_weight = 0`` and ``loss_of_separation = 0`` give the paper's reward.

    ## Starting State

    A scenario (:class:`cdr.sim.scenarios.Scenario`): passed as ``reset(options={"scenario": s})``
    to replay it exactly; otherwise drawn uniformly from ``scenarios`` (a stored set) or, without
    one, from the generator seeded by the environment's own ``np_random``.
    ``step()``, ``traffic()`` and ``render()`` before the first ``reset()`` raise
    :class:`gymnasium.error.ResetNeeded`.

    ## Episode End

    Terminated on collision, leaving the canvas, or reaching the target (within
    ``target_radius_px``); truncated after ``max_episode_factor`` times the nominal number of
    decisions. At the end, ``info["episode_metrics"]`` holds the :class:`EpisodeAccounting`.

    ## The third dimension (issue 24; docs/vertical.md)

    With ``config.vertical`` (:class:`cdr.common.config.VerticalConfig`) every aircraft has an
    altitude (feet; 2.5 s per step) and the scenarios are 3-D
    (:class:`cdr.sim.scenarios_3d.Scenario3D`): the ownship starts level at its cruise level,
    intruders fly level or climb and descend through it to a flight level.

    | What               | In 3-D                                                        |
    |--------------------|---------------------------------------------------------------|
    | loss of separation | both minima broken: d < R and ``|dz| < vertical_separation_ft``|
    |                    | (1,000 ft), exact over each decision with the level-offs      |
    | collision          | d < collision radius and ``|dz| < vertical_collision_ft`` (300)|
    | `proximity`, `los` | count an intruder only while it is inside the vertical band   |
    | target             | reached horizontally; a **success** only at the cruise level  |
    |                    | (levelled off within ``cruise_tolerance_ft``); elsewhere the  |
    |                    | episode ends "reached off level", without the target reward   |
    | actions            | ``heading_altitude`` adds ``CLIMB`` and ``DESCEND`` (indices 4|
    |                    | and 5; ``heading_speed_altitude`` all eight): the next flight |
    |                    | level at ``climb_rate_fpm``, levelling off there; beyond      |
    |                    | ``altitude_band_ft`` of the cruise level the KEEP it becomes  |
    |                    | (:meth:`action_masks` says so). The 2-D sets fly too           |
    | observations       | ``image``: a second channel per frame, each marker's altitude |
    |                    | relative to the ownship; ``ssd``: three diagrams per frame,   |
    |                    | after DESCEND, KEEP and CLIMB; ``ego_positions``: the vertical|
    |                    | state; ``positions``: each frame ends with the ownship's      |
    |                    | deviation from cruise and each slot's relative altitude;      |
    |                    | ``ego_image``: a second channel per frame, as ``image``'s     |
    | accounting         | :class:`EpisodeAccounting3D`: vertical changes, the altitude  |
    |                    | deviation at the end, "reached off level"                     |

    ## Arguments

    ``n_intruders`` (1 to any; the positions modes up to ``observation.max_intruders``),
    ``observation`` (one of :data:`OBSERVATION_MODES`: ``"image"`` (default), ``"positions"``,
    ``"ego_image"``, ``"ssd"``, ``"ego_positions"``), ``config``
    (:class:`cdr.common.config.EnvConfig`
    or a dict of its sections), ``generator`` (:class:`cdr.common.config.ScenarioConfig` or dict),
    ``scenarios`` (a :class:`cdr.sim.scenarios.ScenarioSet`; in 3-D a
    :class:`cdr.sim.scenarios_3d.ScenarioSet3D`), ``render_mode`` (``"rgb_array"``),
    ``vertical_generator`` (the 3-D generator's :class:`cdr.common.config.VerticalScenarioConfig`
    or dict, for generated 3-D traffic).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        n_intruders: int = 1,
        observation: ObservationMode = "image",
        config: EnvConfig | dict | None = None,
        generator: ScenarioConfig | dict | None = None,
        scenarios: ScenarioSet | ScenarioSet3D | TrafficSet | None = None,
        render_mode: str | None = None,
        vertical_generator: VerticalScenarioConfig | dict | None = None,
    ) -> None:
        if isinstance(n_intruders, bool) or not isinstance(n_intruders, int | np.integer):
            raise TypeError(f"n_intruders must be an integer, got {n_intruders!r}")
        if n_intruders < 1:
            raise ValueError(f"n_intruders must be >= 1, got {n_intruders}")
        if observation not in OBSERVATION_MODES:
            raise ValueError(f"observation must be one of {OBSERVATION_MODES}, got {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.cfg: EnvConfig = (
            config if isinstance(config, EnvConfig) else validate(EnvConfig, config, "config")
        )
        self.generator_cfg: ScenarioConfig = (
            generator
            if isinstance(generator, ScenarioConfig)
            else validate(ScenarioConfig, generator, "generator")
        )
        if scenarios is not None and scenarios.n_intruders != n_intruders:
            raise ValueError(
                f"scenarios hold {scenarios.n_intruders} intruders, the environment has "
                f"n_intruders={n_intruders}"
            )
        self.vertical_generator_cfg: VerticalScenarioConfig = (
            vertical_generator
            if isinstance(vertical_generator, VerticalScenarioConfig)
            else validate(VerticalScenarioConfig, vertical_generator, "vertical_generator")
        )
        self._vertical = None if self.cfg.vertical is None else VerticalMotion(self.cfg.vertical)
        self._check_dimensions(observation, scenarios)
        self.n_intruders = int(n_intruders)
        self.observation_mode = observation
        self.render_mode = render_mode
        self.scenarios = scenarios
        w = self.cfg.world
        self._T = float(w.steps_per_action)
        self._r_sep, self._r_col = w.separation_px, w.collision_radius_px
        self._d_crit, self._r_tgt = w.d_critical_px, w.target_radius_px
        self._W, self._H = w.width, w.height
        self._obs = self._observation(self.n_intruders)
        self.observation_space = self._obs.space
        self._actions = ACTIONS_OF[self.cfg.actions]
        self.action_space = spaces.Discrete(len(self._actions))
        self._pool: ScenarioSet | ScenarioSet3D | None = None
        self._pool_next = 0
        self.scenario: Scenario | Scenario3D | TrafficScenario | None = None
        self._legs = None
        self._cooperative: CooperativeTraffic | None = None

    def _observation(self, n_intruders: int) -> Any:
        """Return the observation builder of this environment's mode for ``n_intruders``."""
        o, w, mode = self.cfg.observation, self.cfg.world, self.observation_mode
        if self._vertical is not None:
            return _observation_3d(mode, o, w, n_intruders, self.cfg.vertical)
        if mode == "image":
            return ImageObservation(o, w)
        if mode == "positions":
            return PositionObservation(o, w, n_intruders)
        if mode == "ego_image":
            return EgoImageObservation(o, w)
        if mode == "ssd":
            return SsdObservation(o, w)
        if mode == "ssd_set":
            return SsdSetObservation(o, w, n_intruders)
        return EgoPositionObservation(o, w, n_intruders)

    def use_scenarios(self, scenarios: ScenarioSet | ScenarioSet3D | TrafficSet) -> None:
        """Draw the episodes from ``scenarios`` from the next ``reset()`` on, whatever their
        intruder count (a curriculum over counts: :mod:`cdr.learn.curriculum`).

        Call it between episodes. Refused, with nothing changed, as :meth:`check_scenarios`
        refuses.
        """
        obs = self._observation_for(scenarios)
        self.n_intruders = int(scenarios.n_intruders)
        self.scenarios = scenarios
        self._obs = obs
        self._pool = None

    def check_scenarios(self, scenarios: ScenarioSet | ScenarioSet3D | TrafficSet) -> None:
        """Refuse, changing nothing, a set that :meth:`use_scenarios` could not fly: one of the
        other world's dimensions, one whose count the observation cannot show (the positions
        modes have ``observation.max_intruders`` slots), or one whose count would change the
        observation space (a network reads one shape; no mode's does today)."""
        self._observation_for(scenarios)

    def _observation_for(self, scenarios: ScenarioSet | ScenarioSet3D | TrafficSet) -> Any:
        """Return the observation that ``scenarios`` would be flown with (refused as
        :meth:`check_scenarios` says), changing nothing."""
        self._check_dimensions(self.observation_mode, scenarios)
        obs = self._observation(int(scenarios.n_intruders))
        if obs.space != self.observation_space:
            raise ValueError(
                f"scenarios of {scenarios.n_intruders} intruders change the "
                f"{self.observation_mode!r} observation's space ({self.observation_space} -> "
                f"{obs.space}); a run's network reads one shape"
            )
        return obs

    def _check_dimensions(
        self,
        observation: ObservationMode,
        scenarios: ScenarioSet | ScenarioSet3D | TrafficSet | None,
    ) -> None:
        """Refuse a scenario set, or an observation, of the other world's dimensions."""
        if self._vertical is None:
            if isinstance(scenarios, ScenarioSet3D):
                raise ValueError(
                    "scenarios are a 3-D set (ScenarioSet3D), but the world is 2-D: set "
                    "env.vertical, or pass the 2-D set (its .horizontal) knowingly"
                )
            return
        if observation not in OBSERVATIONS_3D:
            raise ValueError(
                f"the {observation!r} observation is 2-D only, but the world is 3-D "
                f"(env.vertical): use one of {OBSERVATIONS_3D}"
            )
        if scenarios is not None and not isinstance(scenarios, ScenarioSet3D):
            raise ValueError(
                "the world is 3-D (env.vertical), but scenarios are a 2-D set: load a 3-D set "
                "(cdr.sim.scenarios_3d.load_scenarios_3d, data/scenarios_3d/)"
            )

    # ----------------------------------------------------------------------------------------
    # Episode start
    # ----------------------------------------------------------------------------------------

    def _draw_scenario(self) -> Scenario | Scenario3D | TrafficScenario:
        if self.scenarios is not None:
            return self.scenarios[int(self.np_random.integers(len(self.scenarios)))]
        if self._pool is None or self._pool_next >= len(self._pool):
            seed = int(self.np_random.integers(2**62))
            if self._vertical is None:
                self._pool = generate_scenarios(
                    _GENERATED_POOL,
                    self.n_intruders,
                    seed=seed,
                    config=self.generator_cfg,
                    world=self.cfg.world,
                )
            else:
                self._pool = generate_scenarios_3d(
                    _GENERATED_POOL,
                    self.n_intruders,
                    seed=seed,
                    config=self.generator_cfg,
                    vertical_config=self.vertical_generator_cfg,
                    world=self.cfg.world,
                    vertical_world=self.cfg.vertical,
                )
            self._pool_next = 0
        self._pool_next += 1
        return self._pool[self._pool_next - 1]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            # A new seed restarts the generated traffic too, so reset(seed=s) replays exactly.
            self._pool = None
        given = (options or {}).get("scenario")
        kinds = (Scenario, TrafficScenario) if self._vertical is None else (Scenario3D,)
        if given is None:
            given = self._draw_scenario()
        elif not isinstance(given, kinds):
            names = " or ".join(f"{k.__module__}.{k.__name__}" for k in kinds)
            raise TypeError(f"options['scenario'] must be a {names}, got {type(given)}")
        s = given if isinstance(given, Scenario) else given.horizontal
        if s.n_intruders != self.n_intruders:
            raise ValueError(
                f"options['scenario'] has {s.n_intruders} intruders, the environment has "
                f"n_intruders={self.n_intruders}"
            )
        self.scenario = given
        self._horizontal = s
        world = self.cfg.world
        self._x, self._y = float(s.own_x), float(s.own_y)
        self._heading = math.radians(float(s.own_heading_deg))
        self._speed = float(s.own_speed)
        self._decision_px = self._speed * self._T  # distance flown per decision
        self._target = (float(s.target_x), float(s.target_y))
        ivx, ivy = geometry.heading_vector(s.intruder_heading_deg)
        self._ivx, self._ivy = ivx * s.intruder_speed, ivy * s.intruder_speed
        self._spawn = s.intruder_spawn.astype(np.float64)
        # Positions referred to t = 0, so that p_i(t) = p0_i + v_i t.
        self._ix0 = s.intruder_x - self._ivx * self._spawn
        self._iy0 = s.intruder_y - self._ivy * self._spawn
        self._exit = intruder_exit_step(s, world)
        # A traffic kind (cdr.sim.traffic): the tracks when an intruder manoeuvres (else the
        # straight ones below), and what the ownship sees of the intruders.
        kind = given if isinstance(given, TrafficScenario) else None
        self._legs = None
        self._noise = None if kind is None else kind.config.noise
        self._noise_seed = 0 if kind is None else kind.fields.noise_seed
        # Cooperative intruders decide at every decision; their nominal conflicts are the
        # straight tracks' (nominal_los finds no manoeuvre in their fields).
        self._cooperative = (
            None
            if kind is None or kind.config.cooperative is None
            else CooperativeTraffic(s, kind.config, world, TURN_DEG)
        )
        if self._vertical is None:
            t_los, self._legs = nominal_los(given, world)
            if self._cooperative is not None:
                self._legs = self._cooperative.tracks
            if self._legs is not None:
                self._exit = self._legs.exit
            self._nominal_conflict, self._nominal_t_los = np.isfinite(t_los), t_los
        else:
            self._vertical.reset(given, self._spawn)
            t_los = nominal_conflicts_3d(_as_set_3d(given), world, self.cfg.vertical)[0]
            self._nominal_conflict, self._nominal_t_los = np.isfinite(t_los), t_los
        self._nominal_path, self._nominal_time = nominal_flight(
            s.own_x, s.own_y, s.target_x, s.target_y, s.own_speed, world.target_radius_px
        )
        self._nominal_decisions = max(1, math.ceil(self._nominal_time / self._T))
        self._max_decisions = max(2, math.ceil(world.max_episode_factor * self._nominal_decisions))

        self._t = 0.0
        self._decisions = 0
        self._path = 0.0
        self._heading_changes = 0
        self._speed_changes = 0
        self._return = 0.0
        self._term_sums = dict.fromkeys(REWARD_TERMS, 0.0)
        # Per-intruder state as Python lists: with 1-8 intruders numpy's per-call overhead would
        # dominate the step; cdr.sim.geometry holds the vectorized forms these loops are tested on.
        self._tracks = list(
            zip(
                self._ix0.tolist(),
                self._iy0.tolist(),
                self._ivx.tolist(),
                self._ivy.tolist(),
                self._spawn.tolist(),
                self._exit.tolist(),
                strict=True,
            )
        )
        m = self.n_intruders
        self._in_los = [False] * m
        self._had_los = [False] * m
        self._los_events = 0
        self.trajectory: list[tuple[float, float, float]] = [(0.0, self._x, self._y)]
        #: The ownship's altitude at each point of ``trajectory`` (3-D world only, feet).
        self.altitudes: list[float] = [] if self._vertical is None else [self._vertical.z]

        ix, iy, active = self._intruders_at(0.0)
        seen = active if self._vertical is None else self._vertical.in_band(0.0) & active
        self._min_sep = [
            math.hypot(xi - self._x, yi - self._y) if on else math.inf
            for xi, yi, on in zip(ix, iy, seen, strict=True)
        ]
        self._seen = self._observed(ix, iy)
        sx, sy = self._seen[:2]
        obs = self._obs.reset((self._x, self._y), self._target, sx, sy, active, self._motion())
        return obs, {"nominal_conflicts": int(self._nominal_conflict.sum())}

    def _require_reset(self, method: str) -> None:
        if self.scenario is None:
            raise gym.error.ResetNeeded(
                f"ConflictEnv.{method}() called before reset(): call reset() to start an episode"
            )

    def traffic(self) -> Traffic:
        """Return the traffic picture at this decision (positions in px, velocities in px/step;
        in 3-D altitudes in feet, vertical speeds in feet per step): the true state, or in a
        noisy traffic kind what the ownship sees of the intruders
        (:func:`cdr.sim.traffic.observe`)."""
        self._require_reset("traffic")
        _, _, active = self._intruders_at(self._t)
        ix, iy, ivx, ivy = self._seen
        v = self._vertical
        vertical_state = (
            {}
            if v is None
            else {
                "own_altitude_ft": v.z,
                "own_vertical_speed": v.vz,
                "own_level_ft": v.level,
                "own_cruise_ft": v.cruise,
                "intruder_altitude_ft": v.intruder_altitudes(self._t),
                "intruder_vertical_speed": v.intruder_vertical_speeds(self._t),
                "intruder_level_ft": v.intruder_levels(self._t),
            }
        )
        return Traffic(
            own_x=self._x,
            own_y=self._y,
            own_heading_deg=math.degrees(self._heading) % 360.0,
            own_speed=self._speed,
            target_x=self._target[0],
            target_y=self._target[1],
            intruder_x=np.array(ix),
            intruder_y=np.array(iy),
            intruder_vx=np.array(ivx),
            intruder_vy=np.array(ivy),
            intruder_active=np.array(active, dtype=bool),
            **vertical_state,
        )

    def action_masks(self) -> np.ndarray:
        """Return which actions change something now: a CLIMB or DESCEND beyond the altitude
        bounds does not (it becomes KEEP). sb3-contrib's masking convention; in 2-D all True."""
        v = self._vertical
        return np.array(
            [
                v is None
                or a not in (Action.CLIMB, Action.DESCEND)
                or (self.scenario is not None and v.can_move(up=a == Action.CLIMB))
                for a in self._actions
            ],
            dtype=bool,
        )

    def _at_level(self) -> bool:
        """Return whether the ownship is at its cruise level (always, in the 2-D world)."""
        return self._vertical is None or self._vertical.at_cruise()

    def _motion(self) -> Motion:
        """Return the ownship's heading and speed and the intruders' velocities, for the obs;
        in 3-D also the vertical state relative to the ownship."""
        v = self._vertical
        if v is None:
            return Motion(self._heading, self._speed, self._seen[2], self._seen[3])
        return Motion(
            self._heading,
            self._speed,
            self._ivx,
            self._ivy,
            own_deviation_ft=v.z - v.cruise,
            own_vertical_speed=v.vz,
            intruder_dz_ft=v.intruder_altitudes(self._t) - v.z,
            intruder_dvz=v.intruder_vertical_speeds(self._t) - v.vz,
            vertical_options=v.option_tracks(self._t) if self.observation_mode == "ssd" else None,
        )

    def _intruders_at(self, t: float) -> tuple[list[float], list[float], list[bool]]:
        """Return the intruders' positions at step ``t`` and whether each is on the canvas."""
        if self._legs is not None:
            return self._legs.positions(t)
        ix = [x0 + vx * t for x0, _, vx, _, _, _ in self._tracks]
        iy = [y0 + vy * t for _, y0, _, vy, _, _ in self._tracks]
        active = [spawn <= t <= gone for _, _, _, _, spawn, gone in self._tracks]
        return ix, iy, active

    def _observed(self, ix: list[float], iy: list[float]) -> tuple[Any, Any, Any, Any]:
        """Return the intruders' positions and velocities as the ownship sees them now: the
        true ones (the same objects, in the straight and exactly seen world), or with the
        traffic kind's noise for this decision."""
        ivx, ivy = (self._ivx, self._ivy) if self._legs is None else self._legs.velocities(self._t)
        if self._noise is None:
            return ix, iy, ivx, ivy
        return observe(self._noise, self._noise_seed, self._decisions, ix, iy, ivx, ivy)

    # ----------------------------------------------------------------------------------------
    # Dynamics
    # ----------------------------------------------------------------------------------------

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._require_reset("step")
        if self._cooperative is not None:  # they see the ownship as it flew until now
            own_vx, own_vy = (
                self._speed * math.cos(self._heading),
                self._speed * math.sin(self._heading),
            )
            self._legs = self._cooperative.decide(self._t, self._x, self._y, own_vx, own_vy)
        vx, vy = self._apply_action(action)
        x, y = self._x, self._y
        events = self._decision_events(vx, vy)
        d_flown, new_los = self._separation_flown(events)
        self._advance(vx, vy, events.t_end)
        ix, iy, active = self._intruders_at(self._t)
        terms = self._reward_terms(events, d_flown, new_los, (x, y), ix, iy, active)
        self._seen = self._observed(ix, iy)
        reward = sum(terms.values())
        self._return += reward
        for k, v in terms.items():
            self._term_sums[k] += v
        terminated = events.collided or events.reached or events.left
        truncated = not terminated and self._decisions >= self._max_decisions
        sx, sy = self._seen[:2]
        obs = self._obs.step((self._x, self._y), self._target, sx, sy, active, self._motion())
        info: dict[str, Any] = {"reward_terms": terms}
        if terminated or truncated:
            metrics = self.accounting(events.reached, events.collided, events.left, truncated)
            info["episode_metrics"] = metrics.to_dict()
            info["min_separation_per_intruder"] = list(self._min_sep)
        return obs, reward, terminated, truncated, info

    def _apply_action(self, action: int) -> tuple[float, float]:
        """Return the ownship's velocity (px/step) after ``action``; count the changes it made."""
        index = int(action)
        if not 0 <= index < self.action_space.n:
            raise ValueError(
                f"action must be 0, 1, 2 or 3, got {action!r}"
                if self.action_space.n == 4
                else f"action must be 0 to {self.action_space.n - 1} ({self.cfg.actions} "
                f"actions), got {action!r}"
            )
        a = self._actions[index]
        old = self._heading
        if a >= Action.CLIMB:
            self._vertical.command(up=a == Action.CLIMB)
        elif a >= Action.SLOWER:
            sp = self.cfg.speed
            # Clamped towards the bounds, never across them the wrong way: an ownship that
            # starts outside them (a hand-built EnvConfig; Params refuses such scenarios)
            # is not sped up by SLOWER or slowed down by FASTER.
            if a == Action.FASTER:
                speed = max(self._speed, min(self._speed + sp.step_px_per_step, sp.max_px_per_step))
            else:
                speed = min(self._speed, max(self._speed - sp.step_px_per_step, sp.min_px_per_step))
            if abs(speed - self._speed) > _SPEED_TOL:
                self._speed_changes += 1
            self._speed = speed
        elif a == Action.LEFT:
            self._heading = old + _TURN_RAD
        elif a == Action.RIGHT:
            self._heading = old - _TURN_RAD
        elif a == Action.DIRECT:
            self._heading = math.atan2(self._target[1] - self._y, self._target[0] - self._x)
        if geometry.heading_changed(self._heading - old):
            self._heading_changes += 1
        self._heading %= _TWO_PI
        return self._speed * math.cos(self._heading), self._speed * math.sin(self._heading)

    def _decision_events(self, vx: float, vy: float) -> _DecisionEvents:
        """Return the events of the coming decision flown at ``(vx, vy)``, exactly timed."""
        T, t0, x, y = self._T, self._t, self._x, self._y
        # Ownship-only events within the decision: target reached, canvas left.
        tx, ty = self._target
        t_target = _entry_time(tx - x, ty - y, -vx, -vy, self._r_tgt, 0.0, T)
        t_exit = _exit_time(x, y, vx, vy, self._W, self._H, T)

        # Intruders: separation d(tau) = (p_i(t0) - p_own(t0)) + (v_i - v_own) tau over the
        # part [lo, hi] of the decision during which the intruder is on the canvas; one such
        # piece per straight leg a manoeuvring intruder flies in the decision.
        segments: list[list[_Segment]] = []
        t_collision = math.inf
        if self._legs is not None:
            for i in range(self.n_intruders):
                pieces = self._legs.segments(i, t0, x, y, vx, vy, T)
                segments.append(pieces)
                for piece in pieces:
                    t_collision = min(t_collision, _entry_time(*piece[:4], self._r_col, *piece[4:]))
        for x0, y0, ivx, ivy, spawn, gone in self._tracks if self._legs is None else ():
            lo = max(spawn - t0, 0.0)
            hi = min(gone - t0, T)
            if hi < lo:
                segments.append([])
                continue
            dx, dy = x0 + ivx * t0 - x, y0 + ivy * t0 - y
            dvx, dvy = ivx - vx, ivy - vy
            segments.append([(dx, dy, dvx, dvy, lo, hi)])
            t_collision = min(t_collision, _entry_time(dx, dy, dvx, dvy, self._r_col, lo, hi))

        if self._vertical is not None:  # a collision needs both collision minima broken
            t_collision = self._vertical.first_collision(t0, _segment_rows(segments), self._r_col)
        t_end = min(T, t_target, t_exit, t_collision)
        collided = t_collision <= t_end < math.inf
        reached = not collided and t_target <= t_end < math.inf
        left = not collided and not reached and t_exit <= t_end < math.inf
        return _DecisionEvents(t_end, collided, reached, left, segments)

    def _separation_flown(self, events: _DecisionEvents) -> tuple[list[float], int]:
        """Return each intruder's smallest separation over the part of the decision flown and
        the losses of separation that started in it; update the episode's minima and LoS."""
        d_flown = [math.inf] * self.n_intruders
        new_los = 0
        in_band = None
        if self._vertical is not None:  # only the time inside the vertical band counts
            rows = _segment_rows(events.segments, events.t_end)
            in_band = self._vertical.distance_in_band(self._t, rows).tolist()
        t_end = events.t_end
        for i, pieces in enumerate(events.segments):
            flown = [p for p in pieces if p[4] <= t_end]
            if not flown:
                continue
            d = d_flown[i] = (
                min(_min_distance(*p[:5], min(p[5], t_end)) for p in flown)
                if in_band is None
                else in_band[i]
            )
            if d < self._min_sep[i]:
                self._min_sep[i] = d
            if d < self._r_sep:
                if not self._in_los[i]:
                    new_los += 1
                self._had_los[i] = True
        self._los_events += new_los
        return d_flown, new_los

    def _advance(self, vx: float, vy: float, t_end: float) -> None:
        """Fly the ownship ``t_end`` steps at ``(vx, vy)``; record the point and the path."""
        self._x = self._x + vx * t_end
        self._y = self._y + vy * t_end
        self._t = self._t + t_end
        self._path += self._speed * t_end
        self._decisions += 1
        self.trajectory.append((self._t, self._x, self._y))
        if self._vertical is not None:
            self._vertical.advance(t_end)
            self.altitudes.append(self._vertical.z)

    def _reward_terms(
        self,
        events: _DecisionEvents,
        d_flown: list[float],
        new_los: int,
        start: tuple[float, float],
        ix: np.ndarray,
        iy: np.ndarray,
        active: np.ndarray,
    ) -> RewardTerms:
        """Return the decision's reward terms (the class docstring's table); note which
        intruders are inside the separation minimum at its end."""
        rw = self.cfg.reward
        proximity = 0.0
        d_crit = self._d_crit
        use_min = rw.proximity_distance == "min"
        seen = active if self._vertical is None else self._vertical.in_band(self._t) & active
        for i in range(self.n_intruders):
            d_end = math.hypot(ix[i] - self._x, iy[i] - self._y) if seen[i] else math.inf
            self._in_los[i] = d_end < self._r_sep
            d = d_flown[i] if use_min else d_end
            if d <= d_crit:
                proximity -= (d_crit - d) / d_crit
        (x, y), (tx, ty) = start, self._target
        return RewardTerms(
            proximity=rw.proximity_weight * proximity,
            collision=rw.collision if events.collided else 0.0,
            out_of_bounds=rw.out_of_bounds if events.left else 0.0,
            target=rw.target if events.reached and self._at_level() else 0.0,
            time=-rw.time_penalty if self._decisions > self._nominal_decisions else 0.0,
            # Phi(s') - Phi(s) with Phi = -progress_weight * (distance to target) / (distance
            # flown per decision): shaping that sums, over an episode, to the net progress.
            progress=rw.progress_weight
            * (math.hypot(tx - x, ty - y) - math.hypot(tx - self._x, ty - self._y))
            / self._decision_px,
            los=rw.loss_of_separation * new_los,
        )

    def accounting(
        self, reached: bool, collided: bool, left: bool, truncated: bool
    ) -> EpisodeAccounting:
        """Return the episode's accounting so far (called by :meth:`step` at the episode end)."""
        nominal = self._nominal_conflict
        had_los = np.array(self._had_los)
        # A nominal conflict is resolved when separation with that intruder was never lost and
        # the episode did not end (by failure) before the conflict would have happened.
        lived_past = reached | (self._t >= self._nominal_t_los)
        resolved = nominal & ~had_los & lived_past
        flight_time, path = self._t, self._path
        nominal_time, nominal_path = float(self._nominal_time), float(self._nominal_path)
        min_sep = min(self._min_sep)
        at_level = self._at_level()
        base = dict(
            success=bool(reached and not collided and at_level),
            collision=bool(collided),
            out_of_bounds=bool(left),
            timeout=bool(truncated),
            n_intruders=self.n_intruders,
            nominal_conflicts=int(nominal.sum()),
            resolved_conflicts=int(resolved.sum()),
            los_events=int(self._los_events),
            los_intruders=int(had_los.sum()),
            induced_los_intruders=int((had_los & ~nominal).sum()),
            min_separation=min_sep if math.isfinite(min_sep) else float("nan"),
            decisions=int(self._decisions),
            flight_time=float(flight_time),
            nominal_flight_time=nominal_time,
            path_length=float(path),
            nominal_path_length=nominal_path,
            extra_time_pct=_pct_over(flight_time, nominal_time) if reached else float("nan"),
            extra_path_pct=_pct_over(path, nominal_path) if reached else float("nan"),
            heading_changes=int(self._heading_changes),
            speed_changes=int(self._speed_changes),
            episode_return=float(self._return),
            reward_proximity=self._term_sums["proximity"],
            reward_collision=self._term_sums["collision"],
            reward_out_of_bounds=self._term_sums["out_of_bounds"],
            reward_target=self._term_sums["target"],
            reward_time=self._term_sums["time"],
            reward_progress=self._term_sums["progress"],
            reward_los=self._term_sums["los"],
        )
        v = self._vertical
        if v is None:
            return EpisodeAccounting(**base)
        return EpisodeAccounting3D(
            **base,
            vertical_changes=int(v.changes),
            altitude_deviation_ft=float(abs(v.z - v.cruise)),
            reached_off_level=bool(reached and not collided and not at_level),
        )

    # ----------------------------------------------------------------------------------------
    # Rendering
    # ----------------------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """Return the episode so far as a ``(height, width, 3)`` picture (``rgb_array`` mode)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; use render_mode='rgb_array'")
            return None
        self._require_reset("render")
        own = np.array(self.trajectory, dtype=np.float64)
        ix, iy, active = (
            intruder_tracks(self._horizontal, self.cfg.world, own[:, 0])
            if self._legs is None
            else self._legs.positions_at(own[:, 0])
        )
        return render_frame(
            self.cfg.world, self._target, own[:, 1:], np.stack([ix, iy], axis=-1), active
        )


def intruder_tracks(
    scenario: Scenario, world: WorldConfig, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return each intruder's ``(x, y)`` at each of ``times`` and whether it is on the canvas.

    Three ``(len(times), n_intruders)`` arrays, positions in px: intruders fly straight at
    constant speed, ``p_i(t) = p_i + v_i (t - spawn_i)``, and are on the canvas from their spawn
    step until :func:`cdr.sim.scenarios.intruder_exit_step`.
    """
    t = np.asarray(times, dtype=np.float64)[:, None]
    vx, vy = geometry.heading_vector(scenario.intruder_heading_deg)
    vx, vy = vx * scenario.intruder_speed, vy * scenario.intruder_speed
    spawn = scenario.intruder_spawn.astype(np.float64)
    x = (scenario.intruder_x - vx * spawn) + vx * t
    y = (scenario.intruder_y - vy * spawn) + vy * t
    active = (t >= spawn) & (t <= intruder_exit_step(scenario, world))
    return x, y, active


def _entry_time(
    dx: float, dy: float, dvx: float, dvy: float, radius: float, lo: float, hi: float
) -> float:
    """Return the first time in ``[lo, hi]`` with ``|d + dv t| < radius`` (the zone entry, an
    infimum, when it comes after ``lo``), else +inf.

    The scalar form of :func:`cdr.sim.geometry.first_entry_on_interval`.
    """
    px, py = dx + dvx * lo, dy + dvy * lo
    c = px * px + py * py - radius * radius
    if c < 0.0:
        return lo
    a = dvx * dvx + dvy * dvy
    b = px * dvx + py * dvy
    if a == 0.0 or b >= 0.0:
        return math.inf
    # The gap at the closest point decides (zone_crossing computes it from dcpa instead).
    t_cpa = -b / a
    cx, cy = px + dvx * t_cpa, py + dvy * t_cpa
    gap = radius * radius - (cx * cx + cy * cy)
    if gap <= 0.0:
        return math.inf
    t = lo + t_cpa - math.sqrt(gap / a)
    # A window that ends at the entry holds no time inside (the separation only reaches radius).
    return t if t < hi else math.inf


def _min_distance(dx: float, dy: float, dvx: float, dvy: float, lo: float, hi: float) -> float:
    """Return the smallest ``|d + dv t|`` over ``[lo, hi]`` (scalar form of the geometry one)."""
    a = dvx * dvx + dvy * dvy
    t = -(dx * dvx + dy * dvy) / a if a > 0.0 else lo
    t = lo if t < lo else (hi if t > hi else t)
    return math.hypot(dx + dvx * t, dy + dvy * t)


def _exit_time(
    x: float, y: float, vx: float, vy: float, w: float, h: float, horizon: float
) -> float:
    """Return when a point inside [0, w] x [0, h] leaves it, if within horizon, else +inf."""
    tx = (w - x) / vx if vx > 0 else (-x / vx if vx < 0 else math.inf)
    ty = (h - y) / vy if vy > 0 else (-y / vy if vy < 0 else math.inf)
    t = max(min(tx, ty), 0.0)
    return t if t < horizon else math.inf


_EMPTY_SEGMENT = (0.0, 0.0, 0.0, 0.0, math.inf, -math.inf)


def _observation_3d(
    mode: ObservationMode,
    obs: ObservationConfig,
    world: WorldConfig,
    n_intruders: int,
    vertical: VerticalConfig,
) -> (
    ImageObservation3D
    | PositionObservation3D
    | EgoImageObservation3D
    | SsdObservation3D
    | EgoPositionObservation
):
    """Return the builder of a 3-D world's observation (one of :data:`OBSERVATIONS_3D`)."""
    if mode == "image":
        return ImageObservation3D(obs, world, vertical)
    if mode == "positions":
        return PositionObservation3D(obs, world, n_intruders, vertical)
    if mode == "ego_image":
        return EgoImageObservation3D(obs, world, vertical)
    if mode == "ssd":
        return SsdObservation3D(obs, world, vertical)
    return EgoPositionObservation(obs, world, n_intruders, vertical)


def _segment_rows(segments: list[list[_Segment]], t_end: float = math.inf) -> np.ndarray:
    """Return a decision's segments (one straight piece per intruder: the 3-D world's traffic
    does not manoeuvre) as ``M x 6`` rows cut at ``t_end``; an empty window (``lo > hi``) for
    an intruder off the canvas."""
    rows = [(*seg[0][:5], min(seg[0][5], t_end)) if seg else _EMPTY_SEGMENT for seg in segments]
    return np.array(rows, dtype=np.float64).reshape(len(segments), 6)


def _pct_over(actual: float, nominal: float) -> float:
    return 100.0 * (actual / nominal - 1.0) if nominal > 0 else float("nan")


def _as_set_3d(s: Scenario3D) -> ScenarioSet3D:
    return ScenarioSet3D(
        one_scenario_set(s.horizontal),
        np.array([s.own_altitude_ft]),
        s.intruder_altitude_ft[None],
        s.intruder_vz_fpm[None],
        s.intruder_level_ft[None],
    )
