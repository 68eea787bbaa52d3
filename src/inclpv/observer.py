"""Disturbance observer (paper Section IV-G, Theorem 9) for the constant input
disturbance model (eq. (constdistmodel)).

The extended state is ``x_e = col(x_g, d)`` with one disturbance per input,
``dx_g/dt = f(x_g) + B (u + W3 d)`` (W3 diagonal) and ``dd/dt = 0``, measured
``y = C x_g``. Its differential form is embedded with the incremental scheduling map over
P: ``A_e(p) = [[A(p), B W3], [0, 0]]``, ``C_e = [C, 0]``. The disturbances are observable
only if the plant has no transmission zero at s = 0 from u to y and ``n_y >= n_u``; the
LMI is infeasible otherwise.
The gain comes from the LMI of Theorem 9 with a decay rate alpha, held at the vertices of
P (affine in p, so exact on the box):

    A_e(p)' P + P A_e(p) - C_e' F' - F C_e <= -2 alpha P,   P >= I,

and ``L = P^-1 F`` (the paper prints ``L = P F^-1``, a typo: with F = P L the LMI is
``(A_e - L C_e)' P + P (A_e - L C_e) <= -2 alpha P``). The decay rate that the returned
P and L certify is computed from the point itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from .embedding import LPVModel
from .errors import InclpvError
from .solvers import solve_with_retry, with_defaults

__all__ = ["ObserverError", "DisturbanceObserver", "design_observer", "certified_decay_rate"]


class ObserverError(InclpvError, RuntimeError):
    """The observer LMI is infeasible, the solver failed, or the point does not certify."""


@dataclass(frozen=True)
class DisturbanceObserver:
    """The observer of Theorem 9 for the extended state col(x_g, d) (docs/explanation/observer.md).
    Made by :func:`design_observer`.

    Parameters
    ----------
    vertices : ndarray, shape (n_v, n_p)
        The vertices of P.
    Ae : ndarray, shape (n_v, n + n_u, n + n_u)
        The extended state matrix at each vertex.
    Be : ndarray
        Its input columns of u.
    Ce : ndarray
        Its output rows.
    W3 : ndarray
        The diagonal of W3.
    L : ndarray, shape (n + n_u, n_y)
        The observer gain.
    P : ndarray
        The Lyapunov certificate.
    decay_rate : float
        The decay rate asked for.
    certified_decay_rate : float
        The decay rate that P certifies at every vertex.
    info : dict
        The solver record.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("config/systems/duffing.yaml")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> observer = design_observer(model, spec.static_W3(), decay_rate=10.0)
    >>> bool((observer.error_poles().real < -10.0).all())
    True
    """

    vertices: np.ndarray
    Ae: np.ndarray
    Be: np.ndarray
    Ce: np.ndarray
    W3: np.ndarray
    L: np.ndarray
    P: np.ndarray
    decay_rate: float
    certified_decay_rate: float
    info: dict = field(default_factory=dict)

    def error_poles(self) -> np.ndarray:
        """Eigenvalues of ``A_e(v) - L C_e`` at each vertex, shape ``(n_v, n_e)``."""
        return np.array([np.linalg.eigvals(A - self.L @ self.Ce) for A in self.Ae])

    def arrays(self) -> dict:
        return {"vertices": self.vertices, "Ae": self.Ae, "Be": self.Be, "Ce": self.Ce, "W3": np.asarray(self.W3, float),
                "L": self.L, "P": self.P, "decay_rate": np.float64(self.decay_rate),
                "certified_decay_rate": np.float64(self.certified_decay_rate)}


def certified_decay_rate(Ae, Ce, L, P) -> float:
    """The largest alpha with ``(A - L C)' P + P (A - L C) <= -2 alpha P`` at every vertex."""
    R = np.linalg.cholesky(P)
    Ri = np.linalg.inv(R)
    rates = []
    for A in Ae:
        Acl = A - L @ Ce
        M = Ri @ (Acl.T @ P + P @ Acl) @ Ri.T
        rates.append(-np.linalg.eigvalsh((M + M.T) / 2)[-1] / 2)
    return float(min(rates))


def design_observer(model: LPVModel, W3, decay_rate: float, solver: str = "CLARABEL",
                    solver_options: dict | None = None, margin: float = 1e-3,
                    retries=None) -> DisturbanceObserver:
    """Solve the LMI of Theorem 9 on the incremental embedding ``model`` over P.

    Among the gains with decay rate ``decay_rate`` the one of least ``||F||`` with
    ``P >= I`` is taken, which keeps the gain and the error poles moderate (a fast observer
    peaks when d_i steps, docs/explanation/observer.md); minimising trace(P) instead gives poles
    near -5e5 on the Duffing plant.

    Parameters
    ----------
    model : LPVModel
        The incremental embedding.
    W3 : float or array_like
        The diagonal of the static W3 (a number for one input).
    decay_rate : float
        The decay rate alpha of the error, 1/s.
    solver : str
        A cvxpy solver name.
    solver_options : dict, optional
        Its options.
    margin : float
        Strictness margin of the LMI.
    retries : sequence of dict, optional
        Option sets for the re-solves of a solve the solver ends in error
        (:func:`~inclpv.solvers.solve_with_retry`); default ``synthesis.recovery.solver_retries``.

    Returns
    -------
    DisturbanceObserver
        ``L`` for col(x, d) (shape ``(n + n_u, n_y)``), its certificate ``P`` and the decay
        rate that P certifies.

    Raises
    ------
    ObserverError
        The LMI is infeasible (e.g. the disturbances are not observable), the solver failed,
        or its point does not certify the rate.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("config/examples/two_masses.yaml")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> observer = design_observer(model, spec.static_W3(), decay_rate=10.0)
    >>> observer.L.shape, observer.certified_decay_rate >= 10.0
    ((6, 2), True)
    """
    what = f"{model.system}: disturbance observer"
    n = len(model.state_names)
    B, C = model.B, model.C
    n_u = B.shape[1]
    W3 = np.broadcast_to(np.asarray(W3, dtype=float).reshape(-1), (n_u,))
    vertices = model.vertices()
    Ae = np.stack([np.block([[model.state_matrix(v), B * W3], [np.zeros((n_u, n + n_u))]]) for v in vertices])
    Ce = np.hstack([C, np.zeros((C.shape[0], n_u))])
    ne = n + n_u
    P = cp.Variable((ne, ne), symmetric=True)
    F = cp.Variable((ne, Ce.shape[0]))
    constraints = [P >> np.eye(ne)]
    alpha = decay_rate * (1 + margin)  # solved with a margin, so the check below has room
    for A in Ae:
        lmi = A.T @ P + P @ A - Ce.T @ F.T - F @ Ce + 2 * alpha * P
        constraints.append((lmi + lmi.T) / 2 << 0)
    problem = cp.Problem(cp.Minimize(cp.norm(F, "fro")), constraints)
    solver_options, retries = with_defaults(solver_options, retries)

    def certifies(problem):  # an inaccurate point may miss the rate: the retries may not
        Pv = (P.value + P.value.T) / 2
        try:
            return certified_decay_rate(Ae, Ce, np.linalg.solve(Pv, F.value), Pv) >= decay_rate
        except np.linalg.LinAlgError:  # P not positive definite
            return False

    try:
        retried = solve_with_retry(problem, solver, solver_options, retries, accept=certifies)
    except cp.error.SolverError as err:
        raise ObserverError(f"{what}: solver {solver} failed: {err}") from None
    if problem.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise ObserverError(f"{what}: the LMI of Theorem 9 is infeasible for decay rate {decay_rate:g}")
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise ObserverError(f"{what}: solver {solver} returned status {problem.status!r}")
    Pv = (P.value + P.value.T) / 2
    L = np.linalg.solve(Pv, F.value)
    try:
        certified = certified_decay_rate(Ae, Ce, L, Pv)
    except np.linalg.LinAlgError:
        raise ObserverError(f"{what}: the solver's P is not positive definite") from None
    if certified < decay_rate:
        raise ObserverError(f"{what}: the solver's point certifies decay rate {certified:.6g}, "
                            f"below the requested {decay_rate:g}")
    return DisturbanceObserver(vertices=vertices, Ae=Ae, Be=np.vstack([B, np.zeros((n_u, n_u))]), Ce=Ce,
                               W3=np.array(W3), L=L, P=Pv,
                               decay_rate=decay_rate, certified_decay_rate=certified,
                               info={"status": problem.status, "iterations": problem.solver_stats.num_iters,
                                     "retries": retried, "cond_P": float(np.linalg.cond(Pv))})
