# Beyond the paper: the scenario's input disturbance and reference scaled over a grid
# (inclpv.studies.sweep), in chunks of `sweep.points_per_job` points, one job each (one SLURM job
# with `--profile workflow/profiles/slurm`). Not part of `rule all`: `snakemake --cores 2 sweep`.


rule sweep_chunk:
    input:
        unpack(controller_inputs),  # the controller, and the observer for the incremental one
        config=system_config,
        code=code("stages.sweep_stage"),
    output:
        data=f"{RESULTS}/sweep/{{system}}/{{kind}}/{{chunk}}.csv",
        meta=f"{RESULTS}/sweep/{{system}}/{{kind}}/{{chunk}}.meta.json",
    log:
        run=f"{RESULTS}/logs/sweep/{{system}}/{{kind}}/{{chunk}}.log",
        resources=f"{RESULTS}/benchmarks/sweep/{{system}}/{{kind}}/{{chunk}}.tsv",
    wildcard_constraints:
        chunk=r"\d+",
        kind="|".join(CONTROLLER_KINDS),
    params:
        py=PY,
        observer=lambda wildcards, input: f"--observer {input.observer}" if wildcards.kind == "incremental" else "",
        settings=kind_settings("sweep", "simulation", "metrics", "embedding"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} sweep --system {wildcards.system} --kind {wildcards.kind} '
        "--chunk {wildcards.chunk} --synthesis {input.synthesis} {params.observer} --output {output.data} "
        "> {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule sweep_table:
    input:
        chunks=sweep_chunks(),
        code=code("stages.sweep_table_stage"),
    output:
        **table_outputs("sweep"),
        summary=f"{RESULTS}/tables/sweep_summary.csv",
        summary_md=f"{RESULTS}/tables/sweep_summary.md",
        summary_tex=f"{RESULTS}/tables/sweep_summary.tex",
        summary_meta=f"{RESULTS}/tables/sweep_summary.meta.json",
    log:
        f"{RESULTS}/logs/tables/sweep.log",
    params:
        py=PY,
        settings=settings("metrics"),
    shell:
        '"{params.py}" -m inclpv sweep-table --output {output.csv} --summary {output.summary} {input.chunks} '
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule sweep_figure:
    input:
        f"{RESULTS}/tables/sweep.csv",
        code=code("figures.sweep_figure_stage"),
    output:
        **figure_files("sweep", "sweep", "Beyond the paper"),
    log:
        f"{RESULTS}/logs/figures/sweep.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind sweep --results {params.results} '
        "--options '{params.options}' --output {output.pdf} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule sweep:
    input:
        tables("sweep"),
        f"{RESULTS}/tables/sweep_summary.csv",
        f"{RESULTS}/figures/sweep.pdf",
        f"{RESULTS}/figures/sweep.png",
