"""The docstring examples of the public modules run (doctest) and say what they show."""

import doctest
import importlib

import pytest

import inclpv

MODULES = sorted(set(inclpv._EXPORTS.values()) | {"signals", "code_dependencies"})


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name, monkeypatch):
    monkeypatch.chdir(__import__("pathlib").Path(__file__).resolve().parents[1])  # examples name repository files
    module = importlib.import_module(f"inclpv.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    if name in WITH_EXAMPLES:  # these modules' entry points carry runnable examples
        assert result.attempted > 0


WITH_EXAMPLES = {"config", "systems", "embedding", "plant", "synthesis", "analysis", "observer", "realization",
                 "signals"}


def test_the_entry_points_have_examples():
    finder = doctest.DocTestFinder()
    for name in ("system", "parameter_grid"):
        (test, *_) = [t for t in finder.find(getattr(inclpv, name)) if t.examples]
        assert test.examples


def test_public_names_resolve_and_unknown_ones_fail_clearly():
    for name in inclpv.__all__:
        assert getattr(inclpv, name) is not None
    with pytest.raises(AttributeError, match="module 'inclpv' has no attribute 'nothing'"):
        inclpv.nothing
