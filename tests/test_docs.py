"""The docstring examples of the public modules run (doctest) and say what they show."""

import doctest
import importlib

import pytest

import inclpv

MODULES = sorted(set(inclpv._EXPORTS.values()) | {"names", "code_dependencies", "snakemake_workarounds", "solvers"})


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name, monkeypatch):
    monkeypatch.chdir(__import__("pathlib").Path(__file__).resolve().parents[1])  # examples name repository files
    module = importlib.import_module(f"inclpv.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    if name != "code_dependencies":  # every module of the public API carries runnable examples
        assert result.attempted > 0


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


# --------------------------------------------------------------------------- the API reference

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def _sphinx(source, out, *extra):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", *extra,
                           str(source), str(out)], capture_output=True, text=True, cwd=ROOT)


def test_the_api_reference_builds_without_warnings(tmp_path):
    """``make docs``: Sphinx autodoc with numpydoc's validation, every warning an error."""
    run = _sphinx(ROOT / "docs", tmp_path / "html")
    assert run.returncode == 0, run.stderr
    page = (tmp_path / "html" / "api.html").read_text()
    for name in inclpv.__all__:  # every public name has its entry
        if name != "__version__":
            assert f'id="inclpv.{name}"' in page, name


def test_the_api_reference_fails_on_an_undocumented_parameter(tmp_path):
    """The validation is live: a function whose docstring lacks a parameter and an Examples
    section fails the same build configuration."""
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "sample_module.py").write_text(
        'def gain(plant, gamma):\n    """A gain.\n\n    Parameters\n    ----------\n    plant : object\n'
        '        The plant.\n\n    Returns\n    -------\n    float\n        The gain.\n    """\n')
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(tmp_path / 'src')!r})\n" + (ROOT / "docs" / "conf.py").read_text())
    (tmp_path / "docs" / "index.rst").write_text("Sample\n======\n\n.. autofunction:: sample_module.gain\n")
    run = _sphinx(tmp_path / "docs", tmp_path / "html")
    assert run.returncode != 0
    assert "PR01" in run.stderr and "gamma" in run.stderr and "EX01" in run.stderr
