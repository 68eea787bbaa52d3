"""The nonlinear plant of a system config, symbolically (sympy) and numerically.

The plants of the method's class are input affine with a constant input matrix and a
linear output, ``dx/dt = f(x) + B u``, ``y = C x`` with ``n_u >= 1`` inputs and
``n_y >= 1`` outputs; :class:`NonlinearPlant` checks that and offers the differential
form ``df/dx`` (paper eq. (genplantincr)).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..errors import ConfigError
from .specs import SystemSpec

__all__ = ["NonlinearPlant", "vectorize", "as_array"]


def as_array(a) -> np.ndarray:
    """``a`` as an array of floats, or, where it holds sympy expressions (the symbolic trace
    of :mod:`inclpv.loop.generated`), as the object array it is."""
    a = np.asarray(a)
    return a if a.dtype == object else a.astype(float, copy=False)


def vectorize(exprs, symbols):
    """Numerical function of ``exprs`` (a sequence of sympy expressions) over ``symbols``.

    The returned function maps an array ``X`` of shape ``(..., len(symbols))`` to an array
    of shape ``(..., len(exprs))``; constant expressions broadcast. A single point (1-D
    ``X``, as inside an integrator's right-hand side) is evaluated by a ``math``-module
    function, an order of magnitude faster than numpy on 0-d arrays; where an expression
    has no ``math`` form, numpy serves that case too. A single point of sympy expressions
    (an object array) gives the expressions with them substituted.
    """
    exprs, symbols = list(exprs), list(symbols)
    fn = sp.lambdify(list(symbols), exprs, modules=["scipy", "numpy"])
    try:
        scalar = sp.lambdify(list(symbols), exprs, modules="math")
        scalar(*[0.5] * len(symbols))
    except Exception:
        scalar = None

    def evaluate(X):
        X = as_array(X)
        if X.dtype == object:  # the symbolic trace: one point of sympy expressions
            values = dict(zip(symbols, X.tolist()))
            return np.array([sp.sympify(e).xreplace(values) for e in exprs], dtype=object)
        if scalar is not None and X.ndim == 1:
            try:
                return np.array(scalar(*X), dtype=float)
            except (ValueError, ZeroDivisionError, OverflowError):
                pass  # e.g. a removable singularity at this point: numpy handles it
        with np.errstate(divide="ignore", invalid="ignore"):
            values = fn(*np.moveaxis(X, -1, 0))
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), X.shape[:-1]) for v in values], axis=-1)

    def point(*values):
        """One point from its coordinates (floats, numpy scalars): the ``math`` form's list
        without building arrays, or :func:`evaluate`'s values where that form fails."""
        if scalar is not None:
            try:
                return scalar(*values)
            except (ValueError, ZeroDivisionError, OverflowError):
                pass
        return evaluate(np.array(values, dtype=float))

    evaluate.scalar = scalar  # the math-module form of one point (floats in, a list out), or None
    evaluate.point = point
    return evaluate


@dataclass(frozen=True)
class NonlinearPlant:
    """``dx/dt = f(x) + B u``, ``y = C x`` built from a :class:`SystemSpec` (paper eq. (1),
    input-affine with a linear output: the class the method covers).

    Parameters
    ----------
    spec : SystemSpec
        The system it was made from.
    drift : sympy.Matrix
        ``f(x)``, the dynamics at ``u = 0``.
    jacobian : sympy.Matrix
        ``df/dx``, the state matrix of the differential form (eq. (5)).
    B, C : ndarray
        Constant input matrix ``(n, n_u)`` and output matrix ``(n_y, n)``.

    Examples
    --------
    >>> import inclpv
    >>> plant = NonlinearPlant.from_spec(inclpv.load_system("duffing"))
    >>> plant.jacobian[1, 0]
    -15.0*q**2 - 0.5
    >>> plant.f([1.0, 0.0], [2.0]).tolist()  # -k1 q - k2 q^3 + F at q = 1
    [0.0, -3.5]
    """

    spec: SystemSpec
    drift: sp.Matrix
    jacobian: sp.Matrix
    B: np.ndarray
    C: np.ndarray
    _drift_fn: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_drift_fn", vectorize(self.drift, self.spec.state_symbols))

    @classmethod
    def from_spec(cls, spec: SystemSpec) -> NonlinearPlant:
        """The plant of a system: checks input affinity (constant B) and a linear output.

        Parameters
        ----------
        spec : SystemSpec
            From :func:`~inclpv.workflow.config.load_system` or :func:`~inclpv.model.system_definition.system`.

        Returns
        -------
        NonlinearPlant

        Raises
        ------
        ConfigError
            An input enters with a state-dependent gain, or an output is not linear.

        Examples
        --------
        >>> from inclpv import load_system
        >>> plant = NonlinearPlant.from_spec(load_system("two_masses"))
        >>> plant.B.shape, plant.C.tolist()
        ((4, 2), [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
        >>> plant.f([0.1, 0.0, -0.1, 0.0], [0.0, 0.0]).round(4).tolist()  # kc (q1 - q2)^3 couples them
        [0.0, -0.124, 0.0, 0.062]
        """
        x, u = sp.Matrix(spec.state_symbols), sp.Matrix(spec.input_symbols)
        f = sp.Matrix(spec.dynamics)
        B = f.jacobian(u)
        for k, symbol in enumerate(spec.input_symbols):
            if B[:, k].free_symbols:
                raise ConfigError(
                    f"{spec.name}: the input {symbol} must enter affinely with a constant gain, "
                    f"but df/d{symbol} = {list(B[:, k])}"
                )
        drift = f.subs({symbol: 0 for symbol in spec.input_symbols})
        y = sp.Matrix(spec.outputs)
        C = y.jacobian(x)
        for k, (name, expr) in enumerate(zip(spec.output_names, spec.outputs)):
            if C[k, :].free_symbols or sp.simplify(expr - (C[k, :] * x)[0]) != 0:
                raise ConfigError(f"{spec.name}: the output {name} = {expr} must be a linear function of the states")
        return cls(
            spec=spec,
            drift=drift,
            # derivatives of sign/Abs/Piecewise are taken almost everywhere (no DiracDelta)
            jacobian=drift.jacobian(x).replace(sp.DiracDelta, lambda *args: sp.Integer(0)),
            B=np.array(B, dtype=float).reshape(len(x), len(u)),
            C=np.array(C, dtype=float).reshape(len(y), len(x)),
        )

    @property
    def n_states(self) -> int:
        return len(self.spec.state_symbols)

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.C.shape[0]

    def f(self, x, u=None):
        """``f(x) + B u`` for states ``x`` of shape ``(..., n)`` and inputs ``u`` of shape
        ``(..., n_u)`` (``None``: the drift)."""
        x = as_array(x)
        if u is None:
            return self._drift_fn(x)
        return self._drift_fn(x) + as_array(u) @ self.B.T

    def output(self, x):
        """``y = C x`` for states of shape ``(..., n)``; returns ``(..., n_y)``."""
        return as_array(x) @ self.C.T
