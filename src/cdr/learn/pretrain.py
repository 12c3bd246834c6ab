"""Behaviour-cloning pre-training on a geometric teacher's episodes, then DQN (``train.pretrain``;
the ceiling ablation's ``pretrain`` option, issue 25; docs/traffic.md).

Before its first step a run can learn to imitate a teacher (by default the receding-horizon
``planner``): the teacher flies the first ``train.pretrain.scenarios`` scenarios of the run's own
training split, in the run's own environment and observation, and every decision it takes is a
demonstration, the observation the agent would have seen then and the teacher's action. The
Q-network is then fitted to them as a classifier, its Q-values the logits of a cross-entropy
loss (behaviour cloning), for ``epochs`` passes in shuffled mini-batches with Adam at the
option's own learning rate, and the target network is set to the result. DQN then trains as
it would have from a random network: the same budget of decisions, the same exploration
schedule and the same replay buffer, which holds only the agent's own transitions. The
teacher's cost is paid in each run before its first decision, outside the run's budget (which
counts the agent's decisions), and it is measured: the summary's ``pretrain`` entry holds
the demonstrations, the teacher's own success rate on them, the imitation's accuracy on them
before and after, and the seconds each part took.

Decisions that are left open and are the module's (and the option's) reading of "behaviour
cloning pre-training, then DQN": cross-entropy on the Q-values (not DQfD's margin loss, which
is the ``demonstrations`` option's); the optimizer is a fresh Adam, not the run's (whose state
stays that of a new run); the demonstrations are kept in memory, not in the replay buffer.
The shuffles draw from the run's seed, so that a run is reproducible on one machine.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from cdr.agents.wrappers import learned_reward_wrapper
from cdr.common.config import Params, PretrainConfig
from cdr.sim.baselines import make_baseline
from cdr.sim.env import ConflictEnv, action_index
from cdr.sim.scenarios import ScenarioSet
from cdr.sim.traffic import TrafficSet


@dataclass(frozen=True)
class Demonstrations:
    """A teacher's decisions: the observations the agent would have seen, and its actions."""

    observations: NDArray
    actions: NDArray[np.int64]
    episodes: int
    successes: int

    def __len__(self) -> int:
        return len(self.actions)


@dataclass(frozen=True)
class Transitions:
    """A teacher's transitions in episode order, as the agent's replay buffer stores its own."""

    observations: NDArray
    next_observations: NDArray
    actions: NDArray[np.int64]
    rewards: NDArray[np.float32]
    terminated: NDArray[np.bool_]
    truncated: NDArray[np.bool_]
    episodes: int
    successes: int

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def decisions(self) -> Demonstrations:
        """The transitions as decisions (observation, action), the ones behaviour cloning fits."""
        return Demonstrations(self.observations, self.actions, self.episodes, self.successes)


def teacher_transitions(
    scenarios: ScenarioSet | TrafficSet,
    n_intruders: int,
    observation: str,
    params: Params,
    teacher: str,
    reward_scale: float = 1.0,
    action_change_penalty: float = 0.0,
) -> Transitions:
    """Fly ``teacher`` on every scenario of ``scenarios`` in the run's environment, with the
    learned reward of ``reward_scale`` and ``action_change_penalty`` (the agent's; by default
    the environment's own), and return each of its transitions."""
    env_cfg = params.env
    policy = make_baseline(teacher, env_cfg.world, env_cfg.vertical, env_cfg.actions)
    conflict = ConflictEnv(n_intruders, observation, config=env_cfg, scenarios=scenarios)
    env = learned_reward_wrapper(conflict, reward_scale, action_change_penalty)
    rows: dict[str, list[Any]] = {k: [] for k in ("obs", "next", "action", "reward", "end", "cut")}
    successes = 0
    try:
        for i in range(len(scenarios)):
            obs, _ = env.reset(options={"scenario": scenarios[i]})
            while True:
                action = action_index(env_cfg.actions, policy.act(conflict.traffic()))
                next_obs, reward, terminated, truncated, info = env.step(action)
                for key, value in zip(
                    rows, (obs, next_obs, action, reward, terminated, truncated), strict=True
                ):
                    rows[key].append(value)
                if terminated or truncated:
                    successes += int(bool(info["episode_metrics"]["success"]))
                    break
                obs = next_obs
    finally:
        env.close()
    return Transitions(
        observations=np.stack(rows["obs"]),
        next_observations=np.stack(rows["next"]),
        actions=np.asarray(rows["action"], dtype=np.int64),
        rewards=np.asarray(rows["reward"], dtype=np.float32),
        terminated=np.asarray(rows["end"], dtype=bool),
        truncated=np.asarray(rows["cut"], dtype=bool),
        episodes=len(scenarios),
        successes=successes,
    )


def demonstrations(
    scenarios: ScenarioSet | TrafficSet,
    n_intruders: int,
    observation: str,
    params: Params,
    teacher: str,
) -> Demonstrations:
    """Fly ``teacher`` on every scenario of ``scenarios`` in the run's environment and return
    its decisions, each with the observation that the agent would have seen at it."""
    return teacher_transitions(scenarios, n_intruders, observation, params, teacher).decisions


def _q_values(model: Any, observations: NDArray) -> torch.Tensor:
    tensor, _ = model.policy.obs_to_tensor(observations)
    return model.q_net(tensor)


def accuracy(model: Any, demos: Demonstrations, batch_size: int = 256) -> float:
    """Return the share of ``demos``' decisions whose action is the model's greedy one."""
    agree = 0
    with torch.no_grad():
        for start in range(0, len(demos), batch_size):
            q = _q_values(model, demos.observations[start : start + batch_size])
            greedy = q.argmax(dim=1).cpu().numpy()
            agree += int(np.count_nonzero(greedy == demos.actions[start : start + batch_size]))
    return agree / len(demos)


def behaviour_clone(model: Any, demos: Demonstrations, cfg: PretrainConfig, seed: int) -> dict:
    """Fit ``model``'s Q-network to ``demos`` (cross-entropy on its Q-values), set its target
    network to the result, and return what was done (for the run's summary)."""
    if len(demos) == 0:
        raise ValueError("train.pretrain: the teacher made no decision to imitate")
    before = accuracy(model, demos)
    q_net = model.q_net
    optimizer = torch.optim.Adam(q_net.parameters(), lr=cfg.learning_rate)
    loss_fn = nn.CrossEntropyLoss()
    rng = np.random.default_rng(seed)
    actions = torch.as_tensor(demos.actions, device=model.device)
    model.policy.set_training_mode(True)
    losses = []
    for _ in range(cfg.epochs):
        order = rng.permutation(len(demos))
        epoch_loss = 0.0
        for start in range(0, len(demos), cfg.batch_size):
            batch = order[start : start + cfg.batch_size]
            loss = loss_fn(_q_values(model, demos.observations[batch]), actions[batch])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            epoch_loss += float(loss.detach()) * len(batch)
        losses.append(epoch_loss / len(demos))
    model.policy.set_training_mode(False)
    model.q_net_target.load_state_dict(q_net.state_dict())
    return {
        "accuracy_before": before,
        "accuracy_after": accuracy(model, demos),
        "loss_per_epoch": losses,
    }


def pretrain(model: Any, scenarios: ScenarioSet | TrafficSet, n_intruders: int, observation: str,
             params: Params, seed: int) -> dict:  # fmt: skip
    """Run ``params.train.pretrain`` on ``model`` (a new DQN) from its training split's first
    scenarios; return the summary's ``pretrain`` entry."""
    cfg = params.train.pretrain
    if cfg is None:
        raise ValueError("train.pretrain is not set")
    if not hasattr(model, "q_net"):
        raise ValueError(
            f"train.pretrain clones into a DQN's Q-network; {type(model).__name__} has none "
            "(agent.algorithm must be dqn)"
        )
    started = time.perf_counter()
    demos = demonstrations(
        scenarios.head(cfg.scenarios), n_intruders, observation, params, cfg.teacher
    )
    flown = time.perf_counter()
    fitted = behaviour_clone(model, demos, cfg, seed)
    return {
        "teacher": cfg.teacher,
        "scenarios": demos.episodes,
        "teacher_success_rate": demos.successes / demos.episodes,
        "demonstrations": len(demos),
        **fitted,
        "teacher_seconds": round(flown - started, 3),
        "clone_seconds": round(time.perf_counter() - flown, 3),
    }
