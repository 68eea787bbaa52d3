"""Solving the LMI problems: re-solves when the solver ends in error.

Clarabel's KKT factorization can fail in its first iterations on the synthesis, analysis and
observer LMIs (status NumericalError, which cvxpy raises as ``SolverError``). Whether it does
is decided by the last bits of the data: on one machine the same LMIs failed or not with the
BLAS kernel (:mod:`inclpv.workflow.reproducibility`) and with harmless option changes (5 of 8 went
through on the disk's observer LMI). :func:`solve_with_retry` re-solves with each option set
of ``synthesis.recovery.solver_retries`` in turn (more static regularization, then shorter
steps); with them every kernel measured gave every controller and observer.

:func:`time_budget` bounds the wall time of every solve inside it together
(``synthesis.time_limit``): :func:`remaining_seconds` tells a solve how long it may take.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from contextvars import ContextVar

import cvxpy as cp

__all__ = ["solve_with_retry", "with_defaults", "time_budget", "remaining_seconds"]

#: The deadline (``time.perf_counter()``) and the limit (s) of the innermost budget, if any.
_BUDGET: ContextVar[tuple[float, float] | None] = ContextVar("inclpv_solver_budget", default=None)


@contextmanager
def time_budget(seconds: float | None):
    """Every solve of the block shares ``seconds`` of wall time (None: no limit). A budget
    inside another keeps the earlier deadline.

    Examples
    --------
    >>> with time_budget(60.0):
    ...     0 < remaining_seconds()[0] <= 60.0
    True
    >>> remaining_seconds() is None
    True
    """
    if seconds is None:
        yield
        return
    deadline, outer = time.perf_counter() + float(seconds), _BUDGET.get()
    limit = float(seconds)
    if outer is not None and outer[0] < deadline:
        deadline, limit = outer
    token = _BUDGET.set((deadline, limit))
    try:
        yield
    finally:
        _BUDGET.reset(token)


def remaining_seconds() -> tuple[float, float] | None:
    """``(seconds left, the limit)`` of the innermost :func:`time_budget`, or None outside one."""
    budget = _BUDGET.get()
    return None if budget is None else (budget[0] - time.perf_counter(), budget[1])


def with_defaults(solver_options=None, retries=None) -> tuple[dict, tuple]:
    """``(solver_options, retries)``, each the synthesis' default (``synthesis.solver_options``,
    ``synthesis.recovery.solver_retries`` of :class:`~inclpv.model.settings.SynthesisSettings`) where
    not given, as the pipeline uses them.

    Parameters
    ----------
    solver_options : dict, optional
        The solver's keyword options.
    retries : sequence of dict, optional
        Option sets for the retries.

    Returns
    -------
    tuple
        The options and the retries.

    Examples
    --------
    >>> with_defaults({"max_iter": 50})[0], len(with_defaults()[1]) > 0
    ({'max_iter': 50}, True)
    """
    from ..model.settings import SynthesisSettings

    defaults = SynthesisSettings()
    return (
        defaults.solver_options if solver_options is None else solver_options,
        defaults.recovery.solver_retries if retries is None else retries,
    )


def solve_with_retry(problem: cp.Problem, solver: str, options: dict, retries=(), accept=None) -> int:
    """Solve ``problem``; if the solver raises, or returns a solution that ``accept`` refuses,
    re-solve with each option set of ``retries`` added in turn until one is accepted.

    A retry that ends in error or with a status other than a solution (e.g. an infeasibility
    claim after a numerical failure) does not count: the next one is tried. The first solve's
    own answer (infeasible, unbounded) is returned as it is, for the caller to judge.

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
    accept : callable, optional
        ``accept(problem) -> bool``: the caller's check of a solution (default: any solution).
        Where every solution was refused, the first refused one is left in the problem (solved
        again) for the caller's own check and message.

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
    attempts = [{}, *retries]
    first_error, refused = None, None
    for count, extra in enumerate(attempts):
        try:
            problem.solve(solver=solver, **(options | extra))
        except cp.error.SolverError as err:
            first_error = first_error or err
            continue
        if problem.status not in SOLVED:
            if count == 0:
                return 0
            continue
        if accept is None or accept(problem):
            return count
        refused = count if refused is None else refused
    if refused is not None:  # the caller's check decides, on the first refused solution again
        problem.solve(solver=solver, **(options | attempts[refused]))
        return refused
    if not retries:
        raise first_error
    raise cp.error.SolverError(f"{first_error} (and again with each of {list(retries)})") from None


#: The statuses that carry a solution.
SOLVED = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
