"""Closed-loop simulation of a nonlinear plant with the standard or the incremental
controller (paper Section V), integrated with a stiff-capable scipy solver.

The loop: plant ``dx = f(x) + B sat(u + W3 d_i)``; the filter M of the generalized plant
and the controller state (both part of the implemented controller); for the incremental
controller also the disturbance observer (with the input saturation in its model,
design.md section 8) and the steady-state generator. The horizon is integrated segment by
segment between reference steps, so no step falls inside a solver step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .config import ScenarioSpec, SimulationSettings, SystemSpec
from .errors import InclpvError
from .realization import IncrementalController, StandardController, SteadyState
from .systems import NonlinearPlant

__all__ = ["SimulationError", "SimulationSettings", "Observer", "ClosedLoop", "simulate"]


class SimulationError(InclpvError, RuntimeError):
    """The integrator failed."""


def state_layout(sizes: dict[str, int]) -> tuple[dict[str, slice], int]:
    """Consecutive slices of a stacked state vector, one per named block, and its size."""
    slices, start = {}, 0
    for name, size in sizes.items():
        slices[name] = slice(start, start + size)
        start += size
    return slices, start


@dataclass(frozen=True)
class Observer:
    """The disturbance observer of Theorem 5 in the loop: ``L`` for col(x, d)."""

    L: np.ndarray
    ideal: bool = False  # True: d_hat = d_i (ideal knowledge), the observer is not run


@dataclass
class ClosedLoop:
    """The closed loop of one system, controller kind and scenario; :meth:`rhs` is the
    vector field, :meth:`signals` the logged signals at a state."""

    plant: NonlinearPlant
    controller: StandardController | IncrementalController
    scenario: ScenarioSpec
    W3: float
    observer: Observer | None = None
    steady: SteadyState | None = None

    def __post_init__(self):
        n = self.plant.n_states
        sizes = {"x": n, "m": self.controller.M.n, "k": self.controller.lpv.Ak0.shape[0]}
        if self.incremental:
            sizes["o"] = 0 if self.observer.ideal else n + 1
            sizes["s"] = self.steady.n
        self.slices, self.size = state_layout(sizes)

    @property
    def incremental(self) -> bool:
        return isinstance(self.controller, IncrementalController)

    def saturate(self, v):
        limit = self.scenario.saturation
        return v if limit is None else float(np.clip(v, -limit, limit))

    def initial_state(self, r0: float) -> np.ndarray:
        z = np.zeros(self.size)
        if self.incremental:
            z[self.slices["s"]] = self.steady.initial(r0, z[self.slices["x"]])
        return z

    def _evaluate(self, z, r, log: bool = False):
        s = self.slices
        x, xm, xk = z[s["x"]], z[s["m"]], z[s["k"]]
        y = float(self.plant.output(x))
        d_i = self.scenario.disturbance
        if self.incremental:
            x_star, ubar, dzs = self.steady.evaluate(z[s["s"]], r)
            xo = z[s["o"]]
            d_hat = d_i if self.observer.ideal else float(xo[-1])
            y_star = float(self.plant.output(x_star))
            e = y_star - y  # e - e*: the incremental controller acts on the increment
            du = self.controller.M.output(xm, e)
            rho = self.controller.rho(x, x_star)
            u, dxk = self.controller.output_and_derivative(xk, du, rho, ubar - self.W3 * d_hat)
            p = self.controller.rho._psi_fn(x) if log else None  # logged only
        else:
            x_star, y_star, d_hat, rho, dzs = np.full_like(x, np.nan), np.nan, np.nan, np.array([np.nan]), None
            e = r - y
            du = self.controller.M.output(xm, e)
            u, dxk = self.controller.output_and_derivative(xk, du, x)
            p = self.controller.scheduling(x)
        u_plant = self.saturate(u + self.W3 * d_i)
        derivative = np.empty(self.size)
        derivative[s["x"]] = self.plant.f(x, u_plant)
        derivative[s["m"]] = self.controller.M.derivative(xm, e)
        derivative[s["k"]] = dxk
        if self.incremental:
            if not self.observer.ideal:
                x_hat, innovation = xo[:-1], y - float(self.plant.output(xo[:-1]))
                model_input = self.saturate(u + self.W3 * d_hat)  # saturation in the observer's model
                derivative[s["o"]] = np.concatenate([self.plant.f(x_hat, model_input), [0.0]]) \
                    + self.observer.L[:, 0] * innovation
            derivative[s["s"]] = dzs
        signals = {"r": r, "y": y, "y_star": y_star, "u": u, "u_plant": u_plant, "p": p, "rho": rho,
                   "d_hat": d_hat, "x_star": x_star}
        return derivative, signals

    def rhs(self, t, z, r):
        return self._evaluate(z, r)[0]

    def signals(self, z, r) -> dict:
        return self._evaluate(z, r, log=True)[1]


def simulate(loop: ClosedLoop, settings: SimulationSettings, spec: SystemSpec):
    """Integrate the closed loop over the scenario's horizon; returns a DataFrame of the
    logged signals at ``output_rate`` and a record (solver, evaluations, wall time)."""
    import pandas as pd

    scenario = loop.scenario
    steps = list(scenario.reference) + [(scenario.horizon, scenario.reference[-1][1])]
    z = loop.initial_state(steps[0][1])
    dt = 1.0 / settings.output_rate
    rows, nfev, started = [], 0, time.perf_counter()
    for (t0, r), (t1, _) in zip(steps[:-1], steps[1:]):
        grid = np.arange(np.ceil(t0 / dt - 1e-9), np.floor(t1 / dt + 1e-9) + 1) * dt
        grid = grid[(grid >= t0) & (grid < t1)]
        sol = solve_ivp(loop.rhs, (t0, t1), z, method=settings.method, t_eval=np.append(grid, t1), args=(r,),
                        rtol=settings.rtol, atol=settings.atol)
        if not sol.success:
            raise SimulationError(f"{spec.name} {scenario.name}: the integrator failed: {sol.message}")
        nfev += sol.nfev
        keep = len(sol.t) if np.isclose(t1, scenario.horizon) else len(sol.t) - 1
        rows += [(t, r, state) for t, state in zip(sol.t[:keep], sol.y.T[:keep])]
        z = sol.y[:, -1]
    wall = time.perf_counter() - started
    states = spec.states
    records = []
    for t, r, state in rows:
        sig = loop.signals(state, r)
        record = {"t": t, "r": r, "y": sig["y"], "y_star": sig["y_star"], "u": sig["u"], "u_plant": sig["u_plant"],
                  "p": float(np.atleast_1d(sig["p"])[0]), "rho": float(np.atleast_1d(sig["rho"])[0]),
                  "d_hat": sig["d_hat"]}
        record |= {name: state[loop.slices["x"]][i] for i, name in enumerate(states)}
        record |= {f"{name}_star": sig["x_star"][i] for i, name in enumerate(states)}
        records.append(record)
    frame = pd.DataFrame(records)
    info = {"method": settings.method, "rtol": settings.rtol, "atol": settings.atol, "nfev": int(nfev),
            "wall_seconds": wall, "simulated_seconds": scenario.horizon,
            "simulated_seconds_per_second": scenario.horizon / wall if wall > 0 else None}
    return frame, info


def build_closed_loop(spec: SystemSpec, kind: str, lpv, scenario: ScenarioSpec, observer_gain=None,
                      ideal_observer: bool = False, quadrature_nodes: int = 16) -> ClosedLoop:
    """The closed loop of ``spec`` with the LPV controller ``lpv`` of ``kind``: scheduled on
    psi_s(x) (standard), or realized through rho(x, x*) with feedforward and observer
    (incremental)."""
    from .embedding import PathScheduling
    from .realization import LTIFilter, steady_state_generator
    from .systems import vectorize

    plant = NonlinearPlant.from_spec(spec)
    M = LTIFilter.from_tf(*spec.weights["M"])
    num, den = spec.weights["W3"]
    W3 = num[-1] / den[-1]
    psi = tuple(spec.embeddings[kind].scheduling.values())
    if kind == "standard":
        controller = StandardController(lpv=lpv, psi=vectorize(psi, spec.state_symbols), M=M)
        return ClosedLoop(plant=plant, controller=controller, scenario=scenario, W3=W3)
    rho = PathScheduling(spec.state_symbols, psi, quadrature_nodes)
    controller = IncrementalController(lpv=lpv, rho=rho, M=M)
    steady = steady_state_generator(spec, plant, scenario.prefilter)
    observer = Observer(L=np.asarray(observer_gain, float).reshape(-1, 1) if observer_gain is not None
                        else np.zeros((plant.n_states + 1, 1)), ideal=ideal_observer)
    return ClosedLoop(plant=plant, controller=controller, scenario=scenario, W3=W3, observer=observer, steady=steady)
