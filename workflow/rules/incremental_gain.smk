# Beyond the paper: the empirical incremental L2-gain of every closed loop (the standard,
# the incremental and the velocity-form controller) against its gamma
# (inclpv.studies.incremental_gain). Not part of `rule all`: `snakemake --cores 2 incremental_gain`.


rule incremental_gain_pairs:
    input:
        synthesis=lambda wildcards: f"{RESULTS}/synthesis/{wildcards.system}/{designed(wildcards)}.npz",
        certificate=lambda wildcards: f"{RESULTS}/certificates/{wildcards.system}/{designed(wildcards)}.npz",
        config=system_config,
        code=code("stages.incremental_gain_stage"),
    output:
        data=f"{RESULTS}/incremental_gain/{{system}}/{{kind}}.csv",
        meta=f"{RESULTS}/incremental_gain/{{system}}/{{kind}}.meta.json",
    log:
        run=f"{RESULTS}/logs/incremental_gain/{{system}}/{{kind}}.log",
        resources=f"{RESULTS}/benchmarks/incremental_gain/{{system}}/{{kind}}.tsv",
    wildcard_constraints:
        kind="|".join(CONTROLLER_KINDS),
    params:
        py=PY,
        settings=settings("incremental_gain", "embedding", "velocity"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} incremental-gain --system {wildcards.system} '
        "--kind {wildcards.kind} --synthesis {input.synthesis} --certificate {input.certificate} --output {output.data} "
        "> {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule incremental_gain_table:
    input:
        pairs=expand(f"{RESULTS}/incremental_gain/{{system}}/{{kind}}.csv", system=GAIN_SYSTEMS, kind=CONTROLLER_KINDS),
        code=code("stages.incremental_gain_table_stage"),
    output:
        **table_outputs("incremental_gain"),
    log:
        f"{RESULTS}/logs/tables/incremental_gain.log",
    params:
        py=PY,
    shell:
        '"{params.py}" -m inclpv incremental-gain-table --output {output.csv} {input.pairs} '
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule incremental_gain_figure:
    input:
        f"{RESULTS}/tables/incremental_gain.csv",
        expand(f"{RESULTS}/incremental_gain/{{system}}/{{kind}}.csv", system=GAIN_SYSTEMS, kind=CONTROLLER_KINDS),
        code=code("figures.incremental_gain_figure_stage"),
    output:
        **figure_files("incremental_gain", "incremental_gain", "Beyond the paper"),
    log:
        f"{RESULTS}/logs/figures/incremental_gain.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind incremental-gain --results {params.results} '
        "--options '{params.options}' --output {output.pdf} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule incremental_gain:
    input:
        tables("incremental_gain"),
        f"{RESULTS}/figures/incremental_gain.pdf",
        f"{RESULTS}/figures/incremental_gain.png",
