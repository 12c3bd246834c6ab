"""The ways in that a user opens: ``make lab`` (JupyterLab), ``make dashboard`` (optuna-dashboard).

Each test runs the Makefile's own target on loopback on a free port, reads what the server
serves over HTTP, and stops it (its whole process group: make and the server). The targets run
with the environment's stamps taken as up to date (``make -o``), so a test never installs.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import nbformat
import yaml

from cdr.common.config import load_params

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
TUNE_SUMMARIES = ROOT / "reports" / "metrics" / "tune"
#: The environment is built already (`make test` depends on both stamps): never reinstall here.
MAKE = ["make", "-s", "-C", str(ROOT), "-o", ".venv/.installed", "-o", ".venv/.installed-ui"]
#: Seconds a server may take to answer (JupyterLab needs about 5 s on 2 cores; the dashboard
#: first rebuilds the committed study, about 10 s).
READY_S = 120


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str) -> tuple[int, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=10) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as err:
        return err.code, err.read()


def _get_json(url: str):
    status, body = _get(url)
    assert status == 200, f"GET {url}: HTTP {status}: {body[:300]!r}"
    return json.loads(body)


@contextmanager
def _serving(cmd: list[str], ready_url: str, log: Path, env: dict[str, str]) -> Iterator[None]:
    """Run ``cmd`` in a process group of its own until ``ready_url`` answers; stop it after."""
    with log.open("wb") as out:
        proc = subprocess.Popen(
            cmd, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )
    try:
        deadline = time.monotonic() + READY_S
        while True:
            exited = proc.poll()
            assert exited is None, f"{cmd} exited {exited}:\n{log.read_text()[-3000:]}"
            try:
                if _get(ready_url)[0] == 200:
                    break
            except OSError:  # not listening yet
                pass
            assert time.monotonic() < deadline, f"no answer in {READY_S} s:\n{log.read_text()}"
            time.sleep(0.5)
        yield
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=20)


def test_make_lab_serves_both_notebooks(tmp_path: Path):
    port, token = _free_port(), secrets.token_hex(16)
    # A config and runtime folder of its own: a user's Jupyter settings cannot change the
    # server, and the server writes nothing into the home folder.
    env = os.environ | {
        "JUPYTER_TOKEN": token,
        "JUPYTER_CONFIG_DIR": str(tmp_path / "config"),
        "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"),
    }
    base = f"http://127.0.0.1:{port}"
    cmd = [*MAKE, "lab", f"LAB_PORT={port}"]
    with _serving(cmd, f"{base}/api/status?token={token}", tmp_path / "lab.log", env):
        listing = _get_json(f"{base}/api/contents?token={token}")
        served = sorted(item["name"] for item in listing["content"] if item["type"] == "notebook")
        assert served == sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))
        assert {"01-results.ipynb", "02-scenarios.ipynb"} <= set(served)
        # Each notebook is served with the cells of the file, e.g. 01's title "# 01 · Results".
        for name in served:
            model = _get_json(f"{base}/api/contents/{name}?token={token}")
            on_disk = nbformat.read(NOTEBOOKS / name, as_version=4)
            assert [c["source"] for c in model["content"]["cells"]] == [
                c.source for c in on_disk.cells
            ]
        title = _get_json(f"{base}/api/contents/01-results.ipynb?token={token}")["content"]
        assert title["cells"][0]["source"].startswith("# 01 · Results of the study")
        # JupyterLab's page itself, and no access without the token.
        status, page = _get(f"{base}/lab?token={token}")
        assert status == 200 and b"JupyterLab" in page
        assert _get(f"{base}/api/contents")[0] == 403


def test_make_dashboard_serves_the_committed_tuning(tmp_path: Path):
    port = _free_port()
    db = tmp_path / "optuna-committed.db"
    summaries = {
        s["study"]: s for s in (json.loads(p.read_text()) for p in TUNE_SUMMARIES.glob("*.json"))
    }
    assert {"cdr-cnn-1i", "cdr-mlp-1i"} <= set(summaries)
    base = f"http://127.0.0.1:{port}"
    # The storage tools/tuning_db.py builds from the committed records, in tmp_path: the
    # checkout's own optuna.db, if it has one, is neither read nor written.
    cmd = [*MAKE, "dashboard", f"DASHBOARD_PORT={port}", f"COMMITTED_DB={db}", f"DASHBOARD_DB={db}"]
    with _serving(cmd, f"{base}/api/studies", tmp_path / "dashboard.log", dict(os.environ)):
        studies = {s["study_name"]: s for s in _get_json(f"{base}/api/studies")["study_summaries"]}
        assert set(studies) == set(summaries)
        for name, summary in summaries.items():
            detail = _get_json(f"{base}/api/studies/{studies[name]['study_id']}")
            trials = sorted(detail["trials"], key=lambda t: t["number"])
            # Every committed trial, with its state and value (a pruned trial's: its last).
            assert [(t["number"], t["state"].upper(), t["values"][0]) for t in trials] == [
                (t["number"], t["state"], t["value"]) for t in summary["trials"]
            ]
            assert trials[0]["user_attrs"] == [
                {"key": "origin", "value": "Table 1"},
                {"key": "params_recorded", "value": "True"},
            ]
            assert detail["best_trials"][0]["number"] == summary["best_trial"]
            best = trials[summary["best_trial"]]
            assert {p["name"]: p["param_external_value"] for p in best["params"]} == {
                k: str(v) for k, v in summary["best_params"].items()
            }
            # Table 1's point as Optuna ran it: batch_size 32 replaced by the nearest choice.
            table1 = {p["name"]: p["param_external_value"] for p in trials[0]["params"]}
            was, now = summary["paper_preset_adjusted"]["batch_size"]
            assert (was, table1["batch_size"]) == (32, str(now))
    assert db.exists()


def test_dvc_plots_cover_the_train_matrix():
    # dvc.yaml's top-level plots list their files (DVC's top-level plots take no matrix): they
    # must be exactly the train stages' runs, or a new seed would be missing from the figure.
    params = load_params(ROOT / "params.yaml").train
    runs = {
        f"runs/{m}_{k}_s{s}" for m in params.models for k in params.intruders for s in params.seeds
    }
    plots = {
        name: spec
        for entry in yaml.safe_load((ROOT / "dvc.yaml").read_text())["plots"]
        for name, spec in entry.items()
    }
    for name, csv in {
        "training_curves": "episodes.csv",
        "validation_curves": "evaluations.csv",
    }.items():
        assert plots[name]["template"] == "runs"
        assert plots[name]["y"] == {f"{run}/{csv}": ["success_rate", "crr"] for run in runs}


def test_make_plots_writes_a_page_that_needs_no_network(tmp_path: Path):
    out = tmp_path / "plots"
    done = subprocess.run(
        [*MAKE, "plots", "PLOTS=validation_curves", f"PLOTS_OUT={out}"],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    page = (out / "index.html").read_text()
    # No script from elsewhere (DVC's default page loads vega from a CDN): all three inline.
    assert "<script src" not in page
    for library in ("vega-5.", "vega-lite-5.", "vega-embed-6."):
        assert f"<script>/* {library}" in page
    assert '<div id = "validation_curves">' in page
    # Its title, with the count interpolated from params.yaml (train.eval_episodes: 200).
    episodes = load_params(ROOT / "params.yaml").train.eval_episodes
    assert f"Validation during training ({episodes} validation scenarios per evaluation)" in page
    # The spec of the plot, with the runs template's grouping: a line per run, by model.
    spec = json.loads(page.split("var spec = ", 1)[1].split(";\n", 1)[0])
    assert spec["spec"]["encoding"]["color"]["field"] == "model"
    files = {row["filename"] for row in spec["data"]["values"]}
    assert "mlp_1_s0/evaluations.csv" in files
