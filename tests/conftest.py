"""Shared fixtures: the repository's own config, plants and embeddings (built once)."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
import time
import warnings
from pathlib import Path

from inclpv.workflow.reproducibility import PINNED_ENVIRONMENT, pin_kernels

#: The kernel variables the environment set before the tests (kept, as for any user).
SET_BY_THE_ENVIRONMENT = {name: os.environ[name] for name in PINNED_ENVIRONMENT if name in os.environ}
if pin_kernels() and "numpy" in sys.modules:  # a plugin loaded it with the CPU's kernels, not the pipeline's
    raise RuntimeError(
        "numpy was imported before tests/conftest.py pinned its kernels (inclpv.workflow.reproducibility)"
    )

import pytest  # noqa: E402

from inclpv.design.analysis import certify_polytopic  # noqa: E402
from inclpv.design.generalized_plant import build_generalized_plant  # noqa: E402
from inclpv.design.synthesis import synthesize  # noqa: E402
from inclpv.model.embedding import derive_embedding  # noqa: E402
from inclpv.model.nonlinear_plant import NonlinearPlant  # noqa: E402
from inclpv.workflow.config import KINDS, load_global_config, load_systems  # noqa: E402
from inclpv.workflow.stages import certify_options  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SYSTEM_NAMES = ("duffing", "disk", "scorletti")


@pytest.fixture(scope="session")
def settings():
    return load_global_config(ROOT / "config" / "config.yaml")


@pytest.fixture(scope="session")
def specs(settings):
    return load_systems(settings.systems_dir)


@pytest.fixture(scope="session")
def plants(specs):
    return {name: NonlinearPlant.from_spec(spec) for name, spec in specs.items()}


@pytest.fixture(scope="session")
def models(plants, settings):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scorletti's documented range excess
        return {
            (name, kind): derive_embedding(plant, kind, settings.embedding)
            for name, plant in plants.items()
            for kind in KINDS
        }


@pytest.fixture(scope="session")
def generalized(specs, models):
    return {key: build_generalized_plant(specs[key[0]], model) for key, model in models.items()}


class _Computed:
    """``computed[key]`` is ``make(key)``, computed once. Not iterable: what has been computed
    so far depends on the tests that ran before, so a test names the keys it checks."""

    __iter__ = None

    def __init__(self, make):
        self._make = functools.cache(make)

    def __getitem__(self, key):
        return self._make(key)


@pytest.fixture(scope="session")
def syntheses(generalized, settings):
    """The synthesis of each (paper system, kind) with the config's settings, computed on
    first use and shared by the test modules of a process."""
    return _Computed(lambda key: synthesize(generalized[key], settings.synthesis))


@pytest.fixture(scope="session")
def certificates(generalized, syntheses, settings):
    """The analysis certificate of each synthesis (the pipeline's options), on first use."""
    return _Computed(
        lambda key: certify_polytopic(generalized[key], syntheses[key].controller, **certify_options(settings))
    )


@pytest.fixture(scope="session")
def disk_controllers(specs, models, syntheses):
    """The disk, its controllers by kind (the velocity form's is the incremental synthesis)
    and its observer gain L: ``(spec, lpv, L)``."""
    from inclpv.design.observer import design_observer

    spec = specs["disk"]
    L = design_observer(models["disk", "incremental"], spec.static_W3(), spec.observer_decay_rate).L
    lpv = {
        "standard": syntheses["disk", "standard"].controller,
        "incremental": syntheses["disk", "incremental"].controller,
    }
    lpv["velocity"] = lpv["incremental"]
    return spec, lpv, L


@pytest.fixture
def system_dir(tmp_path):
    """A writable copy of config/systems for tests that edit or add system files."""
    target = tmp_path / "systems"
    shutil.copytree(ROOT / "config" / "systems", target)
    return target


def copy_repository(target: Path) -> Path:
    """``target``: a new copy of what the workflow runs on (Snakefile, workflow, config, src)."""
    target.mkdir()
    for item in ("Snakefile", "workflow", "config", "src"):
        source = ROOT / item
        (shutil.copytree if source.is_dir() else shutil.copy2)(source, target / item)
    return target


def _snakemake_command(workdir, *args):
    """The command line and environment that run Snakemake in ``workdir`` with this interpreter."""
    return [sys.executable, "-m", "snakemake", *args], {**os.environ, "PYTHONPATH": str(workdir / "src")}


def snakemake(workdir, *args, check=True):
    """Run Snakemake in ``workdir`` with this interpreter; raise with its output on failure."""
    command, env = _snakemake_command(workdir, *args)
    run = subprocess.run(command, cwd=workdir, capture_output=True, text=True, env=env, timeout=1800)
    if check and run.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{run.stdout}\n{run.stderr}")
    return run


# --------------------------------------------------------------------------- the shared pipeline run
#
# One full replication serves every test that needs one, in every pytest-xdist worker
# (`make test` runs two). The first process that sees such a test among the collected ones
# starts it in the background, so that the tests that need none run meanwhile; the modules
# that need it are ordered last. Tests treat the run as read-only: whatever reruns a
# stage works in a copy.

PIPELINE_TIMEOUT = 1800.0


#: Whether this process collected a test that needs the pipeline run.
_COLLECTED = {"pipeline": False}


def _uses_pipeline(item) -> bool:
    return "pipeline" in getattr(item, "fixturenames", ())


def pytest_collection_modifyitems(config, items):
    """The modules that need the pipeline run after the others (a stable reordering,
    identical in every xdist worker); a test that needs it is marked ``pipeline``
    (``make test-fast`` runs the others)."""
    for item in items:
        if _uses_pipeline(item):
            item.add_marker(pytest.mark.pipeline)
            _COLLECTED["pipeline"] = True
    needs = {item.path for item in items if _uses_pipeline(item)}
    items.sort(key=lambda item: item.path in needs)


class SharedPipeline:
    """The test run's pipeline run in ``root`` (a directory every pytest-xdist worker sees)."""

    def __init__(self, root: Path):
        self.home = root / "shared-pipeline"
        self.repo = self.home / "repo"
        self.log = self.home / "snakemake.log"
        self.returncode = self.home / "returncode"
        self.process: subprocess.Popen | None = None

    def start(self) -> None:
        """Copy the repository and start ``snakemake --cores 2`` in it, once per test run
        (the directory's creation decides which process does)."""
        try:
            self.home.mkdir()
        except FileExistsError:
            return
        copy_repository(self.repo)
        command, env = _snakemake_command(self.repo, "--cores", "2", "--quiet")
        # the return code, written by a wrapper: the other workers cannot wait for this process
        done = str(self.returncode)
        script = (
            f"import pathlib, subprocess; log = open({str(self.log)!r}, 'w'); "
            f"code = subprocess.call({command!r}, stdout=log, stderr=subprocess.STDOUT); "
            f"pathlib.Path({done!r} + '.tmp').write_text(str(code)); "
            f"pathlib.Path({done!r} + '.tmp').rename({done!r})"
        )
        self.process = subprocess.Popen(
            [sys.executable, "-c", script], cwd=self.repo, env=env, stdin=subprocess.DEVNULL
        )

    def finish(self) -> None:
        """Wait for the run this process started (a worker whose own tests ended early
        leaves it to the others that wait for it, never orphaned)."""
        if self.process is not None:
            self.process.wait(timeout=PIPELINE_TIMEOUT)

    def wait(self) -> Path:
        """The finished run's repository; an AssertionError with Snakemake's output if it failed."""
        self.start()
        deadline = time.monotonic() + PIPELINE_TIMEOUT
        while not self.returncode.exists():
            if time.monotonic() > deadline:
                raise AssertionError(
                    f"the shared pipeline run did not finish in {PIPELINE_TIMEOUT:.0f} s: "
                    f"{self.log.read_text() if self.log.exists() else ''}"
                )
            if self.process is not None and self.process.poll() is not None and not self.returncode.exists():
                raise AssertionError(
                    f"the shared pipeline run ended without a return code (exit {self.process.returncode})"
                )
            time.sleep(0.2)
        if self.returncode.read_text() != "0":
            raise AssertionError(f"snakemake --cores 2 failed in the shared pipeline run:\n{self.log.read_text()}")
        return self.repo


@pytest.fixture(scope="session")
def shared_pipeline(tmp_path_factory):
    base = tmp_path_factory.getbasetemp()
    shared = SharedPipeline(base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base)
    yield shared
    shared.finish()


@pytest.fixture(scope="session", autouse=True)
def _start_the_pipeline_early(shared_pipeline):
    if _COLLECTED["pipeline"]:
        shared_pipeline.start()


@pytest.fixture(scope="session")
def pipeline(shared_pipeline):
    """A copy of the repository in which `snakemake --cores 2` has run the whole pipeline."""
    return shared_pipeline.wait()


def installed_tool(script: str) -> tuple[str | None, str]:
    """``(path, "")`` of the tool a workflow script finds or installs (it prints the path),
    or ``(None, why not)``."""
    run = subprocess.run(["bash", str(ROOT / script)], capture_output=True, text=True, timeout=900)
    if run.returncode != 0:
        return None, run.stderr.strip()
    return run.stdout.strip().splitlines()[-1], ""


@pytest.fixture(scope="session")
def compiler():
    """The system C compiler (workflow/export/cc.sh installs gcc where it is missing)."""
    path, why = installed_tool("workflow/export/cc.sh")
    if path is None:
        pytest.fail(f"no C compiler, and none can be installed: {why}")
    return path


@pytest.fixture
def chromium():
    """Debian's Chromium (installed by workflow/jupyter/chromium.sh when missing): its path."""
    path, why = installed_tool("workflow/jupyter/chromium.sh")
    if path is None:
        pytest.skip(f"no Chromium here and it cannot be installed: {why}")
    return path
