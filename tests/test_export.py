"""``asv-jsbsim export``: the stock JSBSim CLI flies an exported scenario with no asv_jsbsim
(the loop inside JSBSim), and its CSV, scored by the project's metrics, reproduces the
project's own JSBSim flights."""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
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
from asv_jsbsim.studies.export import CSV_COLUMNS, export_scenario, run_stock_cli, score_csv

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
    of the aircraft copy and scripts, no stale CSV or score. Another command's --overwrite
    removes the export's files, and keeps a file the user added to its copy."""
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
    short = tmp_path / "short.toml"
    short.write_text('name = "short"\nduration_s = 0.2\n')
    run = ["run", str(short), "--plant", "reduced", "--rerun", "off", "--out", str(out)]
    capsys.readouterr()
    assert main(run) == 2  # another command's results in an export: refused (they mixed)
    assert "already holds results (export.json)" in capsys.readouterr().err
    (out / "aircraft" / "asv" / "Systems" / "mine.xml").write_text("<mine/>")  # the user's
    assert main([*run, "--overwrite"]) == 0  # replaces the export's files, its copy's too
    assert not (out / "export.json").exists() and not (out / "scripts").exists()
    assert sorted(p.relative_to(out).as_posix() for p in (out / "aircraft").rglob("*")) == [
        "aircraft/asv", "aircraft/asv/Systems", "aircraft/asv/Systems/mine.xml"]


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


def _cli_export(tmp_path: Path, name: str, *args: str, **fields) -> Path:
    """``export`` of a short case 1 named ``name`` into tmp_path/ex (exit 0 asserted)."""
    f = _awkward_toml(tmp_path, name=f'"{name}"', description='"plain"', **fields)
    out = tmp_path / "ex"
    assert main(["export", str(f), "--out", str(out), *args]) == 0
    return out


def _own(sc, controller: str):
    return fly(sc, controller, PlantOptions(kind="jsbsim", loop="jsbsim"), record=False).metrics


def test_the_funnel_counters_are_the_stock_clis(tmp_path):
    """λ clamps and funnel yields in score.json are counted inside the stock CLI's flight
    (they were always 0): the printed gain clamps and yields, as in the tool's own flight."""
    out = tmp_path / "ex"
    assert main(["export", "case1_nominal", "--controller", "ladrc_ppc_printed_gain", "--run",
                 "--out", str(out)]) == 0
    got = json.loads((out / "score.json").read_text())["metrics"]
    own = _own(_scenario("case1_nominal"), "ladrc_ppc_printed_gain")
    assert own.clamp_samples > 100 and own.yield_samples > 10
    assert (got["lambda_clamp_samples"], got["funnel_yield_samples"]) == (
        own.clamp_samples, own.yield_samples)


def test_the_rotational_integrators_are_flown(tmp_path):
    """plant.rotational_integrators reach the script: the stock CLI's metrics equal the tool's
    own flight with them, which differ from JSBSim's default integrators."""
    f = tmp_path / "integ.toml"
    text = (scenario_dir() / "case1_nominal.toml").read_text(encoding="utf-8")
    text = text.replace("duration_s = 4.0", "duration_s = 1.0")
    f.write_text(text.replace("[plant]\n", "[plant]\nrotational_integrators = [5, 5]\n"))
    sc = load_scenario(f)
    exp = export_scenario(sc, "ladrc_ppc", tmp_path / "ex")
    stock = score_csv(run_stock_cli(exp), exp)[0].to_dict()
    own = _own(sc, "ladrc_ppc").to_dict()
    plain = _own(sc.model_copy(update={"plant": sc.plant.model_copy(
        update={"rotational_integrators": None})}), "ladrc_ppc").to_dict()
    for k in ("av_deg", "sd_deg", "acc_deg2_s"):
        assert stock[k] == pytest.approx(own[k], rel=1e-8), k
    assert abs(own["acc_deg2_s"] / plain["acc_deg2_s"] - 1) > 1e-3


def test_the_fin_limits_hold_in_the_stock_clis_trim(tmp_path):
    """A scenario's fin limits are set before the trim, as in the tool's plant: the stock
    CLI's trim elevator and ACC agree to ~1e-9 (they were 3e-5 off, set after the trim)."""
    sc = _scenario("actuator_saturation")
    exp = export_scenario(sc, "ladrc_ppc", tmp_path / "ex")
    metrics, inside = score_csv(run_stock_cli(exp), exp)
    trim = json.loads((exp.folder / "export.json").read_text())["trim_elevator_deg"]
    assert inside["trim_elevator_deg"] == pytest.approx(trim, abs=1e-8)
    own = _own(sc, "ladrc_ppc")
    assert metrics.acc_deg2_s == pytest.approx(own.acc_deg2_s, rel=1e-8)
    assert metrics.av_deg == pytest.approx(own.av_deg, rel=1e-8)


@pytest.mark.parametrize("name", ["v1.2-test", "a..b", "x.xml"])
def test_a_name_with_dots_flies(tmp_path, name):
    """JSBSim takes what follows a '.' in a file name as its extension: the reset file is
    named with its .xml, and the stock CLI flies every name the schema allows."""
    out = _cli_export(tmp_path, name, "--run")
    assert "av_deg" in json.loads((out / "score.json").read_text())["metrics"]
    assert (out / f"{name}.csv").is_file()


def _fake_cli(tmp_path: Path, body: str) -> Path:
    exe = tmp_path / "fake" / "jsbsim"
    exe.parent.mkdir(exist_ok=True)
    exe.write_text("#!/bin/sh\n" + body)
    exe.chmod(0o755)
    return exe


def test_a_failing_stock_cli_reports_its_message_not_a_traceback(tmp_path):
    sc = load_scenario(_awkward_toml(tmp_path, name='"plain"', description='""'))
    exp = export_scenario(sc, "ladrc_ppc", tmp_path / "ex")
    exe = _fake_cli(tmp_path, """cat >&2 <<'E'
Traceback (most recent call last):
  File "/venv/bin/jsbsim", line 8, in <module>
    sys.exit(main())
  File "_jsbsim.pyx", line 1969, in _jsbsim.FGFDMExec.load_script
_jsbsim.LogExceptionError: File: Path "./aircraft/asv/ic_x" could not be read.
E
exit 1
""")
    with pytest.raises(JSBSimError) as err:
        run_stock_cli(exp, str(exe))
    assert str(err.value) == (f'{exe} exited with 1: File: Path "./aircraft/asv/ic_x" could '
                              "not be read.")
    exe = _fake_cli(tmp_path, """cat >&2 <<'E'
Traceback (most recent call last):
  File "/venv/bin/jsbsim", line 8, in <module>
    sys.exit(main())
             ^^^^^^
  File "/venv/lib/python3.11/site-packages/jsbsim/script.py", line 221, in main
    fdm.run_ic()
  File "_jsbsim.pyx", line 1900, in _jsbsim.FGFDMExec.run_ic
_jsbsim.LogExceptionError:
  A proper axis type has NOT been selected. Check your aerodynamics definition.
E
exit 1
""")  # as the wheel's CLI writes it: the message on the line after the exception's name
    with pytest.raises(JSBSimError) as err:
        run_stock_cli(exp, str(exe))
    assert str(err.value) == (f"{exe} exited with 1: A proper axis type has NOT been "
                              "selected. Check your aerodynamics definition.")


def test_an_aircraft_taking_its_engine_from_the_roots_engine_folder_exports(tmp_path,
                                                                             monkeypatch,
                                                                             engine_root):
    """The export copied the aircraft but not its root's engine/: --run failed ("no error
    message"). The export root holds the engines; the stock CLI's flight equals the tool's."""
    from asv_jsbsim.resources import ROOT_ENV

    monkeypatch.setenv(ROOT_ENV, str(engine_root))
    sc = load_scenario("case1_nominal").model_copy(update={"duration_s": 0.5})
    exp = export_scenario(sc, "ladrc_ppc", tmp_path / "ex")
    assert (tmp_path / "ex" / "engine" / "holder.xml").is_file()
    metrics, _ = score_csv(run_stock_cli(exp), exp)
    own = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"), record=False)
    assert metrics.av_deg == pytest.approx(own.metrics.av_deg, rel=1e-8)


_HEAD = "Time," + ",".join(CSV_COLUMNS)
_ROW = ",".join(["0.001"] + ["1"] * len(CSV_COLUMNS))


@pytest.mark.parametrize(("content", "problem"), [
    (b"", "empty"),
    (f"{_HEAD}\n{_ROW}\n{_ROW.replace(',1,', ',abc,', 1)}\n".encode(),
     "line 3: a value is not a number"),
    (f"{_HEAD.replace(',engaged', '')}\n{_ROW[:-2]}\n".encode(), "no column engaged"),
    (f"{_HEAD}\n{_ROW}\n{_ROW},1\n".encode(), "line 3: 18 values, the header names 17"),
    (f"{_HEAD}\n{_ROW}\n".encode() + b"\xff\xfe,1\n", "not a readable CSV"),
])
def test_a_malformed_csv_of_the_stock_cli_is_reported(tmp_path, capsys, content, problem):
    """A CSV the --jsbsim executable wrote that cannot be scored: exit 2 naming the CSV and
    the problem (it was an internal error)."""
    src = tmp_path / "content.csv"
    src.write_bytes(content)
    exe = _fake_cli(tmp_path, f"""for a in "$@"; do case "$a" in
  --outputlogfile=*) cp {shlex.quote(str(src))} "${{a#--outputlogfile=}}";; esac; done
""")
    f = _awkward_toml(tmp_path, name='"plain"', description='""')
    out = tmp_path / "ex"
    assert main(["export", str(f), "--out", str(out), "--run", "--jsbsim", str(exe)]) == 2
    err = capsys.readouterr().err
    assert f"{out / 'plain.csv'}" in err and problem in err, err


def test_export_flies_one_controller(tmp_path, capsys):
    out = tmp_path / "ex"
    assert main(["export", "case1_nominal", "--controller", "all", "--out", str(out)]) == 2
    assert "one controller" in capsys.readouterr().err and not out.exists()
    with pytest.raises(UsageError, match="one controller"):
        export_scenario(_scenario("case1_nominal"), "all", out)


def test_the_fly_it_line_runs_as_printed(tmp_path, capsys):
    """In a folder with spaces, with the stock CLI found (its path, not a bare jsbsim)."""
    exe = str(Path(sys.executable).parent / "jsbsim")
    f = _awkward_toml(tmp_path, name='"plain"', description='""')
    out = tmp_path / "my exports" / "ex 1"
    assert main(["export", str(f), "--out", str(out), "--jsbsim", exe]) == 0
    line = capsys.readouterr().out.split("fly it:", 1)[1].strip().splitlines()[0]
    assert shlex.quote(exe) in line
    res = subprocess.run(line, shell=True, cwd=tmp_path, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr[-500:]
    assert (out / "plain.csv").is_file()


def test_a_blocked_export_leaves_nothing_behind(tmp_path, capsys, monkeypatch):
    """A file where the export needs a folder is named before anything is written; a write
    that fails midway removes the aircraft copy and scripts it had written."""
    out = tmp_path / "o1"
    out.mkdir()
    (out / "scripts").write_text("mine")
    assert main(["export", "case1_nominal", "--out", str(out)]) == 2
    assert f"{out / 'scripts'} is a file" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["scripts"]

    import asv_jsbsim.studies.export as export

    def full(path, data):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(export, "write_json", full)
    out2 = tmp_path / "o2"
    assert main(["export", "case1_nominal", "--out", str(out2)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert not out2.exists()  # the aircraft copy and scripts, then the folder it created


def test_the_stock_clis_first_cause_is_reported(tmp_path):
    """A system file missing from the export: the wheel's CLI logs "Could not open file" on
    stdout and its traceback names a later consequence (no axis type); the message gives the
    cause and where first."""
    sc = load_scenario("case1_nominal").model_copy(update={"duration_s": 0.2})
    exp = export_scenario(sc, "ladrc_ppc", tmp_path / "ex")
    (tmp_path / "ex" / "aircraft" / "asv" / "Systems" / "elevator.xml").unlink()
    with pytest.raises(JSBSimError) as err:
        run_stock_cli(exp)
    assert str(err.value).split(": ", 1)[1].startswith(
        "Could not open file: elevator (In file ./aircraft/asv/asv.xml: line ")
