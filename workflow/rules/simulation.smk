# Stages 3-4: the controllers realized for the nonlinear plant (Section IV-E, Corollary 1)
# in closed loop, every scenario of the paper, and the metrics the claims are checked by.


# one job per system and controller family: every scenario with the paper's two controllers
# (simulation_{system}), and with the velocity-form controller (velocity_simulation_{system},
# workflow/rules/velocity.smk's target); one process runs them all (start-up paid once)
for _system in ALL_SPECS:
    for _name, _kinds in (("simulation", KINDS), ("velocity_simulation", (VELOCITY,))):

        rule:
            name:
                f"{_name}_{_system}"
            input:
                **simulation_inputs(_system, _kinds),
                config=str(ALL_SPECS[_system].path),
                code=code("stages.simulations_stage"),
            output:
                [f"{run[:-len('.csv')]}{ext}" for run in runs([_system], _kinds) for ext in (".csv", ".meta.json")],
            log:
                run=f"{RESULTS}/logs/{_name}/{_system}.log",
                resources=f"{RESULTS}/benchmarks/{_name}/{_system}.tsv",
            params:
                py=PY,
                system=_system,
                kinds=" ".join(_kinds),
                results=results_root,
                settings=settings("simulation", "embedding", *(("velocity", "analysis") if VELOCITY in _kinds else ())),
            shell:
                '"{params.py}" -m inclpv --resources {log.resources} simulations --system {params.system} '
                "--kinds {params.kinds} --results {params.results} > {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


# the metrics and scheduling tables of the paper's runs (metrics, scheduling), of the
# examples' runs (examples_metrics, examples_scheduling) and of the velocity target's
# (velocity_metrics, velocity_scheduling: the paper's systems with all three controllers)
for _prefix, (_systems, _kinds, _sampled) in METRICS_RUNS.items():

    rule:
        name:
            f"{_prefix}metrics"
        input:
            runs(_systems, _kinds, _sampled),
            systems=system_files(_systems),
            code=code("stages.metrics_stage"),
        output:
            **table_outputs(f"{_prefix}metrics"),
            scheduling=f"{RESULTS}/tables/{_prefix}scheduling.csv",
            scheduling_renderings=multiext(f"{RESULTS}/tables/{_prefix}scheduling", ".md", ".tex", ".meta.json"),
        log:
            f"{RESULTS}/logs/tables/{_prefix}metrics.log",
        params:
            py=PY,
            runs=runs(_systems, _kinds, _sampled),
            settings=settings("metrics"),
        shell:
            '"{params.py}" -m inclpv metrics --output {output.csv} --scheduling {output.scheduling} {params.runs} '
            "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"
