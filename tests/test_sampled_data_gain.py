"""The sampled-data gain (inclpv.design.analysis.sampled_data_gain, by fast-rate lifting), on plants
written here: the lifted loop's response is the continuous plant's, integrated exactly under
a sinusoidal w with the controller's output held (an independent computation), to the order
of the fast step; the gain bounds what a sinusoid gets through and comes within a few per
cent of the worst one; it converges in the fast rate; as Ts -> 0 it tends to the continuous
loop's norm; and a plant whose w reaches the sampler directly is refused."""

import control as ct
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import minimize_scalar

from inclpv.design.analysis import sampled_data_gain, sampled_data_gains, sampled_data_lifting
from inclpv.errors import SolverError

#: A lightly damped oscillator: w and u act on the velocity, z = (position, u / 10), y = position.
A = np.array([[0.0, 1.0], [-4.0, -0.4]])
B_W, B_U = np.array([[0.0], [1.0]]), np.array([[0.0], [1.0]])
C_Z, D_ZU, C_Y = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [0.1]]), np.array([[1.0, 0.0]])
OSCILLATOR = ct.ss(
    A, np.hstack([B_W, B_U]), np.vstack([C_Z, C_Y]), np.block([[np.zeros((2, 1)), D_ZU], [np.zeros((1, 2))]])
)
TS, GAIN = 0.2, 1.5  # a proportional controller u = -1.5 y sampled at 0.2 s


def exact_response(omega: float, samples: int, points: int = 40):
    """The loop under w = sin(omega t): the plant integrated exactly over each sample (the
    exosystem of the sinusoid and the held u appended to its state), the controller stepping
    at the samples. Returns z at ``points`` times of each sample, and those times."""
    n = 2  # state (x, sin, cos, u): dx = A x + B_w sin + B_u u, d(sin) = omega cos, d(cos) = -omega sin
    F = np.zeros((n + 3, n + 3))
    F[:n, :n], F[:n, n] = A, B_W[:, 0]
    F[:n, n + 2] = B_U[:, 0]
    F[n, n + 1], F[n + 1, n] = omega, -omega
    taus = TS * np.arange(points + 1) / points
    flows = np.array([expm(F * tau) for tau in taus])
    x, z, times = np.zeros(n), [], []
    for k in range(samples):
        u = -GAIN * (C_Y @ x)
        states = flows @ np.concatenate([x, [np.sin(omega * k * TS), np.cos(omega * k * TS)], u])
        z.append(states[:-1, :n] @ C_Z.T + D_ZU @ u)
        times.append(k * TS + taus[:-1])
        x = states[-1, :n]
    return np.concatenate(z), np.concatenate(times)


def test_the_lifted_loop_is_the_sampled_data_loop_to_the_fast_step():
    """Under w = sin(2.3 t) for 60 samples, the lifted loop's z (w held over each fast step)
    against the exact response: the error falls with the fast step, about as h (16 -> 64
    steps: at least three times smaller), and is below 1 % of the response at 64 steps."""
    omega, samples = 2.3, 60
    errors = {}
    for fast in (16, 64):
        exact, _ = exact_response(omega, samples, points=fast)
        h = TS / fast
        t = np.arange(samples * fast) * h
        w = np.sin(omega * (t + h / 2)).reshape(samples, fast)  # each fast step's w: its midpoint value
        lifted = sampled_data_lifting(OSCILLATOR, ct.ss([], [], [], [[-GAIN]], TS), n_y=1, n_u=1, fast=fast)
        response = ct.forced_response(lifted, U=w.T, T=np.arange(samples) * TS)
        z = response.outputs.T.reshape(samples * fast, 2)
        errors[fast] = np.abs(z - exact).max() / np.abs(exact).max()
    assert errors[64] < 0.01 and errors[16] > 3 * errors[64], errors


def test_the_gain_bounds_a_sinusoid_and_the_worst_one_comes_close():
    """The energy ratio of the exact response to a sinusoid (over the last two thirds of 1500
    samples, 300 s: the transient gone), maximized over the frequency: below the lifted gain
    at 128 fast steps, and within 5 % of it (a sinusoid is not quite the worst input of a
    sampled-data loop: its aliases are missing). A destabilizing gain (u = -5 y: the
    continuous loop would be stable) gives inf."""
    gain = sampled_data_gain(OSCILLATOR, ct.ss([], [], [], [[-GAIN]], TS), n_y=1, n_u=1, fast=128)

    def ratio(omega):
        z, t = exact_response(omega, 1500)
        w = np.sin(omega * t)
        late = t > t[-1] / 3
        return np.sqrt(np.sum(z[late] ** 2) / np.sum(w[late] ** 2))

    omegas = np.linspace(1.0, 3.5, 26)
    start = omegas[np.argmax([ratio(w) for w in omegas])]
    best = minimize_scalar(
        lambda w: -ratio(w), bounds=(start - 0.1, start + 0.1), method="bounded", options={"xatol": 1e-4}
    )
    worst = -best.fun
    assert worst <= gain * (1 + 1e-3) and worst >= 0.95 * gain, (worst, gain)
    assert sampled_data_gain(OSCILLATOR, ct.ss([], [], [], [[-5.0]], TS), n_y=1, n_u=1) == np.inf


def test_the_gain_converges_in_the_fast_rate():
    """8, 16, 32, 64 steps per period: each change at most half the previous one, the last
    below 1e-4 relative."""
    K = ct.ss([], [], [], [[-GAIN]], TS)
    gains = [sampled_data_gain(OSCILLATOR, K, 1, 1, fast) for fast in (8, 16, 32, 64)]
    changes = np.abs(np.diff(gains))
    assert np.all(changes[1:] <= 0.5 * changes[:-1]) and changes[-1] < 1e-4 * gains[-1], gains


def test_as_the_sampling_time_shrinks_the_gain_tends_to_the_continuous_loops():
    """A dynamic controller (an observer-based state feedback, two states, designed here by
    LQR and a Kalman filter), discretized by ZOH at Ts: at 1 ms the sampled-data gain is within
    0.1 % of the continuous closed loop's H-infinity norm, and at 10 ms at least three times as
    far (the hold's delay: first order in Ts)."""
    Kx, _, _ = ct.lqr(A, B_U, np.eye(2), np.eye(1))
    L, _, _ = ct.lqe(A, B_W, C_Y, np.eye(1), 0.01 * np.eye(1))
    controller = ct.ss(A - B_U @ Kx - L @ C_Y, L, -Kx, np.zeros((1, 1)))
    continuous = ct.linfnorm(OSCILLATOR.lft(controller, nu=1, ny=1))[0]
    gains = {Ts: sampled_data_gain(OSCILLATOR, ct.c2d(controller, Ts, "zoh"), 1, 1, fast=16) for Ts in (1e-3, 1e-2)}
    errors = {Ts: abs(gains[Ts] / continuous - 1) for Ts in (1e-3, 1e-2)}
    assert errors[1e-3] < 1e-3 and errors[1e-2] > 3 * errors[1e-3], (gains, continuous)


def test_an_anti_aliasing_filter_bounds_the_gain_and_a_transparent_one_changes_nothing(specs, models):
    """A first-order filter at 10^4 rad/s before the sampler of the oscillator's loop (whose
    modes are near 2 rad/s) moves its gain by under 0.5 %; the paper's Duffing plant, refused
    without one, gets a finite gain with a filter at the Nyquist frequency of 1 ms, and a
    larger one (more than 1.5 times) with a filter ten times wider, which lets more of r
    through to the sampler; a filter with a feedthrough is refused."""
    import inclpv
    from inclpv.design.discretization import discretize

    K = ct.ss([], [], [], [[-GAIN]], TS)
    plain = sampled_data_gain(OSCILLATOR, K, 1, 1)
    filtered = sampled_data_gain(OSCILLATOR, K, 1, 1, anti_aliasing=ct.tf([1e4], [1, 1e4]))
    assert abs(filtered / plain - 1) < 5e-3, (plain, filtered)
    plant = inclpv.build_generalized_plant(specs["duffing"], models["duffing", "standard"])
    Ts = 0.001
    controller = discretize(inclpv.synthesize(plant).controller, Ts)
    gains = [
        sampled_data_gains(
            plant, controller, plant.vertices, fast=16, anti_aliasing=ct.tf([width], [1, width])
        ).gamma_max
        for width in (np.pi / Ts, 10 * np.pi / Ts)
    ]
    assert np.isfinite(gains).all() and gains[1] > 1.5 * gains[0], gains
    with pytest.raises(SolverError, match="strictly proper"):
        sampled_data_gain(OSCILLATOR, K, 1, 1, anti_aliasing=ct.tf([1, 1], [1, 10]))


def test_a_plant_whose_w_reaches_the_sampler_is_refused(specs, models):
    """The paper's generalized plants feed the reference r straight into the measured error
    (D_yw = [1, 0]): their sampled-data L2 gain is unbounded, and the message says why, naming
    the plant and the point."""
    import inclpv
    from inclpv.design.discretization import discretize

    spec = specs["duffing"]
    plant = inclpv.build_generalized_plant(spec, models["duffing", "standard"])
    controller = discretize(inclpv.synthesize(plant).controller, 0.005)
    with pytest.raises(
        SolverError,
        match=r"duffing \(standard\) at p = \[0.0\]: the sampled-data L2 gain is "
        r"unbounded: w enters the sampled measurement directly",
    ):
        sampled_data_gains(plant, controller, np.array([[0.0]]))
    with pytest.raises(SolverError, match="needs a discrete controller"):
        sampled_data_gain(OSCILLATOR, ct.ss([], [], [], [[-GAIN]]), 1, 1)
