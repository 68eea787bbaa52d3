"""The same numbers on every x86-64 CPU: every process of the pipeline runs the x86-64
baseline kernels (inclpv.workflow.reproducibility), whoever starts it, and the artifacts say so."""

import os
import platform
import subprocess
import sys

import pytest

from inclpv.workflow.artifacts import read_artifact
from inclpv.workflow.reproducibility import BASELINE_BLAS, PINNED_ENVIRONMENT, is_baseline, loaded_kernels, pin_kernels

from .conftest import SET_BY_THE_ENVIRONMENT, copy_repository

pytestmark = pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="the pinned kernels are x86-64's")


def _assert_baseline(kernels):
    assert kernels["blas"] and set(kernels["blas"].values()) <= BASELINE_BLAS, kernels
    assert kernels["numpy_simd"] == [], kernels
    assert is_baseline(kernels)


def test_the_test_processes_run_the_baseline_kernels_or_the_environments_own():
    """The baseline kernels, unless the environment chose a BLAS kernel itself: then that one
    (a value the user set is kept), and numpy's SIMD still pinned unless it chose that too."""
    import scipy.linalg  # noqa: F401 - loads scipy's own OpenBLAS

    kernels = loaded_kernels()
    assert {"numpy", "scipy"} <= set(kernels["blas"])  # and those other wheels bundle (slycot, scs, ...)
    if "OPENBLAS_CORETYPE" not in SET_BY_THE_ENVIRONMENT:
        assert set(kernels["blas"].values()) <= BASELINE_BLAS, kernels
    else:
        chosen = SET_BY_THE_ENVIRONMENT["OPENBLAS_CORETYPE"].lower()
        baseline = {k.lower() for k in BASELINE_BLAS}
        names = baseline if chosen in baseline else {chosen}  # OpenBLAS builds name Prescott either way
        assert {kernel.lower() for kernel in kernels["blas"].values()} <= names, kernels
        assert not is_baseline(kernels) or chosen in {k.lower() for k in BASELINE_BLAS}
    if "NPY_DISABLE_CPU_FEATURES" not in SET_BY_THE_ENVIRONMENT:
        assert kernels["numpy_simd"] == [], kernels


def test_a_users_own_choice_is_kept():
    env = {"OPENBLAS_CORETYPE": "Haswell"}
    assert pin_kernels(env) == ["NPY_DISABLE_CPU_FEATURES"]
    assert env == {
        "OPENBLAS_CORETYPE": "Haswell",
        "NPY_DISABLE_CPU_FEATURES": PINNED_ENVIRONMENT["NPY_DISABLE_CPU_FEATURES"],
    }


@pytest.fixture(scope="module")
def unpinned(tmp_path_factory):
    """A copy of the repository and an environment without the pinning variables."""
    work = copy_repository(tmp_path_factory.mktemp("reproducibility") / "repo")
    env = {k: v for k, v in os.environ.items() if k not in PINNED_ENVIRONMENT} | {"PYTHONPATH": str(work / "src")}
    return work, env


@pytest.mark.integration
def test_a_stage_started_without_the_variables_pins_itself(unpinned):
    work, env = unpinned
    output = work / "alone" / "standard.npz"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "inclpv",
            "embedding",
            "--system",
            "duffing",
            "--kind",
            "standard",
            "--output",
            str(output),
        ],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    _assert_baseline(read_artifact(output, stage="embedding").meta["kernels"])


@pytest.mark.integration
def test_a_run_started_without_the_variables_pins_its_jobs(unpinned):
    work, env = unpinned
    # Table I's job is served: it runs in a child of the job server, whose numpy the server
    # loaded with the environment of the Snakemake process (the job's own pin comes too late)
    target = work / "results" / "tables" / "table1_disk_parameters.csv"
    run = subprocess.run(
        [sys.executable, "-m", "snakemake", "--cores", "1", str(target.relative_to(work))],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    _assert_baseline(read_artifact(target).meta["kernels"])
