# Stages 3-4: the controllers realized for the nonlinear plant (Section IV-E, Corollary 1)
# in closed loop, every scenario of the paper, and the metrics the claims are checked by.


rule simulation:
    input:
        unpack(simulation_inputs),
        config=system_config,
        code=code("simulation", "realization", "controller", "systems", "embedding", "plant"),
    output:
        data=f"{RESULTS}/simulation/{{system}}/{{scenario}}/{{kind}}.csv",
        meta=f"{RESULTS}/simulation/{{system}}/{{scenario}}/{{kind}}.meta.json",
    log:
        f"{RESULTS}/logs/simulation/{{system}}/{{scenario}}/{{kind}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulation/{{system}}/{{scenario}}/{{kind}}.tsv"
    params:
        py=PY,
        observer=lambda wildcards, input: f"--observer {input.observer}" if wildcards.kind == "incremental" else "",
        settings=settings("simulation", "embedding"),
    shell:
        '"{params.py}" -m inclpv simulation --system {wildcards.system} --scenario {wildcards.scenario} '
        "--kind {wildcards.kind} --synthesis {input.synthesis} {params.observer} --output {output.data} "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule metrics:
    input:
        runs(),
        systems=expand(f"{SYSTEMS_DIR}/{{system}}.yaml", system=SYSTEMS),
        code=code("metrics"),
    output:
        **table_outputs("metrics"),
        scheduling=f"{RESULTS}/tables/scheduling.csv",
        scheduling_renderings=multiext(f"{RESULTS}/tables/scheduling", ".md", ".tex", ".meta.json"),
    log:
        f"{RESULTS}/logs/tables/metrics.log",
    params:
        py=PY,
        runs=runs(),
        settings=settings("metrics"),
    shell:
        '"{params.py}" -m inclpv metrics --output {output.csv} --scheduling {output.scheduling} {params.runs} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}'
