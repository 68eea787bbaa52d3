"""Rate-bounded analysis with parameter-dependent Lyapunov functions on grids: a constant P
gives the polytopic certificate; rate bounds order the gains between the frozen H-infinity
norms and the constant-matrix bound; the certificate is a storage function along simulated
trajectories whose rate keeps to the bound, and not along a faster one; bad rates are refused.
On an oscillator written here (known frozen norm 2 at every stiffness), on the paper's Duffing
design and on a plant with two scheduling variables."""

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import inclpv
from inclpv.design.analysis import certify_polytopic, closed_loop, parameter_grid
from inclpv.design.rate_bounded import Basis, GriddedLPV, closed_loop_rate_bounded_gain, rate_bounded_gain
from inclpv.design.synthesis import synthesize
from inclpv.errors import ConfigError, InfeasibleError

from .plants import two_carts_plant

#: Damping of the oscillator: every frozen loop from force to velocity peaks at 1 / DAMPING.
DAMPING = 0.5


def oscillator(p):
    """``x'' + DAMPING x' + (1 + p) x = w``, ``z = x'``: stiffness 1 + p."""
    A = np.array([[0.0, 1.0], [-1.0 - p[0], -DAMPING]])
    return A, np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1))


GRID = np.linspace(0.0, 3.0, 7)[:, None]


def frozen_norms(system, grid):
    return np.array([ct.norm(ct.ss(*system(p)), "inf") for p in grid])


@pytest.fixture(scope="module")
def slow():
    return rate_bounded_gain(oscillator, GRID, rates=[[-0.1, 0.1]], basis="affine")


def test_rate_bounds_order_the_gains_from_the_frozen_norm_up():
    """No constant P exists (the oscillator is not quadratically stable over fast stiffness
    changes); with a rate bound of 0 each frozen point gets its own P and gamma is the largest
    frozen norm (2); the bound grows with the rate and falls with a richer basis."""
    frozen = frozen_norms(oscillator, parameter_grid([0.0], [3.0], 25)).max()
    assert frozen == pytest.approx(1 / DAMPING, rel=1e-6)
    with pytest.raises(InfeasibleError):
        rate_bounded_gain(oscillator, GRID, basis="constant")
    gammas = [rate_bounded_gain(oscillator, GRID, rates=[[-r, r]], basis="affine").gamma for r in (0.0, 0.1, 1.0)]
    assert gammas[0] == pytest.approx(frozen, rel=1e-5)
    assert frozen * (1 - 1e-6) <= gammas[0] < gammas[1] < gammas[2]
    quadratic = rate_bounded_gain(oscillator, GRID, rates=[[-1.0, 1.0]], basis="quadratic")
    assert quadratic.gamma < gammas[2]


def test_the_certificate_holds_on_a_denser_grid_and_is_positive(slow):
    assert slow.holds_on_check_grid and len(slow.check_grid) > len(slow.grid)
    assert slow.gamma_check == slow.gamma
    for p in slow.check_grid:
        assert np.linalg.eigvalsh(slow.lyapunov(p))[0] > 0


def sinusoid(frequency: float, amplitude: float = 1.5):
    """p(t) = 1.5 + amplitude sin(frequency t): rates up to amplitude * frequency."""
    return lambda t: np.array([1.5 + amplitude * np.sin(frequency * t)])


def _storage_excess(result, p_of, x0, forced: bool, t_end: float = 60.0) -> float:
    """Simulate the oscillator from x0 along ``p_of(t)``, w a chirp (``forced``) or zero; return
    the largest ``V(t) - V(0) - int_0^t (gamma |w|^2 - |z|^2 / gamma)``, relative to V(0) plus
    the supplied energy: at most 0 where V is a storage function of the gain bound."""

    def w_of(t):
        return np.array([np.sin(0.3 * t + 0.02 * t**2) if forced else 0.0])

    def rhs(t, state):
        x = state[:2]
        A, B, C, D = oscillator(p_of(t))
        w = w_of(t)
        z = C @ x + D @ w
        return np.concatenate([A @ x + B @ w, [result.gamma * w @ w - z @ z / result.gamma, w @ w]])

    times = np.linspace(0.0, t_end, 6001)
    run = solve_ivp(rhs, (0.0, t_end), [*x0, 0.0, 0.0], t_eval=times, rtol=1e-10, atol=1e-12, method="DOP853")
    storage = np.array([x @ result.lyapunov(p_of(t)) @ x for t, x in zip(times, run.y[:2].T)])
    scale = storage[0] + result.gamma * run.y[3]
    return float(np.max((storage - storage[0] - run.y[2]) / np.maximum(scale, 1e-12)))


@pytest.mark.parametrize("x0, forced", [((0.0, 0.0), True), ((1.0, 0.0), False), ((0.0, 1.0), True)])
def test_the_certificate_is_a_storage_function_along_slow_trajectories(slow, x0, forced):
    """dV/dt <= gamma |w|^2 - |z|^2 / gamma along simulated trajectories whose rate keeps to
    the bound (|dp/dt| <= 0.09), measured by integration, not by the LMI."""
    assert _storage_excess(slow, sinusoid(0.06), x0, forced) <= 1e-6


@pytest.mark.parametrize("x0", [(1.0, 0.0), (0.0, 1.0)])
def test_a_quadratic_certificate_is_a_storage_function_within_its_rates(x0):
    """The quadratic basis at |dp/dt| <= 1 along a trajectory with rates up to 0.9: its
    gradients (d(p^2)/dp = 2p) enter dV/dt as the integration measures it."""
    quadratic = rate_bounded_gain(oscillator, GRID, rates=[[-1.0, 1.0]], basis="quadratic", check_grid=GRID)
    assert _storage_excess(quadratic, sinusoid(0.6), x0, forced=False) <= 1e-6


def test_the_certificate_fails_along_a_faster_trajectory(slow):
    """The same P(p) along a trajectory twenty times faster than the bound (|dp/dt| up to 3):
    V grows in a free response, so it is no storage function there: the rate bound is part
    of the certificate."""
    assert _storage_excess(slow, sinusoid(2.0), (1.0, 0.0), forced=False) > 0.1


def test_a_one_sided_rate_bound_certifies_the_direction_it_names():
    """Stiffness that only grows (dp/dt in [0, 1]) and stiffness that only falls ([-1, 0]) are
    other problems: each certificate is a storage function along a ramp in its own direction,
    and the falling one's is not along a rising ramp."""

    def rising(t):
        return np.array([min(t, 3.0)])

    grows = rate_bounded_gain(oscillator, GRID, rates=[[0.0, 1.0]], basis="affine")
    falls = rate_bounded_gain(oscillator, GRID, rates=[[-1.0, 0.0]], basis="affine")
    assert grows.gamma > falls.gamma
    for x0 in ((1.0, 0.0), (0.0, 1.0)):
        assert _storage_excess(grows, rising, x0, forced=False, t_end=6.0) <= 1e-6
    assert _storage_excess(falls, rising, (1.0, 0.0), forced=False, t_end=6.0) > 0.1


def test_a_constant_lyapunov_matrix_gives_the_polytopic_certificate():
    """On the paper's Duffing design, the constant-basis gain on a grid that contains the box's
    vertices equals certify_polytopic's (the dual LMI at the vertices, another formulation), on
    a grid of 3 points as of 9: a check that let large entries hide a violation accepted points
    10 % below (0.835)."""
    spec = inclpv.load_system("duffing")
    model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    plant = inclpv.build_generalized_plant(spec, model)
    design = synthesize(plant)
    gridded = closed_loop_rate_bounded_gain(plant, design.controller, basis="constant", points=3)
    finer = closed_loop_rate_bounded_gain(plant, design.controller, basis="constant", points=9)
    polytopic = certify_polytopic(plant, design.controller)
    assert gridded.gamma == pytest.approx(polytopic.gamma_certified, rel=1e-3)
    assert finer.gamma == pytest.approx(gridded.gamma, rel=1e-3)  # the vertices decide, not the grid
    assert gridded.gamma <= design.gamma * (1 + 1e-6) and gridded.holds_on_check_grid


@pytest.mark.slow  # a minute: 9 grid points, 4 rate vertices, a 12-state loop
def test_two_scheduling_variables_with_rate_bounds():
    """Two carts with two scheduling variables: an affine P(p) with rate bounds certifies at
    most the constant-matrix bound and at least the largest frozen norm, on the check grid too."""
    plant = two_carts_plant()
    design = synthesize(plant)
    constant = closed_loop_rate_bounded_gain(plant, design.controller, basis="constant", points=3)
    rated = closed_loop_rate_bounded_gain(plant, design.controller, rates=[[-0.1, 0.1]] * 2, basis="affine", points=3)
    frozen = max(ct.norm(closed_loop(plant, design.controller, p), "inf") for p in rated.check_grid)
    assert rated.basis.names == ("1", *plant.scheduling_names)
    assert frozen * (1 - 1e-6) <= rated.gamma <= constant.gamma * (1 + 1e-6)
    assert rated.holds_on_check_grid


@pytest.mark.parametrize(
    "rates, basis, message",
    [
        (None, "affine", r"needs rate bounds: with unbounded rates dP/dt is unbounded"),
        ([[0.1, -0.1]], "affine", r"one finite interval \[lower, upper\] \(lower <= upper\)"),
        ([[-np.inf, 1.0]], "affine", r"one finite interval"),
        ([[-1.0, 1.0], [-1.0, 1.0]], "affine", r"per scheduling variable \(1\)"),
        ([[-1.0, 1.0]], "cubic", r"unknown Lyapunov basis 'cubic'"),
    ],
)
def test_bad_rates_and_bases_are_refused(rates, basis, message):
    with pytest.raises(ConfigError, match=message):
        rate_bounded_gain(oscillator, GRID, rates=rates, basis=basis)


def test_a_basis_of_user_functions():
    """P(p) = P0 + cos(p) P1 + sin(p) P2, as an LPVTools user writes it for an angle: it solves,
    certifies at least the frozen norm, holds on its grid; between its points the check grid
    reports how far it is off (gridded conditions are not guaranteed between points)."""
    trig = Basis(
        ("1", "cos", "sin"),
        lambda p: np.array([1.0, np.cos(p[0]), np.sin(p[0])]),
        lambda p: np.array([[0.0], [-np.sin(p[0])], [np.cos(p[0])]]),
    )
    result = rate_bounded_gain(oscillator, GRID, rates=[[-0.1, 0.1]], basis=trig)
    assert result.basis.size == 3 and result.P.shape == (3, 2, 2)
    assert 1 / DAMPING * (1 - 1e-6) <= result.gamma
    on_grid = rate_bounded_gain(oscillator, GRID, rates=[[-0.1, 0.1]], basis=trig, check_grid=GRID)
    assert on_grid.holds_on_check_grid and np.isfinite(result.check_max_relative_eigenvalue)


def test_a_gridded_system_is_its_frozen_models_at_the_points_and_multilinear_between():
    def spinning(p):
        return [[-1.0 - 0.5 * np.cos(p[0]), p[1]], [-p[1], -1.0]], [[1.0], [0.0]], [[0.0, 1.0]], [[0.0]]

    axes = [np.linspace(0, np.pi, 4), np.array([0.0, 1.0, 3.0])]
    lpv = GriddedLPV.from_function(["angle", "speed"], axes, spinning)
    assert lpv.A.shape == (4, 3, 2, 2) and lpv.points.shape == (12, 2)
    for p in lpv.points:
        assert np.array_equal(lpv.matrices(p)[0], np.array(spinning(p)[0]))
    corners = [lpv.matrices([a, b])[0] for a in axes[0][1:3] for b in axes[1][1:3]]
    centre = [axes[0][1:3].mean(), axes[1][1:3].mean()]
    assert np.allclose(lpv.matrices(centre)[0], np.mean(corners, axis=0), rtol=0, atol=1e-14)
    with pytest.raises(ConfigError, match=r"lies outside the grid"):
        lpv.matrices([0.0, 3.5])


def test_a_gridded_system_gives_the_function_s_gain():
    """The oscillator given as frozen models on GRID: the same gain as from the function."""
    lpv = GriddedLPV.from_function(["p"], [GRID[:, 0]], oscillator)
    gridded = rate_bounded_gain(lpv, lpv.points, rates=[[-0.1, 0.1]], variables=lpv.names)
    direct = rate_bounded_gain(oscillator, GRID, rates=[[-0.1, 0.1]])
    assert gridded.gamma == pytest.approx(direct.gamma, rel=1e-6)
    assert gridded.basis.names == ("1", "p")


@pytest.mark.parametrize(
    "axes, A, message",
    [
        ([np.array([0.0, 0.0])], np.zeros((2, 1, 1)), r"strictly increasing"),
        ([np.array([0.0, 1.0])], np.zeros((3, 1, 1)), r"A has shape \(3, 1, 1\); expected \(2,\) \+ \(rows, columns\)"),
        ([np.array([0.0, 1.0])], np.full((2, 1, 1), np.nan), r"A is not finite"),
    ],
)
def test_a_malformed_grid_is_refused(axes, A, message):
    B, C, D = np.ones((2, 1, 1)), np.ones((2, 1, 1)), np.zeros((2, 1, 1))
    with pytest.raises(ConfigError, match=message):
        GriddedLPV(("p",), tuple(axes), A, B, C, D)


def test_a_coarse_grid_s_bound_is_raised_to_what_the_check_grid_supports():
    """Three grid points and a quadratic P at |dp/dt| <= 1: between the points the LMIs fail at
    the grid's gamma; gamma_check is the least gamma with which the same P(p) passes at every
    point of the 25-point check grid (just below it, it does not)."""
    from inclpv.design.rate_bounded import CHECK_TOLERANCE, _rate_vertices, _worst

    check = parameter_grid([0.0], [3.0], 25)
    coarse = rate_bounded_gain(oscillator, GRID[::3], rates=[[-1.0, 1.0]], basis="quadratic", check_grid=check)
    assert not coarse.holds_on_check_grid and coarse.gamma_check > coarse.gamma
    loops = [oscillator(p) for p in check]
    vertices = _rate_vertices(coarse.rates, 1)
    assert _worst(loops, check, vertices, coarse.basis, coarse.P, coarse.gamma_check) <= CHECK_TOLERANCE
    assert _worst(loops, check, vertices, coarse.basis, coarse.P, coarse.gamma_check * (1 - 1e-3)) > CHECK_TOLERANCE


def test_the_gain_does_not_depend_on_the_state_coordinates(slow):
    """The oscillator in units six decades apart (x = T xs, T = diag(1e3, 1e-3)): the same gain
    to 1e-4, holding on the check grid: the check measures each LMI where P(p) is the identity,
    so large entries cannot hide a violation behind its relative tolerance."""
    t = np.array([1e3, 1e-3])

    def rescaled(p):
        A, B, C, D = oscillator(p)
        return A * t[None, :] / t[:, None], B / t[:, None], C * t[None, :], D

    result = rate_bounded_gain(rescaled, GRID, rates=[[-0.1, 0.1]], basis="affine")
    assert result.gamma == pytest.approx(slow.gamma, rel=1e-4) and result.holds_on_check_grid
