"""Consistency of the shared pipeline run's artifacts with the method, pinning
the mechanism: every logged scheduling signal recomputed from the logged states, the plant
input from the controller output, and the order of the gains in the gain table."""

from __future__ import annotations

import numpy as np
import pytest

from inclpv.model.embedding import PathScheduling
from inclpv.model.nonlinear_plant import vectorize
from inclpv.workflow.artifacts import read_artifact

from .conftest import SYSTEM_NAMES

RUNS = [
    (system, scenario, kind)
    for system in SYSTEM_NAMES
    for scenario in ("undisturbed", "disturbed")
    for kind in ("standard", "incremental")
]


@pytest.fixture(scope="module")
def runs(pipeline):
    return {
        key: read_artifact(pipeline / "results" / "simulation" / key[0] / key[1] / f"{key[2]}.csv", stage="simulation")
        for key in RUNS
    }


@pytest.mark.parametrize("system, scenario, kind", RUNS)
def test_logged_signals_are_the_method_at_the_logged_states(runs, specs, system, scenario, kind):
    spec, artifact = specs[system], runs[system, scenario, kind]
    frame = artifact.data
    x = frame[list(spec.states)].to_numpy()
    psi = tuple(spec.embeddings[kind].scheduling.values())
    # p is the kind's own scheduling map at the logged state: psi_s (standard), psi (incremental)
    np.testing.assert_allclose(frame["p"].to_numpy(), vectorize(psi, spec.state_symbols)(x)[:, 0], atol=1e-12)
    if kind == "incremental":
        x_star = frame[[f"{s}_star" for s in spec.states]].to_numpy()
        if system != "scorletti":  # Duffing and the disk leave x* on every step (Scorletti's prefiltered
            assert np.abs(x - x_star).max() > 1e-2  # x* is tracked to 1e-8): rho != psi is exercised
        rho = PathScheduling(spec.state_symbols, psi).adaptive(x[::10], x_star[::10])[:, 0]
        np.testing.assert_allclose(frame["rho"].to_numpy()[::10], rho, atol=1e-8)  # Corollary 1 at the logged states
        np.testing.assert_allclose(frame["y_star"], x_star @ np.array([1.0, 0.0]), atol=0)  # y* = C x*
    else:
        assert frame["rho"].isna().all()
    # what reaches the plant: sat(u + W3 d_i)
    W3, (d_i,) = spec.static_W3()[0], spec.scenarios[scenario].disturbance
    expected = frame["u"].to_numpy() + W3 * d_i
    limit = spec.scenarios[scenario].saturation
    if limit is not None:
        expected = np.clip(expected, -limit[0], limit[0])
    np.testing.assert_allclose(frame["u_plant"].to_numpy(), expected, rtol=1e-12, atol=1e-12)
    assert artifact.meta["info"]["status"] == "completed"


def test_the_gain_table_is_ordered_as_the_theory_says(pipeline):
    table = read_artifact(pipeline / "results" / "tables" / "gamma.csv").data
    assert len(table) == 6
    tol = 1e-6
    for row in table.itertuples():
        assert row.gamma_lti_lower <= row.gamma_opt * (1 + tol), row  # no LPV controller beats the frozen LTI optimum
        assert row.gamma_opt <= row.gamma, row  # the delivered bound is backed off from the optimum
        assert row.gamma_certified <= row.gamma * (1 + tol), row  # the controller achieves what is reported
        assert row.gamma_frozen_max <= row.gamma_certified * (1 + tol), row  # frozen gains are lower bounds
    certificates = {(r.system, r.kind): r.gamma_certified for r in table.itertuples()}
    for system in SYSTEM_NAMES:
        for kind in ("standard", "incremental"):
            cert = read_artifact(pipeline / "results" / "certificates" / system / f"{kind}.npz", stage="certificate")
            assert float(cert.data["gamma_certified"]) == certificates[system, kind]
            assert float(cert.data["gains"].max()) == pytest.approx(float(cert.data["gamma_frozen_max"]))
