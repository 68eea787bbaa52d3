"""Workarounds for defects of Snakemake that the pipeline meets (applied by
``workflow/rules/common.smk`` in the Snakemake process, through :func:`apply_workarounds`).

* :func:`defer_sigterm_handler`: Snakemake 9.27's SIGTERM handler can deadlock the run.
* :func:`daemon_reevaluation_timers`: a finished Snakemake 9.27 run waits up to a second
  for its job-rate timer before its process exits.

Both replace a private method of Snakemake's scheduler, so they apply only to the versions
they were tested on (:data:`TESTED_VERSIONS`, the range ``pyproject.toml`` pins); on any
other version the run goes on without them and says so once.
"""

import sys
import threading

__all__ = ["apply_workarounds", "daemon_reevaluation_timers", "defer_sigterm_handler", "TESTED_VERSIONS"]

#: The Snakemake release series whose scheduler the workarounds were tested on.
TESTED_VERSIONS = ("9.27.",)


def apply_workarounds(version: str | None = None, stream=None) -> bool:
    """Apply every workaround if Snakemake ``version`` (the installed one by default) is
    among :data:`TESTED_VERSIONS`; otherwise apply none and write one line to ``stream``
    (standard error by default) saying so.

    Parameters
    ----------
    version : str, optional
        The Snakemake version; ``snakemake.__version__`` by default.
    stream : file-like, optional
        Where the line about an untested version goes.

    Returns
    -------
    bool
        Whether the workarounds apply.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> apply_workarounds("10.0.0", out)
    False
    >>> print(out.getvalue().split(":")[1].strip())
    Snakemake 10.0.0 is not among the tested versions (9.27.*)
    """
    if version is None:
        import snakemake

        version = snakemake.__version__
    if not version.startswith(TESTED_VERSIONS):
        tested = ", ".join(v + "*" for v in TESTED_VERSIONS)
        print(
            f"inclpv: Snakemake {version} is not among the tested versions ({tested}): its private scheduler "
            "methods are left as they are (a SIGTERM may deadlock the run; a finished run may wait a second "
            "before it exits)",
            file=stream or sys.stderr,
        )
        return False
    defer_sigterm_handler()
    daemon_reevaluation_timers()
    return True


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

    def deferred(handler):
        def exit_gracefully(self, *args):
            threading.Thread(target=handler, args=(self, *args), name="snakemake-sigterm", daemon=True).start()

        return exit_gracefully

    return _replace_once(scheduler_class, "exit_gracefully", deferred)


def daemon_reevaluation_timers(scheduler_class=None) -> bool:
    """Start the scheduler's re-evaluation timers as daemon threads, so that a finished run's
    process exits at once instead of waiting for the last one.

    After every scheduling round Snakemake (9.27.1) calls
    ``JobScheduler._schedule_reevalutation(timespan)``: a ``threading.Timer`` that wakes the
    scheduler once the job-rate limit (``--max-jobs-per-timespan``, 100 jobs a second by
    default) may have freed a slot. The timer is not a daemon thread, and Python's exit
    joins every non-daemon thread: each Snakemake command that ran jobs sits up to the
    timespan (1 s) after its last job, doing nothing. Started as a daemon, the timer wakes
    the scheduler exactly as before while it runs and is dropped when the process ends.
    Applying it twice changes nothing.

    Parameters
    ----------
    scheduler_class : type, optional
        The class whose ``_schedule_reevalutation`` is replaced; Snakemake's
        ``JobScheduler`` by default.

    Returns
    -------
    bool
        True if the method was replaced now, False if it already was.

    Examples
    --------
    >>> import threading
    >>> class Scheduler:
    ...     def __init__(self):
    ...         self._open_jobs = threading.Semaphore(0)
    ...     def _schedule_reevalutation(self, delay):
    ...         threading.Timer(delay, lambda: self._open_jobs.release()).start()
    >>> daemon_reevaluation_timers(Scheduler), daemon_reevaluation_timers(Scheduler)
    (True, False)
    >>> scheduler = Scheduler()
    >>> scheduler._schedule_reevalutation(0.01)
    >>> scheduler._open_jobs.acquire(timeout=5)  # the scheduler is woken as before
    True
    """

    def daemon_timer(_original):
        def _schedule_reevalutation(self, delay) -> None:
            timer = threading.Timer(delay, self._open_jobs.release)
            timer.daemon = True
            timer.start()

        return _schedule_reevalutation

    return _replace_once(scheduler_class, "_schedule_reevalutation", daemon_timer)


def _replace_once(scheduler_class, name: str, make) -> bool:
    """Replace the method ``name`` of ``scheduler_class`` (Snakemake's ``JobScheduler`` if
    None) by ``make(original)``, unless a workaround of this module already replaced it."""
    if scheduler_class is None:
        from snakemake.scheduling.job_scheduler import JobScheduler as scheduler_class
    original = getattr(scheduler_class, name)
    if getattr(original, "inclpv_workaround", False):
        return False
    replacement = make(original)
    replacement.inclpv_workaround = True
    replacement.__doc__ = original.__doc__
    setattr(scheduler_class, name, replacement)
    return True
