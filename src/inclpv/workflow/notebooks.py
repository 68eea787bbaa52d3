"""Executed notebooks as pipeline artifacts: a jupytext ``py:percent`` notebook of
``notebooks/`` run on a pipeline's results (nbclient, the ipykernel of this environment)
and written as ``results/notebooks/NAME.ipynb`` with its HTML rendering (nbconvert).

nbclient and nbconvert are what ``jupyter nbconvert --execute`` itself uses; called from
Python, a failing cell becomes one :class:`ArtifactError` naming the notebook, the cell and
the error, and nothing is written.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ArtifactError
from .artifacts import atomic_write

__all__ = ["execute_notebook"]

#: Seconds one cell may run before the notebook fails.
CELL_TIMEOUT = 600


def execute_notebook(
    source: str | Path, output: str | Path, workdir: str | Path = ".", timeout: int = CELL_TIMEOUT
) -> list[Path]:
    """Run every cell of ``source`` with ``workdir`` as the working directory and write the
    executed notebook (``output``, ``.ipynb``) and its HTML beside it.

    Parameters
    ----------
    source : str or pathlib.Path
        A jupytext notebook (``py:percent``) or an ``.ipynb``.
    output : str or pathlib.Path
        The executed ``.ipynb`` to write; the ``.html`` is written beside it.
    workdir : str or pathlib.Path
        Where the kernel starts (the notebooks find ``results/`` from there).
    timeout : int
        Seconds one cell may run.

    Returns
    -------
    list of pathlib.Path
        The two files written.

    Raises
    ------
    ArtifactError
        The notebook cannot be read, or a cell raised (the message names the cell and the error).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "hello.py").write_text("# %%\\nprint(6 * 7)\\n")
    >>> [p.name for p in execute_notebook(folder / "hello.py", folder / "out" / "hello.ipynb", folder)]
    ['hello.ipynb', 'hello.html']
    >>> _ = (folder / "broken.py").write_text("# %%\\nx = 1\\n\\n# %%\\n1 / 0\\n")
    >>> execute_notebook(folder / "broken.py", folder / "out" / "broken.ipynb", folder)
    Traceback (most recent call last):
    ...
    inclpv.errors.ArtifactError: ...broken.py: cell 2 (1 / 0) raised ZeroDivisionError: division by zero
    """
    from ..model.system_definition import jsonschema_module

    jsonschema_module()  # nbformat validates with jsonschema: imported first without its 1.9 s IRI parser
    import jupytext
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError
    from nbconvert import HTMLExporter

    source, output = Path(source), Path(output)
    try:
        notebook = jupytext.read(source)
    except (OSError, ValueError) as err:
        raise ArtifactError(f"{source}: cannot be read as a notebook: {err}") from None
    client = NotebookClient(
        notebook, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(Path(workdir).resolve())}}
    )
    try:
        client.execute()
    except CellExecutionError as err:
        raise ArtifactError(_failure(source, notebook, err)) from None
    html, _ = HTMLExporter().from_notebook_node(notebook)
    output.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(output.with_suffix(".ipynb"), nbformat.writes(notebook).encode())
    atomic_write(output.with_suffix(".html"), html.encode())
    return [output.with_suffix(".ipynb"), output.with_suffix(".html")]


def _failure(source: Path, notebook, err) -> str:
    """``source: cell K (its first line) raised ENAME: EVALUE``: the code cell with the error output."""
    code_cells = [cell for cell in notebook.cells if cell.cell_type == "code"]
    for k, cell in enumerate(code_cells, start=1):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                first = next((line for line in cell.source.splitlines() if line.strip()), "")
                return f"{source}: cell {k} ({first.strip()}) raised {out['ename']}: {out['evalue']}"
    return f"{source}: {getattr(err, 'ename', 'error')}: {getattr(err, 'evalue', err)}"
