"""The package's layers (``src/inclpv/`` one subpackage a layer) and what the method needs.

The order itself is import-linter's layers contract in ``pyproject.toml`` (``make lint``
runs it); these tests run that contract, show that it catches an upward import of every
form, and check what the contract cannot: that the method (every layer below
``inclpv.workflow``) imports nothing outside the wheel's own requirements.
"""

import ast
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "inclpv"
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
CONTRACTS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
(LAYERS,) = [contract["layers"] for contract in CONTRACTS if contract["type"] == "layers"]
#: The method: every layer below the workflow.
LIBRARY = [name for layer in LAYERS[LAYERS.index("workflow") + 1 :] for name in layer.split(" | ")]
#: What the method may import besides the standard library: the wheel's requirements
#: (pyproject.toml's dependencies, by import name).
REQUIREMENTS = {
    "numpy",
    "scipy",
    "sksundae",
    "sympy",
    "cvxpy",
    "clarabel",
    "control",
    "slycot",
    "pandas",
    "yaml",
    "jsonschema",
    "lazy_loader",
    "threadpoolctl",
}


def lint_imports(package_root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` on the package found under ``package_root`` (a ``src`` folder), with
    the repository's contracts."""
    return subprocess.run(
        [str(LINT_IMPORTS), str(ROOT / "pyproject.toml"), "--no-cache"],
        cwd=package_root,
        env={"PYTHONPATH": str(package_root), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_layers_contract_holds_and_covers_every_module():
    """Every subpackage and top-level module has a layer (the contract is exhaustive) and no
    module imports from a layer above its own."""
    assert {
        path.stem if path.is_file() else path.name
        for path in PACKAGE.iterdir()
        if path.suffix == ".py" and path.stem != "__init__" or (path / "__init__.py").is_file()
    } == {name for layer in LAYERS for name in layer.split(" | ")}
    result = lint_imports(ROOT / "src")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


@pytest.mark.parametrize(
    "module, planted, layers",
    [
        ("design/synthesis.py", "from ..workflow.stages import design_stage\n", "inclpv.design -> inclpv.workflow"),
        (
            "model/embedding.py",
            "def _planted():\n    from inclpv.workflow.config import load_system\n",
            "inclpv.model -> inclpv.workflow",
        ),
        ("model/specs.py", "from ..loop import simulation\n", "inclpv.model -> inclpv.loop"),
        ("control/realization.py", "import inclpv.studies.incremental_gain\n", "inclpv.control -> inclpv.studies"),
        ("errors.py", "from .names import KINDS\n", "inclpv.errors -> inclpv.names"),
    ],
)
def test_a_planted_upward_import_breaks_the_contract(tmp_path, module, planted, layers):
    """The contract sees every import form (relative, absolute, inside a function) and the
    independence of the lowest layer's two modules."""
    shutil.copytree(PACKAGE, tmp_path / "inclpv", ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path / "inclpv" / module
    target.write_text(target.read_text() + "\n\n" + planted)
    result = lint_imports(tmp_path)
    assert result.returncode == 1 and "BROKEN" in result.stdout
    assert layers.split(" -> ")[0] in result.stdout and layers.split(" -> ")[1] in result.stdout


def _third_party_imports(source: str) -> list[tuple[int, str]]:
    """``(line, top-level name)`` of every absolute import that is not the package's own."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.split(".")[0]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module.split(".")[0]))
    return [(line, name) for line, name in found if name != "inclpv"]


def test_the_library_needs_only_the_wheels_requirements():
    """The method imports the standard library and pyproject.toml's dependencies only: no
    Snakemake, no notebook or plotting stack, no test runner."""
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    files = [
        path
        for name in LIBRARY
        for path in (
            [PACKAGE / f"{name}.py"] if (PACKAGE / f"{name}.py").is_file() else sorted((PACKAGE / name).rglob("*.py"))
        )
    ]
    assert len(files) > 30
    outside = [
        f"{path.relative_to(PACKAGE)}:{line}: {name}"
        for path in files
        for line, name in _third_party_imports(path.read_text())
        if name not in stdlib | REQUIREMENTS
    ]
    assert outside == []


def test_requirements_match_pyproject():
    """REQUIREMENTS is pyproject.toml's dependency list (by import name), so the check above
    cannot drift from what the wheel installs."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    import_names = {"scikit-sundae": "sksundae", "pyyaml": "yaml", "lazy-loader": "lazy_loader"}
    names = {
        import_names.get(n, n)
        for n in (
            requirement.split(">")[0].split("=")[0].split("<")[0].split("[")[0].strip().lower()
            for requirement in project["dependencies"]
        )
    }
    assert names == REQUIREMENTS
