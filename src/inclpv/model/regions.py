"""Pole regions of the closed loop: LMI regions of the complex plane (Chilali & Gahinet
1996; Chilali, Gahinet & Apkarian 1999).

A region ``D = {s : L + M s + M' conj(s) < 0}`` is an *LMI region*: a real matrix ``A`` has
all its eigenvalues in D if and only if there is ``P > 0`` with

    ``L (x) P + M (x) (A' P) + M' (x) (P A) < 0``        (Kronecker products),

and with a constant P this holds for every A of a polytope if it holds at the vertices, since
it is affine in A. :class:`PoleRegion` is the intersection of the three regions that fit a
design to a sampling time:

* a disk ``|s| < max_modulus`` (``L = -r I_2``, ``M = [[0, 1], [0, 0]]``): no mode faster than r,
  a fraction of the Nyquist frequency pi / Ts;
* a half-plane ``Re s < -min_decay`` (``L = 2 a``, ``M = 1``): every mode decays at least as
  ``exp(-a t)``;
* a sector ``|Im s| < tan(theta) (-Re s)`` with ``cos(theta) = min_damping`` (``L = 0``,
  ``M = [[sin, cos], [-cos, sin]]``): every mode has at least that damping ratio.

The synthesis (:func:`inclpv.design.synthesis.synthesize` with ``region=``) poses the region on the
closed loop's linearizing variables: with ``Pi1' X_cl Pi1 = [[Y, I], [I, X]]`` and
``Pi1' X_cl A_cl Pi1 = calA``, the condition above with ``P = X_cl`` becomes, by congruence,
``L (x) [[Y, I], [I, X]] + M (x) calA' + M' (x) calA < 0``: linear in the synthesis variables, with
the same X, Y as the bounded-real LMI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

__all__ = ["PoleRegion"]


@dataclass(frozen=True)
class PoleRegion:
    """The intersection of ``|s| < max_modulus``, ``Re s < -min_decay`` and a damping ratio of
    at least ``min_damping`` (each optional: None leaves it out).

    Parameters
    ----------
    max_modulus : float, optional
        Largest pole modulus, rad/s.
    min_decay : float, optional
        Smallest decay rate ``-Re s``, 1/s.
    min_damping : float, optional
        Smallest damping ratio ``-Re s / |s|``, in [0, 1).

    Examples
    --------
    >>> region = PoleRegion.for_sampling(0.005, fraction=0.5, min_damping=0.3)
    >>> round(region.max_modulus, 2), region.contains([-100 + 100j, -1.0]), region.contains([-400.0])
    (314.16, True, False)
    >>> region.describe()
    '|s| < 314.2 rad/s, damping > 0.3'
    """

    max_modulus: float | None = None
    min_decay: float | None = None
    min_damping: float | None = None

    def __post_init__(self):
        for name in ("max_modulus", "min_decay", "min_damping"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ConfigError(f"pole region: {name} must be a finite number, got {value!r}")
        if self.max_modulus is not None and self.max_modulus <= 0:
            raise ConfigError(f"pole region: max_modulus must be positive, got {self.max_modulus}")
        if self.min_decay is not None and self.min_decay < 0:
            raise ConfigError(f"pole region: min_decay must be non-negative, got {self.min_decay}")
        if self.min_damping is not None and not 0 <= self.min_damping < 1:
            raise ConfigError(f"pole region: min_damping must lie in [0, 1), got {self.min_damping}")
        if self.max_modulus is not None and self.min_decay is not None and self.min_decay >= self.max_modulus:
            raise ConfigError(
                f"pole region: empty: min_decay {self.min_decay} is not below max_modulus {self.max_modulus}"
            )

    @classmethod
    def for_sampling(
        cls,
        sampling_time: float,
        fraction: float = 0.5,
        min_decay: float | None = None,
        min_damping: float | None = None,
    ) -> PoleRegion:
        """No pole faster than ``fraction`` of the Nyquist frequency ``pi / sampling_time``."""
        if not sampling_time > 0 or not 0 < fraction <= 1:
            raise ConfigError(
                f"pole region: a sampling time > 0 and a fraction in (0, 1] are needed, got "
                f"{sampling_time!r} and {fraction!r}"
            )
        return cls(max_modulus=fraction * math.pi / sampling_time, min_decay=min_decay, min_damping=min_damping)

    @classmethod
    def from_config(cls, entry: dict) -> PoleRegion:
        """From a system file's ``pole_region:`` mapping: ``max_modulus``, ``min_decay``,
        ``min_damping``, or ``nyquist_fraction`` of a ``sampling_time`` (given beside it)."""
        entry = dict(entry)
        if "nyquist_fraction" in entry:
            fraction = entry.pop("nyquist_fraction")
            if "max_modulus" in entry:
                raise ConfigError("pole region: give nyquist_fraction or max_modulus, not both")
            if "sampling_time" not in entry:
                raise ConfigError("pole region: nyquist_fraction needs a sampling_time")
            return cls.for_sampling(entry.pop("sampling_time"), fraction, **entry)
        entry.pop("sampling_time", None)
        return cls(**entry)

    @property
    def is_empty_constraint(self) -> bool:
        """True if every part is left out (the whole open left half-plane is not even asked)."""
        return self.max_modulus is None and self.min_decay is None and self.min_damping is None

    def describe(self) -> str:
        """The region in words, for messages and tables."""
        parts = []
        if self.max_modulus is not None:
            parts.append(f"|s| < {self.max_modulus:.4g} rad/s")
        if self.min_decay is not None:
            parts.append(f"Re s < -{self.min_decay:.4g}")
        if self.min_damping is not None:
            parts.append(f"damping > {self.min_damping:.4g}")
        return ", ".join(parts) if parts else "no pole region"

    def violation(self, poles) -> float:
        """How far the farthest pole lies outside the region, relative to its modulus
        (``<= 0``: all inside)."""
        poles = np.atleast_1d(np.asarray(poles, dtype=complex))
        scale = np.maximum(1.0, np.abs(poles))
        worst = -np.inf * np.ones(len(poles))
        if self.max_modulus is not None:
            worst = np.maximum(worst, np.abs(poles) - self.max_modulus)
        if self.min_decay is not None:
            worst = np.maximum(worst, poles.real + self.min_decay)
        if self.min_damping is not None:
            worst = np.maximum(worst, self.min_damping * np.abs(poles) + poles.real)
        if np.all(np.isneginf(worst)):
            return float(-np.inf)
        return float(np.max(worst / scale))

    def contains(self, poles, tolerance: float = 0.0) -> bool:
        """Whether every pole lies in the region (up to ``tolerance``, relative)."""
        return self.violation(poles) <= tolerance

    def lmis(self, P, AP) -> list:
        """The region's blocks ``L (x) P + M (x) AP + M' (x) AP'`` (each must be negative
        definite), for the Lyapunov matrix P and the product AP (numpy or cvxpy). The disk's
        block is divided by its radius so that its entries are of the size of P."""
        if isinstance(P, np.ndarray) and isinstance(AP, np.ndarray):
            stack = np.block
        else:  # cvxpy expressions (imported here: a system file's region must not load the solvers)
            import cvxpy as cp

            stack = cp.bmat
        blocks = []
        sym = AP + AP.T
        if self.max_modulus is not None:
            W = AP / self.max_modulus
            blocks.append(stack([[-P, W], [W.T, -P]]))
        if self.min_decay is not None:
            blocks.append(2 * self.min_decay * P + sym)
        if self.min_damping is not None:
            cos, sin = self.min_damping, math.sqrt(1 - self.min_damping**2)
            skew = AP - AP.T
            blocks.append(stack([[sin * sym, cos * skew], [-cos * skew, sin * sym]]))
        return blocks

    def closed_loop_lmis(self, A, Xcl) -> list:
        """:meth:`lmis` for a closed-loop state matrix A with Lyapunov matrix ``Xcl``
        (``A' Xcl`` in the place of AP; numpy)."""
        return [(b + b.T) / 2 for b in self.lmis(Xcl, A.T @ Xcl)]
