"""Units that do not matter: a diagonal scaling of the generalized plant's states, control
inputs and measured outputs before the synthesis LMIs, undone in the delivered controller.

The L2 gain from w to z does not depend on the coordinates of x, u and y: with
``x = T xs``, ``u = Su us`` and ``y = Sy ys`` the scaled plant is
``(T^-1 A T, T^-1 B_w, T^-1 B_u Su, C_z T, D_zu Su, Sy^-1 C_y T, Sy^-1 D_yw)``, and a controller
``Ks`` of it is ``K = Su Ks Sy^-1`` of the original, with the same bound. The LMIs, though,
see the numbers: a plant whose states are expressed in other units (a position in
micrometres instead of metres) or whose poles span six decades gives LMI entries many
orders of magnitude apart, on which an interior-point solver fails or stops early.

T is the balancing of the system matrix ``[[A, B], [C, 0]]`` by SLICOT's TB01ID (as
MATLAB's ``ssbal``), taken over the magnitudes of every vertex, so that one T serves the
whole box, each factor rounded to a power of two, so that scaling and unscaling are exact in
floating point. u and y need no scaling for gamma (see :func:`balance_plant`); w and z cannot be
scaled: that would change the problem (their weighting is the specification).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .generalized_plant import GeneralizedPlant

__all__ = ["PlantScaling", "balance_plant", "conditioning", "entry_spread"]


def _power_of_two(values: np.ndarray) -> np.ndarray:
    """The nearest powers of two (1 where a value is zero or not finite)."""
    values = np.asarray(values, dtype=float)
    safe = np.where(np.isfinite(values) & (values > 0), values, 1.0)
    return np.exp2(np.round(np.log2(safe)))


def _vertex_magnitudes(plant: GeneralizedPlant):
    """``|A|``, ``|[B_w, B_u]|``, ``|[C_z; C_y]|`` summed over the vertices of P."""
    A = np.zeros((plant.n_states, plant.n_states))
    B = np.zeros((plant.n_states, plant.n_w + plant.n_u))
    C = np.zeros((plant.n_z + plant.n_y, plant.n_states))
    for vertex in plant.vertices:
        Bw, Cz, _ = plant.performance_matrices(vertex)
        A += np.abs(plant.state_matrix(vertex))
        B += np.abs(np.hstack([Bw, plant.Bu]))
        C += np.abs(np.vstack([Cz, plant.Cy]))
    return A, B, C


def _system_matrix_norm(A, B, C, t) -> float:
    """The 1-norm of ``diag(T, I)^-1 [[A, B], [C, 0]] diag(T, I)`` (largest column sum)."""
    ti = 1.0 / t
    S = np.block(
        [[ti[:, None] * A * t[None, :], ti[:, None] * B], [C * t[None, :], np.zeros((C.shape[0], B.shape[1]))]]
    )
    return float(np.abs(S).sum(axis=0).max())


def _state_balancing(plant: GeneralizedPlant, magnitudes=None) -> tuple[np.ndarray, float]:
    """The diagonal of T from SLICOT's TB01ID on the vertex magnitudes (all of A, B, C
    involved; ``magnitudes`` = (|A|, |B|, |C|) where given, else the plant's), rounded to
    powers of two, and the factor by which it reduces the 1-norm of the system matrix."""
    from slycot import tb01id

    A, B, C = _vertex_magnitudes(plant) if magnitudes is None else (np.asarray(m, dtype=float) for m in magnitudes)
    if plant.n_states == 0:
        return np.ones(0), 1.0
    # TB01ID needs at least one input and output column; zero ones do not change the balancing
    B = B if B.shape[1] else np.zeros((plant.n_states, 1))
    C = C if C.shape[0] else np.zeros((1, plant.n_states))
    *_, scale = tb01id(plant.n_states, B.shape[1], C.shape[0], 0.0, A.copy(), B.copy(), C.copy(), job="A")
    t = _power_of_two(scale)
    ones = np.ones(plant.n_states)
    reduced = _system_matrix_norm(A, B, C, t)
    return t, (_system_matrix_norm(A, B, C, ones) / reduced if reduced > 0 else 1.0)


def entry_spread(matrices) -> float:
    """The ratio of the largest to the smallest non-zero magnitude among the entries of
    ``matrices`` (1 when there are none): how many decades the LMI data span."""
    entries = np.concatenate([np.abs(np.asarray(m, dtype=float)).ravel() for m in matrices])
    entries = entries[entries > 0]
    return float(entries.max() / entries.min()) if entries.size else 1.0


@dataclass(frozen=True)
class PlantScaling:
    """Diagonal scalings ``x = T xs``, ``u = Su us``, ``y = Sy ys`` (powers of two).

    Parameters
    ----------
    states, inputs, outputs : ndarray
        The diagonals of T, Su and Sy.
    norm_reduction : float
        The factor by which the balancing reduces the 1-norm of the vertex system matrix
        ``[[A, B], [C, 0]]`` (whether or not it was applied).

    Examples
    --------
    >>> import numpy as np
    >>> from inclpv.design.generalized_plant import GeneralizedPlant
    >>> plant = GeneralizedPlant.from_matrices(
    ...     A=[[0, 1e3], [-1e-3, -1]], Bw=[[0], [1e-3]], Bu=[[0], [1e-3]], Cz=[[1, 0], [0, 0]],
    ...     Dzw=[[0], [0]], Dzu=[[0], [1]], Cy=[[1, 0]], Dyw=[[0.1]])
    >>> scaling = balance_plant(plant)
    >>> scaling.states.tolist(), round(scaling.norm_reduction)
    ([1.0, 0.0009765625], 331)
    >>> float(scaling.apply(plant).A0[0, 1])
    0.9765625
    """

    states: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    norm_reduction: float = 1.0

    @property
    def is_identity(self) -> bool:
        """Whether nothing is scaled."""
        return all(np.all(s == 1.0) for s in (self.states, self.inputs, self.outputs))

    def apply(self, plant: GeneralizedPlant) -> GeneralizedPlant:
        """The plant in the scaled coordinates (the same L2 gains, other numbers)."""
        t, ti = self.states, 1.0 / self.states
        su, syi = self.inputs, 1.0 / self.outputs

        def similar(M):  # T^-1 M T on the last two axes
            return ti[:, None] * M * t[None, :]

        return replace(
            plant,
            A=similar(plant.A),
            A0=similar(plant.A0),
            Ap=similar(plant.Ap),
            Bw=ti[:, None] * plant.Bw,
            Bwp=ti[:, None] * plant.Bwp,
            Cz=plant.Cz * t[None, :],
            Czp=plant.Czp * t[None, :],
            Bu=ti[:, None] * plant.Bu * su[None, :],
            Dzu=plant.Dzu * su[None, :],
            Cy=syi[:, None] * plant.Cy * t[None, :],
            Dyw=syi[:, None] * plant.Dyw,
            Dyu=syi[:, None] * plant.Dyu * su[None, :],
        )

    def restore_controller(self, controller):
        """A controller of the scaled plant as one of the original: ``Bk Sy^-1``, ``Su Ck``,
        ``Su Dk Sy^-1`` (its own state coordinates are its own)."""
        su, syi = self.inputs, 1.0 / self.outputs
        return replace(
            controller,
            Bk0=controller.Bk0 * syi[None, :],
            Bkp=controller.Bkp * syi[None, :],
            Ck0=su[:, None] * controller.Ck0,
            Ckp=su[:, None] * controller.Ckp,
            Dk0=su[:, None] * controller.Dk0 * syi[None, :],
            Dkp=su[:, None] * controller.Dkp * syi[None, :],
        )

    def restore_lyapunov(self, X: np.ndarray, Y: np.ndarray):
        """X (a storage ``x' X x``) and Y (its dual) in the original state coordinates:
        ``T^-1 Xs T^-1`` and ``T Ys T``."""
        ti, t = 1.0 / self.states, self.states
        return ti[:, None] * X * ti[None, :], t[:, None] * Y * t[None, :]

    def restore_closed_loop(self, P: np.ndarray) -> np.ndarray:
        """A closed-loop storage matrix ``P`` (plant state, then the controller's, which keeps
        its own coordinates) in the original plant coordinates: ``D P D``, ``D = diag(T^-1, I)``."""
        d = np.concatenate([1.0 / self.states, np.ones(len(P) - len(self.states))])
        return d[:, None] * P * d[None, :]

    def scale_lyapunov(self, X: np.ndarray, Y: np.ndarray):
        """The inverse of :meth:`restore_lyapunov`: ``T X T`` and ``T^-1 Y T^-1``."""
        ti, t = 1.0 / self.states, self.states
        return t[:, None] * X * t[None, :], ti[:, None] * Y * ti[None, :]

    def summary(self, plant: GeneralizedPlant) -> dict:
        """For a result's ``info``: the factors and how many decades the data span before
        and after."""
        scaled = self.apply(plant)
        return {
            "applied": not self.is_identity,
            "states": self.states.tolist(),
            "inputs": self.inputs.tolist(),
            "outputs": self.outputs.tolist(),
            "norm_reduction": self.norm_reduction,
            "entry_spread": entry_spread(_data(plant)),
            "entry_spread_scaled": entry_spread(_data(scaled)),
        }


_DATA = ("A", "Bw", "Bwp", "Bu", "Cz", "Czp", "Dzw", "Dzwp", "Dzu", "Cy", "Dyw")


def _data(plant: GeneralizedPlant) -> list:
    return [getattr(plant, name) for name in _DATA]


def conditioning(plant: GeneralizedPlant) -> str:
    """How many decades the plant's data span and where the extremes are, for a message:
    ``"they span 2e+12, from |Cz| = 1e-06 to |A| = 2e+06"``."""
    return f"they span {entry_spread(_data(plant)):.3g}, {extremes(plant)}"


def extremes(plant: GeneralizedPlant) -> str:
    """Where the largest and the smallest non-zero entries of the plant's data are, e.g.
    ``"from |Cz| = 1e-06 to |A| = 2e+06"``."""
    found = [
        (float(np.abs(m[m != 0]).min()), float(np.abs(m).max()), name)
        for name, m in zip(_DATA, _data(plant))
        if np.any(m != 0)
    ]
    if not found:
        return "no non-zero entries"
    small, large = min(found), max(found, key=lambda f: f[1])
    return f"from |{small[2]}| = {small[0]:.3g} to |{large[2]}| = {large[1]:.3g}"


#: ``auto`` balances where that reduces the 1-norm of the vertex system matrix by at least
#: this factor (a decade): a plant within a decade of balanced is solved as it is written,
#: where the geometry refinement of :mod:`inclpv.design.synthesis` takes care of the rest.
AUTO_GAIN = 10.0
#: The choices of ``synthesis.scaling``.
SCALINGS = ("auto", "balance", "none")


def balance_plant(
    plant: GeneralizedPlant,
    mode: str = "balance",
    state_measured: bool = False,
    magnitudes=None,
    auto_gain: float = AUTO_GAIN,
) -> PlantScaling:
    """The scaling of :class:`PlantScaling` for ``plant``.

    Parameters
    ----------
    plant : GeneralizedPlant
        The plant to scale.
    mode : {"auto", "balance", "none"}
        ``balance``: T by TB01ID (powers of two); ``auto``: that T where it reduces the 1-norm
        of the vertex system matrix by at least ``auto_gain``, else none; ``none``: no
        scaling.
    state_measured : bool
        ``C_y = I`` (state feedback): ``Sy = T``, so that the scaled plant still measures its
        state. Otherwise u and y are not scaled: the gamma minimisation sees them only through
        the kernels of ``[C_y, D_yw]`` and ``[B_u', D_zu']``, which their units do not change.
    magnitudes : tuple of ndarray, optional
        ``(|A|, |[B_w, B_u]|, |[C_z; C_y]|)`` summed over the vertices, to balance in place of
        the plant's own: the discrete synthesis passes its delta-operator matrices at Ts.
    auto_gain : float
        The reduction from which ``auto`` balances (default :data:`AUTO_GAIN`).

    Returns
    -------
    PlantScaling
        The factors, and the norm reduction the balancing achieves (also where ``auto`` or
        ``none`` did not apply it).

    Examples
    --------
    >>> from inclpv.design.generalized_plant import GeneralizedPlant
    >>> plant = GeneralizedPlant.from_matrices(
    ...     A=[[0, 1e3], [-1e-3, -1]], Bw=[[0], [1e-3]], Bu=[[0], [1e-3]], Cz=[[1, 0], [0, 0]],
    ...     Dzw=[[0], [0]], Dzu=[[0], [1]], Cy=[[1, 0]], Dyw=[[0.1]])
    >>> balance_plant(plant, "auto").is_identity, balance_plant(plant, "none").is_identity
    (False, True)
    """
    if mode not in SCALINGS:
        raise ValueError(f"{plant.system}: unknown scaling {mode!r}; expected one of {SCALINGS}")
    t, gain = _state_balancing(plant, magnitudes)
    if mode == "none" or (mode == "auto" and gain < auto_gain):
        t = np.ones(plant.n_states)
    return PlantScaling(
        states=t,
        inputs=np.ones(plant.n_u),
        outputs=t.copy() if state_measured else np.ones(plant.n_y),
        norm_reduction=gain,
    )
