"""The pipeline as a whole: interrupted runs recover, a run without the job server gives the
same artifacts as one with it, a corrupted artifact is refused by the next stage. (The notebooks run
headlessly on the artifacts in tests/test_notebooks.py, through the notebooks target.)"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from inclpv.workflow.artifacts import read_artifact, sidecar_path

from .conftest import copy_repository, snakemake


def artifacts_in(workdir: Path):
    for meta in (workdir / "results").rglob("*.meta.json"):
        data = meta.with_name(json.loads(meta.read_text())["file"])
        yield data


def processes(workdir: Path) -> set[str]:
    """Where the heavy jobs of a run ran, from their resource records (results/benchmarks/)."""
    return {
        line.split("\t")[3]
        for tsv in (workdir / "results" / "benchmarks").rglob("*.tsv")
        for line in tsv.read_text().splitlines()[1:]
    }


@pytest.mark.slow
def test_a_run_without_the_job_server_gives_the_same_artifacts(pipeline, tmp_path):
    """A second replication from scratch with ``job_server: false`` (one plain process per job)
    against the shared run (served by the job server): the same tables (but their wall-clock
    columns), byte-identical figures and simulations, identical arrays in every NPZ."""
    second = copy_repository(tmp_path / "repo")
    snakemake(second, "--cores", "2", "--quiet", "--config", "job_server=False")
    assert processes(pipeline) == {"job server child"} and processes(second) == {"own process"}
    produced = sorted(artifacts_in(second))
    assert len(produced) > 30 and all((pipeline / p.relative_to(second)).is_file() for p in produced)
    for other in produced:
        mine = pipeline / other.relative_to(second)
        if other.parent.name == "tables" and other.suffix == ".csv":
            a, b = pd.read_csv(mine), pd.read_csv(other)
            assert list(a.columns) == list(b.columns), other.name
            for column in a.columns:
                if "seconds" in column:  # wall-clock measurements, not results
                    continue
                if a[column].dtype.kind == "f":
                    np.testing.assert_array_equal(a[column], b[column], err_msg=f"{other.name}: {column}")
                else:
                    assert a[column].equals(b[column]), (other.name, column)
        elif other.suffix == ".npz":
            with np.load(mine) as a, np.load(other) as b:
                assert sorted(a.files) == sorted(b.files), other.name
                for key in a.files:
                    np.testing.assert_array_equal(a[key], b[key], err_msg=f"{other.name}: {key}")
        elif other.suffix in (".csv", ".png", ".pdf"):
            assert hashlib.sha256(mine.read_bytes()).digest() == hashlib.sha256(other.read_bytes()).digest(), other
    figures = sorted((second / "results" / "figures").rglob("*.p[nd][gf]"))  # the default target's
    assert figures
    for other in figures:
        figure = pipeline / other.relative_to(second)
        assert hashlib.sha256(figure.read_bytes()).digest() == hashlib.sha256(other.read_bytes()).digest(), figure.name


@pytest.mark.slow
@pytest.mark.parametrize("kill", [signal.SIGTERM, signal.SIGKILL])
def test_killed_run_recovers_and_every_artifact_verifies(tmp_path, kill):
    workdir = copy_repository(tmp_path / "repo")
    env = {**os.environ, "PYTHONPATH": str(workdir / "src")}
    rng = np.random.default_rng(int(kill))
    for delay in rng.uniform(4.0, 25.0, size=2):  # two interruptions at random points of the run
        run = subprocess.Popen(
            [sys.executable, "-m", "snakemake", "--cores", "2", "--quiet"],
            cwd=workdir,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        time.sleep(delay)
        os.killpg(run.pid, kill)  # the whole process group: snakemake and its running jobs
        run.wait(timeout=60)
        if kill == signal.SIGKILL:
            shutil.rmtree(workdir / ".snakemake" / "locks", ignore_errors=True)  # a SIGKILL leaves the lock
    # every artifact on disk at this point verifies against its sidecar: none is half-written
    for data in artifacts_in(workdir):
        read_artifact(data)
    snakemake(workdir, "--cores", "2", "--quiet", "--rerun-incomplete")
    assert "Nothing to be done" in snakemake(workdir, "-n").stdout
    for data in artifacts_in(workdir):
        read_artifact(data)
    assert (workdir / "results" / "replication.md").exists()


#: The start of a script for a fresh interpreter: the workflow parsed as `snakemake -n` parses
#: it (common.smk applies inclpv.workflow.snakemake_workarounds), and a bare scheduler to act on.
PARSED_WORKFLOW = """
import os, signal, sys, threading
import snakemake.cli
from snakemake.scheduling.job_scheduler import JobScheduler
sys.argv = ["snakemake", "-n", "--quiet"]
try:
    snakemake.cli.main()
except SystemExit:
    pass
scheduler = JobScheduler.__new__(JobScheduler)
scheduler._lock, scheduler._open_jobs, scheduler._user_kill = threading.Lock(), threading.Semaphore(0), None
"""

#: Deliver a SIGTERM to the process while its main thread holds the scheduler's lock, as it
#: does while it post-processes finished jobs (Snakemake 9.27's own handler deadlocks there:
#: it takes that lock).
SIGTERM_WHILE_LOCKED = (
    PARSED_WORKFLOW
    + """
print("deferred:", getattr(JobScheduler.exit_gracefully, "inclpv_workaround", False), flush=True)
signal.signal(signal.SIGTERM, scheduler.exit_gracefully)
with scheduler._lock:
    os.kill(os.getpid(), signal.SIGTERM)
    print("handler returned, stop requested:", scheduler._user_kill, flush=True)
print("scheduler woken:", scheduler._open_jobs.acquire(timeout=10), "stop requested:", scheduler._user_kill)
"""
)

#: Schedule the scheduler's re-evaluation as Snakemake 9.27 does after every round of jobs: it
#: must wake the scheduler as before, and a process that ends with one pending must not wait.
REEVALUATION_AT_EXIT = (
    PARSED_WORKFLOW
    + """
scheduler._schedule_reevalutation(0.05)
print("scheduler woken:", scheduler._open_jobs.acquire(timeout=10), flush=True)
scheduler._schedule_reevalutation(600)  # pending when the run ends
print("timers are daemons:", all(t.daemon for t in threading.enumerate() if isinstance(t, threading.Timer)))
"""
)


def _run_in_parsed_workflow(tmp_path, script: str) -> list[str]:
    """Run ``script`` in a fresh interpreter in a copy of the repository; its output lines."""
    workdir = copy_repository(tmp_path / "repo")
    run = subprocess.run(
        [sys.executable, "-c", script],
        cwd=workdir,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(workdir / "src")},
        timeout=30,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return run.stdout.splitlines()


@pytest.mark.integration
def test_a_sigterm_while_the_scheduler_holds_its_lock_stops_the_run(tmp_path):
    """workflow/rules/common.smk defers Snakemake's SIGTERM handler to a thread
    (inclpv.workflow.snakemake_workarounds): a SIGTERM that lands while the scheduler's main thread
    holds its lock returns at once and the scheduler sees the request when it is free."""
    assert _run_in_parsed_workflow(tmp_path, SIGTERM_WHILE_LOCKED)[-3:] == [
        "deferred: True",
        "handler returned, stop requested: None",
        "scheduler woken: True stop requested: graceful",
    ]


@pytest.mark.integration
def test_a_finished_run_does_not_wait_for_the_job_rate_timer(tmp_path):
    """workflow/rules/common.smk starts Snakemake's re-evaluation timers as daemon threads
    (inclpv.workflow.snakemake_workarounds): they wake the scheduler as before, and the process of a
    finished run exits with one pending instead of sitting until it fires (up to 1 s after
    every run that ran jobs; here a 600 s timer, which outlasts the subprocess timeout)."""
    assert _run_in_parsed_workflow(tmp_path, REEVALUATION_AT_EXIT)[-2:] == [
        "scheduler woken: True",
        "timers are daemons: True",
    ]


@pytest.mark.parametrize(
    "damage, message",
    [
        ("bytes", "does not match the SHA-256"),
        ("sidecar", "sidecar incremental.meta.json missing"),
        ("version", "artifact schema version"),
    ],
)
def test_next_stage_refuses_a_corrupted_artifact(pipeline, tmp_path, damage, message):
    results = tmp_path / "results"
    shutil.copytree(pipeline / "results" / "synthesis", results / "synthesis")
    target = results / "synthesis" / "duffing" / "incremental.npz"
    if damage == "bytes":
        payload = bytearray(target.read_bytes())
        payload[-100] ^= 0x01
        target.write_bytes(bytes(payload))
    elif damage == "sidecar":
        sidecar_path(target).unlink()
    else:
        meta = json.loads(sidecar_path(target).read_text())
        meta["artifact_schema_version"] += 1
        sidecar_path(target).write_text(json.dumps(meta))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "inclpv",
            "--config",
            str(pipeline / "config" / "config.yaml"),
            "certificate",
            "--synthesis",
            str(target),
            "--output",
            str(tmp_path / "c.npz"),
        ],
        capture_output=True,
        text=True,
        cwd=pipeline,
    )
    assert run.returncode == 1
    assert "Traceback" not in run.stderr
    assert message in run.stderr and "rebuild it: snakemake --cores 2 --forcerun" in run.stderr
    assert not (tmp_path / "c.npz").exists()
