# Beyond the paper: the velocity-form controller (docs/explanation/velocity-form.md), realized from the
# incremental synthesis and scheduled on p = psi(x), with no steady-state generator and no
# observer. `snakemake --cores 2 velocity` runs it on every scenario of the paper's systems
# (results/simulation/{system}/{scenario}/velocity.csv; the metrics of all three controllers
# in results/tables/velocity_metrics.csv), measures its variants (rate terms kept, the
# anti-windup switched) and draws {system}_velocity. Not part of the default target.
import os


rule velocity_variants:
    input:
        syntheses=expand(f"{RESULTS}/synthesis/{{system}}/incremental.npz", system=SYSTEMS),
        systems=system_files(SYSTEMS),
        code=code("stages.velocity_variants_stage"),
    output:
        **table_outputs("velocity_variants"),
    log:
        f"{RESULTS}/logs/tables/velocity_variants.log",
    params:
        py=PY,
        settings=settings("velocity", "simulation", "metrics", "analysis"),
    shell:
        '"{params.py}" -m inclpv velocity-variants --output {output.csv} {input.syntheses} '
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule velocity_figure:
    input:
        lambda wildcards: runs([wildcards.system], CONTROLLER_KINDS),
        code=code("figures.velocity_figure_stage"),
    output:
        **figure_files("{system}_velocity", "velocity_figure", "Velocity-form controller"),
    log:
        f"{RESULTS}/logs/figures/{{system}}_velocity.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
        scenarios=lambda wildcards: " ".join(ALL_SPECS[wildcards.system].scenarios),
    shell:
        '"{params.py}" -m inclpv figure --kind velocity --system {wildcards.system} --scenarios {params.scenarios} '
        "--results {params.results} --options '{params.options}' --output {output.pdf} "
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule velocity:
    input:
        runs(SYSTEMS, (VELOCITY,)),
        tables("velocity_metrics"),
        tables("velocity_variants"),
        all_figures([f"{system}_velocity" for system in SYSTEMS]),
