"""LADRC (eq. 51) and LADRC-PPC (eqs. 12–19) in closed loop on the reduced model (eqs. 1–4).

Truths: the analytic (s + ωc)² step response; an exact sampled-data recursion written here;
the paper's Case 1 (§4.2–4.3, Table 1) as *shape* claims with the thresholds of the issue; the
funnel ρ(t) of eq. (14) computed here.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from asv_jsbsim.control.controllers import LADRC, LADRCPPC, WIDEN_MARGIN, ActuatorLimits
from asv_jsbsim.errors import FunnelError
from asv_jsbsim.plants.reduced import ReducedPitchModel
from asv_jsbsim.sim.commands import Piecewise, Step
from asv_jsbsim.sim.loop import simulate

OMEGA_C = 10.0  # §4.3
RHO0, RHO_INF, KAPPA = 1.5, 0.05, 5.0  # §4.3


def rho_eq14(t, rho0=RHO0):
    return (rho0 - RHO_INF) * np.exp(-KAPPA * np.asarray(t, float)) + RHO_INF


# --- LADRC on a pure double integrator ----------------------------------------------------

def run_double_integrator(vehicle, condition, h, duration, disc="zoh"):
    plant = ReducedPitchModel(vehicle, condition, h=h)
    # b0 = b exactly; the plant starts at rest and f ≡ 0, so the LESO's reset state
    # z = (y0, 0, 0) is the true extended state: no observer transient
    ctl = LADRC(plant.b0, h=h, omega_o=200.0, omega_c=OMEGA_C, discretisation=disc)
    return plant, simulate(plant, ctl, Step(amplitude_deg=1.0), duration)


def sampled_pd_response(h, n, b):
    """Exact sampled-data loop: ZOH u_k = (ωc²·e_k − 2ωc·x2_k)/b on ẍ = b·u, e = 1 − x1."""
    x1 = x2 = 0.0
    out = np.zeros(n)
    for k in range(n):
        out[k] = 1.0 - x1
        bu = OMEGA_C**2 * (1.0 - x1) - 2 * OMEGA_C * x2
        x1, x2 = x1 + h * x2 + 0.5 * h * h * bu, x2 + h * bu
    return out


def test_ladrc_double_integrator_matches_s_plus_wc_squared(double_integrator_vehicle,
                                                           case1_condition):
    h = 1e-3
    plant, r = run_double_integrator(double_integrator_vehicle, case1_condition, h, 1.5)
    assert plant.K * double_integrator_vehicle.m_delta == pytest.approx(plant.b0, rel=1e-15)
    t, e = r.t, r.channel("error")
    # the LESO sits on the true state: z1 = x1 and z3 = f = 0 up to rounding
    assert np.max(np.abs(r.channel("z1") - r.channel("theta"))) < 1e-12
    assert np.max(np.abs(r.channel("z3"))) < 1e-9
    # (1) the sampled-data loop written out here, exactly (RK4 is exact for constant ẍ)
    np.testing.assert_allclose(e, sampled_pd_response(h, len(t), plant.b0), rtol=0, atol=1e-12)
    # (2) the continuous (s + ωc)² response e(t) = (1 + ωc t)·e^{−ωc t}. The ZOH acts like a
    # delay of h/2, so the gap is ≈ (h/2)·max|ė| = (h/2)·ωc/e = 1.84e-3; allow 1.5× that
    analytic = (1.0 + OMEGA_C * t) * np.exp(-OMEGA_C * t)
    gap = np.max(np.abs(e - analytic))
    bound = 1.5 * (h / 2) * OMEGA_C / math.e
    assert gap <= bound, (gap, bound)
    assert gap >= 0.5 * (h / 2) * OMEGA_C / math.e  # the sampling effect is really there
    # a second-order response has no overshoot (e ≥ 0) and ends at the command
    assert np.min(e) > -1e-3 and abs(e[-1]) < 1e-4


def test_ladrc_double_integrator_gap_is_sampling_effect(double_integrator_vehicle,
                                                        case1_condition):
    gaps = {}
    for h in (1e-3, 1e-4):
        _, r = run_double_integrator(double_integrator_vehicle, case1_condition, h, 0.6)
        analytic = (1.0 + OMEGA_C * r.t) * np.exp(-OMEGA_C * r.t)
        gaps[h] = np.max(np.abs(r.channel("error") - analytic))
    # O(h): ten times smaller step, ~10× smaller gap (require ≥ 7×)
    assert gaps[1e-4] <= gaps[1e-3] / 7.0, gaps


def test_ladrc_double_integrator_euler_leso(double_integrator_vehicle, case1_condition):
    h = 1e-3
    _, r = run_double_integrator(double_integrator_vehicle, case1_condition, h, 1.5, "euler")
    analytic = (1.0 + OMEGA_C * r.t) * np.exp(-OMEGA_C * r.t)
    # the Euler LESO adds its own O(ωo·h) estimation error (ωo·h = 0.2 here, measured
    # 1.6e-3 in total); same bound as the ZOH case
    assert np.max(np.abs(r.channel("error") - analytic)) <= 1.5 * (h / 2) * OMEGA_C / math.e


def test_ladrc_rejects_a_constant_disturbance(vehicle_factory, case1_condition):
    """f = K·m0 constant (mα = mα² = 0): z3 → f and the error → 0 despite z3(0) = 0."""
    v = vehicle_factory(m_alpha=0.0, m_alpha2=0.0, m0=0.002)
    plant = ReducedPitchModel(v, case1_condition)
    r = simulate(plant, LADRC(plant.b0), Step(amplitude_deg=1.0), 3.0)
    f = plant.K * v.m0  # eq. (4)
    # after 3 s the ωc = 10 loop and ωo = 40 observer transients are ≲ e^{−25}
    assert r.channel("z3")[-1] == pytest.approx(f, rel=1e-9)
    assert abs(r.channel("error")[-1]) < 1e-9
    assert r.metrics.to_dict()["converged"] is True


# --- the paper's Case 1 ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def case1(vehicle_factory, case1_condition):
    """1° step, 4 s, nominal model, h = 1 ms (§4.2–4.3): LADRC and LADRC-PPC (two kp rules)."""
    out = {}
    for key, make in (("ladrc", lambda b: LADRC(b)),
                      ("wc2", lambda b: LADRCPPC(b, kp_rule="wc2")),
                      ("printed", lambda b: LADRCPPC(b, kp_rule="printed"))):
        plant = ReducedPitchModel(vehicle_factory(), case1_condition, h=1e-3)
        ctl = make(plant.b0)
        out[key] = (simulate(plant, ctl, Step(amplitude_deg=1.0), 4.0), ctl)
    return out


def test_case1_runs_are_healthy(case1):
    for key, (r, _) in case1.items():
        assert r.ok and r.n_done == 4000, key
        assert r.metrics.to_dict()["converged"] is True, key
        assert np.all(np.isfinite(r.channel("u_cmd"))), key


def test_case1_ppc_wc2_keeps_error_inside_funnel(case1):
    r, ctl = case1["wc2"]
    e = r.channel("error")
    ratio = np.abs(e) / rho_eq14(r.t)  # the true error against ρ(t) of eq. (14), here
    assert np.max(ratio) < 1.0  # measured 0.79
    np.testing.assert_allclose(r.channel("rho"), rho_eq14(r.t), rtol=1e-14)
    m = r.metrics.to_dict()
    assert m["funnel_violation_samples"] == 0 and m["lambda_clamp_samples"] == 0
    assert m["max_e_over_rho"] == pytest.approx(float(np.max(ratio)), rel=1e-12)
    assert ctl.clamp_count == 0


def test_case1_ppc_wc2_faster_than_ladrc_as_in_table1(case1):
    lad = case1["ladrc"][0].metrics.to_dict()
    ppc = case1["wc2"][0].metrics.to_dict()
    # issue thresholds (Table 1 shape: CT 2.57:1, AV 2.33:1, ACC 1:1.03);
    # measured CT 2.873 s vs 1.123 s (2.56:1), AV 1.44:1, ACC 1:1.031
    assert lad["ct_s"] / ppc["ct_s"] >= 2.0
    assert lad["av_deg"] / ppc["av_deg"] >= 1.4
    assert 1.00 <= ppc["acc_deg2_s"] / lad["acc_deg2_s"] <= 1.10


def test_case1_ppc_printed_gain_is_not_faster(case1):
    """kp = ρ∞·ωc² (printed after eq. 48): a measured fact — not faster than LADRC."""
    lad = case1["ladrc"][0].metrics.to_dict()
    prn = case1["printed"][0].metrics.to_dict()
    _, ctl = case1["printed"]
    assert ctl.kp == pytest.approx(RHO_INF * OMEGA_C**2, rel=1e-15)
    assert prn["ct_s"] >= lad["ct_s"]  # measured 3.056 s vs 2.873 s
    assert prn["av_deg"] >= lad["av_deg"]  # measured 0.109 vs 0.059 deg
    # with the weak gain the error leaves the shrinking funnel (λ clamped)
    assert prn["funnel_violation_samples"] > 0


# --- funnel entry, clamp and restart --------------------------------------------------------

def test_initial_error_outside_rho0_raises(stub_vehicle, case1_condition):
    plant = ReducedPitchModel(stub_vehicle, case1_condition)
    with pytest.raises(FunnelError, match=r"not inside the funnel.*rho0 = 1\.5"):
        simulate(plant, LADRCPPC(plant.b0), Step(amplitude_deg=2.0), 0.1)
    ctl = LADRCPPC(plant.b0)
    with pytest.raises(FunnelError, match="widen_rho0"):
        ctl.reset(0.0, 1.5, 0.0)  # |e(0)| = ρ0 is not inside (eq. 14 needs |e(0)| < ρ0)
    with pytest.raises(FunnelError):
        ctl.reset(0.0, -1.6, 0.0)  # the sign does not matter
    assert issubclass(FunnelError, ValueError)
    ctl.reset(0.0, 1.49, 0.0)  # inside: accepted, ρ0 unchanged
    assert ctl.rho0_used == RHO0


def test_widen_rho0_widens_instead(stub_vehicle, case1_condition):
    plant = ReducedPitchModel(stub_vehicle, case1_condition)
    ctl = LADRCPPC(plant.b0, widen_rho0=True)
    r = simulate(plant, ctl, Step(amplitude_deg=2.0), 1.0)
    assert ctl.rho0_used == pytest.approx(2.0 / WIDEN_MARGIN, rel=1e-15)  # |λ(0)| = 0.9
    assert WIDEN_MARGIN == 0.9
    assert r.channel("rho")[0] == pytest.approx(2.0 / 0.9, rel=1e-15)
    np.testing.assert_allclose(r.channel("rho"), rho_eq14(r.t, 2.0 / 0.9), rtol=1e-14)
    assert np.all(np.isfinite(r.channel("u_cmd")))
    # inside but within 0.9·ρ0 of the edge: widened too; well inside: left alone
    for amp, expected in ((1.4, 1.4 / 0.9), (1.0, RHO0)):
        c = LADRCPPC(plant.b0, widen_rho0=True)
        c.reset(0.0, amp, 0.0)
        assert c.rho0_used == pytest.approx(expected, rel=1e-15)


def test_widen_rho0_per_run(stub_vehicle, case1_condition):
    amps = np.array([1.0, 2.0, -3.0])
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=3)
    ctl = LADRCPPC(plant.b0, widen_rho0=True)
    r = simulate(plant, ctl, np.tile(amps, (100, 1)), 0.1)
    np.testing.assert_allclose(ctl.rho0_used, [1.5, 2.0 / 0.9, 3.0 / 0.9], rtol=1e-15)
    np.testing.assert_allclose(r.channels["rho"][0], [1.5, 2.0 / 0.9, 3.0 / 0.9], rtol=1e-15)


def test_clamp_active_never_gives_nan_or_inf(stub_vehicle, case1_condition):
    """1.4° step, ρ0 = 1.5, printed gain: the error leaves the funnel and λ is clamped."""
    plant = ReducedPitchModel(stub_vehicle, case1_condition)
    ctl = LADRCPPC(plant.b0, kp_rule="printed", rho0=1.5)
    r = simulate(plant, ctl, Step(amplitude_deg=1.4), 4.0)
    assert ctl.clamp_count > 0  # measured 897 samples
    lam_raw = np.abs(r.channel("lambda"))
    assert np.max(lam_raw) > 1.0  # the estimated error really left the funnel
    assert int(np.sum(lam_raw > 1.0 - ctl.clamp_margin)) == ctl.clamp_count
    for name in ("u_cmd", "z1", "z2", "z3", "theta"):
        assert np.all(np.isfinite(r.channel(name))), name
    # the clamp bounds ε by atanh(1 − δ) ≈ 7.25, so |u| ≤ (kp·7.25 + kd|z2| + |z3|)/|b0|
    z2, z3 = r.channel("z2"), r.channel("z3")
    u_bound = (ctl.kp * 7.26 + ctl.kd * np.abs(z2) + np.abs(z3)) / abs(plant.b0)
    assert np.all(np.abs(r.channel("u_cmd")) <= u_bound)
    assert r.metrics.to_dict()["lambda_clamp_samples"] == ctl.clamp_count


def test_restart_on_step_restarts_funnel_at_command_jump(stub_vehicle, case1_condition):
    cmd = Piecewise(times_s=[0.0, 2.0], values_deg=[0.0, 1.0])
    k_jump = 2000
    runs = {}
    for restart in (True, False):
        plant = ReducedPitchModel(stub_vehicle, case1_condition)
        ctl = LADRCPPC(plant.b0, restart_on_step=restart)
        runs[restart] = (simulate(plant, ctl, cmd, 3.0), ctl)
    r, ctl = runs[True]
    t, rho = r.t, r.channel("rho")
    np.testing.assert_allclose(rho[:k_jump], rho_eq14(t[:k_jump]), rtol=1e-14)
    assert rho[k_jump] == RHO0  # ρ restarts at ρ0 at the jump sample ...
    np.testing.assert_allclose(rho[k_jump:], rho_eq14(t[k_jump:] - 2.0), rtol=1e-12)
    assert ctl.clamp_count == 0  # ... so the 1° jump is well inside it
    after = np.abs(r.channel("error")[k_jump:]) / rho[k_jump:]
    assert np.max(after) < 1.0
    # without the restart ρ(2 s) ≈ ρ∞ = 0.05 and the 1° jump is 20× outside: clamped
    r0, ctl0 = runs[False]
    assert r0.channel("rho")[k_jump] == pytest.approx(float(rho_eq14(2.0)), rel=1e-12)
    assert ctl0.clamp_count > 0


def test_restart_on_step_per_run_and_rejects_big_jump(stub_vehicle, case1_condition):
    n = 1500
    cmd = np.zeros((n, 2))
    cmd[500:, 0] = 1.0  # run 0 jumps at 0.5 s
    cmd[1000:, 1] = -1.0  # run 1 jumps at 1.0 s
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=2)
    r = simulate(plant, LADRCPPC(plant.b0), cmd, n * 1e-3)
    rho, t = r.channels["rho"], r.t
    np.testing.assert_allclose(rho[500:, 0], rho_eq14(t[500:] - 0.5), rtol=1e-12)
    np.testing.assert_allclose(rho[:1000, 1], rho_eq14(t[:1000]), rtol=1e-12)
    np.testing.assert_allclose(rho[1000:, 1], rho_eq14(t[1000:] - 1.0), rtol=1e-12)
    # a jump bigger than ρ0 is rejected when the funnel restarts
    plant = ReducedPitchModel(stub_vehicle, case1_condition)
    big = Piecewise(times_s=[0.0, 0.5], values_deg=[0.0, 2.0])
    with pytest.raises(FunnelError, match="not inside the funnel"):
        simulate(plant, LADRCPPC(plant.b0), big, 1.0)


FIN = ActuatorLimits(u_min=-1.0, u_max=1.0, rate_deg_s=100.0)  # 0.1° per 1 ms sample


def _yield_probe(**kw):
    """A PPC whose LESO sits at z = (0, 0, 0) and a 1° command: λ = 1/ρ(t)."""
    ctl = LADRCPPC(-50.0, rho0=1.5, **({"saturation_samples": 1, "limits": FIN} | kw))
    ctl.reset(0.0, 1.0, 0.0)
    return ctl


def _saturated(ctl, u_prev, u_prev2):
    ctl._u_prev, ctl._u_prev2 = u_prev, u_prev2
    return ctl._saturation()


def test_saturation_is_a_command_the_fin_cannot_deliver_for_n_samples():
    """Beyond the travel or faster than the slew rate, ``saturation_samples`` times in a row;
    the fin's latency and lag do not enter (only the commands and the limits do)."""
    ctl = LADRCPPC(-50.0, h=1e-3, saturation_samples=3, limits=FIN)
    ctl.reset(0.0, 0.0, 0.0)
    assert not _saturated(ctl, 0.95, 0.9)  # inside the travel, 0.05° per sample: deliverable
    assert [_saturated(ctl, 1.2, 1.2) for _ in range(4)] == [False, False, True, True]
    assert not _saturated(ctl, 0.5, 0.45)  # back inside: the count restarts
    assert [_saturated(ctl, 0.0, -0.2) for _ in range(3)] == [False, False, True]  # 200 deg/s
    assert not _saturated(ctl, 0.1, 0.0)  # exactly the slew rate: deliverable
    assert [_saturated(ctl, -1.01, -1.0) for _ in range(3)][-1]  # below u_min
    unlimited = LADRCPPC(-50.0, saturation_samples=1, limits=ActuatorLimits())
    unlimited.reset(0.0, 0.0, 0.0)
    assert not _saturated(unlimited, 50.0, -50.0)
    batch = LADRCPPC(-50.0, saturation_samples=2, limits=FIN)
    batch.reset(np.zeros(3), np.zeros(3), 0.0)
    _saturated(batch, np.array([2.0, 2.0, 0.0]), np.array([2.0, 2.0, 0.0]))
    np.testing.assert_array_equal(
        _saturated(batch, np.array([2.0, 0.5, 0.5]), np.array([2.0, 0.5, 0.0])),
        [True, False, False])  # run 2 is rate-saturated once only


def test_funnel_yields_only_when_the_fin_cannot_deliver():
    t = 0.2  # ρ(0.2) = 1.45·e^−1 + 0.05 = 0.583 → λ = 1.71 with the estimate kept at rest
    for limits in (None, ActuatorLimits(-20.0, 20.0, None)):  # unknown, or wide enough
        ctl = _yield_probe(limits=limits)
        u = ctl.update(0.0, 0.0, 1.0, 0.0)  # λ = 0.667 → u = kp·atanh(0.667)/b0 = −1.61°
        ctl.leso.reset(0.0)
        ctl.update(t, 0.0, 1.0, u)
        assert ctl.yield_count == 0 and ctl.clamp_count == 1  # the barrier acts: λ clamped
    ctl = _yield_probe()  # the fin's travel is ±1°: −1.61° could not be delivered
    u = ctl.update(0.0, 0.0, 1.0, 0.0)
    assert u < FIN.u_min
    ctl.leso.reset(0.0)
    u2 = ctl.update(t, 0.0, 1.0, 0.0)  # (the applied elevator does not enter the test)
    assert ctl.yield_count == 1 and ctl.clamp_count == 0
    assert ctl.rho == pytest.approx(1.0 / 0.9, rel=1e-12) and ctl.lam == pytest.approx(0.9)
    # the command is then the finite ε = atanh(0.9) law, not the clamp's atanh(1 − 1e-6)
    assert u2 == pytest.approx(ctl.kp * math.atanh(0.9) / ctl.b0, rel=1e-9)
    # while the fin still cannot deliver (u2 = −2.94°) and |λ| > 0.9, it keeps yielding
    ctl.leso.reset(0.0)
    ctl.update(t + 0.001, 0.0, 1.0, 0.0)
    assert ctl.yield_count == 2
    # once the commands are deliverable the funnel decays again from ρ0' = 1/0.9 at κ
    ctl.limits = ActuatorLimits(-20.0, 20.0, None)
    ctl.leso.reset(0.0)
    ctl.update(t + 0.1, 0.0, 1.0, 0.0)
    assert ctl.yield_count == 2
    since = (t + 0.1) - (t + 0.001)  # the funnel restarted at the last yield
    rho_expected = (1.0 / 0.9 - ctl.rho_inf) * math.exp(-ctl.kappa * since) + ctl.rho_inf
    assert ctl.rho == pytest.approx(rho_expected, rel=1e-12)


def test_funnel_yield_can_be_switched_off():
    ctl = _yield_probe(yield_on_saturation=False)
    ctl.update(0.0, 0.0, 1.0, 0.0)
    ctl.leso.reset(0.0)
    ctl.update(0.2, 0.0, 1.0, 0.0)
    assert ctl.yield_count == 0 and ctl.clamp_count == 1


def test_funnel_yield_per_run_in_a_batch():
    ctl = LADRCPPC(-50.0, rho0=1.5, saturation_samples=1, limits=FIN)
    r = np.array([1.0, 0.3])  # run 0 commands −1.61° (beyond the travel), run 1 −0.31°
    ctl.reset(np.zeros(2), r, 0.0)
    u = ctl.update(0.0, np.zeros(2), r, np.zeros(2))
    assert u[0] < FIN.u_min < u[1]
    ctl.leso.reset(np.zeros(2))
    ctl.update(0.2, np.zeros(2), r, np.zeros(2))
    np.testing.assert_array_equal(ctl.yield_count, [1, 0])
    assert ctl.rho[0] == pytest.approx(1.0 / 0.9) and ctl.rho[1] == pytest.approx(0.583, abs=1e-3)


def test_plants_report_their_fin_in_u_coordinates(stub_vehicle, case1_condition):
    from asv_jsbsim.plants.actuator import Actuator

    fin = Actuator(bandwidth_rad_s=150.0, rate_limit_deg_s=60.0, limit_deg=1.5)
    p = ReducedPitchModel(stub_vehicle, case1_condition, actuator=fin, delta_op_deg=-0.5)
    assert p.actuator_limits() == ActuatorLimits(-1.0, 2.0, 60.0)
    assert ReducedPitchModel(stub_vehicle, case1_condition).actuator_limits() == ActuatorLimits()


def test_case1_never_yields(case1):
    """The yield is off the paper's path: Case 1 has no saturation, so Table 1 is unchanged."""
    for key in ("wc2", "printed"):
        res, ctl = case1[key]
        assert ctl.yield_count == 0 and res.metrics.to_dict()["funnel_yield_samples"] == 0


@pytest.mark.parametrize("kwargs", [{"rho0": 0.04}, {"rho_inf": 0.0}, {"kappa": 0.0},
                                    {"kp_rule": "paper"}, {"clamp_margin": 0.0},
                                    {"yield_lambda": 1.0}, {"saturation_samples": 0}])
def test_ppc_invalid_parameters(kwargs):
    with pytest.raises(ValueError):
        LADRCPPC(-53.0, **kwargs)


def test_ladrc_invalid_parameters():
    with pytest.raises(ValueError):
        LADRC(0.0)
    with pytest.raises(ValueError):
        LADRC(-53.0, omega_c=0.0)
    c = LADRC(-53.0)
    assert (c.kp, c.kd) == (OMEGA_C**2, 2 * OMEGA_C)  # bandwidth parametrisation, eq. (51)


# --- vectorised runs equal single runs exactly ---------------------------------------------

def metric_column(metrics, i):
    """All fields of a Metrics object for run i (None kept), as plain numbers."""
    out = {}
    for f in dataclasses.fields(metrics):
        v = getattr(metrics, f.name)
        if f.name == "h" or v is None:
            out[f.name] = v
        else:
            out[f.name] = np.asarray(v).reshape(-1)[i if np.size(v) > 1 else 0].item()
    return out


def same(a, b):
    """Exact equality with NaN == NaN (not-converged CT)."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a)
                      and math.isnan(b))


def assert_batch_equals_singles(batch, singles):
    for i, single in enumerate(singles):
        assert set(single.channels) == set(batch.channels)
        for name, arr in single.channels.items():
            assert np.array_equal(arr[:, 0], batch.channels[name][:, i]), (i, name)
        mb, ms = metric_column(batch.metrics, i), metric_column(single.metrics, 0)
        assert mb.keys() == ms.keys()
        for key in mb:
            assert same(mb[key], ms[key]), (i, key, mb[key], ms[key])
        assert batch.metrics.run(i).to_dict() == single.metrics.to_dict()
        assert batch.status[i] == single.status[0]


CONTROLLERS = [("ladrc", lambda b: LADRC(b)), ("ppc", lambda b: LADRCPPC(b))]


@pytest.mark.parametrize(("name", "make"), CONTROLLERS, ids=["ladrc", "ppc"])
def test_vectorised_perturbations_equal_single_runs(name, make, stub_vehicle, case1_condition):
    scales = np.array([0.8, 1.0, 1.25])
    duration = 1.5
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=3,
                              perturbations={"m_alpha_scale": scales})
    batch = simulate(plant, make(plant.b0), Step(amplitude_deg=1.0), duration)
    singles = []
    for s in scales:
        p1 = ReducedPitchModel(stub_vehicle, case1_condition,
                               perturbations={"m_alpha_scale": float(s)})
        singles.append(simulate(p1, make(p1.b0), Step(amplitude_deg=1.0), duration))
    assert_batch_equals_singles(batch, singles)
    # the perturbation really changed the runs
    assert not np.array_equal(batch.channels["theta"][:, 0], batch.channels["theta"][:, 2])


@pytest.mark.parametrize(("name", "make"), CONTROLLERS, ids=["ladrc", "ppc"])
def test_vectorised_command_amplitudes_equal_single_runs(name, make, stub_vehicle,
                                                         case1_condition):
    amps = np.array([0.5, 1.0, -1.3])
    n, h = 1500, 1e-3
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=3)
    batch = simulate(plant, make(plant.b0), np.tile(amps, (n, 1)), n * h)  # shape (n, N)
    singles = []
    for a in amps:
        p1 = ReducedPitchModel(stub_vehicle, case1_condition)
        singles.append(simulate(p1, make(p1.b0), Step(amplitude_deg=float(a)), n * h))
    assert_batch_equals_singles(batch, singles)


# -- boundaries: each comparison's side of equality, as the docstrings define it ------------------
def test_boundaries_of_the_ppc_parameters_and_the_initial_funnel():
    """yield_lambda must be below 1 − clamp_margin (equal is refused: the yield would sit on the
    clamp); an initial error between ρ0(1 − margin) and ρ0 is outside the funnel (its λ would
    be clamped at once)."""
    with pytest.raises(ValueError, match="yield_lambda"):
        LADRCPPC(-53.0, clamp_margin=0.25, yield_lambda=0.75)
    LADRCPPC(-53.0, clamp_margin=0.25, yield_lambda=0.7499)
    LADRCPPC(-53.0, yield_lambda=0.1)  # the smallest: a yield restarts at ρ = 10 |e| at most
    with pytest.raises(ValueError, match=r"yield_lambda must be in \[0.1, "):
        LADRCPPC(-53.0, yield_lambda=0.0999)  # 1e-12 restarted at ρ = 1e12° (silent)
    ctl = LADRCPPC(-53.0, rho0=1.5)
    with pytest.raises(FunnelError):
        ctl.reset(0.0, 1.5 * (1 - ctl.clamp_margin / 2))
    ctl.reset(0.0, 1.5 * (1 - 2 * ctl.clamp_margin))


def test_a_command_jump_equal_to_the_step_threshold_does_not_restart():
    """Restart when |Δx1c| > step_threshold (strictly), scalar and per run."""
    for r1 in (0.5, np.array([0.5, 0.5 + 1e-9])):
        ctl = LADRCPPC(-53.0, step_threshold=0.5)
        r0 = 0.0 * r1
        ctl.reset(0.0 * r1, r0)
        ctl.update(0.0, 0.0 * r1, r0, 0.0 * r1)
        ctl.update(0.3, 0.0 * r1, r1, 0.0 * r1)
        restarted = np.asarray(ctl.rho) == ctl.rho0  # a restart puts ρ back at ρ0 now
        np.testing.assert_array_equal(restarted, np.asarray(r1) > 0.5)


def test_a_yield_in_one_run_keeps_the_other_runs_earlier_yield():
    """Per run: run 0 yields first; when run 1 yields later, run 0 keeps its own ρ0' (not the
    configured ρ0), exactly as each run flown alone."""
    r = np.array([1.0, 0.3])

    def fly(ctl, r, steps):
        out = []
        y = 0.0 * r
        ctl.reset(y, r, 0.0)
        for t, rr in steps:
            ctl.leso.reset(y)  # the estimate kept at rest: λ follows the command alone
            ctl.update(t, y, rr, y)
            out.append(np.array(ctl.rho, dtype=float))
        return out

    # at 0.4 s run 0's command returns to 0 (no more yield) and run 1's grows, so that it
    # saturates and yields while run 0 does not
    later = np.array([0.0, 1.6])
    steps = [(0.0, r), (0.2, r), (0.4, later), (0.6, later), (0.8, later), (1.0, later)]
    ctl = LADRCPPC(-50.0, rho0=1.5, saturation_samples=1, limits=FIN, restart_on_step=False)
    batch = fly(ctl, r, steps)
    assert ctl.yield_count[0] == 1 and ctl.yield_count[1] >= 1
    for i in range(2):
        alone = fly(LADRCPPC(-50.0, rho0=1.5, saturation_samples=1, limits=FIN,
                             restart_on_step=False), float(r[i]), [(t, float(rr[i]))
                                                                   for t, rr in steps])
        assert [float(b[i]) for b in batch] == [float(a) for a in alone]
