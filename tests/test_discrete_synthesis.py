"""The discrete-time synthesis: the generalized plant discretized at Ts, the delta-operator
bounded-real lemma at the vertices, the reconstructed controller certified at every vertex.
Known answers: an LTI plant's discrete optimum is the continuous optimum of its bilinear
transform (python-control's hinfsyn), and as Ts -> 0 the discrete optimum tends to the
continuous one; a Ts at which sampling merges two modes is refused. On plants written for the
tests (an oscillator; two carts with two inputs and two scheduling variables) and on the
paper's, in the experiment twin."""

import control as ct
import cvxpy as cp
import numpy as np
import pytest

import inclpv
from inclpv.design.analysis import discrete_lti_optimum, frozen_gains, lti_optimum, parameter_grid
from inclpv.design.controller import DiscretePolytopicController
from inclpv.design.discrete_synthesis import (
    delta_bounded_real_lmi,
    discrete_bounded_real_lmi,
    discrete_closed_loop,
    discretize_plant,
    synthesize_discrete,
)
from inclpv.design.discretization import box_coordinates
from inclpv.design.generalized_plant import GeneralizedPlant
from inclpv.design.synthesis import synthesize
from inclpv.errors import ConfigError

from .plants import two_carts_plant
from .test_lpv_problems import sgc97_example7, skogestad_example_2_11

s = ct.tf("s")
#: A lightly damped oscillator, its error weighted by W1 (integral-like below 0.1 rad/s) and
#: its input by W2 (a high-pass): z = (W1 (r - y), W2 u), y = r - G u.
OSCILLATOR = ct.ss(
    ct.augw(ct.ss(ct.tf([1], [1, 0.2, 4])), w1=ct.ss(0.5 * (s + 10) / (s + 0.1)), w2=ct.ss(0.1 * (s + 1) / (s + 100)))
)


@pytest.fixture(scope="module")
def oscillator() -> GeneralizedPlant:
    return GeneralizedPlant.from_vertex_systems([OSCILLATOR], n_u=1, n_y=1, system="oscillator")


@pytest.fixture(scope="module")
def carts() -> GeneralizedPlant:
    return two_carts_plant()


@pytest.fixture(scope="module")
def carts_design(carts):
    return synthesize_discrete(carts, 0.05)


def _bilinear_optimum(P, Ts: float) -> float:
    """The H-infinity optimum of the ZOH discretization of P at Ts, by hinfsyn on its bilinear
    transform ``s = (z - 1) / (z + 1)`` (which keeps the infinity norm of every closed loop), its
    D_yu set to zero (a loop shift: the same optimum)."""
    Pd = ct.c2d(P, Ts, "zoh")
    A, B, C, D = (np.asarray(m, float) for m in (Pd.A, Pd.B, Pd.C, Pd.D))
    F = np.linalg.inv(A + np.eye(len(A)))
    Dc = D - C @ F @ B
    Dc[-1, -1] = 0.0
    return lti_optimum(ct.ss(F @ (A - np.eye(len(A))), np.sqrt(2) * F @ B, np.sqrt(2) * C @ F, Dc), 1, 1)


@pytest.mark.parametrize("Ts", [0.01, 0.05, 0.5])
def test_an_lti_optimum_is_that_of_the_bilinear_transform(oscillator, Ts):
    result = synthesize_discrete(oscillator, Ts)
    assert result.gamma_opt == pytest.approx(_bilinear_optimum(OSCILLATOR, Ts), rel=1e-4)


#: An unstable first-order plant, ``x' = x + w1 + u``, ``z = (x, u)``, ``y = x + w2``: time constant 1 s.
UNSTABLE = ct.ss([[1.0]], [[1.0, 0, 1.0]], [[1.0], [0], [1.0]], [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
#: Sampling times from 1e-4 s to 3 times the slowest time constant of the plant (the
#: oscillator's 10 s, Example 7's 1.8 s), 10 times (the unstable plant's 1 s), or once
#: (Skogestad and Postlethwaite's Example 2.11 to 0.3 times G's 10 s; beyond, it is solved inexactly or stops
#: with an error, see the explanation page on discrete-time synthesis).
SWEEP = [
    *[("oscillator", OSCILLATOR, Ts) for Ts in (1e-4, 1e-3, 1e-2, 0.1, 1.0, 3.0, 30.0)],
    *[("unstable", UNSTABLE, Ts) for Ts in (1e-4, 1e-2, 0.1, 1.0, 3.0, 10.0)],
    *[("sgc97_example7", sgc97_example7(), Ts) for Ts in (1e-4, 1e-2, 0.3, 1.0, 3.0)],
    *[("skogestad_example_2_11", skogestad_example_2_11(), Ts) for Ts in (1e-4, 1e-3, 5e-3, 0.05, 0.3, 3.0)],
]


@pytest.mark.parametrize("name, P, Ts", SWEEP, ids=[f"{name}-{Ts:g}s" for name, _, Ts in SWEEP])
def test_the_lti_optimum_is_slicots_across_sampling_times(name, P, Ts):
    """With default settings, gamma_opt of the delta-operator LMIs equals SLICOT's SB10DD
    optimum on the ZOH plant within 0.5 %, from 1e-4 s to slow sampling; where it lies
    further below, the delivered controller proves SB10DD's answer too high (its loop's
    norm is below it). The delivered controller stabilizes SB10DD's plant and meets its gamma."""
    result = synthesize_discrete(GeneralizedPlant.from_vertex_systems([P], n_u=1, n_y=1, system=name), Ts)
    assert result.info["formulation"] == "reduced" and result.info["scaling"]["applied"] in (True, False)
    Pd = ct.c2d(P, Ts, "zoh")
    loop = Pd.lft(result.controller.at([]), nu=1, ny=1)
    assert np.abs(loop.poles()).max() < 1
    achieved = ct.linfnorm(loop, tol=1e-10)[0]
    assert result.gamma_opt * (1 - 1e-5) <= achieved <= result.gamma * (1 + 1e-6)
    reference = discrete_lti_optimum(Pd, 1, 1)
    assert result.gamma_opt <= reference * (1 + 5e-3)
    assert result.gamma_opt >= reference * (1 - 5e-3) or achieved < reference


def test_the_delivered_lti_controller_meets_its_gamma(oscillator):
    """The discrete closed loop's ℓ2 gain (python-control's linfnorm), below γ and near it."""
    result = synthesize_discrete(oscillator, 0.05)
    loop = ct.ss(*discrete_closed_loop(result.plant, result.controller, []), 0.05)
    gain = ct.linfnorm(loop, tol=1e-10)[0]
    assert result.gamma_opt * (1 - 1e-6) < gain < result.gamma


def test_as_the_sampling_gets_faster_the_optimum_tends_to_the_continuous_one(oscillator):
    """From above, and to first order in Ts (w held over a sample is an O(Ts) change of the
    problem): the excess falls tenfold from 1 ms to 0.1 ms."""
    continuous = synthesize(oscillator).gamma_opt
    optima = [synthesize_discrete(oscillator, Ts).gamma_opt for Ts in (0.5, 0.05, 1e-3, 1e-4)]
    assert optima[0] > optima[1] > optima[2] > optima[3] > continuous * (1 - 1e-6)
    assert (optima[3] - continuous) / (optima[2] - continuous) == pytest.approx(0.1, abs=0.03)
    assert optima[3] == pytest.approx(continuous, rel=2e-3)


def test_the_zoh_is_exact_at_each_vertex(carts):
    discrete = discretize_plant(carts, 0.05)
    for k, vertex in enumerate(carts.vertices):
        reference = ct.c2d(carts.at(vertex), 0.05, "zoh")
        assert np.allclose(discrete.A[k], reference.A, atol=1e-12)
        assert np.allclose(np.hstack([discrete.Bw[k], discrete.Bu[k]]), reference.B, atol=1e-12)
        assert np.allclose(discrete.A_delta[k] * 0.05 + np.eye(carts.n_states), reference.A, atol=1e-12)


# --------------------------------------------------------------------------- the LPV design


def test_the_design_is_certified_at_every_vertex_by_an_independent_check(carts_design):
    """The shift-operator lemma (not the delta form the synthesis uses) holds for the
    reconstructed loop with the returned Xcl at every vertex, and its poles are inside the
    unit circle."""
    result = carts_design
    for vertex in result.plant.vertices:
        A, B, C, D = discrete_closed_loop(result.plant, result.controller, vertex)
        assert np.abs(np.linalg.eigvals(A)).max() < 1
        lmi = discrete_bounded_real_lmi(A, B, C, D, result.Xcl / result.plant.Ts, result.gamma)
        assert np.linalg.eigvalsh(lmi)[0] > 0
        assert (
            np.linalg.eigvalsh(
                delta_bounded_real_lmi((A - np.eye(len(A))) / 0.05, B / 0.05, C, D, result.Xcl, result.gamma, 0.05)
            )[-1]
            < 0
        )


def test_one_lyapunov_matrix_found_from_scratch_certifies_the_polytope(carts_design):
    """A common P for the four vertex loops, found by an LMI solve of its own, at the delivered γ."""
    result = carts_design
    loops = [discrete_closed_loop(result.plant, result.controller, v) for v in result.plant.vertices]
    n = loops[0][0].shape[0]
    P = cp.Variable((n, n), symmetric=True)
    constraints = [P >> 1e-6 * np.eye(n)]
    for A, B, C, D in loops:
        n_w, n_z = B.shape[1], C.shape[0]
        lmi = cp.bmat(
            [
                [P, P @ A, P @ B, np.zeros((n, n_z))],
                [A.T @ P, P, np.zeros((n, n_w)), C.T],
                [B.T @ P, np.zeros((n_w, n)), result.gamma * np.eye(n_w), D.T],
                [np.zeros((n_z, n)), C, D, result.gamma * np.eye(n_z)],
            ]
        )
        constraints.append((lmi + lmi.T) / 2 >> 1e-9 * np.eye(lmi.shape[0]))
    problem = cp.Problem(cp.Minimize(0), constraints)
    problem.solve(solver="CLARABEL")
    assert problem.status == "optimal"


def test_the_controller_is_the_polytope_of_its_vertex_controllers(carts, carts_design):
    """Inside the box, Ak(p) is the multilinear interpolation of the vertex matrices; Ck, Dk
    are constant; the frozen loops on a grid of the box (the plant's exact ZOH there, not the
    polytopic model) are stable with gains near γ."""
    K = carts_design.controller
    middle = carts.vertices.mean(axis=0)
    assert np.allclose(K.matrices(middle)[0], K.Ak.mean(axis=0))
    assert np.allclose(box_coordinates(carts.vertices, carts.vertices[2]), np.eye(4)[2])
    gains = frozen_gains(carts, K, parameter_grid(*carts.box, 5))
    assert gains.all_stable
    assert gains.gamma_frozen_max < 1.02 * carts_design.gamma


def test_the_discrete_optimum_is_above_the_continuous_and_approaches_it(carts, carts_design):
    """At 50 ms the carts' (slowest mode about 1 rad/s, W2 at 100 rad/s) discrete optimum pays for the
    sampling; at 1 ms it is within 2 % of the continuous synthesis' (whose controller's C_k, D_k
    may vary with p, where the discrete design's are constant)."""
    continuous = synthesize(carts).gamma_opt
    fast = synthesize_discrete(carts, 1e-3).gamma_opt
    assert carts_design.gamma_opt > 1.3 * fast
    assert fast == pytest.approx(continuous, rel=0.02)


# --------------------------------------------------------------------------- bad input


def test_a_sampling_time_that_merges_two_modes_is_refused():
    """An undamped oscillation at 2 rad/s sampled at Ts = π/2: both modes map to z = -1, and one
    input cannot steer the double mode (nor one output see it)."""
    plant = GeneralizedPlant.from_matrices(
        A=[[0, 2.0], [-2.0, 0]],
        Bw=[[1.0], [0]],
        Bu=[[0], [1.0]],
        Cz=[[1.0, 0]],
        Dzw=[[0]],
        Dzu=[[0.1]],
        Cy=[[1.0, 0]],
        Dyw=[[0.1]],
    )
    assert discretize_plant(plant, 0.5).Ts == 0.5
    with pytest.raises(ConfigError, match=r"not stabilizable from u at p = \[\] \(mode z = -1"):
        synthesize_discrete(plant, np.pi / 2)


def test_a_feedthrough_no_controller_changes_sets_the_optimum():
    """z = w, whatever u does: every controller has gain 1 from w to z, so γ_opt = 1."""
    plant = GeneralizedPlant.from_matrices(
        A=[[-1.0]], Bw=[[1.0]], Bu=[[1.0]], Cz=[[0.0]], Dzw=[[1.0]], Dzu=[[0.0]], Cy=[[1.0]], Dyw=[[0.1]]
    )
    result = synthesize_discrete(plant, 0.1)
    assert result.gamma_opt == pytest.approx(1.0, rel=1e-5)


def test_a_bad_sampling_time_and_a_bad_controller_are_refused(oscillator):
    from inclpv.errors import ConfigError

    with pytest.raises(ConfigError, match="positive number of seconds"):
        synthesize_discrete(oscillator, -0.1)
    with pytest.raises(ConfigError, match="Bk has shape"):
        DiscretePolytopicController(
            np.zeros((1, 0)), 0.1, np.zeros((1, 2, 2)), np.zeros((1, 3, 1)), np.zeros((1, 2)), np.zeros((1, 1))
        )


# --------------------------------------------------------------------------- in the experiment twin


@pytest.fixture(scope="module")
def duffing_at_5ms():
    import dataclasses

    import inclpv

    spec = inclpv.load_system("config/systems/duffing.yaml")
    fitted = dataclasses.replace(spec, weights=spec.sampled_design.weights)
    model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    design = synthesize_discrete(inclpv.build_generalized_plant(fitted, model), 0.005)
    L = inclpv.design_observer(model, spec.static_W3(), spec.observer_decay_rate).L
    return spec, design, L


def test_a_discrete_design_runs_in_the_twin_as_designed(duffing_at_5ms, compiler):
    """The sampled controller steps with the design's own matrices (no discretization), and the
    disturbed run tracks its step and estimates the disturbance; compiled (its C code,
    inclpv.compile_loop), the run is the Python run."""
    import inclpv

    spec, design, L = duffing_at_5ms
    scenario = spec.scenarios["disturbed"]
    loop = inclpv.build_closed_loop(
        spec, "incremental", design.controller, scenario, L, sampling=inclpv.Sampling(0.005)
    )
    assert loop.discrete.K is design.controller
    frame, info = inclpv.simulate(loop)
    assert info["status"] == "completed"
    assert float(frame["y"].iloc[-1]) == pytest.approx(0.5, abs=1e-3)
    assert float(frame["d_hat"].iloc[-1]) == pytest.approx(scenario.disturbance[0], rel=1e-3)
    compiled, compiled_info = inclpv.simulate(inclpv.compile_loop(loop, compiler))
    assert compiled_info["controller"] == "compiled C" and compiled_info["status"] == "completed"
    assert np.abs(compiled["u"].to_numpy() - frame["u"].to_numpy()).max() < 1e-6 * np.abs(frame["u"]).max()


def test_a_discrete_design_runs_only_where_it_was_designed(duffing_at_5ms):
    import inclpv
    from inclpv.errors import ConfigError, SimulationError

    spec, design, L = duffing_at_5ms
    scenario = spec.scenarios["undisturbed"]
    with pytest.raises(ConfigError, match=r"designed for Ts = 0.005 s and cannot run at Ts = 0.01 s"):
        inclpv.build_closed_loop(spec, "incremental", design.controller, scenario, L, sampling=inclpv.Sampling(0.01))
    with pytest.raises(SimulationError, match="runs in a sampled-data loop"):
        inclpv.build_closed_loop(spec, "incremental", design.controller, scenario, L)
    with pytest.raises(ConfigError, match="velocity form is built from a continuous controller"):
        inclpv.build_closed_loop(spec, "velocity", design.controller, scenario, sampling=inclpv.Sampling(0.005))


# --------------------------------------------------------------------------- the comparison


@pytest.mark.integration
def test_the_comparison_at_20_ms_tells_each_design_apart():
    """The disk at 20 ms, the state measured exactly: forward Euler makes the continuous
    design's fast modes unstable (its sampled-data gain infinite, every run stopped there); the
    pole region |s| < 78.5 rad/s cannot be met with W2's pole at -300 (named); the discrete
    design is certified and its runs complete; each design's gain is on the same weights, and
    the continuous design's is several times its γ. The study is a library function: no
    config file, no artifacts."""
    from inclpv.studies.design_comparison import COMPARED_DESIGNS, design_comparison_point

    point = design_comparison_point(inclpv.load_system("disk"), 0.02, "ideal")
    assert [(d.design, d.discretization) for d in point.designs] == list(COMPARED_DESIGNS)
    missing = [d for d in point.designs if d.results is None]
    assert [(d.design, "-300 of W2_x0" in d.why_not) for d in missing] == [("pole region", True)]
    assert point.observer_decay_rate == 30.0  # the sampled_design block's observer, for every design
    table = point.to_frame()
    by = {name: rows for name, rows in table.groupby(["design", "discretization"])}
    assert set(by) == {
        ("continuous", "exact"),
        ("continuous", "tustin"),
        ("continuous", "euler"),
        ("pole region", "exact"),
        ("discrete", "designed"),
    }
    euler = by["continuous", "euler"]
    assert np.isinf(euler.sampled_data_gain).all() and (euler.status == "left_region").all()
    region = by["pole region", "exact"]
    assert region.status.isna().all() and region.why_not.str.contains(r"-300 of W2_x0 is unobservable").all()
    discrete = by["discrete", "designed"]
    assert (discrete.status == "completed").all() and (discrete.gamma > discrete.gamma_opt).all()
    assert np.isfinite(discrete.sampled_data_gain).all()
    exact = by["continuous", "exact"]
    assert (exact.sampled_data_gain > 5 * exact.gamma).all()
    assert sorted(set(table.kind)) == ["incremental", "standard"] and set(table.Ts) == {0.02}


def test_the_comparison_figure_draws_what_the_table_says():
    """A design's gains are the points of its line; a Ts where a claim fails is an open marker,
    a design that does not exist there has no point."""
    import pandas as pd

    from inclpv.workflow.figures import design_comparison_figure

    rows = []
    for Ts, gain, holds in ((0.001, 1.5, True), (0.01, 4.0, False)):
        for design, method in (("discrete", "designed"), ("pole region", "exact")):
            exists = not (design == "pole region" and Ts == 0.01)
            for kind in ("standard", "incremental"):
                rows.append(
                    {
                        "system": "plant",
                        "design": design,
                        "discretization": method,
                        "kind": kind,
                        "scenario": "s",
                        "Ts": Ts,
                        "measurement": "ideal",
                        "status": "completed" if exists else np.nan,
                        "sampled_data_gain": gain + (kind == "incremental") if exists else np.nan,
                        "claims": 1 if exists else 0,
                        "claims_supported": int(holds) if exists else 0,
                    }
                )
    fig = design_comparison_figure(pd.DataFrame(rows), {})
    incremental = fig.axes[1]
    lines = {line.get_label(): line for line in incremental.get_lines() if not line.get_label().startswith("_")}
    assert lines["discrete"].get_ydata().tolist() == [2.5, 5.0]
    assert lines["pole region"].get_ydata().tolist() == [2.5]
    filled = [
        c
        for c in incremental.collections
        if len(c.get_offsets()) and len(c.get_facecolor()) and c.get_facecolor()[0][3] > 0
    ]
    assert sorted(float(c.get_offsets()[0][1]) for c in filled) == [2.5, 2.5]  # the 1 ms points


def test_the_comparison_summary_has_a_row_per_design_and_kind(tmp_path):
    """Two points' rows (one design existing, one not): the summary counts each kind's completed
    runs, keeps the design's numbers and says why a design does not exist."""
    import pandas as pd

    from inclpv.workflow.artifacts import read_artifact, write_artifact
    from inclpv.workflow.stages import design_comparison_table_stage

    points = []
    for Ts in (0.001, 0.01):
        rows = [
            {
                "system": "plant",
                "design": "discrete",
                "discretization": "designed",
                "kind": kind,
                "scenario": scenario,
                "status": "completed" if (scenario, Ts) != ("disturbed", 0.01) else "left_region",
                "gamma": 1.5,
                "sampled_data_gain": 2.0 * Ts * 1000,
                "fastest_controller_pole": 100.0,
                "claims": 1,
                "claims_supported": int(Ts < 0.005),
                "why_not": np.nan,
                "Ts": Ts,
                "measurement": "ideal",
            }
            for kind in ("standard", "incremental")
            for scenario in ("undisturbed", "disturbed")
        ]
        rows += [
            {
                "system": "plant",
                "design": "pole region",
                "discretization": "exact",
                "kind": kind,
                "scenario": np.nan,
                "status": np.nan,
                "gamma": np.nan,
                "sampled_data_gain": np.nan,
                "fastest_controller_pole": np.nan,
                "claims": 0,
                "claims_supported": 0,
                "why_not": "the mode -300 of W2_x0 is unobservable from y",
                "Ts": Ts,
                "measurement": "ideal",
            }
            for kind in ("standard", "incremental")
        ]
        path = tmp_path / f"point_{round(Ts * 1e6)}us.csv"
        write_artifact(path, pd.DataFrame(rows), stage="design_comparison")
        points.append(path)
    design_comparison_table_stage(points, tmp_path / "table.csv", tmp_path / "summary.csv")
    summary = read_artifact(tmp_path / "summary.csv", stage="tables").data
    assert len(summary) == 2 * 2 * 2  # Ts, design, kind
    discrete = summary[summary.design == "discrete"].set_index(["Ts", "kind"])
    assert discrete.loc[(0.001, "standard"), "runs_completed"] == "2 of 2"
    assert discrete.loc[(0.01, "incremental"), "runs_completed"] == "1 of 2"
    assert discrete.loc[(0.01, "standard"), "sampled_data_gain"] == 20.0
    assert discrete.claims_held.tolist() == [1, 1, 0, 0]
    region = summary[summary.design == "pole region"]
    assert (region.runs_completed == "0 of 0").all() and region.why_not.str.contains("W2_x0").all()
