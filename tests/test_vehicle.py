"""asv_jsbsim.vehicle: the XML gives the vehicle numbers; bad names and files give clear errors.

Expected values are the project's vehicle definition (brief) and the paper's sect. 4.2
coefficients, hard-coded here as the independent truth.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from asv_jsbsim.errors import VehicleDataError
from asv_jsbsim.plants.vehicle import aircraft_dir, load_reset, load_vehicle
from asv_jsbsim.resources import jsbsim_root

AIRCRAFT_ROOT = jsbsim_root() / "aircraft"

# brief: L = 8 m, d = 0.6 m, m = 2000 kg, Jz = Izz = 13333.33 kg m^2 (k = 0.3227 L), Ixx = m d^2/8
L, D, M = 8.0, 0.6, 2000.0


def test_vehicle_numbers_from_xml():
    v = load_vehicle()
    assert v.name == "asv"
    # XML values are written to 8 significant digits (S) / 11 (inertias in slug ft^2)
    assert v.S_m2 == pytest.approx(math.pi * D**2 / 4, rel=1e-8)
    assert (v.L_m, v.span_m, v.mass_kg) == (L, D, M)
    assert v.Jz_kgm2 == pytest.approx(40000.0 / 3.0, rel=1e-9)
    assert v.Izz_kgm2 == pytest.approx(40000.0 / 3.0, rel=1e-9)
    assert v.Ixx_kgm2 == pytest.approx(M * D**2 / 8, rel=1e-9)
    # paper sect. 4.2, exactly as printed
    assert (v.m0, v.m_alpha, v.m_alpha2, v.m_delta) == (0.0005, -0.018, -0.003, -0.035)
    # ours (brief)
    assert (v.cl_alpha, v.cl_delta, v.cd0, v.cd_alpha2, v.cmq) == (0.35, 0.02, 0.45, 0.006, -20.0)
    assert (v.elevator_limit_deg, v.elevator_rate_limit_deg_s) == (20.0, 300.0)
    assert v.actuator_bandwidth_rad_s == 150.0
    # reset file: H = 12 km, V = 1000 m/s (paper sect. 4.2)
    assert (v.cruise_altitude_m, v.cruise_speed_mps) == (12000.0, 1000.0)


def test_reset_point():
    r = load_reset()
    assert (r.altitude_m, r.speed_mps) == (12000.0, 1000.0)
    assert (r.gamma_deg, r.psi_deg, r.latitude_deg, r.longitude_deg) == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.jsbsim
def test_vehicle_matches_what_jsbsim_loaded():
    from asv_jsbsim.plants.jsbsim.fdm import create_fdm, set_cruise_ic
    from asv_jsbsim.units import FT

    v, fdm = load_vehicle(), create_fdm()
    set_cruise_ic(fdm)  # mass properties are computed by the first run
    slug = 0.45359237 * 9.80665 / FT
    # JSBSim's own M->FT factor 3.2808399 (1.5e-9 off the exact one); slug*ft^2 written as-is
    assert fdm["metrics/Sw-sqft"] * FT**2 == pytest.approx(v.S_m2, rel=1e-8)
    assert fdm["metrics/cbarw-ft"] * FT == pytest.approx(v.L_m, rel=1e-8)
    assert fdm["metrics/bw-ft"] * FT == pytest.approx(v.span_m, rel=1e-8)
    assert fdm["inertia/iyy-slugs_ft2"] * slug * FT**2 == pytest.approx(v.Jz_kgm2, rel=1e-9)
    assert fdm["inertia/mass-slugs"] * slug == pytest.approx(v.mass_kg, rel=1e-6)
    assert fdm["asv/aero/m-delta-per-deg"] == v.m_delta
    assert fdm["fcs/elevator-limit-deg"] == v.elevator_limit_deg


@pytest.mark.parametrize("name", ["../asv", "asv/../asv", "a/b", "..", ".", "", "a\\b", "/etc"])
def test_bad_names_are_rejected(name):
    with pytest.raises(VehicleDataError, match="invalid aircraft name"):
        load_vehicle(name)


def test_bad_reset_and_missing_aircraft():
    with pytest.raises(VehicleDataError, match="invalid reset file name"):
        load_vehicle(reset="../cruise_12km")
    with pytest.raises(VehicleDataError,
                       match=r"aircraft 'nope' not found: no folder .*nope \(known aircraft: asv"):
        load_vehicle("nope")
    with pytest.raises(VehicleDataError, match=r"reset file not found: .*missing\.xml"):
        load_reset("missing")


def _copy(tmp_path: Path) -> Path:
    shutil.copytree(AIRCRAFT_ROOT / "asv", tmp_path / "aircraft" / "asv")
    return tmp_path / "aircraft" / "asv" / "asv.xml"


def test_missing_element_names_file_and_element(tmp_path):
    xml = _copy(tmp_path)
    xml.write_text(re.sub(r"<chord[^>]*>[^<]*</chord>", "", xml.read_text()))
    with pytest.raises(VehicleDataError, match=r"asv\.xml: missing element <metrics/chord>"):
        load_vehicle(root=tmp_path)


def test_missing_property_names_it(tmp_path):
    xml = _copy(tmp_path)
    xml.write_text(xml.read_text().replace("asv/aero/m-delta-per-deg </property>", "x </property>"))
    with pytest.raises(VehicleDataError, match="'asv/aero/m-delta-per-deg' is not declared"):
        load_vehicle(root=tmp_path)


def test_missing_system_file_and_bad_units(tmp_path):
    xml = _copy(tmp_path)
    (xml.parent / "Systems" / "elevator.xml").unlink()
    with pytest.raises(VehicleDataError, match=r"system file 'elevator' not found"):
        load_vehicle(root=tmp_path)
    shutil.rmtree(tmp_path / "aircraft")
    xml = _copy(tmp_path)
    xml.write_text(xml.read_text().replace('<chord unit="M">', '<chord unit="FURLONG">'))
    with pytest.raises(VehicleDataError, match=r"<chord> has unsupported unit 'FURLONG'"):
        load_vehicle(root=tmp_path)


@pytest.mark.parametrize("text", ["nan", "inf", "-inf"])
def test_a_non_finite_number_names_file_and_element(tmp_path, text):
    """JSBSim itself refuses nan in any number; the vehicle data say where (exit 2 at check
    time), and a load of an aircraft with nan in an element the vehicle data do not read is
    a JSBSimError (a clear message), not JSBSim's own exception."""
    from asv_jsbsim.errors import JSBSimError
    from asv_jsbsim.plants.jsbsim.fdm import create_fdm

    xml = _copy(tmp_path)
    good = xml.read_text()
    xml.write_text(re.sub(r"(<iyy[^>]*>)[^<]*(</iyy>)", rf"\g<1> {text} \g<2>", good))
    with pytest.raises(VehicleDataError, match=r"asv\.xml: <iyy> is not a finite number"):
        load_vehicle(root=tmp_path)
    xml.write_text(good.replace('name="EYEPOINT" unit="M"> <x> 0.5 </x>',
                                f'name="EYEPOINT" unit="M"> <x> {text} </x>'))
    assert load_vehicle(root=tmp_path).Jz_kgm2 > 0
    with pytest.raises(JSBSimError, match=r"could not load aircraft 'asv'.*numeric"):
        create_fdm(root=tmp_path)


def test_units_are_honoured(tmp_path):
    """The same vehicle written in imperial units (JSBSim defaults) reads the same in SI."""
    xml = _copy(tmp_path)
    text = xml.read_text()
    ft = 0.3048
    text = re.sub(r'<chord unit="M"> 8.0 </chord>', f"<chord> {8.0 / ft!r} </chord>", text)
    text = text.replace(
        '<wingarea unit="M2"> 0.28274334 </wingarea>',
        f'<wingarea unit="FT2"> {0.28274334 / ft**2!r} </wingarea>',
    )
    text = text.replace(
        '<emptywt unit="KG"> 2000.0 </emptywt>', f"<emptywt> {2000.0 / 0.45359237!r} </emptywt>"
    )
    text = text.replace('<ixx unit="SLUG*FT2"> 66.380593435 </ixx>',
                        f'<ixx unit="KG*M2"> {90.0!r} </ixx>')  # fmt: skip
    xml.write_text(text)
    reset = xml.parent / "cruise_12km.xml"
    rt = reset.read_text().replace(
        '<vt unit="M/S"> 1000.0 </vt>', f"<vt> {1000.0 / (1852 / 3600)!r} </vt>"
    )  # default KTS
    reset.write_text(
        rt.replace(
            '<altitudeMSL unit="M"> 12000.0 </altitudeMSL>',
            f'<altitudeMSL unit="FT"> {12000 / ft!r} </altitudeMSL>',
        )
    )
    a, b = load_vehicle(), load_vehicle(root=tmp_path)
    for field in ("L_m", "S_m2", "mass_kg", "Ixx_kgm2", "cruise_speed_mps", "cruise_altitude_m"):
        assert getattr(b, field) == pytest.approx(getattr(a, field), rel=1e-9), field


def test_aircraft_dir_and_env_override(tmp_path, monkeypatch):
    assert aircraft_dir() == (AIRCRAFT_ROOT / "asv").resolve()
    env = dict(os.environ, ASV_JSBSIM_ROOT=str(tmp_path))
    out = subprocess.run(
        [sys.executable, "-c", "from asv_jsbsim.resources import jsbsim_root; "
         "print(jsbsim_root())"], capture_output=True, text=True, env=env, check=True,
    )  # fmt: skip
    assert Path(out.stdout.strip()) == tmp_path.resolve()
    monkeypatch.setenv("ASV_JSBSIM_ROOT", str(tmp_path))  # read at every call, not at import
    with pytest.raises(VehicleDataError, match="not found"):
        aircraft_dir()
    _copy(tmp_path)
    assert aircraft_dir() == (tmp_path / "aircraft" / "asv").resolve()


def test_vehicle_is_read_again_when_a_file_changes(tmp_path):
    """load_vehicle is cached per file version: an edit to the XML is seen at once."""
    xml = _copy(tmp_path)
    m0 = load_vehicle(root=tmp_path).mass_kg
    assert load_vehicle(root=tmp_path) is load_vehicle(root=tmp_path)  # cached
    text = xml.read_text()
    old = re.search(r"<emptywt[^>]*>\s*([0-9.eE+-]+)\s*<", text)
    assert old is not None
    xml.write_text(text.replace(old.group(0), old.group(0).replace(old.group(1), "8000.0 ")))
    m1 = load_vehicle(root=tmp_path).mass_kg
    assert m1 != m0 and m1 == pytest.approx(8000.0 * (m0 / float(old.group(1))))


@pytest.mark.jsbsim
def test_a_misspelt_property_read_is_named_and_does_not_abort_the_process(tmp_path):
    """A function reading a property nothing defines (m-alpha-per-dg): JSBSim raised at run_ic,
    then aborted the whole process when the FDM was freed (exit 134, "terminate called"; a
    Monte Carlo lost its pool). Now exit 2 naming the property and where it is read."""
    xml = _copy(tmp_path)
    text = xml.read_text()
    ref = "<property> asv/aero/m-alpha-per-deg </property> <property> asv/scale/m-alpha"
    assert text.count(ref) == 1
    xml.write_text(text.replace(ref, ref.replace("per-deg", "per-dg")))
    line = 1 + xml.read_text()[:xml.read_text().index("per-dg")].count("\n")
    for loop in ("python", "jsbsim"):
        proc = subprocess.run(
            [sys.executable, "-m", "asv_jsbsim", "-q", "--aircraft-root", str(tmp_path), "run",
             "case1_nominal", "--plant", "jsbsim", "--loop", loop, "--rerun", "off",
             "--out", str(tmp_path / f"o-{loop}")],
            capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2, proc.stderr
        assert (f"asv/aero/m-alpha-per-dg does not exist (read at {xml}:{line}); nothing "
                "defines it") in proc.stderr
        assert "terminate called" not in proc.stderr and "internal error" not in proc.stderr


@pytest.mark.jsbsim
def test_declarations_follow_jsbsims_rules(tmp_path):
    """The reduced model reads the values JSBSim loads: a property declared twice keeps its
    first value (the reduced model took the last), and the including element's
    <property value> overrides its system file's (the documented way to set a parameter;
    the reduced model ignored it: a 20° fin limit against JSBSim's 3°)."""
    from asv_jsbsim.plants.jsbsim.fdm import create_fdm

    xml = _copy(tmp_path)
    text = xml.read_text()
    decl = re.search(r'<property value="[^"]+">\s*asv/aero/m-alpha-per-deg </property>', text)
    text = (text[:decl.end()] + '\n<property value="-0.036"> asv/aero/m-alpha-per-deg </property>'
            + text[decl.end():])
    text = text.replace('<system file="elevator"/>', '<system file="elevator"> <property '
                        'value="3.0"> fcs/elevator-limit-deg </property> </system>')
    xml.write_text(text)
    v, ref = load_vehicle(root=tmp_path), load_vehicle()
    fdm = create_fdm(root=tmp_path)
    assert v.m_alpha == fdm["asv/aero/m-alpha-per-deg"] == ref.m_alpha != -0.036
    assert v.elevator_limit_deg == fdm["fcs/elevator-limit-deg"] == 3.0 != ref.elevator_limit_deg


@pytest.mark.parametrize("xpath", ["mass_balance/emptywt", "mass_balance/iyy",
                                   "metrics/chord", "metrics/wingarea"])
@pytest.mark.parametrize("value", ["0", "-100"])
def test_a_mass_inertia_or_size_that_is_not_positive_is_refused(tmp_path, xpath, value):
    """iyy = 0 was a ZeroDivisionError (internal error) in the reduced model; a negative mass
    or inertia flew."""
    xml = _copy(tmp_path)
    tag = xpath.split("/")[1]
    text, k = re.subn(rf"(<{tag}\b[^>]*>)[^<]*(</{tag}>)", rf"\g<1> {value} \2", xml.read_text())
    assert k == 1
    xml.write_text(text)
    with pytest.raises(VehicleDataError, match=rf"<{xpath}> must be > 0"):
        load_vehicle(root=tmp_path)


@pytest.mark.jsbsim
def test_reset_angles_without_a_unit_are_read_in_jsbsims_units(tmp_path):
    """<gamma> 2.0 </gamma> without a unit: JSBSim reads degrees, the tool read radians (a
    114.6° climb, status ok). Checked against JSBSim loading the same file."""
    import jsbsim

    xml = _copy(tmp_path)
    reset = xml.parent / "cruise_12km.xml"
    text = reset.read_text()
    text = re.sub(r'<gamma unit="DEG">[^<]*</gamma>', "<gamma> 2.0 </gamma>", text)
    text = re.sub(r'<psi unit="DEG">[^<]*</psi>', "<psi> 0.5 </psi>", text)
    reset.write_text(text)
    point = load_reset(root=tmp_path)
    fdm = jsbsim.FGFDMExec(str(tmp_path))
    fdm.load_model("asv")
    assert fdm.load_ic("cruise_12km", True)
    assert point.gamma_deg == pytest.approx(fdm["ic/gamma-deg"], rel=1e-9)
    assert point.gamma_deg == pytest.approx(2.0)
    assert point.psi_deg == pytest.approx(fdm["ic/psi-true-deg"], rel=1e-9)


@pytest.mark.parametrize("element, says", [
    ('<phi unit="DEG"> 5 </phi>', "<phi> must be 0"),
    ('<ubody unit="FT/SEC"> 100 </ubody>', "<ubody> must be 0"),
    ("<hwind> 20 </hwind>", "<hwind> must be 0"),
    ('<mach> 3 </mach>', "<mach> is not used by this tool"),
    ('<altitudeAGL unit="FT"> 100 </altitudeAGL>', "<altitudeAGL> is not used by this tool"),
    ('<phi unit="BOGUS"> 0 </phi>', "<phi> has unsupported unit 'BOGUS'"),
    ("<theta> x </theta>", "<theta> is not a number"),
    ('<elevation unit="M"> 12500 </elevation>', "<elevation> (the terrain) is not below"),
    ('<latitude unit="DEG" type="geod"> 95 </latitude>', "<latitude> outside -90 to 90 deg"),
])
def test_reset_elements_the_tool_would_ignore_are_refused(tmp_path, element, says):
    """A bank angle, a body velocity, a wind or a Mach number in the reset file was silently
    ignored (the tool flies the trimmed level flight at altitudeMSL and vt)."""
    reset = _copy(tmp_path).parent / "cruise_12km.xml"
    tag = re.match(r"<(\w+)", element).group(1)  # in place of the file's own, if any
    text = re.sub(rf"<{tag}\b[^>]*>[^<]*</{tag}>", "", reset.read_text())
    reset.write_text(text.replace("</initialize>", element + "\n</initialize>"))
    with pytest.raises(VehicleDataError, match=re.escape(says)):
        load_reset(root=tmp_path)


@pytest.mark.jsbsim
def test_common_reset_file_elements_are_accepted_and_latitude_type_honoured(tmp_path):
    """Elements usual in JSBSim reset files that change nothing here are accepted (terrain
    elevation, zero velocities and winds, θ and α, which the trim sets), and a latitude without
    type="geod" is geocentric as in JSBSim (the tool set it as geodetic)."""
    import jsbsim

    from asv_jsbsim.plants.jsbsim.fdm import create_fdm, set_cruise_ic

    reset = _copy(tmp_path).parent / "cruise_12km.xml"
    text = reset.read_text().replace('<latitude unit="DEG"> 0.0 </latitude>',
                                     '<latitude unit="DEG"> 45.0 </latitude>')
    reset.write_text(text.replace("</initialize>", '<elevation unit="FT"> 120 </elevation>\n'
                                  "<ubody> 0 </ubody> <hwind> 0 </hwind> <theta> 0.02 </theta>\n"
                                  "<alpha> 1.5 </alpha>\n</initialize>"))
    assert load_reset(root=tmp_path).latitude_geodetic is False
    ours = create_fdm(root=tmp_path)
    set_cruise_ic(ours, root=tmp_path)
    ref = jsbsim.FGFDMExec(str(tmp_path))
    ref.load_model("asv")
    assert ref.load_ic("cruise_12km", True)
    ref.run_ic()
    for prop in ("position/lat-gc-deg", "position/lat-geod-deg"):
        assert ours[prop] == pytest.approx(ref[prop], abs=1e-9), prop
    assert ours["position/lat-gc-deg"] == pytest.approx(45.0, abs=1e-9)


def test_a_symlinked_aircraft_folder_is_found(tmp_path):
    """aircraft/mine -> a folder elsewhere (JSBSim loads it): refused as "escapes the aircraft
    folder" although the name is plain."""
    store = tmp_path / "store" / "asv"
    shutil.copytree(AIRCRAFT_ROOT / "asv", store)
    (tmp_path / "root" / "aircraft").mkdir(parents=True)
    (tmp_path / "root" / "aircraft" / "asv").symlink_to(store, target_is_directory=True)
    v = load_vehicle(root=tmp_path / "root")
    assert v.m_alpha == load_vehicle().m_alpha
    assert aircraft_dir("asv", tmp_path / "root").resolve() == store.resolve()


@pytest.mark.jsbsim
def test_model_files_are_found_where_jsbsim_looks(tmp_path):
    """<autopilot file="ap"/> with ap.xml beside the aircraft file, and a <system> kept in the
    root's systems/ folder: JSBSim loads both (FGModel/FGFCS::FindFullPathName); the reduced
    model's reader looked only in Systems/ and refused them. The values read are JSBSim's."""
    from asv_jsbsim.plants.jsbsim.fdm import create_fdm
    from asv_jsbsim.plants.vehicle import _declared_properties, _parse

    xml = _copy(tmp_path)
    (tmp_path / "systems").mkdir()
    (xml.parent / "Systems" / "elevator.xml").rename(tmp_path / "systems" / "elevator.xml")
    (xml.parent / "ap.xml").write_text('<autopilot name="ap"> <property value="7.5"> '
                                       "ap/test-value </property> </autopilot>")
    xml.write_text(xml.read_text().replace('<system file="elevator"/>',
                                           '<system file="elevator"/>\n<autopilot file="ap"/>'))
    v = load_vehicle(root=tmp_path)
    fdm = create_fdm(root=tmp_path)
    limit = fdm["fcs/elevator-limit-deg"]
    assert v.elevator_limit_deg == limit == load_vehicle().elevator_limit_deg
    assert _declared_properties(xml, _parse(xml), xml.parent)["ap/test-value"] == \
        fdm["ap/test-value"] == 7.5
