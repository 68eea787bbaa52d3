"""The affine LPV generalized plant: :class:`GeneralizedPlant`, of any signal sizes, with
``A``, ``B_w``, ``C_z`` and ``D_zw`` affine in p and ``B_u``, ``C_y``, ``D_zu``, ``D_yw``
constant (what makes the vertex LMIs of the synthesis exact). It is made from
python-control systems at the vertices of the box P (:meth:`GeneralizedPlant.from_vertex_systems`),
from an affine form P_0 + sum_i p_i P_i (:meth:`GeneralizedPlant.from_affine`), from
matrices (:meth:`GeneralizedPlant.from_matrices`), or, for a nonlinear plant and the paper's
weights, by :func:`build_generalized_plant`: the paper's Fig. 4 (reconstructed in
docs/explanation/generalized-plant.md), for ``n_u`` inputs and ``n_y`` measured outputs:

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

import re
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..model.embedding import LPVModel
from ..model.specs import WEIGHTS, SystemSpec
from ..names import columns

__all__ = [
    "GeneralizedPlant",
    "build_generalized_plant",
    "realize_weight",
    "PLANT_ARRAYS",
    "signal_names",
    "generic_signal_names",
]

#: The array names of a generalized plant inside an artifact (docs/reference/artifacts.md):
#: ``Bwp``, ``Czp``, ``Dzwp`` are the coefficients of p in B_w, C_z, D_zw (zero for the paper's).
PLANT_ARRAYS = ("vertices", "A", "A0", "Ap", "Bw", "Bu", "Cz", "Dzw", "Dzu", "Cy", "Dyw", "Dyu", "Bwp", "Czp", "Dzwp")
#: The constant matrices, which must not depend on p.
CONSTANT = ("Bu", "Dzu", "Cy", "Dyw", "Dyu")
#: Relative residual above which vertex matrices are refused as not affine in p.
AFFINE_TOLERANCE = 1e-9


def _channel(name: str, k: int, count: int) -> str:
    return columns(name, count)[k]


def signal_names(n_y: int, n_u: int) -> dict[str, list[str]]:
    """The labels of w, z, u and y of the paper's generalized plant (``r``, ``d_i``, ... for
    one channel, ``r[0]``, ``r[1]``, ... for several)."""
    return {
        "w": columns("r", n_y) + columns("d_i", n_u),
        "z": columns("z1", n_y) + columns("z2", n_u),
        "u": columns("u", n_u),
        "y": columns("ytilde", n_y),
    }


def generic_signal_names(n_w: int, n_z: int, n_u: int, n_y: int) -> dict[str, list[str]]:
    """``w[0]``, ..., ``z[0]``, ..., ``u``, ``y``: labels of a generalized plant given none."""
    return {"w": columns("w", n_w), "z": columns("z", n_z), "u": columns("u", n_u), "y": columns("y", n_y)}


def _affine(base: np.ndarray, slopes: np.ndarray, p) -> np.ndarray:
    """``base + sum_i p_i slopes[i]``; ``base`` itself where the slopes are zero (the same bits)."""
    if not slopes.any():
        return base
    return base + np.tensordot(np.asarray(p, dtype=float), slopes, axes=([-1], [0]))


def controllable_canonical_form(num, den):
    """``(A, B, C, D)`` of the proper SISO transfer function ``num/den`` in controllable
    canonical form: the realization of scipy's ``signal.tf2ss``, by the same operations on
    the same numbers (bit for bit; tested), without importing ``scipy.signal``, which
    costs a simulation job about 0.75 s of its start-up."""
    num, den = np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f")
    num, den = num / den[0], den / den[0]
    leading = next((k for k, c in enumerate(num) if abs(c) > 1e-14), len(num))  # scipy's normalize
    num = num[min(leading, len(num) - 1) :] if len(num) else np.zeros(1)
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
    return ct.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=[f"x{i}" for i in range(A.shape[0])], name=name)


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
        The input, output and feedthrough matrices (of B_w, C_z, D_zw: the part at p = 0).
    Bwp, Czp, Dzwp : ndarray, optional
        The coefficients of p in B_w, C_z, D_zw, shapes ``(n_p, n, n_w)``, ``(n_p, n_z, n)``,
        ``(n_p, n_z, n_w)``; zero (constant matrices) by default.
    signals : dict, optional
        The labels of ``w``, ``z``, ``u`` and ``y`` (lists); ``w[0]``, ``z[0]``, ... by default.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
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
    Bwp: np.ndarray | None = None
    Czp: np.ndarray | None = None
    Dzwp: np.ndarray | None = None
    signals: dict | None = None

    def __post_init__(self):
        n_p = np.shape(self.Ap)[0]
        for name, base in (("Bwp", self.Bw), ("Czp", self.Cz), ("Dzwp", self.Dzw)):
            value = getattr(self, name)
            value = np.zeros((n_p, *np.shape(base))) if value is None else np.asarray(value, dtype=float)
            object.__setattr__(self, name, value)
        _check_sizes(self)
        names = self.signals or generic_signal_names(self.n_w, self.n_z, self.n_u, self.n_y)
        object.__setattr__(self, "signals", {key: tuple(names[key]) for key in ("w", "z", "u", "y")})
        for key, size in (("w", self.n_w), ("z", self.n_z), ("u", self.n_u), ("y", self.n_y)):
            if len(self.signals[key]) != size:
                raise ConfigError(f"{self.system}: {len(self.signals[key])} names for {key}, which has {size} signals")
        _check_names(self)

    @property
    def n_p(self) -> int:
        """Number of scheduling variables (0: an LTI plant)."""
        return self.Ap.shape[0]

    @property
    def n_w(self) -> int:
        """Number of generalized disturbances w."""
        return self.Bw.shape[1]

    @property
    def n_z(self) -> int:
        """Number of performance outputs z."""
        return self.Cz.shape[0]

    @property
    def n_states(self) -> int:
        """Number of states (plant and weights)."""
        return self.A0.shape[0]

    @property
    def n_u(self) -> int:
        """Number of control inputs u."""
        return self.Bu.shape[1]

    @property
    def n_y(self) -> int:
        """Number of measured outputs y (the paper's ytilde)."""
        return self.Cy.shape[0]

    @property
    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """The lower and upper corners of P."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def state_matrix(self, p) -> np.ndarray:
        """``A(p)`` at a point (or stack of points) p."""
        return self.A0 + np.tensordot(np.asarray(p, dtype=float), self.Ap, axes=([-1], [0]))

    def performance_matrices(self, p) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(B_w(p), C_z(p), D_zw(p))`` at a point p."""
        return (_affine(self.Bw, self.Bwp, p), _affine(self.Cz, self.Czp, p), _affine(self.Dzw, self.Dzwp, p))

    def at(self, p):
        """The frozen-parameter LTI generalized plant at ``p`` as a python-control
        ``StateSpace``, inputs ``(w, u)`` and outputs ``(z, y)`` with the plant's labels."""
        import control as ct

        Bw, Cz, Dzw = self.performance_matrices(p)
        B = np.hstack([Bw, self.Bu])
        C = np.vstack([Cz, self.Cy])
        D = np.block([[Dzw, self.Dzu], [self.Dyw, self.Dyu]])
        names = self.signals
        return ct.ss(
            self.state_matrix(p),
            B,
            C,
            D,
            inputs=[*names["w"], *names["u"]],
            outputs=[*names["z"], *names["y"]],
            states=list(self.state_names),
            name=f"{self.system}_{self.kind}",
        )

    def vertex_systems(self) -> list:
        """python-control ``StateSpace`` objects at the vertices of P."""
        return [self.at(v) for v in self.vertices]

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of docs/reference/artifacts.md, for an artifact."""
        return {name: getattr(self, name) for name in PLANT_ARRAYS}

    @classmethod
    def from_arrays(
        cls, arrays, system: str, kind: str, scheduling_names, state_names, signals: dict | None = None
    ) -> GeneralizedPlant:
        """The inverse of :meth:`arrays` (an artifact's arrays and names). Without ``signals``,
        a plant of the paper's layout gets the paper's labels."""
        data = {n: np.asarray(arrays[n], dtype=float) for n in PLANT_ARRAYS if n in arrays}
        n_y, n_u, n_w, n_z = data["Cy"].shape[0], data["Bu"].shape[1], data["Bw"].shape[1], data["Cz"].shape[0]
        if signals is None and n_w == n_z == n_y + n_u:
            signals = signal_names(n_y, n_u)
        return cls(
            system=system,
            kind=kind,
            scheduling_names=tuple(scheduling_names),
            state_names=tuple(state_names),
            signals=signals,
            **data,
        )

    @classmethod
    def from_matrices(
        cls,
        A,
        Bw,
        Bu,
        Cz,
        Dzw,
        Dzu,
        Cy,
        Dyw,
        Dyu=None,
        *,
        box=None,
        signals=None,
        state_names=None,
        system: str = "plant",
        kind: str = "lpv",
    ) -> GeneralizedPlant:
        """A generalized plant from its matrices: each of ``A``, ``Bw``, ``Cz``, ``Dzw`` either
        one array (constant) or a sequence ``[M_0, M_1, ..., M_np]`` (``M_0 + sum_i p_i M_i``).

        Parameters
        ----------
        A, Bw, Bu, Cz, Dzw, Dzu, Cy, Dyw, Dyu : array_like or sequence of array_like
            The matrices; ``Dyu`` zero by default (the synthesis needs it zero).
        box : dict of str to (float, float) or sequence of (float, float), optional
            P: an interval per scheduling variable, in the order of the coefficients (none:
            an LTI plant).
        signals : dict, optional
            Labels of ``w``, ``z``, ``u``, ``y``.
        state_names : sequence of str, optional
            Labels of the states (``x[0]``, ... by default).
        system, kind : str
            Names for messages and artifacts.

        Returns
        -------
        GeneralizedPlant
            Affine in p on the box.

        Raises
        ------
        ConfigError
            Matrices of inconsistent sizes, or a name downstream consumers refuse: the system,
            the kind and the scheduling variables must be identifiers (letters, digits and
            ``_``, not starting with a digit: they name files, C code and python-control
            systems), a signal name must not contain ``.`` (``NAME``, ``SIGNAL_NAME``).

        Examples
        --------
        A mass whose damping is the scheduling variable, ``p`` in [0.5, 2]:

        >>> import numpy as np
        >>> plant = GeneralizedPlant.from_matrices(
        ...     A=[[[0, 1], [-1, 0]], [[0, 0], [0, -1]]], Bw=[[0], [1]], Bu=[[0], [1]],
        ...     Cz=[[1, 0], [0, 0]], Dzw=[[0], [0]], Dzu=[[0], [1]], Cy=[[1, 0]], Dyw=[[1]], box={"p": (0.5, 2)})
        >>> plant.n_p, plant.vertices.ravel().tolist(), plant.state_matrix([2.0]).tolist()
        (1, [0.5, 2.0], [[0.0, 1.0], [-1.0, -2.0]])
        """
        names, lower, upper = _box(box)
        terms = {}
        for name, value in (("A", A), ("Bw", Bw), ("Cz", Cz), ("Dzw", Dzw)):
            value = np.asarray(value, dtype=float)
            value = value[None] if value.ndim == 2 else value
            if value.ndim != 3 or value.shape[0] not in (1, len(names) + 1):
                raise ConfigError(
                    f"{system}: {name}: expected a matrix or {len(names) + 1} coefficient "
                    f"matrices (M_0 and one per scheduling variable), got shape "
                    f"{np.shape(value)}"
                )
            if value.shape[0] == 1:
                value = np.concatenate([value, np.zeros((len(names), *value.shape[1:]))])
            terms[name] = value
        constant = {
            name: np.atleast_2d(np.asarray(value, dtype=float))
            for name, value in (("Bu", Bu), ("Dzu", Dzu), ("Cy", Cy), ("Dyw", Dyw))
        }
        n_y, n_u = constant["Cy"].shape[0], constant["Bu"].shape[1]
        constant["Dyu"] = np.zeros((n_y, n_u)) if Dyu is None else np.atleast_2d(np.asarray(Dyu, dtype=float))
        return _assemble(system, kind, names, lower, upper, terms, constant, signals, state_names)

    @classmethod
    def from_affine(
        cls, systems, n_u: int, n_y: int, *, box=None, signals=None, system: str = "plant", kind: str = "lpv"
    ) -> GeneralizedPlant:
        """A generalized plant ``P(p) = P_0 + sum_i p_i P_i`` from python-control state-space
        systems of equal size: ``systems = [P_0, P_1, ..., P_np]``, the last ``n_u`` inputs
        the controls and the last ``n_y`` outputs the measurements. The coefficients' B_u,
        C_y, D_zu, D_yw and D_yu must be zero (those matrices cannot depend on p).

        Parameters
        ----------
        systems : sequence of control.StateSpace
            ``P_0`` and one coefficient system per scheduling variable.
        n_u, n_y : int
            Number of controls and of measurements.
        box : dict of str to (float, float) or sequence of (float, float), optional
            P (none: an LTI plant, ``systems = [P_0]``).
        signals : dict, optional
            Labels of ``w``, ``z``, ``u``, ``y``; from ``P_0``'s labels by default.
        system, kind : str
            Names for messages and artifacts.

        Returns
        -------
        GeneralizedPlant
            Affine in p on the box.

        Examples
        --------
        >>> import control as ct
        >>> P0 = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]],
        ...            inputs=["d", "u"], outputs=["e", "y"])
        >>> P1 = ct.ss([[-1.0]], [[0.0, 0.0]], [[0.0], [0.0]], [[0.0, 0.0], [0.0, 0.0]])
        >>> plant = GeneralizedPlant.from_affine([P0, P1], n_u=1, n_y=1, box={"a": (0, 1)})
        >>> plant.signals["w"], plant.state_matrix([1.0]).tolist()
        (('d',), [[-2.0]])
        """
        names, lower, upper = _box(box)
        systems = list(systems)
        if len(systems) != len(names) + 1:
            raise ConfigError(
                f"{system}: {len(systems)} systems for {len(names)} scheduling variables: "
                f"give P_0 and one coefficient system per variable"
            )
        parts = [_partition(s, n_u, n_y, system, f"P_{k}") for k, s in enumerate(systems)]
        for k, part in enumerate(parts[1:], 1):
            for name in CONSTANT:
                if np.any(part[name] != 0):
                    raise ConfigError(
                        f"{system}: P_{k}: {name} must be zero ({name} cannot depend on p; "
                        f"largest entry {np.abs(part[name]).max():.3g})"
                    )
        terms = {name: np.stack([part[name] for part in parts]) for name in ("A", "Bw", "Cz", "Dzw")}
        constant = {name: parts[0][name] for name in CONSTANT}
        return _assemble(
            system,
            kind,
            names,
            lower,
            upper,
            terms,
            constant,
            signals or _labels(systems[0], n_u, n_y),
            list(systems[0].state_labels),
        )

    @classmethod
    def from_vertex_systems(
        cls, systems, n_u: int, n_y: int, *, box=None, signals=None, system: str = "plant", kind: str = "lpv"
    ) -> GeneralizedPlant:
        """A generalized plant from python-control state-space systems at the ``2**n_p``
        vertices of the box P (in the order of :func:`~inclpv.model.embedding.box_vertices`: the
        first variable slowest). The affine form is fitted and checked at every vertex: a
        matrix that is not affine in p, or a B_u, C_y, D_zu, D_yw, D_yu that differs between
        vertices, is refused with the matrix, the vertex and the residual.

        Parameters
        ----------
        systems : sequence of control.StateSpace
            The plant at each vertex, the last ``n_u`` inputs the controls and the last
            ``n_y`` outputs the measurements.
        n_u, n_y : int
            Number of controls and of measurements.
        box : dict of str to (float, float) or sequence of (float, float), optional
            P (none: an LTI plant, one system).
        signals : dict, optional
            Labels of ``w``, ``z``, ``u``, ``y``; from the first system's labels by default.
        system, kind : str
            Names for messages and artifacts.

        Returns
        -------
        GeneralizedPlant
            Affine in p on the box.

        Examples
        --------
        >>> import control as ct
        >>> def plant_at(a):
        ...     return ct.ss([[-a]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
        >>> plant = GeneralizedPlant.from_vertex_systems([plant_at(1.0), plant_at(3.0)], n_u=1, n_y=1,
        ...                                              box={"a": (1, 3)})
        >>> plant.Ap.tolist(), plant.A0.tolist()
        ([[[-1.0]]], [[0.0]])
        """
        from ..model.embedding import box_vertices

        names, lower, upper = _box(box)
        vertices = box_vertices(lower, upper)
        systems = list(systems)
        if len(systems) != len(vertices):
            raise ConfigError(
                f"{system}: {len(systems)} systems for the {len(vertices)} vertices of P "
                f"({len(names)} scheduling variables)"
            )
        parts = [_partition(s, n_u, n_y, system, f"the system at p = {v.tolist()}") for s, v in zip(systems, vertices)]
        for name in CONSTANT:
            for part, vertex in zip(parts[1:], vertices[1:]):
                change = np.abs(part[name] - parts[0][name]).max(initial=0.0)
                if change > AFFINE_TOLERANCE * max(1.0, np.abs(parts[0][name]).max(initial=0.0)):
                    raise ConfigError(
                        f"{system}: {name} differs between the vertices (by {change:.3g} at "
                        f"p = {vertex.tolist()}); it must not depend on p"
                    )
        index = {tuple(v): k for k, v in enumerate(vertices.tolist())}
        terms = {}
        for name in ("A", "Bw", "Cz", "Dzw"):
            values = np.stack([part[name] for part in parts])
            base = values[index[tuple(lower.tolist())]]  # at the lower corner
            slopes = []
            for i in range(len(names)):  # the edge from the lower corner along p_i
                if upper[i] == lower[i]:
                    slopes.append(np.zeros_like(base))
                    continue
                corner = lower.copy()
                corner[i] = upper[i]
                slopes.append((values[index[tuple(corner.tolist())]] - base) / (upper[i] - lower[i]))
            slopes = np.stack(slopes) if slopes else np.zeros((0, *base.shape))
            offset = base - np.tensordot(lower, slopes, axes=([0], [0]))
            fitted = offset + np.tensordot(vertices, slopes, axes=([1], [0]))
            residual = np.abs(fitted - values).reshape(len(vertices), -1).max(axis=1, initial=0.0)
            scale = max(1.0, np.abs(values).max(initial=0.0))
            worst = int(np.argmax(residual))
            if residual[worst] > AFFINE_TOLERANCE * scale:
                raise ConfigError(
                    f"{system}: {name} is not affine in p: at p = {vertices[worst].tolist()} "
                    f"it is {residual[worst]:.3g} from the affine form through the lower "
                    f"corner and its edges (relative {residual[worst] / scale:.3g})"
                )
            terms[name] = np.concatenate([offset[None], slopes])
        constant = {name: parts[0][name] for name in CONSTANT}
        return _assemble(
            system,
            kind,
            names,
            lower,
            upper,
            terms,
            constant,
            signals or _labels(systems[0], n_u, n_y),
            list(systems[0].state_labels),
        )


def _check_sizes(plant: GeneralizedPlant) -> None:
    """One message for matrices whose sizes do not fit together."""
    n, n_p = np.shape(plant.A0)[0], np.shape(plant.Ap)[0]
    n_w, n_u, n_z, n_y = np.shape(plant.Bw)[1], np.shape(plant.Bu)[1], np.shape(plant.Cz)[0], np.shape(plant.Cy)[0]
    expected = {
        "A0": (n, n),
        "Ap": (n_p, n, n),
        "Bw": (n, n_w),
        "Bu": (n, n_u),
        "Cz": (n_z, n),
        "Dzw": (n_z, n_w),
        "Dzu": (n_z, n_u),
        "Cy": (n_y, n),
        "Dyw": (n_y, n_w),
        "Dyu": (n_y, n_u),
        "Bwp": (n_p, n, n_w),
        "Czp": (n_p, n_z, n),
        "Dzwp": (n_p, n_z, n_w),
        "vertices": (np.shape(plant.vertices)[0], n_p),
    }
    for name, shape in expected.items():
        if np.shape(getattr(plant, name)) != shape:
            raise ConfigError(
                f"{plant.system}: {name} has shape {np.shape(getattr(plant, name))}, "
                f"expected {shape} (n = {n} states, n_w = {n_w}, n_u = {n_u}, n_z = {n_z}, "
                f"n_y = {n_y}, n_p = {n_p})"
            )
    if len(plant.scheduling_names) != n_p or len(plant.state_names) != n:
        raise ConfigError(
            f"{plant.system}: {len(plant.scheduling_names)} scheduling and "
            f"{len(plant.state_names)} state names for n_p = {n_p}, n = {n}"
        )


def _box(box) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Names and corners of a box given as a dict name -> (lo, hi) or a sequence of (lo, hi)."""
    if box is None:
        return [], np.zeros(0), np.zeros(0)
    items = list(box.items()) if isinstance(box, dict) else [(f"p[{k}]", b) for k, b in enumerate(box)]
    names = [str(name) for name, _ in items]
    try:
        bounds = np.array([[float(lo), float(hi)] for _, (lo, hi) in items]).reshape(-1, 2)
    except (TypeError, ValueError):
        raise ConfigError(f"the box P must give (min, max) per scheduling variable, got {box!r}") from None
    if not np.isfinite(bounds).all() or np.any(bounds[:, 0] > bounds[:, 1]):
        raise ConfigError(f"the box P must be finite intervals with min <= max, got {box!r}")
    return names, bounds[:, 0], bounds[:, 1]


def _partition(sys, n_u: int, n_y: int, system: str, what: str) -> dict[str, np.ndarray]:
    """The blocks of a state-space system whose last n_u inputs and n_y outputs are u and y."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n_w, n_z = B.shape[1] - n_u, C.shape[0] - n_y
    if n_u < 1 or n_y < 1 or n_w < 1 or n_z < 1:
        raise ConfigError(
            f"{system}: {what} has {B.shape[1]} inputs and {C.shape[0]} outputs; with "
            f"n_u = {n_u} controls and n_y = {n_y} measurements that leaves {n_w} "
            f"disturbances and {n_z} performance outputs (need at least one of each)"
        )
    return {
        "A": A,
        "Bw": B[:, :n_w],
        "Bu": B[:, n_w:],
        "Cz": C[:n_z],
        "Cy": C[n_z:],
        "Dzw": D[:n_z, :n_w],
        "Dzu": D[:n_z, n_w:],
        "Dyw": D[n_z:, :n_w],
        "Dyu": D[n_z:, n_w:],
    }


def _labels(sys, n_u: int, n_y: int) -> dict[str, list[str]]:
    inputs, outputs = list(sys.input_labels), list(sys.output_labels)
    return {"w": inputs[:-n_u], "u": inputs[-n_u:], "z": outputs[:-n_y], "y": outputs[-n_y:]}


#: The names a plant is given (its system and kind, its scheduling variables) are file names,
#: Snakemake wildcards, C identifiers and python-control system names: a letter or an underscore,
#: then letters, digits and underscores.
NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
#: A signal name is a python-control signal name: any non-empty text without a "." (which
#: python-control refuses; ``y[0]`` names a channel of a vector signal).
SIGNAL_NAME = re.compile(r"[^.]+")


def _check_names(plant: GeneralizedPlant) -> None:
    """Every name of ``plant`` that a downstream consumer takes, refused here with the rule
    rather than where python-control, the C export or a file name would fail on it."""
    given = [("system name", plant.system, NAME), ("kind", plant.kind, NAME)]
    given += [("scheduling variable", n, NAME) for n in plant.scheduling_names]
    given += [(f"{key} signal", n, SIGNAL_NAME) for key in ("w", "z", "u", "y") for n in plant.signals[key]]
    for what, name, rule in given:
        if not (isinstance(name, str) and rule.fullmatch(name)):
            raise ConfigError(
                f"{plant.system!r}: {what} {name!r} is not a valid name: "
                + (
                    "a non-empty text without '.' (python-control's rule for signal names)"
                    if rule is SIGNAL_NAME
                    else "a letter or '_', then letters, digits and '_' (it names files, C identifiers and systems)"
                )
            )


def _assemble(system, kind, names, lower, upper, terms, constant, signals, state_names) -> GeneralizedPlant:
    from ..model.embedding import box_vertices

    vertices = box_vertices(lower, upper)
    A0, Ap = terms["A"][0], terms["A"][1:]
    n = A0.shape[0]
    return GeneralizedPlant(
        system=system,
        kind=kind,
        scheduling_names=tuple(names),
        state_names=tuple(state_names) if state_names else tuple(columns("x", n) if n > 1 else ["x[0]"]),
        vertices=vertices,
        A=A0 + np.tensordot(vertices, Ap, axes=([1], [0])),
        A0=A0,
        Ap=Ap,
        Bw=terms["Bw"][0],
        Bwp=terms["Bw"][1:],
        Cz=terms["Cz"][0],
        Czp=terms["Cz"][1:],
        Dzw=terms["Dzw"][0],
        Dzwp=terms["Dzw"][1:],
        signals=signals,
        **constant,
    )


def build_generalized_plant(spec: SystemSpec, model: LPVModel) -> GeneralizedPlant:
    """Interconnect the LPV model with the diagonal weights W1, W2, W3 and the filter M.

    Parameters
    ----------
    spec : SystemSpec
        Its ``weights``: one SISO filter per channel (W1, M per output; W2, W3 per input).
    model : LPVModel
        The embedding (:func:`~inclpv.model.embedding.derive_embedding`).

    Returns
    -------
    GeneralizedPlant
        Affine in p; ``.at(p)`` is the frozen python-control ``StateSpace``.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    >>> gp = build_generalized_plant(spec, model)
    >>> gp.state_names, gp.vertices.ravel().tolist(), (gp.n_u, gp.n_y)
    (('q', 'v', 'M_x0', 'W1_x0', 'W2_x0'), [0.0, 2.0], (1, 1))
    """
    import control as ct

    if set(spec.weights) != set(WEIGHTS):
        raise ConfigError(f"{spec.name}: weights must be exactly {list(WEIGHTS)}, got {sorted(spec.weights)}")
    n_y, n_u = model.C.shape[0], model.B.shape[1]
    y_of, u_of = (lambda name, k: _channel(name, k, n_y)), (lambda name, k: _channel(name, k, n_u))
    blocks = []
    for weight, count, signal, source, target in (
        ("W3", n_u, u_of, "d_i", "dw"),
        ("M", n_y, y_of, "e", "ytilde"),
        ("W1", n_y, y_of, "ytilde", "z1"),
        ("W2", n_u, u_of, "u", "z2"),
    ):
        if len(spec.weights[weight]) != count:
            raise ConfigError(
                f"{spec.name}: weights.{weight} has {len(spec.weights[weight])} channels, the plant {count}"
            )
        blocks += [
            realize_weight(*spec.weights[weight][k], signal(weight, k), signal(source, k), signal(target, k))
            for k in range(count)
        ]
    blocks += [
        ct.summing_junction([u_of("u", k), u_of("dw", k)], u_of("ug", k), name=u_of("plant_input", k))
        for k in range(n_u)
    ]
    blocks += [
        ct.summing_junction([y_of("r", k), "-" + y_of("yg", k)], y_of("e", k), name=y_of("error", k))
        for k in range(n_y)
    ]
    names = signal_names(n_y, n_u)
    inputs, outputs = names["w"] + names["u"], names["z"] + names["y"]

    def interconnect(p):
        G = ct.ss(
            model.state_matrix(p),
            model.B,
            model.C,
            0,
            inputs=[u_of("ug", k) for k in range(n_u)],
            outputs=[y_of("yg", k) for k in range(n_y)],
            states=list(model.state_names),
            name="G",
        )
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
                raise ConfigError(f"{spec.name}: generalized plant {name} depends on p")
        if not np.allclose(np.asarray(sys.A), A0 + np.tensordot(v, Ap, axes=([0], [0])), rtol=1e-12, atol=1e-12):
            raise ConfigError(f"{spec.name}: generalized plant A(p) is not affine in p")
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
        signals=names,
    )
