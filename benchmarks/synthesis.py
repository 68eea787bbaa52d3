"""Benchmark of the synthesis stage (prints figures; not a test).

For each of the six generalized plants: the time of the full synthesis (min gamma with
refinements, back-off, reconstruction) with Clarabel, the time to build the gain table's
certificates, and Clarabel against SCS on the same problem (the first, unrefined
min-gamma solve of the reduced LMIs): the value each returns, whether its point passes the
LMI check, and the time.

    python benchmarks/synthesis.py            (after snakemake has built results/embedding)
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

from inclpv.workflow.reproducibility import pin_kernels

pin_kernels()  # the pipeline's kernels, set before numpy is loaded

import cvxpy as cp  # noqa: E402

from inclpv.design.analysis import certify_polytopic, frozen_gains, frozen_lti_lower_bound, parameter_grid  # noqa: E402
from inclpv.design.synthesis import _Geometry, _reduced_problem, reduced_violation, synthesize  # noqa: E402
from inclpv.workflow.config import KINDS, load_global_config  # noqa: E402
from inclpv.workflow.stages import certify_options, load_generalized_plant  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SOLVERS = {"CLARABEL": {}, "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 100000}}


def single_solve(plant, solver: str, options: dict, check_tolerance: float):
    gamma = cp.Variable(nonneg=True)
    Xs, Ys, constraints = _reduced_problem(plant, _Geometry.identity(plant.n_states), gamma, 1e-8)
    start = time.perf_counter()
    try:
        cp.Problem(cp.Minimize(gamma), constraints).solve(solver=solver, **options)
    except cp.error.SolverError:
        return float("nan"), False, time.perf_counter() - start
    seconds = time.perf_counter() - start
    X, Y = Xs.value, Ys.value
    checked = reduced_violation(plant, (X + X.T) / 2, (Y + Y.T) / 2, float(gamma.value)) <= check_tolerance
    return float(gamma.value), checked, seconds


def main() -> None:
    warnings.simplefilter("ignore")
    settings = load_global_config(ROOT / "config" / "config.yaml")
    systems = sorted(p.name for p in (ROOT / "results" / "embedding").iterdir())
    print(
        f"{'system':10s} {'kind':12s} {'synth s':>8s} {'cert s':>7s} {'lower s':>8s} {'gamma_opt':>10s} | "
        + " | ".join(f"{s:>8s} value  ok    time" for s in SOLVERS)
    )
    table_seconds = 0.0
    for system in systems:
        for kind in KINDS:
            plant = load_generalized_plant(ROOT / "results" / "embedding" / system / f"{kind}.npz")
            grid = parameter_grid(plant.vertices.min(0), plant.vertices.max(0), settings.analysis.lti_grid)
            t = time.perf_counter()
            lower = frozen_lti_lower_bound(plant, grid).gamma_lti_lower
            t_lower = time.perf_counter() - t
            t = time.perf_counter()
            result = synthesize(plant, settings.synthesis, lower)
            t_synth = time.perf_counter() - t
            t = time.perf_counter()
            certify_polytopic(plant, result.controller, **certify_options(settings))
            frozen_gains(
                plant,
                result.controller,
                parameter_grid(plant.vertices.min(0), plant.vertices.max(0), settings.analysis.frozen_grid),
            )
            t_cert = time.perf_counter() - t
            table_seconds += t_synth + t_cert + t_lower
            columns = []
            for solver, options in SOLVERS.items():
                value, ok, seconds = single_solve(plant, solver, options, settings.synthesis.check_tolerance)
                columns.append(f"{value:14.6f} {'yes' if ok else 'no ':3s} {seconds:6.2f}s")
            print(
                f"{system:10s} {kind:12s} {t_synth:8.2f} {t_cert:7.2f} {t_lower:8.2f} {result.gamma_opt:10.6f} | "
                + " | ".join(columns)
            )
    print(f"\nall six controllers with certificates and lower bounds (the gain table's work): {table_seconds:.1f} s")


if __name__ == "__main__":
    main()
