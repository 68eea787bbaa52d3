"""inclpv: incremental LPV controller design for nonlinear plants (Koelewijn, Tóth,
Nijmeijer, Weiland, "Nonlinear Tracking and Rejection using Linear Parameter-Varying
Control"), and the reproducible replication of that paper.

The objects of the method, from a plant to a simulated closed loop::

    spec = inclpv.load_system("duffing")      # a shipped system, a system file, or inclpv.system(...)
    plant = inclpv.NonlinearPlant.from_spec(spec)
    model = inclpv.derive_embedding(plant, "incremental")          # differential embedding
    result = inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
    observer = inclpv.design_observer(model, spec.static_W3(), decay_rate=spec.observer_decay_rate)
    loop = inclpv.build_closed_loop(spec, "incremental", result.controller,
                                    spec.scenarios["disturbed"], observer.L)
    frame, info = inclpv.simulate(loop)

The package is layered, one subpackage a layer, each importing only from the layers below
it (the import-linter contract in ``pyproject.toml``): :mod:`inclpv.model` (the plant and
its LPV model), :mod:`inclpv.design` (generalized plant, synthesis, analysis, observer),
:mod:`inclpv.control` (the realized controllers, sampled and exported),
:mod:`inclpv.loop` (the closed loop and its simulation), :mod:`inclpv.studies`, and
:mod:`inclpv.workflow` (configuration files, artifacts, stages, the command line), with
:mod:`inclpv.errors` and :mod:`inclpv.names` below them all. The names here are the method's;
each is imported on first use (``__init__.pyi`` lists them for type checkers), so that
``import inclpv`` (and every pipeline stage) stays light: cvxpy, python-control and sympy
are loaded only by what needs them.
"""

from importlib.metadata import version as _version

import lazy_loader as _lazy

_load, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)
__all__ += ["__version__"]
__version__ = _version("inclpv")


def __getattr__(name: str):
    if name not in __all__:
        raise AttributeError(f"module 'inclpv' has no attribute {name!r}")
    return _load(name)
