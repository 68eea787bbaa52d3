"""Light jobs stay light: what a stage's process imports, checked in a fresh
interpreter (no timing: which modules are loaded is the property; the seconds they cost
are in benchmarks/pipeline.py)."""

import subprocess
import sys

from .conftest import ROOT


def _modules_after(code: str) -> set[str]:
    """The top-level names of the modules loaded in a fresh interpreter after ``code``;
    a module blocked by ``sys.modules[name] = None`` counts as not loaded."""
    script = code + "\nimport sys\nprint(' '.join(n for n, m in sys.modules.items() if m is not None))\n"
    run = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
        env={"PYTHONPATH": str(ROOT / "src"), "PATH": ""},
    )
    assert run.returncode == 0, run.stderr
    return set(run.stdout.split())


def test_a_simulation_job_loads_no_solver_no_plotting_and_no_signal_toolbox():
    """The simulation stage's code path up to the closed loop's filters: the system file,
    M and the weights realized; cvxpy, python-control, scipy.signal (0.75 s) and matplotlib
    are not loaded, nor jsonschema's IRI parser (1.9 s)."""
    loaded = _modules_after(
        "from inclpv.workflow import stages\nfrom inclpv.loop import simulation\n"
        "from inclpv.workflow.config import load_system\n"
        "from inclpv.control.realization import LTIFilter\n"
        "spec = load_system('config/systems/scorletti.yaml')\n"
        "filters = [LTIFilter.diagonal(spec.weights[name]) for name in ('M', 'W1', 'W2')]\n"
        "assert filters[0].n == 1, filters[0]\n"
    )
    assert "scipy.integrate" in loaded and "sympy" in loaded  # the check sees what the job does load
    assert not loaded & {"cvxpy", "control", "scipy.signal", "matplotlib", "rfc3987_syntax"}


def test_a_notebook_job_loads_no_iri_parser():
    """execute_notebook imports nbformat, which validates with jsonschema, only after
    jsonschema was imported without rfc3987_syntax: the job gets as far as reading the
    notebook (a missing file here, refused with ArtifactError)."""
    loaded = _modules_after(
        "from inclpv.workflow.notebooks import ArtifactError, execute_notebook\n"
        "try:\n"
        "    execute_notebook('does/not/exist.py', 'out.ipynb')\n"
        "except ArtifactError:\n"
        "    pass\n"
        "else:\n"
        "    raise SystemExit('a missing notebook was not refused')\n"
    )
    assert {"jsonschema", "nbformat", "jupytext"} <= loaded
    assert "rfc3987_syntax" not in loaded


def test_a_refused_artifact_stops_a_stage_before_its_solvers_load(tmp_path):
    """The synthesis and certificate stages read (and verify) their input artifact before
    they import cvxpy and python-control: an edited artifact ends the job with its message
    at once, not after the solvers' imports."""
    loaded = _modules_after(
        "import numpy as np\n"
        "from inclpv.workflow.cli import main\n"
        "from inclpv.workflow.artifacts import write_artifact\n"
        f"path = {str(tmp_path / 'incremental.npz')!r}\n"
        "write_artifact(path, {'A0': np.eye(2)}, stage='synthesis')\n"
        "payload = bytearray(open(path, 'rb').read()); payload[-30] ^= 1; open(path, 'wb').write(bytes(payload))\n"
        f"for stage, flag in (('certificate', '--synthesis'), ('synthesis', '--embedding')):\n"
        f"    code = main([stage, flag, path, '--output', {str(tmp_path / 'out.npz')!r}])\n"
        "    assert code == 1, code\n"
    )
    assert "inclpv.workflow.artifacts" in loaded
    assert not loaded & {"cvxpy", "control"}


def test_a_workflow_parse_with_validated_systems_loads_no_sympy(tmp_path):
    """What the workflow's parse runs (common.smk): the config validated, and the systems by
    ``workflow_systems``; the first parse validates every system file (sympy loaded), the
    next one, with the files unchanged, reads the remembered validation and loads no sympy
    (0.3 s of every Snakemake command)."""
    parse = (
        "import yaml\n"
        "from inclpv.workflow.config import global_config_from_dict\n"
        "from inclpv.workflow.workflow_systems import workflow_systems\n"
        "config = yaml.safe_load(open('config/config.yaml'))\n"
        "global_config_from_dict(config, 'config/config.yaml')\n"
        f"for folder in ('config/systems', 'config/examples'):\n"
        f"    assert workflow_systems(folder, {str(tmp_path)!r})\n"
    )
    assert "sympy" in _modules_after(parse)  # the check sees sympy where it is loaded
    assert "sympy" not in _modules_after(parse)
