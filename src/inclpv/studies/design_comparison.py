"""The design comparison at a sampling time Ts: the system's continuous design discretized by
each method, the pole-region design (the ``sampled_design`` block's weights and region, the
region's radius scaled to this Ts) and the discrete-time design
(:func:`~inclpv.design.discrete_synthesis.synthesize_discrete` on the block's weights), each
run in every scenario with the standard and the incremental controller sampled at Ts, with the
block's observer for all; per design and kind γ, the sampled-data gain at the vertices, the
fastest controller pole, the runs' metrics and the claims of Section V. A design that does not
exist at this Ts (a fixed mode outside the region, an infeasible LMI) is a row that says why."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..design.generalized_plant import build_generalized_plant
from ..design.observer import system_observer
from ..errors import ConfigError, SolverError
from ..model.settings import Settings
from ..names import KINDS
from .sampled_runs import design_numbers, measured_sampling, run_sampled, system_embeddings

__all__ = [
    "COMPARED_DESIGNS",
    "MEASUREMENTS",
    "ComparedDesign",
    "DesignComparisonPoint",
    "design_comparison_point",
    "design_comparison_summary",
]

#: The designs of the comparison at a sampling time: (design, discretization in the twin).
COMPARED_DESIGNS = (
    ("continuous", "exact"),
    ("continuous", "tustin"),
    ("continuous", "euler"),
    ("pole region", "exact"),
    ("discrete", "designed"),
)
#: How the twin measures the state: exactly, or as the system file's ``sampling`` block says.
MEASUREMENTS = ("ideal", "twin")


@dataclass(frozen=True)
class ComparedDesign:
    """One design of the comparison at one Ts (:func:`design_comparison_point`).

    Parameters
    ----------
    design, discretization : str
        A row of :data:`COMPARED_DESIGNS`.
    results : dict or None
        ``{kind: SynthesisResult}``; None where the design does not exist at this Ts.
    why_not : str
        Why it does not exist ("" where it does).

    Examples
    --------
    See :func:`design_comparison_point`.
    """

    design: str
    discretization: str
    results: dict | None
    why_not: str = ""


@dataclass(frozen=True)
class DesignComparisonPoint:
    """The comparison at one sampling time (:func:`design_comparison_point`).

    Parameters
    ----------
    system : str
        The system.
    Ts : float
        The sampling time, s.
    measurement : str
        One of :data:`MEASUREMENTS`.
    designs : tuple of ComparedDesign
        One per row of :data:`COMPARED_DESIGNS`.
    table : pandas.DataFrame
        Per design, the runs' metrics (one row per run and output; one row per kind where
        the design does not exist) with the design's numbers.
    claims : list of list
        ``[design, discretization, claim, evidence, holds]`` on every design's runs.
    observer_decay_rate : float
        The decay rate of the observer all designs run with.

    Examples
    --------
    See :func:`design_comparison_point`.
    """

    system: str
    Ts: float
    measurement: str
    designs: tuple[ComparedDesign, ...]
    table: object
    claims: list
    observer_decay_rate: float

    def to_frame(self):
        """The table of the point's runs."""
        return self.table


def design_comparison_point(
    spec, Ts: float, measurement: str = "ideal", settings: Settings | None = None
) -> DesignComparisonPoint:
    """The designs of :data:`COMPARED_DESIGNS` at sampling time ``Ts``, run sampled.

    Parameters
    ----------
    spec : SystemSpec
        A system with a ``sampled_design`` block.
    Ts : float
        The sampling time, s.
    measurement : str
        ``ideal`` (the state measured exactly) or ``twin`` (the quantization and noise of
        the system file's ``sampling`` block).
    settings : Settings, optional
        Embedding, synthesis, simulation and metrics settings (default the shipped ones).

    Returns
    -------
    DesignComparisonPoint

    Raises
    ------
    ConfigError
        No ``sampled_design`` block, an unknown measurement, or ``twin`` without a
        ``sampling`` block.

    Examples
    --------
    The five designs of the disk at 20 ms (minutes: 20 sampled runs)::

        point = design_comparison_point(inclpv.load_system("disk"), 0.02)
        point.to_frame()[["design", "discretization", "kind", "scenario", "status", "gamma"]]
    """
    import pandas as pd

    settings = settings or Settings()
    block = spec.sampled_design
    if block is None:
        raise ConfigError(f"{spec.path}: the design comparison needs a sampled_design block in system {spec.name!r}")
    if measurement not in MEASUREMENTS:
        raise ConfigError(f"the design comparison's measurement is ideal or twin, not {measurement!r}")
    if measurement == "twin" and spec.sampling is None:
        raise ConfigError(f"{spec.name} has no sampling block: no twin measurement to compare with")
    m = spec.sampling if measurement == "twin" else None
    Ts = float(Ts)
    models = system_embeddings(spec, settings.embedding)
    fitted = {kind: build_generalized_plant(replace(spec, weights=block.weights), models[kind]) for kind in KINDS}
    rate = block.observer_decay_rate or spec.observer_decay_rate
    observer = system_observer(models["incremental"], spec, settings.synthesis, rate)
    designs = _compared_designs(spec, models, fitted, Ts, settings)
    tables, claims = [], []
    for compared in designs:
        method = "exact" if compared.discretization == "designed" else compared.discretization
        sampling = measured_sampling(Ts, method, m)
        if compared.results:
            numbers = {kind: design_numbers(fitted[kind], compared.results[kind], sampling).row() for kind in KINDS}
            runs = run_sampled(
                spec, {kind: compared.results[kind].controller for kind in KINDS}, observer.L, sampling, settings
            )
            table, found = runs.metrics, runs.claims
        else:
            numbers = {}
            table, found = pd.DataFrame({"system": [spec.name] * len(KINDS), "kind": list(KINDS)}), []
        claims += [
            [compared.design, compared.discretization, text, evidence, holds] for _, text, evidence, holds in found
        ]
        table.insert(1, "design", compared.design)
        table["discretization"] = compared.discretization  # the runs' own column says "exact" for a discrete design
        table["why_not"] = compared.why_not
        for column in ("gamma", "gamma_opt", "sampled_data_gain", "fastest_controller_pole"):
            table[column] = [numbers[kind][column] if kind in numbers else np.nan for kind in table["kind"]]
        table["claims"] = len(found)
        table["claims_supported"] = sum(holds for *_, holds in found)
        tables.append(table)
    table = pd.concat(tables, ignore_index=True)
    table["Ts"] = Ts
    table["measurement"] = measurement
    table["observer_decay_rate"] = float(observer.decay_rate)
    return DesignComparisonPoint(
        system=spec.name,
        Ts=Ts,
        measurement=measurement,
        designs=tuple(designs),
        table=table,
        claims=claims,
        observer_decay_rate=float(observer.decay_rate),
    )


def _compared_designs(spec, models, fitted, Ts: float, settings) -> list[ComparedDesign]:
    """The designs of :data:`COMPARED_DESIGNS` at ``Ts``, in its order."""
    from ..design.discrete_synthesis import synthesize_discrete
    from ..design.synthesis import fixed_mode_outside, synthesize

    block = spec.sampled_design
    continuous = {kind: synthesize(build_generalized_plant(spec, models[kind]), settings.synthesis) for kind in KINDS}
    region = block.region
    if region.max_modulus is not None and block.sampling_time:  # the region in proportion to the Nyquist frequency
        region = replace(region, max_modulus=region.max_modulus * block.sampling_time / Ts)
    blocked = [fixed_mode_outside(fitted[kind], region) for kind in KINDS]
    if any(blocked):
        mode, why, state, _ = next(b for b in blocked if b)
        in_region, why_region = None, f"{region.describe()}: the mode {mode.real:.4g} of {state} is {why}"
    else:
        try:
            in_region = {kind: synthesize(fitted[kind], settings.synthesis, region=region) for kind in KINDS}
            why_region = ""
        except SolverError as err:  # infeasible, or the solver failed: the table says which
            in_region, why_region = None, f"{region.describe()}: {err}"
    try:
        discrete = {kind: synthesize_discrete(fitted[kind], Ts, settings.synthesis) for kind in KINDS}
        why_discrete = ""
    except (ConfigError, SolverError) as err:
        discrete, why_discrete = None, str(err)
    made = {
        "continuous": (continuous, ""),
        "pole region": (in_region, why_region),
        "discrete": (discrete, why_discrete),
    }
    return [ComparedDesign(design, method, *made[design]) for design, method in COMPARED_DESIGNS]


def design_comparison_summary(table):
    """Per system, measurement, Ts, design and kind of a comparison table (the points' tables
    together): γ, the sampled-data gain, the fastest controller pole, how many of the kind's
    runs completed, the claims held with the design, and why a design does not exist there.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows of :meth:`DesignComparisonPoint.to_frame`, of one point or several.

    Returns
    -------
    pandas.DataFrame
        One row per system, measurement, Ts, design, discretization and kind.

    Examples
    --------
    >>> import pandas as pd
    >>> rows = pd.DataFrame({"system": ["s"] * 2, "measurement": ["ideal"] * 2, "Ts": [0.01] * 2,
    ...     "design": ["discrete"] * 2, "discretization": ["designed"] * 2, "kind": ["standard"] * 2,
    ...     "scenario": ["disturbed", "undisturbed"], "status": ["completed", "left_region"],
    ...     "gamma": [1.2] * 2, "sampled_data_gain": [1.3] * 2, "fastest_controller_pole": [50.0] * 2,
    ...     "claims_supported": [0] * 2, "claims": [0] * 2, "why_not": [""] * 2})
    >>> design_comparison_summary(rows).runs_completed.tolist()
    ['1 of 2']
    """
    keys = ["system", "measurement", "Ts", "design", "discretization", "kind"]
    return (
        table.groupby(keys, sort=False, dropna=False)
        .agg(
            gamma=("gamma", "first"),
            sampled_data_gain=("sampled_data_gain", "first"),
            fastest_controller_pole=("fastest_controller_pole", "first"),
            runs_completed=("status", lambda s: f"{int((s == 'completed').sum())} of {int(s.notna().sum())}"),
            claims_held=("claims_supported", "first"),
            claims=("claims", "first"),
            why_not=("why_not", "first"),
        )
        .reset_index()
    )
