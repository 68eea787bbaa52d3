"""The package's layers: each module imports only from its own layer or the ones below it.

The method (specs and settings, the nonlinear plant and its embeddings, the generalized
plant, synthesis and analysis, the realized controllers, the closed loop, the studies) is a
library of its own: it imports nothing of the workflow layer (configuration files,
artifacts, caches, stages, the command line, the job server), and nothing outside the
wheel's own requirements (``pip install inclpv`` without extras).
"""

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "inclpv"

#: Bottom to top. A module may import any module of its own layer or of a layer below.
LAYERS = {
    "foundation": {"errors", "names"},
    "model": {"expressions", "generated", "specs", "settings", "system_definition", "nonlinear_plant", "embedding",
              "scheduling_map", "scheduling_reduction", "generalized_plant", "regions"},
    "design": {"solvers", "scaling", "controller", "discretization", "synthesis", "discrete_synthesis", "analysis",
               "observer"},
    "control": {"realization", "sampled", "export", "compiled"},
    "closed loop": {"simulation", "metrics", "iosystems"},
    "studies": {"incremental_gain", "sweep"},
    "workflow": {"reproducibility", "artifacts", "code_dependencies", "config", "workflow_systems", "stages",
                 "figures", "report", "notebooks", "jobserver", "snakemake_workarounds", "__main__", "__init__"},
}
RANK = {module: rank for rank, modules in enumerate(LAYERS.values()) for module in modules}
LIBRARY = {module for module, rank in RANK.items() if rank < list(LAYERS).index("workflow")}

#: What the library layers may import besides the standard library: the wheel's requirements
#: (pyproject.toml's dependencies, by import name).
REQUIREMENTS = {"numpy", "scipy", "sksundae", "sympy", "cvxpy", "clarabel", "control", "slycot", "pandas", "yaml",
                "jsonschema"}


def package_imports(source: str) -> list[tuple[int, str]]:
    """``(line, module)`` of every import of a package module, anywhere in ``source``
    (module level, in functions, under TYPE_CHECKING): ``from .x import``, ``from . import x``,
    ``import inclpv.x``, ``from inclpv.x import``, ``from inclpv import x``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            relative = node.level == 1
            absolute = node.level == 0 and node.module is not None and node.module.split(".")[0] == "inclpv"
            if not (relative or absolute):
                continue
            parts = (node.module or "").split(".")[0 if relative else 1:]
            if parts and parts[0]:
                found.append((node.lineno, parts[0]))
            else:  # from . import x, y / from inclpv import x, y
                found += [(node.lineno, alias.name) for alias in node.names if alias.name in RANK]
        elif isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.split(".")[1]) for alias in node.names
                      if alias.name.startswith("inclpv.")]
    return found


def third_party_imports(source: str) -> list[tuple[int, str]]:
    """``(line, top-level name)`` of every absolute import that is not the package's own."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.split(".")[0]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module.split(".")[0]))
    return [(line, name) for line, name in found if name != "inclpv"]


def upward_imports(module: str, source: str) -> list[str]:
    """Every import in ``module``'s ``source`` of a module in a higher layer, as a message."""
    return [f"{module}.py:{line}: imports {target} ({_layer(target)}) from the {_layer(module)} layer"
            for line, target in package_imports(source) if RANK[target] > RANK[module]]


def _layer(module: str) -> str:
    return list(LAYERS)[RANK[module]]


def _sources() -> dict[str, str]:
    return {path.stem: path.read_text() for path in sorted(PACKAGE.glob("*.py"))}


def test_every_module_has_a_layer():
    modules = set(_sources())
    assert modules - set(RANK) == set(), "place the new module in LAYERS"
    assert set(RANK) - modules == set(), "a module of LAYERS no longer exists"
    for _, source in _sources().items():
        assert {target for _, target in package_imports(source)} <= set(RANK)


def test_no_module_imports_from_a_higher_layer():
    violations = [message for module, source in _sources().items() for message in upward_imports(module, source)]
    assert violations == []


def test_the_library_needs_only_the_wheels_requirements():
    """The library layers import the standard library and pyproject.toml's dependencies only:
    no Snakemake, no notebook or plotting stack, no test runner."""
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    outside = [f"{module}.py:{line}: {name}" for module, source in _sources().items() if module in LIBRARY
               for line, name in third_party_imports(source) if name not in stdlib | REQUIREMENTS]
    assert outside == []


def test_requirements_match_pyproject():
    """REQUIREMENTS is pyproject.toml's dependency list (by import name), so the check above
    cannot drift from what the wheel installs."""
    import tomllib

    project = tomllib.loads((PACKAGE.parents[1] / "pyproject.toml").read_text())["project"]
    import_names = {"scikit-sundae": "sksundae", "pyyaml": "yaml"}
    names = {import_names.get(n, n) for n in
             (requirement.split(">")[0].split("=")[0].split("<")[0].split("[")[0].strip().lower()
              for requirement in project["dependencies"])}
    assert names == REQUIREMENTS


@pytest.mark.parametrize("module, planted", [
    ("synthesis", "from .stages import load_controller\n"),                  # design -> workflow
    ("embedding", "    from inclpv.config import load_system\n"),            # model -> workflow, in a function
    ("specs", "from . import simulation\n"),                                 # model -> closed loop
    ("realization", "import inclpv.incremental_gain\n"),                     # control -> studies
])
def test_a_planted_upward_import_is_caught(module, planted):
    """The check sees every import form, at module level and inside a function."""
    source = _sources()[module]
    if planted.startswith("    "):
        source += "\n\ndef _planted():\n" + planted
    else:
        source = planted + source
    assert upward_imports(module, _sources()[module]) == []
    (message,) = upward_imports(module, source)
    assert f"{module}.py:" in message and f"from the {_layer(module)} layer" in message
