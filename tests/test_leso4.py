"""The fourth-order LESO (states x1, x2, f, ḟ) against independent truths.

* its gains put the continuous error poles at −ωo (four times), the ZOH-current ones at
  exp(−ωo·h) and the Euler ones at 1 − ωo·h — matrices written out here;
* a ramp f is estimated without steady error (ZOH: exactly, the ramp is in its model), where the
  third-order LESO lags by the continuous e3 = 3ḟ/ωo;
* with z4 frozen at 0 and the third-order gains, its equations are the third-order ones, bit
  for bit, in both discretisations;
* LADRC / LADRC-PPC built with ``leso_order = 4`` keep only the steady error of the held
  input, kp·e = ḟ·h/2, where the paper's LESO adds the lag 3ḟ/ωo.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from asv_jsbsim.control.controllers import LADRC, LADRCPPC
from asv_jsbsim.control.leso import (
    LESO,
    LESO4,
    current_observer_gains4,
    make_leso,
    observer_gains4,
)
from asv_jsbsim.errors import ConfigurationError
from asv_jsbsim.scenario.build import make_controller
from asv_jsbsim.scenario.schema import ControllerConfig

B0 = -52.8
GRID = [(40.0, 1e-3), (200.0, 1e-3), (40.0, 1e-2), (10.0, 0.15)]


def chain4(h):
    """Exact discrete chain of (x1, x2, f, ḟ) with ḟ held, and the output row."""
    ad = np.array([[1.0, h, h * h / 2, h**3 / 6], [0.0, 1.0, h, h * h / 2],
                   [0.0, 0.0, 1.0, h], [0.0, 0.0, 0.0, 1.0]])
    return ad, np.array([[1.0, 0.0, 0.0, 0.0]])


@pytest.mark.parametrize(("omega_o", "h"), GRID)
def test_continuous_error_poles_at_minus_omega_o(omega_o, h):
    b = observer_gains4(omega_o)
    m = np.array([[-b[0], 1, 0, 0], [-b[1], 0, 1, 0], [-b[2], 0, 0, 1], [-b[3], 0, 0, 0]])
    expected = np.poly(np.full(4, -omega_o))  # (s + ωo)⁴
    np.testing.assert_allclose(np.poly(m), expected, rtol=1e-9)


@pytest.mark.parametrize(("omega_o", "h"), GRID)
def test_zoh_current_error_poles_at_exp_minus_omega_o_h(omega_o, h):
    beta = math.exp(-omega_o * h)
    ad, c = chain4(h)
    ell = np.array(current_observer_gains4(omega_o, h)).reshape(4, 1)
    m = (np.eye(4) - ell @ c) @ ad  # e[k] = (I − L·C)·Ad·e[k−1]
    np.testing.assert_allclose(np.poly(m), np.poly(np.full(4, beta)), atol=1e-11)


@pytest.mark.parametrize(("omega_o", "h"), GRID[:3])
def test_euler_error_poles_at_one_minus_omega_o_h(omega_o, h):
    b = observer_gains4(omega_o)
    m = np.array([[-b[0], 1, 0, 0], [-b[1], 0, 1, 0], [-b[2], 0, 0, 1], [-b[3], 0, 0, 0]])
    phi = np.eye(4) + h * m
    np.testing.assert_allclose(np.poly(phi), np.poly(np.full(4, 1 - omega_o * h)), atol=1e-10)


def drive(leso, n, h, f0, slope, u=0.05):
    """The exact double integrator with f = f0 + slope·t and u held; errors (x − z) at k."""
    x1 = x2 = 0.0
    leso.reset(0.0)
    err = []
    for k in range(n):
        t = k * h
        acc = f0 + slope * t + B0 * u
        x1, x2 = (x1 + h * x2 + 0.5 * h * h * acc + slope * h**3 / 6,
                  x2 + h * acc + 0.5 * slope * h * h)
        z = leso.update(x1, u)
        err.append((x1 - z[0], x2 - z[1], f0 + slope * (t + h) - z[2]))
    return np.array(err)


def test_a_ramp_f_is_tracked_without_steady_error():
    omega_o, h, n, slope = 40.0, 1e-3, 3000, 12.0  # ḟ = 12 deg/s³, the 6-DOF drift order
    zoh4 = drive(LESO4(omega_o, B0, h), n, h, 3.0, slope)
    zoh3 = drive(LESO(omega_o, B0, h), n, h, 3.0, slope)
    eul4 = drive(LESO4(omega_o, B0, h, "euler"), n, h, 3.0, slope)
    # third order: the continuous steady lag e3 = 3ḟ/ωo (eq. 21 with ė = 0), to O(ωo·h)
    assert zoh3[-1, 2] == pytest.approx(3 * slope / omega_o, rel=0.05)
    # fourth order, ZOH: the ramp is in the observer's model, the error recursion is homogeneous
    # and decays as (k³ β^k): 3 s ≈ 120/ωo leave rounding only
    assert np.max(np.abs(zoh4[-100:])) < 1e-9
    # Euler: fed y[k−1], its z3 is f one sample earlier, ḟ·h behind (no lag beyond that)
    assert -eul4[-1, 2] == pytest.approx(slope * h, rel=1e-6)


@pytest.mark.parametrize("disc", ["zoh", "euler"])
def test_frozen_fourth_state_gives_the_third_order_equations_bit_for_bit(disc):
    three = LESO(40.0, B0, 1e-3, disc)
    four = LESO4(40.0, B0, 1e-3, disc)
    four.gains, four.beta = (*three.gains, 0.0), (*three.beta, 0.0)  # z4 never moves
    rng = np.random.default_rng(4)
    three.reset(0.3, 1.0, -2.0)
    four.reset(0.3, 1.0, -2.0)
    for y, u in zip(rng.normal(0, 1, 2000), rng.normal(0, 0.5, 2000), strict=True):
        assert three.update(float(y), float(u)) == four.update(float(y), float(u))
        assert four.z4 == 0.0


def test_per_run_gains_equal_single_runs_bit_for_bit():
    wo = np.array([20.0, 40.0, 80.0])
    batch = LESO4(wo, B0, 1e-3)
    singles = [LESO4(float(w), B0, 1e-3) for w in wo]
    batch.reset(np.zeros(3))
    for s in singles:
        s.reset(0.0)
    rng = np.random.default_rng(1)
    for y in rng.normal(0, 1, 300):
        zb = batch.update(np.full(3, y), np.full(3, 0.1))
        for i, s in enumerate(singles):
            assert tuple(float(z[i]) for z in zb) == s.update(float(y), 0.1)


def test_make_leso_rejects_other_orders():
    assert type(make_leso(4, 40.0, B0, 1e-3)) is LESO4
    with pytest.raises(ConfigurationError):
        make_leso(5, 40.0, B0, 1e-3)


def closed_loop_ramp(ctrl, n=6000, h=1e-3, slope=12.0):
    """Controller on ẍ = f + B0·u with f = slope·t (exact, u held); |e1| over the last second."""
    x1 = x2 = u = 0.0
    ctrl.reset(0.0, 1.0)
    err = []
    for k in range(n):
        u = ctrl.update(k * h, x1, 1.0, u)
        t = k * h
        acc = slope * t + B0 * u
        x1, x2 = (x1 + h * x2 + 0.5 * h * h * acc + slope * h**3 / 6,
                  x2 + h * acc + 0.5 * slope * h * h)
        err.append(1.0 - x1)
    return np.abs(np.array(err[-1000:]))


@pytest.mark.parametrize("cls", [LADRC, LADRCPPC])
def test_controllers_with_leso4_reject_a_ramp_disturbance(cls):
    slope, h = 12.0, 1e-3
    three = closed_loop_ramp(cls(B0), slope=slope)
    four = closed_loop_ramp(cls(B0, leso_order=4), slope=slope)
    # z3 = f(t_k) exactly, but u is held while f grows by ḟ·h over the sample. Periodic steady
    # state of ẍ = P + ḟτ over τ ∈ [0, h] (P = kp·e − kd·z2, z2 = ẋ(t_k) = V exact):
    # ẋ back to V ⇒ P·h + ḟh²/2 = 0; x back ⇒ V·h + P·h²/2 + ḟh³/6 = 0 ⇒ V = ḟh²/12, so
    # kp·e = −ḟh/2·(1 − kd·h/6) for LADRC; kp·atanh(e/ρ∞) the same for LADRC-PPC (eq. 19)
    kp, kd = 100.0, 20.0
    residual = slope * h / 2 * (1 - kd * h / 6)
    expected = residual / kp if cls is LADRC else 0.05 * math.tanh(residual / kp)
    np.testing.assert_allclose(four, expected, rtol=1e-3)
    # the third-order loop keeps the z3 lag 3ḟ/ωo through the same gain: ~100× more
    assert np.min(three) > 100 * expected
    c4, c3 = cls(B0, leso_order=4), cls(B0)
    c4.reset(0.0, 1.0)
    c3.reset(0.0, 1.0)
    assert set(c4.telemetry()) >= {"z1", "z2", "z3", "z4"} and "z4" not in c3.telemetry()
    assert c4.describe()["leso_order"] == 4


def test_scenario_leso_order_reaches_the_controller():
    cfg = ControllerConfig(kind="ladrc_ppc", leso_order=4)
    assert isinstance(make_controller("x", cfg, b0=B0, h=1e-3).leso, LESO4)
    assert type(make_controller("x", ControllerConfig(kind="ladrc"), b0=B0,
                                h=1e-3).leso) is LESO
    with pytest.raises(ValueError):
        ControllerConfig(kind="ladrc", leso_order=5)


def test_the_loop_inside_jsbsim_refuses_the_fourth_order_observer():
    from asv_jsbsim.scenario.checks import scenario_problems
    from asv_jsbsim.scenario.schema import Scenario

    sc = Scenario(name="x", plant={"kind": "jsbsim", "loop": "jsbsim"},
                  controllers={"a": {"kind": "ladrc", "leso_order": 4}})
    assert any("leso_order" in p and "loop" in p for p in scenario_problems(sc))
    ok = Scenario(name="x", plant={"kind": "jsbsim"},
                  controllers={"a": {"kind": "ladrc", "leso_order": 4}})
    assert not any("leso_order" in p for p in scenario_problems(ok))
