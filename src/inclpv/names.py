"""Names of the logged signals of a closed-loop run, the run statuses and the controller
kinds (light: no imports, shared by simulation, metrics, figures, report and the workflow).

A signal with one channel is logged under its bare name (``y``, ``u``, ``p``); with several
channels as ``name[k]`` (``y[0]``, ``y[1]``), as python-control names vector signals.
"""

from __future__ import annotations

__all__ = [
    "columns",
    "COMPLETED",
    "LEFT_REGION",
    "INTEGRATOR_FAILED",
    "STATUSES",
    "KINDS",
    "VELOCITY",
    "CONTROLLER_KINDS",
    "designed_kind",
]

#: Controller kinds: the standard LPV controller (primal embedding) and the incremental one.
KINDS = ("standard", "incremental")
#: Beyond the paper: the incremental synthesis' controller in velocity form (docs/explanation/velocity-form.md).
VELOCITY = "velocity"
#: Every kind of realized controller.
CONTROLLER_KINDS = (*KINDS, VELOCITY)

#: The run reached the horizon.
COMPLETED = "completed"
#: A plant state left the state region scaled by ``simulation.divergence_bound``; the run stopped there.
LEFT_REGION = "left_region"
#: The integrator failed (or produced non-finite states); the run stopped there.
INTEGRATOR_FAILED = "integrator_failed"
STATUSES = (COMPLETED, LEFT_REGION, INTEGRATOR_FAILED)


def designed_kind(kind: str) -> str:
    """The embedding and synthesis a controller kind is realized from.

    Examples
    --------
    >>> designed_kind("velocity"), designed_kind("standard")
    ('incremental', 'standard')
    """
    return "incremental" if kind == VELOCITY else kind


def columns(base: str, count: int) -> list[str]:
    """The column names of a signal with ``count`` channels.

    Examples
    --------
    >>> columns("y", 1), columns("y", 2)
    (['y'], ['y[0]', 'y[1]'])
    """
    return [base] if count == 1 else [f"{base}[{k}]" for k in range(count)]
