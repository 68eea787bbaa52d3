"""The Snakemake workflow end to end, in a copy of the repository: it builds every
artifact, reruns exactly what a change touches, and refuses a bad config with
one readable message."""

import shutil
import time

import pytest

from inclpv.workflow.artifacts import read_artifact

from .conftest import ROOT, SYSTEM_NAMES, snakemake


@pytest.fixture(scope="module")
def workdir(pipeline):
    return pipeline


def test_full_run_builds_every_artifact(workdir):
    for system in SYSTEM_NAMES:
        for kind in ("standard", "incremental"):
            art = read_artifact(workdir / "results" / "embedding" / system / f"{kind}.npz", stage="embedding")
            assert art.data["A"].shape == (2, 5, 5)
            assert art.meta["info"]["verification"]["symbolic"]
            read_artifact(workdir / "results" / "synthesis" / system / f"{kind}.npz", stage="synthesis")
            read_artifact(workdir / "results" / "certificates" / system / f"{kind}.npz", stage="certificate")
            for scenario in ("undisturbed", "disturbed"):
                read_artifact(
                    workdir / "results" / "simulation" / system / scenario / f"{kind}.csv", stage="simulation"
                )
        read_artifact(workdir / "results" / "synthesis" / system / "observer.npz", stage="observer")
    table = read_artifact(workdir / "results" / "tables" / "embedding.csv").data
    assert len(table) == 6
    assert len(read_artifact(workdir / "results" / "tables" / "gamma.csv").data) == 6
    assert len(read_artifact(workdir / "results" / "tables" / "metrics.csv").data) == 12
    assert (workdir / "results" / "tables" / "embedding.md").read_text().startswith("| system")


def test_rerun_has_nothing_to_do(workdir):
    assert "Nothing to be done" in snakemake(workdir, "-n").stdout


def copy_of_the_run(workdir, tmp_path):
    """A copy of a finished run with its Snakemake metadata: edits to it leave the shared run intact."""
    copy = tmp_path / "repo"
    shutil.copytree(workdir, copy, ignore=shutil.ignore_patterns(".snakemake"))
    shutil.copytree(workdir / ".snakemake", copy / ".snakemake", ignore=shutil.ignore_patterns("locks"))
    return copy


def test_changing_one_system_reruns_only_that_system(workdir, tmp_path):
    copy = copy_of_the_run(workdir, tmp_path)
    time.sleep(1.1)
    path = copy / "config" / "systems" / "disk.yaml"
    path.write_text(path.read_text() + "# edited\n")  # content, not just mtime: snakemake checksums inputs
    plan = snakemake(copy, "-n", "--printshellcmds").stdout
    assert "--system disk" in plan
    assert "--system duffing" not in plan and "--system scorletti" not in plan
    assert "embedding-table" in plan


def test_bad_config_stops_with_one_message(workdir, tmp_path):
    bad = tmp_path / "repo"
    shutil.copytree(workdir, bad, ignore=shutil.ignore_patterns("results", ".snakemake"))
    path = bad / "config" / "systems" / "duffing.yaml"
    path.write_text(path.read_text().replace("range: {p: [0, 2]}", "range: {p: [2, 0]}", 1))
    run = snakemake(bad, "-n", check=False)
    assert run.returncode != 0
    output = run.stdout + run.stderr
    assert "Traceback" not in output
    assert (
        "inclpv: configuration error: config/systems/duffing.yaml: embedding.incremental.range.p: min 2 > max 0"
        in output
    )


def test_a_plotting_option_reruns_only_the_figures(workdir, tmp_path):
    copy = copy_of_the_run(workdir, tmp_path)
    config = copy / "config" / "config.yaml"
    config.write_text(config.read_text().replace("dpi: 200", "dpi: 150"))
    plan = snakemake(copy, "-n", "--printshellcmds").stdout
    shell = [line for line in plan.splitlines() if "-m inclpv" in line]
    assert shell and all(" -m inclpv figure " in line or " -m inclpv replication " in line for line in shell), plan


def test_the_html_report_builds(workdir, tmp_path):
    copy = copy_of_the_run(workdir, tmp_path)
    snakemake(copy, "--report", "results/report.html")
    html = (copy / "results" / "report.html").read_text(errors="ignore")
    assert "duffing_disturbed" in html and "gamma.csv" in html


def _planned_stages(copy) -> set[str]:
    from inclpv.workflow.jobserver import stage_of

    plan = snakemake(copy, "-n", "--printshellcmds").stdout
    return {stage_of(line.split(" -m inclpv ")[1].split()) for line in plan.splitlines() if " -m inclpv " in line}


@pytest.mark.parametrize(
    "module, runs, not_runs",
    [
        # design/synthesis.py is run by the design job (and what reads its artifacts), not by Table I
        ("design/synthesis", {"design"}, {"table-one"}),
        # loop/simulation.py by the simulation jobs, not by the design jobs they read
        ("loop/simulation", {"simulations"}, {"design", "table-one"}),
        # loop/metrics.py only by the metrics stage (and what reads its table)
        ("loop/metrics", {"metrics", "replication"}, {"design", "simulations", "embedding-table", "gamma-table"}),
    ],
)
def test_editing_a_module_reruns_exactly_the_stages_that_run_it(workdir, tmp_path, module, runs, not_runs):
    from inclpv.workflow.code_dependencies import stage_sources

    assert f"src/inclpv/{module}.py" in stage_sources(f"stages.{next(iter(sorted(runs - {'replication'})))}_stage")
    for stage in not_runs:
        assert f"src/inclpv/{module}.py" not in stage_sources(
            {"table-one": "report.table_one_stage"}.get(stage, f"stages.{stage.replace('-', '_')}_stage")
        )
    copy = copy_of_the_run(workdir, tmp_path)
    time.sleep(1.1)
    path = copy / "src" / "inclpv" / f"{module}.py"
    assert path.is_file(), path
    path.write_text(path.read_text() + "\n# edited\n")
    planned = _planned_stages(copy)
    assert runs <= planned and not planned & not_runs, planned


def test_the_stored_stage_sources_follow_every_edit(tmp_path, monkeypatch):
    """``cached_stage_sources`` (what the workflow's parse uses) answers from its file while
    the package's sources are unchanged, and an edit that adds an import gives the new
    answer from a new file, the old one removed."""
    import shutil

    from inclpv.workflow import code_dependencies

    package = tmp_path / "src" / "inclpv"
    shutil.copytree(code_dependencies.PACKAGE_DIR, package, ignore=shutil.ignore_patterns("__pycache__", "schemas"))
    monkeypatch.setattr(code_dependencies, "PACKAGE_DIR", package)
    caches = (
        code_dependencies._tree,
        code_dependencies._module_imports,
        code_dependencies._module_level,
        code_dependencies._everything,
        code_dependencies._stored,
    )

    def fresh(entry):  # a new process: nothing in memory, only the file
        for cached in caches:
            cached.cache_clear()
        return code_dependencies.cached_stage_sources(entry, tmp_path / "cache")

    entry = "stages.gamma_table_stage"
    assert fresh(entry) == code_dependencies.stage_sources(entry)
    assert "src/inclpv/workflow/figures.py" not in fresh(entry)
    (stored,) = (tmp_path / "cache").glob("code-dependencies-*.json")
    stored.write_text(stored.read_text().replace("src/inclpv/workflow/stages.py", "src/inclpv/read-from-the-file.py"))
    assert "src/inclpv/read-from-the-file.py" in fresh(entry)  # unchanged sources: the file answers
    stages = package / "workflow" / "stages.py"
    text = stages.read_text()
    head, body = text.split("def gamma_table_stage(", 1)  # the import goes into the entry's own function
    stages.write_text(
        head
        + "def gamma_table_stage("
        + body.replace(
            "    import pandas as pd\n",
            "    import pandas as pd\n\n    from .figures import PAPER_FIGURES  # noqa: F401\n",
            1,
        )
    )
    assert "src/inclpv/workflow/figures.py" in fresh(entry)  # the edit is seen
    assert [p.name for p in (tmp_path / "cache").glob("*.json")] != [stored.name]
    assert len(list((tmp_path / "cache").glob("*.json"))) == 1


def test_the_remembered_system_validation_follows_every_edit(tmp_path, monkeypatch):
    """``workflow_systems`` (what the workflow's parse uses) gives each system's name, file,
    scenarios and gain section as ``load_systems`` does; it answers from its file while the
    system files and the package are unchanged, and validates anew after an edit of a system
    file (an invalid one refused with load_systems' message) or of the package's schemas."""
    import shutil

    from inclpv.errors import ConfigError
    from inclpv.workflow import code_dependencies
    from inclpv.workflow.config import load_systems
    from inclpv.workflow.workflow_systems import workflow_systems

    systems, cache = tmp_path / "systems", tmp_path / "cache"
    shutil.copytree(ROOT / "config" / "systems", systems)
    package = tmp_path / "src" / "inclpv"
    shutil.copytree(code_dependencies.PACKAGE_DIR, package, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(code_dependencies, "PACKAGE_DIR", package)
    entries = workflow_systems(systems, cache)
    specs = load_systems(systems)
    assert list(entries) == list(specs) == ["disk", "duffing", "scorletti"]
    for name, spec in specs.items():
        entry = entries[name]
        assert (entry.path, entry.scenarios, entry.incremental_gain) == (
            spec.path,
            tuple(spec.scenarios),
            spec.incremental_gain is not None,
        )
    (stored,) = cache.glob("systems-*.json")
    stored.write_text(stored.read_text().replace('"undisturbed"', '"read-from-the-file"'))
    assert "read-from-the-file" in workflow_systems(systems, cache)["duffing"].scenarios  # unchanged: the file answers

    duffing = systems / "duffing.yaml"
    valid = duffing.read_text()
    duffing.write_text(valid.replace("dynamics:", "dynamics:\n  qq_unknown: 1", 1))
    with pytest.raises(ConfigError, match="duffing.yaml: dynamics"):
        workflow_systems(systems, cache)
    duffing.write_text(valid + "\n# edited\n")
    assert workflow_systems(systems, cache) == entries  # validated anew: the planted answer is gone
    assert [p.name for p in cache.glob("systems-*.json")] != [stored.name] and len(list(cache.glob("*.json"))) == 1

    (fresh,) = cache.glob("systems-*.json")
    fresh.write_text(fresh.read_text().replace('"undisturbed"', '"read-from-the-file"'))
    schema = package / "schemas" / "system.schema.yaml"
    schema.write_text(schema.read_text() + "\n# edited\n")
    assert workflow_systems(systems, cache) == entries  # a schema edit validates anew
    (fresh,) = cache.glob("systems-*.json")
    fresh.write_bytes(b"\x00 not json")
    assert workflow_systems(systems, cache) == entries  # nor is an unreadable file an answer


def test_stage_sources_follow_the_imports():
    """Derived from the imports: the synthesis stage runs the controller and the analysis (for
    its lower bound), not the figures or the simulation; the figures run no solver module."""
    from inclpv.workflow.code_dependencies import stage_sources

    synthesis = set(stage_sources("stages.synthesis_stage"))
    assert {
        "src/inclpv/design/synthesis.py",
        "src/inclpv/design/controller.py",
        "src/inclpv/design/analysis.py",
        "src/inclpv/model/embedding.py",
        "src/inclpv/__main__.py",
    } <= synthesis
    assert (
        not {"src/inclpv/workflow/figures.py", "src/inclpv/loop/simulation.py", "src/inclpv/design/observer.py"}
        & synthesis
    )
    design = set(stage_sources("stages.design_stage"))
    assert (
        synthesis | set(stage_sources("stages.observer_stage")) | set(stage_sources("stages.embedding_stage")) <= design
    )
    assert (
        not {"src/inclpv/workflow/figures.py", "src/inclpv/loop/simulation.py", "src/inclpv/control/realization.py"}
        & design
    )
    figure = set(stage_sources("figures.paper_figure_stage"))
    assert (
        "src/inclpv/workflow/figures.py" in figure
        and not {"src/inclpv/design/synthesis.py", "src/inclpv/model/nonlinear_plant.py"} & figure
    )
    with pytest.raises(KeyError, match="no function or class 'nothing'"):
        stage_sources("stages.nothing")
