"""The realized controllers and the plant as python-control ``NonlinearIOSystem`` objects,
to interconnect and simulate as python-control users do (``ct.interconnect``,
``ct.input_output_response``). Their vector fields are the closed loop's own
(:class:`~inclpv.loop.simulation.ClosedLoop`): the controller objects of
:mod:`inclpv.control.realization` evaluated block by block.

Signals (one channel: the bare name; several: ``name[k]``): the plant has inputs ``u``,
``d_i`` and outputs ``y`` and its states (by name, which the controller schedules on); the
controller has inputs ``r``, ``y`` and the plant states, and output ``u``. Connected by
name, ``ct.interconnect([plant, controller], inplist=[...r, ...d_i], outlist=[...y, ...u])``
is the closed loop from w = (r, d_i).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..names import columns

__all__ = ["plant_iosystem", "controller_iosystem"]


def _saturation(limit):
    limit = None if limit is None else np.asarray(limit, dtype=float)
    return (lambda v: v) if limit is None else (lambda v: np.clip(v, -limit, limit))


def plant_iosystem(plant, W3, saturation=None, name: str = "plant"):
    """``dx = f(x) + B sat(u + W3 d_i)``, outputs ``y = C x`` and the states.

    Parameters
    ----------
    plant : NonlinearPlant
    W3 : array_like
        The diagonal of the static W3 (one gain per input).
    saturation : array_like, optional
        The symmetric limit of each plant input (none: unsaturated).
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``u`` and ``d_i``, outputs ``y`` and the states.

    Examples
    --------
    >>> import inclpv
    >>> plant = inclpv.NonlinearPlant.from_spec(inclpv.load_system("duffing"))
    >>> P = plant_iosystem(plant, W3=1.0, saturation=[1.0])
    >>> P.input_labels, P.output_labels
    (['u', 'd_i'], ['y', 'q', 'v'])
    >>> P.dynamics(0.0, [0.0, 0.0], [2.0, 0.0]).tolist()  # u = 2 saturates at 1
    [0.0, 1.0]
    """
    import control as ct

    n_u, n_y = plant.n_inputs, plant.n_outputs
    W3 = np.asarray(W3, dtype=float).reshape(n_u)
    saturate = _saturation(saturation)
    states = list(plant.spec.states)
    return ct.nlsys(
        lambda t, x, w, params: plant.f(x, saturate(w[:n_u] + W3 * w[n_u:])),
        lambda t, x, w, params: np.concatenate([plant.output(x), x]),
        inputs=columns("u", n_u) + columns("d_i", n_u),
        outputs=columns("y", n_y) + states,
        states=states,
        name=name,
    )


def controller_iosystem(controller, plant, W3, saturation=None, name: str = "K"):
    """A realized controller (``StandardController`` or ``IncrementalController`` with its
    steady-state generator and observer) as a python-control system: inputs ``r``, ``y``
    and the plant states, output ``u``, states the controller's blocks (M, K, observer,
    generator). ``saturation`` is the plant input's limit, which the observer's model
    contains. An ideal observer (it needs the true d_i) has no such form.

    Parameters
    ----------
    controller : StandardController or IncrementalController
        A realized controller (``loop.controller`` of :func:`~inclpv.loop.simulation.build_closed_loop`).
    plant : NonlinearPlant
        The plant it controls.
    W3 : array_like
        The diagonal of the static W3 (one gain per input).
    saturation : array_like, optional
        The plant input's limit (in the observer's model).
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        With ``.controller_initial(r0, x0)``: its state at t = 0 for reference r0 and plant
        state x0.

    Examples
    --------
    Connected by signal name with the plant, as python-control users do:

    >>> import control as ct, numpy as np, inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> plant = inclpv.NonlinearPlant.from_spec(spec)
    >>> model = inclpv.derive_embedding(plant, "incremental")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> L = inclpv.design_observer(model, spec.static_W3(), spec.observer_decay_rate).L
    >>> loop = inclpv.build_closed_loop(spec, "incremental", lpv, spec.scenarios["disturbed"], L)
    >>> P, K = plant_iosystem(plant, loop.W3), controller_iosystem(loop.controller, plant, loop.W3)
    >>> closed = ct.interconnect([P, K], inplist=["r", "d_i"], outlist=["y"])
    >>> t = np.linspace(0, 10, 201)
    >>> x0 = np.concatenate([np.zeros(2), K.controller_initial([0.0], np.zeros(2))])
    >>> response = ct.input_output_response(closed, t, [0.5 * (t > 1), np.ones_like(t)], x0,
    ...                                     solve_ivp_method="LSODA")
    >>> round(float(np.ravel(response.outputs)[-1]), 3)
    0.5
    """
    import control as ct

    if getattr(controller, "observer", None) is not None and controller.observer.ideal:
        raise ConfigError("an ideal observer uses the true d_i, which is no input of the controller")
    n_u, n_y = plant.n_inputs, plant.n_outputs
    W3 = np.asarray(W3, dtype=float).reshape(n_u)
    saturate = _saturation(saturation)
    sizes = controller.blocks(plant)
    from .simulation import BLOCK_ORDER  # the closed loop's order of the state blocks

    order = [b for b in BLOCK_ORDER if sizes.get(b, 0)]
    bounds = np.cumsum([0] + [sizes[b] for b in order])
    zero_d = np.zeros(n_u)

    def split(xc):
        blocks = {b: np.zeros(0) for b in sizes}
        blocks |= {b: xc[bounds[i] : bounds[i + 1]] for i, b in enumerate(order)}
        return blocks

    def evaluate(xc, w):
        r, y, x = w[:n_y], w[n_y : 2 * n_y], w[2 * n_y :]
        return controller.evaluate(plant, W3, saturate, x, y, r, zero_d, split(xc))

    def update(t, xc, w, params):
        _, derivatives, _ = evaluate(xc, w)
        return np.concatenate([derivatives[b] for b in order]) if order else np.zeros(0)

    def output(t, xc, w, params):
        return evaluate(xc, w)[0]

    labels = [f"{b}{k}" for b in order for k in range(sizes[b])]
    system = ct.nlsys(
        update,
        output,
        inputs=columns("r", n_y) + columns("y", n_y) + list(plant.spec.states),
        outputs=columns("u", n_u),
        states=labels,
        name=name,
    )

    def initial(r0, x0):
        xc = np.zeros(int(bounds[-1]))
        for b, value in controller.initial(np.asarray(r0, float), np.asarray(x0, float)).items():
            if b in order:
                xc[bounds[order.index(b)] : bounds[order.index(b) + 1]] = value
        return xc

    system.controller_initial = initial
    return system
