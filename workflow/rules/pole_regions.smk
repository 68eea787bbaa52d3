# Beyond the paper: designs that fit the sampling time (inclpv.PoleRegion). For each system with
# a `sampled_design` block: gamma_opt and the fastest poles of the design on the system's weights,
# why its pole region is (not) reachable with them, and the design on the block's weights without
# and with the region (the region's price in gamma). Not part of `rule all`:
# `snakemake --cores 2 pole_regions`.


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
