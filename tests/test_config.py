"""Config validation: the shipped files load; every bad file gets one message that
names the file and the key; a new system needs nothing but a YAML file."""

import subprocess
import sys

import pytest
import yaml

from inclpv.design.generalized_plant import build_generalized_plant
from inclpv.errors import ConfigError
from inclpv.model.embedding import derive_embedding
from inclpv.model.nonlinear_plant import NonlinearPlant
from inclpv.workflow.config import load_global_config, load_system, load_systems

from .conftest import ROOT, SYSTEM_NAMES


def test_shipped_systems_load(specs):
    assert tuple(sorted(specs)) == tuple(sorted(SYSTEM_NAMES))
    duffing = specs["duffing"]
    assert duffing.states == ("q", "v")
    assert duffing.embeddings["incremental"].range == {"p": (0.0, 2.0)}
    assert duffing.scenarios["disturbed"].disturbance == pytest.approx((-32 / 3,))
    assert duffing.scenarios["disturbed"].reference == ((0.0, (0.0,)), (5.0, (0.5,)))
    assert duffing.input_names == ("F",) and duffing.output_names == ("q",)
    assert len(duffing.weights["W1"]) == 1 and duffing.static_W3() == pytest.approx([1.5])
    assert specs["disk"].parameters["J"] == pytest.approx(2.4e-4)
    assert specs["scorletti"].parameters["c"] == pytest.approx(49 / 18)


def test_the_metrics_settings_are_the_ones_the_reports_use(settings):
    """The reported settling times are 2 % settling times and the oscillations are over the
    last 30 % (a different band is a different table, not a detail)."""
    assert settings.metrics.settling_band == 0.02
    assert settings.metrics.oscillation_window == 0.3


def test_the_library_defaults_are_the_shipped_config(settings):
    """Every settings dataclass defaults to config/config.yaml's values: a script gets the
    pipeline's numbers without a config file, and neither can drift from the other."""
    from inclpv.workflow.config import (
        AnalysisSettings,
        EmbeddingSettings,
        MetricsSettings,
        SimulationSettings,
        SynthesisSettings,
        VelocitySettings,
    )

    assert EmbeddingSettings() == settings.embedding
    assert SynthesisSettings() == settings.synthesis
    assert AnalysisSettings() == settings.analysis
    assert SimulationSettings() == settings.simulation
    assert MetricsSettings() == settings.metrics
    assert VelocitySettings() == settings.velocity


def _edit(system_dir, edit, name="duffing"):
    path = system_dir / f"{name}.yaml"
    data = yaml.safe_load(path.read_text())
    edit(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _set(*keys, value):
    def edit(data):
        node = data
        for key in keys[:-1]:
            node = node[key]
        node[keys[-1]] = value

    return edit


def _delete(key):
    return lambda data: data.pop(key)


def _rename_dynamics(data):
    data["dynamics"]["w"] = data["dynamics"].pop("v")


BAD_SYSTEMS = [
    ("unknown top-level key", _set("gains", value=1), "(top level): unknown key ('gains' was unexpected)"),
    ("missing field", _delete("dynamics"), "'dynamics' is a required property"),
    ("bad type", _set("parameters", "m", value=[1.0]), "parameters.m: [1.0] is not a number or an expression string"),
    ("does not parse", _set("dynamics", "v", value="(-k1*q"), "dynamics.v: '(-k1*q' does not parse"),
    (
        "code in an expression",
        _set("dynamics", "v", value="__import__('os').getcwd()"),
        "dynamics.v: \"__import__('os').getcwd()\": attribute access is not allowed",
    ),
    (
        "range min > max",
        _set("embedding", "incremental", "range", "p", value=[2, 0]),
        "embedding.incremental.range.p: min 2 > max 0",
    ),
    ("state region min > max", _set("state_region", "q", value=[1, -1]), "state_region.q: min 1 > max -1"),
    (
        "unknown name",
        _set("embedding", "standard", "scheduling", "p", value="qq**2"),
        "embedding.standard.scheduling.p: 'qq**2': unknown name 'qq'",
    ),
    ("dynamics keys", _rename_dynamics, "dynamics: missing states ['v']; unknown states ['w']"),
    ("file name", _set("name", value="other"), "name: 'other' must equal the file name 'duffing'"),
    (
        "improper weight",
        _set("weights", "W1", value="s**2/(s + 1)"),
        "weights.W1: transfer function 's**2/(s + 1)' is improper",
    ),
    (
        "range keys",
        _set("embedding", "incremental", "range", value={"r": [0, 2]}),
        "embedding.incremental.range: missing scheduling variables ['p']; unknown scheduling variables ['r']",
    ),
    (
        "scheduling clashes with a state",
        _set("embedding", "incremental", "scheduling", value={"q": "q**2"}),
        "scheduling names ['q'] clash with states",
    ),
    (
        "reference order",
        _set("scenarios", "undisturbed", "reference", value=[[0, 0], [5, 1], [3, 0]]),
        "scenarios.undisturbed.reference: step times must increase strictly",
    ),
    ("weight missing", lambda d: d["weights"].pop("W3"), "weights: 'W3' is a required property"),
    ("state as a number", _set("states", value=["q", "v"]), "states: ['q', 'v'] is not of type 'object'"),
    # the several-channel keys (inputs, outputs, per-channel weights, levels, disturbances)
    (
        "the old single input key",
        lambda d: d.update(input={"name": "F"}),
        "(top level): unknown key ('input' was unexpected)",
    ),
    ("no outputs", _set("outputs", value=[]), "outputs: [] should be non-empty"),
    (
        "an output without expression",
        _set("outputs", value=[{"name": "q"}]),
        "outputs.0: 'expression' is a required property",
    ),
    (
        "duplicate output names",
        _set("outputs", value=[{"name": "y", "expression": "q"}, {"name": "y", "expression": "v"}]),
        "outputs: output names must be unique",
    ),
    ("an input clashes with a state", _set("inputs", value=[{"name": "q"}]), "name 'q' is both a state and an input"),
    (
        "weight channels",
        _set("weights", "W2", value=["(s + 40)/(s + 4000)", "1"]),
        "weights.W2: expected one entry per input (1 inputs), got 2",
    ),
    (
        "reference levels per output",
        _set("scenarios", "undisturbed", "reference", value=[[0, [0, 1]], [5, [1, 1]]]),
        "scenarios.undisturbed.reference[0][1]: expected one entry per output (1 outputs), got 2",
    ),
    (
        "disturbance per input",
        _set("scenarios", "disturbed", "disturbance", value=[1, 2]),
        "scenarios.disturbed.disturbance: expected one entry per input (1 inputs), got 2",
    ),
    (
        "saturation per input",
        _set("scenarios", "disturbed", "saturation", value=[1, 2]),
        "scenarios.disturbed.saturation: expected one entry per input (1 inputs), got 2",
    ),
    ("a negative saturation", _set("scenarios", "disturbed", "saturation", value=-1), "scenarios.disturbed.saturation"),
    ("a dynamic W3", _set("weights", "W3", value="1/(s + 1)"), None),
    # what the check can decide before a design: singular dynamics, unstable weights, undefined terms
    (
        "a zero mass",
        _set("parameters", "m", value=0.0),
        "dynamics.v: '(-k1*q - k2*q**3 - d*v + F)/m' is not finite with the file's parameters: it divides by "
        "zero (parameters equal to 0 in it: m)",
    ),
    (
        "a weight with a right half-plane pole",
        _set("weights", "W1", value="0.501*(s + 3)/(s - 2*pi)"),
        "weights.W1: '0.501*(s + 3)/(s - 2*pi)' has a pole at 6.283, in the closed right half-plane",
    ),
    (
        "a weight with an integrator",
        _set("weights", "W2", value="(s + 50)/s"),
        "weights.W2: '(s + 50)/s' has a pole at 0, in the closed right half-plane",
    ),
    (
        "a reference model with an unstable pole",
        _set("weights", "M", value="(s + 1)/(s - 1)"),
        "weights.M: '(s + 1)/(s - 1)' has a pole at 1, in the open right half-plane",
    ),
    (
        "a term undefined on the state region",
        _set("dynamics", "v", value="(-k1/q - d*v + F)/m"),
        "dynamics.v: 1.0*F - 0.2*v - 0.5/q is undefined at q = 0, v = 0",
    ),
    (
        "a removable singularity on the state region",
        _set("dynamics", "v", value="(-k1*sin(q)/q - d*v + F)/m"),
        "is undefined at q = 0, v = 0 (a point of state_region, the inputs 0): a term there divides by zero or "
        "leaves its domain (a removable singularity such as sin(q)/q is written sinc(q))",
    ),
    (
        "an output undefined on the state region",
        _set("outputs", value=[{"name": "y", "expression": "sqrt(q)"}]),
        "outputs[0].expression: sqrt(q) is undefined at q = -1.41421, v = -10",
    ),
]


@pytest.mark.parametrize("case, edit, message", BAD_SYSTEMS, ids=[c[0] for c in BAD_SYSTEMS])
def test_bad_system_file_is_refused_with_file_and_key(system_dir, case, edit, message):
    path = _edit(system_dir, edit)
    with pytest.raises(ConfigError) as info:
        spec = load_system(path)
        spec.static_W3()  # refused where it is used: the observer and the realized loops need a static W3
    text = str(info.value)
    message = message or "weights.W3[0]: the disturbance observer and the realized loops need a static W3"
    assert text.startswith(str(path)), text
    assert message in text, text


def test_yaml_syntax_error_names_line(system_dir):
    path = system_dir / "duffing.yaml"
    path.write_text(path.read_text().replace("  m: 1.0", "  m: [1.0"))
    with pytest.raises(ConfigError, match=r"duffing.yaml: not valid YAML \(line \d+"):
        load_system(path)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d.update(colour="blue"), "unknown key ('colour' was unexpected)"),
        (lambda d: d["embedding"].update(verify_samples="many"), "embedding.verify_samples: 'many' is not of type"),
        (lambda d: d["embedding"].pop("seed"), "embedding: 'seed' is a required property"),
        (
            lambda d: d["simulation"].update(divergence_bound=0.5),
            "simulation.divergence_bound: 0.5 is less than or equal",
        ),
        (
            lambda d: d["synthesis"]["recovery"].update(backoffs=[-0.1]),
            "synthesis.recovery.backoffs.0: -0.1 is less than",
        ),
        (
            lambda d: d["synthesis"]["recovery"].pop("coupling_ratios"),
            "synthesis.recovery: 'coupling_ratios' is a required property",
        ),
        (lambda d: d["analysis"].update(sampled_points=0), "analysis.sampled_points: 0 is less than the minimum"),
    ],
)
def test_bad_global_config_is_refused(tmp_path, edit, message):
    data = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    edit(data)
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_global_config(path)


def test_cli_reports_one_line_and_exit_code(system_dir, tmp_path):
    _edit(system_dir, _set("embedding", "incremental", "range", "p", value=[2, 0]))
    data = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    data["systems_dir"] = str(system_dir)
    config = tmp_path / "config.yaml"
    config.write_text(yaml.safe_dump(data))
    run = subprocess.run(
        [sys.executable, "-m", "inclpv", "--config", str(config), "check-config"], capture_output=True, text=True
    )
    assert run.returncode == 1
    assert "Traceback" not in run.stderr
    assert run.stderr.strip().splitlines() == [
        f"inclpv check-config: error: {system_dir / 'duffing.yaml'}: embedding.incremental.range.p: min 2 > max 0"
    ]


PENDULUM = """
name: pendulum
title: Damped pendulum (a system added by a YAML file only)
parameters: {g: 9.81, l: 0.5, b: 0.3}
states:
  phi: {unit: rad}
  w: {unit: rad/s}
inputs: [{name: tq}]
outputs: [{name: phi, expression: phi}]
dynamics:
  phi: w
  w: -g/l*sin(phi) - b*w + tq
state_region: {phi: [-pi, pi], w: [-10, 10]}
embedding:
  incremental: {scheduling: {p: cos(phi)}, range: {p: [-1, 1]}}
  standard: {scheduling: {p: sinc(phi)}, range: {p: [0, 1]}}
weights: {W1: 0.5*(s + 4)/(s + pi), W2: (s + 40)/(s + 4000), W3: 0.5, M: (s + pi)/s}
observer: {decay_rate: 20}
targets: {gamma: {}}
scenarios:
  undisturbed: {horizon: 10, reference: [[0, 0], [1, 0.5]], disturbance: 0}
"""


def test_new_system_needs_only_a_yaml_file(system_dir, settings):
    (system_dir / "pendulum.yaml").write_text(PENDULUM)
    specs = load_systems(system_dir)
    assert "pendulum" in specs
    plant = NonlinearPlant.from_spec(specs["pendulum"])
    for kind in ("standard", "incremental"):
        model = derive_embedding(plant, kind, settings.embedding)
        assert model.A[0, 1, 0] == pytest.approx(-9.81 / 0.5)
        assert model.range_covered
        assert build_generalized_plant(specs["pendulum"], model).A.shape == (2, 5, 5)
