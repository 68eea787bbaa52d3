"""Realization of the LPV controllers as controllers of the nonlinear plant (paper
Section IV-E, Theorem 4, Corollary 1) and the steady-state trajectory generator
(Section IV-G).

* :class:`IncrementalController`: ``dDxk = Ak Dxk + Bk Duk``, ``u = u* + Ck Dxk + Dk Duk``
  with the matrices integrated along the straight path from x* to x. For an affine
  controller this is the controller at ``rho(x, x*)`` (Corollary 1);
  :meth:`IncrementalController.path_integral` computes the general integral of eq.
  (incrMat) by Gauss-Legendre quadrature.
* :class:`StandardController`: the LPV controller scheduled on ``p_s = psi_s(x)``.
* :class:`SteadyState`: x*(t) and the steady-state plant input ``ubar* = u* + W3 d*`` from
  the plant's own expressions (sympy): piecewise-constant equilibria, or, with a reference
  prefilter F(s), the inversion of a relative-degree-one output.

Both controllers include the filter M of the generalized plant (design.md section 2): the
implemented controller is K(p) M(s) acting on the tracking error; the incremental one acts
on its increment ``e - e* = y* - y``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .config import SystemSpec
from .embedding import PathScheduling
from .errors import InclpvError
from .plant import balanced_realization
from .controller import LPVController
from .systems import NonlinearPlant, vectorize

__all__ = ["RealizationError", "LTIFilter", "Observer", "StandardController", "IncrementalController", "SteadyState",
           "steady_state_generator"]


class RealizationError(InclpvError, ValueError):
    """A controller cannot be realized, or the plant cannot be inverted for a steady state."""


@dataclass(frozen=True)
class LTIFilter:
    """``dz = A z + B e``, ``out = C z + D e`` with vector ``e`` and ``out`` (a diagonal
    weight: one SISO filter per channel, :meth:`diagonal`)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @classmethod
    def from_tf(cls, num, den) -> "LTIFilter":
        """One SISO filter ``num/den`` (balanced realization)."""
        return cls(*balanced_realization(num, den))

    @classmethod
    def diagonal(cls, tfs) -> "LTIFilter":
        """``diag(num_k/den_k)``: one balanced SISO filter per channel, block diagonal.

        Examples
        --------
        >>> import numpy as np
        >>> M = LTIFilter.diagonal([((1.0, 2.0), (1.0, 0.0)), ((3.0,), (1.0,))])  # (s + 2)/s and 3
        >>> M.n, M.D.tolist()
        (1, [[1.0, 0.0], [0.0, 3.0]])
        """
        from scipy.linalg import block_diag

        parts = [balanced_realization(num, den) for num, den in tfs]
        return cls(*(block_diag(*(part[i] for part in parts)) for i in range(4)))

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def derivative(self, z, e):
        return self.A @ z + self.B @ e

    def output(self, z, e):
        return self.C @ z + self.D @ e

    def dc_gain(self) -> np.ndarray:
        return self.D - self.C @ np.linalg.solve(self.A, self.B) if self.n else self.D


@dataclass(frozen=True)
class Observer:
    """The disturbance observer of Theorem 5 in the loop: ``L`` for col(x, d), shape
    ``(n + n_u, n_y)``; ``ideal``: d_hat = d_i (ideal knowledge), the observer is not run."""

    L: np.ndarray | None
    ideal: bool = False


# A realized controller is an object the closed loop does not look into: ``blocks(plant)``
# names its state blocks and their sizes, ``initial(r0, x0)`` their values at t = 0 where not
# zero, and ``evaluate(...)`` gives its output u, the derivative of each block and the
# logged signals. A new kind of controller is a new class with these three methods.


@dataclass(frozen=True)
class StandardController:
    """The standard LPV controller (primal embedding), scheduled on ``p = psi_s(x)``,
    fed ``ytilde = M (r - y)``; no feedforward, no observer. State blocks: ``m`` (the
    filter M), ``k`` (the LPV controller)."""

    lpv: LPVController
    psi: object  # callable: states (..., n) -> (..., n_p)
    M: LTIFilter

    def scheduling(self, x) -> np.ndarray:
        return self.psi(x)

    def output_and_derivative(self, xk, ytilde, x):
        """``u`` (n_u) and ``dxk/dt`` for the measured ``ytilde`` (n_y) at plant state x."""
        Ak, Bk, Ck, Dk = self.lpv.matrices(self.scheduling(x))
        return Ck @ xk + Dk @ ytilde, Ak @ xk + Bk @ ytilde

    def blocks(self, plant) -> dict[str, int]:
        return {"m": self.M.n, "k": self.lpv.n_states}

    def initial(self, r0, x0) -> dict:
        return {}

    def evaluate(self, plant, W3, saturate, x, y, r, d, z: dict, log: bool = False):
        """``(u, derivatives by block, signals)`` at plant state x, output y, reference r."""
        xm, xk = z["m"], z["k"]
        e = r - y
        du = self.M.output(xm, e)
        u, dxk = self.output_and_derivative(xk, du, x)
        signals = {"du": du, "p": self.scheduling(x), "rho": None, "x_star": np.full_like(x, np.nan),
                   "y_star": np.full_like(y, np.nan), "d_hat": np.full(plant.n_inputs, np.nan)}
        return u, {"m": self.M.derivative(xm, e), "k": dxk}, signals


@dataclass(frozen=True)
class IncrementalController:
    """The incremental controller of Theorem 4 for an affine LPV controller (Corollary 1):
    ``(Ak, Bk, Ck, Dk)`` at ``rho(x, x*)``; input ``Duk = M (y* - y)``, output
    ``u = u* + Ck Dxk + Dk Duk`` with the feedforward ``u* = ubar* - W3 d_hat``.

    ``steady`` gives chi* (a generator following r, or a fixed chi*), ``observer`` the
    disturbance estimate (None: d_hat = 0). State blocks: ``m``, ``k``, ``o`` (the observer's
    col(x_hat, d_hat), if it is run), ``s`` (the generator's)."""

    lpv: LPVController
    rho: PathScheduling
    M: LTIFilter
    steady: "SteadyState | None" = None
    observer: Observer | None = None

    def matrices(self, x, x_star):
        """Corollary 1: the controller matrices at ``rho(x, x*)``."""
        return self.lpv.matrices(self.rho(x, x_star))

    def path_integral(self, x, x_star, nodes: int = 16):
        """Eq. (incrMat) directly: ``int_0^1 K(psi(x* + l (x - x*))) dl`` by Gauss-Legendre
        quadrature of the controller matrices (valid for any scheduling dependence)."""
        lam, w = np.polynomial.legendre.leggauss(nodes)
        lam, w = (lam + 1) / 2, w / 2
        x, x_star = np.asarray(x, float), np.asarray(x_star, float)
        p = self.rho.psi_values(x_star + lam[:, None] * (x - x_star))  # (nodes, n_p)
        return tuple(np.tensordot(w, m, axes=(0, 0)) for m in self.lpv.matrices(p))

    def output_and_derivative(self, dxk, du, rho, u_star):
        """``u`` (n_u) and ``dDxk/dt`` at the path-integrated scheduling ``rho = rho(x, x*)``."""
        Ak, Bk, Ck, Dk = self.lpv.matrices(rho)
        return u_star + Ck @ dxk + Dk @ du, Ak @ dxk + Bk @ du

    @property
    def estimates(self) -> bool:
        """Whether the observer is integrated (given, and not ideal)."""
        return self.observer is not None and not self.observer.ideal

    def blocks(self, plant) -> dict[str, int]:
        return {"m": self.M.n, "k": self.lpv.n_states, "o": plant.n_states + plant.n_inputs if self.estimates else 0,
                "s": self.steady.n}

    def initial(self, r0, x0) -> dict:
        return {"s": self.steady.initial(r0, x0)}

    def evaluate(self, plant, W3, saturate, x, y, r, d, z: dict, log: bool = False):
        """``(u, derivatives by block, signals)`` at plant state x, output y, reference r and
        input disturbance d (used only by an ideal observer); ``saturate`` is the plant
        input's saturation, which the observer's model contains (design.md section 8)."""
        n = plant.n_states
        xm, xk, xo = z["m"], z["k"], z["o"]
        x_star, ubar, dzs = self.steady.evaluate(z["s"], r)
        d_hat = xo[n:] if self.estimates else (d if self.observer is not None else np.zeros_like(d))
        y_star = plant.output(x_star)
        e = y_star - y  # e - e*: the incremental controller acts on the increment
        if self.steady.mode == "fixed":  # e* = r* - y* of a fixed chi*, not of the current r
            e = e + (r - self.steady.reference)
        du = self.M.output(xm, e)
        rho = self.rho(x, x_star)
        u, dxk = self.output_and_derivative(xk, du, rho, ubar - W3 * d_hat)
        derivatives = {"m": self.M.derivative(xm, e), "k": dxk, "s": dzs}
        if self.estimates:
            x_hat, innovation = xo[:n], y - plant.output(xo[:n])
            model_input = saturate(u + W3 * d_hat)  # saturation in the observer's model
            derivatives["o"] = np.concatenate([plant.f(x_hat, model_input), np.zeros(len(d_hat))]) \
                + self.observer.L @ innovation
        signals = {"du": du, "p": self.rho.psi_values(x) if log else None, "rho": rho, "x_star": x_star,
                   "y_star": y_star, "d_hat": d_hat}
        return u, derivatives, signals


# --------------------------------------------------------------------------- steady state


@dataclass(frozen=True)
class SteadyState:
    """Steady-state trajectory (x*, ubar*) for a reference, with ``ubar* = u* + W3 d*``.

    ``equilibrium``: for piecewise-constant references, the equilibrium with output r
    (``n = 0``: the generator has no states). ``prefiltered`` (one input, one output):
    y* = F(s) r and the plant inverted along it; the generator then has states (F's state
    and the non-output plant states).
    """

    mode: str
    n: int
    equilibrium: object = None  # callable: levels r (n_y) -> (x*, ubar*)
    method: str = "closed_form"  # of the equilibria: closed_form (sympy) or newton
    reference: np.ndarray | None = None  # mode "fixed": the r* of chi*
    prefilter: LTIFilter | None = None
    output_index: int = 0
    output_gain: float = 1.0
    drift: object = None
    B: np.ndarray | None = None

    @classmethod
    def fixed(cls, x_star, u_star, r_star) -> "SteadyState":
        """A fixed steady state chi* = (x*, u*) with output r* (Theorem 7's setting: the
        controller realized about one chi*, whatever the reference does)."""
        x_star, u_star = np.asarray(x_star, float), np.asarray(u_star, float)
        return cls(mode="fixed", n=0, equilibrium=lambda r: (x_star, u_star),
                   reference=np.atleast_1d(np.asarray(r_star, float)))

    def initial(self, r0, x0: np.ndarray) -> np.ndarray:
        """Generator state at t = 0 for a plant at rest in x0 with reference r0."""
        if self.mode in ("equilibrium", "fixed"):
            return np.zeros(0)
        F = self.prefilter
        z_f = np.zeros(F.n)
        if F.n:  # start the filter at rest at the output of x0
            z_f = -np.linalg.solve(F.A, F.B[:, 0]) * (self.output_gain * x0[self.output_index] / F.dc_gain()[0, 0])
        return np.concatenate([z_f, np.delete(x0, self.output_index)])

    def evaluate(self, z, r):
        """``(x*, ubar*, dz/dt)`` at generator state z and reference levels r (n_y)."""
        if self.mode in ("equilibrium", "fixed"):
            x_star, ubar = self.equilibrium(r)
            return x_star, ubar, np.zeros(0)
        F, j = self.prefilter, self.output_index
        zf, others = z[:F.n], z[F.n:]
        r = np.atleast_1d(r)
        y_star = (F.C @ zf + F.D @ r)[0]
        dzf = F.derivative(zf, r)
        dy_star = (F.C @ dzf)[0]  # F strictly proper: dy*/dt = C dz_F
        x_star = np.insert(others, j, y_star / self.output_gain)
        f = self.drift(x_star)
        ubar = (dy_star / self.output_gain - f[j]) / self.B[j]
        dx = f + self.B * ubar
        return x_star, np.array([ubar]), np.concatenate([dzf, np.delete(dx, j)])


def _output_states(plant: NonlinearPlant) -> list[tuple[int, float]] | None:
    """``(j_k, c_k)`` with ``y_k = c_k x_{j_k}`` for every output (distinct states), or
    None where an output is not a multiple of one state."""
    pairs = []
    for row in plant.C:
        nonzero = np.flatnonzero(row)
        if len(nonzero) != 1:
            return None
        pairs.append((int(nonzero[0]), float(row[nonzero[0]])))
    return pairs if len({j for j, _ in pairs}) == len(pairs) else None


def _symbolic_equilibrium(spec: SystemSpec, plant: NonlinearPlant, outputs):
    """The equilibrium as a closed form of r, where the equations are linear in the
    non-output states and ubar; None where they are not."""
    states = list(spec.state_symbols)
    n_u, n_y = plant.n_inputs, plant.n_outputs
    r = [sp.Symbol(f"r_{k}", real=True) for k in range(n_y)]
    ubar = [sp.Symbol(f"ubar_{k}", real=True) for k in range(n_u)]
    output_state = {j: r[k] / c for k, (j, c) in enumerate(outputs)}
    unknowns = [s for k, s in enumerate(states) if k not in output_state] + ubar
    f = plant.drift.subs({states[j]: value for j, value in output_state.items()}) + sp.Matrix(plant.B) * sp.Matrix(ubar)
    J = f.jacobian(unknowns)
    if J.free_symbols & set(unknowns):
        return None
    b = -(f - J * sp.Matrix(unknowns)).applyfunc(sp.expand)
    if sp.simplify(J.det()) == 0:
        raise RealizationError(f"{spec.name}: the equilibrium with output r is not unique (singular equations)")
    solution = J.LUsolve(b)
    x_star = [output_state[k] if k in output_state else solution[unknowns.index(s)] for k, s in enumerate(states)]
    fn = vectorize([*x_star, *solution[-n_u:]], r)
    n = len(states)

    def equilibrium(levels):
        out = fn(np.asarray(levels, dtype=float).reshape(n_y))
        return out[:n], out[n:]

    return equilibrium


#: Residual (relative to the scale of f) below which a numerical equilibrium is accepted.
EQUILIBRIUM_TOLERANCE = 1e-10


def _numerical_equilibrium(spec: SystemSpec, plant: NonlinearPlant):
    """The equilibrium by Newton's method (scipy ``root`` with the exact Jacobian
    ``[[df/dx, B], [C, 0]]``) on ``f(x) + B u = 0``, ``C x = r``, started from the last
    solution found (the references are piecewise constant: each level is solved once and
    cached)."""
    from scipy.optimize import root

    n, n_u = plant.n_states, plant.n_inputs
    jacobian = vectorize(list(plant.jacobian), spec.state_symbols)
    bottom = np.hstack([plant.C, np.zeros((plant.n_outputs, n_u))])  # d(C x - r)/d(x, u)
    cache: dict = {}
    last = [np.zeros(n + n_u)]

    def residual(w, r):
        x, u = w[:n], w[n:]
        return np.concatenate([plant.f(x, u), plant.C @ x - r])

    def jac(w, r):
        return np.vstack([np.hstack([jacobian(w[:n]).reshape(n, n), plant.B]), bottom])

    def equilibrium(levels):
        key = tuple(np.asarray(levels, dtype=float).reshape(-1).tolist())
        if key not in cache:
            r = np.array(key)
            for start in (last[0], np.concatenate([np.linalg.pinv(plant.C) @ r, np.zeros(n_u)])):
                sol = root(residual, start, args=(r,), jac=jac, method="hybr", tol=1e-14)
                scale = 1.0 + float(np.abs(sol.x).max())
                if np.abs(residual(sol.x, r)).max() <= EQUILIBRIUM_TOLERANCE * scale:
                    break
            else:
                raise RealizationError(f"{spec.name}: no equilibrium with output r = {list(key)} found "
                                       f"(scipy root: {sol.message})")
            cache[key] = (sol.x[:n].copy(), sol.x[n:].copy())
            last[0] = sol.x
        x, u = cache[key]
        return x.copy(), u.copy()

    return equilibrium


def steady_state_generator(spec: SystemSpec, plant: NonlinearPlant, prefilter=None) -> SteadyState:
    """Build x*, ubar* from the plant's expressions (no system-specific code).

    Without a prefilter, for a square plant (``n_u = n_y``): the equilibrium
    ``f(x*) + B ubar = 0`` with ``C x* = r``, in closed form where the outputs measure
    states and the equations are linear in the other states and ubar (all three systems
    of the paper), else by Newton's method (:func:`_numerical_equilibrium`). With a
    strictly proper prefilter F(s) (one input, one output): ``y* = F r``; the output must
    have relative degree one (the input acts on the output state),
    ``ubar = (dy*/dt - f_j(x*)) / B_j``, and the other states of x* follow the plant's
    dynamics.
    """
    states = list(spec.state_symbols)
    n_u, n_y = plant.n_inputs, plant.n_outputs
    if n_u != n_y:
        raise RealizationError(f"{spec.name}: the steady-state generator needs as many inputs as outputs "
                               f"(n_u = {n_u}, n_y = {n_y}): the equilibria f(x*) + B u* = 0, C x* = r* are not unique")
    outputs = _output_states(plant)
    if prefilter is None:
        equilibrium = _symbolic_equilibrium(spec, plant, outputs) if outputs is not None else None
        method = "closed_form"
        if equilibrium is None:
            equilibrium, method = _numerical_equilibrium(spec, plant), "newton"
        return SteadyState(mode="equilibrium", n=0, equilibrium=equilibrium, method=method)
    if n_y != 1 or outputs is None:
        raise RealizationError(f"{spec.name}: a reference prefilter is supported for one input and one output that "
                               f"measures one state only (this plant has {n_u} inputs, C = {plant.C.tolist()})")
    (j, c), = outputs
    F = LTIFilter.from_tf(*prefilter)
    if np.any(F.D != 0):
        raise RealizationError(f"{spec.name}: the reference prefilter must be strictly proper")
    if plant.B[j, 0] == 0:
        raise RealizationError(
            f"{spec.name}: a prefiltered reference needs an output of relative degree one (the input must act "
            f"on {states[j]} directly)")
    return SteadyState(mode="prefiltered", n=F.n + len(states) - 1, prefilter=F, output_index=j, output_gain=c,
                       drift=lambda x: plant.f(x), B=plant.B[:, 0])
