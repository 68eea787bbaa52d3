"""How the synthesis cost grows with the problem (prints a table; not a test).

A family of plants of our own (:func:`random_plant`, seeded), scheduled over
P = [-1, 1]^n_p, which has 2^n_p vertices (n_p = 0: an LTI plant). For each size: the full
synthesis (:func:`inclpv.synthesize`) and its certificate
(:func:`inclpv.design.analysis.certify_polytopic`, started from the synthesis' closed-loop
Lyapunov matrix), each with its wall time, the solver's own time, cvxpy's compilation and the
number of solves; the peak memory of the process that ran them (each point in a fresh
process, so that the peak is that point's: the solver's native allocations included). On an
LTI plant also python-control's Riccati-based ``hinfsyn`` (SLICOT SB10AD): the gamma it
reports, the closed-loop H-infinity norm its controller achieves, and its time.

    python benchmarks/problem_size.py                  # states 4 ... 40 (n_p = 1), n_p 1 ... 5 (10 states)
    python benchmarks/problem_size.py --states 6 --parameters 3 --lti 8 16
    python benchmarks/problem_size.py --json points.json --figure docs/_static/problem_size.png
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

STATES = (4, 8, 12, 16, 20, 24, 30, 40)
PARAMETERS = (1, 2, 3, 4, 5)
LTI_STATES = (8, 16, 30)


def random_plant(n_states: int, n_p: int, seed: int = 0):
    """A seeded random generalized plant: ``A(p) = A_0 + sum_i p_i A_i`` with A_0 a random
    orthogonal similarity of a diagonal with poles from -0.1 to -10 plus a random skew part
    (oscillatory modes), each A_i of norm ``0.5 / n_p``, p in [-1, 1]^n_p; w = (a disturbance
    entering every state, sensor noise), z = (a random combination of the states, 0.1 u),
    one control input, y = a random combination of the states plus 0.01 noise."""
    import numpy as np

    from inclpv.design.generalized_plant import GeneralizedPlant

    rng = np.random.default_rng(seed)
    Q = np.linalg.qr(rng.standard_normal((n_states, n_states)))[0]
    skew = rng.standard_normal((n_states, n_states))
    A0 = Q @ np.diag(-np.logspace(-1, 1, n_states)) @ Q.T + (skew - skew.T) / np.sqrt(n_states)
    slopes = []
    for _ in range(n_p):
        M = rng.standard_normal((n_states, n_states))
        slopes.append(0.5 / n_p * M / np.linalg.norm(M, 2))
    Bw = np.column_stack([rng.standard_normal(n_states) / np.sqrt(n_states), np.zeros(n_states)])
    Bu = rng.standard_normal((n_states, 1)) / np.sqrt(n_states)
    Cz = np.vstack([rng.standard_normal(n_states) / np.sqrt(n_states), np.zeros(n_states)])
    Cy = rng.standard_normal((1, n_states)) / np.sqrt(n_states)
    return GeneralizedPlant.from_matrices(
        A=[A0, *slopes],
        Bw=Bw,
        Bu=Bu,
        Cz=Cz,
        Dzw=np.zeros((2, 2)),
        Dzu=np.array([[0.0], [0.1]]),
        Cy=Cy,
        Dyw=np.array([[0.0, 0.01]]),
        box={f"p{i + 1}": (-1.0, 1.0) for i in range(n_p)},
        system=f"random_{n_states}_{n_p}",
    )


def measure(n_states: int, n_p: int) -> dict:
    """One point, in this process."""
    import warnings

    from inclpv.workflow.reproducibility import pin_kernels

    pin_kernels()
    warnings.simplefilter("ignore")
    from inclpv.design.analysis import certify_polytopic
    from inclpv.design.synthesis import synthesize
    from inclpv.errors import InclpvError

    plant = random_plant(n_states, n_p)
    start = time.perf_counter()
    result = synthesize(plant)
    synthesis = time.perf_counter() - start
    solves = result.info["solves"]
    point = {
        "states": n_states,
        "n_p": n_p,
        "vertices": len(plant.vertices),
        "gamma_opt": result.gamma_opt,
        "synthesis_s": synthesis,
        "synthesis_solves": len(solves),
        "synthesis_solver_s": sum(s.get("solver_seconds", 0.0) for s in solves),
        "synthesis_compile_s": sum(s.get("compile_seconds", 0.0) for s in solves),
    }
    start = time.perf_counter()
    try:
        certificate = certify_polytopic(plant, result.controller, lyapunov=result.closed_loop_lyapunov)
        point |= {
            "gamma_certified": certificate.gamma_certified,
            "certificate_solves": len(certificate.gamma_history),
            "certificate_solver_s": certificate.solver_seconds,
        }
    except InclpvError:  # reported as not certified
        point |= {"gamma_certified": float("nan"), "certificate_solves": 0, "certificate_solver_s": float("nan")}
    point["certificate_s"] = time.perf_counter() - start
    if n_p == 0:  # python-control's hinfsyn (SB10AD's gamma iteration), and what its controller achieves
        import control as ct

        P = plant.at(plant.vertices[0])
        start = time.perf_counter()
        K, _, gamma, _ = ct.hinfsyn(P, plant.n_y, plant.n_u)
        point["hinfsyn_s"] = time.perf_counter() - start
        point["gamma_hinfsyn"] = float(gamma)
        point["gamma_hinfsyn_achieved"] = float(ct.linfnorm(P.lft(K))[0])
    point["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return point


def in_fresh_process(n_states: int, n_p: int) -> dict:
    out = subprocess.run([sys.executable, __file__, "--one", str(n_states), str(n_p)], capture_output=True, text=True)
    if out.returncode:
        return {"states": n_states, "n_p": n_p, "error": out.stderr.strip().splitlines()[-1]}
    return json.loads(out.stdout.strip().splitlines()[-1])


HEADER = (
    "| states | n_p | vertices | γ_opt | γ certified | synthesis (s) | solves | solver (s) | compile (s) "
    "| certificate (s) | solves | solver (s) | hinfsyn γ (reported / achieved) | hinfsyn (s) | peak memory (MB) |"
)


def row(point: dict) -> str:
    if "error" in point:
        return f"| {point['states']} | {point['n_p']} | {2 ** point['n_p']} | failed: {point['error']} |"
    certified = point["gamma_certified"]
    lti = (
        f"{point['gamma_hinfsyn']:.4f} / {point['gamma_hinfsyn_achieved']:.4f} | {point['hinfsyn_s']:.1f}"
        if "gamma_hinfsyn" in point
        else " | "
    )
    return (
        f"| {point['states']} | {point['n_p']} | {point['vertices']} | {point['gamma_opt']:.4f} | "
        f"{'failed' if certified != certified else format(certified, '.4f')} | "
        f"{point['synthesis_s']:.1f} | {point['synthesis_solves']} | {point['synthesis_solver_s']:.1f} | "
        f"{point['synthesis_compile_s']:.1f} | {point['certificate_s']:.1f} | {point['certificate_solves']} | "
        f"{point['certificate_solver_s']:.1f} | {lti} | {point['peak_mb']:.0f} |"
    )


def figure(points: list[dict], path: Path) -> None:
    """Synthesis and certificate time (and the solver's part) against the states (n_p = 1) and
    against the scheduling variables (10 states)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    for ax, key, select, label in (
        (axes[0], "states", lambda p: p["n_p"] == 1, "states (one scheduling variable)"),
        (axes[1], "n_p", lambda p: p["states"] == 10 and p["n_p"] > 0, "scheduling variables (10 states)"),
    ):
        chosen = sorted((p for p in points if "error" not in p and select(p)), key=lambda p: p[key])
        x = [p[key] for p in chosen]
        for what, style in (("synthesis", "o-"), ("certificate", "s-")):
            ax.plot(x, [p[f"{what}_s"] for p in chosen], style, label=f"{what}: total")
            ax.plot(x, [p[f"{what}_solver_s"] for p in chosen], style.replace("-", ":"), label=f"{what}: solver")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("seconds")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, nargs="*", default=None, help="numbers of states (n_p = 1)")
    parser.add_argument(
        "--parameters", type=int, nargs="*", default=None, help="numbers of scheduling variables (10 states)"
    )
    parser.add_argument("--lti", type=int, nargs="*", default=None, help="numbers of states of LTI plants (n_p = 0)")
    parser.add_argument("--json", type=Path, help="write the points to this file")
    parser.add_argument("--figure", type=Path, help="draw the times to this image")
    parser.add_argument("--one", type=int, nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(*args.one)))
        return
    states = STATES if args.states is None else args.states
    parameters = PARAMETERS if args.parameters is None else args.parameters
    lti = LTI_STATES if args.lti is None else args.lti
    sizes = [(n, 1) for n in states] + [(10, n_p) for n_p in parameters] + [(n, 0) for n in lti]
    print(HEADER)
    print("|" + "---|" * (HEADER.count("|") - 1))
    points = []
    for n_states, n_p in dict.fromkeys(sizes):
        points.append(in_fresh_process(n_states, n_p))
        print(row(points[-1]), flush=True)
    if args.json:
        args.json.write_text(json.dumps(points, indent=1))
    if args.figure:
        figure(points, args.figure)


if __name__ == "__main__":
    main()
