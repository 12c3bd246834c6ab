"""tools/run_in_parts.py: a long study run part by part, each part committed as it finishes."""

from __future__ import annotations

import datetime as dt
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from scratch_repo import ROOT

sys.path.insert(0, str(ROOT / "tools"))
from run_in_parts import deadline

CDR = Path(sys.executable).parent / "cdr"

#: Two parts of one stage each; the first runs long enough to be asked to stop while it runs. The
#: first is named by a prefix of its item, the second by its whole item name.
PIPELINE = {
    "stages": {
        "work": {
            "foreach": {"first-1": {"seconds": 6}, "second": {"seconds": 0}},
            "do": {
                "cmd": (
                    'python -c "import time; time.sleep(${item.seconds}); '
                    "open('${key}.txt', 'w').write('${key}')\""
                ),
                # A dep, as every real stage has: DVC's allow-missing counts a stage with no
                # deps and no lock entry as up to date.
                "deps": ["input.txt"],
                "outs": [{"${key}.txt": {"cache": False}}],
            },
        }
    }
}


def _git(repo: Path, *args: str) -> str:
    done = subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, check=True)
    return done.stdout


def _scratch(tmp_path: Path) -> Path:
    repo = tmp_path / "repo"
    (repo / "tools").mkdir(parents=True)
    shutil.copy(ROOT / "tools" / "run_in_parts.py", repo / "tools")
    _git(repo, "init", "-q")
    _git(repo, "config", "user.email", "test@example.com")
    _git(repo, "config", "user.name", "test")
    subprocess.run([sys.executable, "-m", "dvc", "init", "-q"], cwd=repo, check=True)
    (repo / "dvc.yaml").write_text(yaml.safe_dump(PIPELINE, sort_keys=False))
    (repo / "input.txt").write_text("input\n")
    _git(repo, "add", "-A")
    _git(repo, "commit", "-q", "-m", "the pipeline")
    return repo


def _driver(*parts: str) -> list[str]:
    command = [sys.executable, "tools/run_in_parts.py", "--pipeline", "dvc.yaml"]
    command += ["--cdr", str(CDR), "--parts", *parts]
    return [*command, "--commit", "dvc.lock", "first-1.txt", "second.txt"]


def test_a_part_named_by_its_whole_item_runs_that_item_alone(tmp_path: Path):
    repo = _scratch(tmp_path)
    done = subprocess.run(_driver("second"), cwd=repo, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    lock = yaml.safe_load(_git(repo, "show", "HEAD:dvc.lock"))["stages"]
    assert set(lock) == {"work@second"}
    assert _git(repo, "show", "HEAD:second.txt") == "second"


def test_sigterm_lets_the_running_part_finish_and_be_committed_and_starts_no_other(
    tmp_path: Path,
):
    repo = _scratch(tmp_path)
    driver = subprocess.Popen(
        _driver("first", "second"),
        cwd=repo,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    assert driver.stdout is not None
    lines = []
    for line in driver.stdout:
        lines.append(line)
        if "] run work@first-1" in line:  # the first part's command is running
            driver.send_signal(signal.SIGTERM)
            break
    rest, _ = driver.communicate(timeout=300)
    output = "".join(lines) + rest
    assert driver.returncode == 0, output
    assert "asked to stop" in output and "stopped: not starting second" in output, output
    assert "repo: part first recorded" in _git(repo, "log", "--format=%s")
    lock = yaml.safe_load(_git(repo, "show", "HEAD:dvc.lock"))["stages"]
    assert "work@first-1" in lock and "work@second" not in lock
    assert _git(repo, "show", "HEAD:first-1.txt") == "first-1"
    assert not (repo / "second.txt").exists()


def test_a_finished_stage_whose_outputs_another_machine_holds_is_not_run_again(tmp_path: Path):
    # A fresh clone has the lock entry but not the cached output (a model trained elsewhere):
    # the part counts it as done and runs only what was never run.
    repo = _scratch(tmp_path)
    pipeline = yaml.safe_load((repo / "dvc.yaml").read_text())
    work = pipeline["stages"]["work"]["do"]
    work["cmd"] = work["cmd"].replace("time.sleep(${item.seconds}); ", "") + " && echo x >> ran.log"
    work["outs"] = ["${key}.txt"]
    (repo / "dvc.yaml").write_text(yaml.safe_dump(pipeline, sort_keys=False))
    (repo / ".gitignore").write_text("ran.log\n")
    _git(repo, "add", "-A")
    _git(repo, "commit", "-q", "-m", "cached outputs")
    driver = _driver("first")
    driver = [*driver[: driver.index("--commit")], "--commit", "dvc.lock"]  # outs: DVC's
    done = subprocess.run(driver, cwd=repo, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (repo / "ran.log").read_text().count("x") == 1
    (repo / "first-1.txt").unlink()
    shutil.rmtree(repo / ".dvc" / "cache")
    again = subprocess.run(driver, cwd=repo, capture_output=True, text=True, check=False)
    assert again.returncode == 0, again.stdout + again.stderr
    assert (repo / "ran.log").read_text().count("x") == 1  # not trained again
    assert not (repo / "first-1.txt").exists()


def test_a_second_driver_in_the_same_repository_is_refused_while_one_runs(tmp_path: Path):
    repo = _scratch(tmp_path)
    first = subprocess.Popen(
        _driver("first"), cwd=repo, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    assert first.stdout is not None
    lines = []
    for line in first.stdout:
        lines.append(line)
        if "] run work@first-1" in line:  # the first driver's part is running
            break
    second = subprocess.run(_driver("second"), cwd=repo, capture_output=True, text=True)
    rest, _ = first.communicate(timeout=300)
    assert second.returncode != 0
    assert f"another run_in_parts.py (pid {first.pid}) is running" in second.stderr
    assert first.returncode == 0, "".join(lines) + rest
    assert "work@second" not in yaml.safe_load(_git(repo, "show", "HEAD:dvc.lock"))["stages"]


def test_a_failed_part_commits_what_it_finished_under_its_failure(tmp_path: Path):
    repo = _scratch(tmp_path)
    pipeline = yaml.safe_load((repo / "dvc.yaml").read_text())
    # One part of two stages: one finishes, the other fails.
    pipeline["stages"]["mixed"] = {
        "foreach": {"bad-ok": {"code": 0}, "bad-fail": {"code": 3}},
        "do": {
            "cmd": (
                "python -c \"import sys; open('${key}.txt', 'w').write('x'); "
                'sys.exit(${item.code})"'
            ),
            "deps": ["input.txt"],
            "outs": [{"${key}.txt": {"cache": False}}],
        },
    }
    (repo / "dvc.yaml").write_text(yaml.safe_dump(pipeline, sort_keys=False))
    _git(repo, "commit", "-qam", "a part that fails half-way")
    driver = _driver("bad")
    driver[-3:] = ["dvc.lock", "bad-ok.txt"]  # --commit's paths
    done = subprocess.run(driver, cwd=repo, capture_output=True, text=True, check=False)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "failed parts: bad" in done.stdout
    assert _git(repo, "log", "-1", "--format=%s").startswith("repo: part bad failed (exit ")
    assert set(yaml.safe_load(_git(repo, "show", "HEAD:dvc.lock"))["stages"]) == {"mixed@bad-ok"}


@settings(deadline=None)
@given(
    now=st.datetimes(
        min_value=dt.datetime(2026, 1, 1),
        max_value=dt.datetime(2027, 12, 31),
        timezones=st.just(dt.UTC),
    ),
    hour=st.integers(0, 23),
    minute=st.integers(0, 59),
)
def test_the_deadline_is_the_next_such_time_even_across_midnight(now, hour, minute):
    at = deadline(f"{hour:02d}:{minute:02d}", now)
    assert (at.hour, at.minute, at.second) == (hour, minute, 0)
    assert now < at <= now + dt.timedelta(days=1)


def test_a_deadline_past_midnight_is_tomorrows_not_already_passed():
    now = dt.datetime(2026, 12, 23, 23, 56, tzinfo=dt.UTC)
    assert deadline("02:20", now) == dt.datetime(2026, 12, 24, 2, 20, tzinfo=dt.UTC)


@pytest.mark.parametrize(
    "stop", ["2pm", "25:00", "12:61", "12", "1_0:3_0", " 2:05", "\u0661\u0662:30"]
)
def test_a_stop_time_that_is_not_hh_mm_is_refused_by_name(stop):
    with pytest.raises(SystemExit, match=f"--stop-after {stop!r}"):
        deadline(stop, dt.datetime(2026, 12, 23, 12, 0, tzinfo=dt.UTC))
