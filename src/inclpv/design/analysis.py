"""Independent certificates of a delivered LPV controller, and the frozen-parameter
lower bound on gamma.

Independent of the synthesis code path: the closed loops are formed by python-control's
``lft``, not by the synthesis formulas.

1. :func:`certify_polytopic`: the closed-loop L2-gain analysis LMI with one constant
   Lyapunov matrix over all vertices, in the dual form (``Q = P^-1``), which solves
   reliably on these loops (docs/explanation/synthesis.md): ``gamma_certified``.
2. :func:`frozen_gains`: the frozen-parameter closed-loop H-infinity norm on a grid of P
   (of a discrete controller, the ℓ2 norm of the discrete frozen loop); every frozen loop
   must be stable, and the maximum ``gamma_frozen_max`` is a lower bound of any L2 gain
   over P.
3. :func:`frozen_lti_lower_bound`: the optimal LTI gamma (python-control ``hinfsyn``,
   slycot) at each frozen p, maximised over the grid: ``gamma_lti_lower``. No LPV
   controller can do better.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import control as ct
import cvxpy as cp
import numpy as np
from scipy.linalg import matrix_balance

from ..errors import ConfigError, SolverError
from .generalized_plant import GeneralizedPlant
from .solvers import solve_with_retry, with_defaults

__all__ = [
    "Certificate",
    "FrozenGains",
    "LTILowerBound",
    "SampledDataGains",
    "sampled_data_gain",
    "sampled_data_gains",
    "sampled_data_lifting",
    "closed_loop",
    "closed_loop_matrices",
    "bounded_real_lmi",
    "certify_polytopic",
    "frozen_gains",
    "frozen_lti_lower_bound",
    "discrete_lti_optimum",
    "parameter_grid",
]


#: Tensor grids up to this many scheduling variables; beyond, the vertices plus random points.
TENSOR_GRID_MAX_VARIABLES = 2


def parameter_grid(lower, upper, points: int, sampled: int = 64, seed: int = 0) -> np.ndarray:
    """Frozen points of the box P: a tensor grid with ``points`` per (non-degenerate)
    scheduling variable for up to two variables; for more, the ``2**n_p`` vertices plus
    ``sampled`` seeded uniform points of P (a tensor grid would grow as points**n_p).

    Parameters
    ----------
    lower, upper : array_like, shape (n_p,)
        The box P.
    points : int
        Points per variable of the tensor grid.
    sampled : int
        Random points beside the vertices for n_p > 2.
    seed : int
        Seed of those points.

    Returns
    -------
    ndarray, shape (N, n_p)
        The frozen points.

    Examples
    --------
    >>> parameter_grid([0.0], [2.0], 3).ravel().tolist()
    [0.0, 1.0, 2.0]
    >>> parameter_grid([0, 0, 0], [1, 1, 1], 5, sampled=4).shape  # 8 vertices + 4 points
    (12, 3)
    """
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    if len(lower) <= TENSOR_GRID_MAX_VARIABLES:
        axes = [np.array([lo]) if lo == hi else np.linspace(lo, hi, points) for lo, hi in zip(lower, upper)]
        return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(axes))
    from ..model.embedding import box_vertices

    rng = np.random.default_rng(seed)
    return np.vstack([box_vertices(lower, upper), lower + (upper - lower) * rng.random((sampled, len(lower)))])


def closed_loop(plant: GeneralizedPlant, controller, p) -> ct.StateSpace:
    """The frozen closed loop ``F_l(P(p), K(p))`` from w = (r, d_i) to z = (z1, z2)."""
    K = controller.at(p)
    try:
        return plant.at(p).lft(K, nu=plant.n_u, ny=plant.n_y)
    except ValueError as err:
        # python-control's rank test of [[I, -D_yu], [-D_k, I]] says so; any other error keeps its own cause
        ill_posed = "well-posed" in str(err)
        raise SolverError(
            f"{plant.system} ({plant.kind}): the closed loop at p = {np.asarray(p).tolist()}: {err}"
            + (f" (the controller's feedthrough reaches {np.abs(K.D).max():.3g})" if ill_posed else "")
        ) from err


def closed_loop_matrices(plant: GeneralizedPlant, controller, p):
    """``(A, B, C, D)`` of :func:`closed_loop`; the state is col(plant state, controller state)."""
    cl = closed_loop(plant, controller, p)
    return tuple(np.asarray(m, dtype=float) for m in (cl.A, cl.B, cl.C, cl.D))


def bounded_real_lmi(A, B, C, D, P, gamma):
    """``[[A'P + PA, PB, C'], [B'P, -gamma I, D'], [C, D, -gamma I]]`` (symmetrised)."""
    nw, nz = B.shape[1], C.shape[0]
    lmi = np.block([[A.T @ P + P @ A, P @ B, C.T], [B.T @ P, -gamma * np.eye(nw), D.T], [C, D, -gamma * np.eye(nz)]])
    return (lmi + lmi.T) / 2


def _dual_lmi(A, B, C, D, Q, gamma):
    """The dual bounded-real block in ``Q = P^-1`` (cvxpy or numpy)."""
    nw, nz = B.shape[1], C.shape[0]
    stack = cp.bmat if isinstance(Q, cp.Expression) else np.block
    return stack([[A @ Q + Q @ A.T, B, Q @ C.T], [B.T, -gamma * np.eye(nw), D.T], [C @ Q, D, -gamma * np.eye(nz)]])


#: Regularisation of the controllability-Gramian start of the certificate, relative to I.
GRAMIAN_REGULARISATION = 1e-6


def _starting_scalings(loops) -> list[tuple[str, object]]:
    """Closed-loop coordinates to pose the first analysis LMI in: scipy's ``matrix_balance``
    of the vertex matrices, then (computed only if needed) the Cholesky factor of the
    the sum of the vertex loops' controllability Gramians, which is near a solution Q when
    the loop's states span many orders of magnitude."""
    from scipy.linalg import solve_continuous_lyapunov

    def balance():
        _, (scale, _) = matrix_balance(np.max([np.abs(a) for a, *_ in loops], axis=0), permute=False, separate=True)
        return np.diag(scale)

    def gramian():
        W = sum(solve_continuous_lyapunov(A, -B @ B.T - GRAMIAN_REGULARISATION * np.eye(len(A))) for A, B, *_ in loops)
        return np.linalg.cholesky(_sym(W))

    return [("matrix_balance", balance), ("controllability_gramian", gramian)]


def _given_start(lyapunov, n: int) -> list[tuple[str, object]]:
    """The coordinates of a given closed-loop storage matrix P (``Q = P^-1`` the identity)."""
    if lyapunov is None:
        return []
    P = np.asarray(lyapunov, dtype=float)
    if P.shape != (n, n):
        raise ConfigError(f"certify_polytopic: lyapunov has shape {P.shape}; the closed loop has {n} states")
    return [("given_lyapunov", lambda: np.linalg.cholesky(_sym(np.linalg.inv(P))))]


@dataclass(frozen=True)
class Certificate:
    """The closed-loop L2-gain certificate of :func:`certify_polytopic`: one ``Q > 0`` that
    satisfies the dual bounded-real LMI at every vertex of P with ``gamma_certified``.

    Parameters
    ----------
    gamma_certified : float
        The certified L2-gain bound.
    status : str
        The solver's status at the returned point.
    max_relative_eigenvalue : float
        The largest eigenvalue of the vertex LMIs at the point, relative to their scale.
    min_eig_Q, cond_Q : float
        The smallest eigenvalue and the condition number of ``Q``.
    Q : ndarray
        The certificate, in the closed loop's coordinates (plant state, controller state).
    start : str
        The starting scaling the point was found from.
    gamma_history : list of float
        Every solve's gamma.
    starts : list of dict
        Each starting scaling tried, with its solver failures.
    retries : int
        The re-solves of solves that the solver ended in error.
    seconds : float
        The wall time.
    solver_seconds : float
        The solver's own time, summed over the solves (the rest: cvxpy's compilation, the
        checks).

    Examples
    --------
    See :func:`certify_polytopic`.
    """

    gamma_certified: float
    status: str
    max_relative_eigenvalue: float
    min_eig_Q: float
    cond_Q: float
    Q: np.ndarray
    start: str
    gamma_history: list
    starts: list
    retries: int
    seconds: float
    solver_seconds: float = 0.0

    def record(self) -> dict:
        """Everything but ``Q``, for an artifact's record (JSON)."""
        return {name: value for name, value in self.__dict__.items() if name != "Q"}


def certify_polytopic(
    plant: GeneralizedPlant,
    controller,
    *,
    solver: str = "CLARABEL",
    solver_options=None,
    tolerance: float = 1e-6,
    margin: float = 1e-9,
    iterations: int = 6,
    retries=None,
    lyapunov=None,
) -> Certificate:
    """Minimise gamma such that one ``Q > 0`` satisfies the dual bounded-real LMI at every
    vertex of P; the closed loop is affine in p (constant B_u, C_y), so the vertex LMIs
    certify the whole box. Each re-solve is posed in closed-loop coordinates in which the
    previous Q is the identity (``x = L x_new``, ``Q = L L'``), starting from scipy's
    ``matrix_balance`` scaling (and, if no point passes from there, from the sum of the
    vertex loops' controllability Gramians); the best point that passes the eigenvalue check
    counts. The re-solves stop at the first passing point that improves on the best one by
    less than ``tolerance`` (relative): gamma has converged to the accuracy asked for, and
    further re-solves only move it within the solver's own gap.

    With ``lyapunov``, a storage matrix that satisfies the LMI of this loop at some gamma
    (the synthesis' :attr:`~inclpv.design.synthesis.SynthesisResult.closed_loop_lyapunov`),
    the first solve is posed in the coordinates in which its inverse is the identity: the
    LMIs are then well scaled and a passing point the solver calls optimal ends the
    certificate in one solve. Only the coordinates come from it: Q is the solver's, and the
    check uses the closed loop of ``plant`` and ``controller`` alone.

    Parameters
    ----------
    plant : GeneralizedPlant
        The generalized plant the controller was designed on.
    controller : LPVController
        The affine controller.
    solver : str
        A cvxpy solver name.
    solver_options : dict, optional
        Its options; default the synthesis' (``SynthesisSettings().solver_options``).
    tolerance : float
        The largest relative eigenvalue of the LMI accepted at the returned point, and the
        relative improvement of gamma below which the re-solves stop
        (``analysis.certificate_tolerance``).
    margin : float
        Strictness margin of ``Q > 0``.
    iterations : int
        The most re-solves in the rescaled coordinates.
    retries : sequence of dict, optional
        Option sets for the re-solves of a solve the solver ends in error
        (:func:`~inclpv.design.solvers.solve_with_retry`); default ``synthesis.recovery.solver_retries``.
    lyapunov : ndarray, optional
        A closed-loop storage matrix ``P`` (``x_cl' P x_cl``; the state: plant state, then
        controller state) whose coordinates the first solve is posed in.

    Returns
    -------
    Certificate
        ``gamma_certified``, the certificate ``Q`` and how it was found.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> gp = inclpv.build_generalized_plant(spec, model)
    >>> result = inclpv.synthesize(gp)
    >>> certificate = certify_polytopic(gp, result.controller)
    >>> result.gamma_opt <= certificate.gamma_certified <= result.gamma
    True

    From the synthesis' closed-loop Lyapunov matrix, in one solve, to the same gamma:

    >>> seeded = certify_polytopic(gp, result.controller, lyapunov=result.closed_loop_lyapunov)
    >>> len(seeded.gamma_history), abs(seeded.gamma_certified / certificate.gamma_certified - 1) < 1e-6
    (1, True)
    """
    solver_options, retries = with_defaults(solver_options, retries)
    loops = [closed_loop_matrices(plant, controller, v) for v in plant.vertices]
    n = loops[0][0].shape[0]
    best, history, starts, retried, start = None, [], [], 0, time.perf_counter()
    solver_seconds = 0.0
    for name, scaling in _given_start(lyapunov, n) + _starting_scalings(loops):
        failures = []
        try:
            T = scaling()
        except np.linalg.LinAlgError as err:
            starts.append({"start": name, "failures": [f"no such scaling: {err}"]})
            continue
        for _ in range(iterations):
            Ti = np.linalg.inv(T)
            scaled = [(Ti @ A @ T, Ti @ B, C @ T, D) for A, B, C, D in loops]
            Q = cp.Variable((n, n), symmetric=True)
            gamma = cp.Variable(nonneg=True)
            constraints = [Q >> margin * np.eye(n)]
            for A, B, C, D in scaled:
                lmi = _dual_lmi(A, B, C, D, Q, gamma)
                constraints.append((lmi + lmi.T) / 2 << -margin * np.eye(lmi.shape[0]))
            problem = cp.Problem(cp.Minimize(gamma), constraints)
            try:
                retried += solve_with_retry(problem, solver, solver_options, retries)
            except cp.error.SolverError as err:
                failures.append(f"solver {solver} failed: {err}")
                break
            solver_seconds += problem.solver_stats.solve_time or 0.0
            if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
                failures.append(f"solver status {problem.status!r}")
                break
            g = float(gamma.value)
            Qv = T @ _sym(Q.value) @ T.T  # back to the original closed-loop coordinates
            worst = max(
                np.linalg.eigvalsh(_sym(m))[-1] / max(1.0, np.abs(m).max())
                for m in (_dual_lmi(A, B, C, D, Qv, g) for A, B, C, D in loops)
            )
            q_min = float(np.linalg.eigvalsh(Qv)[0])
            history.append(g)
            passes = worst <= tolerance and q_min > 0
            converged = passes and (
                (best is not None and g > best["gamma_certified"] * (1 - tolerance))
                or (name == "given_lyapunov" and not history[:-1] and problem.status == cp.OPTIMAL)
            )
            if passes and (best is None or g < best["gamma_certified"]):  # the best point so far
                best = {
                    "gamma_certified": g,
                    "status": problem.status,
                    "max_relative_eigenvalue": float(worst),
                    "min_eig_Q": q_min,
                    "cond_Q": float(np.linalg.cond(Qv)),
                    "Q": Qv,
                    "start": name,
                }
            if converged:
                break
            try:
                T = np.linalg.cholesky(Qv)
            except np.linalg.LinAlgError:
                break
        starts.append({"start": name, "failures": failures})
        if best is not None:
            break
    if best is None:
        tried = "; ".join(f"from {s['start']}: {', '.join(s['failures']) or 'no point passed'}" for s in starts)
        raise SolverError(
            f"{plant.system} ({plant.kind}): the closed-loop analysis LMI gave no point that passes "
            f"the eigenvalue check (gammas tried: {history}; {tried})"
        )
    return Certificate(
        **best,
        gamma_history=history,
        starts=starts,
        retries=retried,
        seconds=time.perf_counter() - start,
        solver_seconds=solver_seconds,
    )


def _sym(m):
    return (m + m.T) / 2


@dataclass(frozen=True)
class FrozenGains:
    """The frozen-parameter closed-loop gains of a controller on a grid of P
    (:func:`frozen_gains`).

    Parameters
    ----------
    grid : ndarray, shape (N, n_p)
        The frozen points.
    gains : ndarray, shape (N,)
        The H-infinity (continuous) or ℓ2 (discrete) norm of each frozen closed loop; inf
        where it is unstable.
    stable : ndarray of bool, shape (N,)
        Whether each frozen loop is stable.
    spectral_abscissa : ndarray, shape (N,)
        The largest real part of the frozen loop's poles, in 1/s (of a discrete loop:
        ``log|z| / dt`` of its largest pole, the continuous-time equivalent); negative where
        stable.
    dt : float
        The closed loop's sampling time (0 in continuous time).

    Examples
    --------
    See :func:`frozen_gains`.
    """

    grid: np.ndarray
    gains: np.ndarray
    stable: np.ndarray
    spectral_abscissa: np.ndarray
    dt: float = 0.0

    @property
    def gamma_frozen_max(self) -> float:
        """The largest frozen gain: a lower bound of any L2 gain over P."""
        return float(self.gains.max())

    @property
    def p_worst(self) -> list[float]:
        """The grid point of the largest frozen gain."""
        return self.grid[int(np.argmax(self.gains))].tolist()

    @property
    def all_stable(self) -> bool:
        return bool(self.stable.all())

    def to_frame(self):
        """One row per grid point: ``p0 ... p{n_p-1}``, ``gain``, ``stable``, ``spectral_abscissa``."""
        import pandas as pd

        frame = pd.DataFrame(np.atleast_2d(self.grid), columns=[f"p{i}" for i in range(np.shape(self.grid)[-1])])
        return frame.assign(gain=self.gains, stable=self.stable, spectral_abscissa=self.spectral_abscissa)


def frozen_gains(plant: GeneralizedPlant, controller, grid: np.ndarray) -> FrozenGains:
    """Frozen-parameter closed-loop gains on a grid of P (python-control), in the
    controller's time domain (its ``dt``, :class:`~inclpv.design.controller.Controller`).

    A continuous controller closes the loop with the plant frozen at each point: the
    H-infinity norms, whose maximum is a lower bound of any L2 gain over P. A discrete
    controller closes it with the plant frozen and discretized at ``dt``: by the zero-order
    hold if the controller was designed at ``dt`` (the plant of that design), else by Tustin
    (which keeps the plant's frequency response, warped): an indicator of what sampling does
    to the design, not a sampled-data gain (that would keep the plant and its weights
    continuous: :func:`sampled_data_gain`).

    Parameters
    ----------
    plant : GeneralizedPlant
        The continuous generalized plant.
    controller : Controller
        Any LPV controller: continuous, discretized or designed at a sampling time.
    grid : ndarray, shape (N, n_p)
        Frozen points, e.g. :func:`parameter_grid`.

    Returns
    -------
    FrozenGains

    Raises
    ------
    SolverError
        A frozen closed loop that python-control cannot form (an ill-posed feedback).

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> gp = inclpv.build_generalized_plant(spec, model)
    >>> result = inclpv.synthesize(gp)
    >>> gains = frozen_gains(gp, result.controller, parameter_grid([0.0], [2.0], 5))
    >>> gains.all_stable, gains.gamma_frozen_max <= result.gamma
    (True, True)

    Sampled fast, the discrete loop's gains approach the continuous ones:

    >>> fine = frozen_gains(gp, result.controller.discretize(1e-4), parameter_grid([0.0], [2.0], 3))
    >>> continuous = frozen_gains(gp, result.controller, parameter_grid([0.0], [2.0], 3))
    >>> fine.dt, bool(abs(fine.gamma_frozen_max / continuous.gamma_frozen_max - 1) < 0.01)
    (0.0001, True)
    """
    grid = np.atleast_2d(grid)
    dt = float(controller.dt)
    gains, stable, abscissa = [], [], []
    for p in grid:
        if dt == 0:
            cl = closed_loop(plant, controller, p)
            largest = float(cl.poles().real.max())
        else:
            cl = _discrete_closed_loop(plant, controller, p)
            largest = float(np.log(max(np.abs(cl.poles()).max(), np.finfo(float).tiny)) / dt)
        abscissa.append(largest)
        stable.append(largest < 0)
        gains.append(float(ct.linfnorm(cl, tol=1e-8)[0]) if stable[-1] else np.inf)
    return FrozenGains(grid, np.array(gains), np.array(stable), np.array(abscissa), dt)


def _discrete_closed_loop(plant: GeneralizedPlant, controller, p) -> ct.StateSpace:
    """The plant frozen at p and discretized at the controller's ``dt`` (zero-order hold for a
    design at that sampling time, else Tustin), in feedback with the frozen controller."""
    method = "zoh" if controller.method == "designed" else "tustin"
    try:
        return ct.c2d(plant.at(p), controller.dt, method).lft(controller.at(p), nu=plant.n_u, ny=plant.n_y)
    except ValueError as err:
        raise SolverError(
            f"{plant.system} ({plant.kind}): the discrete closed loop at p = {np.asarray(p).tolist()}: {err}"
        ) from None


def sampled_data_gain(P, K, n_y: int, n_u: int, fast: int = 32, anti_aliasing=None) -> float:
    """The L2 gain from w to z of the continuous plant ``P`` in feedback with the discrete
    controller ``K`` through a sampler and a zero-order hold: the ℓ2 gain of
    :func:`sampled_data_lifting`, which tends to it as ``fast`` grows, with an error of order
    1/fast or better (Keller and Anderson, IEEE TAC 37(4), 1992; Yamamoto, Madievski and
    Anderson, IEEE TAC 44(4), 1999); :func:`sampled_data_gains` reports the change from
    ``fast / 2``.

    Parameters
    ----------
    P : control.StateSpace
        The continuous generalized plant, inputs ``(w, u)``, outputs ``(z, y)``.
    K : control.StateSpace
        The discrete controller (``dt`` the sampling time), input y, output u.
    n_y, n_u : int
        The sizes of y (the last outputs of P) and u (its last inputs).
    fast : int
        Steps per sampling period.
    anti_aliasing : control.StateSpace or control.TransferFunction, optional
        A continuous, strictly proper filter of y before the sampler (one for every channel, or
        n_y by n_y): the loop's controller then reads the filtered y.

    Returns
    -------
    float
        The gain; ``inf`` where the sampled-data loop is unstable.

    Raises
    ------
    SolverError
        As :func:`sampled_data_lifting`.

    Examples
    --------
    A first-order plant under a sampled proportional controller; as Ts -> 0 the gain tends
    to the continuous loop's, 1 / (1 + 2) at zero frequency:

    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> round(sampled_data_gain(P, ct.ss([], [], [], [[-2.0]], 1e-3), n_y=1, n_u=1), 3)
    0.333
    """
    if anti_aliasing is not None:
        P = _filtered_measurement(P, anti_aliasing, n_y, n_u)
    lifted = sampled_data_lifting(P, K, n_y, n_u, fast)
    if lifted.nstates and np.abs(np.linalg.eigvals(lifted.A)).max() >= 1:
        return float("inf")
    return float(ct.linfnorm(lifted, tol=1e-8)[0])


def _filtered_measurement(P, F, n_y: int, n_u: int):
    """``P`` with its measured output y through the filter F (strictly proper)."""
    F = ct.ss(F)
    if F.ninputs == 1 and n_y > 1:
        F = ct.append(*([F] * n_y))
    if (F.ninputs, F.noutputs) != (n_y, n_y) or np.any(np.asarray(F.D) != 0) or F.isdtime(strict=True):
        raise SolverError(
            f"the anti-aliasing filter must be continuous, strictly proper and {n_y} by {n_y} "
            f"(one per measured output), not {F.noutputs} by {F.ninputs} with D = {np.asarray(F.D).tolist()}"
        )
    A, B, C, D = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    n, n_f, n_z = A.shape[0], F.nstates, C.shape[0] - n_y
    Af, Bf, Cf = (np.asarray(M, float) for M in (F.A, F.B, F.C))
    A_aug = np.block([[A, np.zeros((n, n_f))], [Bf @ C[n_z:], Af]])
    B_aug = np.vstack([B, Bf @ D[n_z:]])
    C_aug = np.block([[C[:n_z], np.zeros((n_z, n_f))], [np.zeros((n_y, n)), Cf]])
    D_aug = np.vstack([D[:n_z], np.zeros((n_y, B.shape[1]))])
    return ct.ss(A_aug, B_aug, C_aug, D_aug)


def sampled_data_lifting(P, K, n_y: int, n_u: int, fast: int = 32):
    """The sampled-data loop of :func:`sampled_data_gain` as one discrete LTI system at Ts.

    Each sampling period Ts (``K.dt``) is cut into ``fast`` steps of h = Ts / fast; w is taken
    constant over each step and z is read at the step's start, the plant discretized exactly
    (zero-order hold) at h. The system's state is the plant's state at the sample and the
    controller's; its input stacks one period's ``fast`` values of w, its output those of z.
    With ``||w||² = h Σ |w_j|²`` on both sides its ℓ2 gain approximates the L2 gain.

    Parameters
    ----------
    P, K, n_y, n_u, fast
        As :func:`sampled_data_gain`.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = Ts``), ``fast * n_w`` inputs and ``fast * n_z`` outputs.

    Raises
    ------
    SolverError
        w enters y directly (``D_yw != 0``): the sampler then reads w itself, and the gain is
        unbounded (a pulse of w of energy h moves a sample by its height, held for Ts);
        ``I - Dk Dyu`` singular; K not discrete.

    Examples
    --------
    A first-order plant, a static controller at 0.1 s and 8 steps per period: 8 inputs and 8
    outputs per period, one plant state (a static controller has none):

    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> lifted = sampled_data_lifting(P, ct.ss([], [], [], [[-2.0]], 0.1), n_y=1, n_u=1, fast=8)
    >>> lifted.ninputs, lifted.noutputs, lifted.nstates, lifted.dt
    (8, 8, 1, 0.1)
    """
    from scipy.linalg import expm

    Ts = K.dt
    if Ts is None or Ts is True or not Ts > 0:
        raise SolverError(f"the sampled-data gain needs a discrete controller with a sampling time, not dt = {Ts!r}")
    A, B, C, D = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    n, n_w, n_z = A.shape[0], B.shape[1] - n_u, C.shape[0] - n_y
    Bw, Bu, Cz, Cy = B[:, :n_w], B[:, n_w:], C[:n_z], C[n_z:]
    Dzw, Dzu, Dyw, Dyu = D[:n_z, :n_w], D[:n_z, n_w:], D[n_z:, :n_w], D[n_z:, n_w:]
    if np.any(Dyw != 0):
        raise SolverError(
            "the sampled-data L2 gain is unbounded: w enters the sampled measurement directly "
            f"(D_yw = {Dyw.tolist()}); a strictly proper (anti-aliasing) path from w to y bounds it"
        )
    Ak, Bk, Ck, Dk = (
        np.asarray(M, float).reshape(shape)
        for M, shape in (
            (K.A, (K.nstates, K.nstates)),
            (K.B, (K.nstates, n_y)),
            (K.C, (n_u, K.nstates)),
            (K.D, (n_u, n_y)),
        )
    )
    loop = np.eye(n_u) - Dk @ Dyu
    if np.linalg.cond(loop) > 1e12:
        raise SolverError("the sampled-data loop is not well posed: I - Dk Dyu is singular")
    E = np.linalg.inv(loop)
    Ku_x, Ku_k = E @ Dk @ Cy, E @ Ck  # u = Ku_x x_0 + Ku_k xk, held over the period
    h = Ts / fast
    q = n + n_w + n_u
    M = np.zeros((q, q))
    M[:n, :n], M[:n, n:] = A * h, np.hstack([Bw, Bu]) * h
    E_h = expm(M)
    Phi, Gw, Gu = E_h[:n, :n], E_h[:n, n : n + n_w], E_h[:n, n + n_w :]
    powers, sums = [np.eye(n)], [np.zeros((n, n))]  # Phi^j and sum_{i<j} Phi^i, j = 0..fast
    for _ in range(fast):
        sums.append(sums[-1] + powers[-1])
        powers.append(Phi @ powers[-1])
    n_k = Ak.shape[0]
    A_L = np.block(
        [
            [powers[fast] + sums[fast] @ Gu @ Ku_x, sums[fast] @ Gu @ Ku_k],
            [Bk @ (Cy + Dyu @ Ku_x), Ak + Bk @ Dyu @ Ku_k],
        ]
    )
    B_L = np.vstack([np.hstack([powers[fast - 1 - i] @ Gw for i in range(fast)]), np.zeros((n_k, fast * n_w))])
    C_L = np.vstack(
        [
            np.hstack([Cz @ powers[j] + (Cz @ sums[j] @ Gu + Dzu) @ Ku_x, (Cz @ sums[j] @ Gu + Dzu) @ Ku_k])
            for j in range(fast)
        ]
    )
    D_L = np.zeros((fast * n_z, fast * n_w))
    for j in range(fast):
        D_L[j * n_z : (j + 1) * n_z, j * n_w : (j + 1) * n_w] = Dzw
        for i in range(j):
            D_L[j * n_z : (j + 1) * n_z, i * n_w : (i + 1) * n_w] = Cz @ powers[j - 1 - i] @ Gw
    return ct.ss(A_L, B_L, C_L, D_L, Ts)


@dataclass(frozen=True)
class SampledDataGains:
    """The sampled-data gains of a discrete controller on the continuous plant, frozen at
    points of P (:func:`sampled_data_gains`).

    Parameters
    ----------
    grid : ndarray, shape (N, n_p)
        The frozen points.
    gains : ndarray, shape (N,)
        The sampled-data L2 gain at each (inf where the loop is unstable).
    fast : int
        Steps per sampling period of the computation.
    convergence : float
        The largest relative change of a finite gain from ``fast / 2`` to ``fast`` steps.

    Examples
    --------
    See :func:`sampled_data_gains`.
    """

    grid: np.ndarray
    gains: np.ndarray
    fast: int
    convergence: float

    @property
    def gamma_max(self) -> float:
        """The largest gain over the points."""
        return float(self.gains.max())

    @property
    def all_stable(self) -> bool:
        """Whether the sampled-data loop is stable at every point."""
        return bool(np.isfinite(self.gains).all())


def sampled_data_gains(
    plant: GeneralizedPlant, discrete_controller, grid: np.ndarray, fast: int = 32, anti_aliasing=None
) -> SampledDataGains:
    """:func:`sampled_data_gain` of the generalized plant (continuous, weights included) and
    the discrete controller (:class:`~inclpv.design.controller.DiscreteLPVController`) frozen at
    each point of ``grid``, and how much each moved from ``fast / 2`` steps per period.

    Parameters
    ----------
    plant : GeneralizedPlant
        The continuous generalized plant.
    discrete_controller : DiscreteLPVController
        The controller at its sampling time (:func:`~inclpv.design.discretization.discretize`).
    grid : ndarray, shape (N, n_p)
        The frozen points (:func:`parameter_grid`, or ``plant.vertices``).
    fast : int
        Steps per sampling period.
    anti_aliasing : control.StateSpace or control.TransferFunction, optional
        A filter of y before the sampler, as in :func:`sampled_data_gain`.

    Returns
    -------
    SampledDataGains

    Raises
    ------
    SolverError
        As :func:`sampled_data_gain`, naming the plant and the point.

    Examples
    --------
    The disk's standard design at 5 ms, its measurement through a first-order filter at the
    Nyquist frequency: the sampled-data gain at the vertices is several times the
    continuous γ (the design's modes are far above 628 rad/s):

    >>> import control as ct
    >>> import inclpv
    >>> from inclpv.design.discretization import discretize
    >>> spec = inclpv.load_system("disk")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> gp = inclpv.build_generalized_plant(spec, model)
    >>> result = inclpv.synthesize(gp)
    >>> gains = sampled_data_gains(gp, discretize(result.controller, 0.005), gp.vertices, fast=16,
    ...                            anti_aliasing=ct.tf([628.3], [1, 628.3]))
    >>> bool(gains.all_stable and gains.gamma_max > 2 * result.gamma)
    True
    """
    gains, halves = [], []
    for p in np.atleast_2d(grid):
        P, K = plant.at(p), discrete_controller.at(p)
        try:
            gains.append(sampled_data_gain(P, K, plant.n_y, plant.n_u, fast, anti_aliasing))
            halves.append(sampled_data_gain(P, K, plant.n_y, plant.n_u, max(fast // 2, 1), anti_aliasing))
        except SolverError as err:
            raise SolverError(f"{plant.system} ({plant.kind}) at p = {np.asarray(p).tolist()}: {err}") from None
    gains, halves = np.array(gains), np.array(halves)
    finite = np.isfinite(gains) & np.isfinite(halves)
    change = float(np.max(np.abs(gains[finite] / halves[finite] - 1))) if finite.any() else float("nan")
    return SampledDataGains(grid=np.atleast_2d(grid), gains=gains, fast=fast, convergence=change)


#: Where the gamma iteration of the LTI optimum starts (first grid point), and at how many
#: times the previous point's optimum it starts at the next one. python-control's ``hinfsyn``
#: starts SLICOT's SB10AD at gamma = 1e100, which costs some 360 bisection steps to reach
#: the optimum to sqrt(eps); a start near the optimum gives the same optimum (to SB10AD's
#: tolerance, about 1e-8 relative) in a tenth of the time.
LTI_GAMMA_START, LTI_GAMMA_START_FACTOR = 100.0, 4.0
#: python-control's start, the fallback where a start is below the optimum.
HINFSYN_GAMMA_START = 1e100


def lti_optimum(P, n_y: int, n_u: int, start: float = HINFSYN_GAMMA_START) -> float:
    """The optimal H-infinity gamma of the LTI generalized plant ``P`` (a python-control
    StateSpace, its last ``n_y`` outputs measured, its last ``n_u`` inputs controls): SLICOT's
    SB10AD as in ``control.hinfsyn``, with the gamma iteration started at ``start`` (again at
    ``HINFSYN_GAMMA_START`` where SB10AD finds no controller with gamma = ``start``)."""
    from slycot import sb10ad

    def optimum(gamma):
        return float(sb10ad(P.nstates, P.ninputs, P.noutputs, n_u, n_y, gamma, P.A, P.B, P.C, P.D)[0])

    if start < HINFSYN_GAMMA_START:
        try:
            return optimum(start)
        except Exception:
            pass
    return optimum(HINFSYN_GAMMA_START)


#: The bisection of :func:`discrete_lti_optimum` stops where its bracket is this narrow (relative).
DISCRETE_LTI_RTOL = 1e-5
#: Its downward scan: steps of this ratio, ended by this many refusals in a row. SB10DD's
#: refusals are not monotone in gamma: near the optimum of a plant sampled slowly it can
#: refuse a band of gammas (its Z-Riccati equation "not solved") and accept lower ones.
DISCRETE_LTI_STEP, DISCRETE_LTI_REFUSALS = 0.99, 15


def discrete_lti_optimum(P, n_y: int, n_u: int, rtol: float = DISCRETE_LTI_RTOL) -> float:
    """The optimal H-infinity gamma of the discrete-time LTI generalized plant ``P`` (a
    python-control StateSpace with ``dt > 0``, its last ``n_y`` outputs measured, its last
    ``n_u`` inputs controls) by SLICOT's SB10DD: a gamma counts as achievable where SB10DD
    returns a controller and the loop with it is stable. From an achievable gamma, a downward
    scan in steps of 1 % until :data:`DISCRETE_LTI_REFUSALS` refusals in a row, then a
    bisection below the least achievable gamma scanned. The reference for
    :func:`~inclpv.synthesize_discrete` on LTI plants (python-control wraps no discrete
    synthesis); where SB10DD's Riccati equations fail near the optimum it lies above it.

    Parameters
    ----------
    P : control.StateSpace
        The discrete generalized plant (e.g. ``control.c2d(plant, Ts)``).
    n_y, n_u : int
        Number of measurements and of controls.
    rtol : float
        The bisection's relative width at the end.

    Returns
    -------
    float
        The least gamma SB10DD achieves.

    Raises
    ------
    SolverError
        SB10DD finds no stabilizing controller for any gamma up to 1e12.

    Examples
    --------
    An unstable first-order plant, ``x' = x + w1 + u``, ``z = (x, u)``, ``y = x + w2``, held
    and sampled at 0.1 s (its continuous optimum is 1 + sqrt(3)):

    >>> import control as ct
    >>> plant = ct.ss([[1.0]], [[1.0, 0, 1.0]], [[1.0], [0], [1.0]], [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> round(discrete_lti_optimum(ct.c2d(plant, 0.1), 1, 1), 4)
    2.8898
    """
    from slycot import sb10dd

    A, B, C, D = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    n, m, p = A.shape[0], B.shape[1], C.shape[0]

    def achievable(gamma: float) -> bool:
        try:
            Ak, Bk, Ck, Dk = sb10dd(n, m, p, n_u, n_y, gamma, A, B, C, D)[1:5]
        except Exception:  # SB10DD's "not admissible" and "not solved" both mean: not at this gamma
            return False
        loop = P.lft(ct.ss(Ak, Bk, Ck, Dk, P.dt), nu=n_u, ny=n_y)
        return bool(np.abs(loop.poles()).max() < 1)

    upper = 1.0
    while not achievable(upper):
        upper *= 2.0
        if upper > 1e12:
            raise SolverError("SB10DD finds no stabilizing controller for any gamma up to 1e12")
    gamma, refusals = upper, 0
    while refusals < DISCRETE_LTI_REFUSALS and gamma > 1e-12:
        gamma *= DISCRETE_LTI_STEP
        if achievable(gamma):
            upper, refusals = gamma, 0
        else:
            refusals += 1
    lower = upper * DISCRETE_LTI_STEP
    while upper - lower > rtol * upper:
        middle = (upper + lower) / 2.0
        upper, lower = (middle, lower) if achievable(middle) else (upper, middle)
    return upper


@dataclass(frozen=True)
class LTILowerBound:
    """The frozen LTI optima of :func:`frozen_lti_lower_bound` on a grid of P.

    Parameters
    ----------
    grid : ndarray, shape (N, n_p)
        The frozen points.
    gamma_lti : ndarray, shape (N,)
        The optimal LTI H-infinity gamma at each point.

    Examples
    --------
    See :func:`frozen_lti_lower_bound`.
    """

    grid: np.ndarray
    gamma_lti: np.ndarray

    @property
    def gamma_lti_lower(self) -> float:
        """The largest frozen optimum: no LPV controller does better over P."""
        return float(self.gamma_lti.max())

    @property
    def p_worst(self) -> list[float]:
        """The grid point of the largest frozen optimum."""
        return self.grid[int(np.argmax(self.gamma_lti))].tolist()


def frozen_lti_lower_bound(plant: GeneralizedPlant, grid: np.ndarray) -> LTILowerBound:
    """The optimal LTI H-infinity gamma at each frozen p (``hinfsyn``, with the plant's n_y
    measurements and n_u controls), maximised over the grid: no LPV controller does better.

    Parameters
    ----------
    plant : GeneralizedPlant
        The generalized plant.
    grid : ndarray, shape (N, n_p)
        Frozen points, e.g. :func:`parameter_grid`.

    Returns
    -------
    LTILowerBound
        ``gamma_lti`` per point, ``gamma_lti_lower`` (the maximum), ``p_worst``.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> gp = inclpv.build_generalized_plant(spec, model)
    >>> round(frozen_lti_lower_bound(gp, parameter_grid([0.0], [2.0], 3)).gamma_lti_lower, 3)
    0.729
    """
    values, start = [], LTI_GAMMA_START
    for p in grid:
        try:
            values.append(lti_optimum(plant.at(p), plant.n_y, plant.n_u, start))
        except Exception as err:
            raise SolverError(f"{plant.system} ({plant.kind}): hinfsyn failed at p = {p.tolist()}: {err}") from None
        start = LTI_GAMMA_START_FACTOR * values[-1]  # neighbouring points have similar optima
    return LTILowerBound(grid, np.array(values))
