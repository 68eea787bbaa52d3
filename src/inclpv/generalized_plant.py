"""The generalized plant of the paper's Fig. 4 (reconstructed in docs/explanation/generalized-plant.md),
for ``n_u`` inputs and ``n_y`` measured outputs:

    w = col(r, d_i),  plant input u + W3 d_i,  e = r - y,  ytilde = M e,
    z1 = W1 ytilde,   z2 = W2 u,               measured output ytilde,

with r, e, ytilde, z1 of size n_y and d_i, u, z2 of size n_u; W1, W2, W3 and M are
diagonal, one SISO filter per channel. The state is col(x_g, x_W3, x_M, x_W1, x_W2)
(channel by channel inside each weight). The interconnection is built with python-control
at each vertex of P; only ``A`` depends on p (affinely), ``B_u`` and ``C_y`` are
constant, which is what makes vertex LMIs exact in the synthesis stage. Every weight is
realized with a diagonal state scaling that balances ``|B| = |C|`` (docs/explanation/generalized-plant.md:
the plain realization of W2 makes Clarabel fail).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .specs import WEIGHTS, SystemSpec
from .embedding import LPVModel
from .errors import InclpvError
from .names import columns

__all__ = ["GeneralizedPlant", "GeneralizedPlantError", "build_generalized_plant", "realize_weight",
           "PLANT_ARRAYS", "signal_names"]

#: The array names of a generalized plant inside an artifact (docs/reference/artifacts.md).
PLANT_ARRAYS = ("vertices", "A", "A0", "Ap", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw", "Dyu")


class GeneralizedPlantError(InclpvError, ValueError):
    """The weights do not fit the plant's channels, or the interconnection is not affine in p."""


def _channel(name: str, k: int, count: int) -> str:
    return columns(name, count)[k]


def signal_names(n_y: int, n_u: int) -> dict[str, list[str]]:
    """The labels of w, z, u and y of the generalized plant (``r``, ``d_i``, ... for one
    channel, ``r[0]``, ``r[1]``, ... for several)."""
    return {"w": columns("r", n_y) + columns("d_i", n_u), "z": columns("z1", n_y) + columns("z2", n_u),
            "u": columns("u", n_u), "y": columns("ytilde", n_y)}


def controllable_canonical_form(num, den):
    """``(A, B, C, D)`` of the proper SISO transfer function ``num/den`` in controllable
    canonical form: the realization of scipy's ``signal.tf2ss``, by the same operations on
    the same numbers (bit for bit; tested), without importing ``scipy.signal``, which
    costs a simulation job about 0.75 s of its start-up."""
    num, den = np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f")
    num, den = num / den[0], den / den[0]
    leading = next((k for k, c in enumerate(num) if abs(c) > 1e-14), len(num))  # scipy's normalize
    num = num[min(leading, len(num) - 1):] if len(num) else np.zeros(1)
    if len(num) > len(den):
        raise ValueError(f"improper transfer function: numerator {num.tolist()} is longer than the denominator")
    num = np.concatenate([np.zeros(len(den) - len(num)), num])
    if len(den) == 1:
        return np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.array([[num[0]]])
    A = np.vstack([-den[None, 1:], np.eye(len(den) - 2, len(den) - 1)])
    return A, np.eye(len(den) - 1, 1), (num[1:] - num[0] * den[1:])[None, :], np.array([[num[0]]])


def balanced_realization(num, den):
    """``(A, B, C, D)`` of the SISO transfer function ``num/den``
    (:func:`controllable_canonical_form`), each state scaled so that ``|B_i| = |C_i|``
    (exact balance for first-order weights)."""
    num, den = np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f")
    if len(den) == 1:  # a static gain: no states
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[-1] / den[0] if len(num) else 0.0]])
    A, B, C, D = controllable_canonical_form(num, den)
    b, c = np.abs(B[:, 0]), np.abs(C[0, :])
    t = np.where((b > 0) & (c > 0), np.sqrt(np.divide(c, b, out=np.ones_like(c), where=b > 0)), 1.0)
    return (t[:, None] * A) / t[None, :], t[:, None] * B, C / t[None, :], D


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
    with ``A(p) = A0 + sum_i p_i Ap[i]`` and ``A[v] = A(vertices[v])`` (docs/explanation/generalized-plant.md:
    w = (r, d_i), z = (W1 ytilde, W2 u), ytilde = M (r - y)). Made by
    :func:`build_generalized_plant`.

    Parameters
    ----------
    system, kind : str
        The system's name and the embedding's kind.
    scheduling_names, state_names : tuple of str
        Names of p and of the generalized plant's states (plant, then weights).
    vertices : ndarray, shape (n_v, n_p)
        The vertices of P.
    A : ndarray, shape (n_v, n, n)
        A(p) at each vertex.
    A0, Ap : ndarray
        The affine form of A(p): shapes ``(n, n)`` and ``(n_p, n, n)``.
    Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw, Dyu : ndarray
        The constant input, output and feedthrough matrices.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("config/systems/duffing.yaml")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> gp = build_generalized_plant(spec, model)
    >>> frozen = gp.at([1.0])  # a python-control StateSpace
    >>> frozen.ninputs, frozen.noutputs, frozen.input_labels
    (3, 3, ['r', 'd_i', 'u'])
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
        """Number of states (plant and weights)."""
        return self.A0.shape[0]

    @property
    def n_u(self) -> int:
        """Number of control inputs (= plant inputs)."""
        return self.Bu.shape[1]

    @property
    def n_y(self) -> int:
        """Number of measured outputs ytilde (= plant outputs)."""
        return self.Cy.shape[0]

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
        names = signal_names(self.n_y, self.n_u)
        return ct.ss(self.state_matrix(p), B, C, D, inputs=names["w"] + names["u"],
                     outputs=names["z"] + names["y"], states=list(self.state_names),
                     name=f"{self.system}_{self.kind}")

    def vertex_systems(self) -> list:
        """python-control ``StateSpace`` objects at the vertices of P."""
        return [self.at(v) for v in self.vertices]

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of docs/reference/artifacts.md, for an artifact."""
        return {name: getattr(self, name) for name in PLANT_ARRAYS}

    @classmethod
    def from_arrays(cls, arrays, system: str, kind: str, scheduling_names, state_names) -> "GeneralizedPlant":
        """The inverse of :meth:`arrays` (an artifact's arrays and names)."""
        return cls(system=system, kind=kind, scheduling_names=tuple(scheduling_names),
                   state_names=tuple(state_names), **{n: np.asarray(arrays[n], dtype=float) for n in PLANT_ARRAYS})


def build_generalized_plant(spec: SystemSpec, model: LPVModel) -> GeneralizedPlant:
    """Interconnect the LPV model with the diagonal weights W1, W2, W3 and the filter M.

    Parameters
    ----------
    spec : SystemSpec
        Its ``weights``: one SISO filter per channel (W1, M per output; W2, W3 per input).
    model : LPVModel
        The embedding (:func:`~inclpv.embedding.derive_embedding`).

    Returns
    -------
    GeneralizedPlant
        Affine in p; ``.at(p)`` is the frozen python-control ``StateSpace``.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("config/systems/duffing.yaml")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> gp = build_generalized_plant(spec, model)
    >>> gp.state_names, gp.vertices.ravel().tolist(), (gp.n_u, gp.n_y)
    (('q', 'v', 'M_x0', 'W1_x0', 'W2_x0'), [0.0, 2.0], (1, 1))
    """
    import control as ct

    if set(spec.weights) != set(WEIGHTS):
        raise GeneralizedPlantError(f"{spec.name}: weights must be exactly {list(WEIGHTS)}, got {sorted(spec.weights)}")
    n_y, n_u = model.C.shape[0], model.B.shape[1]
    y_of, u_of = (lambda name, k: _channel(name, k, n_y)), (lambda name, k: _channel(name, k, n_u))
    blocks = []
    for weight, count, signal, source, target in (("W3", n_u, u_of, "d_i", "dw"), ("M", n_y, y_of, "e", "ytilde"),
                                                  ("W1", n_y, y_of, "ytilde", "z1"), ("W2", n_u, u_of, "u", "z2")):
        if len(spec.weights[weight]) != count:
            raise GeneralizedPlantError(f"{spec.name}: weights.{weight} has {len(spec.weights[weight])} channels, "
                                        f"the plant {count}")
        blocks += [realize_weight(*spec.weights[weight][k], signal(weight, k), signal(source, k), signal(target, k))
                   for k in range(count)]
    blocks += [ct.summing_junction([u_of("u", k), u_of("dw", k)], u_of("ug", k), name=u_of("plant_input", k))
               for k in range(n_u)]
    blocks += [ct.summing_junction([y_of("r", k), "-" + y_of("yg", k)], y_of("e", k), name=y_of("error", k))
               for k in range(n_y)]
    names = signal_names(n_y, n_u)
    inputs, outputs = names["w"] + names["u"], names["z"] + names["y"]

    def interconnect(p):
        G = ct.ss(model.state_matrix(p), model.B, model.C, 0, inputs=[u_of("ug", k) for k in range(n_u)],
                  outputs=[y_of("yg", k) for k in range(n_y)], states=list(model.state_names), name="G")
        return ct.interconnect([G, *blocks], inplist=inputs, outlist=outputs, inputs=inputs, outputs=outputs)

    n_w, n_z = n_y + n_u, n_y + n_u
    base = interconnect(np.zeros(model.n_p))
    A0 = np.asarray(base.A)
    Ap = np.stack([np.asarray(interconnect(np.eye(model.n_p)[i]).A) - A0 for i in range(model.n_p)])
    vertices = model.vertices()
    for v in vertices:
        sys = interconnect(v)
        for name in ("B", "C", "D"):
            if not np.array_equal(getattr(sys, name), getattr(base, name)):
                raise GeneralizedPlantError(f"{spec.name}: generalized plant {name} depends on p")
        if not np.allclose(np.asarray(sys.A), A0 + np.tensordot(v, Ap, axes=([0], [0])), rtol=1e-12, atol=1e-12):
            raise GeneralizedPlantError(f"{spec.name}: generalized plant A(p) is not affine in p")
    A = A0 + np.tensordot(vertices, Ap, axes=([1], [0]))  # the vertex matrices, bit-identical to state_matrix(vertex)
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
