"""The sampled-data loop (inclpv.control.sampled, simulate with a Sampling): the discrete controllers
of every kind converge to the continuous loop as Ts -> 0 at the hold's first order; the
computation delay, the hold and the quantization are wired as they say; a discrete standard
loop equals an independent sample-by-sample implementation; bad settings get one message."""

from dataclasses import replace

import numpy as np
import pytest

from inclpv.control.sampled import Sampling
from inclpv.design.controller import DiscreteLPVController
from inclpv.design.discretization import discrete_matrices
from inclpv.design.observer import design_observer
from inclpv.errors import ConfigError
from inclpv.loop.simulation import build_closed_loop, simulate


@pytest.fixture(scope="module")
def disk(specs, models, syntheses):
    """The disk, its two controllers and its observer, and a short disturbed scenario: a step
    of pi/4 rad at t = 0.5 s under d_i = 20 (W3 d_i = 10 V), the input saturated at 10 V."""
    spec = specs["disk"]
    scenario = replace(
        spec.scenarios["disturbed"], horizon=3.0, reference=((0.0, (0.0,)), (0.5, (np.pi / 4,))), disturbance=(20.0,)
    )
    L = design_observer(models["disk", "incremental"], spec.static_W3(), spec.observer_decay_rate).L
    lpv = {
        "standard": syntheses["disk", "standard"].controller,
        "incremental": syntheses["disk", "incremental"].controller,
    }
    lpv["velocity"] = lpv["incremental"]
    return spec, scenario, lpv, L


def _run(disk, kind, sampling=None, settings=None):
    spec, scenario, lpv, L = disk
    return simulate(build_closed_loop(spec, kind, lpv[kind], scenario, L, sampling=sampling), settings)


@pytest.mark.parametrize("kind", ["standard", "incremental", "velocity"])
def test_a_sampled_loop_converges_to_the_continuous_loop_at_first_order(disk, kind):
    """The largest |y_sampled - y| at the continuous run's logged times, at Ts = 4 ms and
    1 ms (exact discretization): below 0.03 rad at 1 ms and at least 2.5 times smaller than at
    4 ms (the zero-order hold delays the input by Ts/2: first order); at the end, within 1e-3
    of the continuous run."""
    continuous, _ = _run(disk, kind)
    errors = []
    for Ts in (0.004, 0.001):
        frame, info = _run(disk, kind, Sampling(Ts))
        assert info["status"] == "completed" and info["sampling_time"] == Ts

        def on_grid(f):
            grid = f["t"] / 0.01
            f = f[np.isclose(grid, np.round(grid), rtol=0, atol=1e-6)]
            return f.set_index(np.round(f["t"] / 0.01).astype(int))["y"]

        both = np.intersect1d((a := on_grid(frame)).index, (b := on_grid(continuous)).index)
        assert len(both) > 100
        errors.append(float(np.abs(a.loc[both].to_numpy() - b.loc[both].to_numpy()).max()))
        assert abs(frame["y"].iloc[-1] - continuous["y"].iloc[-1]) < 1e-3
    assert errors[1] < 0.03 and errors[1] * 2.5 < errors[0], errors


def test_one_sample_of_delay_applies_the_previous_command(disk):
    """With ``delay=1`` the plant input at sample k is sat(u[k-1] + W3 d_i); without, sat(u[k] + W3 d_i)."""
    spec = disk[0]
    W3d = spec.static_W3()[0] * 20.0
    for delay in (0, 1):
        frame, _ = _run(disk, "standard", Sampling(0.005, delay=delay))
        u, u_plant = frame["u"].to_numpy(), frame["u_plant"].to_numpy()
        applied = np.concatenate([[0.0], u[:-1]]) if delay else u
        np.testing.assert_allclose(u_plant, np.clip(applied + W3d, -10, 10), rtol=0, atol=1e-12)


def test_the_controller_schedules_on_the_quantized_measurement(disk):
    """An encoder of 500 counts per revolution: the standard controller's p = sinc(theta_meas)
    takes only values sinc(k 2 pi / 500); the run still tracks to within a count or two."""
    step = 2 * np.pi / 500
    frame, info = _run(disk, "standard", Sampling(0.005, resolution=(step, 0.0)))
    theta_levels = np.arange(-60, 200) * step
    levels = np.sinc(theta_levels / np.pi)
    distance = np.abs(frame["p"].to_numpy()[:, None] - levels[None, :]).min(axis=1)
    assert distance.max() < 1e-12
    assert info["status"] == "completed" and abs(frame["theta"].iloc[-1] - np.pi / 4) < 3 * step


def test_the_discrete_standard_loop_is_the_sample_by_sample_recursion(disk):
    """An independent implementation of the standard controller at Ts = 5 ms (M and K by
    Tustin, p = sinc(theta) at the sample, u held; the plant by scipy between samples): the
    same u at every sample to 1e-9, and between two samples (four logged points) the plant's
    state of that held input, with u held."""
    from scipy.integrate import solve_ivp

    from inclpv.control.realization import LTIFilter
    from inclpv.model.nonlinear_plant import NonlinearPlant

    spec, scenario, lpv, _ = disk
    Ts = 0.005
    from inclpv.model.settings import SimulationSettings

    frame, _ = _run(disk, "standard", Sampling(Ts, "tustin", intersample=4), SimulationSettings(rtol=1e-12, atol=1e-14))
    assert np.allclose(np.diff(frame["t"].to_numpy()[:1000]), Ts / 5)
    plant = NonlinearPlant.from_spec(spec)
    M = LTIFilter.diagonal(spec.weights["M"])
    Am, Bm, Cm, Dm = discrete_matrices(M.A, M.B, M.C, M.D, Ts, "tustin")
    K = DiscreteLPVController(lpv["standard"], Ts, "tustin")
    x, m, k = np.zeros(2), np.zeros(M.n), np.zeros(K.n_states)
    W3d = spec.static_W3() * 20.0
    for n, t in enumerate(frame["t"].to_numpy()[:1000:5]):
        r = 0.0 if t < 0.5 - 1e-12 else np.pi / 4
        e = np.array([r - x[0]])
        du = Cm @ m + Dm @ e
        Ad, Bd, Cd, Dd = K.matrices([np.sinc(x[0] / np.pi)])
        u = Cd @ k + Dd @ du
        rows = frame.iloc[5 * n : 5 * n + 5]
        assert np.allclose(rows["u"], u[0], rtol=1e-9, atol=1e-9), t
        m, k = Am @ m + Bm @ e, Ad @ k + Bd @ du
        v = np.clip(u + W3d, -10, 10)
        path = solve_ivp(
            lambda _t, s: plant.f(s, v),  # noqa: B023 (integrated here)
            (t, t + Ts),
            x,
            t_eval=rows["t"].to_numpy()[1:],
            rtol=1e-12,
            atol=1e-14,
            dense_output=True,
        )
        assert np.allclose(rows[["theta", "omega"]].to_numpy()[1:], path.y.T, rtol=1e-7, atol=1e-9), t
        x = path.sol(t + Ts)


def test_bad_sampling_settings_get_one_message(disk):
    spec, scenario, lpv, L = disk
    with pytest.raises(ConfigError, match="positive number of seconds"):
        Sampling(0.0)
    with pytest.raises(ConfigError, match="unknown discretization method 'zoh'"):
        Sampling(0.005, "zoh")
    with pytest.raises(ConfigError, match="0 or 1 sample"):
        Sampling(0.005, delay=2)
    with pytest.raises(ConfigError, match="intersample is a number of logged points"):
        Sampling(0.005, intersample=-1)
    with pytest.raises(ConfigError, match="one entry per state"):
        build_closed_loop(spec, "standard", lpv["standard"], scenario, sampling=Sampling(0.005, resolution=(0.1,)))
    from inclpv.model.settings import VelocitySettings

    with pytest.raises(ConfigError, match="rate terms"):
        build_closed_loop(
            spec,
            "velocity",
            lpv["velocity"],
            scenario,
            velocity=VelocitySettings(rate_terms=True),
            sampling=Sampling(0.005),
        )


def test_a_system_files_sampling_section_is_validated(tmp_path):
    """The disk's sampling: 5 ms, the encoder's step on theta, noise on omega only; a state
    that does not exist, a negative resolution and a sampled run of a system without a
    sampling section each get one message naming the key."""
    import yaml

    import inclpv
    from inclpv.errors import ConfigError

    from .conftest import ROOT

    spec = inclpv.load_system(ROOT / "config" / "systems" / "disk.yaml")
    sampling = Sampling.from_spec(spec.sampling)
    assert (sampling.Ts, sampling.method, sampling.delay, sampling.intersample) == (0.005, "exact", 0, 4)
    assert sampling.resolution == pytest.approx((2 * np.pi / 2000, 0.0)) and sampling.noise == (0.0, 0.01)
    raw = yaml.safe_load((ROOT / "config" / "systems" / "disk.yaml").read_text())
    for section, message in (
        ({"time": 0.005, "resolution": {"phi": 0.1}}, r"sampling.resolution: unknown states \['phi'\]"),
        ({"time": 0.005, "noise": {"omega": -1}}, "sampling.noise: must not be negative"),
        ({"time": -1}, "sampling"),
        ({"time": 0.005, "intersample": -2}, "intersample"),
    ):
        raw["sampling"] = section
        (tmp_path / "disk.yaml").write_text(yaml.safe_dump(raw))
        with pytest.raises(ConfigError, match=message):
            inclpv.load_system(tmp_path / "disk.yaml")
    from inclpv.workflow.stages import simulation_stage

    with pytest.raises(ConfigError, match="sampling: a sampled run needs a sampling section"):
        simulation_stage(
            ROOT / "config" / "config.yaml",
            "duffing",
            "disturbed",
            "standard",
            tmp_path / "none.npz",
            tmp_path / "run.csv",
            sampled=True,
        )
    assert not (tmp_path / "run.csv").exists()
