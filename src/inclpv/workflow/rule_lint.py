"""``snakemake --lint`` with the one lint the pipeline declines (``python -m
inclpv.workflow.rule_lint``, called by ``make lint``).

Snakemake asks for a conda environment or a container per rule. The pipeline's rules run in
the interpreter of the locked environment instead (``.venv``, built by ``make env`` from
``environment.lock`` with hashes, and ``inclpv`` installed into it in editable mode), which a
per-rule conda environment could neither reproduce from the lock nor keep in step with the
working tree. Every other lint fails the check.
"""

import re
import subprocess
import sys
from dataclasses import dataclass

__all__ = ["ACCEPTED", "Lint", "parse_lints", "main"]

#: The lints the pipeline declines, by their title in Snakemake's report.
ACCEPTED = frozenset({"Specify a conda environment or container for each rule."})

_HEADER = re.compile(r"^Lints for (?P<where>.+):$")
_ITEM = re.compile(r"^    \* (?P<title>.+?):$")


@dataclass(frozen=True)
class Lint:
    """One item of Snakemake's lint report: where it was found and its title."""

    where: str
    title: str


def parse_lints(report: str) -> list[Lint]:
    """The items of a ``snakemake --lint`` text report.

    Parameters
    ----------
    report : str
        Snakemake's report (it writes it to standard error).

    Returns
    -------
    list of Lint
        One entry per item, in the report's order.

    Examples
    --------
    >>> report = '''Lints for rule a (line 1, rules/a.smk):
    ...     * Specify a conda environment or container for each rule.:
    ...       This way, ...
    ...
    ... Lints for snakefile Snakefile:
    ...     * Mixed rules and functions in same snakefile.:
    ...       Small one-liner functions ...
    ... '''
    >>> [lint.title for lint in parse_lints(report)]
    ['Specify a conda environment or container for each rule.', 'Mixed rules and functions in same snakefile.']
    """
    lints, where = [], None
    for line in report.splitlines():
        if header := _HEADER.match(line):
            where = header["where"]
        elif (item := _ITEM.match(line)) and where is not None:
            lints.append(Lint(where, item["title"]))
    return lints


def main(argv: list[str] | None = None) -> int:
    """Run ``snakemake --lint`` in the working directory; print every lint that is not
    :data:`ACCEPTED` and return 1 if there is one (or if Snakemake failed without a report).

    Parameters
    ----------
    argv : list of str, optional
        Further arguments for Snakemake (e.g. ``["--snakefile", "Snakefile"]``).

    Returns
    -------
    int
        The exit status: 0 when only accepted lints remain.
    """
    run = subprocess.run(
        [sys.executable, "-m", "snakemake", "--lint", *(argv or [])], capture_output=True, text=True, check=False
    )
    report = run.stdout + run.stderr
    lints = parse_lints(report)
    refused = [lint for lint in lints if lint.title not in ACCEPTED]
    for lint in refused:
        print(f"{lint.where}: {lint.title}")
    if run.returncode != 0 and not lints:
        print(report.strip() or f"snakemake --lint failed with status {run.returncode}", file=sys.stderr)
        return 1
    accepted = len(lints) - len(refused)
    print(f"snakemake --lint: {len(refused)} lint(s) to fix, {accepted} declined by design ({len(ACCEPTED)} kind)")
    return 1 if refused else 0


if __name__ == "__main__":
    sys.exit(main())
