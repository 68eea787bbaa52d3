# Stage 2: polytopic L2-gain LPV synthesis (paper Section IV-D), its independent
# certificates (inclpv.analysis), the disturbance observers (Theorem 5), the gain table.


rule synthesis:
    input:
        embedding=f"{RESULTS}/embedding/{{system}}/{{kind}}.npz",
        code=code("synthesis", "analysis", "plant", "controller", "embedding", "systems"),
    output:
        data=f"{RESULTS}/synthesis/{{system}}/{{kind}}.npz",
        meta=f"{RESULTS}/synthesis/{{system}}/{{kind}}.meta.json",
    log:
        f"{RESULTS}/logs/synthesis/{{system}}/{{kind}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/synthesis/{{system}}/{{kind}}.tsv"
    params:
        py=PY,
        settings=settings("synthesis", "analysis"),
    shell:
        '"{params.py}" -m inclpv synthesis --embedding {input.embedding} --output {output.data} '
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule certificate:
    input:
        synthesis=f"{RESULTS}/synthesis/{{system}}/{{kind}}.npz",
        code=code("synthesis", "analysis", "plant", "controller", "embedding", "systems"),
    output:
        data=f"{RESULTS}/certificates/{{system}}/{{kind}}.npz",
        meta=f"{RESULTS}/certificates/{{system}}/{{kind}}.meta.json",
    log:
        f"{RESULTS}/logs/certificates/{{system}}/{{kind}}.log",
    params:
        py=PY,
        settings=settings("synthesis", "analysis"),
    shell:
        '"{params.py}" -m inclpv certificate --synthesis {input.synthesis} --output {output.data} '
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule observer:
    input:
        config=system_config,
        code=code("observer", "systems", "embedding"),
    output:
        data=f"{RESULTS}/synthesis/{{system}}/observer.npz",
        meta=f"{RESULTS}/synthesis/{{system}}/observer.meta.json",
    log:
        f"{RESULTS}/logs/synthesis/{{system}}/observer.log",
    params:
        py=PY,
        settings=settings("embedding", "synthesis"),
    shell:
        '"{params.py}" -m inclpv observer --system {wildcards.system} --output {output.data} '
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule gamma_table:
    input:
        synthesis=artifacts("synthesis"),
        certificates=artifacts("certificates"),
        observers=expand(f"{RESULTS}/synthesis/{{system}}/observer.npz", system=SYSTEMS),
        systems=expand(f"{SYSTEMS_DIR}/{{system}}.yaml", system=SYSTEMS),
        code=code(),
    output:
        **table_outputs("gamma"),
    log:
        f"{RESULTS}/logs/tables/gamma.log",
    params:
        py=PY,
    shell:
        '"{params.py}" -m inclpv gamma-table --output {output.csv} --synthesis {input.synthesis} '
        "--certificate {input.certificates} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"
