"""A geometric teacher's episodes in DQN's replay buffer with DQfD's large-margin loss on them
(``train.demonstrations``; the ceiling ablation's ``demonstrations`` option, issue 25;
docs/traffic.md).

Deep Q-learning from Demonstrations (DQfD; Hester et al., AAAI 2018) keeps a teacher's
transitions in the replay buffer for good and adds, on them, a supervised large-margin loss
that pushes the teacher's action's value above every other's by a margin. Here, before its first
decision a run flies the teacher (by default the receding-horizon ``planner``) on the first
``train.demonstrations.scenarios`` scenarios of its own training split, in its own environment,
observation and learned reward (``agent.reward_scale``, ``agent.action_change_penalty``), and
keeps each of its transitions (observation, action, reward, next observation, end) in the
run's replay buffer (:class:`cdr.agents.replay.DemonstrationReplayBuffer`). Every gradient step
then adds, on the batch's demonstrations, ``weight`` times the large-margin loss
(:func:`cdr.agents.dqn.large_margin_loss`, ``margin``) to the base's n-step TD loss. Before
the first decision the network takes ``pretrain_updates`` gradient steps on the demonstrations
alone (DQfD's pre-training), the target network set to it every ``agent.target_update_interval``
steps and at the end. The teacher's cost is paid before the first decision, outside the run's
budget, and measured: the summary's ``demonstrations`` entry holds the demonstrations, the
teacher's success rate on them, the network's agreement with the teacher's actions before and
after the pre-training, and the seconds each part took.

Decisions left open by the paper and the plan ("its episodes on the training split in the replay
buffer with DQfD's large-margin loss (margin 0.8, weight 1.0) on them"), the module's and the
option's, fixed with its code before any of its runs:

* a batch draws uniformly over the agent's transitions and the demonstrations together; DQfD
  draws with prioritized replay and a bonus for demonstrations, but the base's buffer is
  uniform, and the option departs from the base in the demonstrations only;
* no L2 regularization (DQfD's 1e-5) and no separate 10-step loss: the base's loss is its
  n-step TD loss (``agent.n_steps``), on the demonstrations too;
* the pre-training takes 1,500 updates by default, about the run's own count (12,000 decisions
  at ``train_freq`` 8), not DQfD's 750,000 on Atari; it uses the run's own optimizer, whose
  state goes on into the run (the same learner's first phase, as in DQfD);
* the demonstrations are those that the ``pretrain`` option clones (the same teacher, scenarios
  and environment), so that the two options learn from the same data.

A resumed run finds its demonstrations in the replay buffer's checkpoint, so the option needs
``train.checkpoint_replay_buffer``; the pre-training is not repeated.
"""

from __future__ import annotations

import time
from typing import Any

from cdr.agents.replay import DemonstrationReplayBuffer
from cdr.common.config import AgentConfig, Params
from cdr.learn.pretrain import Transitions, accuracy, teacher_transitions
from cdr.sim.scenarios import ScenarioSet
from cdr.sim.traffic import TrafficSet


def _buffer(model: Any) -> DemonstrationReplayBuffer:
    buffer = getattr(model, "replay_buffer", None)
    if not isinstance(buffer, DemonstrationReplayBuffer):
        raise ValueError(
            "train.demonstrations needs a DQN built with its DemonstrationReplayBuffer "
            f"(cdr.agents.build_model(demonstrations=...)); this one has {type(buffer).__name__}"
        )
    return buffer


def add_demonstrations(model: Any, demos: Transitions) -> None:
    """Keep ``demos`` in ``model``'s replay buffer for the rest of its run."""
    _buffer(model).add_demonstrations(
        demos.observations,
        demos.next_observations,
        demos.actions,
        demos.rewards,
        demos.terminated,
        demos.truncated,
    )


def pretrain_on_demonstrations(model: Any, updates: int) -> list[float]:
    """Take ``updates`` gradient steps of ``model`` (its loss: TD plus large margin) on batches
    of its demonstrations alone, setting the target network to the online one every
    ``target_update_interval`` steps and at the end; return each step's loss."""
    buffer = _buffer(model)
    if buffer.demonstration_count() == 0:
        raise ValueError("pre-training on demonstrations needs demonstrations in the buffer")
    buffer.demonstrations_only = True
    model.policy.set_training_mode(True)
    losses = []
    try:
        for step in range(1, updates + 1):
            losses.append(model.gradient_step(model.batch_size))
            if step % model.target_update_interval == 0 or step == updates:
                model.q_net_target.load_state_dict(model.q_net.state_dict())
    finally:
        buffer.demonstrations_only = False
        model.policy.set_training_mode(False)
    return losses


def demonstrate(
    model: Any,
    scenarios: ScenarioSet | TrafficSet,
    n_intruders: int,
    observation: str,
    params: Params,
    agent: AgentConfig,
) -> dict[str, Any]:
    """Run ``params.train.demonstrations`` on ``model`` (a new DQN with its demonstration
    buffer) from its training split's first scenarios; return the summary's entry."""
    cfg = params.train.demonstrations
    if cfg is None:
        raise ValueError("train.demonstrations is not set")
    started = time.perf_counter()
    demos = teacher_transitions(
        scenarios.head(cfg.scenarios),
        n_intruders,
        observation,
        params,
        cfg.teacher,
        agent.reward_scale,
        agent.action_change_penalty,
    )
    add_demonstrations(model, demos)
    flown = time.perf_counter()
    before = accuracy(model, demos.decisions)
    losses = pretrain_on_demonstrations(model, cfg.pretrain_updates) if cfg.pretrain_updates else []
    return {
        "teacher": cfg.teacher,
        "scenarios": demos.episodes,
        "teacher_success_rate": demos.successes / demos.episodes,
        "demonstrations": len(demos),
        "pretrain_updates": cfg.pretrain_updates,
        "accuracy_before": before,
        "accuracy_after": accuracy(model, demos.decisions),
        "pretrain_loss_first": losses[0] if losses else None,
        "pretrain_loss_last": losses[-1] if losses else None,
        "teacher_seconds": round(flown - started, 3),
        "pretrain_seconds": round(time.perf_counter() - flown, 3),
    }


__all__ = [
    "add_demonstrations",
    "demonstrate",
    "pretrain_on_demonstrations",
]
