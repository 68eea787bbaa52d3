"""The price of a design that fits the sampling time: for a system with a ``sampled_design``
block (a pole region and the weights that replace the system's), its designs without and
with the region, and whether the region is reachable with the system's own weights.

Per kind (the system's embeddings), three syntheses on the same LPV model: on the system's
weights; on the design's weights; and on the design's weights with every closed-loop pole
in the region (:func:`~inclpv.design.synthesis.synthesize` with ``region=``, the
Chilali–Gahinet LMI regions of :mod:`inclpv.model.regions`). The region's price is the
ratio of the last two gamma_opt. With the system's weights, a fixed mode outside the region
(:func:`~inclpv.design.synthesis.fixed_mode_outside`) makes it unreachable by any controller.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace

import numpy as np

from ..design.analysis import closed_loop_matrices
from ..design.generalized_plant import GeneralizedPlant, build_generalized_plant
from ..design.synthesis import SynthesisResult, fixed_mode_outside, synthesize
from ..errors import ConfigError, InfeasibleError
from ..model.embedding import derive_embedding
from ..model.nonlinear_plant import NonlinearPlant
from ..model.regions import PoleRegion
from ..model.settings import EmbeddingSettings, SynthesisSettings
from ..model.specs import SystemSpec
from .tables import frame_of

__all__ = ["PoleRegionDesign", "PoleRegionStudy", "fastest_poles", "pole_region_study", "region_reachable"]


def region_reachable(plant: GeneralizedPlant, region: PoleRegion, settings: SynthesisSettings | None = None) -> str:
    """``"yes"``, or why no controller puts the closed-loop poles in the region: the first
    fixed mode outside it, or the LMIs' infeasibility.

    Parameters
    ----------
    plant : GeneralizedPlant
        The generalized plant (its weights decide the fixed modes).
    region : PoleRegion
        Where the closed-loop poles should lie.
    settings : SynthesisSettings, optional
        The synthesis' settings.

    Returns
    -------
    str
        ``"yes"`` or ``"no: ..."`` with the reason.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> region_reachable(inclpv.build_generalized_plant(spec, model), spec.sampled_design.region)
    'no: the mode -5e+04 of W2_x0 is unobservable from y'
    """
    blocking = fixed_mode_outside(plant, region)
    if blocking is not None:
        mode, why, state, _ = blocking
        return f"no: the mode {mode.real:.4g} of {state} is {why}"
    try:
        synthesize(plant, settings, region=region)
    except InfeasibleError:
        return "no: the LMIs are infeasible"
    return "yes"


def fastest_poles(plant: GeneralizedPlant, controller, suffix: str = "") -> dict[str, float]:
    """The largest pole moduli over the vertices of P: of the closed loop
    (``fastest_loop_pole{suffix}``) and of the controller (``fastest_controller_pole{suffix}``).

    Parameters
    ----------
    plant : GeneralizedPlant
        The generalized plant the controller closes the loop on.
    controller : LPVController
        The continuous controller.
    suffix : str
        Appended to the two keys.

    Returns
    -------
    dict of str to float

    Examples
    --------
    See :func:`pole_region_study`, whose table has them without and with the region.
    """
    loop = max(np.abs(np.linalg.eigvals(closed_loop_matrices(plant, controller, v)[0])).max() for v in plant.vertices)
    own = max(np.abs(np.linalg.eigvals(controller.matrices(v)[0])).max() for v in plant.vertices)
    return {f"fastest_loop_pole{suffix}": float(loop), f"fastest_controller_pole{suffix}": float(own)}


@dataclass(frozen=True)
class PoleRegionDesign:
    """The three designs of one system and kind (:func:`pole_region_study`).

    Parameters
    ----------
    system, kind : str
        The system and the embedding the designs are on.
    region : PoleRegion
        The ``sampled_design`` block's region.
    weights_replaced : tuple of str
        The weights the block replaces.
    plant, fitted : GeneralizedPlant
        The generalized plant on the system's weights and on the design's.
    on_system, on_fitted, in_region : SynthesisResult
        The designs on the system's weights, on the design's, and on the design's in the region.
    region_with_system_weights : str
        :func:`region_reachable` on the system's weights.
    seconds : float
        The wall time of the designs.

    Examples
    --------
    See :func:`pole_region_study`.
    """

    system: str
    kind: str
    region: PoleRegion
    weights_replaced: tuple[str, ...]
    plant: GeneralizedPlant
    fitted: GeneralizedPlant
    on_system: SynthesisResult
    on_fitted: SynthesisResult
    in_region: SynthesisResult
    region_with_system_weights: str
    seconds: float

    @property
    def price_of_region(self) -> float:
        """gamma_opt in the region over gamma_opt on the same weights without it."""
        return self.in_region.gamma_opt / self.on_fitted.gamma_opt

    def row(self) -> dict:
        """The study table's row of this system and kind."""
        return {
            "system": self.system,
            "kind": self.kind,
            "region": self.region.describe(),
            "weights_replaced": ", ".join(self.weights_replaced) or "none",
            "gamma_opt": self.on_system.gamma_opt,
            **fastest_poles(self.plant, self.on_system.controller),
            "region_with_system_weights": self.region_with_system_weights,
            "gamma_opt_fitted_weights": self.on_fitted.gamma_opt,
            **fastest_poles(self.fitted, self.on_fitted.controller, "_fitted_weights"),
            "gamma_opt_in_region": self.in_region.gamma_opt,
            "gamma_in_region": self.in_region.gamma,
            **fastest_poles(self.fitted, self.in_region.controller, "_in_region"),
            "price_of_region": self.price_of_region,
            "solve_seconds": self.seconds,
        }


@dataclass(frozen=True)
class PoleRegionStudy:
    """The designs of :func:`pole_region_study`, one per system and kind.

    Parameters
    ----------
    designs : tuple of PoleRegionDesign
        One per system and kind.

    Examples
    --------
    See :func:`pole_region_study`.
    """

    designs: tuple[PoleRegionDesign, ...]

    def to_frame(self):
        """One row per system and kind (``PoleRegionDesign.row``)."""
        return frame_of(self.designs)


def pole_region_study(
    specs,
    embedding: EmbeddingSettings | None = None,
    synthesis: SynthesisSettings | None = None,
) -> PoleRegionStudy:
    """The designs without and with each system's pole region, per kind.

    Parameters
    ----------
    specs : iterable of SystemSpec
        Systems with a ``sampled_design`` block.
    embedding : EmbeddingSettings, optional
        The embeddings' settings (``config.yaml``'s ``embedding``).
    synthesis : SynthesisSettings, optional
        The syntheses' settings (``config.yaml``'s ``synthesis``).

    Returns
    -------
    PoleRegionStudy

    Raises
    ------
    ConfigError
        A system without a ``sampled_design`` block, or no system.

    Examples
    --------
    >>> import inclpv
    >>> study = pole_region_study([inclpv.load_system("duffing")])
    >>> frame = study.to_frame()
    >>> sorted(frame.kind), bool((frame.price_of_region > 1 - 1e-6).all())
    (['incremental', 'standard'], True)
    """
    specs = list(specs)
    if not specs:
        raise ConfigError("pole_region_study: no system given")
    designs = []
    for spec in specs:
        designs += [_designs(spec, kind, embedding, synthesis) for kind in sorted(spec.embeddings)]
    return PoleRegionStudy(tuple(designs))


def _designs(spec: SystemSpec, kind: str, embedding, synthesis) -> PoleRegionDesign:
    design = spec.sampled_design
    if design is None:
        raise ConfigError(f"{spec.path}: sampled_design: missing (a pole region and its weights)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a documented range excess is the embedding's to report
        model = derive_embedding(NonlinearPlant.from_spec(spec), kind, embedding)
    plant = build_generalized_plant(spec, model)
    fitted = build_generalized_plant(replace(spec, weights=design.weights), model)
    start = time.perf_counter()
    on_system, on_fitted = synthesize(plant, synthesis), synthesize(fitted, synthesis)
    reachable = region_reachable(plant, design.region, synthesis)
    in_region = synthesize(fitted, synthesis, region=design.region)
    return PoleRegionDesign(
        system=spec.name,
        kind=kind,
        region=design.region,
        weights_replaced=tuple(design.replaced),
        plant=plant,
        fitted=fitted,
        on_system=on_system,
        on_fitted=on_fitted,
        in_region=in_region,
        region_with_system_weights=reachable,
        seconds=time.perf_counter() - start,
    )
