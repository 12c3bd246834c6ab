"""Benchmarks: environment and training throughput (``cdr bench ...``). Not timed tests."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cdr.common.config import (
    EnvConfig,
    ObservationMode,
    Params,
    ScenarioConfig,
    VerticalConfig,
    VerticalScenarioConfig,
)
from cdr.sim.env import ACTIONS_OF, Action, ConflictEnv, action_index
from cdr.sim.scenarios import ScenarioSet, generate_scenarios
from cdr.sim.scenarios_3d import generate_scenarios_3d
from cdr.sim.traffic import TrafficSet

if TYPE_CHECKING:  # annotations only: the evaluation layer imports SB3
    from cdr.learn.evaluation import Predictor
    from cdr.sim.baselines import Baseline

#: Decisions per episode of the trivial environment (about a nominal flight).
_TRIVIAL_EPISODE = 20
#: Environment steps of the untimed warm-up after learning starts.
_WARMUP_STEPS = 200
#: Scenarios pre-generated per benchmark, so that resets replay stored traffic like training does.
_BENCH_SCENARIOS = 256
#: Observation modes ``cdr bench env`` measures: the paper's two, then the ego-centric ones
#: (issue 11), each to stay within twice the cost of ``image``.
BENCH_OBSERVATIONS = ("positions", "image", "ego_image", "ssd", "ego_positions")
#: The action set of ``cdr bench env --vertical``'s 3-D world (its 2-D world keeps params').
BENCH_ACTIONS_3D = "heading_altitude"


def cpu_model() -> str:
    """Return the CPU's model name as ``lscpu`` gives it (what absolute timings are quoted
    beside), or the platform's processor string where ``lscpu`` is missing."""
    import platform
    import shutil
    import subprocess

    if shutil.which("lscpu"):
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            if line.strip().startswith("Model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine() or "?"


@dataclass(frozen=True)
class EnvBenchResult:
    """Throughput of one (observation mode, intruder count) configuration."""

    observation: str
    n_intruders: int
    steps: int
    episodes: int
    seconds: float
    #: ``"2-D"`` or ``"3-D"``: the world it ran in.
    world: str = "2-D"

    @property
    def steps_per_second(self) -> float:
        """Return environment steps (decisions) per second, resets included."""
        return self.steps / self.seconds


def bench_env(
    observation: str,
    n_intruders: int,
    steps: int = 20_000,
    seed: int = 0,
    env_config: EnvConfig | None = None,
    generator: ScenarioConfig | None = None,
    vertical_generator: VerticalScenarioConfig | None = None,
) -> EnvBenchResult:
    """Return the single-process throughput of ``ConflictEnv`` under random actions.

    Actions are drawn up front (mostly DIRECT, as a trained agent flies, else any other action
    of the set: a turn, and in 3-D a climb or a descent), so the loop measures the
    environment, resets included, not the random number generator. In a 3-D world
    (``env_config.vertical``) the scenarios are 3-D ones (``vertical_generator``'s draw).
    """
    cfg = env_config or EnvConfig()
    gen = generator or ScenarioConfig()
    if cfg.vertical is None:
        scenarios = generate_scenarios(_BENCH_SCENARIOS, n_intruders, seed, gen, cfg.world)
    else:
        scenarios = generate_scenarios_3d(
            _BENCH_SCENARIOS, n_intruders, seed, gen, vertical_generator, cfg.world, cfg.vertical
        )
    env = ConflictEnv(n_intruders, observation, config=cfg, generator=gen, scenarios=scenarios)
    rng = np.random.default_rng(seed)
    direct = action_index(cfg.actions, Action.DIRECT)
    others = np.array([i for i in range(len(ACTIONS_OF[cfg.actions])) if i != direct])
    draws = others[rng.integers(0, len(others), steps)]
    actions = np.where(rng.random(steps) < 0.7, direct, draws).tolist()
    env.reset(seed=seed)
    episodes = 0
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            episodes += 1
            env.reset()
    seconds = time.perf_counter() - start
    world = "2-D" if cfg.vertical is None else "3-D"
    return EnvBenchResult(observation, n_intruders, steps, episodes, seconds, world)


def bench_env_worlds(
    observation: str,
    n_intruders: int,
    steps: int,
    env_config: EnvConfig,
    generator: ScenarioConfig,
    vertical_generator: VerticalScenarioConfig,
    seed: int = 0,
) -> tuple[EnvBenchResult, EnvBenchResult]:
    """Return one mode's throughput in the 2-D world and in the 3-D one, measured in turn.

    The 2-D world is ``env_config`` without its vertical part; the 3-D one has it (params'
    ``env.vertical``, or the default :class:`VerticalConfig` where params are 2-D) and the
    :data:`BENCH_ACTIONS_3D` action set. Both fly the same horizontal traffic (a 3-D set's
    horizontal part is the 2-D set of its seed), so their ratio is the cost of the third
    dimension alone. Every mode has a 3-D form (:data:`OBSERVATIONS_3D`).
    """
    flat = env_config.model_copy(update={"vertical": None})
    deep = env_config.model_copy(
        update={"vertical": env_config.vertical or VerticalConfig(), "actions": BENCH_ACTIONS_3D}
    )
    two = bench_env(observation, n_intruders, steps, seed, flat, generator)
    three = bench_env(observation, n_intruders, steps, seed, deep, generator, vertical_generator)
    return two, three


def _trivial_env(observation_space, episode_length: int):
    """Return a gymnasium env with the given observation space and no dynamics to speak of."""
    import gymnasium as gym

    class TrivialEnv(gym.Env):
        def __init__(self) -> None:
            self.observation_space = observation_space
            self.action_space = gym.spaces.Discrete(4)
            self._obs = np.zeros(observation_space.shape, dtype=observation_space.dtype)
            self._t = 0

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            self._t = 0
            return self._obs.copy(), {}

        def step(self, action):
            self._t += 1
            return self._obs.copy(), 0.0, self._t >= episode_length, False, {}

    return TrivialEnv()


@dataclass(frozen=True)
class TrainBenchResult:
    """Training throughput of the project's loop beside bare SB3 on a trivial environment."""

    model: str
    preset: str
    timesteps: int
    #: The memory format of the CNN's convolutions: ``channels_last`` or ``default``.
    memory_format: str
    #: Steps per second of SB3's ``learn`` inside ``cdr train``: the training loop with the
    #: project's environment, episode CSV, MLflow logging, callbacks and periodic validation.
    loop_steps_per_second: float
    #: Steps per second of the whole ``cdr train`` call: the loop plus loading the scenarios,
    #: building the model, opening the MLflow run, the final validation and the artifacts.
    run_steps_per_second: float
    #: Steps per second of ``learn`` of a bare SB3 ``DQN`` with the same settings.
    bare_steps_per_second: float
    #: Measurements of each (bare SB3, then ``cdr train``, in turn); the rates are their medians.
    repeats: int = 1

    @property
    def ratio(self) -> float:
        """Return the training loop's throughput as a fraction of bare SB3's (the target)."""
        return self.loop_steps_per_second / self.bare_steps_per_second

    @property
    def run_ratio(self) -> float:
        """Return the whole run's throughput as a fraction of bare SB3's."""
        return self.run_steps_per_second / self.bare_steps_per_second


def bench_train(
    model: str,
    timesteps: int,
    params,
    workdir,
    preset: str | None = None,
    repeats: int = 1,
) -> TrainBenchResult:
    """Return the training throughput of ``cdr train`` and of bare SB3, measured in one run.

    With ``repeats`` > 1 the two are measured in turn that many times and each rate is the
    median: on a shared 2-core machine bare SB3 alone varied by 13% between two runs, more than
    the difference being measured.

    Both use the same DQN settings (the ``preset``'s, by default ``params.train.preset``, what
    the study trains; ``params.train.torch_threads`` threads, ``train.device`` and
    ``train.channels_last``)
    after one untimed warm-up of torch. The target compares the two ``learn`` calls: the
    project's with its environment, Monitor, episode CSV, MLflow logging, progress bar,
    checkpoints and periodic validation, against bare SB3's ``DQN(policy)`` on an environment
    that returns zeros (episodes of about a nominal flight's length). The whole ``cdr train``
    call, set-up and final evaluation included, is reported beside it.
    """
    import os
    from pathlib import Path

    import torch
    from stable_baselines3 import DQN

    from cdr.agents import load_preset, policy_kwargs, policy_name
    from cdr.agents.presets import resolve_device
    from cdr.learn.tracking import setup_experiment
    from cdr.learn.training import EXPERIMENT, RunSpec, train, tuned_params_path
    from cdr.sim.env import ConflictEnv

    workdir = Path(workdir)
    preset = preset or params.train.preset
    os.environ.setdefault("MLFLOW_TRACKING_URI", f"sqlite:///{workdir / 'mlflow.db'}")
    # Create the store before timing: its one-time schema set-up is not part of a run.
    setup_experiment(EXPERIMENT)
    torch.set_num_threads(params.train.torch_threads)
    space = ConflictEnv(1, params.train.observation_of(model), config=params.env).observation_space
    a = load_preset(preset, model, tuned_params_path(params, model), params.agent.model_dump())

    def bare_dqn() -> DQN:
        return DQN(
            policy_name(model),
            _trivial_env(space, episode_length=_TRIVIAL_EPISODE),
            learning_rate=a.learning_rate,
            buffer_size=a.buffer_size,
            learning_starts=a.learning_starts,
            batch_size=a.batch_size,
            gamma=a.gamma,
            train_freq=a.train_freq,
            gradient_steps=a.gradient_steps,
            target_update_interval=a.target_update_interval,
            n_steps=a.n_steps,
            policy_kwargs=policy_kwargs(model, channels_last=params.train.channels_last),
            seed=0,
            device=resolve_device(params.train.device),
        )

    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    # Warm up torch once, so that neither measurement pays for its first use.
    bare_dqn().learn(a.learning_starts + _WARMUP_STEPS)

    bare_sps, loop_sps, run_sps = [], [], []
    for i in range(repeats):
        bare = bare_dqn()
        start = time.perf_counter()
        bare.learn(timesteps)
        bare_sps.append(timesteps / (time.perf_counter() - start))

        spec = RunSpec(
            model=model,
            n_intruders=1,
            seed=0,
            preset=preset,
            timesteps=timesteps,
            out=workdir / f"bench_{model}_{i}",
        )
        result = train(spec, params, progress=True)
        loop_sps.append(timesteps / result.learn_seconds)
        run_sps.append(timesteps / result.seconds)
    return TrainBenchResult(
        model,
        preset,
        timesteps,
        memory_format="channels_last" if params.train.channels_last else "default",
        loop_steps_per_second=float(np.median(loop_sps)),
        run_steps_per_second=float(np.median(run_sps)),
        bare_steps_per_second=float(np.median(bare_sps)),
        repeats=repeats,
    )


@dataclass(frozen=True)
class DecisionBenchResult:
    """The wall time of one greedy decision of one policy at one intruder count."""

    policy: str
    n_intruders: int
    #: Whether it is the learned policy (else a geometric one).
    learned: bool
    #: Scenarios flown (each to its end) and the decisions timed in them.
    episodes: int
    decisions: int
    #: Milliseconds per decision: the median and the 90th percentile.
    median_ms: float
    p90_ms: float
    #: A learned policy's two parts (medians, ms): the network's forward pass (batch 1), and
    #: the environment step that builds its next observation (its kinematics, about 0.03 ms,
    #: counted against the policy). None for a geometric policy, whose decision is its
    #: ``act`` on the traffic picture.
    network_ms: float | None = None
    observation_ms: float | None = None


def bench_decisions(
    policy: Baseline | Predictor,
    name: str,
    scenarios: ScenarioSet | TrafficSet,
    observation: ObservationMode,
    env_config: EnvConfig,
    episodes: int,
) -> DecisionBenchResult:
    """Return the decision time of ``policy`` flown greedily on the first ``episodes``
    scenarios of ``scenarios`` (every episode to its end).

    A geometric policy (``act(traffic)``, :mod:`cdr.sim.baselines`) is timed over ``act`` on
    :meth:`~cdr.sim.env.ConflictEnv.traffic`, the picture it reads. A learned one (``predict``)
    is timed over what a deployed network pays per decision from the state: its forward pass
    on the observation (``predict``, deterministic, batch 1) plus the environment step that
    builds the next observation in its ``observation`` mode.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    n = min(episodes, len(scenarios))
    learned = not hasattr(policy, "act")
    decision, network, step = [], [], []
    clock = time.perf_counter
    env = ConflictEnv(scenarios.n_intruders, observation, config=env_config, scenarios=scenarios)
    try:
        for i in range(n):
            obs, _ = env.reset(options={"scenario": scenarios[i]})
            done = False
            while not done:
                start = clock()
                if learned:
                    action, _ = policy.predict(obs, deterministic=True)
                    action = int(action)
                else:
                    action = action_index(env_config.actions, policy.act(env.traffic()))
                chosen = clock()
                obs, _, terminated, truncated, _ = env.step(action)
                stepped = clock()
                done = terminated or truncated
                network.append(chosen - start)
                step.append(stepped - chosen)
                decision.append((stepped - start) if learned else (chosen - start))
    finally:
        env.close()
    ms = np.asarray(decision) * 1e3
    return DecisionBenchResult(
        policy=name,
        n_intruders=scenarios.n_intruders,
        learned=learned,
        episodes=n,
        decisions=len(ms),
        median_ms=float(np.median(ms)),
        p90_ms=float(np.percentile(ms, 90)),
        network_ms=float(np.median(network) * 1e3) if learned else None,
        observation_ms=float(np.median(step) * 1e3) if learned else None,
    )


def trained_policy(model: Path, params: Params, network: str | None = None):
    """Return ``(agent, observation)`` of the trained model zip ``model``: the network of the
    run.json beside it (a bare zip: ``network``, else the CNN) and its observation
    (:func:`cdr.learn.evaluation.trained_agent`, which refuses other actions than
    ``params.env.actions``). ValueError for an unknown network."""
    from cdr.learn.evaluation import trained_agent

    agent, observation, _ = trained_agent(model, network, params, "time")
    return agent, observation


def decision_record(
    model: Path,
    params: Params,
    counts: list[int],
    baselines: list[str],
    episodes: int,
    network: str | None = None,
) -> dict:
    """Return ``cdr bench decision``'s record: this machine (CPU model, cores, torch threads),
    what was timed, and one :class:`DecisionBenchResult` (as a mapping) per policy and count:
    the model, then each of ``baselines``, on the same first ``episodes`` test scenarios of
    each count (``params.generate.out_dir``)."""
    import os

    import torch
    from tqdm import tqdm

    from cdr.sim.baselines import make_baseline
    from cdr.sim.scenarios import dataset_path
    from cdr.sim.scenarios_3d import load_scenario_set

    agent, observation = trained_policy(model, params, network)
    env = params.env
    geometric = {b: make_baseline(b, env.world, env.vertical, env.actions) for b in baselines}
    sets = {n: load_scenario_set(dataset_path(params.generate.out_dir, "test", n), env)
            for n in counts}  # fmt: skip
    results = []
    for n in tqdm(counts, desc="decision time", unit="count"):
        runs = [(observation, agent, model.parent.name)]
        runs += [("positions", policy, name) for name, policy in geometric.items()]
        for mode, policy, name in runs:
            result = bench_decisions(policy, name, sets[n], mode, env, episodes)
            results.append(dataclasses.asdict(result))
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "model": str(model),
        "observation": observation,
        "episodes": episodes,
        "results": results,
    }
