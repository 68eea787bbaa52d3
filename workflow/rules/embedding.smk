# Stage 1: differential (incremental) and primal (standard) LPV embeddings and the
# generalized plants (paper Section IV-C, Definition 3; design.md section 2).


rule embedding:
    input:
        config=system_config,
        schema="workflow/schemas/system.schema.yaml",
        code=code("systems", "embedding", "plant"),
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


rule embedding_table:
    input:
        embedding_artifacts(),
        code=code(),
    output:
        **table_outputs("embedding"),
    log:
        f"{RESULTS}/logs/tables/embedding.log",
    params:
        py=PY,
        artifacts=embedding_artifacts(),
    shell:
        '"{params.py}" -m inclpv embedding-table --output {output.csv} {params.artifacts} > {log} 2>&1 '
        "|| {{ cat {log} >&2; exit 1; }}"
