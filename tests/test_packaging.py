"""The package stands on its own: a wheel built from pyproject.toml carries its data (the
schemas, the shipped systems, the C templates, ``py.typed`` and the stub), requires only what
the library needs, and works in a fresh virtual environment outside the repository with no
extras installed: the shipped systems by name, every docstring example of the library."""

import re
import shutil
import subprocess
import sys
import zipfile

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.integration  # builds the wheel and installs it into a fresh environment

#: What only an extra may bring: the workflow engine, the notebook stack, the test runner, Sphinx.
EXTRAS_ONLY = (
    "snakemake",
    "snakemake_executor_plugin_slurm",
    "jupytext",
    "nbclient",
    "nbconvert",
    "ipykernel",
    "jupyterlab",
    "playwright",
    "pytest",
    "xdist",
    "sphinx",
    "numpydoc",
    "myst_parser",
    "importlinter",
    "snakefmt",
)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """The wheel built from a copy of the sources (setuptools writes build/ beside them)."""
    tmp_path = tmp_path_factory.mktemp("wheel")
    source, wheels = tmp_path / "source", tmp_path / "wheels"
    source.mkdir()
    shutil.copy2(ROOT / "pyproject.toml", source)
    shutil.copy2(ROOT / "README.md", source)
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(wheels),
            str(source),
        ],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    (built,) = wheels.glob("inclpv-*.whl")
    return built


@pytest.fixture(scope="module")
def fresh(wheel, tmp_path_factory):
    """A new virtual environment outside the repository with the wheel and its requirements,
    no extras; the versions are the lock's (environment.lock as constraints)."""
    tmp_path = tmp_path_factory.mktemp("fresh")
    constraints = tmp_path / "constraints.txt"
    constraints.write_text(
        "".join(
            re.sub(r"\s*\\$", "", line) + "\n"
            for line in (ROOT / "environment.lock").read_text().splitlines()
            if re.match(r"^[A-Za-z0-9_.-]+==", line)
        )
    )
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    run = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "-c", str(constraints), str(wheel)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    return venv / "bin" / "python"


def _run(python, cwd, *args):
    return subprocess.run(
        [str(python), *args], capture_output=True, text=True, cwd=cwd, env={"PATH": "", "HOME": str(cwd)}
    )


def test_the_wheel_ships_its_data_and_requires_no_extra(wheel):
    archive = zipfile.ZipFile(wheel)
    names = archive.namelist()
    assert {
        "inclpv/py.typed",
        "inclpv/__init__.pyi",
        "inclpv/schemas/system.schema.yaml",
        "inclpv/schemas/config.schema.yaml",
        "inclpv/systems/duffing.yaml",
        "inclpv/examples/two_masses.yaml",
        "inclpv/control/c/helpers.c",
    } <= set(names)
    metadata = archive.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    required = [line.split(":", 1)[1].strip() for line in metadata.splitlines() if line.startswith("Requires-Dist:")]
    unconditional = {re.split(r"[<>=!;\[ ]", r)[0].lower().replace("-", "_") for r in required if "extra ==" not in r}
    assert unconditional and not unconditional & set(EXTRAS_ONLY), unconditional
    extras = {re.search(r'extra == "(\w+)"', r).group(1) for r in required if "extra ==" in r}
    assert extras == {"workflow", "lab", "docs", "test", "lint"}


def test_the_fresh_environment_has_no_extra(fresh, tmp_path):
    script = (
        "import importlib.util, sys; "
        "print(' '.join(n for n in sys.argv[1:] if importlib.util.find_spec(n) is not None))"
    )
    run = _run(fresh, tmp_path, "-c", script, *EXTRAS_ONLY)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == []


def test_the_installed_wheel_loads_configs_outside_the_repository(fresh, tmp_path):
    script = (
        "import inclpv, pathlib, sys; "
        "assert not pathlib.Path(inclpv.__file__).is_relative_to(sys.argv[2]), inclpv.__file__; "
        "spec = inclpv.load_system(sys.argv[1]); print(spec.name, spec.input_names)"
    )
    run = _run(fresh, tmp_path, "-c", script, str(ROOT / "config" / "examples" / "two_masses.yaml"), str(ROOT))
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "two_masses ('F1', 'F2')"


def test_the_readme_library_example_runs_in_the_fresh_environment(fresh, tmp_path):
    """The first python block of the README's `## Use as a library`, as a script in an empty
    folder: it designs, certifies and simulates, and the loop tracks."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Use as a library") :]
    block = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    script = tmp_path / "example.py"
    script.write_text(block)
    run = _run(fresh, tmp_path, "-W", "ignore", str(script))
    assert run.returncode == 0, run.stderr
    gains, tracking = run.stdout.strip().splitlines()
    values = dict(item.split(" = ") for item in gains.split(", "))
    assert float(values["gamma_opt"]) <= float(values["certified"]) <= float(values["gamma"])
    assert float(values["gamma"]) == pytest.approx(1.03 * float(values["gamma_opt"]), rel=1e-3)  # the 3 % back-off
    assert tracking.startswith("run completed: |y - r| <= ")
    assert float(tracking.split("<= ")[1].split()[0]) < 1e-3  # tracks the 0.8 rad step under the disturbance
    assert tracking.endswith("d_hat -> 4.0000")  # the observer found d_i


def test_the_installed_wheel_ships_the_systems_by_name(fresh, tmp_path):
    script = (
        "import inclpv; spec = inclpv.load_system('duffing'); "
        "print(spec.name, spec.path.parent.name, sorted(inclpv.load_systems()), len(inclpv.shipped_systems()))"
    )
    run = _run(fresh, tmp_path, "-c", script)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "duffing systems ['disk', 'duffing', 'scorletti'] 7"


#: Doctests of the library (every layer below the workflow) run from the installed wheel.
WHEEL_DOCTESTS = """
import doctest, importlib, shutil, sys
import inclpv
modules = sorted({getattr(inclpv, n).__module__ for n in inclpv.__all__ if n != "__version__"} | {"inclpv.names"})
failed = []
for name in modules:
    if name == "inclpv.control.compiled" and shutil.which("cc") is None:
        continue  # its examples compile C
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    print(name, result.attempted, result.failed)
    failed += [name] * result.failed
sys.exit(1 if failed else 0)
"""


def test_every_docstring_example_runs_from_the_installed_wheel(fresh, tmp_path):
    """In an empty folder, with the system's compiler on the path (the compiled loop's examples)."""
    run = subprocess.run(
        [str(fresh), "-W", "ignore", "-c", WHEEL_DOCTESTS],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)},
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    counts = {line.split()[0]: int(line.split()[1]) for line in run.stdout.splitlines()}
    assert "inclpv.model.system_definition" in counts and sum(counts.values()) > 100
