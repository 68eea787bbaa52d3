# Stages 3-4: the controllers realized for the nonlinear plant (Section IV-E, Corollary 1)
# in closed loop, every scenario of the paper, and the metrics the claims are checked by.


rule simulation:
    input:
        unpack(simulation_inputs),
        config=system_config,
        code=code("stages.simulation_stage"),
    output:
        data=f"{RESULTS}/simulation/{{system}}/{{scenario}}/{{kind}}.csv",
        meta=f"{RESULTS}/simulation/{{system}}/{{scenario}}/{{kind}}.meta.json",
    wildcard_constraints:
        kind="|".join((*KINDS, VELOCITY)),
    log:
        f"{RESULTS}/logs/simulation/{{system}}/{{scenario}}/{{kind}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulation/{{system}}/{{scenario}}/{{kind}}.tsv"
    params:
        py=PY,
        observer=lambda wildcards, input: f"--observer {input.observer}" if wildcards.kind == "incremental" else "",
        settings=kind_settings("simulation", "embedding"),
    shell:
        '"{params.py}" -m inclpv simulation --system {wildcards.system} --scenario {wildcards.scenario} '
        "--kind {wildcards.kind} --synthesis {input.synthesis} {params.observer} --output {output.data} "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


# the metrics and scheduling tables of the paper's runs (metrics, scheduling), of the
# examples' runs (examples_metrics, examples_scheduling) and of the velocity target's
# (velocity_metrics, velocity_scheduling: the paper's systems with all three controllers)
for _prefix, (_systems, _kinds) in METRICS_RUNS.items():

    rule:
        name:
            f"{_prefix}metrics"
        input:
            runs(_systems, _kinds),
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
            runs=runs(_systems, _kinds),
            settings=settings("metrics"),
        shell:
            '"{params.py}" -m inclpv metrics --output {output.csv} --scheduling {output.scheduling} {params.runs} '
            "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"
