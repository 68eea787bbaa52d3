"""The generalized plant (docs/explanation/generalized-plant.md): its transfer functions are the weighted
interconnection of Fig. 4, only A depends on p, and the weights are balanced."""

import warnings

import control as ct
import numpy as np
import pytest

from inclpv.design.generalized_plant import controllable_canonical_form, realize_weight
from inclpv.workflow.config import KINDS

from .conftest import SYSTEM_NAMES

FREQUENCIES = np.array([1e-2, 0.3, 2.0, 17.0, 400.0, 1e4])


def tf_value(numden, s):
    num, den = numden
    return np.polyval(num, s) / np.polyval(den, s)


@pytest.mark.parametrize("name", SYSTEM_NAMES)
@pytest.mark.parametrize("kind", KINDS)
def test_frozen_transfer_functions_are_the_weighted_loop(name, kind, specs, models, generalized):
    spec, model, plant = specs[name], models[name, kind], generalized[name, kind]
    W1, W2, W3, M = (spec.weights[w][0] for w in ("W1", "W2", "W3", "M"))  # one channel each
    for p in (model.range_min, (model.range_min + model.range_max) / 2, model.range_max):
        G = ct.ss(model.state_matrix(p), model.B, model.C, 0)
        for s in 1j * FREQUENCIES:
            H = plant.at(p)(s)  # rows z1, z2, ytilde; columns r, d_i, u
            g = G(s)
            m, w1, w2, w3 = (tf_value(f, s) for f in (M, W1, W2, W3))
            expected = np.array(
                [
                    [w1 * m, -w1 * m * g * w3, -w1 * m * g],
                    [0, 0, w2],
                    [m, -m * g * w3, -m * g],
                ]
            )
            np.testing.assert_allclose(H, expected, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("key", [(n, k) for n in SYSTEM_NAMES for k in KINDS])
def test_only_A_depends_on_p(key, models, generalized):
    plant = generalized[key]
    vertex_systems = plant.vertex_systems()
    assert len(vertex_systems) == len(plant.vertices) == 2
    for sys, A in zip(vertex_systems, plant.A):
        assert isinstance(sys, ct.StateSpace)
        np.testing.assert_array_equal(sys.A, A)
        np.testing.assert_array_equal(sys.B, vertex_systems[0].B)
        np.testing.assert_array_equal(sys.C, vertex_systems[0].C)
    np.testing.assert_allclose(plant.A, plant.state_matrix(plant.vertices), atol=1e-12)
    # the plant block of A(p) is the LPV model's, the rest is LTI
    n = len(models[key].state_names)
    np.testing.assert_allclose(plant.Ap[0][:n, :n], models[key].A[0])
    assert np.count_nonzero(plant.Ap[0][n:, :]) == 0 and np.count_nonzero(plant.Ap[0][:, n:]) == 0
    np.testing.assert_array_equal(plant.Dyw, [[1.0, 0.0]])
    np.testing.assert_array_equal(plant.Dyu, [[0.0]])
    assert plant.vertex_systems()[0].input_labels == ["r", "d_i", "u"]
    assert plant.vertex_systems()[0].output_labels == ["z1", "z2", "ytilde"]


@pytest.mark.parametrize(
    "tf", [([10.0, 500.0], [1.0, 5e4]), ([1.0, 2 * np.pi], [1.0, 0.0]), ([50.0], [1.0, 2 * np.pi])]
)
def test_weights_are_realized_balanced(tf):
    sys = realize_weight(*tf, "W", "in", "out")
    assert abs(sys.B[0, 0]) == pytest.approx(abs(sys.C[0, 0]), rel=1e-12)
    s = 3.7j
    assert sys(s) == pytest.approx(tf_value(tf, s), rel=1e-12)


def _weights_of_every_config():
    from inclpv.workflow.config import load_systems

    from .conftest import ROOT

    for folder in ("systems", "examples"):
        for spec in load_systems(ROOT / "config" / folder).values():
            for channels in spec.weights.values():
                yield from channels


def _assert_is_tf2ss(num, den):
    from scipy.signal import tf2ss

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns of a trimmed leading coefficient
        expected = tf2ss(num, den)
    for ours, theirs in zip(controllable_canonical_form(num, den), expected, strict=True):
        np.testing.assert_array_equal(ours, np.atleast_2d(theirs))


RANDOM_TFS = [
    (np.random.default_rng(seed).normal(size=m), np.random.default_rng(seed + 99).normal(size=k))
    for seed, (m, k) in enumerate([(1, 2), (2, 2), (1, 3), (3, 3), (2, 4), (4, 5), (5, 5)])
]


@pytest.mark.parametrize(
    "tf",
    [
        *RANDOM_TFS,
        ([0.0, 0.0, 2.0, 1.0], [3.0, 1.0, 4.0]),
        ([1e-15, 1.0], [1.0, 2.0]),
        ([0.0, 5.0], [0.0, 2.0]),
        ([4.0], [2.0]),
    ],
)
def test_the_canonical_form_is_scipys_tf2ss_bit_for_bit(tf):
    """Our replica of scipy.signal.tf2ss gives its matrices exactly: random proper transfer
    functions, leading zeros, a leading coefficient below scipy's 1e-14 trimming, a static gain."""
    _assert_is_tf2ss(*tf)


def test_every_configured_weight_is_realized_as_tf2ss_would():
    weights = list(_weights_of_every_config())
    assert len(weights) >= 20  # the paper's systems and the examples, every channel
    for num, den in weights:
        _assert_is_tf2ss(num, den)


def test_an_improper_transfer_function_is_refused():
    with pytest.raises(ValueError, match="improper"):
        controllable_canonical_form([1.0, 2.0, 3.0], [1.0, 1.0])


def test_duffing_plant_block_is_eq_duffincr(generalized):
    plant = generalized["duffing", "incremental"]
    for p in (0.0, 0.8, 2.0):
        np.testing.assert_allclose(plant.state_matrix([p])[:2, :2], [[0, 1], [-0.5 - 15 * p, -0.2]], atol=1e-12)
