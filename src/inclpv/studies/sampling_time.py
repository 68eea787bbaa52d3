"""The sampling-time study: a system's designs (the standard, the incremental and the
velocity-form controller) run in every scenario sampled at a sampling time Ts, the claims of
Section V on those runs, and per designed kind the frozen discrete closed loop's largest gain
at the vertices of P against γ; over a range of Ts, the largest at which every run completes
and every claim still holds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.settings import Settings
from ..names import CONTROLLER_KINDS, KINDS, designed_kind
from .sampled_runs import measured_sampling, run_sampled

__all__ = ["Design", "SamplingTimePoint", "sampling_time_point", "sampling_time_summary"]


@dataclass(frozen=True)
class Design:
    """A controller with the generalized plant it is designed on and its γ.

    Parameters
    ----------
    controller : Controller
        The LPV controller.
    plant : GeneralizedPlant
        Its generalized plant.
    gamma : float
        The L2-gain bound it is delivered for.

    Examples
    --------
    See :func:`sampling_time_point`.
    """

    controller: object
    plant: object
    gamma: float


@dataclass(frozen=True)
class SamplingTimePoint:
    """The runs at one sampling time (:func:`sampling_time_point`).

    Parameters
    ----------
    system : str
        The system.
    Ts : float
        The sampling time, s.
    table : pandas.DataFrame
        One row per run and output channel: the metrics, the claims counted, the frozen
        discrete gain and γ of the designed kind.
    claims : list of tuple
        ``(system, claim, evidence, holds)`` on the runs.

    Examples
    --------
    See :func:`sampling_time_point`.
    """

    system: str
    Ts: float
    table: object
    claims: list

    def to_frame(self):
        """The point's table."""
        return self.table


def sampling_time_point(
    spec,
    designs: dict,
    observer_gain,
    Ts: float,
    method: str = "exact",
    measurement=None,
    settings: Settings | None = None,
) -> SamplingTimePoint:
    """The system's controllers sampled at ``Ts`` in every scenario.

    Parameters
    ----------
    spec : SystemSpec
        The system.
    designs : dict
        ``{"standard": Design, "incremental": Design}``; the velocity-form controller runs
        the incremental design.
    observer_gain : ndarray
        The disturbance observer's gain.
    Ts : float
        The sampling time, s.
    method : str
        The controllers' discretization (``exact``, ``tustin``, ``euler``).
    measurement : SamplingSpec, optional
        Quantization and noise of the state measurement (None: exact).
    settings : Settings, optional
        Simulation, metrics and velocity settings (default the shipped ones).

    Returns
    -------
    SamplingTimePoint

    Examples
    --------
    The Duffing oscillator's designs at 20 ms (a minute: 6 sampled runs)::

        from inclpv.design.observer import system_observer
        from inclpv.studies.sampled_runs import system_embeddings

        spec = inclpv.load_system("duffing")
        models = system_embeddings(spec)
        plants = {kind: inclpv.build_generalized_plant(spec, model) for kind, model in models.items()}
        results = {kind: inclpv.synthesize(plant) for kind, plant in plants.items()}
        designs = {kind: Design(r.controller, plants[kind], r.gamma) for kind, r in results.items()}
        point = sampling_time_point(spec, designs, system_observer(models["incremental"], spec).L, 0.02)
        point.to_frame()[["scenario", "kind", "status", "frozen_discrete_gain", "gamma"]]
    """
    from ..design.analysis import frozen_gains

    sampling = measured_sampling(Ts, method, measurement)
    controllers = {kind: designs[designed_kind(kind)].controller for kind in CONTROLLER_KINDS}
    runs = run_sampled(spec, controllers, observer_gain, sampling, settings)
    gains = {
        kind: frozen_gains(d.plant, d.controller.discretize(float(Ts), method), d.controller.vertices).gamma_frozen_max
        for kind, d in designs.items()
        if kind in KINDS
    }
    table = runs.metrics
    table["Ts"] = float(Ts)
    table["claims"] = len(runs.claims)
    table["claims_supported"] = runs.claims_supported
    table["frozen_discrete_gain"] = [gains.get(kind, np.nan) for kind in table["kind"]]
    table["gamma"] = [designs[designed_kind(kind)].gamma for kind in table["kind"]]
    return SamplingTimePoint(system=spec.name, Ts=float(Ts), table=table, claims=runs.claims)


def sampling_time_summary(table):
    """Per system and controller kind of the study's table (the points' tables together): the
    largest Ts up to which every run of the kind completes and every claim of the system
    holds (the claims say which runs must settle), and the frozen discrete gain against γ there.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows of :meth:`SamplingTimePoint.to_frame` at several Ts.

    Returns
    -------
    pandas.DataFrame
        One row per system and kind.

    Examples
    --------
    >>> import pandas as pd
    >>> rows = pd.DataFrame({"system": ["s"] * 3, "kind": ["standard"] * 3, "Ts": [0.01, 0.02, 0.04],
    ...     "status": ["completed", "completed", "left_region"], "claims": [1] * 3,
    ...     "claims_supported": [1, 1, 0], "frozen_discrete_gain": [1.0, 1.1, 3.0], "gamma": [0.9] * 3})
    >>> sampling_time_summary(rows)[["largest_Ts_all_claims", "frozen_discrete_gain_there"]].iloc[0].tolist()
    [0.02, 1.1]
    """
    import pandas as pd

    rows = []
    for (system, kind), group in table.groupby(["system", "kind"]):
        fine = True
        largest = np.nan
        for Ts, point in group.groupby("Ts"):
            holds = bool(
                (point["status"] == "completed").all() and (point["claims_supported"] == point["claims"]).all()
            )
            fine = fine and holds
            if fine:
                largest = Ts
        at = group[group["Ts"] == largest]
        rows.append(
            {
                "system": system,
                "kind": kind,
                "largest_Ts_all_claims": largest,
                "frozen_discrete_gain_there": float(at["frozen_discrete_gain"].max()) if len(at) else np.nan,
                "gamma": float(group["gamma"].iloc[0]),
                "points": int(group["Ts"].nunique()),
            }
        )
    return pd.DataFrame(rows)
