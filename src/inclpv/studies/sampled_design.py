"""The designs in the experiment twin: for a system with a ``sampled_design`` block, its
continuous design (the system's weights) and the sampled design (the block's weights, its
pole region and its observer decay rate), each run in every scenario with the three
controllers sampled as the system file says (:mod:`inclpv.control.sampled`): the runs'
metrics, the claims of Section V on each design's runs, and per designed kind γ, the fastest
controller pole and the sampled-data gain at the vertices of P (on the sampled design's
weights, y through a first-order filter at the Nyquist frequency)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..design.generalized_plant import build_generalized_plant
from ..design.observer import system_observer
from ..design.synthesis import synthesize
from ..errors import ConfigError
from ..model.settings import Settings
from ..model.specs import SamplingSpec
from ..names import CONTROLLER_KINDS, KINDS, designed_kind
from .sampled_runs import design_numbers, run_sampled, system_embeddings

__all__ = ["SampledDesign", "SampledDesignStudy", "sampled_design_study", "DESIGNS"]

#: The two designs of a system: on its own weights, and the ``sampled_design`` block's.
DESIGNS = ("continuous", "sampled")


@dataclass(frozen=True)
class SampledDesign:
    """One design of one system in the twin (:func:`sampled_design_study`).

    Parameters
    ----------
    system, design : str
        The system and the design (``continuous`` or ``sampled``, :data:`DESIGNS`).
    results : dict
        ``{kind: SynthesisResult}`` for the standard and the incremental synthesis.
    observer : DisturbanceObserver
        The disturbance observer the incremental controller runs with.
    table : pandas.DataFrame
        The runs' metrics (one row per run and output) with the design's numbers.
    claims : list of tuple
        ``(system, claim, evidence, holds)`` on this design's runs.

    Examples
    --------
    See :func:`sampled_design_study`.
    """

    system: str
    design: str
    results: dict
    observer: object
    table: object
    claims: list


@dataclass(frozen=True)
class SampledDesignStudy:
    """The designs of :func:`sampled_design_study`, two per system.

    Parameters
    ----------
    designs : tuple of SampledDesign
        Per system, the continuous and the sampled design.

    Examples
    --------
    See :func:`sampled_design_study`.
    """

    designs: tuple[SampledDesign, ...]

    def to_frame(self):
        """Every design's runs, one row per run and output channel."""
        import pandas as pd

        return pd.concat([d.table for d in self.designs], ignore_index=True)

    @property
    def claims(self) -> list[list]:
        """``[system, design, claim, evidence, holds]`` for every claim on every design's runs."""
        return [
            [d.system, d.design, text, evidence, holds] for d in self.designs for _, text, evidence, holds in d.claims
        ]


def sampled_design_study(specs, settings: Settings | None = None) -> SampledDesignStudy:
    """The continuous and the sampled design of each system, run sampled.

    Parameters
    ----------
    specs : iterable of SystemSpec
        Systems with a ``sampled_design`` block that has a sampling time (its own, or the
        ``sampling`` block's: the twin then samples as that block says, else with exact
        measurements and a zero-order hold).
    settings : Settings, optional
        Embedding, synthesis, simulation and metrics settings (default the shipped ones).

    Returns
    -------
    SampledDesignStudy

    Raises
    ------
    ConfigError
        No system, or one without a sampled design's sampling time.

    Examples
    --------
    The twin's two designs of the Duffing oscillator (minutes: 12 sampled runs)::

        study = sampled_design_study([inclpv.load_system("duffing")])
        study.to_frame()[["design", "scenario", "kind", "status", "gamma", "sampled_data_gain"]]
    """
    from ..control.sampled import Sampling

    specs = list(specs)
    if not specs:
        raise ConfigError("sampled_design_study: no system given")
    settings = settings or Settings()
    designs = []
    for spec in specs:
        block = spec.sampled_design
        if block is None or not block.sampling_time:
            raise ConfigError(f"{spec.path}: no sampled_design block with a sampling time (its own or sampling's)")
        sampling = Sampling.from_spec(spec.sampling or SamplingSpec(Ts=block.sampling_time))
        models = system_embeddings(spec, settings.embedding)
        fitted_spec = replace(spec, weights=block.weights)
        evaluation = {kind: build_generalized_plant(fitted_spec, models[kind]) for kind in KINDS}
        for name, weights_of, region, rate in (
            ("continuous", spec, None, spec.observer_decay_rate),
            ("sampled", fitted_spec, block.region, block.observer_decay_rate or spec.observer_decay_rate),
        ):
            results = {
                kind: synthesize(build_generalized_plant(weights_of, models[kind]), settings.synthesis, region=region)
                for kind in KINDS
            }
            observer = system_observer(models["incremental"], spec, settings.synthesis, rate)
            lpv = {kind: results[designed_kind(kind)].controller for kind in CONTROLLER_KINDS}
            runs = run_sampled(spec, lpv, observer.L, sampling, settings)
            numbers = {kind: design_numbers(evaluation[kind], results[kind], sampling).row() for kind in KINDS}
            table = runs.metrics
            table.insert(1, "design", name)
            for column in ("gamma", "sampled_data_gain", "fastest_controller_pole"):
                table[column] = [numbers[kind][column] if kind in numbers else np.nan for kind in table["kind"]]
            table["observer_decay_rate"] = float(observer.decay_rate)
            table["claims_supported"] = f"{runs.claims_supported} of {len(runs.claims)}"
            designs.append(SampledDesign(spec.name, name, results, observer, table, runs.claims))
    return SampledDesignStudy(tuple(designs))
