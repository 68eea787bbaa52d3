"""Realization identities (Theorem 7, Corollary 1), the steady-state generator, and the
closed-loop equilibrium."""

import numpy as np
import pytest

from inclpv.control.realization import steady_state_generator
from inclpv.errors import ConfigError
from inclpv.loop.simulation import build_closed_loop

from .conftest import SYSTEM_NAMES
from .test_embedding import phi, random_states


@pytest.fixture(scope="module")
def controllers(syntheses):
    return {name: syntheses[name, "incremental"].controller for name in SYSTEM_NAMES}


@pytest.fixture(scope="module")
def loops(specs, controllers):
    return {
        name: build_closed_loop(
            specs[name], "incremental", controllers[name], specs[name].scenarios["disturbed"], observer_gain=np.ones(3)
        )
        for name in SYSTEM_NAMES
    }


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_corollary_1_equals_the_path_integral(name, specs, loops):
    """For an affine controller, K(rho(x, x*)) is the integral of K along the path (eq. incrMat)."""
    inc = loops[name].controller
    X, Xs = random_states(specs[name], 25, 11), random_states(specs[name], 25, 12)
    nodes = 64 if name == "scorletti" else 16  # psi has kinks along some paths there
    for x, xs in zip(X, Xs):
        for corollary, quadrature in zip(inc.matrices(x, xs), inc.path_integral(x, xs, nodes)):
            scale = max(1.0, np.abs(corollary).max())
            tol = 2e-3 if name == "scorletti" else 1e-9  # GL on a kinked integrand converges slowly
            assert np.abs(corollary - quadrature).max() <= tol * scale


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_at_the_steady_state_the_controller_is_the_lpv_controller(name, specs, loops):
    inc = loops[name].controller
    for x in random_states(specs[name], 20, 13):
        p = inc.rho.psi_values(x)
        for got, expected in zip(inc.matrices(x, x), inc.lpv.matrices(p)):
            np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9)


def test_steady_state_formulas_of_design_md(specs, plants):
    """docs/explanation/realization.md: Duffing u* = k1 q* + k2 q*^3, disk u* = -(M g l tau / (J K_m)) sin(theta*)."""
    for r in (-0.7, 0.0, 0.5, 1.2):
        x, ubar, _ = steady_state_generator(specs["duffing"], plants["duffing"]).evaluate(np.zeros(0), r)
        np.testing.assert_allclose(x, [r, 0.0], atol=1e-12)
        assert ubar == pytest.approx(0.5 * r + 5 * r**3, abs=1e-12)
        x, ubar, _ = steady_state_generator(specs["disk"], plants["disk"]).evaluate(np.zeros(0), r)
        p = specs["disk"].parameters
        assert ubar == pytest.approx(-p["M"] * p["g"] * p["l"] * p["tau"] / (p["J"] * p["Km"]) * np.sin(r), rel=1e-12)
        x, ubar, _ = steady_state_generator(specs["scorletti"], plants["scorletti"]).evaluate(np.zeros(0), r)
        np.testing.assert_allclose(x, [r, 5 * r], atol=1e-12)
        assert ubar == pytest.approx((100 * phi(r) + 350 * r) / 300, abs=1e-12)


def test_prefiltered_steady_state_inverts_the_plant(specs, plants):
    """Scorletti: x1* = F r, x2* follows 70 x1* - 14 x2*, u* from the x1 equation."""
    gen = steady_state_generator(
        specs["scorletti"], plants["scorletti"], specs["scorletti"].scenarios["undisturbed"].prefilter
    )
    z = np.array([0.3 / gen.prefilter.C[0, 0], 1.1])  # a filter state with y* = 0.3, and x2* = 1.1
    r = 2.0
    x, ubar, dz = gen.evaluate(z, r)
    assert x[0] == pytest.approx(0.3) and x[1] == pytest.approx(1.1)
    dy = 1000 * (r - 0.3)
    assert ubar == pytest.approx((dy + 100 * phi(0.3) + 70 * 1.1) / 300, rel=1e-10)
    assert dz[1] == pytest.approx(70 * 0.3 - 14 * 1.1)
    # the plant's x1 equation along x*, with u* = ubar, gives exactly dy*/dt
    assert plants["scorletti"].f(x, ubar)[0] == pytest.approx(dy, rel=1e-10)


def test_equilibria_nonlinear_in_an_unmeasured_state_are_found_numerically(specs):
    """-5 v^3 - v q^2 makes the equilibrium equations nonlinear in the unmeasured v: no closed
    form, Newton's method on f(x) + B u = 0, C x = r instead; its point is an equilibrium."""
    from dataclasses import replace

    from inclpv.model.nonlinear_plant import NonlinearPlant

    spec = specs["duffing"]
    q, v = spec.state_symbols
    F = spec.input_symbols[0]
    coupled = replace(spec, dynamics=(v + 0.1 * q**3 - 0.2 * F, -0.5 * q - 5 * v**3 - v * q**2 + F))
    plant = NonlinearPlant.from_spec(coupled)
    generator = steady_state_generator(coupled, plant)
    assert generator.method == "newton"
    for r in (-0.9, 0.0, 0.4, 1.3):
        x, u, _ = generator.evaluate(np.zeros(0), [r])
        assert x[0] == pytest.approx(r, abs=1e-12)
        assert np.abs(plant.f(x, u)).max() <= 1e-10 * (1 + np.abs(x).max())
    closed = steady_state_generator(spec, NonlinearPlant.from_spec(spec))
    assert closed.method == "closed_form"


def test_steady_state_refusals(specs, plants):
    from dataclasses import replace

    from inclpv.model.nonlinear_plant import NonlinearPlant

    spec = specs["duffing"]
    with pytest.raises(ConfigError, match="relative degree one"):
        steady_state_generator(spec, plants["duffing"], ((1000.0,), (1.0, 1000.0)))
    q, v = spec.state_symbols
    two_outputs = replace(spec, outputs=(q, v), output_names=("q", "v"), output_units=("m", "m/s"))
    with pytest.raises(ConfigError, match="as many inputs as outputs"):
        steady_state_generator(two_outputs, NonlinearPlant.from_spec(two_outputs))


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_the_steady_state_is_an_equilibrium_of_the_closed_loop(name, loops):
    """x = x*, Dxk = 0, the M state 0, x_hat = x* and d_hat = d_i: nothing moves, the error
    is zero and u = u* = ubar - W3 d_i."""
    loop = loops[name]
    r = 0.4
    steady = loop.steady
    zs = steady.initial(r, np.zeros(loop.plant.n_states))
    if steady.mode == "prefiltered":  # put the generator at rest at y* = r
        F = steady.prefilter
        zf = -np.linalg.solve(F.A, F.B[:, 0]) * r
        x_eq = steady_state_generator(loop.plant.spec, loop.plant).evaluate(np.zeros(0), r)[0]
        zs = np.concatenate([zf, np.delete(x_eq, steady.output_index)])
    x_star, ubar, _ = steady.evaluate(zs, r)
    z = np.zeros(loop.size)
    s = loop.slices
    z[s["x"]] = x_star
    z[s["o"]] = np.concatenate([x_star, loop.scenario.disturbance])
    z[s["s"]] = zs
    derivative = loop.rhs(0.0, z, r)
    scale = max(1.0, np.abs(loop.plant.f(x_star)).max())
    assert np.abs(derivative).max() <= 1e-9 * scale
    sig = loop.signals(z, r)
    assert sig["y"] == pytest.approx([r]) and sig["y_star"] == pytest.approx([r])
    assert sig["u"] == pytest.approx(ubar - loop.W3 * np.array(loop.scenario.disturbance), abs=1e-9)
