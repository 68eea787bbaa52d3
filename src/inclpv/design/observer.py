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

from ..errors import SolverError
from ..model.embedding import LPVModel
from .solvers import solve_with_retry, with_defaults

__all__ = [
    "DisturbanceObserver",
    "design_observer",
    "system_observer",
    "certified_decay_rate",
    "largest_decay_rate",
]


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
    >>> spec = inclpv.load_system("duffing")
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
        return {
            "vertices": self.vertices,
            "Ae": self.Ae,
            "Be": self.Be,
            "Ce": self.Ce,
            "W3": np.asarray(self.W3, float),
            "L": self.L,
            "P": self.P,
            "decay_rate": np.float64(self.decay_rate),
            "certified_decay_rate": np.float64(self.certified_decay_rate),
        }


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


#: Relative accuracy of the largest certified decay rate (bisection).
RATE_TOLERANCE = 1e-3
#: The bisection's search for an infeasible rate stops here, 1/s.
RATE_CEILING = 1e7


def _extended(model: LPVModel, W3):
    """``(vertices, Ae, Ce, n_u)`` of the extended plant col(x, d) at the vertices of P."""
    n = len(model.state_names)
    B, C = model.B, model.C
    n_u = B.shape[1]
    W3 = np.broadcast_to(np.asarray(W3, dtype=float).reshape(-1), (n_u,))
    vertices = model.vertices()
    Ae = np.stack([np.block([[model.state_matrix(v), B * W3], [np.zeros((n_u, n + n_u))]]) for v in vertices])
    Ce = np.hstack([C, np.zeros((C.shape[0], n_u))])
    return vertices, Ae, Ce, W3


def _solve_rate(Ae, Ce, decay_rate, solver, solver_options, retries, margin, what):
    """The least-``||F||`` point of Theorem 9's LMI at ``decay_rate``: ``(problem, L, P,
    certified rate, retries)``; ``L`` is None where the LMI is infeasible."""
    ne = Ae.shape[1]
    P = cp.Variable((ne, ne), symmetric=True)
    F = cp.Variable((ne, Ce.shape[0]))
    constraints = [P >> np.eye(ne)]
    alpha = decay_rate * (1 + margin)  # solved with a margin, so the check below has room
    for A in Ae:
        lmi = A.T @ P + P @ A - Ce.T @ F.T - F @ Ce + 2 * alpha * P
        constraints.append((lmi + lmi.T) / 2 << 0)
    problem = cp.Problem(cp.Minimize(cp.norm(F, "fro")), constraints)

    def certifies(problem):  # an inaccurate point may miss the rate: the retries may not
        Pv = (P.value + P.value.T) / 2
        try:
            return certified_decay_rate(Ae, Ce, np.linalg.solve(Pv, F.value), Pv) >= decay_rate
        except np.linalg.LinAlgError:  # P not positive definite
            return False

    try:
        retried = solve_with_retry(problem, solver, solver_options, retries, accept=certifies)
    except cp.error.SolverError as err:
        raise SolverError(f"{what}: solver {solver} failed: {err}") from None
    if problem.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return problem, None, None, None, retried
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise SolverError(f"{what}: solver {solver} returned status {problem.status!r}")
    Pv = (P.value + P.value.T) / 2
    try:
        L = np.linalg.solve(Pv, F.value)
        certified = certified_decay_rate(Ae, Ce, L, Pv)
    except np.linalg.LinAlgError:
        raise SolverError(f"{what}: the solver's P is not positive definite") from None
    return problem, L, Pv, certified, retried


def largest_decay_rate(
    model: LPVModel,
    W3,
    solver: str = "CLARABEL",
    solver_options: dict | None = None,
    margin: float = 1e-3,
    retries=None,
    tolerance: float = RATE_TOLERANCE,
) -> float:
    """The largest decay rate that Theorem 9's LMI certifies over P, by bisection (to
    ``tolerance``, relative): doubled from 1/s until the LMI is infeasible, then halved.

    Parameters
    ----------
    model : LPVModel
        The incremental embedding.
    W3 : float or array_like
        The diagonal of the static W3.
    solver, solver_options, margin, retries
        As for :func:`design_observer`.
    tolerance : float
        Relative accuracy of the bisection.

    Returns
    -------
    float
        A decay rate at which the LMI has a point that certifies it; 0 if there is none
        (the disturbances are not observable).

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> largest_decay_rate(model, spec.static_W3()) > spec.observer_decay_rate
    True
    """
    what = f"{model.system}: disturbance observer"
    _, Ae, Ce, _ = _extended(model, W3)
    solver_options, retries = with_defaults(solver_options, retries)

    def certified(rate):  # a solve the solver cannot finish (near the boundary) certifies nothing
        try:
            _, L, _, value, _ = _solve_rate(Ae, Ce, rate, solver, solver_options, retries, margin, what)
        except SolverError:
            return False
        return L is not None and value >= rate

    low, high = 0.0, 1.0
    while certified(high):  # the first rate that fails bounds the search
        low, high = high, 2 * high
        if high > RATE_CEILING:
            return low
    if low == 0.0:  # below 1/s: halve down towards the smallest rate of interest
        while not certified(high / 2) and high > 1e-6:
            high /= 2
        if high <= 1e-6:
            return 0.0
        low, high = high / 2, high
    while high - low > tolerance * low:
        middle = (low + high) / 2
        low, high = (middle, high) if certified(middle) else (low, middle)
    return low


def design_observer(
    model: LPVModel,
    W3,
    decay_rate,
    solver: str = "CLARABEL",
    solver_options: dict | None = None,
    margin: float = 1e-3,
    retries=None,
    minimum_decay_rate: float = 0.0,
) -> DisturbanceObserver:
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
    decay_rate : float or "max"
        The decay rate alpha of the error, 1/s; ``"max"``: the largest that the LMI
        certifies (:func:`largest_decay_rate`), at least ``minimum_decay_rate``.
    solver : str
        A cvxpy solver name.
    solver_options : dict, optional
        Its options.
    margin : float
        Strictness margin of the LMI.
    retries : sequence of dict, optional
        Option sets for the re-solves of a solve the solver ends in error
        (:func:`~inclpv.design.solvers.solve_with_retry`); default ``synthesis.recovery.solver_retries``.
    minimum_decay_rate : float
        With ``decay_rate="max"``: the smallest rate accepted, 1/s.

    Returns
    -------
    DisturbanceObserver
        ``L`` for col(x, d) (shape ``(n + n_u, n_y)``), its certificate ``P`` and the decay
        rate that P certifies.

    Raises
    ------
    SolverError
        The LMI is infeasible at the rate asked for (the message gives the largest rate it
        certifies), the disturbances are not observable, the solver failed, or its point does
        not certify the rate.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("two_masses")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> observer = design_observer(model, spec.static_W3(), decay_rate=10.0)
    >>> observer.L.shape, observer.certified_decay_rate >= 10.0
    ((6, 2), True)
    """
    what = f"{model.system}: disturbance observer"
    vertices, Ae, Ce, W3 = _extended(model, W3)
    n_u = W3.shape[0]
    solver_options, retries = with_defaults(solver_options, retries)
    maximised = isinstance(decay_rate, str)
    if maximised:
        if decay_rate != "max":
            raise SolverError(f"{what}: decay_rate must be a number or 'max', got {decay_rate!r}")
        decay_rate = largest_decay_rate(model, W3, solver, solver_options, margin, retries)
        if decay_rate <= 0 or decay_rate < minimum_decay_rate:
            raise SolverError(
                f"{what}: the largest decay rate the LMI of Theorem 9 certifies is "
                f"{decay_rate:.4g}, below the minimum {minimum_decay_rate:g}"
            )

    def attainable_hint() -> str:
        attainable = largest_decay_rate(model, W3, solver, solver_options, margin, retries)
        return (
            f"the largest rate it certifies is {attainable:.4g} 1/s (bisection): lower the decay rate, or ask "
            "for decay_rate: max"
            if attainable > 0
            else "it certifies no rate: the disturbances are not observable from the measured outputs"
        )

    try:
        problem, L, Pv, certified, retried = _solve_rate(
            Ae, Ce, decay_rate, solver, solver_options, retries, margin, what
        )
    except SolverError as err:  # near or beyond the boundary the solver may fail instead of proving infeasibility
        raise SolverError(f"{err}, at decay rate {decay_rate:g}; the LMI of Theorem 9: {attainable_hint()}") from None
    if L is None:
        raise SolverError(
            f"{what}: the LMI of Theorem 9 is infeasible for decay rate {decay_rate:g}; {attainable_hint()}"
        )
    if certified < decay_rate:
        raise SolverError(
            f"{what}: the solver's point certifies decay rate {certified:.6g}, below the requested {decay_rate:g}"
        )
    B = model.B
    return DisturbanceObserver(
        vertices=vertices,
        Ae=Ae,
        Be=np.vstack([B, np.zeros((n_u, n_u))]),
        Ce=Ce,
        W3=np.array(W3),
        L=L,
        P=Pv,
        decay_rate=decay_rate,
        certified_decay_rate=certified,
        info={
            "status": problem.status,
            "iterations": problem.solver_stats.num_iters,
            "retries": retried,
            "cond_P": float(np.linalg.cond(Pv)),
            "maximised": maximised,
        },
    )


def system_observer(model: LPVModel, spec, synthesis=None, decay_rate=None) -> DisturbanceObserver:
    """The disturbance observer of a system: :func:`design_observer` with the system's
    static W3, decay rate and minimum decay rate, and the solver settings of a synthesis.

    Parameters
    ----------
    model : LPVModel
        The system's incremental embedding.
    spec : SystemSpec
        The system.
    synthesis : SynthesisSettings, optional
        Its solver, options and retries (default the shipped ones).
    decay_rate : float or "max", optional
        The decay rate (None: the system file's ``observer.decay_rate``).

    Returns
    -------
    DisturbanceObserver

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> system_observer(model, spec).decay_rate == spec.observer_decay_rate
    True
    """
    from ..model.settings import SynthesisSettings

    synthesis = synthesis or SynthesisSettings()
    return design_observer(
        model,
        spec.static_W3(),
        spec.observer_decay_rate if decay_rate is None else decay_rate,
        synthesis.solver,
        synthesis.solver_options,
        retries=synthesis.recovery.solver_retries,
        minimum_decay_rate=spec.observer_minimum_decay_rate,
    )
