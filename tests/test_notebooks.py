"""Notebook inspection: the `notebooks` target executes every notebook on a run's
artifacts into results/notebooks/NAME.ipynb and NAME.html, a failing cell fails its rule
with one message, and (marked ``browser``, run by `make test-browser`) JupyterLab opens a
py:percent notebook in a real headless Chromium that runs it and shows its outputs."""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from .conftest import ROOT, snakemake

NOTEBOOKS = sorted(p.stem for p in (ROOT / "notebooks").glob("*.py"))


@pytest.fixture(scope="module")
def inspected(pipeline, tmp_path_factory):
    """A copy of the pipeline run (artifacts and their times kept) with the notebooks."""
    target = tmp_path_factory.mktemp("inspected") / "repo"
    shutil.copytree(pipeline, target, symlinks=True)
    shutil.copytree(ROOT / "notebooks", target / "notebooks")
    return target


def test_the_notebooks_target_writes_executed_notebooks(inspected):
    import nbformat

    snakemake(inspected, "notebooks", "--cores", "2", "--quiet")
    for name in NOTEBOOKS:
        notebook = nbformat.read(inspected / "results" / "notebooks" / f"{name}.ipynb", as_version=4)
        code = [cell for cell in notebook.cells if cell.cell_type == "code"]
        assert code and all(cell.execution_count for cell in code), name  # every cell ran
        outputs = [out for cell in code for out in cell.outputs]
        assert not [out for out in outputs if out.output_type == "error"], name
        assert any("image/png" in out.get("data", {}) for out in outputs), name  # each one draws a figure
        html = (inspected / "results" / "notebooks" / f"{name}.html").read_text()
        assert "data:image/png;base64" in html and "<table" in html, name
    library = nbformat.read(inspected / "results" / "notebooks" / "library.ipynb", as_version=4)
    printed = "".join(out.get("text", "") for cell in library.cells if cell.cell_type == "code" for out in cell.outputs)
    assert "2 x d_i" in printed and "settled on every step: True" in printed


def test_a_failing_cell_fails_its_rule_with_one_message(inspected, tmp_path):
    broken = tmp_path / "repo"
    shutil.copytree(inspected, broken, symlinks=True)
    path = broken / "notebooks" / "synthesis.py"
    path.write_text(path.read_text() + '\n# %%\nmissing = read_artifact(RESULTS / "tables" / "nothing.csv")\n')
    import jupytext

    cell = sum(c.cell_type == "code" for c in jupytext.read(path).cells)  # the new last code cell
    run = snakemake(broken, "notebooks", "--cores", "1", "--quiet", check=False)
    assert run.returncode != 0
    assert f"synthesis.py: cell {cell} (missing = read_artifact" in run.stderr
    assert "raised ArtifactError" in run.stderr and "nothing.csv: artifact missing" in run.stderr
    assert not (broken / "results" / "notebooks" / "synthesis.ipynb").exists()
    assert not (broken / "results" / "notebooks" / "synthesis.html").exists()


# --------------------------------------------------------------------------- a real browser

#: True in the page once every code cell of the open notebook shows an execution count.
ALL_CELLS_RAN = (
    "() => { const prompts = [...document.querySelectorAll('.jp-NotebookPanel .jp-CodeCell "
    ".jp-InputPrompt')]; return prompts.length > 0 && prompts.every(p => /\\[\\d+\\]/.test(p.textContent)); }"
)


#: True in the page once the open notebook's kernel is started and idle. The notebook's
#: execution indicator alone says "idle" before its notebook has a kernel (the toolbar then
#: shows "No Kernel"); Run All Cells at that moment opens JupyterLab's Select Kernel dialog
#: while the preferred kernel is still being started (this made the test flaky in CI).
KERNEL_READY = (
    "() => { const names = [...document.querySelectorAll('.jp-NotebookPanel .jp-Toolbar-kernelName')]"
    ".map(e => e.textContent.trim()); const indicator = document.querySelector('.jp-NotebookPanel "
    ".jp-Notebook-ExecutionIndicator'); return names.length > 0 && names.every(n => n && n !== 'No Kernel') "
    "&& indicator !== null && indicator.getAttribute('data-status') === 'idle'; }"
)

#: What the page shows of the kernel and of any dialog, for a failure's message.
PAGE_STATE = (
    "() => ({kernel: [...document.querySelectorAll('.jp-NotebookPanel .jp-Toolbar-kernelName')]"
    ".map(e => e.textContent.trim()), indicator: [...document.querySelectorAll('.jp-NotebookPanel "
    ".jp-Notebook-ExecutionIndicator')].map(e => e.getAttribute('data-status')), dialogs: [...document"
    ".querySelectorAll('.jp-Dialog')].map(e => e.innerText.replace(/\\s+/g, ' '))})"
)


def _wait_in_page(page, condition: str, what: str, lab_log: Path) -> None:
    """Wait (up to 180 s) until ``condition`` is true in the page; a timeout names what the
    page showed (kernel, indicator, dialogs) and the end of JupyterLab's log."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        page.wait_for_function(condition, timeout=180_000)
    except PlaywrightTimeout as err:
        raise AssertionError(
            f"waited 180 s for {what}; the page shows {page.evaluate(PAGE_STATE)}; "
            f"JupyterLab's log ends:\n{lab_log.read_text()[-2000:]}"
        ) from err


def _run_all_cells(page, lab_log: Path) -> None:
    """Run > Run All Cells once the notebook's kernel is ready; returns when every code cell has run."""
    _wait_in_page(page, KERNEL_READY, "the notebook's kernel to be ready", lab_log)
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
    _wait_in_page(page, ALL_CELLS_RAN, "every code cell to run", lab_log)


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _wait_for(url: str, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=2) as response:
                if response.status == 200:
                    return
        except OSError:
            time.sleep(0.5)
    raise AssertionError(f"JupyterLab did not answer {url} within {seconds} s")


@pytest.mark.browser
def test_jupyterlab_runs_a_notebook_in_a_real_browser(inspected, chromium, tmp_path):
    """JupyterLab (workflow/jupyter/lab.sh, as `make lab` starts it) on a free loopback port
    with a token; headless Chromium opens notebooks/simulation.py, which opens as a notebook,
    runs all cells from the Run menu, and the page shows figures and tables and no error."""
    from playwright.sync_api import sync_playwright

    port, token = _free_port(), secrets.token_hex(16)
    env = {
        **os.environ,
        "INCLPV_BIN": str(Path(sys.executable).parent),
        "JUPYTER_RUNTIME_DIR": str(tmp_path / "rt"),
        "JUPYTERLAB_SETTINGS_DIR": str(tmp_path / "settings"),
        "JUPYTERLAB_WORKSPACES_DIR": str(tmp_path / "ws"),
    }
    server = subprocess.Popen(
        [
            "bash",
            str(inspected / "workflow" / "jupyter" / "lab.sh"),
            f"--port={port}",
            f"--IdentityProvider.token={token}",
            "--ServerApp.port_retries=0",
        ],
        cwd=inspected,
        env=env,
        stdout=open(tmp_path / "lab.log", "w"),
        stderr=subprocess.STDOUT,
    )
    started = time.perf_counter()
    try:
        _wait_for(f"http://127.0.0.1:{port}/api/status?token={token}", 90)
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(
                executable_path=chromium,
                headless=True,
                args=[
                    "--no-sandbox",
                    "--disable-gpu",
                    "--disable-quic",
                    "--no-first-run",
                    "--disable-background-networking",
                    "--disable-component-update",
                    "--disable-sync",
                ],
            )
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(f"http://127.0.0.1:{port}/lab/tree/notebooks/simulation.py?token={token}")
            page.wait_for_selector(".jp-NotebookPanel .jp-Cell", timeout=90_000)  # opened as a notebook
            _run_all_cells(page, tmp_path / "lab.log")
            images = page.locator(".jp-NotebookPanel .jp-OutputArea-output img").count()
            tables = page.locator(".jp-NotebookPanel .jp-OutputArea-output table").count()
            errors = page.locator(
                ".jp-NotebookPanel .jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']"
            ).count()
            errors += page.locator(".jp-NotebookPanel .jp-OutputArea-output", has_text="Traceback").count()
            page.screenshot(path=str(tmp_path / "simulation.png"), full_page=True)
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=30)
    seconds = time.perf_counter() - started
    print(
        f"\nbrowser test: {seconds:.1f} s; {images} images, {tables} tables, screenshot {tmp_path / 'simulation.png'}"
    )
    assert images >= 2 and tables >= 2
    assert errors == 0, (tmp_path / "lab.log").read_text()[-2000:]
    assert (tmp_path / "simulation.png").stat().st_size > 20_000
