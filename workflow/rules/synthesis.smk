# Stage 2: polytopic L2-gain LPV synthesis (paper Section IV-D), its independent
# certificates (inclpv.analysis), the disturbance observers (Theorem 5), the gain table.


rule synthesis:
    input:
        embedding=f"{RESULTS}/embedding/{{system}}/{{kind}}.npz",
        code=code("stages.synthesis_stage"),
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
        code=code("stages.certificate_stage"),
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
        code=code("stages.observer_stage"),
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


# the gain table of the paper's systems (gamma) and of the examples (examples_gamma)
for _prefix, _systems in COLLECTIONS.items():

    rule:
        name:
            f"{_prefix}gamma_table"
        input:
            synthesis=artifacts("synthesis", _systems),
            certificates=artifacts("certificates", _systems),
            observers=expand(f"{RESULTS}/synthesis/{{system}}/observer.npz", system=_systems),
            systems=system_files(_systems),
            code=code("stages.gamma_table_stage"),
        output:
            **table_outputs(f"{_prefix}gamma"),
        log:
            f"{RESULTS}/logs/tables/{_prefix}gamma.log",
        params:
            py=PY,
        shell:
            '"{params.py}" -m inclpv gamma-table --output {output.csv} --synthesis {input.synthesis} '
            "--certificate {input.certificates} > {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"
