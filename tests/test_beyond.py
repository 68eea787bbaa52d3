"""Beyond the paper: the incremental-gain measurement and the disturbance sweep.

Unit tests of the signals and the pair measurement, a frequency-domain/time-domain
consistency check on the real loops, and the two Snakemake targets on a small config
(tests/data/small_sweep.yaml) in the pipeline's copy of the repository."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from inclpv.design.analysis import frozen_gains
from inclpv.studies.incremental_gain import (
    Excitation,
    Signal,
    build_generalized_loop,
    measure_pair,
    pair_ode,
    segment_signals,
)
from inclpv.studies.sweep import failure_onsets
from inclpv.workflow.artifacts import read_artifact
from inclpv.workflow.config import load_system
from inclpv.workflow.stages import load_controller

from .conftest import ROOT, snakemake

SMALL = ROOT / "tests" / "data" / "small_sweep.yaml"


def test_signal_values_breakpoints_and_round_trip():
    s = Signal(steps=((0.0, 1.0), (2.0, -0.5)), ramps=((1.0, 3.0, 2.0),), sines=((0.1, 2.0, 0.3),))
    assert s(0.5, 0.5) == pytest.approx(1.0 + 0.1 * math.sin(1.0 + 0.3))
    assert s(2.0, 2.5) == pytest.approx(0.5 + 1.0 + 0.1 * math.sin(4.0 + 0.3))  # step at 2 on, ramp half way
    assert s(2.0, 1.5) == pytest.approx(1.0 + 1.0 + 0.1 * math.sin(4.0 + 0.3))  # the segment before the step
    assert s.breakpoints() == {0.0, 1.0, 2.0, 3.0}
    w = Excitation(s, Signal(steps=((0.0, 3.0),)))
    assert Excitation.from_json(w.to_json()) == w
    doubled = w + w.scaled(1.0, -1.0)
    r, d = doubled(5.0, 5.0)  # one value per channel
    assert r == pytest.approx((2 * s(5.0, 5.0),)) and d == pytest.approx((0.0,))


def test_a_segments_compiled_signals_are_the_signals_bit_for_bit():
    """The pair's inputs are each segment's signals compiled into one function
    (:func:`segment_signals`): the same bits as :meth:`Signal.__call__` on random signals
    of every kind of term (floats, and numpy's scalars as a signal built from arrays has),
    in every segment of their breakpoints, and on an empty one."""
    rng = np.random.default_rng(11)

    def random_signal(number):
        steps = tuple((number(t), number(h)) for t, h in zip(rng.uniform(0, 3, 4), rng.normal(0, 1, 4)))
        ramps = tuple(
            (number(a), number(a + b), number(h))
            for a, b, h in zip(rng.uniform(0, 2, 2), rng.uniform(0.1, 1, 2), rng.normal(0, 1, 2))
        )
        sines = tuple(
            (number(a), number(w), number(p))
            for a, w, p in zip(rng.normal(0, 1, 7), rng.uniform(0.1, 200, 7), rng.uniform(-4, 4, 7))
        )
        return Signal(steps, ramps, sines)

    signals = [random_signal(float), random_signal(float), random_signal(np.float64), Signal()]
    breaks = sorted({0.0, 3.0} | set().union(*(s.breakpoints() for s in signals)))
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        t_segment = 0.5 * (t0 + t1)
        f = segment_signals(signals, t_segment)
        for t in np.linspace(t0, t1, 7):
            assert f(float(t)) == tuple(s(float(t), t_segment) for s in signals)
    assert segment_signals([Signal()], 1.0)(1.0) == (0.0,)


@pytest.fixture(scope="module")
def loops(pipeline):
    out = {}
    for system in ("duffing", "disk"):
        spec = load_system(ROOT / "config" / "systems" / f"{system}.yaml")
        for kind in ("standard", "incremental"):
            lpv, plant, _ = load_controller(pipeline / "results" / "synthesis" / system / f"{kind}.npz")
            certified = read_artifact(
                pipeline / "results" / "certificates" / system / f"{kind}.npz", stage="certificate"
            ).data["gamma_certified"]
            out[system, kind] = (build_generalized_loop(spec, kind, lpv), plant, lpv, float(certified))
    return out


@pytest.mark.parametrize("system", ["duffing", "disk"])
@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_loop_linearized_at_chi_star_is_the_frozen_lpv_loop(loops, system, kind):
    """At chi* (the origin) the nonlinear loop's linearization is the LPV closed loop frozen
    at p = psi(x*): its H-infinity norm matches python-control's, and stays below gamma."""
    loop, plant, lpv, certified = loops[system, kind]
    local = loop.local_gain(0.0, 0.0)
    p = np.atleast_1d(loop.psi(loop.x_star))
    frozen = frozen_gains(plant, lpv, p[None, :]).gains[0]
    assert local["stable"] and local["inside"]
    assert local["gain"] == pytest.approx(frozen, rel=1e-4)
    assert local["gain"] <= certified


def test_time_domain_ratio_approaches_the_linearized_gain(loops):
    """A small sinusoid at the peak frequency in the worst direction: the measured ratio
    tends to the H-infinity norm of the linearization from below (finite horizon)."""
    loop, *_ = loops["duffing", "incremental"]
    local = loop.local_gain(0.0, 0.0)
    v, omega = local["direction"], local["omega"]
    eps = 1e-3
    delta = Excitation(
        Signal(sines=((eps * abs(v[0]), omega, float(np.angle(v[0])) + np.pi / 2),)),
        Signal(sines=((eps * abs(v[1]), omega, float(np.angle(v[1])) + np.pi / 2),)),
    )
    result = measure_pair(loop, local["state"], Excitation(), delta, 30.0, rtol=1e-9, atol=1e-13)
    assert result.valid
    assert 0.9 * local["gain"] < result.ratio < local["gain"] * (1 + 1e-3)
    same = measure_pair(loop, local["state"], Excitation(), Excitation(), 1.0)
    assert not same.valid and same.reason == "w = w~"


PAIR = (
    Excitation(Signal(steps=((0.0, 0.4),), sines=((0.2, 3.0, 0.1),)), Signal(steps=((0.0, 1.0),))),
    Excitation(Signal(ramps=((0.0, 2.0, -0.3),)), Signal(sines=((2.0, 1.5, 0.7),))),
)


@pytest.mark.parametrize("system", ["duffing", "disk"])
@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_the_pair_jacobian_is_the_derivative_of_the_pair_ode(loops, system, kind):
    """The Jacobian handed to the integrator (one batched evaluation of both runs) equals
    central differences of the pair's vector field, block by block: each run's own block,
    zero between the runs, and the row of int |z - z~|^2 that couples them."""
    loop, *_ = loops[system, kind]
    rng = np.random.default_rng(7)
    n = loop.size
    rest = loop.rest_state(0.0)
    state = np.concatenate([rest, rest, [0.0, 0.0]])
    state[: 2 * n] += 0.05 * rng.standard_normal(2 * n) * (1.0 + np.abs(state[: 2 * n]))
    rhs, jac = pair_ode(loop, *PAIR)
    t = 0.7
    J = jac(t, state, t)
    expected = np.empty_like(J)
    for j in range(len(state)):
        h = 1e-6 * (1.0 + abs(state[j]))
        e = np.zeros(len(state))
        e[j] = h
        expected[:, j] = (rhs(t, state + e, t) - rhs(t, state - e, t)) / (2 * h)
    scale = 1.0 + np.abs(expected).max(axis=1, keepdims=True)
    np.testing.assert_allclose(J / scale, expected / scale, rtol=0, atol=2e-6)
    assert np.abs(J[-2, : 2 * n]).max() > 1e-3  # the coupling row is exercised
    assert not J[:n, n:].any() and not J[n : 2 * n, :n].any() and not J[:, -2:].any()


@pytest.mark.parametrize("system", ["duffing", "disk"])
def test_the_pairs_vector_field_is_the_loops_run_by_run(loops, system):
    """The pair's vector field calls the generated code on lists directly: the same bits as
    the loop's derivative of each run and the two squared differences, at random states."""
    loop, *_ = loops[system, "incremental"]
    assert loop.loop.generated is not None
    rhs, _ = pair_ode(loop, *PAIR)
    rng = np.random.default_rng(3)
    n = loop.size
    for t in (0.3, 0.9):
        state = np.concatenate([loop.rest_state(0.0)] * 2 + [[0.0, 0.0]]) + 0.05 * rng.standard_normal(2 * n + 2)
        ((r,), (d,)), ((rt,), (dt,)) = PAIR[0](t, t), PAIR[1](t, t)  # one channel each
        da, za = loop.derivative(state[:n], r, d)
        db, zb = loop.derivative(state[n : 2 * n], rt, dt)
        expected = np.concatenate(
            [da, db, [(za[0] - zb[0]) ** 2 + (za[1] - zb[1]) ** 2, (r - rt) ** 2 + (d - dt) ** 2]]
        )
        assert np.array_equal(rhs(t, state, t), expected) and expected[-2] > 0 and expected[-1] > 0


@pytest.mark.parametrize("method", ["CVODE", "LSODA"])
def test_a_pair_measured_with_the_jacobian_agrees_with_an_explicit_integrator(loops, method):
    """CVODE and LSODA with the batched Jacobian and RK45 (explicit: no Jacobian) give the
    same ratio. Over 0.1 s: the loop is stiff, and RK45's steps are stability-limited (3 s
    take it 105 s)."""
    loop, *_ = loops["duffing", "incremental"]
    implicit = measure_pair(loop, loop.rest_state(0.0), *PAIR, 0.1, rtol=1e-9, atol=1e-12, method=method)
    explicit = measure_pair(loop, loop.rest_state(0.0), *PAIR, 0.1, rtol=1e-9, atol=1e-12, method="RK45")
    assert implicit.valid and explicit.valid and implicit.norm_z > 0.1
    assert implicit.ratio == pytest.approx(explicit.ratio, rel=1e-7)


def test_cvode_steps_with_the_pairs_jacobian(loops, monkeypatch):
    """CVODE's Newton iteration gets :func:`pair_ode`'s Jacobian: with it replaced by a
    wrong one (the coupling row and the runs' blocks halved), CVODE needs more steps and
    Jacobians, and the ratio stays the same (the Jacobian is only the iteration's)."""
    import inclpv.studies.incremental_gain as gain

    loop, *_ = loops["duffing", "incremental"]
    counted = []
    cvode = gain.cvode

    def counting(rhs, jacobian, *args, **kwargs):
        result, n_rhs, n_jacobian = cvode(rhs, jacobian, *args, **kwargs)
        counted.append((n_rhs, n_jacobian))
        return result, n_rhs, n_jacobian

    monkeypatch.setattr(gain, "cvode", counting)
    right = measure_pair(loop, loop.rest_state(0.0), *PAIR, 1.0)
    right_counts = np.sum(counted, axis=0)
    counted.clear()
    ode = gain.pair_ode
    monkeypatch.setattr(gain, "pair_ode", lambda *a: (ode(*a)[0], lambda t, y, ts: 0.5 * ode(*a)[1](t, y, ts)))
    wrong = measure_pair(loop, loop.rest_state(0.0), *PAIR, 1.0)
    assert right_counts[1] > 0 and np.sum(counted, axis=0)[0] > 1.2 * right_counts[0]
    assert wrong.ratio == pytest.approx(right.ratio, rel=1e-5)


@pytest.mark.parametrize("method", ["CVODE", "LSODA"])
def test_a_pair_that_does_not_end_inside_the_region_is_an_error(loops, monkeypatch, method):
    """The evaluation budget of a segment: a pair still inside the region when it is spent
    is an error that names the integrator and the segment, not a result."""
    import inclpv.studies.incremental_gain as gain

    loop, *_ = loops["duffing", "incremental"]
    monkeypatch.setattr(gain, "MAX_EVALUATIONS", 2 * gain.CHECK_EVERY)
    with pytest.raises(gain.SimulationError, match=f"{method}.*failed on a pair in \\[0, 1\\] s inside the region"):
        measure_pair(loop, loop.rest_state(0.0), *PAIR, 1.0, method=method)


@pytest.mark.parametrize("method", ["CVODE", "LSODA"])
def test_a_pair_that_leaves_the_region_is_not_counted(loops, method):
    loop, *_ = loops["duffing", "standard"]
    far = Excitation(Signal(steps=((0.0, 3.0),)))  # |q| -> 3 m, outside |q| <= sqrt(2)
    result = measure_pair(loop, loop.rest_state(0.0), Excitation(), far, 5.0, method=method)
    assert not result.valid and result.reason == "left the region" and result.excess > 0


@pytest.mark.parametrize("method", ["CVODE", "LSODA"])
def test_a_pair_that_diverges_is_stopped_and_recorded(loops, monkeypatch, method):
    """A reference step of 30 m (the region is |q| <= sqrt(2)): the cubic spring runs away
    with ever smaller steps (unchecked, neither integrator came back within minutes). The
    segment is stopped within a few checks of the run leaving the region by a whole span,
    and the pair is recorded as having left the region."""
    import inclpv.studies.incremental_gain as gain

    loop, *_ = loops["duffing", "standard"]
    calls = []
    ode = gain.pair_ode

    def counted(*args):
        rhs, jac = ode(*args)
        return (lambda t, y, ts: calls.append(t) or rhs(t, y, ts)), jac

    monkeypatch.setattr(gain, "pair_ode", counted)
    far = Excitation(Signal(steps=((0.0, 30.0),)))
    result = measure_pair(loop, loop.rest_state(0.0), Excitation(), far, 5.0, method=method)
    assert not result.valid and result.reason == "left the region" and result.excess > 1.0
    assert len(calls) < 50 * gain.CHECK_EVERY and max(calls) < 5.0
    rest = np.concatenate([loop.rest_state(0.0)] * 2 + [[0.0, 0.0]])
    far_outside = gain._far_outside(loop)
    assert not far_outside(rest) and far_outside(np.where(np.arange(rest.size) == 0, np.nan, rest))


def test_failure_onsets_from_a_table():
    table = pd.DataFrame(
        {
            "system": "s",
            "kind": "k",
            "reference_factor": 1.0,
            "disturbance_factor": [0.0, 1.0, 2.0],
            "disturbance": [0.0, -5.0, -10.0],
            "reference_max": 0.5,
            "settled_all_steps": [True, True, False],
            "final_oscillation_p2p": [0.0, 0.02, 0.3],
        }
    )
    row = failure_onsets(table, 0.02).iloc[0]
    assert row["failed_points"] == 2  # 0.02 > 0.02 * 0.5 oscillates, factor 2 does not settle
    assert row["first_failing_factor"] == 1.0 and row["first_failing_disturbance"] == 5.0
    assert row["largest_passing_factor"] == 0.0


@pytest.fixture(scope="module")
def beyond(pipeline):
    snakemake(pipeline, "incremental_gain", "sweep", "--cores", "2", "--quiet", "--configfile", str(SMALL))
    return pipeline


@pytest.mark.slow
def test_incremental_gain_table(beyond):
    table = read_artifact(beyond / "results" / "tables" / "incremental_gain.csv", stage="tables").data
    assert set(zip(table["system"], table["kind"])) == {
        (s, k) for s in ("duffing", "disk") for k in ("standard", "incremental", "velocity")
    }
    for row in table.itertuples():
        pairs = read_artifact(
            beyond / "results" / "incremental_gain" / row.system / f"{row.kind}.csv", stage="incremental_gain"
        ).data
        searches = 3 if row.kind == "incremental" else 2  # the incremental loop's third: relative to chi*
        assert row.pairs_tried == len(pairs) and 5 <= len(pairs) <= 5 + searches * 4
        valid = pairs[pairs["valid"]]
        assert row.max_ratio == pytest.approx(valid["ratio"].max())
        assert (valid["ratio"] > 0).all()
    inc = table[table["kind"] == "incremental"]
    # against chi* (w = w*), the incremental controller's ratio stays below its certified gamma (Theorem 8)
    assert (inc["max_steady_state_ratio"].fillna(0) <= inc["gamma_certified"]).all()
    # the search relative to chi* reaches 90 % of the frozen gain at psi(x*) and stays below gamma
    assert (inc["max_chi_star_ratio"] >= 0.9 * inc["frozen_gain_at_chi_star"]).all()
    assert (inc["max_chi_star_ratio"] <= inc["gamma_certified"]).all()
    # the velocity loop's linearization at every rest point of the grid stays below the certified gamma
    vel = table[table["kind"] == "velocity"]
    assert (vel["max_local_gain"] <= vel["gamma_certified"]).all()
    np.testing.assert_allclose(vel["gamma_certified"].to_numpy(), inc["gamma_certified"].to_numpy())
    duffing_std = table[(table["system"] == "duffing") & (table["kind"] == "standard")].iloc[0]
    # the standard controller's L2 bound does not bound its incremental gain
    assert duffing_std["max_local_gain"] > duffing_std["gamma_certified"]
    assert duffing_std["max_ratio"] > duffing_std["gamma_certified"]
    assert (beyond / "results" / "figures" / "incremental_gain.png").stat().st_size > 10_000


@pytest.mark.slow
def test_sweep_table_and_onsets(beyond):
    table = read_artifact(beyond / "results" / "tables" / "sweep.csv", stage="tables").data
    assert len(table) == 3 * 2 * 3  # three disturbance factors, two systems, three controllers
    base = {"duffing": -32 / 3, "disk": 100.0}
    np.testing.assert_allclose(table["disturbance"], table["disturbance_factor"] * table["system"].map(base))
    summary = read_artifact(beyond / "results" / "tables" / "sweep_summary.csv", stage="tables").data
    std = summary[(summary["kind"] == "standard") & (summary["system"] == "duffing")].iloc[0]
    assert std["first_failing_factor"] <= 1.0  # the paper's disturbance makes the standard loop oscillate
    inc = summary[summary["kind"] == "incremental"]
    assert (inc["failed_points"] == 0).all()
    assert (beyond / "results" / "figures" / "sweep.png").stat().st_size > 10_000


def test_bad_sweep_and_gain_config_gives_one_message(settings, specs):
    from dataclasses import replace

    from inclpv.errors import ConfigError
    from inclpv.workflow.config import check_gain_systems, check_sweep

    with pytest.raises(ConfigError, match="sweep.systems: no system 'pendulum'"):
        check_sweep(replace(settings.sweep, systems=("pendulum",)), specs)
    with pytest.raises(ConfigError, match="has no scenario 'windy'"):
        check_sweep(replace(settings.sweep, scenario="windy"), specs)
    with pytest.raises(ConfigError, match="no chunk 99"):
        settings.sweep.chunk(99)
    bare = {**specs, "duffing": replace(specs["duffing"], incremental_gain=None)}
    with pytest.raises(ConfigError, match="incremental_gain: missing"):
        check_gain_systems(settings.incremental_gain, bare)


def test_sweep_points_cover_the_grid(settings):
    sweep = settings.sweep
    points = sweep.points()
    assert len(points) == sweep.disturbance_factors.count * sweep.reference_factors.count
    chunks = [p for k in range(sweep.jobs) for p in sweep.chunk(k)]
    assert chunks == points  # every point in exactly one job, in order
