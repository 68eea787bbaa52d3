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

__all__ = ["RealizationError", "LTIFilter", "StandardController", "IncrementalController", "SteadyState",
           "steady_state_generator"]


class RealizationError(InclpvError, ValueError):
    """A controller cannot be realized, or the plant cannot be inverted for a steady state."""


@dataclass(frozen=True)
class LTIFilter:
    """``dz = A z + B e``, ``out = C z + D e`` (SISO)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float

    @classmethod
    def from_tf(cls, num, den) -> "LTIFilter":
        A, B, C, D = balanced_realization(num, den)
        return cls(A, B[:, 0], C[0], float(D[0, 0]))

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def derivative(self, z, e):
        return self.A @ z + self.B * e

    def output(self, z, e):
        return self.C @ z + self.D * e


@dataclass(frozen=True)
class StandardController:
    """The standard LPV controller (primal embedding), scheduled on ``p = psi_s(x)``,
    fed ``ytilde = M (r - y)``; no feedforward, no observer."""

    lpv: LPVController
    psi: object  # callable: states (..., n) -> (..., n_p)
    M: LTIFilter

    def scheduling(self, x) -> np.ndarray:
        return self.psi(x)

    def output_and_derivative(self, xk, ytilde, x):
        Ak, Bk, Ck, Dk = self.lpv.matrices(self.scheduling(x))
        return float(Ck[0] @ xk + Dk[0, 0] * ytilde), Ak @ xk + Bk[:, 0] * ytilde


@dataclass(frozen=True)
class IncrementalController:
    """The incremental controller of Theorem 4 for an affine LPV controller (Corollary 1):
    ``(Ak, Bk, Ck, Dk)`` at ``rho(x, x*)``; input ``Duk = M (y* - y)``, output
    ``u = u* + Ck Dxk + Dk Duk``."""

    lpv: LPVController
    rho: PathScheduling
    M: LTIFilter

    def matrices(self, x, x_star):
        """Corollary 1: the controller matrices at ``rho(x, x*)``."""
        return self.lpv.matrices(self.rho(x, x_star))

    def path_integral(self, x, x_star, nodes: int = 16):
        """Eq. (incrMat) directly: ``int_0^1 K(psi(x* + l (x - x*))) dl`` by Gauss-Legendre
        quadrature of the controller matrices (valid for any scheduling dependence)."""
        lam, w = np.polynomial.legendre.leggauss(nodes)
        lam, w = (lam + 1) / 2, w / 2
        x, x_star = np.asarray(x, float), np.asarray(x_star, float)
        p = self.rho._psi_fn(x_star + lam[:, None] * (x - x_star))  # (nodes, n_p)
        return tuple(np.tensordot(w, m, axes=(0, 0)) for m in self.lpv.matrices(p))

    def output_and_derivative(self, dxk, du, rho, u_star):
        """``u`` and ``dDxk/dt`` at the path-integrated scheduling ``rho = rho(x, x*)``."""
        Ak, Bk, Ck, Dk = self.lpv.matrices(rho)
        return float(u_star + Ck[0] @ dxk + Dk[0, 0] * du), Ak @ dxk + Bk[:, 0] * du


# --------------------------------------------------------------------------- steady state


@dataclass(frozen=True)
class SteadyState:
    """Steady-state trajectory (x*, ubar*) for a reference, with ``ubar* = u* + W3 d*``.

    ``equilibrium``: for piecewise-constant references, the equilibrium with output r
    (``states`` is empty). ``prefiltered``: y* = F(s) r and the plant inverted along it;
    the generator then has states (F's state and the non-output plant states).
    """

    mode: str
    n: int
    _equilibrium: object = None
    _prefilter: LTIFilter | None = None
    _output_index: int = 0
    _output_gain: float = 1.0
    _drift: object = None
    _B: np.ndarray | None = None

    def initial(self, r0: float, x0: np.ndarray) -> np.ndarray:
        """Generator state at t = 0 for a plant at rest in x0 with reference r0."""
        if self.mode == "equilibrium":
            return np.zeros(0)
        z_f = np.zeros(self._prefilter.n)
        if self._prefilter.n:  # start the filter at rest at the output of x0
            dc = -self._prefilter.C @ np.linalg.solve(self._prefilter.A, self._prefilter.B) + self._prefilter.D
            z_f = -np.linalg.solve(self._prefilter.A, self._prefilter.B) * (self._output_gain * x0[self._output_index] / dc)
        others = np.delete(x0, self._output_index)
        return np.concatenate([z_f, others])

    def evaluate(self, z, r):
        """``(x*, ubar*, dz/dt)`` at generator state z and reference r."""
        if self.mode == "equilibrium":
            x_star, ubar = self._equilibrium(r)
            return x_star, ubar, np.zeros(0)
        F, j = self._prefilter, self._output_index
        zf, others = z[:F.n], z[F.n:]
        y_star = F.output(zf, r)
        dzf = F.derivative(zf, r)
        dy_star = F.C @ dzf  # F strictly proper: dy*/dt = C dz_F
        x_star = np.insert(others, j, y_star / self._output_gain)
        f = self._drift(x_star)
        ubar = (dy_star / self._output_gain - f[j]) / self._B[j]
        dx = f + self._B * ubar
        return x_star, ubar, np.concatenate([dzf, np.delete(dx, j)])


def _output_index(plant: NonlinearPlant) -> tuple[int, float]:
    C = plant.C[0]
    nonzero = np.flatnonzero(C)
    if len(nonzero) != 1:
        raise RealizationError(f"{plant.spec.name}: the steady-state generator needs y = c x_j for one state j, "
                               f"got C = {C.tolist()}")
    return int(nonzero[0]), float(C[nonzero[0]])


def steady_state_generator(spec: SystemSpec, plant: NonlinearPlant, prefilter=None) -> SteadyState:
    """Build x*, ubar* from the plant's expressions (no system-specific code).

    Without a prefilter: solve ``f(x*) + B ubar = 0`` with ``C x* = r`` symbolically; the
    equations must be linear in the non-output states and ubar (true when the
    nonlinearity sits in the output state, as in all three systems of the paper). With a
    strictly proper prefilter F(s): ``y* = F r``; the output must have relative degree
    one (the input acts on the output state), ``ubar = (dy*/dt - f_j(x*)) / B_j``, and the
    other states of x* follow the plant's dynamics.
    """
    j, c = _output_index(plant)
    states = list(spec.state_symbols)
    if prefilter is None:
        r, ubar = sp.Symbol("r", real=True), sp.Symbol("ubar", real=True)
        unknowns = [s for k, s in enumerate(states) if k != j] + [ubar]
        f = plant.drift.subs(states[j], r / c) + sp.Matrix(plant.B) * ubar
        J = f.jacobian(unknowns)
        if J.free_symbols & set(unknowns):
            raise RealizationError(
                f"{spec.name}: cannot invert the plant for its equilibria: the equations are not linear in "
                f"{[str(u) for u in unknowns]} (the steady state needs a nonlinearity in the output state only)")
        b = -(f - J * sp.Matrix(unknowns)).applyfunc(sp.expand)
        if sp.simplify(J.det()) == 0:
            raise RealizationError(f"{spec.name}: the equilibrium with output r is not unique (singular equations)")
        solution = J.LUsolve(b)
        x_star = [r / c if k == j else solution[unknowns.index(s)] for k, s in enumerate(states)]
        fn = vectorize([*x_star, solution[-1]], [r])

        def equilibrium(value):
            out = fn(np.array([float(value)]))
            return out[:-1], float(out[-1])

        return SteadyState(mode="equilibrium", n=0, _equilibrium=equilibrium)
    F = LTIFilter.from_tf(*prefilter)
    if F.D != 0:
        raise RealizationError(f"{spec.name}: the reference prefilter must be strictly proper")
    if plant.B[j, 0] == 0:
        raise RealizationError(
            f"{spec.name}: a prefiltered reference needs an output of relative degree one (the input must act "
            f"on {states[j]} directly)")
    return SteadyState(mode="prefiltered", n=F.n + len(states) - 1, _prefilter=F, _output_index=j, _output_gain=c,
                       _drift=lambda x: plant.f(x), _B=plant.B[:, 0])
