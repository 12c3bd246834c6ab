"""The list schedule ``cdr repro`` follows, simulated: how long a pipeline takes on N cores.

``cdr repro`` hands Ray every stage whose upstream is done, longest remaining chain first
(the critical-path rule: a stage's priority is its own time plus the longest chain of stages
after it), and Ray starts each where its CPUs are free, letting a smaller stage fill the room
a larger one cannot use. :func:`simulate` replays that rule on stage times, for the progress
estimate of a running ``cdr repro`` and for ``cdr bench schedule``'s table of wall times on 2
to 128 cores. It models CPUs only (memory is assumed to fit) and no dispatch overhead.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class SimStage:
    """One stage as the simulation sees it."""

    address: str
    seconds: float
    cpus: float
    upstream: frozenset[str]


@dataclass(frozen=True)
class Schedule:
    """A simulated run: its wall time, the chain that bounds it from below, and the work."""

    cores: int
    wall_seconds: float
    #: The longest chain of dependent stages (the critical path), first to last.
    critical_path: tuple[str, ...]
    critical_seconds: float
    #: The sum of every stage's seconds x CPUs (at most ``cores``): the run's CPU-seconds.
    work_cpu_seconds: float
    #: When each stage started, in simulated seconds.
    starts: Mapping[str, float]

    @property
    def bound(self) -> str:
        """Return what bounds the wall time: ``critical path`` where the longest chain is
        within 5% of it, else ``cores`` (the work queued behind the CPUs)."""
        return "critical path" if self.critical_seconds >= 0.95 * self.wall_seconds else "cores"


def priorities(stages: Iterable[SimStage]) -> dict[str, float]:
    """Return each stage's priority: its seconds plus the longest chain of stages after it."""
    stages = list(stages)
    down: dict[str, list[str]] = {s.address: [] for s in stages}
    for s in stages:
        for u in s.upstream:
            if u in down:
                down[u].append(s.address)
    seconds = {s.address: s.seconds for s in stages}
    memo: dict[str, float] = {}

    def rank(address: str) -> float:
        if address not in memo:
            memo[address] = seconds[address] + max((rank(d) for d in down[address]), default=0)
        return memo[address]

    for s in stages:
        rank(s.address)
    return memo


def critical_path(stages: Iterable[SimStage]) -> tuple[tuple[str, ...], float]:
    """Return the longest chain of dependent stages and its seconds."""
    stages = {s.address: s for s in stages}
    rank = priorities(stages.values())
    down: dict[str, list[str]] = {a: [] for a in stages}
    for s in stages.values():
        for u in s.upstream:
            if u in down:
                down[u].append(s.address)
    roots = [a for a, s in stages.items() if not (s.upstream & stages.keys())]
    if not roots:
        return (), 0.0
    path = [max(roots, key=lambda a: rank[a])]
    while down[path[-1]]:
        path.append(max(down[path[-1]], key=lambda a: rank[a]))
    return tuple(path), rank[path[0]]


def simulate(stages: Iterable[SimStage], cores: int) -> Schedule:
    """Return the list schedule of ``stages`` on ``cores`` CPUs (see the module docstring).

    A stage that asks for more CPUs than there are runs alone on all of them, as ``cdr
    repro`` runs it (its reservation is capped at the largest node; its threads stay).
    """
    if cores < 1:
        raise ValueError(f"cores must be at least 1, got {cores}")
    stages = {s.address: s for s in stages}
    for s in stages.values():
        if s.seconds < 0 or s.cpus <= 0:
            raise ValueError(f"{s.address}: seconds {s.seconds} and cpus {s.cpus} must be > 0")
    rank = priorities(stages.values())
    waiting = {a: set(s.upstream) & stages.keys() for a, s in stages.items()}
    ready = [a for a, ups in waiting.items() if not ups]
    running: list[tuple[float, str]] = []  # (finish time, address)
    free, now = float(cores), 0.0
    starts: dict[str, float] = {}
    while ready or running:
        ready.sort(key=lambda a: -rank[a])
        for address in list(ready):
            need = min(stages[address].cpus, cores)
            if need <= free + 1e-9:
                free -= need
                starts[address] = now
                heapq.heappush(running, (now + stages[address].seconds, address))
                ready.remove(address)
        if not running:
            break
        now, done = heapq.heappop(running)
        finished = [done]
        while running and running[0][0] <= now + 1e-9:
            finished.append(heapq.heappop(running)[1])
        for address in finished:
            free += min(stages[address].cpus, cores)
            for other, ups in waiting.items():
                if address in ups:
                    ups.discard(address)
                    if not ups and other not in starts and other not in ready:
                        ready.append(other)
    path, path_seconds = critical_path(stages.values())
    work = sum(s.seconds * min(s.cpus, cores) for s in stages.values())
    return Schedule(cores, now, path, path_seconds, work, starts)


__all__ = ["Schedule", "SimStage", "critical_path", "priorities", "simulate"]
