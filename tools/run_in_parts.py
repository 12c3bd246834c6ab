"""Run a long study in parts, in a chosen order, committing each part as it finishes.

``cdr repro`` runs the stale stages of the targets it is given on every core; this driver calls
it once per *part* (one ``--glob`` target each, in the order given), and after each part
commits what that part recorded: the pipeline's lock file and its git-tracked outputs. A
session that ends in the middle keeps every finished part, and a later sitting (or another
machine) continues with the parts that are left: a part whose stages are up to date runs
nothing. ``cdr repro`` is called with ``--allow-missing``, so that a finished stage whose
outputs this machine's DVC cache lacks (a model trained on another machine) counts as done.
Example, the readings screen, cheapest and nearest the paper
first (the order of ``studies/readings/plan.yaml``'s readings)::

    python tools/run_in_parts.py --pipeline studies/readings/dvc.yaml \\
        --commit studies/readings/dvc.lock studies/readings/runs reports/readings \\
        --parts base lr_atari eps_linear_episode ...

Each part is ``<pipeline>:*@<part>`` and ``<pipeline>:*@<part>-*`` (every stage whose name after
the ``@`` is the part, or starts with the part and a dash: ``lr_atari`` is a whole reading,
``lr_atari-cnn-2-s1`` one run's train and evaluate), run with ``-s`` (``--single-item``): the
upstream stages of other pipelines
(the scenario data, the tuning) are not rerun from here, even while a code change that the
golden protocol is proving leaves them stale (``--with-upstream`` runs them).
``--stop-after HH:MM`` (UTC) starts no part after the next such time (02:20 given at 23:50 is
the next day's), so that a sitting ends at a part boundary; so does
``kill -TERM <pid of this driver>`` at any time: the running part finishes and is committed,
and no other starts (Ctrl-C stops the running part at once, recording none of what it had not
finished). ``--cpus N`` passes ``cdr repro --cpus N`` on, to leave cores to
other work.
Commits name only the paths given (``git commit -- PATHS``), so that whatever else is staged
stays out of them. A part that fails is committed too (the stages it finished), as "part X
failed (exit N)". One driver runs in a repository at a time: a second one, which would race
the first for DVC's lock and commit the first's stages under its own parts' names, is refused
(``.dvc/tmp/run_in_parts.lock``).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _now() -> str:
    return dt.datetime.now(dt.UTC).strftime("%H:%M:%S")


def deadline(stop: str, now: dt.datetime) -> dt.datetime:
    """The first moment at UTC ``HH:MM`` after ``now``: 02:20 asked at 23:50 is tomorrow's.

    Resolved once, when the driver starts, so a run that crosses midnight keeps its deadline.
    """
    if not re.fullmatch(r"[0-9]{1,2}:[0-9]{2}", stop):
        raise SystemExit(f"--stop-after {stop!r}: expected UTC HH:MM (digits, for example 02:20)")
    hour, minute = (int(x) for x in stop.split(":"))
    try:
        at = now.replace(hour=hour, minute=minute, second=0, microsecond=0)
    except ValueError as error:
        raise SystemExit(f"--stop-after {stop!r}: expected UTC HH:MM ({error})") from None
    return at if at > now else at + dt.timedelta(days=1)


def _commit(paths: list[str], message: str) -> None:
    existing = [p for p in paths if (ROOT / p).exists()]
    subprocess.run(["git", "add", "--", *existing], cwd=ROOT, check=True)
    staged = subprocess.run(
        ["git", "diff", "--cached", "--quiet", "--", *existing], cwd=ROOT, check=False
    )
    if staged.returncode == 0:
        print(f"[parts {_now()}] nothing new to commit", flush=True)
        return
    for attempt in range(10):  # another git command may hold the index for a moment
        done = subprocess.run(
            ["git", "commit", "-q", "-m", message, "--", *existing], cwd=ROOT, check=False
        )
        if done.returncode == 0:
            return
        time.sleep(3 + attempt)
    raise SystemExit(f"could not commit {existing}")


#: The lock that keeps a second driver out of the repository while one runs.
LOCK = ROOT / ".dvc" / "tmp" / "run_in_parts.lock"


def _hold_lock() -> object:
    """Return the open lock file, held exclusively until this process ends; SystemExit naming
    the driver that holds it."""
    import fcntl

    LOCK.parent.mkdir(parents=True, exist_ok=True)
    handle = LOCK.open("a+")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "?"
        raise SystemExit(
            f"another run_in_parts.py (pid {holder}) is running in {ROOT}: wait for it, or stop "
            "it with kill -TERM (it finishes its running part first)"
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    return handle


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pipeline", required=True, help="The dvc.yaml of the study.")
    parser.add_argument("--parts", nargs="+", required=True, help="Stage-name prefixes, in order.")
    parser.add_argument("--commit", nargs="+", required=True, help="Paths each commit takes.")
    parser.add_argument(
        "--stop-after",
        help="UTC HH:MM after which no part starts (the next such time: past midnight if need be).",
    )
    parser.add_argument("--with-upstream", action="store_true", help="Also run stale upstream.")
    parser.add_argument(
        "--cpus",
        type=int,
        help="CPUs cdr repro may use (its --cpus): fewer leaves cores to other work.",
    )
    parser.add_argument("--cdr", default=str(ROOT / ".venv" / "bin" / "cdr"))
    args = parser.parse_args(argv)
    now = dt.datetime.now(dt.UTC)
    stop_at = None if args.stop_after is None else deadline(args.stop_after, now)
    if stop_at is not None:
        print(f"[parts {_now()}] no part starts after {stop_at:%Y-%m-%d %H:%M} UTC", flush=True)
    stopping: list[int] = []

    def stop_after_this_part(signum: int, frame: object) -> None:
        stopping.append(signum)
        print(f"[parts {_now()}] asked to stop: the running part finishes first", flush=True)

    lock = _hold_lock()  # noqa: F841 (held until the process ends)
    signal.signal(signal.SIGTERM, stop_after_this_part)
    failed = []
    for part in args.parts:
        if stopping:
            print(f"[parts {_now()}] stopped: not starting {part}", flush=True)
            break
        if stop_at is not None and dt.datetime.now(dt.UTC) >= stop_at:
            print(f"[parts {_now()}] past {args.stop_after}: not starting {part}", flush=True)
            break
        targets = [f"{args.pipeline}:*@{part}", f"{args.pipeline}:*@{part}-*"]
        print(f"[parts {_now()}] {part}: cdr repro --glob {' '.join(targets)}", flush=True)
        single = [] if args.with_upstream else ["-s"]
        # --allow-missing: a finished stage whose outputs are in another machine's DVC cache
        # (a fresh clone's models) is done, not stale; without it a part would train it again.
        command = [args.cdr, "repro", *single, "--allow-missing", "--glob", *targets]
        code = subprocess.run(command, cwd=ROOT, check=False)
        if code.returncode == 130:
            return 130
        if code.returncode != 0:
            failed.append(part)
        study = Path(args.pipeline).parent.name or ROOT.name  # the root's dvc.yaml: the repo
        outcome = "recorded" if code.returncode == 0 else f"failed (exit {code.returncode})"
        _commit(args.commit, f"{study}: part {part} {outcome}")
        print(f"[parts {_now()}] {part}: exit {code.returncode}", flush=True)
    if failed:
        print(f"[parts {_now()}] failed parts: {' '.join(failed)}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
