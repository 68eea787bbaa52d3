"""How the synthesis cost grows with the problem (prints a table; not a test).

A family of plants of our own (:func:`random_plant`, seeded), scheduled over
P = [-1, 1]^n_p, which has 2^n_p vertices. For each size: the time of the full synthesis
(:func:`inclpv.synthesize`), of its independent certificate
(:func:`inclpv.design.analysis.certify_polytopic`) and the peak memory of the process that ran
them (each point in a fresh process, so that the peak is that point's: the solver's
native allocations included).

    python benchmarks/problem_size.py                  # states 4 ... 30 (n_p = 1), n_p 1 ... 5 (10 states)
    python benchmarks/problem_size.py --states 6 --parameters 3
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

STATES = (4, 8, 12, 16, 20, 24, 30)
PARAMETERS = (1, 2, 3, 4, 5)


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
    start = time.perf_counter()
    try:
        certified = certify_polytopic(plant, result.controller).gamma_certified
    except InclpvError:  # reported as not certified
        certified = float("nan")
    certify = time.perf_counter() - start
    return {
        "states": n_states,
        "n_p": n_p,
        "vertices": len(plant.vertices),
        "gamma_opt": result.gamma_opt,
        "gamma_certified": certified,
        "synthesis_s": synthesis,
        "certificate_s": certify,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def in_fresh_process(n_states: int, n_p: int) -> dict:
    out = subprocess.run([sys.executable, __file__, "--one", str(n_states), str(n_p)], capture_output=True, text=True)
    if out.returncode:
        return {"states": n_states, "n_p": n_p, "error": out.stderr.strip().splitlines()[-1]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def row(point: dict) -> str:
    if "error" in point:
        return f"| {point['states']} | {point['n_p']} | {2 ** point['n_p']} | failed: {point['error']} | | | | |"
    certified = point["gamma_certified"]
    return (
        f"| {point['states']} | {point['n_p']} | {point['vertices']} | {point['gamma_opt']:.4f} | "
        f"{'failed' if certified != certified else format(certified, '.4f')} | "
        f"{point['synthesis_s']:.1f} | {point['certificate_s']:.1f} | "
        f"{point['peak_mb']:.0f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, nargs="*", default=None, help="numbers of states (n_p = 1)")
    parser.add_argument(
        "--parameters", type=int, nargs="*", default=None, help="numbers of scheduling variables (10 states)"
    )
    parser.add_argument("--one", type=int, nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(*args.one)))
        return
    states = STATES if args.states is None else args.states
    parameters = PARAMETERS if args.parameters is None else args.parameters
    points = [(n, 1) for n in states] + [(10, n_p) for n_p in parameters if (10, n_p) not in [(n, 1) for n in states]]
    print("| states | n_p | vertices | gamma_opt | certified | synthesis (s) | certificate (s) | peak memory (MB) |")
    print("|---|---|---|---|---|---|---|---|")
    for n_states, n_p in points:
        print(row(in_fresh_process(n_states, n_p)), flush=True)


if __name__ == "__main__":
    main()
