"""A forking job server for one Snakemake run: the jobs' Python start-up and imports paid once.

Every job of the pipeline is a ``python -m inclpv STAGE ...`` process, and every such process
starts Python and imports what its stage needs: 0.4-0.9 s for a figure or table job
(matplotlib, pandas), 1-2 s for a design or simulation job (sympy, cvxpy, python-control,
scipy), more than many of them then compute. For the duration of one ``snakemake``
command on the local machine, the workflow (``workflow/rules/common.smk``, ``onstart``:
:func:`start`) runs one server process. A job of a served stage (:data:`SERVED`: all but the
notebooks, which start a kernel of their own) hands its command line, working directory,
environment and standard streams (its log file) to the server over a Unix socket
(``$INCLPV_JOBSERVER``); the server imports that stage's modules the first time a job of it
comes, forks, and the child runs ``inclpv.workflow.cli.main`` on the job's command line, as the
job's own process would: the same code on the same inputs, the same artifacts, bit for bit.
The job's process waits for the child's exit code and exits with it; it forwards SIGTERM,
SIGINT and SIGHUP to the child, and a child whose job process is gone stops itself. The server
reaps its children, so their CPU time counts in the run's.

Where no server takes the job (no ``$INCLPV_JOBSERVER``, a cluster's node, a server that
stopped), it runs in its own process as before. A server lives as long as the Snakemake
process that started it, even one that was killed. A job's resource record
(``python -m inclpv --resources TSV``, ``results/benchmarks/``) says where it ran.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import sys

#: The environment variable that names the server's socket.
ENV = "INCLPV_JOBSERVER"
#: The served stages of ``python -m inclpv``, with the modules the server imports for each
#: the first time a job of that stage comes (the stage imports the rest itself).
SERVED = {
    "figure": (
        "inclpv.workflow.figures",
        "matplotlib.pyplot",
        "matplotlib.backends.backend_pdf",
        "matplotlib.backends.backend_agg",
    ),
    "table-one": ("inclpv.workflow.report",),
    "replication": ("inclpv.workflow.report",),
    "gamma-table": ("inclpv.workflow.stages", "pandas"),
    "embedding-table": ("inclpv.workflow.stages", "pandas"),
    "metrics": ("inclpv.workflow.stages", "inclpv.loop.metrics", "pandas"),
    "design": (
        "inclpv.workflow.stages",
        "inclpv.model.embedding",
        "inclpv.design.generalized_plant",
        "inclpv.design.synthesis",
        "inclpv.design.analysis",
        "inclpv.design.observer",
    ),
    "simulations": ("inclpv.workflow.stages", "inclpv.loop.simulation", "inclpv.loop.metrics", "pandas", "sksundae"),
    "simulation": ("inclpv.workflow.stages", "inclpv.loop.simulation", "inclpv.control.sampled", "pandas", "sksundae"),
    "velocity-variants": (
        "inclpv.workflow.stages",
        "inclpv.loop.simulation",
        "inclpv.loop.metrics",
        "pandas",
        "sksundae",
    ),
    "incremental-gain": (
        "inclpv.workflow.stages",
        "inclpv.studies.incremental_gain",
        "inclpv.design.analysis",
        "pandas",
    ),
    "incremental-gain-table": ("inclpv.workflow.stages", "pandas"),
    "sweep": (
        "inclpv.workflow.stages",
        "inclpv.studies.sweep",
        "inclpv.loop.simulation",
        "inclpv.loop.metrics",
        "pandas",
        "sksundae",
    ),
    "sweep-table": ("inclpv.workflow.stages", "pandas"),
}
#: Seconds between the server's checks that the process that started it still runs.
PARENT_POLL = 0.5
#: Seconds a stopped server waits for its last children to end (and :func:`stop` for it).
STOP_TIMEOUT = 5.0
#: Seconds a job's process has to send its request once connected.
REQUEST_TIMEOUT = 10.0
#: The thread counts Snakemake gives a one-thread job (numpy's BLAS reads them at import, in
#: the server, so the server is started with them).
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "GOTO_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)
_HEADER = struct.Struct("!I")
_CODE = struct.Struct("!i")


#: The options of ``python -m inclpv`` before the stage that take a value.
_VALUED_OPTIONS = ("--config", "--resources")


def stage_of(argv) -> str | None:
    """The stage of a ``python -m inclpv`` command line (its first positional argument)."""
    args = iter(argv)
    for arg in args:
        if arg in _VALUED_OPTIONS:
            next(args, None)
        elif not arg.startswith("-"):
            return arg
    return None


# --------------------------------------------------------------------------- the job's side


class _Interrupted(Exception):
    """A signal reached the job's process before its child's pid did."""


def run(argv) -> int | None:
    """Run ``python -m inclpv argv`` in a child of the job server and return its exit code;
    None where no server takes it (not a served stage, no ``$INCLPV_JOBSERVER``, no server
    answering before it started the job): the caller then runs the job itself."""
    path = os.environ.get(ENV)
    if not path or stage_of(argv) not in SERVED:
        return None
    child, received = [], []

    def forward(signum, frame):  # to the child; before there is one: stop waiting for it
        received.append(signum)
        if not child:
            raise _Interrupted
        try:
            os.kill(child[0], signum)
        except ProcessLookupError:
            pass

    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as connection:
        try:
            connection.connect(path)
        except OSError:
            return None
        handlers = {signum: signal.signal(signum, forward) for signum in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)}
        try:
            request = json.dumps({"argv": list(argv), "cwd": os.getcwd(), "env": dict(os.environ)}).encode()
            socket.send_fds(connection, [_HEADER.pack(len(request)) + request], [0, 1, 2])
            with connection.makefile("rb") as reply:
                pid = _read_code(reply)
                if pid is not None:
                    child.append(pid)
                    code = _read_code(reply)
        except _Interrupted:  # closing the connection stops a child that has started meanwhile
            return 128 + received[0]
        except OSError:
            pid, code = (None, None) if not child else (child[0], None)
    if pid is None:  # the server closed the connection before it started the job: run it here
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        return None
    if code is not None:
        return code
    if received:
        return 128 + received[0]
    print(f"inclpv: the job's process {pid} in the job server ended without an exit code", file=sys.stderr)
    return 1


def _read_code(stream) -> int | None:
    data = stream.read(_CODE.size)
    return _CODE.unpack(data)[0] if len(data) == _CODE.size else None


# --------------------------------------------------------------------------- the server's side


class _Stop(Exception):
    """Raised by the server's SIGTERM or SIGINT handler while it waits for a job."""


def serve(listener: socket.socket, parent: int, directory: str) -> None:
    """Fork one child per job that connects to ``listener``, until the process ``parent``
    is gone or a SIGTERM or SIGINT arrives; then remove ``directory``, the socket's."""
    state = {"stopping": False, "waiting": False}

    def stop_serving(signum, frame):
        state["stopping"] = True
        if state["waiting"]:  # interrupt the wait at once (a request being handled completes)
            raise _Stop

    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, stop_serving)
    from . import cli  # noqa: F401 - first: it pins the numerical kernels before numpy is loaded

    loaded = set()
    listener.settimeout(PARENT_POLL)
    try:
        while not state["stopping"] and os.getppid() == parent:
            _reap()
            state["waiting"] = True
            try:
                connection, _ = listener.accept()
            except (TimeoutError, InterruptedError):
                continue
            finally:
                state["waiting"] = False
            with connection:
                _start_job(connection, listener, loaded)
    except _Stop:  # a connection accepted as the signal came is closed: its job runs itself
        pass
    listener.close()
    if state["stopping"]:  # stopped by the run: its jobs are done, their children are ending
        _reap(within=STOP_TIMEOUT)
    _remove(directory)


def _start_job(connection: socket.socket, listener: socket.socket, loaded: set) -> None:
    """Receive one job, import its stage's modules (once per server: ``loaded``) and fork the
    child that runs it. A request that cannot be read, or a stage whose modules fail to
    import, returns without a child: the connection closes and the job runs itself."""
    import importlib

    try:
        request, fds = _receive(connection)
    except (OSError, ValueError):
        return
    try:
        for module in SERVED.get(stage_of(request["argv"]), ()):
            if module not in loaded:
                importlib.import_module(module)
                loaded.add(module)
    except Exception as err:
        print(f"inclpv job server: {err!r}; the job runs in its own process", file=sys.stderr)
        _close(fds)
        return
    sys.stdout.flush()
    sys.stderr.flush()
    if os.fork() == 0:  # the child ends here, as multiprocessing's do: no interpreter teardown
        code = 1
        try:
            listener.close()
            code = _child(connection, request, fds)
        finally:
            os._exit(code & 0xFF)
    _close(fds)


def _close(fds) -> None:
    for fd in fds:
        os.close(fd)


def _reap(within: float = 0.0) -> None:
    """Wait for the children that have ended (all of them, for up to ``within`` seconds):
    a reaped child's CPU time counts in the server's, and so in the Snakemake process'."""
    import time

    deadline = time.monotonic() + within
    while True:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            if time.monotonic() >= deadline:
                return
            time.sleep(0.01)


def _remove(directory: str) -> None:
    import shutil

    shutil.rmtree(directory, ignore_errors=True)


def _receive(connection: socket.socket):
    """The request of a job's process: ``({"argv", "cwd", "env"}, [stdin, stdout, stderr])``."""
    connection.settimeout(REQUEST_TIMEOUT)
    message, fds, _, _ = socket.recv_fds(connection, 1 << 16, 3)
    try:
        if len(fds) != 3 or len(message) < _HEADER.size:
            raise ValueError("not a job request")
        size, message = _HEADER.unpack(message[: _HEADER.size])[0], message[_HEADER.size :]
        while len(message) < size:
            chunk = connection.recv(size - len(message))
            if not chunk:
                raise ValueError("a truncated job request")
            message += chunk
        request = json.loads(message)
    except (OSError, ValueError):
        _close(fds)
        raise
    connection.settimeout(None)
    return request, fds


def _child(connection: socket.socket, request: dict, fds) -> int:
    """In the forked child: take over the job's streams, directory and environment, run the
    stage as ``python -m inclpv`` would, send the exit code. Returns it."""
    import threading
    import traceback

    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    for fd, target in zip(fds, (0, 1, 2)):
        os.dup2(fd, target)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    sys.argv = [sys.argv[0], *request["argv"]]
    done = threading.Event()
    connection.sendall(_CODE.pack(os.getpid()))
    threading.Thread(target=_stop_without_job, args=(connection, done), daemon=True).start()
    try:
        from .cli import main

        code = main(request["argv"], process="job server child")
    except SystemExit as exit_:  # as the interpreter ends on one: None is 0, a message is printed and 1
        code = 0 if exit_.code is None else exit_.code
        if not isinstance(code, int):
            print(code, file=sys.stderr)
            code = 1
    except BaseException:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    done.set()
    try:
        connection.sendall(_CODE.pack(int(code)))
    except OSError:
        pass
    return int(code)


def _stop_without_job(connection: socket.socket, done) -> None:
    """In a child: stop (SIGTERM to itself) when the job's process closes the connection
    (it was killed) before the child is done."""
    try:
        connection.recv(1)
    except OSError:
        pass
    if not done.is_set():
        os.kill(os.getpid(), signal.SIGTERM)


# --------------------------------------------------------------------------- lifecycle

_running: dict = {}


def start() -> None:
    """Start a job server for this process (a Snakemake run on the local machine) and set
    ``$INCLPV_JOBSERVER`` for its jobs. The socket listens before this returns, so no job
    misses it; the server stops with :func:`stop`, at this process' exit, or when this
    process is killed. Where no server can start (no Unix socket in the temporary directory,
    say), it says so on stderr and the jobs run in their own processes."""
    import atexit
    import subprocess
    import tempfile

    if _running:
        return
    directory = None
    try:
        directory = tempfile.mkdtemp(prefix="inclpv-jobs-")
        path = os.path.join(directory, "socket")
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as listener:
            listener.bind(path)
            listener.listen(64)  # jobs wait here while the server starts and imports
            env = os.environ | dict.fromkeys(THREAD_VARIABLES, "1")
            server = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "inclpv.workflow.jobserver",
                    str(listener.fileno()),
                    str(os.getpid()),
                    directory,
                ],
                stdin=subprocess.DEVNULL,
                pass_fds=[listener.fileno()],
                env=env,
            )
    except OSError as err:
        print(f"inclpv: no job server ({err}); every job starts its own process", file=sys.stderr)
        if directory:
            _remove(directory)
        return
    _running.update(server=server, directory=directory, path=path)
    os.environ[ENV] = path
    atexit.register(stop)


def stop() -> None:
    """Stop this process' job server (the jobs it started finish) and remove its socket."""
    import subprocess

    if not _running:
        return
    if os.environ.get(ENV) == _running["path"]:
        del os.environ[ENV]
    server = _running["server"]
    if server.poll() is None:
        server.terminate()
        try:
            server.wait(2 * STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    _remove(_running["directory"])
    _running.clear()


def _main(argv) -> None:
    """``python -m inclpv.workflow.jobserver FD PARENT DIRECTORY``: the server process of :func:`start`."""
    serve(socket.socket(fileno=int(argv[0])), int(argv[1]), argv[2])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # without the teardown of the modules it loaded: the run waits for this exit


if __name__ == "__main__":
    _main(sys.argv[1:])
