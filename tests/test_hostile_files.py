"""System files no one wrote by hand (hypothesis, derandomized): variants of the shipped Duffing
file with any parameter values, any first-order weights and added terms in the dynamics. Each
is either refused by the check with one message that starts with the file and names the key,
or accepted; an accepted file either designs or ends in one of inclpv's errors, never in
another exception. Where the rule is known exactly (a weight's pole in the closed right
half-plane), the check follows it exactly."""

import math

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import inclpv
from inclpv.errors import ConfigError, InclpvError
from inclpv.model.system_definition import SHIPPED, load_system

#: The same examples on every run (no random seed, no example database): a failure in CI is
#: a failure on the developer's machine.
PROPERTIES = {
    "derandomize": True,
    "database": None,
    "deadline": None,
    "suppress_health_check": [HealthCheck.function_scoped_fixture],
}
DUFFING = yaml.safe_load((SHIPPED / "systems" / "duffing.yaml").read_text())


def _write(tmp_path, edit) -> str:
    data = yaml.safe_load(yaml.safe_dump(DUFFING))
    edit(data)
    path = tmp_path / "duffing.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _design(spec) -> None:
    """The standard design of an accepted file: a result or one of inclpv's errors."""
    model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    result = inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
    assert result.gamma >= result.gamma_opt > 0


def _outcome(path, design: bool) -> str:
    """``refused`` (a ConfigError naming the file), ``error`` (an accepted file whose design ends
    in an InclpvError naming the system), or ``designed``; any other exception fails the test."""
    try:
        spec = load_system(path)
    except ConfigError as err:
        assert str(err).startswith(f"{path}: "), err
        event("refused")
        return "refused"
    if not design:
        return "accepted"
    try:
        _design(spec)
    except InclpvError as err:
        assert "duffing" in str(err), err
        event(f"error: {type(err).__name__}")
        return "error"
    event("designed")
    return "designed"


FINITE = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(**PROPERTIES, max_examples=8)
@given(name=st.sampled_from(["m", "k1", "k2", "d"]), value=st.one_of(FINITE, st.just(0.0)))
def test_any_parameter_value_is_refused_by_name_or_designs_or_errs_cleanly(tmp_path, name, value):
    _outcome(_write(tmp_path, lambda d: d["parameters"].update({name: value})), design=True)


@settings(**PROPERTIES, max_examples=6)
@given(name=st.sampled_from(["m", "k1", "k2", "d"]), value=st.sampled_from([math.nan, math.inf, -math.inf]))
def test_a_parameter_that_is_not_finite_is_refused_by_its_key(tmp_path, name, value):
    path = _write(tmp_path, lambda d: d["parameters"].update({name: value}))
    with pytest.raises(ConfigError) as info:
        load_system(path)
    assert str(info.value).startswith(f"{path}: parameters.{name}"), info.value


@settings(**PROPERTIES, max_examples=40)
@given(
    weight=st.sampled_from(["W1", "W2", "M"]),
    gain=st.floats(min_value=0.01, max_value=100),
    pole=st.one_of(st.floats(min_value=-100, max_value=100), st.just(0.0)),
    offset=st.floats(min_value=0.01, max_value=50),
)
def test_a_first_order_weight_is_refused_exactly_when_its_pole_is_not_stable(tmp_path, weight, gain, pole, offset):
    """``gain (s + zero)/(s + pole)``, its zero ``offset`` away (no cancellation): the pole is at
    -pole; W1 and W2 need it in the open left half-plane, M (the reference model) in the closed
    one. The message names the weight and the pole."""
    zero = pole + offset
    path = _write(tmp_path, lambda d: d["weights"].update({weight: f"{gain!r}*(s + {zero!r})/(s + {pole!r})"}))
    unstable = -pole > 0 if weight == "M" else -pole >= 0
    event("unstable" if unstable else "stable")
    if unstable:
        with pytest.raises(ConfigError) as info:
            load_system(path)
        assert str(info.value).startswith(f"{path}: weights.{weight}"), info.value
        assert "has a pole at" in str(info.value) and "a weight must be stable" in str(info.value)
    else:
        assert load_system(path).name == "duffing"


TERMS = [
    "1/q",
    "1/(q - 0.5)",
    "sqrt(q)",
    "sqrt(q + 1)",
    "log(q + 2)",
    "q/(v - 20)",
    "sin(q)/q",
    "exp(q)",
    "q*v",
    "tan(q)",
]


@settings(**PROPERTIES, max_examples=12)
@given(term=st.sampled_from(TERMS), size=st.floats(min_value=1e-3, max_value=10), sign=st.sampled_from([-1.0, 1.0]))
def test_a_term_added_to_the_dynamics_is_refused_or_errs_cleanly(tmp_path, term, size, sign):
    """A term the region cannot take (undefined at the centre or a corner) is refused by the
    check; one the embedding cannot represent ends in the embedding's error; none breaks."""
    weight = sign * size
    path = _write(tmp_path, lambda d: d["dynamics"].update(v=f"{d['dynamics']['v']} + {weight!r}*({term})"))
    outcome = _outcome(path, design=True)
    if term in ("1/q", "sqrt(q)", "sin(q)/q"):  # undefined at q = 0 or at q < 0, both in the region
        assert outcome == "refused"
