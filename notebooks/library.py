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
# # Change a weight or a scenario, and compare
#
# The pipeline's stages are functions of the `inclpv` package; this notebook calls them
# directly (no YAML edit, no Snakemake) to ask two what-if questions about the Duffing
# oscillator: what a heavier control weight W2 does to gamma and to the response, and how
# the incremental controller copes with twice the paper's input disturbance.

# %%
import dataclasses
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

import inclpv


def design(spec):
    """The incremental controller of a system: embedding, synthesis, certificate, observer."""
    plant = inclpv.NonlinearPlant.from_spec(spec)
    model = inclpv.derive_embedding(plant, "incremental")
    generalized = inclpv.build_generalized_plant(spec, model)
    result = inclpv.synthesize(generalized)
    certified = inclpv.certify_polytopic(generalized, result.controller).gamma_certified
    observer = inclpv.design_observer(model, spec.static_W3(), spec.observer_decay_rate)
    return result, certified, observer


def run(spec, result, observer, scenario):
    loop = inclpv.build_closed_loop(spec, "incremental", result.controller, scenario, observer.L)
    frame, info = inclpv.simulate(loop)
    metrics = inclpv.run_metrics(frame, scenario.reference, scenario.horizon, {}, scenario.saturation)
    return frame, metrics


# cvxpy says "Solution may be inaccurate" on some solves; the synthesis checks every point it
# keeps (eigenvalues of the LMIs, the certificate its own), so the warning is silenced here
warnings.filterwarnings("ignore", message="Solution may be inaccurate")
ROOT = Path.cwd() if (Path.cwd() / "config").exists() else Path.cwd().parent  # the kernel may start in notebooks/
spec = inclpv.load_system(ROOT / "config" / "systems" / "duffing.yaml")
spec.weights["W2"]

# %% [markdown]
# ## A heavier control weight
# W2 penalises the control input; doubling it asks for a gentler input, paid for in gamma.
# What to look for: a larger gamma and a slower, smaller input.

# %%
heavier = dataclasses.replace(
    spec, weights=spec.weights | {"W2": tuple((tuple(2 * c for c in num), den) for num, den in spec.weights["W2"])}
)
designs = {"paper's W2": (spec, *design(spec)), "2 x W2": (heavier, *design(heavier))}
scenario = spec.scenarios["disturbed"]
rows, frames = [], {}
for label, (s, result, certified, observer) in designs.items():
    frames[label], metrics = run(s, result, observer, scenario)
    rows.append(
        {
            "design": label,
            "gamma_opt": result.gamma_opt,
            "gamma_certified": certified,
            "overshoot_pct": metrics["overshoot_pct"],
            "settling_time": metrics["settling_time"],
            "peak |u|": float(frames[label]["u"].abs().max()),
        }
    )
pd.DataFrame(rows)

# %%
fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), constrained_layout=True)
for label, frame in frames.items():
    a.plot(frame["t"], frame["y"], label=label)
    b.plot(frame["t"], frame["u"], label=label)
a.plot(frame["t"], frame["r"], "k--", lw=0.8, label="reference")
a.set_ylabel("q [m]")
b.set_ylabel("u [N]")
b.set_xlabel("t [s]")
a.legend()

# %% [markdown]
# ## Twice the paper's input disturbance
# The same controller (the paper's weights); the scenario changed in Python. What to look
# for: the estimate d_hat follows the larger d_i and the output still settles on each step.

# %%
result, certified, observer = designs["paper's W2"][1:]
doubled = dataclasses.replace(scenario, disturbance=tuple(2 * d for d in scenario.disturbance))
comparison = {}
for label, sc in (("d_i as in the paper", scenario), ("2 x d_i", doubled)):
    frame, metrics = run(spec, result, observer, sc)
    comparison[label] = frame
    print(
        f"{label}: d_i = {sc.disturbance[0]:.3g}, settled on every step: {metrics['settled_all_steps']}, "
        f"largest error at a segment's end {metrics['max_segment_end_error']:.2e}, "
        f"final d_hat {frame['d_hat'].iloc[-1]:.4g}"
    )
fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), constrained_layout=True)
for label, frame in comparison.items():
    a.plot(frame["t"], frame["y"], label=label)
    b.plot(frame["t"], frame["d_hat"], label=label)
a.set_ylabel("q [m]")
b.set_ylabel("d_hat")
b.set_xlabel("t [s]")
a.legend()
