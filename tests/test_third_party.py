"""The controller on aircraft nobody here wrote: the ladrc-ppc system installed into copies of
the jsbsim wheel's stock Concorde and F-16 (fly-by-wire: its stick feeds a pitch CAS), b0
identified by a command step (checked against JSBSim's own linearisation), the host's files
untouched, and the paper's 1° step held inside the funnel."""

from __future__ import annotations

import hashlib

import jsbsim
import numpy as np
import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.plants.jsbsim.stock import HOSTS, StockAircraftPlant, stock_root
from asv_jsbsim.scenario.load import find_scenario, load_scenario
from asv_jsbsim.studies.third_party import STOCK_CASES, fly_stock
from asv_jsbsim.units import DEG

pytestmark = pytest.mark.jsbsim


def _digest(folder) -> str:
    h = hashlib.sha256()
    for f in sorted(folder.rglob("*")):
        if f.is_file():
            h.update(str(f.relative_to(folder)).encode() + f.read_bytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    sc = load_scenario(find_scenario("case1_nominal"))
    before = {a: _digest(stock_root() / "aircraft" / a) for a in STOCK_CASES}
    out = {a: fly_stock(sc, a, tmp_path_factory.mktemp(a), controllers=["ladrc_ppc"], **c)
           for a, c in STOCK_CASES.items()}
    return out, before


@pytest.mark.parametrize("aircraft", STOCK_CASES)
def test_stock_aircraft_hold_the_step_inside_the_funnel(flights, aircraft):
    res = flights[0][aircraft].results["ladrc_ppc"]
    assert res.ok and res.params["loop"] == "jsbsim"
    m = res.metrics.to_dict()
    assert m["max_e_over_rho"] < 1.0 and m["funnel_violation_samples"] == 0
    theta = res.channel("theta")
    # on the 1° command at the end (measured: ~1e-4; the 787-8 1.5e-3, still converging)
    assert abs(theta[-1] - 1.0) < 2e-3


def test_the_hosts_files_are_untouched(flights):
    _, before = flights
    for a, digest in before.items():
        assert _digest(stock_root() / "aircraft" / a) == digest


def test_identified_b0_equals_jsbsims_linearisation(tmp_path):
    """Concorde (no servo lag): the pitch acceleration per unit of fcs/elevator-cmd-norm one
    frame after a 0.01 step is JSBSim's own B[q, DeCmd] (DeCmd is that property)."""
    plant = StockAircraftPlant("Concorde", tmp_path, **STOCK_CASES["Concorde"])
    lin = jsbsim.FGLinearization(plant.fdm)
    B = np.array(lin.state_space[1])
    b = B[list(lin.x_names).index("Q"), list(lin.u_names).index("DeCmd")] * DEG
    assert plant.b0 == pytest.approx(b, rel=0.02)


def test_f16_b0_is_identified_through_its_cas(tmp_path):
    """F-16: its CAS moves the surface at a limited rate, so the first frame's response
    understates the stick's authority; the identification window sees the full response."""
    plant = StockAircraftPlant("f16", tmp_path, **STOCK_CASES["f16"])
    assert plant.host is HOSTS["f16"] and plant.host.interface.applied != "fcs/elevator-pos-norm"
    one_frame = plant.fdm  # a fresh trimmed FDM: step the stick for one frame only
    q0 = one_frame["accelerations/qdot-rad_sec2"]
    one_frame["fcs/elevator-cmd-norm"] = 0.01
    one_frame.run()
    first = (one_frame["accelerations/qdot-rad_sec2"] - q0) * DEG / 0.01
    assert plant.b0 < 0 and abs(plant.b0) > 1.5 * abs(first)


@pytest.mark.parametrize("flags", [["--rate", "7"], ["--rate", "nan"], ["--rate", "0"],
                                   ["--mach", "nan"], ["--mach", "0"], ["--mach", "-1"],
                                   ["--altitude-ft", "inf"], ["--altitude-ft", "1e7"]])
def test_stock_cli_refuses_bad_rates_and_flight_conditions(tmp_path, capsys, flags):
    """--rate goes through the scenario's own checks (7 Hz: h = 0.143 s > 0.1 s); --mach and
    --altitude-ft are range-checked: one line, exit 2, nothing written."""
    out = tmp_path / "st"
    assert main(["stock", "Concorde", *flags, "--rerun", "off", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert flags[0] in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("rerun", ["off", "save"])
def test_a_failed_stock_command_removes_its_copy(tmp_path, capsys, rerun):
    """An untrimmable flight condition (exit 2) leaves no installed copy behind, and no
    recording of a flight that never flew."""
    out = tmp_path / "st"
    (out / "keep.txt").parent.mkdir()
    (out / "keep.txt").write_text("a file of the user's")
    rc = main(["stock", "Concorde", "--mach", "0.2", "--altitude-ft", "60000", "--rerun", rerun,
               "--out", str(out), "--overwrite"])
    assert rc == 2 and "trim" in capsys.readouterr().err
    assert not (out / "jsbsim").exists()
    assert sorted(p.name for p in out.iterdir() if p.name != ".asv-jsbsim-files") == ["keep.txt"]


def test_a_stock_flight_that_starts_outside_the_envelope_is_refused_before_flying(tmp_path,
                                                                                  capsys):
    """A scenario whose own Mach range excludes the trim (the F-16 at Mach 0.45, the range
    [0.5, 10]): every run would stop at its first sample, so the command says so (exit 2)
    instead of flying and reporting divergence. Without a range of its own the scenario's is
    taken around the trim Mach (the ASV's default would refuse any subsonic aircraft)."""
    from asv_jsbsim.studies.third_party import STOCK_MACH_FACTORS, stock_envelope

    f = tmp_path / "narrow.toml"
    f.write_text('name = "narrow"\nduration_s = 1.0\n[envelope]\nmach_range = [0.5, 10.0]\n')
    out = tmp_path / "st"
    rc = main(["stock", "f16", "--mach", "0.45", "--altitude-ft", "10000", "--rerun", "off",
               "--scenario", str(f), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "starts outside the flight envelope (Mach = 0.45 outside (0.5, 10))" in err
    assert not out.exists()
    sc = load_scenario(find_scenario("case1_nominal"))
    assert stock_envelope(sc, 0.45).envelope.mach_range == pytest.approx(
        tuple(0.45 * k for k in STOCK_MACH_FACTORS))
    assert stock_envelope(load_scenario(f), 0.45).envelope.mach_range == (0.5, 10.0)


def test_the_c172_of_the_docs_flies_with_its_own_units_and_writes_only_its_files(tmp_path,
                                                                                capsys):
    """The docs' general-aviation example: the c172x (its elevator behind a 60/s lag and a
    0.05 rad hysteresis, the LESO fed its pitch input before them) trims at Mach 0.15. The
    0.01 and 0.05 identification steps stay inside the hysteresis (the surface does not
    move), so b0 comes from the third, 0.25 over 0.5 s. Its own CSV log (an <output> of the
    aircraft) is not written; ACC is in the stick's unit, with no radian form."""
    import json

    out = tmp_path / "c172"
    rc = main(["stock", "c172x", "--mach", "0.15", "--altitude-ft", "5000", "--scenario",
               "doublet", "--out", str(out), "--rerun", "off"])
    text = capsys.readouterr().out
    assert rc == 0, text
    m = json.loads((out / "metrics.json").read_text())
    assert m["plant"]["b0_identification"] == {"step": 0.25, "window_s": 0.5}
    assert m["plant"]["b_deg_s2_per_unit"] < 0
    assert "acc_rad2_s" not in m["ladrc"] and m["ladrc"]["acc_deg2_s"] > 0
    assert "ACC Q [unit²·s]" in text and "rad²" not in text and "n/a" not in text
    assert sorted(p.name for p in out.rglob("*.csv")) == ["timeseries_ladrc.csv",
                                                           "timeseries_ladrc_ppc.csv"]


@pytest.mark.parametrize(("flags", "says"), [
    (["--applied", "fcs/elevator-pos-norm"], "fcs/elevator-pos-norm did not follow a step"),
    (["--applied", "fcs/no-such"], "c172x has no property fcs/no-such"),
    (["--applied", "fcs/a b"], "not a JSBSim property name"),
    (["--travel", "1", "-1"], "expected finite LO < HI"),
    # the installed system's output would create a misspelt command itself (it was blamed on
    # --applied after the whole b0 search); a tied read-only one is no input
    (["--command", "fcs/elevator-cmd-nrom"], "c172x has no property fcs/elevator-cmd-nrom "
                                             "(the host's wiring: --command)"),
    (["--command", "velocities/mach"], "velocities/mach is read-only in c172x"),
])
def test_stock_wiring_flags_are_checked(tmp_path, capsys, flags, says):
    """A pitch input that never moves (the c172x has no elevator-pos-norm of its own), a
    property that does not exist, a malformed name, an empty travel: exit 2, one line."""
    out = tmp_path / "w"
    assert main(["stock", "c172x", "--mach", "0.15", "--altitude-ft", "5000", "--rerun", "off",
                 "--out", str(out), *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err.splitlines()[-1] and "Traceback" not in err  # after the progress line
    assert not (out / "jsbsim").exists()


def test_installing_onto_the_source_is_refused_and_the_source_stays(tmp_path, capsys):
    """A destination root that holds the source aircraft itself: the copy would replace the
    source (it was removed first, then the copy failed: the user's aircraft was gone)."""
    import shutil

    from asv_jsbsim.errors import ConfigurationError
    from asv_jsbsim.plants.jsbsim.system import HostInterface, install
    from asv_jsbsim.resources import jsbsim_root

    shutil.copytree(jsbsim_root() / "aircraft" / "asv", tmp_path / "aircraft" / "asv")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    host = HostInterface(applied="fcs/elevator-pos-norm", command="fcs/elevator-cmd-norm")
    for dest in (tmp_path, tmp_path / "aircraft" / "asv" / "inner"):
        with pytest.raises(ConfigurationError, match="would overwrite its source"):
            install(tmp_path, "asv", dest, host=host)
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    # the stock command on a source inside its own output folder: exit 2, source kept
    src = tmp_path / "o" / "jsbsim"
    shutil.copytree(stock_root() / "aircraft" / "Concorde", src / "aircraft" / "Concorde")
    assert main(["stock", "Concorde", "--source", str(src), "--out", str(tmp_path / "o"),
                 "--rerun", "off"]) == 2
    assert "would overwrite its source" in capsys.readouterr().err
    assert (src / "aircraft" / "Concorde" / "Concorde.xml").is_file()


def test_an_unknown_stock_aircraft_is_named_before_the_flight_condition(tmp_path, capsys):
    assert main(["stock", "NoSuchPlane", "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert "aircraft 'NoSuchPlane' not found" in err and "--mach" not in err


def test_the_include_skips_elements_commented_out_and_network_io_is_removed(tmp_path):
    """Against the XML parser's view of the edited file: the controller goes before the first
    real system (the 787-8 comments one out above it: the include landed in the comment and
    the controller never loaded), and a copy flown here loses the aircraft's own top-level
    <input> (a listening socket: `set` commands from the network) and <output> elements, while
    an FCS component's <input>/<output> children and commented ones stay."""
    import xml.etree.ElementTree as ET

    from asv_jsbsim.plants.jsbsim.system import include_systems, remove_network_io

    f = tmp_path / "x.xml"
    f.write_text("""<?xml version="1.0"?>
<fdm_config name="x">
  <!-- <input port="1"/> <system file="old"/ -->
  <input port="5137"/>
  <output name="log.csv" type="CSV" rate="10"> <rates> ON </rates> </output>
  <![CDATA[ <system file="nope"/> ]]>
  <flight_control name="fcs">
    <channel name="c"><summer name="s"><input>fcs/a</input><output>fcs/b</output></summer>
    </channel>
  </flight_control>
  <input port="5139" type="QTJSBSIM" rate="20"/>
</fdm_config>
""")
    removed = remove_network_io(f)
    include_systems(f, ["ladrc_ppc"], before=None)
    root = ET.parse(f).getroot()
    assert [c.tag for c in root] == ["system", "flight_control"]
    assert root[0].get("file") == "ladrc_ppc"
    assert [e.text for e in root.iter("input")] == ["fcs/a"]
    assert [e.text for e in root.iter("output")] == ["fcs/b"]
    assert len(removed) == 3 and "<!-- <input port=\"1\"/>" in f.read_text()


def test_the_787_flies_with_its_commented_out_system_and_the_737_opens_no_socket(tmp_path):
    """Two wheel aircraft this tool did not write: the 787-8 (a <system> commented out before
    its first real one) gets its controller; the 737's two <input> sockets are gone from the
    copy (before: bound on 0.0.0.0:5137 and 5139, and "Could not bind" on stdout from the
    second FDM of the process)."""
    import xml.etree.ElementTree as ET

    from asv_jsbsim.plants.jsbsim.system import P

    p = StockAircraftPlant("787-8", tmp_path / "a", mach=0.5, altitude_ft=10_000.0)
    assert p.fdm.get_property_manager().get_node(P.ppc) is not None
    assert p.b0 < 0
    p = StockAircraftPlant("737", tmp_path / "b", mach=0.78, altitude_ft=35_000.0)
    copy = ET.parse(tmp_path / "b" / "aircraft" / "737" / "737.xml").getroot()
    source = ET.parse(stock_root() / "aircraft" / "737" / "737.xml").getroot()
    assert [c.tag for c in source].count("input") == 2
    assert "input" not in [c.tag for c in copy]


def test_an_aircraft_that_needs_its_hosts_properties_is_a_clear_error(tmp_path, capsys):
    """The L17 reads fcs/flaps-pos-deg, which only FlightGear defines: JSBSim's run_ic()
    raises; the command said "internal error ... please report it" (exit 3)."""
    out = tmp_path / "l17"
    assert main(["stock", "L17", "--mach", "0.15", "--altitude-ft", "3000", "--out", str(out),
                 "--rerun", "off"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "JSBSim cannot initialise this aircraft" in err
    assert "fcs/flaps-pos-deg does not exist" in err and "internal error" not in err
    assert not (out / "jsbsim").exists()


def test_stock_does_not_replace_a_folder_it_did_not_write(tmp_path, capsys):
    """<out>/jsbsim/aircraft/<name> that no earlier result lists (the user's own files): refused
    without --overwrite (it was replaced silently)."""
    mine = tmp_path / "x" / "jsbsim" / "aircraft" / "Concorde" / "mywork.txt"
    mine.parent.mkdir(parents=True)
    mine.write_text("mine")
    assert main(["stock", "Concorde", "--out", str(tmp_path / "x"), "--controller", "ladrc",
                 "--rerun", "off"]) == 2
    assert "Concorde exists; pass --overwrite" in capsys.readouterr().err
    assert mine.read_text() == "mine"


def test_a_relative_source_root_finds_its_engines(tmp_path, monkeypatch, capsys):
    """--source W (relative, as the README's drop-in guide writes it): JSBSim resolves the
    engine path against the copy's root, so the Concorde lost its engines."""
    import shutil

    w = tmp_path / "W"
    shutil.copytree(stock_root() / "aircraft" / "Concorde", w / "aircraft" / "Concorde")
    for sub in ("engine", "systems"):
        shutil.copytree(stock_root() / sub, w / sub)
    monkeypatch.chdir(tmp_path)
    assert main(["stock", "Concorde", "--source", "W", "--controller", "ladrc", "--out", "o",
                 "--rerun", "off"]) == 0, capsys.readouterr().err


def test_aircraft_files_keep_their_encoding_and_bad_ones_are_named(tmp_path):
    """An ISO-8859-1 aircraft file (accented authors in old models) is edited in its own
    encoding (it was read as UTF-8: an internal error); a malformed file or one of another
    format is refused naming the file and the reason."""
    from asv_jsbsim.errors import JSBSimError
    from asv_jsbsim.plants.jsbsim.system import check_aircraft_file, include_systems

    f = tmp_path / "lat.xml"
    f.write_bytes(b'<?xml version="1.0" encoding="ISO-8859-1"?>\n<fdm_config name="x">'
                  b"<!-- Jos\xe9 --><system file=\"a\"/></fdm_config>\n")
    check_aircraft_file(f)
    include_systems(f, ["ladrc_ppc"], before=None)
    assert f.read_bytes().count(b"Jos\xe9") == 1
    assert b'<system file="ladrc_ppc"/>\n  <system file="a"/>' in f.read_bytes()
    for text, says in ((b'<fdm_config name="x"><metrics>', "not well-formed XML"),
                       (b"\x96\x00\xff garbage", "not well-formed XML"),
                       (b"<FDM_CONFIG/>", "its root element is <FDM_CONFIG>")):
        f.write_bytes(text)
        with pytest.raises(JSBSimError, match=says):
            check_aircraft_file(f)


def test_stock_flies_with_a_users_aircraft_root_that_lacks_the_asv(tmp_path, monkeypatch,
                                                                   capsys):
    """--aircraft-root / $ASV_JSBSIM_ROOT name the user's own ASV: a root without it refused
    every stock flight (the scenario's plant.aircraft and the controller's system file were
    looked up there). The scenario falls back to the shipped ASV, the system file is the
    tool's, and a stock name missing from --source says stock does not look in that root."""
    import os

    from asv_jsbsim.resources import ROOT_ENV

    root = tmp_path / "mine"
    (root / "aircraft").mkdir(parents=True)
    monkeypatch.setenv(ROOT_ENV, str(tmp_path))  # undone after (--aircraft-root sets it)
    assert main(["stock", "Concorde", "--aircraft-root", str(root), "--controller", "ladrc",
                 "--out", str(tmp_path / "o"), "--rerun", "off"]) == 0, capsys.readouterr().err
    assert os.environ[ROOT_ENV] == str(root.resolve())  # the fallback restores it
    assert (tmp_path / "o" / "timeseries_ladrc.csv").is_file()
    assert main(["stock", "myplane", "--aircraft-root", str(root), "--out",
                 str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert "'myplane' not found" in err and "not from --aircraft-root" in err
    assert not (tmp_path / "p").exists()


def test_an_aircraft_that_already_holds_the_controller_is_refused(tmp_path, capsys):
    """The ASV (or an export's copy) already includes the controller: installed twice, JSBSim
    kept the first definitions and printed ~445 warnings, the recorded error stuck at the
    command while the aircraft pitched away, and the table said status ok, exit 0."""
    from asv_jsbsim.resources import default_jsbsim_root

    rc = main(["stock", "asv", "--source", str(default_jsbsim_root()), "--mach", "3",
               "--altitude-ft", "39370", "--out", str(tmp_path / "o"), "--rerun", "off",
               "--command", "fcs/elevator-cmd-deg", "--applied", "fcs/elevator-pos-deg",
               "--travel", "-20", "20"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "already includes the controller system (ladrc_ppc)" in err
    assert not (tmp_path / "o").exists()


def test_stock_honours_the_scenarios_outputs(tmp_path, capsys):
    """[outputs] timeseries = false and figures = false: stock wrote the CSVs anyway."""
    f = tmp_path / "quiet.toml"
    f.write_text('name = "quiet"\nduration_s = 0.5\n[outputs]\ntimeseries = false\n'
                 "figures = false\nrerun = false\n")
    assert main(["stock", "Concorde", "--scenario", str(f), "--controller", "ladrc",
                 "--out", str(tmp_path / "o")]) == 0, capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()
                  if not p.name.startswith(".")) == ["jsbsim", "metrics.json"]
