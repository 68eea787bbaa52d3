"""The source files a pipeline stage runs, derived from the imports (so that the rules'
code inputs are complete and not hand-listed).

A stage is a function of one module of the workflow layer (``"stages.synthesis_stage"``,
``"figures.paper_figure_stage"``). It runs: the command line (``__main__``, ``cli`` and
``jobserver``, each with what it imports at module level), its own module with the module-level
imports, the imports inside the function and inside the functions and classes of the same module
it refers to, and, for every other module of the package so reached, everything that module
imports anywhere (module level or inside a function); and the ``__init__`` of every package on
the way.
Only the package's own modules count (relative imports); the answer is a sorted list of
paths.
"""

from __future__ import annotations

import ast
import hashlib
import json
from functools import cache
from pathlib import Path

__all__ = ["stage_sources", "cached_stage_sources", "package_digest", "store_cache", "PACKAGE_DIR"]

PACKAGE_DIR = Path(__file__).resolve().parents[1]

#: The subpackage whose modules define the stages.
STAGE_PACKAGE = "workflow"
#: The command line's modules: each runs with its module-level imports (the stage it
#: dispatches to is the one asked for).
COMMAND_LINE = ("__main__", "workflow.cli", "workflow.jobserver")
#: The files beside a package's modules that a stage importing the package reads: the C
#: templates of :mod:`inclpv.control.c`.
TEMPLATES = "*.c"


def _file(module: str) -> Path | None:
    """The source file of a module named by its dotted path below the package (``""`` is the
    package itself, ``"design"`` a subpackage, ``"design.synthesis"`` a module); None where
    the name is not a module (an attribute of a package)."""
    base = PACKAGE_DIR.joinpath(*module.split(".")) if module else PACKAGE_DIR
    for path in (base.with_suffix(".py") if module else None, base / "__init__.py"):
        if path is not None and path.is_file():
            return path
    return None


@cache
def _tree(module: str) -> ast.Module:
    path = _file(module)
    return ast.parse(path.read_text(), filename=str(path.relative_to(PACKAGE_DIR)))


@cache
def _module_imports(module: str) -> frozenset[str]:
    """The package modules a module imports anywhere (module level or in a function)."""
    return frozenset(_imported(module, _tree(module)))


def _package_of(module: str) -> list[str]:
    """The dotted parts of the package that holds ``module`` (a package holds itself)."""
    parts = module.split(".") if module else []
    return parts if _file(module).name == "__init__.py" else parts[:-1]


def _imported(module: str, node: ast.AST) -> set[str]:
    """The package modules a node of ``module`` imports (``from .x import y``,
    ``from ..x import y``, ``from . import x``): each as its dotted path below the package."""
    found = set()
    package = _package_of(module)
    for item in ast.walk(node):
        if not isinstance(item, ast.ImportFrom) or item.level == 0:
            continue
        base = package[: len(package) - (item.level - 1)]
        target = ".".join(base + (item.module.split(".") if item.module else []))
        found.add(target)
        found.update(f"{target}.{alias.name}".lstrip(".") for alias in item.names)
    return {m for m in found if _file(m) is not None}


@cache
def _module_level(module: str) -> set[str]:
    tree = _tree(module)
    return set().union(
        *(
            _imported(module, node)
            for node in tree.body
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
        )
    )


def _definitions(module: str) -> dict[str, ast.AST]:
    return {
        node.name: node
        for node in _tree(module).body
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
    }


def _function_closure(module: str, name: str) -> set[str]:
    """Imports of ``module.name`` and of the definitions of ``module`` it refers to."""
    definitions = _definitions(module)
    if name not in definitions:
        raise KeyError(f"{_file(module).relative_to(PACKAGE_DIR)} has no function or class {name!r}")
    seen, todo, imports = set(), [name], set()
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        node = definitions[current]
        imports |= _imported(module, node)
        todo += [n.id for n in ast.walk(node) if isinstance(n, ast.Name) and n.id in definitions]
    return imports


@cache
def _everything(module: str) -> frozenset[str]:
    """A library module and everything it imports anywhere, transitively."""
    seen, todo = set(), [module]
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        todo += sorted(_module_imports(current))
    return frozenset(seen)


def stage_sources(entry: str) -> list[str]:
    """The package source files that ``python -m inclpv`` runs for the stage ``entry``
    (``"MODULE.FUNCTION"``, a module of the workflow layer), as paths relative to the
    repository root (``src/inclpv/...``)."""
    name, function = entry.rsplit(".", 1)
    module = f"{STAGE_PACKAGE}.{name}"
    own = {*COMMAND_LINE, module}
    direct = own | _module_level(module) | _function_closure(module, function)
    direct |= set().union(*(_module_level(m) for m in COMMAND_LINE))
    modules = set().union(*(_everything(m) if m not in own else {m} for m in direct))
    packages = {".".join(m.split(".")[:k]) for m in modules for k in range(m.count(".") + 1)}
    root = PACKAGE_DIR.parents[1]
    folders = {_file(m).parent for m in modules if _file(m).name == "__init__.py"}
    templates = [path for folder in folders for path in folder.glob(TEMPLATES)]
    return sorted(str(path.relative_to(root)) for path in [*(_file(m) for m in modules | packages), *templates])


def package_digest(patterns: tuple[str, ...] = ("**/*.py", f"**/{TEMPLATES}")) -> str:
    """SHA-256 (16 hex digits) over the names and contents of the package's files that match
    ``patterns`` (relative to the package folder; by default its modules: what the answers
    of :func:`stage_sources` depend on)."""
    digest = hashlib.sha256()
    for path in sorted({path for pattern in patterns for path in PACKAGE_DIR.glob(pattern)}):
        digest.update(path.relative_to(PACKAGE_DIR).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


@cache
def _stored(cache_dir: str) -> tuple[Path, dict]:
    """The cache file for the package's current sources and its entries (none if absent or unreadable)."""
    path = Path(cache_dir) / f"code-dependencies-{package_digest()}.json"
    try:
        return path, json.loads(path.read_text())
    except (OSError, ValueError):
        return path, {}


def cached_stage_sources(entry: str, cache_dir: str | Path) -> list[str]:
    """:func:`stage_sources`, kept in ``cache_dir`` under the digest of the package's
    sources: a workflow parse (every Snakemake command) reads the answers instead of
    parsing every module again (0.3 s), and an edit of any module starts a new file.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     first, again = cached_stage_sources("stages.synthesis_stage", tmp), cached_stage_sources(
    ...         "stages.synthesis_stage", tmp)
    >>> first == again == stage_sources("stages.synthesis_stage")
    True
    """
    path, entries = _stored(str(cache_dir))
    if entry not in entries:
        entries[entry] = stage_sources(entry)
        store_cache(path, entries, "code-dependencies-*.json")
    return list(entries[entry])


def store_cache(path: Path, data, stale: str) -> None:
    """Write ``data`` as JSON to the cache file ``path`` (atomically), after removing the other
    files of its folder that match ``stale`` (the answers for other sources)."""
    from .artifacts import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    for old in path.parent.glob(stale):
        if old != path:
            old.unlink(missing_ok=True)
    atomic_write(path, json.dumps(data, indent=0, sort_keys=True).encode())
