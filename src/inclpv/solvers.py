"""Solving the LMI problems: one more try when the solver ends in error.

Clarabel's KKT factorization can fail in its first iterations on the synthesis, analysis and
observer LMIs (status NumericalError, which cvxpy raises as ``SolverError``). Whether it does
is decided by the last bits of the data: on one machine the same LMIs failed or not with the
BLAS kernel (:mod:`inclpv.reproducibility`) and with the number of equilibration passes.
A second solve with more static regularization (``synthesis.recovery.solver_retries``)
went through in every case seen.
"""

from __future__ import annotations

import cvxpy as cp

__all__ = ["solve_with_retry"]


def solve_with_retry(problem: cp.Problem, solver: str, options: dict, retries=()) -> int:
    """Solve ``problem``; if the solver raises, re-solve with each option set of ``retries``
    added in turn until one returns a solution.

    A retry that ends in error or with a status other than a solution (e.g. an infeasibility
    claim after a numerical failure) does not count: the next one is tried.

    Parameters
    ----------
    problem : cvxpy.Problem
        The problem, solved in place.
    solver : str
        A cvxpy solver name.
    options : dict
        The solver's keyword options.
    retries : sequence of dict
        Option sets added for the retries (empty: no retry).

    Returns
    -------
    int
        How many retries were needed (0: the first solve went through).

    Raises
    ------
    cvxpy.error.SolverError
        The first solve and every retry failed (the first one's message, naming the retries).

    Examples
    --------
    >>> import numpy as np
    >>> X = cp.Variable((2, 2), symmetric=True)
    >>> problem = cp.Problem(cp.Minimize(cp.trace(X)), [X >> np.eye(2)])
    >>> solve_with_retry(problem, "CLARABEL", {}, [{"max_step_fraction": 0.98}]), round(problem.value, 6)
    (0, 2.0)
    """
    try:
        problem.solve(solver=solver, **options)
        return 0
    except cp.error.SolverError as err:
        first = err
    for count, extra in enumerate(retries, start=1):
        try:
            problem.solve(solver=solver, **(options | extra))
        except cp.error.SolverError:
            continue
        if problem.status in SOLVED:
            return count
    if not retries:
        raise first
    raise cp.error.SolverError(f"{first} (and again with each of {list(retries)})") from None


#: The statuses that carry a solution.
SOLVED = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
