"""The JSBSim plant: trimmed start, operating point, one-frame latency, applied elevator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asv_jsbsim.plants.base import Plant
from asv_jsbsim.plants.jsbsim.plant import JSBSimPlant
from asv_jsbsim.plants.reduced import FlightCondition, control_effectiveness
from asv_jsbsim.scenario.build import run_scenario
from asv_jsbsim.scenario.load import load_scenario, shipped_scenarios

pytestmark = pytest.mark.jsbsim

#: Scenarios where keeping e1 inside ±ρ(t) is physically impossible (README "Limits"): the gust
#: jumps α by 0.57° when ρ ≈ ρ∞ = 0.05°. (Under actuator_saturation the funnel yields while the
#: fin is saturated, so e1 stays inside the funnel the controller enforces.)
NOT_POSSIBLE = {"gust"}


@pytest.fixture(scope="module")
def plant() -> JSBSimPlant:
    return JSBSimPlant()


def test_is_a_plant_and_starts_at_the_trimmed_operating_point(plant):
    assert isinstance(plant, Plant)
    s = plant.reset()
    assert s.theta == 0.0 and s.u_applied == pytest.approx(0.0, abs=1e-9)
    assert s.alpha == pytest.approx(plant.trim_point.alpha_deg, abs=1e-9)
    # b0 is eq. (4) at JSBSim's trimmed q̄; against the reduced model's b from the ISA q̄:
    # the two q̄ agree to JSBSim's unit-conversion accuracy (~1e-4 relative).
    b_isa = control_effectiveness(plant.vehicle, FlightCondition(12000.0, 1000.0))
    assert plant.b0 == pytest.approx(b_isa, rel=2e-3)


def test_one_frame_latency_of_the_outside_loop(plant):
    """A command written after sample k first moves q at sample k+2 (measured, documented)."""
    s0 = plant.reset()
    q = [s0.q]
    applied = [s0.u_applied]
    for u in (1.0, 1.0, 1.0, 1.0):
        s = plant.step(u)
        q.append(s.q)
        applied.append(s.u_applied)
    dq = np.diff(q)
    # sample 1 was integrated with the trim elevator: only the tiny trim residual moves q
    assert abs(dq[0]) < 1e-6
    # from sample 2 on the elevator acts: Δq ≈ b·δ_applied·h over one sample (eq. 3; the
    # stiffness term is O(h²) here), nose-down since mδ < 0 — 10 % covers Tustin vs ZOH
    assert dq[1] == pytest.approx(plant.b0 * applied[2] * plant.h, rel=0.1)
    assert dq[1] < 0
    assert applied[1] == pytest.approx(0.0, abs=1e-12)  # what drove [t0, t1]
    # the lag (150 rad/s, Tustin) moves the fin part-way in the first frame, then more
    assert 0.0 < applied[2] < applied[3] < applied[4] <= 1.0


def test_applied_elevator_respects_the_limit(plant):
    limit = abs(plant.trim_point.elevator_deg) + 0.5  # (the limit holds in the trim too)
    p = JSBSimPlant(elevator_limit_deg=limit)
    s = p.reset()
    for _ in range(200):
        s = p.step(5.0)
    assert s.extras["elevator_deg"] == pytest.approx(limit, abs=1e-9)
    assert s.u_applied < 5.0


def test_two_runs_are_bit_identical():
    def run():
        sc = load_scenario("scenarios/case1_nominal.toml")
        r = run_scenario(sc, "jsbsim", ["ladrc_ppc"])
        return r.results["ladrc_ppc"].channel("theta")
    a, b = run(), run()
    assert np.array_equal(a, b)


@pytest.mark.parametrize("path", shipped_scenarios(), ids=lambda p: p.stem)
def test_every_shipped_scenario_runs_on_both_plants(path):
    sc = load_scenario(path)
    for plant in ("reduced", "jsbsim"):
        res = run_scenario(sc, plant)
        for name, r in res.results.items():
            assert r.ok, (plant, name, r.status)
            for ch in ("theta", "u_cmd", "u_applied", "z3"):
                assert np.all(np.isfinite(r.channel(ch))), (plant, name, ch)
            m = r.metrics.to_dict()
            assert all(v is None or math.isfinite(v) for v in m.values()
                       if isinstance(v, float))
            ctrl = sc.controllers[name]
            if sc.command.kind != "sine":
                assert abs(r.channel("error")[-1]) < 0.05, (plant, name)  # settled by the end
            if ctrl.kind == "ladrc_ppc" and ctrl.kp_rule == "wc2" and sc.name not in NOT_POSSIBLE:
                # the law keeps the *estimated* error x1c − z1 inside ρ; the true error may
                # exceed it by the LESO error (measured ≤ 3 % on large_step and doublet)
                assert m["max_e_over_rho"] < 1.05, (plant, name, m["max_e_over_rho"])


def test_controller_fed_the_applied_elevator_in_saturation():
    sc = load_scenario("scenarios/actuator_saturation.toml")
    r = run_scenario(sc, "jsbsim", ["ladrc"]).results["ladrc"]
    cmd, applied = r.channel("u_cmd"), r.channel("u_applied")
    assert np.max(np.abs(cmd - applied)) > 0.1  # the limit was hit
    # the loop recovers: the final error is small and the elevator is off the limit
    assert abs(r.channel("error")[-1]) < 0.05


def test_ppc_funnel_yields_to_a_saturated_fin_instead_of_a_limit_cycle():
    """Without the yield, the barrier gain at the funnel edge drives the rate-limited fin
    bang-bang between its stops (measured: ACC ≈ 670 deg²·s, λ clamped 3500 samples, final
    |e| ≈ 1.4°); with it the loop settles (ACC ≈ 9, |e| ≤ 1e-3° at 2.1 s, for good from 3.15 s)."""
    sc = load_scenario("scenarios/actuator_saturation.toml")
    ppc_off = sc.controllers["ladrc_ppc"].model_copy(update={"yield_on_saturation": False})
    off = sc.model_copy(update={"controllers": {"ladrc_ppc": ppc_off}})
    on = run_scenario(sc, "jsbsim", ["ladrc_ppc"]).results["ladrc_ppc"]
    cycling = run_scenario(off, "jsbsim", ["ladrc_ppc"]).results["ladrc_ppc"]
    m_on, m_off = on.metrics.to_dict(), cycling.metrics.to_dict()
    assert m_off["acc_deg2_s"] > 100 and m_off["lambda_clamp_samples"] > 1000
    assert m_off["funnel_yield_samples"] == 0
    late = on.t[: on.n_done] > 3.0
    fin = on.channel("elevator_deg")
    assert np.all(np.abs(fin[late]) < 1.5 - 0.05)  # off both stops: no limit cycle
    assert np.max(np.abs(cycling.channel("error")[late])) > 0.5
    assert m_on["acc_deg2_s"] < 20 and m_on["ct_1e-3_s"] is not None
    assert m_on["funnel_yield_samples"] > 0 and m_on["lambda_clamp_samples"] == 0
    assert m_on["max_e_over_rho"] < 1.0


def test_reset_reuses_an_untouched_trim_and_rebuilds_a_used_one():
    """simulate() resets the plant it is given; a plant fresh from its constructor is reused
    (one trim per Monte Carlo run, not two) and gives the same bits as a rebuilt one."""
    p = JSBSimPlant()
    fdm = p.fdm
    p.reset()
    assert p.fdm is fdm  # untouched: reused
    a = [p.step(0.5).theta for _ in range(50)]
    p.reset()
    assert p.fdm is not fdm  # it had moved: a new FDM, trimmed again
    b = [p.step(0.5).theta for _ in range(50)]
    assert a == b
    fdm = p.fdm
    p.reset()
    p.fdm.run()  # advanced outside the plant: rebuilt
    p.reset()
    assert p.fdm is not fdm
    fdm = p.fdm
    p.set_perturbation("m0_scale", 1.1)  # changed: rebuilt with the nominal value
    p.reset()
    assert p.fdm is not fdm and p.props.node("asv/scale/m0").get_double_value() == 1.0


def test_ppc_funnel_yield_stops_a_noise_driven_rate_limit_cycle():
    """σ = 0.02° of seeded sensor noise (below ρ∞ = 0.05°) makes LADRC-PPC's high-gain command
    step faster than the fin's 300 deg/s; without the yield that grows into a 1.3° limit cycle
    (measured ACC 281 deg²·s, 1086 λ clamps), with it the loop stays within ~0.05° (ACC 3.4)."""
    from asv_jsbsim.control.controllers import LADRCPPC
    from asv_jsbsim.plants.sensor import SensedPlant
    from asv_jsbsim.sim.commands import Step
    from asv_jsbsim.sim.loop import simulate

    out = {}
    for on in (True, False):
        p = SensedPlant(JSBSimPlant(), noise_std_deg=0.02, seed=0)
        c = LADRCPPC(p.b0, limits=p.actuator_limits(), yield_on_saturation=on)
        r = simulate(p, c, Step(amplitude_deg=1.0), 4.0)
        assert r.ok
        out[on] = (r.metrics.to_dict(), float(np.max(np.abs(r.channel("error")[-1000:]))))
    (m_on, tail_on), (m_off, tail_off) = out[True], out[False]
    assert tail_off > 0.5 and m_off["acc_deg2_s"] > 100 and m_off["lambda_clamp_samples"] > 500
    assert tail_on < 0.1 and m_on["acc_deg2_s"] < 10 and 0 < m_on["funnel_yield_samples"] < 100


def test_fin_limits_in_u_coordinates_follow_overrides_and_the_ideal_ablation():
    from asv_jsbsim.control.controllers import ActuatorLimits

    p = JSBSimPlant(elevator_limit_deg=1.5, elevator_rate_limit_deg_s=60.0)
    lim = p.actuator_limits()
    trim = p.trim_point.elevator_deg  # −0.783°: the nose-up travel left is only 0.717°
    assert lim == ActuatorLimits(-1.5 - trim, 1.5 - trim, 60.0)
    p.fdm["asv/ablation/ideal-actuator"] = 1.0
    assert p.actuator_limits().rate_deg_s is None  # the ideal path has no slew limit


def test_ablation_after_trim_keeps_the_full_physics_trim_and_survives_resets():
    full = JSBSimPlant(flat_earth=True)
    p = JSBSimPlant(flat_earth=True, ablation_after_trim={"asv/ablation/pitch-damping": 0.0})
    assert p.trim_point.alpha_deg == full.trim_point.alpha_deg  # trimmed before the switch
    assert p.fdm["asv/ablation/pitch-damping"] == 0.0
    p.step(0.1)
    p.reset()  # rebuilt and trimmed again: the switch is set again
    assert p.fdm["asv/ablation/pitch-damping"] == 0.0
    assert p.describe()["ablation_after_trim"] == {"asv/ablation/pitch-damping": 0.0}
    with pytest.raises(KeyError):
        JSBSimPlant(ablation_after_trim={"asv/ablation/pitch-dampnig": 0.0})


def test_the_plant_flies_the_aircraft_it_names(tmp_path):
    """A copy of the ASV under another name with twice the pitch inertia: the JSBSim plant
    loads that aircraft (JSBSim's own inertia property), and its b0 (eq. 4) halves with it."""
    import shutil

    from asv_jsbsim.resources import default_jsbsim_root

    src = default_jsbsim_root() / "aircraft" / "asv"
    dst = tmp_path / "aircraft" / "asv2"
    shutil.copytree(src, dst)
    (dst / "asv.xml").rename(dst / "asv2.xml")
    xml = dst / "asv2.xml"
    xml.write_text(xml.read_text().replace("9834.1619903 </iyy>", "19668.3239806 </iyy>"))
    base, twice = JSBSimPlant(), JSBSimPlant("asv2", root=tmp_path)
    iyy = [p.fdm["inertia/iyy-slugs_ft2"] for p in (base, twice)]
    assert iyy[1] == pytest.approx(2 * iyy[0], rel=1e-9)
    assert twice.b0 == pytest.approx(base.b0 / 2, rel=1e-6)


def _count_loads(monkeypatch) -> list:
    """Record every aircraft load of acquire_fdm (a recycled FDM is not loaded)."""
    from asv_jsbsim.plants.jsbsim import recycle as fdm_module

    loads: list = []
    real = fdm_module.create_fdm

    def counted(*args, **kw):
        loads.append(kw.get("name"))
        return real(*args, **kw)

    monkeypatch.setattr(fdm_module, "create_fdm", counted)
    monkeypatch.setattr(fdm_module, "_POOL", {})
    return loads


@pytest.mark.parametrize("loop", ["python", "jsbsim"])
def test_a_released_fdm_is_recycled_and_flies_the_same_bits(monkeypatch, loop):
    """A plant that is gone (or reset after flying) releases its FDM; the next plant of the
    same aircraft files, dt and planet takes it back instead of loading the aircraft again,
    reset to the freshly loaded state (JSBSim's reset_to_initial_conditions and every writable
    property as after the load). A flight on it equals a flight on a new load to the bit,
    whatever flew on it before (other perturbations, the other loop's system engaged)."""
    from asv_jsbsim.scenario.build import PlantOptions, fly

    loads = _count_loads(monkeypatch)
    sc = load_scenario("scenarios/case3_montecarlo.toml").model_copy(update={"duration_s": 0.6})
    p1 = {"m_alpha_scale": 1.1, "jz_scale": 0.9, "m_delta_scale": 1.05}
    p2 = {"m_alpha_scale": 0.93, "jz_scale": 1.2, "m_delta_scale": 0.8, "m0_scale": 1.3}

    def run(pert, how=loop):
        return fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", perturbations=pert, loop=how))

    fresh = run(p1)
    assert len(loads) == 1
    run(p2, "jsbsim")
    run(p2, "python")
    again = run(p1)
    assert len(loads) == 1  # three more flights, no new load
    assert set(fresh.channels) == set(again.channels) and fresh.n_done == again.n_done > 0
    for name in fresh.channels:
        assert np.array_equal(fresh.channels[name], again.channels[name], equal_nan=True), name
    assert fresh.metrics.to_dict() == again.metrics.to_dict()


def test_a_recycled_flat_earth_fdm_flies_the_same_bits(monkeypatch):
    """The same for the flat-like planet (loaded from a temporary copy that is gone when the FDM
    is recycled), after a flight with an ablation switch set after the trim and one with other
    rotational integrators (a choice JSBSim's own reset keeps: the restore undoes it)."""
    from asv_jsbsim.control.controllers import LADRCPPC
    from asv_jsbsim.sim.commands import Step
    from asv_jsbsim.sim.loop import simulate

    loads = _count_loads(monkeypatch)

    def run(**kw):
        p = JSBSimPlant(flat_earth=True, **kw)
        return simulate(p, LADRCPPC(b0=p.b0), Step(amplitude_deg=1.0), 0.5).channels

    a = run()
    run(ablation_after_trim={"asv/ablation/cancel-lift": 1.0})
    run(integrators=(2, 2))  # JSBSim's reset keeps the integrator choice: the restore does not
    b = run()
    assert len(loads) == 1
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


def test_an_fdm_still_held_or_of_changed_files_is_not_recycled(monkeypatch, tmp_path):
    """Recycling never hands out an FDM somebody still references, and a changed aircraft file
    (size or modification time) means a new load."""
    import os
    import shutil

    from asv_jsbsim.resources import default_jsbsim_root

    loads = _count_loads(monkeypatch)
    p = JSBSimPlant()
    held = p.fdm
    del p
    q = JSBSimPlant()
    assert q.fdm is not held and len(loads) == 2
    del q, held
    JSBSimPlant()  # the two released FDMs: one of them, no load
    assert len(loads) == 2

    shutil.copytree(default_jsbsim_root() / "aircraft" / "asv", tmp_path / "aircraft" / "asv")
    JSBSimPlant(root=tmp_path)  # another root: a load, then released
    assert len(loads) == 3
    JSBSimPlant(root=tmp_path)
    assert len(loads) == 3
    xml = tmp_path / "aircraft" / "asv" / "Systems" / "elevator.xml"
    st = xml.stat()
    os.utime(xml, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    JSBSimPlant(root=tmp_path)
    assert len(loads) == 4


def test_the_recycling_pool_is_bounded(monkeypatch, tmp_path):
    """At most a few aircraft/dt combinations keep released FDMs: flying many others (here 6
    values of dt) does not keep an FDM per combination alive."""
    from asv_jsbsim.plants.jsbsim import recycle as fdm_module

    _count_loads(monkeypatch)
    monkeypatch.setattr(fdm_module, "_FRESH", {})
    for k in range(6):
        JSBSimPlant(h=(k + 1) * 1e-3, dt=1e-3 * (k + 1))
    assert len(fdm_module._POOL) == fdm_module._POOL_KEYS
    assert sum(len(v) for v in fdm_module._POOL.values()) <= fdm_module._POOL_KEYS
    assert set(fdm_module._FRESH) == set(fdm_module._POOL)


def test_a_failed_reset_leaves_a_plant_that_the_next_reset_rebuilds(monkeypatch):
    """A trim that fails after the plant released its FDM: the error reaches the caller, and
    the next reset builds and trims a working FDM again."""
    from asv_jsbsim.errors import TrimError
    from asv_jsbsim.plants.jsbsim import plant as plant_module

    p = JSBSimPlant()
    for _ in range(5):
        p.fdm.run()  # moved outside the plant: the next reset rebuilds
    real = plant_module.trim

    def fail_once(fdm):
        monkeypatch.setattr(plant_module, "trim", real)
        raise TrimError("trim failed (test)")

    monkeypatch.setattr(plant_module, "trim", fail_once)
    with pytest.raises(TrimError):
        p.reset()
    s = p.reset()
    assert s.theta == 0.0 and p.step(0.1).t == pytest.approx(p.h)


def test_an_fdm_whose_set_up_failed_or_whose_flight_ended_non_finite_is_not_recycled(
        monkeypatch):
    """A trim at a NaN altitude leaves JSBSim's atmosphere in a state its reset does not undo
    (every later plant of the process failed its trim at "h = nan"): such an FDM, and one that
    flew into non-finite states, is dropped; the next plant loads a new one and flies as a
    fresh process does."""
    from asv_jsbsim.control.controllers import LADRCPPC
    from asv_jsbsim.errors import ConfigurationError, TrimError
    from asv_jsbsim.sim.commands import Step
    from asv_jsbsim.sim.loop import simulate

    loads = _count_loads(monkeypatch)

    def flight():
        p = JSBSimPlant()
        return simulate(p, LADRCPPC(b0=p.b0), Step(amplitude_deg=1.0), 0.3).channels

    reference = flight()
    assert len(loads) == 1
    with pytest.raises(ConfigurationError, match="must be finite"):
        FlightCondition(float("nan"), 1000.0)
    bad = FlightCondition(12_000.0, 1000.0)
    object.__setattr__(bad, "altitude_m", float("nan"))  # past the check: the FDM sees NaN
    with pytest.raises(TrimError):
        JSBSimPlant(condition=bad)
    assert len(loads) == 1  # it had the recycled FDM, now dropped
    p = JSBSimPlant()  # a new load, not the poisoned FDM
    assert len(loads) == 2
    with pytest.raises(ConfigurationError, match="expected finite numbers"):
        p.set_perturbation("qdot_disturbance_deg_s2", float("nan"))
    for _ in range(3):
        p.step(float("nan"))  # (a NaN command: JSBSim's state turns non-finite)
    assert not math.isfinite(p.step(0.0).theta)
    p.reset()  # its non-finite FDM is dropped: a new load
    assert len(loads) == 3
    again = flight()
    for name in reference:
        assert np.array_equal(reference[name], again[name], equal_nan=True), name
