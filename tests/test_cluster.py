"""The sweep through the SLURM profile on a real single-node SLURM cluster (slurmctld +
slurmd + munged on loopback, started by workflow/cluster/slurm.sh) equals a local run.

Marked ``cluster``: run by ``make test-cluster`` (which .ci/run calls), not by ``make test``.
If SLURM cannot be installed or started the test fails with the reason; it never skips.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time

import numpy as np
import pandas as pd
import pytest

from inclpv.workflow.artifacts import read_artifact

from .conftest import ROOT, snakemake

pytestmark = pytest.mark.cluster
SCRIPT = ROOT / "workflow" / "cluster" / "slurm.sh"
OVERLAY = ROOT / "tests" / "data" / "cluster_sweep.yaml"


def _script(*args, env):
    run = subprocess.run(["bash", str(SCRIPT), *args], capture_output=True, text=True, env=env, timeout=600)
    if run.returncode != 0:
        pytest.fail(
            f"SLURM could not be {'installed' if args[0] == 'install' else 'started'}: "
            f"{run.stderr.strip() or run.stdout.strip()}",
            pytrace=False,
        )
    return run


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    env = {**os.environ, "INCLPV_SLURM_DIR": str(tmp_path_factory.mktemp("slurm"))}
    _script("install", env=env)
    _script("start", env=env)
    env["SLURM_CONF"] = f"{env['INCLPV_SLURM_DIR']}/slurm.conf"
    yield env
    subprocess.run(["bash", str(SCRIPT), "stop"], env=env, capture_output=True, timeout=120)


def _copy_repo(target):
    target.mkdir(parents=True)
    for item in ("Snakefile", "workflow", "config", "src", "tests"):
        source = ROOT / item
        (shutil.copytree if source.is_dir() else shutil.copy2)(source, target / item)
    return target


def test_sweep_on_slurm_equals_local_run(cluster, tmp_path, monkeypatch):
    local = _copy_repo(tmp_path / "local")
    remote = _copy_repo(tmp_path / "slurm")
    started = time.perf_counter()
    snakemake(local, "sweep", "--cores", "2", "--quiet", "--configfile", str(OVERLAY))
    local_seconds = time.perf_counter() - started
    # the cluster run starts from the local run's upstream artifacts (synthesis, observer),
    # so the SLURM jobs are the sweep itself
    shutil.copytree(local / "results", remote / "results", dirs_exist_ok=True)
    shutil.copytree(local / ".snakemake", remote / ".snakemake", dirs_exist_ok=True)
    for stale in ("sweep", "tables", "figures"):
        shutil.rmtree(remote / "results" / stale, ignore_errors=True)
    for name, value in cluster.items():
        monkeypatch.setenv(name, value)
    started = time.perf_counter()
    run = snakemake(
        remote,
        "sweep",
        "--profile",
        "workflow/profiles/slurm",
        "--slurm-keep-successful-logs",
        "--configfile",
        str(OVERLAY),
    )
    slurm_seconds = time.perf_counter() - started
    log = run.stdout + run.stderr
    jobs = log.count("has been submitted with SLURM jobid")
    assert jobs >= 6, f"expected the 6 sweep chunks as SLURM jobs, saw {jobs}:\n{run.stderr[-3000:]}"
    a = read_artifact(local / "results" / "tables" / "sweep.csv", stage="tables").data
    b = read_artifact(remote / "results" / "tables" / "sweep.csv", stage="tables").data
    assert len(a) == len(b) == 4 * 3  # 4 points, three controller kinds
    numeric = [c for c in a.columns if c != "wall_seconds" and pd.api.types.is_numeric_dtype(a[c])]
    np.testing.assert_allclose(b[numeric].to_numpy(float), a[numeric].to_numpy(float), rtol=1e-9, atol=1e-12)
    assert (a.drop(columns=numeric + ["wall_seconds"]) == b.drop(columns=numeric + ["wall_seconds"])).all().all()
    print(
        f"\nsweep: local {local_seconds:.1f} s; SLURM {slurm_seconds:.1f} s for {jobs} jobs "
        f"({60 * jobs / slurm_seconds:.1f} jobs/min)"
    )
