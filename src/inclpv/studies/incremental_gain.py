"""Empirical incremental L2-gain of a closed loop (paper Definition 5, Theorem 8).

Theorem 8 bounds ``||z - z~||_2 <= gamma ||w - w~||_2`` for two generalized disturbances
``w, w~`` applied to the *same* closed loop ``F_l(P, K)`` from the same initial state, as
long as the plant state stays where the embedding holds. This module measures that ratio
on the nonlinear generalized plant of Fig. 4 (plant, W3, the filter M, the weights W1 and
W2, so ``z = col(z1, z2)`` is the performance output of the synthesis):

* :class:`Signal` / :class:`Excitation`: piecewise-smooth test signals ``w = col(r, d_i)``
  (steps, ramps, sums of sinusoids) whose breakpoints the integrator is told about;
* :class:`GeneralizedLoop`: ``F_l(P, K)`` with the standard controller scheduled on
  ``psi_s(x)``, or the incremental controller of Theorem 7 realized about a *fixed*
  steady-state trajectory chi* (the equilibrium for ``w* = (r*, 0)``), which is the
  setting of Theorem 8 (no observer: chi* is known);
* :func:`measure_pair`: both runs integrated as one ODE (:func:`pair_ode`, with its
  Jacobian) with ``int |z - z~|^2`` and ``int |w - w~|^2`` as extra states, and the region
  check along the path between them;
* :func:`random_pairs` and :func:`worst_case_search`: seeded random pairs of four
  families and a Nelder-Mead search over a low-dimensional change of the best pair.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..control.realization import IncrementalController, LTIFilter, StandardController
from ..errors import SimulationError
from ..loop.simulation import (  # JACOBIAN_STEP: the closed loop's forward-difference step
    JACOBIAN_STEP,
    ClosedLoop,
    cvode,
)
from ..model.pointcode import POINT_ERRORS
from ..names import VELOCITY, designed_kind

__all__ = [
    "Signal",
    "Excitation",
    "GeneralizedLoop",
    "PairResult",
    "pair_ode",
    "measure_pair",
    "random_pairs",
    "worst_case_search",
    "measure_incremental_gain",
    "build_generalized_loop",
    "IncrementalGain",
    "incremental_gain_study",
    "summary_row",
    "FAMILIES",
]

#: Random pair families: a change of w added at a random time (step, ramp, band-limited
#: noise), a constant disturbance offset, and a pair whose first run is w = w* from chi*
#: (the comparison Theorem 7's path integral is built on).
FAMILIES = ("step", "ramp", "noise", "offset", "steady_state")
#: Largest relative size of the left null vectors' A and B residuals when the passive modes
#: of a linearization are dropped (finite differences leave about 1e-9).
PASSIVE_MODE_TOLERANCE = 1e-6
#: The solve_ivp integrators of measure_pair that take a Jacobian (the explicit ones take
#: none; CVODE, the default, takes it too).
IMPLICIT_METHODS = ("LSODA", "BDF", "Radau")
#: A pair's segment checks its state every this many evaluations of the vector field, and
#: ends after MAX_EVALUATIONS (the paper's pairs take up to about 2e4 per 3 s)
CHECK_EVERY = 64
MAX_EVALUATIONS = 500_000


# --------------------------------------------------------------------------- signals


@dataclass(frozen=True)
class Signal:
    """``s(t) = sum steps + sum ramps + sum sines``: steps ``(t_k, height)``, ramps
    ``(t_start, t_end, height)`` (linear from 0 to height), sines ``(amplitude, omega, phase)``."""

    steps: tuple = ()
    ramps: tuple = ()
    sines: tuple = ()

    def __add__(self, other: Signal) -> Signal:
        return Signal(self.steps + other.steps, self.ramps + other.ramps, self.sines + other.sines)

    def scaled(self, k: float) -> Signal:
        return Signal(
            tuple((t, k * h) for t, h in self.steps),
            tuple((a, b, k * h) for a, b, h in self.ramps),
            tuple((k * a, w, p) for a, w, p in self.sines),
        )

    def breakpoints(self) -> set[float]:
        return {t for t, _ in self.steps} | {t for a, b, _ in self.ramps for t in (a, b)}

    def __call__(self, t: float, t_segment: float) -> float:
        """The value at ``t`` inside the integration segment that contains ``t_segment``
        (steps switch at segment boundaries only, never inside a solver step)."""
        value = sum(h for tk, h in self.steps if tk <= t_segment)
        for a, b, h in self.ramps:
            value += h * min(1.0, max(0.0, (t - a) / (b - a)))
        for amp, omega, phase in self.sines:
            value += amp * math.sin(omega * t + phase)
        return value

    def source(self, t_segment: float) -> str:
        """:meth:`__call__` inside the segment that contains ``t_segment`` as a Python
        expression of ``t``: the steps' sum folded into one number, then each ramp and each
        sine in :meth:`__call__`'s order of operations, so the same bits (printed by ``repr``,
        which round trips)."""
        number = lambda value: repr(float(value))  # noqa: E731 - numpy's scalars print as np.float64(...)
        terms = [number(sum(h for tk, h in self.steps if tk <= t_segment))]
        terms += [f"{number(h)} * min(1.0, max(0.0, (t - {number(a)}) / {number(b - a)}))" for a, b, h in self.ramps]
        terms += [f"{number(amp)} * sin({number(omega)} * t + {number(phase)})" for amp, omega, phase in self.sines]
        return " + ".join(terms)

    def to_dict(self) -> dict:
        return {
            "steps": [list(s) for s in self.steps],
            "ramps": [list(r) for r in self.ramps],
            "sines": [list(s) for s in self.sines],
        }

    @classmethod
    def from_dict(cls, data: dict) -> Signal:
        return cls(*(tuple(tuple(float(v) for v in item) for item in data[k]) for k in ("steps", "ramps", "sines")))


def _text(value) -> str:
    """A number, or one per channel, for a message."""
    values = np.atleast_1d(np.asarray(value, float))
    return f"{values[0]:g}" if values.size == 1 else "(" + ", ".join(f"{v:g}" for v in values) + ")"


def _channels(value) -> tuple:
    """A signal or a sequence of signals as a tuple of :class:`Signal`, one per channel."""
    return (value,) if isinstance(value, Signal) else tuple(value)


def _per_channel(k, count: int) -> list[float]:
    """A factor for every channel: one number for all, or one each."""
    return [float(v) for v in np.broadcast_to(np.asarray(k, float), (count,))]


@dataclass(frozen=True)
class Excitation:
    """A generalized disturbance ``w = col(r, d_i)``: one :class:`Signal` per output channel
    in ``r``, one per input channel in ``d`` (a single signal stands for one channel)."""

    r: tuple = (Signal(),)
    d: tuple = (Signal(),)

    def __post_init__(self):
        object.__setattr__(self, "r", _channels(self.r))
        object.__setattr__(self, "d", _channels(self.d))

    @classmethod
    def zero(cls, n_r: int, n_d: int) -> Excitation:
        """``w = 0`` on ``n_r`` reference and ``n_d`` disturbance channels."""
        return cls((Signal(),) * n_r, (Signal(),) * n_d)

    @property
    def signals(self) -> tuple:
        """Every channel's signal, r's then d's."""
        return self.r + self.d

    def __add__(self, other: Excitation) -> Excitation:
        if (len(self.r), len(self.d)) != (len(other.r), len(other.d)):
            raise SimulationError(
                f"excitations of {len(self.r)} + {len(self.d)} and {len(other.r)} + {len(other.d)} "
                "channels cannot be added"
            )
        return Excitation(tuple(a + b for a, b in zip(self.r, other.r)), tuple(a + b for a, b in zip(self.d, other.d)))

    def scaled(self, kr, kd) -> Excitation:
        """r times ``kr`` and d times ``kd`` (a number for all channels, or one each)."""
        return Excitation(
            tuple(s.scaled(k) for s, k in zip(self.r, _per_channel(kr, len(self.r)))),
            tuple(s.scaled(k) for s, k in zip(self.d, _per_channel(kd, len(self.d)))),
        )

    def breakpoints(self) -> set[float]:
        return set().union(*(s.breakpoints() for s in self.signals))

    def __call__(self, t: float, t_segment: float) -> tuple[tuple, tuple]:
        return tuple(s(t, t_segment) for s in self.r), tuple(s(t, t_segment) for s in self.d)

    def to_json(self) -> str:
        """A channel group of one signal is stored as that signal, a larger one as a list."""
        group = lambda signals: signals[0].to_dict() if len(signals) == 1 else [s.to_dict() for s in signals]  # noqa: E731
        return json.dumps({"r": group(self.r), "d": group(self.d)}, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Excitation:
        data = json.loads(text)
        group = lambda value: tuple(Signal.from_dict(v) for v in (value if isinstance(value, list) else [value]))  # noqa: E731
        return cls(group(data["r"]), group(data["d"]))


def segment_signals(signals, t_segment: float):
    """``f(t)``: the tuple of ``signals`` (:class:`Signal`) at ``t`` inside the segment that
    contains ``t_segment``, as one compiled function of their :meth:`Signal.source` (a
    pair's four inputs in one call: the integrator evaluates them at every step, and the
    signals of a search's pairs are sums of dozens of terms)."""
    namespace = {"sin": math.sin}
    exec(f"def f(t):\n    return ({', '.join(s.source(t_segment) for s in signals)},)", namespace)
    return namespace["f"]


def pair_inputs(w: Excitation, w_tilde: Excitation):
    """``inputs(t, t_segment) -> (w, w~)`` flat, every channel (``r``'s then ``d``'s of each):
    :func:`segment_signals` of the pair, made once per segment."""
    signals, by_segment = w.signals + w_tilde.signals, {}

    def inputs(t, t_segment):
        f = by_segment.get(t_segment)
        if f is None:
            f = by_segment[t_segment] = segment_signals(signals, t_segment)
        return f(t)

    return inputs


# --------------------------------------------------------------------------- the loop


@dataclass
class GeneralizedLoop:
    """``F_l(P, K)``: the nonlinear generalized plant (docs/explanation/generalized-plant.md) in closed loop,
    for the measurement: :class:`~inclpv.loop.simulation.ClosedLoop` (the same vector field as the
    simulations) with the performance weights W1, W2 and, for the incremental controller,
    the fixed steady state chi* = (x*, u*) with ``ytilde* = 0`` (Theorem 7):
    ``u = u* + Ck(rho) Dxk + Dk(rho) ytilde``, ``rho = rho(x, x*)``, no observer.

    Input ``w = (r, d_i)``, output ``z = (z1, z2)`` with ``z1 = W1 M (r - y)``, ``z2 = W2 u``;
    ``region`` is the state box on which the embedding holds, ``P`` the controller kind's
    scheduling box, ``psi`` its scheduling map.
    """

    loop: ClosedLoop
    x_star: np.ndarray
    u_star: np.ndarray
    region: tuple[np.ndarray, np.ndarray]
    P: tuple[np.ndarray, np.ndarray]
    psi: object  # states (..., n) -> (..., n_p)
    #: the loop carries modes that feed nothing back (the velocity controller's copy of M for
    #: the performance output): its linearization is reduced to a minimal one before the norm
    reduce: bool = False
    #: levels r -> (x*, ubar*): the plant's equilibria (the velocity loop's rest states are
    #: built from them: zeta = 0, eta = ubar* - W3 d_i, its copy of M at 0)
    equilibrium: object = None
    #: Richardson-extrapolate the central differences of :meth:`linearization` (2 D(h/2) - D(h)):
    #: the Scorletti plant has x1|x1| terms, a kink of the second derivative at x1 = 0 where
    #: the central difference's error is O(h), not O(h^2) (1.5e-5 of the gain at h = 1e-6);
    #: the velocity loop's gain is compared with the frozen gain to 1e-6
    extrapolate: bool = False

    @property
    def plant(self):
        return self.loop.plant

    @property
    def controller(self):
        return self.loop.controller

    @property
    def slices(self) -> dict:
        return self.loop.slices

    @property
    def size(self) -> int:
        return self.loop.size

    @property
    def W2(self) -> LTIFilter:
        return self.loop.performance[1]

    @property
    def n_r(self) -> int:
        """Reference channels (the plant's outputs)."""
        return self.plant.n_outputs

    @property
    def n_d(self) -> int:
        """Input-disturbance channels (the plant's inputs)."""
        return self.plant.n_inputs

    def derivative(self, state, r, d):
        """``(dstate/dt, z)`` at a state and ``w = (r, d)`` (a number or one per channel each),
        by the loop's generated code (:meth:`~inclpv.loop.simulation.ClosedLoop.point_derivative`)."""
        derivative, z = self.loop.point_derivative(
            state, np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(d, float))
        )
        return derivative, tuple(float(v) for v in z)

    def derivatives(self, states, r, d):
        """``(dstate/dt, z)`` at a batch of states ``(k, size)``, each with its own
        ``w = (r[i], d[i])`` (r, d: ``(k,)`` or ``(k, channels)``), in one evaluation of the loop."""
        k = len(states)
        return self.loop.derivative(states, np.asarray(r, float).reshape(k, -1), np.asarray(d, float).reshape(k, -1))

    def jacobians(self, states, r, d):
        """:meth:`derivatives` with ``d(dstate/dt)/dstate`` (``(k, size, size)``) and
        ``dz/dstate`` (``(k, n_z, size)``) by forward differences, every column of every
        state in one batched evaluation (``k (size + 1)`` states: each state and one step
        along each coordinate, step ``sqrt(eps) max(1, |state_j|)``); with the loop's
        generated code, state by state through it instead."""
        states = np.asarray(states, float)
        k, n = states.shape
        step = JACOBIAN_STEP * np.maximum(1.0, np.abs(states))
        batch = states[:, None, :] + np.concatenate([np.zeros((k, 1, n)), step[:, :, None] * np.eye(n)], axis=1)
        step = np.diagonal(batch[:, 1:], axis1=1, axis2=2) - states  # the steps as represented
        flat = batch.reshape(k * (n + 1), n)
        rs = np.repeat(np.asarray(r, float).reshape(k, -1), n + 1, axis=0)
        ds = np.repeat(np.asarray(d, float).reshape(k, -1), n + 1, axis=0)
        field = self.loop.generated
        values = _generated_points(field, list(zip(flat.tolist(), rs.tolist(), ds.tolist())))
        if values is not None:
            derivative, z = values[:, :n], values[:, n:]
        elif field is not None:  # a point where it fails or is not real: each as the loop evaluates it
            rows = [self.loop.point_derivative(state, [ri], [di]) for state, ri, di in zip(flat, rs, ds)]
            derivative, z = np.array([row[0] for row in rows]), np.array([row[1] for row in rows])
        else:
            derivative, z = self.derivatives(flat, rs, ds)
        derivative, z = derivative.reshape(k, n + 1, n), z.reshape(k, n + 1, -1)
        J = np.swapaxes((derivative[:, 1:] - derivative[:, :1]) / step[:, :, None], 1, 2)
        dz = np.swapaxes((z[:, 1:] - z[:, :1]) / step[:, :, None], 1, 2)
        return derivative[:, 0], z[:, 0], J, dz

    def rest_state(self, r, d=0.0) -> np.ndarray:
        """The closed loop at rest for the constant ``w = (r, d)``: a root of the vector
        field, started from chi* (which it is, for the incremental loop at w*)."""
        from scipy.optimize import root

        if self.equilibrium is not None:
            return self._velocity_rest_state(r, d)
        guess = np.zeros(self.size)
        guess[self.slices["x"]] = self.x_star
        if self.W2.n:  # W2 at rest at u*
            guess[self.slices["w2"]] = -np.linalg.solve(self.W2.A, self.W2.B) @ self.u_star
        state = root(lambda z: self.derivative(z, r, d)[0], guess, method="hybr", tol=1e-13).x
        residual = float(np.abs(self.derivative(state, r, d)[0]).max())
        if not residual < 1e-8 * (1 + float(np.abs(state).max())):
            raise SimulationError(
                f"{self.plant.spec.name}: no rest state of the closed loop at r = {_text(r)}, "
                f"d_i = {_text(d)} (residual {residual:.2e})"
            )
        return state

    def _velocity_rest_state(self, r, d) -> np.ndarray:
        """The velocity loop at rest: the plant at its equilibrium for r, zeta = 0, eta the
        input that holds it against d_i, the copy of M (which has a continuum of rest values)
        and W1 at 0, W2 at rest at that input."""
        x_star, ubar = self.equilibrium(np.broadcast_to(np.asarray(r, float), (self.n_r,)))
        u = np.asarray(ubar, float) - self.loop.W3 * np.broadcast_to(np.asarray(d, float), (self.n_d,))
        state = np.zeros(self.size)
        state[self.slices["x"]], state[self.slices["v"]] = x_star, u
        if self.W2.n:
            state[self.slices["w2"]] = -np.linalg.solve(self.W2.A, self.W2.B) @ u
        residual = float(np.abs(self.derivative(state, r, d)[0]).max())
        if not residual < 1e-8 * (1 + float(np.abs(state).max())):
            raise SimulationError(
                f"{self.plant.spec.name}: the velocity loop is not at rest at r = {_text(r)}, "
                f"d_i = {_text(d)} (residual {residual:.2e})"
            )
        return state

    def linearization(self, state, r, d):
        """``(A, B, C, D)`` of the loop linearized at ``(state, w)`` by central differences:
        the differential form of ``F_l(P, K)`` along that point (eq. (difform)); inputs
        ``w = (r, d)``, every channel."""
        n, n_r, n_w = self.size, self.n_r, self.n_r + self.n_d

        def evaluate(v):
            dz, z = self.derivative(v[:n], v[n : n + n_r], v[n + n_r :])
            return np.concatenate([dz, z])

        v0 = np.concatenate(
            [state, np.broadcast_to(np.asarray(r, float), (n_r,)), np.broadcast_to(np.asarray(d, float), (self.n_d,))]
        )

        def central(j, h):
            e = np.zeros(n + n_w)
            e[j] = h
            return (evaluate(v0 + e) - evaluate(v0 - e)) / (2 * h)

        J = np.empty((len(evaluate(v0)), n + n_w))
        for j in range(n + n_w):
            h = 1e-6 * (1.0 + abs(v0[j]))
            J[:, j] = 2 * central(j, h / 2) - central(j, h) if self.extrapolate else central(j, h)
        return J[:n, :n], J[:n, n:], J[n:, :n], J[n:, n:]

    def local_gain(self, r, d) -> dict:
        """The H-infinity norm of the linearization at the rest state for ``w = (r, d)``:
        a lower bound of the incremental L2-gain wherever that rest state lies in the region.
        Also the peak frequency and the worst input direction (right singular vector)."""
        import control as ct

        try:
            state = self.rest_state(r, d)
        except SimulationError:  # e.g. the loop has no equilibrium near chi* at this point
            return {
                "r": r,
                "d": d,
                "stable": False,
                "inside": False,
                "spectral_abscissa": math.nan,
                "gain": math.nan,
                "omega": math.nan,
                "direction": None,
                "state": None,
            }
        A, B, C, D = self.linearization(state, r, d)
        if self.reduce:  # the passive copy of M: integrators that the input cannot move at DC
            A, B, C = drop_uncontrollable_integrators(A, B, C, self.slices["m"].stop - self.slices["m"].start)
        poles = np.linalg.eigvals(A)
        stable = bool(poles.real.max() < 0)
        inside = self.region_excess(state[None, self.slices["x"]], state[None, self.slices["x"]]) == 0.0
        row = {"r": r, "d": d, "stable": stable, "inside": inside, "spectral_abscissa": float(poles.real.max())}
        if not stable:
            return row | {"gain": math.inf, "omega": math.nan, "direction": None, "state": state}
        return row | hinf_peak(ct.ss(A, B, C, D)) | {"state": state}

    def region_excess(self, x_a: np.ndarray, x_b: np.ndarray, points: int = 9) -> float:
        """How far the straight paths between the plant states of two runs (rows: times)
        leave the state region or the scheduling box; 0 inside (Theorem 8's assumption)."""
        lam = np.linspace(0.0, 1.0, points)
        path = x_b[:, None, :] + lam[None, :, None] * (x_a - x_b)[:, None, :]
        lo, hi = self.region
        span = np.maximum(hi - lo, 1e-12)
        state_excess = np.max(np.maximum(lo - path, path - hi) / span, initial=-np.inf)
        p = self.psi(path)
        plo, phi = self.P
        pspan = np.maximum(phi - plo, 1e-12)
        p_excess = np.max(np.maximum(plo - p, p - phi) / pspan, initial=-np.inf)
        return float(max(0.0, state_excess, p_excess))


def drop_uncontrollable_integrators(A, B, C, count: int):
    """Remove ``count`` modes at s = 0 with left eigenvectors q (``q A = 0``) that the input
    does not reach (``q B = 0``): then ``q x`` stays 0 from rest and ``x = N x_r`` with N an
    orthonormal basis of ``{q x = 0}`` is exact, with the same transfer function. Here: the
    velocity loop's copy of M (``dx_m = e``), whose integral of e the closed loop drives to a
    constant, so it only shifts z1 (docs/explanation/velocity-form.md)."""
    from scipy.linalg import null_space

    if count == 0:
        return A, B, C
    U, s, _ = np.linalg.svd(A)
    q = U[:, -count:].T
    scale = max(float(s[0]), 1.0)
    residual = max(float(np.abs(q @ A).max()) / scale, float(np.abs(q @ B).max()) / max(float(np.abs(B).max()), 1.0))
    if not residual < PASSIVE_MODE_TOLERANCE:
        raise SimulationError(
            f"the passive modes are not uncontrollable integrators (relative residual {residual:.2e})"
        )
    N = null_space(q)
    return N.T @ A @ N, N.T @ B, C @ N


# --------------------------------------------------------------------------- one pair


@dataclass(frozen=True)
class PairResult:
    """``ratio = ||z - z~|| / ||w - w~||`` on [0, horizon]; ``valid`` when both runs stay
    in the region (``excess`` <= tolerance) and ``||w - w~|| > 0``."""

    ratio: float
    norm_z: float
    norm_w: float
    excess: float
    valid: bool
    reason: str
    seconds: float


def pair_ode(loop: GeneralizedLoop, w: Excitation, w_tilde: Excitation):
    """The ODE of a pair: ``state = col(x, x~, int |z - z~|^2, int |w - w~|^2)`` (size
    ``2 loop.size + 2``). Returns ``rhs(t, state, t_segment)`` and its Jacobian
    ``jac(t, state, t_segment)``. ``rhs`` evaluates the runs one by one (one state takes the
    loop's scalar fast path), ``jac`` both as one batch (:meth:`GeneralizedLoop.jacobians`:
    one call of the loop instead of the integrator's own ``2 size + 3`` calls of ``rhs``).
    The Jacobian is block diagonal in the runs, coupled only by the row of
    ``int |z - z~|^2``: ``2 (z - z~) dz/dx`` and ``-2 (z - z~) dz~/dx~``."""
    n, n_r, n_w = loop.size, loop.n_r, loop.n_r + loop.n_d
    inputs = pair_inputs(w, w_tilde)

    def split(values):  # (r, d, r~, d~), each a list over its channels
        return (list(values[:n_r]), list(values[n_r:n_w]), list(values[n_w : n_w + n_r]), list(values[n_w + n_r :]))

    def rhs_by_runs(t, state, t_segment):  # run by run: one state takes the loop's faster scalar path
        values = inputs(t, t_segment)
        r, d, rt, dt = split(values)
        da, za = loop.derivative(state[:n], r, d)  # the generated code, where the loop has it
        db, zb = loop.derivative(state[n : 2 * n], rt, dt)
        out = np.empty(2 * n + 2)
        out[:n], out[n : 2 * n] = da, db
        out[-2] = _squared_distance(za, zb)
        out[-1] = _squared_distance(values[:n_w], values[n_w:])
        return out

    field = loop.loop.generated

    def rhs(t, state, t_segment):
        """:func:`rhs_by_runs` with the generated function called on lists directly (the same
        floats, so the same bits); a point where it fails or is not real goes by runs."""
        values = inputs(t, t_segment)
        r, d, rt, dt = split(values)
        state_values = state.tolist()
        try:  # not GeneratedField.points: the output's one array is also the check that it is real
            a, b = field.function(state_values[:n], r, d), field.function(state_values[n : 2 * n], rt, dt)
        except POINT_ERRORS:
            return rhs_by_runs(t, state, t_segment)
        out = np.array(a[:n] + b[:n] + [_squared_distance(a[n:], b[n:]), _squared_distance(values[:n_w], values[n_w:])])
        return out if out.dtype.kind == "f" else rhs_by_runs(t, state, t_segment)

    def jac(t, state, t_segment):
        r, d, rt, dt = split(inputs(t, t_segment))
        _, z, J_runs, dz = loop.jacobians(state[: 2 * n].reshape(2, n), [r, rt], [d, dt])
        J = np.zeros((2 * n + 2, 2 * n + 2))
        J[:n, :n], J[n : 2 * n, n : 2 * n] = J_runs
        difference = z[0] - z[1]
        J[-2, :n], J[-2, n : 2 * n] = 2 * difference @ dz[0], -2 * difference @ dz[1]
        return J

    return (rhs if field is not None and field.performance else rhs_by_runs), jac


def _squared_distance(a, b) -> float:
    """``sum_k (a_k - b_k)^2``, term by term from the first (for two terms the same bits as
    ``(a_0 - b_0)^2 + (a_1 - b_1)^2``)."""
    total = (a[0] - b[0]) ** 2
    for x, y in zip(a[1:], b[1:]):
        total += (x - y) ** 2
    return total


def _generated_points(field, points):
    """:meth:`GeneratedField.points <inclpv.loop.generated.GeneratedField.points>` of the loop's
    generated field, or None where there is none or it fails or is not real at a point."""
    if field is None or not field.performance:
        return None
    try:
        return field.points(points)
    except POINT_ERRORS:
        return None


class _Stopped(Exception):
    """Raised from a pair's vector field to end its segment early (at ``state``)."""

    def __init__(self, state):
        super().__init__("stopped")
        self.state = state


def _segment(rhs, jac, t0: float, t1: float, state, rtol: float, atol: float, method: str, far_outside):
    """``(states, success)``: the pair's states at the integrator's own steps over
    ``[t0, t1]`` (columns, from ``state``; up to the failure if not ``success``), by CVODE
    (:func:`~inclpv.loop.simulation.cvode`) or a ``solve_ivp`` method, the implicit ones with
    the Jacobian; ``rhs`` and ``jac`` take the segment's midpoint. Every
    :data:`CHECK_EVERY` evaluations the state is checked: where ``far_outside(state)`` (a
    run diverges), or after :data:`MAX_EVALUATIONS`, the segment ends there, unsuccessful."""
    t_segment = 0.5 * (t0 + t1)
    calls = 0

    def checked(t, y, *_):
        nonlocal calls
        calls += 1
        if calls % CHECK_EVERY == 0 and (far_outside(y) or calls >= MAX_EVALUATIONS):
            raise _Stopped(np.array(y, float))
        return rhs(t, y, t_segment)

    try:
        with np.errstate(all="ignore"):
            if method == "CVODE":
                result, _, _ = cvode(checked, lambda t, y, f: jac(t, y, t_segment), [t0, t1], state, rtol, atol)
                y = np.asarray(result.y, float).T
                return (y if y.size else np.asarray(state, float)[:, None]), bool(result.success)
            jacobian = {"jac": jac} if method in IMPLICIT_METHODS else {}  # the explicit ones take none
            sol = solve_ivp(
                checked,
                (t0, t1),
                state,
                method=method,
                args=(t_segment,),
                rtol=rtol,
                atol=np.full(len(state), atol),
                **jacobian,
            )
            return sol.y, bool(sol.success)
    except _Stopped as stop:
        return stop.state[:, None], False


def _far_outside(loop: GeneralizedLoop):
    """``far_outside(pair_state)``: whether either run's plant state is a whole span of the
    state region outside it, or not finite (a run that diverges is stopped there, well past
    where the pair stops counting)."""
    n, xs = loop.size, loop.slices["x"]
    index = np.concatenate([np.arange(n)[xs], n + np.arange(n)[xs]])  # both runs' plant states
    lo, hi = (np.tile(bound, 2) for bound in loop.region)
    span = np.tile(np.maximum(loop.region[1] - loop.region[0], 1e-12), 2)

    def far_outside(state):
        x = state[index]
        return not bool(np.all((x >= lo - span) & (x <= hi + span)))  # NaN is outside

    return far_outside


def measure_pair(
    loop: GeneralizedLoop,
    x0: np.ndarray,
    w: Excitation,
    w_tilde: Excitation,
    horizon: float,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    method: str = "CVODE",
    region_tolerance: float = 1e-9,
) -> PairResult:
    """Integrate both runs from ``x0`` as one ODE (plus the two squared norms) and
    return the ratio of the L2 norms of the differences over ``[0, horizon]``; the ODE is
    :func:`pair_ode`'s, and the implicit integrators (CVODE, LSODA, BDF, Radau) take its
    Jacobian. The region is checked at the integrator's own steps."""
    n = loop.size
    xs = loop.slices["x"]
    breaks = sorted({0.0, horizon} | {t for t in w.breakpoints() | w_tilde.breakpoints() if 0 < t < horizon})
    rhs, jac = pair_ode(loop, w, w_tilde)
    started = time.perf_counter()
    state = np.concatenate([x0, x0, [0.0, 0.0]])
    excess = 0.0
    far_outside = _far_outside(loop)
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        y, success = _segment(rhs, jac, t0, t1, state, rtol, atol, method, far_outside)
        finite = np.isfinite(y).all(axis=0)
        if finite.any():
            excess = max(excess, loop.region_excess(y[xs][:, finite].T, y[n : 2 * n][xs][:, finite].T))
        if not finite.all():  # a run diverged
            excess = math.inf
        if not success and not excess > region_tolerance:  # a failure inside the region is an error
            raise SimulationError(
                f"{loop.plant.spec.name}: the integrator ({method}) failed on a pair in [{t0:g}, {t1:g}] s "
                f"inside the region"
            )
        state = y[:, -1]
        if not success or excess > 1.0:  # diverged or far outside: stop early
            break
    seconds = time.perf_counter() - started
    norm_z, norm_w = math.sqrt(max(state[-2], 0.0)), math.sqrt(max(state[-1], 0.0))
    if norm_w <= 1e-12:
        return PairResult(math.nan, norm_z, norm_w, excess, False, "w = w~", seconds)
    if excess > region_tolerance:
        return PairResult(norm_z / norm_w, norm_z, norm_w, excess, False, "left the region", seconds)
    return PairResult(norm_z / norm_w, norm_z, norm_w, excess, True, "", seconds)


# --------------------------------------------------------------------------- pair families


def _level_steps(rng, lo, hi, start, horizon, count) -> Signal:
    """Piecewise-constant levels drawn in [lo, hi], from ``start`` (the level at t = 0)."""
    times = np.sort(rng.uniform(0.0, 0.5 * horizon, count))
    levels = rng.uniform(lo, hi, count)
    heights = np.diff(np.concatenate([[start], levels]))
    return Signal(steps=tuple((float(t), float(h)) for t, h in zip(times, heights)))


def _noise(rng, amplitude, bandwidth, components: int = 6) -> Signal:
    """Band-limited noise: ``components`` sinusoids, frequencies log-uniform up to
    ``bandwidth`` rad/s, random phases, RMS ``amplitude``."""
    omegas = np.exp(rng.uniform(np.log(0.02 * bandwidth), np.log(bandwidth), components))
    phases = rng.uniform(0.0, 2 * np.pi, components)
    amp = amplitude * math.sqrt(2.0 / components)
    return Signal(sines=tuple((float(amp), float(w), float(p)) for w, p in zip(omegas, phases)))


def random_pairs(
    rng, count: int, horizon: float, r_star, r_range, d_range, bandwidth: float, n_r: int = 1, n_d: int = 1
):
    """``count`` seeded pairs ``(family, w, w~)``, the families in turn: a step, a ramp or
    band-limited noise added to r and/or d_i at a random time, a constant disturbance
    offset from t = 0 (the tracking/rejection case), or ``w = w*`` against a random w~.
    The base ``w`` is a random staircase of r from r* with a random constant d_i; both runs
    start at rest at ``w* = (r*, 0)``. With several channels (``n_r`` outputs, ``n_d``
    inputs, each drawn from the same range) every channel gets its own draws, channel by
    channel, in the order of one channel's."""
    r_half, d_half = 0.5 * (r_range[1] - r_range[0]), 0.5 * (d_range[1] - d_range[0])
    r_star = np.broadcast_to(np.asarray(r_star, float), (n_r,))
    # the rest state's w: r = r*, d_i = 0
    w_star = Excitation(tuple(Signal(steps=((0.0, float(v)),)) for v in r_star), (Signal(),) * n_d)

    def each(count_, draw):
        return tuple(draw() for _ in range(count_))

    pairs = []
    for k in range(count):
        family = FAMILIES[k % len(FAMILIES)]
        base_r = tuple(
            _level_steps(rng, *r_range, v, horizon, int(rng.integers(family == "steady_state", 3))) for v in r_star
        )
        base_d = each(
            n_d, lambda: Signal(steps=((0.0, float(rng.uniform(*d_range))),)) if rng.random() < 0.5 else Signal()
        )
        w = w_star + Excitation(base_r, base_d) if family != "steady_state" else w_star
        channels = rng.choice(["r", "d", "rd"]) if family != "offset" else "d"
        kr, kd = float("r" in channels), float("d" in channels)
        if family == "steady_state":  # w~ = a random staircase and disturbance, w = w*
            delta = Excitation(base_r, base_d)
        elif family == "step":
            t0 = float(rng.uniform(0.0, 0.5 * horizon))
            delta = Excitation(
                each(n_r, lambda: Signal(steps=((t0, float(rng.uniform(-r_half, r_half))),))),  # noqa: B023 (called here)
                each(n_d, lambda: Signal(steps=((t0, float(rng.uniform(-d_half, d_half))),))),  # noqa: B023
            )
        elif family == "ramp":
            t0 = float(rng.uniform(0.0, 0.4 * horizon))
            t1 = t0 + float(rng.uniform(0.05, 0.3)) * horizon
            delta = Excitation(
                each(n_r, lambda: Signal(ramps=((t0, t1, float(rng.uniform(-r_half, r_half))),))),  # noqa: B023
                each(n_d, lambda: Signal(ramps=((t0, t1, float(rng.uniform(-d_half, d_half))),))),  # noqa: B023
            )
        elif family == "noise":
            delta = Excitation(
                each(n_r, lambda: _noise(rng, float(rng.uniform(0.05, 0.4)) * r_half, bandwidth)),
                each(n_d, lambda: _noise(rng, float(rng.uniform(0.05, 0.4)) * d_half, bandwidth)),
            )
        else:  # offset
            delta = Excitation(
                (Signal(),) * n_r, each(n_d, lambda: Signal(steps=((0.0, float(rng.uniform(-d_half, d_half))),)))
            )
        pairs.append((family, w, w + delta.scaled(kr, kd)))
    return pairs


# --------------------------------------------------------------------------- worst case


def worst_case_search(
    evaluate, w: Excitation, delta: Excitation, r_half: float, d_half: float, bandwidth: float, evaluations: int
):
    """Push the ratio up from a pair ``(w, w + delta)``: Nelder-Mead over
    ``theta = (k_r, k_d, a_r, a_d, log10 omega, phi_r, phi_d)``, with a ``k``, an ``a`` and a
    ``phi`` per channel, and ``w~ = w + diag(k) delta + (a_r r_half, a_d d_half) sin(omega t + phi)``;
    starts at the given pair (k = 1, a = 0). ``evaluate(w, w~)`` returns a :class:`PairResult`;
    pairs that leave the region count as ratio 0. Returns the list of ``(w~, result)``."""
    from scipy.optimize import minimize

    n_r, n_d = len(delta.r), len(delta.d)
    m = n_r + n_d
    half = [r_half] * n_r + [d_half] * n_d
    tried = []

    def candidate(theta):
        k, amplitude, log_omega, phase = theta[:m], theta[m : 2 * m], theta[2 * m], theta[2 * m + 1 :]
        omega = 10.0**log_omega
        sines = [Signal(sines=((a * h, omega, p),)) for a, h, p in zip(amplitude, half, phase)]
        return w + delta.scaled(k[:n_r], k[n_r:]) + Excitation(tuple(sines[:n_r]), tuple(sines[n_r:]))

    def objective(theta):
        w_tilde = candidate(theta)
        result = evaluate(w, w_tilde)
        tried.append((w_tilde, result))
        return -result.ratio if result.valid else 0.0

    theta0 = np.array([1.0] * m + [0.0] * m + [math.log10(0.25 * bandwidth)] + [0.0] * m)
    steps = np.array([0.5] * m + [0.2] * m + [0.5] + [1.5] * m)
    simplex = np.vstack([theta0] + [theta0 + np.diag(steps)[i] for i in range(len(theta0))])
    if evaluations > 0:
        minimize(
            objective,
            theta0,
            method="Nelder-Mead",
            options={"maxfev": evaluations, "initial_simplex": simplex, "xatol": 1e-3, "fatol": 1e-5},
        )
    return tried


# --------------------------------------------------------------------------- the measurement


def _local_start(local: dict, r_half: float, d_half: float, amplitude: float, n_r: int = 1):
    """``(x0, w, delta)`` at the worst rest point: w constant there, delta a sinusoid at the
    peak frequency in the worst input direction (a step where the peak is at DC), scaled
    so its largest channel is ``amplitude`` of that channel's half range. The direction has
    ``n_r`` reference entries, then the disturbance's."""
    v = np.asarray(local["direction"])
    half = np.array([r_half] * n_r + [d_half] * (len(v) - n_r))
    scale = amplitude / max(abs(v) / half)
    levels = np.concatenate(
        [
            np.broadcast_to(np.asarray(local["r"], float), (n_r,)),
            np.broadcast_to(np.asarray(local["d"], float), (len(v) - n_r,)),
        ]
    )
    constant = [Signal(steps=((0.0, float(level)),)) for level in levels]
    w = Excitation(tuple(constant[:n_r]), tuple(constant[n_r:]))
    if local["omega"] < 1e-6:
        v = v.real * np.sign(v.real[np.argmax(np.abs(v.real))])
        signals = [Signal(steps=((0.0, scale * vj),)) for vj in v]
    else:  # Re(v e^{j omega t}) = |v| sin(omega t + arg v + pi/2)
        om = local["omega"]
        signals = [Signal(sines=((scale * abs(vj), om, float(np.angle(vj)) + np.pi / 2),)) for vj in v]
    return local["state"], w, Excitation(tuple(signals[:n_r]), tuple(signals[n_r:]))


def operating_grid(loop: GeneralizedLoop, excitation, points) -> list[tuple]:
    """Rest points ``(r, d_i)`` of the linearization: ``points[0]`` levels of r strictly
    inside the output's range over the state region (the whole region where the embedding
    holds, not just the random pairs' range), times ``points[1]`` disturbances spanning
    the excitation's range (d_i = 0 if one). With several channels every output is at the
    same fraction of its range and every input has the same disturbance (tuples then)."""
    n_r, n_d = points
    fractions = np.linspace(0.0, 1.0, n_r + 2)[1:-1]
    ranges = []
    for row in loop.plant.C:
        j = int(np.flatnonzero(row)[0])
        ranges.append(sorted((float(row[j]) * loop.region[0][j], float(row[j]) * loop.region[1][j])))
    levels = [tuple(float(lo + f * (hi - lo)) for lo, hi in ranges) for f in fractions]
    disturbances = np.linspace(*excitation.disturbance, n_d) if n_d > 1 else [0.0]
    if loop.n_r == 1 and loop.n_d == 1:  # one channel each: numbers
        return [(r[0], float(d)) for r in levels for d in disturbances]
    return [(r, (float(d),) * loop.n_d) for r in levels for d in disturbances]


def hinf_peak(system) -> dict:
    """A stable python-control system's H-infinity norm, its peak frequency and the worst
    input direction there (the right singular vector of the largest singular value)."""
    import control as ct

    gain, omega = ct.linfnorm(system, tol=1e-8)
    A, B, C, D = (np.asarray(m) for m in (system.A, system.B, system.C, system.D))
    G = C @ np.linalg.solve(1j * float(omega) * np.eye(len(A)) - A, B) + D
    return {"gain": float(gain), "omega": float(omega), "direction": np.linalg.svd(G)[2][0].conj()}


def frozen_peak(plant, lpv, p) -> dict:
    """:func:`hinf_peak` of the frozen closed loop ``F_l(P(p), K(p))`` at p, inputs w = (r, d_i)."""
    from ..design.analysis import closed_loop

    return hinf_peak(closed_loop(plant, lpv, np.asarray(p, float)))


def _origin(value):
    """A rest point's r or d_i for a table: a number for one channel, else a JSON list."""
    values = np.atleast_1d(np.asarray(value, float))
    return float(values[0]) if values.size == 1 else json.dumps(values.tolist())


def measure_incremental_gain(loop: GeneralizedLoop, excitation, settings, chi_star_peak: dict | None = None):
    """The whole measurement for one loop (rows of a table, linearized gains, summary).

    1. the linearized loop's H-infinity norm at rest points on a grid of (r, d_i);
    2. ``settings.pairs`` random pairs from rest at ``w*`` (:func:`random_pairs`);
    3. two Nelder-Mead searches (:func:`worst_case_search`): from the best random pair,
       and from a small sinusoid in the worst direction at the worst rest point;
    4. with ``chi_star_peak`` (:func:`frozen_peak` at psi(x*)), a third one relative to chi*
       (family ``search_chi_star``): w = w*, w~ = w* plus a small sinusoid at that peak in
       its worst direction (Theorem 8's bound, which the frozen gain at psi(x*) approaches).

    With several channels, every reference channel is drawn from ``excitation.reference``
    and every disturbance channel from ``excitation.disturbance``; r* is
    ``excitation.operating_point`` on every output.
    """
    r_lo, r_hi = excitation.reference
    d_lo, d_hi = excitation.disturbance
    r_half, d_half = 0.5 * (r_hi - r_lo), 0.5 * (d_hi - d_lo)
    horizon = excitation.horizon
    n_r, n_d = loop.n_r, loop.n_d
    local = [loop.local_gain(r, d) for r, d in operating_grid(loop, excitation, settings.operating_grid)]
    rows = []

    def evaluate(family, x0, w, w_tilde, origin):
        result = measure_pair(loop, x0, w, w_tilde, horizon, settings.rtol, settings.atol, settings.method)
        rows.append(
            {
                "pair": len(rows),
                "family": family,
                "ratio": result.ratio,
                "norm_z": result.norm_z,
                "norm_w": result.norm_w,
                "valid": result.valid,
                "reason": result.reason,
                "excess": result.excess,
                "seconds": result.seconds,
                "r0": _origin(origin[0]),
                "d0": _origin(origin[1]),
                "w": w.to_json(),
                "w_tilde": w_tilde.to_json(),
            }
        )
        return result

    rng = np.random.default_rng(settings.seed)
    r_star = excitation.operating_point if n_r == 1 else (excitation.operating_point,) * n_r
    rest = (r_star, 0.0 if n_d == 1 else (0.0,) * n_d)
    x_rest = loop.rest_state(*rest)
    for family, w, w_tilde in random_pairs(
        rng,
        settings.pairs,
        horizon,
        r_star,
        excitation.reference,
        excitation.disturbance,
        excitation.bandwidth,
        n_r,
        n_d,
    ):
        evaluate(family, x_rest, w, w_tilde, rest)
    valid = [row for row in rows if row["valid"]]
    if valid and settings.search_evaluations:
        best = max(valid, key=lambda row: row["ratio"])
        w, w_tilde = Excitation.from_json(best["w"]), Excitation.from_json(best["w_tilde"])
        worst_case_search(
            lambda a, b: evaluate("search_random", x_rest, a, b, rest),
            w,
            w_tilde + w.scaled(-1.0, -1.0),
            r_half,
            d_half,
            excitation.bandwidth,
            settings.search_evaluations,
        )
    candidates = [g for g in local if g["stable"] and g["inside"]]
    if candidates and settings.search_evaluations:
        worst = max(candidates, key=lambda g: g["gain"])
        x0, w, delta = _local_start(worst, r_half, d_half, settings.search_amplitude, n_r)
        worst_case_search(
            lambda a, b: evaluate("search_local", x0, a, b, (worst["r"], worst["d"])),
            w,
            delta,
            r_half,
            d_half,
            excitation.bandwidth,
            settings.search_evaluations,
        )
    if chi_star_peak is not None and settings.search_evaluations:
        start = chi_star_peak | {"r": rest[0], "d": rest[1], "state": x_rest}
        x0, w, delta = _local_start(start, r_half, d_half, settings.search_amplitude, n_r)
        worst_case_search(
            lambda a, b: evaluate("search_chi_star", x0, a, b, rest),
            w,
            delta,
            r_half,
            d_half,
            excitation.bandwidth,
            settings.search_evaluations,
        )
    return rows, [_jsonable({k: v for k, v in g.items() if k not in ("state", "direction")}) for g in local]


def _jsonable(row: dict) -> dict:
    """A local-gain row with its per-channel tuples as lists."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in row.items()}


# --------------------------------------------------------------------------- assembly


def build_generalized_loop(
    spec, kind: str, lpv, operating_point: float = 0.0, quadrature_nodes: int = 16, velocity=None
) -> GeneralizedLoop:
    """``F_l(P, K)`` of ``spec`` with the LPV controller ``lpv`` of ``kind``; the
    incremental controller realized about the equilibrium with output ``operating_point``,
    the velocity controller (``lpv`` the incremental one; ``velocity`` its settings) with no
    anti-windup (the measurement has no saturation)."""
    from ..control.realization import SteadyState, steady_state_generator
    from ..model.embedding import PathScheduling
    from ..model.nonlinear_plant import NonlinearPlant, vectorize

    plant = NonlinearPlant.from_spec(spec)
    M, W1, W2 = (LTIFilter.diagonal(spec.weights[name]) for name in ("M", "W1", "W2"))
    equilibrium = steady_state_generator(spec, plant).equilibrium
    r_star = [float(operating_point)] * plant.n_outputs  # r* on every output
    x_star, u_star = equilibrium(r_star)
    embedding = spec.embeddings[designed_kind(kind)]
    psi_exprs = tuple(embedding.scheduling.values())
    psi = vectorize(psi_exprs, spec.state_symbols)
    if kind == "standard":
        controller = StandardController(lpv=lpv, psi=psi, M=M)
    elif kind == VELOCITY:  # scheduled on psi(x): no chi*; M alongside for z1 = W1 M e
        from ..loop.simulation import build_velocity_controller

        controller = build_velocity_controller(spec, lpv, None, velocity, log_filter=True)
    else:  # realized about the fixed chi*, no observer (chi* is known)
        controller = IncrementalController(
            lpv=lpv,
            rho=PathScheduling(spec.state_symbols, psi_exprs, quadrature_nodes),
            M=M,
            steady=SteadyState.fixed(x_star, u_star, r_star),
        )
    loop = ClosedLoop(plant=plant, controller=controller, W3=spec.static_W3(), performance=(W1, W2))
    region = spec.region_bounds()
    P = tuple(np.array([embedding.range[n][i] for n in embedding.names]) for i in (0, 1))
    return GeneralizedLoop(
        loop=loop,
        x_star=np.asarray(x_star, float),
        u_star=np.asarray(u_star, float),
        region=region,
        P=P,
        psi=psi,
        reduce=kind == VELOCITY,
        equilibrium=equilibrium if kind == VELOCITY else None,
        extrapolate=kind == VELOCITY,
    )


# --------------------------------------------------------------------------- the study


@dataclass(frozen=True)
class IncrementalGain:
    """The measured incremental gain of one closed loop (:func:`incremental_gain_study`).

    Parameters
    ----------
    system, kind : str
        The system and the controller kind.
    gamma, gamma_certified : float
        The design's γ and its certificate's.
    operating_point : float
        r* of the rest point the pairs start from.
    table : pandas.DataFrame
        One row per pair tried (:func:`measure_incremental_gain`).
    local_gains : list of dict
        The linearized loop's H-infinity norm at the rest points of the grid.
    frozen_peak_at_chi_star : dict
        :func:`frozen_peak` of the frozen loop at psi(x*): ``gain`` and ``omega``.

    Examples
    --------
    See :func:`incremental_gain_study`.
    """

    system: str
    kind: str
    gamma: float
    gamma_certified: float
    operating_point: float
    table: object
    local_gains: list
    frozen_peak_at_chi_star: dict

    def to_frame(self):
        """The pairs tried, one row each."""
        return self.table

    def summary(self) -> dict:
        """The measurement in numbers: the largest valid ratio (and its pair and family, per
        family), whether it exceeds the certified γ, the largest linearized gain inside the
        region and where, the frozen gain at psi(x*), and the pairs tried, valid and left."""
        table = self.table
        valid = table[table["valid"]]
        worst = valid.loc[valid["ratio"].idxmax()] if len(valid) else None
        inside = [g for g in self.local_gains if g["inside"]]
        local_peak = max(inside, key=lambda g: g["gain"]) if inside else None
        pair = ("r0", "d0", "w", "w_tilde")
        return {
            "system": self.system,
            "kind": self.kind,
            "gamma": self.gamma,
            "gamma_certified": self.gamma_certified,
            "operating_point": self.operating_point,
            "pairs_tried": len(table),
            "pairs_valid": len(valid),
            "pairs_left_region": int((table["reason"] == "left the region").sum()),
            "max_ratio": float(worst["ratio"]) if worst is not None else None,
            "max_ratio_family": str(worst["family"]) if worst is not None else None,
            "max_ratio_by_family": {f: float(g["ratio"].max()) for f, g in valid.groupby("family")},
            "worst_pair": {k: (worst[k] if isinstance(worst[k], str) else float(worst[k])) for k in pair}
            if worst is not None
            else None,
            "exceeds_gamma_certified": bool(worst is not None and worst["ratio"] > self.gamma_certified),
            "max_local_gain": local_peak["gain"] if local_peak else None,
            "local_gain_at": {k: local_peak[k] for k in ("r", "d", "omega")} if local_peak else None,
            "frozen_gain_at_chi_star": self.frozen_peak_at_chi_star["gain"],
            "frozen_peak_omega_at_chi_star": self.frozen_peak_at_chi_star["omega"],
            "local_gains": self.local_gains,
            "seconds": float(table["seconds"].sum()),
        }


def incremental_gain_study(
    spec,
    kind: str,
    lpv,
    plant,
    gamma: float,
    gamma_certified: float,
    settings,
    quadrature_nodes: int = 16,
    velocity=None,
) -> IncrementalGain:
    """The empirical incremental gain of the closed loop of ``spec`` with the controller
    ``lpv`` of ``kind`` (designed on the generalized ``plant``), as the system file's
    ``incremental_gain`` block sets it up (horizon, operating point, ranges of r and d_i).

    Parameters
    ----------
    spec : SystemSpec
        A system with an ``incremental_gain`` block.
    kind : str
        ``standard``, ``incremental`` or ``velocity``.
    lpv : LPVController
        The controller (the incremental synthesis' for ``velocity``).
    plant : GeneralizedPlant
        Its generalized plant.
    gamma, gamma_certified : float
        Its design's γ and certified γ (the measured ratios are held against the latter).
    settings : GainSettings
        Pairs, seed, search and integrator (``config.yaml``'s ``incremental_gain``).
    quadrature_nodes : int
        Of the incremental controller's path integral.
    velocity : VelocitySettings, optional
        The velocity-form controller's settings.

    Returns
    -------
    IncrementalGain

    Raises
    ------
    ConfigError
        The system has no ``incremental_gain`` block.

    Examples
    --------
    The standard Duffing loop's gain (minutes: a hundred pairs of 10 s runs and two
    searches)::

        gain = incremental_gain_study(spec, "standard", result.controller, plant, result.gamma,
                                      certificate.gamma_certified, settings.incremental_gain)
        gain.summary()["max_ratio"], gain.summary()["exceeds_gamma_certified"]
    """
    import pandas as pd

    from ..errors import ConfigError

    if spec.incremental_gain is None:
        raise ConfigError(f"{spec.path}: no incremental_gain section (horizon, reference, disturbance, bandwidth)")
    excitation = spec.incremental_gain
    loop = build_generalized_loop(spec, kind, lpv, excitation.operating_point, quadrature_nodes, velocity=velocity)
    peak = frozen_peak(plant, lpv, loop.psi(loop.x_star[None])[0])  # the frozen loop at psi(x*)
    rows, local = measure_incremental_gain(
        loop, excitation, settings, chi_star_peak=peak if kind == "incremental" else None
    )
    return IncrementalGain(
        system=spec.name,
        kind=kind,
        gamma=gamma,
        gamma_certified=gamma_certified,
        operating_point=excitation.operating_point,
        table=pd.DataFrame(rows),
        local_gains=local,
        frozen_peak_at_chi_star=peak,
    )


def summary_row(summary: dict) -> dict:
    """The incremental-gain table's row of one loop from its :meth:`IncrementalGain.summary`
    (as the artifact's sidecar keeps it): the largest ratio against γ, per family, and where."""
    by_family = summary["max_ratio_by_family"]
    return {
        "system": summary["system"],
        "kind": summary["kind"],
        "gamma": summary["gamma"],
        "gamma_certified": summary["gamma_certified"],
        "max_ratio": summary["max_ratio"],
        "max_ratio_over_gamma": summary["max_ratio"] / summary["gamma_certified"] if summary["max_ratio"] else None,
        "exceeds_gamma": summary["exceeds_gamma_certified"],
        "max_ratio_family": summary["max_ratio_family"],
        "pairs_tried": summary["pairs_tried"],
        "pairs_valid": summary["pairs_valid"],
        "pairs_left_region": summary["pairs_left_region"],
        "max_random_ratio": max((v for k, v in by_family.items() if not k.startswith("search")), default=None),
        "max_steady_state_ratio": by_family.get("steady_state"),
        "max_chi_star_ratio": by_family.get("search_chi_star"),
        "frozen_gain_at_chi_star": summary["frozen_gain_at_chi_star"],
        "max_local_gain": summary["max_local_gain"],
        "local_gain_r": (summary["local_gain_at"] or {}).get("r"),
        "local_gain_d": (summary["local_gain_at"] or {}).get("d"),
        "local_gain_omega": (summary["local_gain_at"] or {}).get("omega"),
        "worst_r0": (summary["worst_pair"] or {}).get("r0"),
        "worst_d0": (summary["worst_pair"] or {}).get("d0"),
        "worst_w": (summary["worst_pair"] or {}).get("w"),
        "worst_w_tilde": (summary["worst_pair"] or {}).get("w_tilde"),
        "seconds": summary["seconds"],
    }
