# Stage 5: the paper's figures and ours, from the artifacts only (plotting rules never
# recompute a stage), Table I, the replication summary, and a named target for each
# figure: `snakemake --cores 2 duffing_disturbed`.
import os


rule paper_figure:
    input:
        paper_figure_inputs,
        code=code("figures.paper_figure_stage"),
    output:
        **figure_files("{name}", "paper_figure", "Paper figures"),
    log:
        f"{RESULTS}/logs/figures/{{name}}.log",
    wildcard_constraints:
        name="|".join(PRESENT_PAPER_FIGURES) or "^$",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind paper --name {wildcards.name} --results {params.results} '
        "--options '{params.options}' --output {output.pdf} > {log} 2>&1 "
        "|| {{ cat {log} >&2; exit 1; }}"


rule scheduling_figure:
    input:
        lambda wildcards: [
            f"{RESULTS}/simulation/{wildcards.system}/{scenario}/{kind}.csv"
            for scenario in ALL_SPECS[wildcards.system].scenarios
            for kind in KINDS
        ],
        code=code("figures.scheduling_figure_stage"),
    output:
        **figure_files("{system}_scheduling", "scheduling", "Scheduling trajectories"),
    log:
        f"{RESULTS}/logs/figures/{{system}}_scheduling.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
        scenarios=lambda wildcards: " ".join(ALL_SPECS[wildcards.system].scenarios),
    shell:
        '"{params.py}" -m inclpv figure --kind scheduling --system {wildcards.system} --scenarios {params.scenarios} '
        "--results {params.results} --options '{params.options}' --output {output.pdf} "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule frozen_gain_figure:
    input:
        expand(f"{RESULTS}/certificates/{{{{system}}}}/{{kind}}.npz", kind=KINDS),
        code=code("figures.frozen_gain_figure_stage"),
    output:
        **figure_files("{system}_frozen_gain", "frozen_gain", "Frozen-parameter gains"),
    log:
        f"{RESULTS}/logs/figures/{{system}}_frozen_gain.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind frozen-gain --system {wildcards.system} --results {params.results} '
        "--options '{params.options}' --output {output.pdf} "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


# one named target per figure: `snakemake --cores 2 duffing_disturbed`
for _name in FIGURES + EXAMPLE_FIGURES:

    rule:
        name:
            _name
        input:
            f"{RESULTS}/figures/{_name}.pdf",
            f"{RESULTS}/figures/{_name}.png",


rule table_one:
    input:
        system=f"{SYSTEMS_DIR}/disk.yaml",
        code=code("report.table_one_stage"),
    output:
        csv=report(f"{RESULTS}/tables/table1_disk_parameters.csv", caption="../report/table.rst", category="Tables"),
        md=f"{RESULTS}/tables/table1_disk_parameters.md",
        tex=f"{RESULTS}/tables/table1_disk_parameters.tex",
        meta=f"{RESULTS}/tables/table1_disk_parameters.meta.json",
    log:
        f"{RESULTS}/logs/tables/table1.log",
    params:
        py=PY,
    shell:
        '"{params.py}" -m inclpv table-one --system-file {input.system} --output {output.csv} > {log} 2>&1 '
        "|| {{ cat {log} >&2; exit 1; }}"


rule replication:
    input:
        gamma=f"{RESULTS}/tables/gamma.csv",
        metrics=f"{RESULTS}/tables/metrics.csv",
        scheduling=f"{RESULTS}/tables/scheduling.csv",
        figures=[f for f in all_figures() + own_run_figures() if f.endswith(".png")],
        # the velocity target's table, when a run of `snakemake velocity` left one
        velocity=lambda wildcards: [VELOCITY_METRICS] if os.path.exists(VELOCITY_METRICS) else [],
        # the experiment twin's claims, on the sampled runs (workflow/rules/sampled.smk)
        sampled=[f"{RESULTS}/tables/sampled_metrics.csv", f"{RESULTS}/tables/sampled_scheduling.csv"] if SAMPLED else [],
        code=code("report.replication_stage"),
    output:
        report(f"{RESULTS}/replication.md", caption="../report/table.rst", category="Summary"),
    log:
        f"{RESULTS}/logs/replication.log",
    params:
        py=PY,
        velocity=lambda wildcards, input: f"--velocity-metrics {input.velocity}" if input.velocity else "",
        sampled=lambda wildcards, input: (
            f"--sampled-metrics {input.sampled[0]} --sampled-scheduling {input.sampled[1]}" if input.sampled else ""
        ),
    shell:
        '"{params.py}" -m inclpv replication --gamma {input.gamma} --metrics {input.metrics} --scheduling {input.scheduling} --output {output} '
        "{params.velocity} {params.sampled} {input.figures} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"
