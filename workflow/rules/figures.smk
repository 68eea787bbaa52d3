# Stage 5: the paper's figures and ours, from the artifacts only (plotting rules never
# recompute a stage), and a named target for each: `snakemake --cores 2 duffing_disturbed`.
import json

from inclpv.figures import PAPER_FIGURES

FIGURE_OPTIONS = json.dumps(config["figures"])


def figure_files(name, caption, category):
    return [report(f"{RESULTS}/figures/{name}.png", caption=f"../report/{caption}.rst", category=category),
            f"{RESULTS}/figures/{name}.pdf"]


def paper_figure_inputs(wildcards):
    figure = PAPER_FIGURES[wildcards.name]
    return [f"{RESULTS}/simulation/{figure.system}/{figure.scenario}/{kind}.csv" for kind in figure.kinds]


rule paper_figure:
    input:
        paper_figure_inputs,
        code="src/inclpv/figures.py",
    output:
        figure_files("{name}", "paper_figure", "Paper figures"),
    wildcard_constraints:
        name="|".join(PAPER_FIGURES),
    log:
        f"{RESULTS}/logs/figures/{{name}}.log",
    params:
        options=FIGURE_OPTIONS,
    shell:
        "\"{PY}\" -m inclpv figure --kind paper --name {wildcards.name} --results {RESULTS} "
        "--options '{params.options}' --output {RESULTS}/figures/{wildcards.name} > {log} 2>&1 "
        "|| {{ cat {log} >&2; exit 1; }}"


rule scheduling_figure:
    input:
        lambda wildcards: [f"{RESULTS}/simulation/{wildcards.system}/{scenario}/{kind}.csv"
                           for scenario in SPECS[wildcards.system].scenarios for kind in KINDS],
        code="src/inclpv/figures.py",
    output:
        figure_files("{system}_scheduling", "scheduling", "Scheduling trajectories"),
    log:
        f"{RESULTS}/logs/figures/{{system}}_scheduling.log",
    params:
        options=FIGURE_OPTIONS,
        scenarios=lambda wildcards: " ".join(SPECS[wildcards.system].scenarios),
    shell:
        "\"{PY}\" -m inclpv figure --kind scheduling --system {wildcards.system} --scenarios {params.scenarios} "
        "--results {RESULTS} --options '{params.options}' --output {RESULTS}/figures/{wildcards.system}_scheduling "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule frozen_gain_figure:
    input:
        expand(f"{RESULTS}/certificates/{{{{system}}}}/{{kind}}.npz", kind=KINDS),
        code="src/inclpv/figures.py",
    output:
        figure_files("{system}_frozen_gain", "frozen_gain", "Frozen-parameter gains"),
    log:
        f"{RESULTS}/logs/figures/{{system}}_frozen_gain.log",
    params:
        options=FIGURE_OPTIONS,
    shell:
        "\"{PY}\" -m inclpv figure --kind frozen-gain --system {wildcards.system} --results {RESULTS} "
        "--options '{params.options}' --output {RESULTS}/figures/{wildcards.system}_frozen_gain "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


def all_figures():
    names = list(PAPER_FIGURES) + [f"{s}_{k}" for s in SYSTEMS for k in ("scheduling", "frozen_gain")]
    return [f"{RESULTS}/figures/{name}.{ext}" for name in names for ext in ("pdf", "png")]


# one named target per figure: `snakemake --cores 2 duffing_disturbed`
for _name in list(PAPER_FIGURES) + [f"{s}_{k}" for s in SYSTEMS for k in ("scheduling", "frozen_gain")]:

    rule:
        name:
            _name
        input:
            f"{RESULTS}/figures/{_name}.pdf",
            f"{RESULTS}/figures/{_name}.png",


rule table_one:
    input:
        system=f"{SYSTEMS_DIR}/disk.yaml",
        code="src/inclpv/report.py",
    output:
        report(f"{RESULTS}/tables/table1_disk_parameters.csv", caption="../report/table.rst", category="Tables"),
        f"{RESULTS}/tables/table1_disk_parameters.md",
        f"{RESULTS}/tables/table1_disk_parameters.tex",
        meta=f"{RESULTS}/tables/table1_disk_parameters.meta.json",
    log:
        f"{RESULTS}/logs/tables/table1.log",
    shell:
        '"{PY}" -m inclpv table-one --system-file {input.system} --output {output[0]} > {log} 2>&1 '
        "|| {{ cat {log} >&2; exit 1; }}"


rule replication:
    input:
        gamma=f"{RESULTS}/tables/gamma.csv",
        metrics=f"{RESULTS}/tables/metrics.csv",
        figures=[f for f in all_figures() if f.endswith(".png")],
        code="src/inclpv/report.py",
    output:
        report(f"{RESULTS}/replication.md", caption="../report/table.rst", category="Summary"),
    log:
        f"{RESULTS}/logs/replication.log",
    shell:
        '"{PY}" -m inclpv replication --gamma {input.gamma} --metrics {input.metrics} --output {output} '
        "{input.figures} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"
