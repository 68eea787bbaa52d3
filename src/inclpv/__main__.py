"""``python -m inclpv STAGE ...`` (and the ``inclpv`` command): a pipeline stage, in a child of
the run's job server where one serves (:mod:`inclpv.workflow.jobserver`), else in this process
(:func:`inclpv.workflow.cli.main`)."""

import sys

from .workflow import cli, jobserver


def run() -> int:
    """The command line's entry point: the job server's exit code for the job, or the stage's."""
    served = jobserver.run(sys.argv[1:])
    return cli.main() if served is None else served


if __name__ == "__main__":
    sys.exit(run())
