"""Differential and standard embeddings: identities, ranges, refusals, and rho."""

import numpy as np
import pytest
import sympy as sp

from inclpv.errors import ConfigError
from inclpv.model.embedding import PathScheduling, derive_embedding
from inclpv.model.nonlinear_plant import NonlinearPlant
from inclpv.workflow.config import KINDS

from .conftest import SYSTEM_NAMES

C_SCORLETTI = 49 / 18


def phi(x):
    """Scorletti's nonlinearity, written independently of the config."""
    return np.where(
        np.abs(x) < 5 / 3,
        0.9 * x**3 - 2 * np.abs(x) * x + 1.2 * x,
        np.where(x > 0, 2 * x - C_SCORLETTI, 2 * x + C_SCORLETTI),
    )


def random_states(spec, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = (np.array([spec.state_region[s][i] for s in spec.states]) for i in (0, 1))
    return lo + (hi - lo) * rng.random((n, len(lo)))


def finite_difference_jacobian(plant, X, h=1e-6):
    n = plant.n_states
    J = np.empty((len(X), n, n))
    for k in range(n):
        step = np.zeros(n)
        step[k] = h
        J[:, :, k] = (plant.f(X + step) - plant.f(X - step)) / (2 * h)
    return J


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_differential_embedding_reproduces_the_jacobian(name, specs, plants, models):
    """A(psi(x)) equals a finite-difference Jacobian of f at random states (eq. genplantincr)."""
    model, plant = models[name, "incremental"], plants[name]
    X = random_states(specs[name], 400, seed=1)
    if name == "scorletti":  # phi' jumps at |x1| = 5/3; the Jacobian is not defined there
        X = X[np.abs(np.abs(X[:, 0]) - 5 / 3) > 1e-3]
    A = model.state_matrix(model.scheduling(X))
    J = finite_difference_jacobian(plant, X)
    np.testing.assert_allclose(A, J, rtol=1e-6, atol=1e-5 * np.abs(J).max())


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_standard_embedding_reproduces_the_dynamics(name, specs, plants, models):
    """A_s(psi_s(x)) x equals f(x), also at states with zeros (sinc(0), phi(x1)/x1 at 0)."""
    model, plant = models[name, "standard"], plants[name]
    X = random_states(specs[name], 400, seed=2)
    zeros = np.array([[0.0, 0.0], [0.0, 1.3], [0.0, -7.0]])
    X = np.vstack([X, zeros])
    Ax = np.einsum("nij,nj->ni", model.state_matrix(model.scheduling(X)), X)
    np.testing.assert_allclose(Ax, plant.f(X), rtol=1e-12, atol=1e-10)


def test_standard_scheduling_at_zero(models):
    """sinc(0) = 1 and phi(x1)/x1 -> 1.2 as x1 -> 0: finite, and the right limits."""
    disk, scorletti = models["disk", "standard"], models["scorletti", "standard"]
    assert disk.scheduling(np.array([0.0, 3.0]))[0] == 1.0
    assert disk.scheduling(np.array([1e-9, 0.0]))[0] == pytest.approx(1.0, abs=1e-15)
    assert scorletti.scheduling(np.array([0.0, 0.0]))[0] == pytest.approx(1.2)
    assert scorletti.scheduling(np.array([1e-7, 0.0]))[0] == pytest.approx(float(phi(1e-7) / 1e-7), rel=1e-9)


def test_coefficients_are_the_papers(models, specs):
    """The fitted matrices equal the paper's eqs. (duffLPV), (duffincr), (discincrLPV), (scordifsys)."""
    duffing_inc, duffing_std = models["duffing", "incremental"], models["duffing", "standard"]
    np.testing.assert_allclose(duffing_inc.A0, [[0, 1], [-0.5, -0.2]], atol=1e-12)
    np.testing.assert_allclose(duffing_inc.A[0], [[0, 0], [-15.0, 0]], atol=1e-12)  # -3 k2 / m
    np.testing.assert_allclose(duffing_std.A[0], [[0, 0], [-5.0, 0]], atol=1e-12)  # -k2 / m
    p = specs["disk"].parameters
    mgl_j = p["M"] * p["g"] * p["l"] / p["J"]
    for kind in KINDS:
        np.testing.assert_allclose(models["disk", kind].A[0], [[0, 0], [mgl_j, 0]], rtol=1e-12)
        np.testing.assert_allclose(models["disk", kind].A0, [[0, 1], [0, -1 / p["tau"]]], atol=1e-12)
        np.testing.assert_allclose(models["scorletti", kind].A[0], [[-100, 0], [0, 0]], atol=1e-10)
        np.testing.assert_allclose(models["scorletti", kind].A0, [[0, -70], [70, -14]], atol=1e-10)


@pytest.mark.parametrize(
    "key, lo, hi, covered",
    [
        (("duffing", "incremental"), 0.0, 2.0, True),
        (("duffing", "standard"), 0.0, 2.0, True),
        (("disk", "incremental"), -1.0, 1.0, True),
        (("disk", "standard"), -0.21723362821, 1.0, True),  # min of sinc at tan(x) = x
        (("scorletti", "incremental"), 1.2 - 4**2 / (4 * 2.7), 2.7 * 25 / 9 - 20 / 3 + 1.2, False),
        (("scorletti", "standard"), 4 / 45, 2 - C_SCORLETTI / 4, True),
    ],
)
def test_attained_scheduling_ranges(models, key, lo, hi, covered):
    model = models[key]
    assert model.attained_min[0] == pytest.approx(lo, abs=1e-6)
    assert model.attained_max[0] == pytest.approx(hi, abs=1e-6)
    assert model.range_covered is covered


def test_embeddings_are_proven_symbolically(models):
    assert all(model.verification["symbolic"] for model in models.values())
    assert max(model.verification["max_residual"] for model in models.values()) < 1e-13


def _variant(spec, kind, scheduling, ranges, **changes):
    from dataclasses import replace

    emb = replace(spec.embeddings[kind], scheduling=scheduling, range=ranges)
    return replace(spec, embeddings={**spec.embeddings, kind: emb}, **changes)


def test_non_affine_scheduling_is_refused_naming_the_entry(specs, settings):
    spec = specs["duffing"]
    q = spec.state_symbols[0]
    bad = _variant(spec, "incremental", {"p": q}, {"p": (-2.0, 2.0)})
    with pytest.raises(ConfigError, match=r"d f_v/d q = -15\.0\*q\*\*2 - 0\.5 is not A\(p\) affine"):
        derive_embedding(NonlinearPlant.from_spec(bad), "incremental", settings.embedding)
    bad = _variant(spec, "standard", {"p": sp.sin(q)}, {"p": (-1.0, 1.0)})
    with pytest.raises(ConfigError, match=r"f_v = .* is not A_s\(p\) x affine"):
        derive_embedding(NonlinearPlant.from_spec(bad), "standard", settings.embedding)


def test_dependent_scheduling_variables_are_refused(specs, settings):
    spec = specs["duffing"]
    q = spec.state_symbols[0]
    bad = _variant(spec, "incremental", {"p1": q**2, "p2": 2 * q**2 + 1}, {"p1": (0, 2), "p2": (1, 5)})
    with pytest.raises(ConfigError, match="affinely dependent"):
        derive_embedding(NonlinearPlant.from_spec(bad), "incremental", settings.embedding)


def test_range_excess_is_refused_unless_allowed(specs, settings):
    spec = specs["duffing"]
    q = spec.state_symbols[0]
    narrow = _variant(spec, "incremental", {"p": q**2}, {"p": (0.0, 1.5)})
    with pytest.raises(ConfigError, match=r"p attains \[0, 2\], P = \[0, 1\.5\]"):
        derive_embedding(NonlinearPlant.from_spec(narrow), "incremental", settings.embedding)
    allowed = _variant(spec, "incremental", {"p": q**2}, {"p": (0.0, 1.5)}, allow_range_excess=True)
    with pytest.warns(UserWarning, match="allowed by allow_range_excess"):
        model = derive_embedding(NonlinearPlant.from_spec(allowed), "incremental", settings.embedding)
    assert not model.range_covered


def test_two_scheduling_variables(specs, settings):
    """A box P with two scheduling variables has four vertices and still embeds exactly."""
    spec = specs["duffing"]
    q, v = spec.state_symbols
    from dataclasses import replace

    dyn = (v, -0.5 * q - 5 * q**3 - 0.2 * v - v**3 + spec.input_symbols[0])
    two = _variant(replace(spec, dynamics=dyn), "incremental", {"p": q**2, "s": v**2}, {"p": (0, 2), "s": (0, 100)})
    model = derive_embedding(NonlinearPlant.from_spec(two), "incremental", settings.embedding)
    assert model.vertices().shape == (4, 2)
    np.testing.assert_allclose(model.A[1], [[0, 0], [0, -3.0]], atol=1e-12)


# --------------------------------------------------------------------------- rho


def closed_forms(name, x, xs):
    """docs/explanation/realization.md, written out independently."""
    if name == "duffing":
        q, qs = x[..., 0], xs[..., 0]
        return (q**2 + q * qs + qs**2) / 3
    if name == "disk":
        t, ts = x[..., 0], xs[..., 0]
        return np.cos((t + ts) / 2) * np.sinc((t - ts) / (2 * np.pi))  # = (sin t - sin ts)/(t - ts)
    a, b = x[..., 0], xs[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        return (phi(a) - phi(b)) / (a - b)


@pytest.fixture(scope="module")
def rhos(specs, settings):
    return {
        name: PathScheduling(
            specs[name].state_symbols,
            specs[name].embeddings["incremental"].scheduling.values(),
            settings.embedding.quadrature_nodes,
        )
        for name in SYSTEM_NAMES
    }


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_rho_matches_the_closed_forms(name, specs, rhos):
    X, Xs = random_states(specs[name], 500, 3), random_states(specs[name], 500, 4)
    np.testing.assert_allclose(rhos[name](X, Xs)[:, 0], closed_forms(name, X, Xs), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["duffing", "disk"])
def test_rho_closed_form_equals_quadrature_for_smooth_psi(name, specs, rhos):
    X, Xs = random_states(specs[name], 500, 5), random_states(specs[name], 500, 6)
    np.testing.assert_allclose(rhos[name](X, Xs), rhos[name].quadrature(X, Xs), rtol=1e-12, atol=1e-12)


def test_rho_of_scorletti_equals_adaptive_quadrature(specs, rhos):
    """psi has kinks along the path: compare with scipy's adaptive quadrature instead."""
    X, Xs = random_states(specs["scorletti"], 30, 7), random_states(specs["scorletti"], 30, 8)
    np.testing.assert_allclose(rhos["scorletti"](X, Xs), rhos["scorletti"].adaptive(X, Xs), atol=1e-8)


@pytest.mark.parametrize("name", SYSTEM_NAMES)
@pytest.mark.parametrize("gap", [0.0, 1e-14, 1e-9, 1e-5, 1e-3])
def test_rho_at_and_near_the_steady_state(name, gap, specs, models, rhos):
    """rho(x, x*) -> psi(x) as x -> x*, with no cancellation at or near x = x*."""
    X = random_states(specs[name], 200, 9)
    if name == "scorletti":
        X = X[np.abs(np.abs(X[:, 0]) - 5 / 3) > 1e-2]
    Xs = X.copy()
    Xs[:, 0] += gap
    rho = rhos[name](X, Xs)[:, 0]
    assert np.isfinite(rho).all()
    mid = models[name, "incremental"].scheduling((X + Xs) / 2)[:, 0]
    np.testing.assert_allclose(rho, mid, rtol=0, atol=max(1e-13, 50 * gap**2))
    if gap == 0.0:
        np.testing.assert_allclose(rho, models[name, "incremental"].scheduling(X)[:, 0], atol=1e-14)


def test_paper_duffing_rho_is_three_times_the_path_integral(rhos):
    """The paper prints q^2 + q q* + q*^2 (the secant slope of q^3), 3x the path integral."""
    q, qs = np.array([[0.7, 0.0]]), np.array([[0.2, 0.0]])
    paper = 0.7**2 + 0.7 * 0.2 + 0.2**2
    assert rhos["duffing"](q, qs)[0, 0] == pytest.approx(paper / 3, rel=1e-14)
    assert rhos["duffing"].methods == ["polynomial"]
    assert rhos["disk"].methods == ["divided_difference"]
    assert rhos["scorletti"].methods == ["divided_difference"]


def test_one_point_quadrature_is_the_array_quadrature():
    """rho's quadrature of one pair (an integrator's right-hand side: the math-module psi,
    node by node) equals the array path, also across a kink of psi and for two variables."""
    q, v = sp.symbols("q v", real=True)
    rho = PathScheduling([q, v], [sp.Abs(q) * sp.cos(v), sp.Piecewise((q**2, q < 0.5), (v, True))])
    rng = np.random.default_rng(3)
    x, x_star = rng.uniform(-2, 2, (30, 2)), rng.uniform(-2, 2, (30, 2))
    x_star[:10] = x[:10] + 1e-5  # the small-step case that the divided difference hands to quadrature
    one = np.array([rho.quadrature(a, b) for a, b in zip(x, x_star)])
    assert np.allclose(one, rho.quadrature(x, x_star), rtol=1e-14, atol=1e-14)


def test_the_antiderivative_of_rho_is_searched_in_full_where_the_fast_methods_fail(monkeypatch):
    """rho's divided difference integrates psi without sympy's heurisch first (sinc: Si in
    0.13 s instead of 1.2-1.9 s), and with the full search where that leaves the integral
    unevaluated; on the disk's sinc both give Si."""
    from inclpv.model import embedding

    theta = sp.Symbol("theta", real=True)
    assert embedding._antiderivative(sp.sinc(theta), theta) == sp.Si(theta)
    calls = []
    real = sp.integrate

    def without_fast_methods(expr, symbol, **options):
        calls.append(options)
        return sp.Integral(expr, symbol) if options.get("heurisch") is False else real(expr, symbol, **options)

    monkeypatch.setattr(embedding.sp, "integrate", without_fast_methods)
    assert embedding._antiderivative(sp.cos(theta), theta) == sp.sin(theta)
    assert calls == [{"heurisch": False}, {}]


def test_a_psi_without_an_antiderivative_sympy_finds_gets_quadrature():
    """tanh(2v)^2 (the Jacobian of a tanh friction): sympy leaves its integral unevaluated,
    which has no numerical form; rho falls back to Gauss-Legendre quadrature and equals the
    adaptive reference."""
    q, v = sp.symbols("q v", real=True)
    rho = PathScheduling([q, v], [sp.tanh(2 * v) ** 2, q**2])
    assert rho.methods == ["quadrature", "polynomial"]
    x, x_star = np.array([[0.3, 1.0], [-0.8, 0.1]]), np.array([[0.0, -0.5], [0.2, 0.1]])
    np.testing.assert_allclose(rho(x, x_star), rho.adaptive(x, x_star), rtol=1e-12, atol=1e-14)
