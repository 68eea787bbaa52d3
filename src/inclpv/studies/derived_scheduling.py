"""Derived against hand-written scheduling maps: for each system and kind whose embedding is
written by hand, its ψ, P and γ beside those that :func:`~inclpv.derive_scheduling` finds from
the dynamics alone (``embedding: auto``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..design.generalized_plant import build_generalized_plant
from ..design.synthesis import synthesize
from ..model.embedding import derive_embedding
from ..model.nonlinear_plant import NonlinearPlant
from ..model.scheduling_map import DerivedScheduling, derive_scheduling
from ..model.settings import EmbeddingSettings, SynthesisSettings
from ..model.specs import EmbeddingSpec
from ..names import KINDS
from .tables import frame_of

__all__ = ["SchedulingComparison", "DerivedSchedulingStudy", "derived_scheduling_study"]


def _described(embedding: EmbeddingSpec) -> str:
    return "; ".join(
        f"{n} = {e} in [{embedding.range[n][0]:.4g}, {embedding.range[n][1]:.4g}]"
        for n, e in embedding.scheduling.items()
    )


@dataclass(frozen=True)
class SchedulingComparison:
    """One system and kind of :func:`derived_scheduling_study`.

    Parameters
    ----------
    system, kind : str
        The system and the embedding.
    hand : EmbeddingSpec
        The embedding as the system file writes it.
    derived : DerivedScheduling
        What :func:`~inclpv.derive_scheduling` finds.
    gamma_hand, gamma_derived : float
        γ of the design on each.

    Examples
    --------
    See :func:`derived_scheduling_study`.
    """

    system: str
    kind: str
    hand: EmbeddingSpec
    derived: DerivedScheduling
    gamma_hand: float
    gamma_derived: float

    def row(self) -> dict:
        """The study table's row."""
        return {
            "system": self.system,
            "kind": self.kind,
            "n_p_hand": len(self.hand.names),
            "n_p_derived": len(self.derived.embedding.names),
            "psi_hand": _described(self.hand),
            "psi_derived": _described(self.derived.embedding),
            "range_methods": "; ".join(self.derived.methods.values()),
            "gamma_hand": self.gamma_hand,
            "gamma_derived": self.gamma_derived,
            "gamma_change_pct": 100 * (self.gamma_derived / self.gamma_hand - 1),
        }


@dataclass(frozen=True)
class DerivedSchedulingStudy:
    """The comparisons of :func:`derived_scheduling_study`.

    Parameters
    ----------
    comparisons : tuple of SchedulingComparison
        One per system and kind with a hand-written embedding.

    Examples
    --------
    See :func:`derived_scheduling_study`.
    """

    comparisons: tuple[SchedulingComparison, ...]

    def to_frame(self):
        """One row per system and kind (``SchedulingComparison.row``)."""
        return frame_of(self.comparisons)


def derived_scheduling_study(
    specs, embedding: EmbeddingSettings | None = None, synthesis: SynthesisSettings | None = None
) -> DerivedSchedulingStudy:
    """Each hand-written embedding of ``specs`` against the derived one: ψ, P and γ.

    Parameters
    ----------
    specs : iterable of SystemSpec
        The systems; a kind whose embedding is already derived (``auto``) is left out.
    embedding : EmbeddingSettings, optional
        The embeddings' settings.
    synthesis : SynthesisSettings, optional
        The syntheses' settings.

    Returns
    -------
    DerivedSchedulingStudy

    Examples
    --------
    >>> import inclpv
    >>> study = derived_scheduling_study([inclpv.load_system("duffing")])
    >>> [(c.kind, len(c.hand.names), len(c.derived.embedding.names)) for c in study.comparisons]
    [('standard', 1, 1), ('incremental', 1, 1)]
    """
    comparisons = []
    for spec in specs:
        plant = NonlinearPlant.from_spec(spec)
        for kind in KINDS:
            hand = spec.embeddings[kind]
            if hand.derivation is not None:  # already auto: nothing written by hand to compare with
                continue
            derived = derive_scheduling(plant, kind)
            gammas = []
            for written in (hand, derived.embedding):
                with_it = replace(spec, embeddings={**spec.embeddings, kind: written})
                model = derive_embedding(NonlinearPlant.from_spec(with_it), kind, embedding)
                gammas.append(synthesize(build_generalized_plant(spec, model), synthesis).gamma)
            comparisons.append(SchedulingComparison(spec.name, kind, hand, derived, *gammas))
    return DerivedSchedulingStudy(tuple(comparisons))
