"""The metrics pinned on synthetic signals whose values are known in closed form."""

import math

import numpy as np
import pandas as pd
import pytest

from inclpv.loop.metrics import END_ERROR_SHARE, input_deviation, run_metrics, scheduling_ranges, segment_metrics

DT = 1e-3  # sampling of the synthetic signals; every time below is exact to DT


def frame_of(t, r, y, **columns):
    return pd.DataFrame(
        {
            "t": t,
            "r": r,
            "y": y,
            "u_plant": columns.pop("u_plant", np.zeros_like(t)),
            "p": columns.pop("p", np.zeros_like(t)),
            "rho": columns.pop("rho", np.full_like(t, np.nan)),
            **columns,
        }
    )


def step_response(kind: str, t0=1.0, height=2.0, horizon=20.0, tau=0.8, zeta=0.3, wn=3.0):
    t = np.arange(0.0, horizon, DT)
    s = np.clip(t - t0, 0.0, None)
    if kind == "first":
        shape = 1 - np.exp(-s / tau)
    else:
        wd = wn * math.sqrt(1 - zeta**2)
        shape = 1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * s))
    r = np.where(t >= t0, height, 0.0)
    return frame_of(t, r, height * np.where(t >= t0, shape, 0.0)), [(0.0, (0.0,)), (t0, (height,))]


def test_first_order_step_settles_at_tau_ln_50_without_overshoot():
    tau = 0.8
    frame, reference = step_response("first", tau=tau)
    m = run_metrics(frame, reference, 20.0, {"p": (0, 1)}, None, band=0.02)
    assert m["settling_time"] == pytest.approx(tau * math.log(50), abs=2 * DT)
    assert m["overshoot_pct"] == pytest.approx(0.0, abs=1e-12)
    assert m["settled_all_steps"]
    default = run_metrics(frame, reference, 20.0, {"p": (0, 1)}, None)  # the default band is 2 % too
    assert default["settling_time"] == m["settling_time"]
    assert segment_metrics(frame, reference)[1]["settling_time"] == m["settling_time"]
    # the band is the config's: 20 % settles at tau ln 5
    wide = run_metrics(frame, reference, 20.0, {"p": (0, 1)}, None, band=0.2)
    assert wide["settling_time"] == pytest.approx(tau * math.log(5), abs=2 * DT)
    # IAE of a first-order step: height * tau (the tail beyond 20 s is negligible)
    assert m["iae"] == pytest.approx(2.0 * tau, rel=1e-3)


def test_second_order_step_overshoot_is_the_textbook_value():
    zeta = 0.3
    frame, reference = step_response("second", zeta=zeta)
    m = run_metrics(frame, reference, 20.0, {"p": (0, 1)}, None)
    assert m["overshoot_pct"] == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-4)
    envelope = math.log(50 / math.sqrt(1 - zeta**2)) / (zeta * 3.0)  # the 2 % envelope bounds the settling time
    assert 0.5 * envelope < m["settling_time"] <= envelope + DT


def test_oscillation_of_a_known_sinusoid():
    t = np.arange(0.0, 30.0, DT)
    amplitude = 0.25
    frame = frame_of(t, np.ones_like(t), 1 + amplitude * np.sin(2 * np.pi * 1.3 * t))
    m = run_metrics(frame, [(0.0, (1.0,))], 30.0, {"p": (0, 1)}, None, window=0.3)
    assert m["oscillation_p2p"] == pytest.approx(2 * amplitude, rel=1e-4)
    assert m["max_segment_oscillation_p2p"] == pytest.approx(2 * amplitude, rel=1e-4)


def test_staircase_segment_errors_are_the_offsets_left_on_each_level():
    t = np.arange(0.0, 9.0, DT)
    levels, offsets = [0.0, 1.0, -2.0], [0.0, 0.01, -0.03]  # y stays off r by a constant in each segment
    seg = np.minimum((t // 3).astype(int), 2)
    r = np.take(levels, seg)
    frame = frame_of(t, r, r + np.take(offsets, seg))
    rows = segment_metrics(frame, [(0.0, (0.0,)), (3.0, (1.0,)), (6.0, (-2.0,))])
    assert [row["end_error"] for row in rows] == pytest.approx(np.abs(offsets), abs=1e-15)
    assert [row["step"] for row in rows] == [None, 1.0, -3.0]
    # the constant offset of 1 % of the first step stays inside its 2 % band: settled at once
    assert rows[1]["settling_time"] == 0.0 and rows[1]["overshoot_pct"] == pytest.approx(1.0)
    assert rows[2]["settling_time"] == 0.0 and rows[2]["overshoot_pct"] == pytest.approx(1.0)
    assert END_ERROR_SHARE == 0.05


def test_a_run_that_did_not_complete_has_no_tracking_numbers():
    frame, reference = step_response("first")
    m = run_metrics(frame, reference, 20.0, {"p": (0, 1)}, None, status="left_region", ended_at=3.2)
    assert m["status"] == "left_region" and m["ended_at"] == 3.2 and not m["settled_all_steps"]
    assert all(math.isnan(m[k]) for k in ("overshoot_pct", "settling_time", "iae", "oscillation_p2p"))
    assert math.isnan(input_deviation(frame, frame, 1.0, statuses=("completed", "left_region"))["y_deviation"])


def test_saturation_share_scheduling_ranges_and_input_deviation():
    t = np.arange(0.0, 10.0, DT)
    u = np.where(t < 2.5, 5.0, 1.0)  # at the limit 5 for a quarter of the run
    frame = frame_of(
        t, np.ones_like(t), np.ones_like(t), u_plant=u, p=np.linspace(0, 1.5, len(t)), rho=np.linspace(0.2, 0.4, len(t))
    )
    m = run_metrics(frame, [(0.0, (1.0,))], 10.0, {"p": (0.0, 1.0)}, (5.0,))
    assert m["saturation_share"] == pytest.approx(0.25, abs=DT) and m["p_inside_P"] is False and m["rho_inside_P"]
    rows = scheduling_ranges(frame, {"p": (0.0, 1.0)})
    assert [(row["signal"], row["min"], row["max"], row["inside_P"]) for row in rows] == [
        ("p", 0.0, 1.5, False),
        ("rho", 0.2, pytest.approx(0.4), True),
    ]
    other = frame.assign(u_plant=u + np.where(t > 6, 0.5, 0.0), y=frame["y"] + 0.1)
    deviation = input_deviation(other, frame, t_from=1.0)
    assert deviation["u_plant_deviation"] == pytest.approx(0.5 / 5.0) and deviation["y_deviation"] == pytest.approx(0.1)


def test_metrics_of_a_second_output_channel():
    t = np.arange(0.0, 10.0, DT)
    frame = pd.DataFrame(
        {
            "t": t,
            "r[0]": 1.0,
            "r[1]": 2.0,
            "y[0]": 1.0,
            "y[1]": 2.0 + 0.1 * np.sin(t),
            "u_plant[0]": 0.0,
            "u_plant[1]": 0.0,
            "p": 0.0,
            "rho": np.nan,
        }
    )
    reference = [(0.0, (1.0, 2.0))]
    assert run_metrics(frame, reference, 10.0, {"p": (0, 1)}, None, output=0)["oscillation_p2p"] == 0.0
    assert run_metrics(frame, reference, 10.0, {"p": (0, 1)}, None, output=1)["oscillation_p2p"] > 0.1


def test_a_step_that_never_settles_makes_the_run_never_settle():
    """The slowest step decides, whatever the order: one NaN (never) makes the run NaN."""
    t = np.arange(0.0, 9.0, DT)
    seg = np.minimum((t // 3).astype(int), 2)
    r = np.take([0.0, 1.0, 0.0], seg)
    y = r + np.where(seg == 2, 0.3 * np.sin(5 * t), 0.0)  # the first step settles at once, the second never
    m = run_metrics(frame_of(t, r, y), [(0.0, (0.0,)), (3.0, (1.0,)), (6.0, (0.0,))], 9.0, {"p": (0, 1)}, None)
    assert math.isnan(m["settling_time"]) and not m["settled_all_steps"]
