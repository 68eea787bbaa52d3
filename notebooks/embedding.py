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
# # Embeddings and generalized plants
#
# Reads the artifacts of the embedding stage (`snakemake --cores 2` first); recomputes
# nothing. For each system: the scheduling map psi, the range P against what psi attains
# on the state region, and the frozen-parameter generalized plant at the vertices of P.
# Open with `jupytext --to notebook notebooks/embedding.py` or run as a script.

# %%
from pathlib import Path

import numpy as np
import pandas as pd

from inclpv.workflow.artifacts import read_artifact
from inclpv.workflow.stages import load_generalized_plant

# the repository root: the working directory, or its parent when the kernel starts in notebooks/
ROOT = Path.cwd() if (Path.cwd() / "results").exists() else Path.cwd().parent
RESULTS = ROOT / "results"

# %% [markdown]
# ## The embedding table

# %%
table = read_artifact(RESULTS / "tables" / "embedding.csv").data
table[["system", "kind", "psi", "P_min", "P_max", "attained_min", "attained_max", "inside_P"]]

# %% [markdown]
# ## The generalized plants at the vertices of P
# Poles of the open-loop generalized plant at each vertex (the integrator of M is at 0).

# %%
rows = []
for path in sorted((RESULTS / "embedding").glob("*/*.npz")):
    plant = load_generalized_plant(path)
    for vertex, sys in zip(plant.vertices, plant.vertex_systems()):
        poles = np.sort_complex(sys.poles())
        rows.append(
            {"system": plant.system, "kind": plant.kind, "p": vertex.tolist(), "poles": np.round(poles, 3).tolist()}
        )
pd.DataFrame(rows)

# %% [markdown]
# ## psi over the state region, against P
# What to look for: the curves (psi on a grid of each state, the others at the centre of the
# region) stay between the dashed bounds of P; the table above says whether the whole
# region does (Scorletti's standard embedding leaves P slightly, which its config allows).

# %%
import matplotlib.pyplot as plt
import sympy as sp

from inclpv.workflow.config import load_system

fig, axes = plt.subplots(1, 3, figsize=(12, 3.2), constrained_layout=True)
for ax, system in zip(axes, ("duffing", "disk", "scorletti")):
    spec = load_system(ROOT / "config" / "systems" / f"{system}.yaml")
    lo, hi = spec.region_bounds()
    for kind, color in (("incremental", "tab:orange"), ("standard", "tab:blue")):
        embedding = spec.embeddings[kind]
        for name, expr in embedding.scheduling.items():
            j = next(k for k, s in enumerate(spec.state_symbols) if s in expr.free_symbols)
            grid = np.linspace(lo[j], hi[j], 401)
            centre = {s: 0.5 * (a + b) for s, a, b in zip(spec.state_symbols, lo, hi)}
            f = sp.lambdify(
                spec.state_symbols[j], expr.subs({s: v for s, v in centre.items() if s != spec.state_symbols[j]})
            )
            ax.plot(grid, np.broadcast_to(f(grid), grid.shape), color=color, label=f"{kind}: {name} = {expr}")
            for bound in embedding.range[name]:
                ax.axhline(bound, color=color, ls="--", lw=0.8)
            ax.set_xlabel(str(spec.state_symbols[j]))
    ax.set_title(system)
    ax.legend(fontsize=7)
axes[0].set_ylabel("psi(x) and the bounds of P")
