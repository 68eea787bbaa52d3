"""Closed-loop simulation of a nonlinear plant with the standard or the incremental
controller (paper Section V), integrated with a stiff-capable scipy solver, for any
number of inputs, outputs and scheduling variables.

The loop: plant ``dx = f(x) + B sat(u + W3 d_i)``; the filter M of the generalized plant
and the controller state (both part of the implemented controller); for the incremental
controller also the disturbance observer (with the input saturation in its model,
docs/explanation/observer.md) and the steady-state generator. The horizon is integrated segment by
segment between reference steps, so no step falls inside a solver step.

A loop that diverges is a result, not a crash: a run whose plant state leaves the state
region scaled by ``divergence_bound`` (a terminal event of the integrator), or whose
integrator fails, stops there; :func:`simulate` returns the samples up to that time with
the status (:mod:`inclpv.names`).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from functools import cached_property
from itertools import takewhile

import numpy as np
from scipy.integrate import BDF, solve_ivp
from scipy.linalg import LinAlgWarning, get_lapack_funcs

from ..control.realization import IncrementalController, Observer, StandardController
from ..control.sampled import Sampling, sampled_controller
from ..design.discretization import designed_in_discrete_time
from ..errors import ConfigError, ExportError, SimulationError
from ..model.nonlinear_plant import NonlinearPlant
from ..model.pointcode import POINT_ERRORS, clip
from ..model.settings import SimulationSettings, VelocitySettings
from ..model.specs import ScenarioSpec, SystemSpec
from ..names import COMPLETED, INTEGRATOR_FAILED, LEFT_REGION, VELOCITY, columns, designed_kind
from .generated import GeneratedField, generate

__all__ = [
    "SimulationSettings",
    "Observer",
    "ClosedLoop",
    "LoopInputs",
    "simulate",
    "build_closed_loop",
    "run_scenario",
    "sampled_loop",
    "state_layout",
]


def state_layout(sizes: dict[str, int]) -> tuple[dict[str, slice], int]:
    """Consecutive slices of a stacked state vector, one per named block, and its size."""
    slices, start = {}, 0
    for name, size in sizes.items():
        slices[name] = slice(start, start + size)
        start += size
    return slices, start


#: The order of the state blocks in a closed loop's state vector.
BLOCK_ORDER = ("x", "m", "k", "w1", "w2", "o", "s", "v")


@dataclass
class ClosedLoop:
    """The one closed loop of a nonlinear plant and a realized controller, used by the
    simulation, the sweep and the incremental-gain measurement.

    Plant ``dx = f(x) + B sat(u + W3 d_i)`` and a realized controller: an object that names
    its state blocks and gives its output and their derivatives (``StandardController``,
    ``IncrementalController`` of :mod:`inclpv.control.realization`); the loop does not know which
    kind it holds. With ``performance = (W1, W2)`` the loop also integrates the
    performance weights and returns ``z = (z1, z2) = (W1 ytilde, W2 u)`` (the generalized
    plant's output, docs/explanation/generalized-plant.md). ``W3`` is the diagonal of the static W3;
    ``scenario`` gives the constant d_i and the saturation of :meth:`rhs` and :func:`simulate`
    (none: d_i = 0, no saturation). :meth:`derivative` takes any d_i.

    Parameters
    ----------
    plant : NonlinearPlant
        The plant.
    controller : StandardController or IncrementalController
        A realized controller (any object with ``blocks``, ``initial`` and ``evaluate``).
    W3 : array_like
        The diagonal of the static W3 (one gain per input).
    scenario : ScenarioSpec, optional
        The constant d_i and the saturation.
    performance : (LTIFilter, LTIFilter), optional
        W1 and W2, to integrate the performance output z as well.
    generated_code : bool
        Evaluate one state at a time by the loop's generated code (:attr:`generated`,
        :mod:`inclpv.loop.generated`; numpy where it has none), as the integrators do.
    sampling : Sampling, optional
        Run the controller on a computer (:mod:`inclpv.control.sampled`): sampled and quantized
        measurements, the controller in discrete time, its output held; :func:`simulate`
        then integrates the plant from sample to sample.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> plant = inclpv.NonlinearPlant.from_spec(spec)
    >>> model = inclpv.derive_embedding(plant, "incremental")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> L = inclpv.design_observer(model, spec.static_W3(), spec.observer_decay_rate).L
    >>> loop = inclpv.build_closed_loop(spec, "incremental", lpv, spec.scenarios["disturbed"], L)
    >>> z0 = loop.initial_state([0.0])
    >>> dz, u = loop.derivative(z0, [0.0], [1.0])  # at rest, d_i = 1 pushes the plant
    >>> loop.size, bool(dz[1] > 0)
    (11, True)
    """

    plant: NonlinearPlant
    controller: StandardController | IncrementalController
    W3: np.ndarray
    scenario: ScenarioSpec | None = None
    performance: tuple | None = None
    generated_code: bool = True
    sampling: Sampling | None = None

    def __post_init__(self):
        n, n_u = self.plant.n_states, self.plant.n_inputs
        self.discrete, self.stepper = None, None  # compile_loop (inclpv.control.compiled) sets a compiled stepper
        if self.sampling is None and designed_in_discrete_time(self.controller.lpv):
            raise SimulationError(
                f"{self.plant.spec.name}: a controller designed in discrete time (Ts = "
                f"{self.controller.lpv.Ts:g} s) runs in a sampled-data loop: pass sampling="
            )
        if self.sampling is not None:  # a sampled-data loop: the controller's discrete counterpart
            self.sampling.check(n, self.plant.spec.name)
            self.discrete = sampled_controller(self.controller, self.sampling)
        self.W3 = np.asarray(self.W3, dtype=float).reshape(n_u)
        scenario = self.scenario
        self.disturbance = np.zeros(n_u) if scenario is None else np.asarray(scenario.disturbance, float).reshape(n_u)
        self.limit = None if scenario is None or scenario.saturation is None else np.asarray(scenario.saturation, float)
        sizes = {"x": n, **self.controller.blocks(self.plant)}
        if self.performance is not None:
            sizes |= {"w1": self.performance[0].n, "w2": self.performance[1].n}
        self.slices, self.size = state_layout({name: sizes[name] for name in BLOCK_ORDER if name in sizes})
        self._blocks = [name for name in self.slices if name != "x"]

    @property
    def incremental(self) -> bool:
        return isinstance(self.controller, IncrementalController)

    @property
    def steady(self):
        """The controller's steady-state generator (incremental controllers), else None."""
        return getattr(self.controller, "steady", None)

    @property
    def observer(self):
        return getattr(self.controller, "observer", None)

    def saturate(self, v):
        return v if self.limit is None else clip(v, self.limit)

    @cached_property
    def generated(self) -> GeneratedField | None:
        """The vector field at one state as generated code (:mod:`inclpv.loop.generated`), or None
        (``generated_code`` off, or no symbolic form: :attr:`generated_reason` says why).
        Made on first use from the loop as it is then (its controller, limits and weights);
        a loop changed after that keeps the code it had (``del loop.generated`` makes it anew)."""
        if not self.generated_code:
            self.generated_reason = "generated_code is off"
            return None
        field, self.generated_reason = generate(self)
        return field

    def point_derivative(self, z, r, d):
        """:meth:`derivative` at one state by the generated code, or by numpy where there is
        none or it fails at this point."""
        field = self.generated
        if field is not None:
            r, d = np.asarray(r, float), np.asarray(d, float)
            r = r if r.ndim == 1 else np.broadcast_to(r, (self.plant.n_outputs,))  # one level for every output
            d = d if d.ndim == 1 else np.broadcast_to(d, (self.plant.n_inputs,))
            try:
                return field(np.asarray(z, float), r, d)
            except POINT_ERRORS:
                pass
        return self.derivative(z, r, d)

    def initial_state(self, r0) -> np.ndarray:
        z = np.zeros(self.size)
        for name, value in self.controller.initial(r0, z[self.slices["x"]]).items():
            z[self.slices[name]] = value
        return z

    def _evaluate(self, z, r, d, log: bool = False):
        """The vector field and the signals at one state ``z`` (``(size,)``) or at a batch of
        states (``(k, size)``, one per row), with the same r and d (``(n_y,)``, ``(n_u,)``)
        or one row of each per state (``(k, n_y)``, ``(k, n_u)``)."""
        s = self.slices
        x = z[..., s["x"]]
        y = self.plant.output(x)
        u, derivatives, signals = self.controller.evaluate(
            self.plant, self.W3, self.saturate, x, y, r, d, {name: z[..., s[name]] for name in self._blocks}, log
        )
        u_plant = self.saturate(u + self.W3 * d)
        derivative = np.empty(np.shape(z), dtype=z.dtype if z.dtype == object else float)  # object: the trace
        derivative[..., s["x"]] = self.plant.f(x, u_plant)
        for name, value in derivatives.items():
            derivative[..., s[name]] = value
        performance = None
        if self.performance is not None:
            W1, W2 = self.performance
            x1, x2, du = z[..., s["w1"]], z[..., s["w2"]], signals["du"]
            derivative[..., s["w1"]] = W1.derivative(x1, du)
            derivative[..., s["w2"]] = W2.derivative(x2, u)
            performance = np.concatenate([W1.output(x1, du), W2.output(x2, u)], axis=-1)
        return derivative, signals | {"r": r, "y": y, "u": u, "u_plant": u_plant, "z": performance}

    def rhs(self, t, z, r):
        """The vector field at reference levels r with the scenario's constant d_i."""
        if np.ndim(z) == 1:
            return self.point_derivative(z, r, self.disturbance)[0]
        return self._evaluate(z, r, self.disturbance)[0]

    def derivative(self, z, r, d):
        """``(dz/dt, z_perf)`` at reference levels r and input disturbance d (vectors, or
        one row per state of a batch); ``z_perf`` is the performance output col(z1, z2)
        (None without ``performance``)."""
        derivative, signals = self._evaluate(z, r, d)
        return derivative, signals["z"]

    def signals(self, z, r, d=None) -> dict:
        """The logged signals at state z (or a batch of states, one per row), reference
        levels r and disturbance d (default the scenario's)."""
        return self._evaluate(z, r, self.disturbance if d is None else d, log=True)[1]


@dataclass(frozen=True)
class LoopInputs:
    """The reference r(t) and input disturbance d(t) of one run, over ``[0, horizon]``.

    ``at(t, t_segment)`` gives ``(r, d)`` at time t inside the integration segment that
    starts at ``t_segment``; segments end at ``breakpoints`` (where a signal may jump, so
    that no jump falls inside a solver step). :meth:`from_scenario` is the pipeline's
    piecewise-constant reference with a constant d_i; :meth:`signals` takes any signals.

    Parameters
    ----------
    horizon : float
        The end time, s.
    at : callable
        ``(t, t_segment) -> (r, d)``, arrays of n_y and n_u values.
    breakpoints : tuple of float
        Segment starts (0 first).

    Examples
    --------
    >>> import numpy as np
    >>> inputs = LoopInputs.signals(10.0, lambda t: 0.3 * np.sin(t), ([0, 10], [0, 2]), breakpoints=[5])
    >>> r, d = inputs.at(5.0, 5.0)
    >>> round(float(r[0]), 4), d.tolist(), inputs.breakpoints
    (-0.2877, [1.0], (0.0, 5.0))
    """

    horizon: float
    at: object  # callable (t, t_segment) -> (r, d)
    breakpoints: tuple[float, ...] = ()

    @classmethod
    def from_scenario(cls, scenario: ScenarioSpec, n_u: int) -> LoopInputs:
        levels = {t: np.asarray(r, float) for t, r in scenario.reference}
        d = np.asarray(scenario.disturbance, float).reshape(n_u)
        return cls(horizon=scenario.horizon, at=lambda t, t0: (levels[t0], d), breakpoints=tuple(levels))

    @classmethod
    def signals(
        cls, horizon: float, reference, disturbance=0.0, *, n_y: int = 1, n_u: int = 1, breakpoints=()
    ) -> LoopInputs:
        """``reference`` and ``disturbance``: a callable of t, a pair ``(times, values)`` of
        samples (linear interpolation, one column per channel), or a constant (one value per
        channel, or one for all)."""
        r_of, d_of = _signal(reference, n_y, "reference"), _signal(disturbance, n_u, "disturbance")
        return cls(
            horizon=float(horizon),
            at=lambda t, t0: (r_of(t), d_of(t)),
            breakpoints=tuple(sorted({0.0, *(float(b) for b in breakpoints if 0 < b < horizon)})),
        )


def _signal(value, count: int, what: str):
    """A function of t with ``count`` channels from a callable, samples, or a constant."""
    if callable(value):

        def evaluate(t):
            out = np.asarray(value(t), dtype=float).reshape(-1)
            return np.broadcast_to(out, (count,)) if out.size == 1 else out

        return evaluate
    if isinstance(value, tuple) and len(value) == 2:
        times, samples = np.asarray(value[0], float), np.asarray(value[1], float).reshape(len(value[0]), -1)
        if samples.shape[1] not in (1, count) or np.any(np.diff(times) <= 0):
            raise SimulationError(f"{what}: samples must be (times increasing, values with 1 or {count} columns)")
        samples = np.broadcast_to(samples, (len(times), count))
        return lambda t: np.array([np.interp(t, times, samples[:, k]) for k in range(count)])
    constant = np.broadcast_to(np.asarray(value, dtype=float).reshape(-1), (count,)).copy()
    return lambda t: constant


def _region_event(loop: ClosedLoop, spec: SystemSpec, bound: float):
    """Terminal event: zero when a plant state reaches the state region scaled by ``bound``
    about its centre."""
    lo, hi = spec.region_bounds()
    centre, reach = (lo + hi) / 2, bound * (hi - lo) / 2
    xs = loop.slices["x"]
    bounds = list(zip(centre.tolist(), (1.0 / reach).tolist()))

    def event(t, z, *args):  # evaluated at every step: floats, not arrays of a few states
        return 1.0 - max(abs(value - c) * scale for value, (c, scale) in zip(z[xs].tolist(), bounds))

    event.terminal, event.direction = True, -1
    return event


class DenseBDF(BDF):
    """scipy's BDF with its dense LU factorizations and solves by LAPACK's getrf and getrs
    called directly: the routines that ``scipy.linalg.lu_factor`` and ``lu_solve`` call, so
    the same numbers, without those functions' per-call batch and array-namespace handling,
    which on these loops of 8 to 13 states costs more than the solve itself (about a tenth
    of a run). Non-finite matrices raise ``ValueError`` as there; a singular one warns."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        getrf, getrs = get_lapack_funcs(("getrf", "getrs"), (self.I,))

        def lu(A):
            self.nlu += 1
            if not np.isfinite(A).all():
                raise ValueError("array must not contain infs or NaNs")
            factor, pivots, status = getrf(A, overwrite_a=True)
            if status > 0:
                warnings.warn(
                    f"Diagonal number {status} is exactly zero. Singular matrix.", LinAlgWarning, stacklevel=2
                )
            return factor, pivots

        def solve_lu(LU, b):
            if not np.isfinite(b).all():
                raise ValueError("array must not contain infs or NaNs")
            return getrs(LU[0], LU[1], b, overwrite_b=True)[0]

        self.lu, self.solve_lu = lu, solve_lu


#: solve_ivp methods replaced by a faster equivalent (the same steps and numbers).
METHODS = {"BDF": DenseBDF}


class _NonFinite(Exception):
    """The closed loop's vector field is not finite at time ``t``."""

    def __init__(self, t: float):
        super().__init__(f"the closed loop's vector field is not finite at t = {t:.6g} s")
        self.t = t


@dataclass
class _Segment:
    """One integrated segment, as :func:`scipy.integrate.solve_ivp` returns it: the samples
    ``t``, the states ``y`` (one column per sample), ``status`` (0 done, 1 the terminal
    event, -1 failed) and the event's time and state."""

    t: np.ndarray
    y: np.ndarray
    status: int
    message: str
    nfev: int
    t_events: list
    y_events: list

    @property
    def success(self) -> bool:
        return self.status >= 0


#: Forward-difference step of a Jacobian column of the closed loop (CVODE's here, the
#: incremental-gain pairs'), relative to max(1, |state|).
JACOBIAN_STEP = float(np.sqrt(np.finfo(float).eps))

#: CVODE's steps between two output samples before it gives up (solve_ivp has no limit).
CVODE_MAX_STEPS = 50_000


def forward_jacobian(rhs, t: float, y: np.ndarray, f0: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``d rhs(t, y) / dy`` by forward differences from ``f0 = rhs(t, y)``, column by column
    (steps :data:`JACOBIAN_STEP` max(1, |y_j|), as represented), into ``out`` if given."""
    out = np.empty((len(f0), len(y))) if out is None else out
    for j, step in enumerate((JACOBIAN_STEP * np.maximum(1.0, np.abs(y))).tolist()):
        shifted = y.copy()
        shifted[j] += step
        out[:, j] = (rhs(t, shifted) - f0) / (shifted[j] - y[j])
    return out


def cvode(rhs, jacobian, tspan, y0, rtol: float, atol, event=None):
    """SUNDIALS' CVODE (scikit-sundae): variable-order BDF, stepping, error control and
    event location in C, from ``y0`` at ``tspan[0]``. ``rhs(t, y)`` is the vector field,
    ``jacobian(t, y, f)`` its Jacobian at ``(t, y)`` with ``f = rhs(t, y)`` (all columns in
    one callback), ``event(t, y)`` an optional terminal event crossed downwards. Returns
    scikit-sundae's result and the numbers of ``rhs`` and ``jacobian`` calls; with two
    times in ``tspan`` the result holds CVODE's own steps."""
    import sksundae

    calls = [0, 0]

    def derivative(t, y, yp):
        calls[0] += 1
        yp[:] = rhs(t, y)

    def jacobian_columns(t, y, yp, JJ):
        calls[1] += 1
        JJ[:, :] = jacobian(t, y, yp)

    options = {}
    if event is not None:

        def events(t, y, out):
            out[0] = event(t, y)

        events.terminal, events.direction = [True], [-1]
        options = {"eventsfn": events, "num_events": 1}
    solver = sksundae.cvode.CVODE(
        derivative, method="BDF", rtol=rtol, atol=atol, max_num_steps=CVODE_MAX_STEPS, jacfn=jacobian_columns, **options
    )
    return solver.solve(np.asarray(tspan, float), np.asarray(y0, float)), calls[0], calls[1]


def _cvode(rhs, t0: float, t_end: float, z, grid, settings: SimulationSettings, event) -> _Segment:
    """One segment by :func:`cvode`; its Newton iteration gets the Jacobian as forward
    differences of ``rhs`` in one callback (steps :data:`JACOBIAN_STEP` max(1, |state|):
    CVODE's own difference quotients, scaled by the atol weights, took 7x the evaluations).
    ``rhs(t, state)`` is the vector field; the samples are ``grid`` up to ``t_end``."""
    samples = grid[grid <= t_end]
    tspan = samples if samples.size and samples[0] == t0 else np.concatenate([[t0], samples])
    if tspan.size == 2:  # two times ask CVODE for its own steps: add a midpoint, dropped below
        tspan = np.array([t0, 0.5 * (t0 + tspan[1]), tspan[1]])
    result, n_rhs, n_jacobian = cvode(
        rhs, lambda t, y, f: forward_jacobian(rhs, t, y, f), tspan, z, settings.rtol, settings.atol, event
    )
    t, y = np.asarray(result.t), np.asarray(result.y).T
    found = result.status == 2 and result.t_events is not None and len(result.t_events)
    t_events = [np.asarray(result.t_events)[:1] if found else np.zeros(0)]
    y_events = [np.asarray(result.y_events)[:1] if found else np.zeros((0, len(z)))]
    if found:  # CVODE appends the event's time and state to the samples
        t, y = t[:-1], y[:, :-1]
    keep = np.isin(t, samples)  # not the midpoint added above
    t, y = t[keep], y[:, keep]
    status = 1 if found else (0 if result.success else -1)
    return _Segment(
        t=t,
        y=y,
        status=status,
        message=str(result.message),
        nfev=n_rhs + len(z) * n_jacobian,
        t_events=t_events,
        y_events=y_events,
    )


def _solve_segment(
    loop: ClosedLoop, t0: float, t1: float, z, inputs: LoopInputs, grid, settings: SimulationSettings, event
):
    """One segment with CVODE (``settings.method`` ``"CVODE"``) or ``solve_ivp``. Returns
    ``(sol, failure)``: on a failure of the integrator (status, exception, or a non-finite
    vector field) the segment is integrated again up to the last time the vector field was
    evaluated finite before the failure, so that the samples up to there are kept;
    ``failure`` is then ``(time, message)``."""
    finite_times: list[float] = []

    def finite(t, derivative):  # a list of floats or an array; TypeError where a value is complex
        values = derivative if isinstance(derivative, list) else derivative.ravel().tolist()
        if not all(map(math.isfinite, values)):  # 1.0 us against np.isfinite's 3.7 on a few states
            raise _NonFinite(t)
        finite_times.append(t)
        return derivative

    def by_arrays(t, state):
        return finite(t, loop.point_derivative(state, *inputs.at(t, t0))[0])

    field = loop.generated

    def by_lists(t, state):  # the generated code on lists, as GeneratedField's call (the same floats) without
        r, d = inputs.at(t, t0)  # its arrays: 2.5 us less of the slowest run's 28 us per evaluation
        try:
            return finite(t, field.function(state.tolist(), r.tolist(), d.tolist())[: field.size])
        except (*POINT_ERRORS, TypeError):  # fails here, or a value is complex (isfinite refuses it): by numpy
            return by_arrays(t, state)

    point = by_arrays if field is None else by_lists

    def columns(t, states):  # states: (size, k), one column per state (solve_ivp's vectorized form)
        # k = 1: a step's evaluation; k > 1: the columns of a finite-difference Jacobian, one by
        # one by the generated code, else as one numpy batch
        if states.shape[1] == 1 or loop.generated is not None:
            return np.stack([point(t, state) for state in states.T], axis=1)
        return finite(t, loop._evaluate(states.T, *inputs.at(t, t0))[0].T)

    def run(t_end):
        with np.errstate(all="ignore"):
            if settings.method == "CVODE":
                return _cvode(point, t0, t_end, z, grid, settings, event)
            return solve_ivp(
                columns,
                (t0, t_end),
                z,
                method=METHODS.get(settings.method, settings.method),
                t_eval=grid[grid <= t_end],
                rtol=settings.rtol,
                atol=settings.atol,
                events=event,
                vectorized=True,
            )

    try:
        sol = run(t1)
    except (_NonFinite, ValueError, ArithmeticError, np.linalg.LinAlgError) as err:
        failed_at = err.t if isinstance(err, _NonFinite) else max(finite_times, default=t0)
        message = str(err)
    else:
        if sol.success:
            return sol, None
        failed_at, message = float(sol.t[-1]) if len(sol.t) else t0, sol.message
        return sol, (failed_at, message)
    t_ok = max((t for t in finite_times if t < failed_at), default=t0)
    if t_ok <= t0:
        return None, (t0, message)
    try:
        finite_times.clear()
        return run(t_ok), (t_ok, message)
    except (_NonFinite, ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None, (t0, message)


def simulate(
    loop: ClosedLoop,
    settings: SimulationSettings | None = None,
    spec: SystemSpec | None = None,
    inputs: LoopInputs | None = None,
):
    """Integrate the closed loop from rest.

    A run that stops early keeps its samples up to that time; one that left the region
    (the state region times ``settings.divergence_bound``) ends with the state where it
    reached the bound.

    Parameters
    ----------
    loop : ClosedLoop
        From :func:`build_closed_loop` (or made directly).
    settings : SimulationSettings, optional
        The integrator (default :class:`~inclpv.model.settings.SimulationSettings`).
    spec : SystemSpec, optional
        Default the loop's plant's.
    inputs : LoopInputs, optional
        The reference and disturbance signals; default the loop's scenario.

    Returns
    -------
    frame : pandas.DataFrame
        The logged signals at ``output_rate``: t, r, y, u, u_plant, p, rho, x*, d_hat, ...
    info : dict
        Solver, evaluations, wall time, and the run's ``status`` (``completed``,
        ``left_region`` or ``integrator_failed``) with ``ended_at`` and ``message``.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> plant = inclpv.NonlinearPlant.from_spec(spec)
    >>> model = inclpv.derive_embedding(plant, "incremental")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> L = inclpv.design_observer(model, spec.static_W3(), spec.observer_decay_rate).L
    >>> loop = inclpv.build_closed_loop(spec, "incremental", lpv, spec.scenarios["disturbed"], L)
    >>> inputs = LoopInputs.signals(10.0, lambda t: 0.3 * np.sin(t), ([0, 10], [0, 2]))
    >>> frame, info = simulate(loop, inputs=inputs)  # a sine reference, a ramping disturbance
    >>> info["status"], bool(abs(frame["y"] - frame["r"]).iloc[-200:].max() < 0.05)
    ('completed', True)
    """
    settings = SimulationSettings() if settings is None else settings
    spec = loop.plant.spec if spec is None else spec
    inputs = LoopInputs.from_scenario(loop.scenario, loop.plant.n_inputs) if inputs is None else inputs
    if loop.sampling is not None:
        return _simulate_sampled(loop, settings, spec, inputs)
    horizon = inputs.horizon
    z = loop.initial_state(inputs.at(0.0, 0.0)[0])
    dt = 1.0 / settings.output_rate
    event = _region_event(loop, spec, settings.divergence_bound)
    field = loop.generated  # generated once per loop, before the clock starts (info: generated_seconds)
    rows, nfev, started = [], 0, time.perf_counter()
    status, ended_at, message = COMPLETED, horizon, ""
    times = [*inputs.breakpoints, horizon]
    for t0, t1 in zip(times[:-1], times[1:]):
        grid = np.arange(np.ceil(t0 / dt - 1e-9), np.floor(t1 / dt + 1e-9) + 1) * dt
        grid = np.append(grid[(grid >= t0) & (grid < t1)], t1)
        sol, failure = _solve_segment(loop, t0, t1, z, inputs, grid, settings, event)
        if failure is not None:
            status, (ended_at, message) = INTEGRATOR_FAILED, failure
            if sol is not None:
                nfev += sol.nfev
                rows += [(t, t0, state) for t, state in zip(sol.t, sol.y.T)]
            break
        nfev += sol.nfev
        if sol.status == 1:  # the region event: the loop diverged
            status, ended_at = LEFT_REGION, float(sol.t_events[0][0])
            message = f"a plant state left the state region x {settings.divergence_bound:g} at t = {ended_at:.6g} s"
            rows += [(t, t0, state) for t, state in zip(sol.t, sol.y.T) if t < ended_at]
            rows.append((ended_at, t0, sol.y_events[0][0]))  # the state where it left, as the last row
            break
        keep = len(sol.t) if np.isclose(t1, horizon) else len(sol.t) - 1
        rows += [(t, t0, state) for t, state in zip(sol.t[:keep], sol.y.T[:keep])]
        z = sol.y[:, -1]
    frame = _records(loop, spec, rows, inputs)
    wall = time.perf_counter() - started  # the integration and the logged signals
    info = {
        "method": settings.method,
        "rtol": settings.rtol,
        "atol": settings.atol,
        "nfev": int(nfev),
        "wall_seconds": wall,
        "simulated_seconds": ended_at,
        "simulated_seconds_per_second": ended_at / wall if wall > 0 else None,
        "vector_field": "generated" if field is not None else "numpy",
        "generated_seconds": field.seconds if field is not None else 0.0,
        "status": status,
        "ended_at": ended_at,
        "message": message,
        "divergence_bound": settings.divergence_bound,
    }
    return frame, info


def _simulate_sampled(loop: ClosedLoop, settings: SimulationSettings, spec: SystemSpec, inputs: LoopInputs):
    """The sampled-data run (:mod:`inclpv.control.sampled`), with BLAS on one thread: its linear
    algebra is on matrices of a few rows (the controller's discretization at each sample), where
    waking BLAS threads costs far more than the product (on a busy 2-core machine, 4 ms instead of
    0.05 ms for one matrix exponential); the numbers are the same."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _sampled_run(loop, settings, spec, inputs)


def _sampled_run(loop: ClosedLoop, settings: SimulationSettings, spec: SystemSpec, inputs: LoopInputs):
    """At each sample the state is measured, the discrete controller computes u, the plant is
    integrated to the next sample with the applied input held (scipy's LSODA, ``odeint``, at the
    run's tolerances; or compiled, by :func:`inclpv.compile_loop`). Logged at the samples, and
    ``sampling.intersample`` times between two (the plant's states and outputs, the reference; the
    controller's signals held): the continuous run's columns."""
    plant, K, sampling = loop.plant, loop.discrete, loop.sampling
    Ts, horizon = sampling.Ts, inputs.horizon
    steps = int(np.floor(horizon / Ts + 1e-9))
    lo, hi = spec.region_bounds()
    centre, reach = (lo + hi) / 2, settings.divergence_bound * (hi - lo) / 2
    rng = np.random.default_rng(sampling.seed)
    breaks = np.asarray(inputs.breakpoints if inputs.breakpoints else (0.0,), float)

    def segment(t):  # the start of the input segment that holds t
        return float(breaks[np.searchsorted(breaks, t + 1e-12, side="right") - 1])

    advance = (
        _lsoda_advance(plant, settings) if loop.stepper is None else loop.stepper.advancer(settings.rtol, settings.atol)
    )
    between = Ts * np.arange(1, sampling.intersample + 1) / (sampling.intersample + 1)  # logged within a sample
    offsets = np.concatenate([[0.0], between, [Ts]])
    x = np.zeros(plant.n_states)
    zc = K.initial(plant, inputs.at(0.0, 0.0)[0], x)
    u_previous = np.zeros(plant.n_inputs)
    saturate, W3 = loop.saturate, loop.W3
    upcoming = [b for b in breaks if b > 0]  # breakpoints ahead, in order
    log = _SampledLog((steps + 1) * (sampling.intersample + 1) + 1, plant.n_outputs, plant.n_inputs, plant.n_states)
    logged_signals = []  # the controller's signals, per sample
    status, ended_at, message, started = COMPLETED, horizon, "", time.perf_counter()
    for k in range(steps + 1):
        t = k * Ts
        while upcoming and upcoming[0] <= t + 1e-9 * Ts:  # passed, or on this sample
            upcoming.pop(0)
        start = segment(t)
        r, d = (np.asarray(v, float) for v in inputs.at(t, start))
        measured = sampling.measure(x, rng)
        y_measured = plant.output(measured)
        u, work = K.output(plant, W3, loop.saturate, zc, measured, y_measured, r, d)
        applied = u if sampling.delay == 0 else u_previous
        logged_signals.append(work["signals"])
        u_plant = saturate(applied + W3 * d)
        log.add(t, r, x, u, u_plant, k)
        if k == steps:
            break
        if not np.isfinite(u).all():  # the discrete controller diverged (an unstable discretization)
            status, ended_at = LEFT_REGION, t
            message = f"the controller's output is not finite at t = {t:.6g} s: the sampled loop diverged"
            break
        zc = K.update(plant, W3, saturate, zc, work, applied, y_measured, d)
        inside = list(takewhile(lambda b: b < t + Ts - 1e-9 * Ts, upcoming))  # noqa: B023 (consumed here)  # breakpoints within the sample
        edges = [t, *inside, t + Ts]
        for a, b in zip(edges[:-1], edges[1:]):  # d held over each piece (exact for piecewise-constant d)
            if a != t:  # a new input segment within the sample
                start = segment(a)
                u_plant = saturate(applied + W3 * np.asarray(inputs.at(a, start)[1], float))
            if not inside:  # the whole sample: the grid of every sample, shifted
                grid = t + offsets
            else:
                logged = between[(between > a - t) & (between < b - t - 1e-9 * Ts)] + t  # strictly inside
                grid = np.concatenate([[a], logged, [b]])
            logged = grid[1:-1]
            path = advance(x, u_plant, grid)
            if len(logged):  # the plant between the samples, the controller's output held
                log.add(logged, [inputs.at(tm, start)[0] for tm in logged], path[1:-1], u, u_plant, k)
            x = path[-1]
        u_previous = u
        if not (np.abs(x - centre) <= reach).all():  # left the region, or not finite
            ended_at = t + Ts
            if not np.isfinite(x).all():
                status, message = INTEGRATOR_FAILED, f"the plant state is not finite at t = {ended_at:.6g} s"
                break
            status = LEFT_REGION
            message = f"a plant state left the state region x {settings.divergence_bound:g} at t = {ended_at:.6g} s"
            log.add(ended_at, r, x, u, saturate(applied + W3 * d), k)
            break
    wall = time.perf_counter() - started
    frame = _sampled_records(loop, spec, log, logged_signals)
    info = {
        "method": f"sampled ({sampling.method}, Ts = {Ts:g} s)",
        "rtol": settings.rtol,
        "atol": settings.atol,
        "nfev": 0,
        "wall_seconds": wall,
        "simulated_seconds": ended_at,
        "simulated_seconds_per_second": ended_at / wall if wall > 0 else None,
        "vector_field": "numpy",
        "generated_seconds": 0.0,
        "status": status,
        "ended_at": ended_at,
        "message": message,
        "divergence_bound": settings.divergence_bound,
        "sampling_time": Ts,
        "discretization": sampling.method,
        "delay_samples": sampling.delay,
        "controller": "python" if loop.stepper is None else "compiled C",
        "plant_integrator": "LSODA" if loop.stepper is None else "Dormand-Prince 5(4), compiled",
    }
    return frame, info


def _lsoda_advance(plant: NonlinearPlant, settings: SimulationSettings):
    """``advance(x, u_plant, times)``: the plant's states at ``times`` (the first: x) with the
    input held, by scipy's LSODA (``odeint``) at the run's tolerances."""
    from scipy.integrate import odeint

    drift = _point_drift(plant)

    def advance(x, u_plant, times):
        Bu = plant.B @ u_plant
        return odeint(lambda state, _t: drift(*state) + Bu, x, times, rtol=settings.rtol, atol=settings.atol)

    return advance


def _point_drift(plant: NonlinearPlant):
    """The drift ``f(x)`` at one state, from scalar arguments (math functions: an integrator
    calls it a few times per sample)."""
    import sympy as sp

    fn = sp.lambdify(plant.spec.state_symbols, list(plant.drift), modules=["math", "scipy", "numpy"])
    return lambda *x: np.array(fn(*x), dtype=float)


class _SampledLog:
    """The rows of a sampled run, in arrays allocated once: t, r, x, u, u_plant and the sample
    each row belongs to (the controller's signals are those of that sample)."""

    def __init__(self, capacity: int, n_y: int, n_u: int, n: int):
        self.t, self.sample = np.empty(capacity), np.empty(capacity, dtype=int)
        self.r, self.x = np.empty((capacity, n_y)), np.empty((capacity, n))
        self.u, self.u_plant = np.empty((capacity, n_u)), np.empty((capacity, n_u))
        self.size = 0

    def add(self, t, r, x, u, u_plant, sample: int) -> None:
        """One row (t a number), or several (t, r and x with one row each)."""
        rows = self.size if isinstance(t, float) else slice(self.size, self.size + len(t))
        self.t[rows], self.r[rows], self.x[rows], self.u[rows], self.u_plant[rows] = t, r, x, u, u_plant
        self.sample[rows] = sample
        self.size = rows + 1 if isinstance(rows, int) else rows.stop


def _sampled_records(loop: ClosedLoop, spec: SystemSpec, log: _SampledLog, logged_signals):
    """The frame of a sampled run, with the continuous run's columns."""
    import pandas as pd

    n_p = loop.controller.lpv.vertices.shape[1]
    n_y, n_u, n = loop.plant.n_outputs, loop.plant.n_inputs, loop.plant.n_states
    counts = {"r": n_y, "y": n_y, "y_star": n_y, "u": n_u, "u_plant": n_u, "p": n_p, "rho": n_p, "d_hat": n_u}
    names = [
        "t",
        *(c for name in LOGGED for c in columns(name, counts[name])),
        *spec.states,
        *(f"{name}_star" for name in spec.states),
    ]
    rows = slice(0, log.size)
    x, sample = log.x[rows], log.sample[rows]
    values = {"r": log.r[rows], "y": x @ loop.plant.C.T, "u": log.u[rows], "u_plant": log.u_plant[rows]}
    for name in ("y_star", "p", "rho", "d_hat", "x_star"):  # held between the samples
        size = n if name == "x_star" else counts[name]
        values[name] = _stacked([signals.get(name) for signals in logged_signals], size)[sample]
    parts = [log.t[rows].reshape(-1, 1), *(values[name] for name in LOGGED), x, values["x_star"]]
    return pd.DataFrame(np.hstack(parts), columns=names)


def _stacked(values: list, count: int) -> np.ndarray:
    """``(len(values), count)``: one row per value (broadcast), NaN where a value is None."""
    out = np.full((len(values), count), np.nan)
    present = [i for i, v in enumerate(values) if v is not None]
    if present:
        stacked = np.array([values[i] for i in present], float).reshape(len(present), -1)
        out[present] = stacked if stacked.shape[1] == count else np.broadcast_to(stacked, (len(present), count))
    return out


def build_velocity_controller(
    spec: SystemSpec,
    lpv,
    scenario: ScenarioSpec | None = None,
    settings: VelocitySettings | None = None,
    log_filter: bool = True,
):
    """The :class:`~inclpv.control.realization.VelocityController` of ``spec`` for the incremental
    synthesis' controller ``lpv``: scheduled on the incremental embedding's psi, M's
    coefficients, the scenario's prefilter, the anti-windup gain and (``settings.rate_terms``)
    the rate terms; ``log_filter``: integrate M alongside for the logged ytilde."""
    import sympy as sp

    from ..control.realization import LTIFilter, VelocityController, integral_filter
    from ..model.nonlinear_plant import vectorize

    settings = VelocitySettings() if settings is None else settings
    psi = tuple(spec.embeddings["incremental"].scheduling.values())
    jacobian = None
    if settings.rate_terms:
        jacobian_fn = vectorize(tuple(sp.Matrix(psi).jacobian(spec.state_symbols)), spec.state_symbols)
        jacobian = lambda x: np.reshape(jacobian_fn(x), np.shape(x)[:-1] + (len(psi), len(spec.states)))  # noqa: E731
    prefilter = None if scenario is None or scenario.prefilter is None else LTIFilter.from_tf(*scenario.prefilter)
    m0, m1 = integral_filter(spec.weights["M"], spec.name)
    return VelocityController(
        lpv=lpv,
        psi=vectorize(psi, spec.state_symbols),
        m0=m0,
        m1=m1,
        anti_windup_gain=settings.anti_windup_gain,
        psi_jacobian=jacobian,
        filter=LTIFilter.diagonal(spec.weights["M"]) if log_filter else None,
        prefilter=prefilter,
    )


#: The logged signals of a run, in column order (each with its channels).
LOGGED = ("r", "y", "y_star", "u", "u_plant", "p", "rho", "d_hat")


def _records(loop: ClosedLoop, spec: SystemSpec, rows, inputs: LoopInputs):
    """The logged frame of a run: per sample time, every channel of every signal, the plant
    states and x* (the column names and channel counts worked out once, not per row)."""
    import pandas as pd

    n_p = loop.controller.lpv.vertices.shape[1]
    counts = {
        "r": loop.plant.n_outputs,
        "y": loop.plant.n_outputs,
        "y_star": loop.plant.n_outputs,
        "u": loop.plant.n_inputs,
        "u_plant": loop.plant.n_inputs,
        "p": n_p,
        "rho": n_p,
        "d_hat": loop.plant.n_inputs,
    }
    states = list(spec.states)
    names = [
        "t",
        *(c for name in LOGGED for c in columns(name, counts[name])),
        *states,
        *(f"{name}_star" for name in states),
    ]
    if not rows:
        return pd.DataFrame(columns=names)
    groups: dict = {}  # the rows of equal (r, d): one batched evaluation each
    for index, (t, t0, _) in enumerate(rows):
        r, d = (np.asarray(v, float) for v in inputs.at(t, t0))
        groups.setdefault((r.tobytes(), d.tobytes()), (r, d, []))[2].append(index)
    samples = np.array([state for _, _, state in rows])
    table = np.empty((len(rows), len(names)))
    table[:, 0] = [t for t, _, _ in rows]
    for r, d, index in groups.values():
        group = samples[index]
        sig = loop.signals(group, r, d)
        blocks = [
            np.broadcast_to(np.nan if sig[name] is None else np.asarray(sig[name], float), (len(index), counts[name]))
            for name in LOGGED
        ]
        blocks += [group[:, loop.slices["x"]], np.broadcast_to(sig["x_star"], (len(index), len(spec.states)))]
        table[index, 1:] = np.concatenate(blocks, axis=1)
    return pd.DataFrame(table, columns=names)


def build_closed_loop(
    spec: SystemSpec,
    kind: str,
    lpv,
    scenario: ScenarioSpec,
    observer_gain=None,
    ideal_observer: bool = False,
    quadrature_nodes: int = 16,
    velocity: VelocitySettings | None = None,
    sampling: Sampling | None = None,
) -> ClosedLoop:
    """The closed loop of ``spec`` with the LPV controller ``lpv`` of ``kind``: scheduled on
    psi_s(x) (standard), or realized through rho(x, x*) with feedforward and observer
    (incremental; ``observer_gain`` L of shape ``(n + n_u, n_y)`` is required unless
    ``ideal_observer``), or the incremental synthesis' controller in velocity form
    scheduled on psi(x) (velocity; no observer, no steady state).

    Parameters
    ----------
    spec : SystemSpec
    kind : {"standard", "incremental", "velocity"}
    lpv : LPVController
        The synthesized controller of that kind's embedding (velocity: the incremental one).
    scenario : ScenarioSpec
        The scenario's disturbance, saturation and (Scorletti) reference prefilter.
    observer_gain : array_like, optional
        The disturbance observer's L (:func:`~inclpv.design.observer.design_observer`).
    ideal_observer : bool
        d_hat = d_i, the observer is not run.
    quadrature_nodes : int
        Gauss-Legendre nodes of rho(x, x*) where it has no closed form.
    velocity : VelocitySettings, optional
        The velocity controller's anti-windup and rate terms (default
        :class:`~inclpv.model.settings.VelocitySettings`).
    sampling : Sampling, optional
        A sampled-data loop: the controller in discrete time (:mod:`inclpv.control.sampled`).

    Returns
    -------
    ClosedLoop
        Simulate it with :func:`simulate`; its controller object is ``loop.controller``.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> plant = inclpv.NonlinearPlant.from_spec(spec)
    >>> model = inclpv.derive_embedding(plant, "incremental")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> L = inclpv.design_observer(model, spec.static_W3(), spec.observer_decay_rate).L
    >>> loop = build_closed_loop(spec, "incremental", lpv, spec.scenarios["disturbed"], L)
    >>> frame, info = simulate(loop)
    >>> d_i = spec.scenarios["disturbed"].disturbance[0]
    >>> info["status"], round(float(frame["y"].iloc[-1]), 6), bool(abs(frame["d_hat"].iloc[-1] - d_i) < 1e-4)
    ('completed', 0.5, True)
    """
    from ..control.realization import LTIFilter, steady_state_generator
    from ..model.embedding import PathScheduling
    from ..model.nonlinear_plant import vectorize

    plant = NonlinearPlant.from_spec(spec)
    if (lpv.n_inputs, lpv.n_outputs) != (plant.n_outputs, plant.n_inputs):
        raise SimulationError(
            f"{spec.name}: the controller has {lpv.n_inputs} inputs and {lpv.n_outputs} outputs, "
            f"the plant {plant.n_outputs} outputs and {plant.n_inputs} inputs"
        )
    M = LTIFilter.diagonal(spec.weights["M"])
    W3 = spec.static_W3()
    psi = tuple(spec.embeddings[designed_kind(kind)].scheduling.values())
    if kind == "standard":
        controller = StandardController(lpv=lpv, psi=vectorize(psi, spec.state_symbols), M=M)
        return ClosedLoop(plant=plant, controller=controller, scenario=scenario, W3=W3, sampling=sampling)
    if kind == VELOCITY:
        return ClosedLoop(
            plant=plant,
            controller=build_velocity_controller(spec, lpv, scenario, velocity),
            scenario=scenario,
            W3=W3,
            sampling=sampling,
        )
    rho = PathScheduling(spec.state_symbols, psi, quadrature_nodes)
    steady = steady_state_generator(spec, plant, scenario.prefilter)
    if observer_gain is None and not ideal_observer:
        raise SimulationError(
            f"{spec.name} {scenario.name}: the incremental controller needs the observer gain L (or an ideal observer)"
        )
    shape = (plant.n_states + plant.n_inputs, plant.n_outputs)
    L = None if observer_gain is None else np.asarray(observer_gain, float).reshape(shape)
    controller = IncrementalController(
        lpv=lpv, rho=rho, M=M, steady=steady, observer=Observer(L=L, ideal=ideal_observer)
    )
    return ClosedLoop(plant=plant, controller=controller, W3=W3, scenario=scenario, sampling=sampling)


def run_scenario(spec: SystemSpec, kind: str, controller, scenario, observer_gain=None, settings=None, sampling=None):
    """One run of a scenario: :func:`build_closed_loop` with the settings' quadrature and
    velocity form (the observer ideal where the scenario says so), then :func:`simulate`.

    Parameters
    ----------
    spec : SystemSpec
        The system.
    kind : str
        ``standard``, ``incremental`` or ``velocity``.
    controller : Controller
        The LPV controller the kind realizes.
    scenario : ScenarioSpec
        The scenario.
    observer_gain : ndarray, optional
        The disturbance observer's gain (the incremental kind's).
    settings : Settings, optional
        Embedding, velocity and simulation settings (default the shipped ones).
    sampling : Sampling, optional
        A sampled-data run.

    Returns
    -------
    tuple of (pandas.DataFrame, dict)
        The run's signals and its record (:func:`simulate`).

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> result = inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
    >>> frame, info = run_scenario(spec, "standard", result.controller, spec.scenarios["undisturbed"])
    >>> info["status"]
    'completed'
    """
    from ..model.settings import Settings

    settings = settings or Settings()
    loop = build_closed_loop(
        spec,
        kind,
        controller,
        scenario,
        observer_gain,
        ideal_observer=scenario.observer == "ideal",
        quadrature_nodes=settings.embedding.quadrature_nodes,
        velocity=settings.velocity,
        sampling=sampling,
    )
    if sampling is None:
        return simulate(loop, settings.simulation, spec)
    loop, unavailable = sampled_loop(loop, settings.simulation.sampled_loop)
    frame, info = simulate(loop, settings.simulation, spec)
    return frame, info | ({"compiled_loop_unavailable": unavailable} if unavailable else {})


#: The choices of ``simulation.sampled_loop`` (:func:`sampled_loop`).
SAMPLED_LOOPS = ("auto", "python", "compiled")


def sampled_loop(loop: ClosedLoop, choice: str = "auto"):
    """The sampled-data loop to run and, where ``auto`` fell back to Python, why.

    Parameters
    ----------
    loop : ClosedLoop
        A sampled-data loop (``build_closed_loop(..., sampling=...)``).
    choice : str
        ``"auto"``: compiled (:func:`inclpv.compile_loop`) where a C compiler is found and the
        export covers the controller, else ``loop`` itself; ``"python"``: ``loop``;
        ``"compiled"``: compiled, or the compiler's error.

    Returns
    -------
    tuple of (ClosedLoop, str or None)
        The loop and the reason the compiled one is not used (None if it is, or if
        ``python`` was asked for).

    Raises
    ------
    ConfigError
        An unknown ``choice``.
    ExportError
        ``compiled`` asked for, and no compiler or no export for this controller.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> loop = inclpv.build_closed_loop(spec, "standard", lpv, spec.scenarios["disturbed"],
    ...                                 sampling=inclpv.Sampling(0.005))
    >>> sampled_loop(loop, "python") == (loop, None)
    True
    """
    from ..control.compiled import compile_loop  # loads ctypes and the compiler's search only here

    if choice not in SAMPLED_LOOPS:
        raise ConfigError(f"simulation.sampled_loop: {choice!r} is not one of {SAMPLED_LOOPS}")
    if choice == "python":
        return loop, None
    try:
        return compile_loop(loop), None
    except ExportError as err:
        if choice == "compiled":
            raise
        return loop, str(err)
