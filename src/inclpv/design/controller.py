"""The LPV controller of the synthesis stage, affine in the scheduling variables
(eq. (incrContr)): a light module, so that realization and simulation need no solver."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["LPVController", "CONTROLLER_ARRAYS"]

#: Controller arrays in the artifact (docs/reference/artifacts.md), plus the affine coefficients.
CONTROLLER_ARRAYS = ("vertices", "Ak", "Bk", "Ck", "Dk", "Ak0", "Akp", "Bk0", "Bkp", "Ck0", "Ckp", "Dk0", "Dkp")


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
        import control as ct

        from ..names import columns

        A, B, C, D = self.matrices(p)
        return ct.ss(
            A, B, C, D, inputs=columns("ytilde", self.n_inputs), outputs=columns("u", self.n_outputs), name="K"
        )

    def vertex_systems(self) -> list:
        return [self.at(v) for v in self.vertices]

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in CONTROLLER_ARRAYS}

    @classmethod
    def from_arrays(cls, arrays) -> LPVController:
        names = ("vertices", "Ak0", "Akp", "Bk0", "Bkp", "Ck0", "Ckp", "Dk0", "Dkp")
        return cls(**{n: np.asarray(arrays[n], dtype=float) for n in names})
