"""``asv-jsbsim export``: the stock JSBSim CLI flies an exported scenario with no asv_jsbsim
(the loop inside JSBSim), and its CSV, scored by the project's metrics, reproduces the
project's own JSBSim flights."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.errors import JSBSimError, UsageError
from asv_jsbsim.resources import scenario_dir
from asv_jsbsim.scenario.build import PlantOptions, fly
from asv_jsbsim.scenario.load import find_scenario, load_scenario
from asv_jsbsim.studies.export import export_scenario, run_stock_cli, score_csv

pytestmark = pytest.mark.jsbsim


def _scenario(name: str):
    return load_scenario(find_scenario(name))


@pytest.fixture(scope="module")
def case1_export(tmp_path_factory):
    sc = _scenario("case1_nominal")
    exp = export_scenario(sc, "ladrc_ppc", tmp_path_factory.mktemp("export") / "case1")
    return sc, exp, score_csv(run_stock_cli(exp), exp)


def test_stock_cli_reproduces_the_projects_case1_metrics(case1_export):
    sc, _, (metrics, inside) = case1_export
    stock = metrics.to_dict()
    for loop in ("jsbsim", "python"):
        own = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop=loop), record=False)
        ref = own.metrics.to_dict()
        for k in ("av_deg", "sd_deg", "acc_deg2_s"):
            assert stock[k] == pytest.approx(ref[k], rel=0.01), (loop, k)
    # the CSV's 10 significant digits against the sums accumulated inside JSBSim
    assert stock["av_deg"] == pytest.approx(inside["av_deg"], rel=1e-8)
    assert stock["acc_deg2_s"] == pytest.approx(inside["acc_deg2_s"], rel=1e-8)


def test_the_script_refuses_the_cli_default_rate(case1_export):
    _, exp, _ = case1_export
    cmd = exp.command(str(run_stock_cli.__globals__["_python_dir"]()) + "/jsbsim")[:-2]
    res = subprocess.run([*cmd, "--nohighlight"], cwd=exp.folder, capture_output=True,
                         text=True, timeout=120)
    assert "simulation-rate 1000" in res.stdout + res.stderr
    with pytest.raises(JSBSimError, match="samples"):
        score_csv(exp.folder / exp.csv_name, exp)


def test_export_of_events_and_a_doublet_flies(tmp_path):
    """Case 2 (perturbations, the Δ2 event) and the doublet (a generated command system): the
    stock CLI's metrics equal the project's loop inside JSBSim."""
    for name in ("case2_perturbed", "doublet"):
        sc = _scenario(name)
        exp = export_scenario(sc, "ladrc_ppc", tmp_path / name)
        stock = score_csv(run_stock_cli(exp), exp)[0].to_dict()
        own = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"),
                  record=False).metrics.to_dict()
        for k in ("av_deg", "sd_deg", "acc_deg2_s"):
            assert stock[k] == pytest.approx(own[k], rel=1e-6), (name, k)


def test_cli_export_writes_a_jsbsim_root(tmp_path, capsys):
    out = tmp_path / "x"
    assert main(["export", "case1_nominal", "--out", str(out)]) == 0
    assert "--simulation-rate 1000" in capsys.readouterr().out
    for f in ("scripts/case1_nominal.xml", "scripts/case1_nominal_output.xml", "export.json",
              "aircraft/asv/asv.xml", "aircraft/asv/ic_case1_nominal.xml"):
        assert (out / f).is_file(), f
    assert main(["export", "noisy_sensor", "--out", str(tmp_path / "y")]) == 2


def _awkward_toml(tmp_path: Path, **fields) -> Path:
    """A short case 1 whose name holds '--' and whose description holds XML's & and <."""
    f = tmp_path / "awkward.toml"
    text = (scenario_dir() / "case1_nominal.toml").read_text(encoding="utf-8")
    fields = {"name": '"a--b"', "description": '"pitch < 5 & more --> \\u0001"',
              "duration_s": "0.2"} | fields
    for key, value in fields.items():
        text = re.sub(rf"(?m)^{key} = .*$", lambda _, k=key, v=value: f"{k} = {v}", text, count=1)
    f.write_text(text, encoding="utf-8")
    return f


def test_export_escapes_names_and_descriptions(tmp_path, monkeypatch, capsys):
    """Every XML file is well formed, the description survives, and the stock CLI flies it
    (given as a path relative to the current folder, not the export folder)."""
    f = _awkward_toml(tmp_path)
    monkeypatch.chdir(tmp_path)
    exe = Path(sys.executable).parent / "jsbsim"
    rel = os.path.relpath(exe, tmp_path)
    assert os.sep in rel and not Path(rel).is_absolute()
    assert main(["export", str(f), "--out", "ex", "--run", "--jsbsim", rel]) == 0
    out = tmp_path / "ex"
    xml = sorted(out.rglob("*.xml"))
    assert len(xml) > 3
    for p in xml:
        ET.parse(p)  # raises on a malformed file
    root = ET.parse(out / "scripts" / "a--b.xml").getroot()
    assert root.find("description").text == "pitch < 5 & more -->  "
    assert (out / "score.json").is_file() and "av_deg" in capsys.readouterr().out


def test_export_into_an_earlier_export(tmp_path, capsys):
    """Without --overwrite: refused (exit 2, naming --overwrite); with it: a clean replacement
    of the aircraft copy and scripts, no stale CSV or score."""
    f, out = _awkward_toml(tmp_path, name='"again"', description='"plain"'), tmp_path / "ex"
    assert main(["export", str(f), "--out", str(out), "--run"]) == 0
    capsys.readouterr()
    assert main(["export", str(f), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    (out / "aircraft" / "asv" / "stale.xml").write_text("<x/>")
    assert main(["export", str(f), "--out", str(out), "--overwrite"]) == 0
    assert not (out / "aircraft" / "asv" / "stale.xml").exists()
    assert not (out / "score.json").exists() and not (out / "again.csv").exists()
    assert (out / "aircraft" / "asv" / "ic_again.xml").is_file()
    assert (out / "scripts" / "again.xml").is_file()
    assert not [p for p in out.rglob("*") if p.name.endswith(".partial")]
    assert main(["export", str(f), "--out", str(out), "--overwrite", "--run"]) == 0
    assert (out / "score.json").is_file()


def test_run_stock_cli_flags(tmp_path, monkeypatch):
    """--jsbsim relative to the current folder; a missing or non-executable one is a usage
    error; a CLI that outlives the timeout is stopped and reported (exit 2 from the command
    line), not an uncaught TimeoutExpired."""
    sc = load_scenario(_awkward_toml(tmp_path, name='"plain"', description='""'))
    exp = export_scenario(sc, "ladrc_ppc", tmp_path / "ex")
    monkeypatch.chdir(tmp_path)
    rel = os.path.relpath(Path(sys.executable).parent / "jsbsim", tmp_path)
    assert run_stock_cli(exp, rel) == exp.folder / "plain.csv"
    with pytest.raises(UsageError, match="not an executable"):
        run_stock_cli(exp, str(tmp_path / "nothing"))
    plain = tmp_path / "plain"
    plain.write_text("#!/bin/sh\n")
    with pytest.raises(UsageError, match="not an executable"):
        run_stock_cli(exp, str(plain))
    slow = tmp_path / "bin" / "jsbsim"
    slow.parent.mkdir()
    slow.write_text("#!/bin/sh\nsleep 30 &\nexec sleep 30\n")
    slow.chmod(0o755)
    t0 = time.monotonic()
    with pytest.raises(JSBSimError, match=r"timeout of 0\.5 s"):
        run_stock_cli(exp, str(slow), timeout_s=0.5)
    assert time.monotonic() - t0 < 10


def test_an_export_onto_its_own_aircraft_root_is_refused(tmp_path, capsys, monkeypatch):
    """--out at the JSBSim root that holds the source aircraft: the copy would replace it."""
    import shutil

    from asv_jsbsim.resources import ROOT_ENV, jsbsim_root

    monkeypatch.setenv(ROOT_ENV, str(jsbsim_root()))  # (--aircraft-root sets it; undone after)

    shutil.copytree(jsbsim_root() / "aircraft" / "asv", tmp_path / "aircraft" / "asv")
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert main(["--aircraft-root", str(tmp_path), "export", "case1_nominal", "--out",
                 str(tmp_path), "--overwrite"]) == 2
    assert "would overwrite its source aircraft" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


def test_export_run_with_a_bad_stock_cli_writes_nothing(tmp_path, capsys):
    """--jsbsim is checked before the export is written (it was written, then refused)."""
    out = tmp_path / "ex"
    assert main(["export", "case1_nominal", "--run", "--jsbsim", str(tmp_path / "nope"),
                 "--out", str(out)]) == 2
    assert "not an executable" in capsys.readouterr().err and not out.exists()
