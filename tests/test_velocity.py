"""The velocity-form controller (docs/explanation/velocity-form.md): its linearization at every
rest point is the frozen design at psi(x0), it tracks and rejects with no observer and no
steady-state generator, its conditions and its filter form are checked, and the anti-windup
and rate terms do what they are documented to do."""

from __future__ import annotations

import numpy as np
import pytest

from inclpv.control.realization import integral_filter, velocity_conditions
from inclpv.design.analysis import frozen_gains
from inclpv.design.controller import LPVController
from inclpv.errors import ConfigError
from inclpv.loop.simulation import build_closed_loop, simulate
from inclpv.studies.incremental_gain import build_generalized_loop, drop_uncontrollable_integrators, operating_grid
from inclpv.workflow.config import VelocitySettings

from .conftest import SYSTEM_NAMES


@pytest.fixture(scope="module")
def designs(generalized, syntheses, certificates):
    """The incremental synthesis of each paper system and its certified gamma."""
    return {
        name: (
            generalized[name, "incremental"],
            syntheses[name, "incremental"].controller,
            certificates[name, "incremental"].gamma_certified,
        )
        for name in SYSTEM_NAMES
    }


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_the_linearization_at_every_rest_point_is_the_frozen_design(designs, specs, name):
    """At each rest point (r, d_i) of the incremental-gain grid, the velocity loop's
    linearized H-infinity norm equals the frozen closed loop's at psi(x0) to 1e-6 (the rate
    terms vanish at an equilibrium) and stays below the certified gamma."""
    plant, lpv, certified = designs[name]
    spec = specs[name]
    loop = build_generalized_loop(spec, "velocity", lpv, spec.incremental_gain.operating_point)
    points = operating_grid(loop, spec.incremental_gain, (7, 3))
    psis = set()
    for r, d in points:
        local = loop.local_gain(r, d)
        assert local["stable"] and local["inside"], (r, d)
        x0 = local["state"][loop.slices["x"]]
        np.testing.assert_allclose(plant_output(spec, x0), r, atol=1e-9)  # at rest on the reference
        p0 = loop.psi(x0[None])[0]
        psis.add(round(float(p0[0]), 9))
        frozen = frozen_gains(plant, lpv, p0[None]).gains[0]
        assert local["gain"] == pytest.approx(frozen, rel=1e-6), (r, d, p0)
        assert local["gain"] <= certified
    assert len(psis) >= 3  # the grid visits distinct scheduling points, not one equilibrium


def plant_output(spec, x):
    import sympy as sp

    return float(sp.lambdify(spec.state_symbols, spec.outputs[0])(*x))


def test_the_usual_scheduling_is_not_the_frozen_design(designs, specs):
    """The mechanism the velocity form relies on: scheduling the incremental controller on
    psi(x) about a chi* != x0 (Theorem 7's realization) gives a different linearization
    than the frozen loop at psi(x0); the comparison above is not vacuous."""
    plant, lpv, _ = designs["duffing"]
    spec = specs["duffing"]
    loop = build_generalized_loop(spec, "incremental", lpv, spec.incremental_gain.operating_point)
    local = loop.local_gain(0.9, 0.0)
    p0 = loop.psi(local["state"][loop.slices["x"]][None])[0]
    assert abs(local["gain"] - frozen_gains(plant, lpv, p0[None]).gains[0]) > 1e-3


def test_dropping_the_passive_modes_keeps_the_transfer_function():
    """The passive integrator removed by drop_uncontrollable_integrators leaves the same
    frequency response; a mode the input reaches is refused."""
    rng = np.random.default_rng(3)
    A = np.diag([-1.0, -2.0, 0.0])
    A[2, :2] = [1.0, -2.0]  # an integrator driven by the other states, q = (1, -1, 1): q A = 0 ...
    B = np.array([[1.0], [1.0], [0.0]])
    q = np.array([1.0, -1.0, 1.0])  # ... and q B = 0: the input cannot move it at DC
    assert np.allclose(q @ A, 0) and np.allclose(q @ B, 0)
    C = rng.normal(size=(1, 3))
    Ar, Br, Cr = drop_uncontrollable_integrators(A, B, C, 1)
    for w in (0.1, 1.0, 10.0):
        full = C @ np.linalg.solve(1j * w * np.eye(3) - A, B)
        reduced = Cr @ np.linalg.solve(1j * w * np.eye(2) - Ar, Br)
        np.testing.assert_allclose(reduced, full, rtol=1e-10)
    with pytest.raises(Exception, match="not uncontrollable"):
        drop_uncontrollable_integrators(A, np.array([[1.0], [1.0], [1.0]]), C, 1)


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_it_tracks_every_step_with_and_without_the_disturbance(designs, specs, settings, name):
    """No observer, no steady-state generator: every reference step of every scenario is
    tracked to 1e-3 of the step by the end of its segment."""
    _, lpv, _ = designs[name]
    spec = specs[name]
    for scenario in spec.scenarios.values():
        loop = build_closed_loop(spec, "velocity", lpv, scenario, velocity=settings.velocity)
        frame, info = simulate(loop, settings.simulation, spec)
        assert info["status"] == "completed"
        levels = [float(level[0]) for _, level in scenario.reference]
        ends = [t for t, _ in scenario.reference[1:]] + [scenario.horizon]
        for k, (level, end) in enumerate(zip(levels, ends)):
            step = abs(level - levels[k - 1]) if k else max(abs(level), 1.0)
            y_end = (
                float(frame.loc[frame["t"] < end - 1e-9, "y"].iloc[-1])
                if end < scenario.horizon
                else float(frame["y"].iloc[-1])
            )
            assert abs(y_end - level) <= 1e-3 * max(step, 1e-3), (scenario.name, k, y_end, level)
        assert frame["d_hat"].isna().all() and frame["y_star"].isna().all()  # no observer, no chi*


def test_the_anti_windup_acts_only_where_the_input_saturates(designs, specs, settings):
    """Back-calculation changes the disk's runs (saturated at +-10 V) and lowers their
    overshoot; on the unsaturated Duffing loop the gain changes nothing (to rounding: the
    generated code of the two loops orders its operations differently)."""
    from inclpv.loop.metrics import run_metrics

    def run(name, scenario, gain):
        spec = specs[name]
        loop = build_closed_loop(
            spec,
            "velocity",
            designs[name][1],
            spec.scenarios[scenario],
            velocity=VelocitySettings(anti_windup_gain=gain),
        )
        return simulate(loop, settings.simulation, spec)[0]

    with_aw, without = run("disk", "disturbed", settings.velocity.anti_windup_gain), run("disk", "disturbed", 0.0)
    reference = specs["disk"].scenarios["disturbed"].reference
    overshoot = [run_metrics(f, reference, 50.0, {}, (10.0,))["overshoot_pct"] for f in (with_aw, without)]
    assert overshoot[0] < overshoot[1]
    a, b = run("duffing", "disturbed", 10.0), run("duffing", "disturbed", 0.0)
    np.testing.assert_allclose(a["y"].to_numpy(), b["y"].to_numpy(), rtol=0, atol=1e-10)


def test_the_rate_terms_vanish_at_rest_and_act_in_transients(designs, specs, settings):
    """With the rate terms the vector field is the same at a rest point (e = 0) and differs
    where e != 0 and the state moves."""
    spec = specs["duffing"]
    lpv = designs["duffing"][1]
    scenario = spec.scenarios["undisturbed"]
    plain = build_closed_loop(spec, "velocity", lpv, scenario, velocity=VelocitySettings())
    rated = build_closed_loop(spec, "velocity", lpv, scenario, velocity=VelocitySettings(rate_terms=True))
    rest = plain.initial_state([0.0])
    np.testing.assert_array_equal(plain.rhs(0.0, rest, np.array([0.0])), rated.rhs(0.0, rest, np.array([0.0])))
    moving = rest.copy()
    moving[plain.slices["x"]] = [0.3, 0.5]
    assert not np.allclose(plain.rhs(0.0, moving, np.array([0.5])), rated.rhs(0.0, moving, np.array([0.5])))


def test_the_conditions_are_checked_with_a_clear_error():
    """A_k not Hurwitz, or a singular DC matrix, is refused with the point of P named."""

    def controller(ak, dk=0.0, bk=1.0, ck=1.0):
        return LPVController(
            vertices=np.array([[0.0], [1.0]]),
            Ak0=np.array([[ak]]),
            Akp=np.zeros((1, 1, 1)),
            Bk0=np.array([[bk]]),
            Bkp=np.zeros((1, 1, 1)),
            Ck0=np.array([[ck]]),
            Ckp=np.zeros((1, 1, 1)),
            Dk0=np.array([[dk]]),
            Dkp=np.zeros((1, 1, 1)),
        )

    grid = np.array([[0.0], [1.0]])
    assert velocity_conditions(controller(-1.0), grid).min_dc_singular_ratio > 0.1
    with pytest.raises(ConfigError, match="A_k\\(p\\) Hurwitz.*spectral abscissa is 1"):
        velocity_conditions(controller(1.0), grid, system="test")
    with pytest.raises(ConfigError, match="nonsingular"):  # det [-1 1; 1 -1] = 0
        velocity_conditions(controller(-1.0, dk=-1.0), grid, system="test")


def test_the_filter_must_integrate():
    m0, m1 = integral_filter([((1.0, 2 * np.pi), (1.0, 0.0)), ((3.0,), (2.0, 0.0))])
    np.testing.assert_allclose(m0, [1.0, 0.0])
    np.testing.assert_allclose(m1, [2 * np.pi, 1.5])
    with pytest.raises(ConfigError, match="M = \\(m0 s \\+ m1\\)/s"):
        integral_filter([((1.0, 2.0), (1.0, 3.0))], "test")


def test_the_pipeline_realizes_it_only_from_the_incremental_synthesis(tmp_path, designs, specs):
    """Handing the standard synthesis to the velocity kind is a clear error, not a silent run."""
    from inclpv.errors import ConfigError
    from inclpv.workflow.stages import simulation_stage

    with pytest.raises(ConfigError, match="incremental synthesis"):
        simulation_stage(
            "config/config.yaml",
            "duffing",
            "undisturbed",
            "velocity",
            _standard_artifact(tmp_path),
            tmp_path / "run.csv",
        )


def _standard_artifact(tmp_path):
    from inclpv.workflow.stages import embedding_stage, synthesis_stage

    embedding = tmp_path / "embedding.npz"
    embedding_stage("config/config.yaml", "duffing", "standard", embedding)
    synthesis = tmp_path / "synthesis.npz"
    synthesis_stage("config/config.yaml", embedding, synthesis)
    return synthesis


def test_the_variant_study_switches_one_setting_per_variant(specs, syntheses, settings):
    """The disk (its scenarios saturate at 10 V): each scenario runs the configured form, the
    rate terms switched and the anti-windup switched; each variant's settings are the ones it
    names, its run moves away from the configured one, and the realization's conditions sit
    beside every row. A library function: no config file, no artifacts."""
    from inclpv.studies.velocity_variants import velocity_variant_study

    spec, lpv = specs["disk"], syntheses["disk", "incremental"].controller
    conditions = velocity_conditions(lpv, lpv.vertices)
    table = velocity_variant_study(spec, lpv, conditions, settings.settings)
    base = settings.velocity
    for scenario, rows in table.groupby("scenario"):
        by = rows.set_index("variant")
        assert set(by.index) == {"configured", "rate_terms", "anti_windup"}, scenario
        assert by.loc["rate_terms", "rate_terms"] == (not base.rate_terms)
        assert (by.loc["anti_windup", "anti_windup_gain"] == 0.0) == (base.anti_windup_gain > 0)
        assert by.loc["anti_windup", "max_input_change"] > 1e-6, scenario  # the switch reached the loop
    assert (table.max_spectral_abscissa == conditions.max_spectral_abscissa).all()
