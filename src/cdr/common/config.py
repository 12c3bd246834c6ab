"""Typed view of ``params.yaml``: one pydantic model per section, every knob with its meaning.

Units used everywhere in the package:

* lengths in canvas pixels (px), the paper's 800 x 600 canvas;
* time in simulation steps (``step``), the world's fixed time step; speeds in px/step;
* one agent *decision* lasts ``steps_per_action`` simulation steps;
* headings in degrees, mathematical convention: 0 = +x (east), counter-clockwise positive,
  with y pointing up (north) in the world frame. Images are drawn with north at the top.

Every model forbids unknown keys, so a typo in ``params.yaml`` stops a stage with a message that
names the key instead of being silently ignored.

The defaults here are the study's settings, and ``params.yaml`` spells out every one of them so
that DVC tracks it: ``Params()`` equals ``load_params("params.yaml")``, and
``gym.make("cdr/ConflictResolution-v0")`` builds the environment the study trains in
(``tests/test_config.py`` and ``tests/test_env.py`` check it). A change of the study's settings
is a change of both.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeInt,
    PositiveInt,
    ValidationError,
    model_validator,
)

from cdr.common.names import MODELS, Baseline2D, CnnArchitecture, ExplorationKind, Model

#: The paper's CNN (figure 2: 8x8/4, 4x4/2, 3x3/1) needs at least this many pixels per side.
MIN_IMAGE_SIZE = 36

#: docs/vertical.md's scale, where a quantity has a physical unit: the 120-step look-ahead as
#: BlueSky's 300 s, the 40 px separation minimum as BlueSky's 5 NM zone.
SECONDS_PER_STEP = 2.5
PX_PER_NM = 8.0
#: MVP's resolution margin: the predicted closest approach is pushed to this factor times the
#: separation minimum (BlueSky's ``resofach``, default 1.05). The one definition that MVP, its
#: vertical part, the planner and the cooperative intruders default to.
MVP_MARGIN_FACTOR = 1.05
_NM_PER_KT_S = 1.0 / 3600.0


class StrictModel(BaseModel):
    """Base of every config section: unknown keys are errors, assignments are validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


class WorldConfig(StrictModel):
    """The airspace: canvas, separation minima and the decision interval (paper section 3.2.1)."""

    width: float = Field(800.0, gt=0, description="Canvas width in px (paper: 800).")
    height: float = Field(600.0, gt=0, description="Canvas height in px (paper: 600).")
    steps_per_action: int = Field(
        8,
        ge=1,
        description=(
            "Simulation steps per agent decision. With the default speeds and target distances a "
            "nominal flight lasts 12-22 decisions, inside the ~20-decision horizon that the "
            "paper's discount of 0.95 sees."
        ),
    )
    separation_px: float = Field(
        40.0, gt=0, description="Separation minimum R: closer than this is a loss of separation."
    )
    collision_radius_px: float = Field(
        12.0, gt=0, description="Closer than this is a collision (episode ends)."
    )
    d_critical_px: float = Field(
        80.0, gt=0, description="Paper's d_critical: the proximity penalty starts inside it."
    )
    target_radius_px: float = Field(
        15.0, gt=0, description="The target counts as reached within this distance."
    )
    lookahead_steps: float = Field(
        120.0, gt=0, description="Conflict-detection look-ahead in steps (used by MVP)."
    )
    max_episode_factor: float = Field(
        2.0,
        gt=1,
        description="An episode is truncated after this many times its nominal decisions.",
    )

    @model_validator(mode="after")
    def _radii_nest(self) -> WorldConfig:
        if self.collision_radius_px >= self.separation_px:
            raise ValueError(
                f"collision_radius_px ({self.collision_radius_px}) must be smaller than "
                f"separation_px ({self.separation_px})"
            )
        return self


class RewardConfig(StrictModel):
    """The paper's reward terms (section 3.2.1); the magnitudes are this study's choice."""

    proximity_weight: float = Field(
        3.0,
        ge=0,
        description="Scale of the per-intruder -(d_critical - d)/d_critical penalty (this "
        "study's choice; the paper gives no magnitude).",
    )
    proximity_distance: Literal["min", "end"] = Field(
        "min",
        description="d of the proximity penalty: the smallest separation during the decision "
        "(min) or the separation at its end (end).",
    )
    collision: float = Field(-10.0, le=0, description="Reward on collision (episode ends).")
    out_of_bounds: float = Field(-5.0, le=0, description="Reward on leaving the canvas (ends).")
    target: float = Field(10.0, ge=0, description="Reward on reaching the target (ends).")
    time_penalty: float = Field(
        0.1, ge=0, description="Penalty per decision once the nominal flight time has passed."
    )
    progress_weight: float = Field(
        0.5,
        ge=0,
        description="Potential-based shaping (not in the paper; 0 turns it off): this weight "
        "times the decisions' worth of distance to the target flown off during the decision.",
    )
    loss_of_separation: float = Field(
        -5.0,
        le=0,
        description="Reward for each loss of separation that starts during the decision (not in "
        "the paper; 0 turns it off): a step at R, where the proximity penalty is continuous.",
    )


class ObservationConfig(StrictModel):
    """How a state is shown to the agent: stacked frames, or stacked positions."""

    n_frames: int = Field(4, ge=1, description="Frames stacked (paper: current + three before).")
    image_height: int = Field(84, ge=MIN_IMAGE_SIZE, description="Image rows (Atari: 84).")
    image_width: int = Field(84, ge=MIN_IMAGE_SIZE, description="Image columns (Atari: 84).")
    marker_half_size: int = Field(
        1, ge=0, description="Aircraft and target are drawn as squares of side 2h+1 pixels."
    )
    ownship_intensity: int = Field(255, ge=1, le=255, description="Grey level of the ownship.")
    intruder_intensity: int = Field(170, ge=1, le=255, description="Grey level of intruders.")
    target_intensity: int = Field(85, ge=1, le=255, description="Grey level of the target.")
    max_intruders: int = Field(
        8, ge=1, description="Slots in the positions observation (absent ones are masked)."
    )
    positions_frame: Literal["absolute", "relative"] = Field(
        "absolute",
        description="Positions observation: the target's and intruders' positions on the canvas "
        "(absolute, the paper's) or their offsets from the ownship (relative).",
    )
    ego_view_radius_px: float = Field(
        400.0,
        gt=0,
        description="ego_image: half the side of the square of airspace drawn around the "
        "ownship, px (400: about the paper image's scale of 84 px per 800 px).",
    )
    edge_intensity: int = Field(
        40, ge=1, le=255, description="ego_image: grey level of the area outside the canvas."
    )
    ssd_size_px: int = Field(
        36,
        ge=MIN_IMAGE_SIZE,
        description="ssd: rows and columns of the solution space diagram (the CNN's minimum).",
    )
    max_speed_px_per_step: float = Field(
        5.0,
        gt=0,
        description="ssd: the velocity plane spans +-this, px/step; ego_positions: velocities "
        "are divided by twice this (twice the default ownship speed of 2.5).",
    )

    @model_validator(mode="after")
    def _distinct_intensities(self) -> ObservationConfig:
        levels = (self.ownship_intensity, self.intruder_intensity, self.target_intensity)
        if len(set(levels)) != 3:
            raise ValueError(f"ownship, intruder and target intensities must differ, got {levels}")
        if self.edge_intensity in levels:
            raise ValueError(
                f"edge_intensity ({self.edge_intensity}) must differ from the ownship, intruder "
                f"and target intensities {levels}"
            )
        return self


ObservationMode = Literal["image", "positions", "ego_image", "ssd", "ego_positions", "ssd_set"]
#: The paper's two states first; the ego-centric ones of issue 11 (not the paper's) after them,
#: and the ceiling's ``ssd_set`` (issue 25: the diagram beside the set of intruders) last.
OBSERVATION_MODES: tuple[ObservationMode, ...] = (
    "image",
    "positions",
    "ego_image",
    "ssd",
    "ego_positions",
    "ssd_set",
)
#: Observation modes drawn as ``uint8`` frame stacks (for the CNN); the others are vectors.
IMAGE_OBSERVATIONS: tuple[ObservationMode, ...] = ("image", "ego_image", "ssd")
#: Modes of an image beside a set of intruders, one flat float Box (for the CNN with its set
#: encoder, :class:`cdr.agents.networks.SsdSetExtractor`).
SET_OBSERVATIONS: tuple[ObservationMode, ...] = ("ssd_set",)
#: The observation modes the CNN reads: the frame stacks, and the image-and-set modes.
CNN_OBSERVATIONS: tuple[ObservationMode, ...] = IMAGE_OBSERVATIONS + SET_OBSERVATIONS
#: The vector observation modes (for the MLP).
VECTOR_OBSERVATIONS: tuple[ObservationMode, ...] = tuple(
    m for m in OBSERVATION_MODES if m not in CNN_OBSERVATIONS
)


def is_image_observation(mode: str) -> bool:
    """Return whether observation ``mode`` is a ``uint8`` frame stack (the CNN's input)."""
    return mode in IMAGE_OBSERVATIONS


class SpeedConfig(StrictModel):
    """The speed actions of ``actions = "heading_speed"`` (not the paper's, which fixes speed)."""

    step_px_per_step: float = Field(
        0.5, gt=0, description="Speed change of one slow-down or speed-up action, px/step."
    )
    min_px_per_step: float = Field(
        1.5, gt=0, description="Slowest ownship speed, px/step (slowing down stops here)."
    )
    max_px_per_step: float = Field(
        3.5,
        gt=0,
        description="Fastest ownship speed, px/step (speeding up stops here; the fastest "
        "intruders' 3.5).",
    )

    @model_validator(mode="after")
    def _ordered(self) -> SpeedConfig:
        if self.min_px_per_step > self.max_px_per_step:
            raise ValueError(
                f"min_px_per_step ({self.min_px_per_step}) must be <= max_px_per_step "
                f"({self.max_px_per_step})"
            )
        return self


_SECONDS_PER_MINUTE = 60.0


class VerticalConfig(StrictModel):
    """The world's third dimension: its scale and minima (docs/vertical.md, "The rules").

    ``env.vertical``; absent (None), the world is the paper's 2-D one.
    """

    seconds_per_step: float = Field(
        SECONDS_PER_STEP,
        gt=0,
        description=(
            "Seconds per simulation step: the 120-step look-ahead as BlueSky's 300 s default "
            "(dtlookahead)."
        ),
    )
    vertical_separation_ft: float = Field(
        1000.0, gt=0, description="Vertical separation minimum (BlueSky's hpz; ICAO RVSM)."
    )
    vertical_collision_ft: float = Field(
        300.0,
        gt=0,
        description=(
            "Vertical collision minimum: the horizontal collision radius's share of its "
            "minimum (12 of 40 px = 0.3) of the vertical minimum."
        ),
    )
    level_spacing_ft: float = Field(
        1000.0, gt=0, description="Flight levels every this many feet (the vertical minimum)."
    )
    climb_rate_fpm: float = Field(
        2000.0, gt=0, description="The ownship's climb and descent rate (BlueSky-like)."
    )
    altitude_band_ft: float = Field(
        2000.0,
        ge=0,
        description="The ownship's altitude bounds: its cruise level plus or minus this.",
    )
    cruise_tolerance_ft: float = Field(
        100.0,
        gt=0,
        description="At the cruise level: within this of it, and neither climbing nor descending.",
    )

    @model_validator(mode="after")
    def _consistent(self) -> VerticalConfig:
        if self.vertical_collision_ft >= self.vertical_separation_ft:
            raise ValueError(
                f"vertical_collision_ft ({self.vertical_collision_ft}) must be smaller than "
                f"vertical_separation_ft ({self.vertical_separation_ft})"
            )
        levels = self.altitude_band_ft / self.level_spacing_ft
        if abs(levels - round(levels)) > 1e-9:
            raise ValueError(
                f"altitude_band_ft ({self.altitude_band_ft}) must be a whole number of "
                f"level_spacing_ft ({self.level_spacing_ft})"
            )
        return self

    def per_step(self, rate_fpm: Any) -> Any:
        """Return a vertical speed (ft/min; a float or an array) in feet per simulation step."""
        return rate_fpm * self.seconds_per_step / _SECONDS_PER_MINUTE


class VerticalScenarioConfig(StrictModel):
    """How the generator draws the vertical fields (docs/vertical.md, "The world")."""

    cruise_level_min_ft: float = Field(
        30000.0, gt=0, description="Lowest cruise level of the ownship (FL300)."
    )
    cruise_level_max_ft: float = Field(
        38000.0, gt=0, description="Highest cruise level of the ownship (FL380)."
    )
    level_offsets: list[int] = Field(
        [-2, -1, 0, 1, 2],
        min_length=1,
        description=(
            "Intruder levels, in flight levels from the ownship's cruise level: within its "
            "altitude bounds of +-2,000 ft."
        ),
    )
    p_vertical: float = Field(
        0.3,
        ge=0,
        le=1,
        description="Share of intruders that climb or descend through the ownship's level.",
    )
    rate_min_fpm: float = Field(
        1500.0, gt=0, description="Intruders' vertical rate range (BlueSky-like 1,500-2,500)."
    )
    rate_max_fpm: float = Field(
        2500.0, gt=0, description="Intruders' vertical rate range (BlueSky-like 1,500-2,500)."
    )

    @model_validator(mode="after")
    def _ranges(self) -> VerticalScenarioConfig:
        for low, high in (
            ("cruise_level_min_ft", "cruise_level_max_ft"),
            ("rate_min_fpm", "rate_max_fpm"),
        ):
            if getattr(self, low) > getattr(self, high):
                raise ValueError(
                    f"{low} ({getattr(self, low)}) exceeds {high} ({getattr(self, high)})"
                )
        if self.p_vertical > 0 and not (
            any(k > 0 for k in self.level_offsets) and any(k < 0 for k in self.level_offsets)
        ):
            raise ValueError(
                f"p_vertical ({self.p_vertical}) > 0 needs level_offsets above and below the "
                f"cruise level to level off at, got {self.level_offsets}"
            )
        return self


ActionSet = Literal["heading", "heading_speed", "heading_altitude", "heading_speed_altitude"]
#: The action sets that climb and descend: only in a world with ``env.vertical``.
ALTITUDE_ACTION_SETS: tuple[ActionSet, ...] = ("heading_altitude", "heading_speed_altitude")


class EnvConfig(StrictModel):
    """Everything :class:`cdr.sim.env.ConflictEnv` needs besides the scenario."""

    world: WorldConfig = Field(default_factory=WorldConfig)
    reward: RewardConfig = Field(default_factory=RewardConfig)
    observation: ObservationConfig = Field(default_factory=ObservationConfig)
    actions: ActionSet = Field(
        "heading",
        description="The action set: the paper's four heading actions (heading), or those and "
        "slow down / speed up within `speed` (heading_speed); in a 3-D world (`vertical`) "
        "either with climb / descend one flight level (heading_altitude, "
        "heading_speed_altitude).",
    )
    speed: SpeedConfig = Field(default_factory=SpeedConfig)
    vertical: VerticalConfig | None = Field(
        None,
        description="The third dimension (issue 24, docs/vertical.md); None: the paper's 2-D "
        "world, as every committed study is.",
    )

    @model_validator(mode="after")
    def _altitude_actions_need_altitude(self) -> EnvConfig:
        if self.actions in ALTITUDE_ACTION_SETS and self.vertical is None:
            raise ValueError(
                f"actions {self.actions!r} climb and descend, but the world has no vertical "
                "dimension: set env.vertical (docs/vertical.md), or use heading / heading_speed"
            )
        return self


class ScenarioConfig(StrictModel):
    """The synthetic traffic generator (paper sections 3.2.1 and 4)."""

    own_speed_min: float = Field(2.5, gt=0, description="Ownship speed range, px/step.")
    own_speed_max: float = Field(2.5, gt=0, description="Ownship speed range, px/step.")
    intruder_speed_min: float = Field(2.0, gt=0, description="Intruder speed range, px/step.")
    intruder_speed_max: float = Field(3.5, gt=0, description="Intruder speed range, px/step.")
    own_margin_px: float = Field(
        60.0, ge=0, description="Ownship start and target stay this far inside the canvas."
    )
    target_distance_min_px: float = Field(250.0, gt=0, description="Start-to-target distance.")
    target_distance_max_px: float = Field(450.0, gt=0, description="Start-to-target distance.")
    outer_band_px: float = Field(
        120.0, gt=0, description="Intruders start in this band along the canvas edges."
    )
    p_conflict: float = Field(
        0.8,
        ge=0,
        le=1,
        description="Probability that an intruder is aimed at the ownship's nominal route.",
    )
    min_conflicts: int = Field(
        1, ge=0, description="Every scenario has at least this many aimed intruders."
    )
    conflict_fraction_min: float = Field(
        0.3, ge=0, le=1, description="Where along the nominal route an aimed conflict happens."
    )
    conflict_fraction_max: float = Field(
        0.7, ge=0, le=1, description="Where along the nominal route an aimed conflict happens."
    )
    miss_distance_max_frac: float = Field(
        0.5,
        ge=0,
        lt=1,
        description="Aimed intruders miss the conflict point by up to this fraction of R.",
    )
    spawn_max_steps: int = Field(
        90, ge=0, description="Latest spawn step of an intruder (the paper's time of action)."
    )
    min_warning_steps: float = Field(
        48.0,
        ge=0,
        description=(
            "An aimed intruder appears at least this many steps before its conflict (default: "
            "8 decisions), so that the conflict can be seen coming, as in the paper's figure 1."
        ),
    )
    min_start_separation_px: float = Field(
        120.0,
        ge=0,
        description="An intruder appears at least this far from the ownship's position then.",
    )

    @model_validator(mode="after")
    def _ranges_ordered(self) -> ScenarioConfig:
        for lo, hi in (
            ("own_speed_min", "own_speed_max"),
            ("intruder_speed_min", "intruder_speed_max"),
            ("target_distance_min_px", "target_distance_max_px"),
            ("conflict_fraction_min", "conflict_fraction_max"),
        ):
            if getattr(self, lo) > getattr(self, hi):
                raise ValueError(
                    f"{lo} ({getattr(self, lo)}) must not exceed {hi} ({getattr(self, hi)})"
                )
        return self


class SplitSpec(StrictModel):
    """Size and seed of one dataset split."""

    count: int = Field(gt=0, description="Number of scenarios.")
    seed: int = Field(ge=0, description="Seed of this split's stream (disjoint per split).")


class GenerateConfig(StrictModel):
    """The ``generate`` stage: which datasets to write."""

    intruders: list[int] = Field([1, 2, 3, 4], min_length=1, description="Intruder counts.")
    test_only_intruders: list[int] = Field(
        [6, 8],
        description="Intruder counts with a test split only: denser traffic than any training "
        "run, on which the baselines and the learned agents are evaluated.",
    )
    out_dir: str = Field("data/scenarios", description="Where the Parquet files go.")
    splits: dict[Literal["train", "val", "test"], SplitSpec] = Field(
        default_factory=lambda: {
            "train": SplitSpec(count=5000, seed=1000),
            "val": SplitSpec(count=200, seed=2000),
            "test": SplitSpec(count=1000, seed=3000),
        }
    )

    @model_validator(mode="after")
    def _positive_intruders(self) -> GenerateConfig:
        for key in ("intruders", "test_only_intruders"):
            bad = [n for n in getattr(self, key) if n < 1]
            if bad:
                raise ValueError(f"{key} must all be >= 1, got {bad}")
        both = sorted(set(self.intruders) & set(self.test_only_intruders))
        if both:
            raise ValueError(
                f"test_only_intruders {both} are in intruders too: a count is in one list only"
            )
        return self

    @property
    def test_intruders(self) -> list[int]:
        """Return every intruder count with a test set: ``intruders``, then the test-only ones."""
        return [*self.intruders, *self.test_only_intruders]

    def datasets(self) -> list[tuple[str, int]]:
        """Return ``(split, intruders)`` of every set to write, split by split."""
        return [
            (split, n)
            for split in self.splits
            for n in (self.test_intruders if split == "test" else self.intruders)
        ]


TrafficKind = Literal["straight", "manoeuvring", "adsb", "radar", "cooperative"]
#: Traffic that does not fly straight, or is not seen exactly, or resolves too (issue 25;
#: cdr.sim.traffic).
TRAFFIC_KINDS: tuple[TrafficKind, ...] = ("straight", "manoeuvring", "adsb", "radar", "cooperative")
NOISY_TRAFFIC_KINDS: tuple[TrafficKind, ...] = ("adsb", "radar")


class ManoeuvreConfig(StrictModel):
    """How intruders manoeuvre (the module docstring, "Manoeuvres")."""

    share: float = Field(0.3, ge=0, le=1, description="Share of the intruders that manoeuvre.")
    p_turn: float = Field(
        0.5,
        ge=0,
        le=1,
        description="A manoeuvre is a turn with this probability, else a speed change.",
    )
    turn_min_deg: float = Field(20.0, gt=0, description="Smallest turn (either side).")
    turn_max_deg: float = Field(90.0, gt=0, le=180, description="Largest turn (either side).")
    turn_rate_deg_per_s: float = Field(
        3.0, gt=0, description="Turn rate: ICAO's standard rate (rate one), 3 deg/s."
    )
    speed_change_min_frac: float = Field(0.1, gt=0, description="Smallest speed change, relative.")
    speed_change_max_frac: float = Field(
        0.3, gt=0, lt=1, description="Largest speed change, relative (faster or slower)."
    )
    acceleration_kt_per_s: float = Field(
        1.0, gt=0, description="Acceleration: BlueSky's default horizontal one (ax = 1 kt/s)."
    )

    @model_validator(mode="after")
    def _ranges_ordered(self) -> ManoeuvreConfig:
        for lo, hi in (
            ("turn_min_deg", "turn_max_deg"),
            ("speed_change_min_frac", "speed_change_max_frac"),
        ):
            if getattr(self, lo) > getattr(self, hi):
                raise ValueError(
                    f"{lo} ({getattr(self, lo)}) must not exceed {hi} ({getattr(self, hi)})"
                )
        return self

    @property
    def turn_deg_per_step(self) -> float:
        """Return the turn rate in degrees per simulation step."""
        return self.turn_rate_deg_per_s * SECONDS_PER_STEP

    @property
    def acceleration_px_per_step2(self) -> float:
        """Return the acceleration in px/step per step."""
        px_per_step_per_s = self.acceleration_kt_per_s * _NM_PER_KT_S * PX_PER_NM
        return px_per_step_per_s * SECONDS_PER_STEP * SECONDS_PER_STEP


class NoiseConfig(StrictModel):
    """What the ownship's picture of an intruder is off by (the module docstring's table)."""

    position_sigma_px: float = Field(ge=0, description="Position error per axis, px (1 sigma).")
    track_sigma_deg: float = Field(ge=0, description="Track error, degrees (1 sigma).")
    speed_sigma_frac: float = Field(ge=0, description="Ground speed error, relative (1 sigma).")


class NoiseLevels(StrictModel):
    """The two noise levels of cdr.sim.traffic (its docstring gives their sources)."""

    adsb: NoiseConfig = Field(
        default_factory=lambda: NoiseConfig(
            position_sigma_px=0.2, track_sigma_deg=1.0, speed_sigma_frac=0.01
        ),
        description="ADS-B-like: 0.2 px (0.025 NM), 1 deg, 1% (DO-260B NACp 8, NACv 1).",
    )
    radar: NoiseConfig = Field(
        default_factory=lambda: NoiseConfig(
            position_sigma_px=2.0, track_sigma_deg=5.0, speed_sigma_frac=0.05
        ),
        description="Radar-like: 2 px (0.25 NM), 5 deg, 5% (this study's 'a few px and degrees').",
    )


class CooperativeConfig(StrictModel):
    """How the intruders of the kind ``cooperative`` resolve (cdr.sim.traffic's docstring,
    "Cooperative intruders"): MVP on the four heading actions, as the ownship's baselines."""

    turn_in_conflict: bool = Field(
        True,
        description="Answer every detected conflict with a 30-degree turn (mvp_turn's rule); "
        "false: the nearest of the four headings to MVP's (mvp's).",
    )
    margin_factor: float = Field(
        MVP_MARGIN_FACTOR, ge=1, description="MVP's margin: BlueSky's resofach (default 1.05)."
    )
    erratum: bool = Field(
        False, description="BlueSky's erratum factor (cdr.sim.mvp.mvp_velocity_change)."
    )


class TrafficConfig(StrictModel):
    """One traffic kind and its parameters, as a traffic set stores them."""

    kind: TrafficKind = Field("straight", description="One of TRAFFIC_KINDS.")
    manoeuvres: ManoeuvreConfig = Field(default_factory=ManoeuvreConfig)
    noise: NoiseConfig | None = Field(
        None, description="What the ownship's picture is off by: the noisy kinds' only."
    )
    cooperative: CooperativeConfig | None = Field(
        None, description="How the intruders resolve: the kind cooperative's only."
    )

    @model_validator(mode="after")
    def _noise_of_kind(self) -> TrafficConfig:
        noisy = self.kind in NOISY_TRAFFIC_KINDS
        if noisy and self.noise is None:
            raise ValueError(f"traffic kind {self.kind!r} is seen with noise: give its noise")
        if not noisy and self.noise is not None:
            raise ValueError(f"traffic kind {self.kind!r} is seen exactly: it takes no noise")
        resolving = self.kind == "cooperative"
        if resolving and self.cooperative is None:
            raise ValueError(
                "traffic kind 'cooperative' resolves: give its rule (traffic.cooperative, "
                "a CooperativeConfig)"
            )
        if not resolving and self.cooperative is not None:
            raise ValueError(
                f"traffic kind {self.kind!r} does not resolve: it takes no traffic.cooperative"
            )
        return self

    def stored(self) -> dict[str, Any]:
        """Return the parameters as a set's metadata stores them: the JSON form, without
        ``cooperative`` where it is None, so that a kind's sets keep the bytes they had before
        the cooperative kind existed."""
        data = self.model_dump(mode="json")
        if data["cooperative"] is None:
            del data["cooperative"]
        return data


class TrafficSetsConfig(StrictModel):
    """The ``traffic`` section: the test sets of the traffic kinds (issue 25, cdr.sim.traffic).

    Each kind's sets fly the test split's traffic (``generate.splits.test``: the same seeds and
    counts, so the same 2-D scenarios, byte for byte) with the kind's fields drawn beside it:
    a kind differs from the straight test set only in what the kind changes.
    """

    out_dir: str = Field(
        "data/scenarios_traffic", description="Where the sets go: <out_dir>/<kind>/test_<n>."
    )
    kinds: list[Literal["manoeuvring", "adsb", "radar"]] = Field(
        ["manoeuvring", "adsb", "radar"],
        min_length=1,
        description="The kinds with test sets in out_dir (cooperative has a folder of its own).",
    )
    intruders: list[PositiveInt] = Field(
        [1, 4, 8], min_length=1, description="Intruder counts of the kinds' test sets."
    )
    baselines: list[Baseline2D] = Field(
        ["direct", "mvp", "mvp_turn", "planner", "mvp_erratum", "mvp_turn_erratum"],
        min_length=1,
        description="The baselines flown on every kind's test sets: MVP with and without "
        "BlueSky's erratum factor, so that the learned resolvers meet the stronger.",
    )
    manoeuvres: ManoeuvreConfig = Field(default_factory=ManoeuvreConfig)
    noise: NoiseLevels = Field(default_factory=NoiseLevels)
    cooperative: CooperativeConfig = Field(default_factory=CooperativeConfig)
    cooperative_out_dir: str = Field(
        "data/scenarios_cooperative",
        description="Where the kind cooperative's sets go (<dir>/cooperative/test_<n>): a "
        "folder of their own, so that the stages that read out_dir's sets stay as they are.",
    )

    @property
    def set_kinds(self) -> tuple[TrafficKind, ...]:
        """Return every kind with test sets: ``kinds`` (in ``out_dir``) and ``cooperative``
        (in ``cooperative_out_dir``)."""
        return (*self.kinds, "cooperative")

    def out_dir_of(self, kind: TrafficKind) -> str:
        """Return the folder of ``kind``'s test sets."""
        return self.cooperative_out_dir if kind == "cooperative" else self.out_dir

    def of_kind(self, kind: TrafficKind) -> TrafficConfig:
        """Return the parameters of ``kind`` as its sets store them."""
        noise = getattr(self.noise, kind) if kind in NOISY_TRAFFIC_KINDS else None
        cooperative = self.cooperative if kind == "cooperative" else None
        return TrafficConfig(
            kind=kind, manoeuvres=self.manoeuvres, noise=noise, cooperative=cooperative
        )


class AgentConfig(StrictModel):
    """The DQN's hyperparameters; the defaults are the ``paper`` preset."""

    learning_rate: float = Field(0.025, gt=0, description="Adam step size α (paper Table 1).")
    gamma: float = Field(0.95, ge=0, le=1, description="Discount factor γ (paper Table 1).")
    exploration: ExplorationKind = Field(
        "paper",
        description=(
            "Epsilon schedule: 'paper' multiplies epsilon by 1 - eps_decay per episode after a "
            "threshold (section 3.2.1, the study's reading); 'linear_episode' subtracts "
            "eps_decay per episode after the threshold, 'multiplicative_step' multiplies by "
            "1 - eps_decay per step from learning_starts (the readings study's other readings "
            "of Table 1's 0.0009; cdr.agents.exploration); 'linear' is SB3's anneal over the "
            "first exploration_fraction of training."
        ),
    )
    eps0: float = Field(
        0.9,
        ge=0,
        le=1,
        description="Initial epsilon ϵ0 (paper Table 1); SB3's exploration_initial_eps.",
    )
    eps_min: float = Field(
        0.05,
        ge=0,
        le=1,
        description="Minimum epsilon ϵmin (paper Table 1); SB3's exploration_final_eps.",
    )
    eps_decay: float = Field(
        0.0009,
        ge=0,
        lt=1,
        description="Per-episode decay ϵdecay: epsilon is multiplied by 1 - ϵdecay (Table 1).",
    )
    eps_threshold_episodes: int = Field(
        50,
        ge=0,
        description=(
            "Episodes at eps0 before the decay starts; not given by the paper, which says the "
            "decay starts when learning does. This study's choice: 50 episodes of 17-30 decisions "
            "are about 1000-1500 steps, the same as learning_starts, so the decay and the "
            "gradient updates begin together; epsilon then reaches eps_min 3211 episodes later."
        ),
    )
    exploration_fraction: float = Field(
        0.1,
        gt=0,
        le=1,
        description=(
            "Fraction of training over which the 'linear' schedule anneals "
            "(SB3 default and rl-baselines3-zoo Atari: 0.1); unused by 'paper'."
        ),
    )
    adam_beta1: float = Field(0.9, ge=0, lt=1, description="Adam's β1 (paper Table 1).")
    adam_beta2: float = Field(0.999, ge=0, lt=1, description="Adam's β2 (paper Table 1).")
    adam_eps: float = Field(
        1e-5,
        gt=0,
        description=(
            "Adam's epsilon, not given by the paper. SB3 uses 1e-5 only when a policy gets no "
            "optimizer_kwargs; passing the betas would silently fall back to torch's 1e-8, so "
            "SB3's value is set explicitly."
        ),
    )
    buffer_size: int = Field(
        50_000,
        ge=1,
        description=(
            "Replay buffer capacity in transitions; not given by the paper. This study's choice, "
            "sized for memory: SB3 stores obs and next_obs, 2 x 4 x 84 x 84 uint8 = 56 KB per "
            "image transition, so 50 000 transitions take 2.8 GB (1.4 GB with "
            "optimize_memory_usage), which keeps a CNN run under 4 GB of RAM. "
            "rl-baselines3-zoo Atari uses 1e4-1e6 depending on version."
        ),
    )
    batch_size: int = Field(
        32, ge=1, description="Minibatch size (SB3 default and rl-baselines3-zoo Atari: 32)."
    )
    learning_starts: int = Field(
        1000,
        ge=0,
        description=(
            "Steps of uniformly random play that fill the buffer before the first update "
            "(SB3 uses 100, rl-baselines3-zoo Atari 1e5; 1000 suits runs of 1e4-1e5 steps)."
        ),
    )
    target_update_interval: int = Field(
        1000,
        ge=1,
        description="Steps between hard target-network updates (rl-baselines3-zoo Atari: 1000).",
    )
    train_freq: int = Field(
        4, ge=1, description="Environment steps between updates (SB3 and rl-baselines3-zoo: 4)."
    )
    gradient_steps: int = Field(
        1, ge=1, description="Gradient steps per update (SB3 and rl-baselines3-zoo: 1)."
    )
    optimize_memory_usage: bool = Field(
        False,
        description=(
            "Store each observation once (halves the buffer). SB3 then cannot tell truncation "
            "from termination (handle_timeout_termination must be off), so time-outs would be "
            "learned as terminal states; off by default (SB3 default)."
        ),
    )
    n_steps: int = Field(
        1,
        ge=1,
        description=(
            "n-step returns (SB3's NStepReplayBuffer); 1 is the paper's one-step Q-learning "
            "update. A tuning knob: longer returns carry the target's reward further back."
        ),
    )
    max_grad_norm: float = Field(
        10.0, gt=0, description="Gradient-norm clip (SB3 DQN default: 10)."
    )
    # The learning options (issue 12): none is the paper's; each is off by default.
    algorithm: Literal["dqn", "qrdqn"] = Field(
        "dqn",
        description="dqn: SB3's DQN (the paper's); qrdqn: sb3-contrib's QR-DQN, a quantile "
        "distribution of returns with the quantile Huber loss (Dabney et al., AAAI 2018).",
    )
    n_quantiles: int = Field(
        200, ge=2, le=1000, description="qrdqn only: quantiles per action (sb3-contrib: 200)."
    )
    double_q: bool = Field(
        False,
        description="Double DQN targets: the online network picks the next action, the target "
        "network values it (van Hasselt, Guez and Silver, AAAI 2016).",
    )
    dueling: bool = Field(
        False,
        description="Dueling head: Q = V + A - mean(A), from separate value and advantage "
        "streams (Wang et al., ICML 2016).",
    )
    prioritized_replay: bool = Field(
        False,
        description="Proportional prioritized replay with importance-sampling weights "
        "(Schaul et al., ICLR 2016); cdr.agents.replay says why no library is used.",
    )
    per_alpha: float = Field(
        0.6, ge=0, le=1, description="Prioritized replay: priority exponent (Schaul et al.: 0.6)."
    )
    per_beta0: float = Field(
        0.4,
        ge=0,
        le=1,
        description="Prioritized replay: importance-sampling exponent at the start, annealed "
        "linearly to 1 over the run (Schaul et al.: 0.4).",
    )
    reward_scale: float = Field(
        1.0,
        gt=0,
        le=1,
        description="Rewards are multiplied by this before they are learned (the metrics are "
        "not): 0.1 brings the +-10 terminal rewards into the Huber loss's quadratic zone.",
    )
    action_change_penalty: float = Field(
        0.0,
        le=0,
        description="Added to the learned reward (<= 0) at each decision whose action differs "
        "from the previous one: a cost of oscillating between turns (0: off).",
    )
    augmentation: Literal["none", "random_shift"] = Field(
        "none",
        description="random_shift: image observations are padded by shift_pad pixels and "
        "cropped back at a random offset in every training batch (DrQ: Kostrikov, Yarats "
        "and Fergus, 2020); acting sees them unshifted.",
    )
    shift_pad: int = Field(4, ge=1, le=16, description="random_shift: padding, px (DrQ: 4).")
    cnn_architecture: CnnArchitecture = Field(
        "nature",
        description="The CNN's convolutions: 'nature', the 8/4/3 filters with strides 4/2/1 "
        "(figure 2's text and the Atari DQN; the paper's '20x20 to 7x7' read as their feature "
        "maps), or 'kernels_20_12_7', that sentence read as kernel sizes (strides 4/2/1, "
        "TensorFlow's 'same' padding; cdr.agents.networks.LargeKernelCNN). Unused by the MLP.",
    )

    @model_validator(mode="after")
    def _consistent(self) -> AgentConfig:
        if self.eps_min > self.eps0:
            raise ValueError(f"eps_min ({self.eps_min}) must not exceed eps0 ({self.eps0})")
        if self.batch_size > self.buffer_size:
            raise ValueError(
                f"batch_size ({self.batch_size}) must not exceed buffer_size ({self.buffer_size})"
            )
        if self.algorithm == "qrdqn":
            # sb3-contrib's QRDQN.train: max over the target's mean quantiles, no weights.
            # Its policy keeps the target network in eval mode, so DrQ's shifted targets
            # would need a policy of its own (cdr.agents.modules.DrQDQNPolicy is DQN's).
            unsupported = [
                k for k in ("double_q", "dueling", "prioritized_replay") if getattr(self, k)
            ]
            if self.augmentation != "none":
                unsupported.append(f"augmentation {self.augmentation!r}")
            if unsupported:
                raise ValueError(
                    f"algorithm 'qrdqn' does not support {', '.join(unsupported)} (sb3-contrib's "
                    "QR-DQN has no double targets, dueling head, importance weights or shifted "
                    "targets): turn them off, or use algorithm: dqn"
                )
        if self.cnn_architecture != "nature" and self.augmentation != "none":
            raise ValueError(
                f"cnn_architecture {self.cnn_architecture!r} has no shifted variant: use "
                "augmentation: none, or cnn_architecture: nature"
            )
        if self.prioritized_replay and self.optimize_memory_usage:
            raise ValueError(
                "prioritized_replay needs optimize_memory_usage: false (the prioritized buffer "
                "stores next observations)"
            )
        return self


#: The paper's observation of each model: the CNN reads frames, the MLP positions.
PAPER_OBSERVATIONS: dict[str, ObservationMode] = {"cnn": "image", "mlp": "positions"}


class PretrainConfig(StrictModel):
    """``train.pretrain``: behaviour cloning on a geometric teacher's episodes before DQN
    (:mod:`cdr.learn.pretrain`; the ceiling ablation's ``pretrain`` option)."""

    teacher: Baseline2D = Field(
        "planner", description="The baseline whose decisions the network imitates."
    )
    scenarios: PositiveInt = Field(
        500,
        description="The teacher flies the first this many scenarios of the run's training "
        "split; each of its decisions is a demonstration.",
    )
    epochs: PositiveInt = Field(10, description="Passes over the demonstrations.")
    batch_size: PositiveInt = Field(64, description="Demonstrations per gradient step.")
    learning_rate: float = Field(
        1e-3, gt=0, description="Adam's learning rate for the cloning (a fresh optimizer)."
    )


class DemonstrationsConfig(StrictModel):
    """``train.demonstrations``: a geometric teacher's episodes kept in DQN's replay buffer with
    DQfD's large-margin loss on them (Hester et al., AAAI 2018; :mod:`cdr.learn.demonstrations`;
    the ceiling ablation's demonstrations option)."""

    teacher: Baseline2D = Field(
        "planner", description="The baseline whose episodes are the demonstrations."
    )
    scenarios: PositiveInt = Field(
        500,
        description="The teacher flies the first this many scenarios of the run's training "
        "split; each of its transitions is a demonstration, kept for the whole run.",
    )
    margin: float = Field(
        0.8,
        gt=0,
        description="The large-margin loss's margin between the teacher's action and any other "
        "(Hester et al.'s 0.8).",
    )
    weight: float = Field(
        1.0, ge=0, description="The large-margin loss's weight beside the TD loss (theirs: 1)."
    )
    pretrain_updates: NonNegativeInt = Field(
        1500,
        description="Gradient steps on the demonstrations alone before the first decision "
        "(DQfD's pre-training; the target network is synced every agent.target_update_interval "
        "of them); 0: none. The default is about the run's own count of updates (12,000 "
        "decisions at train_freq 8).",
    )


class TrainConfig(StrictModel):
    """The ``train`` stage: the run matrix, its budget, evaluation and checkpoints."""

    models: list[Model] = Field(
        list(MODELS), min_length=1, description="Models of the train matrix."
    )
    observations: dict[Model, ObservationMode] = Field(
        default_factory=lambda: dict(PAPER_OBSERVATIONS),
        description="The observation each model reads: the paper's image and positions, or "
        "an ego-centric mode (cnn: an image mode, image / ego_image / ssd; mlp: a vector "
        "mode, positions / ego_positions).",
    )
    intruders: list[int] = Field([1, 2, 3, 4], min_length=1, description="Intruder counts.")
    seeds: list[int] = Field([0, 1, 2], min_length=1, description="Seeds per (model, count).")
    traffic: TrafficKind = Field(
        "straight",
        description="The traffic a run trains and validates in: straight (the study's), or a "
        "traffic kind of params' traffic (manoeuvring, adsb, radar, cooperative), its fields "
        "drawn on the stored training and validation splits from each split's seed "
        "(cdr.sim.traffic.draw_traffic; the ceiling ablation's manoeuvring and radar options).",
    )
    pretrain: PretrainConfig | None = Field(
        None,
        description="Behaviour cloning on a geometric teacher's episodes before DQN "
        "(cdr.learn.pretrain; the ceiling ablation's pretrain option). Off: null.",
    )
    demonstrations: DemonstrationsConfig | None = Field(
        None,
        description="A geometric teacher's episodes in DQN's replay buffer with DQfD's "
        "large-margin loss (cdr.learn.demonstrations; the ceiling ablation's demonstrations "
        "option). Off: null.",
    )
    curriculum: list[PositiveInt] | None = Field(
        None,
        min_length=2,
        description="A curriculum over intruder counts (cdr.learn.curriculum; the ceiling "
        "ablation's curriculum option): the run's step budget in as many equal parts, each "
        "part on its count's training split, moving on at the first episode start after a "
        "part's end; the last count is the run's own (--intruders: its validation set and "
        "its name). Needs a step budget. Off: null.",
    )
    preset: Literal["paper", "tuned", "best"] = Field(
        "tuned",
        description="Agent preset: the tuning stage's ('tuned', default), Table 1's "
        "('paper'), or the ablation's winning combination on top of 'tuned' ('best').",
    )
    best_preset: str = Field(
        "reports/ablation/best.yaml",
        description="The 'best' preset's file, written by the ablation's select stage.",
    )
    timesteps: PositiveInt | dict[Model, PositiveInt] = Field(
        default_factory=lambda: {"cnn": 12_000, "mlp": 40_000},
        description="Environment steps per run: one number for every model, or one per model "
        "({cnn: ..., mlp: ...}; the MLP's step costs a tenth of the CNN's: the defaults are "
        "~550 and ~2,000 episodes).",
    )
    episodes: PositiveInt | dict[Model, PositiveInt] | None = Field(
        None,
        description="Episodes per run, instead of `timesteps` (one number, or one per model; "
        "null: the step budget). A study that must reach an episode count (the paper's "
        "figures) sets this.",
    )
    eval_every_steps: PositiveInt | dict[Model, PositiveInt] = Field(
        default_factory=lambda: {"cnn": 4_000, "mlp": 10_000},
        description="Steps between validation runs: one number, or one per model (validating "
        "the cheap MLP steps as often as the CNN's costs it a sixth of its loop).",
    )
    eval_episodes: int = Field(
        200, ge=1, description="Validation scenarios per evaluation (the first ones of val)."
    )
    eval_envs: int = Field(32, ge=1, description="Environments of the evaluation VecEnv.")
    eval_bootstrap: int = Field(
        200, ge=1, description="Bootstrap resamples of the periodic evaluations' intervals."
    )
    checkpoint_every_steps: int = Field(
        10_000, ge=1, description="Steps between checkpoints for --resume."
    )
    checkpoint_replay_buffer: bool = Field(
        True, description="Checkpoint the replay buffer too (an exact resume needs it)."
    )
    rolling_window: int = Field(
        100, ge=1, description="Episodes in the rolling success rate and CRR (figures 3-5)."
    )
    mlflow_episode_every: int = Field(
        1, ge=1, description="Log every n-th episode row to MLflow (1 = every episode)."
    )
    mlflow_flush_every: int = Field(
        50, ge=1, description="Episode rows sent to MLflow per batch (one database write each)."
    )
    sb3_log_interval: int = Field(
        20,
        ge=1,
        description=(
            "Episodes between dumps of SB3's logger (loss, exploration rate, fps) to its CSV "
            "and MLflow; SB3's default is 4."
        ),
    )
    torch_threads: int = Field(
        2, ge=1, description="torch CPU threads (DVC runs one stage at a time: both cores)."
    )
    device: Literal["auto", "cpu", "cuda"] = Field(
        "auto",
        description="Where the networks train: `auto` (CUDA when torch sees a GPU, else the "
        "CPU), `cpu` or `cuda`. The two differ only by floating-point rounding.",
    )
    channels_last: bool = Field(
        True,
        description="Run the CNN's convolutions in channels-last memory format: the same "
        "function, 1.2x faster CNN training on the README's CPU (`cdr bench train`).",
    )
    out_dir: str = Field("runs", description="Where run directories go.")
    models_dir: str = Field(
        "models",
        description="Where each run's model files go (<models_dir>/<run>/): apart from the run "
        "directory, so that the figures and the report depend on no model file.",
    )

    @model_validator(mode="after")
    def _observations_fit_the_models(self) -> TrainConfig:
        for model in self.models:
            mode = self.observation_of(model)
            kinds = CNN_OBSERVATIONS if model == "cnn" else VECTOR_OBSERVATIONS
            if mode not in kinds:
                raise ValueError(
                    f"observations.{model} is {mode!r}, which the {model} cannot read: "
                    f"expected one of {kinds}"
                )
        return self

    @model_validator(mode="after")
    def _one_teacher_and_the_demonstrations_kept(self) -> TrainConfig:
        """Refuse ``demonstrations`` beside ``pretrain`` (one way to learn from the teacher at a
        time), or without ``checkpoint_replay_buffer`` (where a resumed run finds them): here,
        so that every params file that sets them is refused when it is read, a combination of
        options (the ceiling's rule next_best) included."""
        if self.demonstrations is None:
            return self
        if self.pretrain is not None:
            raise ValueError(
                "train.demonstrations and train.pretrain are both set: each is a way to learn "
                "from the teacher (DQfD, behaviour cloning); set one of them"
            )
        if not self.checkpoint_replay_buffer:
            raise ValueError(
                "train.demonstrations keeps the teacher's transitions in the replay buffer, "
                "which a resumed run reads back from its checkpoint: set "
                "train.checkpoint_replay_buffer"
            )
        return self

    def observation_of(self, model: str) -> ObservationMode:
        """Return the observation mode ``model`` reads (the paper's if none is set)."""
        return self.observations.get(model, PAPER_OBSERVATIONS[model])  # type: ignore[arg-type]

    @model_validator(mode="after")
    def _value_for_every_model(self) -> TrainConfig:
        for key in _PER_MODEL:
            value = getattr(self, key)
            if isinstance(value, dict):
                missing = [m for m in self.models if m not in value]
                if missing:
                    raise ValueError(f"{key} has no value for model(s) {', '.join(missing)}")
        return self

    def _of(self, key: str, model: str) -> int:
        value = getattr(self, key)
        if isinstance(value, dict):
            if model not in value:
                raise ValueError(f"train.{key} has no value for model {model!r}")
            return value[model]
        return value

    def budget(self, model: str) -> int:
        """Return the environment steps of one run of ``model``."""
        return self._of("timesteps", model)

    def episode_budget(self, model: str) -> int | None:
        """Return the episodes of one run of ``model``, or None for the step budget."""
        return None if self.episodes is None else self._of("episodes", model)

    def eval_every(self, model: str) -> int:
        """Return the steps between validation runs of ``model``."""
        return self._of("eval_every_steps", model)


#: TrainConfig fields that take one value or one per model.
_PER_MODEL = ("timesteps", "episodes", "eval_every_steps")


class EvaluateConfig(StrictModel):
    """The ``evaluate`` stage: how test sets are flown and summarized."""

    n_envs: int = Field(32, ge=1, description="Environments of the evaluation VecEnv.")
    n_boot: int = Field(
        1000,
        ge=1,
        description="Bootstrap resamples of each evaluation's 95% intervals over its test "
        "episodes (per run; the report's intervals over seeds draw a fixed "
        "cdr.outputs.aggregates.N_BOOT).",
    )
    seed: int = Field(0, ge=0, description="Seed of the bootstrap resampling.")
    test_scenarios: int | None = Field(
        300, ge=1, description="Evaluate the first n test scenarios only (None: all)."
    )


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


class SearchDimension(StrictModel):
    """One hyperparameter's search range: ``choices``, or ``low``..``high`` (``log`` scale)."""

    low: float | None = Field(None, description="Lower bound (numeric ranges).")
    high: float | None = Field(None, description="Upper bound (numeric ranges).")
    log: bool = Field(False, description="Sample on a log scale.")
    choices: list[float | int | str | bool] | None = Field(
        None, min_length=1, description="Categorical choices (instead of a range)."
    )

    def contains(self, value: Any) -> bool:
        """Return whether ``value`` is one of the choices or inside the range."""
        if self.choices is not None:
            return value in self.choices
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        return self.low <= value <= self.high

    def nearest_choice(self, value: Any) -> Any:
        """Return ``value`` if Optuna can run it, else the closest of the choices.

        Optuna runs a fixed value outside a numeric range as given, but not a categorical
        value that is not one of the choices. "Closest" is by absolute difference for numbers;
        otherwise it is the first choice.
        """
        if self.choices is None or value in self.choices:
            return value
        numeric = [c for c in self.choices if _is_number(c)]
        if numeric and _is_number(value):
            return min(numeric, key=lambda c: abs(c - value))
        return self.choices[0]

    @model_validator(mode="after")
    def _range_or_choices(self) -> SearchDimension:
        ranged = self.low is not None or self.high is not None
        if ranged == (self.choices is not None):
            raise ValueError("give either choices or both low and high")
        if ranged:
            if self.low is None or self.high is None or self.low > self.high:
                raise ValueError(f"need low <= high, got low={self.low}, high={self.high}")
            if self.log and self.low <= 0:
                raise ValueError(f"a log range needs low > 0, got {self.low}")
        return self


class TuneBudget(StrictModel):
    """The tuning budget of one model."""

    n_trials: int = Field(ge=1, description="Trials of the study (split across local workers).")
    timesteps: int = Field(ge=1, description="Training steps per trial.")
    eval_every_steps: int = Field(ge=1, description="Steps between the pruner's evaluations.")
    search_space: dict[str, SearchDimension] = Field(
        default_factory=dict,
        description="This model's ranges, replacing those of tune.search_space of the same name "
        "(e.g. a cheaper model may afford more gradient work).",
    )
    enqueue: list[dict[str, float | int | str | bool]] = Field(
        default_factory=list,
        description="Points of the search space tried first in a new study (after trial 0), "
        "e.g. values known to work; each names searched parameters only, within their ranges.",
    )


def _default_search_space() -> dict[str, SearchDimension]:
    d = SearchDimension
    return {
        "learning_rate": d(low=1e-5, high=3e-2, log=True),
        "gamma": d(low=0.9, high=0.995),
        "batch_size": d(choices=[32, 64]),
        "buffer_size": d(choices=[10_000, 25_000, 50_000]),
        "learning_starts": d(choices=[500, 1000, 2000]),
        "target_update_interval": d(choices=[250, 500, 1000, 2000]),
        "train_freq": d(choices=[4, 8]),
        "eps_decay": d(low=4e-3, high=3e-2, log=True),
        "eps_threshold_episodes": d(choices=[0, 25, 50]),
        "n_steps": d(choices=[1, 3, 5]),
    }


def _default_budgets() -> dict[str, TuneBudget]:
    """Return the default profile's budgets (as params.yaml): 5 CNN and 8 MLP trials.

    Each study starts from Table 1 and the probes' point (README, Tuning); TPE proposes the
    rest (3 and 6 trials), at about 85 s per CNN trial and 10-25 s per MLP trial on 2 cores.
    """
    d = SearchDimension
    return {
        "cnn": TuneBudget(
            n_trials=5,
            timesteps=10_000,
            eval_every_steps=5000,
            search_space={"batch_size": d(choices=[64]), "train_freq": d(choices=[8])},
            enqueue=[
                {
                    "learning_rate": 2.0e-4,
                    "gamma": 0.97,
                    "batch_size": 64,
                    "buffer_size": 50_000,
                    "learning_starts": 1000,
                    "target_update_interval": 2000,
                    "train_freq": 8,
                    "eps_decay": 0.015,
                    "eps_threshold_episodes": 25,
                    "n_steps": 3,
                }
            ],
        ),
        "mlp": TuneBudget(
            n_trials=8,
            timesteps=15_000,
            eval_every_steps=5000,
            search_space={"train_freq": d(choices=[2, 4, 8]), "batch_size": d(choices=[64, 128])},
            enqueue=[
                {
                    "learning_rate": 3.0e-4,
                    "gamma": 0.97,
                    "batch_size": 128,
                    "buffer_size": 50_000,
                    "learning_starts": 1000,
                    "target_update_interval": 1000,
                    "train_freq": 2,
                    "eps_decay": 0.015,
                    "eps_threshold_episodes": 25,
                    "n_steps": 3,
                }
            ],
        ),
    }


class TuneConfig(StrictModel):
    """The ``tune`` stage: one Optuna study per model (seeded multivariate TPE, median pruner)."""

    best_params_dir: str = Field(
        "reports/tuned", description="<dir>/<model>.yaml holds the best parameters (tuned preset)."
    )
    summary_dir: str = Field(
        "reports/metrics/tune", description="<dir>/<model>.json summarizes each study."
    )
    storage: str = Field(
        "sqlite:///optuna.db",
        description="Optuna storage: sqlite:///FILE, journal:FILE, or postgresql://...",
    )
    intruders: int = Field(1, ge=1, description="Intruder count the trials train on.")
    seed: int = Field(0, ge=0, description="Seed of the TPE sampler (worker i uses seed + i).")
    train_seed: int = Field(0, ge=0, description="Seed of every trial's training run.")
    eval_episodes: int = Field(100, ge=1, description="Validation scenarios per evaluation.")
    n_workers: int = Field(1, ge=1, description="Local worker processes.")
    enqueue_paper_preset: bool = Field(
        True, description="Run the params.yaml agent (Table 1) as trial 0 of a new study."
    )
    sampler_startup_trials: int = Field(
        2,
        ge=0,
        description=(
            "TPE: finished trials (enqueued ones included) before TPE models the results; "
            "until then it samples at random. Optuna's default, 10, exceeds a small budget, "
            "where it would leave every trial that is not enqueued random."
        ),
    )
    pruner_startup_trials: int = Field(
        3, ge=0, description="Median pruner: completed trials before any trial can be pruned."
    )
    n_warmup_evaluations: int = Field(
        1, ge=0, description="Median pruner: evaluations of a trial before it can be pruned."
    )
    tie_break_weight: float = Field(
        1e-3,
        gt=0,
        description=(
            "Objective = success_rate + weight * crr: success first, CRR breaks ties (success "
            "rates move in steps of 1/eval_episodes, larger than the weight)."
        ),
    )
    models: dict[Model, TuneBudget] = Field(
        default_factory=_default_budgets,
        description="Budget per model.",
    )
    search_space: dict[str, SearchDimension] = Field(
        default_factory=_default_search_space,
        description="AgentConfig fields searched, with their ranges.",
    )

    @model_validator(mode="after")
    def _known_fields(self) -> TuneConfig:
        unknown = sorted(set(self.search_space) - set(AgentConfig.model_fields))
        if unknown:
            raise ValueError(
                f"search_space names unknown agent parameters {unknown}; "
                f"expected AgentConfig fields"
            )
        for model, budget in self.models.items():
            unknown = sorted(set(budget.search_space) - set(self.search_space))
            if unknown:
                raise ValueError(
                    f"models.{model}.search_space names {unknown}, which tune.search_space "
                    "does not search (a model may narrow or widen a range, not add one)"
                )
            space = self.space_of(model)
            for i, point in enumerate(budget.enqueue):
                for name, value in point.items():
                    where = f"models.{model}.enqueue[{i}].{name}"
                    if name not in space:
                        raise ValueError(f"{where} is not a searched parameter")
                    if not space[name].contains(value):
                        raise ValueError(f"{where} = {value!r} is outside its search range")
        return self

    def space_of(self, model: str) -> dict[str, SearchDimension]:
        """Return the search space of ``model``: tune.search_space with its own ranges."""
        budget = self.models.get(model)
        return {**self.search_space, **(budget.search_space if budget else {})}


class Params(StrictModel):
    """The whole ``params.yaml``."""

    profile: str = Field(
        "default", min_length=1, description="Name of this parameter set (shown in the report)."
    )
    baselines: list[
        Literal[
            "direct",
            "mvp",
            "mvp_turn",
            "planner",
            "mvp_erratum",
            "mvp_turn_erratum",
            "mvp_vertical",
            "mvp_both",
        ]
    ] = Field(
        ["direct", "mvp", "mvp_turn", "planner"],
        description="Geometric baselines evaluated on the test sets (mvp_erratum and "
        "mvp_turn_erratum: mvp and mvp_turn with BlueSky's erratum factor; mvp_vertical and "
        "mvp_both climb and descend: a 3-D world's, with an altitude action set).",
    )
    env: EnvConfig = Field(default_factory=EnvConfig)
    scenarios: ScenarioConfig = Field(default_factory=ScenarioConfig)
    scenarios_3d: VerticalScenarioConfig = Field(
        default_factory=VerticalScenarioConfig,
        description="The vertical fields of the 3-D traffic (issue 24; read only by 3-D sets).",
    )
    generate: GenerateConfig = Field(default_factory=GenerateConfig)
    traffic: TrafficSetsConfig = Field(default_factory=TrafficSetsConfig)
    agent: AgentConfig = Field(default_factory=AgentConfig)
    train: TrainConfig = Field(default_factory=TrainConfig)
    evaluate: EvaluateConfig = Field(default_factory=EvaluateConfig)
    tune: TuneConfig = Field(default_factory=TuneConfig)

    @model_validator(mode="after")
    def _a_3d_world_has_its_own_sets(self) -> Params:
        default_2d = GenerateConfig.model_fields["out_dir"].default
        if self.env.vertical is not None and self.generate.out_dir == default_2d:
            raise ValueError(
                f"env.vertical makes the world 3-D, but generate.out_dir is {default_2d!r}, the "
                "2-D sets' folder: give the 3-D sets a folder of their own (data/scenarios_3d)"
            )
        return self

    @model_validator(mode="after")
    def _traffic_kinds_are_2d(self) -> Params:
        if self.train.traffic != "straight" and self.env.vertical is not None:
            raise ValueError(
                f"train.traffic is {self.train.traffic!r}, but the traffic kinds are 2-D and "
                "env.vertical makes the world 3-D: train.traffic: straight there"
            )
        return self

    @model_validator(mode="after")
    def _augmentation_needs_images(self) -> Params:
        if self.agent.augmentation == "none":
            return self
        vectors = {
            m: self.train.observation_of(m)
            for m in self.train.models
            if not is_image_observation(self.train.observation_of(m))
        }
        if vectors:
            raise ValueError(
                f"agent.augmentation {self.agent.augmentation!r} shifts image observations, "
                f"but train.observations gives {vectors} (vectors): use augmentation: none, "
                "or train only image models (train.models: [cnn])"
            )
        for m in self.train.models:
            why = shift_conflict(self.agent.augmentation, self.train.observation_of(m), m)
            if why is not None:
                raise ValueError(why)
        return self

    @model_validator(mode="after")
    def _speed_bounds_hold_the_scenarios(self) -> Params:
        sp, sc = self.env.speed, self.scenarios
        if self.env.actions == "heading_speed" and not (
            sp.min_px_per_step <= sc.own_speed_min and sc.own_speed_max <= sp.max_px_per_step
        ):
            raise ValueError(
                f"env.speed: min_px_per_step ({sp.min_px_per_step}) <= scenarios.own_speed_min "
                f"({sc.own_speed_min}) and scenarios.own_speed_max ({sc.own_speed_max}) <= "
                f"max_px_per_step ({sp.max_px_per_step}) are needed with heading_speed actions"
            )
        return self


class ConfigError(ValueError):
    """A params file that cannot be used; the message names the file and the offending key."""


#: The image observations whose meaning survives a small translation, which random-shift
#: augmentation assumes (DrQ: Kostrikov, Yarats and Fergus, 2020). The paper's image is drawn in
#: a fixed, north-up frame, where a shifted frame is the same encounter a few pixels away. The
#: ego image anchors the ownship at its centre, heading up, and in the solution space diagram a
#: pixel is a velocity, with the ownship's own at the centre: a shift moves the ownship off its
#: anchor (in the diagram, to another velocity), which is another situation.
SHIFT_INVARIANT: tuple[str, ...] = ("image",)


def shift_conflict(augmentation: str, observation: str, model: str) -> str | None:
    """Return why ``augmentation`` cannot work on ``model``'s ``observation``, or None.

    One rule today: random shift on an image anchored at the ownship (:data:`SHIFT_INVARIANT`).
    :class:`Params` refuses it, so ``cdr train`` and the ablation refuse the same pairs.
    """
    if augmentation == "random_shift" and observation not in SHIFT_INVARIANT:
        return (
            f"agent.augmentation 'random_shift' assumes a translation-invariant image, but "
            f"train.observations.{model} is {observation!r}, anchored at the ownship: use "
            f"augmentation: none, or observations.{model} in {list(SHIFT_INVARIANT)}"
        )
    return None


def _format_validation_error(source: str, err: ValidationError) -> str:
    lines = [f"invalid parameters in {source}:"]
    for e in err.errors():
        key = ".".join(str(p) for p in e["loc"]) or "<root>"
        value = e.get("input")
        shown = "" if isinstance(value, dict) else f" (got {value!r})"
        lines.append(f"  {key}: {e['msg']}{shown}")
    return "\n".join(lines)


def validate(model: type[StrictModel], data: Any, source: str = "parameters") -> Any:
    """Return ``model`` validated from ``data``, or raise :class:`ConfigError` naming the keys."""
    try:
        return model.model_validate(data if data is not None else {})
    except ValidationError as err:
        raise ConfigError(_format_validation_error(source, err)) from None


def merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Return ``base`` with ``overrides`` merged in, mapping by mapping (a new dict)."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    """Return the leaves of nested mappings by dotted key (``{"agent.double_q": True}``).

    An empty mapping has no leaves: it sets nothing, as :func:`merge` merges it."""
    if not isinstance(data, dict):
        return {prefix[:-1]: data}
    out: dict[str, Any] = {}
    for key, value in data.items():
        out.update(flatten(value, f"{prefix}{key}."))
    return out


def read_yaml(
    path: str | Path, what: str = "params file", holds: str = "a mapping of sections"
) -> dict[str, Any]:
    """Return the mapping in the YAML file ``path`` (empty for an empty file), or refuse.

    The errors name the file: ``what`` it is when it is missing, what it ``holds`` when it is
    not a mapping, and the parser's message when it is not YAML.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{path} is not valid YAML: {err}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must hold {holds}, got {type(data).__name__}")
    return data


#: Top-level key of a params file that extends another: the path of the file it extends,
#: relative to its own folder. Its other keys override that file's, mapping by mapping.
EXTENDS = "extends"


def read_params_data(path: str | Path) -> dict[str, Any]:
    """Return the params mapping of ``path``, with the chain of files it ``extends`` resolved.

    A study's params file (``studies/paper/params.yaml``) states only what differs from the
    default: ``extends: ../../params.yaml`` and the keys it changes. A cycle is refused.
    """
    chain: list[Path] = []
    layers: list[dict[str, Any]] = []
    current: Path | None = Path(path)
    while current is not None:
        resolved = current.resolve()
        if resolved in chain:
            raise ConfigError(f"{path}: `{EXTENDS}` goes round in a circle through {current}")
        chain.append(resolved)
        data = read_yaml(current)
        parent = data.pop(EXTENDS, None)
        if parent is not None and not isinstance(parent, str):
            raise ConfigError(f"{current}: `{EXTENDS}` must be a path, got {parent!r}")
        layers.append(data)
        current = current.parent / parent if parent is not None else None
    data: dict[str, Any] = {}
    for layer in reversed(layers):
        data = merge(data, layer)
    return data


def load_params(path: str | Path = "params.yaml") -> Params:
    """Return the validated :class:`Params` read from ``path`` (and the files it extends)."""
    return validate(Params, read_params_data(path), source=str(path))
