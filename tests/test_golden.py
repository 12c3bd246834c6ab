"""tools/golden.py's choice of what a record renews (the builds themselves are the protocol's
own run: docs/refactoring.md)."""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
from pathlib import Path

import yaml
from repro_runs import pipeline_repo
from scratch_repo import ROOT, dvc, git
from test_dvc_stages import cdr_command, pipelines

sys.path.insert(0, str(ROOT / "tools"))

import golden

PIPELINE = "studies/readings/dvc.yaml"
CODE_CHANGED = [{"changed deps": {"../../src/cdr/sim/geometry.py": "modified"}}]
ONLY_MISSING = [
    {"changed outs": {"models/x/model_best.zip": "not in cache"}},
    {"changed deps": {"../../data/scenarios/test_1.parquet": "deleted"}},
]


def test_a_stage_whose_code_changed_is_renewed_and_one_that_only_lacks_data_is_not():
    status = {f"{PIPELINE}:train@a": CODE_CHANGED, f"{PIPELINE}:train@b": ONLY_MISSING}
    assert golden.stale(status, {"train@a", "train@b"}) == [f"{PIPELINE}:train@a"]


def test_a_stage_never_run_is_left_alone_whatever_its_status():
    # A study's unfinished run: dvc status lists it as changed, but it has no lock entry, and
    # committing it would record outputs that do not exist.
    status = {f"{PIPELINE}:train@done": CODE_CHANGED, f"{PIPELINE}:train@never": CODE_CHANGED}
    assert golden.stale(status, {"train@done"}) == [f"{PIPELINE}:train@done"]


def test_a_record_renews_only_what_the_change_made_stale():
    # dvc status names deps from the repository's root; the change touched one code file.
    ceiling = "studies/ceiling/dvc.yaml"
    touched = {"src/cdr/agents/presets.py", "docs/agents.md"}
    code = [{"changed deps": {str(golden.ROOT / "src/cdr/agents"): "modified"}}]
    assert golden.explained(code, touched, ceiling)
    assert golden.explained(code + ONLY_MISSING, touched, ceiling)
    # A param edited before the change, its stage never rerun: the builds cannot prove it.
    param = [{"changed deps": {"studies/ceiling/params/combined.yaml": "modified"}}]
    assert not golden.explained(param, touched, ceiling)
    study = {"studies/ceiling/params.yaml": {"train.seeds": "modified"}}
    both = [{"changed deps": {"src/cdr/agents/presets.py": "modified", **study}}]
    assert not golden.explained(both, touched, ceiling)
    # No build runs the stages of every params file: a touched one proves nothing for them.
    assert not golden.explained(both, touched | {"studies/ceiling/params.yaml"}, ceiling)
    assert not golden.explained(param, touched | {"studies/ceiling/params/combined.yaml"}, ceiling)
    # A module newly named by a rewritten pipeline file (its import closure) is the change's.
    added = [{"changed deps": {"src/cdr/agents/dqn.py": "new"}}]
    assert not golden.explained(added, touched, ceiling)
    assert golden.explained(added, touched | {ceiling}, ceiling)
    # A changed command is the change's only when it touched the pipeline file.
    assert not golden.explained(["changed command"], touched, ceiling)
    assert golden.explained(["changed command"], touched | {ceiling}, ceiling)
    assert not golden.explained(["always changed"], touched | {ceiling}, ceiling)


def test_a_measurement_that_lacks_its_deps_is_seen_before_anything_is_recorded():
    lacking = [{"changed deps": {"models/m.zip": "deleted", "../../src/cdr/bench.py": "modified"}}]
    assert golden._lacks_deps(lacking)
    assert not golden._lacks_deps(CODE_CHANGED)
    assert not golden._lacks_deps([{"changed outs": {"t.json": "not in cache"}}])


def test_a_measurement_that_lacks_its_deps_is_left_stale_and_the_rest_is_still_recorded():
    # A fresh clone lacks the model that the ceiling's decision_time times: it can be neither
    # rerun nor recorded here, and that must not hold back the record of every other stage.
    ceiling = "studies/ceiling/dvc.yaml"
    lacking = [{"changed deps": {"models/m.zip": "deleted", "../../src/cdr/bench.py": "modified"}}]
    names = [f"{ceiling}:train@base-1-s0", f"{ceiling}:decision_time", f"{ceiling}:report"]
    status = dict(zip(names, [CODE_CHANGED, lacking, CODE_CHANGED], strict=True))
    assert golden.plan(names, status, set()) == {
        "commit": [names[0], names[2]],
        "measure": [],
        "left": [names[1]],
        "rerun": [],
    }
    # With its model here it is rerun, and a report whose wording changed is rerun too.
    status[names[1]] = CODE_CHANGED
    assert golden.plan(names, status, {"report"}) == {
        "commit": [names[0]],
        "measure": [names[1]],
        "left": [],
        "rerun": [names[2]],
    }


def test_a_file_of_a_kind_of_stage_the_change_added_is_new_and_one_of_a_known_kind_differs():
    before = {"data/a.parquet": "dvc.yaml:generate_traffic", "m/x.json": "dvc.yaml:baselines@mvp"}
    # generate_cooperative and baselines_cooperative@mvp: kinds the earlier build never ran
    assert golden.of_new_kind("dvc.yaml:generate_cooperative", before)
    assert golden.of_new_kind("dvc.yaml:baselines_cooperative@mvp", before)
    # a file that a known kind now writes, and did not before, is a difference
    assert not golden.of_new_kind("dvc.yaml:baselines@planner", before)
    assert not golden.of_new_kind("dvc.yaml:generate_traffic", before)


def test_stages_of_the_root_pipeline_are_named_without_a_file():
    assert golden.stale({"report": CODE_CHANGED}, {"report"}) == ["report"]


def test_every_pipeline_has_real_stages():
    """A pipeline left out of REAL_STAGES would neither be checked nor have its stale stages
    recorded by `record`: every dvc.yaml of the repository is there."""
    found = {p.relative_to(ROOT).as_posix() for p in pipelines()}
    assert found == set(golden.REAL_STAGES)


def _command(pipeline: str, kind: str) -> str | None:
    stage = yaml.safe_load((ROOT / pipeline).read_text())["stages"][kind]
    return cdr_command((stage.get("do") or stage)["cmd"])


def test_every_kind_of_stage_that_a_record_can_renew_is_built_or_runs_built_code():
    """A record commits the stale stages of every kind whose built outputs did not differ: a
    kind that no build runs would be recorded unproven. Each kind that has run (a lock entry)
    is built (the tiny profile builds the whole default pipeline), is a measurement that
    record reruns, or calls the same `cdr` command as a built kind (SAME_CODE_AS)."""
    for pipeline, real in golden.REAL_STAGES.items():
        kinds = set(yaml.safe_load((ROOT / pipeline).read_text())["stages"])
        built = {golden.kind(s) for s in real} | (kinds if pipeline == "dvc.yaml" else set())
        locked = {golden.kind(s) for s in golden._locked(pipeline)}
        same = golden.SAME_CODE_AS.get(pipeline, {})
        for kind in sorted(kinds & locked - built - golden.MEASURED):
            assert kind in same, f"{pipeline}:{kind} is neither built nor in SAME_CODE_AS"
        for kind, other in same.items():
            other_pipeline, _, other_kind = other.rpartition(":")
            other_pipeline = other_pipeline or pipeline
            assert other_kind in {golden.kind(s) for s in golden.REAL_STAGES[other_pipeline]} or (
                other_pipeline == "dvc.yaml"
            ), other
            assert _command(pipeline, kind) == _command(other_pipeline, other_kind), kind


def test_every_pipeline_of_the_real_stages_is_an_input_of_the_build_key():
    for pipeline in golden.REAL_STAGES:
        assert any(pipeline == i or pipeline.startswith(i + "/") for i in golden.INPUTS), pipeline


PIPELINE_OF_TWO = """\
stages:
  make:
    foreach: [a, b]
    do:
      cmd: python -c "open('out_${item}.txt', 'w').write('${item}')"
      deps:
        - code.txt
      outs:
        - out_${item}.txt
"""


def test_a_record_renews_the_named_stages_only_and_keeps_an_output_this_checkout_lacks(
    tmp_path: Path,
):
    from dvc.repo import Repo

    repo = pipeline_repo(tmp_path, PIPELINE_OF_TWO)
    (repo / "code.txt").write_text("v1\n")
    assert dvc(repo, "repro").returncode == 0
    recorded = yaml.safe_load((repo / "dvc.lock").read_text())["stages"]["make@a"]
    # A change that leaves the outputs alone, and an output another machine's cache holds.
    (repo / "code.txt").write_text("v1\n# a comment\n")
    (repo / "out_a.txt").unlink()
    shutil.rmtree(repo / ".dvc" / "cache")
    with Repo(str(repo)) as r:
        golden._commit(r, "dvc.yaml", ["make@a"])
    lock = yaml.safe_load((repo / "dvc.lock").read_text())["stages"]
    assert lock["make@a"]["deps"][0]["md5"] == hashlib.md5(b"v1\n# a comment\n").hexdigest()
    assert lock["make@a"]["outs"] == recorded["outs"]
    # make@b was not named: still recorded against the old code.
    assert lock["make@b"]["deps"][0]["md5"] == hashlib.md5(b"v1\n").hexdigest()
    status = json.loads(dvc(repo, "status", "--json").stdout)
    assert "make@b" in status
    assert all(
        v in ("deleted", "not in cache")
        for change in status.get("make@a", [])
        for v in change.get("changed outs", {}).values()
    )
    assert not any("changed deps" in c for c in status.get("make@a", []))


# A build that a sitting leaves unfinished goes on from its last finished step -------------


def test_a_builds_steps_survive_the_process_and_name_the_one_cut_off(tmp_path: Path):
    steps = golden.Steps(tmp_path)
    steps.start("tiny:export")
    steps.finish("tiny:export")
    steps.start("real:dvc.yaml:train@mlp-1-0")  # and the sitting ends here
    again = golden.Steps(tmp_path)
    assert again.done == ["tiny:export"]
    assert again.cut_off("real:dvc.yaml:train@mlp-1-0")
    assert not again.cut_off("tiny:export")
    again.finish("real:dvc.yaml:train@mlp-1-0")
    final = golden.Steps(tmp_path)
    assert final.done == ["tiny:export", "real:dvc.yaml:train@mlp-1-0"]
    assert final.started is None and final.total() >= 0.0


def test_a_cut_off_steps_outputs_are_put_back_as_the_revision_holds_them(tmp_path: Path):
    sha = golden.git("rev-parse", "HEAD")
    tracked = "reports/ablation/best.yaml"  # a stage's output that git tracks
    (tmp_path / "reports" / "ablation").mkdir(parents=True)
    (tmp_path / tracked).write_text("half written")
    (tmp_path / "reports" / "ablation" / "stray.json").write_text("{}")
    untracked = tmp_path / "models" / "mlp_1_s0"  # one that only DVC's cache holds
    untracked.mkdir(parents=True)
    (untracked / "model_best.zip").write_bytes(b"partial")
    golden._restore(sha, tmp_path, [tracked, "models/mlp_1_s0"])
    assert (tmp_path / tracked).read_text() == golden.git("show", f"{sha}:{tracked}") + "\n"
    assert not untracked.exists()
    # Only the outputs named are touched.
    assert (tmp_path / "reports" / "ablation" / "stray.json").exists()


# Both builds of a check read the later revision's results -------------------------------


def commit_files(repo: Path, files: dict[str, str]) -> str:
    """Write ``files`` (text by path) in the git repository ``repo``, commit; return the sha."""
    for name, text in files.items():
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        (repo / name).write_text(text)
    git(repo, "add", "-A")
    git(repo, "commit", "-qm", "c")
    return golden.git("rev-parse", "HEAD", cwd=repo)


def test_a_builds_key_follows_the_results_it_reads_not_those_its_revision_holds(
    tmp_path: Path, monkeypatch
):
    def commit(files: dict[str, str]) -> str:
        return commit_files(tmp_path, files)

    git(tmp_path, "init", "-q")
    real_git = golden.git
    monkeypatch.setattr(golden, "git", lambda *a, cwd=tmp_path: real_git(*a, cwd=cwd))
    golden.results.cache_clear()
    lock = "stages:\n  report:\n    cmd: x\n    outs:\n    - path: reports/r.json\n      md5: {}\n"
    code = commit({"src/a.py": "v1\n", "dvc.yaml": "stages: {}\n", "dvc.lock": lock.format(1),
                   "reports/r.json": "1\n"})  # fmt: skip
    rerun = commit({"reports/r.json": "2\n", "dvc.lock": lock.format(2)})  # results rerun
    recorded_ = commit({"dvc.lock": lock.format(3)})  # a record: only the lock changes
    edited = commit({"src/a.py": "v2\n"})  # a code change
    key = golden.build_key
    try:
        # The results read, not the revision's own, are in the key.
        assert key(code, rerun) == key(rerun, rerun) != key(code, code)
        # A commit that only records stages reuses the build of the code it records.
        assert key(rerun, recorded_) == key(rerun, rerun)
        assert key(edited, edited) != key(recorded_, edited)
    finally:
        golden.results.cache_clear()


# A record renews only outputs that BASE's code made -------------------------------------


PIPELINE_ON_CODE = """\
stages:
  make:
    cmd: python -c "open('out.txt', 'w').write('x')"
    deps:
      - src/pkg
      - src/one.py
    outs:
      - out.txt
"""


def test_a_stage_made_by_other_code_than_bases_is_not_covered_by_its_proof(
    tmp_path: Path, monkeypatch
):

    repo = pipeline_repo(tmp_path, PIPELINE_ON_CODE)
    real_git = golden.git
    monkeypatch.setattr(golden, "git", lambda *a, cwd=repo: real_git(*a, cwd=cwd))
    monkeypatch.setattr(golden, "ROOT", repo)
    golden.git_md5.cache_clear()

    def commit(files: dict[str, str]) -> str:
        return commit_files(repo, files)

    try:
        base = commit({"src/pkg/a.py": "v1\n", "src/pkg/b/c.py": "v1\n", "src/one.py": "v1\n"})
        third = commit({"src/pkg/a.py": "v2\n"})  # the code the run is made on
        assert dvc(repo, "repro").returncode == 0
        entry = yaml.safe_load((repo / "dvc.lock").read_text())["stages"]["make"]
        # The hashes are DVC's own, for a folder and for a file.
        recorded = {d["path"]: d["md5"] for d in entry["deps"]}
        assert recorded == {p: golden.git_md5(third, p) for p in ("src/pkg", "src/one.py")}
        assert golden.git_md5(base, "src/pkg") != recorded["src/pkg"]
        assert golden.git_md5(base, "src/none") is None
        changed = {"src/pkg", "src/one.py"}
        assert golden.made_on(entry, "dvc.yaml", third, changed)
        # The run was made between BASE and HEAD: a proof against BASE does not cover it.
        assert not golden.made_on(entry, "dvc.yaml", base, changed)
        # Only the deps its status names changed are compared.
        assert golden.made_on(entry, "dvc.yaml", base, {"src/one.py"})
        # A base of HEAD's tree with BASE's code differs from HEAD in src/ alone.
        commit({"docs.md": "a doc\n"})
        synthetic = golden.code_base(base, "HEAD")
        diff = golden.git("diff", "--name-only", synthetic, "HEAD").splitlines()
        assert diff == ["src/pkg/a.py"]
        assert golden.git("rev-parse", f"{synthetic}^") == golden.git("rev-parse", "HEAD")
    finally:
        golden.git_md5.cache_clear()
