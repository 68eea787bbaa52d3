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
# # Synthesis and certificates
#
# Reads the synthesis and certificate artifacts (run `snakemake --cores 2` first);
# recomputes nothing. The gain table against the paper, the solver record of one
# controller, and the frozen-parameter closed-loop gains over P against gamma.

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from inclpv.workflow.artifacts import read_artifact
from inclpv.workflow.stages import load_controller

# the repository root: the working directory, or its parent when the kernel starts in notebooks/
ROOT = Path.cwd() if (Path.cwd() / "results").exists() else Path.cwd().parent
RESULTS = ROOT / "results"

# %% [markdown]
# ## The gain table

# %%
gamma = read_artifact(RESULTS / "tables" / "gamma.csv").data
gamma[["system", "kind", "gamma_opt", "gamma", "gamma_certified", "gamma_frozen_max", "gamma_lti_lower", "gamma_paper"]]

# %% [markdown]
# ## One controller: the solver record and the controller poles at the vertices

# %%
controller, plant, meta = load_controller(RESULTS / "synthesis" / "duffing" / "incremental.npz")
info = meta["info"]
print("gamma history:", np.round(info["gamma_history"], 6))
print("statuses:", info["statuses"])
print(f"cond(I - XY) = {info['cond_I_minus_XY']:.3g}, fastest controller pole {info['fastest_controller_pole']:.4g}")
for vertex, sys in zip(controller.vertices, controller.vertex_systems()):
    print("p =", vertex, "controller poles:", np.round(np.sort_complex(sys.poles()), 2))

# %% [markdown]
# ## Frozen-parameter closed-loop gains over P

# %%
fig, axes = plt.subplots(1, 3, figsize=(12, 3.2), constrained_layout=True)
for ax, system in zip(axes, ("duffing", "disk", "scorletti")):
    for kind, color in (("standard", "tab:blue"), ("incremental", "tab:orange")):
        data = read_artifact(RESULTS / "certificates" / system / f"{kind}.npz").data
        ax.plot(data["grid"][:, 0], data["gains"], color=color, label=f"{kind} frozen")
        ax.axhline(float(data["gamma"]), color=color, ls="--", lw=0.8)
    ax.set_title(system)
    ax.set_xlabel("p")
axes[0].set_ylabel("frozen closed-loop H-inf norm")
axes[0].legend()
