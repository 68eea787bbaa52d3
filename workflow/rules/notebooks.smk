# Notebook inspection: each jupytext notebook of notebooks/ executed on this run's artifacts
# (inclpv.workflow.notebooks: nbclient + nbconvert) -> results/notebooks/NAME.ipynb and NAME.html,
# linked from the HTML report. `snakemake --cores 2 notebooks`; not part of the default target.


rule notebook:
    input:
        notebook="notebooks/{name}.py",
        artifacts=lambda wildcards: NOTEBOOK_INPUTS[wildcards.name],
        code=code("notebooks.execute_notebook"),
    output:
        ipynb=f"{RESULTS}/notebooks/{{name}}.ipynb",
        html=report(f"{RESULTS}/notebooks/{{name}}.html", caption="../report/notebook.rst", category="Notebooks"),
    log:
        f"{RESULTS}/logs/notebooks/{{name}}.log",
    wildcard_constraints:
        name="|".join(NOTEBOOK_INPUTS),
    params:
        py=PY,
    shell:
        '"{params.py}" -m inclpv notebook --source {input.notebook} --output {output.ipynb} '
        "> {log} 2>&1 || {{ cat {log} >&2; exit 1; }}"


rule notebooks:
    input:
        expand(f"{RESULTS}/notebooks/{{name}}.{{ext}}", name=NOTEBOOK_INPUTS, ext=("ipynb", "html")),
