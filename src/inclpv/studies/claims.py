"""The claims of Section V of the paper, decided on the runs of a metrics table: which
controller tracks, oscillates or rejects the disturbance, with the measured numbers as
evidence (the replication summary, the experiment twin and the sampling studies all decide
them here)."""

from __future__ import annotations

__all__ = ["claim_results"]


def _first_output(metrics, system: str) -> str:
    """The first output channel of a system in the metrics table (the paper's systems have one)."""
    return metrics.loc[metrics["system"] == system, "output"].iloc[0]


def claim_results(m, ranges) -> list[tuple[str, str, str, bool]]:
    """The claims of Section V on the runs of a metrics table (and its scheduling table):
    ``(system, claim, evidence, holds)`` for those whose runs are in the table."""
    run = {(r.system, r.scenario, r.kind): r for r in m.itertuples() if r.output == _first_output(m, r.system)}
    lines = []

    def claim(text, evidence, holds):
        system = {"Duffing": "duffing", "Unbalanced disk": "disk", "Scorletti et al.": "scorletti"}[
            text.split(",")[0].split(":")[0]
        ]
        lines.append((system, text, evidence, bool(holds)))

    d_std, d_inc = run.get(("duffing", "disturbed", "standard")), run.get(("duffing", "disturbed", "incremental"))
    u_std, u_inc = run.get(("duffing", "undisturbed", "standard")), run.get(("duffing", "undisturbed", "incremental"))
    if u_std and u_inc:
        claim(
            "Duffing, no disturbance: both controllers track; the incremental one overshoots slightly more but "
            "settles sooner (Fig. 5)",
            f"overshoot {u_std.overshoot_pct:.1f} % vs {u_inc.overshoot_pct:.1f} %, settling "
            f"{u_std.settling_time:.2f} s vs {u_inc.settling_time:.2f} s (standard vs incremental)",
            bool(
                u_inc.settled_all_steps
                and u_std.settled_all_steps
                and u_inc.overshoot_pct > u_std.overshoot_pct
                and u_inc.settling_time < u_std.settling_time
            ),
        )
    if d_std and d_inc:
        claim(
            "Duffing, input disturbance: the standard controller oscillates, the incremental one keeps its "
            "smooth tracking (Fig. 6)",
            f"peak-to-peak of y − r over the last 30 %: {d_std.oscillation_p2p:.3g} m "
            f"vs {d_inc.oscillation_p2p:.3g} m; "
            f"incremental y deviates from its undisturbed run by {d_inc.y_deviation:.2g} m",
            bool(d_std.oscillation_p2p > 100 * max(d_inc.oscillation_p2p, 1e-6)),
        )
        duffing_p = ranges[(ranges["system"] == "duffing") & (ranges["signal"] == "p")]
        claim(
            "Duffing: q² stays in [0, 2] in both cases",
            f"largest q² {duffing_p['max'].max():.3g}",
            bool(duffing_p["max"].max() <= 2 and duffing_p["min"].min() >= 0),
        )
    k_std, k_inc = run.get(("disk", "disturbed", "standard")), run.get(("disk", "disturbed", "incremental"))
    if k_std and k_inc:
        claim(
            "Unbalanced disk, 50 V input disturbance: the standard controller degrades with oscillations, the "
            "incremental one's plant input is nearly identical to the undisturbed case (Figs. 8, 9; simulated)",
            f"plant input deviation from the undisturbed run {100 * k_std.u_plant_deviation:.0f} % (standard) vs "
            f"{k_inc.u_plant_deviation:.2g} (incremental); largest oscillation on a level "
            f"{k_std.max_segment_oscillation_p2p:.3g} rad vs {k_inc.max_segment_oscillation_p2p:.2g} rad",
            bool(k_inc.u_plant_deviation < 1e-3 < k_std.u_plant_deviation),
        )
    s_inc = run.get(("scorletti", "undisturbed", "incremental"))
    if s_inc:
        claim(
            "Scorletti et al.: the incremental controller tracks the reference (Fig. 10)",
            f"largest error at the end of a level {s_inc.max_segment_end_error:.2g}, settling within "
            f"{s_inc.settling_time:.3g} s of each step",
            bool(s_inc.settled_all_steps and s_inc.max_segment_end_error < 1e-3),
        )
    return lines
