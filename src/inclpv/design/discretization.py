"""The discretization of LPV controllers at a sampling time Ts (the controller objects are
in :mod:`inclpv.design.controller`), with the scheduling read at each sample and held over it
(as a controller that reads p at the sample has it), by the three kinds of LPV-SS
discretization that Tóth, Heuberger and Van den Hof compare ("Discretisation of linear
parameter-varying state-space representations", IET Control Theory & Applications 4(10),
2010). With p held, each is the LTI discretization of the frozen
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

import numpy as np

from ..errors import ConfigError

__all__ = [
    "box_coordinates",
    "check_sampling_time",
    "designed_in_discrete_time",
    "discretize",
    "discrete_matrices",
    "METHODS",
]

#: The methods and scipy's names for them.
METHODS = {"exact": "zoh", "tustin": "bilinear", "euler": "euler"}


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


def discretize(controller, Ts: float, method: str = "exact"):
    """The LPV controller at sampling time ``Ts`` by ``method`` (:mod:`inclpv.design.discretization`):
    ``controller.discretize(Ts, method)``.

    Parameters
    ----------
    controller : Controller
        An LPV controller: an affine one (from :func:`~inclpv.design.synthesis.synthesize`) is
        discretized; a discrete one is returned if it runs at ``Ts`` (a design at another
        sampling time is refused).
    Ts : float
        The sampling time, s (positive).
    method : {"exact", "tustin", "euler"}
        Tóth et al.'s complete (zero-order hold, scheduling held), trapezoidal or rectangular
        discretization.

    Returns
    -------
    DiscreteLPVController or DiscretePolytopicController
        (:mod:`inclpv.design.controller`)

    Raises
    ------
    ConfigError
        Ts not positive, an unknown method, or a design at another sampling time.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> one, none = np.ones((1, 1)), np.zeros((0, 1, 1))  # an LTI controller: no scheduling
    >>> from inclpv.design.controller import LPVController
    >>> K = LPVController(np.zeros((1, 0)), -one, none, one, none, one, none, 0 * one, none)
    >>> Kd = discretize(K, 0.005)
    >>> bool(np.allclose(Kd.at([]).A, ct.c2d(K.at([]), 0.005, "zoh").A))
    True
    """
    return controller.discretize(Ts, method)


def designed_in_discrete_time(controller) -> bool:
    """Whether an LPV controller (:class:`~inclpv.design.controller.Controller`) was designed
    at a sampling time, not designed continuous and discretized to run."""
    return controller.method == "designed"


def check_sampling_time(Ts) -> None:
    """A sampling time is a positive finite number of seconds (else a ConfigError)."""
    if not (isinstance(Ts, (int, float, np.floating)) and np.isfinite(Ts) and Ts > 0):
        raise ConfigError(f"the sampling time must be a positive number of seconds, not {Ts!r}")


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
