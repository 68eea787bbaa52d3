# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Simulations
#
# Reads the simulation artifacts and the metrics table (run `snakemake --cores 2` first);
# recomputes nothing.

# %%
from pathlib import Path

import matplotlib.pyplot as plt

from inclpv.workflow.artifacts import read_artifact

# the repository root: the working directory, or its parent when the kernel starts in notebooks/
ROOT = Path.cwd() if (Path.cwd() / "results").exists() else Path.cwd().parent
RESULTS = ROOT / "results"

# %% [markdown]
# ## The metrics table
# What to look for: the incremental controller's overshoot and settling are the same with and
# without the disturbance; the standard one's are not (its oscillation_p2p grows by orders).

# %%
metrics = read_artifact(RESULTS / "tables" / "metrics.csv").data
metrics[
    [
        "system",
        "scenario",
        "kind",
        "overshoot_pct",
        "settling_time",
        "oscillation_p2p",
        "max_segment_oscillation_p2p",
        "u_plant_deviation",
    ]
]

# %% [markdown]
# ## The disk with the 50 V input disturbance: output, plant input and the estimate d_hat

# %%
runs = {
    kind: read_artifact(RESULTS / "simulation" / "disk" / "disturbed" / f"{kind}.csv").data
    for kind in ("standard", "incremental")
}
fig, (a, b, c) = plt.subplots(3, 1, sharex=True, figsize=(8, 6), constrained_layout=True)
for kind, frame in runs.items():
    a.plot(frame["t"], frame["y"], label=kind)
    b.plot(frame["t"], frame["u_plant"], label=kind)
a.plot(runs["standard"]["t"], runs["standard"]["r"], "k--", lw=0.8, label="reference")
c.plot(runs["incremental"]["t"], runs["incremental"]["d_hat"], label="d_hat (incremental)")
a.set_ylabel("theta [rad]")
b.set_ylabel("V [V]")
c.set_ylabel("d_hat")
c.set_xlabel("t [s]")
a.legend()

# %% [markdown]
# What to look for: the incremental controller's plant input is the undisturbed one shifted by
# the disturbance, and d_hat converges to d_i within a second.

# %% [markdown]
# ## The scheduling trajectories against P
# The scheduling table lists the range of every p = psi(x) and rho = rho(x, x*) of every run;
# the figure shows the Duffing runs, where q^2 must stay in [0, 2].

# %%
from IPython.display import display

scheduling = read_artifact(RESULTS / "tables" / "scheduling.csv").data
display(scheduling)
fig, ax = plt.subplots(figsize=(8, 3), constrained_layout=True)
for scenario in ("undisturbed", "disturbed"):
    for kind in ("standard", "incremental"):
        frame = read_artifact(RESULTS / "simulation" / "duffing" / scenario / f"{kind}.csv").data
        ax.plot(frame["t"], frame["p"], label=f"{kind}, {scenario}: p")
        if frame["rho"].notna().any():
            ax.plot(frame["t"], frame["rho"], ls=":", label=f"{kind}, {scenario}: rho")
ax.axhspan(0, 2, color="0.9", zorder=0)
ax.set_xlabel("t [s]")
ax.set_ylabel("q^2 (P shaded)")
ax.legend(fontsize=7, ncol=2)
