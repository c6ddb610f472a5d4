"""Installed from a wheel, the tool works from any folder: its aircraft and scenarios are in the
wheel and found there (not in the source tree).

The wheel is built from this checkout (``pip wheel``), installed without dependencies into a
fresh virtual environment whose other packages come from this environment (a ``.pth`` line:
the editable install of the checkout is not seen there), and the commands run from a folder
outside the repository.
"""

from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = [pytest.mark.slow, pytest.mark.jsbsim]


def _run(cmd: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ASV_JSBSIM_ROOT")}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=env, check=False)


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path]:
    """(bin folder of a fresh venv with the wheel installed, a work folder outside the repo)."""
    base = tmp_path_factory.mktemp("wheel")
    dist = base / "dist"
    r = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist),
              str(ROOT)], cwd=base)
    assert r.returncode == 0, r.stdout + r.stderr
    [wheel] = dist.glob("asv_jsbsim-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "asv_jsbsim/aircraft/asv/asv.xml" in names
    assert "asv_jsbsim/aircraft/asv/Systems/elevator.xml" in names
    assert "asv_jsbsim/scenarios/case1_nominal.toml" in names
    assert "asv_jsbsim/scenarios/scenario.schema.json" in names
    assert "asv_jsbsim/py.typed" in names
    assert "asv_jsbsim/validation/tolerances.toml" in names
    venv = base / "venv"
    r = _run([sys.executable, "-m", "venv", str(venv)], cwd=base)
    assert r.returncode == 0, r.stderr
    pyver = f"python{sys.version_info.major}.{sys.version_info.minor}"
    lib = venv / "lib" / pyver / "site-packages"
    (lib / "deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    r = _run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "--no-deps",
              "--no-index", str(wheel)], cwd=base)
    assert r.returncode == 0, r.stdout + r.stderr
    work = base / "work"
    work.mkdir()
    return venv / "bin", work


def test_the_wheel_imports_from_the_venv_not_the_checkout(installed):
    bindir, work = installed
    r = _run([str(bindir / "python"), "-c", "import asv_jsbsim, asv_jsbsim.resources as r; "
              "print(asv_jsbsim.__file__); print(r.jsbsim_root()); print(r.source_tree())"],
             cwd=work)
    assert r.returncode == 0, r.stderr
    module, root, tree = r.stdout.split()
    assert Path(module).is_relative_to(bindir.parent)
    assert Path(root).is_relative_to(bindir.parent) and tree == "None"


def test_scenarios_run_and_montecarlo_from_another_folder(installed):
    bindir, work = installed
    exe = str(bindir / "asv-jsbsim")
    r = _run([exe, "scenarios"], cwd=work)
    assert r.returncode == 0 and "case1_nominal" in r.stdout and "gust" in r.stdout, r.stderr
    r = _run([exe, "-q", "run", "case1_nominal", "--plant", "jsbsim", "--out", "o1",
              "--rerun", "off"], cwd=work)
    assert r.returncode == 0, r.stdout + r.stderr
    m = json.loads((work / "o1" / "metrics.json").read_text())
    assert m["plant"] == "jsbsim" and 0.03 < m["ladrc_ppc"]["av_deg"] < 0.06
    r = _run([exe, "-q", "montecarlo", "case3_montecarlo", "--runs", "3", "--out", "o2",
              "--rerun", "off"], cwd=work)
    assert r.returncode == 0, r.stdout + r.stderr
    assert json.loads((work / "o2" / "summary.json").read_text())["runs"] == 3
    r = _run([exe, "init", "mine"], cwd=work)
    assert r.returncode == 0 and (work / "mine.toml").is_file(), r.stderr
    r = _run([exe, "check", "mine.toml"], cwd=work)
    assert r.returncode == 0 and "ok" in r.stdout, r.stderr
