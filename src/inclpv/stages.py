"""Entry points of the pipeline stages: load the config, call the science modules, write
versioned artifacts. Snakemake rules call these through ``python -m inclpv``."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .artifacts import read_artifact, write_artifact
from .config import KINDS, load_global_config, load_system

__all__ = ["embedding_stage", "embedding_table_stage", "load_generalized_plant"]


def _system(config_path: str | Path, system: str):
    settings = load_global_config(config_path)
    return settings, load_system(settings.systems_dir / f"{system}.yaml")


def embedding_stage(config_path: str | Path, system: str, kind: str, output: str | Path) -> dict:
    """Differential or standard LPV embedding and generalized plant of one system
    (paper Section IV-C, Definition 3) -> ``results/embedding/{system}/{kind}.npz``."""
    from .embedding import PathScheduling, derive_embedding
    from .plant import build_generalized_plant
    from .systems import NonlinearPlant

    if kind not in KINDS:
        raise ValueError(f"unknown controller kind {kind!r}; expected one of {KINDS}")
    settings, spec = _system(config_path, system)
    plant = NonlinearPlant.from_spec(spec)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = derive_embedding(plant, kind, settings.embedding)
    generalized = build_generalized_plant(spec, model)
    rho = PathScheduling(spec.state_symbols, model.psi, settings.embedding.quadrature_nodes)
    rng = np.random.default_rng(settings.embedding.seed)
    lo, hi = (np.array([spec.state_region[s][i] for s in spec.states]) for i in (0, 1))
    x, x_star = (lo + (hi - lo) * rng.random((40, len(lo))) for _ in range(2))
    x_star[:5] = x[:5]  # include x = x*
    rho_check = float(np.abs(rho(x, x_star) - rho.adaptive(x, x_star)).max())

    arrays = generalized.arrays() | {
        "lpv_A0": model.A0, "lpv_A": model.A, "lpv_B": model.B, "lpv_C": model.C,
        "range_min": model.range_min, "range_max": model.range_max,
        "attained_min": model.attained_min, "attained_max": model.attained_max,
    }
    info = {
        "system": system,
        "kind": kind,
        "states": list(spec.states),
        "plant_states": list(generalized.state_names),
        "scheduling": {n: str(e) for n, e in zip(model.scheduling_names, model.psi)},
        "range": {n: [float(a), float(b)] for n, a, b in zip(model.scheduling_names, model.range_min, model.range_max)},
        "attained": {n: [float(a), float(b)] for n, a, b in
                     zip(model.scheduling_names, model.attained_min, model.attained_max)},
        "range_covered": model.range_covered,
        "warnings": [str(w.message) for w in caught],
        "verification": model.verification,
        "rho_methods": dict(zip(model.scheduling_names, rho.methods)),
        "rho_vs_adaptive_quadrature_max_abs": rho_check,
        "weights": {k: {"num": list(v[0]), "den": list(v[1])} for k, v in spec.weights.items()},
    }
    config = {"system": spec.raw, "embedding": settings.raw["embedding"]}
    return write_artifact(output, arrays, stage="embedding", config=config, info=info)


def load_generalized_plant(path: str | Path):
    """The :class:`~inclpv.plant.GeneralizedPlant` stored in an embedding artifact."""
    from .plant import GeneralizedPlant

    artifact = read_artifact(path, stage="embedding")
    info = artifact.meta["info"]
    return GeneralizedPlant.from_arrays(artifact.data, info["system"], info["kind"],
                                        list(info["scheduling"]), info["plant_states"])


def embedding_table_stage(inputs, output: str | Path) -> None:
    """One row per embedding artifact: scheduling map, P, attained range, checks."""
    import pandas as pd

    rows = []
    for path in inputs:
        meta = read_artifact(path, stage="embedding").meta
        info = meta["info"]
        for name, expr in info["scheduling"].items():
            rows.append({
                "system": info["system"],
                "kind": info["kind"],
                "scheduling": name,
                "psi": expr,
                "P_min": info["range"][name][0],
                "P_max": info["range"][name][1],
                "attained_min": info["attained"][name][0],
                "attained_max": info["attained"][name][1],
                "inside_P": info["range_covered"],
                "symbolic_check": info["verification"]["symbolic"],
                "max_residual": info["verification"]["max_residual"],
                "rho_method": info["rho_methods"][name],
            })
    table = pd.DataFrame(rows)
    write_artifact(output, table, stage="tables", inputs=inputs)
    _write_renderings(table, Path(output))


def _write_renderings(table, output: Path) -> None:
    """Markdown and LaTeX renderings beside a CSV table (derived files, no sidecar)."""
    from .artifacts import _atomic_write

    _atomic_write(output.with_suffix(".md"), (table.to_markdown(index=False, floatfmt=".6g") + "\n").encode())
    _atomic_write(output.with_suffix(".tex"), table.to_latex(index=False, float_format="%.6g").encode())
