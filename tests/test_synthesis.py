"""Polytopic synthesis, its independent certificates, and the disturbance observer:
the properties the controllers must have, checked by numbers the tests compute."""

import warnings
from dataclasses import replace

import control as ct
import cvxpy as cp
import numpy as np
import pytest

from inclpv.design.analysis import (
    bounded_real_lmi,
    closed_loop_matrices,
    frozen_gains,
    frozen_lti_lower_bound,
    parameter_grid,
)
from inclpv.design.observer import certified_decay_rate, design_observer
from inclpv.design.synthesis import closed_loop_lyapunov, reduced_lmis, synthesize, synthesize_at
from inclpv.errors import SolverError
from inclpv.workflow.config import KINDS

from .conftest import SYSTEM_NAMES

KEYS = [(n, k) for n in SYSTEM_NAMES for k in KINDS]


@pytest.fixture(scope="module")
def lower_bounds(generalized, settings):
    return {
        key: frozen_lti_lower_bound(
            generalized[key],
            parameter_grid(
                generalized[key].vertices.min(0), generalized[key].vertices.max(0), settings.analysis.lti_grid
            ),
        )
        for key in KEYS
    }


@pytest.mark.parametrize("key", KEYS)
def test_reconstructed_controller_satisfies_the_closed_loop_lmi(key, generalized, syntheses):
    """The change of variables undone: with X_cl = Pi2 Pi1^-1 the closed loop of the
    reconstructed controller satisfies the bounded-real LMI at gamma at every vertex."""
    plant, result = generalized[key], syntheses[key]
    n = plant.n_states
    U, s, Vt = np.linalg.svd(np.eye(n) - result.X @ result.Y)
    N, M = U * np.sqrt(s), Vt.T * np.sqrt(s)
    Xcl = closed_loop_lyapunov(result.X, result.Y, M, N)
    assert np.linalg.eigvalsh(Xcl)[0] > 0
    for vertex in plant.vertices:
        A, B, C, D = closed_loop_matrices(plant, result.controller, vertex)
        assert np.linalg.eigvals(A).real.max() < 0
        lmi = bounded_real_lmi(A, B, C, D, Xcl, result.gamma)
        assert np.linalg.eigvalsh(lmi).max() / np.abs(lmi).max() < 1e-12


@pytest.mark.parametrize("key", KEYS)
def test_gamma_is_bracketed_by_the_lower_bound_and_the_certificates(
    key, generalized, syntheses, lower_bounds, settings, certificates
):
    plant, result = generalized[key], syntheses[key]
    lower = lower_bounds[key].gamma_lti_lower
    assert lower < result.gamma_opt < result.gamma
    assert result.gamma == pytest.approx(result.gamma_opt * (1 + settings.synthesis.backoff))
    certificate = certificates[key]
    assert certificate.max_relative_eigenvalue <= settings.analysis.certificate_tolerance
    assert certificate.gamma_certified <= 1.05 * result.gamma
    assert certificate.gamma_certified >= lower  # no controller beats the frozen LTI optimum
    frozen = frozen_gains(plant, result.controller, parameter_grid(plant.vertices.min(0), plant.vertices.max(0), 41))
    assert frozen.all_stable
    assert frozen.gamma_frozen_max <= result.gamma
    assert frozen.gamma_frozen_max <= certificate.gamma_certified * (1 + 1e-6)


def test_analysis_certificate_is_a_real_certificate(generalized, syntheses, certificates):
    """P = Q^-1 of the analysis certificate satisfies the primal bounded-real LMI at every
    vertex, checked by eigenvalues here, so gamma_certified is a proven bound on P."""
    for key in (("duffing", "incremental"), ("disk", "standard")):
        plant, result = generalized[key], syntheses[key]
        certificate = certificates[key]
        P = np.linalg.inv(certificate.Q)
        assert np.linalg.eigvalsh((P + P.T) / 2).min() > 0
        for vertex in plant.vertices:
            A, B, C, D = closed_loop_matrices(plant, result.controller, vertex)
            lmi = bounded_real_lmi(A, B, C, D, (P + P.T) / 2, certificate.gamma_certified * 1.001)
            assert np.linalg.eigvalsh(lmi).max() < 0


@pytest.mark.parametrize("key", KEYS)
def test_the_certificate_re_solves_until_gamma_has_converged(key, certificates, settings):
    """The analysis re-solves stop at the first passing point that improves on the best by
    less than the tolerance: the last solve confirms the returned gamma, and no more solves
    than that were spent (the cap of six is not reached on the paper's systems)."""
    certificate, tolerance = certificates[key], settings.analysis.certificate_tolerance
    history = certificate.gamma_history
    assert 2 <= len(history) < 6
    assert certificate.gamma_certified * (1 - tolerance) <= history[-1]  # the stopping solve did not improve


@pytest.mark.parametrize("key", KEYS)
def test_gamma_opt_takes_few_solves_and_is_the_converged_optimum(key, generalized, syntheses, settings, monkeypatch):
    """The γ minimisation stops where refinement_reason finds no reason to re-solve: two or
    three solves on the paper's systems, each recorded with why it ran, and its γ_opt is the
    one that re-solving until γ moves by less than 1e-9 reaches (to 1e-5, the regression
    values' tolerance)."""
    from inclpv.design import synthesis

    minimisation = [s for s in syntheses[key].info["solves"] if "reason" in s]
    assert 2 <= len(minimisation) <= 3
    assert minimisation[0]["reason"] == synthesis.FIRST_SOLVE
    assert minimisation[1]["reason"] in (synthesis.REPOSE, synthesis.REFINE_UNCHECKED)
    monkeypatch.setattr(synthesis, "NEAR_POINT", 0.0)  # an optimal point stops only once converged
    tight = replace(settings.synthesis, improvement_tolerance=1e-9, patience=4, max_refinements=12)
    (converged, _, _), history, _ = synthesis._min_gamma(generalized[key], tight, "converged")
    assert len(history) > len(minimisation)
    assert syntheses[key].gamma_opt == pytest.approx(converged, rel=1e-5)


@pytest.mark.parametrize("key", [("duffing", "incremental"), ("disk", "standard")])
def test_a_certificate_from_the_synthesis_lyapunov_matrix_is_one_solve_and_its_own(
    key, generalized, syntheses, certificates
):
    """The synthesis' closed-loop Lyapunov matrix satisfies the bounded-real LMI at γ at
    every vertex; started from it, the certificate takes one solve and gives the γ the
    certificate from its own starts gives. Only its coordinates are used: the same start
    for another controller gives that controller's certificate, not the synthesis'."""
    from inclpv.design.analysis import certify_polytopic

    plant, result = generalized[key], syntheses[key]
    P = result.closed_loop_lyapunov
    for vertex in plant.vertices:
        lmi = bounded_real_lmi(*closed_loop_matrices(plant, result.controller, vertex), P, result.gamma)
        assert np.linalg.eigvalsh(lmi)[-1] <= 1e-7 * np.abs(lmi).max()
    seeded = certify_polytopic(plant, result.controller, lyapunov=P)
    assert (seeded.start, len(seeded.gamma_history)) == ("given_lyapunov", 1)
    assert seeded.gamma_certified == pytest.approx(certificates[key].gamma_certified, rel=1e-6)
    detuned = replace(result.controller, Dk0=0.9 * result.controller.Dk0, Ck0=0.9 * result.controller.Ck0)
    own = certify_polytopic(plant, detuned).gamma_certified
    assert certify_polytopic(plant, detuned, lyapunov=P).gamma_certified == pytest.approx(own, rel=1e-6)
    assert abs(own / seeded.gamma_certified - 1) > 1e-3


def test_single_point_P_agrees_with_hinfsyn(generalized, settings):
    """LPV synthesis on a one-point P is LTI H-infinity synthesis: within 1 % of Riccati."""
    for key, p in (
        (("duffing", "incremental"), 0.0),
        (("disk", "incremental"), 1.0),
        (("scorletti", "incremental"), 0.5),
    ):
        plant = generalized[key]
        point = replace(plant, vertices=np.array([[p]]), A=plant.state_matrix(np.array([[p]])))
        riccati = ct.hinfsyn(point.at([p]), 1, 1)[2]
        lmi = synthesize(point, settings.synthesis).gamma_opt
        assert riccati <= lmi * (1 + 1e-6)
        assert lmi == pytest.approx(riccati, rel=1e-2)


def test_controller_is_affine_and_exported(syntheses):
    result = syntheses["disk", "incremental"]
    controller = result.controller
    mid = controller.vertices.mean(axis=0)
    for got, ends in zip(controller.matrices(mid), (controller.Ak, controller.Bk, controller.Ck, controller.Dk)):
        np.testing.assert_allclose(got, ends.mean(axis=0), rtol=1e-12, atol=1e-9)
    systems = controller.vertex_systems()
    assert len(systems) == 2 and isinstance(systems[0], ct.StateSpace)
    assert systems[0].input_labels == ["ytilde"] and systems[0].output_labels == ["u"]


def test_gamma_targets_of_the_paper(syntheses, specs):
    """The paper's gammas (the systems' targets) within 5 % for Duffing and Scorletti; for the disk
    at most 5 % above the paper (an accurate solve may land below a less converged one)."""
    for name, kind in KEYS:
        result = syntheses[name, kind]
        target = specs[name].targets.get(kind)
        if target is None:
            continue
        if name == "disk":
            assert result.gamma_opt <= 1.05 * target
        else:
            assert result.gamma_opt == pytest.approx(target, rel=0.05)


def test_unstabilizable_plant_is_infeasible(generalized, settings):
    plant = generalized["duffing", "incremental"]
    unstable = replace(plant, Bu=np.zeros_like(plant.Bu))  # u reaches nothing but z2
    with pytest.raises(
        SolverError,
        match=r"duffing \(incremental\): infeasible: the generalized plant is not "
        r"stabilizable from u at p = \[0.0\]",
    ):
        synthesize(unstable, settings.synthesis)


def test_impossible_gamma_ceiling_is_infeasible(generalized, lower_bounds, settings):
    plant = generalized["duffing", "standard"]
    too_small = 0.5 * lower_bounds["duffing", "standard"].gamma_lti_lower
    with pytest.raises(SolverError, match="infeasible|no affine controller"):
        synthesize_at(plant, too_small, settings.synthesis)


def test_an_infeasible_solve_is_an_infeasibility_not_a_solution(settings):
    """The solver's own infeasibility certificate is read as such (InfeasibleError), and
    a solved point always carries its status."""
    from inclpv.design.synthesis import _solve
    from inclpv.errors import InfeasibleError

    X = cp.Variable((2, 2), symmetric=True)
    infeasible = cp.Problem(cp.Minimize(cp.trace(X)), [X >> np.eye(2), X << -np.eye(2)])
    with pytest.raises(InfeasibleError, match="the LMIs are infeasible \\(solver status 'infeasible"):
        _solve(infeasible, settings.synthesis, "a test")
    record = _solve(cp.Problem(cp.Minimize(cp.trace(X)), [X >> np.eye(2)]), settings.synthesis, "a test")
    assert record["status"] == "optimal" and X.value == pytest.approx(np.eye(2), abs=1e-6)


def test_gamma_below_the_lower_bound_is_refused(generalized, settings):
    with pytest.raises(SolverError, match="below the frozen-parameter lower bound"):
        synthesize(generalized["scorletti", "incremental"], settings.synthesis, gamma_lower=5.0)


def test_solver_failure_is_reported(generalized, settings, monkeypatch):
    def fail(self, *args, **kwargs):
        raise cp.error.SolverError("simulated failure")

    monkeypatch.setattr(cp.Problem, "solve", fail)
    with pytest.raises(SolverError, match="solver CLARABEL failed: simulated failure"):
        synthesize(generalized["disk", "standard"], settings.synthesis)


def _fails_without(*options, status=None):
    """A Problem.solve that raises like Clarabel's NumericalError unless one of ``options`` is
    given (then, with ``status``, it ends with that status instead of solving)."""
    solve = cp.Problem.solve

    def flaky(self, *args, **kwargs):
        if not set(options) & set(kwargs):
            raise cp.error.SolverError("Solver 'CLARABEL' failed (simulated NumericalError)")
        if status is not None:
            self._status = status
            return None
        return solve(self, *args, **kwargs)

    return flaky


def _trace_problem():
    X = cp.Variable((2, 2), symmetric=True)
    return cp.Problem(cp.Minimize(cp.trace(X)), [X >> np.eye(2)])


def test_a_solve_that_ends_in_error_is_re_solved_with_the_retry_options(generalized, syntheses, settings, monkeypatch):
    from inclpv.design.solvers import solve_with_retry

    monkeypatch.setattr(cp.Problem, "solve", _fails_without("max_step_fraction"))
    problem = _trace_problem()
    retries = [{"static_regularization_constant": 1e-7}, {"max_step_fraction": 0.98}]
    assert solve_with_retry(problem, "CLARABEL", {}, retries) == 2  # the first retry fails too, the second solves
    assert problem.value == pytest.approx(2.0, abs=1e-6)
    with pytest.raises(cp.error.SolverError, match="simulated"):  # no retries: the solver's own error
        solve_with_retry(problem, "CLARABEL", {}, [])
    with pytest.raises(cp.error.SolverError, match=r"and again with each of \[\{'max_iter': 50\}\]"):
        solve_with_retry(problem, "CLARABEL", {}, [{"max_iter": 50}])
    # every solve of a whole synthesis needed a retry, and each record says so
    monkeypatch.setattr(
        cp.Problem, "solve", _fails_without(*(k for r in settings.synthesis.recovery.solver_retries for k in r))
    )
    result = synthesize(generalized["duffing", "standard"], settings.synthesis)
    assert result.info["solves"] and all(record["retries"] >= 1 for record in result.info["solves"])
    assert result.gamma_opt == pytest.approx(syntheses["duffing", "standard"].gamma_opt, rel=0.01)  # a checked point


def test_a_retry_that_claims_infeasibility_after_a_numerical_error_does_not_count(monkeypatch):
    from inclpv.design.solvers import solve_with_retry

    monkeypatch.setattr(cp.Problem, "solve", _fails_without("static_regularization_constant", status=cp.INFEASIBLE))
    with pytest.raises(cp.error.SolverError, match="simulated NumericalError"):
        solve_with_retry(_trace_problem(), "CLARABEL", {}, [{"static_regularization_constant": 1e-7}])


def test_a_solution_the_callers_check_refuses_is_re_solved_too():
    from inclpv.design.solvers import solve_with_retry

    seen = []

    def accept_second(problem):  # refuses the first solution (an inaccurate point, say)
        seen.append(problem.value)
        return len(seen) > 1

    retries = [{"max_step_fraction": 0.95}, {"max_step_fraction": 0.9}]
    assert solve_with_retry(_trace_problem(), "CLARABEL", {}, retries, accept=accept_second) == 1
    seen.clear()
    # every solution refused: the first refused one is left in place for the caller's own check
    problem = _trace_problem()
    assert solve_with_retry(problem, "CLARABEL", {}, retries, accept=lambda problem: False) == 0
    assert problem.status == cp.OPTIMAL and problem.value == pytest.approx(2.0, abs=1e-6)


def test_an_observer_point_that_misses_the_decay_rate_is_re_solved(models, specs, monkeypatch):
    solve, calls = cp.Problem.solve, []

    def first_point_spoiled(self, *args, **kwargs):  # the first solution's gain F zeroed: no decay
        result = solve(self, *args, **kwargs)
        calls.append(kwargs)
        if len(calls) == 1:
            for variable in self.variables():
                if variable.shape[1:] != variable.shape[:1]:  # F (P is square)
                    variable.value = np.zeros(variable.shape)
        return result

    monkeypatch.setattr(cp.Problem, "solve", first_point_spoiled)
    spec = specs["duffing"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        observer = design_observer(models["duffing", "incremental"], spec.static_W3(), spec.observer_decay_rate)
    assert observer.info["retries"] == 1 and len(calls) == 2
    assert observer.certified_decay_rate >= spec.observer_decay_rate


def test_reduced_lmis_hold_at_the_optimum(generalized, syntheses):
    plant, result = generalized["duffing", "standard"], syntheses["duffing", "standard"]
    # the delivered X, Y satisfy the reduced LMIs at the delivered gamma with margin
    for vertex in plant.vertices:
        lx, ly, coupling = reduced_lmis(plant, result.X, result.Y, result.gamma, vertex)
        assert np.linalg.eigvalsh((lx + lx.T) / 2).max() < 0
        assert np.linalg.eigvalsh((ly + ly.T) / 2).max() < 0
        assert np.linalg.eigvalsh((coupling + coupling.T) / 2).min() > 0


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_observer_decays_at_the_configured_rate(name, specs, models):
    spec = specs[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        observer = design_observer(models[name, "incremental"], spec.static_W3(), spec.observer_decay_rate)
    assert observer.certified_decay_rate >= spec.observer_decay_rate
    assert observer.error_poles().real.max() <= -spec.observer_decay_rate
    # the certificate holds on the whole segment P, not only at the vertices
    lam = np.linspace(0, 1, 11)[:, None, None]
    Ae = (1 - lam) * observer.Ae[0] + lam * observer.Ae[-1]
    assert certified_decay_rate(Ae, observer.Ce, observer.L, observer.P) >= spec.observer_decay_rate
    # and the linear error dynamics, frozen at any vertex, shrink at that rate: e(1) <= c e^-alpha e(0)
    from scipy.linalg import expm

    R = np.linalg.cholesky(observer.P)
    for A in observer.Ae:
        Phi = expm((A - observer.L @ observer.Ce) * 0.05)
        assert np.linalg.norm(R.T @ Phi @ np.linalg.inv(R.T), 2) <= np.exp(-spec.observer_decay_rate * 0.05) + 1e-9


def test_the_warm_started_lti_optimum_is_hinfsyn_s(generalized, settings):
    """The lower bound's SB10AD started near the optimum gives python-control's hinfsyn value
    at every grid point, and a start below the optimum falls back to hinfsyn's own start."""
    from inclpv.design.analysis import lti_optimum, parameter_grid

    plant = generalized["disk", "incremental"]
    grid = parameter_grid(plant.vertices.min(0), plant.vertices.max(0), 5)
    lower = frozen_lti_lower_bound(plant, grid)
    reference = np.array([ct.hinfsyn(plant.at(p), plant.n_y, plant.n_u)[2] for p in grid])
    assert np.allclose(lower.gamma_lti, reference, rtol=1e-6, atol=0)
    below = 0.5 * reference[0]
    assert lti_optimum(plant.at(grid[0]), plant.n_y, plant.n_u, start=below) == pytest.approx(reference[0], rel=1e-6)


def test_a_synthesis_stops_at_its_time_limit_and_says_so(generalized, settings):
    """synthesis.time_limit bounds the wall time that every solve of one synthesis shares:
    spent, the design ends in one SolverError naming the limit and the key; the discrete
    synthesis keeps the same budget; without a limit the same design completes."""
    from inclpv.design.discrete_synthesis import synthesize_discrete
    from inclpv.design.solvers import remaining_seconds

    plant = generalized[("duffing", "incremental")]
    tight = replace(settings.synthesis, time_limit=0.05)
    message = r"stopped at its time limit of 0.05 s \(synthesis.time_limit\)"
    with pytest.raises(SolverError, match=message):
        synthesize(plant, tight)
    with pytest.raises(SolverError, match=message):
        synthesize_discrete(plant, 0.005, tight)
    assert remaining_seconds() is None  # the budget ends with the synthesis
    assert settings.synthesis.time_limit == 900  # config.yaml
    assert synthesize(plant, replace(settings.synthesis, time_limit=None)).gamma > 0
