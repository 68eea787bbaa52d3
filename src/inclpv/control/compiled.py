"""Sampled-data runs in compiled code (software in the loop): the controller that
:func:`~inclpv.control.export.export_c` writes, and the plant between the samples, both compiled
and called through ctypes.

:func:`compile_loop` turns a sampled-data loop into one that :func:`~inclpv.loop.simulation.simulate`
runs with

* the exported C controller in place of the Python one (the same command to round-off:
  ``tests/test_export.py``), which also reports the signals a run logs;
* the plant ``dx/dt = f(x) + B u`` integrated from sample to sample, with the input held, by
  the Dormand–Prince 5(4) pair with the run's tolerances (Hairer, Nørsett and Wanner,
  *Solving Ordinary Differential Equations I*, Section II.5 and II.4's step-size control),
  in C: an integrator that scipy can call without a Python function per evaluation does
  not exist, and the Python call is what costs.

The measurements, the inputs and the logging stay the Python loop's, so a compiled run has
the same columns, noise and quantization as a Python run; what differs is the plant
integrator's error (within the tolerances) and the controller's round-off.
"""

from __future__ import annotations

import copy
import ctypes
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ..errors import ExportError
from .c import fill
from .export import _drift_function, export_c
from .sampled import SampledIncremental

__all__ = ["compile_loop", "find_compiler", "CompiledController", "CompiledPlant"]

#: Steps of the plant integrator allowed between two logged points before a run is stopped.
MAX_STEPS = 100_000


def find_compiler(compiler: str | None = None) -> str:
    """The C compiler to use: ``compiler``, else ``$CC``, else the first of cc, gcc, clang on PATH.

    Raises
    ------
    ExportError
        None of them is found.

    Examples
    --------
    >>> Path(find_compiler()).name in {"cc", "gcc", "clang"} or "CC" in os.environ
    True
    """
    candidates = [compiler] if compiler else [os.environ.get("CC"), "cc", "gcc", "clang"]
    for candidate in filter(None, candidates):
        found = shutil.which(candidate)
        if found:
            return found
    raise ExportError(
        f"no C compiler found (looked for {[c for c in candidates if c]}); install one "
        "(workflow/export/cc.sh installs gcc) or run the loop with its Python controller"
    )


def _build(compiler: str, sources: list[Path], directory: Path, name: str) -> ctypes.CDLL:
    library = directory / f"lib{name}.so"
    run = subprocess.run(
        [
            compiler,
            "-std=c99",
            "-O2",
            "-shared",
            "-fPIC",
            "-DINCLPV_SIGNALS",
            "-o",
            str(library),
            *map(str, sources),
            "-lm",
        ],
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        raise ExportError(f"{compiler} could not compile the generated code of {name}:\n{run.stderr.strip()}")
    return ctypes.CDLL(str(library))


class _Buffer:
    """A float array that C reads or writes, with its address kept (a ctypes conversion per
    call costs more than the call)."""

    def __init__(self, size: int):
        self.array = np.zeros(max(int(size), 1))
        self.address = self.array.ctypes.data
        self._view = self.array[: int(size)]

    def put(self, values) -> int:
        self._view[...] = values
        return self.address


def _void_arguments(function, count: int):
    """``function`` taking ``count`` addresses and returning nothing."""
    function.argtypes = [ctypes.c_void_p] * count
    function.restype = None
    return function


class CompiledController:
    """The exported C controller of a sampled loop, with the interface of the sampled
    controllers of :mod:`inclpv.control.sampled` (``initial``, ``output``, ``update``). Its state
    lives in C: ``update`` has nothing to do, since ``NAME_step`` computes the command and
    advances the state at once."""

    def __init__(self, loop, library: ctypes.CDLL, name: str, n_state: int):
        self.continuous, self.incremental = loop.discrete.continuous, isinstance(loop.discrete, SampledIncremental)
        plant = loop.plant
        n, n_u, n_y, n_p = plant.n_states, plant.n_inputs, plant.n_outputs, self.continuous.lpv.vertices.shape[1]
        self._init = _void_arguments(getattr(library, f"{name}_init"), 2)
        self._step = _void_arguments(getattr(library, f"{name}_step_logged"), 6)
        self._state, self._x, self._r, self._d, self._u = (_Buffer(k) for k in (n_state, n, n_y, n_u, n_u))
        sizes = (n_p, n_p, n, n_y, n_u)  # p, rho, x*, y*, d_hat in one buffer: one copy per sample
        self._logged, self._bounds = _Buffer(sum(sizes)), np.cumsum((0, *sizes))

    def initial(self, plant, r0, x0) -> np.ndarray:
        self._init(self._state.address, self._r.put(r0))
        return np.zeros(0)

    def output(self, plant, W3, saturate, z, x, y, r, d):
        """``(u, work)``: the C step's command and the signals it logged."""
        self._step(
            self._state.address, self._x.put(x), self._r.put(r), self._d.put(d), self._u.address, self._logged.address
        )
        logged, b = self._logged.array.copy(), self._bounds
        p, rho, x_star, y_star, d_hat = (logged[b[i] : b[i + 1]] for i in range(5))
        if self.incremental:
            signals = {"p": p, "rho": rho, "x_star": x_star, "y_star": y_star, "d_hat": d_hat}
        else:
            signals = {"p": p, "rho": None}
        return self._u.array[: len(self._u._view)].copy(), {"signals": signals}

    def update(self, plant, W3, saturate, z, work, u_applied, y, d) -> np.ndarray:
        return z


class CompiledPlant:
    """The plant ``dx/dt = f(x) + B u`` with u held, integrated in C by Dormand–Prince 5(4)."""

    def __init__(self, library: ctypes.CDLL, n: int, n_u: int):
        self.n, self._h = n, ctypes.c_double(0.0)
        self._advance = library.plant_advance
        self._advance.restype = ctypes.c_int
        self._advance.argtypes = [
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_int,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_double,
            ctypes.c_double,
            ctypes.c_void_p,
            ctypes.c_long,
        ]
        self._x, self._u = _Buffer(n), _Buffer(n_u)
        self._h_address = ctypes.addressof(self._h)

    def advancer(self, rtol: float, atol: float):
        """``advance(x, u_plant, times) -> states at times`` (the first row: x), for
        :func:`inclpv.loop.simulation.simulate`."""
        self._h.value = 0.0

        def advance(x, u_plant, times):
            times = np.ascontiguousarray(times, float)
            out = np.empty((len(times), self.n))
            code = self._advance(
                self._x.put(x),
                self._u.put(u_plant),
                len(times),
                times.ctypes.data,
                out.ctypes.data,
                rtol,
                atol,
                self._h_address,
                MAX_STEPS,
            )
            if code:
                out[-1] = np.nan  # the loop reports it: the plant state is not finite
            return out

        return advance


def compile_loop(loop, compiler: str | None = None):
    """The sampled-data loop with its controller and plant compiled (software in the loop).

    Parameters
    ----------
    loop : ClosedLoop
        A sampled-data loop (``build_closed_loop(..., sampling=...)``) whose controller
        :func:`~inclpv.control.export.export_c` covers.
    compiler : str, optional
        The C compiler (default: :func:`find_compiler`).

    Returns
    -------
    ClosedLoop
        A copy of ``loop`` that :func:`~inclpv.loop.simulation.simulate` runs with the compiled
        controller and plant.

    Raises
    ------
    ExportError
        No compiler, a controller the export does not cover, or code that does not compile.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> loop = inclpv.build_closed_loop(spec, "standard", lpv, spec.scenarios["disturbed"],
    ...                                 sampling=inclpv.Sampling(0.001))
    >>> frame, info = inclpv.simulate(compile_loop(loop))
    >>> info["status"], info["controller"], info["plant_integrator"]
    ('completed', 'compiled C', 'Dormand-Prince 5(4), compiled')
    """
    if loop.discrete is None:
        raise ExportError("compile_loop needs a sampled-data loop: build it with sampling=Sampling(Ts, ...)")
    compiler = find_compiler(compiler)
    with tempfile.TemporaryDirectory(prefix="inclpv-") as tmp:  # the libraries stay loaded once it is gone
        directory = Path(tmp)
        source, header = export_c(loop, directory, "controller")
        n_state = int(next(line for line in header.read_text().splitlines() if "_N_STATE " in line).split()[-1])
        plant_source = directory / "plant.c"
        plant_source.write_text(
            fill("plant.c", n=loop.plant.n_states, n_u=loop.plant.n_inputs, drift=_drift_function(loop.plant))
        )
        controller_library = _build(compiler, [source], directory, "controller")
        plant_library = _build(compiler, [plant_source], directory, "plant")
    compiled = copy.copy(loop)
    compiled.discrete = CompiledController(loop, controller_library, "controller", n_state)
    compiled.stepper = CompiledPlant(plant_library, loop.plant.n_states, loop.plant.n_inputs)
    return compiled
