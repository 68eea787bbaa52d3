"""The Snakemake workflow end to end, in a copy of the repository: it builds every
embedding artifact, reruns exactly what a change touches, and refuses a bad config with
one readable message."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from inclpv.artifacts import read_artifact

from .conftest import ROOT, SYSTEM_NAMES

SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def snakemake(workdir, *args, check=True):
    env = {**os.environ, "PYTHONPATH": str(workdir / "src")}
    run = subprocess.run([*SNAKEMAKE, *args], cwd=workdir, capture_output=True, text=True, env=env, timeout=600)
    if check and run.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{run.stdout}\n{run.stderr}")
    return run


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    target = tmp_path_factory.mktemp("repo")
    for item in ("Snakefile", "workflow", "config", "src"):
        source = ROOT / item
        (shutil.copytree if source.is_dir() else shutil.copy2)(source, target / item)
    snakemake(target, "--cores", "2", "--quiet")
    return target


def test_full_run_builds_every_embedding(workdir):
    for system in SYSTEM_NAMES:
        for kind in ("standard", "incremental"):
            art = read_artifact(workdir / "results" / "embedding" / system / f"{kind}.npz", stage="embedding")
            assert art.data["A"].shape == (2, 5, 5)
            assert art.meta["info"]["verification"]["symbolic"]
    table = read_artifact(workdir / "results" / "tables" / "embedding.csv").data
    assert len(table) == 6
    assert (workdir / "results" / "tables" / "embedding.md").read_text().startswith("| system")


def test_rerun_has_nothing_to_do(workdir):
    assert "Nothing to be done" in snakemake(workdir, "-n").stdout


def test_changing_one_system_reruns_only_that_system(workdir):
    time.sleep(1.1)
    path = workdir / "config" / "systems" / "disk.yaml"
    path.write_text(path.read_text() + "# edited\n")  # content, not just mtime: snakemake checksums inputs
    plan = snakemake(workdir, "-n", "--printshellcmds").stdout
    assert "--system disk" in plan
    assert "--system duffing" not in plan and "--system scorletti" not in plan
    assert "embedding-table" in plan


def test_bad_config_stops_with_one_message(workdir, tmp_path):
    bad = tmp_path / "repo"
    shutil.copytree(workdir, bad, ignore=shutil.ignore_patterns("results", ".snakemake"))
    path = bad / "config" / "systems" / "duffing.yaml"
    path.write_text(path.read_text().replace("range: {p: [0, 2]}", "range: {p: [2, 0]}", 1))
    run = snakemake(bad, "-n", check=False)
    assert run.returncode != 0
    output = run.stdout + run.stderr
    assert "Traceback" not in output
    assert "inclpv: configuration error: config/systems/duffing.yaml: embedding.incremental.range.p: min 2 > max 0" \
        in output
