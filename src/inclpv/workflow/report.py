"""Table I of the paper (disk parameters, from the config) and the replication summary
``results/replication.md``: each gain against the paper, each claim of Section V with
the measured numbers, and the figures. Reads tables and the system file only."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import yaml

from .artifacts import atomic_write, read_artifact, write_artifact

__all__ = ["table_one_stage", "replication_stage", "claim_results"]

TABLE_ONE = ("g", "J", "Km", "l", "M", "tau")


def table_one_stage(system_file: str | Path, output: str | Path) -> None:
    """Table I: the physical parameters of the unbalanced disk, as the config holds them."""
    raw = yaml.safe_load(Path(system_file).read_text())
    table = pd.DataFrame([{name: raw["parameters"][name] for name in TABLE_ONE}])
    write_artifact(output, table, stage="tables", config=raw["parameters"])
    output = Path(output)
    atomic_write(output.with_suffix(".md"), (table.to_markdown(index=False) + "\n").encode())
    atomic_write(output.with_suffix(".tex"), table.to_latex(index=False).encode())


def _first_output(metrics, system: str) -> str:
    """The first output channel of a system in the metrics table (the paper's systems have one)."""
    return metrics.loc[metrics["system"] == system, "output"].iloc[0]


def _velocity_section(table) -> list[str]:
    """Beyond the paper: each run's overshoot, settling time and end-of-segment error for
    the three controllers (results/tables/velocity_metrics.csv, `snakemake velocity`)."""
    lines = [
        "",
        "## Beyond the paper: the velocity-form controller",
        "",
        "From `results/tables/velocity_metrics.csv` (`snakemake --cores 2 velocity`): no observer, no "
        "steady-state generator, scheduled on p = ψ(x).",
        "",
        "| system | scenario | kind | status | overshoot % | settling s | largest end-of-segment error |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| {r.system} | {r.scenario} | {r.kind} | {r.status} | {_fmt(r.overshoot_pct)} | "
            f"{_fmt(r.settling_time)} | {_fmt(r.max_segment_end_error)} |"
        )
    return lines


def _fmt(value, digits=3) -> str:
    if value is None or (isinstance(value, float) and value != value):
        return "–"
    return f"{value:.{digits}g}"


def _claims(m, ranges) -> list[str]:
    """The claims of Section V on the runs of a metrics table, one line each with the
    measured numbers (:func:`claim_results`)."""
    return [
        f"- **{'supported' if holds else 'not supported'}**: {text} — {evidence}"
        for _, text, evidence, holds in claim_results(m, ranges)
    ]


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


def _sampled_section(m, ranges) -> list[str]:
    """The experiment twin: the claims on the sampled-data runs, and each sampled run's
    numbers with all three controllers."""
    meta = sorted({(r.system, r.sampling_time) for r in m.itertuples() if hasattr(r, "sampling_time")})
    when = ", ".join(f"{system} at Ts = {1000 * ts:g} ms" for system, ts in meta) if meta else "sampled"
    lines = [
        "",
        "## The experiment twin: the claims on sampled-data runs",
        "",
        f"From `results/tables/sampled_metrics.csv` ({when}; the measurement model of each system file's "
        "`sampling`): the controllers in discrete time, the input held between samples. A claim that does not "
        "hold here is reported as such.",
        "",
    ]
    lines += _claims(m, ranges) or ["None of these runs is one the paper's claims are about."]
    lines += [
        "",
        "| system | scenario | kind | status | overshoot % | settling s | largest end-of-segment error |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in m.drop_duplicates(["system", "scenario", "kind"]).itertuples():
        lines.append(
            f"| {r.system} | {r.scenario} | {r.kind} | {r.status} | {_fmt(r.overshoot_pct)} | "
            f"{_fmt(r.settling_time)} | {_fmt(r.max_segment_end_error)} |"
        )
    return lines


def replication_stage(
    gamma: str | Path,
    metrics: str | Path,
    scheduling: str | Path,
    figures,
    output: str | Path,
    velocity_metrics: str | Path | None = None,
    sampled_metrics: str | Path | None = None,
    sampled_scheduling: str | Path | None = None,
) -> None:
    """The generated replication summary: gains, the paper's claims with their numbers,
    the runs that did not complete, the figures; with ``velocity_metrics`` (the velocity
    target's table, when it exists) the velocity-form controller's runs beside the others;
    with ``sampled_metrics`` and ``sampled_scheduling`` (the experiment twin's tables) the
    claims recomputed on the sampled-data runs."""
    g = read_artifact(gamma, stage="tables").data
    m = read_artifact(metrics, stage="tables").data
    ranges = read_artifact(scheduling, stage="tables").data
    lines = [
        "# Replication summary",
        "",
        "Generated by the pipeline from `results/tables/gamma.csv` and `results/tables/metrics.csv`; "
        "every number below comes from a solver or a simulation of this run. The paper's values are the "
        "config's `targets`.",
        "",
        "## Gains (Section V)",
        "",
        "| system | kind | γ_opt | γ delivered | γ certified | frozen max | LTI lower bound | paper | γ_opt vs paper |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in g.itertuples():
        deviation = "–" if pd.isna(r.gamma_paper) else f"{100 * r.deviation_from_paper:+.1f} %"
        lines.append(
            f"| {r.system} | {r.kind} | {r.gamma_opt:.4f} | {r.gamma:.4f} | {r.gamma_certified:.4f} | "
            f"{r.gamma_frozen_max:.4f} | {r.gamma_lti_lower:.4f} | {_fmt(r.gamma_paper)} | {deviation} |"
        )
    lines += ["", "## Claims of Section V, with the measured numbers", ""]
    claims = _claims(m, ranges)
    lines += claims if claims else ["None of the paper's systems is in this run."]
    stopped = m[m["status"] != "completed"].drop_duplicates(["system", "scenario", "kind"])
    lines += ["", "## Runs that did not complete", ""]
    if len(stopped):
        lines += [
            f"- {r.system} / {r.scenario} / {r.kind}: **{r.status}** at t = {r.ended_at:.4g} s "
            "(no tracking metrics; the figures mark where it ended)"
            for r in stopped.itertuples()
        ]
    else:
        lines.append("None: every run reached its horizon.")
    if velocity_metrics is not None:
        lines += _velocity_section(read_artifact(velocity_metrics, stage="tables").data)
    if sampled_metrics is not None:
        lines += _sampled_section(
            read_artifact(sampled_metrics, stage="tables").data, read_artifact(sampled_scheduling, stage="tables").data
        )
    lines += ["", "## Figures", ""]
    for path in figures:
        parts = Path(path).parts
        relative = Path(*parts[len(parts) - 1 - parts[::-1].index("figures") :])  # figures/NAME.png, figures/runs/...
        lines.append(f"![{relative.relative_to('figures').with_suffix('').as_posix()}]({relative.as_posix()})")
    atomic_write(Path(output), ("\n".join(lines) + "\n").encode())
