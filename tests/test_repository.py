"""What a newcomer reads: the README is the front door, and no file of the repository narrates
how the work went (history belongs in CHANGELOG.md and the commits) or cites notes outside it."""

import re
import subprocess

import pytest

from .conftest import ROOT

#: Words of a development diary: which stretch of work a number came from, dates, "today",
#: "this machine", issue numbers a user cannot see, a design note that is not in the repository.
#: (The words are assembled, so that this file does not match the checks it makes.)
_STRETCH = "sess" + "ions?"
HISTORY = re.compile(
    r"\b(first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|eleventh|twelfth|thirteenth|"
    rf"fourteenth|fifteenth|\d+(st|nd|rd|th)) {_STRETCH}\b"
    rf"|\b(this|that|the|each|every|a|one|next|last|previous|earlier|later|per) {_STRETCH}\b"
    r"|this machine|\btoday\b|\byesterday\b|\bissues? #?\d+\b|" + "design" + r"\.md|\b20\d\d-\d\d-\d\d\b",
    re.IGNORECASE,
)

#: Where history and generated pins belong.
EXEMPT = {"CHANGELOG.md", "environment.lock", "tests/test_repository.py"}


def history_lines(files) -> list[str]:
    """``path:line: text`` of every line of ``files`` (path -> text) that narrates the development."""
    return [
        f"{path}:{number}: {line.strip()}"
        for path, text in files.items()
        for number, line in enumerate(text.splitlines(), 1)
        if HISTORY.search(line)
    ]


def _tracked() -> dict[str, str]:
    names = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True).stdout.split()
    if not names:
        pytest.skip("not a git checkout")
    files = {}
    for name in names:
        path = ROOT / name
        if name in EXEMPT or not path.is_file():
            continue
        try:
            files[name] = path.read_text()
        except UnicodeDecodeError:
            continue
    return files


def test_no_file_narrates_the_development():
    assert history_lines(_tracked()) == []


@pytest.mark.parametrize(
    "line",
    [
        "measured on 2026-12-17 with the pinned kernels",
        "(the ninth " + "sess" + "ion's generated vector field)",
        "the gain table of this " + "sess" + "ion",
        "on this " + "machine to" + "day: 17.5 s",
        "the targets of " + "issue" + " 13",
        "reconstructed in " + "design" + ".md section 2",
    ],
)
def test_the_check_sees_a_diary_line(line):
    assert history_lines({"README.md": "fine\n" + line + "\n"}) == [f"README.md:2: {line}"]


@pytest.mark.parametrize(
    "line",
    [
        'scope="' + "sess" + 'ion"',
        "def hook(" + "sess" + "ion, config, items):",
        "before its Jupyter " + "sess" + "ion has a kernel",
        "the closed-loop incremental gain (Theorem 8)",
    ],
)
def test_the_check_leaves_code_and_the_method_alone(line):
    assert history_lines({"x.py": line}) == []


def test_the_readme_is_the_front_door():
    """Under 200 lines, starting with the two commands; the library example and the docs'
    entry point in it."""
    text = (ROOT / "README.md").read_text()
    lines = text.splitlines()
    assert len(lines) < 200
    commands = re.search(r"```sh\n(.*?)```", text, re.S).group(1)
    assert text.index("```sh") < 200 and [c.split()[:2] for c in commands.strip().splitlines()] == [
        ["make", "replicate"],
        ["make", "test"],
    ]
    assert "## Use as a library" in text and "docs/index.md" in text


def test_the_readme_links_exist():
    text = (ROOT / "README.md").read_text()
    targets = re.findall(r"\]\(([^)#]+)\)", text)
    assert targets
    missing = [t for t in targets if not t.startswith("http") and not (ROOT / t).exists()]
    assert missing == []


def _make(workdir, *args) -> str:
    run = subprocess.run(["make", *args], cwd=workdir, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return run.stdout


def _makefile_copy(tmp_path):
    import os
    import shutil
    import time

    for name in ("Makefile", "pyproject.toml", "environment.lock"):
        shutil.copy2(ROOT / name, tmp_path / name)
    (tmp_path / ".venv").mkdir()
    past = time.time() - 100
    for name in ("environment.lock", "pyproject.toml"):
        os.utime(tmp_path / name, (past, past))
    for stamp in (".inclpv-locked", ".inclpv-installed"):
        (tmp_path / ".venv" / stamp).touch()
    return tmp_path


def test_an_edited_pyproject_reinstalls_the_package_without_rebuilding_the_environment(tmp_path):
    workdir = _makefile_copy(tmp_path)
    assert "pip install" not in _make(workdir, "-n", "test")  # up to date: nothing to install
    (workdir / "pyproject.toml").touch()
    plan = _make(workdir, "-n", "test")
    assert "install --quiet --no-deps --no-build-isolation -e ." in plan and "rm -rf .venv" not in plan
    (workdir / "environment.lock").touch()
    plan = _make(workdir, "-n", "test")
    assert "rm -rf .venv" in plan and "-r environment.lock" in plan  # a new lock: a new environment


def test_make_clean_removes_everything_a_run_wrote(tmp_path):
    workdir = _makefile_copy(tmp_path)
    results = workdir / "results"
    for folder in (
        "embedding/duffing",
        "synthesis",
        "certificates/disk",
        "simulation",
        "tables",
        "figures",
        "logs",
        "sweep",
        "incremental_gain",
        "benchmarks",
        "notebooks",
    ):
        (results / folder).mkdir(parents=True)
        (results / folder / "artifact").write_text("x")
    (results / "replication.md").write_text("x")
    (results / "README.md").write_text("kept")
    for folder in (".snakemake/inclpv", "build/docs"):
        (workdir / folder).mkdir(parents=True)
    _make(workdir, "clean")
    assert [p.name for p in results.iterdir()] == ["README.md"]
    assert not (workdir / ".snakemake").exists() and not (workdir / "build").exists()


def test_one_version_the_changelog_and_the_license_agree():
    """The installed package's version (from its metadata) is pyproject.toml's and the
    latest CHANGELOG entry's; the LICENSE file is the license pyproject.toml names."""
    import tomllib
    from importlib.metadata import version

    import inclpv

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    latest = re.search(r"^## (\S+)", (ROOT / "CHANGELOG.md").read_text(), re.M).group(1)
    assert inclpv.__version__ == version("inclpv") == project["version"] == latest
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]
    assert (ROOT / "LICENSE").read_text().startswith("MIT License\n")


def test_no_test_cites_an_issue():
    """A test says what it checks, not which ticket asked for it."""
    cites = re.compile(r"\(issue\b|\bissue:|\bthe \w+ issue\b", re.IGNORECASE)
    hits = [
        f"{path.name}:{number}"
        for path in sorted((ROOT / "tests").glob("*.py"))
        if path.name != "test_repository.py"
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if cites.search(line)
    ]
    assert hits == []


def test_every_mutation_defect_applies_to_the_code_it_names():
    """A defect whose text is no longer in its file would pass ``make mutation`` unseen."""
    from tests.mutation import DEFECTS

    counts = {defect.name: (ROOT / defect.path).read_text().count(defect.old) for defect in DEFECTS}
    assert {name: count for name, count in counts.items() if count != 1} == {}
    assert len(counts) == len(DEFECTS)  # names are unique
