"""Robustness: LESO windup under saturation, sensor noise, bias, quantisation, delay.

Everything runs on the reduced model (fast) except the tests marked ``jsbsim``. Metrics and
errors are on the *true* ϑ (``Sample.theta``); the controller sees the measurement. Thresholds
are the measured values (quoted in each test) with margin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from asv_jsbsim.control.controllers import LADRCPPC
from asv_jsbsim.control.funnel import inverse_transform
from asv_jsbsim.scenario.build import PlantOptions, build_controller, build_plant, run_scenario
from asv_jsbsim.scenario.load import load_scenario, parse_scenario
from asv_jsbsim.scenario.schema import Scenario, SensorConfig
from asv_jsbsim.sim.commands import Step
from asv_jsbsim.sim.loop import RunResult, simulate
from asv_jsbsim.studies.robustness import DEFAULT_CASES, SensorCase, sensor_study, study_table

CASE1 = "scenarios/case1_nominal.toml"
SATURATION = "scenarios/actuator_saturation.toml"
NOISY = "scenarios/noisy_sensor.toml"


def _with(sc: Scenario, **changes) -> Scenario:
    return parse_scenario({**sc.model_dump(), **changes}, sc.name)


def _run(sc: Scenario, name: str, *, n_runs: int = 1, wrap=None) -> tuple[RunResult, object]:
    plant = build_plant(sc, PlantOptions(kind="reduced", n_runs=n_runs))
    if wrap is not None:
        plant = wrap(plant)
    ctrl = build_controller(sc, name, plant)
    return simulate(plant, ctrl, sc.command, sc.duration_s), ctrl


def _tail(x: np.ndarray, seconds: float = 1.0, h: float = 1e-3) -> np.ndarray:
    return x[-round(seconds / h):]


# -- (a) LESO windup: fed the applied elevator vs the unsaturated command -------------------


class CommandFedPlant:
    """The plant with ``Sample.u_applied`` replaced by the command last passed to ``step``.

    The closed loop feeds ``u_applied`` to the LESO, so this is the textbook mistake of feeding
    the observer the *unsaturated* command. Everything else (true ϑ, f_true, ...) is untouched.
    """

    def __init__(self, plant) -> None:
        self.plant = plant
        self.h, self.n_runs, self.b0 = plant.h, plant.n_runs, plant.b0

    def reset(self):
        return self.plant.reset()

    def step(self, u):
        s = self.plant.step(u)
        s.u_applied = np.broadcast_to(np.asarray(u, float), np.shape(s.u_applied)).copy()
        return s

    def set_perturbation(self, name, value):
        self.plant.set_perturbation(name, value)

    def describe(self):
        return {**self.plant.describe(), "leso_fed": "unsaturated command (test)"}

    def actuator_limits(self):
        return self.plant.actuator_limits()


def _saturating(limit_deg: float, rate_deg_s: float) -> Scenario:
    """actuator_saturation.toml (1.4° step, the aircraft's fin) with a tighter fin."""
    sc = load_scenario(SATURATION)
    plant = {**sc.plant.model_dump(), "elevator_limit_deg": limit_deg,
             "elevator_rate_limit_deg_s": rate_deg_s}
    return _with(sc, plant=plant)


def _windup_summary(r: RunResult, amplitude: float, limit: float) -> dict:
    th, e = r.channel("theta"), r.channel("error")
    z3_err = np.abs(r.channel("z3") - r.channel("f_true"))[500:]  # after the observer transient
    return {
        "overshoot": float(th.max() - amplitude),
        "tail_abs_e": float(np.max(np.abs(_tail(e)))),
        "ct_loose": r.metrics.to_dict()["ct_1e-3_s"],
        "z3_rms_err": float(np.sqrt(np.mean(z3_err**2))),
        "limit_samples": int(np.sum(np.abs(np.abs(r.channel("elevator_deg")) - limit) < 1e-9)),
        "max_cmd_minus_applied": float(np.max(np.abs(r.channel("u_cmd")
                                                     - r.channel("u_applied")))),
    }


#: The manoeuvre: actuator_saturation.toml's 1.4° step through a fin limited to |δ| ≤ 1.0° and
#: 10 deg/s (the step's steady elevator is 0.87°): LADRC's gentle demand keeps the slow fin
#: saturated long enough to wind up.
LIMIT, RATE = 1.0, 10.0


def _feeds(name: str, sc: Scenario) -> tuple[dict, dict, dict]:
    """(applied-fed, command-fed, applied-fed with the aircraft's own 20°, 300 deg/s fin)."""
    amp = sc.command.amplitude_deg
    applied, _ = _run(sc, name)
    command_fed, _ = _run(sc, name, wrap=CommandFedPlant)
    free = _with(sc, plant={**sc.plant.model_dump(), "elevator_limit_deg": 20.0,
                            "elevator_rate_limit_deg_s": 300.0})
    unsaturated, _ = _run(free, name)
    for r in (applied, command_fed, unsaturated):
        assert r.ok and all(np.all(np.isfinite(ch)) for ch in r.channels.values())
    return (_windup_summary(applied, amp, LIMIT), _windup_summary(command_fed, amp, LIMIT),
            _windup_summary(unsaturated, amp, 20.0))


def _assert_recovers_and_command_fed_winds_up(a: dict, c: dict, u: dict) -> None:
    # the manoeuvre saturates: the position limit is reached and the fin lags the command
    assert a["limit_samples"] > 10 and a["max_cmd_minus_applied"] > 0.5, a
    # applied-fed recovers: no overshoot growth over the unsaturated fin, converged to 1e-3°
    # well inside the horizon and settled
    assert a["overshoot"] <= max(u["overshoot"], 0.0) + 0.01, (a, u)
    assert a["overshoot"] < 0.05, a
    assert a["ct_loose"] is not None and a["ct_loose"] < 2.5, a
    assert a["tail_abs_e"] < 1e-4, a
    # ... and its z3 tracks the plant's true f (the independent truth; |f| ≈ 46 deg/s² at
    # the 1.4° trim)
    assert a["z3_rms_err"] < 1.5, a
    # command-fed winds up: z3 absorbs b0·(u_applied − u_cmd), the law subtracts it, so the
    # command integrates the fin's deficit; it overshoots by degrees and never settles
    assert c["overshoot"] > 1.0, c
    assert c["overshoot"] > 20 * max(a["overshoot"], 0.01), (a, c)
    assert c["tail_abs_e"] > 0.1, c
    assert c["ct_loose"] is None, c
    assert c["z3_rms_err"] > 100 * a["z3_rms_err"], (a, c)
    assert c["limit_samples"] > 10 * a["limit_samples"], (a, c)


@pytest.mark.parametrize("name", ["ladrc", "ladrc_ppc"])
def test_leso_fed_the_applied_elevator_recovers_without_windup(name):
    """Measured (applied / command-fed / unsaturated fin): overshoot LADRC 0 / 2.42 / 0°,
    PPC 0.004 / 4.10 / 0.0004°; CT at 1e-3° 1.61 s / none, 0.65 s / none; last-second |e1|
    < 1e-6° / 2.6°, 5.8°; z3 rms error vs the true f 0.50 / 796, 0.29 / 4367 deg/s²."""
    a, c, u = _feeds(name, _saturating(LIMIT, RATE))
    _assert_recovers_and_command_fed_winds_up(a, c, u)


def test_ppc_leso_feed_alone_prevents_windup():
    """The funnel also yields to a saturated fin; switched off (and with the
    scenario's 60 deg/s fin, where the funnel does not need it) the applied-elevator feed of
    the LESO alone still recovers: overshoot 0.0023° vs 2.51° command-fed, z3 rms error
    0.049 vs 2360 deg/s² (0.20° overshoot with the unsaturated fin)."""
    sc = _saturating(LIMIT, 60.0)
    ctrls = sc.model_dump()["controllers"]
    ctrls["ladrc_ppc"]["yield_on_saturation"] = False
    a, c, u = _feeds("ladrc_ppc", _with(sc, controllers=ctrls))
    _assert_recovers_and_command_fed_winds_up(a, c, u)


@pytest.mark.parametrize("name", ["ladrc", "ladrc_ppc"])
def test_command_fed_wrapper_changes_nothing_with_an_ideal_fin(name):
    """Sanity of the test's wrapper: with the paper's ideal elevator both feeds coincide."""
    sc = _with(load_scenario(CASE1), duration_s=1.0)
    a, _ = _run(sc, name)
    c, _ = _run(sc, name, wrap=CommandFedPlant)
    np.testing.assert_allclose(c.channel("theta"), a.channel("theta"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(c.channel("u_cmd"), a.channel("u_cmd"), rtol=0, atol=1e-7)


# -- (b) measurement noise: LADRC-PPC with λ pushed to the funnel edge ----------------------


def _noisy(sigma: float, seed: int = 11, **sensor) -> Scenario:
    return _with(load_scenario(CASE1),
                 sensor=SensorConfig(noise_std_deg=sigma, seed=seed, **sensor).model_dump())


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.parametrize("sigma", [0.02, 0.1, 0.5])
def test_ppc_under_heavy_noise_stays_finite_and_bounded(sigma):
    """σ up to 10 ρ∞ (ρ∞ = 0.05°), 4 runs with their own noise each (one seeded generator)."""
    ppc, ctrl = _run(_noisy(sigma), "ladrc_ppc", n_runs=4)
    ladrc, _ = _run(_noisy(sigma), "ladrc", n_runs=4)
    assert isinstance(ctrl, LADRCPPC)
    assert ppc.ok, ppc.status
    for name, ch in ppc.channels.items():
        assert np.all(np.isfinite(ch)), name
    m = ppc.metrics
    assert np.all(np.isfinite(m.av_deg)) and np.all(np.isfinite(m.acc_deg2_s))
    u, lam = ppc.channels["u_cmd"], ppc.channels["lambda"]

    # the clamp keeps ε = atanh(λ) finite: from the law, kp·ε = b0·u + kd·z2 + z3 must stay
    # within kp·atanh(1 − δ) = 7.25·kp at every sample (reached exactly when clamped)
    eps_max = inverse_transform(1.0 - ctrl.clamp_margin)
    eps = (ctrl.b0 * u + ctrl.kd * ppc.channels["z2"] + ppc.channels["z3"]) / ctrl.kp
    assert np.max(np.abs(eps)) <= eps_max * (1 + 1e-9)
    # clamp counts are reported and are exactly the samples with |λ| beyond 1 − δ
    clamps = np.asarray(m.clamp_samples)
    assert np.array_equal(clamps, np.sum(np.abs(lam) > 1.0 - ctrl.clamp_margin, axis=0))
    if sigma <= 0.02:
        assert np.all(clamps == 0)  # measured 0: the funnel edge is never reached
    else:
        assert np.all(clamps > 100)  # measured ≥ 951 (σ = 0.1), ≥ 2888 (σ = 0.5)

    # no runaway elevator. PPC's u is LADRC's −(kd·z2 + z3)/b0 (same LESO, same noise) plus
    # kp·ε/b0, at most kp·atanh(1 − δ)/|b0| = 13.7°: bound by that plus twice LADRC's worst u
    # under the same noise (measured PPC 2.34 / 18.7 / 28.0° vs LADRC 2.20 / 4.33 / 15.0°)
    u_clamp = ctrl.kp * eps_max / abs(ctrl.b0)
    assert np.max(np.abs(u)) <= u_clamp + 2 * np.max(np.abs(ladrc.channels["u_cmd"]))
    # ... stationary: rms u over [2.5, 4] s within 25 % of [1, 2.5] s (measured ≤ 8 %)
    assert _rms(u[2500:]) <= 1.25 * _rms(u[1000:2500])
    # ... and the true ϑ stays near the command: |e1| ≤ 3σ + 0.01° after 1 s (measured
    # 0.025 / 0.19 / 0.63°)
    assert np.max(np.abs(ppc.channels["error"][1000:])) <= 3 * sigma + 0.01


def test_noise_is_seeded():
    a, _ = _run(_noisy(0.1, seed=3), "ladrc_ppc", n_runs=2)
    b, _ = _run(_noisy(0.1, seed=3), "ladrc_ppc", n_runs=2)
    c, _ = _run(_noisy(0.1, seed=4), "ladrc_ppc", n_runs=2)
    for ch in ("theta_measured", "u_cmd", "theta", "lambda"):
        assert np.array_equal(a.channels[ch], b.channels[ch]), ch
    assert np.array_equal(a.metrics.clamp_samples, b.metrics.clamp_samples)
    assert not np.array_equal(a.channels["theta_measured"], c.channels["theta_measured"])
    assert not np.array_equal(a.channels["u_cmd"], c.channels["u_cmd"])
    # the runs of a batch draw their own noise
    meas = a.channels["theta_measured"] - a.channels["theta"]
    assert not np.array_equal(meas[:, 0], meas[:, 1])
    assert np.std(meas[:, 0]) == pytest.approx(0.1, rel=0.05)


# -- (c) bias, quantisation, transport delay -------------------------------------------------


@pytest.mark.parametrize("bias", [0.1, -0.2])
@pytest.mark.parametrize("name", ["ladrc", "ladrc_ppc"])
def test_bias_offsets_the_true_attitude_by_minus_the_bias(name, bias):
    """The loop tracks the measurement y = ϑ + b, so ϑ → r − b: the true error e1 → b."""
    sc = _with(load_scenario(CASE1), sensor=SensorConfig(bias_deg=bias).model_dump())
    r, _ = _run(sc, name)
    assert r.ok
    e = _tail(r.channel("error"))
    np.testing.assert_allclose(e, bias, rtol=0, atol=1e-4)
    np.testing.assert_allclose(_tail(r.channel("theta")), 1.0 - bias, rtol=0, atol=1e-4)
    assert r.metrics.to_dict()["ct_1e-3_s"] is None  # never within 1e-3° of the command
    if name == "ladrc_ppc":
        # the estimated error is in the funnel, the true one sits at |b|/ρ∞ of it (2 and 4)
        assert r.metrics.to_dict()["max_e_over_rho"] == pytest.approx(abs(bias) / 0.05,
                                                                      rel=1e-3)
        assert r.metrics.to_dict()["lambda_clamp_samples"] == 0


@pytest.mark.parametrize("q", [0.01, 0.05])
def test_quantisation_bounds_the_steady_error(q):
    sc = _with(load_scenario(CASE1), sensor=SensorConfig(quantum_deg=q).model_dump())
    ladrc, _ = _run(sc, "ladrc")
    ppc, _ = _run(sc, "ladrc_ppc")
    assert ladrc.ok and ppc.ok
    # LADRC comes to rest with the quantised reading exactly on the command (1° is a whole
    # number of quanta), so the true ϑ is anywhere within half a quantum of it (measured
    # 0.47 q and 0.49 q)
    np.testing.assert_array_equal(_tail(ladrc.channel("theta_measured")), 1.0)
    assert np.max(np.abs(_tail(ladrc.channel("error")))) <= q / 2 + 1e-9
    # LADRC-PPC's high gain near ρ∞ keeps toggling between neighbouring quanta: a limit
    # cycle, still within one quantum (measured 0.59 q and 0.62 q), finite
    assert np.max(np.abs(_tail(ppc.channel("error")))) <= q
    assert np.all(np.isfinite(ppc.channel("u_cmd")))


@pytest.fixture(scope="module")
def clean():
    """Case 1 through a perfect sensor, both controllers."""
    return {n: _run(load_scenario(CASE1), n)[0] for n in ("ladrc", "ladrc_ppc")}


@pytest.mark.parametrize("delay", [1, 5, 10])
def test_transport_delay_degrades_but_stays_finite(delay, clean):
    sc = _with(load_scenario(CASE1), sensor=SensorConfig(delay_samples=delay).model_dump())
    for name in ("ladrc", "ladrc_ppc"):
        r, ctrl = _run(sc, name)
        assert r.ok, (name, r.status)
        for ch in ("theta", "u_cmd", "z3"):
            assert np.all(np.isfinite(r.channel(ch))), (name, ch)
        # the reading is the true ϑ of `delay` samples earlier
        th, y = r.channel("theta"), r.channel("theta_measured")
        np.testing.assert_array_equal(y[delay:], th[:-delay])
        m = r.metrics.to_dict()
        if name == "ladrc" or delay <= 5:
            # LADRC (crossover ≈ ωc = 10 rad/s) hardly notices 10 ms; PPC tolerates 5 ms
            assert m["ct_1e-3_s"] is not None, (name, m)
            assert np.max(np.abs(_tail(r.channel("error")))) < 1e-3, name
            assert m["av_deg"] < 1.05 * clean[name].metrics.to_dict()["av_deg"], name
        else:
            # documented in docs/robustness.md: near ρ∞ LADRC-PPC's effective gain kp/ρ∞
            # puts its crossover near 45 rad/s, above the LESO's ωo = 40, and 10 ms of delay
            # turns it into a bounded funnel-edge limit cycle (|u| ≤ the clamp's 13.7° plus
            # the LESO terms; measured max |u| 25°, last-second |e1| 1.1°) — not a runaway
            assert np.max(np.abs(_tail(r.channel("error")))) > 0.05
            assert np.max(np.abs(r.channel("u_cmd"))) < 40.0
            eps = (ctrl.b0 * r.channel("u_cmd") + ctrl.kd * r.channel("z2")
                   + r.channel("z3")) / ctrl.kp
            assert np.max(np.abs(eps)) <= inverse_transform(1 - ctrl.clamp_margin) * (1 + 1e-9)


# -- the study of docs/robustness.md ---------------------------------------------------------


def test_sensor_study_rows_and_table():
    cases = [c for c in DEFAULT_CASES if c.label in ("clean", "noise σ = 0.05°", "bias 0.1°")]
    rows = sensor_study(cases=cases, runs=2, duration_s=2.0)
    assert [(r["case"], r["controller"]) for r in rows] == [
        (c.label, n) for c in cases for n in ("ladrc", "ladrc_ppc")]
    for r in rows:
        assert r["finite"] and r["status"] == "ok", r
        assert r["runs"] == (2 if r["case"].startswith("noise") else 1)
        for k in ("av_deg", "sd_deg", "acc_deg2_s", "max_abs_u_deg", "tail_abs_e_deg"):
            assert math.isfinite(r[k]), (r, k)
        assert (r["max_e_over_rho"] is None) == (r["controller"] == "ladrc")
    by = {(r["case"], r["controller"]): r for r in rows}
    # the study's clean row is Case 1 itself (metrics on the true ϑ)
    ref = run_scenario(_with(load_scenario(CASE1), duration_s=2.0), "reduced", ["ladrc_ppc"])
    assert by["clean", "ladrc_ppc"]["av_deg"] == ref.metrics()["ladrc_ppc"]["av_deg"]
    assert by["bias 0.1°", "ladrc"]["ct_1e-3_s"] is None
    assert by["noise σ = 0.05°", "ladrc_ppc"]["clamp_samples"] > 0
    table = study_table(rows)
    assert table.count("\n") == len(rows) + 1 and "not conv." in table


def test_sensor_study_is_deterministic():
    cases = [SensorCase("noise", SensorConfig(noise_std_deg=0.05, seed=5))]
    a = sensor_study(cases=cases, controllers=["ladrc_ppc"], runs=2, duration_s=1.0)
    b = sensor_study(cases=cases, controllers=["ladrc_ppc"], runs=2, duration_s=1.0)
    assert a == b


# -- (d) the shipped saturation and noisy-sensor scenarios on both plants --------------------


def _check_clean(r: RunResult) -> dict:
    assert r.ok, r.status
    for name in ("theta", "u_cmd", "u_applied", "z3"):
        assert np.all(np.isfinite(r.channel(name))), name
    m = r.metrics.to_dict()
    assert all(v is None or math.isfinite(v) for v in m.values() if isinstance(v, float)), m
    assert m["ct_1e-3_s"] is not None, m
    return m


def test_noisy_sensor_scenario_is_what_it_says():
    sc = load_scenario(NOISY)
    assert sc.sensor.noise_std_deg > 0 and sc.sensor.quantum_deg > 0
    assert isinstance(sc.command, Step) and sc.command.amplitude_deg == 1.0
    assert set(sc.controllers) == {"ladrc", "ladrc_ppc"}


@pytest.mark.parametrize("path", [SATURATION, NOISY], ids=["actuator_saturation", "noisy_sensor"])
def test_scenario_runs_cleanly_on_the_reduced_plant(path):
    res = run_scenario(load_scenario(path), "reduced")
    for name, r in res.results.items():
        m = _check_clean(r)
        # settled: saturation recovers exactly (measured ≤ 3e-8°); the noisy sensor leaves the
        # quantum's and noise's jitter (measured 0.004° LADRC, 0.009° PPC)
        tol = 1e-4 if "saturation" in path else 0.03
        assert np.max(np.abs(_tail(r.channel("error"), 0.5))) < tol, name
        if name == "ladrc_ppc":
            assert m["max_e_over_rho"] < 1.05, m


@pytest.mark.jsbsim
def test_noisy_sensor_scenario_runs_cleanly_on_jsbsim():
    res = run_scenario(load_scenario(NOISY), "jsbsim")
    for name, r in res.results.items():
        m = _check_clean(r)
        # measured last-second max |e1|: 0.009° LADRC (the 6-DOF drift), 0.025° PPC
        assert np.max(np.abs(_tail(r.channel("error")))) < 0.05, name
        assert np.all(r.channel("theta_measured") != r.channel("theta"))  # the sensor acted
        if name == "ladrc_ppc":
            assert m["max_e_over_rho"] < 1.05 and m["lambda_clamp_samples"] == 0, m


@pytest.mark.jsbsim
def test_actuator_saturation_ladrc_recovers_on_jsbsim():
    r = run_scenario(load_scenario(SATURATION), "jsbsim", ["ladrc"]).results["ladrc"]
    _check_clean(r)
    assert np.max(np.abs(r.channel("u_cmd") - r.channel("u_applied"))) > 0.1  # saturated
    # measured: last-second max |e1| 0.0125°, 0.0076° at 4 s (decaying; the 6-DOF drift)
    assert np.max(np.abs(_tail(r.channel("error")))) < 0.03


@pytest.mark.jsbsim
def test_actuator_saturation_ppc_recovers_on_jsbsim():
    r = run_scenario(load_scenario(SATURATION), "jsbsim", ["ladrc_ppc"]).results["ladrc_ppc"]
    _check_clean(r)
    # converged to the loose tolerance by the end (not a limit cycle crossing zero)
    assert np.max(np.abs(_tail(r.channel("error"), 0.1))) <= 1e-3
