"""The command line's table of subcommands: every row's call binds to its stage function with
arguments its subparser defines, and a stage's error ends the process with one line."""

import argparse
import inspect

import pytest

from inclpv.workflow import cli, figures

CALLS = [command for command in cli.COMMANDS if isinstance(command.run, cli.StageCall)]


def _destinations(name: str) -> set[str]:
    (sub,) = [action for action in cli.parser()._actions if isinstance(action, argparse._SubParsersAction)]
    return {action.dest for action in sub.choices[name]._actions} | {"config", "resources"}


def test_the_table_names_every_subcommand_once():
    names = [command.name for command in cli.COMMANDS]
    assert len(names) == len(set(names)) and "figure" in names and len(CALLS) >= 20


@pytest.mark.parametrize("command", CALLS, ids=lambda command: command.name)
def test_each_call_binds_to_its_stage_with_the_subcommands_arguments(command):
    call = command.run
    assert set(call.fields) <= _destinations(command.name)
    inspect.signature(call.target()).bind(*call.fields)  # raises on a wrong count


@pytest.mark.parametrize("kind", list(cli.FIGURES))
def test_each_figure_kind_has_its_stage_and_arguments(kind):
    stage = getattr(figures, f"{kind.replace('-', '_')}_figure_stage")
    assert list(inspect.signature(stage).parameters) == [*cli.FIGURES[kind], "options", "output"]


def test_an_argument_reaches_its_stage_by_name(monkeypatch):
    seen = {}
    monkeypatch.setattr(
        "inclpv.workflow.stages.sampling_point_stage", lambda *values: seen.setdefault("values", values)
    )
    argv = ["--config", "c.yaml", "sampling-point", "--system", "disk", "--ts", "0.005"]
    assert cli.main([*argv, "--results", "r", "--output", "o.json"]) == 0
    assert seen["values"] == ("c.yaml", "disk", 0.005, "r", "o.json")


def test_a_stage_error_is_one_line_and_status_one(capsys):
    assert cli.main(["embedding", "--system", "duffing"]) == 1
    assert capsys.readouterr().err == "inclpv embedding: error: embedding: give --kind and --output (or --explain)\n"
