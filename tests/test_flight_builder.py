"""One place turns a scenario into a flight, and every study honours the whole scenario.

Two probe scenarios that only diverge if a study keeps the part under test:

* ``ENVELOPE``: a 1° step with ``[envelope] max_abs_theta_deg = 0.5`` — ϑ crosses 0.5° on the
  way up, so the run must stop there ("outside (-0.5, 0.5)"); a study that drops the envelope
  flies on with the default 60° and ends "ok".
* ``EVENT``: no command, the aircraft's ±20° fin, and at t = 0.2 s an event sets Δ2 to
  5e4 deg/s² (about 50× what the fin can hold): a study that applies the event diverges after
  0.2 s; one that drops it ends "ok".

Each study (run, reproduce, Monte Carlo, robustness, tuning, validation) flies both; also the
CLI turns a missing aircraft, a trim failure and a broken vehicle file into one message and
exit 2.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.resources import jsbsim_root
from asv_jsbsim.scenario.build import PlantOptions, build_flight, fly, run_scenario
from asv_jsbsim.scenario.load import parse_scenario
from asv_jsbsim.studies.montecarlo import run_study
from asv_jsbsim.studies.reproduce import reproduce
from asv_jsbsim.studies.robustness import DEFAULT_CASES, sensor_study
from asv_jsbsim.studies.tuning.study import TuneGrid, tune
from asv_jsbsim.studies.validation import configuration, run_pair

BASE = {"duration_s": 0.6, "controllers": {"ladrc": {"kind": "ladrc"},
                                           "ladrc_ppc": {"kind": "ladrc_ppc"}}}
ENVELOPE = parse_scenario({**BASE, "name": "probe_envelope",
                           "envelope": {"max_abs_theta_deg": 0.5}})
EVENT = parse_scenario({**BASE, "name": "probe_event", "command": {"kind": "step",
                                                                   "amplitude_deg": 0.0},
                        "plant": {"actuator": "aircraft"},
                        "events": [{"t_s": 0.2, "set": "qdot_disturbance_deg_s2",
                                    "value": 5e4}]})
PLAIN = parse_scenario({**BASE, "name": "probe_plain"})


def _envelope_stop(status: str) -> bool:
    return status.startswith("diverged at t=") and "outside (-0.5, 0.5)" in status


def _event_stop(status: str) -> bool:
    if not status.startswith("diverged at t="):
        return False
    return float(status.split("t=")[1].split(" s")[0]) > 0.2


def test_the_probes_mean_what_they_say():
    for name in ("ladrc", "ladrc_ppc"):
        assert fly(PLAIN, name).ok
        assert _envelope_stop(str(fly(ENVELOPE, name).status[0]))
        assert _event_stop(str(fly(EVENT, name).status[0]))


def test_build_flight_states_every_part_of_the_scenario():
    f = build_flight(EVENT, "ladrc_ppc", PlantOptions(kind="reduced"))
    assert [(e.t_s, e.name, e.value) for e in f.events] == [(0.2, "qdot_disturbance_deg_s2",
                                                             5e4)]
    assert f.envelope.max_abs_theta_deg == EVENT.envelope.max_abs_theta_deg
    assert f.duration_s == EVENT.duration_s and f.command == EVENT.command
    assert f.controller.limits is not None  # the aircraft's fin limits reach LADRC-PPC


def test_run_scenario_honours_envelope_and_events():
    for sc, check in ((ENVELOPE, _envelope_stop), (EVENT, _event_stop)):
        res = run_scenario(sc, "reduced")
        assert all(check(m["status"]) for m in res.metrics().values()), res.metrics()


def test_reproduce_honours_envelope_and_events(tmp_path: Path):
    report = reproduce(["reduced"], tmp_path, figures=False,
                       cases={"case1": ENVELOPE, "case2": EVENT})
    assert all(_envelope_stop(m["status"]) for m in report["cases"]["case1"]["reduced"].values())
    assert all(_event_stop(m["status"]) for m in report["cases"]["case2"]["reduced"].values())


def test_monte_carlo_honours_envelope_and_events(tmp_path: Path):
    for sc, check in ((ENVELOPE, _envelope_stop), (EVENT, _event_stop)):
        rows = run_study(sc, tmp_path / sc.name, plant="reduced", runs=3).rows
        assert rows and all(check(r["status"]) for r in rows), [r["status"] for r in rows]


def test_robustness_honours_envelope_and_events():
    clean = [DEFAULT_CASES[0]]
    assert all(r["status"] == "ok" for r in sensor_study(PLAIN, clean))
    for sc in (ENVELOPE, EVENT):
        assert all(r["status"] == "1/1 diverged" for r in sensor_study(sc, clean))


def test_tuning_honours_envelope_and_events():
    grid = TuneGrid(omega_c=(10.0,), omega_o=(40.0,), rho_inf=(0.05,), kappa=(5.0,))
    for sc, check in ((ENVELOPE, _envelope_stop), (EVENT, _event_stop)):
        rows = tune(sc, ["reduced"], ["ladrc"], grid=grid, workers=1).rows["reduced"]["ladrc"]
        assert [check(r["status"]) for r in rows] == [True], rows
        assert rows[0]["delay_margin_s"] is None  # a run that diverges tolerates no delay


@pytest.mark.jsbsim
def test_validation_honours_envelope_and_events():
    conf = configuration("paper_assumptions")
    for sc, check in ((ENVELOPE, _envelope_stop), (EVENT, _event_stop)):
        c = run_pair(sc, conf, "ladrc").comparison()
        assert check(c["status_jsbsim"]) and check(c["status_reduced"]), c


# -- user errors through the CLI: one message, exit 2 -------------------------------------------
def _scenario_file(tmp_path: Path, text: str) -> Path:
    f = tmp_path / "s.toml"
    f.write_text(f'name = "probe"\nduration_s = 0.2\n{text}')
    return f


def _cli(args: list[str], capsys) -> tuple[int, str]:
    rc = main(args)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return rc, err


def test_missing_aircraft_is_a_clear_error(tmp_path: Path, capsys):
    f = _scenario_file(tmp_path, '[plant]\naircraft = "nonexistent"\n')
    for plant in ("reduced", "jsbsim"):
        rc, err = _cli(["run", str(f), "--plant", plant, "--out", str(tmp_path / plant),
                        "--rerun", "off"], capsys)
        assert rc == 2 and "aircraft 'nonexistent' not found" in err and "asv" in err
        assert not (tmp_path / plant).exists()  # no empty output folder left behind


@pytest.mark.jsbsim
def test_trim_failure_is_a_clear_error(tmp_path: Path, capsys):
    f = _scenario_file(tmp_path, "[plant]\naltitude_m = 19000\nspeed_mps = 60\n")
    rc, err = _cli(["run", str(f), "--plant", "jsbsim", "--out", str(tmp_path / "o"),
                    "--rerun", "off"], capsys)
    assert rc == 2 and "trim" in err.lower()


@pytest.mark.jsbsim
def test_broken_vehicle_file_is_a_clear_error(tmp_path: Path, capsys, monkeypatch):
    shutil.copytree(jsbsim_root() / "aircraft" / "asv", tmp_path / "aircraft" / "asv")
    xml = tmp_path / "aircraft" / "asv" / "asv.xml"
    xml.write_text(xml.read_text().replace("<chord unit=\"M\"> 8.0 </chord>",
                                           "<chord unit=\"M\"> eight </chord>"))
    monkeypatch.setenv("ASV_JSBSIM_ROOT", str(tmp_path))
    rc, err = _cli(["run", "case1_nominal", "--plant", "reduced", "--out",
                    str(tmp_path / "o"), "--rerun", "off"], capsys)
    assert rc == 2 and "chord" in err and "not a number" in err
