"""The numerical settings of each step of the method, as frozen dataclasses.

Each function family takes its settings object with defaults (``synthesize(...,
settings=SynthesisSettings(backoff=0.05))``); the defaults are the values of the shipped
``config/config.yaml`` (a test keeps the two equal), so the library needs no config file.
:func:`inclpv.workflow.config.load_global_config` builds them from that file.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError

__all__ = [
    "EmbeddingSettings",
    "RecoverySettings",
    "SynthesisSettings",
    "AnalysisSettings",
    "SimulationSettings",
    "VelocitySettings",
    "MetricsSettings",
    "GainSettings",
    "FactorRange",
    "SweepSettings",
    "Settings",
]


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
        until one returns a solution (empty: none; :func:`~inclpv.design.solvers.solve_with_retry`).

    Examples
    --------
    >>> RecoverySettings(backoffs=[0.1]).backoffs
    (0.1,)
    """

    backoffs: tuple[float, ...] = (0.05, 0.08, 0.12, 0.2)
    coupling_ratios: tuple[float, ...] = (1.01, 1.1)
    solver_retries: tuple[dict, ...] = (
        {"static_regularization_constant": 1e-7},
        {"max_step_fraction": 0.95},
        {"max_step_fraction": 0.9},
    )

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
        Bisection-free refinements of gamma_opt (re-solves in the coordinates of the last
        point, :func:`inclpv.design.synthesis.refinement_reason`).
    improvement_tolerance : float
        Relative change of gamma below which a re-solve has converged (and an improvement
        counts as no progress).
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
    scaling : str
        ``"auto"``: the LMIs are posed on the plant in balanced state units
        (:func:`inclpv.design.scaling.balance_plant`) where that reduces the size of its data by a decade
        or more, so that gamma does not depend on the units chosen; ``"balance"``: always;
        ``"none"``: on the plant as written.
    time_limit : float or None
        Wall seconds that all the solves of one synthesis share (None: no limit); beyond, it
        stops with a :class:`~inclpv.errors.SolverError` that says so.

    Examples
    --------
    >>> SynthesisSettings(backoff=0.05).backoff, SynthesisSettings().solver
    (0.05, 'CLARABEL')
    """

    solver: str = "CLARABEL"
    solver_options: dict = field(
        default_factory=lambda: {
            "tol_gap_abs": 1e-8,
            "tol_gap_rel": 1e-8,
            "tol_feas": 1e-8,
            "max_iter": 200,
            "max_threads": 1,
        }
    )
    lmi_margin: float = 1e-8
    check_tolerance: float = 1e-7
    reconstruction_tolerance: float = 1e-6
    max_refinements: int = 8
    improvement_tolerance: float = 1e-5
    patience: int = 2
    backoff: float = 0.03
    backoff_margin: float = 1e-4
    coupling_ratio: float = 1.01
    conditioning_iterations: int = 3
    recovery: RecoverySettings = field(default_factory=RecoverySettings)
    scaling: str = "auto"
    time_limit: float | None = 900.0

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
    sampled_loop : str
        How a sampled-data run of :func:`inclpv.loop.simulation.run_scenario` (the pipeline's
        and the studies'; :func:`~inclpv.loop.simulation.simulate` runs the loop it is given)
        steps: ``"auto"`` compiled (:func:`inclpv.compile_loop`, the
        controller's exported C and the plant's drift) where a C compiler is found, else in
        Python; ``"python"``: always the Python loop (the reference); ``"compiled"``: compiled
        or an error. The run's record names the loop that ran (``controller``).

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
    sampled_loop: str = "auto"


@dataclass(frozen=True)
class VelocitySettings:
    """The velocity-form controller (``velocity:`` in config.yaml, docs/explanation/velocity-form.md).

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
        return self.points()[index * self.points_per_job : (index + 1) * self.points_per_job]


@dataclass(frozen=True)
class Settings:
    """The settings of every step a study runs: embedding, synthesis, analysis, simulation,
    velocity form and metrics (the pipeline's ``config.yaml`` gives them as
    ``load_global_config(...).settings``).

    Parameters
    ----------
    embedding : EmbeddingSettings
        The embeddings'.
    synthesis : SynthesisSettings
        The syntheses' and every LMI's solver.
    analysis : AnalysisSettings
        The certificates' grids and tolerances.
    simulation : SimulationSettings
        The integrator's.
    velocity : VelocitySettings
        The velocity-form controller's.
    metrics : MetricsSettings
        The runs' metrics'.

    Examples
    --------
    >>> Settings().synthesis.solver
    'CLARABEL'
    >>> Settings(simulation=SimulationSettings(method="LSODA")).simulation.method
    'LSODA'
    """

    embedding: EmbeddingSettings = field(default_factory=EmbeddingSettings)
    synthesis: SynthesisSettings = field(default_factory=SynthesisSettings)
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    velocity: VelocitySettings = field(default_factory=VelocitySettings)
    metrics: MetricsSettings = field(default_factory=MetricsSettings)
