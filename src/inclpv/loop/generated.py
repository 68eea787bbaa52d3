"""The closed loop's vector field at one state as generated code with common
subexpressions (the integrators' right-hand sides).

:func:`generate` evaluates :class:`~inclpv.loop.simulation.ClosedLoop`'s own vector field once
on sympy symbols for the state, the reference r and the input disturbance d: the same code
that evaluates numbers (plant, filter M, controller of any kind, observer, steady-state
generator, saturation, performance weights), whose leaf functions take an object array of
sympy expressions as one point. The result, ``dz/dt`` and the performance output, is
lambdified with common subexpressions into one straight-line ``math``-module function:
the matrices' numbers folded in, no array work, every float printed to round trip. On one
state that is an order of magnitude faster than the numpy evaluation, and it is the same
function: it differs from it only by the order of the floating-point operations.

Where the trace cannot be made (a leaf that has no symbolic form, such as a steady state
found by Newton's method), :func:`generate` says why and the loop evaluates with numpy;
where the generated function fails at a point (a division by zero of a removable
singularity, a domain error), the loop evaluates that point with numpy.
"""

from __future__ import annotations

import inspect
import time

import numpy as np
import sympy as sp
from sympy.core.parameters import distribute

from ..model.pointcode import lambdify_point

__all__ = ["GeneratedField", "generate"]


class GeneratedField:
    """A closed loop's ``(dz/dt, z_perf)`` at one state, reference and disturbance as one
    generated function (made by :func:`generate`; a loop's is :attr:`ClosedLoop.generated
    <inclpv.loop.simulation.ClosedLoop.generated>`).

    Parameters
    ----------
    outputs : list of sympy.Expr
        ``dz/dt`` and then ``z_perf``, traced on the symbols.
    symbols : (list, list, list)
        The sympy symbols of the state z, the reference r and the disturbance d.
    size : int
        The number of states.
    performance : bool
        Whether ``z_perf`` is part of the outputs (a loop with performance weights).
    started : float
        ``time.perf_counter()`` when the trace began (for :attr:`seconds`).

    Attributes
    ----------
    function : callable
        ``function(z, r, d)`` on lists of floats, returns ``dz/dt`` and then ``z_perf`` as
        one list.
    source : str
        Its Python source.
    seconds : float
        The time the trace and the code generation took.

    Examples
    --------
    >>> import inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> result = inclpv.synthesize(inclpv.build_generalized_plant(spec, model))
    >>> loop = inclpv.build_closed_loop(spec, "standard", result.controller, spec.scenarios["disturbed"])
    >>> field = loop.generated  # the standard controller's loop: plant, M and K(psi_s(x))
    >>> z, r, d = loop.initial_state([0.2]) + 0.01, np.array([0.2]), np.array([1.0])
    >>> bool(np.allclose(field(z, r, d)[0], loop.derivative(z, r, d)[0], rtol=1e-13, atol=1e-12))
    True
    """

    def __init__(self, outputs, symbols, size: int, performance: bool, started: float):
        self.function = lambdify_point(list(symbols), outputs)
        self.source = inspect.getsource(self.function)
        self.size, self.performance = size, performance
        self.seconds = time.perf_counter() - started

    def __call__(self, z, r, d):
        """``(dz/dt, z_perf)`` at arrays z, r, d as arrays (``z_perf`` None without performance
        weights); raises one of :data:`POINT_ERRORS` where the function fails at this point."""
        values = _real(self.function(z.tolist(), r.tolist(), d.tolist()))
        if values is None:
            raise ValueError("the generated vector field is not real at this point")
        return values[: self.size], (values[self.size :] if self.performance else None)

    def points(self, points):
        """The function at several points ``(z, r, d)`` (lists of floats) as one array, a row
        per point; None where one of them is not real. Raises one of :data:`POINT_ERRORS`
        where it fails."""
        return _real([self.function(z, r, d) for z, r, d in points])


def _real(values):
    """``values`` (a list, or a list of lists) as an array of floats, or None where one of them
    is not real (Python's power of a negative base is complex where numpy's is NaN)."""
    values = np.array(values)
    return values if values.dtype.kind == "f" else None


def generate(loop) -> tuple[GeneratedField | None, str]:
    """The generated vector field of ``loop`` (a :class:`~inclpv.loop.simulation.ClosedLoop`), or
    None with the reason it cannot be made (an empty reason with a field)."""
    started = time.perf_counter()
    n_y, n_u = loop.plant.n_outputs, loop.plant.n_inputs
    z = sp.symbols(f"z0:{loop.size}", real=True)
    r = sp.symbols(f"r0:{n_y}", real=True)
    d = sp.symbols(f"d0:{n_u}", real=True)
    try:
        with np.errstate(all="ignore"), distribute(False):  # keep L (y - y_hat), not L y - L y_hat
            derivative, signals = loop._evaluate(
                np.array(z, dtype=object), np.array(r, dtype=object), np.array(d, dtype=object)
            )
    except (TypeError, ValueError, AttributeError) as err:  # a leaf with no symbolic form
        return None, f"the vector field has no symbolic form ({type(err).__name__}: {err})"
    performance = signals["z"]
    outputs = [sp.sympify(v) for v in np.asarray(derivative).tolist()]
    if performance is not None:
        outputs += [sp.sympify(v) for v in np.asarray(performance).tolist()]
    free = set().union(*(e.free_symbols for e in outputs)) - {*z, *r, *d}
    if free:
        return None, f"the vector field depends on symbols that are not states or inputs: {sorted(map(str, free))}"
    try:
        return GeneratedField(outputs, (list(z), list(r), list(d)), loop.size, performance is not None, started), ""
    except NotImplementedError as err:  # sympy has no Python form of a function of the trace
        return None, f"the vector field has no Python form ({err})"
