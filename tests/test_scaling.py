"""Units that do not matter (inclpv.design.scaling): gamma_opt of a plant does not depend on the
units its states are written in, the scaling is undone exactly in the controller and the
Lyapunov matrices, and a problem the LMIs cannot take says how its data are conditioned."""

import control as ct
import numpy as np
import pytest

from inclpv.design.analysis import certify_polytopic
from inclpv.design.generalized_plant import GeneralizedPlant
from inclpv.design.scaling import AUTO_GAIN, PlantScaling, balance_plant
from inclpv.design.synthesis import synthesize, synthesize_state_feedback
from inclpv.errors import SolverError
from inclpv.model.settings import SynthesisSettings

from .test_lpv_problems import lti, measured_state, sgc97_example7, skogestad_example_2_11, two_parameter_plant

#: States expressed in units from 10^-3 to 10^3 of the plant's own.
UNITS = [(-3, 3), (3, -3)]


def in_units(P: ct.StateSpace, decades) -> ct.StateSpace:
    """P with its states x = T xs in other units, T = diag(10^decades[0] ... 10^decades[1])."""
    t = 10.0 ** np.linspace(*decades, P.nstates)
    return ct.ss(P.A * t[None, :] / t[:, None], P.B / t[:, None], P.C * t[None, :], P.D)


def six_decades(units=(0, 0)) -> GeneralizedPlant:
    """A plant of our own whose poles span six decades and whose weights differ by orders of
    magnitude: a mass on a spring of stiffness p1 in [1, 4] and damping p2 in [0.1, 0.5],
    driven through an actuator with its pole at 1e3 rad/s, position tracking weighted by
    W_P = (s/2 + 1)/(s + 1e-3) (its pole at 1e-3 rad/s), the control by 1e-2, the sensor noise by 1e-3.
    States: position, velocity, actuator, W_P; w = (r, n), z = (W_P e, 1e-2 u), y = e."""
    t = 10.0 ** np.linspace(*units, 4)

    def A(k, c):
        return np.array([[0, 1, 0, 0], [-k, -c, 1, 0], [0, 0, -1e3, 0], [-1, 0, 0, -1e-3]])

    lower, upper = (1.0, 0.1), (4.0, 0.5)
    affine = [A(0, 0), A(1, 0) - A(0, 0), A(0, 1) - A(0, 0)]  # A0 + k A_k + c A_c
    Bw = np.array([[0, 0], [0, 0], [0, 0], [1, -1e-3]])
    Bu = np.array([[0], [0], [1e3], [0]])
    Cz = np.array([[-0.5, 0, 0, 1 - 0.5e-3], [0, 0, 0, 0]])
    Dzw = np.array([[0.5, -0.5e-3], [0, 0]])
    Dzu = np.array([[0], [1e-2]])
    Cy = np.array([[-1.0, 0, 0, 0]])
    Dyw = np.array([[1.0, -1e-3]])
    return GeneralizedPlant.from_matrices(
        A=[a * t[None, :] / t[:, None] for a in affine],
        Bw=Bw / t[:, None],
        Bu=Bu / t[:, None],
        Cz=Cz * t[None, :],
        Dzw=Dzw,
        Dzu=Dzu,
        Cy=Cy * t[None, :],
        Dyw=Dyw,
        box={"stiffness": (lower[0], upper[0]), "damping": (lower[1], upper[1])},
        system="six_decades",
    )


@pytest.mark.parametrize("make", [skogestad_example_2_11, sgc97_example7])
@pytest.mark.parametrize("decades", UNITS)
def test_gamma_opt_does_not_depend_on_the_units_of_the_states(make, decades):
    """The same LTI problem in its own units and with states from 10^-3 to 10^3 of them: the
    same gamma_opt to 1e-5 relative (python-control's hinfsyn is the reference in the plant's
    own units); the controller of the rescaled plant keeps its bound on it. Posed as written,
    the rescaled problem fails and the message says how its data are conditioned."""
    P = make()
    _, _, reference, _ = ct.hinfsyn(P, 1, 1)
    own = synthesize(lti(P, "own_units")).gamma_opt
    scaled_plant = in_units(P, decades)
    result = synthesize(lti(scaled_plant, "other_units"))
    assert result.info["scaling"]["applied"] and result.info["scaling"]["norm_reduction"] > AUTO_GAIN
    assert result.gamma_opt == pytest.approx(own, rel=1e-5) and own == pytest.approx(reference, rel=1e-5)
    loop = scaled_plant.lft(result.controller.at([]), nu=1, ny=1)
    assert loop.poles().real.max() < 0 and ct.norm(loop, "inf") <= result.gamma * (1 + 1e-6)
    with pytest.raises(SolverError, match=r"badly conditioned.*span [0-9.e+]+, from \|.*balance would reduce"):
        synthesize(lti(scaled_plant, "other_units"), SynthesisSettings(scaling="none"))


def test_an_lpv_plant_whose_poles_span_six_decades_in_any_units():
    """The two-parameter plant of our own, poles from 1e-3 to 1e3 rad/s: gamma_opt in its own
    units and with its states in units 10^-3 ... 10^3 of them agree to 1e-5; each controller
    is certified on its plant."""
    own, other = six_decades(), six_decades(units=(3, -3))
    results = [synthesize(plant) for plant in (own, other)]
    assert results[1].info["scaling"]["applied"]
    assert results[1].gamma_opt == pytest.approx(results[0].gamma_opt, rel=1e-5)
    for plant, result in zip((own, other), results):
        certificate = certify_polytopic(plant, result.controller)
        assert certificate.gamma_certified <= result.gamma * (1 + 1e-6)


def test_state_feedback_in_other_units_keeps_gamma_and_measures_the_state():
    """State feedback on the two-parameter mass-spring-damper with its whole state measured,
    in its own units and with position and velocity in units 10^3 and 10^-3 of them: the same
    gamma_opt; the gain K(p) acts on the state in the plant's units (Dk = K_s T^-1 undoes
    the scaling), certified on the plant."""
    _, box, systems = two_parameter_plant()

    def plant(decades):
        moved = measured_state([in_units(sys, decades) for sys in systems])
        return GeneralizedPlant.from_vertex_systems(moved, n_u=2, n_y=2, box=box, system="msd_state")

    own, other = plant((0, 0)), plant((3, -3))
    results = [synthesize_state_feedback(p) for p in (own, other)]
    assert results[1].info["scaling"]["applied"] and not results[0].info["scaling"]["applied"]
    assert results[1].gamma_opt == pytest.approx(results[0].gamma_opt, rel=1e-5)
    certified = certify_polytopic(other, results[1].controller).gamma_certified
    assert certified <= results[1].gamma * (1 + 1e-6)


def test_the_scaling_is_undone_exactly():
    """Scaling the plant, then restoring a controller and X, Y of the scaled plant gives the
    same closed loop (eigenvalues and norm) and the same storage on the plant's own states;
    with powers of two the plant comes back bit for bit."""
    plant = six_decades(units=(3, -3))
    scaling = PlantScaling(
        states=np.array([2.0**-10, 0.5, 4.0, 2.0**9]), inputs=np.array([8.0]), outputs=np.array([0.25])
    )
    scaled = scaling.apply(plant)
    inverse = PlantScaling(1 / scaling.states, 1 / scaling.inputs, 1 / scaling.outputs)
    assert all(np.array_equal(a, b) for a, b in zip(inverse.apply(scaled).arrays().values(), plant.arrays().values()))
    result = synthesize(scaled)
    restored = scaling.restore_controller(result.controller)
    vertex = plant.vertices[1]
    scaled_loop = scaled.at(vertex).lft(result.controller.at(vertex), nu=1, ny=1)
    loop = plant.at(vertex).lft(restored.at(vertex), nu=1, ny=1)
    assert np.allclose(np.sort_complex(loop.poles()), np.sort_complex(scaled_loop.poles()), rtol=1e-6)
    assert ct.norm(loop, "inf") == pytest.approx(ct.norm(scaled_loop, "inf"), rel=1e-7)
    X, Y = scaling.restore_lyapunov(result.X, result.Y)
    x = np.arange(1.0, 5.0)
    xs = x / scaling.states
    assert x @ X @ x == pytest.approx(xs @ result.X @ xs, rel=1e-12)
    assert np.allclose(scaling.scale_lyapunov(X, Y)[1], result.Y, rtol=1e-12)


def test_auto_keeps_a_well_scaled_plant_as_written():
    """``auto`` balances only where that reduces the system matrix's norm by AUTO_GAIN or more:
    Skogestad and Postlethwaite's plant as published (a reduction of about 4) is solved as written,
    the same plant in other units is not."""
    own, other = lti(skogestad_example_2_11(), "own"), lti(in_units(skogestad_example_2_11(), (-3, 3)), "other")
    assert 1 < balance_plant(own, "auto").norm_reduction < AUTO_GAIN and balance_plant(own, "auto").is_identity
    assert not balance_plant(own, "balance").is_identity
    assert not balance_plant(other, "auto").is_identity and balance_plant(other, "none").is_identity
    with pytest.raises(SolverError, match="unknown synthesis.scaling 'units'"):
        synthesize(own, SynthesisSettings(scaling="units"))


def test_the_closed_loop_lyapunov_matrix_is_returned_in_the_plants_own_units():
    """On a plant solved in balanced units, the synthesis' closed-loop Lyapunov matrix is
    restored with the controller: in the plant's own units it satisfies the bounded-real LMI
    at γ at every vertex, and the certificate started from it agrees with the one from its
    own starts."""
    from inclpv.design.analysis import bounded_real_lmi, closed_loop_matrices

    plant = six_decades(UNITS[0])
    result = synthesize(plant, SynthesisSettings(scaling="balance"))
    assert result.info["scaling"]["applied"]
    for vertex in plant.vertices:
        lmi = bounded_real_lmi(
            *closed_loop_matrices(plant, result.controller, vertex), result.closed_loop_lyapunov, result.gamma
        )
        assert np.linalg.eigvalsh(lmi)[-1] <= 1e-7 * np.abs(lmi).max()
    seeded = certify_polytopic(plant, result.controller, lyapunov=result.closed_loop_lyapunov)
    assert seeded.gamma_certified == pytest.approx(
        certify_polytopic(plant, result.controller).gamma_certified, rel=1e-5
    )
