"""The Snakemake lint check: every lint but the declined one fails ``make lint``."""

import subprocess

import pytest

from inclpv.workflow import rule_lint

CONDA = "Specify a conda environment or container for each rule."
REPORT = f"""Lints for rule a (line 7, workflow/rules/a.smk):
    * {CONDA}:
      This way, the used software for each specific step is documented.

Lints for rule b (line 9, workflow/rules/b.smk):
    * No log directive defined:
      Without a log directive, all output will be printed to the terminal.
    * {CONDA}:
      This way, ...
"""


def test_parse_lints_reads_every_item_with_its_place():
    lints = rule_lint.parse_lints(REPORT)
    assert [(lint.where, lint.title) for lint in lints] == [
        ("rule a (line 7, workflow/rules/a.smk)", CONDA),
        ("rule b (line 9, workflow/rules/b.smk)", "No log directive defined"),
        ("rule b (line 9, workflow/rules/b.smk)", CONDA),
    ]


def _snakemake_reports(monkeypatch, stderr, returncode=1):
    def run(command, **kwargs):
        assert command[1:4] == ["-m", "snakemake", "--lint"]
        return subprocess.CompletedProcess(command, returncode, stdout="", stderr=stderr)

    monkeypatch.setattr(rule_lint.subprocess, "run", run)


def test_main_fails_on_a_lint_it_does_not_decline(monkeypatch, capsys):
    _snakemake_reports(monkeypatch, REPORT)
    assert rule_lint.main() == 1
    out = capsys.readouterr().out
    assert "rule b (line 9, workflow/rules/b.smk): No log directive defined" in out
    assert "1 lint(s) to fix, 2 declined" in out


def test_main_passes_when_only_the_declined_lint_remains(monkeypatch):
    report = REPORT.replace("    * No log directive defined:\n", "")
    _snakemake_reports(monkeypatch, report)
    assert rule_lint.main() == 0


@pytest.mark.parametrize("stderr", ["", "SyntaxError in workflow/rules/a.smk"])
def test_main_fails_when_snakemake_fails_without_a_report(monkeypatch, capsys, stderr):
    _snakemake_reports(monkeypatch, stderr)
    assert rule_lint.main() == 1
    assert (stderr or "failed with status 1") in capsys.readouterr().err
