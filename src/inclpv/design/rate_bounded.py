"""The induced L2 gain of an LPV system whose scheduling variables move at bounded rates:
a parameter-dependent Lyapunov function on a grid of the scheduling box (Wu, Yang, Packard
& Becker, "Induced L2-norm control for LPV systems with bounded parameter variation rates",
Int. J. Robust Nonlinear Control 6, 1996; the analysis of LPVTools' ``lpvnorm``).

With ``V = x' P(p) x`` and ``P(p) = sum_k f_k(p) P_k`` on basis functions f_k, the gain from w
to z is below γ for every trajectory with p(t) in the box and each ``dp_i/dt`` in
``[rate_lo_i, rate_hi_i]`` if, at every p and every vertex ν of the rate box,

    [[A(p)'P(p) + P(p)A(p) + sum_i ν_i ∂P/∂p_i(p),  P(p)B(p),  C(p)'],
     [B(p)'P(p),                                   -γ I,       D(p)'],
     [C(p),                                          D(p),     -γ I ]]  < 0,    P(p) > 0

(affine in ν, so the rate box's vertices suffice at each p; dV/dt + |z|²/γ - γ|w|² < 0 along
every such trajectory). The conditions are imposed at the points of a grid of the box and
checked at the points of a denser one (:attr:`RateBoundedGain.check_max_relative_eigenvalue`):
between grid points they are not guaranteed, as in LPVTools. With a constant basis the rates
do not enter, and on a grid that contains the box's vertices of a loop affine in p the result
is the constant-matrix certificate of :func:`~inclpv.design.analysis.certify_polytopic`; with
rate bounds ``[0, 0]`` every frozen point is certified separately by its own P(p), and γ
tends to the largest frozen H-infinity norm as the basis grows.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from ..errors import ConfigError, InfeasibleError, SolverError
from ..model.settings import SynthesisSettings
from .analysis import _starting_scalings, closed_loop_matrices, parameter_grid
from .synthesis import FIRST_SOLVE, _solve, refinement_reason

__all__ = ["Basis", "GriddedLPV", "RateBoundedGain", "rate_bounded_gain", "closed_loop_rate_bounded_gain"]

#: The LMI must lie this margin below zero (P(p) >= 0 then follows strictly: where P(p) x = 0,
#: x'(A'P + PA)x = 0 could not be negative).
LYAPUNOV_MARGIN = 1e-8
#: A point passes the check where the LMI's largest eigenvalue, relative to its largest entry,
#: is below this.
CHECK_TOLERANCE = 1e-6
#: The default check grid has this many points per variable for each point of the design grid.
CHECK_REFINEMENT = 2


@dataclass(frozen=True)
class Basis:
    """Scalar functions ``f_k(p)`` of a parameter-dependent Lyapunov matrix
    ``P(p) = sum_k f_k(p) P_k``, and their gradients.

    Parameters
    ----------
    names : tuple of str
        One name per function (for records and messages).
    values : callable
        ``p (n_p,) -> (K,)``.
    gradients : callable
        ``p (n_p,) -> (K, n_p)``: ``∂f_k/∂p_i``.

    Examples
    --------
    >>> basis = Basis.quadratic(["a", "b"])
    >>> basis.names
    ('1', 'a', 'b', 'a*a', 'a*b', 'b*b')
    >>> basis.values(np.array([2.0, 3.0])).tolist(), basis.gradients(np.array([2.0, 3.0]))[4].tolist()
    ([1.0, 2.0, 3.0, 4.0, 6.0, 9.0], [3.0, 2.0])

    User functions, e.g. of an angle (LPVTools users write ``basis(sin(p), cos(p))``):

    >>> trig = Basis(("1", "sin", "cos"), lambda p: np.array([1.0, np.sin(p[0]), np.cos(p[0])]),
    ...              lambda p: np.array([[0.0], [np.cos(p[0])], [-np.sin(p[0])]]))
    >>> trig.size
    3
    """

    names: tuple[str, ...]
    values: Callable[[np.ndarray], np.ndarray] = field(repr=False)
    gradients: Callable[[np.ndarray], np.ndarray] = field(repr=False)

    @property
    def size(self) -> int:
        """The number of functions K."""
        return len(self.names)

    @property
    def is_constant(self) -> bool:
        """Whether P does not depend on p (the one function 1)."""
        return self.names == ("1",)

    @classmethod
    def constant(cls, variables) -> Basis:
        """``P(p) = P_0``."""
        n_p = len(variables)
        return cls(("1",), lambda p: np.ones(1), lambda p: np.zeros((1, n_p)))

    @classmethod
    def affine(cls, variables) -> Basis:
        """``P(p) = P_0 + sum_i p_i P_i``."""
        n_p = len(variables)
        return cls(
            ("1", *variables),
            lambda p: np.concatenate([[1.0], np.asarray(p, float)]),
            lambda p: np.vstack([np.zeros((1, n_p)), np.eye(n_p)]),
        )

    @classmethod
    def quadratic(cls, variables) -> Basis:
        """The affine basis and every product ``p_i p_j`` (i <= j)."""
        n_p, pairs = len(variables), list(itertools.combinations_with_replacement(range(len(variables)), 2))

        def values(p):
            p = np.asarray(p, float)
            return np.concatenate([[1.0], p, [p[i] * p[j] for i, j in pairs]])

        def gradients(p):
            p = np.asarray(p, float)
            rows = [np.zeros(n_p), *np.eye(n_p)]
            for i, j in pairs:
                row = np.zeros(n_p)
                row[i] += p[j]
                row[j] += p[i]
                rows.append(row)
            return np.array(rows)

        return cls(("1", *variables, *(f"{variables[i]}*{variables[j]}" for i, j in pairs)), values, gradients)

    @classmethod
    def named(cls, name: str, variables) -> Basis:
        """``constant``, ``affine`` or ``quadratic`` by name."""
        makers = {"constant": cls.constant, "affine": cls.affine, "quadratic": cls.quadratic}
        if name not in makers:
            raise ConfigError(f"unknown Lyapunov basis {name!r}; expected one of {sorted(makers)} or a Basis")
        return makers[name](list(variables))


@dataclass(frozen=True)
class GriddedLPV:
    """An LPV system given by its frozen models on a tensor grid of the scheduling variables,
    as LPVTools' ``pss`` on an ``rgrid`` holds it (any dependence on p: cos p, tabulated data).
    Between grid points it is the multilinear interpolation of the matrices (exact at the points).

    Parameters
    ----------
    names : tuple of str
        The scheduling variables.
    axes : tuple of ndarray
        Each variable's grid values, strictly increasing.
    A, B, C, D : ndarray
        The matrices at the grid points, shape ``(*grid_shape, rows, columns)`` with
        ``grid_shape = tuple(len(axis) for axis in axes)`` (the first variable first).

    Examples
    --------
    A first-order system whose pole is ``-(2 + cos p)``, on 9 points of ``p`` in ``[0, 2 pi]``:

    >>> angle = np.linspace(0, 2 * np.pi, 9)
    >>> lpv = GriddedLPV.from_function(["p"], [angle], lambda p: (
    ...     [[-2.0 - np.cos(p[0])]], [[1.0]], [[1.0]], [[0.0]]))
    >>> lpv.points.shape, bool(lpv.matrices([angle[3]])[0][0, 0] == -2.0 - np.cos(angle[3]))
    ((9, 1), True)

    Its frozen gains ``1 / (2 + cos p)`` peak at 1 (p = pi), which a rate-bounded P(p) certifies:

    >>> result = rate_bounded_gain(lpv, lpv.points, rates=[[-1.0, 1.0]], variables=lpv.names)
    >>> round(result.gamma, 4), result.holds_on_check_grid
    (1.0, True)
    """

    names: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def __post_init__(self):
        shape = tuple(len(axis) for axis in self.axes)
        if len(self.names) != len(self.axes):
            raise ConfigError(f"gridded LPV system: {len(self.names)} names for {len(self.axes)} grid axes")
        for axis in self.axes:
            if axis.ndim != 1 or len(axis) < 1 or np.any(np.diff(axis) <= 0) or not np.isfinite(axis).all():
                raise ConfigError(f"gridded LPV system: a grid axis must be finite and strictly increasing, not {axis}")
        for label, matrix in zip("ABCD", (self.A, self.B, self.C, self.D)):
            if matrix.shape[: len(shape)] != shape or matrix.ndim != len(shape) + 2:
                raise ConfigError(
                    f"gridded LPV system: {label} has shape {matrix.shape}; expected {shape} + (rows, columns)"
                )
            if not np.isfinite(matrix).all():
                raise ConfigError(f"gridded LPV system: {label} is not finite at some grid point")
        n, m, q = self.A.shape[-1], self.B.shape[-1], self.C.shape[-2]
        if self.A.shape[-2] != n or self.B.shape[-2] != n or self.C.shape[-1] != n or self.D.shape[-2:] != (q, m):
            raise ConfigError(
                f"gridded LPV system: A {self.A.shape[-2:]}, B {self.B.shape[-2:]}, C {self.C.shape[-2:]}, "
                f"D {self.D.shape[-2:]} do not fit together"
            )

    @classmethod
    def from_function(cls, names, axes, function) -> GriddedLPV:
        """The frozen models ``function(p) -> (A, B, C, D)`` at every point of the grid ``axes``."""
        axes = tuple(np.asarray(axis, dtype=float) for axis in axes)
        shape = tuple(len(axis) for axis in axes)
        frozen = [
            tuple(np.atleast_2d(np.asarray(m, dtype=float)) for m in function(np.array(p)))
            for p in itertools.product(*axes)
        ]
        stacked = [np.array([f[k] for f in frozen]) for k in range(4)]
        return cls(tuple(names), axes, *(m.reshape(*shape, *m.shape[1:]) for m in stacked))

    @property
    def points(self) -> np.ndarray:
        """Every grid point, shape ``(N, n_p)`` (the first variable slowest)."""
        return np.array(list(itertools.product(*self.axes)), dtype=float).reshape(-1, len(self.axes))

    def matrices(self, p) -> tuple:
        """``(A, B, C, D)`` at p: multilinear interpolation in the grid cell that holds p; a p
        outside the grid is refused."""
        p = np.asarray(p, dtype=float).reshape(len(self.axes))
        corners, weights = [], []
        for value, axis in zip(p, self.axes):
            if not axis[0] - 1e-12 * max(1.0, abs(axis[0])) <= value <= axis[-1] + 1e-12 * max(1.0, abs(axis[-1])):
                raise ConfigError(f"gridded LPV system: p = {p.tolist()} lies outside the grid")
            if len(axis) == 1:
                corners.append((0, 0))
                weights.append(1.0)
                continue
            k = int(np.clip(np.searchsorted(axis, value, side="right") - 1, 0, len(axis) - 2))
            corners.append((k, k + 1))
            weights.append(float((value - axis[k]) / (axis[k + 1] - axis[k])))
        result = [0.0, 0.0, 0.0, 0.0]
        for choice in itertools.product((0, 1), repeat=len(self.axes)):
            weight = np.prod([w if c else 1.0 - w for c, w in zip(choice, weights)])
            if weight == 0:
                continue
            index = tuple(corner[c] for corner, c in zip(corners, choice))
            for k, matrix in enumerate((self.A, self.B, self.C, self.D)):
                result[k] = result[k] + weight * matrix[index]
        return tuple(result)

    __call__ = matrices


@dataclass(frozen=True)
class RateBoundedGain:
    """The result of :func:`rate_bounded_gain`.

    Parameters
    ----------
    gamma : float
        The L2-gain bound certified on the grid.
    P : ndarray, shape (K, n, n)
        The Lyapunov coefficients ``P_k``.
    basis : Basis
    rates : ndarray, shape (n_p, 2) or None
        The rate intervals (None: unbounded, constant P).
    grid, check_grid : ndarray, shape (N, n_p)
        Where the LMIs were imposed, and the denser grid they were checked on.
    check_max_relative_eigenvalue : float
        The largest eigenvalue of the LMIs (over the check grid and the rate vertices, relative
        to each LMI's largest entry; negative: they hold there), ``inf`` if P(p) is not
        positive definite at a check point.
    gamma_check : float
        The least γ with which the same P(p) satisfies the LMIs at every check point and rate
        vertex (at least ``gamma``; ``inf`` where no γ does): the bound the denser grid supports.
    solves : list of dict
        The solver records.

    Examples
    --------
    See :func:`rate_bounded_gain`.
    """

    gamma: float
    P: np.ndarray
    basis: Basis
    rates: np.ndarray | None
    grid: np.ndarray
    check_grid: np.ndarray
    check_max_relative_eigenvalue: float
    gamma_check: float
    solves: list

    @property
    def holds_on_check_grid(self) -> bool:
        """Whether the certificate passed the check on the denser grid."""
        return self.check_max_relative_eigenvalue <= CHECK_TOLERANCE

    def lyapunov(self, p) -> np.ndarray:
        """``P(p)``."""
        return np.tensordot(self.basis.values(np.asarray(p, float)), self.P, axes=1)

    def lyapunov_rate(self, p, rate) -> np.ndarray:
        """``dP/dt = sum_i rate_i ∂P/∂p_i`` at p."""
        return np.tensordot(self.basis.gradients(np.asarray(p, float)) @ np.asarray(rate, float), self.P, axes=1)


def _rate_vertices(rates, n_p: int) -> np.ndarray:
    """The vertices of the rate box (one zero rate where rates are unbounded: P is constant)."""
    if rates is None:
        return np.zeros((1, n_p))
    return np.array(list(itertools.product(*rates)), dtype=float).reshape(-1, n_p)


def _check_rates(rates, n_p: int, basis: Basis):
    if rates is None:
        if not basis.is_constant:
            raise ConfigError(
                "a parameter-dependent Lyapunov matrix needs rate bounds: with unbounded rates dP/dt is "
                "unbounded; give rates, or basis='constant'"
            )
        return None
    rates = np.asarray(rates, dtype=float)
    if rates.shape != (n_p, 2) or not np.isfinite(rates).all() or np.any(rates[:, 0] > rates[:, 1]):
        raise ConfigError(
            f"rates must be one finite interval [lower, upper] (lower <= upper) per scheduling variable "
            f"({n_p}), not {rates.tolist()}"
        )
    return rates


def bounded_rate_lmi(A, B, C, D, P, P_rate, gamma):
    """``[[A'P + PA + dP/dt, PB, C'], [B'P, -γI, D'], [C, D, -γI]]`` (numpy or cvxpy, symmetrised)."""
    nw, nz = B.shape[1], C.shape[0]
    stack = cp.bmat if isinstance(P, cp.Expression) else np.block
    lmi = stack(
        [
            [A.T @ P + P @ A + P_rate, P @ B, C.T],
            [B.T @ P, -gamma * np.eye(nw), D.T],
            [C, D, -gamma * np.eye(nz)],
        ]
    )
    return (lmi + lmi.T) / 2


def _solve_once(frozen, grid, vertices, basis: Basis, T, settings: SynthesisSettings, what: str):
    """One minimisation of γ with ``P_k = T^-T Ps_k T^-1`` and each LMI's state block
    congruence-scaled by T (T = I first, then from the last point's P at the grid's centre)."""
    n = frozen[0][0].shape[0]
    scaled = [cp.Variable((n, n), symmetric=True) for _ in range(basis.size)]
    Ti = np.linalg.inv(T)
    P_k = [Ti.T @ s @ Ti for s in scaled]
    gamma = cp.Variable(nonneg=True)
    constraints = []
    for p, (A, B, C, D) in zip(grid, frozen):
        f, gradient = basis.values(p), basis.gradients(p)
        P = sum(f[k] * P_k[k] for k in range(basis.size))
        constraints.append(T.T @ P @ T >> 0)
        congruence = np.block(
            [
                [T, np.zeros((n, B.shape[1] + C.shape[0]))],
                [np.zeros((B.shape[1] + C.shape[0], n)), np.eye(B.shape[1] + C.shape[0])],
            ]
        )
        for rate in vertices:
            slope = gradient @ rate
            P_rate = sum((slope[k] * P_k[k] for k in range(basis.size) if slope[k] != 0), start=np.zeros((n, n)))
            lmi = congruence.T @ bounded_rate_lmi(A, B, C, D, P, P_rate, gamma) @ congruence
            constraints.append((lmi + lmi.T) / 2 << -LYAPUNOV_MARGIN * np.eye(lmi.shape[0]))
    record = _solve(cp.Problem(cp.Minimize(gamma), constraints), settings, f"{what}: minimising gamma")
    return record, float(gamma.value), np.array([(m.value + m.value.T) / 2 for m in P_k])


def _worst(frozen, grid, vertices, basis: Basis, P, gamma: float) -> float:
    """The largest relative eigenvalue of the LMIs at the points of ``grid`` (``inf`` where
    P(p) is not positive definite), each measured in the coordinates in which P(p) is the
    identity (``T' P(p) T = I``): entries of very different size cannot hide a violation
    behind the relative tolerance."""
    worst = -np.inf
    for p, (A, B, C, D) in zip(grid, frozen):
        Pp = np.tensordot(basis.values(p), P, axes=1)
        try:
            T = np.linalg.inv(np.linalg.cholesky((Pp + Pp.T) / 2)).T
        except np.linalg.LinAlgError:
            return float("inf")
        Ti = np.linalg.inv(T)
        a, b, c = Ti @ A @ T, Ti @ B, C @ T  # the loop in coordinates x = T xs
        identity = np.eye(len(Pp))
        for rate in vertices:
            rate_term = T.T @ np.tensordot(basis.gradients(p) @ rate, P, axes=1) @ T
            lmi = bounded_rate_lmi(a, b, c, D, identity, rate_term, gamma)
            worst = max(worst, np.linalg.eigvalsh(lmi)[-1] / max(1.0, np.abs(lmi).max()))
    return float(worst)


def _default_check_grid(grid: np.ndarray, points: int) -> np.ndarray:
    return parameter_grid(grid.min(axis=0), grid.max(axis=0), points)


def rate_bounded_gain(
    system,
    grid,
    rates=None,
    basis: str | Basis = "affine",
    variables=None,
    check_grid=None,
    settings: SynthesisSettings | None = None,
    what: str = "rate-bounded gain",
) -> RateBoundedGain:
    """The least γ of the bounded-rate LMIs (module docstring) on ``grid``, checked on a denser grid.

    Parameters
    ----------
    system : callable
        ``p (n_p,) -> (A, B, C, D)``: the frozen LPV system, e.g. a closed loop
        (:func:`closed_loop_rate_bounded_gain`).
    grid : array_like, shape (N, n_p)
        The points where the LMIs are imposed (:func:`~inclpv.design.analysis.parameter_grid`).
    rates : array_like, shape (n_p, 2), optional
        ``[lower, upper]`` of each ``dp_i/dt``; None: unbounded (only ``basis='constant'``).
    basis : {"constant", "affine", "quadratic"} or Basis
        The functions of P(p).
    variables : sequence of str, optional
        Names of the scheduling variables (for the basis' names); p1, p2, ... by default.
    check_grid : array_like, shape (M, n_p), optional
        Where the result is checked; by default a tensor grid with about twice the points of
        ``grid`` per variable over its bounding box.
    settings : SynthesisSettings, optional
        The solver and its options.
    what : str
        What the messages name.

    Returns
    -------
    RateBoundedGain

    Raises
    ------
    ConfigError
        Malformed rates, a non-constant basis without rate bounds, an empty grid.
    InfeasibleError, SolverError
        The LMIs have no solution on the grid (e.g. an unstable frozen point), or the solver failed.

    Examples
    --------
    An oscillator whose stiffness ``1 + p`` varies on [0, 3], its input the force and its
    output the velocity: every frozen point has the H-infinity norm 2 (1 / damping), but no
    constant P proves the loop stable for arbitrarily fast stiffness changes. At rates up to
    0.1 /s an affine P(p) certifies a gain near 2:

    >>> def oscillator(p):
    ...     return (np.array([[0.0, 1.0], [-1.0 - p[0], -0.5]]), np.array([[0.0], [1.0]]),
    ...             np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> grid = np.linspace(0, 3, 7)[:, None]
    >>> rate_bounded_gain(oscillator, grid, basis="constant")
    Traceback (most recent call last):
    ...
    inclpv.errors.InfeasibleError: rate-bounded gain: minimising gamma: the LMIs are infeasible ...
    >>> slow = rate_bounded_gain(oscillator, grid, rates=[[-0.1, 0.1]], basis="affine")
    >>> round(slow.gamma, 2), slow.holds_on_check_grid
    (2.21, True)
    """
    settings = SynthesisSettings() if settings is None else settings
    grid = np.atleast_2d(np.asarray(grid, dtype=float))
    if grid.size == 0:
        raise ConfigError(f"{what}: the grid has no points")
    n_p = grid.shape[1]
    variables = [f"p{i + 1}" for i in range(n_p)] if variables is None else list(variables)
    basis = Basis.named(basis, variables) if isinstance(basis, str) else basis
    rates = _check_rates(rates, n_p, basis)
    vertices = _rate_vertices(rates, n_p)
    frozen = [tuple(np.asarray(m, dtype=float) for m in system(p)) for p in grid]
    best, solves, failures = None, [], []
    for start, scaling in _starting_scalings(frozen):
        try:
            T = scaling()
        except np.linalg.LinAlgError as err:
            failures.append(f"from {start}: no such scaling ({err})")
            continue
        try:
            best = _refined(frozen, grid, vertices, basis, T, settings, what, solves, start)
        except SolverError as err:
            if isinstance(err, InfeasibleError):
                raise
            failures.append(f"from {start}: {err}")
            continue
        break
    if best is None:
        raise SolverError(f"{what}: no point passed the LMI check ({'; '.join(failures)})")
    if check_grid is None:
        check_grid = _default_check_grid(grid, CHECK_REFINEMENT * _points_per_axis(grid) - 1)
    check = np.atleast_2d(np.asarray(check_grid, dtype=float))
    loops = [tuple(np.asarray(m, float) for m in system(p)) for p in check]
    worst = _worst(loops, check, vertices, basis, best[1], best[0])
    gamma_check = _least_gamma(loops, check, vertices, basis, best[1], best[0]) if worst > CHECK_TOLERANCE else best[0]
    return RateBoundedGain(best[0], best[1], basis, rates, grid, check, worst, gamma_check, solves)


#: The bisection of :func:`_least_gamma` stops at this relative width.
GAMMA_CHECK_RTOL = 1e-6


def _least_gamma(frozen, grid, vertices, basis: Basis, P, gamma: float) -> float:
    """The least γ' >= γ with which the fixed P(p) passes the check at every point of ``grid``
    (bisection; the LMI is monotone in γ'), ``inf`` where even a large γ' does not."""

    def passes(value):
        return _worst(frozen, grid, vertices, basis, P, value) <= CHECK_TOLERANCE

    upper = 2.0 * gamma
    while not passes(upper):
        upper *= 2.0
        if upper > 1e6 * gamma:
            return float("inf")
    lower = gamma
    while upper - lower > GAMMA_CHECK_RTOL * upper:
        middle = 0.5 * (lower + upper)
        lower, upper = (lower, middle) if passes(middle) else (middle, upper)
    return float(upper)


def _refined(frozen, grid, vertices, basis: Basis, T, settings, what: str, solves: list, start: str):
    """γ minimised from the coordinates T, re-posed where the P(p) at the grid's centre is the
    identity while :func:`~inclpv.design.synthesis.refinement_reason` gives a reason: the best
    checked (γ, P_k)."""
    best, previous, reason = None, None, FIRST_SOLVE
    for _ in range(settings.max_refinements + 1):
        try:
            record, gamma, P = _solve_once(frozen, grid, vertices, basis, T, settings, what)
        except SolverError:
            if best is None:
                raise
            break
        checked = _worst(frozen, grid, vertices, basis, P, gamma) <= CHECK_TOLERANCE
        solves.append(record | {"gamma": gamma, "checked": checked, "reason": reason, "start": start})
        if checked and (best is None or gamma < best[0]):
            best = (gamma, P)
        reason = refinement_reason(solves[-1], previous, settings.improvement_tolerance)
        if reason is None:
            break
        previous = gamma
        try:  # the next solve's P(centre) near the identity
            T = np.linalg.inv(np.linalg.cholesky(np.tensordot(basis.values(grid.mean(axis=0)), P, axes=1))).T
        except np.linalg.LinAlgError:
            break
    if best is None:
        raise SolverError(f"{what}: no solver point passed the LMI check; gammas: {[s['gamma'] for s in solves]}")
    return best


def _points_per_axis(grid: np.ndarray) -> int:
    return max(len(np.unique(grid[:, i])) for i in range(grid.shape[1]))


def closed_loop_rate_bounded_gain(
    plant, controller, rates=None, basis: str | Basis = "affine", points: int = 5, check_grid=None, settings=None
) -> RateBoundedGain:
    """:func:`rate_bounded_gain` of the closed loop of ``plant`` (a
    :class:`~inclpv.design.generalized_plant.GeneralizedPlant`) and ``controller`` on a grid of
    ``points`` per variable of the plant's box (its vertices included), the scheduling
    variables named as the plant's.

    Parameters
    ----------
    plant : GeneralizedPlant
        The generalized plant.
    controller : Controller
        An LPV controller of it (e.g. :func:`~inclpv.synthesize`'s).
    rates : array_like, shape (n_p, 2), optional
        As for :func:`rate_bounded_gain`.
    basis : {"constant", "affine", "quadratic"} or Basis
        The functions of P(p).
    points : int
        Grid points per scheduling variable.
    check_grid : array_like, optional
        As for :func:`rate_bounded_gain`.
    settings : SynthesisSettings, optional
        The solver and its options.

    Returns
    -------
    RateBoundedGain

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> plant = inclpv.build_generalized_plant(spec, model)
    >>> design = inclpv.synthesize(plant)
    >>> certificate = closed_loop_rate_bounded_gain(plant, design.controller, basis="constant", points=3)
    >>> bool(certificate.gamma <= design.gamma * (1 + 1e-6))
    True
    """
    grid = parameter_grid(*plant.box, points)
    return rate_bounded_gain(
        lambda p: closed_loop_matrices(plant, controller, p),
        grid,
        rates=rates,
        basis=basis,
        variables=plant.scheduling_names,
        check_grid=check_grid,
        settings=settings,
        what=f"{plant.system} ({plant.kind}): rate-bounded gain",
    )
