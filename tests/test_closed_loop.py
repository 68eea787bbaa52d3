"""The closed loop's vector field away from the steady state, block by block, against the
formulas computed independently here, pinning the mechanism. Random states
x != x*, random controller, filter and observer states, a random affine LPV controller and
observer gain: the loop must schedule the incremental controller on rho(x, x*) (Corollary 1),
the standard one on psi_s(x), and assemble plant, filter, controller, observer and
steady-state generator exactly as the method says."""

from __future__ import annotations

import zlib
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp

from inclpv.design.controller import LPVController
from inclpv.loop.simulation import build_closed_loop
from inclpv.model.embedding import PathScheduling
from inclpv.workflow.config import load_system

from .conftest import ROOT

CASES = [("duffing", "disturbed"), ("disk", "disturbed"), ("scorletti", "disturbed"), ("two_masses", "disturbed")]


def _spec(name):
    folder = "examples" if name == "two_masses" else "systems"
    return load_system(ROOT / "config" / folder / f"{name}.yaml")


def _random_controller(rng, n_k, n_y, n_u, n_p):
    """An affine LPV controller with random coefficients (the loop's formulas do not care
    whether it was designed)."""

    def coefficients(rows, cols):
        return rng.normal(size=(rows, cols)), rng.normal(size=(n_p, rows, cols))

    (Ak0, Akp), (Bk0, Bkp), (Ck0, Ckp), (Dk0, Dkp) = (
        coefficients(n_k, n_k),
        coefficients(n_k, n_y),
        coefficients(n_u, n_k),
        coefficients(n_u, n_y),
    )
    return LPVController(
        vertices=np.zeros((1, n_p)), Ak0=Ak0, Akp=Akp, Bk0=Bk0, Bkp=Bkp, Ck0=Ck0, Ckp=Ckp, Dk0=Dk0, Dkp=Dkp
    )


def _at(lpv, p):
    """The controller matrices at p, by the affine formula (not LPVController.matrices)."""
    return tuple(
        base + np.einsum("i,ijk->jk", p, slope)
        for base, slope in ((lpv.Ak0, lpv.Akp), (lpv.Bk0, lpv.Bkp), (lpv.Ck0, lpv.Ckp), (lpv.Dk0, lpv.Dkp))
    )


def _plant_function(spec):
    """f(x, u) straight from the config's expressions (not NonlinearPlant)."""
    fn = sp.lambdify([*spec.state_symbols, *spec.input_symbols], list(spec.dynamics), "numpy")
    return lambda x, u: np.array(fn(*x, *u), dtype=float)


def _random_state(rng, spec, loop):
    z = np.zeros(loop.size)
    s = loop.slices
    lo, hi = (np.array([spec.state_region[n][i] for n in spec.states]) for i in (0, 1))
    z[s["x"]] = lo + (hi - lo) * rng.uniform(0.15, 0.85, len(lo))
    for block in ("m", "k"):
        z[s[block]] = rng.normal(size=s[block].stop - s[block].start)
    if loop.incremental:
        n = loop.plant.n_states
        if loop.controller.estimates:
            z[s["o"]] = np.concatenate([z[s["x"]] + 0.1 * rng.normal(size=n), rng.normal(size=loop.plant.n_inputs)])
        if loop.steady.mode == "prefiltered":  # a filter state and the non-output states of x*
            F = loop.steady.prefilter
            z[s["s"]] = np.concatenate([rng.normal(size=F.n) * 0.5, rng.normal(size=loop.steady.n - F.n)])
    return z


@pytest.mark.parametrize("name, scenario", CASES)
@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_the_vector_field_is_the_method_block_by_block(name, scenario, kind):
    rng = np.random.default_rng(zlib.crc32(f"{name} {kind}".encode()))  # hash() of str varies per process
    spec = _spec(name)
    sc = spec.scenarios[scenario]
    if name == "two_masses":  # a saturation on both inputs, so that the clip is exercised with two channels
        sc = replace(sc, saturation=(3.0, 4.0))
    n_y, n_u = spec.n_outputs, spec.n_inputs
    psi = list(spec.embeddings[kind].scheduling.values())
    n_p = len(psi)
    M_states = sum(len(den) - 1 for _, den in spec.weights["M"])
    lpv = _random_controller(rng, 5, n_y, n_u, n_p)
    L = rng.normal(size=(len(spec.states) + n_u, n_y))
    loop = build_closed_loop(spec, kind, lpv, sc, L)
    assert loop.controller.M.n == M_states
    f = _plant_function(spec)
    psi_fn = sp.lambdify(list(spec.state_symbols), psi, "numpy")
    C = np.array(sp.Matrix(spec.outputs).jacobian(spec.state_symbols), dtype=float)
    W3 = spec.static_W3()
    d_i = np.array(sc.disturbance)
    limit = None if sc.saturation is None else np.array(sc.saturation)
    path = PathScheduling(spec.state_symbols, psi)
    s = loop.slices
    saturated = 0
    for _ in range(8):
        z = _random_state(rng, spec, loop)
        r = np.array(sc.reference[-1][1]) * rng.uniform(0.5, 1.5)
        x, xm, xk = z[s["x"]], z[s["m"]], z[s["k"]]
        y = C @ x
        if kind == "incremental":
            x_star, ubar, dzs = loop.steady.evaluate(z[s["s"]], r)
            assert np.abs(x - x_star).max() > 1e-3  # away from the steady state, where rho != psi
            e = C @ x_star - y
            p = path(x, x_star)  # Corollary 1: rho(x, x*) of PathScheduling ...
            np.testing.assert_allclose(p, path.adaptive(x, x_star)[0], atol=1e-6)  # ... which is the path integral
            d_hat = z[s["o"]][len(x) :]
        else:
            e = r - y
            p = np.atleast_1d(psi_fn(*x)).astype(float)  # psi_s(x)
        nu = loop.controller.M.C @ xm + loop.controller.M.D @ e
        Ak, Bk, Ck, Dk = _at(lpv, p)
        u = Ck @ xk + Dk @ nu + (ubar - W3 * d_hat if kind == "incremental" else 0.0)
        v = u + W3 * d_i
        u_plant = v if limit is None else np.clip(v, -limit, limit)
        saturated += limit is not None and bool(np.any(np.abs(v) > limit))
        expected = {"x": f(x, u_plant), "m": loop.controller.M.A @ xm + loop.controller.M.B @ e, "k": Ak @ xk + Bk @ nu}
        if kind == "incremental":
            x_hat = z[s["o"]][: len(x)]
            model_input = u + W3 * d_hat if limit is None else np.clip(u + W3 * d_hat, -limit, limit)
            expected["o"] = np.concatenate([f(x_hat, model_input), np.zeros(n_u)]) + L @ (y - C @ x_hat)
            expected["s"] = dzs
        derivative = loop.rhs(0.0, z, r)
        for block, value in expected.items():
            scale = 1.0 + np.abs(value).max(initial=0.0)
            np.testing.assert_allclose(derivative[s[block]], value, rtol=0, atol=1e-9 * scale, err_msg=block)
        signals = loop.signals(z, r)
        np.testing.assert_allclose(signals["u"], u, atol=1e-9 * (1 + np.abs(u).max()))
        np.testing.assert_allclose(signals["u_plant"], u_plant, atol=1e-9 * (1 + np.abs(u_plant).max()))
        if kind == "incremental":
            np.testing.assert_allclose(signals["rho"], p, atol=1e-9)
            np.testing.assert_allclose(signals["p"], np.atleast_1d(psi_fn(*x)), atol=1e-12)  # logged psi(x)
        else:
            np.testing.assert_allclose(signals["p"], p, atol=1e-12)
    if limit is not None:
        assert saturated  # the samples reached the saturation


@pytest.mark.parametrize("name, scenario", CASES)
@pytest.mark.parametrize("kind", ["standard", "incremental", "velocity"])
def test_a_batch_of_states_is_evaluated_as_each_state_alone(name, scenario, kind):
    """The simulation hands the columns of its finite-difference Jacobian and the logged samples
    to the loop as one batch (``(k, size)``): every block of the vector field, the performance
    output and every logged signal must equal the one-state evaluation row by row, for each
    controller kind (the velocity form with its rate terms and anti-windup, a prefilter where
    the scenario has one) and an ideal observer too; also with one r and d per state."""
    from inclpv.control.realization import LTIFilter
    from inclpv.loop.simulation import ClosedLoop
    from inclpv.workflow.config import VelocitySettings

    rng = np.random.default_rng(zlib.crc32(f"batch {name} {kind}".encode()))
    spec = _spec(name)
    sc = spec.scenarios[scenario]
    if name == "two_masses":
        sc = replace(sc, saturation=(3.0, 4.0))
    n_p = len(spec.embeddings["standard" if kind == "standard" else "incremental"].scheduling)
    lpv = _random_controller(rng, 5, spec.n_outputs, spec.n_inputs, n_p)
    L = rng.normal(size=(len(spec.states) + spec.n_inputs, spec.n_outputs))
    velocity = VelocitySettings(rate_terms=True, anti_windup_gain=10.0)
    for ideal in [False, True] if kind == "incremental" else [False]:
        built = build_closed_loop(spec, kind, lpv, sc, None if ideal else L, ideal_observer=ideal, velocity=velocity)
        W1, W2 = (LTIFilter.diagonal(spec.weights[w]) for w in ("W1", "W2"))
        loop = ClosedLoop(
            plant=built.plant, controller=built.controller, W3=built.W3, scenario=sc, performance=(W1, W2)
        )
        r = np.array(sc.reference[-1][1]) * rng.uniform(0.5, 1.5)
        d = np.array(sc.disturbance) * rng.uniform(0.5, 1.5)
        batch = np.array([_random_state(rng, spec, loop) for _ in range(6)])
        for block, where in loop.slices.items():
            if block not in ("x", "o", "s"):
                batch[:, where] = rng.normal(size=(len(batch), where.stop - where.start))
        derivative, z = loop.derivative(batch, r, d)
        assert derivative.shape == batch.shape and z.shape == (len(batch), W1.D.shape[0] + W2.D.shape[0])
        _assert_rows_are_single_evaluations(loop, batch, r, d)
        # each state with its own r and d (rows of (k, n_y) and (k, n_u)): the incremental-gain
        # measurement evaluates the two runs of a pair as one batch
        rows_r = r * rng.uniform(0.5, 1.5, size=(len(batch), r.size))
        rows_d = d * rng.uniform(0.5, 1.5, size=(len(batch), d.size)) + rng.normal(size=(len(batch), d.size))
        _assert_rows_are_single_evaluations(loop, batch, rows_r, rows_d)


def _assert_rows_are_single_evaluations(loop, batch, r, d):
    """The batch evaluation with r, d shared by all states (1-D) or one row of each per state
    (2-D) equals the one-state evaluation row by row: vector field, z and every logged signal."""
    how = "shared" if np.ndim(r) == 1 else "rows of"
    rows_r, rows_d = (np.broadcast_to(v, (len(batch), np.shape(v)[-1])) for v in (r, d))
    derivative, z = loop.derivative(batch, r, d)
    signals = loop.signals(batch, r, d)
    for row, state in enumerate(batch):
        one_derivative, one_z = loop.derivative(state, rows_r[row], rows_d[row])
        np.testing.assert_allclose(derivative[row], one_derivative, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(z[row], one_z, rtol=1e-12, atol=1e-12)
        for key, value in loop.signals(state, rows_r[row], rows_d[row]).items():
            if value is not None:  # a batch's signal may be one value for all rows (r, a fixed x*)
                got = np.broadcast_to(signals[key], (len(batch), *np.shape(value)))[row]
                np.testing.assert_allclose(got, value, rtol=1e-12, atol=1e-12, err_msg=f"{key} ({how} r, d)")


def test_the_dense_bdf_takes_scipys_steps(settings, plants, models, syntheses, monkeypatch):
    """The simulation's DenseBDF (LAPACK's getrf and getrs called directly) is scipy's BDF: the
    same evaluations and the same samples bit for bit (the Duffing incremental loop with its
    observer, under the disturbance); its factorization solves, and a non-finite matrix
    raises as scipy.linalg's does."""
    import pandas as pd

    import inclpv.loop.simulation as simulation
    from inclpv.design.observer import design_observer

    solver = simulation.DenseBDF(lambda t, y: -y, 0.0, np.ones(3), 1.0)
    A, b = np.random.default_rng(3).normal(size=(3, 3)), np.arange(3.0)
    np.testing.assert_allclose(solver.solve_lu(solver.lu(A.copy()), b.copy()), np.linalg.solve(A, b), rtol=1e-12)
    with pytest.raises(ValueError, match="infs or NaNs"):
        solver.lu(np.full((3, 3), np.nan))
    spec = plants["duffing"].spec
    lpv = syntheses["duffing", "incremental"].controller
    L = design_observer(models["duffing", "incremental"], spec.static_W3(), spec.observer_decay_rate).L
    loop = build_closed_loop(spec, "incremental", lpv, spec.scenarios["disturbed"], L)
    frame, info = simulation.simulate(loop, settings.simulation, spec)
    assert info["status"] == "completed"
    monkeypatch.setattr(simulation, "METHODS", {})  # scipy's own BDF
    reference, reference_info = simulation.simulate(loop, settings.simulation, spec)
    assert info["nfev"] == reference_info["nfev"]
    pd.testing.assert_frame_equal(frame, reference, check_exact=True)


@pytest.mark.parametrize("generated_code", [True, False], ids=["generated", "numpy"])
@pytest.mark.parametrize("method", ["CVODE", "BDF"])
def test_a_vector_field_that_turns_non_finite_stops_the_run_where_it_was_last_finite(
    settings, plants, syntheses, method, generated_code
):
    """A disturbance that is NaN from 0.3 s on: the run (Duffing, standard controller, the
    generated vector field and the numpy one) ends as an integrator failure that says so, at
    the last time its vector field was finite, with finite samples up to there."""
    import inclpv.loop.simulation as simulation
    from inclpv.names import INTEGRATOR_FAILED

    spec = plants["duffing"].spec
    loop = build_closed_loop(
        spec, "standard", syntheses["duffing", "standard"].controller, spec.scenarios["undisturbed"]
    )
    loop.generated_code = generated_code
    inputs = simulation.LoopInputs.signals(1.0, 0.2, lambda t: np.nan if t > 0.3 else 0.0)
    frame, info = simulation.simulate(loop, replace(settings.simulation, method=method), spec, inputs)
    assert info["status"] == INTEGRATOR_FAILED and "not finite" in info["message"]
    assert 0.25 < info["ended_at"] <= 0.3 + 1e-9 and frame["t"].iloc[-1] <= info["ended_at"]
    assert np.isfinite(frame[list(spec.states)].to_numpy()).all()


def test_the_steady_state_generators_give_equilibria_and_follow_the_prefilter():
    """x*, ubar* of the equilibrium generators solve f(x*) + B ubar* = 0 with C x* = r; the
    prefiltered generator's derivative is F's state equation and the plant along x*."""
    rng = np.random.default_rng(5)
    for name in ("duffing", "disk", "two_masses"):
        spec = _spec(name)
        loop = build_closed_loop(
            spec,
            "incremental",
            _random_controller(rng, 3, spec.n_outputs, spec.n_inputs, 1),
            spec.scenarios["undisturbed"],
            np.zeros((len(spec.states) + spec.n_inputs, spec.n_outputs)),
        )
        f = _plant_function(spec)
        C = np.array(sp.Matrix(spec.outputs).jacobian(spec.state_symbols), dtype=float)
        for _ in range(5):
            r = rng.uniform(-0.8, 0.8, spec.n_outputs)
            x_star, ubar, dz = loop.steady.evaluate(np.zeros(0), r)
            np.testing.assert_allclose(C @ x_star, r, atol=1e-12)
            assert np.abs(f(x_star, ubar)).max() < 1e-9 and dz.size == 0
    spec = _spec("scorletti")
    loop = build_closed_loop(
        spec, "incremental", _random_controller(rng, 3, 1, 1, 1), spec.scenarios["undisturbed"], np.zeros((3, 1))
    )
    F, f = loop.steady.prefilter, _plant_function(spec)
    zf, x2 = rng.normal(size=F.n), rng.normal()
    r = np.array([1.7])
    x_star, ubar, dz = loop.steady.evaluate(np.concatenate([zf, [x2]]), r)
    y_star, dy_star = (F.C @ zf)[0], (F.C @ (F.A @ zf + F.B @ r))[0]
    assert x_star[0] == pytest.approx(y_star) and x_star[1] == x2
    assert f(x_star, ubar)[0] == pytest.approx(dy_star)  # the output follows y* exactly
    np.testing.assert_allclose(dz, np.concatenate([F.A @ zf + F.B @ r, [f(x_star, ubar)[1]]]))
