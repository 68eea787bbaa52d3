"""Tracking and oscillation metrics of a simulated run (the numbers the paper's claims
are checked against).

Per reference segment (between two steps): overshoot relative to the step, 2 % settling
time, the error at the end of the segment and the peak-to-peak of y - r over the last 30 %
of the segment; per run: IAE, the peak-to-peak of y - r over the last 30 % of the horizon,
the ranges of p and rho against P, and the share of time the plant input is saturated.
"""

from __future__ import annotations

import numpy as np

__all__ = ["segment_metrics", "run_metrics", "input_deviation"]


def _segments(frame, reference):
    times = [t for t, _ in reference] + [float(frame["t"].iloc[-1]) + 1e-9]
    for k, (t0, t1) in enumerate(zip(times[:-1], times[1:])):
        mask = (frame["t"] >= t0) & (frame["t"] < t1)
        yield k, t0, t1, frame[mask]


def segment_metrics(frame, reference, band: float = 0.02, window: float = 0.3) -> list[dict]:
    """Metrics of each reference segment; the first segment (before any step) has no step size."""
    rows = []
    previous = None
    for k, t0, t1, seg in _segments(frame, reference):
        r = reference[k][1]
        error = (seg["y"] - seg["r"]).to_numpy()
        t = seg["t"].to_numpy()
        step = None if previous is None else r - previous
        row = {"segment": k, "t_start": t0, "reference": r, "step": step,
               "end_error": float(np.abs(error[-max(1, len(error) // 20):]).mean()) if len(error) else np.nan,
               "oscillation_p2p": float(np.ptp(error[t >= t0 + (1 - window) * (t1 - t0)])) if len(error) else np.nan}
        if step:
            row["overshoot_pct"] = float(max(0.0, (error * np.sign(step)).max()) / abs(step) * 100)
            outside = np.abs(error) > band * abs(step)
            if not outside.any():
                row["settling_time"] = 0.0
            elif outside[-1]:
                row["settling_time"] = np.nan  # never settles within the segment
            else:
                row["settling_time"] = float(t[np.flatnonzero(outside)[-1] + 1] - t0)
        rows.append(row)
        previous = r
    return rows


def run_metrics(frame, reference, horizon: float, P: tuple, saturation: float | None, band: float = 0.02,
                window: float = 0.3) -> dict:
    """The metrics of one run; ``P`` is ``(min, max)`` of the controller's scheduling range."""
    error = (frame["y"] - frame["r"]).to_numpy()
    t = frame["t"].to_numpy()
    segments = segment_metrics(frame, reference, band, window)
    steps = [s for s in segments if s["step"]]
    tail = t >= (1 - window) * horizon
    lo, hi = P
    tol = 1e-9 * (1 + max(abs(lo), abs(hi)))
    rho = frame["rho"].to_numpy()
    has_rho = np.isfinite(rho).any()
    metrics = {
        "overshoot_pct": max((s["overshoot_pct"] for s in steps), default=np.nan),
        "settling_time": max((s["settling_time"] for s in steps), default=np.nan),
        "settled_all_steps": all(np.isfinite(s["settling_time"]) for s in steps),
        "iae": float(np.trapezoid(np.abs(error), t)),
        "steady_state_error": segments[-1]["end_error"],
        "max_segment_end_error": max(s["end_error"] for s in segments),
        "oscillation_p2p": float(np.ptp(error[tail])),
        "max_segment_oscillation_p2p": max(s["oscillation_p2p"] for s in segments),
        "p_min": float(frame["p"].min()), "p_max": float(frame["p"].max()),
        "rho_min": float(np.nanmin(rho)) if has_rho else np.nan,
        "rho_max": float(np.nanmax(rho)) if has_rho else np.nan,
        "P_min": lo, "P_max": hi,
        "p_inside_P": bool(frame["p"].min() >= lo - tol and frame["p"].max() <= hi + tol),
        "rho_inside_P": bool(np.nanmin(rho) >= lo - tol and np.nanmax(rho) <= hi + tol) if has_rho else None,
        "saturation_share": float(np.mean(np.abs(frame["u_plant"]) >= saturation * (1 - 1e-9)))
        if saturation else 0.0,
    }
    return metrics


def input_deviation(disturbed, undisturbed, t_from: float) -> dict:
    """How far a disturbed run's plant input and output stray from the undisturbed run's
    after ``t_from`` (both logged on the same time grid)."""
    a = disturbed[disturbed["t"] >= t_from].reset_index(drop=True)
    b = undisturbed[undisturbed["t"] >= t_from].reset_index(drop=True)
    n = min(len(a), len(b))
    a, b = a.iloc[:n], b.iloc[:n]
    if not np.allclose(a["t"], b["t"]):
        raise ValueError("the runs are not logged on the same time grid")
    scale = max(float(np.abs(b["u_plant"]).max()), 1e-12)
    return {"u_plant_deviation": float(np.abs(a["u_plant"] - b["u_plant"]).max() / scale),
            "y_deviation": float(np.abs(a["y"] - b["y"]).max())}
