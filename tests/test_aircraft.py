"""The ASV JSBSim aircraft against independent truths.

Truths used here, none of them taken from the XML: the paper's eq. (2) with its sect. 4.2
coefficients (hard-coded below), the vehicle definition of the project brief (L = 8 m,
d = 0.6 m, m = 2000 kg, Jz = 13333.33 kg m^2), the 1976 U.S. Standard Atmosphere table, and
WGS84 gravity.  Tolerances are stated next to each check with where they come from.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import jsbsim
import numpy as np
import pytest

from asv_jsbsim.errors import TrimError
from asv_jsbsim.plants.atmosphere import dynamic_pressure, isa
from asv_jsbsim.plants.jsbsim.fdm import (
    Properties,
    capture_jsbsim_log,
    create_fdm,
    linearise,
    set_cruise_ic,
    trim,
)
from asv_jsbsim.plants.trim import closed_form_trim
from asv_jsbsim.plants.vehicle import load_vehicle
from asv_jsbsim.resources import jsbsim_root
from asv_jsbsim.units import FT, LBF

pytestmark = pytest.mark.jsbsim

ROOT = jsbsim_root()
DEG = math.pi / 180.0

# Paper sect. 4.2 (independent truth for eq. 2): per deg, per deg^2, per deg.
PAPER_M0, PAPER_MA, PAPER_MA2, PAPER_MD = 0.0005, -0.018, -0.003, -0.035
H_PAPER, V_PAPER = 12000.0, 1000.0  # m, m/s (sect. 4.2)
# Vehicle definition of the project (brief), SI.
L_REF, D_REF, MASS = 8.0, 0.6, 2000.0
S_REF = math.pi * D_REF**2 / 4.0
JZ = MASS * (0.3227486 * L_REF) ** 2  # radius of gyration 0.3227 L: Jz = 13333.33 kg m^2
CMQ = -20.0  # per rad, our pitch damping
# WGS84 (JSBSim's default planet) for the round-Earth effective gravity at the equator.
WGS84_GM, WGS84_J2, WGS84_A, OMEGA_E = 3.986004418e14, 1.08262982e-3, 6378137.0, 7.292115e-5


def eq2(alpha_deg: float, delta_deg: float) -> float:
    """Paper eq. (2) divided by qbar S L."""
    return PAPER_M0 + PAPER_MA * alpha_deg + PAPER_MA2 * alpha_deg**2 + PAPER_MD * delta_deg


def trimmed(flat_earth: bool = False):
    fdm = create_fdm(flat_earth=flat_earth)
    set_cruise_ic(fdm)
    return fdm, trim(fdm)


def fly(fdm, seconds: float, names: list[str]) -> np.ndarray:
    """Open-loop run; rows = frames (including the initial one), columns = names."""
    p = Properties(fdm, names)
    nodes = [p.node(n) for n in names]
    n = round(seconds / fdm.get_delta_t())
    out = np.empty((n + 1, len(names)))
    out[0] = [x.get_double_value() for x in nodes]
    for k in range(1, n + 1):
        assert fdm.run()
        out[k] = [x.get_double_value() for x in nodes]
    return out


def probe(fdm, alpha_deg: float, **props: float) -> None:
    """Evaluate the model at alpha (IC) with integration suspended (run_ic)."""
    for name, value in props.items():
        fdm[name] = value
    fdm["ic/alpha-deg"] = alpha_deg
    assert fdm.run_ic()


# --------------------------------------------------------------------------------------------
# Loading


def test_loads_in_python_without_warnings():
    with capture_jsbsim_log() as log:
        fdm = create_fdm(debug_level=1)  # debug 1: JSBSim reports everything it checks
        set_cruise_ic(fdm)
        trim(fdm)
        fly(fdm, 0.1, ["attitude/theta-deg"])
        linearise(fdm)
        jsbsim.FGJSBBase().debug_lvl = 0
        assert log.records, "the capture saw nothing: logger not installed"
        assert log.problems == []
        # positive control: a WARN is seen (standard gravity on the oblate default planet)
        fdm["simulation/gravity-model"] = 0
        assert any("Standard gravity" in r.message for r in log.problems)


def _cli(*args: str) -> str:
    exe = Path(sys.executable).with_name("jsbsim")
    res = subprocess.run(
        [str(exe), "--nohighlight", "--root", str(ROOT), *args],
        capture_output=True, text=True, timeout=60, cwd=ROOT,
    )  # fmt: skip
    out = res.stdout + res.stderr
    assert res.returncode == 0, out
    for bad in ("warn", "error", "fail", "exception", "not found", "does not exist"):
        assert bad not in out.lower(), f"{bad!r} in CLI output:\n{out}"
    return out


def test_stock_cli_runs_script_trimmed():
    out = _cli("--script", "scripts/asv_cruise.xml")
    assert "Trim successful" in out
    alphas = [float(a) for a in re.findall(r"alpha \(deg\)\s*=\s*(\S+)", out)]
    assert len(alphas) == 2, out
    # trimmed alpha (~1.28 deg) and still there after 10 s (the CLI runs at 120 Hz)
    assert 1.0 < alphas[0] < 1.6
    assert abs(alphas[1] - alphas[0]) < 1e-3
    assert "report (Event 1) executed at time: 10" in out


def test_stock_cli_aircraft_with_reset_file():
    out = _cli("--aircraft", "asv", "--initfile", "cruise_12km", "--end", "1")
    assert "Trim successful" in out


# --------------------------------------------------------------------------------------------
# Pitching moment = eq. (2)


@pytest.fixture
def probe_fdm():
    fdm = create_fdm()
    set_cruise_ic(fdm)
    fdm["asv/ablation/ideal-actuator"] = 1  # elevator = command exactly (no servo dynamics)
    return fdm


def test_cm_equals_paper_eq2(probe_fdm):
    fdm = probe_fdm
    qs = {}
    for alpha in (-4.0, -1.5, 0.0, 1.28, 3.0, 6.0, 9.0):
        for delta in (-15.0, -5.0, -0.78, 0.0, 2.5, 10.0, 19.0):
            probe(fdm, alpha, **{"fcs/elevator-cmd-deg": delta})
            a, d = fdm["aero/alpha-deg"], fdm["fcs/elevator-pos-deg"]
            assert a == pytest.approx(alpha, abs=1e-9)  # IC round trip (body/wind transforms)
            assert d == delta  # ideal actuator, well inside the 20 deg travel
            # eq. (2) in double precision: only summation-order rounding
            assert fdm["asv/aero/cm-paper"] == pytest.approx(eq2(a, d), rel=1e-12, abs=1e-15)
            # M = qbar S L (Cm_paper + Cmq q L/2V), JSBSim units (lbf ft)
            qsl = fdm["asv/qbar-psf"] * fdm["metrics/Sw-sqft"] * fdm["metrics/cbarw-ft"]
            damping = CMQ * fdm["aero/ci2vel"] * fdm["velocities/q-aero-rad_sec"]
            m_expected = qsl * (eq2(a, d) + damping)
            m = fdm["asv/aero/moment/pitch-lbsft"]
            assert m == pytest.approx(m_expected, rel=1e-12, abs=1e-9)
            # the aero moment about the CG is this moment (AERORP = CG)
            assert fdm["moments/m-aero-lbsft"] == pytest.approx(m, rel=1e-12, abs=1e-9)
            qs[(alpha, delta)] = m
    # SI check of the same moment: qbar (ISA) * S * L (brief) * eq. (2); 1e-5 covers
    # JSBSim's 5-6 digit unit factors and its density vs. the 1976 table (3e-6)
    qbar_si = dynamic_pressure(isa(H_PAPER)[2], V_PAPER)
    m_si = qs[(3.0, -5.0)] * LBF * FT
    assert m_si == pytest.approx(qbar_si * S_REF * L_REF * eq2(3.0, -5.0), rel=1e-5)


def test_moment_without_pitch_damping_is_eq2_only(probe_fdm):
    fdm = probe_fdm
    probe(fdm, 2.0, **{"fcs/elevator-cmd-deg": -3.0, "ic/q-rad_sec": 0.05})
    qsl = fdm["asv/qbar-psf"] * fdm["metrics/Sw-sqft"] * fdm["metrics/cbarw-ft"]
    with_damping = fdm["asv/aero/moment/pitch-lbsft"]
    assert fdm["asv/aero/cm-damping"] == pytest.approx(
        CMQ * fdm["aero/ci2vel"] * fdm["velocities/q-aero-rad_sec"], rel=1e-12
    )
    assert abs(fdm["velocities/q-aero-rad_sec"] - 0.05) < 1e-3  # q relative to the air
    probe(fdm, 2.0, **{"asv/ablation/pitch-damping": 0.0})
    assert fdm["asv/aero/cm-damping"] == 0.0
    assert fdm["asv/aero/moment/pitch-lbsft"] == pytest.approx(qsl * eq2(2.0, -3.0), rel=1e-12)
    assert with_damping < fdm["asv/aero/moment/pitch-lbsft"]  # damping opposes q > 0


# --------------------------------------------------------------------------------------------
# Atmosphere and flight condition


def test_density_and_qbar_match_standard_atmosphere():
    T, p, rho, a = isa(H_PAPER)
    # 1976 U.S. Standard Atmosphere table at 12 km geometric: rho = 3.1194e-1 kg/m^3,
    # T = 216.65 K, p = 1.9399e4 Pa (5 significant digits -> half a unit of the last digit)
    assert rho == pytest.approx(0.31194, abs=5e-6)
    assert abs(T - 216.65) < 1e-9
    assert p == pytest.approx(1.9399e4, abs=0.5)
    _, tp = trimmed()
    # JSBSim's own standard atmosphere agrees with ours to 1e-5 (observed 3e-6)
    assert tp.rho_kg_m3 == pytest.approx(rho, rel=1e-5)
    assert tp.qbar_pa == pytest.approx(dynamic_pressure(rho, V_PAPER), rel=1e-5)
    assert tp.mach == pytest.approx(V_PAPER / a, rel=1e-5)
    assert tp.speed_mps == pytest.approx(V_PAPER, rel=1e-12)
    assert tp.altitude_m == pytest.approx(H_PAPER, abs=1e-6)


# --------------------------------------------------------------------------------------------
# Trim


def _round_earth_gravity(h: float) -> float:
    """WGS84 gravitation at the equator (J2) minus the centrifugal term, m/s^2."""
    r = WGS84_A + h
    return WGS84_GM / r**2 * (1.0 + 1.5 * WGS84_J2 * (WGS84_A / r) ** 2) - OMEGA_E**2 * r


@pytest.mark.parametrize("flat_earth", [False, True])
def test_trim_matches_closed_form(flat_earth, capsys):
    fdm, tp = trimmed(flat_earth)
    vehicle = load_vehicle()
    if flat_earth:  # injected planet: GM = g0 R^2, R = 1000 a, not rotating
        g = 9.80665 * (1000 * WGS84_A / (1000 * WGS84_A + H_PAPER)) ** 2
    else:  # JSBSim trims to a straight inertial line: gravitation minus centrifugal only
        g = _round_earth_gravity(H_PAPER)
    alpha, delta = closed_form_trim(vehicle, tp.qbar_pa, gravity_mps2=g)
    with capsys.disabled():
        print(
            f"\n[trim {'flat' if flat_earth else 'round'} Earth] alpha = {tp.alpha_deg:.6f} deg, "
            f"elevator = {tp.elevator_deg:.6f} deg, throttle = {tp.throttle:.4f}; "
            f"closed form alpha = {alpha:.6f}, elevator = {delta:.6f} deg"
        )
    # 1e-5 deg: JSBSim's trimmer stops at wdot ~ 8e-5 ft/s^2 (its tolerance is 1e-3), i.e. a
    # 0.011 lbf = 2.5e-6 W normal-force residual, observed as 3e-6 deg in alpha and delta
    assert tp.elevator_deg == pytest.approx(delta, abs=1e-5)
    assert tp.alpha_deg == pytest.approx(alpha, abs=1e-5)
    # Cm = 0 at trim exactly (qdot is trimmed by the elevator)
    assert eq2(tp.alpha_deg, tp.elevator_deg) == pytest.approx(0.0, abs=1e-9)
    assert tp.theta_deg == pytest.approx(tp.alpha_deg, abs=1e-9)  # gamma = 0
    assert 0.1 < tp.throttle < 0.5  # well inside (0, 1)
    assert fdm["asv/speed-hold/target-fps"] == pytest.approx(V_PAPER / FT, rel=1e-12)


# --------------------------------------------------------------------------------------------
# Linearisation


def test_linearisation_matches_reduced_model(capsys):
    fdm, tp = trimmed()
    A, B, xn, un = linearise(fdm)
    iq, ia, ide = xn.index("Q"), xn.index("Alpha"), un.index("DeCmd")
    # reduced model f = K (m0 + ma a + ma2 a^2), b = K md, K = qbar S L / Jz (eqs. 2-4), with
    # the ISA qbar at 12 km / 1000 m/s and S, L, Jz as documented in docs/parameters.md
    K = dynamic_pressure(isa(H_PAPER)[2], V_PAPER) * S_REF * L_REF / JZ  # 1/s^2 per unit Cm
    m_alpha = K * (PAPER_MA + 2 * PAPER_MA2 * tp.alpha_deg) / DEG  # rad/s^2 per rad
    m_delta = K * PAPER_MD * 20.0  # rad/s^2 per unit DeCmd (1 = 20 deg)
    m_q = K * CMQ * L_REF / (2 * V_PAPER)  # rad/s^2 per rad/s (our pitch damping)
    with capsys.disabled():
        print(
            f"\n[linearisation] A[q,alpha] = {A[iq, ia]:.6f} (analytic {m_alpha:.6f}) 1/s^2, "
            f"B[q,DeCmd] = {B[iq, ide]:.6f} (analytic {m_delta:.6f}), "
            f"A[q,q] = {A[iq, iq]:.6f} (analytic {m_q:.6f}) 1/s"
        )
    # 1e-5: JSBSim density vs. the 1976 table (3e-6) and the 4-point finite difference
    assert A[iq, ia] == pytest.approx(m_alpha, rel=1e-5)
    assert B[iq, ide] == pytest.approx(m_delta, rel=1e-5)
    assert A[iq, iq] == pytest.approx(m_q, rel=1e-5)
    # the linearisation does not move the state or the clock
    assert fdm.get_sim_time() == 0.0
    assert fdm["aero/alpha-deg"] == pytest.approx(tp.alpha_deg, abs=1e-9)


# --------------------------------------------------------------------------------------------
# Open-loop flight from trim


NAMES = [
    "attitude/theta-deg", "aero/alpha-deg", "velocities/q-rad_sec", "velocities/vt-fps",
    "position/h-sl-meters",
]  # fmt: skip


def test_open_loop_stays_trimmed_and_is_deterministic(capsys):
    fdm, _ = trimmed()
    x = fly(fdm, 10.0, NAMES)
    x_again = fly(trimmed()[0], 10.0, NAMES)
    assert np.array_equal(x, x_again)  # bit-identical (fresh instance, same inputs)

    d_theta = x[-1, 0] - x[0, 0]
    flat, _ = trimmed(flat_earth=True)
    xf = fly(flat, 10.0, NAMES)
    d_theta_flat = xf[-1, 0] - xf[0, 0]
    with capsys.disabled():
        print(
            f"\n[open loop 10 s] round: dtheta = {d_theta:.6f} deg, "
            f"max|dalpha| = {np.max(np.abs(x[:, 1] - x[0, 1])):.2e} deg, "
            f"max|q| = {np.max(np.abs(x[:, 2])):.2e} rad/s, dV = {(x[-1, 3] - x[0, 3]) * FT:.4f} "
            f"m/s, dh = {x[-1, 4] - x[0, 4]:.3f} m; flat: dtheta = {d_theta_flat:.2e} deg"
        )
    # straight inertial flight over a round Earth: theta grows at V/R (R = a + h); 2 %
    # covers the small speed loss and the residual alpha motion
    assert d_theta == pytest.approx(V_PAPER * 10.0 / (WGS84_A + H_PAPER) / DEG, rel=0.02)
    # trimmed: alpha within 2e-4 deg, q within 5e-5 rad/s, V within 0.1 m/s over 10 s
    assert np.max(np.abs(x[:, 1] - x[0, 1])) < 2e-4
    assert np.max(np.abs(x[:, 2])) < 5e-5
    assert abs(x[-1, 3] - x[0, 3]) * FT < 0.1
    # flat-like planet: the V/R drift shrinks with the radius (x1000)
    assert abs(d_theta_flat) < abs(d_theta) / 100.0


# --------------------------------------------------------------------------------------------
# Hooks


def test_scale_hooks_move_the_moment(probe_fdm):
    fdm = probe_fdm
    probe(fdm, 2.0, **{"fcs/elevator-cmd-deg": -5.0, "ic/q-rad_sec": 0.0})
    qsl = fdm["asv/qbar-psf"] * fdm["metrics/Sw-sqft"] * fdm["metrics/cbarw-ft"]
    m, lift, drag = (
        fdm[n]
        for n in (
            "asv/aero/moment/pitch-lbsft",
            "asv/aero/force/lift-lbs",
            "asv/aero/force/drag-lbs",
        )
    )
    cm = fdm["asv/aero/cm"]
    # m-delta x 0.9: the moment changes by qbar S L (0.9 - 1) md delta
    probe(fdm, 2.0, **{"asv/scale/m-delta": 0.9})
    expected = m + qsl * (-0.1) * PAPER_MD * (-5.0)
    assert fdm["asv/aero/moment/pitch-lbsft"] == pytest.approx(expected, rel=1e-12)
    probe(fdm, 2.0, **{"asv/scale/m-delta": 1.0})
    for prop, term in (
        ("asv/scale/m0", PAPER_M0),
        ("asv/scale/m-alpha", PAPER_MA * 2.0),
        ("asv/scale/m-alpha2", PAPER_MA2 * 4.0),
    ):
        probe(fdm, 2.0, **{prop: 1.2})
        assert fdm["asv/aero/cm"] == pytest.approx(cm + 0.2 * term, rel=1e-12)
        probe(fdm, 2.0, **{prop: 1.0})
    # rho x 1.05: every aerodynamic force and moment x 1.05, same V and Mach
    probe(fdm, 2.0, **{"asv/scale/rho": 1.05})
    assert fdm["asv/aero/moment/pitch-lbsft"] == pytest.approx(1.05 * m, rel=1e-12)
    assert fdm["asv/aero/force/lift-lbs"] == pytest.approx(1.05 * lift, rel=1e-12)
    assert fdm["asv/aero/force/drag-lbs"] == pytest.approx(1.05 * drag, rel=1e-12)
    probe(fdm, 2.0, **{"asv/scale/rho": 1.0, "asv/scale/lift": 0.8, "asv/scale/drag": 1.3})
    assert fdm["asv/aero/force/lift-lbs"] == pytest.approx(0.8 * lift, rel=1e-12)
    assert fdm["asv/aero/force/drag-lbs"] == pytest.approx(1.3 * drag, rel=1e-12)


def test_jz_scale_and_disturbance_hooks(probe_fdm):
    fdm = probe_fdm
    qdot = "accelerations/qdot-rad_sec2"
    probe(fdm, 3.0, **{"fcs/elevator-cmd-deg": 1.0})
    base = fdm[qdot]
    assert abs(base) > 0.1  # off trim: a real aerodynamic pitch acceleration
    probe(fdm, 3.0, **{"asv/scale/jz": 2.0})
    half = fdm[qdot]
    # thrust passes through the CG: the pitch acceleration halves (1e-9: Earth-rate
    # gyroscopic terms of the 6-DOF, which see the unscaled inertia)
    assert half == pytest.approx(base / 2.0, rel=1e-9)
    # Delta_2 = 0.1 deg/s^2 adds exactly 0.1 deg/s^2, whatever the Jz scale (1e-10: rounding)
    probe(fdm, 3.0, **{"asv/disturbance/qdot-deg_sec2": 0.1})
    assert (fdm[qdot] - half) / DEG == pytest.approx(0.1, abs=1e-10)
    probe(fdm, 3.0, **{"asv/scale/jz": 1.0})
    assert (fdm[qdot] - base) / DEG == pytest.approx(0.1, abs=1e-10)


def test_elevator_servo_and_ideal_actuator():
    fdm, tp = trimmed()
    pos = "fcs/elevator-pos-deg"
    fdm["fcs/elevator-cmd-deg"] = 5.0
    fdm.run()
    # servo: one 1 ms frame at 300 deg/s rate limit -> 0.3 deg
    assert fdm[pos] - tp.elevator_deg == pytest.approx(0.3, abs=1e-9)
    fdm2, tp2 = trimmed()
    fdm2["asv/ablation/ideal-actuator"] = 1
    fdm2["fcs/elevator-cmd-deg"] = 5.0
    fdm2.run()
    assert fdm2[pos] - tp2.elevator_deg == pytest.approx(5.0, abs=1e-12)  # no lag, no rate
    # small step: first-order lag 150 rad/s, 63 % after 1/150 s (Tustin vs. exp: 1 %)
    fdm3, tp3 = trimmed()
    fdm3["fcs/elevator-cmd-deg"] = 0.01
    y = fly(fdm3, 0.02, [pos])[:, 0] - tp3.elevator_deg
    t = np.arange(y.size) * 1e-3
    assert y[-1] == pytest.approx(0.01 * (1 - math.exp(-150 * t[-1])), rel=1e-2)
    # travel limit and saturation flag
    fdm3["fcs/elevator-cmd-deg"] = 40.0
    fly(fdm3, 0.2, [pos])
    assert fdm3[pos] == pytest.approx(20.0, abs=1e-12)
    assert fdm3["fcs/elevator-actuator/saturated"] == 1.0
    fdm2["fcs/elevator-cmd-deg"] = -40.0
    fdm2.run()
    assert fdm2[pos] == pytest.approx(-20.0, abs=1e-12)  # ideal path keeps the travel limit


def test_cancel_gravity_and_lift_keep_the_path_straight():
    def run(ablate: bool):
        fdm, _ = trimmed(flat_earth=True)
        if ablate:
            fdm["asv/ablation/cancel-gravity"] = 1
            fdm["asv/ablation/cancel-lift"] = 1
        fdm["fcs/elevator-cmd-deg"] = -1.0  # nose-up step
        return fly(fdm, 1.0, ["attitude/theta-deg", "aero/alpha-deg", "flight-path/gamma-deg"])

    x = run(True)
    d = x - x[0]
    assert np.max(np.abs(d[:, 0])) > 0.5  # the vehicle does pitch
    # straight path: gamma constant and alpha changes exactly like theta (paper sect. 4.2),
    # up to the horizon of the flat-like planet turning at V/R (R = 1000 a): 9e-6 deg/s
    horizon = np.arange(len(x)) * 1e-3 * V_PAPER / (1000 * WGS84_A + H_PAPER) / DEG
    assert np.max(np.abs(d[:, 2] - horizon)) < 1e-8
    assert np.max(np.abs(d[:, 1] - d[:, 0] + horizon)) < 1e-8
    assert np.max(np.abs(run(False)[:, 2])) > 0.05  # without the ablation the path bends


def test_ideal_speed_holds_airspeed():
    def run(ideal: bool):
        fdm, _ = trimmed(flat_earth=True)
        fdm["asv/ablation/cancel-gravity"] = 1
        fdm["asv/ablation/ideal-speed"] = 1 if ideal else 0
        fdm["fcs/throttle-cmd-norm[0]"] = 0.0  # thrust off
        fdm["fcs/elevator-cmd-deg"] = -1.0
        v = fly(fdm, 1.0, ["velocities/vt-fps"])[:, 0] * FT
        return v - v[0]

    assert np.max(np.abs(run(True))) < 1e-6  # m/s
    assert run(False)[-1] < -5.0  # drag alone: about -10 m/s in 1 s


def test_speed_hold_is_gated_and_holds_speed():
    fdm, tp = trimmed()
    assert fdm["asv/speed-hold/integral"] == 0.0  # did not integrate during run_ic/trim
    fdm["asv/speed-hold/engage"] = 1
    fdm["asv/scale/drag"] = 1.1
    v = fly(fdm, 20.0, ["velocities/vt-fps"])[:, 0] * FT
    assert abs(v[-1] - V_PAPER) < 0.3  # PI: back to the target (wn = 0.5 rad/s)
    assert fdm["fcs/throttle-pos-norm[0]"] == pytest.approx(1.1 * tp.throttle, rel=0.02)


def test_properties_and_trim_errors():
    fdm = create_fdm()
    set_cruise_ic(fdm)
    with pytest.raises(KeyError, match="no/such-property"):
        Properties(fdm, ["aero/alpha-deg", "no/such-property"])
    p = Properties(fdm, ["aero/alpha-deg"])
    with pytest.raises(KeyError, match="not resolved"):
        p.node("attitude/theta-deg")
    # with lift cancelled nothing can trim w-dot: our own error type, not JSBSim's
    fdm["asv/ablation/cancel-lift"] = 1
    with pytest.raises(TrimError, match="trim failed"):
        trim(fdm)
