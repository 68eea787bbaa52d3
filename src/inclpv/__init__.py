"""inclpv: incremental LPV controller design for nonlinear plants (Koelewijn, Tóth,
Nijmeijer, Weiland, "Nonlinear Tracking and Rejection using Linear Parameter-Varying
Control"), and the reproducible replication of that paper.

The objects of the method, from a plant to a simulated closed loop::

    spec = inclpv.load_system("config/systems/duffing.yaml")      # or inclpv.system(...)
    plant = inclpv.NonlinearPlant.from_spec(spec)
    model = inclpv.derive_embedding(plant, "incremental")          # differential embedding
    result = inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
    observer = inclpv.design_observer(model, spec.static_W3(), decay_rate=spec.observer_decay_rate)
    loop = inclpv.build_closed_loop(spec, "incremental", result.controller,
                                    spec.scenarios["disturbed"], observer.L)
    frame, info = inclpv.simulate(loop)

The package is layered: the method (specs and settings, the nonlinear plant and its
embeddings, the generalized plant, synthesis and analysis, the realized controllers, the
closed loop, the studies) imports nothing of the workflow layer (configuration files,
artifacts, stages, the command line, the job server); ``tests/test_layers.py`` enforces it.
Names are imported on first use, so that ``import inclpv`` (and every pipeline stage) stays
light: cvxpy, python-control and sympy are loaded only by what needs them.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS = {
    "InclpvError": "errors", "ConfigError": "errors",
    "SystemSpec": "specs", "ScenarioSpec": "specs", "EmbeddingSpec": "specs",
    "system": "system_definition",
    "load_system": "config", "load_systems": "config", "load_global_config": "config",
    "EmbeddingSettings": "settings", "SynthesisSettings": "settings", "RecoverySettings": "settings",
    "AnalysisSettings": "settings", "SimulationSettings": "settings", "MetricsSettings": "settings",
    "VelocitySettings": "settings",
    "NonlinearPlant": "nonlinear_plant",
    "LPVModel": "embedding", "derive_embedding": "embedding", "PathScheduling": "embedding",
    "derive_scheduling": "scheduling_map", "DerivedScheduling": "scheduling_map",
    "reduce_scheduling": "scheduling_reduction", "ScheduleReduction": "scheduling_reduction",
    "GeneralizedPlant": "generalized_plant", "build_generalized_plant": "generalized_plant",
    "LPVController": "controller",
    "SynthesisResult": "synthesis", "SynthesisError": "synthesis", "synthesize": "synthesis",
    "PoleRegion": "regions", "PoleRegionError": "regions", "fixed_modes": "synthesis",
    "synthesize_at": "synthesis", "synthesize_state_feedback": "synthesis",
    "PlantScaling": "scaling", "balance_plant": "scaling",
    "discretize": "discretization", "DiscreteLPVController": "discretization", "Sampling": "sampled",
    "DiscretePolytopicController": "discretization", "synthesize_discrete": "discrete_synthesis",
    "discretize_plant": "discrete_synthesis", "DiscreteGeneralizedPlant": "discrete_synthesis",
    "DiscreteSynthesisResult": "discrete_synthesis", "DiscreteSynthesisError": "discrete_synthesis",
    "discrete_frozen_gains": "discrete_synthesis",
    "export_c": "export", "compile_loop": "compiled",
    "certify_polytopic": "analysis", "frozen_gains": "analysis", "frozen_lti_lower_bound": "analysis",
    "sampled_data_gain": "analysis", "sampled_data_gains": "analysis", "sampled_data_lifting": "analysis",
    "parameter_grid": "analysis",
    "DisturbanceObserver": "observer", "design_observer": "observer",
    "StandardController": "realization", "IncrementalController": "realization",
    "VelocityController": "realization", "velocity_conditions": "realization",
    "steady_state_generator": "realization",
    "ClosedLoop": "simulation", "build_closed_loop": "simulation", "simulate": "simulation",
    "LoopInputs": "simulation", "GeneratedField": "generated",
    "plant_iosystem": "iosystems", "controller_iosystem": "iosystems",
    "run_metrics": "metrics",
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
