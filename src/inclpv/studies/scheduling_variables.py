"""γ against the number of scheduling variables: the design on the embedding's ψ itself,
then on each principal-component reduction of it (:func:`~inclpv.reduce_scheduling`), with
the embedding error of each reduction and the largest frozen gain of the reduced design on
the full model at states of the region (the reduced γ is not a guarantee for the plant; that
gain shows how far it holds).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..design.analysis import frozen_gains
from ..design.generalized_plant import build_generalized_plant
from ..design.synthesis import SynthesisResult, synthesize
from ..model.embedding import derive_embedding
from ..model.nonlinear_plant import NonlinearPlant
from ..model.scheduling_reduction import SAMPLES, reduce_scheduling, state_samples
from ..model.settings import EmbeddingSettings, SynthesisSettings
from ..model.specs import SystemSpec
from .tables import frame_of

__all__ = ["ReducedDesign", "ReductionStudy", "scheduling_reduction_study"]


@dataclass(frozen=True)
class ReducedDesign:
    """One design of :func:`scheduling_reduction_study`: on ψ (``variables == "psi"``) or on
    ``n_p`` principal components of it.

    Parameters
    ----------
    system, kind : str
        The system and the embedding.
    variables : str
        ``"psi"`` or ``"principal components"``.
    n_p : int
        The number of scheduling variables of the design.
    result : SynthesisResult
        The design.
    error_bound, error_sampled : float
        The reduction's embedding error, bounded over the region and sampled (0 on ψ).
    singular_value_dropped : float
        The largest singular value the reduction drops (0 on ψ).
    frozen_gain_on_full_model : float
        The largest frozen closed-loop gain of the design (lifted to ψ) on the full model.
    frozen_all_stable : bool
        Whether every one of those frozen loops is stable.
    seconds : float
        The synthesis' wall time.

    Examples
    --------
    See :func:`scheduling_reduction_study`.
    """

    system: str
    kind: str
    variables: str
    n_p: int
    result: SynthesisResult
    error_bound: float
    error_sampled: float
    singular_value_dropped: float
    frozen_gain_on_full_model: float
    frozen_all_stable: bool
    seconds: float

    def row(self) -> dict:
        """The study table's row."""
        return {
            "system": self.system,
            "kind": self.kind,
            "variables": self.variables,
            "n_p": self.n_p,
            "vertices": 2**self.n_p,
            "gamma": self.result.gamma,
            "error_bound": self.error_bound,
            "error_sampled": self.error_sampled,
            "singular_value_dropped": self.singular_value_dropped,
            "frozen_gain_on_full_model": self.frozen_gain_on_full_model,
            "frozen_all_stable": self.frozen_all_stable,
            "solve_seconds": self.seconds,
        }


@dataclass(frozen=True)
class ReductionStudy:
    """The designs of :func:`scheduling_reduction_study`, per kind from ψ down to one variable.

    Parameters
    ----------
    designs : tuple of ReducedDesign
        In the table's order.

    Examples
    --------
    See :func:`scheduling_reduction_study`.
    """

    designs: tuple[ReducedDesign, ...]

    def to_frame(self):
        """One row per design (``ReducedDesign.row``)."""
        return frame_of(self.designs)


def scheduling_reduction_study(
    spec: SystemSpec,
    kinds=("standard", "incremental"),
    embedding: EmbeddingSettings | None = None,
    synthesis: SynthesisSettings | None = None,
    frozen_points: int = 40,
    samples: int = SAMPLES,
) -> ReductionStudy:
    """γ of the design on ψ and on each reduction of it to fewer scheduling variables.

    Parameters
    ----------
    spec : SystemSpec
        The system; its ``state_region`` is where the reductions and the frozen gains are taken.
    kinds : sequence of str
        The embeddings to study.
    embedding : EmbeddingSettings, optional
        The embeddings' settings.
    synthesis : SynthesisSettings, optional
        The syntheses' settings.
    frozen_points : int
        States of the region at which the reduced designs' frozen gains on the full model are taken.
    samples : int
        States of the region the reductions are fitted on (:func:`~inclpv.reduce_scheduling`).

    Returns
    -------
    ReductionStudy

    Examples
    --------
    >>> import inclpv
    >>> study = scheduling_reduction_study(inclpv.load_system("two_masses"), kinds=["standard"])
    >>> [(d.variables, d.n_p) for d in study.designs]
    [('psi', 1), ('principal components', 1)]
    >>> bool(study.designs[0].frozen_gain_on_full_model <= study.designs[0].result.gamma)
    True
    """
    designs = []
    for kind in kinds:
        full = derive_embedding(NonlinearPlant.from_spec(spec), kind, embedding)
        full_plant = build_generalized_plant(spec, full)
        points = full.scheduling(state_samples(full, spec.state_region, frozen_points, seed=1))
        start = time.perf_counter()
        result = synthesize(full_plant, synthesis)
        seconds = time.perf_counter() - start
        frozen = frozen_gains(full_plant, result.controller, points)
        designs.append(
            ReducedDesign(
                spec.name,
                kind,
                "psi",
                full.n_p,
                result,
                0.0,
                0.0,
                0.0,
                frozen.gamma_frozen_max,
                frozen.all_stable,
                seconds,
            )
        )
        for n in range(full.n_p, 0, -1):
            reduction = reduce_scheduling(full, n, spec.state_region, samples)
            start = time.perf_counter()
            result = synthesize(build_generalized_plant(spec, reduction.model), synthesis)
            seconds = time.perf_counter() - start
            frozen = frozen_gains(full_plant, reduction.lift(result.controller), points)
            designs.append(
                ReducedDesign(
                    spec.name,
                    kind,
                    "principal components",
                    n,
                    result,
                    reduction.error_bound,
                    reduction.error_sampled,
                    float(reduction.singular_values[n]) if n < full.n_p else 0.0,
                    frozen.gamma_frozen_max,
                    frozen.all_stable,
                    seconds,
                )
            )
    return ReductionStudy(tuple(designs))
