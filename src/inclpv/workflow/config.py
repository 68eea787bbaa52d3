"""The configuration files: ``config/config.yaml`` (the settings of every stage and where
the systems and results are) and one YAML file per system under ``config/systems/``.

Each file is read, checked against its JSON schema and then semantically
(:mod:`inclpv.model.system_definition`); every problem is one :class:`ConfigError` whose message
names the file and the key. The objects it builds (:mod:`inclpv.model.specs`,
:mod:`inclpv.model.settings`) are the library's own, usable without any file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ConfigError
from ..model.settings import (
    AnalysisSettings,
    EmbeddingSettings,
    FactorRange,
    GainSettings,
    MetricsSettings,
    Settings,
    SimulationSettings,
    SweepSettings,
    SynthesisSettings,
    VelocitySettings,
)
from ..model.specs import SystemSpec
from ..model.system_definition import load_system, load_systems, read_yaml, system_files, validate_schema
from ..names import KINDS
from .artifacts import config_hash

__all__ = [
    "GlobalConfig",
    "KINDS",
    "load_global_config",
    "global_config_from_dict",
    "load_system",
    "load_systems",
    "system_files",
    "check_gain_systems",
    "check_sweep",
    "config_hash",
]


@dataclass(frozen=True)
class GlobalConfig:
    """The global settings of ``config/config.yaml``."""

    path: Path
    systems_dir: Path
    results_dir: Path
    embedding: EmbeddingSettings
    synthesis: SynthesisSettings
    analysis: AnalysisSettings
    simulation: SimulationSettings
    velocity: VelocitySettings
    metrics: MetricsSettings
    incremental_gain: GainSettings
    sweep: SweepSettings
    raw: dict = field(repr=False)
    examples_dir: Path | None = None

    @property
    def settings(self) -> Settings:
        """The library's settings of every step (what the studies take)."""
        return Settings(
            embedding=self.embedding,
            synthesis=self.synthesis,
            analysis=self.analysis,
            simulation=self.simulation,
            velocity=self.velocity,
            metrics=self.metrics,
        )

    def system_file(self, name: str) -> Path:
        """The file of system ``name``: in ``systems_dir``, else in ``examples_dir``."""
        for folder in (self.systems_dir, self.examples_dir):
            if folder is not None and (folder / f"{name}.yaml").is_file():
                return folder / f"{name}.yaml"
        where = " or ".join(str(f) for f in (self.systems_dir, self.examples_dir) if f is not None)
        raise ConfigError(f"no system {name!r}: no file {name}.yaml in {where}")


def load_global_config(path: str | Path = "config/config.yaml") -> GlobalConfig:
    """Load and validate the global configuration file.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``config.yaml``; folders in it are relative to the repository root when the
        file lies in a ``config/`` folder, else to the working directory.

    Returns
    -------
    GlobalConfig
        The settings of every stage.

    Examples
    --------
    >>> settings = load_global_config("config/config.yaml")
    >>> settings.synthesis.solver, settings.systems_dir.name
    ('CLARABEL', 'systems')
    """
    path = Path(path)
    return global_config_from_dict(read_yaml(path), path)


def global_config_from_dict(raw: dict, path: str | Path = "config/config.yaml") -> GlobalConfig:
    """Validate an already parsed global config (e.g. Snakemake's ``config``)."""
    path = Path(path)
    validate_schema(raw, "config.schema.yaml", path)
    root = path.resolve().parent.parent if path.resolve().parent.name == "config" else Path.cwd()
    return GlobalConfig(
        path=path,
        systems_dir=_resolve(root, raw["systems_dir"]),
        results_dir=_resolve(root, raw["results_dir"]),
        examples_dir=_resolve(root, raw["examples_dir"]) if raw.get("examples_dir") else None,
        embedding=EmbeddingSettings(**raw["embedding"]),
        synthesis=SynthesisSettings(**raw["synthesis"]),
        analysis=AnalysisSettings(**raw["analysis"]),
        simulation=SimulationSettings(**raw["simulation"]),
        velocity=VelocitySettings(**raw["velocity"]),
        metrics=MetricsSettings(**raw["metrics"]),
        incremental_gain=GainSettings(
            **(
                raw["incremental_gain"]
                | {
                    "systems": tuple(raw["incremental_gain"]["systems"]),
                    "operating_grid": tuple(raw["incremental_gain"]["operating_grid"]),
                }
            )
        ),
        sweep=SweepSettings(
            systems=tuple(raw["sweep"]["systems"]),
            scenario=raw["sweep"]["scenario"],
            disturbance_factors=FactorRange(**raw["sweep"]["disturbance_factors"]),
            reference_factors=FactorRange(**raw["sweep"]["reference_factors"]),
            points_per_job=raw["sweep"]["points_per_job"],
        ),
        raw=raw,
    )


def check_gain_systems(gain: GainSettings, specs: dict[str, SystemSpec]) -> None:
    """The measured systems (SystemSpec or workflow_systems' entries) exist and have an ``incremental_gain`` section."""
    for name in gain.systems:
        if name not in specs:
            raise ConfigError(f"config.yaml: incremental_gain.systems: no system {name!r} (have {sorted(specs)})")
        if not specs[name].incremental_gain:  # None (a SystemSpec) or False (a SystemEntry)
            raise ConfigError(
                f"{specs[name].path}: incremental_gain: missing (listed in config.yaml "
                f"incremental_gain.systems); give horizon, reference, disturbance, bandwidth"
            )


def check_sweep(sweep: SweepSettings, specs: dict[str, SystemSpec], only: str | None = None) -> None:
    """The sweep's systems (or just ``only``, which must be one of them) exist and have its scenario."""
    if only is not None and only not in sweep.systems:
        raise ConfigError(f"config.yaml: sweep.systems: {only!r} is not swept (sweep.systems = {list(sweep.systems)})")
    for name in [only] if only is not None else sweep.systems:
        if name not in specs:
            raise ConfigError(f"config.yaml: sweep.systems: no system {name!r} (have {sorted(specs)})")
        if sweep.scenario not in specs[name].scenarios:
            raise ConfigError(f"config.yaml: sweep.scenario: system {name!r} has no scenario {sweep.scenario!r}")


def _resolve(root: Path, value: str) -> Path:
    p = Path(value)
    return p if p.is_absolute() else root / p
