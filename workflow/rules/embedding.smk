# Stage 1: differential (incremental) and primal (standard) LPV embeddings and the
# generalized plants (paper Section IV-C, Definition 3; design.md section 2).


rule embedding:
    input:
        config=system_config,
        schema="src/inclpv/schemas/system.schema.yaml",
        code=code("stages.embedding_stage"),
    output:
        data=f"{RESULTS}/embedding/{{system}}/{{kind}}.npz",
        meta=f"{RESULTS}/embedding/{{system}}/{{kind}}.meta.json",
    log:
        f"{RESULTS}/logs/embedding/{{system}}/{{kind}}.log",
    params:
        py=PY,
        settings=settings("embedding"),
    shell:
        '"{params.py}" -m inclpv embedding --system {wildcards.system} --kind {wildcards.kind} '
        "--output {output.data} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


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
