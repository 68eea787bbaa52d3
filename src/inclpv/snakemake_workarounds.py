"""Workarounds for defects of Snakemake that the pipeline meets (applied by
``workflow/rules/common.smk`` in the Snakemake process).

* :func:`defer_sigterm_handler`: Snakemake 9.27's SIGTERM handler can deadlock the run.
"""

import threading

__all__ = ["defer_sigterm_handler"]


def defer_sigterm_handler(scheduler_class=None) -> bool:
    """Run Snakemake's SIGTERM handler in a thread of its own, so that a SIGTERM cannot
    deadlock the run.

    Snakemake (9.27.1) handles SIGTERM with ``JobScheduler.exit_gracefully``, which takes the
    scheduler's lock, a non-reentrant ``threading.Lock``. Python runs signal handlers in the
    main thread, and the main thread holds that lock while it post-processes finished jobs
    (writing their metadata) and selects the next ones. A SIGTERM that arrives then waits for
    a lock its own thread holds: the run hangs forever instead of stopping after its running
    jobs (``kill``, a cluster's time limit or a CI timeout send SIGTERM). Started in a new
    thread, the handler waits for the lock like any other thread, and the scheduler sees the
    request at its next turn of the loop. Applying it twice changes nothing.

    Parameters
    ----------
    scheduler_class : type, optional
        The class whose ``exit_gracefully`` is deferred; Snakemake's ``JobScheduler`` by
        default.

    Returns
    -------
    bool
        True if the handler was replaced now, False if it already was.

    Examples
    --------
    >>> import threading
    >>> class Scheduler:
    ...     def __init__(self):
    ...         self.lock, self.stopping = threading.Lock(), False
    ...     def exit_gracefully(self, *args):
    ...         with self.lock:
    ...             self.stopping = True
    >>> defer_sigterm_handler(Scheduler), defer_sigterm_handler(Scheduler)
    (True, False)
    >>> scheduler = Scheduler()
    >>> with scheduler.lock:  # the main thread busy with a finished job
    ...     scheduler.exit_gracefully()  # returns at once instead of deadlocking
    ...     scheduler.stopping
    False
    >>> import time
    >>> for _ in range(200):  # the handler's thread takes the lock once it is free
    ...     if not scheduler.stopping:
    ...         time.sleep(0.01)
    >>> scheduler.stopping
    True
    """
    if scheduler_class is None:
        from snakemake.scheduling.job_scheduler import JobScheduler as scheduler_class
    handler = scheduler_class.exit_gracefully
    if getattr(handler, "deferred", False):
        return False

    def exit_gracefully(self, *args):
        threading.Thread(target=handler, args=(self, *args), name="snakemake-sigterm", daemon=True).start()

    exit_gracefully.deferred = True
    exit_gracefully.__doc__ = handler.__doc__
    scheduler_class.exit_gracefully = exit_gracefully
    return True
