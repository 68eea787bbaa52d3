"""Fewer scheduling variables: a principal-component reduction of an LPV embedding.

A polytopic synthesis solves one LMI per vertex of P, 2^n_p of them, and treats the
variables as independent over the box, which they are not when they are functions of the
same states (``q^2``, ``q^4`` and ``cos q`` move together). The reduction of Kwiatkowski and
Werner (IEEE TCST 16(4), 2008, "PCA-based parameter set mappings for LPV models with fewer
parameters and less overbounding") replaces p by ``n_r < n_p`` new variables:

* normalise ``z_i = (p_i - c_i) / h_i`` by the centre c and half-width h of P, sample
  ``z(ψ(x))`` on the state region, and take the leading right singular vectors ``V_r`` of the
  centred samples (mean ``z̄``);
* the new variables are ``ρ = V_r' (z - z̄)``, an affine function of ψ (so an expression of
  the states, like ψ), and p is approximated by ``p̂ = c + h ∘ (z̄ + V_r ρ)``, which makes the
  model ``A_r(ρ) = A(p̂)`` affine in ρ;
* the range of ρ is bounded over the state region as any scheduling map's
  (:func:`~inclpv.model.scheduling_map.factor_range`).

The reduced model no longer embeds the plant exactly: ``A(ψ(x)) - A_r(ρ(x))`` is the
embedding error ``sum_i A_i r_i(x)`` with ``r = ψ - p̂``, an expression of the states. It is
bounded over the state region by bounding each ``r_i`` as a scheduling map is bounded and
taking the largest spectral norm over the vertices of that box (a norm is convex, so its
maximum over a box is at a vertex), and measured on the region's samples. A controller
designed on the reduced model is affine in ρ, hence in p: :meth:`ScheduleReduction.lift`
writes it on the full model, where :func:`~inclpv.design.analysis.certify_polytopic` gives its
guaranteed gain.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from ..errors import ConfigError
from .embedding import LPVModel, box_vertices
from .scheduling_map import factor_range

__all__ = ["ScheduleReduction", "reduce_scheduling", "state_samples"]

#: States sampled uniformly on the region for the principal components and the measured error.
SAMPLES = 4096


@dataclass(frozen=True)
class ScheduleReduction:
    """The reduced model and how it relates to the full one (``p ≈ offset + basis ρ``).

    Parameters
    ----------
    model : LPVModel
        The reduced embedding: ψ_r = ρ(x), ``A0 + sum_j ρ_j A[j]``, P_r the range of ρ.
    full : LPVModel
        The embedding it reduces.
    basis : ndarray, shape (n_p, n_r)
        ``h ∘ V_r``: p̂ = ``offset + basis @ ρ``.
    weights : ndarray, shape (n_r, n_p)
        ``V_r' / h``: ``ρ = weights @ (p - offset)``.
    offset : ndarray, shape (n_p,)
        ``c + h ∘ z̄``.
    singular_values : ndarray, shape (n_p,)
        Of the centred normalised samples, largest first: how much of ψ's variation each
        direction carries.
    error_bound : float
        A bound of ``||A(ψ(x)) - A_r(ρ(x))||_2`` over the state region.
    error_sampled : float
        The largest of that error over the samples of the region (at most the bound).

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("three_scheduling")
    >>> full = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> reduced = reduce_scheduling(full, 2, spec.state_region)
    >>> reduced.model.n_p, len(reduced.model.vertices()), bool(reduced.error_sampled < reduced.error_bound)
    (2, 4, True)
    """

    model: LPVModel
    full: LPVModel
    basis: np.ndarray
    weights: np.ndarray
    offset: np.ndarray
    singular_values: np.ndarray
    error_bound: float
    error_sampled: float

    def lift(self, controller):
        """A controller affine in ρ written as the same controller affine in p (on the full
        model's vertices), through ``ρ = weights @ (p - offset)``: for certifying it on the
        full embedding."""
        W = self.weights
        shift = -W @ self.offset

        def full(base, slopes):
            return base + np.tensordot(shift, slopes, axes=1), np.tensordot(W.T, slopes, axes=1)

        Ak0, Akp = full(controller.Ak0, controller.Akp)
        Bk0, Bkp = full(controller.Bk0, controller.Bkp)
        Ck0, Ckp = full(controller.Ck0, controller.Ckp)
        Dk0, Dkp = full(controller.Dk0, controller.Dkp)
        return replace(
            controller,
            vertices=self.full.vertices(),
            Ak0=Ak0,
            Akp=Akp,
            Bk0=Bk0,
            Bkp=Bkp,
            Ck0=Ck0,
            Ckp=Ckp,
            Dk0=Dk0,
            Dkp=Dkp,
        )


def state_samples(model: LPVModel, region: dict, n: int, seed: int = 0) -> np.ndarray:
    """``n`` uniform samples of the state region, shape ``(n, n_x)``."""
    lo = np.array([region[s][0] for s in model.state_names], dtype=float)
    hi = np.array([region[s][1] for s in model.state_names], dtype=float)
    return lo + (hi - lo) * np.random.default_rng(seed).random((n, len(lo)))


def _largest_error(model: LPVModel, residuals) -> float:
    """``max ||sum_i A_i r_i||_2`` over the rows r of ``residuals``."""
    return float(np.linalg.norm(np.tensordot(residuals, model.A, axes=1), ord=2, axis=(1, 2)).max())


def _error_bound(model: LPVModel, residual_exprs, region: dict) -> float:
    """The largest error over the box that bounds each residual ``r_i(x)`` on the region."""
    boxes = []
    for expr in residual_exprs:
        expr = sp.nsimplify(expr, tolerance=1e-15, rational=False) if expr.free_symbols else expr
        boxes.append(factor_range(expr, region)[0] if expr.free_symbols & set(region) else (float(expr),) * 2)
    return _largest_error(model, box_vertices([b[0] for b in boxes], [b[1] for b in boxes]))


def reduce_scheduling(
    model: LPVModel, n: int, state_region: dict, samples: int = SAMPLES, seed: int = 0
) -> ScheduleReduction:
    """The embedding ``model`` with ``n`` principal-component scheduling variables.

    Parameters
    ----------
    model : LPVModel
        From :func:`~inclpv.model.embedding.derive_embedding`.
    n : int
        The number of variables kept, ``1 <= n <= model.n_p`` (``n_p`` gives the same model
        in rotated variables).
    state_region : dict of str to (float, float)
        The region X_p the states sample (a spec's ``state_region``).
    samples, seed : int
        Uniform samples of the region for the components and the measured error.

    Returns
    -------
    ScheduleReduction

    Raises
    ------
    ConfigError
        ``n`` not between 1 and n_p.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("friction_oscillator")
    >>> full = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> [round(reduce_scheduling(full, n, spec.state_region).error_bound, 4) for n in (4, 3, 1)]
    [0.0, 0.0007, 1.4291]
    """
    if not 1 <= n <= model.n_p:
        raise ConfigError(
            f"{model.system} ({model.kind}): cannot keep {n} of {model.n_p} scheduling variables; give 1 to {model.n_p}"
        )
    centre = 0.5 * (model.range_min + model.range_max)
    half = 0.5 * (model.range_max - model.range_min)
    half = np.where(half > 0, half, 1.0)
    states = state_samples(model, state_region, samples, seed)
    z = (model.scheduling(states) - centre) / half
    mean = z.mean(axis=0)
    _, singular_values, vt = np.linalg.svd(z - mean, full_matrices=False)
    V = vt[:n].T  # (n_p, n)
    basis, weights, offset = half[:, None] * V, V.T / half, centre + half * mean

    symbols = [sp.Symbol(s, real=True) for s in model.state_names]
    names = tuple(f"r{j + 1}" for j in range(n))
    rho = tuple(
        sp.Add(*(sp.Float(weights[j, i]) * model.psi[i] for i in range(model.n_p)), sp.Float(-weights[j] @ offset))
        for j in range(n)
    )
    region = {s: tuple(state_region[str(s)]) for s in symbols}
    bounds = [factor_range(expr, region)[0] for expr in rho]
    A0 = model.A0 + np.tensordot(offset, model.A, axes=1)
    A = np.tensordot(basis.T, model.A, axes=1)  # (n, n_x, n_x)
    attained = _values(rho, symbols, states)
    projection = np.eye(model.n_p) - basis @ weights  # r = (I - basis weights) (ψ - offset)
    residual_exprs = [
        sp.Add(*(sp.Float(projection[i, k]) * (model.psi[k] - sp.Float(offset[k])) for k in range(model.n_p)))
        for i in range(model.n_p)
    ]
    psi_samples = model.scheduling(states)
    reduced = replace(
        model,
        scheduling_names=names,
        psi=rho,
        A0=A0,
        A=A,
        range_min=np.array([b[0] for b in bounds]),
        range_max=np.array([b[1] for b in bounds]),
        attained_min=attained.min(axis=1),
        attained_max=attained.max(axis=1),
        verification={**model.verification, "reduced_from": model.n_p},
    )
    return ScheduleReduction(
        model=reduced,
        full=model,
        basis=basis,
        weights=weights,
        offset=offset,
        singular_values=singular_values,
        error_bound=_error_bound(model, residual_exprs, region),
        error_sampled=_largest_error(model, (psi_samples - offset) @ projection.T),
    )


def _values(exprs, symbols, states) -> np.ndarray:
    """The expressions at the states, shape ``(len(exprs), n_samples)``."""
    from .nonlinear_plant import vectorize

    return np.asarray(vectorize(exprs, symbols)(states)).T
