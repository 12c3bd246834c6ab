"""Shared fixtures: the default world, a small generated dataset and that dataset on disk.

Also the thread settings the whole suite relies on, set here, once, before numpy or torch is
imported (a BLAS library reads them when it loads), and inherited by every subprocess a test
starts (``cdr train`` killed and resumed, ``dvc repro`` of a scratch copy):

* One BLAS and OpenMP thread per process. ``make test`` runs ``pytest -n 2``, two workers on
  two cores, and the tests that train set ``train.torch_threads: 1``; a numpy or MKL call that
  split a product over threads it may not get would add oversubscription and, where a library
  sizes its blocks by thread count, another summation order in one process than in the other.
  Bit-exact comparisons (a killed and resumed run against an uninterrupted one, a run against
  its repeat) compare two runs of this one machine under these same settings.
* ``MKL_CBWR=COMPATIBLE``: MKL's conditional numerical reproducibility. Without it MKL may pick
  a kernel by the memory alignment of its operands, which differs between two processes that
  allocate differently (a resumed run against an uninterrupted one); the compatible code path
  gives the same bits whatever the alignment, on this machine. It is not asked to make two
  CPUs agree: float results of training differ across CPUs, and no test compares with a number
  made on another machine.

Stage commands outside the tests run with the thread counts their params record
(``train.torch_threads``), as the committed results did.
"""

from __future__ import annotations

import os

for _name, _value in {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_CBWR": "COMPATIBLE",
}.items():
    os.environ[_name] = _value

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402
from scratch_repo import dvc, reproduced_once, scratch_copy  # noqa: E402

from cdr.common.config import WorldConfig  # noqa: E402
from cdr.sim.scenarios import ScenarioSet, generate_scenarios, write_scenarios  # noqa: E402


@pytest.fixture(scope="session")
def world() -> WorldConfig:
    """Return the paper's world: 800 x 600 px, R = 40 px, 8 steps per decision."""
    return WorldConfig()


@pytest.fixture(scope="session")
def small_set() -> ScenarioSet:
    """Return 40 generated scenarios with 3 intruders each (seed 7)."""
    return generate_scenarios(40, 3, seed=7)


@pytest.fixture
def scenario_file(tmp_path: Path, small_set: ScenarioSet) -> Path:
    """Return a fresh Parquet file holding ``small_set``."""
    return write_scenarios(small_set, tmp_path / "scenarios.parquet", info={"seed": 7})


def _repro_tiny(repo: Path) -> None:
    """Make ``repo`` a scratch copy with the tiny profile and run a plain ``dvc repro``."""
    scratch_copy(repo)
    done = dvc(repo, "repro")
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]


@pytest.fixture
def subset(tmp_path: Path) -> Path:
    """Return a tiny-profile copy for ``cdr repro`` runs of a few stages (test_repro_runner,
    test_repro_faults)."""
    return scratch_copy(tmp_path / "repo")


@pytest.fixture(scope="session")
def tiny_reproduced(tmp_path_factory: pytest.TempPathFactory, worker_id: str) -> Path:
    """Return a scratch copy of the repository with the tiny profile after a plain, sequential
    ``dvc repro``, built once for the whole run and shared by every xdist worker (test_pipeline
    and test_repro both need one; building it twice cost a few minutes of ``make test``).
    Read it through ``scratch_repo.copy_of``: another worker may be copying it."""
    base = tmp_path_factory.getbasetemp()
    if worker_id != "master":  # under xdist: the run's folder, above each worker's own
        base = base.parent
    return reproduced_once(base / "tiny-reproduced", _repro_tiny)
