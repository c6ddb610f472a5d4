"""Reduced pitch model, eqs. (1)–(4): integration accuracy, eq. (4) terms, perturbations,
gust, actuator and the f that the LESO estimates.

Truths: the closed-form harmonic oscillator, the double integrator's exact polynomial motion
(RK4 is exact for constant acceleration), eq. (4) evaluated here from the vehicle fields, and
finite differences of the simulated pitch rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from asv_jsbsim.plants.actuator import IDEAL, Actuator
from asv_jsbsim.plants.base import PERTURBATIONS
from asv_jsbsim.plants.reduced import ReducedPitchModel, about_trim, trim_elevator

DEG = 180.0 / math.pi


def gain_k(vehicle, condition, rho_scale=1.0, jz_scale=1.0):
    """K = q̄SL/Jz·(180/π) of eq. (4), from the vehicle fields and q̄ = ½ρV²."""
    qbar = 0.5 * condition.rho * rho_scale * condition.speed_mps**2
    return qbar * vehicle.S_m2 * vehicle.L_m / (vehicle.Jz_kgm2 * jz_scale) * DEG


def run(plant, u, n):
    """Hold u for n periods; return arrays theta, q, f_true, elevator, u_applied (k = 0..n)."""
    s = plant.reset()
    rows = [s]
    for _ in range(n):
        rows.append(plant.step(u))
    pick = lambda f: np.array([np.asarray(f(r), float).reshape(-1)[0] for r in rows])  # noqa: E731
    return (pick(lambda r: r.theta), pick(lambda r: r.q), pick(lambda r: r.extras["f_true"]),
            pick(lambda r: r.extras["elevator_deg"]), pick(lambda r: r.u_applied))


def test_flight_condition_and_gains(stub_vehicle, case1_condition):
    c = case1_condition
    assert c.qbar == pytest.approx(0.5 * c.rho * 1000.0**2, rel=1e-15)
    plant = ReducedPitchModel(stub_vehicle, c)
    k = gain_k(stub_vehicle, c)
    assert math.isclose(plant.K, k, rel_tol=1e-14)
    assert plant.b0 == pytest.approx(k * stub_vehicle.m_delta, rel=1e-14)  # b of eq. (4)
    d = plant.describe()
    assert d["qbar_pa"] == pytest.approx(c.qbar, rel=1e-15)
    assert d["b_deg_s2_per_deg"] == pytest.approx(plant.b0, rel=1e-15)
    # the default condition is the vehicle's cruise point
    assert ReducedPitchModel(stub_vehicle).condition.altitude_m == 12000.0


def test_rk4_free_response_is_harmonic_oscillator(vehicle_factory, case1_condition):
    """u = 0, m0 = mα² = 0: ẍ1 = K·mα·x1, so x1 = cos(ωt), ω² = −K·mα, from x1(0) = 1°."""
    v = vehicle_factory(m0=0.0, m_alpha2=0.0)
    k = gain_k(v, case1_condition)
    w = math.sqrt(-k * v.m_alpha)  # ≈ 5.22 rad/s
    h, n = 1e-3, 2000
    t = np.arange(n + 1) * h
    t_end = n * h
    # RK4 phase error per step (ωh)⁵/120 → after T: T·ω⁵·h⁴/120 ≈ 6.5e-11 (measured 5.5e-11)
    predicted = t_end * w**5 * h**4 / 120.0
    for sub in (1, 4):
        plant = ReducedPitchModel(v, case1_condition, h=h, substeps=sub, theta0_deg=1.0)
        theta, q, *_ = run(plant, 0.0, n)
        err_x1 = np.max(np.abs(theta - np.cos(w * t)))
        err_x2 = np.max(np.abs(q + w * np.sin(w * t)))
        bound = 2.0 * predicted / sub**4 + 1e-13  # 2× margin; + rounding over 2000 steps
        assert err_x1 <= bound, (sub, err_x1, bound)
        assert err_x2 <= w * bound, (sub, err_x2, w * bound)
        assert err_x1 <= 1e-9
        assert plant.t == pytest.approx(t_end, abs=1e-12)
    assert predicted < 1e-10


def test_double_integrator_motion_is_exact_and_b_from_eq4(vehicle_factory, case1_condition):
    """f ≡ 0: x1 = b·u·t²/2, x2 = b·u·t exactly; b = K·mδ·(ρ scale/Jz scale)·mδ scale."""
    v = vehicle_factory(m0=0.0, m_alpha=0.0, m_alpha2=0.0)
    scales = {"rho_scale": 1.05, "jz_scale": 1.2, "m_delta_scale": 0.7}
    plant = ReducedPitchModel(v, case1_condition, perturbations=scales)
    b = gain_k(v, case1_condition, 1.05, 1.2) * v.m_delta * 0.7
    u, n, h = 0.25, 500, plant.h
    theta, q, *_ = run(plant, u, n)
    t = np.arange(n + 1) * h
    np.testing.assert_allclose(q, b * u * t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(theta, 0.5 * b * u * t * t, rtol=1e-12, atol=1e-15)
    assert float(plant.b_true()) == pytest.approx(b, rel=1e-14)
    assert plant.b0 == pytest.approx(gain_k(v, case1_condition) * v.m_delta, rel=1e-14)


def eq4_f(vehicle, condition, alpha, s):
    """f of eq. (4) with every perturbation scale applied, written out here."""
    k = gain_k(vehicle, condition, s["rho_scale"], s["jz_scale"])
    cm = (vehicle.m0 * s["m0_scale"] + vehicle.m_alpha * s["m_alpha_scale"] * alpha
          + vehicle.m_alpha2 * s["m_alpha2_scale"] * alpha**2)
    return k * cm + s["qdot_disturbance_deg_s2"]


def test_perturbation_scales_change_f_as_eq4(stub_vehicle, case1_condition):
    scales = {"m0_scale": 1.1, "m_alpha_scale": 0.9, "m_alpha2_scale": 0.8,
              "m_delta_scale": 0.7, "rho_scale": 1.05, "jz_scale": 1.2,
              "qdot_disturbance_deg_s2": 0.1, "gust_vertical_mps": 0.0}
    assert set(scales) == set(PERTURBATIONS)
    for alpha in (-3.0, 0.0, 2.0):
        plant = ReducedPitchModel(stub_vehicle, case1_condition, perturbations=scales,
                                  theta0_deg=alpha)
        s = plant.reset()
        # at reset δ = 0, so f_true = ẋ2 = f of eq. (4)
        expected = eq4_f(stub_vehicle, case1_condition, alpha, scales)
        assert float(s.extras["f_true"]) == pytest.approx(expected, rel=1e-13, abs=1e-13)
        assert plant.total_disturbance_true(np.array([alpha]))[0] == pytest.approx(
            expected, rel=1e-13, abs=1e-13)
    # ρ scale multiplies q̄ and the Jz scale divides: ratios of f (Δ = 0) are exact
    base = dict(PERTURBATIONS)
    nominal = ReducedPitchModel(stub_vehicle, case1_condition, theta0_deg=2.0)
    f_nom = nominal.reset()
    for name, value, ratio in (("rho_scale", 1.05, 1.05), ("jz_scale", 1.2, 1 / 1.2)):
        p = ReducedPitchModel(stub_vehicle, case1_condition, theta0_deg=2.0,
                              perturbations=base | {name: value})
        assert float(p.reset().extras["f_true"]) == pytest.approx(
            float(f_nom.extras["f_true"]) * ratio, rel=1e-14)
        assert float(p.b_true()) == pytest.approx(p.b0 * ratio, rel=1e-14)
        assert p.b0 == nominal.b0  # the controller's b0 stays nominal


def test_qdot_disturbance_adds_exactly_delta2(stub_vehicle, vehicle_factory, case1_condition):
    for alpha in (0.0, 1.5):
        f0 = ReducedPitchModel(stub_vehicle, case1_condition, theta0_deg=alpha).reset()
        f1 = ReducedPitchModel(stub_vehicle, case1_condition, theta0_deg=alpha,
                               perturbations={"qdot_disturbance_deg_s2": 0.1}).reset()
        # |f| ~ 60 deg/s² here: the difference is exact to rounding of f (~1e-14)
        df = float(f1.extras["f_true"]) - float(f0.extras["f_true"])
        assert df == pytest.approx(0.1, abs=1e-12)
    # on the double integrator Δ2 alone moves the vehicle as ẍ1 = Δ2 (exact polynomial)
    v = vehicle_factory(m0=0.0, m_alpha=0.0, m_alpha2=0.0)
    plant = ReducedPitchModel(v, case1_condition)
    theta, *_ = run(plant, 0.0, 100)
    assert np.all(theta == 0.0)
    plant.set_perturbation("qdot_disturbance_deg_s2", 0.1)  # from now on (t = 0.1 s)
    s = plant.step(0.0)
    assert float(s.q) == pytest.approx(0.1 * plant.h, rel=1e-12)
    assert float(s.theta) == pytest.approx(0.05 * plant.h**2, rel=1e-12)
    assert float(s.extras["f_true"]) == pytest.approx(0.1, rel=1e-15)


def test_gust_raises_alpha_by_atan_w_over_v(stub_vehicle, case1_condition):
    w = 50.0
    gust = math.degrees(math.atan(w / case1_condition.speed_mps))  # 2.862°
    plant = ReducedPitchModel(stub_vehicle, case1_condition,
                              perturbations={"gust_vertical_mps": w})
    s = plant.reset()
    assert float(s.alpha) == pytest.approx(gust, rel=1e-14)
    assert float(s.theta) == 0.0  # the pitch angle is not changed, only α
    # the moment follows α: f(x1 = 0, gust) = f(x1 = α_gust, no gust)
    ref = ReducedPitchModel(stub_vehicle, case1_condition, theta0_deg=gust).reset()
    assert float(s.extras["f_true"]) == pytest.approx(float(ref.extras["f_true"]), rel=1e-13)
    # a downdraft lowers it
    down = ReducedPitchModel(stub_vehicle, case1_condition,
                             perturbations={"gust_vertical_mps": -w}).reset()
    assert float(down.alpha) == pytest.approx(-gust, rel=1e-14)


def test_f_true_is_qdot_minus_b0_u_by_finite_differences(stub_vehicle, case1_condition):
    """extras["f_true"] = ẋ2 − b0·u with the *nominal* b0 (what z3 estimates), b ≠ b0 here."""
    u = 0.3
    errs = {}
    for h in (1e-3, 5e-4):
        plant = ReducedPitchModel(stub_vehicle, case1_condition, h=h, theta0_deg=1.0,
                                  perturbations={"m_delta_scale": 0.8, "m_alpha_scale": 1.1})
        _, q, f, elev, _ = run(plant, u, round(1.0 / h))
        assert np.all(elev[1:] == u)  # ideal elevator: δ = u from the first step on
        # central difference of ẋ2 at interior samples (u constant there, ẋ2 smooth)
        qdot = (q[2:] - q[:-2]) / (2 * h)
        ref = f[1:-1] + plant.b0 * u
        errs[h] = np.max(np.abs(qdot - ref))
        # truncation h²/6·|x2'''| ≈ h²·ω²/6·|ẋ2| with ω² = −K·dCm/dα ≈ 39 s⁻² here:
        # ≈ 6.5e-6·max|ẋ2| at h = 1 ms (measured 6.5e-6); allow 1.5e-5
        assert errs[h] <= 1.5e-5 * np.max(np.abs(ref)) * (h / 1e-3) ** 2
        # using the true b instead of b0 would be off by (b − b0)·u = 0.2·|b0|·0.3 ≈ 3 deg/s²
        assert abs((float(plant.b_true()) - plant.b0) * u) > 1e4 * errs[h]
    assert errs[5e-4] <= errs[1e-3] / 3.0  # second order (ratio 4 expected)


def test_actuator_rate_and_position_limits(vehicle_factory, case1_condition):
    v = vehicle_factory(m0=0.0, m_alpha=0.0, m_alpha2=0.0)
    act = Actuator(rate_limit_deg_s=20.0, limit_deg=2.0)
    for sign in (1.0, -1.0):
        plant = ReducedPitchModel(v, case1_condition, actuator=act)
        _, _, _, elev, applied = run(plant, sign * 5.0, 200)
        k = np.arange(201)
        expected = sign * np.minimum(20.0 * k * plant.h, 2.0)  # slope 20°/s, then 2° limit
        np.testing.assert_allclose(elev, expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(applied[1:], expected[1:], rtol=0, atol=1e-12)
        assert np.max(np.abs(np.diff(elev))) <= 20.0 * plant.h * (1 + 1e-12)


def test_actuator_lag_is_exact_first_order(vehicle_factory, case1_condition):
    v = vehicle_factory(m0=0.0, m_alpha=0.0, m_alpha2=0.0)
    plant = ReducedPitchModel(v, case1_condition, actuator=Actuator(bandwidth_rad_s=30.0))
    _, _, _, elev, _ = run(plant, 1.0, 300)
    t = np.arange(301) * plant.h
    np.testing.assert_allclose(elev, 1.0 - np.exp(-30.0 * t), rtol=0, atol=1e-12)


def test_actuator_advance_directly():
    act = Actuator(rate_limit_deg_s=10.0, limit_deg=3.0)
    assert act.advance(0.0, 5.0, 0.1) == pytest.approx(1.0)  # rate: 10°/s·0.1 s
    assert act.advance(2.5, 5.0, 0.1) == pytest.approx(3.0)  # clipped at the position limit
    assert act.advance(-2.95, -5.0, 0.1) == pytest.approx(-3.0)
    assert act.advance(0.0, 0.5, 0.1) == pytest.approx(0.5)  # small steps pass
    np.testing.assert_allclose(act.advance(np.zeros(2), np.array([5.0, -0.2]), 0.1), [1.0, -0.2])
    assert not act.ideal and IDEAL.ideal


def test_ideal_actuator_passes_the_command(stub_vehicle, case1_condition):
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=3)
    assert plant.actuator is IDEAL
    plant.reset()
    u = np.array([0.3, -7.0, 40.0])  # no limits at all
    s = plant.step(u)
    assert np.array_equal(s.u_applied, u) and np.array_equal(s.extras["elevator_deg"], u)


def test_unknown_perturbation_names_raise(stub_vehicle, case1_condition):
    with pytest.raises(KeyError, match="bogus") as info:
        ReducedPitchModel(stub_vehicle, case1_condition, perturbations={"bogus": 1.0})
    for name in PERTURBATIONS:
        assert name in str(info.value)
    plant = ReducedPitchModel(stub_vehicle, case1_condition)
    with pytest.raises(KeyError, match="m_alpha_scale"):
        plant.set_perturbation("alpha_scale", 1.0)


def test_per_run_perturbations_broadcast(stub_vehicle, case1_condition):
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=3, theta0_deg=1.0,
                              perturbations={"m_alpha_scale": np.array([0.8, 1.0, 1.2])})
    f = plant.reset().extras["f_true"]
    for i, s in enumerate((0.8, 1.0, 1.2)):
        single = ReducedPitchModel(stub_vehicle, case1_condition, theta0_deg=1.0,
                                   perturbations={"m_alpha_scale": s}).reset()
        assert f[i] == float(single.extras["f_true"])


def test_about_trim_is_an_equilibrium(stub_vehicle, case1_condition):
    alpha = 2.0
    v = stub_vehicle
    d = -(v.m0 + v.m_alpha * alpha + v.m_alpha2 * alpha**2) / v.m_delta  # Cm = 0 (eq. 2)
    assert trim_elevator(v, alpha) == pytest.approx(d, rel=1e-15)
    plant = about_trim(v, alpha, condition=case1_condition)
    theta, q, _, elev, _ = run(plant, 0.0, 500)
    # the moment balances to rounding (|f| ≈ 170 deg/s² cancels to ~1e-13): stays put
    assert np.max(np.abs(theta)) < 1e-12 and np.max(np.abs(q)) < 1e-10
    assert elev[-1] == pytest.approx(d, rel=1e-15)
    assert float(plant.reset().alpha) == alpha


@pytest.mark.parametrize("kwargs", [{"h": 0.0}, {"substeps": 0}, {"n_runs": 0}])
def test_invalid_construction(stub_vehicle, case1_condition, kwargs):
    with pytest.raises(ValueError):
        ReducedPitchModel(stub_vehicle, case1_condition, **kwargs)


def test_a_single_run_is_plain_floats_and_equals_its_batch_column(stub_vehicle, case1_condition):
    """n_runs = 1 runs on Python floats (the fast path); each step equals the same run inside a
    batch to the bit, with a rate-limited, lagging, clipped fin and a gust."""
    from asv_jsbsim.plants.actuator import Actuator

    fin = Actuator(bandwidth_rad_s=150.0, rate_limit_deg_s=60.0, limit_deg=1.0)
    pert = {"gust_vertical_mps": 3.0, "m_alpha_scale": 1.1}
    one = ReducedPitchModel(stub_vehicle, case1_condition, actuator=fin, perturbations=pert)
    many = ReducedPitchModel(stub_vehicle, case1_condition, actuator=fin, n_runs=3,
                             perturbations={**pert, "m_alpha_scale": [0.9, 1.1, 1.3]})
    s1, sn = one.reset(), many.reset()
    assert isinstance(s1.theta, float) and isinstance(s1.extras["f_true"], float)
    for k in range(300):
        u = 3.0 * math.sin(0.05 * k)  # saturates the 1° fin and its 60 deg/s rate
        s1, sn = one.step(u), many.step(np.full(3, u))
        for a, b in ((s1.theta, sn.theta), (s1.q, sn.q), (s1.alpha, sn.alpha),
                     (s1.u_applied, sn.u_applied), (s1.extras["f_true"], sn.extras["f_true"])):
            assert type(a) is float and a == b[1], k
    assert abs(s1.extras["elevator_deg"]) <= 1.0


def test_a_single_run_stays_on_floats_whatever_the_command_type(stub_vehicle, case1_condition):
    """One run is flown on Python floats (the fast path); a command given as a length-1 array
    or a NumPy scalar does not turn the state into arrays."""
    import numpy as np

    from asv_jsbsim.plants.reduced import ReducedPitchModel

    for u in (np.array([0.2]), np.float64(0.2), 0.2):
        p = ReducedPitchModel(stub_vehicle, case1_condition)
        s = p.step(u)
        assert type(s.theta) is float and type(p.x1) is float, type(u)
