"""The generalized plant of the paper's Fig. 4 (reconstructed in design.md section 2).

    w = col(r, d_i),  plant input u + W3 d_i,  e = r - y,  ytilde = M e,
    z1 = W1 ytilde,   z2 = W2 u,               measured output ytilde.

The state is col(x_g, x_W3, x_M, x_W1, x_W2). The interconnection is built with
python-control at each vertex of P; only ``A`` depends on p (affinely), ``B_u`` and
``C_y`` are constant, which is what makes vertex LMIs exact in the synthesis stage.
Every weight is realized with a diagonal state scaling that balances ``|B| = |C|``
(design.md section 6: the plain realization of W2 makes Clarabel fail).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import WEIGHTS, SystemSpec
from .embedding import LPVModel

__all__ = ["GeneralizedPlant", "build_generalized_plant", "realize_weight", "PLANT_ARRAYS",
           "W_NAMES", "Z_NAMES", "U_NAMES", "Y_NAMES"]

W_NAMES = ("r", "d_i")
Z_NAMES = ("z1", "z2")
U_NAMES = ("u",)
Y_NAMES = ("ytilde",)

#: The array names of a generalized plant inside an artifact (design.md section 5).
PLANT_ARRAYS = ("vertices", "A", "A0", "Ap", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw", "Dyu")


def balanced_realization(num, den):
    """``(A, B, C, D)`` of the SISO transfer function ``num/den`` (scipy's ``tf2ss``), each
    state scaled so that ``|B_i| = |C_i|`` (exact balance for first-order weights)."""
    from scipy.signal import tf2ss

    num, den = np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f")
    if len(den) == 1:  # a static gain: no states
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[-1] / den[0] if len(num) else 0.0]])
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in tf2ss(num, den))
    if A.size:
        b, c = np.abs(B[:, 0]), np.abs(C[0, :])
        t = np.where((b > 0) & (c > 0), np.sqrt(np.divide(c, b, out=np.ones_like(c), where=b > 0)), 1.0)
        A, B, C = (t[:, None] * A) / t[None, :], t[:, None] * B, C / t[None, :]
    else:
        A, B, C = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
    return A, B, C, D.reshape(1, 1)


def realize_weight(num, den, name: str, inputs: str, outputs: str):
    """python-control state-space realization of ``num/den`` with ``|B_i| = |C_i|``."""
    import control as ct

    A, B, C, D = balanced_realization(num, den)
    return ct.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=[f"x{i}" for i in range(A.shape[0])],
                 name=name)


@dataclass(frozen=True)
class GeneralizedPlant:
    """LPV generalized plant, affine in p, on the box P.

    ``dx = A(p) x + Bw w + Bu u``, ``z = Cz x + Dzw w + Dzu u``, ``y = Cy x + Dyw w + Dyu u``
    with ``A(p) = A0 + sum_i p_i Ap[i]`` and ``A[v] = A(vertices[v])``.
    """

    system: str
    kind: str
    scheduling_names: tuple[str, ...]
    state_names: tuple[str, ...]
    vertices: np.ndarray
    A: np.ndarray
    A0: np.ndarray
    Ap: np.ndarray
    Bw: np.ndarray
    Bu: np.ndarray
    Cz: np.ndarray
    Dzw: np.ndarray
    Dzu: np.ndarray
    Cy: np.ndarray
    Dyw: np.ndarray
    Dyu: np.ndarray

    @property
    def n_states(self) -> int:
        return self.A0.shape[0]

    def state_matrix(self, p) -> np.ndarray:
        """``A(p)`` at a point (or stack of points) p."""
        return self.A0 + np.tensordot(np.asarray(p, dtype=float), self.Ap, axes=([-1], [0]))

    def at(self, p):
        """The frozen-parameter LTI generalized plant at ``p`` as a python-control
        ``StateSpace``, inputs ``(r, d_i, u)`` and outputs ``(z1, z2, ytilde)``."""
        import control as ct

        B = np.hstack([self.Bw, self.Bu])
        C = np.vstack([self.Cz, self.Cy])
        D = np.block([[self.Dzw, self.Dzu], [self.Dyw, self.Dyu]])
        return ct.ss(self.state_matrix(p), B, C, D, inputs=list(W_NAMES + U_NAMES),
                     outputs=list(Z_NAMES + Y_NAMES), states=list(self.state_names),
                     name=f"{self.system}_{self.kind}")

    def vertex_systems(self) -> list:
        """python-control ``StateSpace`` objects at the vertices of P."""
        return [self.at(v) for v in self.vertices]

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of design.md section 5, for an artifact."""
        return {name: getattr(self, name) for name in PLANT_ARRAYS}

    @classmethod
    def from_arrays(cls, arrays, system: str, kind: str, scheduling_names, state_names) -> "GeneralizedPlant":
        return cls(system=system, kind=kind, scheduling_names=tuple(scheduling_names),
                   state_names=tuple(state_names), **{n: np.asarray(arrays[n], dtype=float) for n in PLANT_ARRAYS})


def build_generalized_plant(spec: SystemSpec, model: LPVModel) -> GeneralizedPlant:
    """Interconnect the LPV model with the weights W1, W2, W3 and the filter M."""
    import control as ct

    blocks = [realize_weight(*spec.weights["W3"], "W3", "d_i", "dw"),
              realize_weight(*spec.weights["M"], "M", "e", "ytilde"),
              realize_weight(*spec.weights["W1"], "W1", "ytilde", "z1"),
              realize_weight(*spec.weights["W2"], "W2", "u", "z2"),
              ct.summing_junction(["u", "dw"], "ug", name="plant_input"),
              ct.summing_junction(["r", "-yg"], "e", name="error")]
    assert set(spec.weights) == set(WEIGHTS)

    def interconnect(p):
        G = ct.ss(model.state_matrix(p), model.B, model.C, 0, inputs="ug", outputs="yg",
                  states=list(model.state_names), name="G")
        return ct.interconnect([G, *blocks], inplist=list(W_NAMES + U_NAMES), outlist=list(Z_NAMES + Y_NAMES))

    n_w, n_z = len(W_NAMES), len(Z_NAMES)
    base = interconnect(np.zeros(model.n_p))
    A0 = np.asarray(base.A)
    Ap = np.stack([np.asarray(interconnect(np.eye(model.n_p)[i]).A) - A0 for i in range(model.n_p)])
    vertices = model.vertices()
    A = []
    for v in vertices:
        sys = interconnect(v)
        for name in ("B", "C", "D"):
            if not np.array_equal(getattr(sys, name), getattr(base, name)):
                raise AssertionError(f"{spec.name}: generalized plant {name} depends on p")
        A.append(np.asarray(sys.A))
    affine = A0 + np.tensordot(vertices, Ap, axes=([1], [0]))
    if not np.allclose(np.stack(A), affine, rtol=1e-12, atol=1e-12):
        raise AssertionError(f"{spec.name}: generalized plant A(p) is not affine in p")
    A = affine  # the vertex matrices, bit-identical to state_matrix(vertex)
    B, C, D = (np.asarray(m) for m in (base.B, base.C, base.D))
    return GeneralizedPlant(
        system=spec.name,
        kind=model.kind,
        scheduling_names=model.scheduling_names,
        state_names=tuple(s.replace("G_", "", 1) if s.startswith("G_") else s for s in base.state_labels),
        vertices=vertices,
        A=A,
        A0=A0,
        Ap=Ap,
        Bw=B[:, :n_w],
        Bu=B[:, n_w:],
        Cz=C[:n_z],
        Dzw=D[:n_z, :n_w],
        Dzu=D[:n_z, n_w:],
        Cy=C[n_z:],
        Dyw=D[n_z:, :n_w],
        Dyu=D[n_z:, n_w:],
    )
