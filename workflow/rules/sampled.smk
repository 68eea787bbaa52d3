# The experiment twin: the paper's systems whose file declares a `sampling` (the disk, at the
# 5 ms of the paper's experiment) with their controllers on a computer (inclpv.control.sampled):
# sampled, quantized, noisy measurements, the three controllers in discrete time, the input
# held. Everything carries `sampled` in its path: results/sampled/simulation/...,
# results/sampled/figures/runs/..., results/tables/sampled_metrics.csv (simulation.smk), and
# the claims on these runs in results/replication.md. Part of `rule all`;
# `snakemake --cores 2 sampled` builds only them. `snakemake --cores 2 code`: the controllers
# as C99 for a target (inclpv.export_c), results/code/{system}/{system}_{kind}.c and .h.
import os

# one job per run (system, scenario, controller kind): the runs are independent, and each is
# long enough (the sampled loop steps every sample) that start-up is a small share of it


rule sampled_simulation:
    input:
        unpack(controller_inputs),
        config=system_config,
        code=code("stages.simulation_stage"),
    output:
        data=f"{RESULTS}/sampled/simulation/{{system}}/{{scenario}}/{{kind}}.csv",
        meta=f"{RESULTS}/sampled/simulation/{{system}}/{{scenario}}/{{kind}}.meta.json",
    log:
        run=f"{RESULTS}/logs/sampled_simulation/{{system}}/{{scenario}}/{{kind}}.log",
        resources=f"{RESULTS}/benchmarks/sampled_simulation/{{system}}/{{scenario}}/{{kind}}.tsv",
    wildcard_constraints:
        system="|".join(SAMPLED_KINDS),
        kind="|".join(CONTROLLER_KINDS),
    params:
        py=PY,
        observer=lambda wildcards, input: f"--observer {input.observer}" if wildcards.kind == "incremental" else "",
        settings=settings("simulation", "embedding", "velocity", "analysis"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} simulation --system {wildcards.system} '
        "--scenario {wildcards.scenario} --kind {wildcards.kind} --synthesis {input.synthesis} {params.observer} "
        "--sampled --output {output.data} > {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule sampled_run_figure:
    input:
        lambda wildcards: [
            f"{RESULTS}/sampled/simulation/{wildcards.system}/{wildcards.scenario}/{kind}.csv" for kind in KINDS
        ],
        code=code("figures.run_figure_stage"),
    output:
        png=report(
            f"{RESULTS}/sampled/figures/runs/{{system}}/{{scenario}}.png",
            caption="../report/run_figure.rst",
            category="Experiment twin",
        ),
        pdf=f"{RESULTS}/sampled/figures/runs/{{system}}/{{scenario}}.pdf",
    log:
        f"{RESULTS}/logs/figures/sampled/{{system}}/{{scenario}}.log",
    params:
        py=PY,
        results=lambda wildcards, output: f"{results_root(wildcards, output)}/sampled",
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind run --system {wildcards.system} --scenarios {wildcards.scenario} '
        "--results {params.results} --options '{params.options}' --output {output.pdf} "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule controller_code:
    input:
        unpack(controller_inputs),
        config=system_config,
        code=code("stages.controller_code_stage"),
    output:
        source=f"{RESULTS}/code/{{system}}/{{system}}_{{kind}}.c",
        header=f"{RESULTS}/code/{{system}}/{{system}}_{{kind}}.h",
    log:
        f"{RESULTS}/logs/code/{{system}}/{{kind}}.log",
    wildcard_constraints:
        kind="|".join(CONTROLLER_KINDS),
    params:
        py=PY,
        observer=lambda wildcards, input: f"--observer {input.observer}" if wildcards.kind == "incremental" else "",
        settings=settings("embedding", "velocity"),
    shell:
        '"{params.py}" -m inclpv controller-code --system {wildcards.system} --kind {wildcards.kind} '
        "--synthesis {input.synthesis} {params.observer} --output {output.source} > {log} 2>&1 || "
        "{{ cat {log} >&2; exit 1; }}"


rule code:
    input:
        [
            f"{RESULTS}/code/{system}/{system}_{kind}.{ext}"
            for system in SAMPLED
            for kind in CONTROLLER_KINDS
            for ext in "ch"
        ],


rule sampled:
    input:
        runs(SAMPLED, CONTROLLER_KINDS, sampled=True),
        tables("sampled_metrics"),
        sampled_run_figures(),
