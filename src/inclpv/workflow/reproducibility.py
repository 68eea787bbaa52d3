"""The same numbers on every x86-64 CPU: the numerical kernels the pipeline's processes load.

OpenBLAS (numpy's copy and scipy's, whose LAPACK Clarabel calls for its PSD cones) and numpy's
own loops pick SIMD kernels for the CPU they find when they are loaded. Kernels of different
width round differently, and the LMIs amplify rounding: the synthesis' optimum is singular (see
:mod:`inclpv.design.synthesis`) and the solver's KKT factorization can fail in its first iterations
on some of the LMIs, decided by the last bits (:mod:`inclpv.design.solvers`). Measured on one AMD
EPYC (before the solver retries), Duffing's incremental ``gamma_opt`` was 1.198227 with
OpenBLAS's Haswell kernel (a refinement solve failed), 1.198149 with Sandybridge and 1.198148
with Prescott; with Sandybridge no controller came out at the 3 % backoff, so 5 % was
delivered (gamma 1.2581 instead of 1.2341); with every kernel pinned the disk's observer LMI
failed. With the retries every kernel gives a controller, and the same gamma_opt to about
1e-6, but not the same controller: its certified gamma differs by up to 7e-4, and the
simulations with it.

The pipeline therefore runs on the kernels every x86-64 CPU has: OpenBLAS's Prescott kernel
(SSE3) and numpy's baseline loops (x86-64-v2), set through :data:`PINNED_ENVIRONMENT` before
numpy is first imported (:func:`pin_kernels`, called by ``python -m inclpv``, which every job
and the job server import first, by the test suite, the benchmarks and ``make lab``; child
processes inherit it). Every artifact records the kernels its process actually ran
(:func:`loaded_kernels`). On another architecture (aarch64) the two variables name nothing
and change nothing.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["PINNED_ENVIRONMENT", "BASELINE_BLAS", "pin_kernels", "loaded_kernels", "is_baseline"]

#: The environment that selects the x86-64 baseline kernels: OpenBLAS's Prescott kernel
#: (DYNAMIC_ARCH builds read OPENBLAS_CORETYPE when they are loaded) and none of numpy's
#: dispatched SIMD targets above its baseline.
PINNED_ENVIRONMENT = {
    "OPENBLAS_CORETYPE": "Prescott",
    "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR",
}

#: OpenBLAS's x86-64 Prescott kernel, as the copies bundled by numpy and scipy name it.
BASELINE_BLAS = frozenset({"Prescott", "Katmai"})


def pin_kernels(environ=None) -> list[str]:
    """Select the x86-64 baseline kernels: set :data:`PINNED_ENVIRONMENT` where unset.

    A variable the user set is kept (and recorded by the artifacts). It must run before numpy
    is imported to act on this process; child processes started afterwards inherit it.

    Parameters
    ----------
    environ : MutableMapping, optional
        The environment to set (default ``os.environ``).

    Returns
    -------
    list of str
        The names it set.

    Examples
    --------
    >>> env = {"OPENBLAS_CORETYPE": "Haswell"}
    >>> pin_kernels(env)
    ['NPY_DISABLE_CPU_FEATURES']
    >>> env["OPENBLAS_CORETYPE"]
    'Haswell'
    """
    environ = os.environ if environ is None else environ
    added = sorted(name for name in PINNED_ENVIRONMENT if name not in environ)
    for name in added:
        environ[name] = PINNED_ENVIRONMENT[name]
    return added


def loaded_kernels() -> dict:
    """The numerical kernels this process runs.

    Returns
    -------
    dict
        ``blas``: the kernel of each loaded BLAS library by the package that bundles it
        (threadpoolctl's ``architecture``; OpenBLAS names its x86-64 Prescott kernel
        ``"Katmai"`` or ``"Prescott"``); scipy's appears once scipy.linalg is loaded.
        ``numpy_simd``: numpy's dispatched SIMD targets in use beyond its baseline (none when
        pinned, none before numpy is loaded).

    Examples
    --------
    >>> import numpy
    >>> sorted(loaded_kernels())
    ['blas', 'numpy_simd']
    """
    from threadpoolctl import threadpool_info

    blas = {}
    for library in threadpool_info():
        if library.get("user_api") == "blas":  # wheels bundle theirs in {package}.libs/
            path = Path(library["filepath"])
            owner = path.parent.name.removesuffix(".libs") if path.parent.name.endswith(".libs") else path.name
            blas[owner] = library.get("architecture")
    return {"blas": dict(sorted(blas.items())), "numpy_simd": _numpy_features()}


def _numpy_features() -> list[str]:
    """numpy's dispatched SIMD targets that this process uses (those the CPU has and
    NPY_DISABLE_CPU_FEATURES left on)."""
    if "numpy" not in sys.modules:
        return []
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]


def is_baseline(kernels: dict) -> bool:
    """Whether a record of :func:`loaded_kernels` (as every artifact's sidecar holds it) is
    the x86-64 baseline: every BLAS on the Prescott kernel and no numpy SIMD target beyond
    numpy's baseline. False where the environment chose other kernels (a user's
    ``OPENBLAS_CORETYPE`` is kept), whose numbers differ in the last digits.

    Parameters
    ----------
    kernels : dict
        ``{"blas": {package: kernel}, "numpy_simd": [...]}``.

    Returns
    -------
    bool
        True for the baseline kernels.

    Examples
    --------
    >>> is_baseline({"blas": {"numpy": "Prescott", "scipy": "Katmai"}, "numpy_simd": []})
    True
    >>> is_baseline({"blas": {"numpy": "Haswell"}, "numpy_simd": []})
    False
    """
    return set(kernels["blas"].values()) <= BASELINE_BLAS and not kernels["numpy_simd"]
