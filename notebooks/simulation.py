# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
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

from inclpv.artifacts import read_artifact

RESULTS = Path("results") if Path("results").exists() else Path("..") / "results"

# %% [markdown]
# ## The metrics table

# %%
metrics = read_artifact(RESULTS / "tables" / "metrics.csv").data
metrics[["system", "scenario", "kind", "overshoot_pct", "settling_time", "oscillation_p2p",
         "max_segment_oscillation_p2p", "u_plant_deviation"]]

# %% [markdown]
# ## The disk with the 50 V input disturbance: output, plant input and the estimate d_hat

# %%
runs = {kind: read_artifact(RESULTS / "simulation" / "disk" / "disturbed" / f"{kind}.csv").data
        for kind in ("standard", "incremental")}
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
