"""The LPV controller of the synthesis stage, affine in the scheduling variables
(eq. (incrContr)), and :class:`Controller`, the protocol every LPV controller of the package
follows, continuous or discrete: a light module, so that realization and simulation need no
solver."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from ..errors import ConfigError
from .discretization import METHODS, box_coordinates, check_sampling_time, discrete_matrices

__all__ = ["CONTROLLER_ARRAYS", "Controller", "DiscreteLPVController", "DiscretePolytopicController", "LPVController"]


@runtime_checkable
class Controller(Protocol):
    """What every LPV controller offers, continuous or discrete: its sampling time, its
    matrices and its frozen python-control system at a scheduling point, and its
    discrete-time counterpart. Callers use these, never the controller's class.

    Implemented by :class:`LPVController` (a continuous design), by
    :class:`~inclpv.design.controller.DiscreteLPVController` (a continuous design
    discretized) and by :class:`~inclpv.design.controller.DiscretePolytopicController` (a
    design at a sampling time).

    Attributes
    ----------
    vertices : ndarray, shape (n_v, n_p)
        The vertices of the scheduling range the controller was designed on.
    dt : float
        ``0.0`` for a continuous-time controller, else its sampling time in seconds (the
        convention of python-control's ``dt``).
    method : str
        How it came to its time domain: ``"continuous"``, a discretization method
        (``"exact"``, ``"tustin"``, ``"euler"``), or ``"designed"`` (synthesized at ``dt``).
    n_states, n_inputs, n_outputs : int
        Its order, its inputs (the measured outputs ytilde) and outputs (the plant inputs u).

    Examples
    --------
    >>> import numpy as np
    >>> one, zero = np.ones((1, 1)), np.zeros((1, 1))
    >>> K = LPVController(np.array([[0.0], [1.0]]), -one, -one[None], one, zero[None], one, zero[None], zero,
    ...                   zero[None])
    >>> Kd = K.discretize(0.1, "euler")
    >>> [(isinstance(c, Controller), c.dt, c.method) for c in (K, Kd)]
    [(True, 0.0, 'continuous'), (True, 0.1, 'euler')]
    >>> Kd.at([1.0]).dt, Kd.discretize(0.1, "euler") is Kd
    (0.1, True)
    """

    vertices: np.ndarray

    @property
    def dt(self) -> float: ...

    @property
    def method(self) -> str: ...

    @property
    def n_states(self) -> int: ...

    @property
    def n_inputs(self) -> int: ...

    @property
    def n_outputs(self) -> int: ...

    def matrices(self, p) -> tuple:
        """``(A, B, C, D)`` at the scheduling point ``p`` (held over a sample in discrete time)."""

    def at(self, p):
        """The frozen controller at ``p``: a python-control ``StateSpace`` with ``dt``."""

    def discretize(self, Ts: float, method: str = "exact") -> Controller:
        """The controller that runs at sampling time ``Ts``."""


#: Controller arrays in the artifact (docs/reference/artifacts.md), plus the affine coefficients.
CONTROLLER_ARRAYS = ("vertices", "Ak", "Bk", "Ck", "Dk", "Ak0", "Akp", "Bk0", "Bkp", "Ck0", "Ckp", "Dk0", "Dkp")


def frozen_system(controller: Controller, p):
    """The controller frozen at p as a python-control ``StateSpace`` with the controller's
    ``dt``, input ytilde, output u, named ``K`` (continuous) or ``Kd`` (discrete)."""
    import control as ct

    from ..names import columns

    return ct.ss(
        *controller.matrices(p),
        controller.dt,
        inputs=columns("ytilde", controller.n_inputs),
        outputs=columns("u", controller.n_outputs),
        name="Kd" if controller.dt else "K",
    )


@dataclass(frozen=True)
class LPVController:
    """Affine LPV controller ``dxk = Ak(p) xk + Bk(p) uk``, ``yk = Ck(p) xk + Dk(p) uk``
    (eq. (incrContr)), input ytilde, output u. ``Ak(p) = Ak0 + sum_i p_i Akp[i]``; ``Ak``
    etc. are the matrices at ``vertices``.

    Parameters
    ----------
    vertices : ndarray, shape (n_v, n_p)
        The vertices of P the controller was designed on.
    Ak0, Bk0, Ck0, Dk0 : ndarray
        The constant parts, shapes ``(n_k, n_k)``, ``(n_k, n_y)``, ``(n_u, n_k)``, ``(n_u, n_y)``.
    Akp, Bkp, Ckp, Dkp : ndarray
        The coefficient of each p_i, with a leading axis of length n_p.

    Examples
    --------
    >>> import numpy as np
    >>> K = LPVController(vertices=np.array([[0.0], [1.0]]), Ak0=-np.eye(1), Akp=-np.eye(1)[None],
    ...                   Bk0=np.ones((1, 1)), Bkp=np.zeros((1, 1, 1)), Ck0=np.ones((1, 1)),
    ...                   Ckp=np.zeros((1, 1, 1)), Dk0=np.zeros((1, 1)), Dkp=np.zeros((1, 1, 1)))
    >>> Ak, Bk, Ck, Dk = K.matrices([0.5])
    >>> Ak.tolist(), K.at([0.5]).poles().tolist()
    ([[-1.5]], [(-1.5+0j)])
    """

    vertices: np.ndarray
    Ak0: np.ndarray
    Akp: np.ndarray
    Bk0: np.ndarray
    Bkp: np.ndarray
    Ck0: np.ndarray
    Ckp: np.ndarray
    Dk0: np.ndarray
    Dkp: np.ndarray

    #: A continuous-time controller (:class:`Controller`).
    dt: ClassVar[float] = 0.0
    method: ClassVar[str] = "continuous"

    def matrices(self, p):
        """``(Ak, Bk, Ck, Dk)`` at a point p (or a stack of points, shape ``(..., n_p)``)."""
        # floats, or the object array of a symbolic trace: systems.as_array (not imported: no sympy here)
        p = np.asarray(p)
        p = p if p.dtype == object else p.astype(float, copy=False)
        if p.ndim == 1:  # one point (inside an integrator's right-hand side): no tensordot overhead
            out = (self.Ak0, self.Bk0, self.Ck0, self.Dk0)
            for value, slopes in zip(p.tolist(), self._slopes):  # base + p_1 slope_1 + p_2 slope_2 ...
                out = tuple(m + value * slope for m, slope in zip(out, slopes))
            return out if p.size else tuple(m.copy() for m in out)
        n_p = p.shape[-1]  # a stack: one matrix product per matrix (tensordot's own reshaping costs more)
        if n_p == 0:  # an LTI controller: the constant parts, once per point of the stack
            return tuple(
                np.broadcast_to(base, p.shape[:-1] + base.shape).copy()
                for base in (self.Ak0, self.Bk0, self.Ck0, self.Dk0)
            )
        flat = p.reshape(-1, n_p)
        return tuple(
            base + (flat @ slope.reshape(n_p, -1)).reshape(p.shape[:-1] + base.shape)
            for base, slope in ((self.Ak0, self.Akp), (self.Bk0, self.Bkp), (self.Ck0, self.Ckp), (self.Dk0, self.Dkp))
        )

    @cached_property
    def _slopes(self) -> tuple:
        """``(Akp[i], Bkp[i], Ckp[i], Dkp[i])`` for each scheduling variable i, indexed once."""
        return tuple(zip(self.Akp, self.Bkp, self.Ckp, self.Dkp))

    @property
    def n_states(self) -> int:
        return self.Ak0.shape[0]

    @property
    def n_inputs(self) -> int:
        """Controller inputs (the measured ytilde, one per plant output)."""
        return self.Bk0.shape[1]

    @property
    def n_outputs(self) -> int:
        """Controller outputs (u, one per plant input)."""
        return self.Ck0.shape[0]

    @property
    def Ak(self):
        return self.matrices(self.vertices)[0]

    @property
    def Bk(self):
        return self.matrices(self.vertices)[1]

    @property
    def Ck(self):
        return self.matrices(self.vertices)[2]

    @property
    def Dk(self):
        return self.matrices(self.vertices)[3]

    def at(self, p):
        """The frozen controller at p as a python-control ``StateSpace`` (input ytilde, output u)."""
        return frozen_system(self, p)

    def discretize(self, Ts: float, method: str = "exact"):
        """The controller at sampling time ``Ts`` by ``method``: a
        :class:`~inclpv.design.controller.DiscreteLPVController` (see
        :func:`~inclpv.design.discretization.discretize`)."""
        return DiscreteLPVController(continuous=self, Ts=Ts, method=method)

    def vertex_systems(self) -> list:
        return [self.at(v) for v in self.vertices]

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in CONTROLLER_ARRAYS}

    @classmethod
    def from_arrays(cls, arrays) -> LPVController:
        names = ("vertices", "Ak0", "Akp", "Bk0", "Bkp", "Ck0", "Ckp", "Dk0", "Dkp")
        return cls(**{n: np.asarray(arrays[n], dtype=float) for n in names})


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
    >>> Kd = K.discretize(0.1, "euler")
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
        check_sampling_time(self.Ts)
        if self.method not in METHODS:
            raise ConfigError(f"unknown discretization method {self.method!r}; expected one of {list(METHODS)}")

    @property
    def dt(self) -> float:
        """The sampling time (:class:`~inclpv.design.controller.Controller`)."""
        return float(self.Ts)

    @property
    def vertices(self) -> np.ndarray:
        return self.continuous.vertices

    @property
    def n_states(self) -> int:
        return self.continuous.n_states

    @property
    def n_inputs(self) -> int:
        return self.continuous.n_inputs

    @property
    def n_outputs(self) -> int:
        return self.continuous.n_outputs

    def discretize(self, Ts: float, method: str | None = None) -> DiscreteLPVController:
        """This controller if it runs at ``Ts`` by ``method`` (its own by default), else the
        continuous design discretized anew."""
        method = self.method if method is None else method
        if np.isclose(Ts, self.Ts, rtol=1e-12, atol=0.0) and method == self.method:
            return self
        return self.continuous.discretize(Ts, method)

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
        return frozen_system(self, p)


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

    #: How the controller came to discrete time (:class:`~inclpv.design.controller.Controller`).
    method: ClassVar[str] = "designed"

    def __post_init__(self):
        check_sampling_time(self.Ts)
        n_v, n_k = len(self.vertices), np.shape(self.Ck)[1]
        shapes = {"Ak": (n_v, n_k, n_k), "Bk": (n_v, n_k, np.shape(self.Dk)[1]), "Ck": (np.shape(self.Dk)[0], n_k)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ConfigError(
                    f"the discrete controller's {name} has shape {np.shape(getattr(self, name))}, expected {shape}"
                )

    @property
    def dt(self) -> float:
        """The sampling time (:class:`~inclpv.design.controller.Controller`)."""
        return float(self.Ts)

    @property
    def n_states(self) -> int:
        return self.Ck.shape[1]

    def discretize(self, Ts: float, method: str | None = None) -> DiscretePolytopicController:
        """This controller, if ``Ts`` is the sampling time it was designed for (``method`` does
        not apply: it is discrete already); a design runs at no other sampling time."""
        if not np.isclose(Ts, self.Ts, rtol=1e-12, atol=0.0):
            raise ConfigError(
                f"the controller was designed for Ts = {self.Ts:g} s and cannot run at "
                f"Ts = {Ts:g} s; design it again for that sampling time"
            )
        return self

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
        return frozen_system(self, p)
