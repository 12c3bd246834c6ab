"""Training callbacks (SB3's extension point): episode rows, periodic evaluation, checkpoints
and a progress bar with the live success rate.

The episode budget is SB3's own ``StopTrainingOnMaxEpisodes``. The four callbacks here replace
SB3 callbacks that do not fit, each for the reason in its docstring: ``EpisodeRecorder``
(Monitor's CSV has wall-clock times and none of the environment's accounting),
``ProgressBar`` (``ProgressBarCallback``), ``PeriodicEvaluation`` (``EvalCallback``) and
``Checkpointer`` (``CheckpointCallback``).
"""

from __future__ import annotations

import csv
import math
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm.auto import tqdm

from cdr.agents.checkpoint import Checkpoint
from cdr.common import rates
from cdr.common.atomic import atomic_path

#: Columns of the per-episode CSV, in order (the environment's accounting, renamed for plots).
EPISODE_COLUMNS = (
    "episode",
    "timesteps",
    "return",
    "length",
    "success",
    "collision",
    "out_of_bounds",
    "timeout",
    "nominal_conflicts",
    "resolved_conflicts",
    "los_events",
    "min_separation",
    "extra_path_pct",
    "extra_time_pct",
    "heading_changes",
    "epsilon",
    "reward_proximity",
    "reward_collision",
    "reward_out_of_bounds",
    "reward_target",
    "reward_time",
    "reward_progress",
    "reward_los",
    "success_rate",
    "crr",
)


def truncate_csv(path: Path, n_rows: int) -> None:
    """Keep the header and the first ``n_rows`` data rows of ``path`` (atomically)."""
    if not path.exists():
        return
    with path.open(newline="") as f:
        lines = f.readlines()
    with atomic_path(path) as tmp:
        tmp.write_text("".join(lines[: n_rows + 1]))


def count_csv_rows(path: Path) -> int:
    """Return the number of data rows in a CSV with a header (0 if missing)."""
    if not path.exists():
        return 0
    with path.open(newline="") as f:
        return max(sum(1 for _ in f) - 1, 0)


class CsvRows:
    """An append-only CSV with a fixed header, flushed after every row."""

    def __init__(self, path: Path, columns: tuple[str, ...]) -> None:
        self.path, self.columns = path, columns
        new = not path.exists() or path.stat().st_size == 0
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file = path.open("a", newline="")
        self._writer = csv.DictWriter(
            self._file, fieldnames=columns, extrasaction="ignore", lineterminator="\n"
        )
        if new:
            self._writer.writeheader()
            self._file.flush()

    def write(self, row: dict[str, Any]) -> None:
        """Append ``row`` and flush it to disk."""
        self._writer.writerow({k: _csv_value(row.get(k)) for k in self.columns})
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        self._file.close()


def _csv_value(v: Any) -> Any:
    if isinstance(v, bool | np.bool_):
        return int(v)
    if isinstance(v, float) and not math.isfinite(v):
        return ""
    if isinstance(v, float):
        return round(v, 6)
    return v


class EpisodeRecorder(BaseCallback):
    """Write one CSV row per finished episode and keep rolling success rate and CRR.

    The rolling columns ``success_rate`` and ``crr`` follow :mod:`cdr.common.rates` (the definition
    the
    figures and the report use): empty in the CSV, NaN here, until ``window`` episodes are flown.

    :param csv_path: the per-episode CSV (appended to, so a resumed run continues it).
    :param window: episodes in the rolling success rate and CRR (figures 3 and 4).
    :param start_episode: episodes already written (resume).
    :param on_episode: called with each row, e.g. to log it to MLflow.
    """

    def __init__(
        self,
        csv_path: Path,
        window: int,
        start_episode: int = 0,
        on_episode: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        super().__init__()
        self.rows = CsvRows(csv_path, EPISODE_COLUMNS)
        self.episodes = start_episode
        self.window = rates.check_window(window)
        self._success: deque[int] = deque(maxlen=window)
        self._resolved: deque[int] = deque(maxlen=window)
        self._nominal: deque[int] = deque(maxlen=window)
        self.on_episode = on_episode
        if start_episode:
            self._refill(csv_path, window)

    def _refill(self, path: Path, window: int) -> None:
        with path.open(newline="") as f:
            tail = deque(csv.DictReader(f), maxlen=window)
        for r in tail:
            self._success.append(int(r["success"]))
            self._resolved.append(int(r["resolved_conflicts"]))
            self._nominal.append(int(r["nominal_conflicts"]))

    @property
    def success_rate(self) -> float:
        """Return the rolling success rate (NaN before a full window, :mod:`cdr.common.rates`)."""
        return rates.last_success_rate(self._success, self.window)

    @property
    def crr(self) -> float:
        """Return the rolling CRR (cdr.common.rates; NaN before a full window or no conflict)."""
        return rates.last_crr(self._resolved, self._nominal, self.window)

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            m = info.get("episode_metrics")
            if m is None:
                continue
            self.episodes += 1
            self._success.append(int(m["success"]))
            self._resolved.append(m["resolved_conflicts"])
            self._nominal.append(m["nominal_conflicts"])
            row = {
                **m,
                "episode": self.episodes,
                "timesteps": self.num_timesteps,
                "return": m["episode_return"],
                "length": m["decisions"],
                "epsilon": float(self.model.exploration_rate),
                "success_rate": self.success_rate,
                "crr": self.crr,
            }
            self.rows.write(row)
            if self.on_episode is not None:
                self.on_episode(row)
        return True

    def _on_training_end(self) -> None:
        self.rows.close()


class ProgressBar(BaseCallback):
    """A tqdm bar over the budget (episodes or timesteps) showing live success rate and CRR.

    Custom because SB3's ``ProgressBarCallback`` counts only the timesteps of one ``learn``
    call (from 0 again after ``--resume``), has no episode unit for an episode budget, shows no
    success rate, and redraws on every step.
    """

    def __init__(self, recorder: EpisodeRecorder, total: int, unit: str, initial: int = 0) -> None:
        super().__init__()
        self.recorder, self.total, self.unit, self.initial = recorder, total, unit, initial
        self.bar: tqdm | None = None

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, initial=self.initial, unit=self.unit, dynamic_ncols=True)
        self._last = self.initial
        self._episodes = self.recorder.episodes

    def _advance(self) -> None:
        now = self.recorder.episodes if self.unit == "episode" else self.num_timesteps
        if now != self._last and self.bar is not None:
            self.bar.update(now - self._last)
            self._last = now

    def _on_step(self) -> bool:
        # The bar moves and the rates change when an episode ends (every ~20 steps): update
        # them then, not on every step, which for the MLP is a measurable share of a step.
        if self.recorder.episodes != self._episodes and self.bar is not None:
            self._advance()
            self._episodes = self.recorder.episodes
            sr, crr = self.recorder.success_rate, self.recorder.crr
            self.bar.set_postfix(
                success=f"{sr:.2f}",
                crr=f"{crr:.2f}",
                eps=f"{self.model.exploration_rate:.2f}",
                refresh=False,
            )
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self._advance()
            self.bar.close()


class PeriodicEvaluation(BaseCallback):
    """Every ``every_steps``, evaluate the greedy policy on the validation set; keep the best.

    Custom because SB3's ``EvalCallback`` scores a policy by its mean return over episodes of an
    evaluation environment, while the study replays a fixed validation set and ranks models by
    success rate, then CRR, with bootstrap intervals; its schedule also continues across a
    resume (``start_index``), where ``EvalCallback`` and ``EveryNTimesteps`` start from 0.

    :param evaluate: returns the summary dict of an evaluation of the model (``success_rate``
        and ``crr`` at least).
    :param csv_path: one row per evaluation (appended).
    :param best_path: where the best model so far is saved (by success rate, then CRR).
    :param on_evaluation: called with ``(index, row)``; may raise to stop (Optuna pruning).
    :param stop_at: no periodic evaluation from this timestep on: the run's final evaluation
        (:meth:`run_evaluation` after ``learn``) covers the end of training, so the last step
        is not evaluated twice, once before and once after SB3's last gradient update.
    :param start_index, best_score, next_step: the evaluation state of a resumed run.
    """

    def __init__(
        self,
        evaluate: Callable[[Any], dict[str, float]],
        every_steps: int,
        csv_path: Path,
        best_path: Path,
        start_index: int = 0,
        best_score: tuple[float, float] | None = None,
        on_evaluation: Callable[[int, dict[str, Any]], None] | None = None,
        stop_at: int | None = None,
        next_step: int | None = None,
    ) -> None:
        super().__init__()
        self.evaluate, self.every = evaluate, every_steps
        self.csv_path, self.best_path = csv_path, best_path
        self.index = start_index
        self.best_score = best_score
        self.on_evaluation = on_evaluation
        self.stop_at = stop_at
        self.last_row: dict[str, Any] | None = None
        self.columns: tuple[str, ...] | None = None
        #: The step of the next periodic evaluation.
        self.next_step = (start_index + 1) * every_steps if next_step is None else next_step

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_step:
            self.next_step += self.every
            if self.stop_at is None or self.num_timesteps < self.stop_at:
                self.run_evaluation()
        return True

    def run_evaluation(self) -> dict[str, Any]:
        """Evaluate now, write the row, save the model if it is the best; return the row."""
        summary = self.evaluate(self.model)
        self.index += 1
        row = {"evaluation": self.index, "timesteps": self.num_timesteps, **summary}
        if self.columns is None:
            self.columns = tuple(row)
        rows = CsvRows(self.csv_path, self.columns)
        rows.write(row)
        rows.close()
        score = (_nan_to(summary["success_rate"]), _nan_to(summary["crr"]))
        if self.best_score is None or score > self.best_score:
            self.best_score = score
            with atomic_path(self.best_path) as tmp:
                self.model.save(tmp)
        self.last_row = row
        if self.on_evaluation is not None:
            self.on_evaluation(self.index, row)
        return row


def _nan_to(v: float, fill: float = -1.0) -> float:
    return fill if v is None or not math.isfinite(v) else float(v)


class Checkpointer(BaseCallback):
    """At the first episode boundary after every ``every_steps``, save a :class:`Checkpoint`.

    Custom because SB3's ``CheckpointCallback`` saves in ``on_step``, every ``save_freq``
    calls. SB3 calls the callbacks' ``on_step`` *before* it stores the step's transition in the
    replay buffer, counts the episode that the step ended (the clock of the paper's epsilon
    schedule) and runs DQN's own step hook. A checkpoint taken there would lose the episode's
    terminal transition and resume the schedule one episode late. So the checkpoint is taken at
    the start of the next rollout, after SB3's gradient update, and only when the previous
    rollout's last step ended an episode: then the model, its replay buffer, the episode rows
    and the environment (just reset to the next episode) agree, and a resumed run continues
    exactly (see :mod:`cdr.agents.checkpoint`).

    :param before_save: called before each checkpoint, e.g. to send the metrics logged so far.
    """

    def __init__(
        self,
        folder: Path,
        every_steps: int,
        recorder: EpisodeRecorder,
        evaluation: PeriodicEvaluation,
        mlflow_run_id: str,
        save_buffer: bool = True,
        before_save: Callable[[], None] | None = None,
    ) -> None:
        super().__init__()
        self.folder, self.every, self.recorder = folder, every_steps, recorder
        self.evaluation, self.mlflow_run_id = evaluation, mlflow_run_id
        self.save_buffer, self.before_save = save_buffer, before_save
        self._next = every_steps
        self._at_episode_end = False

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.every + 1) * self.every
        self._at_episode_end = False

    def _on_step(self) -> bool:
        self._at_episode_end = any(info.get("episode_metrics") for info in self.locals["infos"])
        return True

    def _on_rollout_start(self) -> None:
        if self._at_episode_end and self.num_timesteps >= self._next:
            self._next = (self.num_timesteps // self.every + 1) * self.every
            self.save()

    def save(self) -> Checkpoint:
        """Write a checkpoint now (call at an episode boundary, between SB3's rollouts)."""
        if self.before_save is not None:
            self.before_save()
        ev = self.evaluation
        return Checkpoint.save(
            self.folder,
            self.model,
            best_model=ev.best_path,
            save_buffer=self.save_buffer,
            episodes=self.recorder.episodes,
            evaluations=ev.index,
            best_score=ev.best_score,
            eval_next=ev.next_step,
            mlflow_run_id=self.mlflow_run_id,
        )
