# Beyond the paper: the example systems of config/examples (several inputs and outputs,
# several scheduling variables) through the same stages, with their own tables
# (examples_gamma, examples_metrics, examples_scheduling, examples_embedding) and figures:
# `snakemake --cores 2 examples`. Not part of the default target.
import os


rule run_figure:
    input:
        lambda wildcards: [f"{RESULTS}/simulation/{wildcards.system}/{wildcards.scenario}/{kind}.csv" for kind in KINDS],
        code=code("figures.run_figure_stage"),
    output:
        **figure_files("runs/{system}/{scenario}", "run_figure", "Example runs"),
    log:
        f"{RESULTS}/logs/figures/runs/{{system}}/{{scenario}}.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(output.pdf)))),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind run --system {wildcards.system} --scenarios {wildcards.scenario} '
        "--results {params.results} --options '{params.options}' --output {output.pdf} "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule examples:
    input:
        embedding_artifacts(EXAMPLES),
        tables("examples_sampled_metrics") if SAMPLED_EXAMPLES else [],
        [tables(f"examples_{name}") for name in ("embedding", "gamma", "metrics", "scheduling")],
        all_figures(EXAMPLE_FIGURES),
        run_figures(EXAMPLES),
