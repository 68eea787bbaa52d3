"""Benchmark of the whole pipeline against its speed targets (prints figures; not a test).

In a fresh copy of the repository, each timed as a `snakemake --cores 2` command: the full
replication from an empty results/, a no-op rerun, and the rebuild of one figure after a
plotting option (figures.dpi) changed; then each simulation's speed against real time.
With ``--gain`` also `snakemake --cores 2 incremental_gain`, with ``--test`` also
`make test` (minutes each), with ``--test-fast`` also `make test-fast` (the floor of a test
target is the suite's CPU time spread over the cores).

Every target is printed with the measured value and a floor measured in the same run:

* Snakemake: a no-op of a bare Snakemake on an empty workflow (with the workflow's workaround
  for Snakemake's exit);
* start-up: Python's start-up and the imports of each stage's job (``python -X importtime``);
  the stages of ``inclpv.workflow.jobserver.SERVED`` pay theirs once per run, in the job server, and
  each of their jobs only a bare client's start-up;
* compute: every job of the full replication (from Snakemake's own dry-run plan, the same
  command lines) run in one Python process, so that each module is imported once; the full
  replication's floor is Snakemake's no-op plus that compute spread over the cores.

With ``--against REV`` it instead compares the code at git revision REV with this tree on
the three Snakemake targets in paired runs: both in fresh copies, alternating (the order
swapped every round), ``--runs`` rounds; the machine's speed varies by tens of per cent
between hours, so a before/after is only read off runs of the same quarter hour.

    python benchmarks/pipeline.py [--gain] [--test] [--test-fast]
    python benchmarks/pipeline.py --against c5e19f1 [--runs 3]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORES = 2
TARGETS = {"full": 20.0, "noop": 2.5, "figure": 5.0, "test": 180.0, "test-fast": 60.0, "gain": 120.0, "realtime": 100.0}


def snakemake(workdir: Path, *args, env=None) -> float:
    """Seconds of one `snakemake ... --cores 2` command in ``workdir``."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "snakemake", *args, "--cores", str(CORES), "--quiet"],
        cwd=workdir,
        env=env or environment(workdir),
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - start


def environment(workdir: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(workdir / "src")}


def fresh_copy(parent: Path, name: str) -> Path:
    workdir = parent / name
    workdir.mkdir()
    for item in ("Snakefile", "workflow", "config", "src"):
        source = ROOT / item
        (shutil.copytree if source.is_dir() else shutil.copy2)(source, workdir / item)
    return workdir


def copy_of_revision(parent: Path, name: str, revision: str) -> Path:
    """What :func:`fresh_copy` copies, as it is at git ``revision``."""
    workdir = parent / name
    workdir.mkdir()
    archive = subprocess.run(
        ["git", "archive", revision, "Snakefile", "workflow", "config", "src"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(workdir)], input=archive, check=True)
    return workdir


def snakemake_targets(workdir: Path, dpi: int) -> dict[str, float]:
    """The full replication from an empty results/, a no-op rerun, and one figure after
    ``figures.dpi`` was set to ``dpi`` (seconds of each command)."""
    shutil.rmtree(workdir / "results", ignore_errors=True)
    shutil.rmtree(workdir / ".snakemake", ignore_errors=True)
    full, noop = snakemake(workdir), snakemake(workdir)
    config = workdir / "config" / "config.yaml"
    config.write_text(re.sub(r"\bdpi: \d+", f"dpi: {dpi}", config.read_text(), count=1))
    return {"full": full, "noop": noop, "figure": snakemake(workdir, "duffing_disturbed")}


def paired(parent: Path, revision: str, runs: int) -> None:
    """Before (``revision``) and after (this tree) on the Snakemake targets, alternating."""
    copies = {"before": copy_of_revision(parent, "before", revision), "after": fresh_copy(parent, "after")}
    seconds = {side: defaultdict(list) for side in copies}
    for k in range(runs):
        for side in ("before", "after") if k % 2 == 0 else ("after", "before"):
            for target, value in snakemake_targets(copies[side], dpi=150 + k).items():
                seconds[side][target].append(value)

    def spread(values):
        return f"{min(values):6.2f}-{max(values):6.2f} s (mean {sum(values) / len(values):6.2f})"

    print(f"paired runs, {runs} rounds: {revision} (before) and this tree (after)")
    for target in ("full", "noop", "figure"):
        print(
            f"  {target:8s} before {spread(seconds['before'][target])}   after {spread(seconds['after'][target])}"
            f"   target <= {TARGETS[target]:.1f} s"
        )


def bare_snakemake(parent: Path) -> float:
    """A no-op of Snakemake itself: an empty workflow (one rule without inputs), with the
    workaround that lets a finished run exit at once (without it, Snakemake 9.27.1's exit
    waits for its job-rate timer: about twice as long)."""
    workdir = parent / "bare"
    workdir.mkdir()
    (workdir / "Snakefile").write_text(
        "from inclpv.workflow.snakemake_workarounds import daemon_reevaluation_timers\n\n"
        "daemon_reevaluation_timers()\n\n"
        "rule all:\n    input: []\n"
    )
    snakemake(workdir, env=dict(os.environ))  # the first run writes .snakemake/
    return min(snakemake(workdir, env=dict(os.environ)) for _ in range(2))


def planned_jobs(workdir: Path) -> list[list[str]]:
    """The argument lists of ``python -m inclpv`` of every job of the full replication, in
    Snakemake's order, from its dry-run plan (log redirections dropped)."""
    plan = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "-p", "--forceall", "--cores", str(CORES)],
        cwd=workdir,
        env=environment(workdir),
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    jobs = []
    for line in plan.splitlines():
        if " -m inclpv " in line:
            words = shlex.split(line.split(" -m inclpv ", 1)[1])
            jobs.append(words[: words.index(">")] if ">" in words else words)
    return jobs


def in_process(workdir: Path, jobs) -> dict[str, list[float]]:
    """Seconds of each job run by ``inclpv.workflow.cli.main`` in this process (imports paid by the
    first job of each stage are excluded: every stage runs once untimed first)."""
    sys.path.insert(0, str(workdir / "src"))
    os.chdir(workdir)
    from inclpv.workflow.cli import main

    def run(argv):
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            if main(argv) != 0:
                raise SystemExit(f"in-process job failed: {' '.join(argv)}")

    from inclpv.workflow.jobserver import stage_of

    seconds, warmed = defaultdict(list), set()
    for argv in jobs:
        stage = stage_of(argv)
        if stage not in warmed:
            run(argv)
            warmed.add(stage)
        start = time.perf_counter()
        run(argv)
        seconds[stage].append(time.perf_counter() - start)
    os.chdir(ROOT)
    return seconds


def start_up(workdir: Path, jobs) -> dict[str, float]:
    """Per stage: Python's start-up plus the imports of its first job, measured by running
    that job with ``python -X importtime`` (the sum of the top-level imports' cumulative times)."""
    from inclpv.workflow.jobserver import stage_of

    first, seconds = {}, {}
    for argv in jobs:
        first.setdefault(stage_of(argv), argv)
    bare = min(_timed([sys.executable, "-c", "pass"], workdir) for _ in range(3))
    for stage, argv in first.items():
        trace = subprocess.run(
            [sys.executable, "-X", "importtime", "-m", "inclpv", *argv],
            cwd=workdir,
            env=environment(workdir),
            check=True,
            capture_output=True,
            text=True,
        ).stderr
        top = [line.split("|") for line in trace.splitlines() if line.startswith("import time:")]
        seconds[stage] = (
            bare
            + sum(
                int(cumulative) for _, cumulative, name in top[1:] if name.startswith(" ") and not name.startswith("  ")
            )
            / 1e6
        )
    return seconds


def _timed(command, workdir: Path) -> float:
    start = time.perf_counter()
    subprocess.run(command, cwd=workdir, env=environment(workdir), check=True, capture_output=True)
    return time.perf_counter() - start


def simulation_speeds(workdir: Path) -> list[tuple[str, float, float, float]]:
    """(run, simulated seconds per wall second, wall microseconds per right-hand side, seconds
    the loop's vector field took to generate before the run) of every simulation of the full
    replication, from the runs' own records."""
    from inclpv.workflow.artifacts import read_artifact

    rows = []
    for meta in sorted((workdir / "results" / "simulation").rglob("*.csv")):
        info = read_artifact(meta, stage="simulation").meta["info"]
        rows.append(
            (
                str(meta.relative_to(workdir / "results" / "simulation").with_suffix("")),
                info["simulated_seconds_per_second"],
                1e6 * info["wall_seconds"] / info["nfev"],
                info.get("generated_seconds", 0.0),
            )
        )
    return rows


def make_target(target: str) -> tuple[float, float]:
    """Wall and CPU seconds of ``make TARGET`` in the repository (a stale .venv is rebuilt
    first, not timed)."""
    subprocess.run(["make", "env"], cwd=ROOT, check=True, capture_output=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(["make", target], cwd=ROOT, check=True, capture_output=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def line(what: str, measured: float, target: float, floor: str, unit: str = "s", better: str = "<=") -> None:
    verdict = "met" if (measured <= target if better == "<=" else measured >= target) else "NOT met"
    print(f"{what:44s} {measured:8.1f} {unit:4s} target {better} {target:6.1f} {unit:4s} {verdict:8s} floor: {floor}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gain", action="store_true", help="also time `snakemake incremental_gain` (minutes)")
    parser.add_argument("--test", action="store_true", help="also time make test (minutes)")
    parser.add_argument("--test-fast", action="store_true", help="also time make test-fast (the unit tests)")
    parser.add_argument("--against", metavar="REV", help="paired runs of git revision REV and this tree instead")
    parser.add_argument("--runs", type=int, default=3, help="rounds of the paired runs (default 3)")
    args = parser.parse_args()
    if args.against:
        with tempfile.TemporaryDirectory() as tmp:
            paired(Path(tmp), args.against, args.runs)
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        workdir = fresh_copy(tmp, "timed")
        times = snakemake_targets(workdir, dpi=150)
        full, noop, one = times["full"], times["noop"], times["figure"]
        gain = snakemake(workdir, "incremental_gain") if args.gain else None

        bare = bare_snakemake(tmp)
        plain = fresh_copy(tmp, "in_process")
        jobs = planned_jobs(plain)
        compute = in_process(plain, jobs)
        startup = start_up(plain, jobs)
        total = sum(sum(v) for v in compute.values())
        from inclpv.workflow.jobserver import SERVED

        client = min(
            _timed([sys.executable, "-c", "import inclpv.workflow.cli, inclpv.workflow.jobserver"], workdir)
            for _ in range(3)
        )
        own = sum(startup[stage] * len(v) for stage, v in compute.items() if stage not in SERVED)
        served = sum(startup[stage] + client * len(v) for stage, v in compute.items() if stage in SERVED)
        figure_job = compute["figure"][0] + startup["figure"]

        print(
            f"{len(jobs)} jobs; bare Snakemake no-op {bare:.2f} s; in-process compute {total:.1f} s; "
            f"start-ups {own + served:.1f} s (one core): {own:.1f} s of the jobs in their own processes, "
            f"{served:.1f} s of the job server's (each served stage's imports once, {client:.2f} s per job)\n"
        )
        line(
            "full replication from an empty results/",
            full,
            TARGETS["full"],
            f"{bare + total / CORES:.1f} s = Snakemake {bare:.1f} + compute {total:.1f} / {CORES} cores "
            f"(+ start-ups {(own + served) / CORES:.1f} as jobs)",
        )
        line("no-op rerun", noop, TARGETS["noop"], f"{bare:.1f} s (bare Snakemake)")
        line(
            "one figure after a plotting option",
            one,
            TARGETS["figure"],
            f"{bare + figure_job:.1f} s = Snakemake {bare:.1f} + one figure job {figure_job:.1f} "
            f"(start-up {startup['figure']:.1f})",
        )
        if gain is not None:
            from inclpv.workflow.artifacts import read_artifact

            measured = sum(
                read_artifact(p, stage="incremental_gain").meta["info"]["seconds"]
                for p in (workdir / "results" / "incremental_gain").rglob("*.csv")
            )
            line(
                "snakemake incremental_gain (after the replication)",
                gain,
                TARGETS["gain"],
                f"{bare + measured / CORES:.1f} s = Snakemake {bare:.1f} + the pairs' integration "
                f"{measured:.1f} / {CORES} cores",
            )
        speeds = simulation_speeds(workdir)
        slowest = min(speeds, key=lambda row: row[1])
        line(
            "slowest simulation, simulated s per wall s",
            slowest[1],
            TARGETS["realtime"],
            f"{slowest[0]}; {slowest[2]:.0f} us of wall time per right-hand side; its loop's code generated "
            f"in {slowest[3]:.2f} s before the run",
            unit="x",
            better=">=",
        )
        for target, wanted, note in (
            ("test", args.test, " (its one shared full replication included)"),
            ("test-fast", args.test_fast, ""),
        ):
            if wanted:
                wall, cpu = make_target(target)
                line(
                    f"make {target} (two pytest-xdist workers)",
                    wall,
                    TARGETS[target],
                    f"{cpu / CORES:.1f} s = the suite's CPU time {cpu:.1f} s / {CORES} cores{note}",
                )

        print("\nper stage: jobs, in-process compute (s, all jobs), start-up of a job in its own process (s)")
        for stage, values in sorted(compute.items(), key=lambda kv: -sum(kv[1])):
            where = "  (served: paid once)" if stage in SERVED else ""
            print(f"  {stage:16s} {len(values):3d} {sum(values):7.2f} {startup[stage]:6.2f}{where}")
        print(
            "\nsimulations: simulated s per wall s, us per right-hand side, s to generate the loop's code "
            "(in their jobs)"
        )
        for run, speed, per_rhs, generated in speeds:
            print(f"  {run:40s} {speed:7.1f} {per_rhs:7.0f} {generated:7.2f}")


if __name__ == "__main__":
    main()
