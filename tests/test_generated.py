"""The closed loop's generated vector field (inclpv.loop.generated) is the loop's own: the same
numbers as the numpy evaluation on every kind of controller of the paper's systems, at
states that take every branch (saturation, the path integral's small-step quadrature,
Piecewise dynamics); a loop with no symbolic form, or a point where the generated code fails,
is evaluated by numpy; and the simulation's CVODE integration is accurate."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp

from inclpv.design.observer import design_observer
from inclpv.loop.generated import generate
from inclpv.loop.simulation import LoopInputs, build_closed_loop, simulate
from inclpv.model.pointcode import POINT_ERRORS, clip, lambdify_point

SYSTEMS = ("duffing", "disk", "scorletti")
KINDS = ("standard", "incremental", "velocity")


@pytest.fixture(scope="module")
def observers(specs, models):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {
            name: design_observer(
                models[name, "incremental"], specs[name].static_W3(), specs[name].observer_decay_rate
            ).L
            for name in SYSTEMS
        }


def _loop(specs, syntheses, observers, name, kind, scenario):
    lpv = syntheses[name, "standard" if kind == "standard" else "incremental"].controller
    spec = specs[name]
    return build_closed_loop(spec, kind, lpv, spec.scenarios[scenario], observers[name])


def agreement(loop, samples: int = 120, seed: int = 0):
    """The largest difference of the generated and the numpy vector field (relative to
    1 + |dz/dt|) over seeded states: small and large deviations from the initial state, the
    plant at its steady state x* (the path integral's small-step branch), inputs beyond the
    saturation; and which branches the states took."""
    rng = np.random.default_rng(seed)
    field = loop.generated
    assert field is not None, loop.generated_reason
    worst, taken = 0.0, {"saturated": False, "small_step": False}
    n_y, n_u = loop.plant.n_outputs, loop.plant.n_inputs
    for k in range(samples):
        r, d = rng.normal(size=n_y), rng.normal(size=n_u) * rng.choice([0.1, 3.0, 30.0])
        z = loop.initial_state(r) + rng.normal(size=loop.size) * rng.choice([1e-7, 1e-2, 0.3, 2.0])
        signals = loop.signals(z, r, d)
        if loop.incremental and k % 3 == 0:  # the plant at x* (plus a tiny step): rho's quadrature branch
            z[loop.slices["x"]] = signals["x_star"] * (1 + 1e-9 * rng.normal(size=loop.plant.n_states))
            signals = loop.signals(z, r, d)
            taken["small_step"] = True
        if loop.limit is not None:
            taken["saturated"] |= bool(np.any(np.abs(signals["u"] + loop.W3 * d) > loop.limit))
        expected = loop.derivative(z, r, d)[0]
        got = field(z, r, d)[0]
        worst = max(worst, float(np.max(np.abs(got - expected) / (1 + np.abs(expected)))))
    return worst, taken


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", SYSTEMS)
def test_the_generated_vector_field_is_the_loops_own(specs, syntheses, observers, name, kind):
    """Every scenario of every paper system with each kind of controller: the generated code
    and the numpy evaluation agree to rounding, saturated and at x* included."""
    for scenario in specs[name].scenarios:
        loop = _loop(specs, syntheses, observers, name, kind, scenario)
        worst, taken = agreement(loop)
        assert worst < 1e-11, f"{name} {scenario} {kind}: generated and numpy differ by {worst:.2e}"
        if loop.limit is not None:
            assert taken["saturated"], "no sample saturated the input"
        assert taken["small_step"] == loop.incremental


def test_the_performance_output_is_generated_too(specs, syntheses):
    """The incremental-gain measurement's loops (W1, W2 and a fixed chi*): dz/dt and
    z = (W1 M e, W2 u) from the generated code are numpy's."""
    from inclpv.studies.incremental_gain import build_generalized_loop

    for name in SYSTEMS:
        for kind in KINDS:
            lpv = syntheses[name, "standard" if kind == "standard" else "incremental"].controller
            loop = build_generalized_loop(specs[name], kind, lpv).loop
            rng = np.random.default_rng(1)
            for _ in range(40):
                z, r, d = rng.normal(size=loop.size), rng.normal(size=1), rng.normal(size=1)
                derivative, performance = loop.derivative(z, r, d)
                got, got_performance = loop.generated(z, r, d)
                assert np.allclose(got, derivative, rtol=1e-12, atol=1e-12)
                assert np.allclose(got_performance, performance, rtol=1e-12, atol=1e-12)


def test_a_loop_with_no_symbolic_form_is_evaluated_by_numpy(specs, syntheses, observers):
    """A steady state found by Newton's method has no symbolic form: no generated code, the
    reason said, and the run is the numpy loop's."""
    spec = specs["duffing"]
    q, v = spec.state_symbols
    F = spec.input_symbols[0]
    coupled = replace(spec, dynamics=(v + 0.1 * q**3 - 0.2 * F, -0.5 * q - 5 * v**3 - v * q**2 + F))
    loop = build_closed_loop(
        coupled,
        "incremental",
        syntheses["duffing", "incremental"].controller,
        coupled.scenarios["undisturbed"],
        observers["duffing"],
    )
    assert loop.controller.steady.method == "newton"
    field, reason = generate(loop)
    assert field is None and "no symbolic form" in reason
    z, r, d = loop.initial_state([0.3]) + 0.01, np.array([0.3]), np.array([0.5])
    assert np.array_equal(loop.point_derivative(z, r, d)[0], loop.derivative(z, r, d)[0])
    off = build_closed_loop(
        spec, "standard", syntheses["duffing", "standard"].controller, spec.scenarios["undisturbed"]
    )
    off.generated_code = False
    assert off.generated is None and off.generated_reason == "generated_code is off"


@pytest.mark.parametrize("failure", ["raises", "complex"])
def test_a_point_where_the_generated_code_fails_is_evaluated_by_numpy(
    specs, syntheses, observers, monkeypatch, failure
):
    """The generated code raises (a division by zero, a domain error) or returns complex
    numbers (Python's power of a negative base, where numpy's is NaN): numpy evaluates."""
    loop = _loop(specs, syntheses, observers, "disk", "incremental", "disturbed")
    z, r, d = loop.initial_state([0.5]) + 0.01, np.array([0.5]), np.array([3.0])
    field = loop.generated
    assert not np.array_equal(field(z, r, d)[0], loop.derivative(z, r, d)[0])  # rounding: the two differ
    function = field.function

    def fails(*args):
        if failure == "complex":
            return [complex(v, 1.0) for v in function(*args)]
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(field, "function", fails)
    with pytest.raises(POINT_ERRORS):
        field(z, r, d)
    assert np.array_equal(loop.point_derivative(z, r, d)[0], loop.derivative(z, r, d)[0])
    # the integrator's one-point path calls the function on lists itself: there too numpy takes
    # over, so the run is the numpy loop's bit for bit (and not the generated code's)
    inputs = LoopInputs.signals(0.3, 0.5, 3.0)
    numpy_loop = _loop(specs, syntheses, observers, "disk", "incremental", "disturbed")
    numpy_loop.generated_code = False
    frame, info = simulate(loop, inputs=inputs)
    assert info["status"] == "completed" and len(frame) > 10
    assert frame.equals(simulate(numpy_loop, inputs=inputs)[0])
    monkeypatch.setattr(field, "function", function)
    assert not frame.equals(simulate(loop, inputs=inputs)[0])


def test_floats_are_printed_to_round_trip_and_clip_is_numpys():
    x = sp.Symbol("x", real=True)
    value = 0.12345678901234568  # 17 significant digits: sympy's own printer gives 15
    assert lambdify_point([x], sp.Float(value) * x)(1.0) == value
    v = np.array([-20.0, -5.0, 0.0, 4.5, 20.0, math.nan])
    limits = np.array([10.0, 4.0, 1.0, 5.0, 10.0, 1.0])
    symbols = sp.symbols("v0:6", real=True)
    clipped = lambdify_point([symbols], list(clip(np.array(symbols, dtype=object), limits)))(v.tolist())
    assert np.array_equal(clipped, np.clip(v, -limits, limits), equal_nan=True)


def test_cvodes_jacobian_is_the_loops(specs, syntheses, observers):
    """The Jacobian CVODE's Newton iteration gets (forward differences of the generated code)
    against central differences of the numpy loop, at seeded states of the stiffest loop."""
    from inclpv.loop.simulation import forward_jacobian

    loop = _loop(specs, syntheses, observers, "scorletti", "incremental", "disturbed")
    rng = np.random.default_rng(2)
    r, d = np.array([1.0]), np.array([5.0])
    point = lambda t, z: loop.point_derivative(z, r, d)[0]  # noqa: E731
    for _ in range(5):
        z = loop.initial_state(r) + rng.normal(size=loop.size) * 0.1
        J = forward_jacobian(point, 0.0, z, point(0.0, z))
        steps = 1e-6 * np.maximum(1.0, np.abs(z))
        central = np.column_stack(
            [
                (loop.derivative(z + h * e, r, d)[0] - loop.derivative(z - h * e, r, d)[0]) / (2 * h)
                for h, e in zip(steps, np.eye(loop.size))
            ]
        )
        assert np.abs(J - central).max() <= 1e-5 * (1 + np.abs(central).max())


def test_cvode_is_as_accurate_as_a_tight_scipy_run(specs, syntheses, observers, settings):
    """The simulation's integrator (CVODE at the config's rtol, with the Jacobian of the
    generated code's forward differences) against scipy's LSODA at rtol 1e-10 on the stiffest
    run (Scorletti, incremental: the 1000 rad/s prefilter and the observer) through its first
    prefiltered step: the same trajectory to 1e-7, from the generated and from the numpy
    vector field alike."""
    from inclpv.loop.simulation import LoopInputs

    assert settings.simulation.method == "CVODE"
    loop = _loop(specs, syntheses, observers, "scorletti", "incremental", "undisturbed")
    scenario = loop.scenario
    whole = LoopInputs.from_scenario(scenario, 1)
    inputs = replace(whole, horizon=2.0, breakpoints=tuple(b for b in whole.breakpoints if b < 2.0))
    reference, _ = simulate(loop, replace(settings.simulation, method="LSODA", rtol=1e-10, atol=1e-12), inputs=inputs)
    scale = 1 + np.max(np.abs(reference["u"]))
    for generated in (True, False):
        loop.generated_code = generated
        del loop.generated  # the cached property: made anew, on or off
        frame, info = simulate(loop, settings.simulation, inputs=inputs)
        assert info["status"] == "completed" and info["vector_field"] == ("generated" if generated else "numpy")
        assert np.max(np.abs(frame["y"] - reference["y"])) < 1e-7
        assert np.max(np.abs(frame["u"] - reference["u"])) < 1e-7 * scale
