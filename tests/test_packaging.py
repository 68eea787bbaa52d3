"""The package stands on its own: a wheel built from pyproject.toml carries its data
(schemas) and works installed outside the repository."""

import subprocess
import sys
import zipfile

from .conftest import ROOT


import pytest


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel built from pyproject.toml, installed into a folder outside the repository."""
    import shutil

    tmp_path = tmp_path_factory.mktemp("wheel")
    source, wheels, site = tmp_path / "source", tmp_path / "wheels", tmp_path / "site"
    source.mkdir()  # build from a copy: setuptools writes build/ and *.egg-info beside the sources
    shutil.copy2(ROOT / "pyproject.toml", source)
    shutil.copy2(ROOT / "README.md", source)
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "-w", str(wheels), str(source)], check=True, capture_output=True, text=True, cwd=tmp_path)
    (wheel,) = wheels.glob("inclpv-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "inclpv/schemas/system.schema.yaml" in names and "inclpv/schemas/config.schema.yaml" in names
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, text=True, cwd=tmp_path)
    return site


def _run(site, tmp_path, *args):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=tmp_path,
                          env={"PYTHONPATH": str(site), "PATH": "", "HOME": str(tmp_path)})


def test_the_installed_wheel_loads_configs_outside_the_repository(installed, tmp_path):
    site = installed
    script = ("import inclpv.config as c, pathlib, sys; "
              "assert pathlib.Path(c.__file__).is_relative_to(sys.argv[1]), c.__file__; "
              "spec = c.load_system(sys.argv[2]); print(spec.name, spec.input_names)")
    run = _run(site, tmp_path, "-c", script, str(site), str(ROOT / "config" / "examples" / "two_masses.yaml"))
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "two_masses ('F1', 'F2')"


def test_the_readme_library_example_runs_against_the_wheel(installed, tmp_path):
    """The first python block of the README's `## Use as a library`, as a script in an empty
    folder: it designs, certifies and simulates, and the loop tracks."""
    import re

    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Use as a library"):]
    block = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    script = tmp_path / "example.py"
    script.write_text(block)
    run = _run(installed, tmp_path, "-W", "ignore", str(script))
    assert run.returncode == 0, run.stderr
    gains, tracking = run.stdout.strip().splitlines()
    values = dict(item.split(" = ") for item in gains.split(", "))
    assert float(values["gamma_opt"]) <= float(values["gamma"]) and float(values["certified"]) <= float(values["gamma"])
    assert tracking.startswith("run completed: |y - r| <= ")
    assert float(tracking.split("<= ")[1].split()[0]) < 1e-3  # tracks the 0.8 rad step under the disturbance
    assert tracking.endswith("d_hat -> 4.0000")  # the observer found d_i
