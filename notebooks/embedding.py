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

from inclpv.artifacts import read_artifact
from inclpv.stages import load_generalized_plant

RESULTS = Path("results") if Path("results").exists() else Path("..") / "results"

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
        rows.append({"system": plant.system, "kind": plant.kind, "p": vertex.tolist(),
                     "poles": np.round(poles, 3).tolist()})
pd.DataFrame(rows)
