"""What a workflow parse needs of the system files, remembered across parses: every Snakemake
command parses the workflow, and validating every system file (sympy, the expression parser)
costs half a second, so the entries of an unchanged folder are read from a cache.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from .code_dependencies import package_digest, store_cache
from .config import load_systems, system_files

__all__ = ["SystemEntry", "workflow_systems"]


@dataclass(frozen=True)
class SystemEntry:
    """What a workflow needs of a validated system file (:func:`workflow_systems`): its name,
    its file, its scenarios' names, whether it has an ``incremental_gain`` and a ``sampling``
    section, the sampling block's Ts, and whether it has a ``sampled_design`` block."""

    name: str
    path: Path
    scenarios: tuple[str, ...]
    incremental_gain: bool
    sampling: bool = False
    sampling_time: float | None = None
    sampled_design: bool = False


def workflow_systems(systems_dir: str | Path, cache_dir: str | Path) -> dict[str, SystemEntry]:
    """:func:`load_systems`, as the :class:`SystemEntry` of each system, with the validation
    remembered: the entries are kept in ``cache_dir`` under the SHA-256 of the files (names
    and bytes) and of the package's modules and schemas, so that a workflow parse (every
    Snakemake command) whose system files and code are unchanged reads them instead of
    loading sympy and validating every file again (0.5 s). Any edit of a file or of the
    package validates anew (with :func:`load_systems`' errors) and starts a new file.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     first, again = workflow_systems("config/systems", tmp), workflow_systems("config/systems", tmp)
    >>> first == again, first["duffing"].scenarios
    (True, ('undisturbed', 'disturbed'))
    """
    path = _systems_cache_file(systems_dir, cache_dir)
    if path is not None:
        try:
            return {
                item["name"]: SystemEntry(
                    item["name"],
                    Path(item["path"]),
                    tuple(item["scenarios"]),
                    bool(item["incremental_gain"]),
                    bool(item["sampling"]),
                    item["sampling_time"],
                    bool(item["sampled_design"]),
                )
                for item in json.loads(path.read_text())
            }
        except (OSError, ValueError, KeyError, TypeError):  # not validated yet (or an unreadable cache file)
            pass
    entries = {
        name: SystemEntry(
            name,
            spec.path,
            tuple(spec.scenarios),
            spec.incremental_gain is not None,
            spec.sampling is not None,
            spec.sampling.Ts if spec.sampling else None,
            spec.sampled_design is not None,
        )
        for name, spec in load_systems(systems_dir).items()
    }  # its errors, where a file is not valid
    if path is not None:
        stale = path.name.rsplit("-", 1)[0] + "-*.json"  # systems-FOLDER-*.json: the folder's other contents
        try:  # best effort: a parse that cannot write the cache validates again next time
            store_cache(
                path,
                [
                    {
                        "name": e.name,
                        "path": str(e.path),
                        "scenarios": list(e.scenarios),
                        "incremental_gain": e.incremental_gain,
                        "sampling": e.sampling,
                        "sampling_time": e.sampling_time,
                        "sampled_design": e.sampled_design,
                    }
                    for e in entries.values()
                ],
                stale,
            )
        except OSError:
            pass
    return entries


def _systems_cache_file(systems_dir, cache_dir) -> Path | None:
    """:func:`workflow_systems`' file for the folder's current files and the package's sources,
    ``systems-FOLDER-DIGEST.json``; None where the folder or a file cannot be read (then
    :func:`load_systems` says why)."""
    digest = hashlib.sha256(package_digest(("**/*.py", "**/*.c", "schemas/*")).encode())
    try:
        for file in system_files(systems_dir):
            digest.update(file.name.encode() + b"\0" + file.read_bytes() + b"\0")
    except (OSError, ConfigError):
        return None
    folder = hashlib.sha256(str(systems_dir).encode()).hexdigest()[:8]  # the entries' paths are the folder's as given
    return Path(cache_dir) / f"systems-{folder}-{digest.hexdigest()[:16]}.json"
