"""Realization of the LPV controllers as controllers of the nonlinear plant (paper
Section IV-E, Theorem 7, Corollary 1) and the steady-state trajectory generator
(Section IV-G).

* :class:`IncrementalController`: ``dDxk = Ak Dxk + Bk Duk``, ``u = u* + Ck Dxk + Dk Duk``
  with the matrices integrated along the straight path from x* to x. For an affine
  controller this is the controller at ``rho(x, x*)`` (Corollary 1);
  :meth:`IncrementalController.path_integral` computes the general integral of eq.
  (incrMat) by Gauss-Legendre quadrature.
* :class:`StandardController`: the LPV controller scheduled on ``p_s = psi_s(x)``.
* :class:`VelocityController`: beyond the paper, the incremental synthesis' controller in
  velocity form (docs/explanation/velocity-form.md), scheduled on ``p = psi(x)`` with no chi* at all.
* :class:`SteadyState`: x*(t) and the steady-state plant input ``ubar* = u* + W3 d*`` from
  the plant's own expressions (sympy): piecewise-constant equilibria, or, with a reference
  prefilter F(s), the inversion of a relative-degree-one output.

Both controllers include the filter M of the generalized plant (docs/explanation/generalized-plant.md): the
implemented controller is K(p) M(s) acting on the tracking error; the incremental one acts
on its increment ``e - e* = y* - y``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import cached_property

import numpy as np
import sympy as sp

from ..design.controller import LPVController
from ..design.generalized_plant import balanced_realization
from ..errors import ConfigError
from ..model.embedding import PathScheduling
from ..model.nonlinear_plant import NonlinearPlant, as_array, vectorize
from ..model.specs import SystemSpec

__all__ = [
    "LTIFilter",
    "Observer",
    "StandardController",
    "IncrementalController",
    "VelocityController",
    "velocity_conditions",
    "VelocityConditions",
    "integral_filter",
    "SteadyState",
    "steady_state_generator",
]


def times(M, v):
    """``M v`` for a matrix or a stack of matrices ``(..., r, c)`` and a vector or a stack of
    vectors ``(..., c)``: the controllers evaluate one state (``M @ v``, as inside an
    integrator's right-hand side) or a batch of states at once (a finite-difference Jacobian,
    the logged signals of a run) with the same code."""
    if v.ndim == 1 and M.ndim == 2:
        return M @ v
    return np.matmul(M, v[..., None])[..., 0]


@dataclass(frozen=True)
class LTIFilter:
    """``dz = A z + B e``, ``out = C z + D e`` with vector ``e`` and ``out`` (a diagonal
    weight: one SISO filter per channel, :meth:`diagonal`)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @classmethod
    def from_tf(cls, num, den) -> LTIFilter:
        """One SISO filter ``num/den`` (balanced realization)."""
        return cls(*balanced_realization(num, den))

    @classmethod
    def diagonal(cls, tfs) -> LTIFilter:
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
        return times(self.A, z) + times(self.B, e)

    def output(self, z, e):
        return times(self.C, z) + times(self.D, e)

    def dc_gain(self) -> np.ndarray:
        return self.D - self.C @ np.linalg.solve(self.A, self.B) if self.n else self.D


@dataclass(frozen=True)
class Observer:
    """The disturbance observer of Theorem 9 in the loop: ``L`` for col(x, d), shape
    ``(n + n_u, n_y)``; ``ideal``: d_hat = d_i (ideal knowledge), the observer is not run."""

    L: np.ndarray | None
    ideal: bool = False


# A realized controller is an object the closed loop does not look into: ``blocks(plant)``
# names its state blocks and their sizes, ``initial(r0, x0)`` their values at t = 0 where not
# zero, and ``evaluate(...)`` gives its output u, the derivative of each block and the
# logged signals. A new kind of controller is a new class with these three methods.


def _without_steady_state(x, y, n_u: int) -> dict:
    """The logged x*, y* and d_hat of a controller that has neither chi* nor an observer."""
    return {
        "x_star": np.full_like(x, np.nan),
        "y_star": np.full_like(y, np.nan),
        "d_hat": np.full(np.shape(y)[:-1] + (n_u,), np.nan),
    }


@dataclass(frozen=True)
class StandardController:
    """The standard LPV controller (primal embedding), scheduled on ``p = psi_s(x)``,
    fed ``ytilde = M (r - y)``; no feedforward, no observer. State blocks: ``m`` (the
    filter M), ``k`` (the LPV controller).

    Parameters
    ----------
    lpv : LPVController
        Synthesized on the standard (primal) embedding.
    psi : callable
        The scheduling map psi_s: states ``(..., n)`` to ``(..., n_p)``.
    M : LTIFilter
        The filter M of the generalized plant.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> plant = inclpv.NonlinearPlant.from_spec(spec)
    >>> model = inclpv.derive_embedding(plant, "standard")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> K = StandardController(lpv, model.scheduling, LTIFilter.diagonal(spec.weights["M"]))
    >>> K.blocks(plant)
    {'m': 1, 'k': 5}
    """

    lpv: LPVController
    psi: object  # callable: states (..., n) -> (..., n_p)
    M: LTIFilter

    def scheduling(self, x) -> np.ndarray:
        return self.psi(x)

    def output_and_derivative(self, xk, ytilde, p):
        """``u`` (n_u) and ``dxk/dt`` for the measured ``ytilde`` (n_y) at the scheduling
        ``p = psi_s(x)``."""
        Ak, Bk, Ck, Dk = self.lpv.matrices(p)
        return times(Ck, xk) + times(Dk, ytilde), times(Ak, xk) + times(Bk, ytilde)

    def blocks(self, plant) -> dict[str, int]:
        return {"m": self.M.n, "k": self.lpv.n_states}

    def initial(self, r0, x0) -> dict:
        return {}

    def evaluate(self, plant, W3, saturate, x, y, r, d, z: dict, log: bool = False):
        """``(u, derivatives by block, signals)`` at plant state x, output y, reference r."""
        xm, xk = z["m"], z["k"]
        e = r - y
        du, p = self.M.output(xm, e), self.scheduling(x)
        u, dxk = self.output_and_derivative(xk, du, p)
        signals = {"du": du, "p": p, "rho": None}
        if log:
            signals |= _without_steady_state(x, y, plant.n_inputs)
        return u, {"m": self.M.derivative(xm, e), "k": dxk}, signals


@dataclass(frozen=True)
class IncrementalController:
    """The incremental controller of Theorem 7 for an affine LPV controller (Corollary 1):
    ``(Ak, Bk, Ck, Dk)`` at ``rho(x, x*)``; input ``Duk = M (y* - y)``, output
    ``u = u* + Ck Dxk + Dk Duk`` with the feedforward ``u* = ubar* - W3 d_hat``.

    ``steady`` gives chi* (a generator following r, or a fixed chi*), ``observer`` the
    disturbance estimate (None: d_hat = 0). State blocks: ``m``, ``k``, ``o`` (the observer's
    col(x_hat, d_hat), if it is run), ``s`` (the generator's).

    Parameters
    ----------
    lpv : LPVController
        Synthesized on the incremental (differential) embedding.
    rho : PathScheduling
        rho(x, x*), the path integral of that embedding's psi.
    M : LTIFilter
        The filter M of the generalized plant.
    steady : SteadyState
        The steady-state generator (:func:`steady_state_generator`) or a fixed chi*.
    observer : Observer, optional
        The disturbance observer (None: no estimate, d_hat = 0).

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> plant = inclpv.NonlinearPlant.from_spec(spec)
    >>> model = inclpv.derive_embedding(plant, "incremental")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> K = IncrementalController(lpv, PathScheduling(spec.state_symbols, model.psi),
    ...                           LTIFilter.diagonal(spec.weights["M"]), steady_state_generator(spec, plant))
    >>> K.blocks(plant)
    {'m': 1, 'k': 5, 'o': 0, 's': 0}
    >>> K.steady.evaluate([], [0.5])[:2]  # chi* at r = 0.5: q* = r, F* = k1 r + k2 r^3
    (array([0.5, 0. ]), array([0.875]))
    """

    lpv: LPVController
    rho: PathScheduling
    M: LTIFilter
    steady: SteadyState | None = None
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
        return u_star + times(Ck, dxk) + times(Dk, du), times(Ak, dxk) + times(Bk, du)

    @property
    def estimates(self) -> bool:
        """Whether the observer is integrated (given, and not ideal)."""
        return self.observer is not None and not self.observer.ideal

    def blocks(self, plant) -> dict[str, int]:
        return {
            "m": self.M.n,
            "k": self.lpv.n_states,
            "o": plant.n_states + plant.n_inputs if self.estimates else 0,
            "s": self.steady.n,
        }

    def initial(self, r0, x0) -> dict:
        return {"s": self.steady.initial(r0, x0)}

    def evaluate(self, plant, W3, saturate, x, y, r, d, z: dict, log: bool = False):
        """``(u, derivatives by block, signals)`` at plant state x, output y, reference r and
        input disturbance d (used only by an ideal observer); ``saturate`` is the plant
        input's saturation, which the observer's model contains (docs/explanation/observer.md)."""
        n = plant.n_states
        xm, xk, xo = z["m"], z["k"], z["o"]
        x_star, ubar, dzs = self.steady.evaluate(z["s"], r)
        d_hat = xo[..., n:] if self.estimates else (d if self.observer is not None else np.zeros_like(d))
        y_star = plant.output(x_star)
        e = y_star - y  # e - e*: the incremental controller acts on the increment
        if self.steady.mode == "fixed":  # e* = r* - y* of a fixed chi*, not of the current r
            e = e + (r - self.steady.reference)
        du = self.M.output(xm, e)
        rho = self.rho(x, x_star)
        u, dxk = self.output_and_derivative(xk, du, rho, ubar - W3 * d_hat)
        derivatives = {"m": self.M.derivative(xm, e), "k": dxk, "s": dzs}
        if self.estimates:
            x_hat, innovation = xo[..., :n], y - plant.output(xo[..., :n])
            model_input = saturate(u + W3 * d_hat)  # saturation in the observer's model
            f_hat = plant.f(x_hat, model_input)
            derivatives["o"] = np.concatenate([f_hat, np.zeros(f_hat.shape[:-1] + d_hat.shape[-1:])], axis=-1) + times(
                self.observer.L, innovation
            )
        signals = {
            "du": du,
            "p": self.rho.psi_values(x) if log else None,
            "rho": rho,
            "x_star": x_star,
            "y_star": y_star,
            "d_hat": d_hat,
        }
        return u, derivatives, signals


def integral_filter(tfs, system: str = "") -> tuple[np.ndarray, np.ndarray]:
    """``(m0, m1)`` of a diagonal filter ``M = diag((m0_i s + m1_i) / s)``, the form the
    velocity realization needs (docs/explanation/velocity-form.md); a clear error for any other M."""
    m0, m1 = [], []
    for k, (num, den) in enumerate(tfs):
        num, den = np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f")
        if len(den) != 2 or den[1] != 0.0 or len(num) > 2 or (len(num) == 2 and num[1] == 0.0) or not num.any():
            raise ConfigError(
                f"{system}: the velocity controller needs M = (m0 s + m1)/s per channel with "
                f"m1 != 0 (integral action); channel {k} is {list(num)}/{list(den)}"
            )
        num = np.concatenate([np.zeros(2 - len(num)), num])
        m0.append(num[0] / den[0])
        m1.append(num[1] / den[0])
    return np.array(m0), np.array(m1)


@dataclass(frozen=True)
class VelocityController:
    """The velocity form of the incremental synthesis' controller (docs/explanation/velocity-form.md;
    the velocity algorithm of Kaminer, Pascoal, Khargonekar and Coleman, 1995).

    With ``e = r - y``, ``M = diag((m0 s + m1)/s)`` and ``p = psi(x)``::

        dzeta/dt = Ak zeta + (Ak Bk m0 + Bk m1) e  [- dBk/dt m0 e]
        deta/dt  = Ck zeta + (Ck Bk m0 + Dk m1) e  [- dDk/dt m0 e]  [+ k_aw (sat(v) - v)]
        u        = eta + Dk m0 e

    the time derivative of ``xi' = Ak xi + Bk nu'``, ``u' = Ck xi + Dk nu'`` (``nu = M e``)
    after ``zeta = xi - Bk m0 e``, ``eta = u - Dk m0 e``: no derivative of a measurement,
    no steady-state generator, no observer; eta is the integral action. At every
    equilibrium (``e = 0``, ``zeta = 0``) the bracketed rate terms vanish to first order, so
    the linearization is the frozen design ``K(psi(x0)) M`` there. State blocks: ``k``
    (zeta), ``v`` (eta) and, with ``filter``, ``m``: M e integrated alongside, which feeds
    nothing back and only gives ``ytilde`` for the log and the performance output.

    Parameters
    ----------
    lpv : LPVController
        Synthesized on the incremental (differential) embedding.
    psi : callable
        That embedding's scheduling map: states ``(..., n)`` to ``(..., n_p)``.
    m0, m1 : ndarray, shape (n_y,)
        The filter M's coefficients (:func:`integral_filter`).
    anti_windup_gain : float
        Back-calculation gain, 1/s: ``deta/dt += k_aw (sat(v) - v)`` with ``v = u + W3 d_i``,
        the actuator's command before saturation, which it assumes is measured.
    psi_jacobian : callable, optional
        ``d psi / dx`` at a state, shape ``(n_p, n)``: given, the rate terms are kept, with
        ``dp/dt`` from the true ``dx/dt`` (an idealization, to measure whether they matter).
    filter : LTIFilter, optional
        M itself, integrated alongside for ``ytilde`` (block ``m``).
    prefilter : LTIFilter, optional
        A reference prefilter F(s): e = F r - y (block ``s``).

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> plant = inclpv.NonlinearPlant.from_spec(spec)
    >>> model = inclpv.derive_embedding(plant, "incremental")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> K = VelocityController(lpv, model.scheduling, *integral_filter(spec.weights["M"]))
    >>> K.blocks(plant), K.m0.tolist(), round(float(K.m1[0]), 4)
    ({'k': 5, 'v': 1, 'm': 0, 's': 0}, [1.0], 6.2832)
    """

    lpv: LPVController
    psi: object
    m0: np.ndarray
    m1: np.ndarray
    anti_windup_gain: float = 0.0
    psi_jacobian: object = None
    filter: LTIFilter | None = None
    prefilter: LTIFilter | None = None

    def blocks(self, plant) -> dict[str, int]:
        return {
            "k": self.lpv.n_states,
            "v": plant.n_inputs,
            "m": self.filter.n if self.filter is not None else 0,
            "s": self.prefilter.n if self.prefilter is not None else 0,
        }

    def initial(self, r0, x0) -> dict:
        """zeta = 0, eta = 0 (at rest with zero output, like the loop's plant); a prefilter
        at rest at r0."""
        F = self.prefilter
        if F is None or not F.n:
            return {}
        return {"s": -np.linalg.solve(F.A, F.B @ np.atleast_1d(np.asarray(r0, float)))}

    def evaluate(self, plant, W3, saturate, x, y, r, d, z: dict, log: bool = False):
        """``(u, derivatives by block, signals)`` at plant state x, output y, reference r;
        d (the true input disturbance) enters only the anti-windup's actuator command and
        the idealized rate terms."""
        derivatives = {}
        if self.prefilter is not None:
            F, zf = self.prefilter, z["s"]
            derivatives["s"] = F.derivative(zf, r)
            r = F.output(zf, r)
        e = r - y
        p = self.psi(x)
        Ak, Bk, Ck, Dk = self.lpv.matrices(p)
        e0, e1 = self.m0 * e, self.m1 * e
        Bk_e0 = times(Bk, e0)
        u = z["v"] + times(Dk, e0)
        dzeta = times(Ak, z["k"] + Bk_e0) + times(Bk, e1)
        deta = times(Ck, z["k"] + Bk_e0) + times(Dk, e1)
        v = u + W3 * d
        if self.psi_jacobian is not None:  # -dBk/dt m0 e, -dDk/dt m0 e with dp/dt = dpsi/dx dx/dt
            p_rate = times(self.psi_jacobian(x), plant.f(x, saturate(v)))
            dzeta = dzeta - times(np.tensordot(p_rate, self.lpv.Bkp, axes=1), e0)
            deta = deta - times(np.tensordot(p_rate, self.lpv.Dkp, axes=1), e0)
        if self.anti_windup_gain:
            deta = deta + self.anti_windup_gain * (saturate(v) - v)
        derivatives |= {"k": dzeta, "v": deta}
        du = np.full(np.shape(e), np.nan)
        if self.filter is not None:
            derivatives["m"] = self.filter.derivative(z["m"], e)
            du = self.filter.output(z["m"], e)
        signals = {"du": du, "p": p, "rho": None}
        if log:
            signals |= _without_steady_state(x, y, plant.n_inputs)
        return u, derivatives, signals


@dataclass(frozen=True)
class VelocityConditions:
    """The velocity realization's conditions on a grid of P (:func:`velocity_conditions`).

    Parameters
    ----------
    max_spectral_abscissa : float
        The largest real part of A_k's eigenvalues over the grid (negative: Hurwitz).
    p_max_spectral_abscissa : list of float
        Where.
    min_dc_singular_ratio : float
        The smallest ratio of the smallest to the largest singular value of
        ``[A_k B_k; C_k D_k]`` over the grid.
    p_min_dc_singular_ratio : list of float
        Where.
    points : int
        The grid's size.

    Examples
    --------
    See :func:`velocity_conditions`.
    """

    max_spectral_abscissa: float
    p_max_spectral_abscissa: list
    min_dc_singular_ratio: float
    p_min_dc_singular_ratio: list
    points: int

    def record(self) -> dict:
        """The conditions as an artifact's sidecar keeps them."""
        return asdict(self)


def velocity_conditions(lpv: LPVController, grid, tolerance: float = 1e-9, system: str = "") -> dict:
    """The conditions of the velocity realization on frozen points of P
    (docs/explanation/velocity-form.md): A_k(p) Hurwitz (so nonsingular: zeta = 0 at rest) and the DC matrix
    ``[A_k B_k; C_k D_k]`` nonsingular (the rest point has e = 0: integral action survives).

    Parameters
    ----------
    lpv : LPVController
        The incremental synthesis' controller.
    grid : ndarray, shape (N, n_p)
        Frozen points of P (:func:`~inclpv.design.analysis.parameter_grid`).
    tolerance : float
        The smallest relative singular value of the DC matrix accepted.
    system : str
        For the message.

    Returns
    -------
    VelocityConditions

    Raises
    ------
    ConfigError
        A_k is not Hurwitz, or the DC matrix is singular, at some point of the grid.

    Examples
    --------
    >>> import numpy as np
    >>> K = LPVController(vertices=np.array([[0.0], [1.0]]), Ak0=-np.eye(1), Akp=-np.eye(1)[None],
    ...                   Bk0=np.ones((1, 1)), Bkp=np.zeros((1, 1, 1)), Ck0=np.ones((1, 1)),
    ...                   Ckp=np.zeros((1, 1, 1)), Dk0=np.zeros((1, 1)), Dkp=np.zeros((1, 1, 1)))
    >>> velocity_conditions(K, np.array([[0.0], [0.5], [1.0]])).max_spectral_abscissa
    -1.0
    """
    grid = np.atleast_2d(np.asarray(grid, float))
    Ak, Bk, Ck, Dk = lpv.matrices(grid)
    abscissa = np.array([np.linalg.eigvals(a).real.max() for a in Ak])
    singular = [np.linalg.svd(np.block([[a, b], [c, dd]]), compute_uv=False) for a, b, c, dd in zip(Ak, Bk, Ck, Dk)]
    ratio = np.array([s[-1] / s[0] for s in singular])
    result = VelocityConditions(
        max_spectral_abscissa=float(abscissa.max()),
        p_max_spectral_abscissa=grid[abscissa.argmax()].tolist(),
        min_dc_singular_ratio=float(ratio.min()),
        p_min_dc_singular_ratio=grid[ratio.argmin()].tolist(),
        points=len(grid),
    )
    if not result.max_spectral_abscissa < 0:
        raise ConfigError(
            f"{system}: the velocity controller needs A_k(p) Hurwitz on P; at p = "
            f"{result.p_max_spectral_abscissa} its spectral abscissa is {abscissa.max():.3g}"
        )
    if not result.min_dc_singular_ratio >= tolerance:
        raise ConfigError(
            f"{system}: the velocity controller needs [A_k B_k; C_k D_k] nonsingular on P; at p = "
            f"{result.p_min_dc_singular_ratio} its singular values' ratio is {ratio.min():.3g} "
            f"< {tolerance:g}"
        )
    return result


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
    def fixed(cls, x_star, u_star, r_star) -> SteadyState:
        """A fixed steady state chi* = (x*, u*) with output r* (Theorem 8's setting: the
        controller realized about one chi*, whatever the reference does)."""
        x_star, u_star = np.asarray(x_star, float), np.asarray(u_star, float)
        return cls(
            mode="fixed",
            n=0,
            equilibrium=lambda r: (x_star, u_star),
            reference=np.atleast_1d(np.asarray(r_star, float)),
        )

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
        """``(x*, ubar*, dz/dt)`` at generator state z and reference levels r (``(n_y,)``, or
        ``(k, n_y)``: one row per state of a batch)."""
        if self.mode in ("equilibrium", "fixed"):  # no generator states
            if self.mode == "fixed" or np.ndim(r) < 2:  # chi* fixed, or one level for all states
                x_star, ubar = self.equilibrium(r)
            else:
                rows = [self.equilibrium(levels) for levels in r]
                x_star, ubar = np.array([x for x, _ in rows]), np.array([u for _, u in rows])
            return x_star, ubar, np.zeros(0)
        F, j = self.prefilter, self.output_index
        zf, others = z[..., : F.n], z[..., F.n :]
        r = np.atleast_1d(r)
        y_star = F.output(zf, r)[..., 0]
        dzf = F.derivative(zf, r)
        dy_star = times(F.C, dzf)[..., 0]  # F strictly proper: dy*/dt = C dz_F
        x_star = np.concatenate(
            (others[..., :j], np.expand_dims(y_star / self.output_gain, -1), others[..., j:]), axis=-1
        )  # the output state put in place
        f = self.drift(x_star)
        ubar = np.expand_dims((dy_star / self.output_gain - f[..., j]) / self.B[j], -1)
        dx = f + self.B * ubar
        return x_star, ubar, np.concatenate([dzf, dx[..., self._others]], axis=-1)

    @cached_property
    def _others(self) -> np.ndarray:
        """The indices of the plant states other than the output state, kept once
        (``np.insert`` and ``np.delete`` in every call cost more than the rest of the step)."""
        return np.delete(np.arange(len(self.B)), self.output_index)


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
        raise ConfigError(f"{spec.name}: the equilibrium with output r is not unique (singular equations)")
    solution = J.LUsolve(b)
    x_star = [output_state[k] if k in output_state else solution[unknowns.index(s)] for k, s in enumerate(states)]
    fn = vectorize([*x_star, *solution[-n_u:]], r)
    n = len(states)

    def equilibrium(levels):
        out = fn(as_array(levels).reshape(n_y))
        return out[:n], out[n:]

    equilibrium.expressions = (r, list(x_star), list(solution[-n_u:]))  # for code generation (inclpv.control.export)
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
                raise ConfigError(
                    f"{spec.name}: no equilibrium with output r = {list(key)} found (scipy root: {sol.message})"
                )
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

    Parameters
    ----------
    spec : SystemSpec
        The system (its symbols and expressions).
    plant : NonlinearPlant
        Its plant.
    prefilter : (sequence of float, sequence of float), optional
        Numerator and denominator of F(s) (a scenario's ``prefilter``).

    Returns
    -------
    SteadyState
        ``evaluate(z, r)`` gives ``(x*, ubar*, dz/dt)``.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("two_masses")
    >>> generator = steady_state_generator(spec, inclpv.NonlinearPlant.from_spec(spec))
    >>> x_star, u_star, _ = generator.evaluate([], [0.1, 0.2])
    >>> generator.method, len(x_star), len(u_star)
    ('closed_form', 4, 2)
    """
    states = list(spec.state_symbols)
    n_u, n_y = plant.n_inputs, plant.n_outputs
    if n_u != n_y:
        raise ConfigError(
            f"{spec.name}: the steady-state generator needs as many inputs as outputs "
            f"(n_u = {n_u}, n_y = {n_y}): the equilibria f(x*) + B u* = 0, C x* = r* are not unique"
        )
    outputs = _output_states(plant)
    if prefilter is None:
        equilibrium = _symbolic_equilibrium(spec, plant, outputs) if outputs is not None else None
        method = "closed_form"
        if equilibrium is None:
            equilibrium, method = _numerical_equilibrium(spec, plant), "newton"
        return SteadyState(mode="equilibrium", n=0, equilibrium=equilibrium, method=method)
    if n_y != 1 or outputs is None:
        raise ConfigError(
            f"{spec.name}: a reference prefilter is supported for one input and one output that "
            f"measures one state only (this plant has {n_u} inputs, C = {plant.C.tolist()})"
        )
    ((j, c),) = outputs
    F = LTIFilter.from_tf(*prefilter)
    if np.any(F.D != 0):
        raise ConfigError(f"{spec.name}: the reference prefilter must be strictly proper")
    if plant.B[j, 0] == 0:
        raise ConfigError(
            f"{spec.name}: a prefiltered reference needs an output of relative degree one (the input must act "
            f"on {states[j]} directly)"
        )
    return SteadyState(
        mode="prefiltered",
        n=F.n + len(states) - 1,
        prefilter=F,
        output_index=j,
        output_gain=c,
        drift=lambda x: plant.f(x),
        B=plant.B[:, 0],
    )
