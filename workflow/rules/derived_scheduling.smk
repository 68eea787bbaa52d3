# Beyond the paper: the scheduling maps derived from the dynamics (inclpv.derive_scheduling,
# `embedding: auto`) beside the hand-written ones of every system and example, with the gamma
# of each: `snakemake --cores 2 derived_scheduling`. Not part of `rule all`.


rule derived_scheduling_table:
    input:
        config=system_files(ALL_SPECS),
        code=code("stages.derived_scheduling_stage"),
    output:
        **table_outputs("derived_scheduling"),
    log:
        run=f"{RESULTS}/logs/tables/derived_scheduling.log",
        resources=f"{RESULTS}/benchmarks/tables/derived_scheduling.tsv",
    params:
        py=PY,
        settings=settings("synthesis", "embedding"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} derived-scheduling --output {output.csv} '
        "> {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule derived_scheduling:
    input:
        tables("derived_scheduling"),
