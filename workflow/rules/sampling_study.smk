# Beyond the paper: the sampling-time study (config `sampling_study`): each system's scenarios
# with the three controllers sampled at each Ts (inclpv.control.sampled), the claims of Section V on
# them, and the frozen discrete closed loop's gain against gamma. One job per system and Ts
# (one SLURM job each with `--profile workflow/profiles/slurm`); the table, its summary (per
# system and controller, the largest Ts at which every claim still holds) and a figure.
# `snakemake --cores 2 sampling_study`; not part of `rule all`.
import os


rule sampling_point:
    input:
        unpack(lambda wildcards: simulation_inputs(wildcards.system, CONTROLLER_KINDS)),
        config=system_config,
        code=code("stages.sampling_point_stage"),
    output:
        data=f"{RESULTS}/sampling_study/{{system}}/{{us}}us.csv",
        meta=f"{RESULTS}/sampling_study/{{system}}/{{us}}us.meta.json",
    log:
        run=f"{RESULTS}/logs/sampling_study/{{system}}/{{us}}us.log",
        resources=f"{RESULTS}/benchmarks/sampling_study/{{system}}/{{us}}us.tsv",
    wildcard_constraints:
        us=r"\d+",
    params:
        py=PY,
        ts=lambda wildcards: int(wildcards.us) * 1e-6,
        results=results_root,
        settings=settings("sampling_study", "simulation", "metrics", "embedding", "velocity"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} sampling-point --system {wildcards.system} '
        "--ts {params.ts} --results {params.results} --output {output.data} > {log.run} 2>&1 || "
        "{{ cat {log.run} >&2; exit 1; }}"


rule sampling_study_table:
    input:
        points=lambda wildcards: sampling_points(),  # checked when the study is asked for, not at every parse
        code=code("stages.sampling_study_table_stage"),
    output:
        **table_outputs("sampling_study"),
        summary=f"{RESULTS}/tables/sampling_study_summary.csv",
        summary_renderings=multiext(f"{RESULTS}/tables/sampling_study_summary", ".md", ".tex", ".meta.json"),
    log:
        f"{RESULTS}/logs/tables/sampling_study.log",
    params:
        py=PY,
    shell:
        '"{params.py}" -m inclpv sampling-study-table --output {output.csv} --summary {output.summary} '
        "{input.points} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule sampling_study_figure:
    input:
        f"{RESULTS}/tables/sampling_study.csv",
        code=code("figures.sampling_study_figure_stage"),
    output:
        **figure_files("sampling_study", "sweep", "Beyond the paper"),
    log:
        f"{RESULTS}/logs/figures/sampling_study.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind sampling-study --results {params.results} '
        "--options '{params.options}' --output {output.pdf} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule sampling_study:
    input:
        tables("sampling_study"),
        f"{RESULTS}/tables/sampling_study_summary.csv",
        all_figures(["sampling_study"]),
