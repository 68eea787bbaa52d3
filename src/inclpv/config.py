"""Loading and validation of the configuration: ``config/config.yaml`` and one file per
system under ``config/systems/``.

Each file is checked against its JSON schema (package data: ``inclpv/schemas/``) and then
semantically (names, expressions, intervals). Every problem is reported as one
:class:`ConfigError` whose message names the file and the key, e.g.
``config/systems/duffing.yaml: dynamics.v: unknown name 'qq' (declared names: ...)``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml

from .artifacts import config_hash  # noqa: F401 - re-exported
from .code_dependencies import package_digest, store_cache
from .errors import InclpvError
from .signals import KINDS  # noqa: F401 - the controller kinds the config describes

if TYPE_CHECKING:  # sympy (and the expression parser) load when a system is built: a workflow parse
    import sympy as sp  # whose systems are validated already (workflow_systems) needs neither

__all__ = [
    "ConfigError",
    "EmbeddingSettings",
    "SynthesisSettings",
    "AnalysisSettings",
    "SimulationSettings",
    "VelocitySettings",
    "MetricsSettings",
    "GlobalConfig",
    "EmbeddingSpec",
    "ScenarioSpec",
    "SystemSpec",
    "KINDS",
    "WEIGHTS",
    "load_global_config",
    "global_config_from_dict",
    "load_system",
    "load_systems",
    "SystemEntry",
    "workflow_systems",
    "system",
    "config_hash",
    "SCHEMA_DIR",
]

#: The weighting filters of the generalized plant (design.md section 2).
WEIGHTS = ("W1", "W2", "W3", "M")

#: The JSON schemas (YAML) of config.yaml and of a system file, shipped inside the package.
SCHEMA_DIR = resources.files("inclpv") / "schemas"


class ConfigError(InclpvError, ValueError):
    """A configuration file is missing, malformed, or semantically wrong.

    Parameters
    ----------
    message : str
        One line naming the file and the key, and what is wrong there.

    Examples
    --------
    >>> load_system("config/systems/nothing.yaml")
    Traceback (most recent call last):
    ...
    inclpv.config.ConfigError: config/systems/nothing.yaml: file not found
    """


# The settings of each stage. The defaults are the values of the shipped config/config.yaml
# (tests/test_config.py keeps the two equal), so the library needs no config file.


@dataclass(frozen=True)
class EmbeddingSettings:
    """Numerical settings of the embedding stage (``embedding:`` in config.yaml).

    Parameters
    ----------
    verify_samples : int
        Random points of the state region at which the embedding's identity
        ``A(psi(x)) = df/dx`` is checked.
    verify_tolerance : float
        Largest relative mismatch allowed at those points.
    range_grid : int
        Grid points per state for the range of psi over the state region.
    quadrature_nodes : int
        Gauss-Legendre nodes of the path integral rho(x, x*) (paper eq. (19)).
    seed : int
        Seed of the random check points.

    Examples
    --------
    >>> EmbeddingSettings(quadrature_nodes=32).quadrature_nodes
    32
    """

    verify_samples: int = 2000
    verify_tolerance: float = 1e-9
    range_grid: int = 2001
    quadrature_nodes: int = 16
    seed: int = 20211


@dataclass(frozen=True)
class RecoverySettings:
    """What the controller step tries after a failure (``synthesis.recovery``): bounded
    controller variables at the same X, Y, then X, Y anew at each back-off with each
    coupling ratio.

    Parameters
    ----------
    backoffs : sequence of float
        Relative back-offs of gamma tried in turn (larger ones trade gamma for margin).
    coupling_ratios : sequence of float
        Bounds on the condition of [[X, I], [I, Y]] tried at each back-off.
    solver_retries : sequence of dict
        Solver option sets added, in turn, to re-solve a solve that the solver ended in error,
        until one returns a solution (empty: none; :func:`~inclpv.solvers.solve_with_retry`).

    Examples
    --------
    >>> RecoverySettings(backoffs=[0.1]).backoffs
    (0.1,)
    """

    backoffs: tuple[float, ...] = (0.05, 0.08, 0.12, 0.2)
    coupling_ratios: tuple[float, ...] = (1.01, 1.1)
    solver_retries: tuple[dict, ...] = ({"static_regularization_constant": 1e-7}, {"max_step_fraction": 0.95},
                                        {"max_step_fraction": 0.9})

    def __post_init__(self):
        object.__setattr__(self, "backoffs", tuple(float(b) for b in self.backoffs))
        object.__setattr__(self, "coupling_ratios", tuple(float(c) for c in self.coupling_ratios))
        object.__setattr__(self, "solver_retries", tuple(dict(r) for r in self.solver_retries))


@dataclass(frozen=True)
class SynthesisSettings:
    """Solver and accuracy settings of the synthesis stage (``synthesis:`` in config.yaml,
    where each one is explained at length).

    Parameters
    ----------
    solver : str
        A cvxpy solver name.
    solver_options : dict
        Keyword options passed to that solver. ``max_threads: 1``: Clarabel's default (0, as
        many threads as cores) is slower on LMIs of this size and oversubscribes the cores when
        jobs run in parallel.
    lmi_margin : float
        Strictness margin of the LMIs (``M >= margin * I`` stands for ``M > 0``).
    check_tolerance : float
        Largest eigenvalue violation accepted when the solution is checked afterwards.
    reconstruction_tolerance : float
        Accuracy asked of the controller reconstructed from X, Y.
    max_refinements : int
        Bisection-free refinements of gamma_opt.
    improvement_tolerance : float
        Relative improvement below which a refinement counts as no progress.
    patience : int
        Refinements without progress before stopping.
    backoff : float
        Relative back-off of the implemented gamma over gamma_opt.
    backoff_margin : float
        Margin of the back-off step's LMIs.
    coupling_ratio : float
        Bound on the condition of [[X, I], [I, Y]] in the back-off step.
    conditioning_iterations : int
        Rounds of the conditioning step.
    recovery : RecoverySettings or dict
        What is tried after a failure.

    Examples
    --------
    >>> SynthesisSettings(backoff=0.05).backoff, SynthesisSettings().solver
    (0.05, 'CLARABEL')
    """

    solver: str = "CLARABEL"
    solver_options: dict = field(default_factory=lambda: {"tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8,
                                                           "tol_feas": 1e-8, "max_iter": 200, "max_threads": 1})
    lmi_margin: float = 1e-8
    check_tolerance: float = 1e-7
    reconstruction_tolerance: float = 1e-6
    max_refinements: int = 8
    improvement_tolerance: float = 1e-6
    patience: int = 2
    backoff: float = 0.03
    backoff_margin: float = 1e-4
    coupling_ratio: float = 1.01
    conditioning_iterations: int = 3
    recovery: RecoverySettings = field(default_factory=RecoverySettings)

    def __post_init__(self):
        if isinstance(self.recovery, dict):
            object.__setattr__(self, "recovery", RecoverySettings(**self.recovery))


@dataclass(frozen=True)
class AnalysisSettings:
    """Grids and tolerances of the certificates (``analysis:`` in config.yaml).

    Parameters
    ----------
    frozen_grid : int
        Points per scheduling variable of the frozen-gain grid.
    lti_grid : int
        Points per scheduling variable of the LTI lower bound's grid.
    certificate_tolerance : float
        Relative accuracy of the certified gamma.
    sampled_points : int
        Random points beside the vertices when the grid is not a tensor (n_p > 2).
    seed : int
        Seed of those points.

    Examples
    --------
    >>> AnalysisSettings().frozen_grid
    41
    """

    frozen_grid: int = 41
    lti_grid: int = 21
    certificate_tolerance: float = 1e-6
    sampled_points: int = 64
    seed: int = 20213


@dataclass(frozen=True)
class SimulationSettings:
    """Integrator settings of the simulation stage (``simulation:`` in config.yaml).

    Parameters
    ----------
    method : str
        ``"CVODE"`` (SUNDIALS' BDF, through scikit-sundae) or a
        :func:`scipy.integrate.solve_ivp` method.
    rtol, atol : float
        Its relative and absolute tolerances.
    output_rate : float
        Samples per second of the written signals.
    divergence_bound : float
        A run stops as diverged when the state leaves the state region enlarged by this factor.

    Examples
    --------
    >>> SimulationSettings(method="LSODA").method
    'LSODA'
    """

    method: str = "CVODE"
    rtol: float = 1e-8
    atol: float = 1e-10
    output_rate: float = 100
    divergence_bound: float = 10.0


@dataclass(frozen=True)
class VelocitySettings:
    """The velocity-form controller (``velocity:`` in config.yaml, design.md section 10).

    Parameters
    ----------
    anti_windup_gain : float
        Back-calculation gain, 1/s: ``deta/dt += gain * (sat(v) - v)`` with ``v = u + W3 d_i``
        the actuator's command before saturation (0: no anti-windup).
    rate_terms : bool
        Keep the terms ``-dBk/dt e`` and ``-dDk/dt e`` (from the true dx/dt, an idealization).
    dc_condition_tolerance : float
        Smallest singular value of ``[A_k B_k; C_k D_k]`` relative to its largest, on the grid.

    Examples
    --------
    >>> VelocitySettings(anti_windup_gain=0.0).rate_terms
    False
    """

    anti_windup_gain: float = 10.0
    rate_terms: bool = False
    dc_condition_tolerance: float = 1e-9


@dataclass(frozen=True)
class MetricsSettings:
    """Settling band and oscillation window of the metrics (``metrics:`` in config.yaml).

    Parameters
    ----------
    settling_band : float
        Relative band about the final value that defines the settling time.
    oscillation_window : float
        Fraction of each segment, at its end, over which the residual oscillation is measured.

    Examples
    --------
    >>> MetricsSettings().settling_band
    0.02
    """

    settling_band: float = 0.02
    oscillation_window: float = 0.3


@dataclass(frozen=True)
class GainSettings:
    """The incremental-gain measurement (``incremental_gain:`` in config.yaml)."""

    systems: tuple[str, ...]
    pairs: int
    seed: int
    search_evaluations: int
    search_amplitude: float
    operating_grid: tuple[int, int]
    method: str
    rtol: float
    atol: float


@dataclass(frozen=True)
class FactorRange:
    """``count`` factors evenly from ``start`` to ``stop``."""

    start: float
    stop: float
    count: int

    def values(self) -> list[float]:
        return [float(v) for v in np.linspace(self.start, self.stop, self.count)]


@dataclass(frozen=True)
class SweepSettings:
    """The disturbance/reference sweep (``sweep:`` in config.yaml): the scenario's d_i and
    reference levels times every pair of factors, ``points_per_job`` points per job."""

    systems: tuple[str, ...]
    scenario: str
    disturbance_factors: FactorRange
    reference_factors: FactorRange
    points_per_job: int

    def points(self) -> list[tuple[int, float, float]]:
        """``(index, disturbance factor, reference factor)`` of every sweep point."""
        grid = [(d, r) for r in self.reference_factors.values() for d in self.disturbance_factors.values()]
        return [(k, d, r) for k, (d, r) in enumerate(grid)]

    @property
    def jobs(self) -> int:
        return -(-len(self.points()) // self.points_per_job)

    def chunk(self, index: int) -> list[tuple[int, float, float]]:
        if not 0 <= index < self.jobs:
            raise ConfigError(f"sweep: no chunk {index} (have 0 .. {self.jobs - 1})")
        return self.points()[index * self.points_per_job:(index + 1) * self.points_per_job]


@dataclass(frozen=True)
class GainExcitation:
    """A system's ``incremental_gain:`` section: what the test pairs are drawn from."""

    horizon: float
    operating_point: float
    reference: tuple[float, float]
    disturbance: tuple[float, float]
    bandwidth: float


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

    def system_file(self, name: str) -> Path:
        """The file of system ``name``: in ``systems_dir``, else in ``examples_dir``."""
        for folder in (self.systems_dir, self.examples_dir):
            if folder is not None and (folder / f"{name}.yaml").is_file():
                return folder / f"{name}.yaml"
        where = " or ".join(str(f) for f in (self.systems_dir, self.examples_dir) if f is not None)
        raise ConfigError(f"no system {name!r}: no file {name}.yaml in {where}")


@dataclass(frozen=True)
class EmbeddingSpec:
    """A scheduling map psi and its range P (a box), for one controller kind."""

    kind: str
    scheduling: dict[str, sp.Expr]
    range: dict[str, tuple[float, float]]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.scheduling)


@dataclass(frozen=True)
class ScenarioSpec:
    """A simulation scenario: a piecewise-constant reference (``(time, levels)`` with one
    level per output), a constant input disturbance (one per input), an optional symmetric
    saturation of each plant input.

    Parameters
    ----------
    name : str
        Its name in the system file.
    horizon : float
        Simulated time, s.
    reference : tuple of (float, tuple of float)
        ``(time, levels)`` steps; the first at t = 0.
    disturbance : tuple of float
        The input disturbance d_i, one per input.
    saturation : tuple of float, optional
        Symmetric limit of each plant input.
    prefilter : (tuple of float, tuple of float), optional
        Numerator and denominator of a reference prefilter (single channel).
    observer : {"estimated", "exact", "none"}
        How the controller learns d_i.

    Examples
    --------
    >>> step = load_system("config/systems/duffing.yaml").scenarios["undisturbed"]
    >>> step.step_times[:2], step.disturbance
    ((0.0, 5.0), (0.0,))
    """

    name: str
    horizon: float
    reference: tuple[tuple[float, tuple[float, ...]], ...]
    disturbance: tuple[float, ...]
    saturation: tuple[float, ...] | None = None
    prefilter: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    observer: str = "estimated"

    @property
    def step_times(self) -> tuple[float, ...]:
        return tuple(t for t, _ in self.reference)


@dataclass(frozen=True)
class SystemSpec:
    """Everything the config says about one nonlinear plant.

    The dynamics are ``dx/dt = f(x, u)`` with ``f`` given per state as sympy expressions
    in which the parameters are already substituted by their values. Made by
    :func:`load_system` or :func:`system`, which validate every field.

    Parameters
    ----------
    name, title : str
        Identifier and a readable title.
    path : pathlib.Path
        The system file (``<python>/NAME`` for a system defined in Python).
    parameters : dict of str to float
        The physical parameters, by name.
    state_symbols, input_symbols : tuple of sympy.Symbol
        The states x and inputs u, in order.
    state_units : dict of str to str
        Unit of each state.
    input_units, output_units : tuple of str
        Unit of each input and output.
    outputs : tuple of sympy.Expr
        The outputs y = h(x).
    output_names : tuple of str
        Their names.
    dynamics : tuple of sympy.Expr
        f(x, u), one expression per state.
    state_region : dict of str to (float, float)
        The box of states over which the embedding must hold.
    allow_range_excess : bool
        Whether psi may leave its range P on the state region (reported, not refused).
    embeddings : dict of str to EmbeddingSpec
        Scheduling map and range per controller kind (``standard``, ``incremental``).
    weights : dict
        Per weight (W1, M per output; W2, W3 per input), one ``(num, den)`` per channel.
    observer_decay_rate : float
        Decay rate of the disturbance observer, 1/s.
    targets : dict of str to float
        The paper's reported gamma per kind (compared against, never used).
    scenarios : dict of str to ScenarioSpec
        The simulation scenarios.
    raw : dict
        The validated file as read (stored with every artifact for provenance).
    incremental_gain : GainExcitation, optional
        What the incremental-gain measurement draws its test pairs from.

    Examples
    --------
    >>> spec = load_system("config/systems/duffing.yaml")
    >>> spec.states, spec.input_names, spec.n_outputs, sorted(spec.embeddings)
    (('q', 'v'), ('F',), 1, ['incremental', 'standard'])
    """

    name: str
    title: str
    path: Path
    parameters: dict[str, float]
    state_symbols: tuple[sp.Symbol, ...]
    state_units: dict[str, str]
    input_symbols: tuple[sp.Symbol, ...]
    input_units: tuple[str, ...]
    outputs: tuple[sp.Expr, ...]
    output_names: tuple[str, ...]
    output_units: tuple[str, ...]
    dynamics: tuple[sp.Expr, ...]
    state_region: dict[str, tuple[float, float]]
    allow_range_excess: bool
    embeddings: dict[str, EmbeddingSpec]
    #: per weight, one ``(num, den)`` per channel (W1, M: outputs; W2, W3: inputs)
    weights: dict[str, tuple[tuple[tuple[float, ...], tuple[float, ...]], ...]]
    observer_decay_rate: float
    targets: dict[str, float]
    scenarios: dict[str, ScenarioSpec]
    raw: dict = field(repr=False)
    incremental_gain: GainExcitation | None = None

    @property
    def states(self) -> tuple[str, ...]:
        return tuple(str(s) for s in self.state_symbols)

    def region_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The lower and upper corners of the state region, in state order."""
        return tuple(np.array([self.state_region[s][i] for s in self.states], dtype=float) for i in (0, 1))

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(str(u) for u in self.input_symbols)

    @property
    def n_inputs(self) -> int:
        return len(self.input_symbols)

    @property
    def n_outputs(self) -> int:
        return len(self.outputs)

    def static_W3(self) -> np.ndarray:
        """The diagonal W3 as a vector of gains; a dynamic W3 is refused (the observer and
        the realized loops need a static one)."""
        gains = []
        for k, (num, den) in enumerate(self.weights["W3"]):
            if len(num) != 1 or len(den) != 1:
                raise ConfigError(f"{self.path}: weights.W3[{k}]: the disturbance observer and the realized loops "
                                  f"need a static W3, got {num}/{den}")
            gains.append(num[0] / den[0])
        return np.array(gains, dtype=float)


# --------------------------------------------------------------------------- loading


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
    return global_config_from_dict(_read_yaml(path), path)


def global_config_from_dict(raw: dict, path: str | Path = "config/config.yaml") -> GlobalConfig:
    """Validate an already parsed global config (e.g. Snakemake's ``config``)."""
    path = Path(path)
    _validate_schema(raw, "config.schema.yaml", path)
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
        incremental_gain=GainSettings(**(raw["incremental_gain"] | {
            "systems": tuple(raw["incremental_gain"]["systems"]),
            "operating_grid": tuple(raw["incremental_gain"]["operating_grid"])})),
        sweep=SweepSettings(systems=tuple(raw["sweep"]["systems"]), scenario=raw["sweep"]["scenario"],
                            disturbance_factors=FactorRange(**raw["sweep"]["disturbance_factors"]),
                            reference_factors=FactorRange(**raw["sweep"]["reference_factors"]),
                            points_per_job=raw["sweep"]["points_per_job"]),
        raw=raw,
    )


def load_systems(systems_dir: str | Path) -> dict[str, SystemSpec]:
    """Load every ``*.yaml`` system file of ``systems_dir``, sorted by name.

    Parameters
    ----------
    systems_dir : str or pathlib.Path
        A folder of system files.

    Returns
    -------
    dict of str to SystemSpec
        The systems by name.

    Examples
    --------
    >>> sorted(load_systems("config/systems"))
    ['disk', 'duffing', 'scorletti']
    """
    return {spec.name: spec for spec in map(load_system, _system_files(systems_dir))}


def _system_files(systems_dir: str | Path) -> list[Path]:
    systems_dir = Path(systems_dir)
    if not systems_dir.is_dir():
        raise ConfigError(f"{systems_dir}: the systems folder does not exist")
    files = sorted(systems_dir.glob("*.yaml"))
    if not files:
        raise ConfigError(f"{systems_dir}: no system files (*.yaml) found")
    return files


@dataclass(frozen=True)
class SystemEntry:
    """What a workflow needs of a validated system file (:func:`workflow_systems`): its name,
    its file, its scenarios' names and whether it has an ``incremental_gain`` section."""

    name: str
    path: Path
    scenarios: tuple[str, ...]
    incremental_gain: bool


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
            return {item["name"]: SystemEntry(item["name"], Path(item["path"]), tuple(item["scenarios"]),
                                              bool(item["incremental_gain"])) for item in json.loads(path.read_text())}
        except (OSError, ValueError, KeyError, TypeError):  # not validated yet (or an unreadable cache file)
            pass
    entries = {name: SystemEntry(name, spec.path, tuple(spec.scenarios), spec.incremental_gain is not None)
               for name, spec in load_systems(systems_dir).items()}  # its errors, where a file is not valid
    if path is not None:
        stale = path.name.rsplit("-", 1)[0] + "-*.json"  # systems-FOLDER-*.json: the folder's other contents
        try:  # best effort: a parse that cannot write the cache validates again next time
            store_cache(path, [{"name": e.name, "path": str(e.path), "scenarios": list(e.scenarios),
                                "incremental_gain": e.incremental_gain} for e in entries.values()], stale)
        except OSError:
            pass
    return entries


def _systems_cache_file(systems_dir, cache_dir) -> Path | None:
    """:func:`workflow_systems`' file for the folder's current files and the package's sources,
    ``systems-FOLDER-DIGEST.json``; None where the folder or a file cannot be read (then
    :func:`load_systems` says why)."""
    digest = hashlib.sha256(package_digest(("*.py", "schemas/*")).encode())
    try:
        for file in _system_files(systems_dir):
            digest.update(file.name.encode() + b"\0" + file.read_bytes() + b"\0")
    except (OSError, ConfigError):
        return None
    folder = hashlib.sha256(str(systems_dir).encode()).hexdigest()[:8]  # the entries' paths are the folder's as given
    return Path(cache_dir) / f"systems-{folder}-{digest.hexdigest()[:16]}.json"


def check_gain_systems(gain: GainSettings, specs: dict[str, SystemSpec | SystemEntry]) -> None:
    """The measured systems exist and have an ``incremental_gain`` section."""
    for name in gain.systems:
        if name not in specs:
            raise ConfigError(f"config.yaml: incremental_gain.systems: no system {name!r} (have {sorted(specs)})")
        if not specs[name].incremental_gain:  # None (a SystemSpec) or False (a SystemEntry)
            raise ConfigError(f"{specs[name].path}: incremental_gain: missing (listed in config.yaml "
                              f"incremental_gain.systems); give horizon, reference, disturbance, bandwidth")


def check_sweep(sweep: SweepSettings, specs: dict[str, SystemSpec | SystemEntry], only: str | None = None) -> None:
    """The sweep's systems (or just ``only``, which must be one of them) exist and have its scenario."""
    if only is not None and only not in sweep.systems:
        raise ConfigError(f"config.yaml: sweep.systems: {only!r} is not swept (sweep.systems = {list(sweep.systems)})")
    for name in [only] if only is not None else sweep.systems:
        if name not in specs:
            raise ConfigError(f"config.yaml: sweep.systems: no system {name!r} (have {sorted(specs)})")
        if sweep.scenario not in specs[name].scenarios:
            raise ConfigError(f"config.yaml: sweep.scenario: system {name!r} has no scenario {sweep.scenario!r}")


def load_system(path: str | Path) -> SystemSpec:
    """Load and validate one system file (schema, then names, expressions and intervals).

    Parameters
    ----------
    path : str or pathlib.Path
        A system YAML file (see ``config/systems/`` and the README's configuration section).

    Returns
    -------
    SystemSpec
        The validated system.

    Raises
    ------
    ConfigError
        With one message naming the file and key of the first problem.

    Examples
    --------
    >>> spec = load_system("config/examples/two_masses.yaml")
    >>> spec.input_names, spec.output_names, spec.weights["W3"]
    (('F1', 'F2'), ('q1', 'q2'), (((1.0,), (1.0,)), ((1.0,), (1.0,))))
    """
    path = Path(path)
    raw = _read_yaml(path)
    _validate_schema(raw, "system.schema.yaml", path)
    return _build_system(path, raw)


def system(name: str, *, states, inputs, outputs, dynamics, state_region, embedding, weights,
           scenarios, parameters=None, observer_decay_rate: float = 10.0, title: str | None = None,
           allow_range_excess: bool = False, targets=None) -> SystemSpec:
    """A system defined in Python, validated exactly as a system file is.

    Parameters
    ----------
    name : str
        An identifier.
    states : list of str or dict
        State names, in order; a dict maps each name to its unit.
    inputs, outputs : list or dict
        Input names (a list, or a dict name -> unit); outputs as a dict name -> expression of
        the states (a string or a sympy expression), or a list of ``{"name", "expression",
        "unit"}`` mappings as in a system file.
    dynamics : dict
        The time derivative of each state (strings or sympy expressions).
    state_region : dict
        ``(min, max)`` per state: the region X_p on which the embeddings must hold.
    embedding : dict
        ``{"incremental": {"scheduling": {...}, "range": {...}}, "standard": {...}}``.
    weights : dict
        W1, W2, W3, M: a transfer function in ``s`` (string, number, sympy expression or
        python-control ``TransferFunction``) for every channel, or a list per channel.
    scenarios : dict
        Name -> ``{"horizon", "reference", "disturbance", ...}`` as in a system file.
    parameters : dict, optional
        Named constants the expressions may use.
    observer_decay_rate : float
        Decay rate of the disturbance observer, 1/s.
    title : str, optional
        A readable title (default: the name).
    allow_range_excess : bool
        Accept a scheduling map that leaves its range on the state region (reported).
    targets : dict, optional
        Reference values of gamma per kind, for comparison only.

    Returns
    -------
    SystemSpec
        The validated system.

    Raises
    ------
    ConfigError
        As for a system file; the messages name ``<python>/NAME`` and the key.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.system(
    ...     "pendulum", states={"phi": "rad", "w": "rad/s"}, inputs=["tau"], outputs={"phi": "phi"},
    ...     parameters={"g": 9.81, "l": 0.5}, dynamics={"phi": "w", "w": "-g/l*sin(phi) - 0.3*w + tau"},
    ...     state_region={"phi": (-1.5, 1.5), "w": (-10, 10)},
    ...     embedding={"incremental": {"scheduling": {"p": "cos(phi)"}, "range": {"p": (0, 1)}},
    ...                "standard": {"scheduling": {"p": "sinc(phi)"}, "range": {"p": (0.6, 1)}}},
    ...     weights={"W1": "0.5*(s + 4)/(s + pi)", "W2": "(s + 40)/(s + 4000)", "W3": 0.5, "M": "(s + pi)/s"},
    ...     scenarios={"step": {"horizon": 10, "reference": [[0, 0.0], [1, 0.5]], "disturbance": 1.0}})
    >>> spec.states, spec.input_names, spec.output_names
    (('phi', 'w'), ('tau',), ('phi',))
    """
    def expression(value):
        if isinstance(value, (int, float, str)):
            return value
        if hasattr(value, "num") and hasattr(value, "den"):  # a python-control TransferFunction (SISO)
            return _transfer_function_text(value)
        import sympy as sp

        return sp.sstr(value)  # a sympy expression: its printed form is in the grammar

    def channels(value):
        return [expression(v) for v in value] if isinstance(value, (list, tuple)) else expression(value)

    def named(items, key):
        if isinstance(items, dict):
            return [{"name": k, key: v} for k, v in items.items()]
        return [{"name": v} if isinstance(v, str) else dict(v) for v in items]

    if isinstance(outputs, dict):
        outputs = [{"name": k, "expression": expression(v)} for k, v in outputs.items()]
    raw = {
        "name": name,
        "title": title or name,
        "parameters": {k: expression(v) for k, v in (parameters or {}).items()},
        "states": {k: {"unit": u} for k, u in states.items()} if isinstance(states, dict) else {k: {} for k in states},
        "inputs": named(inputs, "unit"),
        "outputs": [dict(o, expression=expression(o["expression"])) for o in outputs],
        "dynamics": {k: expression(v) for k, v in dynamics.items()},
        "state_region": {k: [expression(a), expression(b)] for k, (a, b) in state_region.items()},
        "allow_range_excess": allow_range_excess,
        "embedding": {kind: {"scheduling": {k: expression(v) for k, v in e["scheduling"].items()},
                             "range": {k: [expression(a), expression(b)] for k, (a, b) in e["range"].items()}}
                      for kind, e in embedding.items()},
        "weights": {k: channels(v) for k, v in weights.items()},
        "observer": {"decay_rate": float(observer_decay_rate)},
        "targets": {"gamma": dict(targets or {})},
        "scenarios": scenarios,
    }
    path = Path("<python>") / name
    _validate_schema(raw, "system.schema.yaml", path)
    return _build_system(path, raw)


def _transfer_function_text(tf) -> str:
    """``num(s)/den(s)`` of a SISO python-control transfer function, exactly (repr floats)."""
    num, den = (np.atleast_1d(np.squeeze(np.asarray(c, dtype=float))) for c in (tf.num[0][0], tf.den[0][0]))

    def polynomial(coefficients):
        order = len(coefficients) - 1
        return " + ".join(f"({c!r})*s**{order - k}" for k, c in enumerate(coefficients.tolist())) or "0"

    return f"({polynomial(num)})/({polynomial(den)})"


# --------------------------------------------------------------------------- internals


def _resolve(root: Path, value: str) -> Path:
    p = Path(value)
    return p if p.is_absolute() else root / p


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise ConfigError(f"{path}: file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise ConfigError(f"{path}: not valid YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


@cache
def _schema(name: str) -> dict:
    return yaml.safe_load((SCHEMA_DIR / name).read_text())


@cache
def _jsonschema():
    """jsonschema, imported on first use without ``rfc3987_syntax``: when that package is
    installed (JupyterLab's extra pulls it in), jsonschema's format module builds an Earley
    parser for IRIs at import, 3.8 s in every process; no schema of ours has an "iri" format."""
    import sys

    blocked = "rfc3987_syntax" not in sys.modules
    if blocked:
        sys.modules["rfc3987_syntax"] = None  # an import of it raises ImportError, which jsonschema skips
    try:
        import jsonschema
    finally:
        if blocked:
            del sys.modules["rfc3987_syntax"]
    return jsonschema


def _validate_schema(data: dict, schema_name: str, path: Path) -> None:
    validator = _jsonschema().Draft202012Validator(_schema(schema_name))
    errors = sorted(validator.iter_errors(data), key=lambda e: (list(map(str, e.absolute_path)), e.message))
    if errors:
        lines = [f"{_key(e.absolute_path) or '(top level)'}: {_schema_message(e)}" for e in errors]
        raise ConfigError(f"{path}: " + ("\n  ".join(lines) if len(lines) == 1 else "\n  " + "\n  ".join(lines)))


def _schema_message(error: "jsonschema.ValidationError") -> str:  # noqa: F821
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        hint = f" (allowed keys: {', '.join(allowed)})" if allowed else ""
        return error.message.replace("Additional properties are not allowed", "unknown key") + hint
    if error.validator == "oneOf" and "$defs" not in str(error.schema):
        return f"{error.instance!r} is not a number or an expression string"
    return error.message


def _key(path) -> str:
    return ".".join(str(p) for p in path)


class _Checker:
    """Collects the context (file, key) for semantic errors of one system file."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, message: str) -> ConfigError:
        return ConfigError(f"{self.path}: {key}: {message}")

    def expr(self, key: str, text, names) -> sp.Expr:
        from .expressions import ExpressionError, parse_expression

        try:
            return parse_expression(text, names)
        except ExpressionError as err:
            raise self.fail(key, str(err)) from None

    def constant(self, key: str, text, names) -> sp.Expr:
        value = self.expr(key, text, names)
        if value.free_symbols or not value.is_real:
            raise self.fail(key, f"{text!r} must be a constant real number")
        return value

    def number(self, key: str, text, names) -> float:
        return float(self.constant(key, text, names))

    def interval(self, key: str, pair, names, strict: bool = False) -> tuple[float, float]:
        lo, hi = (self.number(f"{key}[{i}]", v, names) for i, v in enumerate(pair))
        if lo > hi or (strict and lo == hi):
            raise self.fail(key, f"min {lo:g} > max {hi:g}" if lo > hi else f"empty interval [{lo:g}, {hi:g}]")
        return lo, hi

    def tf(self, key: str, text, names):
        from .expressions import ExpressionError, parse_transfer_function

        try:
            num, den = parse_transfer_function(text, names)
        except ExpressionError as err:
            raise self.fail(key, str(err)) from None
        return tuple(num), tuple(den)


def _build_system(path: Path, raw: dict) -> SystemSpec:
    import sympy as sp

    check = _Checker(path)
    if raw["name"] != path.stem:
        raise check.fail("name", f"{raw['name']!r} must equal the file name {path.stem!r}")

    parameters: dict[str, sp.Expr] = {}
    for key, value in raw["parameters"].items():
        parameters[key] = check.constant(f"parameters.{key}", value, parameters)

    state_names = list(raw["states"])
    input_names = [item["name"] for item in raw["inputs"]]
    _check_unique(check, state_names, input_names, parameters)
    states = tuple(sp.Symbol(n, real=True) for n in state_names)
    inputs = tuple(sp.Symbol(n, real=True) for n in input_names)
    state_scope = {**parameters, **dict(zip(state_names, states))}
    plant_scope = {**state_scope, **dict(zip(input_names, inputs))}
    output_names = [item["name"] for item in raw["outputs"]]
    if len(set(output_names)) != len(output_names):
        raise check.fail("outputs", f"output names must be unique, got {output_names}")

    missing = [n for n in state_names if n not in raw["dynamics"]]
    extra = [n for n in raw["dynamics"] if n not in state_names]
    if missing or extra:
        raise check.fail("dynamics", _mismatch("states", missing, extra))
    dynamics = tuple(check.expr(f"dynamics.{n}", raw["dynamics"][n], plant_scope) for n in state_names)
    outputs = tuple(check.expr(f"outputs[{k}].expression", item["expression"], state_scope)
                    for k, item in enumerate(raw["outputs"]))

    missing = [n for n in state_names if n not in raw["state_region"]]
    extra = [n for n in raw["state_region"] if n not in state_names]
    if missing or extra:
        raise check.fail("state_region", _mismatch("states", missing, extra))
    region = {n: check.interval(f"state_region.{n}", raw["state_region"][n], parameters, strict=True)
              for n in state_names}

    embeddings = {}
    for kind in ("standard", "incremental"):
        spec = raw["embedding"][kind]
        key = f"embedding.{kind}"
        names = list(spec["scheduling"])
        clash = [n for n in names if n in plant_scope]
        if clash:
            raise check.fail(f"{key}.scheduling", f"scheduling names {clash} clash with states, input or parameters")
        missing = [n for n in names if n not in spec["range"]]
        extra = [n for n in spec["range"] if n not in names]
        if missing or extra:
            raise check.fail(f"{key}.range", _mismatch("scheduling variables", missing, extra))
        scheduling = {n: check.expr(f"{key}.scheduling.{n}", spec["scheduling"][n], state_scope) for n in names}
        for n, expr in scheduling.items():
            if not expr.free_symbols & set(states):
                raise check.fail(f"{key}.scheduling.{n}", "the scheduling map must depend on the states")
        ranges = {n: check.interval(f"{key}.range.{n}", spec["range"][n], parameters) for n in names}
        embeddings[kind] = EmbeddingSpec(kind=kind, scheduling=scheduling, range=ranges)

    channels = {"W1": len(outputs), "M": len(outputs), "W2": len(inputs), "W3": len(inputs)}
    weights = {w: _per_channel(check, f"weights.{w}", raw["weights"][w], channels[w], check.tf, parameters,
                               "outputs" if w in ("W1", "M") else "inputs")
               for w in raw["weights"]}
    scenarios = {name: _scenario(check, name, sc, parameters, len(outputs), len(inputs))
                 for name, sc in raw["scenarios"].items()}

    return SystemSpec(
        name=raw["name"],
        title=raw.get("title", raw["name"]),
        path=path,
        parameters={k: float(v) for k, v in parameters.items()},
        state_symbols=states,
        state_units={n: raw["states"][n].get("unit", "") for n in state_names},
        input_symbols=inputs,
        input_units=tuple(item.get("unit", "") for item in raw["inputs"]),
        outputs=outputs,
        output_names=tuple(output_names),
        output_units=tuple(item.get("unit", "") for item in raw["outputs"]),
        dynamics=dynamics,
        state_region=region,
        allow_range_excess=bool(raw.get("allow_range_excess", False)),
        embeddings=embeddings,
        weights=weights,
        observer_decay_rate=float(raw["observer"]["decay_rate"]),
        targets=dict(raw["targets"]["gamma"]),
        scenarios=scenarios,
        raw=raw,
        incremental_gain=_gain_excitation(check, raw.get("incremental_gain"), parameters),
    )


def _gain_excitation(check: _Checker, raw: dict | None, parameters) -> GainExcitation | None:
    if raw is None:
        return None
    key = "incremental_gain"
    return GainExcitation(
        horizon=float(raw["horizon"]),
        operating_point=check.number(f"{key}.operating_point", raw.get("operating_point", 0), parameters),
        reference=check.interval(f"{key}.reference", raw["reference"], parameters, strict=True),
        disturbance=check.interval(f"{key}.disturbance", raw["disturbance"], parameters, strict=True),
        bandwidth=float(raw["bandwidth"]),
    )


def _per_channel(check: _Checker, key: str, value, count: int, convert, parameters, what: str) -> tuple:
    """One converted value per channel: a list of ``count`` entries, or one entry for all."""
    if not isinstance(value, list):
        return (convert(key, value, parameters),) * count
    if len(value) != count:
        raise check.fail(key, f"expected one entry per {what[:-1]} ({count} {what}), got {len(value)}; "
                              "or give one value for all")
    return tuple(convert(f"{key}[{k}]", v, parameters) for k, v in enumerate(value))


def _levels(check: _Checker, key: str, value, count: int, parameters) -> tuple[float, ...]:
    """Reference levels (one per output): a list, or a number for a single output."""
    if not isinstance(value, list) and count != 1:
        raise check.fail(key, f"give a list of {count} levels, one per output")
    return _per_channel(check, key, value, count, check.number, parameters, "outputs")


def _scenario(check: _Checker, name: str, raw: dict, parameters, n_outputs: int, n_inputs: int) -> ScenarioSpec:
    key = f"scenarios.{name}"
    horizon = float(raw["horizon"])
    reference = tuple(
        (check.number(f"{key}.reference[{i}][0]", t, parameters),
         _levels(check, f"{key}.reference[{i}][1]", v, n_outputs, parameters))
        for i, (t, v) in enumerate(raw["reference"])
    )
    times = [t for t, _ in reference]
    if times[0] != 0:
        raise check.fail(f"{key}.reference", f"the first step must be at t = 0, got {times[0]:g}")
    if any(b <= a for a, b in zip(times, times[1:])):
        raise check.fail(f"{key}.reference", f"step times must increase strictly, got {times}")
    if times[-1] >= horizon:
        raise check.fail(f"{key}.reference", f"last step at t = {times[-1]:g} is not before the horizon {horizon:g}")
    prefilter = check.tf(f"{key}.prefilter", raw["prefilter"], parameters) if "prefilter" in raw else None
    saturation = None
    if "saturation" in raw:
        saturation = _per_channel(check, f"{key}.saturation", raw["saturation"], n_inputs,
                                  lambda _k, v, _p: float(v), parameters, "inputs")
    return ScenarioSpec(
        name=name,
        horizon=horizon,
        reference=reference,
        disturbance=_per_channel(check, f"{key}.disturbance", raw["disturbance"], n_inputs, check.number,
                                 parameters, "inputs"),
        saturation=saturation,
        prefilter=prefilter,
        observer=raw.get("observer", "estimated"),
    )


def _check_unique(check: _Checker, states, inputs, parameters) -> None:
    seen: dict[str, str] = {}
    for role, names in (("parameter", parameters), ("state", states), ("input", inputs)):
        for n in names:
            if n in seen:
                raise check.fail(role + "s", f"name {n!r} is both {_article(seen[n])} and {_article(role)}")
            seen[n] = role
    if "s" in seen:
        raise check.fail(seen["s"] + "s", "the name 's' is reserved for the Laplace variable of the weights")


def _article(word: str) -> str:
    return f"{'an' if word[0] in 'aeiou' else 'a'} {word}"


def _mismatch(what: str, missing, extra) -> str:
    parts = []
    if missing:
        parts.append(f"missing {what} {missing}")
    if extra:
        parts.append(f"unknown {what} {extra}")
    return "; ".join(parts)
