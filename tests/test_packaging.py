"""The package stands on its own: a wheel built from pyproject.toml carries its data
(schemas) and works installed outside the repository."""

import subprocess
import sys
import zipfile

from .conftest import ROOT


def test_the_installed_wheel_loads_configs_outside_the_repository(tmp_path):
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "-w", str(wheels), str(ROOT)], check=True, capture_output=True, text=True, cwd=tmp_path)
    (wheel,) = wheels.glob("inclpv-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "inclpv/schemas/system.schema.yaml" in names and "inclpv/schemas/config.schema.yaml" in names
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, text=True, cwd=tmp_path)
    script = ("import inclpv.config as c, pathlib, sys; "
              "assert pathlib.Path(c.__file__).is_relative_to(sys.argv[1]), c.__file__; "
              "spec = c.load_system(sys.argv[2]); print(spec.name, spec.input_names)")
    run = subprocess.run([sys.executable, "-c", script, str(site), str(ROOT / "config" / "examples" / "two_masses.yaml")],
                         capture_output=True, text=True, cwd=tmp_path, env={"PYTHONPATH": str(site), "PATH": ""})
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "two_masses ('F1', 'F2')"
