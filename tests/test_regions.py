"""Pole regions in the synthesis (Chilali & Gahinet LMI regions): the region's LMIs decide
membership exactly, and a design asked to keep its closed-loop poles in a region does so at
every scheduling point, still certified for its gamma, at a price in gamma that grows with the
region's demands. On a plant written for these tests: two carts, two forces, two measured
positions, two scheduling variables (the coupling stiffness and the damping)."""

import cvxpy as cp
import numpy as np
import pytest

from inclpv.design.analysis import certify_polytopic, closed_loop_matrices, parameter_grid
from inclpv.design.generalized_plant import GeneralizedPlant
from inclpv.design.synthesis import fixed_modes, synthesize, synthesize_at
from inclpv.errors import ConfigError, InfeasibleError
from inclpv.model.regions import PoleRegion

from .plants import two_carts_plant

# --------------------------------------------------------------------------- the region itself

DISK, HALF_PLANE, SECTOR = PoleRegion(max_modulus=10.0), PoleRegion(min_decay=2.0), PoleRegion(min_damping=0.5)


@pytest.mark.parametrize(
    "region, inside, outside",
    [
        (DISK, [-9.9, -6 + 7.9j, 0.5j], [-10.1, -6 + 8.1j]),
        (HALF_PLANE, [-2.1, -2.1 + 50j], [-1.9, -1.9 - 50j, 3.0]),
        # damping 0.5: the sector |Im s| < tan(60 deg) (-Re s)
        (SECTOR, [-1 + 1.7j, -1 - 1.7j, -100.0], [-1 + 1.8j, -1 - 1.8j, 1.0]),
    ],
)
def test_which_points_a_region_contains(region, inside, outside):
    assert region.contains(inside)
    assert all(not region.contains([s]) for s in outside)


def _with_eigenvalues(values, seed=0) -> np.ndarray:
    """A real matrix with these eigenvalues (complex ones in conjugate pairs), in random
    coordinates."""
    blocks = []
    for s in values:
        if abs(s.imag) > 0:
            blocks.append(np.array([[s.real, s.imag], [-s.imag, s.real]]))
        else:
            blocks.append(np.array([[s.real]]))
    from scipy.linalg import block_diag

    D = block_diag(*blocks)
    T = np.random.default_rng(seed).normal(size=D.shape) + 3 * np.eye(len(D))
    return T @ D @ np.linalg.inv(T)


def _lmis_feasible(region: PoleRegion, A: np.ndarray) -> bool:
    """Whether some P >= I satisfies the region's LMIs for A (Chilali & Gahinet's test)."""
    P = cp.Variable(A.shape, symmetric=True)
    constraints = [P >> np.eye(len(A))]
    for block in region.lmis(P, A.T @ P):
        constraints.append((block + block.T) / 2 << -1e-6 * np.eye(block.shape[0]))
    problem = cp.Problem(cp.Minimize(0), constraints)
    problem.solve(solver="CLARABEL")
    return problem.status == cp.OPTIMAL


@pytest.mark.parametrize(
    "region, inside, outside",
    [
        (DISK, [-9 + 0j, -5 + 8j, -1 + 0j], [-5 + 8.9j, -1 + 0j]),
        (HALF_PLANE, [-2.2 + 9j, -30 + 0j], [-1.8 + 9j, -30 + 0j]),
        (SECTOR, [-1 + 1.6j, -20 + 0j], [-1 + 1.8j, -20 + 0j]),
        (PoleRegion(max_modulus=10, min_decay=1, min_damping=0.7), [-3 + 3j, -9 + 0j], [-3 + 3.3j, -9 + 0j]),
    ],
)
def test_the_region_lmis_are_feasible_exactly_when_the_eigenvalues_lie_inside(region, inside, outside):
    """The LMI characterization (L (x) P + M (x) A'P + M' (x) PA < 0) of each region, on
    matrices whose eigenvalues lie just inside or just outside it."""
    assert _lmis_feasible(region, _with_eigenvalues(inside))
    assert not _lmis_feasible(region, _with_eigenvalues(outside))


def test_bad_regions_are_refused_with_the_reason():
    for bad, words in [
        ({"max_modulus": 0.0}, "max_modulus must be positive"),
        ({"min_damping": 1.0}, "min_damping must lie in [0, 1)"),
        ({"min_decay": -1.0}, "min_decay must be non-negative"),
        ({"max_modulus": 1.0, "min_decay": 2.0}, "empty"),
    ]:
        with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace(")", r"\)")):
            PoleRegion(**bad)
    assert PoleRegion.from_config({"nyquist_fraction": 0.5, "sampling_time": 0.005}).max_modulus == pytest.approx(
        np.pi / 0.01
    )
    with pytest.raises(ConfigError, match="needs a sampling_time"):
        PoleRegion.from_config({"nyquist_fraction": 0.5})


@pytest.mark.parametrize(
    "entry, expected",
    [
        ({"nyquist_fraction": 0.5}, PoleRegion(max_modulus=np.pi / 0.01)),
        ({"max_modulus": 100, "min_damping": 0.5}, PoleRegion(max_modulus=100, min_damping=0.5)),
        (
            {"max_modulus": 1, "min_decay": 3},
            "sampled_design.pole_region: empty: min_decay 3 is not below max_modulus 1",
        ),
        (
            {"nyquist_fraction": 0.5, "max_modulus": 3},
            "sampled_design.pole_region: give nyquist_fraction or max_modulus, not both",
        ),
        ({"min_damping": 0.5, "decay": 1}, "sampled_design.pole_region: unknown key"),
    ],
)
def test_a_system_file_gives_its_pole_region(tmp_path, entry, expected):
    """``sampled_design.pole_region`` in a system file, the Nyquist fraction of its sampling time (5 ms)."""
    import yaml

    from inclpv import ConfigError, load_system

    raw = yaml.safe_load(open("config/systems/disk.yaml"))
    (tmp_path / "disk.yaml").write_text(yaml.safe_dump({**raw, "sampled_design": {"pole_region": entry}}))
    if isinstance(expected, str):
        with pytest.raises(ConfigError, match=expected):
            load_system(tmp_path / "disk.yaml")
    else:
        design = load_system(tmp_path / "disk.yaml").sampled_design
        assert design.region.describe() == expected.describe()
        assert (
            design.weights == load_system("config/systems/disk.yaml").weights
            and design.replaced == ()
            and design.observer_decay_rate is None
        )


def test_a_nyquist_fraction_needs_the_sampling_time(tmp_path):
    import yaml

    from inclpv import ConfigError, load_system

    raw = yaml.safe_load(open("config/systems/disk.yaml"))
    raw.pop("sampling")
    raw["sampled_design"] = {"pole_region": {"nyquist_fraction": 0.5}}
    (tmp_path / "disk.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match="sampled_design.pole_region.nyquist_fraction: needs a sampling time"):
        load_system(tmp_path / "disk.yaml")


def test_a_sampled_design_replaces_only_the_weights_it_names():
    from inclpv import load_system

    spec = load_system("config/systems/disk.yaml")
    design = spec.sampled_design
    assert design.replaced == ("W2",) and design.observer_decay_rate == 30.0
    assert design.weights["W2"] == (((0.075, 3.0), (1.0, 300.0)),)
    assert all(design.weights[w] == spec.weights[w] for w in ("W1", "W3", "M"))


# --------------------------------------------------------------------------- the synthesis


@pytest.fixture(scope="module")
def carts() -> GeneralizedPlant:
    return two_carts_plant()


DECAY = PoleRegion(min_decay=0.5)
DECAY_AND_DAMPING = PoleRegion(min_decay=0.9, min_damping=0.6)


@pytest.fixture(scope="module")
def designs(carts):
    return {region: synthesize(carts, region=region) for region in (None, DECAY, DECAY_AND_DAMPING)}


def _poles_on_a_grid(plant, controller, points: int = 9) -> np.ndarray:
    grid = parameter_grid(plant.vertices.min(axis=0), plant.vertices.max(axis=0), points)
    return np.concatenate([np.linalg.eigvals(closed_loop_matrices(plant, controller, p)[0]) for p in grid])


def test_the_unconstrained_design_leaves_the_regions(carts, designs):
    poles = _poles_on_a_grid(carts, designs[None].controller)
    assert not DECAY.contains(poles) and not DECAY_AND_DAMPING.contains(poles)


@pytest.mark.parametrize("region", [DECAY, DECAY_AND_DAMPING], ids=["decay", "decay_and_damping"])
def test_a_design_in_a_region_keeps_its_poles_there_at_every_point_and_its_gamma(carts, designs, region):
    """Between the vertices too (a 9 x 9 grid of the box), and certified independently for
    its gamma (the polytopic bounded-real certificate of the closed loop)."""
    result = designs[region]
    assert region.contains(_poles_on_a_grid(carts, result.controller), tolerance=1e-9)
    certified = certify_polytopic(carts, result.controller).gamma_certified
    assert certified <= result.gamma * (1 + 1e-6)
    assert result.info["pole_region"] == region.describe()


def test_a_region_that_certifies_the_closed_loop(carts, designs):
    """The delivered loop has a common Lyapunov matrix for the region's LMIs at the vertices
    (found here from scratch), which puts the poles in the region for every p of the box."""
    controller = designs[DECAY_AND_DAMPING].controller
    P = cp.Variable((2 * carts.n_states,) * 2, symmetric=True)
    constraints = [P >> np.eye(2 * carts.n_states)]
    for vertex in carts.vertices:
        A = closed_loop_matrices(carts, controller, vertex)[0]
        for block in DECAY_AND_DAMPING.lmis(P, A.T @ P):
            constraints.append((block + block.T) / 2 << 0)
    problem = cp.Problem(cp.Minimize(0), constraints)
    problem.solve(solver="CLARABEL")
    assert problem.status == cp.OPTIMAL


def test_the_price_of_a_region_grows_with_its_demands(designs):
    gammas = [designs[r].gamma_opt for r in (None, DECAY, DECAY_AND_DAMPING)]
    assert gammas[0] < gammas[1] < gammas[2]
    assert gammas[1] > 1.02 * gammas[0]  # the decay rate is not free on this plant


def test_a_loose_region_costs_nothing(carts, designs):
    """Far beyond the unconstrained design's poles, the region's optimum is the reduced
    LMIs' optimum (two different formulations of the same problem)."""
    loose = synthesize(carts, region=PoleRegion(max_modulus=101.0))
    assert loose.gamma_opt == pytest.approx(designs[None].gamma_opt, rel=1e-4)
    assert loose.info["closed_loop_max_modulus"] < 101.0


def test_a_fixed_mode_outside_the_region_is_named(carts):
    """W1's pole at -1 is unobservable from y: no controller moves it, so a decay rate of 2
    is infeasible, and the message says which mode and state."""
    assert any(
        abs(mode + 1) < 1e-9 and why == "unobservable from y" for mode, why, _ in fixed_modes(carts, carts.vertices[0])
    )
    with pytest.raises(InfeasibleError, match=r"Re s < -2: .* s = -1\+0j .* unobservable from y"):
        synthesize(carts, region=PoleRegion(min_decay=2.0))


def test_the_paper_disk_cannot_fit_5_ms_with_its_weights(generalized):
    """W2's pole at -4000 rad/s is a closed-loop pole of every controller."""
    with pytest.raises(InfeasibleError, match=r"-4000.* W2_x0"):
        synthesize(generalized["disk", "standard"], region=PoleRegion.for_sampling(0.005))


def test_a_bound_in_the_region_below_its_optimum_is_infeasible(carts, designs):
    optimum = designs[DECAY].gamma_opt
    with pytest.raises(InfeasibleError, match="optimum there is"):
        synthesize_at(carts, 0.99 * optimum, region=DECAY)
    result = synthesize_at(carts, 1.2 * optimum, region=DECAY)
    assert result.gamma == pytest.approx(1.2 * optimum)
    assert DECAY.contains(_poles_on_a_grid(carts, result.controller, 3), tolerance=1e-9)


# --------------------------------------------------------------------------- the pipeline's tables


def _run_on_the_disk_alone(stage, tmp_path, name: str):
    """A table stage on the shipped config with the disk as its only system; its table."""
    import shutil
    from pathlib import Path

    import pandas as pd
    import yaml

    root = Path(__file__).resolve().parents[1]
    (tmp_path / "systems").mkdir()
    shutil.copy(root / "config" / "systems" / "disk.yaml", tmp_path / "systems")
    data = yaml.safe_load((root / "config" / "config.yaml").read_text())
    data["systems_dir"] = str(tmp_path / "systems")
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(data))
    stage(tmp_path / "config.yaml", tmp_path / f"{name}.csv")
    return pd.read_csv(tmp_path / f"{name}.csv")


def test_the_pole_regions_table_fits_the_disk_to_5_ms(tmp_path):
    """The stage on the disk alone: with the paper's weights the region is unreachable (W2's
    pole), with the design's weights every controller pole lies below the region's radius
    (where the unconstrained design's do not), and the region's price is gamma_opt's ratio."""
    from inclpv.workflow.stages import pole_regions_stage

    table = _run_on_the_disk_alone(pole_regions_stage, tmp_path, "pole_regions")
    assert sorted(table.kind) == ["incremental", "standard"]
    radius = np.pi / (2 * 0.005)
    for row in table.itertuples():
        assert row.region_with_system_weights == "no: the mode -4000 of W2_x0 is unobservable from y"
        assert row.fastest_loop_pole_in_region < radius and row.fastest_controller_pole_in_region < radius
        assert row.fastest_controller_pole_fitted_weights > radius  # what the region changed
        assert row.price_of_region == pytest.approx(row.gamma_opt_in_region / row.gamma_opt_fitted_weights)
        assert row.price_of_region > 1 - 1e-6
    assert (tmp_path / "pole_regions.md").is_file()


@pytest.mark.integration
def test_the_sampled_design_overshoots_in_the_twin_as_the_continuous_loop_does(tmp_path):
    """The disk at 5 ms, encoder and noise as its file says: the continuous design's
    incremental controller overshoots the first step by more than 80 %, the sampled design's
    (its region, its weights, its observer at 30/s) by less than 30 % (the continuous loop: 25 %);
    its controller poles lie below the region's radius, and every run completes."""
    from inclpv.workflow.stages import sampled_design_stage

    table = _run_on_the_disk_alone(sampled_design_stage, tmp_path, "sampled_design")
    assert (table.status == "completed").all()
    incremental = table[(table.kind == "incremental") & (table.scenario == "undisturbed")].set_index("design")
    assert incremental.overshoot_pct["continuous"] > 80 and incremental.overshoot_pct["sampled"] < 30
    assert incremental.fastest_controller_pole["sampled"] < np.pi / 0.01
    assert incremental.observer_decay_rate.tolist() == [100.0, 30.0]


@pytest.mark.integration
def test_the_sampled_design_is_an_artifact_that_the_simulation_and_the_export_take(tmp_path):
    """The disk's sampled design written as design artifacts: its certificate certifies γ and
    finds every frozen closed-loop pole inside the region (the same check finds the paper's
    design outside it, W2's pole at -4000); the simulation stage runs it, with its own observer,
    to the horizon, and the C export names it."""
    from dataclasses import asdict

    import inclpv
    from inclpv.workflow.artifacts import read_artifact
    from inclpv.workflow.stages import (
        _region_check,
        controller_code_stage,
        load_controller,
        region_design_stage,
        simulation_stage,
    )

    region_design_stage("config/config.yaml", "disk", tmp_path)
    folder = tmp_path / "region_design" / "disk"
    region = inclpv.load_system("disk").sampled_design.region
    for kind in ("standard", "incremental"):
        info = read_artifact(folder / f"{kind}_certificate.npz", stage="certificate").meta["info"]
        assert info["poles_in_region"] and info["region_violation"] < 0, info
        assert info["gamma_certified"] <= 1.05 * info["gamma"] and info["all_stable"]
        lpv, plant, meta = load_controller(folder / f"{kind}.npz")
        assert meta["info"]["pole_region"] == asdict(region)
        for v in plant.vertices:  # independently of the certificate: the loop's poles at the vertices
            assert region.contains(np.linalg.eigvals(closed_loop_matrices(plant, lpv, v)[0]))
    observer = read_artifact(folder / "observer.npz", stage="observer").meta["info"]
    assert observer["decay_rate"] == 30.0

    spec = inclpv.load_system("disk")
    model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "incremental")
    paper_plant = inclpv.build_generalized_plant(spec, model)
    paper = synthesize(paper_plant)
    outside = _region_check(paper_plant, paper.controller, asdict(region), paper_plant.vertices)
    assert not outside["poles_in_region"] and outside["region_violation"] > 0.9  # (4000 - 314) / 4000

    synthesis, gain = folder / "incremental.npz", folder / "observer.npz"
    run = tmp_path / "run.csv"
    simulation_stage("config/config.yaml", "disk", "disturbed", "incremental", synthesis, run, gain)
    assert read_artifact(run, stage="simulation").meta["info"]["status"] == "completed"
    controller_code_stage("config/config.yaml", "disk", "incremental", synthesis, tmp_path / "disk_incremental.c", gain)
    source = (tmp_path / "disk_incremental.c").read_text()
    assert (
        "incremental.npz (sha256" in source
        and f"{read_artifact(synthesis, stage='synthesis').meta['info']['gamma']:.6g}" in source
    )


def test_the_sampled_design_figure_draws_what_the_table_says():
    """One system: each undisturbed run's overshoot is a bar of that height (the sampled
    design's hatched), a stopped run an open bar marked "stopped", and the designed kinds'
    sampled-data gain over gamma the bars below."""
    import pandas as pd

    from inclpv.workflow.figures import sampled_design_figure

    rows = []
    for design, overshoot in (("continuous", 90.0), ("sampled", 25.0)):
        for kind in ("incremental", "standard", "velocity"):
            stopped = design == "continuous" and kind == "velocity"
            rows.append(
                {
                    "system": "plant",
                    "design": design,
                    "scenario": "undisturbed",
                    "kind": kind,
                    "output": "y",
                    "overshoot_pct": np.nan if stopped else overshoot + len(kind),
                    "status": "left_region" if stopped else "completed",
                    "gamma": 2.0,
                    "sampled_data_gain": (np.inf if kind == "standard" else 3.0) if design == "continuous" else 2.5,
                    "sampling_time": 0.005,
                }
            )
    fig = sampled_design_figure(pd.DataFrame(rows), {})
    top, bottom = fig.axes[0], fig.axes[1]
    filled = sorted(round(p.get_height(), 6) for p in top.patches if p.get_facecolor()[3] > 0)
    assert filled == sorted(
        [
            90.0 + len("incremental"),
            90.0 + len("standard"),
            25.0 + len("incremental"),
            25.0 + len("standard"),
            25.0 + len("velocity"),
        ]
    )
    assert sum(p.get_facecolor()[3] == 0 for p in top.patches) == 1 and [t.get_text() for t in top.texts] == ["stopped"]
    assert sorted(round(p.get_height(), 6) for p in bottom.patches if p.get_facecolor()[3] > 0) == [1.25, 1.25, 1.5]
    assert [t.get_text() for t in bottom.texts] == ["unstable"]  # the continuous standard design's
    assert sum(bool(p.get_hatch()) for p in bottom.patches) == 2


def test_the_pole_region_study_runs_from_a_script_and_keeps_its_designs():
    """The study without Snakemake, on the shipped Duffing file: each row is its designs'
    numbers (the region's price is their gamma_opt ratio; the region holds the in-region
    design's closed-loop poles at the vertices), and the designs come back as objects."""
    import inclpv
    from inclpv.design.analysis import closed_loop_matrices
    from inclpv.studies.pole_regions import pole_region_study

    spec = inclpv.load_system("duffing")
    study = pole_region_study([spec])
    frame = study.to_frame()
    assert list(frame.kind) == ["incremental", "standard"] and len(study.designs) == 2
    for design, row in zip(study.designs, frame.itertuples(), strict=True):
        assert row.price_of_region == design.in_region.gamma_opt / design.on_fitted.gamma_opt
        assert row.gamma_opt == design.on_system.gamma_opt
        for v in design.fitted.vertices:
            poles = np.linalg.eigvals(closed_loop_matrices(design.fitted, design.in_region.controller, v)[0])
            assert spec.sampled_design.region.contains(poles, tolerance=1e-6)
        assert row.region_with_system_weights.startswith("no: the mode -5e+04 of W2_x0")
    with pytest.raises(inclpv.ConfigError, match="no system given"):
        pole_region_study([])
