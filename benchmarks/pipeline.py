"""Benchmark of the whole pipeline on this machine (prints figures; not a test).

In a fresh copy of the repository: the full replication from an empty results/, a no-op
rerun, and the rebuild of one figure after changing a plotting option (figures.dpi), each
timed as a `snakemake --cores 2` command; then the time per rule from Snakemake's
benchmark records and job logs.

    python benchmarks/pipeline.py
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def snakemake(workdir: Path, *args) -> float:
    start = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": str(workdir / "src")}
    subprocess.run([sys.executable, "-m", "snakemake", *args, "--cores", "2", "--quiet"], cwd=workdir, env=env,
                   check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        for item in ("Snakefile", "workflow", "config", "src"):
            source = ROOT / item
            (shutil.copytree if source.is_dir() else shutil.copy2)(source, workdir / item)
        full = snakemake(workdir)
        noop = snakemake(workdir)
        config = workdir / "config" / "config.yaml"
        config.write_text(config.read_text().replace("dpi: 200", "dpi: 150"))
        one = snakemake(workdir, "duffing_disturbed")
        print(f"full replication from an empty results/: {full:6.1f} s   (target <= 60 s)")
        print(f"no-op rerun:                             {noop:6.1f} s   (target <= 5 s)")
        print(f"one figure after a plotting option:      {one:6.1f} s   (target <= 10 s)")
        print("\nwall seconds per job (Snakemake benchmark records):")
        for tsv in sorted((workdir / "results" / "benchmarks").rglob("*.tsv")):
            seconds = float(tsv.read_text().splitlines()[1].split("\t")[0])
            print(f"  {seconds:6.2f}  {tsv.relative_to(workdir / 'results' / 'benchmarks')}")
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import inclpv.stages, inclpv.synthesis, inclpv.simulation"],
                       check=True, env={**os.environ, "PYTHONPATH": str(workdir / "src")})
        print(f"\nimports of one synthesis or simulation job (python start-up included): "
              f"{time.perf_counter() - start:.2f} s")


if __name__ == "__main__":
    main()
