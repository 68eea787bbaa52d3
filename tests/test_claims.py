"""The paper's claims of Section V, as tests on the numbers of a pipeline run
(results/tables/metrics.csv and the simulation artifacts). Each threshold says why."""

import numpy as np
import pytest

from inclpv.workflow.artifacts import read_artifact


@pytest.fixture(scope="module")
def metrics(pipeline):
    table = read_artifact(pipeline / "results" / "tables" / "metrics.csv").data
    assert (table["status"] == "completed").all()  # every run of the paper reaches its horizon
    assert table.groupby(["system", "scenario", "kind"]).size().eq(1).all()  # one output each
    return {(r.system, r.scenario, r.kind): r for r in table.itertuples()}


@pytest.fixture(scope="module")
def scheduling(pipeline):
    return read_artifact(pipeline / "results" / "tables" / "scheduling.csv").data


def run(pipeline, system, scenario, kind):
    return read_artifact(pipeline / "results" / "simulation" / system / scenario / f"{kind}.csv").data


@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_duffing_undisturbed_both_track_and_settle(metrics, kind):
    m = metrics["duffing", "undisturbed", kind]
    assert m.settled_all_steps
    # the open-loop plant needs ~40 s to settle (damping 0.2): 5 s means the controller does it
    assert m.settling_time < 5.0
    assert m.steady_state_error < 1e-4  # integral action through M: no offset


def test_duffing_incremental_settles_faster_with_more_overshoot(metrics):
    """Paper: 'slightly more overshoot, but a lower settling time' for the incremental one."""
    std, inc = metrics["duffing", "undisturbed", "standard"], metrics["duffing", "undisturbed", "incremental"]
    assert inc.settling_time < std.settling_time
    assert inc.overshoot_pct > std.overshoot_pct


def test_duffing_disturbed_standard_oscillates_incremental_does_not(metrics):
    std, inc = metrics["duffing", "disturbed", "standard"], metrics["duffing", "disturbed", "incremental"]
    # a sustained oscillation of more than 20 % of the 0.5 m step over the last 9 s
    assert std.oscillation_p2p > 0.1 and not std.settled_all_steps
    # the incremental loop ends as undisturbed: no oscillation, no offset, same response
    assert inc.oscillation_p2p < 1e-4 and inc.steady_state_error < 1e-4
    assert inc.y_deviation < 1e-3


def test_duffing_scheduling_stays_in_P(metrics, scheduling):
    """Paper: 'q^2(t) in [0, 2]' in both cases."""
    for scenario in ("undisturbed", "disturbed"):
        for kind in ("standard", "incremental"):
            assert metrics["duffing", scenario, kind].p_inside_P
    duffing = scheduling[(scheduling["system"] == "duffing") & (scheduling["signal"] == "p")]
    assert len(duffing) == 4 and duffing["inside_P"].all()
    assert duffing["min"].min() >= 0 and duffing["max"].max() <= 2


@pytest.mark.parametrize("kind", ["standard", "incremental"])
def test_disk_undisturbed_both_track(metrics, kind):
    m = metrics["disk", "undisturbed", kind]
    assert m.settled_all_steps
    assert m.max_segment_end_error < 1e-3  # every level 0, +-pi/2 reached to a milliradian


def test_disk_disturbed_standard_degrades_incremental_unchanged(metrics):
    std, inc = metrics["disk", "disturbed", "standard"], metrics["disk", "disturbed", "incremental"]
    # the standard loop does not settle on every level, oscillating by more than 0.1 rad
    assert not std.settled_all_steps and std.max_segment_oscillation_p2p > 0.1
    # its plant input differs from the undisturbed one by more than 20 % of that input's peak
    assert std.u_plant_deviation > 0.2
    # the incremental loop's plant input is the undisturbed one to 0.1 %, after t = 10 s
    assert inc.u_plant_deviation < 1e-3 and inc.y_deviation < 1e-3
    assert inc.settled_all_steps


@pytest.mark.parametrize("scenario", ["undisturbed", "disturbed"])
def test_scorletti_incremental_tracks_the_staircase(metrics, scenario):
    m = metrics["scorletti", scenario, "incremental"]
    assert m.settled_all_steps
    assert m.settling_time < 0.5  # steps every 2 s
    assert m.max_segment_end_error < 1e-3
    assert m.rho_inside_P


@pytest.mark.parametrize("system", ["duffing", "disk", "scorletti"])
def test_observer_converges_to_the_disturbance(pipeline, system, specs):
    frame = run(pipeline, system, "disturbed", "incremental")
    (d_i,) = specs[system].scenarios["disturbed"].disturbance  # one input
    assert frame["d_hat"].iloc[-1] == pytest.approx(d_i, rel=1e-6)
    # converged long before the end: within 1 % over the last half of the horizon
    late = frame[frame["t"] > frame["t"].iloc[-1] / 2]
    assert np.abs(late["d_hat"] - d_i).max() <= 0.01 * abs(d_i)


@pytest.mark.parametrize("system", ["duffing", "disk", "scorletti"])
def test_every_run_is_logged_over_its_horizon_with_the_configured_integrator(pipeline, settings, specs, system):
    """Each run's CSV holds the logged signals at the configured rate from 0 to the horizon,
    and its sidecar the integrator and tolerances of config.yaml, the evaluations it made and
    a speed consistent with its wall time."""
    for scenario, spec in specs[system].scenarios.items():
        for kind in ("standard", "incremental"):
            artifact = read_artifact(pipeline / "results" / "simulation" / system / scenario / f"{kind}.csv")
            frame, info = artifact.data, artifact.meta["info"]
            rate = settings.simulation.output_rate
            assert len(frame) == round(spec.horizon * rate) + 1
            np.testing.assert_allclose(np.diff(frame["t"]), 1 / rate, rtol=1e-9)
            assert frame["t"].iloc[-1] == pytest.approx(spec.horizon)
            assert (info["method"], info["rtol"], info["atol"]) == (
                settings.simulation.method,
                settings.simulation.rtol,
                settings.simulation.atol,
            )
            assert info["simulated_seconds"] == pytest.approx(spec.horizon)
            assert info["nfev"] > len(spec.reference)  # it stepped (CVODE interpolates between its steps)
            assert info["simulated_seconds_per_second"] * info["wall_seconds"] == pytest.approx(spec.horizon)


def test_the_disks_experiment_twin_is_built_and_its_claims_recomputed(pipeline, specs):
    """The default target builds the disk's sampled-data runs (three controllers, both
    scenarios) at the system file's 5 ms: the continuous runs' columns, one row per sample
    from 0 to the horizon and the file's `intersample` rows between two, the command held
    between the samples (it changes only at a sample) and the plant input saturated; their
    metrics carry the sampling time; the summary states the disk's claim on them, supported
    or not, with its numbers."""
    spec = specs["disk"]
    Ts, between = spec.sampling.Ts, spec.sampling.intersample
    for scenario in spec.scenarios:
        continuous = read_artifact(pipeline / "results" / "simulation" / "disk" / scenario / "standard.csv").data
        for kind in ("standard", "incremental", "velocity"):
            artifact = read_artifact(
                pipeline / "results" / "sampled" / "simulation" / "disk" / scenario / f"{kind}.csv"
            )
            frame, info = artifact.data, artifact.meta["info"]
            assert list(frame.columns) == list(continuous.columns)
            assert info["status"] == "completed" and info["sampling_time"] == Ts
            samples = round(spec.scenarios[scenario].horizon / Ts) + 1
            assert between > 0 and len(frame) == samples + between * (samples - 1)
            np.testing.assert_allclose(np.diff(frame["t"]), Ts / (between + 1), rtol=1e-9)
            held = frame["u"].to_numpy()[:-1].reshape(samples - 1, between + 1)
            assert (held == held[:, :1]).all()
            assert frame["u_plant"].abs().max() <= 10 + 1e-12
    table = read_artifact(pipeline / "results" / "tables" / "sampled_metrics.csv").data
    assert (table["sampling_time"] == Ts).all() and len(table) == 6
    summary = (pipeline / "results" / "replication.md").read_text()
    twin = summary[summary.index("## The experiment twin") :]
    assert "disk at Ts = 5 ms" in twin
    assert twin.count("Unbalanced disk, 50 V input disturbance") == 1
    for figure in ("disturbed", "undisturbed"):
        assert (
            pipeline / "results" / "sampled" / "figures" / "runs" / "disk" / f"{figure}.png"
        ).stat().st_size > 10_000
