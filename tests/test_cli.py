"""The command line as a user runs it: results written, clear errors with exit status 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from asv_jsbsim.cli import main


def _short(tmp_path: Path, extra: str = "", duration: float = 1.0) -> Path:
    f = tmp_path / "short.toml"
    f.write_text(f'# short test scenario\nname = "short"\nduration_s = {duration}\n{extra}')
    return f


def test_run_reduced_writes_metrics_timeseries_and_figures(tmp_path: Path, capsys):
    out = tmp_path / "out"
    rc = main(["run", str(_short(tmp_path)), "--plant", "reduced", "--out", str(out),
               "--rerun", "off"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert set(m) >= {"ladrc", "ladrc_ppc", "scenario", "plant"}
    for k in ("ct_s", "av_deg", "sd_deg", "acc_deg2_s", "acc_rad2_s"):
        assert k in m["ladrc_ppc"]
    assert "provenance" in m and m["provenance"]["versions"]["jsbsim"]
    from asv_jsbsim.plants.vehicle import aircraft_dir, aircraft_record

    assert m["provenance"]["aircraft"] == aircraft_record("asv")
    assert m["provenance"]["aircraft"]["folder"] == str(aircraft_dir("asv"))
    cols = ("t_s", "command_deg", "theta_deg", "alpha_deg", "q_deg_s", "u_cmd_deg",
            "u_applied_deg", "z1_deg", "z2_deg_s", "z3_deg_s2", "f_true_deg_s2", "rho_deg")
    pd = pytest.importorskip("pandas")
    df = pd.read_parquet(out / "timeseries.parquet")
    assert set(df["controller"]) == {"ladrc", "ladrc_ppc"} and set(cols) <= set(df.columns)
    assert len(df) == 2 * 1000  # two controllers, 1 s at 1 ms
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    table = pq.read_table(out / "timeseries.parquet")
    assert table.schema.field("theta_deg").metadata[b"unit"] == b"deg"
    for name in table.column_names:  # no NaN: LADRC's absent ρ is null
        if table.schema.field(name).type == "double":
            assert not pc.any(pc.is_nan(table.column(name))).as_py(), name
    assert table.column("rho_deg").null_count == 1000
    assert main(["run", str(_short(tmp_path)), "--plant", "reduced", "--out", str(out),
                 "--rerun", "off", "--overwrite", "--timeseries", "csv"]) == 0
    header = (out / "timeseries_ladrc_ppc.csv").read_text().splitlines()[0].split(",")
    assert set(cols) <= set(header)
    assert (out / "pitch.png").stat().st_size > 1000
    assert (out / "log_error.png").stat().st_size > 1000  # |e1| against the tolerance lines
    assert "ladrc_ppc" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["run", "montecarlo"])
def test_outputs_off_in_the_scenario_are_the_default_and_explicit_flags_win(tmp_path: Path,
                                                                             command: str):
    """[outputs] timeseries/rerun = false: none of those files by default; --timeseries csv
    and --rerun save still write them (they were silently ignored)."""
    sc = tmp_path / "n.toml"
    sc.write_text('name = "n"\nduration_s = 0.1\n[outputs]\ntimeseries = false\n'
                  'figures = false\nrerun = false\n')
    extra = ["--runs", "2"] if command == "montecarlo" else []
    assert main(["-q", command, str(sc), *extra, "--out", str(tmp_path / "a")]) == 0
    assert not [f for f in (tmp_path / "a").iterdir()
                if f.suffix in (".csv", ".parquet", ".rrd", ".png")]
    assert main(["-q", command, str(sc), *extra, "--out", str(tmp_path / "b"), "--timeseries",
                 "csv", "--rerun", "save"]) == 0
    names = [f.name for f in (tmp_path / "b").iterdir()]
    assert any(n.endswith(".csv") for n in names) and any(n.endswith(".rrd") for n in names)


def test_existing_output_is_not_overwritten(tmp_path: Path, capsys):
    out = tmp_path / "out"
    args = ["run", str(_short(tmp_path, duration=0.2)), "--plant", "reduced", "--out", str(out),
            "--rerun", "off"]
    assert main(args) == 0
    assert main(args) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main([*args, "--overwrite"]) == 0


def test_run_that_leaves_the_envelope_keeps_its_results_and_exits_1(tmp_path: Path, capsys):
    out = tmp_path / "out"
    rc = main(["run", str(_short(tmp_path, "[envelope]\nmax_abs_theta_deg = 0.5\n")),
               "--plant", "reduced", "--out", str(out), "--rerun", "off"])
    assert rc == 1
    m = json.loads((out / "metrics.json").read_text())
    for name in ("ladrc", "ladrc_ppc"):
        assert m[name]["status"].startswith("diverged at t=") and "theta" in m[name]["status"]
        assert m[name]["av_deg"] > 0
    assert (out / "timeseries.parquet").exists()
    captured = capsys.readouterr()
    assert "left the flight envelope" in captured.err and "Traceback" not in captured.err


@pytest.mark.parametrize("extra, fragment", [
    ("duration_s_typo = 3\n", "duration_s_typo"),
    ("[command]\nkind = 'step'\namplitude_deg = 2.0\n", "not inside the funnel"),
])
def test_user_mistakes_exit_2_without_traceback(tmp_path: Path, capsys, extra, fragment):
    rc = main(["run", str(_short(tmp_path, extra)), "--plant", "reduced", "--out",
               str(tmp_path / "o"), "--rerun", "off"])
    err = capsys.readouterr().err
    assert rc == 2
    assert fragment in err and "Traceback" not in err


def test_unknown_controller_and_missing_file(tmp_path: Path, capsys):
    assert main(["run", str(_short(tmp_path)), "--controller", "pid", "--out",
                 str(tmp_path / "o"), "--rerun", "off"]) == 2
    assert "pid" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "nope.toml"), "--rerun", "off"]) == 2
    assert "no such file, and no shipped scenario" in capsys.readouterr().err


def test_scenarios_lists_shipped_with_purpose(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "case1_nominal" in out and "Table 1" in out


def test_python_dash_m_entry_point():
    r = subprocess.run([sys.executable, "-m", "asv_jsbsim", "--help"], capture_output=True,
                       text=True, check=False)
    assert r.returncode == 0 and "reproduce" in r.stdout


def test_a_closed_pipe_ends_quietly():
    """`asv-jsbsim schema | head -1`: no error message and the shell's SIGPIPE status."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "asv_jsbsim", "schema"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader is gone before the first line
    with proc.stderr:
        err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141 and err == "", err


def test_a_recording_saved_elsewhere_is_not_listed_as_in_the_output_folder(tmp_path: Path,
                                                                           capsys):
    sc = tmp_path / "n.toml"
    sc.write_text('name = "n"\nduration_s = 0.1\n[outputs]\nfigures = false\n')
    rrd = tmp_path / "elsewhere" / "x.rrd"
    rrd.parent.mkdir()
    assert main(["run", str(sc), "--out", str(tmp_path / "o"), "--rerun", f"save={rrd}"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == (f"wrote 2 files to {tmp_path / 'o'}: metrics.json, timeseries.parquet; and "
                    f"{rrd}") and rrd.is_file()


def test_the_files_reproduce_says_it_wrote_are_the_files_it_wrote(tmp_path: Path, capsys):
    """Its closing count once included the hidden list of written files."""
    import re

    out = tmp_path / "r"
    assert main(["reproduce", "--plant", "reduced", "--rerun", "off", "--timeseries", "off",
                 "--out", str(out)]) == 0
    n = int(re.search(r"wrote (\d+) files", capsys.readouterr().out).group(1))
    assert n == sum(1 for p in out.rglob("*") if p.is_file() and not p.name.startswith("."))
    assert (out / ".asv-jsbsim-files").is_file()


def test_the_aircraft_digest_follows_the_data_jsbsim_reads(tmp_path: Path):
    """The digest a result and a resumed study carry changes with an XML file of the aircraft
    or its root's engine/, not with an editor's swap file or a .git folder."""
    import shutil

    from asv_jsbsim.plants.vehicle import aircraft_record
    from asv_jsbsim.resources import default_jsbsim_root

    folder = tmp_path / "aircraft" / "asv"
    shutil.copytree(default_jsbsim_root() / "aircraft" / "asv", folder)
    first = aircraft_record("asv", tmp_path)["sha256"]
    assert first == aircraft_record("asv", default_jsbsim_root())["sha256"]  # content, not path
    (folder / ".asv.xml.swp").write_bytes(b"vim")
    (folder / ".git").mkdir()
    (folder / ".git" / "HEAD").write_text("ref")
    assert aircraft_record("asv", tmp_path)["sha256"] == first
    (tmp_path / "engine").mkdir()
    (tmp_path / "engine" / "e.xml").write_text("<e/>")
    second = aircraft_record("asv", tmp_path)["sha256"]
    assert second != first
    xml = folder / "Systems" / "elevator.xml"
    xml.write_text(xml.read_text() + " ")
    assert aircraft_record("asv", tmp_path)["sha256"] not in (first, second)


def test_aircraft_root_flag_and_variable_messages(tmp_path: Path, capsys, monkeypatch):
    """--aircraft-root '' meant the current folder; '~' was not expanded in the flag; an
    aircraft missing from $ASV_JSBSIM_ROOT's root did not say the variable chose it."""
    from asv_jsbsim.resources import ROOT_ENV

    monkeypatch.setenv("HOME", str(tmp_path))
    assert main(["--aircraft-root", "", "check", "case1_nominal"]) == 2
    assert "expected a folder, got an empty string" in capsys.readouterr().err
    assert main(["--aircraft-root", "~/nothere", "check", "case1_nominal"]) == 2
    assert f"--aircraft-root {tmp_path / 'nothere'}: no aircraft/" in capsys.readouterr().err
    (tmp_path / "empty" / "aircraft").mkdir(parents=True)
    monkeypatch.setenv(ROOT_ENV, str(tmp_path / "empty"))
    assert main(["check", "case1_nominal"]) == 2
    assert f"--aircraft-root or ${ROOT_ENV} names this root" in capsys.readouterr().err
