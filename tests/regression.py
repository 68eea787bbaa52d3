"""Regression values of the replication's numbers (what results/replication.md and the docs
report), and the command that regenerates them.

    python -m tests.regression [RESULTS]      # writes tests/data/regression.csv from RESULTS (default results/)
    make regression                           # the same after `snakemake --cores 2`

Use it only when a change explains why the numbers move (say so in the commit). Each value
carries ``abs_tol + rel_tol * |value|``, derived from the solver and integrator settings of
config/config.yaml (see TOLERANCES), and `tests/test_regression.py` compares a fresh run
against the file.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
FILE = HERE / "data" / "regression.csv"

#: (abs_tol, rel_tol, why) per reported quantity.
TOLERANCES = {
    # gains: Clarabel's gap tolerances (1e-8) on the scaled LMIs; the minimisation stops at an
    # optimal point posed within 1 % of it, or once gamma moves by less than improvement_tolerance
    # (1e-5), within 1e-5 of the converged optimum (a test); the same run reproduces it exactly
    "gamma_opt": (0.0, 1e-5, "solver gap 1e-8, refinement stop 1e-5"),
    "gamma": (0.0, 1e-5, "(1 + backoff) gamma_opt"),
    "gamma_certified": (0.0, 1e-5, "analysis LMI: solver gap 1e-8, one solve in the synthesis' X_cl coordinates"),
    # simulations: the values of scipy's BDF at rtol 1e-6, atol 1e-8, signals logged at 100 Hz; the
    # tolerances are that integrator's (CVODE at rtol 1e-8 for the simulations: its values are
    # closer to a rtol 1e-10 reference than these, and inside their tolerances)
    "overshoot_pct": (1e-3, 1e-4, "integrator rtol 1e-6 on a sampled maximum"),
    "settling_time": (0.011, 0.0, "one output sample (0.01 s)"),
    "oscillation_p2p": (1e-6, 1e-3, "atol 1e-8 of the states times the loop gains"),
    "max_segment_oscillation_p2p": (1e-6, 1e-3, "as oscillation_p2p"),
    "u_plant_deviation": (
        2e-6,
        1e-3,
        "as oscillation_p2p, relative to the undisturbed input's peak, "
        "between two runs (each to the integrator's tolerance)",
    ),
    "y_deviation": (2e-6, 1e-3, "as u_plant_deviation"),
}
GAINS = ("gamma_opt", "gamma", "gamma_certified")
RUN_METRICS = (
    "overshoot_pct",
    "settling_time",
    "oscillation_p2p",
    "max_segment_oscillation_p2p",
    "u_plant_deviation",
    "y_deviation",
)


def build_table(results: Path) -> pd.DataFrame:
    """The reported numbers of a pipeline run, one row per quantity, with their tolerances."""
    gamma = pd.read_csv(results / "tables" / "gamma.csv")
    metrics = pd.read_csv(results / "tables" / "metrics.csv")
    rows = []
    for r in gamma.itertuples():
        rows += [
            {"system": r.system, "scenario": "", "kind": r.kind, "quantity": q, "value": getattr(r, q)} for q in GAINS
        ]
    for r in metrics.itertuples():
        rows += [
            {"system": r.system, "scenario": r.scenario, "kind": r.kind, "quantity": q, "value": getattr(r, q)}
            for q in RUN_METRICS
            if q in metrics.columns
        ]
    table = pd.DataFrame(rows)
    table["abs_tol"] = [TOLERANCES[q][0] for q in table["quantity"]]
    table["rel_tol"] = [TOLERANCES[q][1] for q in table["quantity"]]
    return table


def read() -> pd.DataFrame:
    return pd.read_csv(FILE, comment="#", keep_default_na=False, na_values=["nan"])


def write(table: pd.DataFrame) -> None:
    header = "".join(
        f"# {line}\n"
        for line in [
            "Regression values of the replication (python -m tests.regression RESULTS regenerates this file).",
            "Regenerate only when a change explains why the numbers move. Tolerance: abs_tol + rel_tol * |value|:",
            *(f"  {q}: abs {a:g}, rel {r:g} ({why})" for q, (a, r, why) in TOLERANCES.items()),
        ]
    )
    FILE.write_text(header + table.to_csv(index=False, float_format="%.17g", na_rep="nan", lineterminator="\n"))


def main(argv: list[str]) -> int:
    """``RESULTS``: new values from a run; ``--tolerances``: the same values, TOLERANCES anew."""
    if argv == ["--tolerances"]:
        table = read()
        table["abs_tol"] = [TOLERANCES[q][0] for q in table["quantity"]]
        table["rel_tol"] = [TOLERANCES[q][1] for q in table["quantity"]]
        write(table)
        print(f"wrote {FILE} (its values, the tolerances of TOLERANCES)")
        return 0
    results = Path(argv[0] if argv else "results")
    write(build_table(results))
    print(f"wrote {FILE} (values from {results})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
