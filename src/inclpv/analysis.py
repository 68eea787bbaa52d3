"""Independent certificates of a delivered LPV controller, and the frozen-parameter
lower bound on gamma.

Independent of the synthesis code path: the closed loops are formed by python-control's
``lft``, not by the synthesis formulas.

1. :func:`certify_polytopic`: the closed-loop L2-gain analysis LMI with one constant
   Lyapunov matrix over all vertices, in the dual form (``Q = P^-1``), which solves
   reliably on these loops (design.md section 6): ``gamma_certified``.
2. :func:`frozen_gains`: the frozen-parameter closed-loop H-infinity norm on a grid of P;
   every frozen loop must be stable, and the maximum ``gamma_frozen_max`` is a lower bound
   of any L2 gain over P.
3. :func:`frozen_lti_lower_bound`: the optimal LTI gamma (python-control ``hinfsyn``,
   slycot) at each frozen p, maximised over the grid: ``gamma_lti_lower``. No LPV
   controller can do better.
"""

from __future__ import annotations

import itertools
import time

import control as ct
import cvxpy as cp
import numpy as np
from scipy.linalg import matrix_balance

from .plant import GeneralizedPlant

__all__ = ["AnalysisError", "closed_loop", "closed_loop_matrices", "bounded_real_lmi", "certify_polytopic",
           "frozen_gains", "frozen_lti_lower_bound", "parameter_grid"]


class AnalysisError(RuntimeError):
    """A certificate could not be computed or does not hold."""


def parameter_grid(lower, upper, points: int) -> np.ndarray:
    """A grid over the box P with ``points`` per (non-degenerate) scheduling variable."""
    axes = [np.array([lo]) if lo == hi else np.linspace(lo, hi, points) for lo, hi in zip(lower, upper)]
    return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(axes))


def closed_loop(plant: GeneralizedPlant, controller, p) -> ct.StateSpace:
    """The frozen closed loop ``F_l(P(p), K(p))`` from w = (r, d_i) to z = (z1, z2)."""
    return plant.at(p).lft(controller.at(p), nu=1, ny=1)


def closed_loop_matrices(plant: GeneralizedPlant, controller, p):
    """``(A, B, C, D)`` of :func:`closed_loop`; the state is col(plant state, controller state)."""
    cl = closed_loop(plant, controller, p)
    return tuple(np.asarray(m, dtype=float) for m in (cl.A, cl.B, cl.C, cl.D))


def bounded_real_lmi(A, B, C, D, P, gamma):
    """``[[A'P + PA, PB, C'], [B'P, -gamma I, D'], [C, D, -gamma I]]`` (symmetrised)."""
    nw, nz = B.shape[1], C.shape[0]
    lmi = np.block([[A.T @ P + P @ A, P @ B, C.T], [B.T @ P, -gamma * np.eye(nw), D.T],
                    [C, D, -gamma * np.eye(nz)]])
    return (lmi + lmi.T) / 2


def _dual_lmi(A, B, C, D, Q, gamma):
    """The dual bounded-real block in ``Q = P^-1`` (cvxpy or numpy)."""
    nw, nz = B.shape[1], C.shape[0]
    stack = cp.bmat if isinstance(Q, cp.Expression) else np.block
    return stack([[A @ Q + Q @ A.T, B, Q @ C.T], [B.T, -gamma * np.eye(nw), D.T],
                  [C @ Q, D, -gamma * np.eye(nz)]])


def certify_polytopic(plant: GeneralizedPlant, controller, settings, margin: float = 1e-8) -> dict:
    """Minimise gamma such that one ``Q > 0`` satisfies the dual bounded-real LMI at every
    vertex of P, and check the point. The closed loop is affine in p (constant B_u, C_y),
    so the vertex LMIs certify the whole box. Returns ``gamma_certified`` and the record."""
    loops = [closed_loop_matrices(plant, controller, v) for v in plant.vertices]
    n = loops[0][0].shape[0]
    # scale the closed-loop coordinates so Q is well conditioned: balance by a Lyapunov solve
    # of the first vertex (coordinates do not change the L2 gain)
    T = _scaling(loops)
    Ti = np.linalg.inv(T)
    loops = [(Ti @ A @ T, Ti @ B, C @ T, D) for A, B, C, D in loops]
    Q = cp.Variable((n, n), symmetric=True)
    gamma = cp.Variable(nonneg=True)
    constraints = [Q >> margin * np.eye(n)]
    for A, B, C, D in loops:
        lmi = _dual_lmi(A, B, C, D, Q, gamma)
        constraints.append((lmi + lmi.T) / 2 << -margin * np.eye(lmi.shape[0]))
    problem = cp.Problem(cp.Minimize(gamma), constraints)
    start = time.perf_counter()
    try:
        problem.solve(solver=settings.solver, **settings.solver_options)
    except cp.error.SolverError as err:
        raise AnalysisError(f"{plant.system} ({plant.kind}): analysis LMI: solver failed: {err}") from None
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise AnalysisError(f"{plant.system} ({plant.kind}): analysis LMI has no solution (status {problem.status!r})")
    g, Qv = float(gamma.value), (Q.value + Q.value.T) / 2
    worst = max(np.linalg.eigvalsh((m + m.T) / 2)[-1] / max(1.0, np.abs(m).max())
                for m in (_dual_lmi(A, B, C, D, Qv, g) for A, B, C, D in loops))
    q_min = float(np.linalg.eigvalsh(Qv)[0])
    return {"gamma_certified": g, "status": problem.status, "seconds": time.perf_counter() - start,
            "max_relative_eigenvalue": float(worst), "min_eig_Q": q_min, "cond_Q": float(np.linalg.cond(Qv)),
            "holds": bool(worst <= settings.certificate_tolerance and q_min > 0)}


def _scaling(loops) -> np.ndarray:
    """Diagonal state scaling that balances the closed-loop A matrices (scipy's
    ``matrix_balance`` on the entrywise maximum over the vertices)."""
    A = np.max([np.abs(a) for a, *_ in loops], axis=0)
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    return np.diag(scale)


def frozen_gains(plant: GeneralizedPlant, controller, grid: np.ndarray) -> dict:
    """Frozen-parameter closed-loop H-infinity norms on a grid of P (python-control)."""
    gains, stable, abscissa = [], [], []
    for p in grid:
        cl = closed_loop(plant, controller, p)
        poles = cl.poles()
        abscissa.append(float(poles.real.max()))
        stable.append(bool(poles.real.max() < 0))
        gains.append(float(ct.linfnorm(cl, tol=1e-8)[0]) if stable[-1] else np.inf)
    gains = np.array(gains)
    return {"grid": grid, "gains": gains, "stable": np.array(stable), "spectral_abscissa": np.array(abscissa),
            "gamma_frozen_max": float(gains.max()), "p_worst": grid[int(np.argmax(gains))].tolist(),
            "all_stable": bool(all(stable))}


def frozen_lti_lower_bound(plant: GeneralizedPlant, grid: np.ndarray) -> dict:
    """The optimal LTI H-infinity gamma at each frozen p (``hinfsyn``), maximised over the grid."""
    values = []
    for p in grid:
        try:
            _, _, gam, _ = ct.hinfsyn(plant.at(p), 1, 1)
            values.append(float(gam))
        except Exception as err:  # noqa: BLE001 - slycot raises several types; say where
            raise AnalysisError(f"{plant.system} ({plant.kind}): hinfsyn failed at p = {p.tolist()}: {err}") from None
    values = np.array(values)
    return {"grid": grid, "gamma_lti": values, "gamma_lti_lower": float(values.max()),
            "p_worst": grid[int(np.argmax(values))].tolist()}
