"""The sampling-time study: its summary finds the largest Ts up to which everything holds
(a failure at a small Ts ends it, whatever larger ones do), a point of the study runs every
scenario with the three controllers at its Ts and states the claims, and the frozen discrete
gain tends to the continuous one as Ts -> 0 and is infinite where the discretization makes
the loop unstable."""

import numpy as np
import pandas as pd
import pytest

from inclpv.design.analysis import frozen_gains
from inclpv.workflow.artifacts import read_artifact, write_artifact
from inclpv.workflow.stages import sampling_study_table_stage


def _point(Ts, kind, completed=True, settled=True, claims=(3, 3), gain=1.0):
    return {
        "system": "plant",
        "kind": kind,
        "scenario": "disturbed",
        "Ts": Ts,
        "status": "completed" if completed else "left_region",
        "settled_all_steps": settled,
        "claims": claims[0],
        "claims_supported": claims[1],
        "frozen_discrete_gain": gain,
        "gamma": 1.0,
    }


def test_the_summary_takes_the_largest_ts_before_the_first_failure(tmp_path):
    """Standard: fine at 1, 2 ms, a claim fails at 5 ms, fine again at 10 ms -> 2 ms.
    Incremental: fine everywhere -> 10 ms. Velocity: a run stops at 1 ms -> none. Whether
    a run settles is the claims' business (the disk's standard run must not)."""
    rows = []
    for Ts in (0.001, 0.002, 0.005, 0.01):
        rows.append(_point(Ts, "standard", claims=(3, 2) if Ts == 0.005 else (3, 3), gain=Ts * 100))
        rows.append(_point(Ts, "incremental", gain=Ts * 10))
        rows.append(_point(Ts, "velocity", completed=Ts != 0.001, settled=False))
    paths = []
    for k, row in enumerate(rows):
        path = tmp_path / f"{k}.csv"
        write_artifact(path, pd.DataFrame([row]), stage="sampling_study")
        paths.append(path)
    sampling_study_table_stage(paths, tmp_path / "table.csv", tmp_path / "summary.csv")
    summary = read_artifact(tmp_path / "summary.csv").data.set_index("kind")
    assert summary.loc["standard", "largest_Ts_all_claims"] == 0.002
    assert summary.loc["standard", "frozen_discrete_gain_there"] == pytest.approx(0.2)
    assert summary.loc["incremental", "largest_Ts_all_claims"] == 0.01
    assert np.isnan(summary.loc["velocity", "largest_Ts_all_claims"])
    assert len(read_artifact(tmp_path / "table.csv").data) == 12


def test_the_frozen_discrete_gain_is_the_continuous_one_at_small_ts_and_infinite_when_unstable(generalized, syntheses):
    """Duffing's incremental design: at Ts = 10 µs (exact) the frozen discrete gains at the
    vertices are the continuous ones to 0.5 %; forward Euler at 5 ms puts the fast controller
    poles (about 1000 rad/s) outside the unit circle: infinite gain, not stable."""
    plant = generalized["duffing", "incremental"]
    lpv = syntheses["duffing", "incremental"].controller
    continuous = frozen_gains(plant, lpv, lpv.vertices).gains
    fine = frozen_gains(plant, lpv.discretize(1e-5, "exact"), lpv.vertices)
    np.testing.assert_allclose(fine.gains, continuous, rtol=5e-3)
    coarse = frozen_gains(plant, lpv.discretize(5e-3, "euler"), lpv.vertices)
    assert not coarse.all_stable and np.isinf(coarse.gamma_frozen_max)


@pytest.mark.pipeline
def test_a_point_of_the_study_runs_every_scenario_with_every_controller(pipeline, tmp_path):
    """Duffing at Ts = 20 ms: both scenarios with the three controllers, each row with the
    point's Ts, the three Duffing claims stated, a frozen discrete gain for each designed
    controller (its γ beside it) and none for the velocity form."""
    from inclpv.workflow.stages import sampling_point_stage

    output = tmp_path / "point.csv"
    sampling_point_stage(pipeline / "config" / "config.yaml", "duffing", 0.02, pipeline / "results", output)
    artifact = read_artifact(output, stage="sampling_study")
    table, info = artifact.data, artifact.meta["info"]
    assert sorted(zip(table["scenario"], table["kind"])) == sorted(
        (s, k) for s in ("disturbed", "undisturbed") for k in ("incremental", "standard", "velocity")
    )
    assert (table["Ts"] == 0.02).all() and (table["sampling_time"] == 0.02).all() and (table["claims"] == 3).all()
    assert len(info["claims"]) == 3 and all(c[0] == "duffing" for c in info["claims"])
    designed = table[table["kind"] != "velocity"]
    assert (designed["frozen_discrete_gain"] > 0).all() and (designed["gamma"] > 0).all()
    assert table[table["kind"] == "velocity"]["frozen_discrete_gain"].isna().all()
