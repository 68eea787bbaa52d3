"""Any LPV synthesis problem, not only the paper's weighting: generalized plants of any signal
sizes from python-control systems or matrices, LTI problems checked against python-control's
``hinfsyn`` (SLICOT), a singular problem that the Riccati formulas cannot take, and
performance matrices that depend on the scheduling."""

import control as ct
import numpy as np
import pytest

from inclpv.design.analysis import certify_polytopic, frozen_gains, parameter_grid
from inclpv.design.controller import LPVController
from inclpv.design.generalized_plant import GeneralizedPlant
from inclpv.design.synthesis import synthesize
from inclpv.errors import ConfigError

# --------------------------------------------------------------------------- reference problems


def sgc97_example7(d21: float = 2.0) -> ct.StateSpace:
    """Example 7 of Scherer, Gahinet and Chilali, "Multiobjective output-feedback control via
    LMI optimization", IEEE TAC 42(7), 1997 (the problem dkpy's tests compare its LMI
    synthesis with SLICOT's on): three states, one disturbance, two performance outputs."""
    A = np.array([[0, 10, 2], [-1, 1, 0], [0, 2, -5]], dtype=float)
    B = np.array([[1, 0], [0, 1], [1, 0]], dtype=float)  # (B1, B2)
    C = np.array([[1, 0, 0], [0, 0, 0], [0, 1, 0]], dtype=float)  # (C1; C2)
    D = np.array([[0, 0], [0, 1], [d21, 0]], dtype=float)  # [[D11, D12], [D21, D22]]
    return ct.ss(A, B, C, D, inputs=["w", "u"], outputs=["z1", "z2", "y"])


def skogestad_example_2_11() -> ct.StateSpace:
    """The mixed-sensitivity design of Skogestad and Postlethwaite, *Multivariable Feedback
    Control*, Example 2.11 (first design), as python-control's ``examples/robust_siso.py``
    builds it: G = 200 / ((10 s + 1)(0.05 s + 1)^2), W_P = (s/M + w_B) / (s + w_B A),
    W_u = 1, augmented by ``control.augw``."""
    s = ct.tf([1, 0], 1)
    G = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    M, wb, A = 1.5, 10, 1e-4
    return ct.ss(ct.augw(G, w1=(s / M + wb) / (s + wb * A), w2=ct.tf(1, 1)))


def lti(P: ct.StateSpace, name: str) -> GeneralizedPlant:
    return GeneralizedPlant.from_vertex_systems([P], n_u=1, n_y=1, system=name)


@pytest.mark.parametrize(
    "make, name", [(sgc97_example7, "sgc97_example7"), (skogestad_example_2_11, "skogestad_example_2_11")]
)
def test_an_lti_problem_reaches_hinfsyns_optimum_and_is_certified(make, name):
    """As a one-vertex LPV problem (n_p = 0) the LMI optimum is python-control's hinfsyn
    value to 1e-4; the delivered controller's closed loop is stable with an H-infinity norm
    (python-control's, SLICOT's AB13DD) below its gamma, as the independent certificate says."""
    P = make()
    plant = lti(P, name)
    assert plant.n_p == 0 and plant.vertices.shape == (1, 0)
    result = synthesize(plant)
    _, _, reference, _ = ct.hinfsyn(P, 1, 1)
    assert result.gamma_opt == pytest.approx(reference, rel=1e-4)
    loop = P.lft(result.controller.at([]), nu=1, ny=1)
    assert loop.poles().real.max() < 0
    norm = ct.norm(loop, "inf")
    certified = certify_polytopic(plant, result.controller).gamma_certified
    assert norm <= certified * (1 + 1e-6) and certified <= result.gamma * (1 + 1e-6)
    assert result.gamma_opt <= norm * (1 + 1e-6)  # no controller does better than the optimum


def test_a_singular_problem_that_the_riccati_formulas_cannot_take():
    """Example 7 with a noise-free measurement (D21 = 0): the Riccati-based synthesis needs
    D21 of full row rank (SLICOT's SB10AD does not even return on it, so it is not called);
    the LMIs solve it. Its gamma_opt is an infimum; the delivered controller stabilizes, and
    its certified and its actual (python-control) H-infinity norms lie between the infimum
    and its gamma. Near the singular problem the Riccati solution breaks down where the LMIs
    do not: with D21 = 0.01 SB10AD reports 0.28 for a controller whose loop has norm 18."""
    singular = sgc97_example7(d21=0.0)
    assert np.linalg.matrix_rank(singular.D[2:, :1]) == 0
    result = synthesize(lti(singular, "sgc97_noise_free"))
    loop = singular.lft(result.controller.at([]), nu=1, ny=1)
    assert loop.poles().real.max() < 0
    norm = ct.norm(loop, "inf")
    certified = certify_polytopic(lti(singular, "sgc97_noise_free"), result.controller).gamma_certified
    assert result.gamma_opt <= norm * (1 + 1e-6) <= certified * (1 + 2e-6) <= result.gamma * (1 + 3e-6)

    near = sgc97_example7(d21=0.01)
    _, riccati_loop, riccati_gamma, _ = ct.hinfsyn(near, 1, 1)
    near_result = synthesize(lti(near, "sgc97_near_singular"))
    near_loop = near.lft(near_result.controller.at([]), nu=1, ny=1)
    assert ct.norm(near_loop, "inf") <= near_result.gamma * (1 + 1e-6)  # the LMI controller keeps its bound
    assert ct.norm(riccati_loop, "inf") > 10 * riccati_gamma  # SB10AD's controller does not


def test_a_problem_without_a_control_weight_gets_a_stabilizing_controller():
    """Skogestad and Postlethwaite's plant and W_P with a weight on T instead of one on KS
    (``augw(G, w1=W_P, w3=0.5)``): D12 = 0, so hinfsyn's formulas do not apply. The optimum's
    X, Y make I - XY singular to working precision, and a controller reconstructed from them
    can pass the reconstruction LMI without stabilizing the loop; such a controller is
    refused and the next attempt delivers one whose loop is stable, with a norm below gamma.
    How close gamma_opt comes to that norm is the accuracy of the solve near the singular
    optimum, which the BLAS kernels decide: 0.07 % above it with OpenBLAS's Haswell kernel,
    2.5 % below with the baseline (Prescott) kernel; never above it by more than the solve's
    tolerance."""
    s = ct.tf([1, 0], 1)
    G = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    P = ct.ss(ct.augw(G, w1=(s / 1.5 + 10) / (s + 10 * 1e-4), w3=ct.tf(0.5, 1)))
    assert np.linalg.matrix_rank(P.D[:2, 1:]) == 0  # D12 = 0
    result = synthesize(lti(P, "skogestad_S_T"))
    loop = P.lft(result.controller.at([]), nu=1, ny=1)
    assert loop.poles().real.max() < 0
    norm = ct.norm(loop, "inf")
    assert norm <= result.gamma * (1 + 1e-6)
    assert result.gamma_opt <= norm * (1 + 1e-3)


# --------------------------------------------------------------------------- any sizes, affine performance


def two_parameter_plant(bounds=((0.5, 2.0), (0.0, 1.0))):
    """A plant of our own: two states, two disturbances (a force and sensor noise), three
    performance outputs, two controls, one measurement; p1 scales the damping, p2 the
    stiffness, and the performance output weights the position by (1 + 2 p2): C_z and
    D_zw depend on p, not only A."""

    def at(p1, p2):
        A = np.array([[0.0, 1.0], [-1.0 - 0.5 * p2, -0.4 * p1]])
        Bw = np.array([[0.0, 0.0], [1.0, 0.0]])
        Bu = np.array([[0.0, 0.0], [1.0, 0.5]])
        Cz = np.array([[1.0 + 2.0 * p2, 0.0], [0.0, 0.0], [0.0, 0.0]])
        Dzw = np.array([[0.0, 0.05 * p1], [0.0, 0.0], [0.0, 0.0]])
        Dzu = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        Cy = np.array([[1.0, 0.0]])
        Dyw = np.array([[0.0, 0.1]])
        return ct.ss(
            A,
            np.hstack([Bw, Bu]),
            np.vstack([Cz, Cy]),
            np.block([[Dzw, Dzu], [Dyw, np.zeros((1, 2))]]),
            inputs=["force", "noise", "u1", "u2"],
            outputs=["position", "effort1", "effort2", "y"],
        )

    box = {"damping": bounds[0], "stiffness": bounds[1]}
    corners = [(a, b) for a in bounds[0] for b in bounds[1]]  # box_vertices' order: the first variable slowest
    return at, box, [at(*c) for c in corners]


def test_a_plant_of_any_sizes_from_vertex_systems_keeps_its_names_and_affine_form():
    at, box, systems = two_parameter_plant()
    plant = GeneralizedPlant.from_vertex_systems(systems, n_u=2, n_y=1, box=box, system="two_parameter")
    assert (plant.n_w, plant.n_z, plant.n_u, plant.n_y, plant.n_p) == (2, 3, 2, 1, 2)
    assert plant.signals == {
        "w": ("force", "noise"),
        "z": ("position", "effort1", "effort2"),
        "u": ("u1", "u2"),
        "y": ("y",),
    }
    frozen = plant.at([1.2, 0.3])
    reference = at(1.2, 0.3)
    for name in ("A", "B", "C", "D"):
        np.testing.assert_allclose(getattr(frozen, name), getattr(reference, name), rtol=1e-13, atol=1e-14)
    assert frozen.input_labels == ["force", "noise", "u1", "u2"]
    assert np.any(plant.Czp) and np.any(plant.Dzwp) and not np.any(plant.Bwp)


def test_the_synthesis_certifies_a_plant_whose_performance_output_depends_on_p():
    """The vertex LMIs are exact for C_z(p), D_zw(p) affine: the frozen closed loops at a
    grid of interior points have H-infinity norms below the certified gamma, and that gamma
    lies above the largest frozen LTI optimum at the vertices."""
    at, box, systems = two_parameter_plant()
    plant = GeneralizedPlant.from_vertex_systems(systems, n_u=2, n_y=1, box=box, system="two_parameter")
    result = synthesize(plant)
    certified = certify_polytopic(plant, result.controller).gamma_certified
    assert certified <= result.gamma * (1 + 1e-6)
    vertex_optima = [ct.hinfsyn(sys, 1, 2)[2] for sys in systems]
    assert max(vertex_optima) <= result.gamma_opt * (1 + 1e-5)
    # an upper bound by other means: hinfsyn's LTI controller at the box's centre, certified over P
    # by the analysis LMI (one constant Lyapunov matrix), is a feasible point of the synthesis
    centre = np.mean(plant.box, axis=0)
    K, _, _, _ = ct.hinfsyn(at(*centre), 1, 2)
    n_k, n_p = K.nstates, plant.n_p
    constant = LPVController(
        vertices=plant.vertices,
        Ak0=K.A,
        Akp=np.zeros((n_p, n_k, n_k)),
        Bk0=K.B,
        Bkp=np.zeros((n_p, n_k, 1)),
        Ck0=K.C,
        Ckp=np.zeros((n_p, 2, n_k)),
        Dk0=K.D,
        Dkp=np.zeros((n_p, 2, 1)),
    )
    robust = certify_polytopic(plant, constant).gamma_certified
    assert max(vertex_optima) <= result.gamma_opt <= robust
    grid = parameter_grid(*plant.box, 5)
    gains = frozen_gains(plant, result.controller, grid)
    assert gains.stable.all() and gains.gains.max() <= certified * (1 + 1e-6)
    for p in grid[::6]:  # against python-control's own frozen plant, built independently of the affine form
        loop = at(*p).lft(result.controller.at(p), nu=2, ny=1)
        assert ct.norm(loop, "inf") <= certified * (1 + 1e-6)


def test_the_three_constructors_build_the_same_plant():
    at, box, systems = two_parameter_plant()
    from_vertices = GeneralizedPlant.from_vertex_systems(systems, n_u=2, n_y=1, box=box)
    base = at(0.0, 0.0)
    slopes = [
        ct.ss(
            *(
                np.asarray(m1) - np.asarray(m0)
                for m1, m0 in zip((at(*e).A, at(*e).B, at(*e).C, at(*e).D), (base.A, base.B, base.C, base.D))
            )
        )
        for e in ((1, 0), (0, 1))
    ]
    from_affine = GeneralizedPlant.from_affine([base, *slopes], n_u=2, n_y=1, box=box)
    from_matrices = GeneralizedPlant.from_matrices(
        A=[from_vertices.A0, *from_vertices.Ap],
        Bw=from_vertices.Bw,
        Bu=from_vertices.Bu,
        Cz=[from_vertices.Cz, *from_vertices.Czp],
        Dzw=[from_vertices.Dzw, *from_vertices.Dzwp],
        Dzu=from_vertices.Dzu,
        Cy=from_vertices.Cy,
        Dyw=from_vertices.Dyw,
        box=box,
    )
    for other in (from_affine, from_matrices):
        for p in ([0.5, 0.0], [2.0, 1.0], [1.1, 0.2]):
            for a, b in zip(
                (from_vertices.at(p).A, from_vertices.at(p).B, from_vertices.at(p).C, from_vertices.at(p).D),
                (other.at(p).A, other.at(p).B, other.at(p).C, other.at(p).D),
            ):
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)


def test_the_papers_generalized_plant_is_one_client_of_it(generalized):
    """The paper's plant rebuilt from its own vertex systems: the same matrices and names."""
    paper = generalized["disk", "incremental"]
    rebuilt = GeneralizedPlant.from_vertex_systems(
        paper.vertex_systems(), n_u=paper.n_u, n_y=paper.n_y, box=dict(zip(paper.scheduling_names, zip(*paper.box)))
    )
    assert rebuilt.signals == paper.signals
    for name in ("A0", "Ap", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw", "Dyu"):
        np.testing.assert_allclose(getattr(rebuilt, name), getattr(paper, name), rtol=1e-12, atol=1e-12, err_msg=name)


# --------------------------------------------------------------------------- bad input


def test_matrices_that_are_not_affine_in_p_are_refused_with_the_matrix_and_the_vertex():
    def at(a, b):  # a bilinear term: affine in each variable, not in both
        return ct.ss([[-a - a * b]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])

    corners = [(1, 0), (1, 1), (2, 0), (2, 1)]
    with pytest.raises(ConfigError, match=r"A is not affine in p: at p = \[2.0, 1.0\]"):
        GeneralizedPlant.from_vertex_systems([at(*c) for c in corners], n_u=1, n_y=1, box={"a": (1, 2), "b": (0, 1)})


def test_a_control_matrix_that_depends_on_p_is_refused():
    systems = [ct.ss([[-1.0]], [[1.0, b]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]]) for b in (1.0, 2.0)]
    with pytest.raises(ConfigError, match="Bu differs between the vertices"):
        GeneralizedPlant.from_vertex_systems(systems, n_u=1, n_y=1, box={"p": (0, 1)})
    P0, P1 = systems
    with pytest.raises(ConfigError, match="P_1: Bu must be zero"):
        GeneralizedPlant.from_affine([P0, P1], n_u=1, n_y=1, box={"p": (0, 1)})


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"box": {"p": (0, 1)}}, "4 systems for the 2 vertices"),
        ({"box": {"p": (1, 0)}}, "min <= max"),
    ],
)
def test_a_box_that_does_not_fit_is_refused(kwargs, message):
    system = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ConfigError, match=message):
        GeneralizedPlant.from_vertex_systems([system] * 4, n_u=1, n_y=1, **kwargs)


def test_signal_sizes_that_do_not_match_are_refused():
    with pytest.raises(ConfigError, match=r"Dzw has shape \(1, 1\), expected \(2, 1\)"):
        GeneralizedPlant.from_matrices(
            A=[[-1.0]],
            Bw=[[1.0]],
            Bu=[[1.0]],
            Cz=[[1.0], [0.0]],
            Dzw=[[0.0]],
            Dzu=[[0.0], [1.0]],
            Cy=[[1.0]],
            Dyw=[[1.0]],
        )
    with pytest.raises(ConfigError, match="leaves 0 disturbances"):
        GeneralizedPlant.from_vertex_systems([ct.ss([[-1.0]], [[1.0]], [[1.0], [1.0]], [[0.0], [0.0]])], n_u=1, n_y=1)


# --------------------------------------------------------------------------- the observer's attainable rate


@pytest.fixture(scope="module")
def mass_chain():
    """Three masses in a chain, forced and measured at its ends only: the middle one is seen
    through the (cubic) springs alone, so the observer cannot be as fast as the paper's."""
    import inclpv

    def chain(decay_rate, minimum=0.0):
        return inclpv.system(
            "three_masses",
            states=["q1", "v1", "q2", "v2", "q3", "v3"],
            inputs=["F1", "F3"],
            outputs={"q1": "q1", "q3": "q3"},
            parameters={"k": 0.2, "c": 0.05, "k3": 0.1},
            dynamics={
                "q1": "v1",
                "v1": "-k*(q1 - q2) - k3*(q1 - q2)**3 - c*v1 + F1",
                "q2": "v2",
                "v2": "k*(q1 - q2) + k3*(q1 - q2)**3 - k*(q2 - q3) - c*v2",
                "q3": "v3",
                "v3": "k*(q2 - q3) - c*v3 + F3",
            },
            state_region={s: ((-1, 1) if s.startswith("q") else (-2, 2)) for s in ["q1", "v1", "q2", "v2", "q3", "v3"]},
            embedding={
                kind: {"scheduling": {"p": "(q1 - q2)**2"}, "range": {"p": (0, 4)}}
                for kind in ("incremental", "standard")
            },
            weights={"W1": "0.5*(s + 3)/(s + 2*pi)", "W2": "10*(s + 50)/(s + 5e4)", "W3": 1.0, "M": "(s + 2*pi)/s"},
            scenarios={
                "step": {"horizon": 10, "reference": [[0, [0.0, 0.0]], [1, [0.3, -0.3]]], "disturbance": [0.1, 0.1]}
            },
            observer_decay_rate=decay_rate,
            observer_minimum_decay_rate=minimum,
        )

    import inclpv as package

    spec = chain(10.0)
    model = package.derive_embedding(package.NonlinearPlant.from_spec(spec), "incremental")
    return chain, spec, model


def test_an_infeasible_observer_says_which_rate_is_attainable(mass_chain):
    from inclpv.design.observer import design_observer, largest_decay_rate
    from inclpv.errors import SolverError

    chain, spec, model = mass_chain
    attainable = largest_decay_rate(model, spec.static_W3())
    assert 0.5 < attainable < 10  # well below the paper's 10 1/s
    with pytest.raises(
        SolverError,
        match=rf"infeasible for decay rate 10; the largest rate it certifies is "
        rf"{attainable:.4g} 1/s",
    ):
        design_observer(model, spec.static_W3(), spec.observer_decay_rate)
    # the bisection's answer is the boundary, to 2 %: 1 % above it the LMI is infeasible, or so
    # nearly that the solver cannot finish, or it certifies no more than 2 % above (near the
    # boundary Clarabel fails at some rates and not at others, as the BLAS kernels decide, and a
    # failed solve certifies nothing to the bisection)
    try:
        above = design_observer(model, spec.static_W3(), 1.01 * attainable).certified_decay_rate
    except SolverError as err:
        assert "infeasible" in str(err) or "solver CLARABEL failed" in str(err)
    else:
        assert above < 1.02 * attainable
    # well above: infeasible, or a solve the solver cannot finish, said so with the attainable rate
    with pytest.raises(
        SolverError,
        match=rf"(infeasible for decay rate {1.5 * attainable:g};|solver CLARABEL failed.*at decay rate "
        rf"{1.5 * attainable:g}; the LMI of Theorem 9:) the largest rate it certifies is {attainable:.4g} 1/s",
    ):
        design_observer(model, spec.static_W3(), 1.5 * attainable)
    assert design_observer(model, spec.static_W3(), attainable).certified_decay_rate >= attainable


def test_decay_rate_max_gets_the_attainable_rate_and_respects_a_minimum(mass_chain):
    from inclpv.design.observer import design_observer, largest_decay_rate
    from inclpv.errors import SolverError

    chain, spec, model = mass_chain
    maximal = chain("max", minimum=0.5)
    assert (maximal.observer_decay_rate, maximal.observer_minimum_decay_rate) == ("max", 0.5)
    observer = design_observer(model, spec.static_W3(), "max", minimum_decay_rate=0.5)
    assert observer.info["maximised"] and observer.decay_rate == largest_decay_rate(model, spec.static_W3())
    assert observer.certified_decay_rate >= observer.decay_rate
    with pytest.raises(SolverError, match=r"largest decay rate .* below the minimum 50"):
        design_observer(model, spec.static_W3(), "max", minimum_decay_rate=50.0)


# --------------------------------------------------------------------------- state feedback


def measured_state(systems):
    """The plants with the measurement replaced by the whole state (C_y = I, D_yw = 0)."""
    out = []
    for sys in systems:
        n = sys.nstates
        C = np.vstack([np.asarray(sys.C)[:3], np.eye(n)])
        D = np.vstack([np.asarray(sys.D)[:3], np.zeros((n, sys.ninputs))])
        out.append(ct.ss(sys.A, sys.B, C, D))
    return out


def test_state_feedback_is_certified_and_reaches_the_output_feedback_optimum():
    """With the whole state measured, the static gain K(p) = W(p) Q^-1: its frozen loops are
    stable with norms below the certified gamma, and its optimum is the output-feedback
    synthesis' on the same plant (with y = x the two LMI problems coincide)."""
    at, box, systems = two_parameter_plant()
    from inclpv.design.synthesis import synthesize_state_feedback

    plant = GeneralizedPlant.from_vertex_systems(measured_state(systems), n_u=2, n_y=2, box=box, system="msd_state")
    result = synthesize_state_feedback(plant)
    assert result.controller.n_states == 0 and result.gamma > result.gamma_opt
    certified = certify_polytopic(plant, result.controller).gamma_certified
    assert certified <= result.gamma * (1 + 1e-6)
    grid = parameter_grid(*plant.box, 5)
    gains = frozen_gains(plant, result.controller, grid)
    assert gains.stable.all() and gains.gains.max() <= certified * (1 + 1e-6)
    output_feedback = synthesize(plant)
    assert result.gamma_opt == pytest.approx(output_feedback.gamma_opt, rel=2e-3)


def test_state_feedback_needs_the_state_measured():
    from inclpv.design.synthesis import synthesize_state_feedback
    from inclpv.errors import SolverError

    _, box, systems = two_parameter_plant()
    plant = GeneralizedPlant.from_vertex_systems(systems, n_u=2, n_y=1, box=box, system="msd")
    with pytest.raises(SolverError, match=r"needs the full state measured \(C_y = I and D_yw = 0\)"):
        synthesize_state_feedback(plant)


def test_an_lti_plant_with_feedthrough_from_u_to_y_is_shifted_and_restored():
    """Example 7 with a feedthrough D_22 = 0.5 from u to y (a measurement that sees the
    input directly): synthesized for ytilde = y - D_22 u, the controller restored as
    K = Ks (I + D_22 Ks)^-1 has the same closed loop; gamma_opt equals hinfsyn's, which
    takes D_22 itself, and the loop's norm is below gamma. With scheduling the shift is
    refused: the restored controller would not be affine in p."""
    P = sgc97_example7()
    D = np.asarray(P.D).copy()
    D[2, 1] = 0.5
    shifted = ct.ss(P.A, P.B, P.C, D)
    result = synthesize(lti(shifted, "sgc97_feedthrough"))
    _, _, reference, _ = ct.hinfsyn(shifted, 1, 1)
    assert result.gamma_opt == pytest.approx(reference, rel=1e-4)
    loop = shifted.lft(result.controller.at([]), nu=1, ny=1)
    assert loop.poles().real.max() < 0 and ct.norm(loop, "inf") <= result.gamma * (1 + 1e-6)
    unshifted = P.lft(result.controller.at([]), nu=1, ny=1)  # the restored controller on the plant without D_22
    assert not np.allclose(ct.norm(unshifted, "inf"), ct.norm(loop, "inf"), rtol=1e-3)

    at, box, systems = two_parameter_plant()
    with_feedthrough = [ct.ss(s.A, s.B, s.C, np.asarray(s.D) + np.pad([[0.1, 0.0]], ((3, 0), (2, 0)))) for s in systems]
    plant = GeneralizedPlant.from_vertex_systems(with_feedthrough, n_u=2, n_y=1, box=box, system="msd_feedthrough")
    from inclpv.errors import SolverError

    with pytest.raises(SolverError, match="D_yu must be 0 with scheduling variables"):
        synthesize(plant)


def test_a_problem_whose_optimum_is_zero_gets_a_controller_at_the_floor():
    """python-control's own hinfsyn test plant (control/tests/robust_test.py, testHinfsyn, the
    values from Octave's SB10AD): x' = -x + w + u, z = x + u, y = x + w. A controller can cancel
    w's effect on z entirely, so the infimum is 0 (hinfsyn returns about 1e-8). The LMIs find
    it; the delivered gamma cannot be below the back-off step's margins, so it is
    GAMMA_FLOOR_MARGINS times backoff_margin, and the loop's norm and its certificate are below it."""
    from inclpv.design.synthesis import GAMMA_FLOOR_MARGINS

    P = ct.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    _, _, reference, _ = ct.hinfsyn(P, 1, 1)
    plant = lti(P, "python_control_hinfsyn_test")
    result = synthesize(plant)
    assert reference < 1e-6 and result.gamma_opt < 1e-6
    assert result.gamma == pytest.approx(GAMMA_FLOOR_MARGINS * 1e-4)  # the shipped backoff_margin
    loop = P.lft(result.controller.at([]), nu=1, ny=1)
    assert loop.poles().real.max() < 0 and ct.norm(loop, "inf") <= result.gamma
    assert certify_polytopic(plant, result.controller).gamma_certified <= result.gamma


@pytest.mark.parametrize(
    "names, message",
    [
        ({"system": "plant.v2"}, "system name 'plant.v2' is not a valid name: a letter or '_', then letters"),
        ({"kind": "lpv 2"}, "kind 'lpv 2' is not a valid name"),
        ({"box": {"p.1": (0.0, 1.0)}}, "scheduling variable 'p.1' is not a valid name"),
        (
            {"signals": {"w": ["d.1"], "z": ["e", "v"], "u": ["u"], "y": ["y"]}},
            "w signal 'd.1' is not a valid name: a non-empty text without '.' (python-control's rule",
        ),
    ],
)
def test_a_name_no_consumer_accepts_is_refused_where_the_plant_is_made(names, message):
    """A name with a "." passed the constructors and later broke python-control's systems (and
    the message then blamed the controller's feedthrough): it is refused where it enters, with
    the rule. The same plant with valid names builds."""
    matrices = dict(
        Bw=[[1.0]], Bu=[[1.0]], Cz=[[1.0], [0.0]], Dzw=[[0.0], [0.0]], Dzu=[[0.0], [1.0]], Cy=[[1.0]], Dyw=[[1.0]]
    )
    A = [[[-1.0]], [[0.1]]] if "box" in names else [[-1.0]]
    with pytest.raises(ConfigError) as info:
        GeneralizedPlant.from_matrices(A=A, **matrices, **names)
    assert message in str(info.value)
    valid = {"system": "plant_v2", "kind": "lpv_2", "box": {"p_1": (0.0, 1.0)}}
    fixed = {key: valid.get(key, value) for key, value in names.items()}
    if "signals" in fixed:
        fixed["signals"] = {"w": ["d[1]"], "z": ["e", "v"], "u": ["u"], "y": ["y"]}
    GeneralizedPlant.from_matrices(A=A, **matrices, **fixed).at(np.zeros(len(fixed.get("box", {}))))
