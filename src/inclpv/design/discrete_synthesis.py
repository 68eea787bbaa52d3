"""Polytopic ℓ2-gain LPV synthesis in discrete time: the generalized plant discretized at Ts
(zero-order hold of u and w, exact at each vertex of P), the discrete bounded-real lemma at
the vertices with constant Lyapunov matrices X, Y, and a controller that runs at Ts as it
was designed (:class:`~inclpv.design.controller.DiscretePolytopicController`).

The lemma is posed in the delta operator (Middleton & Goodwin, *Digital Control and
Estimation: A Unified Approach*, 1990): ``x[k+1] = x + Ts (A_δ x + B_δ w)``, with
``A_δ = (A_d - I) / Ts`` and ``B_δ = B_d / Ts`` computed from the matrix exponential's
integral, not by a difference. The shift-operator lemma's blocks differ by O(Ts) at a fast
sampling (``A_d`` is near I), so that an interior-point solver fails on it at 5 ms; in the
delta operator, with ``V = x' P x``, ``(V(x[k+1]) - V(x)) / Ts < γ|w|² - |z|²/γ`` reads

    [[A_δ'P + P A_δ, P B_δ, C', Ts^½ A_δ'P],
     [B_δ'P,        -γ I,   D', Ts^½ B_δ'P],
     [C,             D,   -γ I, 0         ],
     [Ts^½ P A_δ,  Ts^½ P B_δ, 0,  -P     ]]  < 0,

the continuous bounded-real lemma plus an O(Ts) term, which it becomes as Ts -> 0. The
congruence by ``diag(Π1, I, I, Π1)`` turns it into an LMI in the linearizing variables of
Scherer, Gahinet & Chilali (1997), the same as the continuous synthesis' with the plant's
delta matrices: ``calX = [[Y, I], [I, X]]``,
``calA = [[A_δ Y + Bu_δ Chat, A_δ + Bu_δ Dhat Cy], [Ahat, X A_δ + Bhat Cy]]``,
``calB = [[Bw_δ + Bu_δ Dhat Dyw], [X Bw_δ + Bhat Dyw]]``,
``calC = [Cz Y + Dzu Chat, Cz + Dzu Dhat Cy]``, ``calD = Dzw + Dzu Dhat Dyw``, and the
controller comes back in the delta operator (``Ak = I + Ts Ak_δ``, ``Bk = Ts Bk_δ``).

The discretized plant's ``A_d(p) = exp(A(p) Ts)`` and ``Bu_d(p)`` are not affine in p. Its
LPV model here is the polytope of the vertex discretizations, ``sum_v lambda_v(p) (A_d[v],
...)`` with the box's multilinear coordinates (:func:`~inclpv.design.discretization.box_coordinates`),
which is exact at the vertices and, at interior p, differs from ``exp(A(p) Ts)`` by
``O(Ts² |A(p) - A(v)|²)``. ``Ahat``, ``Bhat`` are vertex variables with the same coordinates
and ``Chat``, ``Dhat`` constant, so that the LMI at p is the convex combination of the vertex
LMIs (nothing in it multiplies a plant matrix that varies by a controller variable that
varies): holding at the vertices, it holds on the whole polytope, and the reconstructed
controller is ``sum_v lambda_v(p) K[v]`` with constant ``Ck``, ``Dk``. The frozen discrete
gains on a grid of the box (:func:`~inclpv.design.analysis.frozen_gains` of the design)
measure the interior, where the plant is ``exp(A(p) Ts)`` itself.

A sampled-data loop is not its ZOH discretization with w held: w varies within a sample and
z is continuous. :func:`~inclpv.design.analysis.sampled_data_gains` measures that.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from scipy.linalg import block_diag, null_space

from ..errors import ConfigError, InfeasibleError, SolverError
from ..model.settings import SynthesisSettings
from .controller import DiscretePolytopicController
from .discretization import box_coordinates
from .generalized_plant import GeneralizedPlant
from .scaling import balance_plant
from .solvers import time_budget
from .synthesis import (
    BOUNDED_MARGIN_FRACTION,
    CONTROLLER_STRATEGIES,
    _conditioned_XY,
    _Geometry,
    _reduced_problem,
    _refined_minimum,
    _solve,
    closed_loop_lyapunov,
    delivered_gamma,
    split_coupling,
    undo_change_of_variables,
)

__all__ = [
    "DiscreteGeneralizedPlant",
    "DiscreteSynthesisResult",
    "discretize_plant",
    "discrete_synthesis_lmi",
    "discrete_bounded_real_lmi",
    "delta_bounded_real_lmi",
    "delta_reduced_lmis",
    "synthesize_discrete",
    "discrete_closed_loop",
]

#: A mode of the discretized plant counts as not asymptotically stable where ``|z| > 1 - this``
#: (the PBH test of stabilizability and detectability is applied to it).
UNIT_CIRCLE_MARGIN = 1e-9
#: The PBH rank test's relative singular-value threshold.
PBH_RANK = 1e-9
#: Where ``scaling: auto`` balances in discrete time: the delta-operator matrices at Ts, where
#: that reduces their system matrix's norm by this factor at all. The continuous synthesis asks
#: for a tenfold reduction; at a slow sampling the delta matrices of a plant within a decade of
#: balanced (Skogestad & Postlethwaite's Example 2.11: 2 to 8 times) defeat the solver, from
#: Ts = 0.05 s to 3 s, where balanced they solve to SB10DD's optimum.
DISCRETE_AUTO_GAIN = 1.01


@dataclass(frozen=True)
class DiscreteGeneralizedPlant:
    """The generalized plant at sampling time ``Ts``: at vertex v of P,
    ``x[k+1] = A[v] x + Bw[v] w + Bu[v] u``, ``z = Cz[v] x + Dzw[v] w + Dzu u``,
    ``y = Cy x + Dyw w`` (w and u held over each sample); at interior p, the vertices'
    matrices combined with the multilinear coordinates of p. Made by :func:`discretize_plant`.

    Parameters
    ----------
    system, kind : str
        As the continuous plant's.
    Ts : float
        The sampling time, s.
    vertices : ndarray, shape (n_v, n_p)
    A_delta, Bw_delta, Bu_delta : ndarray
        The delta-operator matrices at the vertices (leading axis n_v): ``(A_d - I) / Ts``,
        ``Bw_d / Ts``, ``Bu_d / Ts``.
    Cz, Dzw : ndarray
        Vertex matrices (leading axis n_v).
    Dzu, Cy, Dyw : ndarray
        The constant matrices.
    state_names : tuple of str
        The continuous plant's.

    Examples
    --------
    >>> import control as ct, inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> gp = inclpv.build_generalized_plant(spec, model)
    >>> dp = discretize_plant(gp, 0.005)
    >>> dp.A.shape == gp.A.shape, dp.at(gp.vertices[0]).dt
    (True, 0.005)
    >>> bool(np.allclose(dp.at(gp.vertices[0]).A, ct.c2d(gp.at(gp.vertices[0]), 0.005).A))
    True
    """

    system: str
    kind: str
    Ts: float
    vertices: np.ndarray
    A_delta: np.ndarray
    Bw_delta: np.ndarray
    Bu_delta: np.ndarray
    Cz: np.ndarray
    Dzw: np.ndarray
    Dzu: np.ndarray
    Cy: np.ndarray
    Dyw: np.ndarray
    state_names: tuple = ()

    @property
    def n_states(self) -> int:
        return self.A_delta.shape[1]

    @property
    def n_u(self) -> int:
        return self.Bu_delta.shape[2]

    @property
    def A(self) -> np.ndarray:
        """The shift-operator state matrices at the vertices, ``I + Ts A_delta``."""
        return np.eye(self.n_states) + self.Ts * self.A_delta

    @property
    def Bw(self) -> np.ndarray:
        return self.Ts * self.Bw_delta

    @property
    def Bu(self) -> np.ndarray:
        return self.Ts * self.Bu_delta

    @property
    def n_y(self) -> int:
        return self.Cy.shape[0]

    def matrices(self, p):
        """``(A, Bw, Bu, Cz, Dzw)`` of the polytopic model at p."""
        weights = box_coordinates(self.vertices, p)
        return tuple(np.tensordot(weights, m, axes=(-1, 0)) for m in (self.A, self.Bw, self.Bu, self.Cz, self.Dzw))

    def at(self, p):
        """The frozen model at p as a python-control ``StateSpace`` (``dt = Ts``), inputs
        ``(w, u)`` and outputs ``(z, y)``."""
        import control as ct

        A, Bw, Bu, Cz, Dzw = self.matrices(p)
        return ct.ss(
            A,
            np.hstack([Bw, Bu]),
            np.vstack([Cz, self.Cy]),
            np.block([[Dzw, self.Dzu], [self.Dyw, np.zeros((self.n_y, self.n_u))]]),
            self.Ts,
        )


def discretize_plant(plant: GeneralizedPlant, Ts: float) -> DiscreteGeneralizedPlant:
    """The generalized plant at sampling time ``Ts``: the exact zero-order-hold
    discretization of ``(A(v), [Bw(v), Bu])`` at each vertex v of P, with C and D unchanged.

    Parameters
    ----------
    plant : GeneralizedPlant
        The continuous generalized plant (``D_yu = 0``).
    Ts : float
        The sampling time, s.

    Returns
    -------
    DiscreteGeneralizedPlant

    Raises
    ------
    ConfigError
        ``D_yu`` is not zero, or at some vertex a mode on or outside the unit circle is not
        controllable from u or not observable from y (PBH): e.g. an undamped oscillation of
        frequency ω sampled at ``Ts = π / ω``, whose two modes both map to ``z = -1``.
    ConfigError
        Ts is not a positive number.

    Examples
    --------
    An undamped oscillator measured in its position, sampled at half its period:

    >>> from inclpv.design.generalized_plant import GeneralizedPlant
    >>> gp = GeneralizedPlant.from_matrices(A=[[0, 2.0], [-2.0, 0]], Bw=[[1.0], [0]], Bu=[[0], [1.0]],
    ...                                     Cz=[[1.0, 0]], Dzw=[[0]], Dzu=[[0]], Cy=[[1.0, 0]], Dyw=[[0]])
    >>> discretize_plant(gp, 0.1).A.shape
    (1, 2, 2)
    >>> discretize_plant(gp, np.pi / 2)
    Traceback (most recent call last):
    ...
    inclpv.errors.ConfigError: ... not stabilizable from u at p = [] (mode z = ...
    """
    if not (isinstance(Ts, (int, float, np.floating)) and np.isfinite(Ts) and Ts > 0):
        raise ConfigError(f"the sampling time must be a positive number of seconds, not {Ts!r}")
    what = f"{plant.system} ({plant.kind}) at Ts = {Ts:g} s"
    if np.any(plant.Dyu != 0):
        raise ConfigError(f"{what}: D_yu must be 0 for the discrete synthesis")
    A, Bw, Bu, Cz, Dzw = [], [], [], [], []
    for vertex in plant.vertices:
        bw, cz, dzw = plant.performance_matrices(vertex)
        a, b = _delta_zoh(plant.state_matrix(vertex), np.hstack([bw, plant.Bu]), Ts, f"{what}, p = {vertex.tolist()}")
        A.append(a)
        Bw.append(b[:, : plant.n_w])
        Bu.append(b[:, plant.n_w :])
        Cz.append(cz)
        Dzw.append(dzw)
    discrete = DiscreteGeneralizedPlant(
        plant.system,
        plant.kind,
        float(Ts),
        plant.vertices,
        *map(np.array, (A, Bw, Bu)),
        np.array(Cz),
        np.array(Dzw),
        plant.Dzu,
        plant.Cy,
        plant.Dyw,
        tuple(plant.state_names),
    )
    _check_stabilizable_detectable(discrete, what)
    return discrete


def delta_magnitudes(plant: DiscreteGeneralizedPlant) -> tuple:
    """``(|A_δ|, |[Bw_δ, Bu_δ]|, |[Cz; Cy]|)`` summed over the vertices: what the discrete
    synthesis balances (:func:`~inclpv.design.scaling.balance_plant`). At a slow sampling they
    differ from the continuous plant's: a mode much faster than 1/Ts has ``A_δ ≈ -1/Ts`` and
    a ``Bu_δ`` as small as its DC gain over Ts."""
    Cy = np.broadcast_to(plant.Cy, (len(plant.vertices), *plant.Cy.shape))
    return (
        np.abs(plant.A_delta).sum(axis=0),
        np.abs(np.concatenate([plant.Bw_delta, plant.Bu_delta], axis=2)).sum(axis=0),
        np.abs(np.concatenate([plant.Cz, Cy], axis=1)).sum(axis=0),
    )


def _delta_zoh(A, B, Ts: float, where: str):
    """The zero-order hold in the delta operator, ``(Γ A, Γ B)`` with
    ``Γ = (1/Ts) int_0^Ts exp(A t) dt`` (so that ``exp(A Ts) = I + Ts Γ A``): one matrix
    exponential of ``[[A, I], [0, 0]] Ts``, without the cancellation of ``(exp(A Ts) - I) / Ts``."""
    from scipy.linalg import expm

    n = A.shape[0]
    augmented = np.zeros((2 * n, 2 * n))
    augmented[:n, :n], augmented[:n, n:] = A * Ts, np.eye(n) * Ts
    with np.errstate(over="ignore", invalid="ignore"):
        gamma = expm(augmented)[:n, n:] / Ts
    if not np.isfinite(gamma).all():
        raise ConfigError(f"{where}: the zero-order hold overflows")
    return gamma @ A, gamma @ B


def _check_stabilizable_detectable(plant: DiscreteGeneralizedPlant, what: str) -> None:
    """The PBH test on every mode with ``|z| >= 1 - UNIT_CIRCLE_MARGIN`` at every vertex."""
    for vertex, A, Bu in zip(plant.vertices, plant.A_delta, plant.Bu_delta):
        for delta in np.linalg.eigvals(A):
            mode = 1 + plant.Ts * delta
            if abs(mode) < 1 - UNIT_CIRCLE_MARGIN:
                continue
            shifted = A - delta * np.eye(A.shape[0])  # (A_d - z I) / Ts
            for name, test in (
                ("stabilizable from u", np.hstack([shifted, Bu])),
                ("detectable from y", np.vstack([shifted, plant.Cy])),
            ):
                singular = np.linalg.svd(test, compute_uv=False)
                if singular[-1] < PBH_RANK * max(singular[0], 1.0):
                    raise ConfigError(
                        f"{what}: the discretized generalized plant is not {name} at p = {vertex.tolist()} "
                        f"(mode z = {mode:.4g}, |z| = {abs(mode):.4g}): no discrete controller exists at this "
                        "sampling time (sampling can merge two modes into one, e.g. an oscillation at ω sampled "
                        "at Ts = π/ω); choose another Ts"
                    )


def discrete_synthesis_lmi(plant: DiscreteGeneralizedPlant, X, Y, Ahat, Bhat, Chat, Dhat, gamma, v: int):
    """The delta-operator bounded-real LMI in the linearizing variables at vertex ``v`` (the
    module's block matrix, after the congruence; numpy or cvxpy; ``Ahat``, ``Bhat`` that
    vertex's delta-operator variables), which must be negative definite."""
    A, Bw, Bu = plant.A_delta[v], plant.Bw_delta[v], plant.Bu_delta[v]
    Cz, Dzw, Cy, Dyw, Dzu = plant.Cz[v], plant.Dzw[v], plant.Cy, plant.Dyw, plant.Dzu
    symbolic = any(isinstance(a, cp.Expression) for a in (X, Y, Ahat, Bhat, Chat, Dhat, gamma))
    stack = cp.bmat if symbolic else np.block
    n, n_w, n_z = A.shape[0], Bw.shape[1], Cz.shape[0]
    I, O, r = np.eye(n), np.zeros, np.sqrt(plant.Ts)
    calX = stack([[Y, I], [I, X]])
    calA = stack([[A @ Y + Bu @ Chat, A + Bu @ Dhat @ Cy], [Ahat, X @ A + Bhat @ Cy]])
    calB = stack([[Bw + Bu @ Dhat @ Dyw], [X @ Bw + Bhat @ Dyw]])
    calC = stack([[Cz @ Y + Dzu @ Chat, Cz + Dzu @ Dhat @ Cy]])
    calD = Dzw + Dzu @ Dhat @ Dyw
    lmi = stack(
        [
            [calA + calA.T, calB, calC.T, r * calA.T],
            [calB.T, -gamma * np.eye(n_w), calD.T, r * calB.T],
            [calC, calD, -gamma * np.eye(n_z), O((n_z, 2 * n))],
            [r * calA, r * calB, O((2 * n, n_z)), -calX],
        ]
    )
    return (lmi + lmi.T) / 2


def delta_reduced_lmis(plant: DiscreteGeneralizedPlant, X, Y, gamma, v: int, geometry=None, mu: float = 1.0) -> list:
    """The controller-free delta-operator LMIs at vertex ``v`` (projection lemma, as
    Gahinet & Apkarian 1994 for the shift operator, with ``P_shift = P / Ts``), numpy or cvxpy:

    - ``N_X' L_X N_X < 0``, ``L_X`` the delta-operator bounded-real LMI of
      ``(A_δ, Bw_δ, Cz, Dzw)`` with ``P = X`` (:func:`delta_bounded_real_lmi`), ``N_X`` a basis of
      ``ker [Cy, Dyw]`` (and the identity on z);
    - ``N_Y' L_Y N_Y < 0``, ``L_Y = [[A_δ Y + Y A_δ' + Ts A_δ Y A_δ', (I + Ts A_δ) Y Cz', Bw_δ],
      [*, -γI + Ts Cz Y Cz', Dzw], [*, *, -γI]]``, ``N_Y`` a basis of ``ker [Bu_δ', Dzu']`` (and
      the identity on w);
    - ``[[X, mu I], [mu I, Y]] > 0``.

    As Ts -> 0 they become the continuous ones (:func:`~inclpv.design.synthesis.reduced_lmis`).
    ``geometry`` poses them in scaled variables as the continuous synthesis does
    (:meth:`~inclpv.design.synthesis._Geometry.reduced_lmis`): X, Y are then ``Xs``, ``Ys``.
    They are exact where the controller variables may differ between vertices, i.e. where
    ``Bu_δ`` is the same at every vertex (an LTI plant; A not scheduled).

    Parameters
    ----------
    plant : DiscreteGeneralizedPlant
        The discretized plant.
    X, Y : ndarray or cvxpy.Expression
        The Lyapunov matrices (the scaled ones where ``geometry`` is given).
    gamma : float or cvxpy.Expression
        The gain bound.
    v : int
        The vertex index.
    geometry : _Geometry, optional
        Coordinates to pose them in (identity by default).
    mu : float
        The coupling's off-diagonal (1: the LMI; above 1: away from singular I - XY).

    Returns
    -------
    list
        The X inequality and the Y inequality (negative definite) and the coupling (positive definite).

    Examples
    --------
    The optimum of an LTI plant's reduced LMIs is SLICOT's:

    >>> import control as ct
    >>> from inclpv.design.analysis import discrete_lti_optimum
    >>> from inclpv.design.generalized_plant import GeneralizedPlant
    >>> P = ct.ss([[1.0]], [[1.0, 0, 1.0]], [[1.0], [0], [1.0]], [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> result = synthesize_discrete(GeneralizedPlant.from_vertex_systems([P], n_u=1, n_y=1), 0.1)
    >>> result.info["formulation"], round(result.gamma_opt, 4), round(discrete_lti_optimum(ct.c2d(P, 0.1), 1, 1), 4)
    ('reduced', 2.8898, 2.8898)
    >>> lx, ly, coupling = delta_reduced_lmis(result.plant, result.X, result.Y, result.gamma, 0)
    >>> bool(np.linalg.eigvalsh(lx)[-1] < 0 and np.linalg.eigvalsh(ly)[-1] < 0 and np.linalg.eigvalsh(coupling)[0] > 0)
    True
    """
    geometry = _Geometry.identity(plant.n_states) if geometry is None else geometry
    A, Bw, Bu, Cz, Dzw = plant.A_delta[v], plant.Bw_delta[v], plant.Bu_delta[v], plant.Cz[v], plant.Dzw[v]
    Ts, n, n_w, n_z = plant.Ts, plant.n_states, Bw.shape[1], Cz.shape[0]
    stack = cp.bmat if isinstance(X, cp.Expression) or isinstance(Y, cp.Expression) else np.block
    I = np.eye(n)

    def coordinates(T):
        Ti = np.linalg.inv(T)
        return Ti @ A @ T, Ti @ Bw, Ti @ Bu, Cz @ T, plant.Cy @ T

    a, b1, _, c1, c2 = coordinates(geometry.Tx)
    NX = block_diag(null_space(np.hstack([c2, plant.Dyw])), np.eye(n_z))
    LX = stack(
        [
            [a.T @ X + X @ a + Ts * a.T @ X @ a, (I + Ts * a).T @ X @ b1, c1.T],
            [b1.T @ X @ (I + Ts * a), -gamma * np.eye(n_w) + Ts * b1.T @ X @ b1, Dzw.T],
            [c1, Dzw, -gamma * np.eye(n_z)],
        ]
    )
    a, b1, b2, c1, _ = coordinates(geometry.Ty)
    NY = block_diag(null_space(np.hstack([b2.T, plant.Dzu.T])), np.eye(n_w))
    LY = stack(
        [
            [a @ Y + Y @ a.T + Ts * a @ Y @ a.T, (I + Ts * a) @ Y @ c1.T, b1],
            [c1 @ Y @ (I + Ts * a).T, -gamma * np.eye(n_z) + Ts * c1 @ Y @ c1.T, Dzw],
            [b1.T, Dzw.T, -gamma * np.eye(n_w)],
        ]
    )
    K = mu * geometry.Tx.T @ np.linalg.inv(geometry.Ty).T
    return [NX.T @ LX @ NX, NY.T @ LY @ NY, stack([[X, K], [K.T, Y]])]


def delta_bounded_real_lmi(A, B, C, D, P, gamma, Ts: float):
    """The delta-operator bounded-real LMI of ``x[k+1] = x + Ts (A x + B w)``, ``z = C x + D w``:
    ``[[A'P + PA + Ts A'PA, PB + Ts A'PB, C'], [*, -γI + Ts B'PB, D'], [C, D, -γI]]``
    (symmetrised), negative definite iff ``V = x'Px`` certifies an ℓ2 gain below γ:
    ``(V(x[k+1]) - V(x)) / Ts < γ|w|² - |z|²/γ``, the shift operator's lemma with ``P / Ts``."""
    n_w, n_z = B.shape[1], C.shape[0]
    lmi = np.block(
        [
            [A.T @ P + P @ A + Ts * A.T @ P @ A, P @ B + Ts * A.T @ P @ B, C.T],
            [B.T @ P + Ts * B.T @ P @ A, -gamma * np.eye(n_w) + Ts * B.T @ P @ B, D.T],
            [C, D, -gamma * np.eye(n_z)],
        ]
    )
    return (lmi + lmi.T) / 2


def discrete_bounded_real_lmi(A, B, C, D, P, gamma):
    """``[[P, PA, PB, 0], [A'P, P, 0, C'], [B'P, 0, γI, D'], [0, C, D, γI]]`` (symmetrised):
    positive definite iff ``V = x'Px`` certifies an ℓ2 gain below γ (the shift operator:
    ``x[k+1] = A x + B w``)."""
    n, n_w, n_z = A.shape[0], B.shape[1], C.shape[0]
    O = np.zeros
    lmi = np.block(
        [
            [P, P @ A, P @ B, O((n, n_z))],
            [A.T @ P, P, O((n, n_w)), C.T],
            [B.T @ P, O((n_w, n)), gamma * np.eye(n_w), D.T],
            [O((n_z, n)), C, D, gamma * np.eye(n_z)],
        ]
    )
    return (lmi + lmi.T) / 2


def _loop(A, Bw, Bu, Cz, Dzw, Cy, Dyw, Dzu, Ak, Bk, Ck, Dk):
    """``(A, B, C, D)`` of the plant ``(A, [Bw, Bu], [Cz; Cy], [[Dzw, Dzu], [Dyw, 0]])`` in
    feedback with the controller ``(Ak, Bk, Ck, Dk)``, state ``(x, xk)``: the same formula in
    the shift and in the delta operator."""
    return (
        np.block([[A + Bu @ Dk @ Cy, Bu @ Ck], [Bk @ Cy, Ak]]),
        np.vstack([Bw + Bu @ Dk @ Dyw, Bk @ Dyw]),
        np.hstack([Cz + Dzu @ Dk @ Cy, Dzu @ Ck]),
        Dzw + Dzu @ Dk @ Dyw,
    )


def discrete_closed_loop(plant: DiscreteGeneralizedPlant, controller: DiscretePolytopicController, p):
    """``(A, B, C, D)`` of the discrete closed loop at p (the shift operator), state ``(x, xk)``.

    Parameters
    ----------
    plant : DiscreteGeneralizedPlant
    controller : DiscretePolytopicController
    p : array_like, shape (n_p,)

    Returns
    -------
    tuple of ndarray

    Examples
    --------
    See :func:`synthesize_discrete`.
    """
    A, Bw, Bu, Cz, Dzw = plant.matrices(p)
    return _loop(A, Bw, Bu, Cz, Dzw, plant.Cy, plant.Dyw, plant.Dzu, *controller.matrices(p))


@dataclass(frozen=True)
class DiscreteSynthesisResult:
    """A controller designed at ``Ts``, its bound ``gamma``, the optimum ``gamma_opt``, the
    Lyapunov matrices and the record (``info``: solves, checks, the vertex certificates).

    Parameters
    ----------
    controller : DiscretePolytopicController
    gamma, gamma_opt : float
    X, Y : ndarray
        The synthesis' Lyapunov matrices, in the plant's units.
    Xcl : ndarray
        The closed loop's Lyapunov matrix (the certificate at every vertex).
    plant : DiscreteGeneralizedPlant
        The discretized plant the design is for, in the plant's units.
    info : dict

    Examples
    --------
    See :func:`synthesize_discrete`.
    """

    controller: DiscretePolytopicController
    gamma: float
    gamma_opt: float
    X: np.ndarray
    Y: np.ndarray
    Xcl: np.ndarray
    plant: DiscreteGeneralizedPlant
    info: dict


def synthesize_discrete(
    plant: GeneralizedPlant, Ts: float, settings: SynthesisSettings | None = None
) -> DiscreteSynthesisResult:
    """Minimise γ over the discrete bounded-real LMIs of the plant discretized at Ts, back
    off to ``(1 + backoff) γ_opt``, reconstruct the controller and certify it at every vertex.

    Parameters
    ----------
    plant : GeneralizedPlant
        The continuous generalized plant, standard or incremental (the differential form in
        discrete time is the differential form's generalized plant discretized).
    Ts : float
        The sampling time, s.
    settings : SynthesisSettings, optional
        Solver, margins, back-off and scaling, as for :func:`~inclpv.synthesize`.

    Returns
    -------
    DiscreteSynthesisResult
        ``info`` has the solves, ``certificate`` (the largest relative eigenvalue of the
        delta-operator bounded-real LMI of the reconstructed loop with ``Xcl`` over the
        vertices, :func:`delta_bounded_real_lmi`: negative, it holds) and ``spectral_radius``
        (the largest closed-loop pole modulus over the vertices).

    Raises
    ------
    ConfigError
        As :func:`discretize_plant`.
    InfeasibleError
        The LMIs have no solution.
    SolverError
        A failed solve, or a reconstruction that does not check.

    Examples
    --------
    >>> import dataclasses, inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> spec = dataclasses.replace(spec, weights=spec.sampled_design.weights)  # W2's pole at 280 rad/s
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> result = synthesize_discrete(inclpv.build_generalized_plant(spec, model), 0.005)
    >>> result.controller.Ts, result.info["certificate"] < 0, result.info["spectral_radius"] < 1
    (0.005, True, True)
    """
    settings = SynthesisSettings() if settings is None else settings
    with time_budget(settings.time_limit):
        return _synthesize_discrete(plant, Ts, settings)


def _synthesize_discrete(plant: GeneralizedPlant, Ts: float, settings: SynthesisSettings) -> DiscreteSynthesisResult:
    what = f"{plant.system} ({plant.kind}) at Ts = {Ts:g} s"
    started = time.perf_counter()
    unscaled = discretize_plant(plant, Ts)
    scaling = balance_plant(
        plant, settings.scaling, magnitudes=delta_magnitudes(unscaled), auto_gain=DISCRETE_AUTO_GAIN
    )
    scaled = unscaled if scaling.is_identity else discretize_plant(scaling.apply(plant), Ts)
    formulation = "reduced" if reduced_is_exact(scaled) else "full"
    if formulation == "reduced":
        gamma_opt, optimum, solves = _min_gamma_reduced(scaled, settings, what)
        gamma = delivered_gamma(gamma_opt, settings.backoff, settings)
        starts = [("optimum", *optimum)]
        conditioned = _reduced_route(scaled, gamma, settings, what, solves)
    else:
        gamma_opt, points, solves = _min_gamma(scaled, settings, what)
        gamma = delivered_gamma(gamma_opt, settings.backoff, settings)
        starts = [(f"point {k}", p["X"], p["Y"]) for k, p in enumerate(points)]
        conditioned = _full_route(scaled, gamma, settings, what, solves)
    point, controller, Xcl, certificate, attempts = _deliver(scaled, gamma, starts, conditioned, settings, what)
    X, Y = scaling.restore_lyapunov(point["X"], point["Y"])  # u and y are not scaled: the controller is the plant's
    t = scaling.states  # x = T xs: the closed-loop state (x, xk) in the plant's units has Xcl_s in diag(T^-1, I)
    restore = np.concatenate([1.0 / t, np.ones(controller.n_states)])
    Xcl = restore[:, None] * Xcl * restore[None, :]
    radius = max(
        np.abs(np.linalg.eigvals(discrete_closed_loop(scaled, controller, v)[0])).max() for v in scaled.vertices
    )
    info = {
        "formulation": formulation,
        "solves": solves,
        "statuses": [s["status"] for s in solves],
        "attempts": attempts,
        "certificate": certificate,
        "spectral_radius": float(radius),
        "cond_I_minus_XY": float(np.linalg.cond(np.eye(len(X)) - X @ Y)),
        "scaling": scaling.summary(plant),
        "solve_seconds": time.perf_counter() - started,
        "Ts": float(Ts),
    }
    return DiscreteSynthesisResult(controller, gamma, gamma_opt, X, Y, Xcl, unscaled, info)


class _Problem:
    """The LMIs at every vertex (with X, Y given as ``fixed``, or variables) posed in the geometry of a previous point
    (:class:`~inclpv.design.synthesis._Geometry`, as the continuous synthesis): ``X = Tx^-T Xs Tx^-1``,
    ``Y = Ty Ys Ty'``, the controller variables likewise, and each LMI's two state blocks
    congruence-scaled by ``diag(Ty^-T, Tx)``, so that near that point the variables are near
    identity and the LMI entries near unit size."""

    def __init__(self, plant: DiscreteGeneralizedPlant, geometry: _Geometry, gamma, margin, fixed=None):
        n, n_u, n_y, n_v = plant.n_states, plant.n_u, plant.n_y, len(plant.vertices)
        self.scaled = {
            "Ahat": [cp.Variable((n, n)) for _ in range(n_v)],
            "Bhat": [cp.Variable((n, n_y)) for _ in range(n_v)],
            "Chat": cp.Variable((n_u, n)),
            "Dhat": cp.Variable((n_u, n_y)),
        }
        if fixed is None:  # X, Y variables too; else the given X, Y (the controller step)
            self.scaled |= {"X": cp.Variable((n, n), symmetric=True), "Y": cp.Variable((n, n), symmetric=True)}
        v, Txi_t, Ty = self.scaled, np.linalg.inv(geometry.Tx).T, geometry.Ty
        X, Y = geometry.unscale(v["X"], v["Y"]) if fixed is None else fixed
        self.point = {
            "X": X,
            "Y": Y,
            "Ahat": [Txi_t @ a @ Ty.T for a in v["Ahat"]],
            "Bhat": [Txi_t @ b for b in v["Bhat"]],
            "Chat": v["Chat"] @ Ty.T,
            "Dhat": v["Dhat"],
        }
        congruence = _congruence(plant, geometry)
        p = self.point
        self.constraints = []
        for k in range(n_v):
            lmi = discrete_synthesis_lmi(plant, X, Y, p["Ahat"][k], p["Bhat"][k], p["Chat"], p["Dhat"], gamma, k)
            scaled = congruence.T @ lmi @ congruence
            self.constraints.append(_sym(scaled) << -margin * np.eye(scaled.shape[0]))

    def values(self) -> dict:
        """The point in the plant's coordinates (numpy)."""

        def value(k, v):
            if isinstance(v, list):
                return [e.value for e in v]
            if isinstance(v, np.ndarray):  # a fixed X or Y
                return v
            return _sym(v.value) if k in "XY" else v.value

        return {k: value(k, v) for k, v in self.point.items()}


def _congruence(plant: DiscreteGeneralizedPlant, geometry: _Geometry) -> np.ndarray:
    """``diag(T, I, I, T)`` with ``T = diag(Ty^-T, Tx)``: the LMI's two state blocks in the
    geometry's coordinates."""
    T = block_diag(np.linalg.inv(geometry.Ty).T, geometry.Tx)
    return block_diag(T, np.eye(plant.Bw_delta.shape[2] + plant.Cz.shape[1]), T)


def _violation(plant: DiscreteGeneralizedPlant, point: dict, gamma: float) -> float:
    """The largest relative eigenvalue of the synthesis LMIs over the vertices, measured in
    the point's own geometry (where X, Y are identities); ``inf`` if X or Y is not positive
    definite."""
    try:
        geometry = _Geometry.around(point["X"], point["Y"])
    except np.linalg.LinAlgError:
        return float("inf")
    congruence = _congruence(plant, geometry)
    worst = -np.inf
    for k in range(len(plant.vertices)):
        lmi = discrete_synthesis_lmi(
            plant, point["X"], point["Y"], point["Ahat"][k], point["Bhat"][k], point["Chat"], point["Dhat"], gamma, k
        )
        lmi = congruence.T @ lmi @ congruence
        worst = max(worst, np.linalg.eigvalsh(_sym(lmi))[-1] / max(1.0, np.abs(lmi).max()))
    return float(worst)


def _min_gamma(plant: DiscreteGeneralizedPlant, settings: SynthesisSettings, what: str):
    """γ_opt: the least γ of the LMIs, re-solved in the geometry of the last point until a
    checked point improves by less than ``improvement_tolerance`` (``max_refinements`` at most);
    the checked points from the best to the first, and the solve records."""
    geometry, best, solves, points = _Geometry.identity(plant.n_states), None, [], []
    for _ in range(settings.max_refinements + 1):
        gamma = cp.Variable(nonneg=True)
        problem = _Problem(plant, geometry, gamma, settings.lmi_margin)
        try:
            record = _solve(cp.Problem(cp.Minimize(gamma), problem.constraints), settings, f"{what}: minimising gamma")
        except SolverError as err:
            if best is None or isinstance(err, InfeasibleError):
                raise
            break  # a failed refinement: keep the best checked point
        point, value = problem.values(), float(gamma.value)
        violation = _violation(plant, point, value)
        solves.append(record | {"gamma": value, "checked": violation <= settings.check_tolerance})
        if not solves[-1]["checked"]:  # says nothing about convergence: refine on, in its geometry
            try:
                geometry = _Geometry.around(point["X"], point["Y"])
            except np.linalg.LinAlgError:
                break
            continue
        improved = best is None or value < best[0] * (1 - settings.improvement_tolerance)
        points.append((value, point))
        if best is None or value < best[0]:
            best = (value, point)
        if not improved:
            break
        geometry = _Geometry.around(point["X"], point["Y"])
    if best is None:
        raise SolverError(
            f"{what}: minimising gamma: the solver's point violates the LMIs by {violation:.3g} "
            f"(relative; tolerance {settings.check_tolerance:g}), status {solves[-1]['status']!r}"
        )
    return best[0], [best[1], *[p for _, p in reversed(points) if p is not best[1]]], solves


def _deliver(plant: DiscreteGeneralizedPlant, gamma: float, starts: list, conditioned, settings, what: str):
    """The delivered point, controller, Xcl and certificate: ``conditioned(X0, Y0)`` (the
    well-conditioned point at γ sought in the geometry of ``X0, Y0``) from each start
    ``(name, X0, Y0)`` in turn (the optimum's first), then from the identity, until one gives
    a controller that checks. Near a singular optimum (X growing without bound, Y towards
    singular) the optimum's geometry can be too extreme for the solver."""
    attempts, n = [], plant.n_states
    for start, X0, Y0 in [*starts, ("identity", np.eye(n), np.eye(n))]:
        try:
            point = conditioned(X0, Y0)
            controller, Xcl, certificate = _reconstruct(plant, point, gamma, settings, what)
        except InfeasibleError:
            raise
        except SolverError as err:
            attempts.append({"start": start, "status": "failed", "message": str(err)})
            continue
        attempts.append({"start": start, "status": "delivered"})
        return point, controller, Xcl, certificate, attempts
    raise SolverError(
        f"{what}: no controller at gamma = {gamma:.6g}: "
        + "; ".join(f"from {a['start']}: {a['message']}" for a in attempts)
    )


def _full_route(plant: DiscreteGeneralizedPlant, gamma: float, settings: SynthesisSettings, what: str, solves: list):
    """``conditioned(X0, Y0)`` of the full LMIs: :func:`_conditioned_point` in the geometry of X0, Y0."""
    return lambda X0, Y0: _conditioned_point(plant, gamma, _Geometry.around(X0, Y0), settings, what, solves)


def _reduced_route(plant: DiscreteGeneralizedPlant, gamma: float, settings: SynthesisSettings, what: str, solves: list):
    """``conditioned(X0, Y0)`` of the reduced LMIs: X, Y of least size at γ (the continuous
    synthesis' conditioning, :func:`~inclpv.design.synthesis._conditioned_XY`, on
    :func:`delta_reduced_lmis`), then the controller variables at those X, Y."""

    def conditioned(X0, Y0):
        try:
            X, Y, geometry = _conditioned_XY(plant, gamma, X0, Y0, settings, what, solves, _reduced_lmis(plant))
        except np.linalg.LinAlgError:
            raise SolverError(
                f"{what}: well-conditioned X, Y at gamma = {gamma:.6g}: X or Y not positive definite"
            ) from None
        failures = []
        for strategy in CONTROLLER_STRATEGIES:
            try:
                return _controller_point(plant, X, Y, gamma, geometry, settings, what, solves, strategy)
            except SolverError as err:
                failures.append(str(err))
        raise SolverError("; ".join(failures))

    return conditioned


def _reduced_lmis(plant: DiscreteGeneralizedPlant):
    """:func:`delta_reduced_lmis` in the signature of the synthesis' reduced problem."""
    return lambda geometry, Xs, Ys, gamma, k, mu: delta_reduced_lmis(plant, Xs, Ys, gamma, k, geometry, mu)


def reduced_is_exact(plant: DiscreteGeneralizedPlant) -> bool:
    """Whether the reduced LMIs (:func:`delta_reduced_lmis`) are exact for the polytope: one
    vertex, or ``Bu_δ`` the same at every vertex (the controller variables may then differ
    between vertices; where ``Bu_δ = Γ(A(p)) Bu`` varies, ``Chat``, ``Dhat`` must be constant
    and the full LMIs are solved)."""
    return bool(np.all(plant.Bu_delta == plant.Bu_delta[0]))


def _reduced_violation(plant: DiscreteGeneralizedPlant, X, Y, gamma: float) -> float:
    """The largest relative eigenvalue violation of the reduced LMIs over the vertices, in the
    point's own geometry (where X, Y are identities); ``inf`` if X or Y is not positive definite."""
    try:
        geometry = _Geometry.around(X, Y)
    except np.linalg.LinAlgError:
        return float("inf")
    I, worst = np.eye(plant.n_states), -np.inf
    for k in range(len(plant.vertices)):
        *inequalities, coupling = delta_reduced_lmis(plant, I, I, gamma, k, geometry)
        for block, sign in [*((b, 1.0) for b in inequalities), (coupling, -1.0)]:
            block = _sym(sign * block)
            worst = max(worst, np.linalg.eigvalsh(block)[-1] / max(1.0, np.abs(block).max()))
    return float(worst)


def _min_gamma_reduced(plant: DiscreteGeneralizedPlant, settings: SynthesisSettings, what: str):
    """γ_opt over the reduced LMIs, refined as the continuous synthesis' (:func:`_refined_minimum`):
    the optimum, its (X, Y) and the solve records."""
    lmis = _reduced_lmis(plant)

    def solve(geometry):
        gamma = cp.Variable(nonneg=True)
        Xs, Ys, constraints = _reduced_problem(plant, geometry, gamma, settings.lmi_margin, lmis=lmis)
        record = _solve(cp.Problem(cp.Minimize(gamma), constraints), settings, f"{what}: minimising gamma")
        X, Y = (_sym(m) for m in geometry.unscale(Xs.value, Ys.value))
        value = float(gamma.value)
        return record, value, X, Y, _reduced_violation(plant, X, Y, value) <= settings.check_tolerance

    (value, X, Y), _, solves = _refined_minimum(solve, plant.n_states, settings, f"{what}: minimising gamma")
    return value, (X, Y), solves


def _controller_point(
    plant: DiscreteGeneralizedPlant, X, Y, gamma: float, geometry: _Geometry, settings, what, solves, strategy: str
):
    """The controller variables at fixed X, Y on the full LMIs, posed in ``geometry``, by one of
    the continuous synthesis' strategies (:data:`~inclpv.design.synthesis.CONTROLLER_STRATEGIES`):
    ``largest_margin`` (capped at ``backoff_margin``; once capped, the optimal set is unbounded,
    which can stall the solver) or ``bounded`` (a fixed margin, the least scaled variables)."""
    if strategy == "largest_margin":
        margin = cp.Variable()
        problem = _Problem(plant, geometry, gamma, margin, fixed=(X, Y))
        objective, constraints = cp.Maximize(margin), [margin <= settings.backoff_margin]
    else:
        margin = cp.Constant(BOUNDED_MARGIN_FRACTION * settings.backoff_margin)
        problem = _Problem(plant, geometry, gamma, margin, fixed=(X, Y))
        v = problem.scaled
        size = sum(cp.norm(m, "fro") for m in (*v["Ahat"], *v["Bhat"], v["Chat"], v["Dhat"]))
        objective, constraints = cp.Minimize(size), []
    solves.append(
        _solve(
            cp.Problem(objective, [*constraints, *problem.constraints]),
            settings,
            f"{what}: controller variables ({strategy}) at gamma = {gamma:.6g}",
        )
    )
    if not margin.value > 0:
        raise SolverError(
            f"{what}: no controller reaches gamma = {gamma:.6g} with these X, Y (largest margin "
            f"{margin.value:.3g}); increase synthesis.backoff"
        )
    return problem.values()


def _conditioned_point(
    plant: DiscreteGeneralizedPlant,
    gamma: float,
    geometry: _Geometry,
    settings: SynthesisSettings,
    what: str,
    solves: list,
) -> dict:
    """The LMI variables at the delivered γ, posed in ``geometry``, with a strictness margin,
    ``[[X, mu I], [mu I, Y]] >= 0`` (``mu = coupling_ratio``: I - XY away from singular) and
    X, Y of least trace in that geometry (which shrinks the directions in which they grew near
    the optimum)."""
    n, mu = plant.n_states, settings.coupling_ratio
    problem = _Problem(plant, geometry, gamma, settings.backoff_margin)
    X, Y = problem.point["X"], problem.point["Y"]
    coupling = cp.bmat([[X, mu * np.eye(n)], [mu * np.eye(n), Y]])
    size = cp.trace(problem.scaled["X"]) + cp.trace(problem.scaled["Y"])
    solves.append(
        _solve(
            cp.Problem(cp.Minimize(size), [*problem.constraints, _sym(coupling) >> 0]),
            settings,
            f"{what}: well-conditioned X, Y at gamma = {gamma:.6g}",
        )
    )
    return problem.values()


def _sym(m):
    return (m + m.T) / 2


def _reconstruct(plant: DiscreteGeneralizedPlant, point: dict, gamma: float, settings: SynthesisSettings, what: str):
    """The vertex controllers (:func:`~inclpv.design.synthesis.undo_change_of_variables` in the
    delta operator), ``Xcl`` and the certificate: the delta-operator bounded-real LMI of
    the reconstructed loop with ``Xcl`` at every vertex."""
    X, Y, M, N = split_coupling(point["X"], point["Y"])
    Ts, n_v = plant.Ts, len(plant.vertices)
    deltas = [
        undo_change_of_variables(
            X,
            Y,
            M,
            N,
            plant.A_delta[k],
            plant.Bu_delta[k],
            plant.Cy,
            point["Ahat"][k],
            point["Bhat"][k],
            point["Chat"],
            point["Dhat"],
        )
        for k in range(n_v)
    ]
    Ck, Dk = deltas[0][2], deltas[0][3]
    spread = max(np.abs(c - Ck).max() for _, _, c, _ in deltas) / max(np.abs(Ck).max(), 1e-300)
    n_k = Ck.shape[1]
    controller = DiscretePolytopicController(
        plant.vertices,
        Ts,
        np.array([np.eye(n_k) + Ts * a for a, *_ in deltas]),
        np.array([Ts * b for _, b, _, _ in deltas]),
        Ck,
        Dk,
    )
    Xcl = closed_loop_lyapunov(X, Y, M, N)
    worst = -np.inf
    for k, vertex in enumerate(plant.vertices):
        loop = _loop(
            plant.A_delta[k],
            plant.Bw_delta[k],
            plant.Bu_delta[k],
            plant.Cz[k],
            plant.Dzw[k],
            plant.Cy,
            plant.Dyw,
            plant.Dzu,
            *deltas[k][:2],
            Ck,
            Dk,
        )
        radius = np.abs(1 + Ts * np.linalg.eigvals(loop[0])).max()
        if not radius < 1:
            raise SolverError(
                f"{what}: the reconstructed controller does not stabilize the loop at p = "
                f"{vertex.tolist()} (closed-loop pole of modulus {radius:.6g}); I - XY is too "
                f"ill-conditioned (cond {np.linalg.cond(np.eye(len(X)) - X @ Y):.3g})"
            )
        lmi = delta_bounded_real_lmi(*loop, Xcl, gamma, Ts)
        worst = max(worst, np.linalg.eigvalsh(lmi)[-1] / max(1.0, np.abs(lmi).max()))
    if worst > settings.reconstruction_tolerance or spread > 1e-9:
        raise SolverError(
            f"{what}: the reconstructed controller does not satisfy the delta-operator bounded-real "
            f"LMI (relative eigenvalue {worst:.3g} > {settings.reconstruction_tolerance:g}, C_k spread "
            f"over the vertices {spread:.3g}); I - XY is too ill-conditioned"
        )
    return controller, Xcl, float(worst)
