#!/usr/bin/env bash
# JupyterLab on 127.0.0.1 in the repository root (make lab). The jupytext py:percent files
# of notebooks/ open as notebooks on a double click (workflow/jupyter/overrides.json sets
# Jupytext Notebook as the default viewer of .py files; "Open With > Editor" still edits them
# as text); no .ipynb is paired unless asked (File > Jupytext > Pair). Extra arguments go to
# jupyter lab (e.g. --port 8890). INCLPV_BIN: the environment's bin folder (default .venv/bin).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${INCLPV_BIN:-$root/.venv/bin}"
settings="$("$bin/python" -c 'import sys; print(sys.prefix)')/share/jupyter/lab/settings"
mkdir -p "$settings"
cp "$root/workflow/jupyter/overrides.json" "$settings/overrides.json"
# the pipeline's numerical kernels in every kernel this server starts (inclpv.workflow.reproducibility)
while IFS='=' read -r name value; do
    [ -n "${!name:-}" ] || export "$name=$value"
done < <("$bin/python" -c 'from inclpv.workflow.reproducibility import PINNED_ENVIRONMENT as p; print("\n".join(f"{k}={v}" for k, v in p.items()))')
root_flag=()
[ "$(id -u)" = 0 ] && root_flag=(--allow-root)  # as root (CI, containers) Jupyter asks for it explicitly
exec "$bin/jupyter" lab --ip=127.0.0.1 --no-browser --ServerApp.root_dir="$root" "${root_flag[@]}" "$@"
