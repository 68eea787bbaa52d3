"""Sampled-data runs in compiled code (inclpv.compile_loop): the compiled plant integrator
meets its tolerance on a plant of two inputs; a compiled run is the Python run (the same
measurements, the same controller to round-off, the plant within the tolerances) on the
disk's disturbed scenario with each controller kind, and a loop that diverges stops in
both at the same sample; what it cannot do gets one message."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from inclpv.control.compiled import compile_loop, find_compiler
from inclpv.control.sampled import Sampling
from inclpv.errors import ConfigError, ExportError
from inclpv.loop.simulation import LEFT_REGION, build_closed_loop, simulate
from inclpv.model.settings import SimulationSettings

from .conftest import ROOT

pytestmark = pytest.mark.integration

TIGHT = SimulationSettings(rtol=1e-11, atol=1e-13)


@pytest.fixture(scope="module")
def disk(disk_controllers):
    return disk_controllers


def test_the_compiled_plant_integrator_meets_its_tolerance(compiler, settings):
    """two_masses (two inputs, a cubic spring) from a displaced state over 0.5 s, the input
    held, logged at 7 times: Dormand-Prince 5(4) at rtol 1e-9 is within 1e-7 of scipy's DOP853
    at 1e-13 at every logged time, and the accuracy follows the tolerance (rtol 1e-5: worse)."""
    import inclpv

    spec = inclpv.load_system(ROOT / "config" / "examples" / "two_masses.yaml")
    plant = inclpv.NonlinearPlant.from_spec(spec)
    model = inclpv.derive_embedding(plant, "standard", settings.embedding)
    lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model), settings.synthesis).controller
    loop = compile_loop(
        build_closed_loop(spec, "standard", lpv, spec.scenarios["disturbed"], sampling=Sampling(0.002)), compiler
    )
    x0, u = np.array([0.8, -0.5, 0.3, 1.0]), np.array([1.5, -2.0])
    times = np.linspace(0.0, 0.5, 7)
    exact = solve_ivp(lambda _t, x: plant.f(x, u), (0, 0.5), x0, "DOP853", times, rtol=1e-13, atol=1e-15).y.T
    errors = {
        rtol: np.abs(loop.stepper.advancer(rtol, rtol * 1e-2)(x0, u, times) - exact).max() for rtol in (1e-9, 1e-5)
    }
    assert errors[1e-9] < 1e-7 and errors[1e-5] > 10 * errors[1e-9], errors


@pytest.mark.parametrize("kind", ["standard", "incremental", "velocity"])
def test_a_compiled_run_is_the_python_run(compiler, disk, kind):
    """The disk's disturbed scenario (50 s at 5 ms, measurement noise, the plant logged four
    times between samples, the input saturated; no quantization, which would turn an
    integrator's 1e-12 into a different count): at tight tolerances the two runs' states,
    commands and logged signals agree to 1e-7 of their range at every row."""
    spec, lpv, L = disk
    sampling = replace(Sampling.from_spec(spec.sampling), resolution=None)
    loop = build_closed_loop(spec, kind, lpv[kind], spec.scenarios["disturbed"], L, sampling=sampling)
    python, info = simulate(loop, TIGHT)
    compiled, compiled_info = simulate(compile_loop(loop, compiler), TIGHT)
    assert info["status"] == compiled_info["status"] == "completed"
    assert compiled_info["controller"] == "compiled C" and info["controller"] == "python"
    assert list(python.columns) == list(compiled.columns) and len(python) == len(compiled) == 50_001
    assert np.array_equal(python["t"], compiled["t"])
    for column in python.columns:
        a, b = python[column].to_numpy(), compiled[column].to_numpy()
        if np.isnan(a).all():
            assert np.isnan(b).all(), column
            continue
        assert np.nanmax(np.abs(a - b)) <= 1e-7 * np.nanmax(np.abs(a)), column


def test_a_diverging_compiled_loop_stops_where_the_python_loop_does(compiler, specs, syntheses):
    """Scorletti's incremental controller at 5 ms (far too slow for its loop): both runs leave
    the state region, at the same sample."""
    spec = specs["scorletti"]
    loop = build_closed_loop(
        spec,
        "incremental",
        syntheses["scorletti", "incremental"].controller,
        spec.scenarios["undisturbed"],
        ideal_observer=True,
        sampling=Sampling(0.005),
    )
    _, python = simulate(loop)
    _, compiled = simulate(compile_loop(loop, compiler))
    assert python["status"] == compiled["status"] == LEFT_REGION
    assert python["ended_at"] == pytest.approx(compiled["ended_at"])


def test_what_compile_loop_cannot_do_gets_one_message(disk):
    spec, lpv, _ = disk
    with pytest.raises(ExportError, match="no C compiler found"):
        find_compiler("no-such-compiler")
    with pytest.raises(ExportError, match="needs a sampled-data loop"):
        compile_loop(build_closed_loop(spec, "standard", lpv["standard"], spec.scenarios["disturbed"]))


def test_run_scenario_runs_the_loop_the_setting_asks_for(compiler, disk, monkeypatch):
    """``simulation.sampled_loop``: auto compiles where a compiler is found (the record names
    the compiled controller), python keeps the Python loop; without a compiler, auto falls
    back to Python and says why, compiled stops with the compiler's message."""
    import inclpv.control.compiled as compiled
    from inclpv.loop.simulation import run_scenario, sampled_loop
    from inclpv.model.settings import Settings

    spec, lpv, _ = disk
    scenario = replace(spec.scenarios["undisturbed"], horizon=1.0)
    sampling = Sampling.from_spec(spec.sampling)

    def run(choice):
        settings = Settings(simulation=SimulationSettings(sampled_loop=choice))
        return run_scenario(spec, "standard", lpv["standard"], scenario, None, settings, sampling)[1]

    assert run("auto")["controller"] == "compiled C"
    assert run("python")["controller"] == "python"
    monkeypatch.setattr(compiled, "find_compiler", lambda compiler=None: find_compiler("no-such-compiler"))
    fallback = run("auto")
    assert fallback["controller"] == "python"
    assert "no C compiler found" in fallback["compiled_loop_unavailable"]
    with pytest.raises(ExportError, match="no C compiler found"):
        run("compiled")
    with pytest.raises(ConfigError, match="sampled_loop"):
        sampled_loop(None, "fastest")
