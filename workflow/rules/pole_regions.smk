import os

# Beyond the paper: designs that fit the sampling time (inclpv.PoleRegion), for each system with
# a `sampled_design` block. `pole_regions`: gamma_opt and the fastest poles of the design on the
# system's weights, why its pole region is (not) reachable with them, and the design on the
# block's weights without and with the region (the region's price in gamma). `sampled_design`
# (systems with a `sampling` block too): the continuous and the sampled design in the experiment
# twin, their runs' metrics, the claims and the sampled-data gains. `region_designs`: each such
# system's sampled design as artifacts like the paper's designs (synthesis, certificates, observer
# under results/region_design/{system}/), which the simulation, sampled and controller-code stages
# take. Not part of `rule all`: `snakemake --cores 2 pole_regions sampled_design region_designs`.

REGION_DESIGN_SYSTEMS = [name for name, spec in SPECS.items() if spec.sampled_design]


rule pole_regions_table:
    input:
        config=system_files(SPECS),
        code=code("stages.pole_regions_stage"),
    output:
        **table_outputs("pole_regions"),
    log:
        run=f"{RESULTS}/logs/tables/pole_regions.log",
        resources=f"{RESULTS}/benchmarks/tables/pole_regions.tsv",
    params:
        py=PY,
        settings=settings("synthesis", "embedding"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} pole-regions --output {output.csv} '
        "> {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule pole_regions:
    input:
        tables("pole_regions"),


rule sampled_design_table:
    input:
        config=system_files(SPECS),
        code=code("stages.sampled_design_stage"),
    output:
        **table_outputs("sampled_design"),
    log:
        run=f"{RESULTS}/logs/tables/sampled_design.log",
        resources=f"{RESULTS}/benchmarks/tables/sampled_design.tsv",
    params:
        py=PY,
        settings=settings("synthesis", "embedding", "simulation", "metrics", "velocity"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} sampled-design --output {output.csv} '
        "> {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule sampled_design_figure:
    input:
        f"{RESULTS}/tables/sampled_design.csv",
        code=code("figures.sampled_design_figure_stage"),
    output:
        **figure_files("sampled_design", "sampled_design", "Beyond the paper"),
    log:
        f"{RESULTS}/logs/figures/sampled_design.log",
    params:
        py=PY,
        results=lambda wildcards, output: os.path.dirname(os.path.dirname(output.pdf)),
        options=FIGURE_OPTIONS,
    shell:
        '"{params.py}" -m inclpv figure --kind sampled-design --results {params.results} '
        "--options '{params.options}' --output {output.pdf} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule sampled_design:
    input:
        tables("sampled_design"),
        all_figures(["sampled_design"]),


rule region_design:
    input:
        config=system_config,
        code=code("stages.region_design_stage"),
    output:
        [
            f"{RESULTS}/region_design/{{system}}/{name}{ext}"
            for name in (*KINDS, *(f"{kind}_certificate" for kind in KINDS), "observer")
            for ext in (".npz", ".meta.json")
        ],
    log:
        run=f"{RESULTS}/logs/region_design/{{system}}.log",
        resources=f"{RESULTS}/benchmarks/region_design/{{system}}.tsv",
    params:
        py=PY,
        results=results_root,
        settings=settings("embedding", "synthesis", "analysis"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} region-design --system {wildcards.system} '
        "--results {params.results} > {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule region_designs:
    input:
        expand(f"{RESULTS}/region_design/{{system}}/{{kind}}.npz", system=REGION_DESIGN_SYSTEMS, kind=KINDS),
