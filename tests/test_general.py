"""Beyond the paper's three systems: several inputs and outputs, several scheduling
variables, a synthesis that recovers, and loops that diverge: any plant the method
covers. The plants are the examples of config/examples and tests/data/runaway_systems."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from inclpv.design import synthesis as synthesis_module
from inclpv.design.analysis import certify_polytopic, frozen_gains, parameter_grid
from inclpv.design.generalized_plant import build_generalized_plant
from inclpv.design.observer import design_observer
from inclpv.design.synthesis import synthesize
from inclpv.errors import SolverError
from inclpv.loop.simulation import build_closed_loop, simulate
from inclpv.model.embedding import PathScheduling, box_vertices, derive_embedding
from inclpv.model.nonlinear_plant import NonlinearPlant
from inclpv.names import INTEGRATOR_FAILED, LEFT_REGION, columns
from inclpv.workflow.config import load_system
from inclpv.workflow.stages import certify_options

from .conftest import ROOT

pytestmark = pytest.mark.integration  # designs and simulates every example system: make test, not make test-fast

EXAMPLES = ROOT / "config" / "examples"
RUNAWAY = ROOT / "tests" / "data" / "runaway_systems" / "runaway.yaml"


@pytest.fixture(scope="module")
def designs(settings):
    """Embedding, generalized plant, synthesis and certificate of both kinds of every
    example, and its observer: designed once for the module."""
    out = {}
    for name in ("two_masses", "softening_pendulum", "three_scheduling"):
        spec = load_system(EXAMPLES / f"{name}.yaml")
        plant = NonlinearPlant.from_spec(spec)
        for kind in ("standard", "incremental"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model = derive_embedding(plant, kind, settings.embedding)
                generalized = build_generalized_plant(spec, model)
                result = synthesize(generalized, settings.synthesis)
                certificate = certify_polytopic(generalized, result.controller, **certify_options(settings))
            out[name, kind] = {
                "spec": spec,
                "plant": plant,
                "model": model,
                "generalized": generalized,
                "result": result,
                "certificate": certificate,
            }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out[name, "observer"] = design_observer(
                out[name, "incremental"]["model"], spec.static_W3(), spec.observer_decay_rate
            )
    return out


def _loop(designs, name, kind, scenario):
    d = designs[name, kind]
    return build_closed_loop(
        d["spec"], kind, d["result"].controller, d["spec"].scenarios[scenario], designs[name, "observer"].L
    )


# --------------------------------------------------------------------------- two inputs, two outputs


def test_two_masses_plant_and_embedding(designs):
    d = designs["two_masses", "incremental"]
    plant, model = d["plant"], d["model"]
    assert plant.B.shape == (4, 2) and plant.C.shape == (2, 4)
    np.testing.assert_array_equal(plant.B, [[0, 0], [1, 0], [0, 0], [0, 0.5]])
    assert model.verification["symbolic"]
    rng = np.random.default_rng(1)
    for x in rng.uniform(-1, 1, (10, 4)) * [1, 10, 1, 10]:  # df/dx by central differences, independently
        J = np.column_stack([(plant.f(x + h) - plant.f(x - h)) / 2e-6 for h in 1e-6 * np.eye(4)])
        np.testing.assert_allclose(model.state_matrix(model.scheduling(x)), J, atol=1e-6)


def test_two_masses_generalized_plant_is_the_weighted_mimo_loop(designs):
    """Every block of the frozen generalized plant (rows z1, z2, ytilde; columns r, d_i, u)
    against the diagonal weights and the 2x2 plant, at a few frequencies."""
    d = designs["two_masses", "standard"]
    spec, model, gp = d["spec"], d["model"], d["generalized"]
    assert (gp.n_u, gp.n_y) == (2, 2) and gp.Bw.shape[1] == 4 and gp.Cz.shape[0] == 4

    def tf(numden, s):
        num, den = numden
        return np.polyval(num, s) / np.polyval(den, s)

    I2 = np.eye(2)
    for p in (model.range_min, model.range_max):
        for s in (0.3j, 2.0j, 40.0j):
            H = gp.at(p)(s)
            G = model.C @ np.linalg.solve(s * np.eye(4) - model.state_matrix(p), model.B)
            M, W1, W2, W3 = (np.diag([tf(c, s) for c in spec.weights[w]]) for w in ("M", "W1", "W2", "W3"))
            expected = np.block(
                [[W1 @ M, -W1 @ M @ G @ W3, -W1 @ M @ G], [np.zeros((2, 4)), W2], [M, -M @ G @ W3, -M @ G]]
            )
            np.testing.assert_allclose(H, expected, rtol=1e-9, atol=1e-9)
            assert np.allclose(W2, W2[0, 0] * I2)  # one W2 entry in the file applies to both inputs


@pytest.mark.parametrize("name", ["two_masses", "softening_pendulum", "three_scheduling"])
@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_synthesis_is_certified(designs, settings, name, kind):
    d = designs[name, kind]
    gp, result, certificate = d["generalized"], d["result"], d["certificate"]
    assert result.controller.n_inputs == gp.n_y and result.controller.n_outputs == gp.n_u
    assert result.gamma_opt <= result.gamma <= result.gamma_opt * (1 + max(settings.synthesis.recovery.backoffs))
    assert certificate.gamma_certified <= result.gamma * (1 + 1e-6)
    grid = parameter_grid(gp.vertices.min(0), gp.vertices.max(0), 5, 16, 0)
    frozen = frozen_gains(gp, result.controller, grid)
    assert frozen.all_stable and frozen.gamma_frozen_max <= certificate.gamma_certified * (1 + 1e-6)


def test_two_masses_tracks_both_references_and_rejects_both_disturbances(designs, settings):
    spec = designs["two_masses", "incremental"]["spec"]
    for kind in ("standard", "incremental"):
        for scenario in ("undisturbed", "disturbed"):
            frame, info = simulate(_loop(designs, "two_masses", kind, scenario), settings.simulation, spec)
            assert info["status"] == "completed"
            end = frame[frame["t"] > 19.0]
            for k, level in enumerate(spec.scenarios[scenario].reference[-1][1]):  # (-0.4, 0.4)
                assert np.abs(end[f"y[{k}]"] - level).max() < 1e-3, (kind, scenario, k)
                assert np.allclose(end[f"r[{k}]"], level)
            if kind == "incremental" and scenario == "disturbed":
                for k, d_i in enumerate(spec.scenarios[scenario].disturbance):  # one estimate per input
                    assert frame[f"d_hat[{k}]"].iloc[-1] == pytest.approx(d_i, rel=1e-4)


# --------------------------------------------------------------------------- several scheduling variables


@pytest.mark.parametrize("name, n_p", [("softening_pendulum", 2), ("three_scheduling", 3)])
def test_several_scheduling_variables(designs, settings, name, n_p):
    d = designs[name, "incremental"]
    assert d["model"].n_p == n_p and len(d["generalized"].vertices) == 2**n_p
    lo, hi = d["model"].range_min, d["model"].range_max
    grid = parameter_grid(lo, hi, settings.analysis.frozen_grid, settings.analysis.sampled_points, 3)
    if n_p <= 2:
        assert len(grid) == settings.analysis.frozen_grid**n_p
    else:  # the vertices and the sampled points, all inside P
        assert len(grid) == 2**n_p + settings.analysis.sampled_points
        assert {tuple(v) for v in box_vertices(lo, hi)} <= {tuple(g) for g in grid}
    assert np.all(grid >= lo) and np.all(grid <= hi)


@pytest.mark.parametrize("name", ["softening_pendulum", "three_scheduling"])
def test_every_scheduling_variable_is_logged_as_the_theory_says(designs, settings, name):
    """The logged p_i are psi(x) and the logged rho_i are rho(x, x*) recomputed from the
    logged states and x*, for every variable (not only the first)."""
    d = designs[name, "incremental"]
    spec, model = d["spec"], d["model"]
    frame, info = simulate(_loop(designs, name, "incremental", "disturbed"), settings.simulation, spec)
    assert info["status"] == "completed"
    x = frame[list(spec.states)].to_numpy()
    x_star = frame[[f"{s}_star" for s in spec.states]].to_numpy()
    p_cols, rho_cols = columns("p", model.n_p), columns("rho", model.n_p)
    assert p_cols == [f"p[{i}]" for i in range(model.n_p)]
    np.testing.assert_allclose(frame[p_cols].to_numpy(), model.scheduling(x), atol=1e-12)
    rho = PathScheduling(spec.state_symbols, model.psi).adaptive(x[::50], x_star[::50])
    np.testing.assert_allclose(frame[rho_cols].to_numpy()[::50], rho, atol=1e-9)
    assert np.ptp(frame[rho_cols].to_numpy(), axis=0).min() > 0.1  # every variable moves


@pytest.mark.parametrize("name", ["two_masses", "softening_pendulum", "three_scheduling"])
def test_the_generated_vector_field_of_every_example_is_its_loops_own(designs, name):
    """Two inputs and outputs, two and three scheduling variables (rho by quadrature and by
    divided differences): the generated code and the numpy evaluation agree to rounding in
    every scenario with both controllers, at x* and saturated included."""
    from .test_generated import agreement

    for kind in ("standard", "incremental"):
        for scenario in designs[name, kind]["spec"].scenarios:
            loop = _loop(designs, name, kind, scenario)
            worst, taken = agreement(loop, samples=60)
            assert worst < 1e-11, f"{name} {scenario} {kind}: generated and numpy differ by {worst:.2e}"
            assert taken["small_step"] == loop.incremental
            if loop.limit is not None:
                assert taken["saturated"]


# --------------------------------------------------------------------------- a synthesis that recovers


def test_the_bounded_strategy_recovers_when_the_first_attempt_fails(generalized, settings, monkeypatch):
    original = synthesis_module._controller_variables
    calls = []

    def failing_first(*args, strategy="largest_margin", **kwargs):
        calls.append(strategy)
        if strategy == "largest_margin":
            raise SolverError("duffing (standard): controller variables: solver CLARABEL failed: injected")
        return original(*args, strategy=strategy, **kwargs)

    monkeypatch.setattr(synthesis_module, "_controller_variables", failing_first)
    result = synthesize(generalized["duffing", "standard"], settings.synthesis)
    attempts = result.info["attempts"]
    assert calls == ["largest_margin", "bounded"]
    assert [(a["strategy"], a["status"]) for a in attempts] == [("largest_margin", "failed"), ("bounded", "ok")]
    assert "injected" in attempts[0]["message"] and result.info["recovered"]
    assert result.info["controller_strategy"] == "bounded"
    assert result.gamma == pytest.approx(result.gamma_opt * (1 + settings.synthesis.backoff))
    cert = certify_polytopic(generalized["duffing", "standard"], result.controller, **certify_options(settings))
    assert cert.gamma_certified <= result.gamma * (1 + 1e-6)  # the recovered controller is certified too


def test_a_larger_backoff_is_tried_when_every_strategy_fails(generalized, settings, monkeypatch):
    original = synthesis_module._controller_variables
    first_gamma = []

    def failing_at_first_gamma(plant, X, Y, gamma, *args, **kwargs):
        first_gamma.append(gamma) if not first_gamma else None
        if gamma == first_gamma[0]:
            raise SolverError("controller variables: injected failure")
        return original(plant, X, Y, gamma, *args, **kwargs)

    monkeypatch.setattr(synthesis_module, "_controller_variables", failing_at_first_gamma)
    result = synthesize(generalized["duffing", "standard"], settings.synthesis)
    recovery = settings.synthesis.recovery
    attempts = result.info["attempts"]
    at_first = [a for a in attempts if a["gamma"] == first_gamma[0]]
    # at the requested back-off: both strategies, then X, Y anew with the next coupling ratio
    # (which here is infeasible so close to the optimum), all failed; then the next back-off
    assert all(a["status"] == "failed" for a in at_first)
    assert [(a["strategy"], a["coupling_ratio"]) for a in at_first[:2]] == [("largest_margin", 1.01), ("bounded", 1.01)]
    assert {a["coupling_ratio"] for a in at_first} == {1.01, 1.1}
    assert attempts[-1]["status"] == "ok" and attempts[-1]["gamma"] > first_gamma[0]
    assert result.info["backoff"] == min(b for b in recovery.backoffs if b > settings.synthesis.backoff)
    assert result.gamma == pytest.approx(result.gamma_opt * (1 + result.info["backoff"]))


def test_when_all_recovery_fails_the_message_lists_what_was_tried(generalized, settings, monkeypatch):
    def always(*args, **kwargs):
        raise SolverError("controller variables: injected failure")

    monkeypatch.setattr(synthesis_module, "_controller_variables", always)
    with pytest.raises(SolverError) as info:
        synthesize(generalized["duffing", "standard"], settings.synthesis)
    text, attempts = str(info.value), info.value.attempts
    assert f"no controller came out of {len(attempts)} attempts" in text
    assert all(a["status"] == "failed" for a in attempts)
    gammas = sorted({a["gamma"] for a in attempts})
    assert len(gammas) == 1 + len(settings.synthesis.recovery.backoffs)  # the requested back-off and each recovery one
    for gamma in gammas:
        assert f"gamma {gamma:.6g}" in text
    assert "largest_margin" in text and "bounded" in text and "coupling 1.1" in text
    # at every gamma, from the optimum's X, Y and then anew from the identity
    assert all({a["start"] for a in attempts if a["gamma"] == gamma} == {"given", "identity"} for gamma in gammas)
    assert "from the identity X, Y" in text


# --------------------------------------------------------------------------- a loop that diverges


@pytest.fixture(scope="module")
def runaway(settings):
    spec = load_system(RUNAWAY)
    plant = NonlinearPlant.from_spec(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = derive_embedding(plant, "standard", settings.embedding)
        result = synthesize(build_generalized_plant(spec, model), settings.synthesis)
    return spec, result.controller


def test_a_diverging_run_stops_at_the_region_bound_with_its_status(runaway, settings):
    spec, controller = runaway
    frame, info = simulate(
        build_closed_loop(spec, "standard", controller, spec.scenarios["runaway"]), settings.simulation, spec
    )
    assert info["status"] == LEFT_REGION and 1.0 < info["ended_at"] < spec.scenarios["runaway"].horizon
    assert frame["t"].iloc[-1] == info["ended_at"] and frame["t"].iloc[-2] < info["ended_at"]
    lo, hi = spec.state_region["v"]  # the last row is where v reached the bound (v leaves first here)
    assert abs(frame["v"].iloc[-1]) == pytest.approx(settings.simulation.divergence_bound * (hi - lo) / 2, rel=1e-6)
    assert np.isfinite(frame[list(spec.states)].to_numpy()).all()
    from inclpv.loop.metrics import run_metrics

    metrics = run_metrics(
        frame,
        spec.scenarios["runaway"].reference,
        10.0,
        {"p": (0, 2.25)},
        (0.05,),
        status=info["status"],
        ended_at=info["ended_at"],
    )
    assert not metrics["settled_all_steps"] and np.isnan(metrics["settling_time"]) and np.isnan(metrics["iae"])
    frame, info = simulate(
        build_closed_loop(spec, "standard", controller, spec.scenarios["undisturbed"]), settings.simulation, spec
    )
    assert info["status"] == "completed" and frame["t"].iloc[-1] == pytest.approx(10.0)


def test_an_integrator_failure_is_recorded_not_raised(runaway, settings):
    """A disturbance signal that turns non-finite at 2.5 s: the run stops there with its samples."""
    from inclpv.loop.simulation import LoopInputs

    spec, controller = runaway
    loop = build_closed_loop(spec, "standard", controller, spec.scenarios["undisturbed"])
    inputs = LoopInputs.signals(
        10.0, lambda t: 0.5 if t >= 1.0 else 0.0, lambda t: np.nan if t > 2.5 else 0.0, breakpoints=(1.0,)
    )
    frame, info = simulate(loop, settings.simulation, spec, inputs)
    assert info["status"] == INTEGRATOR_FAILED and "not finite" in info["message"]
    assert 2.4 < info["ended_at"] <= 2.5 + 1e-9 and frame["t"].iloc[-1] <= info["ended_at"]
    assert np.isfinite(frame[list(spec.states)].to_numpy()).all()


def test_any_reference_and_disturbance_signals(designs, settings):
    """simulate() with signals instead of a scenario: the scenario's own steps as a callable
    give the scenario's run (to the integrator's tolerance); a sinusoidal reference and a
    ramped disturbance given as samples are tracked and logged."""
    from inclpv.loop.simulation import LoopInputs

    spec = designs["softening_pendulum", "incremental"]["spec"]
    loop = _loop(designs, "softening_pendulum", "incremental", "disturbed")
    scenario = spec.scenarios["disturbed"]
    steps = [(t, levels[0]) for t, levels in scenario.reference]
    level = lambda t: [v for tk, v in steps if tk <= t][-1]  # noqa: E731
    frame, _ = simulate(loop, settings.simulation, spec)
    again, info = simulate(
        loop,
        settings.simulation,
        spec,
        LoopInputs.signals(scenario.horizon, level, scenario.disturbance[0], breakpoints=[t for t, _ in steps]),
    )
    assert info["status"] == "completed"
    assert np.abs(again["y"] - frame["y"]).max() < 1e-5
    sine = LoopInputs.signals(12.0, lambda t: 0.4 * np.sin(0.5 * t), ([0.0, 6.0, 12.0], [0.0, -4.0, -4.0]))
    wave, info = simulate(loop, settings.simulation, spec, sine)
    assert info["status"] == "completed" and info["ended_at"] == 12.0
    late = wave[wave["t"] > 8.0]
    np.testing.assert_allclose(late["r"], 0.4 * np.sin(0.5 * late["t"]), atol=1e-12)
    assert np.abs(late["y"] - late["r"]).max() < 0.02  # tracks the slow (0.5 rad/s) sine closely
    assert late["d_hat"].iloc[-1] == pytest.approx(-4.0, abs=1e-2)  # the observer follows the ramp's end value


# --------------------------------------------------------------------------- through the pipeline


def _copy_repository(tmp_path):
    import shutil

    target = tmp_path / "repo"
    target.mkdir()
    for item in ("Snakefile", "workflow", "config", "src", "tests/data"):
        source = ROOT / item
        (shutil.copytree if source.is_dir() else shutil.copy2)(source, target / item)
    return target


@pytest.mark.slow
def test_a_diverging_scenario_is_recorded_while_the_pipeline_completes(tmp_path):
    """The default target on a system whose scenario `runaway` diverges: every stage runs,
    the runs carry their status, the figures mark the end, the summary lists them."""
    from inclpv.workflow.artifacts import read_artifact

    from .conftest import snakemake

    repo = _copy_repository(tmp_path)
    snakemake(repo, "--cores", "2", "--quiet", "--configfile", "tests/data/runaway.yaml")
    results = repo / "results"
    for kind in ("standard", "incremental"):
        run = read_artifact(results / "simulation" / "runaway" / "runaway" / f"{kind}.csv", stage="simulation")
        assert run.meta["info"]["status"] == LEFT_REGION
        assert run.data["t"].iloc[-1] == pytest.approx(run.meta["info"]["ended_at"])
        assert run.meta["info"]["ended_at"] < 10.0
        ok = read_artifact(results / "simulation" / "runaway" / "undisturbed" / f"{kind}.csv", stage="simulation")
        assert ok.meta["info"]["status"] == "completed"
    metrics = read_artifact(results / "tables" / "metrics.csv").data
    diverged = metrics[metrics["scenario"] == "runaway"]
    assert (diverged["status"] == LEFT_REGION).all() and not diverged["settled_all_steps"].any()
    assert diverged["settling_time"].isna().all() and diverged["u_plant_deviation"].isna().all()
    assert (metrics[metrics["scenario"] == "undisturbed"]["status"] == "completed").all()
    summary = (results / "replication.md").read_text()
    assert "runaway / runaway / standard: **left_region** at t = " in summary
    assert "runaway / runaway / incremental: **left_region**" in summary
    assert (results / "figures" / "runs" / "runaway" / "runaway.png").stat().st_size > 10_000
    assert len(read_artifact(results / "tables" / "gamma.csv").data) == 2


@pytest.mark.slow
def test_the_examples_target_builds_every_example(tmp_path):
    from inclpv.workflow.artifacts import read_artifact

    from .conftest import snakemake

    repo = _copy_repository(tmp_path)
    snakemake(repo, "examples", "--cores", "2", "--quiet")
    results = repo / "results"
    gamma = read_artifact(results / "tables" / "examples_gamma.csv").data
    assert sorted(set(gamma["system"])) == [
        "friction_oscillator",
        "softening_pendulum",
        "three_scheduling",
        "two_masses",
    ]
    assert len(gamma) == 8
    assert (gamma["gamma_lti_lower"] <= gamma["gamma_opt"] * (1 + 1e-6)).all()
    assert (gamma["gamma_opt"] <= gamma["gamma"]).all()
    assert (gamma["gamma_certified"] <= gamma["gamma"] * (1 + 1e-6)).all()
    assert (gamma["gamma_frozen_max"] <= gamma["gamma_certified"] * (1 + 1e-6)).all()
    metrics = read_artifact(results / "tables" / "examples_metrics.csv").data
    assert len(metrics) == 2 * 2 * (1 + 1 + 1 + 2)  # kinds x scenarios x outputs of the four examples
    assert (metrics["status"] == "completed").all() and metrics["settled_all_steps"].all()
    scheduling = read_artifact(results / "tables" / "examples_scheduling.csv").data
    three = scheduling[scheduling["system"] == "three_scheduling"]
    assert sorted(set(three["variable"])) == ["p1", "p2", "p3"]
    embedding = read_artifact(results / "tables" / "examples_embedding.csv").data  # derived ψ (embedding: auto)
    derived = embedding[embedding["system"] == "friction_oscillator"]
    assert len(derived) == 8 and (derived["psi_source"] == "derived").all() and derived["inside_P"].all()
    assert (embedding[embedding["system"] != "friction_oscillator"]["psi_source"] == "system file").all()
    sampled = read_artifact(results / "tables" / "examples_sampled_metrics.csv").data  # each example's sampling
    assert len(sampled) == len(metrics) and (sampled["status"] == "completed").all()
    assert sorted(set(sampled["sampling_time"])) == [0.002, 0.005]
    assert not (results / "tables" / "gamma.csv").exists()  # the paper's tables are not built by `examples`
    for system, scenarios in (
        ("two_masses", 2),
        ("softening_pendulum", 2),
        ("three_scheduling", 2),
        ("friction_oscillator", 2),
    ):
        assert len(list((results / "figures" / "runs" / system).glob("*.png"))) == scenarios


# --------------------------------------------------------------------------- python-control systems


@pytest.mark.parametrize(
    "name, kind", [("two_masses", "incremental"), ("two_masses", "standard"), ("softening_pendulum", "incremental")]
)
def test_the_controllers_as_python_control_systems_are_the_closed_loop(designs, settings, name, kind):
    """plant_iosystem and controller_iosystem, connected by name with ct.interconnect, have
    the closed loop's vector field at random states and inputs, and simulate like it."""
    import control as ct

    from inclpv.loop.iosystems import controller_iosystem, plant_iosystem

    loop = _loop(designs, name, kind, "disturbed")
    spec, plant = loop.plant.spec, loop.plant
    P = plant_iosystem(plant, loop.W3)
    K = controller_iosystem(loop.controller, plant, loop.W3)
    w_names = P.input_labels[plant.n_inputs :]
    r_names = K.input_labels[: plant.n_outputs]
    closed = ct.interconnect([P, K], inplist=r_names + w_names, outlist=P.output_labels[: plant.n_outputs])
    assert closed.nstates == loop.size
    rng = np.random.default_rng(4)
    for _ in range(5):
        z = rng.normal(size=loop.size) * 0.3
        r, d = rng.uniform(-0.5, 0.5, plant.n_outputs), rng.uniform(-2, 2, plant.n_inputs)
        expected, _ = loop.derivative(z, r, d)
        np.testing.assert_allclose(closed.dynamics(0.0, z, np.concatenate([r, d])), expected, rtol=1e-12, atol=1e-12)
    # a step response with python-control's integrator tracks the reference like simulate() does
    t = np.linspace(0.0, 8.0, 801)
    levels = np.array(spec.scenarios["disturbed"].reference[1][1])
    U = np.vstack(
        [np.outer(levels, (t >= 2.0).astype(float)), np.outer(spec.scenarios["disturbed"].disturbance, np.ones_like(t))]
    )
    x0 = np.concatenate(
        [np.zeros(plant.n_states), K.controller_initial(np.zeros(plant.n_outputs), np.zeros(plant.n_states))]
    )
    response = ct.input_output_response(
        closed, t, U, x0, solve_ivp_method="LSODA", solve_ivp_kwargs={"rtol": 1e-7, "atol": 1e-9}
    )
    y_end = np.atleast_2d(response.outputs)[:, -1]
    np.testing.assert_allclose(y_end, levels, atol=5e-3)


def test_an_ideal_observer_has_no_python_control_form(designs):
    from inclpv.errors import ConfigError
    from inclpv.loop.iosystems import controller_iosystem

    d = designs["softening_pendulum", "incremental"]
    loop = build_closed_loop(
        d["spec"], "incremental", d["result"].controller, d["spec"].scenarios["disturbed"], ideal_observer=True
    )
    with pytest.raises(ConfigError, match="ideal observer"):
        controller_iosystem(loop.controller, loop.plant, loop.W3)


# --------------------------------------------------------------------------- several channels: the gain and the sweep


def _gain_loop(designs, settings, kind):
    from inclpv.studies.incremental_gain import build_generalized_loop

    d = designs["two_masses", "incremental" if kind == "velocity" else kind]
    return build_generalized_loop(d["spec"], kind, d["result"].controller, 0.0, velocity=settings.velocity), d


@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_two_masses_linearized_loop_is_the_frozen_weighted_loop_channel_by_channel(designs, settings, kind):
    """At rest at r* = 0 the two-input, two-output loop of the gain measurement, linearized,
    is the frozen generalized closed loop F_l(P(p), K(p)) at p = psi(x*): the same frequency
    response, entry by entry (w = (r1, r2, d1, d2), z = (z1 of both outputs, z2 of both
    inputs)), so the channels are in the order of the generalized plant."""
    import control as ct

    from inclpv.design.analysis import closed_loop

    loop, d = _gain_loop(designs, settings, kind)
    state = loop.rest_state((0.0, 0.0), (0.0, 0.0))
    A, B, C, D = loop.linearization(state, (0.0, 0.0), (0.0, 0.0))
    assert B.shape[1] == 4 and C.shape[0] == 4
    frozen = closed_loop(d["generalized"], d["result"].controller, np.atleast_1d(loop.psi(loop.x_star)))
    for omega in (0.3, 3.0):
        measured = ct.ss(A, B, C, D)(1j * omega)
        np.testing.assert_allclose(measured, frozen(1j * omega), rtol=1e-5, atol=1e-7)


def test_two_masses_pair_in_the_worst_direction_approaches_the_frozen_gain(designs, settings):
    """A small sinusoid at the peak frequency of the linearization at chi*, in its worst
    input direction over all four channels of w: the ratio of a pair tends to that H-infinity
    norm from below; the same pair in one channel only stays below it too."""
    from inclpv.studies.incremental_gain import Excitation, Signal, measure_pair

    loop, d = _gain_loop(designs, settings, "incremental")
    local = loop.local_gain((0.0, 0.0), (0.0, 0.0))
    v, omega = local["direction"], local["omega"]
    assert len(v) == 4 and local["stable"] and local["inside"]
    sines = [Signal(sines=((1e-3 * abs(vj), omega, float(np.angle(vj)) + np.pi / 2),)) for vj in v]
    delta = Excitation(tuple(sines[:2]), tuple(sines[2:]))
    zero = Excitation.zero(2, 2)
    result = measure_pair(loop, local["state"], zero, delta, 30.0, rtol=1e-9, atol=1e-13)
    assert result.valid and 0.9 * local["gain"] < result.ratio < local["gain"] * (1 + 1e-3)
    one_channel = Excitation((sines[0], Signal()), (Signal(), Signal()))
    single = measure_pair(loop, local["state"], zero, one_channel, 30.0, rtol=1e-9, atol=1e-13)
    assert single.valid and single.ratio < result.ratio
    assert local["gain"] <= d["certificate"].gamma_certified


@pytest.mark.parametrize("kind", ["standard", "incremental", "velocity"])
def test_two_masses_measured_incremental_gain(designs, settings, kind):
    """The whole measurement on the two-channel plant (random pairs of every family, the
    searches): every pair from chi* (w = w*, and the chi*-relative search) stays below the
    certified gamma (Theorem 8), the chi*-relative search reaches 95 % of the frozen gain at
    psi(x*), every family is represented and the rest points are tuples of both channels."""
    from dataclasses import replace

    from inclpv.model.specs import GainExcitation
    from inclpv.studies.incremental_gain import FAMILIES, Excitation, frozen_peak, measure_incremental_gain

    loop, d = _gain_loop(designs, settings, kind)
    excitation = GainExcitation(
        horizon=10.0, operating_point=0.0, reference=(-0.5, 0.5), disturbance=(-2.0, 2.0), bandwidth=10.0
    )
    peak = frozen_peak(d["generalized"], d["result"].controller, np.atleast_1d(loop.psi(loop.x_star)))
    gain_settings = replace(settings.incremental_gain, pairs=10, search_evaluations=20, operating_grid=(3, 2))
    rows, local = measure_incremental_gain(
        loop, excitation, gain_settings, chi_star_peak=peak if kind == "incremental" else None
    )
    assert {row["family"] for row in rows} >= set(FAMILIES)
    assert all(len(g["r"]) == 2 and len(g["d"]) == 2 for g in local)
    certified = d["certificate"].gamma_certified
    valid = [row for row in rows if row["valid"]]
    assert valid and all(len(Excitation.from_json(row["w_tilde"]).r) == 2 for row in valid)
    from_rest = [row["ratio"] for row in valid if row["family"] in ("steady_state", "search_chi_star")]
    assert from_rest and max(from_rest) <= certified
    if kind == "incremental":
        chi_star = max(row["ratio"] for row in valid if row["family"] == "search_chi_star")
        assert 0.95 * peak["gain"] < chi_star <= peak["gain"] * (1 + 1e-3)


def test_excitations_of_several_channels():
    """Several channels per group round-trip through JSON; one channel keeps the one-signal
    form; excitations of different channel counts are not added."""
    import json

    from inclpv.errors import SimulationError
    from inclpv.studies.incremental_gain import Excitation, Signal

    w = Excitation((Signal(steps=((0.0, 0.4),)), Signal(sines=((0.1, 2.0, 0.3),))), (Signal(ramps=((1.0, 2.0, 3.0),)),))
    assert Excitation.from_json(w.to_json()) == w
    stored = json.loads(w.to_json())
    assert isinstance(stored["r"], list) and isinstance(stored["d"], dict)
    assert w.scaled([2.0, 0.0], 1.0).r[1] == Signal(sines=((0.0, 2.0, 0.3),))
    assert w(1.5, 1.5) == ((0.4, 0.1 * np.sin(3.3)), (1.5,))
    with pytest.raises(SimulationError, match="cannot be added"):
        w + Excitation()


def test_the_sweep_fails_a_point_where_any_channel_fails(designs, settings):
    """A sweep point of the two-mass plant's disturbed scenario, its disturbance scaled:
    the metrics are the worst channel's, so a point that only the second channel fails
    (its reference never reached) fails as a whole."""
    import math

    from inclpv.studies.sweep import scaled_scenario, sweep_row

    d = designs["two_masses", "incremental"]
    scenario = scaled_scenario(d["spec"].scenarios["disturbed"], 1.5, 1.0)
    loop = build_closed_loop(
        d["spec"], "incremental", d["result"].controller, scenario, designs["two_masses", "observer"].L
    )
    frame, record = simulate(loop, settings.simulation, d["spec"])
    ranges = {n: d["spec"].embeddings["incremental"].range[n] for n in d["spec"].embeddings["incremental"].names}
    row = sweep_row((0, 1.5, 1.0), scenario, frame, ranges, settings.metrics, record, n_outputs=2)
    assert row["settled_all_steps"] and row["disturbance"] == -4.5
    second = frame.copy()
    second["y[1]"] = second["y[1]"] * 0.5  # the second output now stops halfway
    broken = sweep_row((0, 1.5, 1.0), scenario, second, ranges, settings.metrics, record, n_outputs=2)
    first_only = sweep_row((0, 1.5, 1.0), scenario, second, ranges, settings.metrics, record, n_outputs=1)
    assert not broken["settled_all_steps"] and math.isnan(broken["settling_time"])
    assert (
        first_only["settled_all_steps"] and broken["max_segment_end_error"] > 10 * first_only["max_segment_end_error"]
    )
