"""The realized controllers on a computer: measurements sampled every Ts (quantized, with
noise), the controller stepping once per sample, its output held until the next (a
zero-order hold), optionally one sample late (computation delay).

Each continuous controller of :mod:`inclpv.control.realization` has a discrete counterpart that keeps
its structure:

* the LPV controller K and the filter M by the discretization of
  :mod:`inclpv.design.discretization` (exact zero-order hold, Tustin or forward Euler; the
  scheduling read at the sample and held over it: Tóth, Heuberger and Van den Hof 2010),
  or K as designed at the sampling time (:func:`~inclpv.design.discrete_synthesis.synthesize_discrete`);
* the incremental controller scheduled on ρ(x̃, x*) at the sample, its feedforward
  ``ubar* - W3 d_hat`` and its disturbance observer (Theorem 9), whose nonlinear model is
  integrated over the sample with the applied input held (forward Euler, Heun's explicit
  trapezoid, or ``substeps`` classical Runge-Kutta steps for ``exact``), as is the
  steady-state generator's prefilter and inverse;
* the velocity form as its discrete difference form: ``(zeta, eta)`` is linear in the held
  error, so each sample adds the discretized increment to eta (the integral action), and
  the back-calculation anti-windup feeds ``sat(v) - v`` of the previous sample.

The controllers see the *measured* state x̃ (the plant state at the sample, plus noise,
rounded to the resolution of each measured signal): for their scheduling and, through
``y = C x̃``, their error.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..design.controller import DiscreteLPVController
from ..design.discretization import METHODS, check_sampling_time, designed_in_discrete_time, discrete_matrices
from ..errors import ConfigError
from .realization import IncrementalController, LTIFilter, StandardController, VelocityController

__all__ = ["Sampling", "SampledStandard", "SampledIncremental", "SampledVelocity", "sampled_controller"]


@dataclass(frozen=True)
class Sampling:
    """How a controller runs on a computer.

    Parameters
    ----------
    Ts : float
        The sampling time, s.
    method : {"exact", "tustin", "euler"}
        The discretization (:mod:`inclpv.design.discretization`).
    delay : int
        Samples of computation delay: 0 (u computed at the sample is applied at once) or 1
        (applied at the next sample).
    resolution : tuple of float, optional
        Per plant state, the step its measurement is rounded to (an encoder of N counts per
        revolution measures an angle to 2π/N); 0 or None: not quantized.
    noise : tuple of float, optional
        Per plant state, the standard deviation of white measurement noise (seeded).
    seed : int
        Of the noise.
    substeps : int
        Runge-Kutta steps per sample of the observer and the steady-state generator (``exact``).
        One step is accurate to the fifth order in Ts times their fastest rate.
    intersample : int
        Plant states logged between two samples, evenly spaced (the controller's signals held
        there); 0: the run is logged at the samples only.

    Examples
    --------
    >>> s = Sampling(0.005, resolution=(2 * np.pi / 2000, 0.0))
    >>> s.measure(np.array([0.1, 1.234]), np.random.default_rng(0)).round(6).tolist()
    [0.100531, 1.234]
    """

    Ts: float
    method: str = "exact"
    delay: int = 0
    resolution: tuple | None = None
    noise: tuple | None = None
    seed: int = 0
    substeps: int = 1
    intersample: int = 0

    @classmethod
    def from_spec(cls, spec) -> Sampling:
        """The sampling of a system file (:class:`~inclpv.model.specs.SamplingSpec`)."""
        return cls(
            Ts=spec.Ts,
            method=spec.method,
            delay=spec.delay,
            resolution=spec.resolution or None,
            noise=spec.noise if any(spec.noise) else None,
            seed=spec.seed,
            intersample=spec.intersample,
        )

    def __post_init__(self):
        check_sampling_time(self.Ts)
        if self.method not in METHODS:
            raise ConfigError(f"unknown discretization method {self.method!r}; expected one of {list(METHODS)}")
        if self.delay not in (0, 1):
            raise ConfigError(f"the computation delay is 0 or 1 sample, not {self.delay!r}")
        if int(self.substeps) < 1:
            raise ConfigError(f"substeps must be at least 1, not {self.substeps!r}")
        if int(self.intersample) < 0:
            raise ConfigError(f"intersample is a number of logged points, not {self.intersample!r}")

    def check(self, n_states: int, system: str = "") -> None:
        """The resolution and noise have one entry per plant state."""
        for name in ("resolution", "noise"):
            value = getattr(self, name)
            if value is not None and len(value) != n_states:
                raise ConfigError(f"{system}: sampling {name} needs one entry per state ({n_states}), got {len(value)}")

    def measure(self, x: np.ndarray, rng) -> np.ndarray:
        """The measured state: ``x`` plus noise, rounded to the resolution."""
        x = np.asarray(x, float)
        if self.noise is not None:
            x = x + self._noise * rng.standard_normal(x.shape)
        if self.resolution is not None:
            quantized, step, divisor = self._quantization
            x = np.where(quantized, np.round(x / divisor) * step, x)
        return x

    @cached_property
    def _noise(self) -> np.ndarray:
        return np.asarray(self.noise, float)

    @cached_property
    def _quantization(self) -> tuple:
        """Which states are rounded, their steps, and the divisor (1 where not rounded)."""
        step = np.asarray(self.resolution, float)
        return step > 0, step, np.where(step > 0, step, 1.0)


def _discrete(lpv, sampling: Sampling):
    """The LPV controller at the sample (:meth:`~inclpv.design.controller.Controller.discretize`):
    a continuous one discretized by the sampling's method, a design at a sampling time as it
    is, if that is the sampling's."""
    return lpv.discretize(sampling.Ts, sampling.method)


def _filter(F: LTIFilter, Ts: float, method: str) -> LTIFilter:
    """An LTI filter discretized (a discrete LTIFilter: ``z+ = A z + B e``, ``out = C z + D e``)."""
    return LTIFilter(*discrete_matrices(F.A, F.B, F.C, F.D, Ts, method))


def _explicit(derivative, z, Ts: float, method: str, substeps: int):
    """``z`` advanced over one sample of ``dz/dt = derivative(z)`` (inputs held): forward
    Euler, Heun's explicit trapezoid (``tustin``), or ``substeps`` RK4 steps (``exact``)."""
    if z.size == 0:
        return z
    if method == "euler":
        return z + Ts * derivative(z)
    if method == "tustin":
        k1 = derivative(z)
        return z + 0.5 * Ts * (k1 + derivative(z + Ts * k1))
    h = Ts / substeps
    for _ in range(substeps):
        k1 = derivative(z)
        k2 = derivative(z + 0.5 * h * k1)
        k3 = derivative(z + 0.5 * h * k2)
        k4 = derivative(z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z


def _layout(sizes: dict) -> dict:
    out, start = {}, 0
    for name, n in sizes.items():
        out[name] = slice(start, start + n)
        start += n
    return out


@dataclass
class _FilterAndLPV:
    """A sampled controller with the filter M before the LPV controller K, both discretized."""

    continuous: object
    sampling: Sampling
    K: DiscreteLPVController = field(init=False)
    M: LTIFilter = field(init=False)

    def __post_init__(self):
        s = self.sampling
        self.K = _discrete(self.continuous.lpv, s)
        self.M = _filter(self.continuous.M, s.Ts, s.method)
        self.slices = None


@dataclass
class SampledStandard(_FilterAndLPV):
    """The standard controller at a sample: ``p = psi_s(x̃)``, ``e = r - y``, M and K
    discretized. State blocks ``m``, ``k``."""

    continuous: StandardController

    def __post_init__(self):
        super().__post_init__()
        self.slices = _layout({"m": self.M.n, "k": self.K.n_states})

    @property
    def size(self) -> int:
        return self.M.n + self.K.n_states

    def initial(self, plant, r0, x0) -> np.ndarray:
        return np.zeros(self.size)

    def output(self, plant, W3, saturate, z, x, y, r, d):
        """``(u, work)``: this sample's command and what :meth:`update` needs."""
        m, k = z[self.slices["m"]], z[self.slices["k"]]
        e = r - y
        du, p = self.M.C @ m + self.M.D @ e, self.continuous.psi(x)
        Ad, Bd, Cd, Dd = self.K.matrices(p)
        u = Cd @ k + Dd @ du
        return u, {"e": e, "du": du, "matrices": (Ad, Bd), "signals": {"p": p, "rho": None}}

    def update(self, plant, W3, saturate, z, work, u_applied, y, d) -> np.ndarray:
        m, k = z[self.slices["m"]], z[self.slices["k"]]
        Ad, Bd = work["matrices"]
        return np.concatenate([self.M.A @ m + self.M.B @ work["e"], Ad @ k + Bd @ work["du"]])


@dataclass
class SampledIncremental(_FilterAndLPV):
    """The incremental controller at a sample (Theorem 7 in discrete time): ``x*`` from the
    generator, ``rho(x̃, x*)``, ``Duk = M (y* - y)``, ``u = ubar* - W3 d_hat + Cd Dxk + Dd Duk``;
    the observer integrated over the sample with the applied input held. State blocks
    ``m``, ``k``, ``o``, ``s``."""

    continuous: IncrementalController

    def _slices(self, plant) -> dict:
        if self.slices is None:
            c = self.continuous
            self.slices = _layout(
                {
                    "m": self.M.n,
                    "k": self.K.n_states,
                    "o": plant.n_states + plant.n_inputs if c.estimates else 0,
                    "s": c.steady.n,
                }
            )
        return self.slices

    def initial(self, plant, r0, x0) -> np.ndarray:
        s = self._slices(plant)
        z = np.zeros(s["s"].stop)
        z[s["s"]] = self.continuous.steady.initial(r0, x0)
        return z

    def output(self, plant, W3, saturate, z, x, y, r, d):
        c, s, n = self.continuous, self._slices(plant), plant.n_states
        m, k, o, zs = (z[s[b]] for b in ("m", "k", "o", "s"))
        x_star, ubar, _ = c.steady.evaluate(zs, r)
        d_hat = o[n:] if c.estimates else (np.asarray(d, float) if c.observer is not None else np.zeros(plant.n_inputs))
        y_star = plant.output(x_star)
        e = y_star - y
        if c.steady.mode == "fixed":
            e = e + (r - c.steady.reference)
        du = self.M.C @ m + self.M.D @ e
        rho = c.rho(x, x_star)
        Ad, Bd, Cd, Dd = self.K.matrices(rho)
        u = ubar - W3 * d_hat + Cd @ k + Dd @ du
        return u, {
            "e": e,
            "du": du,
            "matrices": (Ad, Bd),
            "r": r,
            "signals": {"p": c.rho.psi_values(x), "rho": rho, "x_star": x_star, "y_star": y_star, "d_hat": d_hat},
        }

    def update(self, plant, W3, saturate, z, work, u_applied, y, d) -> np.ndarray:
        c, s, sampling, n = self.continuous, self._slices(plant), self.sampling, plant.n_states
        m, k, o, zs = (z[s[b]] for b in ("m", "k", "o", "s"))
        Ad, Bd = work["matrices"]
        parts = [self.M.A @ m + self.M.B @ work["e"], Ad @ k + Bd @ work["du"]]
        if c.estimates:
            L = c.observer.L

            def observer(state):  # the plant model with the applied input held, corrected by y
                f = plant.f(state[:n], saturate(u_applied + W3 * state[n:]))
                return np.concatenate([f, np.zeros(plant.n_inputs)]) + L @ (y - plant.output(state[:n]))

            parts.append(_explicit(observer, o, sampling.Ts, sampling.method, sampling.substeps))
        parts.append(
            _explicit(
                lambda state: c.steady.evaluate(state, work["r"])[2],
                zs,
                sampling.Ts,
                sampling.method,
                sampling.substeps,
            )
        )
        return np.concatenate(parts)


@dataclass
class SampledVelocity:
    """The velocity form in discrete (difference) time: with ``e = r - y`` and ``p = psi(x̃)``
    held over a sample, ``(zeta, eta)`` follows the linear system of
    :class:`~inclpv.control.realization.VelocityController` with inputs ``(e, sat(v) - v)``,
    discretized; ``u = eta + Dk m0 e``. The anti-windup input is the previous sample's
    ``sat(v) - v``, ``v = u + W3 d_i`` (the actuator's command, assumed measured). State blocks
    ``k`` (zeta), ``v`` (eta), ``a`` (the anti-windup input), ``s`` (a prefilter)."""

    continuous: VelocityController
    sampling: Sampling
    F: LTIFilter | None = field(init=False)

    def __post_init__(self):
        if designed_in_discrete_time(self.continuous.lpv):
            raise ConfigError(
                "the velocity form is built from a continuous controller (its derivative "
                "filter and integral act in continuous time); a controller designed in "
                "discrete time runs in the standard or the incremental form"
            )
        if self.continuous.psi_jacobian is not None:
            raise ConfigError(
                "the velocity form's rate terms (velocity.rate_terms) need dp/dt, which a "
                "sampled controller does not have; switch them off for a sampled run"
            )
        F = self.continuous.prefilter
        self.F = None if F is None else _filter(F, self.sampling.Ts, self.sampling.method)
        self.slices = None

    def _slices(self, plant) -> dict:
        if self.slices is None:
            self.slices = _layout(
                {
                    "k": self.continuous.lpv.n_states,
                    "v": plant.n_inputs,
                    "a": plant.n_inputs,
                    "s": self.F.n if self.F is not None else 0,
                }
            )
        return self.slices

    def initial(self, plant, r0, x0) -> np.ndarray:
        s = self._slices(plant)
        z = np.zeros(s["s"].stop)
        z[s["s"]] = self.continuous.initial(r0, x0).get("s", np.zeros(0))
        return z

    def _system(self, p, n_u: int):
        """The continuous ``(zeta, eta)`` system with inputs ``(e, sat(v) - v)`` at ``p``."""
        c = self.continuous
        Ak, Bk, Ck, Dk = c.lpv.matrices(p)
        n_k = Ak.shape[0]
        A = np.block([[Ak, np.zeros((n_k, n_u))], [Ck, np.zeros((n_u, n_u))]])
        B = np.block(
            [
                [Ak @ Bk * c.m0 + Bk * c.m1, np.zeros((n_k, n_u))],
                [Ck @ Bk * c.m0 + Dk * c.m1, c.anti_windup_gain * np.eye(n_u)],
            ]
        )
        C = np.hstack([np.zeros((n_u, n_k)), np.eye(n_u)])
        D = np.hstack([Dk * c.m0, np.zeros((n_u, n_u))])
        return A, B, C, D

    def output(self, plant, W3, saturate, z, x, y, r, d):
        s, n_u = self._slices(plant), plant.n_inputs
        r_f = r if self.F is None else self.F.C @ z[s["s"]] + self.F.D @ r
        e = r_f - y
        p = self.continuous.psi(x)
        Ad, Bd, Cd, Dd = discrete_matrices(*self._system(p, n_u), self.sampling.Ts, self.sampling.method)
        inputs = np.concatenate([e, z[s["a"]]])
        state = np.concatenate([z[s["k"]], z[s["v"]]])
        u = Cd @ state + Dd @ inputs
        return u, {"inputs": inputs, "state": state, "matrices": (Ad, Bd), "r": r, "signals": {"p": p, "rho": None}}

    def update(self, plant, W3, saturate, z, work, u_applied, y, d) -> np.ndarray:
        s = self._slices(plant)
        Ad, Bd = work["matrices"]
        state = Ad @ work["state"] + Bd @ work["inputs"]
        v = u_applied + W3 * np.asarray(d, float)
        parts = [state, saturate(v) - v]
        if self.F is not None:
            parts.append(self.F.A @ z[s["s"]] + self.F.B @ work["r"])
        return np.concatenate(parts)


def sampled_controller(controller, sampling: Sampling):
    """The discrete counterpart of a realized controller (:mod:`inclpv.control.realization`).

    Raises
    ------
    ConfigError
        A controller kind without a discrete form.
    """
    kinds = {
        StandardController: SampledStandard,
        IncrementalController: SampledIncremental,
        VelocityController: SampledVelocity,
    }
    if type(controller) not in kinds:
        raise ConfigError(
            f"no sampled form of a {type(controller).__name__}; expected one of {[k.__name__ for k in kinds]}"
        )
    return kinds[type(controller)](controller, sampling)
