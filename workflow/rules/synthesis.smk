# Stages 1-2 of one system in one job (design): for each controller kind the differential
# (incremental) or primal (standard) LPV embedding and generalized plant (paper Section IV-C,
# Definition 8; docs/explanation/generalized-plant.md), the polytopic L2-gain synthesis (Section IV-D) with its
# frozen-parameter LTI lower bound, its independent certificates (inclpv.design.analysis); then the
# disturbance observer (Theorem 9). One job rather than seven: they share their inputs, and
# each job pays Python's start-up and the solver imports. Then the gain table.


rule design:
    input:
        config=system_config,
        schema="src/inclpv/schemas/system.schema.yaml",
        code=code("stages.design_stage"),
    output:
        design_outputs(),
    log:
        run=f"{RESULTS}/logs/design/{{system}}.log",
        resources=f"{RESULTS}/benchmarks/design/{{system}}.tsv",
    params:
        py=PY,
        results=results_root,
        settings=settings("embedding", "synthesis", "analysis"),
    shell:
        '"{params.py}" -m inclpv --resources {log.resources} design --system {wildcards.system} '
        "--results {params.results} > {log.run} 2>&1 || {{ cat {log.run} >&2; exit 1; }}"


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
