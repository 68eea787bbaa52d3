"""Discrete LPV controllers (inclpv.design.discretization): the exact method is the zero-order hold
to round-off, Euler and Tustin converge to the continuous controller at their orders, a
frozen discrete controller is python-control's c2d, and bad input gets one message."""

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from inclpv.design.controller import LPVController
from inclpv.design.discretization import discretize
from inclpv.errors import ConfigError


def controller(n_p: int = 1) -> LPVController:
    """A controller of our own: two states, two inputs, one output, a lightly damped mode whose
    frequency and damping move with p (affine), and a feedthrough."""
    Ak0 = np.array([[-0.4, 3.0], [-3.0, -0.4]])
    Akp = np.array([[[-0.2, 1.0], [-1.0, -0.2]]] * n_p)
    Bk0 = np.array([[1.0, 0.0], [0.5, 2.0]])
    Bkp = np.array([[[0.1, 0.0], [0.0, 0.3]]] * n_p)
    Ck0 = np.array([[1.0, -0.5]])
    Ckp = np.array([[[0.2, 0.0]]] * n_p)
    Dk0 = np.array([[0.3, 0.0]])
    Dkp = np.array([[[0.0, 0.1]]] * n_p)
    vertices = np.array([[0.0], [1.0]]) if n_p == 1 else np.zeros((1, 0))
    return LPVController(vertices=vertices, Ak0=Ak0, Akp=Akp, Bk0=Bk0, Bkp=Bkp, Ck0=Ck0, Ckp=Ckp, Dk0=Dk0, Dkp=Dkp)


@pytest.mark.parametrize("p", [[0.0], [0.37], [1.0]])
def test_the_exact_method_is_the_zero_order_hold_at_the_held_scheduling(p):
    """exp([[A, B], [0, 0]] Ts) gives the zero-order hold's Ad and Bd (Van Loan); the exact
    discretization at the scheduling p agrees with it to round-off, C and D unchanged."""
    K, Ts = controller(), 0.005
    A, B, C, D = K.matrices(p)
    n, m = B.shape
    block = expm(np.block([[A, B], [np.zeros((m, n)), np.zeros((m, m))]]) * Ts)
    Ad, Bd, Cd, Dd = discretize(K, Ts, "exact").matrices(p)
    np.testing.assert_allclose(Ad, block[:n, :n], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(Bd, block[:n, n:], rtol=1e-13, atol=1e-15)
    assert np.array_equal(Cd, C) and np.array_equal(Dd, D)


@pytest.mark.parametrize("method, c2d", [("exact", "zoh"), ("tustin", "bilinear"), ("euler", "euler")])
def test_a_frozen_discrete_controller_is_python_controls_c2d(method, c2d):
    K = controller()
    for p in ([0.0], [0.6]):
        ours, theirs = discretize(K, 0.01, method).at(p), ct.c2d(K.at(p), 0.01, c2d)
        assert ours.dt == theirs.dt == 0.01
        for name in "ABCD":
            np.testing.assert_allclose(getattr(ours, name), getattr(theirs, name), rtol=1e-12, atol=1e-14)


def _sampled_error(method: str, Ts: float, horizon: float = 2.0) -> float:
    """The largest difference between the discrete controller's output and the continuous
    one's at the samples, for e(t) = (sin 3t, 1 - cos 2t) from rest at a frozen p (e(0) = 0:
    Tustin's state is the trapezoidal rule's shifted by Ts/2 B e, so a controller started at
    rest with e(0) != 0 starts O(Ts) off)."""
    K, p = controller(), [0.5]
    A, B, C, D = K.matrices(p)
    e = lambda t: np.array([np.sin(3 * t), 1 - np.cos(2 * t)])  # noqa: E731
    steps = int(round(horizon / Ts))
    times = Ts * np.arange(steps + 1)
    sol = solve_ivp(lambda t, x: A @ x + B @ e(t), (0, horizon), np.zeros(2), t_eval=times, rtol=1e-12, atol=1e-14)
    exact = np.array([C @ x + D @ e(t) for t, x in zip(times, sol.y.T)])[:, 0]
    Kd, state, u = discretize(K, Ts, method), np.zeros(2), []
    for t in times:
        state, out = Kd.step(state, e(t), p)
        u.append(out[0])
    return float(np.abs(np.array(u) - exact).max())


@pytest.mark.parametrize("method, order", [("euler", 1), ("tustin", 2)])
def test_euler_and_tustin_converge_at_their_orders(method, order):
    """Halving Ts divides the output error at the samples by 2^order (within 15 %), down to
    an error far below the signal's size."""
    errors = [_sampled_error(method, Ts) for Ts in (0.02, 0.01, 0.005)]
    ratios = [a / b for a, b in zip(errors, errors[1:])]
    assert all(abs(r / 2**order - 1) < 0.15 for r in ratios), (errors, ratios)
    assert errors[-1] < (0.01 if order == 1 else 3e-5)


def test_a_static_gain_is_its_own_discretization():
    K = controller(0)
    static = LPVController(
        vertices=K.vertices,
        Ak0=np.zeros((0, 0)),
        Akp=np.zeros((0, 0, 0)),
        Bk0=np.zeros((0, 2)),
        Bkp=np.zeros((0, 0, 2)),
        Ck0=np.zeros((1, 0)),
        Ckp=np.zeros((0, 1, 0)),
        Dk0=K.Dk0,
        Dkp=np.zeros((0, 1, 2)),
    )
    _, u = discretize(static, 0.005, "tustin").step(np.zeros(0), np.array([2.0, 1.0]), [])
    assert u.tolist() == [0.6]


@pytest.mark.parametrize(
    "Ts, method, message",
    [
        (0.0, "exact", "positive number of seconds, not 0.0"),
        (-1e-3, "exact", "positive"),
        (float("nan"), "exact", "positive"),
        ("5ms", "exact", "positive"),
        (0.005, "zoh", "unknown discretization method 'zoh'; expected one of \\['exact', 'tustin', 'euler'\\]"),
    ],
)
def test_bad_input_is_refused_with_one_message(Ts, method, message):
    with pytest.raises(ConfigError, match=message):
        discretize(controller(), Ts, method)


def test_an_overflowing_matrix_exponential_is_refused():
    """A mode at +1000 rad/s over 1 s: exp(1000) overflows; the message says so and names the
    mode's size, rather than returning inf."""
    K = controller()
    fast = LPVController(
        **{
            **{f: getattr(K, f) for f in ("vertices", "Akp", "Bk0", "Bkp", "Ck0", "Ckp", "Dk0", "Dkp")},
            "Ak0": np.diag([1000.0, -1.0]),
        }
    )
    with pytest.raises(ConfigError, match=r"overflows at p = \[0.0\].*1e\+03 rad/s"):
        discretize(fast, 1.0, "exact").matrices([0.0])


def _designed(Ts: float = 0.01):
    """A controller designed at ``Ts`` (two vertices, two states, two inputs, one output)."""
    from inclpv.design.controller import DiscretePolytopicController

    Ak = np.array([[[0.5, 0.1], [0.0, 0.6]], [[0.7, 0.0], [0.2, 0.8]]])
    return DiscretePolytopicController(
        np.array([[0.0], [1.0]]), Ts, Ak, np.ones((2, 2, 2)), np.array([[1.0, 0.5]]), np.array([[0.1, 0.0]])
    )


def test_every_controller_follows_the_one_protocol():
    """Continuous, discretized and designed in discrete time: the same attributes, and the
    frozen python-control system carries the controller's own dt."""
    from inclpv.design.controller import Controller

    K = controller()
    for candidate, dt, method in (
        (K, 0.0, "continuous"),
        (K.discretize(0.02, "tustin"), 0.02, "tustin"),
        (_designed(), 0.01, "designed"),
    ):
        assert isinstance(candidate, Controller)
        assert (candidate.dt, candidate.method) == (dt, method)
        assert (candidate.n_states, candidate.n_inputs, candidate.n_outputs) == (2, 2, 1)
        frozen = candidate.at([0.4])
        assert frozen.dt == dt and np.array_equal(frozen.A, candidate.matrices([0.4])[0])
        np.testing.assert_array_equal(candidate.vertices, [[0.0], [1.0]])


def test_discretize_runs_each_controller_at_a_sampling_time_or_says_why_not():
    K, designed = controller(), _designed(0.01)
    Kd = K.discretize(0.01)
    assert Kd.discretize(0.01) is Kd and discretize(Kd, 0.01, "exact") is Kd
    resampled = Kd.discretize(0.02, "euler")  # the continuous design discretized anew
    assert resampled.continuous is K and (resampled.Ts, resampled.method) == (0.02, "euler")
    assert designed.discretize(0.01, "tustin") is designed  # discrete already: the method does not apply
    with pytest.raises(ConfigError, match=r"designed for Ts = 0.01 s and cannot run at Ts = 0.02 s"):
        discretize(designed, 0.02)
