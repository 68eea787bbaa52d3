"""Straight-line point code from sympy expressions: ``lambdify`` into one ``math``-module
function with common subexpressions and every float printed to round trip, a saturation
kept as one node (:class:`Clip`), and branches kept as calls (:func:`called`). The
embeddings' path integrals and the closed loop's generated vector field
(:mod:`inclpv.loop.generated`) are made with it."""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from sympy.core.parameters import distribute
from sympy.printing.pycode import PythonCodePrinter

__all__ = ["lambdify_point", "called", "clip", "Clip", "POINT_ERRORS"]

#: What the generated function raises where the numpy evaluation returns inf or nan.
POINT_ERRORS = (ZeroDivisionError, ValueError, OverflowError)


class _RoundTripPrinter(PythonCodePrinter):
    """sympy's Python printer with every float printed by ``repr`` (17 significant digits
    where needed: the binary value itself), not at sympy's 15 decimal digits."""

    def _print_Float(self, expr):
        value = float(expr)
        return repr(value) if math.isfinite(value) else f"float('{value}')"

    def _print_Clip(self, expr):
        value, limit = expr.args
        return f"min(max({self._print(value)}, {self._print(-limit)}), {self._print(limit)})"


class Clip(sp.Function):
    """``clip(v, -limit, limit)`` kept as one node of the trace (a Piecewise would fold the
    expression of v into its conditions, which costs seconds), printed as
    ``min(max(v, -limit), limit)``: v first, so that NaN passes through as in ``np.clip``."""

    nargs = 2


def clip(v, limit):
    """``np.clip(v, -limit, limit)`` of a vector of numbers or, as :class:`Clip` per element,
    of sympy expressions."""
    v = np.asarray(v)
    if v.dtype != object:  # np.clip's values, at a third of its cost on a few elements
        return np.minimum(np.maximum(v, -limit), limit)
    limit = np.broadcast_to(limit, v.shape)
    return np.array([Clip(value, lim) for value, lim in zip(v.tolist(), limit.tolist())], dtype=object)


def called(name: str, args, expr):
    """A sympy function of ``args`` implemented by ``expr``'s own generated code: in a trace,
    a branch that is taken only sometimes stays a call instead of code that every evaluation
    runs (common subexpressions are hoisted out of branches). ``name`` must be unique:
    lambdify finds the implementation by it."""
    return type(name, (sp.Function,), {"nargs": len(args), "_imp_": staticmethod(lambdify_point(list(args), expr))})


def lambdify_point(args, expr):
    """``sympy.lambdify`` as this module uses it: straight-line ``math``-module code with
    common subexpressions, floats printed to round trip, numbers not distributed over sums."""
    with distribute(False):
        return sp.lambdify(
            args,
            expr,
            modules="math",
            cse=True,
            docstring_limit=0,
            printer=_RoundTripPrinter(
                {"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True}
            ),
        )
