"""Benchmark of the experiment twin (prints figures; not a test).

1. The sampled-data runs of each system that declares a ``sampling`` (the disk at 5 ms):
   each scenario with the three controllers, in this process, with the Python controller and
   plant integrator and compiled (:func:`inclpv.compile_loop`); the best wall time of
   ``--repeats`` runs and simulated seconds per wall second (the target: 100 times real time).
2. The exported C controllers (:func:`inclpv.export_c`): each compiled with ``gcc -O2`` into a
   harness that calls ``NAME_step`` on a recorded run's measurements, timed with
   ``clock_gettime``; the time per call (the target: under 5 µs).

Needs the synthesis artifacts (snakemake first).

    python benchmarks/sampled.py [--calls 100000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

from inclpv.workflow.reproducibility import pin_kernels

pin_kernels()  # the pipeline's kernels, set before numpy is loaded


from inclpv.control.compiled import compile_loop  # noqa: E402
from inclpv.control.export import export_c  # noqa: E402
from inclpv.control.sampled import Sampling  # noqa: E402
from inclpv.loop.simulation import build_closed_loop, simulate  # noqa: E402
from inclpv.names import CONTROLLER_KINDS, designed_kind  # noqa: E402
from inclpv.workflow.artifacts import read_artifact  # noqa: E402
from inclpv.workflow.config import load_global_config, load_systems  # noqa: E402
from inclpv.workflow.stages import load_controller  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "NAME.h"
static const double X[SAMPLES][NAME_N_X] = {XS};
static const double R[SAMPLES][NAME_N_Y] = {RS};
static const double D[NAME_N_U] = {DS};
int main(void) {
    NAME_state state;
    double u[NAME_N_U], sum = 0.0;
    struct timespec a, b;
    NAME_init(&state, R[0]);
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long i = 0; i < CALLS; ++i) {
        NAME_step(&state, X[i % SAMPLES], R[i % SAMPLES], D, u);
        sum += u[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.6f %g\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / CALLS / 1000.0, sum);
    return 0;
}
"""


def _c_array(rows) -> str:
    return "{" + ", ".join("{" + ", ".join(repr(float(v)) for v in row) + "}" for row in rows) + "}"


def c_step_microseconds(loop, frame, spec, calls: int) -> float:
    """The time per call of the exported controller's step, on the run's measured states."""
    with tempfile.TemporaryDirectory() as tmp:
        name = "bench"
        export_c(loop, tmp, name)
        xs = frame[list(spec.states)].to_numpy()[:2000]
        rs = frame[[c for c in frame.columns if c == "r" or c.startswith("r[")]].to_numpy()[:2000]
        harness = (
            HARNESS.replace("NAME_N_", f"{name.upper()}_N_")
            .replace("NAME", name)
            .replace("SAMPLES", str(len(xs)))
            .replace("CALLS", str(calls))
            .replace("{XS}", _c_array(xs))
            .replace("{RS}", _c_array(rs))
            .replace("{DS}", "{" + ", ".join(repr(float(v)) for v in loop.disturbance) + "}")
        )
        Path(tmp, "main.c").write_text(harness)
        subprocess.run(
            ["gcc", "-O2", "-std=c99", "-o", f"{tmp}/bench", f"{tmp}/main.c", f"{tmp}/{name}.c", "-lm"], check=True
        )
        out = subprocess.run([f"{tmp}/bench"], capture_output=True, text=True, check=True).stdout.split()
        return float(out[0])


def best_run(loop, settings, spec, repeats: int):
    """``(frame, info, wall)`` of the fastest of ``repeats`` runs (the others: the machine's noise)."""
    best = None
    for _ in range(repeats):
        start = time.perf_counter()
        frame, info = simulate(loop, settings, spec)
        wall = time.perf_counter() - start
        if best is None or wall < best[2]:
            best = (frame, info, wall)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=100_000, help="calls of each C step timed")
    parser.add_argument("--repeats", type=int, default=5, help="runs of each loop; the fastest is reported")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    settings = load_global_config(ROOT / "config" / "config.yaml")
    results = ROOT / "results"
    print(
        f"{'system':8s} {'scenario':12s} {'kind':12s} {'Ts ms':>6s} {'python s':>9s} {'x real':>7s} "
        f"{'compiled s':>11s} {'x real':>7s} {'C step us':>10s}"
    )
    for name, spec in load_systems(settings.systems_dir).items():
        if spec.sampling is None:
            continue
        observer = read_artifact(results / "synthesis" / name / "observer.npz").data["L"]
        sampling = Sampling.from_spec(spec.sampling)
        for scenario_name, scenario in spec.scenarios.items():
            for kind in CONTROLLER_KINDS:
                lpv, _, _ = load_controller(results / "synthesis" / name / f"{designed_kind(kind)}.npz")
                loop = build_closed_loop(
                    spec,
                    kind,
                    lpv,
                    scenario,
                    observer,
                    scenario.observer == "ideal",
                    settings.embedding.quadrature_nodes,
                    settings.velocity,
                    sampling=sampling,
                )
                frame, info, wall = best_run(loop, settings.simulation, spec, args.repeats)
                _, _, compiled_wall = best_run(compile_loop(loop), settings.simulation, spec, args.repeats)
                c_step = c_step_microseconds(loop, frame, spec, args.calls)
                horizon = info["simulated_seconds"]
                print(
                    f"{name:8s} {scenario_name:12s} {kind:12s} {1000 * sampling.Ts:6.1f} {wall:9.2f} "
                    f"{horizon / wall:7.1f} {compiled_wall:11.3f} {horizon / compiled_wall:7.1f} {c_step:10.2f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
