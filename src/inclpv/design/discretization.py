"""Discrete-time LPV controllers at a sampling time Ts, with the scheduling read at each
sample and held over it (as a controller that reads p at the sample has it), by the three
kinds of LPV-SS discretization that Tóth, Heuberger and Van den Hof compare ("Discretisation
of linear parameter-varying state-space representations", IET Control Theory &
Applications 4(10), 2010). With p held, each is the LTI discretization of the frozen
controller:

* ``exact``, their *complete* (zero-order-hold) discretization: ``Ad(p) = exp(A(p) Ts)``,
  ``Bd(p) = int_0^Ts exp(A(p) t) dt B(p)``, ``Cd = C``, ``Dd = D``, the matrix exponential of
  the frozen matrices computed at each sample;
* ``tustin`` (trapezoidal): ``Ad = (I - Ts/2 A)^-1 (I + Ts/2 A)``, ``Bd = (I - Ts/2 A)^-1 B Ts``,
  ``Cd = C (I - Ts/2 A)^-1``, ``Dd = D + C (I - Ts/2 A)^-1 B Ts/2``;
* ``euler`` (rectangular, forward difference): ``Ad = I + Ts A``, ``Bd = Ts B``, ``Cd = C``,
  ``Dd = D``.

Each is scipy's ``cont2discrete`` (``zoh``, ``bilinear``, ``euler``) of the frozen controller,
so a frozen discrete controller is python-control's ``c2d`` of the frozen continuous one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .controller import LPVController

__all__ = [
    "DiscreteLPVController",
    "DiscretePolytopicController",
    "box_coordinates",
    "designed_in_discrete_time",
    "discretize",
    "discrete_matrices",
    "METHODS",
]

#: The methods and scipy's names for them.
METHODS = {"exact": "zoh", "tustin": "bilinear", "euler": "euler"}


@dataclass(frozen=True)
class DiscreteLPVController:
    """``xk[k+1] = Ad(p) xk[k] + Bd(p) e[k]``, ``u[k] = Cd(p) xk[k] + Dd(p) e[k]``: the LPV
    controller ``continuous`` discretized by ``method`` at sampling time ``Ts``, p read at the
    sample and held over it.

    Parameters
    ----------
    continuous : LPVController
        The controller discretized.
    Ts : float
        The sampling time, s.
    method : {"exact", "tustin", "euler"}
        See :mod:`inclpv.design.discretization`.

    Examples
    --------
    >>> import numpy as np
    >>> one, zero = np.ones((1, 1)), np.zeros((1, 1))
    >>> # dxk = -(1 + p) xk + e, u = xk, p in [0, 1]
    >>> K = LPVController(np.array([[0.0], [1.0]]), -one, -one[None], one, zero[None], one, zero[None], zero,
    ...                   zero[None])
    >>> Kd = discretize(K, 0.1, "euler")
    >>> Kd.matrices([1.0])[0].tolist()  # 1 + 0.1 * (-2)
    [[0.8]]
    >>> x, u = Kd.step(np.zeros(1), np.ones(1), [1.0])
    >>> x.tolist(), u.tolist()
    ([0.1], [0.0])
    """

    continuous: LPVController
    Ts: float
    method: str

    def __post_init__(self):
        if not (isinstance(self.Ts, (int, float, np.floating)) and np.isfinite(self.Ts) and self.Ts > 0):
            raise ConfigError(f"the sampling time must be a positive number of seconds, not {self.Ts!r}")
        if self.method not in METHODS:
            raise ConfigError(f"unknown discretization method {self.method!r}; expected one of {list(METHODS)}")

    @property
    def n_states(self) -> int:
        return self.continuous.n_states

    def matrices(self, p):
        """``(Ad, Bd, Cd, Dd)`` at the scheduling ``p`` held over a sample."""
        return discrete_matrices(
            *self.continuous.matrices(np.asarray(p, float)), self.Ts, self.method, where=f"p = {np.asarray(p).tolist()}"
        )

    def step(self, state, e, p):
        """One sample: the next state and this sample's output ``u`` for the input ``e``."""
        Ad, Bd, Cd, Dd = self.matrices(p)
        state, e = np.asarray(state, float), np.asarray(e, float)
        return Ad @ state + Bd @ e, Cd @ state + Dd @ e

    def at(self, p):
        """The frozen discrete controller at p as a python-control ``StateSpace`` (``dt = Ts``)."""
        import control as ct

        from ..names import columns

        return ct.ss(
            *self.matrices(p),
            self.Ts,
            inputs=columns("ytilde", self.continuous.n_inputs),
            outputs=columns("u", self.continuous.n_outputs),
            name="Kd",
        )


def discrete_matrices(A, B, C, D, Ts: float, method: str, where: str = "") -> tuple:
    """``(Ad, Bd, Cd, Dd)`` of the LTI system ``(A, B, C, D)`` (its input held over each sample)
    by ``method`` (scipy's ``cont2discrete``); a system without states is returned as it is.

    Raises
    ------
    ConfigError
        The discretization overflows (``where`` says at which point, for the message).

    Examples
    --------
    >>> Ad, Bd, Cd, Dd = discrete_matrices(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)), 0.1, "euler")
    >>> Ad.tolist(), Bd.tolist()
    ([[0.9]], [[0.1]])
    """
    from scipy.signal import cont2discrete

    if method not in METHODS:
        raise ConfigError(f"unknown discretization method {method!r}; expected one of {list(METHODS)}")
    if A.shape[0] == 0:  # a static gain: nothing to discretize
        return A, B, C, D
    with np.errstate(over="ignore", invalid="ignore"):
        Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), Ts, method=METHODS[method])
    if not all(np.isfinite(m).all() for m in (Ad, Bd, Cd, Dd)):
        raise ConfigError(
            f"the {method} discretization at Ts = {Ts:g} s overflows{' at ' + where if where else ''}: the fastest "
            f"mode ({np.abs(np.linalg.eigvals(A)).max():.3g} rad/s) times Ts is too large for its matrix exponential"
        )
    return Ad, Bd, Cd, Dd


def discretize(controller: LPVController, Ts: float, method: str = "exact") -> DiscreteLPVController:
    """The LPV controller at sampling time ``Ts`` by ``method`` (:mod:`inclpv.design.discretization`).

    Parameters
    ----------
    controller : LPVController
        An affine LPV controller (from :func:`~inclpv.design.synthesis.synthesize`).
    Ts : float
        The sampling time, s (positive).
    method : {"exact", "tustin", "euler"}
        Tóth et al.'s complete (zero-order hold, scheduling held), trapezoidal or rectangular
        discretization.

    Returns
    -------
    DiscreteLPVController

    Raises
    ------
    ConfigError
        Ts not positive, or an unknown method.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> one, none = np.ones((1, 1)), np.zeros((0, 1, 1))  # an LTI controller: no scheduling
    >>> K = LPVController(np.zeros((1, 0)), -one, none, one, none, one, none, 0 * one, none)
    >>> Kd = discretize(K, 0.005)
    >>> bool(np.allclose(Kd.at([]).A, ct.c2d(K.at([]), 0.005, "zoh").A))
    True
    """
    return DiscreteLPVController(continuous=controller, Ts=Ts, method=method)


def designed_in_discrete_time(controller) -> bool:
    """Whether an LPV controller was designed at a sampling time
    (:class:`DiscretePolytopicController`), not designed continuous and discretized to run."""
    return isinstance(controller, DiscretePolytopicController)


def box_coordinates(vertices, p) -> np.ndarray:
    """The multilinear coordinates ``lambda_v(p)`` of ``p`` in the box whose corners are
    ``vertices``: ``p = sum_v lambda_v vertices[v]``, ``lambda_v = prod_i (t_i or 1 - t_i)``
    with ``t_i = (p_i - lower_i) / (upper_i - lower_i)``; non-negative and summing to 1 inside
    the box, affine in p for one scheduling variable, and extended by the same formula outside.

    Parameters
    ----------
    vertices : ndarray, shape (2**n_p, n_p)
        The corners of the box (any order).
    p : array_like, shape (n_p,) or (..., n_p)
        The point or points.

    Returns
    -------
    ndarray, shape (2**n_p,) or (..., 2**n_p)

    Examples
    --------
    >>> box_coordinates(np.array([[0.0, 0.0], [0.0, 1.0], [2.0, 0.0], [2.0, 1.0]]), [1.0, 0.25]).tolist()
    [0.375, 0.125, 0.375, 0.125]
    """
    vertices = np.asarray(vertices, float)
    p = np.asarray(p, float)
    if vertices.shape[1] == 0:
        return np.ones(p.shape[:-1] + (1,))
    lower, upper = vertices.min(axis=0), vertices.max(axis=0)
    span = np.where(upper > lower, upper - lower, 1.0)
    t = (p - lower) / span
    at_upper = vertices > lower  # per vertex and coordinate: the upper face (else the lower)
    factors = np.where(at_upper, t[..., None, :], 1.0 - t[..., None, :])
    return np.prod(factors, axis=-1)


@dataclass(frozen=True)
class DiscretePolytopicController:
    """A controller designed in discrete time at sampling time ``Ts``:
    ``xk[k+1] = Ak(p) xk[k] + Bk(p) e[k]``, ``u[k] = Ck xk[k] + Dk e[k]``, with
    ``Ak(p) = sum_v lambda_v(p) Ak[v]`` (:func:`box_coordinates`: affine in p for one
    scheduling variable, multilinear for more) and ``Ck``, ``Dk`` constant
    (:func:`~inclpv.design.discrete_synthesis.synthesize_discrete`). The same interface as
    :class:`DiscreteLPVController`, so a sampled controller (:mod:`inclpv.control.sampled`) runs it
    as it runs a discretized one.

    Parameters
    ----------
    vertices : ndarray, shape (n_v, n_p)
        The corners of the box P the controller was designed on.
    Ts : float
        The sampling time, s.
    Ak, Bk : ndarray, shapes (n_v, n_k, n_k) and (n_v, n_k, n_y)
        The state and input matrices at the vertices.
    Ck, Dk : ndarray, shapes (n_u, n_k) and (n_u, n_y)
        The output matrices (the same at every p).

    Examples
    --------
    >>> K = DiscretePolytopicController(np.array([[0.0], [1.0]]), 0.1, np.array([[[0.5]], [[0.9]]]),
    ...                                 np.ones((2, 1, 1)), np.ones((1, 1)), np.zeros((1, 1)))
    >>> K.matrices([0.5])[0].tolist(), K.method, K.at([1.0]).poles().tolist()
    ([[0.7]], 'designed', [(0.9+0j)])
    """

    vertices: np.ndarray
    Ts: float
    Ak: np.ndarray
    Bk: np.ndarray
    Ck: np.ndarray
    Dk: np.ndarray

    #: How the controller came to discrete time (a :class:`DiscreteLPVController` names its method).
    method = "designed"

    def __post_init__(self):
        if not (isinstance(self.Ts, (int, float, np.floating)) and np.isfinite(self.Ts) and self.Ts > 0):
            raise ConfigError(f"the sampling time must be a positive number of seconds, not {self.Ts!r}")
        n_v, n_k = len(self.vertices), np.shape(self.Ck)[1]
        shapes = {"Ak": (n_v, n_k, n_k), "Bk": (n_v, n_k, np.shape(self.Dk)[1]), "Ck": (np.shape(self.Dk)[0], n_k)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ConfigError(
                    f"the discrete controller's {name} has shape {np.shape(getattr(self, name))}, expected {shape}"
                )

    @property
    def n_states(self) -> int:
        return self.Ck.shape[1]

    @property
    def n_inputs(self) -> int:
        return self.Dk.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.Dk.shape[0]

    def matrices(self, p):
        """``(Ak, Bk, Ck, Dk)`` at the scheduling ``p`` held over a sample."""
        weights = box_coordinates(self.vertices, p)
        return (
            np.tensordot(weights, self.Ak, axes=(-1, 0)),
            np.tensordot(weights, self.Bk, axes=(-1, 0)),
            self.Ck,
            self.Dk,
        )

    def step(self, state, e, p):
        """One sample: the next state and this sample's output ``u`` for the input ``e``."""
        Ak, Bk, Ck, Dk = self.matrices(p)
        return Ak @ state + Bk @ e, Ck @ state + Dk @ e

    def at(self, p):
        """The frozen controller at p as a python-control ``StateSpace`` (``dt = Ts``)."""
        import control as ct

        from ..names import columns

        return ct.ss(
            *self.matrices(p),
            self.Ts,
            inputs=columns("ytilde", self.n_inputs),
            outputs=columns("u", self.n_outputs),
            name="Kd",
        )
