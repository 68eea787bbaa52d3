"""Versioned artifacts: data files with a JSON sidecar, written atomically, verified on read.

An artifact ``results/embedding/duffing/incremental.npz`` comes with
``results/embedding/duffing/incremental.meta.json`` holding the artifact schema version,
the SHA-256 of the data file, the producing stage, the ``inclpv`` version, the git commit
and dirty flag, the hash of the config subtree it was made from, the hashes of its input
artifacts, the versions of the key packages, the numerical kernels the process ran
(:func:`inclpv.workflow.reproducibility.loaded_kernels`) and stage-specific ``info``.

Both files are written to temporary names and renamed into place (data first, sidecar
last), so an interrupted run never leaves a pair that verifies but is incomplete.
:func:`read_artifact` refuses a missing sidecar, a schema-version mismatch, a stage
mismatch, or data whose hash differs from the sidecar, with a message that says how to
rebuild the file.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import subprocess
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArtifactError
from .reproducibility import loaded_kernels

__all__ = [
    "ARTIFACT_SCHEMA_VERSION",
    "atomic_write",
    "Artifact",
    "write_artifact",
    "read_artifact",
    "sidecar_path",
    "file_sha256",
    "config_hash",
]

#: Bump when the layout of any artifact changes; older artifacts are then refused.
ARTIFACT_SCHEMA_VERSION = 1

KEY_PACKAGES = ("numpy", "scipy", "sympy", "control", "cvxpy", "clarabel", "pandas", "matplotlib", "snakemake")
REPO_ROOT = Path(__file__).resolve().parents[3]
_UMASK = os.umask(0)
os.umask(_UMASK)


@dataclass(frozen=True)
class Artifact:
    """The data of an artifact (dict of arrays, dict, or DataFrame) and its sidecar."""

    path: Path
    data: Any
    meta: dict


def config_hash(subtree: Any) -> str:
    """SHA-256 of a config subtree in canonical JSON form (sorted keys)."""
    text = json.dumps(subtree, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def sidecar_path(path: str | Path) -> Path:
    """``a/b/name.npz`` -> ``a/b/name.meta.json``."""
    path = Path(path)
    return path.with_name(path.name.split(".")[0] + ".meta.json")


def file_sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_artifact(
    path: str | Path,
    data,
    *,
    stage: str,
    config: Any = None,
    inputs: Iterable[str | Path] = (),
    info: dict | None = None,
) -> dict:
    """Write ``data`` to ``path`` and its sidecar, atomically.

    ``data`` is a mapping of arrays for ``.npz``, a JSON-serializable mapping for
    ``.json``, or a :class:`pandas.DataFrame` for ``.csv``. Returns the sidecar dict.
    """
    path = Path(path)
    payload = _serialize(path, data)
    meta = {
        "artifact_schema_version": ARTIFACT_SCHEMA_VERSION,
        "file": path.name,
        "sha256": hashlib.sha256(payload).hexdigest(),
        "stage": stage,
        "inclpv_version": _version("inclpv"),
        "git": _git_state(),
        "config_sha256": config_hash(config) if config is not None else None,
        "inputs": {str(p): file_sha256(p) for p in inputs},
        "packages": {name: _version(name) for name in KEY_PACKAGES},
        "kernels": loaded_kernels(),
        "info": _jsonable(info or {}),
    }
    side = json.dumps(meta, indent=2, sort_keys=True).encode() + b"\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, payload)
    atomic_write(sidecar_path(path), side)
    return meta


def read_artifact(path: str | Path, *, stage: str | None = None) -> Artifact:
    """Read and verify an artifact written by :func:`write_artifact`.

    Raises
    ------
    ArtifactError
        If the data or sidecar is missing or unreadable, the schema version or stage does
        not match, or the data's SHA-256 differs from the sidecar's.
    """
    path = Path(path)
    hint = f"rebuild it: snakemake --cores 2 --forcerun {path}"
    side = sidecar_path(path)
    if not path.is_file():
        raise ArtifactError(f"{path}: artifact missing; {hint}")
    if not side.is_file():
        raise ArtifactError(f"{path}: sidecar {side.name} missing, the artifact cannot be verified; {hint}")
    try:
        meta = json.loads(side.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ArtifactError(f"{side}: sidecar is not valid JSON ({err}); {hint}") from None
    version = meta.get("artifact_schema_version")
    if version != ARTIFACT_SCHEMA_VERSION:
        raise ArtifactError(
            f"{path}: artifact schema version {version!r}, this inclpv reads version {ARTIFACT_SCHEMA_VERSION}; {hint}"
        )
    if stage is not None and meta.get("stage") != stage:
        raise ArtifactError(f"{path}: made by stage {meta.get('stage')!r}, expected {stage!r}; {hint}")
    payload = path.read_bytes()
    if hashlib.sha256(payload).hexdigest() != meta.get("sha256"):
        raise ArtifactError(f"{path}: content does not match the SHA-256 in {side.name} (corrupted or edited); {hint}")
    try:
        data = _deserialize(path, payload)
    except Exception as err:  # the hash matched, so this is a format bug, still say which file
        raise ArtifactError(f"{path}: cannot be parsed ({err}); {hint}") from None
    return Artifact(path=path, data=data, meta=meta)


# --------------------------------------------------------------------------- internals


def _serialize(path: Path, data) -> bytes:
    suffix = path.suffix
    if suffix == ".npz":
        buffer = io.BytesIO()
        np.savez(buffer, **{k: np.asarray(v) for k, v in data.items()})
        return buffer.getvalue()
    if suffix == ".json":
        return json.dumps(_jsonable(data), indent=2, sort_keys=True).encode() + b"\n"
    if suffix == ".csv":
        return data.to_csv(index=False, float_format="%.17g", lineterminator="\n").encode()
    raise ArtifactError(f"{path}: unsupported artifact type {suffix!r} (use .npz, .json or .csv)")


def _deserialize(path: Path, payload: bytes):
    if path.suffix == ".npz":
        with np.load(io.BytesIO(payload), allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    if path.suffix == ".json":
        return json.loads(payload)
    if path.suffix == ".csv":
        import pandas as pd

        return pd.read_csv(io.BytesIO(payload))
    raise ArtifactError(f"{path}: unsupported artifact type {path.suffix!r} (use .npz, .json or .csv)")


def atomic_write(path: Path, payload: bytes) -> None:
    """Write ``payload`` to ``path`` atomically: a temporary file beside it, fsync, rename
    (a reader sees the old file or the new one, never half of one)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp creates 0600; artifacts are ordinary files
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


@cache
def _git_state() -> dict:
    def git(*args):
        return subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=10)

    try:
        head = git("rev-parse", "HEAD")
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    if head.returncode != 0:
        return {"commit": None, "dirty": None}
    return {"commit": head.stdout.strip(), "dirty": bool(status.stdout.strip())}
