# Stage 1: the table of the LPV embeddings (built by rule design, workflow/rules/synthesis.smk).


# one row per embedding: the paper's systems (embedding) and the examples (examples_embedding)
for _prefix, _systems in COLLECTIONS.items():

    rule:
        name:
            f"{_prefix}embedding_table"
        input:
            embedding_artifacts(_systems),
            code=code("stages.embedding_table_stage"),
        output:
            **table_outputs(f"{_prefix}embedding"),
        log:
            f"{RESULTS}/logs/tables/{_prefix}embedding.log",
        params:
            py=PY,
            artifacts=embedding_artifacts(_systems),
        shell:
            '"{params.py}" -m inclpv embedding-table --output {output.csv} {params.artifacts} > {log} 2>&1 '
            "|| {{ cat {log} >&2; exit 1; }}"
