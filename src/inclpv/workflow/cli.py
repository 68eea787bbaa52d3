"""Command line of the pipeline stages: ``python -m inclpv STAGE ...`` (see ``--help``).

Errors in the config, an embedding that does not hold, or a bad artifact end the process
with one readable message and exit code 1, never a traceback. Inside a local Snakemake run
the stage runs in a child of the run's job server (:mod:`inclpv.workflow.jobserver`), with this
process' streams, directory and environment; elsewhere in this process.
"""

from __future__ import annotations

import argparse
import os
import sys

from .reproducibility import pin_kernels

pin_kernels()  # before numpy is loaded: the x86-64 baseline kernels (inclpv.workflow.reproducibility)

from ..names import CONTROLLER_KINDS  # noqa: E402


def main(argv=None, *, process: str = "own process") -> int:
    parser = argparse.ArgumentParser(prog="python -m inclpv", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--config",
        default=os.environ.get("INCLPV_CONFIG", "config/config.yaml"),
        help="global config file (default: $INCLPV_CONFIG, set by the workflow for config "
        "overlays, else config/config.yaml)",
    )
    parser.add_argument(
        "--resources",
        metavar="TSV",
        help="after the stage: write its wall time, the process' CPU time and peak memory "
        "here (the workflow's results/benchmarks/ records)",
    )
    sub = parser.add_subparsers(dest="stage", required=True)

    p = sub.add_parser("check-config", help="validate config.yaml and every system file")

    p = sub.add_parser(
        "embedding",
        help="LPV embedding + generalized plant of one system and kind; "
        "--explain: how its scheduling maps are (or would be) derived",
    )
    p.add_argument("--system", required=True, help="a system of the config, or (with --explain) a system file")
    p.add_argument("--kind", choices=("standard", "incremental"), help="required without --explain")
    p.add_argument("--output", help="the artifact (required without --explain)")
    p.add_argument(
        "--explain",
        action="store_true",
        help="print the derivation of psi and P from the dynamics (the Jacobian or the primal "
        "factorisation, the variables, their ranges and how they were bounded) and exit",
    )

    p = sub.add_parser("scheduling-reduction", help="gamma against the number of scheduling variables kept")
    p.add_argument("--output", required=True)

    p = sub.add_parser("pole-regions", help="the price of the designs that fit the sampling time (pole regions)")
    p.add_argument("--output", required=True)

    p = sub.add_parser("sampled-design", help="the continuous and the sampled design in the experiment twin")
    p.add_argument("--output", required=True)

    p = sub.add_parser("sampling-point", help="one point of the sampling-time study (one system, one Ts)")
    p.add_argument("--system", required=True)
    p.add_argument("--ts", required=True, type=float, help="the sampling time, s")
    p.add_argument("--results", required=True, help="the results directory with the syntheses")
    p.add_argument("--output", required=True)

    p = sub.add_parser("design-point", help="one point of the design comparison (one system, one Ts)")
    p.add_argument("--system", required=True)
    p.add_argument("--ts", required=True, type=float, help="the sampling time, s")
    p.add_argument("--measurement", required=True, choices=("ideal", "twin"))
    p.add_argument("--output", required=True)

    p = sub.add_parser("design-comparison-table", help="the design comparison's table and summary")
    p.add_argument("--output", required=True)
    p.add_argument("--summary", required=True)
    p.add_argument("inputs", nargs="+")

    p = sub.add_parser("sampling-study-table", help="the sampling-time study's table and summary")
    p.add_argument("--output", required=True)
    p.add_argument("--summary", required=True)
    p.add_argument("inputs", nargs="+")

    p = sub.add_parser("controller-code", help="the C99 code of one sampled controller (inclpv.export_c)")
    p.add_argument("--system", required=True)
    p.add_argument("--kind", required=True, choices=CONTROLLER_KINDS)
    p.add_argument("--synthesis", required=True)
    p.add_argument("--observer")
    p.add_argument("--output", required=True, help="the source file, NAME.c (the header goes beside it)")

    p = sub.add_parser("derived-scheduling", help="derived against hand-written scheduling maps: psi, P, gamma")
    p.add_argument("--output", required=True)

    p = sub.add_parser("embedding-table", help="summary table of embedding artifacts")
    p.add_argument("--output", required=True)
    p.add_argument("inputs", nargs="+")

    p = sub.add_parser("synthesis", help="LPV controller synthesis on one generalized plant")
    p.add_argument("--embedding", required=True)
    p.add_argument("--output", required=True)

    p = sub.add_parser("certificate", help="independent certificates of one controller")
    p.add_argument("--synthesis", required=True)
    p.add_argument("--output", required=True)

    p = sub.add_parser("observer", help="disturbance observer (Theorem 9) of one system")
    p.add_argument("--system", required=True)
    p.add_argument("--output", required=True)

    p = sub.add_parser("design", help="one system's embeddings, syntheses, certificates and observer (one job)")
    p.add_argument("--system", required=True)
    p.add_argument("--results", required=True, help="the results directory the artifacts are written under")

    p = sub.add_parser("simulations", help="every scenario of one system with the given controller kinds (one job)")
    p.add_argument("--system", required=True)
    p.add_argument("--kinds", nargs="+", required=True, choices=CONTROLLER_KINDS)
    p.add_argument("--results", required=True, help="the results directory with the syntheses; runs go under it")
    p.add_argument(
        "--sampled",
        action="store_true",
        help="the sampled-data runs of the system file's sampling (under RESULTS/sampled/simulation)",
    )

    p = sub.add_parser("gamma-table", help="the gain table")
    p.add_argument("--output", required=True)
    p.add_argument("--synthesis", nargs="+", required=True)
    p.add_argument("--certificate", nargs="+", required=True)

    p = sub.add_parser("simulation", help="one closed-loop run of a scenario")
    p.add_argument("--system", required=True)
    p.add_argument("--scenario", required=True)
    p.add_argument("--kind", required=True, choices=CONTROLLER_KINDS)
    p.add_argument("--synthesis", required=True)
    p.add_argument("--observer")
    p.add_argument("--output", required=True)

    p = sub.add_parser("velocity-variants", help="the velocity controller's variants (rate terms, anti-windup)")
    p.add_argument("--output", required=True)
    p.add_argument("syntheses", nargs="+", help="incremental synthesis artifacts")

    p = sub.add_parser("metrics", help="the metrics and scheduling tables of simulation runs")
    p.add_argument("--output", required=True)
    p.add_argument("--scheduling", required=True, help="the scheduling-range table (CSV)")
    p.add_argument("inputs", nargs="+")

    p = sub.add_parser("incremental-gain", help="empirical incremental gain of one closed loop")
    p.add_argument("--system", required=True)
    p.add_argument("--kind", required=True, choices=CONTROLLER_KINDS)
    p.add_argument("--synthesis", required=True)
    p.add_argument("--certificate", required=True)
    p.add_argument("--output", required=True)

    p = sub.add_parser("incremental-gain-table", help="the incremental-gain table")
    p.add_argument("--output", required=True)
    p.add_argument("inputs", nargs="+")

    p = sub.add_parser("sweep", help="one chunk of the disturbance/reference sweep")
    p.add_argument("--system", required=True)
    p.add_argument("--kind", required=True, choices=CONTROLLER_KINDS)
    p.add_argument("--chunk", required=True, type=int)
    p.add_argument("--synthesis", required=True)
    p.add_argument("--observer")
    p.add_argument("--output", required=True)

    p = sub.add_parser("sweep-table", help="the sweep table and its failure onsets")
    p.add_argument("--output", required=True)
    p.add_argument("--summary", required=True)
    p.add_argument("inputs", nargs="+")

    p = sub.add_parser("figure", help="one figure from the artifacts (never recomputes a stage)")
    p.add_argument(
        "--kind",
        required=True,
        choices=(
            "paper",
            "run",
            "scheduling",
            "frozen-gain",
            "incremental-gain",
            "sweep",
            "velocity",
            "sampling-study",
            "sampled-design",
            "design-comparison",
        ),
    )
    p.add_argument("--name", help="paper figure name, e.g. duffing_disturbed")
    p.add_argument("--system")
    p.add_argument("--scenarios", nargs="*", default=())
    p.add_argument("--results", default="results")
    p.add_argument("--options", default="{}", help="plotting options as JSON (config.yaml figures:)")
    p.add_argument("--output", required=True, help="the PDF to write; the PNG is written beside it")

    p = sub.add_parser("notebook", help="execute a notebook on the results: NAME.ipynb and NAME.html")
    p.add_argument("--source", required=True, help="a jupytext notebook of notebooks/")
    p.add_argument("--output", required=True, help="the executed .ipynb (the .html is written beside it)")

    p = sub.add_parser("table-one", help="Table I of the paper (disk parameters) from a system file")
    p.add_argument("--system-file", required=True)
    p.add_argument("--output", required=True)

    p = sub.add_parser("replication", help="the replication summary results/replication.md")
    p.add_argument("--gamma", required=True)
    p.add_argument("--metrics", required=True)
    p.add_argument("--scheduling", required=True)
    p.add_argument("--velocity-metrics", help="the velocity target's metrics table, when it exists")
    p.add_argument("--sampled-metrics", help="the experiment twin's metrics table (sampled-data runs)")
    p.add_argument("--sampled-scheduling", help="the experiment twin's scheduling table")
    p.add_argument("--output", required=True)
    p.add_argument("figures", nargs="*")

    args = parser.parse_args(argv)
    import time

    from ..errors import InclpvError

    started = time.perf_counter()
    try:
        code = _run(args)
    except InclpvError as err:
        print(f"inclpv {args.stage}: error: {err}", file=sys.stderr)
        return 1
    if args.resources:
        _write_resources(args.resources, time.perf_counter() - started, process)
    return code


def _write_resources(path: str, seconds: float, process: str) -> None:
    """The job's record: the stage's wall time, its process' CPU time (user + system) and peak
    resident memory, and where it ran: its own process (whose CPU time includes Python's
    start-up and imports) or a child of the job server (whose imports the server paid)."""
    import resource
    from pathlib import Path

    from .artifacts import atomic_write

    usage = resource.getrusage(resource.RUSAGE_SELF)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(
        Path(path),
        (
            f"s\tcpu_time\tmax_rss\tprocess\n{seconds:.2f}\t{usage.ru_utime + usage.ru_stime:.2f}\t"
            f"{usage.ru_maxrss / 1024:.2f}\t{process}\n"
        ).encode(),
    )


def _run(args) -> int:
    if args.stage == "figure":  # light path: no sympy, no solver
        import json
        from pathlib import Path

        from . import figures

        options = json.loads(args.options)
        args.output = Path(args.output).with_suffix("")
        if args.kind == "paper":
            figures.paper_figure_stage(args.results, args.name, options, args.output)
        elif args.kind == "run":
            figures.run_figure_stage(args.results, args.system, args.scenarios[0], options, args.output)
        elif args.kind == "scheduling":
            figures.scheduling_figure_stage(args.results, args.system, list(args.scenarios), options, args.output)
        elif args.kind == "incremental-gain":
            figures.incremental_gain_figure_stage(args.results, options, args.output)
        elif args.kind == "sweep":
            figures.sweep_figure_stage(args.results, options, args.output)
        elif args.kind == "sampling-study":
            figures.sampling_study_figure_stage(args.results, options, args.output)
        elif args.kind == "sampled-design":
            figures.sampled_design_figure_stage(args.results, options, args.output)
        elif args.kind == "design-comparison":
            figures.design_comparison_figure_stage(args.results, options, args.output)
        elif args.kind == "velocity":
            figures.velocity_figure_stage(args.results, args.system, list(args.scenarios), options, args.output)
        else:
            figures.frozen_gain_figure_stage(args.results, args.system, options, args.output)
        return 0
    if args.stage == "notebook":  # no stage imports: the kernel imports what the notebook needs
        from .notebooks import execute_notebook

        execute_notebook(args.source, args.output)
        return 0
    if args.stage in ("table-one", "replication"):
        from . import report

        if args.stage == "table-one":
            report.table_one_stage(args.system_file, args.output)
        else:
            report.replication_stage(
                args.gamma,
                args.metrics,
                args.scheduling,
                args.figures,
                args.output,
                args.velocity_metrics,
                args.sampled_metrics,
                args.sampled_scheduling,
            )
        return 0
    from . import stages

    if args.stage == "check-config":
        from .config import load_global_config, load_systems

        settings = load_global_config(args.config)
        names = list(load_systems(settings.systems_dir))
        print(f"config OK: {args.config} and systems {', '.join(names)}")
    elif args.stage == "embedding" and args.explain:
        print(
            stages.explain_embedding(
                args.config, args.system, (args.kind,) if args.kind else ("incremental", "standard")
            )
        )
    elif args.stage == "embedding":
        if args.kind is None or args.output is None:
            raise stages.ConfigError("embedding: give --kind and --output (or --explain)")
        stages.embedding_stage(args.config, args.system, args.kind, args.output)
    elif args.stage == "scheduling-reduction":
        stages.scheduling_reduction_stage(args.config, args.output)
    elif args.stage == "pole-regions":
        stages.pole_regions_stage(args.config, args.output)
    elif args.stage == "sampled-design":
        stages.sampled_design_stage(args.config, args.output)
    elif args.stage == "sampling-point":
        stages.sampling_point_stage(args.config, args.system, args.ts, args.results, args.output)
    elif args.stage == "sampling-study-table":
        stages.sampling_study_table_stage(args.inputs, args.output, args.summary)
    elif args.stage == "design-point":
        stages.design_comparison_point_stage(args.config, args.system, args.ts, args.measurement, args.output)
    elif args.stage == "design-comparison-table":
        stages.design_comparison_table_stage(args.inputs, args.output, args.summary)
    elif args.stage == "controller-code":
        stages.controller_code_stage(args.config, args.system, args.kind, args.synthesis, args.output, args.observer)
    elif args.stage == "derived-scheduling":
        stages.derived_scheduling_stage(args.config, args.output)
    elif args.stage == "embedding-table":
        stages.embedding_table_stage(args.inputs, args.output)
    elif args.stage == "synthesis":
        stages.synthesis_stage(args.config, args.embedding, args.output)
    elif args.stage == "certificate":
        stages.certificate_stage(args.config, args.synthesis, args.output)
    elif args.stage == "design":
        stages.design_stage(args.config, args.system, args.results)
    elif args.stage == "simulations":
        stages.simulations_stage(args.config, args.system, args.kinds, args.results, args.sampled)
    elif args.stage == "observer":
        stages.observer_stage(args.config, args.system, args.output)
    elif args.stage == "simulation":
        stages.simulation_stage(
            args.config, args.system, args.scenario, args.kind, args.synthesis, args.output, args.observer
        )
    elif args.stage == "velocity-variants":
        stages.velocity_variants_stage(args.config, args.syntheses, args.output)
    elif args.stage == "metrics":
        stages.metrics_stage(args.config, args.inputs, args.output, args.scheduling)
    elif args.stage == "incremental-gain":
        stages.incremental_gain_stage(
            args.config, args.system, args.kind, args.synthesis, args.certificate, args.output
        )
    elif args.stage == "incremental-gain-table":
        stages.incremental_gain_table_stage(args.inputs, args.output)
    elif args.stage == "sweep":
        stages.sweep_stage(args.config, args.system, args.kind, args.chunk, args.synthesis, args.output, args.observer)
    elif args.stage == "sweep-table":
        stages.sweep_table_stage(args.config, args.inputs, args.output, args.summary)
    elif args.stage == "gamma-table":
        stages.gamma_table_stage(args.config, args.synthesis, args.certificate, args.output)
    return 0
