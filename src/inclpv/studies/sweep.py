"""The disturbance/reference sweep: where the standard controller stops rejecting a
constant input disturbance and the incremental one does not (beyond the paper's two
scenarios).

A sweep point scales a scenario: its input disturbance d_i by one factor, its reference
levels by another. Each point is one closed-loop run of :mod:`inclpv.loop.simulation`, reduced
to the metrics of :mod:`inclpv.loop.metrics`; the points are split into chunks, one job each
(one SLURM job on a cluster), so the sweep's size comes from config alone.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.settings import Settings
from ..model.specs import ScenarioSpec

__all__ = ["scaled_scenario", "sweep_row", "sweep_points", "failure_onsets"]


def scaled_scenario(scenario: ScenarioSpec, disturbance_factor: float, reference_factor: float) -> ScenarioSpec:
    """The scenario with ``d_i`` times ``disturbance_factor`` and every reference level
    times ``reference_factor`` (step times unchanged)."""
    return replace(
        scenario,
        disturbance=tuple(d * disturbance_factor for d in scenario.disturbance),
        reference=tuple((t, tuple(v * reference_factor for v in levels)) for t, levels in scenario.reference),
    )


#: How a sweep point's metric combines over the output channels: the worst channel's.
_WORST = {
    "settled_all_steps": all,
    "overshoot_pct": "max",
    "settling_time": "never",
    "iae": "max",
    "steady_state_error": "max",
    "max_segment_end_error": "max",
    "oscillation_p2p": "max",
    "max_segment_oscillation_p2p": "max",
    "final_oscillation_p2p": "max",
}


def _worst(key: str, values: list):
    """The worst of one metric over the channels (:data:`_WORST`); one channel's as it is."""
    import math

    if len(values) == 1:
        return values[0]
    rule = _WORST[key]
    if rule is all:
        return all(values)
    finite = [v for v in values if not math.isnan(v)]
    if rule == "never" and len(finite) < len(values):  # a channel that never settles
        return math.nan
    return max(finite) if finite else math.nan


def sweep_row(point, scenario: ScenarioSpec, frame, ranges, metrics_settings, info: dict, n_outputs: int = 1) -> dict:
    """The metrics of one sweep point's run, with its factors, magnitudes and the run's
    status; a run that did not complete counts as failed. With several output channels each
    metric is the worst channel's (a point fails where any channel does)."""
    import math

    from ..loop.metrics import run_metrics, segment_metrics
    from ..names import COMPLETED

    index, d_factor, r_factor = point
    reference = list(scenario.reference)
    band, window = metrics_settings.settling_band, metrics_settings.oscillation_window
    keep = (
        "status",
        "ended_at",
        "settled_all_steps",
        "oscillation_p2p",
        "max_segment_oscillation_p2p",
        "steady_state_error",
        "max_segment_end_error",
        "iae",
        "overshoot_pct",
        "settling_time",
        "p_inside_P",
        "rho_inside_P",
        "saturation_share",
    )
    channels = []
    for output in range(n_outputs):
        metrics = run_metrics(
            frame,
            reference,
            scenario.horizon,
            ranges,
            scenario.saturation,
            band,
            window,
            output=output,
            status=info["status"],
            ended_at=info["ended_at"],
        )
        final = (
            segment_metrics(frame, reference, band, window, output)[-1]
            if info["status"] == COMPLETED
            else {"oscillation_p2p": math.nan}
        )
        channels.append({"final_oscillation_p2p": final["oscillation_p2p"], **{k: metrics[k] for k in keep}})
    combined = {k: (_worst(k, [c[k] for c in channels]) if k in _WORST else channels[0][k]) for k in channels[0]}
    return {
        "point": index,
        "disturbance_factor": d_factor,
        "reference_factor": r_factor,
        "disturbance": max(scenario.disturbance, key=abs),
        "reference_max": max(abs(v) for _, levels in scenario.reference for v in levels),
        **combined,
        "wall_seconds": info["wall_seconds"],
    }


def sweep_points(
    spec, kind: str, controller, observer_gain, scenario: ScenarioSpec, points, settings: Settings | None = None
):
    """One closed-loop run per sweep point, reduced to its metrics.

    Parameters
    ----------
    spec : SystemSpec
        The system.
    kind : str
        The controller kind (``standard``, ``incremental``, ``velocity``).
    controller : Controller
        The LPV controller it realizes.
    observer_gain : ndarray or None
        The disturbance observer's gain (the incremental kind's).
    scenario : ScenarioSpec
        The scenario the points scale (:func:`scaled_scenario`).
    points : iterable of tuple
        ``(index, disturbance factor, reference factor)`` (``SweepSettings.chunk``).
    settings : Settings, optional
        Simulation, metrics, velocity and quadrature settings (default the shipped ones).

    Returns
    -------
    pandas.DataFrame
        One row per point (:func:`sweep_row`), with the system and the kind.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> result = inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
    >>> rows = sweep_points(spec, "standard", result.controller, None, spec.scenarios["undisturbed"], [(0, 0.0, 0.5)])
    >>> rows.settled_all_steps.tolist(), rows.status.tolist()
    ([True], ['completed'])
    """
    import pandas as pd

    from ..loop.simulation import run_scenario

    settings = settings or Settings()
    rows = []
    for point in points:
        scaled = scaled_scenario(scenario, point[1], point[2])
        frame, record = run_scenario(spec, kind, controller, scaled, observer_gain, settings)
        row = sweep_row(point, scaled, frame, spec.box(kind), settings.metrics, record, spec.n_outputs)
        rows.append({"system": spec.name, "kind": kind, **row})
    return pd.DataFrame(rows)


def failure_onsets(table, tolerance: float):
    """Per system, kind and reference factor: the smallest disturbance magnitude at which
    the run fails (does not settle within the band on every step, or still oscillates at
    the end of the run, over the last part of the final reference segment, by more than
    ``tolerance`` times the largest reference level), and the largest at which it still
    succeeds. ``None`` where no point fails."""
    import pandas as pd

    oscillation = table["final_oscillation_p2p"]
    table = table.assign(
        failed=~table["settled_all_steps"].astype(bool)
        | (oscillation > tolerance * table["reference_max"].clip(lower=1e-12))
    )
    rows = []
    for (system, kind, r_factor), group in table.groupby(["system", "kind", "reference_factor"], sort=True):
        group = group.sort_values("disturbance_factor")
        failed = group[group["failed"]]
        passed = group[~group["failed"]]
        rows.append(
            {
                "system": system,
                "kind": kind,
                "reference_factor": r_factor,
                "points": len(group),
                "failed_points": len(failed),
                "first_failing_disturbance": float(failed["disturbance"].abs().min()) if len(failed) else None,
                "first_failing_factor": float(failed["disturbance_factor"].min()) if len(failed) else None,
                "largest_passing_factor": float(passed["disturbance_factor"].max()) if len(passed) else None,
                "max_final_oscillation_p2p": float(np.nanmax(group["final_oscillation_p2p"])),
            }
        )
    return pd.DataFrame(rows)
