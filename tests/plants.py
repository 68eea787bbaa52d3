"""Plants written for the tests, beyond the paper's three: shared by the test modules."""

import itertools

import control as ct
import numpy as np

from inclpv.design.generalized_plant import GeneralizedPlant

s = ct.tf("s")
W1 = ct.append(*[ct.ss(0.5 * (s + 20) / (s + 1))] * 2)  # on each position error
W2 = ct.append(*[ct.ss(0.2 * (s + 5) / (s + 100))] * 2)  # on each force


def two_carts(k: float, c: float) -> ct.StateSpace:
    """Two unit carts tied to the wall by unit springs, joined by a spring k and a damper c
    (both scheduled), each pushed by its own force; both positions measured."""
    A = np.array([[0, 1, 0, 0], [-k - 1, -c - 0.1, k, c], [0, 0, 0, 1], [k, c, -k - 1, -c - 0.1]])
    B = np.array([[0, 0], [1, 0], [0, 0], [0, 1.0]])
    return ct.ss(A, B, np.array([[1.0, 0, 0, 0], [0, 0, 1, 0]]), np.zeros((2, 2)))


#: The box of the two carts' scheduling variables.
BOX = {"k": (0.5, 4.0), "c": (0.0, 0.5)}


def two_carts_plant() -> GeneralizedPlant:
    """The two carts' generalized plant (mixed sensitivity: W1 on the errors, W2 on the forces)
    at the 4 vertices of BOX: 2 inputs, 2 measurements, 2 scheduling variables."""
    systems = [ct.ss(ct.augw(two_carts(k, c), w1=W1, w2=W2)) for k, c in itertools.product(*BOX.values())]
    return GeneralizedPlant.from_vertex_systems(systems, n_u=2, n_y=2, box=BOX, system="two_carts")
