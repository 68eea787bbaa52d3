"""Shared fixtures: the repository's own config, plants and embeddings (built once)."""

from __future__ import annotations

import shutil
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
