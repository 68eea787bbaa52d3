# Beyond the paper: fewer scheduling variables by principal components (inclpv.reduce_scheduling),
# gamma and the embedding error against the number kept, for the system and kinds of
# `scheduling_reduction` in the config. Not part of `rule all`:
# `snakemake --cores 2 scheduling_reduction`.


rule scheduling_reduction_table:
    input:
        config=lambda wildcards: system_files([reduction_system()]),
        code=code("stages.scheduling_reduction_stage"),
    output:
        **table_outputs("scheduling_reduction"),
    log:
        run=f"{RESULTS}/logs/tables/scheduling_reduction.log",
        resources=f"{RESULTS}/benchmarks/tables/scheduling_reduction.tsv",
    params:
        py=PY,
        settings=lambda wildcards: {
            **settings("synthesis", "embedding"),
            "scheduling_reduction": config["scheduling_reduction"],
        },
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} scheduling-reduction --output {output.csv} '
        "> {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


rule scheduling_reduction:
    input:
        tables("scheduling_reduction"),
