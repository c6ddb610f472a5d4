"""The controller as a JSBSim system (Systems/ladrc_ppc.xml, ladrc_metrics.xml, sim.inside).

Checks: the XML controller, fed by JSBSim, produces the commands of the Python controller
object replayed on the recorded measurement / applied-elevator / command sequence (LADRC and
LADRC-PPC, both LESOs, both kp rules, command steps, λ clamps, funnel yields, a decimated
sample rate); the metrics the XML accumulates equal the Python metrics of its recorded trace;
the disengaged system leaves the Python loop bit-identical; events, divergence and the funnel
error behave as in the Python loop.
"""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from asv_jsbsim.errors import ConfigurationError, FunnelError
from asv_jsbsim.scenario.build import PlantOptions, build_controller, build_flight, fly
from asv_jsbsim.scenario.load import find_scenario
from asv_jsbsim.scenario.load import load_scenario as _load
from asv_jsbsim.sim.metrics import metrics_from_trace

pytestmark = pytest.mark.jsbsim


def load_scenario(name: str):
    return _load(find_scenario(name))

METRIC_KEYS = ("ct_s", "ct_1e-3_s", "settle_1e-3_s", "av_deg", "sd_deg", "acc_deg2_s",
               "max_e_over_rho", "funnel_violation_samples")


def _doublet(controller: dict, *, frames: int = 1, duration_s: float = 2.0):
    """A ±1° doublet (0.5 s each way from 0.2 s: three command steps) on JSBSim, loop inside."""
    sc = load_scenario("doublet")
    return sc.model_copy(update={
        "duration_s": duration_s, "sample_period_s": 1e-3 * frames,
        "command": sc.command.model_copy(update={"width_s": 0.5, "start_s": 0.2}),
        "plant": sc.plant.model_copy(update={"kind": "jsbsim", "loop": "jsbsim",
                                             "jsbsim_dt_s": 1e-3}),
        "controllers": {"c": sc.controllers["ladrc"].model_validate(controller)}})


def _jsbsim_sample_times(n: int, frames: int, dt: float) -> np.ndarray:
    """The controller's t at each sample as JSBSim computes it: sim time accumulated frame by
    frame (sim_time += dt), minus the engage frame's time."""
    s, times = 0.0, []
    for frame in range(1, 1 + (n - 1) * frames + 1):
        s += dt
        if (frame - 1) % frames == 0:
            times.append(s)
    return np.array(times) - times[0]


CASES = {
    "ladrc-zoh": ({"kind": "ladrc", "leso": "zoh"}, 1),
    "ladrc-euler": ({"kind": "ladrc", "leso": "euler"}, 1),
    "ppc-zoh-wc2": ({"kind": "ladrc_ppc", "leso": "zoh", "widen_rho0": True}, 1),
    "ppc-euler-wc2": ({"kind": "ladrc_ppc", "leso": "euler", "widen_rho0": True}, 1),
    "ppc-zoh-printed": ({"kind": "ladrc_ppc", "kp_rule": "printed", "widen_rho0": True}, 1),
    "ppc-euler-printed": ({"kind": "ladrc_ppc", "leso": "euler", "kp_rule": "printed",
                           "widen_rho0": True}, 1),
    "ppc-zoh-printed-h2ms": ({"kind": "ladrc_ppc", "kp_rule": "printed", "widen_rho0": True}, 2),
    "ppc-zoh-printed-sat2": ({"kind": "ladrc_ppc", "kp_rule": "printed", "widen_rho0": True,
                              "saturation_samples": 2}, 1),
}


@pytest.mark.parametrize("case", CASES)
def test_xml_controller_equals_the_python_controller_replayed(case):
    cfg, frames = CASES[case]
    sc = _doublet(cfg, frames=frames)
    flight = build_flight(sc, "c")
    res = flight.run()
    assert res.ok and res.n_done == round(sc.duration_s / sc.sample_period_s)
    y, r, ua, u = (res.channel(k) for k in ("theta", "command", "u_applied", "u_cmd"))
    ctrl = build_controller(sc, "c", flight.plant)  # a fresh Python object, same parameters
    ctrl.reset(float(y[0]), float(r[0]), 0.0)
    t = _jsbsim_sample_times(len(y), frames, flight.plant.dt)
    u_py = np.array([ctrl.update(float(tk), float(a), float(b), float(c))
                     for tk, a, b, c in zip(t, y, r, ua, strict=True)])
    # 1e-9 relative every sample; 1e-12 deg absolute where u crosses zero
    assert np.all(np.abs(u - u_py) <= 1e-9 * np.abs(u_py) + 1e-12), np.max(np.abs(u - u_py))
    tel = ctrl.telemetry()
    assert res.channel("z3")[-1] == pytest.approx(tel["z3"], rel=1e-9, abs=1e-9)
    m = res.metrics.to_dict()
    if ctrl.has_funnel:
        counts = ctrl.counters()
        assert (m["lambda_clamp_samples"], m["funnel_yield_samples"]) == (
            counts["clamp_samples"], counts["yield_samples"])
        assert res.channel("rho")[-1] == pytest.approx(tel["rho"], rel=1e-9)
        if cfg.get("kp_rule") == "printed":  # the exercise covers clamps and yields
            assert counts["clamp_samples"] > 0
            # (no two saturating commands in a row here: the counted run is checked idle)
            assert (counts["yield_samples"] > 0) == (cfg.get("saturation_samples", 1) == 1)
    # the doublet's three command steps (0 -> 1 -> -1 -> 0) restart LADRC-PPC's funnel
    assert np.count_nonzero(np.diff(r)) == 3


def test_xml_metrics_equal_the_python_metrics_of_the_recorded_trace():
    sc = _doublet({"kind": "ladrc_ppc", "kp_rule": "printed", "widen_rho0": True})
    res = fly(sc, "c")
    ref = metrics_from_trace(res.channel("error"), res.channel("u_cmd"), res.h,
                             rho=res.channel("rho")).to_dict()
    got = res.metrics.to_dict()
    for k in METRIC_KEYS:
        if ref[k] is None:
            assert got[k] is None, k
        else:
            assert got[k] == pytest.approx(ref[k], rel=1e-12, abs=1e-15), k
    off = fly(sc, "c", record=False).metrics.to_dict()
    assert off == got  # recording changes nothing


def test_disengaged_system_leaves_the_python_loop_bit_identical(tmp_path, monkeypatch):
    """The shipped aircraft (system included, idle) flies exactly as a copy without it."""
    from asv_jsbsim.resources import ROOT_ENV, jsbsim_root

    src = jsbsim_root() / "aircraft" / "asv"
    dest = tmp_path / "aircraft" / "asv"
    shutil.copytree(src, dest)
    xml = dest / "asv.xml"
    text, k = re.subn(r'\s*<system file="ladrc_(ppc|metrics)"/>', "", xml.read_text())
    assert k == 2
    xml.write_text(text)
    elev = dest / "Systems" / "elevator.xml"  # the command property is declared here again
    elev.write_text(elev.read_text().replace("<property>               fcs/elevator-cmd-deg",
                                             '<property value="0">    fcs/elevator-cmd-deg'))
    sc = load_scenario("case1_nominal")
    options = PlantOptions(kind="jsbsim")
    with_system = fly(sc, "ladrc_ppc", options)
    monkeypatch.setenv(ROOT_ENV, str(tmp_path))
    without = fly(sc, "ladrc_ppc", options)
    for name in ("theta", "u_cmd", "u_applied", "alpha", "q"):
        assert np.array_equal(with_system.channel(name), without.channel(name)), name


def test_inside_loop_matches_the_python_loop_closely():
    """Regression guard (measured): Case 1 LADRC-PPC, inside vs outside loop differ only by the
    outside loop's one-frame latency: max |Δϑ| 1.9e-3 deg, AV/SD/ACC within 0.5 %."""
    sc = load_scenario("case1_nominal")
    py = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim"))
    xml = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"))
    assert xml.params["loop"] == "jsbsim" and list(xml.channels) == list(py.channels)
    assert np.max(np.abs(xml.channel("theta") - py.channel("theta"))) < 4e-3
    a, b = xml.metrics.to_dict(), py.metrics.to_dict()
    for k in ("av_deg", "sd_deg", "acc_deg2_s"):
        assert a[k] == pytest.approx(b[k], rel=5e-3), k


def test_events_act_at_their_sample():
    """Δ2 = 0.1 deg/s² from t = 3 s (Case 2): the true f jumps by 0.1 between the samples at
    2.999 s and 3.000 s inside JSBSim, as the event rule t_s <= t + 1e-9 says (the rest of the
    change, < 0.01, is the elevator's step times the 5.5 % error of the nominal b0)."""
    sc = load_scenario("case2_perturbed")
    res = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"))
    k = round(3.0 / res.h)
    df = np.diff(res.channel("f_true")[k - 500:k + 500])  # df[499]: from sample k-1 to k
    assert np.argmax(np.abs(df)) == 499 and df[499] == pytest.approx(0.1, abs=0.01)
    assert np.max(np.abs(np.delete(df, 499))) < 0.01


@pytest.mark.parametrize("name", ["m0_scale", "m_alpha_scale", "m_alpha2_scale",
                                  "m_delta_scale", "rho_scale", "jz_scale"])
def test_an_aerodynamic_scale_event_leaves_the_flight_nominal_until_it_acts(name):
    """An event on a scale hook of the aerodynamics: inside JSBSim, the flight before the event
    equals the flight without it, to the bit, and the event then changes it. The event system
    used to create the hook at 0 before the aircraft declared it (JSBSim loads the
    aerodynamics after the systems): jz, rho and m_delta at 0 failed the trim, m0 and m_alpha
    at 0 flew a silently different aircraft from t = 0."""
    sc = load_scenario("case1_nominal").model_copy(update={"duration_s": 0.3})
    opts = PlantOptions(kind="jsbsim", loop="jsbsim")
    ref = fly(sc, "ladrc_ppc", opts)
    ev = sc.model_validate({**sc.model_dump(), "events": [
        {"t_s": 0.2, "set": name, "value": 0.9}]})
    res = fly(ev, "ladrc_ppc", opts)
    k = round(0.2 / res.h)
    a, b = ref.channel("theta"), res.channel("theta")
    assert np.array_equal(a[:k + 1], b[:k + 1])
    assert not np.array_equal(a, b)


def test_divergence_stops_the_run_with_the_python_loops_status():
    sc = load_scenario("case1_nominal")
    sc = sc.model_copy(update={"envelope": sc.envelope.model_copy(
        update={"max_abs_alpha_deg": 1.6})})  # the 1° step takes α past 1.6°
    for record in (True, False):
        res = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"), record=record)
        st = res.status[0]
        assert not st.ok and "alpha" in st.reason and st.t_s > 0
        k = round(st.t_s / res.h)
        assert res.n_done == k + 1  # the samples flown, recorded or not (as the Python loop)
        if record:
            assert res.n_done == k + 1 and abs(res.channel("alpha")[-1]) >= 1.6
            ref = metrics_from_trace(res.channel("error")[:k], res.channel("u_cmd")[:k],
                                     res.h).to_dict()
            got = res.metrics.to_dict()
            for key in ("av_deg", "sd_deg", "acc_deg2_s"):
                assert got[key] == pytest.approx(ref[key], rel=1e-12), key
            assert got["settle_1e-3_s"] is None


def test_a_run_with_no_sample_inside_the_envelope_has_no_mean_in_both_loops():
    """Trimmed outside the envelope (α limit below the trim α; the scenario check refuses this,
    so the loops are called directly): both loops stop at t = 0 after one sample; AV, SD and
    max |e1|/ρ over no sample are None, not 0; ACC (∫u², empty) is 0."""
    from asv_jsbsim.sim.envelope import Envelope
    from asv_jsbsim.sim.inside import simulate_inside
    from asv_jsbsim.sim.loop import simulate

    sc = load_scenario("case1_nominal")
    flight = build_flight(sc, "ladrc_ppc", PlantOptions(kind="jsbsim"))
    plant = flight.plant
    env = Envelope(max_abs_alpha_deg=0.99 * plant.trim_point.alpha_deg)
    for run in (simulate, simulate_inside):
        for record in (True, False):
            res = run(plant, build_controller(sc, "ladrc_ppc", plant), flight.command, 0.1,
                      envelope=env, record=record)
            m = res.metrics.to_dict()
            assert res.status[0].t_s == 0.0 and "alpha" in res.status[0].reason
            assert res.n_done == 1, (run.__name__, record)
            assert m["av_deg"] is None and m["sd_deg"] is None and m["max_e_over_rho"] is None
            assert m["acc_deg2_s"] == 0.0 and m["funnel_violation_samples"] == 0


def test_restart_outside_the_funnel_is_a_funnel_error():
    """The doublet's 2° reversal leaves ρ0 = 1.5°: without widen_rho0 both loops refuse."""
    sc = _doublet({"kind": "ladrc_ppc"})
    with pytest.raises(FunnelError):
        fly(sc, "c")
    with pytest.raises(FunnelError):
        fly(sc, "c", PlantOptions(loop="python"))


def test_sensor_effects_need_the_python_loop():
    sc = load_scenario("noisy_sensor")
    with pytest.raises(ConfigurationError, match="loop = 'python'"):
        fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"), duration_s=0.01)


def test_the_systems_defaults_are_the_python_constants():
    """No second copy: the XML defaults of the metric tolerances and the envelope are those of
    sim.metrics / sim.envelope (asv_jsbsim writes its own before every flight anyway)."""
    from asv_jsbsim.plants.vehicle import _system_declarations, aircraft_dir
    from asv_jsbsim.sim.envelope import DEFAULT_ENVELOPE
    from asv_jsbsim.sim.inside import metrics_properties

    path = aircraft_dir("asv") / "Systems" / "ladrc_metrics.xml"
    declared = _system_declarations(path)
    for name, value in metrics_properties(DEFAULT_ENVELOPE).items():
        assert declared[name] == value, name


def test_validation_paper_assumptions_within_1e3_deg_with_the_loop_inside():
    """With every assumption of the reduced model enforced (validation's paper_assumptions),
    the loop inside JSBSim removes the outside loop's one-frame latency; with the attitude
    integrated by AB3 (simulation/integrator/position/rotational = 4) JSBSim and the reduced
    model agree within 1e-3 deg at dt = 1 ms on Case 1 and the doublet (regression guard,
    measured: 2.2e-4 and 5.2e-4 deg; 1.35e-3 and 2.0e-2 with JSBSim's default Euler)."""
    from asv_jsbsim.studies.validation import configuration, run_pair

    conf = configuration("paper_assumptions")
    for name, limit in (("case1_nominal", 1e-3), ("doublet", 1e-3)):
        sc = load_scenario(name)
        sc = sc.model_copy(update={"plant": sc.plant.model_copy(
            update={"loop": "jsbsim", "rotational_integrators": (1, 4)})})
        c = run_pair(sc, conf, "ladrc_ppc").comparison()
        assert c["jsbsim_dt_s"] == 1e-3 and c["max_abs_dtheta_deg"] < limit, name


def test_an_aircraft_taking_its_engine_from_the_roots_engine_folder_flies_from_copies(
        monkeypatch, engine_root):
    """A user's root whose ASV takes its engine and thruster from the root's engine/ folder
    (the usual JSBSim layout): the copies the tool flies (the loop inside JSBSim, the flat
    Earth) lost that folder and failed to load, naming a temporary folder. They fly as the
    aircraft itself, to the bit, with the same engine inline in the shipped one."""
    from asv_jsbsim.resources import ROOT_ENV

    sc = load_scenario("case2_perturbed").model_copy(update={"duration_s": 0.2})
    cases = [PlantOptions(kind="jsbsim", loop="jsbsim"),
             PlantOptions(kind="jsbsim", flat_earth=True)]
    shipped = [fly(sc, "ladrc_ppc", o) for o in cases]
    monkeypatch.setenv(ROOT_ENV, str(engine_root))
    for ref, opts in zip(shipped, cases, strict=True):
        got = fly(sc, "ladrc_ppc", opts)
        assert np.array_equal(got.channel("theta"), ref.channel("theta"))
