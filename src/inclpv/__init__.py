"""inclpv: incremental LPV controller design for nonlinear plants (Koelewijn, Tóth,
Nijmeijer, Weiland, "Nonlinear Tracking and Rejection using Linear Parameter-Varying
Control"), and the reproducible replication of that paper.

The objects of the method, from a plant to a simulated closed loop::

    spec = inclpv.system(...)                    # or inclpv.load_system("config/systems/duffing.yaml")
    plant = inclpv.NonlinearPlant.from_spec(spec)
    model = inclpv.derive_embedding(plant, "incremental")
    result = inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
    loop = inclpv.build_closed_loop(spec, "incremental", result.controller, spec.scenarios["step"], L)
    frame, info = inclpv.simulate(loop)

Names are imported on first use, so that ``import inclpv`` (and every pipeline stage) stays
light: cvxpy, python-control and sympy are loaded only by what needs them.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS = {
    "InclpvError": "errors",
    "ConfigError": "config", "SystemSpec": "config", "ScenarioSpec": "config", "system": "config",
    "load_system": "config", "load_systems": "config", "load_global_config": "config",
    "EmbeddingSettings": "config", "SynthesisSettings": "config", "RecoverySettings": "config",
    "AnalysisSettings": "config", "SimulationSettings": "config", "MetricsSettings": "config",
    "VelocitySettings": "config",
    "NonlinearPlant": "systems",
    "LPVModel": "embedding", "derive_embedding": "embedding", "PathScheduling": "embedding",
    "GeneralizedPlant": "plant", "build_generalized_plant": "plant",
    "LPVController": "controller",
    "SynthesisResult": "synthesis", "SynthesisError": "synthesis", "synthesize": "synthesis",
    "synthesize_at": "synthesis",
    "certify_polytopic": "analysis", "frozen_gains": "analysis", "frozen_lti_lower_bound": "analysis",
    "parameter_grid": "analysis",
    "DisturbanceObserver": "observer", "design_observer": "observer",
    "StandardController": "realization", "IncrementalController": "realization",
    "VelocityController": "realization", "velocity_conditions": "realization",
    "steady_state_generator": "realization",
    "ClosedLoop": "simulation", "build_closed_loop": "simulation", "simulate": "simulation",
    "LoopInputs": "simulation", "GeneratedField": "generated",
    "plant_iosystem": "iosystems", "controller_iosystem": "iosystems",
    "run_metrics": "metrics",
    "execute_notebook": "notebooks",
    "pin_kernels": "reproducibility", "loaded_kernels": "reproducibility",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'inclpv' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
