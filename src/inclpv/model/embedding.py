"""LPV embeddings of a nonlinear plant (paper Section IV-C, Definition 8, and Section V).

Two kinds, both affine in the scheduling variables ``p = psi(x)``:

* ``incremental`` (differential embedding, eq. (genplantincrLPV)):
  ``df/dx (x) = A(psi(x))`` with ``A(p) = A0 + sum_i p_i A_i``;
* ``standard`` (primal embedding, e.g. eq. (duffLPV)): ``f(x) = A_s(psi_s(x)) x``.

The coefficient matrices are *found*, not typed in: a least-squares fit over samples of
the state region, then verified symbolically (sympy) and numerically on fresh samples.
A scheduling map that does not make the target affine is refused, naming the entry.

:class:`PathScheduling` gives the path-integrated scheduling of Corollary 1,
``rho(x, x*) = int_0^1 psi(x* + lambda (x - x*)) dlambda``.
"""

from __future__ import annotations

import hashlib
import itertools
import warnings
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from scipy.integrate import quad
from scipy.optimize import minimize

from ..errors import ConfigError
from .nonlinear_plant import NonlinearPlant, as_array, vectorize
from .settings import EmbeddingSettings
from .specs import SystemSpec

__all__ = ["LPVModel", "derive_embedding", "box_vertices", "PathScheduling"]


def box_vertices(lower, upper) -> np.ndarray:
    """The ``2**n_p`` corners of the box ``[lower, upper]`` (rows), first coordinate slowest.

    Degenerate intervals (``lower == upper``) contribute one point, so a single-point P
    has one vertex; so does an empty one (no scheduling variable: an LTI plant).

    Examples
    --------
    >>> box_vertices([0, -1], [2, 1]).tolist()
    [[0.0, -1.0], [0.0, 1.0], [2.0, -1.0], [2.0, 1.0]]
    """
    axes = [(lo,) if lo == hi else (lo, hi) for lo, hi in zip(lower, upper)]
    if not axes:
        return np.zeros((1, 0))
    return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(axes))


@dataclass(frozen=True)
class LPVModel:
    """An affine LPV embedding ``dx/dt = A(p) x + B u``, ``y = C x`` on the box P.

    ``A(p) = A0 + sum_i p_i A[i]``, ``p = psi(x)``. For ``kind == "incremental"`` this
    represents the differential form (``A(psi(x)) = df/dx``, eq. (7)), for ``"standard"``
    the primal form (``A(psi(x)) x = f(x)``). Made by :func:`derive_embedding`.

    Parameters
    ----------
    system, kind : str
        The system's name and ``"incremental"`` or ``"standard"``.
    state_names, scheduling_names : tuple of str
        Names of x and of p.
    psi : tuple of sympy.Expr
        The scheduling map, one expression of x per variable.
    A0 : ndarray, shape (n, n)
        The constant part of A(p).
    A : ndarray, shape (n_p, n, n)
        The coefficient of each p_i.
    B, C : ndarray
        Input and output matrices.
    range_min, range_max : ndarray, shape (n_p,)
        The box P.
    attained_min, attained_max : ndarray, shape (n_p,)
        The range of psi over the state region, measured on a grid.
    verification : dict
        The record of the checks (symbolic identity, largest numerical mismatch).

    Examples
    --------
    >>> import inclpv
    >>> plant = inclpv.NonlinearPlant.from_spec(inclpv.load_system("duffing"))
    >>> model = derive_embedding(plant, "standard")
    >>> model.psi, model.range_covered, model.state_matrix([1.0])[1].tolist()
    ((q**2,), True, [-5.5, -0.2])
    """

    system: str
    kind: str
    state_names: tuple[str, ...]
    scheduling_names: tuple[str, ...]
    psi: tuple[sp.Expr, ...]
    A0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    range_min: np.ndarray
    range_max: np.ndarray
    attained_min: np.ndarray
    attained_max: np.ndarray
    verification: dict = field(default_factory=dict)

    @property
    def n_p(self) -> int:
        return len(self.scheduling_names)

    @property
    def range_covered(self) -> bool:
        """Whether psi(X_p) lies inside P (to a relative tolerance of 1e-9)."""
        tol = 1e-9 * (1 + np.maximum(abs(self.range_min), abs(self.range_max)))
        return bool(
            np.all(self.attained_min >= self.range_min - tol) and np.all(self.attained_max <= self.range_max + tol)
        )

    def state_matrix(self, p) -> np.ndarray:
        """``A(p)`` for one point ``p`` (length n_p) or a stack ``(..., n_p)``."""
        p = np.asarray(p, dtype=float)
        return self.A0 + np.tensordot(p, self.A, axes=([-1], [0]))

    def vertices(self) -> np.ndarray:
        """The vertices of P, shape ``(n_v, n_p)``."""
        return box_vertices(self.range_min, self.range_max)

    def scheduling(self, states) -> np.ndarray:
        """``psi(x)`` for states of shape ``(..., n)``; returns ``(..., n_p)``."""
        return vectorize(self.psi, [sp.Symbol(n, real=True) for n in self.state_names])(states)


# --------------------------------------------------------------------------- derivation


def derive_embedding(plant: NonlinearPlant, kind: str, settings: EmbeddingSettings | None = None) -> LPVModel:
    """Find and verify the affine LPV embedding of ``kind`` for ``plant``
    (``settings``: sampling and tolerances, default :class:`EmbeddingSettings`).

    Parameters
    ----------
    plant : NonlinearPlant
    kind : {"incremental", "standard"}
        The differential embedding df/dx = A(psi(x)), or the primal f(x) = A_s(psi_s(x)) x.
    settings : EmbeddingSettings, optional

    Returns
    -------
    LPVModel

    Examples
    --------
    >>> import inclpv
    >>> plant = inclpv.NonlinearPlant.from_spec(inclpv.load_system("duffing"))
    >>> model = derive_embedding(plant, "incremental")  # d/dq of -k1 q - k2 q^3 is -0.5 - 15 p, p = q^2
    >>> model.A0[1].round(12).tolist(), model.A[0, 1].round(12).tolist(), model.verification["symbolic"]
    ([-0.5, -0.2], [-15.0, 0.0], True)

    Raises
    ------
    ConfigError
        If the scheduling variables are affinely dependent, if the Jacobian (incremental)
        or the dynamics (standard) are not affine in them, or if psi(X_p) leaves P
        without ``allow_range_excess``.
    """
    settings = EmbeddingSettings() if settings is None else settings
    spec = plant.spec
    if kind not in spec.embeddings:
        raise ConfigError(f"{spec.name}: unknown embedding kind {kind!r}; expected 'incremental' or 'standard'")
    emb = spec.embeddings[kind]
    symbols = spec.state_symbols
    psi = tuple(emb.scheduling.values())
    psi_fn = vectorize(psi, symbols)
    rng = np.random.default_rng(settings.seed)
    fit_states = _sample_states(spec, settings.verify_samples, rng)
    check_states = _sample_states(spec, settings.verify_samples, rng)

    if kind == "incremental":
        A0, A, fitted = _fit_differential(plant, psi_fn, fit_states, emb.names)
    elif kind == "standard":
        A0, A, fitted = _fit_primal(plant, psi_fn, fit_states, emb.names)
    else:
        raise ConfigError(f"{spec.name}: unknown embedding kind {kind!r}; expected 'incremental' or 'standard'")

    max_residual = _verify_numerically(plant, kind, psi_fn, A0, A, check_states, settings.verify_tolerance)
    symbolic = _verify_symbolically(plant, kind, psi, A0, A)
    lo = np.array([emb.range[n][0] for n in emb.names])
    hi = np.array([emb.range[n][1] for n in emb.names])
    att_lo, att_hi = _attained_range(spec, psi, settings.range_grid)
    model = LPVModel(
        system=spec.name,
        kind=kind,
        state_names=spec.states,
        scheduling_names=emb.names,
        psi=psi,
        A0=A0,
        A=A,
        B=plant.B.copy(),
        C=plant.C.copy(),
        range_min=lo,
        range_max=hi,
        attained_min=att_lo,
        attained_max=att_hi,
        verification={
            "fit_samples": len(fit_states),
            "check_samples": len(check_states),
            "max_residual": max_residual,
            "tolerance": settings.verify_tolerance,
            "symbolic": symbolic,
            "fitted_entries": fitted,
        },
    )
    if not model.range_covered:
        message = f"{spec.name} ({kind}): psi(X_p) is not inside P: " + "; ".join(
            f"{n} attains [{a:.6g}, {b:.6g}], P = [{c:.6g}, {d:.6g}]"
            for n, a, b, c, d in zip(emb.names, att_lo, att_hi, lo, hi)
        )
        if not spec.allow_range_excess:
            raise ConfigError(message + " (shrink state_region, widen the range, or set allow_range_excess)")
        warnings.warn(message + " (allowed by allow_range_excess)", stacklevel=2)
    return model


def _sample_states(spec: SystemSpec, n: int, rng) -> np.ndarray:
    """Uniform samples of the state region plus its corners and the points with zeros."""
    lo, hi = spec.region_bounds()
    random = lo + (hi - lo) * rng.random((n, len(lo)))
    special_axes = [sorted({a, b, *([0.0] if a <= 0 <= b else [])}) for a, b in zip(lo, hi)]
    special = np.array(list(itertools.product(*special_axes)), dtype=float)
    return np.vstack([random, special])


def _rank_or_fail(features: np.ndarray, what: str, system: str) -> None:
    scale = np.linalg.norm(features, axis=0)
    scale[scale == 0] = 1.0
    s = np.linalg.svd(features / scale, compute_uv=False)
    if s[-1] < 1e-9 * s[0]:
        raise ConfigError(f"{system}: {what}")


def _least_squares(features: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Least squares with one step of iterative refinement, tiny coefficients set to 0."""
    coef = np.linalg.lstsq(features, target, rcond=None)[0]
    coef += np.linalg.lstsq(features, target - features @ coef, rcond=None)[0]
    coef[np.abs(coef) < 1e-12 * max(1.0, np.abs(coef).max())] = 0.0
    return coef


def _fit_differential(plant, psi_fn, X, names):
    """Fit ``df/dx = A0 + sum p_i A_i`` entrywise by least squares on ``[1, psi(x)]``."""
    n, n_p = plant.n_states, len(names)
    features = np.hstack([np.ones((len(X), 1)), psi_fn(X)])
    _rank_or_fail(
        features,
        f"the scheduling variables {list(names)} are constant or affinely dependent on the state region",
        plant.spec.name,
    )
    target = vectorize(list(plant.jacobian), plant.spec.state_symbols)(X)  # (N, n*n)
    coef = _least_squares(features, target)  # (1+n_p, n*n)
    A0 = coef[0].reshape(n, n)
    A = coef[1:].reshape(n_p, n, n)
    return A0, A, int(np.count_nonzero(np.abs(coef[1:]).sum(axis=0)))


def _fit_primal(plant, psi_fn, X, names):
    """Fit ``f(x) = (A0 + sum p_i A_i) x`` row by row on the features ``[x, p_i x]``."""
    n, n_p = plant.n_states, len(names)
    P = psi_fn(X)
    features = np.hstack([X] + [P[:, [i]] * X for i in range(n_p)])  # (N, n(1+n_p))
    _rank_or_fail(
        features,
        "the standard embedding f(x) = A_s(p) x is not unique for the scheduling "
        f"variables {list(names)} (the features x_k, p_i x_k are linearly dependent)",
        plant.spec.name,
    )
    target = plant.f(X)  # u = 0: the drift
    coef = _least_squares(features, target)  # (n(1+n_p), n)
    blocks = coef.T.reshape(n, 1 + n_p, n)  # row j, block i, column k
    A0 = blocks[:, 0, :]
    A = np.transpose(blocks[:, 1:, :], (1, 0, 2))
    return A0, A, int(np.count_nonzero(A))


def _verify_numerically(plant, kind, psi_fn, A0, A, X, tol) -> float:
    spec = plant.spec
    A_of_x = A0 + np.einsum("ni,ijk->njk", psi_fn(X), A)
    if kind == "incremental":
        target = vectorize(list(plant.jacobian), spec.state_symbols)(X).reshape(len(X), *A0.shape)
        got = A_of_x
        labels = [
            [f"d f_{a}/d {b} = {plant.jacobian[i, j]}" for j, b in enumerate(spec.states)]
            for i, a in enumerate(spec.states)
        ]
    else:
        target = plant.f(X)[..., None]
        got = A_of_x @ X[..., None]
        labels = [[f"f_{a} = {plant.drift[i]}"] for i, a in enumerate(spec.states)]
    scale = 1.0 + np.abs(target).max(axis=0)
    residual = np.abs(got - target).max(axis=0) / scale
    worst = np.unravel_index(np.argmax(residual), residual.shape)
    if not np.isfinite(residual).all() or residual[worst] > tol:
        label = labels[worst[0]][worst[1]]
        psi_text = ", ".join(
            f"{n} = {e}" for n, e in zip(spec.embeddings[kind].names, spec.embeddings[kind].scheduling.values())
        )
        form = "A(p)" if kind == "incremental" else "A_s(p) x"
        raise ConfigError(
            f"{spec.name} ({kind}): {label} is not {form} affine in the scheduling variables ({psi_text}): "
            f"relative residual {residual[worst]:.3g} > {tol:g}"
        )
    return float(residual.max())


def _antiderivative(expr: sp.Expr, symbol: sp.Symbol) -> sp.Expr:
    """sympy's antiderivative, first without its heuristic Risch search (``heurisch``): on
    sinc that search alone takes 1.2-1.9 s before the Meijer-G method answers Si, and on every
    scheduling function of the shipped systems the answer without it is the same expression.
    Where the other methods leave the integral unevaluated, the full search is run."""
    fast = sp.integrate(expr, symbol, heurisch=False)
    return fast if not fast.has(sp.Integral) else sp.integrate(expr, symbol)


def _verify_symbolically(plant, kind, psi, A0, A) -> bool:
    """Whether sympy proves the embedding identity exactly (up to float round-off of the
    fitted coefficients). ``False`` means *not proven*, the numerical check decides."""
    x = sp.Matrix(plant.spec.state_symbols)
    A_sym = sp.Matrix(A0) + sum((sp.Matrix(A[i]) * psi[i] for i in range(len(psi))), sp.zeros(*A0.shape))
    residual = A_sym - plant.jacobian if kind == "incremental" else A_sym * x - plant.drift
    return all(_is_zero(entry) for entry in residual)


def _is_zero(expr: sp.Expr, eps: float = 1e-10) -> bool:
    """Whether sympy can show ``expr == 0`` on each branch of its (exclusive) Piecewise
    form, using each branch's condition and ``sinc(a) = sin(a)/a`` (a.e.)."""
    expr = expr.replace(sp.sinc, lambda a: sp.sin(a) / a)
    expr = sp.piecewise_exclusive(sp.piecewise_fold(sp.expand(expr)))
    branches = expr.args if isinstance(expr, sp.Piecewise) else [(expr, sp.true)]

    def negligible(e):  # the fitted coefficients' round-off, wherever a cancellation leaves it
        e = sp.expand(e)
        return e.xreplace({f: 0 for f in e.atoms(sp.Float) if abs(f) < eps})

    for branch, condition in branches:
        branch = negligible(branch)
        for fact in condition.args if isinstance(condition, sp.And) else [condition]:
            if isinstance(fact, sp.Eq) and len(at := _solve_equality(fact)) == 1:
                branch = branch.subs(at)  # a branch on a hyperplane, e.g. tanh(a)/a at a = 0
            elif fact is not sp.true:
                branch = sp.refine(branch, fact)
        branch = negligible(branch)  # refining Abs(x) to x can make terms cancel up to round-off
        if branch != 0 and negligible(sp.simplify(branch)) != 0:
            return False
    return True


def _solve_equality(fact: sp.Eq) -> dict:
    """``{symbol: value}`` solving an equality for one of its symbols, or ``{}``."""
    for symbol in sorted(fact.free_symbols, key=str):
        solutions = sp.solve(fact.lhs - fact.rhs, symbol, dict=True)
        if len(solutions) == 1:
            return solutions[0]
    return {}


def _attained_range(spec: SystemSpec, psi, grid_points: int):
    """Min and max of each psi_i over the state region: a grid, refined by L-BFGS-B."""
    lows, highs = [], []
    for expr in psi:
        deps = [s for s in spec.state_symbols if s in expr.free_symbols]
        bounds = [spec.state_region[str(s)] for s in deps]
        per_axis = max(11, int(round(grid_points ** (1 / len(deps)))))
        axes = [np.linspace(a, b, per_axis) for a, b in bounds]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(deps))
        fn = vectorize([expr], deps)
        values = fn(grid)[:, 0]
        finite = np.isfinite(values)
        extremes = []
        for sign in (1.0, -1.0):
            start = grid[finite][np.argmin(sign * values[finite])]
            res = minimize(lambda z: sign * fn(z)[0], start, method="L-BFGS-B", bounds=bounds)  # noqa: B023 (solved here)
            extremes.append(min(sign * values[finite].min(), float(res.fun)) * sign)
        lows.append(extremes[0])
        highs.append(extremes[1])
    return np.array(lows), np.array(highs)


# --------------------------------------------------------------------------- path integral


#: Random pairs (x, x*) on which the embedding stage checks rho against adaptive quadrature,
#: and how many of them have x = x* (where the divided differences are 0/0).
CHECK_PAIRS, CHECK_EQUAL = 40, 5


class PathScheduling:
    """Path-integrated scheduling ``rho(x, x*) = int_0^1 psi(x* + l (x - x*)) dl`` (Cor. 1).

    Per scheduling variable the most accurate available form is used:

    * ``polynomial``: psi is a polynomial, the integral is expanded exactly by sympy;
    * ``divided_difference``: psi depends on one state x_j and has an antiderivative G,
      ``rho = (G(x_j) - G(x*_j)) / (x_j - x*_j)``, with Gauss-Legendre quadrature where
      ``|x_j - x*_j|`` is small, so there is no cancellation as x -> x*;
    * ``quadrature``: Gauss-Legendre quadrature with ``nodes`` points.

    Call with states of shape ``(..., n)``; returns ``(..., n_p)``.

    Parameters
    ----------
    state_symbols : sequence of sympy.Symbol
        The states x.
    psi : sequence of sympy.Expr
        The scheduling map of the incremental embedding.
    nodes : int
        Gauss-Legendre nodes where quadrature is used.

    Examples
    --------
    >>> import sympy as sp
    >>> q, v = sp.symbols("q v", real=True)
    >>> rho = PathScheduling([q, v], [q**2])
    >>> rho([1.0, 0.0], [0.0, 0.0]).tolist(), rho.methods  # int_0^1 (l q)^2 dl = q^2 / 3
    ([0.3333333333333333], ['polynomial'])
    """

    SMALL = 1e-3

    def __init__(self, state_symbols, psi, nodes: int = 16):
        self.symbols = tuple(state_symbols)
        self.psi = tuple(psi)
        self.nodes, self.weights = np.polynomial.legendre.leggauss(nodes)
        self.nodes = (self.nodes + 1) / 2
        self.weights = self.weights / 2
        self._psi_fn = vectorize(self.psi, self.symbols)
        self._node_list, self._weight_list = self.nodes.tolist(), self.weights.tolist()
        self.methods: list[str] = []
        self._symbolic_forms: list = []  # per variable: (integral, stars), (symbol, antiderivative) or None
        self._quadrature_calls: dict = {}
        self._forms = [self._closed_form(expr) for expr in self.psi]

    def __call__(self, x, x_star) -> np.ndarray:
        x, x_star = as_array(x), as_array(x_star)
        if object in (x.dtype, x_star.dtype):
            return self.symbolic(x, x_star)
        if x.ndim == 1 and x_star.ndim == 1 and None not in self._forms:  # one point: no array work
            return np.array([form(x, x_star, i) for i, form in enumerate(self._forms)], dtype=float)
        x, x_star = np.broadcast_arrays(x, x_star)
        quad = None
        out = []
        for i, form in enumerate(self._forms):
            if form is None:
                quad = self.quadrature(x, x_star) if quad is None else quad
                out.append(quad[..., i])
            else:
                out.append(form(x, x_star, i))
        return np.stack(out, axis=-1)

    def symbolic(self, x, x_star) -> np.ndarray:
        """``rho(x, x*)`` for one pair of sympy expressions (the symbolic trace of
        :mod:`inclpv.loop.generated`), by the same method per variable as the numbers: the
        polynomial's integral, the divided difference of the antiderivative (quadrature
        where the step is small), or Gauss-Legendre quadrature."""
        x, x_star = (np.asarray(a, dtype=object).reshape(len(self.symbols)) for a in (x, x_star))
        quad = None
        out = []
        for i, (method, form) in enumerate(zip(self.methods, self._symbolic_forms)):
            if method == "polynomial":
                integral, stars = form
                out.append(integral.xreplace(dict(zip((*self.symbols, *stars), (*x, *x_star)))))
            elif method == "quadrature":
                quad = self._symbolic_quadrature(x, x_star) if quad is None else quad
                out.append(quad[i])
            else:  # the divided difference; the quadrature, where the step is small, as a call
                symbol, G = form
                j = self.symbols.index(symbol)
                a, b = x[j], x_star[j]
                small = sp.Abs(a - b) < self.SMALL * (1 + sp.Abs(a) + sp.Abs(b))
                difference = (G.xreplace({symbol: a}) - G.xreplace({symbol: b})) / (a - b)
                out.append(
                    sp.Piecewise((self._quadrature_call(i)(*x, *x_star), small), (difference, True), evaluate=False)
                )
        return np.array(out, dtype=object)

    def _symbolic_quadrature(self, x, x_star, exprs=None) -> list:
        """Gauss-Legendre quadrature of ``exprs`` (default every psi) along the path, symbolically."""
        path = [dict(zip(self.symbols, x_star + lam * (x - x_star))) for lam in self._node_list]
        return [
            sp.Add(*(weight * sp.sympify(expr).xreplace(point) for weight, point in zip(self._weight_list, path)))
            for expr in (self.psi if exprs is None else exprs)
        ]

    def _quadrature_call(self, i: int):
        """Variable i's quadrature as a sympy function of ``(x, x*)`` implemented by its own
        generated code (:func:`inclpv.model.pointcode.called`): the branch of the divided
        difference that is taken only where the step is small."""
        from .pointcode import called

        if i not in self._quadrature_calls:
            # plain symbols and a name from the expression itself: the same code, and the same
            # order of its operations, in every process (a Dummy's or an id's would not be)
            stars = [sp.Symbol(f"{s.name}__star", real=True) for s in self.symbols]
            (expr,) = self._symbolic_quadrature(
                np.array(self.symbols, dtype=object), np.array(stars, dtype=object), [self.psi[i]]
            )
            digest = hashlib.sha256(sp.srepr(expr).encode()).hexdigest()[:16]
            self._quadrature_calls[i] = called(f"rho_quadrature_{digest}", [*self.symbols, *stars], expr)
        return self._quadrature_calls[i]

    def psi_values(self, states) -> np.ndarray:
        """``psi(x)`` itself for states of shape ``(..., n)``; returns ``(..., n_p)``."""
        return self._psi_fn(states)

    def quadrature(self, x, x_star) -> np.ndarray:
        """Gauss-Legendre quadrature of psi along the straight path, for every variable."""
        x, x_star = np.asarray(x, float), np.asarray(x_star, float)
        scalar = self._psi_fn.scalar
        if x.ndim == 1 and x_star.ndim == 1 and scalar is not None:  # one point: math, node by node
            try:
                return self._point_quadrature(scalar, x, x_star)
            except (ValueError, ZeroDivisionError, OverflowError):
                pass  # a point where the math form fails: numpy handles it
        x, x_star = np.broadcast_arrays(x, x_star)
        path = x_star[..., None, :] + self.nodes[:, None] * (x - x_star)[..., None, :]
        return np.tensordot(self._psi_fn(path), self.weights, axes=([-2], [0]))

    def _point_quadrature(self, scalar, x, x_star) -> np.ndarray:
        """:meth:`quadrature` of one pair by the math-module psi (an integrator's right-hand
        side: some 15 times faster than numpy on a 16-point path)."""
        start, step = x_star.tolist(), (x - x_star).tolist()
        total = [0.0] * len(self.psi)
        for lam, weight in zip(self._node_list, self._weight_list):
            for i, value in enumerate(scalar(*[a + lam * b for a, b in zip(start, step)])):
                total[i] += weight * value
        return np.array(total, dtype=float)

    def accuracy(self, lo, hi, pairs: int = CHECK_PAIRS, equal: int = CHECK_EQUAL, seed: int = 0) -> float:
        """The largest error of ``rho`` against :meth:`adaptive` on ``pairs`` seeded random
        pairs (x, x*) of the box ``[lo, hi]`` of states, the first ``equal`` of them with x = x*."""
        rng = np.random.default_rng(seed)
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        x, x_star = (lo + (hi - lo) * rng.random((pairs, len(lo))) for _ in range(2))
        x_star[:equal] = x[:equal]
        return float(np.abs(self(x, x_star) - self.adaptive(x, x_star)).max())

    def adaptive(self, x, x_star, tol: float = 1e-12) -> np.ndarray:
        """Reference values by adaptive quadrature (:func:`scipy.integrate.quad`), for checks:
        accurate also where psi has kinks along the path, but slow (one call per pair)."""
        x, x_star = (np.atleast_2d(np.asarray(a, float)) for a in np.broadcast_arrays(x, x_star))
        out = np.empty((len(x), len(self.psi)))
        for k, (a, b) in enumerate(zip(x, x_star)):
            for i in range(len(self.psi)):
                integrand = lambda lam: self._psi_fn(b + lam * (a - b))[i]  # noqa: E731, B023 (integrated here)
                out[k, i] = quad(integrand, 0.0, 1.0, epsabs=tol, epsrel=tol, limit=200)[0]
        return out

    def _closed_form(self, expr):
        deps = [s for s in self.symbols if s in expr.free_symbols]
        if expr.is_polynomial(*self.symbols):
            self.methods.append("polynomial")
            lam = sp.Dummy("lambda")
            stars = [sp.Dummy(f"{s}_star", real=True) for s in self.symbols]
            path = {s: st + lam * (s - st) for s, st in zip(self.symbols, stars)}
            integral = sp.expand(sp.integrate(sp.expand(expr.xreplace(path)), (lam, 0, 1)))
            fn = sp.lambdify([*self.symbols, *stars], integral, modules="numpy")
            scalar = sp.lambdify([*self.symbols, *stars], integral, modules="math")
            self._symbolic_forms.append((integral, stars))

            def polynomial(x, xs, i):
                if x.ndim == 1:  # one point: math, not numpy on 0-d arrays
                    return scalar(*x.tolist(), *xs.tolist())
                return np.broadcast_to(fn(*np.moveaxis(x, -1, 0), *np.moveaxis(xs, -1, 0)), x.shape[:-1])

            return polynomial
        if len(deps) == 1:
            s = deps[0]
            antiderivative = _antiderivative(sp.piecewise_fold(expr.rewrite(sp.Piecewise)), s)
            # no closed form (sympy leaves an Integral, which has no numerical form): quadrature
            G = None if antiderivative.has(sp.Integral) else vectorize([antiderivative], [s])
            if G is not None and self._evaluates(G):
                j = self.symbols.index(s)
                self.methods.append("divided_difference")
                self._symbolic_forms.append((s, antiderivative))
                return lambda x, xs, i: self._divided_difference(G, j, x, xs, i)
        self.methods.append("quadrature")
        self._symbolic_forms.append(None)
        return None

    @staticmethod
    def _evaluates(G) -> bool:
        try:
            return bool(np.all(np.isfinite(G(np.linspace(-3.0, 3.0, 7)[:, None]))))
        except Exception:
            return False

    def _divided_difference(self, G, j, x, xs, i):
        a, b = x[..., j], xs[..., j]
        delta = a - b
        small = np.abs(delta) < self.SMALL * (1 + np.abs(a) + np.abs(b))
        if x.ndim == 1:  # one point (an integrator's right-hand side): no array work
            if small:
                return self.quadrature(x, xs)[i]
            return (G.point(a[()])[0] - G.point(b[()])[0]) / delta  # a, b: 0-d arrays, as numpy scalars
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = (G(a[..., None])[..., 0] - G(b[..., None])[..., 0]) / delta
        if np.any(small):
            rho = np.where(small, self.quadrature(x, xs)[..., i], rho)
        return rho
