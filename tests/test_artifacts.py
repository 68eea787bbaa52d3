"""Versioned artifacts: round trip, provenance, atomic writes, and every refusal."""

import json
import os

import numpy as np
import pandas as pd
import pytest

from inclpv.errors import ArtifactError
from inclpv.workflow import artifacts
from inclpv.workflow.artifacts import ARTIFACT_SCHEMA_VERSION, read_artifact, sidecar_path, write_artifact
from inclpv.workflow.stages import embedding_stage, load_generalized_plant

from .conftest import ROOT


@pytest.fixture
def npz(tmp_path):
    path = tmp_path / "stage" / "thing.npz"
    source = tmp_path / "input.json"
    write_artifact(source, {"a": 1}, stage="upstream")
    write_artifact(
        path,
        {"A": np.arange(6.0).reshape(2, 3), "gamma": np.float64(1.2)},
        stage="synthesis",
        config={"k": 1},
        inputs=[source],
        info={"status": "optimal"},
    )
    return path


def test_round_trip_and_provenance(npz):
    art = read_artifact(npz, stage="synthesis")
    np.testing.assert_array_equal(art.data["A"], np.arange(6.0).reshape(2, 3))
    assert art.data["gamma"] == 1.2
    meta = art.meta
    assert meta["artifact_schema_version"] == ARTIFACT_SCHEMA_VERSION
    assert meta["stage"] == "synthesis" and meta["info"] == {"status": "optimal"}
    assert len(meta["sha256"]) == 64 and len(meta["config_sha256"]) == 64
    assert list(meta["inputs"].values()) == [artifacts.file_sha256(npz.parent.parent / "input.json")]
    assert {"numpy", "scipy", "cvxpy", "clarabel", "control"} <= set(meta["packages"])
    assert set(meta["git"]) == {"commit", "dirty"}
    assert meta["inclpv_version"]


def test_json_and_csv_round_trip(tmp_path):
    write_artifact(tmp_path / "x.json", {"gamma": np.float64(0.9), "v": np.arange(3)}, stage="t")
    assert read_artifact(tmp_path / "x.json").data == {"gamma": 0.9, "v": [0, 1, 2]}
    frame = pd.DataFrame({"system": ["duffing"], "gamma": [1 / 3]})
    write_artifact(tmp_path / "x.csv", frame, stage="t")
    back = read_artifact(tmp_path / "x.csv").data
    assert back["gamma"][0] == 1 / 3  # full precision
    assert back["system"][0] == "duffing"


def test_writes_are_deterministic(tmp_path):
    data = {"A": np.eye(3)}
    first = write_artifact(tmp_path / "a.npz", data, stage="s")
    bytes_a = (tmp_path / "a.npz").read_bytes()
    second = write_artifact(tmp_path / "a.npz", data, stage="s")
    assert (tmp_path / "a.npz").read_bytes() == bytes_a
    assert first == second


def test_sidecar_name(tmp_path):
    assert sidecar_path(tmp_path / "incremental.npz") == tmp_path / "incremental.meta.json"
    assert sidecar_path("results/tables/gamma.csv").name == "gamma.meta.json"


def test_refuses_a_missing_artifact(tmp_path):
    with pytest.raises(ArtifactError, match="artifact missing; rebuild it: snakemake --cores 2 --forcerun"):
        read_artifact(tmp_path / "nothing.npz")


def test_refuses_a_missing_sidecar(npz):
    sidecar_path(npz).unlink()
    with pytest.raises(ArtifactError, match="sidecar thing.meta.json missing"):
        read_artifact(npz)


def test_refuses_changed_bytes(npz):
    payload = bytearray(npz.read_bytes())
    payload[len(payload) // 2] ^= 0xFF
    npz.write_bytes(bytes(payload))
    with pytest.raises(ArtifactError, match="does not match the SHA-256 in thing.meta.json"):
        read_artifact(npz)


def test_refuses_another_schema_version(npz):
    side = sidecar_path(npz)
    meta = json.loads(side.read_text())
    meta["artifact_schema_version"] = ARTIFACT_SCHEMA_VERSION + 1
    side.write_text(json.dumps(meta))
    with pytest.raises(ArtifactError, match=f"schema version {ARTIFACT_SCHEMA_VERSION + 1}, this inclpv reads"):
        read_artifact(npz)


def test_refuses_a_broken_sidecar(npz):
    sidecar_path(npz).write_text("{not json")
    with pytest.raises(ArtifactError, match="sidecar is not valid JSON"):
        read_artifact(npz)


def test_refuses_the_wrong_stage(npz):
    with pytest.raises(ArtifactError, match="made by stage 'synthesis', expected 'embedding'"):
        read_artifact(npz, stage="embedding")


def test_interrupted_write_leaves_nothing_that_verifies(tmp_path, monkeypatch):
    """A crash between the data and the sidecar rename: no temp files, and no pair that verifies."""
    path = tmp_path / "x.npz"
    real_replace = os.replace

    def crash_on_sidecar(src, dst):
        if str(dst).endswith(".meta.json"):
            raise KeyboardInterrupt("killed")
        return real_replace(src, dst)

    monkeypatch.setattr(artifacts.os, "replace", crash_on_sidecar)
    with pytest.raises(KeyboardInterrupt):
        write_artifact(path, {"A": np.eye(2)}, stage="s")
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.npz"]
    with pytest.raises(ArtifactError, match="sidecar x.meta.json missing"):
        read_artifact(path)
    # an old sidecar next to new data is refused as well
    write_artifact(path, {"A": np.eye(2)}, stage="s")
    monkeypatch.setattr(artifacts.os, "replace", crash_on_sidecar)
    with pytest.raises(KeyboardInterrupt):
        write_artifact(path, {"A": 2 * np.eye(2)}, stage="s")
    monkeypatch.undo()
    with pytest.raises(ArtifactError, match="does not match the SHA-256"):
        read_artifact(path)


def test_embedding_artifact_round_trip(tmp_path, generalized):
    out = tmp_path / "incremental.npz"
    meta = embedding_stage(ROOT / "config" / "config.yaml", "duffing", "incremental", out)
    assert meta["info"]["range_covered"] and meta["info"]["verification"]["symbolic"]
    plant = load_generalized_plant(out)
    expected = generalized["duffing", "incremental"]
    for name, array in expected.arrays().items():
        np.testing.assert_array_equal(getattr(plant, name), array, err_msg=name)
    assert plant.state_names == expected.state_names
    data = read_artifact(out).data
    assert set(data) >= {"vertices", "A", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw"}
