# Beyond the paper: the designs that fit a sampling time, compared. At each Ts of the
# sampling-time study (config `sampling_study`), for each of its systems with a `sampled_design`
# block: the continuous design discretized by each method, the pole-region design and the
# discrete-time design (inclpv.synthesize_discrete), in every scenario with the state measured
# exactly, and at the system's own sampling time with its sampling block's quantization and
# noise (the experiment twin). One job per system, measurement and Ts; the table and a figure.
# `snakemake --cores 2 design_comparison`; not part of `rule all`.
import os


rule design_point:
    input:
        config=system_config,
        code=code("stages.design_comparison_point_stage"),
    output:
        data=f"{RESULTS}/design_comparison/{{system}}/{{measurement}}_{{us}}us.csv",
        meta=f"{RESULTS}/design_comparison/{{system}}/{{measurement}}_{{us}}us.meta.json",
    log:
        run=f"{RESULTS}/logs/design_comparison/{{system}}/{{measurement}}_{{us}}us.log",
        resources=f"{RESULTS}/benchmarks/design_comparison/{{system}}/{{measurement}}_{{us}}us.tsv",
    wildcard_constraints:
        us=r"\d+",
        measurement="ideal|twin",
    params:
        py=PY,
        ts=lambda wildcards: int(wildcards.us) * 1e-6,
        settings=settings("synthesis", "simulation", "metrics", "embedding"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} design-point --system {wildcards.system} '
        "--ts {params.ts} --measurement {wildcards.measurement} --output {output.data} > {log.run} 2>&1 || "
        "{{ cat {log.run} >&2; exit 1; }}"


rule design_comparison_table:
    input:
        points=lambda wildcards: design_points(),
        code=code("stages.design_comparison_table_stage"),
    output:
        **table_outputs("design_comparison"),
        summary=f"{RESULTS}/tables/design_comparison_summary.csv",
        summary_renderings=multiext(f"{RESULTS}/tables/design_comparison_summary", ".md", ".tex", ".meta.json"),
    log:
        f"{RESULTS}/logs/tables/design_comparison.log",
    params:
        py=PY,
    shell:
        '"{params.py}" -m inclpv design-comparison-table --output {output.csv} --summary {output.summary} '
        "{input.points} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule design_comparison_figure:
    input:
        f"{RESULTS}/tables/design_comparison.csv",
        code=code("figures.design_comparison_figure_stage"),
    output:
        **figure_files("design_comparison", "design_comparison", "Beyond the paper"),
    log:
        f"{RESULTS}/logs/figures/design_comparison.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind design-comparison --results {params.results} '
        "--options '{params.options}' --output {output.pdf} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule design_comparison:
    input:
        tables("design_comparison"),
        f"{RESULTS}/tables/design_comparison_summary.csv",
        all_figures(["design_comparison"]),
