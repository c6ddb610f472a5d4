"""The regression gate (``validate --check``): tolerances file, exit codes, JUnit/Markdown,
baselines and drift, and what it catches.

Independent truths: ``paper_assumptions`` switches Cmq off, so doubling the pitch damping in a
copy of the aircraft leaves its numbers bit-identical while ``full`` (Mq = K·Cmq·L/(2V))
changes; a 1 % error in the reduced model's mα changes its stiffness ∂f/∂α = K(mα +
2mα²α_trim) by 1 % × mα/(mα + 2mα²α_trim), which JSBSim's linearisation (agreement 4.6e-9) must
show exactly.
"""

from __future__ import annotations

import dataclasses
import json
import time
import xml.etree.ElementTree as ET

import pytest

import asv_jsbsim.scenario.build as build
import asv_jsbsim.studies.validation.linearisation as linearisation
from asv_jsbsim.cli import main
from asv_jsbsim.errors import AsvError, ToleranceError
from asv_jsbsim.plants import vehicle as vehicle_mod
from asv_jsbsim.resources import ROOT_ENV
from asv_jsbsim.studies.validation.gate import run_gate
from asv_jsbsim.studies.validation.tolerances import (
    Tolerance,
    load_tolerances,
    parse_tolerances,
)
from asv_jsbsim.testing import AgreementError, assert_agreement, copy_aircraft

pytestmark = pytest.mark.jsbsim
CMQ = "asv/aero/cmq-per-rad"


def _failed(junit_path) -> set[tuple[str, str]]:
    """(configuration, quantity) of every failed test case of a gate's JUnit file."""
    root = ET.parse(junit_path).getroot()
    return {(case.get("classname").split(".")[2], case.get("name"))
            for case in root.iter("testcase") if case.find("failure") is not None}


# -- the tolerances file ------------------------------------------------------------------------
def test_shipped_tolerances_cover_the_default_gate_with_reasons():
    tol = load_tolerances()
    s = tol.settings
    assert (s.scenarios, s.configurations, s.linearisation) == (
        ("case1_nominal", "doublet"), ("paper_assumptions", "full"), True)
    assert tol.profile(quick=True).scenarios == ("case1_nominal",)
    scopes = {(sc, c) for sc, c, _ in tol.limits}
    assert scopes == {(sc, c) for sc in ("case1_nominal", "doublet", "linearisation")
                      for c in ("paper_assumptions", "full")}
    assert all(len(t.reason) > 10 for t in tol.limits.values())
    # physics says the linear models share eq. 2 in both configurations
    for c in ("paper_assumptions", "full"):
        assert tol.limits[("linearisation", c, "a_q_alpha_rel_err")].max <= 1e-6


def test_tolerance_bounds_magnitude_or_range():
    t = Tolerance(0.5, "r")
    assert t.excess(-0.4) == 0.0 and t.excess(-0.7) == pytest.approx(0.2)
    band = Tolerance(-0.6, "r", min=-0.8)
    assert band.allows(-0.7) and band.excess(-0.5) == pytest.approx(0.1)
    assert band.excess(-0.9) == pytest.approx(0.1) and not band.allows(None)
    # a difference of sample times at the bound is at the bound (it failed by 6.9e-17)
    d_ct = 1.36 - 1.28
    assert d_ct > 0.08 and Tolerance(0.08, "r").allows(d_ct) and Tolerance(0.08, "r").allows(-d_ct)
    assert not Tolerance(0.08, "r").allows(0.08 * (1 + 1e-6))


@pytest.mark.parametrize(("text", "message"), [
    ("[gate\nscenarios = 1", "not valid TOML"),
    ("[tolerances.case1_nominal.full]\nmax_dteta_deg = { max = 1, reason = 'x' }",
     "max_dteta_deg: unknown quantity"),
    ("[tolerances.case1_nominal.full]\nmax_dtheta_deg = { max = 1 }", "missing 'reason'"),
    ("[tolerances.case1_nominal.full]\nmax_dtheta_deg = 0.03", "every bound states its reason"),
    ("[tolerances.case1_nominal.full]\nmax_dtheta_deg = { min = 2, max = 1, reason = 'x' }",
     "min 2 is above max 1"),
    ("[tolerances.case1_nominal.fulll]\nmax_dtheta_deg = { max = 1, reason = 'x' }",
     "unknown configuration 'fulll'"),
    ("[tolerances.linearisation.gravity]\npole_rel_err = { max = 1, reason = 'x' }",
     "unknown configuration 'gravity'"),
    ("[gate]\nconfigurations = []\n[drift]\nrel = -1", "expected a non-empty list"),
    ("[drift]\nrel = -1", "drift.rel: must not be negative"),
])
def test_a_malformed_tolerances_file_is_bad_input(tmp_path, capsys, text, message):
    f = tmp_path / "tol.toml"
    f.write_text(text)
    assert main(["validate", "--check", str(f)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(f) in err and "Traceback" not in err


def test_scenario_paths_are_relative_to_the_tolerances_file(tmp_path):
    t = parse_tolerances({"gate": {"scenarios": ["mine.toml", "doublet"], "quick": {
        "configurations": ["full"]}}, "tolerances": {"mine": {"full": {
            "max_dtheta_deg": {"max": 0.1, "reason": "r"}}}}}, folder=tmp_path)
    assert t.settings.scenarios == (str(tmp_path / "mine.toml"), "doublet")
    assert t.profile(quick=True).configurations == ("full",)
    assert t.profile(quick=True).scenarios == t.settings.scenarios  # quick replaces keys only


def test_every_problem_is_reported_at_once():
    with pytest.raises(ToleranceError) as e:
        parse_tolerances({"gate": {"bogus": 1}, "tolerances": {"doublet": {"full": {
            "max_dtheta_deg": {"max": "x", "reason": ""}}}}})
    assert len(e.value.problems) == 3


def test_missing_files_are_bad_input(tmp_path, capsys):
    assert main(["validate", "--check", str(tmp_path / "none.toml")]) == 2
    assert main(["validate", "--check", "--baseline", str(tmp_path / "none.json")]) == 2
    (tmp_path / "x.json").write_text("{}")
    assert main(["validate", "--check", "--junit", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "file not found" in err and "baseline file not found" in err and "--overwrite" in err


# -- the shipped aircraft passes; reports; baseline and drift ----------------------------------
@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    d = tmp_path_factory.mktemp("gate")
    argv = ["validate", "--check", "--junit", str(d / "gate.xml"), "--summary",
            str(d / "gate.md"), "--write-baseline", str(d / "baseline.json")]
    return d, main(argv)


def test_the_shipped_aircraft_passes_its_tolerances(shipped):
    d, rc = shipped
    assert rc == 0
    root = ET.parse(d / "gate.xml").getroot()
    cases = list(root.iter("testcase"))
    assert root.tag == "testsuites" and int(root.get("tests")) == len(cases) > 40
    assert root.get("failures") == "0" and not _failed(d / "gate.xml")
    assert {c.get("classname") for c in cases} >= {"validate.case1_nominal.full",
                                                   "validate.linearisation.paper_assumptions"}
    md = (d / "gate.md").read_text()
    assert "gate passed" in md and "| scenario | configuration | quantity |" in md
    every = md.split("## Every check", 1)[1].strip().splitlines()  # reasons hold |Δϑ| (escaped)
    assert "\\\\|" not in md and {ln.replace("\\|", "").count("|") for ln in every} == {8}
    base = json.loads((d / "baseline.json").read_text())
    assert base["format"] == "asv-jsbsim gate baseline" and base["ok"]
    assert base["settings"]["scenarios"] == ["case1_nominal", "doublet"]
    q = base["quantities"]["case1_nominal"]["paper_assumptions"]["max_dtheta_deg"]
    assert 1.5e-3 < q < 4e-3  # docs/validation.md: 2.69e-3 deg at dt = 1 ms (regression guard)
    assert "metrics_jsbsim" in base["comparisons"]["doublet"]["configurations"]["full"]


def test_a_move_inside_the_tolerance_is_caught_as_drift(shipped, tmp_path, capsys):
    d, _ = shipped
    base = json.loads((d / "baseline.json").read_text())
    q = base["quantities"]["case1_nominal"]["paper_assumptions"]
    q["max_dtheta_deg"] *= 1.05  # 5 % > the 1 % drift rule, still inside 3.4e-3 deg
    (tmp_path / "moved.json").write_text(json.dumps(base))
    rc = main(["validate", "--check", "--quick", "--baseline", str(tmp_path / "moved.json"),
               "--junit", str(tmp_path / "gate.xml")])
    out = capsys.readouterr().out
    assert rc == 1 and "moved from the baseline" in out and "of 32 quantities inside" in out
    drifted = {(c.get("classname"), c.get("name")) for c in
               ET.parse(tmp_path / "gate.xml").getroot().iter("testcase")
               if c.find("failure") is not None}
    assert drifted == {("validate.drift.case1_nominal.paper_assumptions", "max_dtheta_deg")}

    base["settings"]["controller"] = "ladrc"
    (tmp_path / "other.json").write_text(json.dumps(base))
    assert main(["validate", "--check", "--baseline", str(tmp_path / "other.json")]) == 2
    assert "controller = 'ladrc'" in capsys.readouterr().err


def test_compare_diffs_two_gate_baselines(shipped, tmp_path, capsys):
    d, _ = shipped
    assert main(["compare", str(d / "baseline.json"), str(d / "baseline.json")]) == 0
    base = json.loads((d / "baseline.json").read_text())
    base["quantities"]["doublet"]["full"]["max_dalpha_deg"] += 1e-3
    (tmp_path / "b.json").write_text(json.dumps(base))
    assert main(["compare", str(d / "baseline.json"), str(tmp_path / "b.json")]) == 1
    out = capsys.readouterr().out
    assert "quantities.doublet.full.max_dalpha_deg" in out and "1 field(s) changed" in out


# -- what the gate catches ----------------------------------------------------------------------
def test_twice_the_pitch_damping_fails_full_and_restoring_it_passes(tmp_path, monkeypatch,
                                                                    capsys):
    copy = copy_aircraft(tmp_path / "root")
    monkeypatch.setenv(ROOT_ENV, str(copy.root))
    cmq = copy.get(CMQ)
    copy.set(CMQ, 2 * cmq)
    junit = tmp_path / "gate.xml"
    assert main(["validate", "--check", "--quick", "--junit", str(junit)]) == 1
    failed = _failed(junit)
    assert ("full", "max_dtheta_deg") in failed
    assert {conf for conf, _ in failed} == {"full"}
    out = capsys.readouterr().out
    assert "case1_nominal  full           max_dtheta_deg" in out

    copy.set(CMQ, cmq)
    t0 = time.process_time()
    assert main(["validate", "--check", "--quick", "--junit", str(junit), "--overwrite"]) == 0
    assert not _failed(junit)
    # the quick profile's speed target (< 5 s), as CPU time so that the machine's load does
    # not matter: ~1.5 s measured in-process (+ ~2 s to start the CLI in a new process)
    assert time.process_time() - t0 < 3.0


def test_a_one_percent_error_of_the_reduced_models_m_alpha_is_caught(monkeypatch):
    def broken(*args, **kwargs):
        v = vehicle_mod.load_vehicle(*args, **kwargs)
        return dataclasses.replace(v, m_alpha=1.01 * v.m_alpha)

    monkeypatch.setattr(build, "load_vehicle", broken)  # the reduced plant's vehicle data
    monkeypatch.setattr(linearisation, "load_vehicle", broken)  # its eq. 4 linearisation
    r = run_gate(quick=True, configurations=["paper_assumptions"])
    failed = {(c.scenario, c.quantity) for c in r.failures}
    assert {c.configuration for c in r.failures} == {"paper_assumptions"}
    assert {("linearisation", "a_q_alpha_rel_err"), ("case1_nominal", "rel_d_acc_deg2_s"),
            ("case1_nominal", "rms_ddelta_deg")} <= failed
    v = vehicle_mod.load_vehicle()
    lin = r.comparisons["linearisation"]["paper_assumptions"]
    share = v.m_alpha / (v.m_alpha + 2 * v.m_alpha2 * lin["trim_alpha_deg"])
    assert r.measured["linearisation"]["paper_assumptions"]["a_q_alpha_rel_err"] == \
        pytest.approx(1 / (1 + 0.01 * share) - 1, abs=1e-7)
    # in closed loop the LESO absorbs a 1 % stiffness error: Δϑ alone would not see it
    assert ("case1_nominal", "max_dtheta_deg") not in failed


def test_assert_agreement_raises_with_the_failures():
    with pytest.raises(AgreementError) as e:
        assert_agreement("case1_nominal", "paper_assumptions", {"max_dtheta_deg": 1e-6},
                         linearisation=False)
    assert "max_dtheta_deg" in str(e.value) and "paper_assumptions" in str(e.value)
    assert e.value.result.failures[0].measured > 1e-3


# -- the pytest plugin and the documented example -----------------------------------------------
def test_the_plugin_is_registered_through_its_entry_point(pytestconfig):
    from importlib.metadata import entry_points

    assert [e.value for e in entry_points(group="pytest11") if e.name == "asv_jsbsim"] == [
        "asv_jsbsim.testing"]
    assert pytestconfig.pluginmanager.hasplugin("asv_jsbsim")


def test_the_documented_example_test_file_passes_under_pytest():
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = {k: v for k, v in os.environ.items() if k != ROOT_ENV}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                        str(root / "docs" / "examples" / "test_my_aircraft.py")],
                       cwd=root, env=env, capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 passed" in r.stdout


# -- bad input is refused before any flight ----------------------------------------------------
@pytest.fixture
def no_flight(monkeypatch):
    """The gate's CLI must refuse before it flies: calling run_gate fails the test."""
    import asv_jsbsim.cli.gate as cli_gate

    calls = []

    def fake(*args, **kwargs):
        calls.append(kwargs)
        raise AsvError("the gate ran")

    monkeypatch.setattr(cli_gate, "run_gate", fake)
    return calls


def _baseline(quantities, **extra):
    return {"format": "asv-jsbsim gate baseline", "version": 1, "settings": {},
            "quantities": quantities, **extra}


@pytest.mark.parametrize(("doc", "message"), [
    (_baseline({"case1_nominal": "x"}), "quantities.case1_nominal: expected a table"),
    (_baseline({"case1_nominal": {"full": [1, 2]}}), "quantities.case1_nominal.full: expected"),
    (_baseline({"case1_nominal": {"full": {"max_dtheta_deg": "0.002"}}}),
     "max_dtheta_deg: expected a finite number or null, got '0.002'"),
    (_baseline({"case1_nominal": {"full": {"max_dtheta_deg": [0.002]}}}), "got [0.002]"),
    (_baseline({"case1_nominal": {"full": {"max_dtheta_deg": True}}}), "got True"),
    (_baseline({"case1_nominal": {"full": {"max_dtheta_deg": float("nan")}}}), "got nan"),
    (_baseline({}, settings=["ladrc"]), "settings: expected a table"),
    (_baseline([1, 2]), "quantities: expected a table"),
], ids=["scope-str", "conf-list", "value-str", "value-list", "value-bool", "value-nan",
        "settings-list", "quantities-list"])
def test_a_malformed_baseline_is_refused_before_the_flights(tmp_path, capsys, no_flight, doc,
                                                             message):
    f = tmp_path / "base.json"
    f.write_text(json.dumps(doc))
    assert main(["validate", "--check", "--quick", "--baseline", str(f)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(f) in err and "Traceback" not in err
    assert not no_flight


def test_run_gate_refuses_a_malformed_baseline_dict_before_flying(monkeypatch):
    import asv_jsbsim.studies.validation.gate as gate_mod

    monkeypatch.setattr(gate_mod, "validate_scenario", lambda *a, **k: pytest.fail("flew"))
    with pytest.raises(ToleranceError, match=r"quantities\.case1_nominal"):
        run_gate(quick=True, baseline=_baseline({"case1_nominal": "x"}))


@pytest.mark.parametrize("flag", ["--junit", "--summary", "--write-baseline"])
@pytest.mark.parametrize("target", ["afile/x.out", "/proc/x.out", "."])
def test_output_files_are_checked_before_the_flights(tmp_path, monkeypatch, capsys, no_flight,
                                                      flag, target):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    assert main(["validate", "--check", "--quick", flag, target]) == 2
    err = capsys.readouterr().err
    assert f"{flag}={target}" in err and "Traceback" not in err
    assert not no_flight


def test_two_outputs_naming_one_file_or_the_baseline_are_refused(tmp_path, capsys, no_flight):
    assert main(["validate", "--check", "--junit", str(tmp_path / "r"), "--summary",
                 str(tmp_path / "r")]) == 2
    assert "--junit and --summary name the same file" in capsys.readouterr().err
    base = tmp_path / "base.json"
    base.write_text(json.dumps(_baseline({})))
    assert main(["validate", "--check", "--baseline", str(base), "--junit", str(base)]) == 2
    assert "is the --baseline file" in capsys.readouterr().err
    assert base.read_text() == json.dumps(_baseline({}))
    assert not no_flight


@pytest.mark.parametrize("extra", [["--integrators", "garbage"], ["--integrators", "1,4"],
                                   ["--loop", "jsbsim"], ["--no-sweep"], ["--no-numerics"],
                                   ["--out", "somewhere"]], ids=lambda a: a[0])
def test_validate_flags_the_gate_ignores_are_refused(tmp_path, monkeypatch, capsys, no_flight,
                                                     extra):
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "--check", "--quick", *extra]) == 2
    assert f"{extra[0]} has no effect with --check" in capsys.readouterr().err
    assert not no_flight and not (tmp_path / "somewhere").exists()


def test_configuration_in_gate_mode_keeps_the_always_run_ones(no_flight, capsys):
    assert main(["validate", "--check", "--quick", "--configuration", "pitch_damping"]) == 2
    assert "the gate ran" in capsys.readouterr().err
    assert no_flight[0]["configurations"] == ["paper_assumptions", "pitch_damping", "full"]


def test_a_gate_of_one_extra_configuration_passes(capsys):
    assert main(["validate", "--check", "--quick", "--configuration", "pitch_damping"]) == 0
    out = capsys.readouterr().out
    assert "gate passed" in out and "case1_nominal/pitch_damping" in out  # measured, unchecked


def test_quantities_missing_from_the_baseline_fail_the_drift_check():
    """A --quick baseline used for a full gate: the quantities it lacks were not drift-checked,
    so the gate cannot pass them (it passed, saying "0 of 94 moved")."""
    from asv_jsbsim.studies.validation.gate import GateResult, _drift
    from asv_jsbsim.studies.validation.tolerances import load_tolerances

    tol = load_tolerances()
    measured = {"case1_nominal": {"full": {"d_av": 0.01}}, "doublet": {"full": {"d_av": 0.02}}}
    baseline = {"quantities": {"case1_nominal": {"full": {"d_av": 0.01}}}}
    drift = _drift(measured, baseline, tol)
    assert [(d.scenario, d.ok) for d in drift] == [("case1_nominal", True), ("doublet", False)]
    assert drift[1].moved() == "not in the baseline"
    r = GateResult(settings={}, tolerances_file="t.toml", measured=measured, comparisons={},
                   checks=[], drift=drift)
    assert not r.ok and "0 of 1 moved" in r.headline()
    assert "1 not in the baseline (doublet" in r.headline()


def test_the_drift_allowed_is_the_larger_of_the_absolute_and_relative_bounds():
    """max(abs, rel·|baseline|): the absolute floor for a quantity near zero, the relative
    bound for a large one."""
    from asv_jsbsim.studies.validation.tolerances import DriftRule

    rule = DriftRule(rel=0.01, abs=1e-6)
    assert rule.allowed(0.0) == 1e-6 and rule.allowed(-1e-5) == 1e-6
    assert rule.allowed(2.0) == 0.02 and rule.allowed(-2.0) == 0.02


def test_a_misspelt_scenario_section_and_a_reserved_name_are_refused(tmp_path, capsys):
    """[tolerances.case1_nominl.full] was never checked and the gate passed (exit 0, a note);
    a scenario named 'linearisation' overwrote the linearisation's quantities in the baseline
    and lost its own checks. Both are refused before anything is flown."""
    bad = tmp_path / "typo.toml"
    bad.write_text("[tolerances.case1_nominl.full]\nmax_dtheta_deg = { max = 1.0, "
                   'reason = "x" }\n')
    t0 = time.perf_counter()
    assert main(["validate", "--check", str(bad), "--quick"]) == 2
    assert "tolerances.case1_nominl: no scenario of that name" in capsys.readouterr().err
    sc = tmp_path / "lin.toml"
    sc.write_text('name = "linearisation"\nduration_s = 0.2\n')
    assert main(["validate", "--check", "--scenario", str(sc)]) == 2
    assert "a scenario named 'linearisation'" in capsys.readouterr().err
    assert time.perf_counter() - t0 < 60  # refused before flying (a loose bound, not timing)


def test_a_misspelt_drift_quantity_and_an_unflyable_dt_are_refused_up_front():
    """[drift.quantities.<typo>] was ignored silently; a jsbsim_dt_s the JSBSim plant refuses
    (2e-6 s) passed the checks and failed only once flying had started, without the key."""
    from asv_jsbsim.studies.validation.tolerances import parse_tolerances

    tol = {"tolerances": {"linearisation": {"full": {"zeta_jsbsim": {"max": 1, "reason": "x"}}}}}
    with pytest.raises(ToleranceError, match=r"drift\.quantities\.max_dteta_deg: unknown"):
        parse_tolerances({**tol, "drift": {"quantities": {"max_dteta_deg": {"rel": 0.1}}}})
    with pytest.raises(ToleranceError, match=r"gate\.jsbsim_dt_s: expected 1e-5 to 0\.1 s"):
        parse_tolerances({**tol, "gate": {"jsbsim_dt_s": 2e-6}})
    parse_tolerances({**tol, "drift": {"quantities": {"max_dtheta_deg": {"rel": 0.1}}}})
