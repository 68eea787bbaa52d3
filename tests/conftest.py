"""Shared fixtures: the repository's own config, plants and embeddings (built once)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from inclpv.config import KINDS, load_global_config, load_systems
from inclpv.embedding import derive_embedding
from inclpv.plant import build_generalized_plant
from inclpv.systems import NonlinearPlant

ROOT = Path(__file__).resolve().parents[1]
SYSTEM_NAMES = ("duffing", "disk", "scorletti")


@pytest.fixture(scope="session")
def settings():
    return load_global_config(ROOT / "config" / "config.yaml")


@pytest.fixture(scope="session")
def specs(settings):
    return load_systems(settings.systems_dir)


@pytest.fixture(scope="session")
def plants(specs):
    return {name: NonlinearPlant.from_spec(spec) for name, spec in specs.items()}


@pytest.fixture(scope="session")
def models(plants, settings):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scorletti's documented range excess
        return {(name, kind): derive_embedding(plant, kind, settings.embedding)
                for name, plant in plants.items() for kind in KINDS}


@pytest.fixture(scope="session")
def generalized(specs, models):
    return {key: build_generalized_plant(specs[key[0]], model) for key, model in models.items()}


@pytest.fixture
def system_dir(tmp_path):
    """A writable copy of config/systems for tests that edit or add system files."""
    target = tmp_path / "systems"
    shutil.copytree(ROOT / "config" / "systems", target)
    return target


def snakemake(workdir, *args, check=True):
    """Run Snakemake in ``workdir`` with this interpreter; raise with its output on failure."""
    env = {**os.environ, "PYTHONPATH": str(workdir / "src")}
    run = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=workdir, capture_output=True, text=True,
                         env=env, timeout=1800)
    if check and run.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{run.stdout}\n{run.stderr}")
    return run


@pytest.fixture(scope="session")
def pipeline(tmp_path_factory):
    """A copy of the repository in which `snakemake --cores 2` has run the whole pipeline."""
    target = tmp_path_factory.mktemp("repo")
    for item in ("Snakefile", "workflow", "config", "src"):
        source = ROOT / item
        (shutil.copytree if source.is_dir() else shutil.copy2)(source, target / item)
    snakemake(target, "--cores", "2", "--quiet")
    return target
