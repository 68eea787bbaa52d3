"""Fewer scheduling variables (inclpv.model.scheduling_reduction): the reduced model is A(p̂) with
p̂ the principal-component reconstruction of ψ, its error is what it says (checked against
the full model at the region's samples), bounded by its bound, zero when nothing is dropped;
a lifted controller is the reduced one; a design on fewer variables has its γ."""

import numpy as np
import pytest

import inclpv
from inclpv.errors import ConfigError
from inclpv.model.embedding import derive_embedding
from inclpv.model.nonlinear_plant import NonlinearPlant
from inclpv.model.scheduling_reduction import reduce_scheduling, state_samples

from .conftest import ROOT


@pytest.fixture(scope="module")
def friction(settings):
    """The example with four derived variables of q and of v, in both forms."""
    spec = inclpv.load_system(ROOT / "config" / "examples" / "friction_oscillator.yaml")
    plant = NonlinearPlant.from_spec(spec)
    return spec, {kind: derive_embedding(plant, kind, settings.embedding) for kind in ("incremental", "standard")}


@pytest.mark.parametrize("kind", ["incremental", "standard"])
def test_the_reduced_model_error_is_the_difference_to_the_full_model_and_below_its_bound(friction, kind):
    """On a grid of the region (its edges and corners included), ||A(ψ(x)) - A_r(ρ(x))||_2
    computed from the two models stays below the reported bound, as does the reported sampled
    error; with all variables kept it is round-off; it grows as variables go."""
    spec, models = friction
    full = models[kind]
    grid = np.meshgrid(*(np.linspace(*spec.state_region[name], 61) for name in full.state_names))
    x = np.column_stack([g.ravel() for g in grid])  # a grid with the region's edges and corners
    errors = []
    for n in range(full.n_p, 0, -1):
        reduced = reduce_scheduling(full, n, spec.state_region)
        assert reduced.model.n_p == n and len(reduced.model.vertices()) == 2**n
        difference = full.state_matrix(full.scheduling(x)) - reduced.model.state_matrix(reduced.model.scheduling(x))
        error = float(np.linalg.norm(difference, ord=2, axis=(1, 2)).max())
        assert error <= reduced.error_bound * (1 + 1e-9) + 1e-12
        assert reduced.error_sampled <= reduced.error_bound * (1 + 1e-9) + 1e-12
        assert reduced.model.range_covered  # ρ(x) inside its bounded range
        errors.append(error)
    assert errors[0] < 1e-12 and errors[-1] > 0.1 and errors[-1] > errors[1]


def test_dropping_a_direction_the_samples_barely_span_costs_little(friction):
    """cos q, q^2 and q^4 nearly satisfy cos q = 1 - q^2/2 + q^4/24 on |q| <= 1, so the
    smallest singular value is tiny and dropping it leaves an error below 1e-3, while
    dropping the next costs more than 0.1."""
    spec, models = friction
    full = models["incremental"]
    singular = reduce_scheduling(full, 3, spec.state_region).singular_values
    assert singular[-1] < 1e-3 * singular[0]
    assert reduce_scheduling(full, 3, spec.state_region).error_bound < 1e-3
    assert reduce_scheduling(full, 2, spec.state_region).error_sampled > 0.1


def test_a_lifted_controller_is_the_reduced_controller_and_the_reduced_design_has_its_gamma(friction, settings):
    """A design on two variables (4 vertices instead of 16): its γ is certified on the reduced
    model; lifted to p it gives the same matrices at p = ψ(x) as the reduced controller at
    ρ(x); and its frozen loops with the full model are stable at states of the region."""
    from inclpv.design.analysis import certify_polytopic, frozen_gains
    from inclpv.workflow.stages import certify_options

    spec, models = friction
    full = models["incremental"]
    reduced = reduce_scheduling(full, 2, spec.state_region)
    plant = inclpv.build_generalized_plant(spec, reduced.model)
    result = inclpv.synthesize(plant, settings.synthesis)
    certified = certify_polytopic(plant, result.controller, **certify_options(settings)).gamma_certified
    assert certified <= result.gamma * (1 + 1e-6)
    lifted = reduced.lift(result.controller)
    x = state_samples(full, spec.state_region, 20, seed=3)
    for a, b in zip(lifted.matrices(full.scheduling(x)), result.controller.matrices(reduced.model.scheduling(x))):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    assert frozen_gains(inclpv.build_generalized_plant(spec, full), lifted, full.scheduling(x)).all_stable


def test_a_number_of_variables_out_of_range_is_refused(friction):
    spec, models = friction
    for n in (0, 5):
        with pytest.raises(ConfigError, match=f"cannot keep {n} of 4 scheduling variables"):
            reduce_scheduling(models["standard"], n, spec.state_region)


def test_the_reduction_study_runs_from_a_script_with_its_designs():
    """The study without Snakemake on a plant of our own (two masses, two inputs): one design
    on psi, then one per number of principal components; the full-rank reduction embeds
    exactly, the frozen gains of the design on psi are a lower bound of its gamma, and each
    row is its design's numbers."""
    import inclpv
    from inclpv.studies.scheduling_variables import scheduling_reduction_study

    spec = inclpv.load_system("two_masses")
    study = scheduling_reduction_study(spec, kinds=["standard"], frozen_points=10, samples=256)
    frame = study.to_frame()
    n_p = study.designs[0].n_p
    assert list(frame.variables) == ["psi"] + ["principal components"] * n_p
    assert list(frame.n_p) == [n_p, *range(n_p, 0, -1)]
    psi, full_rank = study.designs[:2]
    assert psi.frozen_all_stable and psi.frozen_gain_on_full_model <= psi.result.gamma
    assert full_rank.error_bound < 1e-9 and full_rank.singular_value_dropped == 0.0
    assert list(frame.gamma) == [design.result.gamma for design in study.designs]
