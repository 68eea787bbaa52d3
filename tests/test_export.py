"""Controller code for a target (inclpv.export_c): the generated C99 compiles without a
warning, and run by ctypes in lockstep with the Python discrete controller inside a
sampled-data loop (the same measurement, reference and disturbance at every sample) it gives
the same command at every sample: on the full disturbed disk scenario with each controller
kind, and on a two-input two-output example. What it does not cover is refused."""

import ctypes
import subprocess
from dataclasses import replace

import numpy as np
import pytest

from inclpv.control.export import export_c
from inclpv.control.sampled import Sampling
from inclpv.design.observer import design_observer
from inclpv.errors import ExportError
from inclpv.loop.simulation import build_closed_loop, simulate

from .conftest import ROOT

pytestmark = pytest.mark.integration

#: Largest difference |u_C - u_Python| at a sample, relative to the run's largest |u_Python|
#: (per channel: the command's scale; u crosses zero). The two evaluate the same formulas in
#: other orders (and the matrix exponential by another algorithm); what differs is round-off,
#: carried by the controllers' own recursion over the 10 000 samples of a disk run.
AGREEMENT = 1e-12


def _doubles(values):
    values = np.atleast_1d(np.asarray(values, float))
    return (ctypes.c_double * len(values))(*values.tolist())


class Lockstep:
    """The loop's discrete controller, with the compiled one stepped on the same inputs."""

    def __init__(self, inner, library, name: str, n_state: int, n_u: int):
        self.inner, self.n_u, self.commands = inner, n_u, []
        self.state = (ctypes.c_double * n_state)()
        self.init, self.step = getattr(library, f"{name}_init"), getattr(library, f"{name}_step")

    def initial(self, plant, r0, x0):
        self.init(self.state, _doubles(r0))
        return self.inner.initial(plant, r0, x0)

    def output(self, plant, W3, saturate, z, x, y, r, d):
        u, work = self.inner.output(plant, W3, saturate, z, x, y, r, d)
        out = (ctypes.c_double * self.n_u)()
        self.step(self.state, _doubles(x), _doubles(r), _doubles(d), out)
        self.commands.append((np.array(out[:]), np.asarray(u, float)))
        return u, work

    @property
    def samples(self) -> int:
        return len(self.commands)

    @property
    def worst(self) -> float:
        """The largest |u_C - u_Python| over the run, relative to the largest |u_Python|."""
        c, python = (np.array(column) for column in zip(*self.commands))
        return float((np.abs(c - python).max(axis=0) / np.abs(python).max(axis=0)).max())

    def update(self, *args):
        return self.inner.update(*args)


def _compiled(compiler, loop, tmp_path, name):
    source, header = export_c(loop, tmp_path, name, design={"gamma": 1.0})
    library = tmp_path / f"lib{name}.so"
    run = subprocess.run(
        [
            compiler,
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-shared",
            "-fPIC",
            "-o",
            str(library),
            str(source),
            "-lm",
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    n_state = int(next(line for line in header.read_text().splitlines() if "_N_STATE " in line).split()[-1])
    return ctypes.CDLL(str(library)), n_state


@pytest.fixture(scope="module")
def disk(disk_controllers):
    return disk_controllers


@pytest.mark.parametrize("kind", ["standard", "incremental", "velocity"])
def test_the_exported_controller_is_the_python_controller_on_the_disturbed_disk(compiler, disk, kind, tmp_path):
    """The disk's disturbed scenario (50 s, 10 001 samples at 5 ms, the encoder and the
    noise of the system file, the input saturated): the C step's u equals the Python
    controller's at every sample, and the run completes."""
    spec, lpv, L = disk
    loop = build_closed_loop(
        spec, kind, lpv[kind], spec.scenarios["disturbed"], L, sampling=Sampling.from_spec(spec.sampling)
    )
    library, n_state = _compiled(compiler, loop, tmp_path, f"disk_{kind}")
    loop.discrete = Lockstep(loop.discrete, library, f"disk_{kind}", n_state, 1)
    frame, info = simulate(loop)
    assert info["status"] == "completed" and loop.discrete.samples == 10_001
    assert len(frame) == 10_001 + spec.sampling.intersample * 10_000
    assert loop.discrete.worst < AGREEMENT, loop.discrete.worst


@pytest.fixture(scope="module")
def disk_designed_at_5ms(settings):
    """The disk's controllers designed at 5 ms (synthesize_discrete, the sampled_design block's
    weights) and the block's observer."""
    import inclpv
    from inclpv.design.discrete_synthesis import synthesize_discrete

    spec = inclpv.load_system(ROOT / "config" / "systems" / "disk.yaml")
    fitted = replace(spec, weights=spec.sampled_design.weights)
    models = {
        kind: inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), kind, settings.embedding)
        for kind in ("standard", "incremental")
    }
    designs = {
        kind: synthesize_discrete(inclpv.build_generalized_plant(fitted, model), 0.005, settings.synthesis)
        for kind, model in models.items()
    }
    L = design_observer(models["incremental"], spec.static_W3(), spec.sampled_design.observer_decay_rate).L
    return spec, designs, L


@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_the_exported_discrete_design_is_the_python_controller(compiler, disk_designed_at_5ms, kind, tmp_path):
    """A controller designed in discrete time: the C step interpolates its vertex matrices as
    the Python one does, and gives the same u at every sample of the disturbed disk (encoder,
    noise, saturation)."""
    spec, designs, L = disk_designed_at_5ms
    loop = build_closed_loop(
        spec, kind, designs[kind].controller, spec.scenarios["disturbed"], L, sampling=Sampling.from_spec(spec.sampling)
    )
    library, n_state = _compiled(compiler, loop, tmp_path, f"designed_{kind}")
    source = (tmp_path / f"designed_{kind}.c").read_text()
    assert "designed in discrete time" in source and "#define DESIGNED 1" in source
    loop.discrete = Lockstep(loop.discrete, library, f"designed_{kind}", n_state, 1)
    frame, info = simulate(loop)
    assert info["status"] == "completed" and loop.discrete.samples == 10_001
    assert loop.discrete.worst < AGREEMENT, loop.discrete.worst


def test_the_exported_controller_of_a_two_input_two_output_plant(compiler, settings, tmp_path):
    """two_masses (two inputs, two outputs), incremental controller with its observer, Tustin
    at 2 ms with one sample of delay, on 5 s of its disturbed scenario: the same u in both
    channels at every sample."""
    import inclpv

    spec = inclpv.load_system(ROOT / "config" / "examples" / "two_masses.yaml")
    plant = inclpv.NonlinearPlant.from_spec(spec)
    model = inclpv.derive_embedding(plant, "incremental", settings.embedding)
    lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model), settings.synthesis).controller
    L = design_observer(model, spec.static_W3(), spec.observer_decay_rate).L
    scenario = replace(spec.scenarios["disturbed"], horizon=5.0)
    loop = build_closed_loop(spec, "incremental", lpv, scenario, L, sampling=Sampling(0.002, "tustin", delay=1))
    library, n_state = _compiled(compiler, loop, tmp_path, "two_masses")
    loop.discrete = Lockstep(loop.discrete, library, "two_masses", n_state, 2)
    frame, info = simulate(loop)
    assert info["status"] == "completed" and loop.discrete.samples == 2501
    assert loop.discrete.worst < AGREEMENT, loop.discrete.worst


@pytest.mark.parametrize("kind", ["incremental", "velocity"])
def test_the_exported_controller_with_a_prefiltered_reference(compiler, specs, syntheses, kind, tmp_path):
    """Scorletti's disturbed scenario, its reference through the prefilter F(s) = 1000/(s + 1000)
    (the incremental controller's steady-state generator has states, the velocity form filters
    its reference), at Ts = 0.1 ms for 2 s (the first step at 1 s): the same u at every sample."""
    spec = specs["scorletti"]
    scenario = replace(spec.scenarios["disturbed"], horizon=2.0)
    assert scenario.prefilter is not None
    loop = build_closed_loop(
        spec,
        kind,
        syntheses["scorletti", "incremental"].controller,
        scenario,
        ideal_observer=True,
        sampling=Sampling(1e-4),
    )
    assert (loop.discrete.continuous.steady.n if kind == "incremental" else loop.discrete.F.n) > 0
    library, n_state = _compiled(compiler, loop, tmp_path, f"scorletti_{kind}")
    loop.discrete = Lockstep(loop.discrete, library, f"scorletti_{kind}", n_state, 1)
    frame, info = simulate(loop)
    assert info["status"] == "completed" and loop.discrete.samples == 20_001
    assert loop.discrete.worst < AGREEMENT, loop.discrete.worst


def test_the_exported_controller_of_a_plant_without_a_closed_form_equilibrium(compiler, settings, tmp_path):
    """friction_oscillator (tanh friction: its equilibria by Newton's method), incremental
    controller with its observer, on 14 s of its disturbed scenario at its 5 ms (two reference
    steps): the C step's Newton gives the same steady state, and the same u at every sample."""
    import inclpv

    spec = inclpv.load_system(ROOT / "config" / "examples" / "friction_oscillator.yaml")
    plant = inclpv.NonlinearPlant.from_spec(spec)
    model = inclpv.derive_embedding(plant, "incremental", settings.embedding)
    lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model), settings.synthesis).controller
    L = design_observer(model, spec.static_W3(), spec.observer_decay_rate).L
    loop = build_closed_loop(
        spec,
        "incremental",
        lpv,
        replace(spec.scenarios["disturbed"], horizon=14.0),
        L,
        sampling=Sampling.from_spec(spec.sampling),
    )
    assert loop.discrete.continuous.steady.method == "newton"
    library, n_state = _compiled(compiler, loop, tmp_path, "friction")
    loop.discrete = Lockstep(loop.discrete, library, "friction", n_state, 1)
    frame, info = simulate(loop)
    assert info["status"] == "completed" and loop.discrete.samples == 2801
    assert loop.discrete.worst < AGREEMENT, loop.discrete.worst


def test_what_the_export_does_not_cover_is_refused(disk, specs, syntheses, tmp_path):
    """A continuous loop, a name that is not a C identifier, and a steady state the export
    does not know (an equilibrium by an unknown method) each get one message; nothing is
    written."""
    from inclpv.control.realization import SteadyState

    spec, lpv, L = disk
    continuous = build_closed_loop(spec, "standard", lpv["standard"], spec.scenarios["disturbed"])
    with pytest.raises(ExportError, match="needs a sampled-data loop"):
        export_c(continuous, tmp_path)
    sampled = build_closed_loop(
        spec, "standard", lpv["standard"], spec.scenarios["disturbed"], sampling=Sampling(0.005)
    )
    with pytest.raises(ExportError, match="not a C identifier"):
        export_c(sampled, tmp_path, "disk-standard")
    loop = build_closed_loop(
        spec, "incremental", lpv["incremental"], spec.scenarios["disturbed"], L, sampling=Sampling(0.005)
    )
    table = SteadyState(mode="equilibrium", n=0, equilibrium=lambda r: (np.zeros(2), np.zeros(1)), method="table")
    loop.discrete.continuous = replace(loop.discrete.continuous, steady=table)
    with pytest.raises(ExportError, match="mode 'equilibrium' \\(table\\) has no C form"):
        export_c(loop, tmp_path, "disk_table")
    assert not list(tmp_path.iterdir())
