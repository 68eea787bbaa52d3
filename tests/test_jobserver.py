"""The job server (inclpv.workflow.jobserver): a served stage runs in a child of the server with the
job's own streams, directory, environment and exit code; signals reach it; with no server the
job runs itself; the server ends with the process that started it; a Snakemake run serves
its jobs and leaves no server behind."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from inclpv.workflow import jobserver

from .conftest import ROOT, _snakemake_command, copy_repository

pytestmark = pytest.mark.integration  # starts job servers and a Snakemake run: make test, not make test-fast

DISK = ROOT / "config" / "systems" / "disk.yaml"


@pytest.fixture
def server():
    """A job server of this test process; ``$INCLPV_JOBSERVER`` names it while the test runs."""
    jobserver.start()
    yield jobserver._running["server"]
    jobserver.stop()


def inclpv(*args, cwd, env=None, **kwargs):
    """``python -X importtime -m inclpv ARGS`` (the job's own imports on its stderr)."""
    return subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "inclpv", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT / "src"), **(env or {})},
        check=False,
        **kwargs,
    )


def imported(stderr: str, module: str) -> bool:
    """Whether ``python -X importtime`` reports ``module`` imported (at any depth)."""
    return any(
        line.startswith("import time:") and line.rsplit("|", 1)[-1].strip() == module for line in stderr.splitlines()
    )


def children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(p) for p in path.read_text().split()] if path.exists() else []


def gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not Path(f"/proc/{pid}").exists():
            return True
        time.sleep(0.05)
    return False


def test_a_served_stage_runs_in_a_child_of_the_server_as_the_job_would(server, tmp_path):
    """Relative paths from the job's directory (not the server's), the artifact bytes of a
    job run in its own process, and none of the stage's imports in the job's process."""
    (tmp_path / "served").mkdir()
    (tmp_path / "own").mkdir()
    for where in ("served", "own"):
        shutil.copy(DISK, tmp_path / where / "disk.yaml")
    served = inclpv("table-one", "--system-file", "disk.yaml", "--output", "t1.csv", cwd=tmp_path / "served")
    own = inclpv(
        "table-one", "--system-file", "disk.yaml", "--output", "t1.csv", cwd=tmp_path / "own", env={jobserver.ENV: ""}
    )
    assert served.returncode == own.returncode == 0, served.stderr[-2000:] + own.stderr[-2000:]
    assert not imported(served.stderr, "inclpv.workflow.report") and imported(own.stderr, "inclpv.workflow.report")
    for name in ("t1.csv", "t1.md", "t1.tex"):
        assert (tmp_path / "served" / name).read_bytes() == (tmp_path / "own" / name).read_bytes(), name


def test_the_resource_record_says_where_the_job_ran(server, tmp_path):
    """``--resources``: a served job's CPU time is its own (the server paid the imports: less
    than the same job's own process, which imports pandas and the package)."""
    shutil.copy(DISK, tmp_path / "disk.yaml")
    records = {}
    for name, env in (("served", None), ("own", {jobserver.ENV: ""})):
        run = inclpv(
            "--resources",
            f"{name}.tsv",
            "table-one",
            "--system-file",
            "disk.yaml",
            "--output",
            f"{name}.csv",
            cwd=tmp_path,
            env=env,
        )
        assert run.returncode == 0, run.stderr[-2000:]
        header, values = (tmp_path / f"{name}.tsv").read_text().splitlines()
        records[name] = dict(zip(header.split("\t"), values.split("\t")))
    assert records["served"]["process"] == "job server child" and records["own"]["process"] == "own process"
    assert float(records["served"]["cpu_time"]) < float(records["own"]["cpu_time"])
    assert float(records["served"]["max_rss"]) > 0


def test_a_served_stage_reads_the_jobs_environment_and_reports_on_its_stderr(server, tmp_path):
    """INCLPV_CONFIG (the workflow's config overlay) as the job has it; the stage's error
    message on the job's stderr (its log file) and its exit code."""
    missing = tmp_path / "no-such-config.yaml"
    run = inclpv(
        "gamma-table",
        "--output",
        "g.csv",
        "--synthesis",
        "s.npz",
        "--certificate",
        "c.npz",
        cwd=tmp_path,
        env={"INCLPV_CONFIG": str(missing)},
    )
    assert run.returncode == 1
    assert not imported(run.stderr, "inclpv.workflow.stages")
    assert "inclpv gamma-table: error:" in run.stderr and str(missing) in run.stderr


def test_a_stage_that_is_not_served_runs_in_its_own_process(server, tmp_path):
    run = inclpv("check-config", cwd=ROOT)
    assert run.returncode == 0 and "config OK" in run.stdout
    assert imported(run.stderr, "inclpv.workflow.config")


def test_with_no_server_answering_the_job_runs_itself(tmp_path):
    shutil.copy(DISK, tmp_path / "disk.yaml")
    run = inclpv(
        "table-one",
        "--system-file",
        "disk.yaml",
        "--output",
        "t1.csv",
        cwd=tmp_path,
        env={jobserver.ENV: str(tmp_path / "no-server" / "socket")},
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert imported(run.stderr, "inclpv.workflow.report") and (tmp_path / "t1.csv").exists()


@pytest.mark.parametrize("kill", [signal.SIGTERM, signal.SIGKILL])
def test_a_killed_job_stops_its_child(server, tmp_path, kill):
    """The child waits on a FIFO it reads as the system file; SIGTERM to the job's process is
    forwarded to it (exit code 128 + 15), and a SIGKILLed job's child stops itself. The signal
    comes once the child reads the FIFO: it runs its stage, so its job's process has long had
    its pid (a signal before that ends the job without forwarding, which would pass unseen)."""
    fifo = tmp_path / "disk.yaml"
    os.mkfifo(fifo)
    job = subprocess.Popen(
        [sys.executable, "-m", "inclpv", "table-one", "--system-file", str(fifo), "--output", str(tmp_path / "t1.csv")],
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 20
    while not children(server.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    (child,) = children(server.pid)
    writer = None
    while writer is None and time.monotonic() < deadline:
        try:  # succeeds once a reader has the FIFO open; held open (no data) the child's read blocks
            writer = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        except OSError:  # ENXIO: no reader yet
            time.sleep(0.02)
    assert writer is not None, "the child never opened the system file"
    try:
        time.sleep(0.1)
        job.send_signal(kill)
        assert job.wait(10) == (128 + signal.SIGTERM if kill == signal.SIGTERM else -signal.SIGKILL)
        assert gone(child), "the job's child still runs"
    finally:
        os.close(writer)
    assert not (tmp_path / "t1.csv").exists()


def test_the_server_stops_with_the_process_that_started_it(tmp_path):
    """A Snakemake process killed with SIGKILL runs no exit handler: its server notices."""
    starter = subprocess.Popen(
        [
            sys.executable,
            "-c",
            (
                "import time\nfrom inclpv.workflow import jobserver\njobserver.start()\n"
                "print(jobserver._running['server'].pid, jobserver._running['directory'], flush=True)\n"
                "time.sleep(600)"
            ),
        ],
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
        stdout=subprocess.PIPE,
        text=True,
    )
    pid, directory = starter.stdout.readline().split()
    assert Path(directory, "socket").exists()
    starter.kill()
    starter.wait()
    assert gone(int(pid)), "the server outlived its Snakemake process"
    assert not Path(directory).exists()


def test_where_no_server_can_start_the_jobs_run_themselves(tmp_path, monkeypatch, capsys):
    """A socket path longer than a Unix socket allows (a deep TMPDIR): a note, no server."""
    deep = tmp_path / ("d" * 60) / ("e" * 60)
    deep.mkdir(parents=True)
    monkeypatch.setenv("TMPDIR", str(deep))
    monkeypatch.setattr(tempfile, "tempdir", None)
    monkeypatch.delenv(jobserver.ENV, raising=False)
    jobserver.start()
    try:
        assert not jobserver._running and jobserver.ENV not in os.environ
        assert "no job server" in capsys.readouterr().err
        assert not list(deep.iterdir())
    finally:
        jobserver.stop()


def test_a_run_serves_its_jobs_and_leaves_no_server(tmp_path):
    """Table I's job, in a Snakemake run: its process imports none of the stage's modules (the
    server's child does), unlike with ``job_server: false`` or ``--no-hooks`` (no server); no
    server or socket remains."""
    workdir = copy_repository(tmp_path / "repo")
    target = "results/tables/table1_disk_parameters.csv"
    log = workdir / "results" / "logs" / "tables" / "table1.log"
    private = tmp_path / "tmp"  # the runs' own temporary folder: other processes' servers stay out of it
    private.mkdir()
    logs = {}
    for hooks in ((), ("--config", "job_server=False"), ("--no-hooks",)):
        command, env = _snakemake_command(workdir, target, "--cores", "2", "--quiet", *hooks, "--forcerun", target)
        run = subprocess.run(
            command,
            cwd=workdir,
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
            env={**env, "PYTHONPROFILEIMPORTTIME": "1", "TMPDIR": str(private)},
        )
        assert run.returncode == 0, run.stderr[-3000:]
        logs[hooks] = log.read_text()
    assert imported(logs[()], "inclpv.workflow.jobserver") and not imported(logs[()], "inclpv.workflow.report")
    assert imported(logs[("--config", "job_server=False")], "inclpv.workflow.report")
    assert imported(logs[("--no-hooks",)], "inclpv.workflow.report")
    assert not list(private.glob("inclpv-jobs-*"))
    assert not [p for p in Path("/proc").glob("[0-9]*") if _is_server_of(p, workdir)]


def _is_server_of(proc: Path, workdir: Path) -> bool:
    try:
        return (
            b"inclpv.workflow.jobserver" in (proc / "cmdline").read_bytes()
            and Path(os.readlink(proc / "cwd")) == workdir
        )
    except OSError:
        return False
