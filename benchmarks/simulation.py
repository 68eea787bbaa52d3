"""Benchmark of the simulation stage (prints figures; not a test).

Runs every scenario of every system with both controllers, in this process, and prints
the time the loop's vector field took to generate (:mod:`inclpv.loop.generated`, once per loop,
before the run), the run's wall time (integration and logged signals), the number of
right-hand-side evaluations and the simulated seconds per wall second of each run, and
the total. Needs the synthesis artifacts (snakemake first).

    python benchmarks/simulation.py [--method BDF]
"""

from __future__ import annotations

import argparse
import warnings
from dataclasses import replace
from pathlib import Path

from inclpv.workflow.reproducibility import pin_kernels

pin_kernels()  # the pipeline's kernels, set before numpy is loaded

import sksundae  # noqa: F401,E402 - imported before the clock, as the job server does before it forks

from inclpv.loop.simulation import build_closed_loop, simulate  # noqa: E402
from inclpv.workflow.artifacts import read_artifact  # noqa: E402
from inclpv.workflow.config import KINDS, load_global_config, load_systems  # noqa: E402
from inclpv.workflow.stages import load_controller  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", help="override simulation.method of config.yaml")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    settings = load_global_config(ROOT / "config" / "config.yaml")
    sim = replace(settings.simulation, method=args.method) if args.method else settings.simulation
    results = ROOT / "results"
    print(f"{'system':10s} {'scenario':12s} {'kind':12s} {'code s':>7s} {'wall s':>7s} {'nfev':>7s} {'sim s / s':>10s}")
    total_wall = total_sim = total_generated = 0.0
    for name, spec in load_systems(settings.systems_dir).items():
        observer = read_artifact(results / "synthesis" / name / "observer.npz").data["L"]
        for scenario_name, scenario in spec.scenarios.items():
            for kind in KINDS:
                lpv, _, _ = load_controller(results / "synthesis" / name / f"{kind}.npz")
                loop = build_closed_loop(
                    spec,
                    kind,
                    lpv,
                    scenario,
                    observer,
                    scenario.observer == "ideal",
                    settings.embedding.quadrature_nodes,
                )
                _, info = simulate(loop, sim, spec)
                wall = info["wall_seconds"]
                total_wall += wall
                total_generated += info["generated_seconds"]
                total_sim += scenario.horizon
                print(
                    f"{name:10s} {scenario_name:12s} {kind:12s} {info['generated_seconds']:7.2f} {wall:7.2f} "
                    f"{info['nfev']:7d} {scenario.horizon / wall:10.1f}"
                )
    print(
        f"\nwhole stage ({sim.method}): {total_wall:.1f} s wall for {total_sim:.0f} simulated s "
        f"({total_sim / total_wall:.1f} simulated s per s), one process; the loops' generated code "
        f"{total_generated:.1f} s before (code s)"
    )


if __name__ == "__main__":
    main()
