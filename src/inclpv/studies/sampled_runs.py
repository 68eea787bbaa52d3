"""Designs run on a computer: every scenario of a system with its controllers sampled
(:mod:`inclpv.control.sampled`), the runs' metrics and the claims of Section V on them, and
the numbers of a design at a sampling time (γ, the sampled-data gain at the vertices, the
fastest controller pole). The pieces the sampled design, the design comparison and the
sampling-time study share."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.sampled import Sampling
from ..model.settings import Settings

__all__ = [
    "SampledRuns",
    "run_sampled",
    "measured_sampling",
    "DesignNumbers",
    "design_numbers",
    "system_embeddings",
]


@dataclass(frozen=True)
class SampledRuns:
    """The sampled runs of one design (made by :func:`run_sampled`).

    Parameters
    ----------
    metrics : pandas.DataFrame
        One row per run and output channel (:func:`~inclpv.loop.metrics.run_tables`).
    ranges : pandas.DataFrame
        The range of every scheduling signal of every run against P.
    claims : list of tuple
        ``(system, claim, evidence, holds)``: the claims of Section V whose runs are here
        (:func:`~inclpv.studies.claims.claim_results`).

    Examples
    --------
    See :func:`run_sampled`.
    """

    metrics: object
    ranges: object
    claims: list

    @property
    def claims_supported(self) -> int:
        """How many of the claims hold."""
        return sum(holds for *_, holds in self.claims)


def system_embeddings(spec, embedding=None) -> dict:
    """``{kind: LPVModel}``: the system's standard and incremental embeddings
    (:func:`~inclpv.model.embedding.derive_embedding` with ``embedding`` settings; a range
    excess is not warned about here, the embedding's own stage reports it)."""
    import warnings

    from ..model.embedding import derive_embedding
    from ..model.nonlinear_plant import NonlinearPlant
    from ..names import KINDS

    plant = NonlinearPlant.from_spec(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {kind: derive_embedding(plant, kind, embedding) for kind in KINDS}


def measured_sampling(Ts: float, method: str = "exact", measurement=None) -> Sampling:
    """Sampling at ``Ts`` by ``method`` with exact state measurements, or with
    ``measurement``'s quantization and noise (a :class:`~inclpv.model.specs.SamplingSpec`,
    whose own sampling time, delay and logging are not used)."""
    return Sampling(
        Ts=float(Ts),
        method=method,
        resolution=(measurement.resolution or None) if measurement else None,
        noise=measurement.noise if measurement and any(measurement.noise) else None,
        seed=measurement.seed if measurement else 0,
    )


def run_sampled(spec, controllers: dict, observer_gain, sampling: Sampling, settings: Settings | None = None):
    """Every scenario of ``spec`` with each controller kind (``controllers[kind]``: the LPV
    controller it realizes) sampled by ``sampling``.

    Parameters
    ----------
    spec : SystemSpec
        The system.
    controllers : dict
        ``{kind: controller}`` for the kinds of :data:`~inclpv.names.CONTROLLER_KINDS` to run.
    observer_gain : ndarray
        The disturbance observer's gain (for the incremental controller).
    sampling : Sampling
        The sampling time, discretization and measurement.
    settings : Settings, optional
        Simulation, metrics, velocity form and quadrature (default the shipped ones).

    Returns
    -------
    SampledRuns
        The metrics, the scheduling ranges and the claims of Section V on the runs.

    Examples
    --------
    The Duffing oscillator's paper designs sampled at 10 ms (a minute: 6 runs)::

        from inclpv.design.observer import system_observer

        spec = inclpv.load_system("duffing")
        models = system_embeddings(spec)
        results = {kind: inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
                   for kind, model in models.items()}
        controllers = {"standard": results["standard"].controller,
                       "incremental": results["incremental"].controller}
        runs = run_sampled(spec, controllers, system_observer(models["incremental"], spec).L,
                           measured_sampling(0.01))
        runs.metrics[["scenario", "kind", "status", "overshoot_pct"]], runs.claims_supported
    """
    import pandas as pd

    from ..loop.metrics import run_tables
    from ..loop.simulation import run_scenario
    from .claims import claim_results

    settings = settings or Settings()
    runs = {}
    for scenario_name, scenario in spec.scenarios.items():
        for kind, controller in controllers.items():
            frame, info = run_scenario(spec, kind, controller, scenario, observer_gain, settings, sampling)
            info |= {
                "reference": [[t, list(levels)] for t, levels in scenario.reference],
                "horizon": scenario.horizon,
                "saturation": None if scenario.saturation is None else list(scenario.saturation),
                "ranges": spec.box(kind),
                "outputs": list(spec.output_names),
            }
            runs[spec.name, scenario_name, kind] = (frame, info)
    rows, ranges = run_tables(runs, settings.metrics)
    metrics, ranges = pd.DataFrame(rows), pd.DataFrame(ranges)
    return SampledRuns(metrics=metrics, ranges=ranges, claims=claim_results(metrics, ranges))


@dataclass(frozen=True)
class DesignNumbers:
    """A design's numbers at a sampling time (made by :func:`design_numbers`).

    Parameters
    ----------
    gamma, gamma_opt : float
        The delivered and the optimal γ of its synthesis.
    sampled_data_gain : float
        The largest sampled-data gain at the vertices of P (y through a first-order filter
        at the Nyquist frequency, :func:`~inclpv.design.analysis.sampled_data_gains`).
    fastest_controller_pole : float
        The fastest controller pole over the vertices, rad/s (of a discrete controller,
        ``|log z| / Ts``).

    Examples
    --------
    See :func:`design_numbers`.
    """

    gamma: float
    gamma_opt: float
    sampled_data_gain: float
    fastest_controller_pole: float

    def row(self) -> dict:
        """The numbers as a table's columns."""
        return {
            "gamma": self.gamma,
            "gamma_opt": self.gamma_opt,
            "sampled_data_gain": self.sampled_data_gain,
            "fastest_controller_pole": self.fastest_controller_pole,
        }


def design_numbers(plant, result, sampling: Sampling) -> DesignNumbers:
    """The :class:`DesignNumbers` of a synthesis ``result`` (continuous or discrete) on its
    generalized ``plant`` (the weights the sampled-data gain is measured with) at ``sampling``'s
    Ts and discretization."""
    import control as ct

    from ..design.analysis import sampled_data_gains
    from ..design.discretization import designed_in_discrete_time
    from .pole_regions import fastest_poles

    controller, Ts = result.controller, sampling.Ts
    discrete = controller.discretize(Ts, sampling.method)
    nyquist = np.pi / Ts
    gains = sampled_data_gains(plant, discrete, plant.vertices, anti_aliasing=ct.tf([nyquist], [1, nyquist]))
    if designed_in_discrete_time(controller):
        fastest = max(
            float(np.abs(np.log(np.linalg.eigvals(controller.matrices(v)[0]).astype(complex))).max()) / Ts
            for v in plant.vertices
        )
    else:
        fastest = fastest_poles(plant, controller)["fastest_controller_pole"]
    return DesignNumbers(
        gamma=float(result.gamma),
        gamma_opt=float(result.gamma_opt),
        sampled_data_gain=gains.gamma_max,
        fastest_controller_pole=float(fastest),
    )
