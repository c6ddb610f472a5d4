"""The closed loop (simulation.py): the float fast path equals the array path bit for bit, and
a run that leaves the flight envelope stops with a status naming why, keeping its data."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from asv_jsbsim.control.controllers import LADRC, LADRCPPC
from asv_jsbsim.plants.base import Sample
from asv_jsbsim.plants.jsbsim.plant import JSBSimPlant
from asv_jsbsim.plants.reduced import ReducedPitchModel
from asv_jsbsim.plants.sensor import SensedPlant
from asv_jsbsim.sim.commands import Step
from asv_jsbsim.sim.envelope import Envelope
from asv_jsbsim.sim.loop import Event, simulate

CONTROLLERS = {"ladrc": LADRC, "ppc": LADRCPPC}


class AsArrays:
    """A float plant seen as a batch of one (arrays of shape (1,)): forces the array loop."""

    def __init__(self, plant) -> None:
        self.plant, self.h, self.n_runs, self.b0 = plant, plant.h, 1, plant.b0

    @staticmethod
    def _wrap(s: Sample) -> Sample:
        def a(x):
            return None if x is None else np.array([x], dtype=float)
        return Sample(s.t, a(s.theta), a(s.q), a(s.alpha), a(s.u_applied),
                      {k: a(v) for k, v in s.extras.items()}, a(s.mach), a(s.altitude_m),
                      s.status, a(s.measured))

    def reset(self) -> Sample:
        return self._wrap(self.plant.reset())

    def step(self, u) -> Sample:
        return self._wrap(self.plant.step(float(np.asarray(u).reshape(-1)[0])))

    def set_perturbation(self, name, value) -> None:
        self.plant.set_perturbation(name, value)

    def describe(self) -> dict:
        return self.plant.describe()


def assert_same_run(fast, slow) -> None:
    assert fast.n_done == slow.n_done and fast.status == slow.status
    assert set(fast.channels) == set(slow.channels)
    for name, arr in slow.channels.items():
        assert np.array_equal(fast.channels[name], arr), name
    for f in dataclasses.fields(fast.metrics):
        a, b = getattr(fast.metrics, f.name), getattr(slow.metrics, f.name)
        assert np.array_equal(a, b, equal_nan=True) if a is not None else b is None, f.name
    assert fast.metrics.to_dict() == slow.metrics.to_dict()


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", CONTROLLERS)
def test_float_fast_path_equals_array_path_on_jsbsim(name):
    """Same arithmetic in the same order: JSBSim runs through either loop give equal bits,
    including a mid-run event, the metrics and the funnel statistics."""
    plant = JSBSimPlant()
    events = [Event(0.3, "qdot_disturbance_deg_s2", 20.0)]
    runs = []
    for p in (plant, AsArrays(plant)):
        runs.append(simulate(p, CONTROLLERS[name](plant.b0), Step(amplitude_deg=1.0), 0.6,
                             events=events))
    fast, slow = runs
    assert fast.channels["theta"].shape == (600, 1)
    assert_same_run(fast, slow)
    # the fast path applied the event: the true f jumps by the 20 deg/s² disturbance
    f = fast.channel("f_true")
    assert f[302] - f[299] == pytest.approx(20.0, abs=1.0)


@pytest.mark.jsbsim
def test_fast_path_without_recording_gives_the_same_metrics():
    plant = JSBSimPlant()
    a = simulate(plant, LADRCPPC(plant.b0), Step(amplitude_deg=1.0), 0.5, record=True)
    b = simulate(plant, LADRCPPC(plant.b0), Step(amplitude_deg=1.0), 0.5, record=False)
    assert b.channels == {} and b.n_done == a.n_done == 500
    assert a.metrics.to_dict() == b.metrics.to_dict()


@pytest.mark.jsbsim
def test_fast_path_through_a_sensor_reads_the_measured_angle():
    plant = SensedPlant(JSBSimPlant(), bias_deg=0.2)
    res = simulate(plant, LADRC(plant.b0), Step(amplitude_deg=0.0), 2.0)
    # the controller drives the *measured* angle to the command: true θ settles near −bias
    assert res.channel("theta_measured")[-1] == pytest.approx(0.0, abs=0.02)
    assert res.channel("theta")[-1] == pytest.approx(-0.2, abs=0.02)


class Observer:
    def __init__(self) -> None:
        self.spans: list[tuple[int, int]] = []

    def on_chunk(self, result, k0, k1) -> None:
        assert np.all(np.isfinite(result.channels["theta"][k0:k1, 0]))
        self.spans.append((k0, k1))


@pytest.mark.jsbsim
def test_observers_see_every_sample_once_in_order():
    plant = JSBSimPlant()
    obs = Observer()
    res = simulate(plant, LADRC(plant.b0), Step(amplitude_deg=1.0), 0.61, observers=[obs],
                   chunk=100)
    assert obs.spans[0] == (0, 100) and obs.spans[-1] == (600, 610)
    assert all(a[1] == b[0] for a, b in zip(obs.spans, obs.spans[1:], strict=False))
    assert res.n_done == 610


# --- the envelope ---------------------------------------------------------------------------

@pytest.mark.jsbsim
def test_jsbsim_run_leaving_the_alpha_limit_stops_with_its_reason_and_data():
    plant = JSBSimPlant()
    alpha_trim = plant.trim_point.alpha_deg
    limit = alpha_trim + 0.5  # a 1° nose-up step raises α by about 1° within ~0.3 s
    res = simulate(plant, LADRC(plant.b0), Step(amplitude_deg=1.0), 3.0,
                   envelope=Envelope(max_abs_alpha_deg=limit))
    [status] = res.status
    assert not status.ok and "alpha" in status.reason and "outside" in status.reason
    assert not res.ok
    t_stop = status.t_s
    assert 0.05 < t_stop < 1.0
    assert res.n_done == round(t_stop / plant.h) + 1  # data up to and including that sample
    alpha = res.channel("alpha")
    assert np.all(np.isfinite(alpha)) and alpha[-1] >= limit > alpha[-2]
    assert math.isfinite(res.metrics.to_dict()["av_deg"])


@pytest.mark.jsbsim
def test_jsbsim_mach_outside_the_envelope_is_reported_at_once():
    plant = JSBSimPlant()
    res = simulate(plant, LADRC(plant.b0), Step(amplitude_deg=1.0), 1.0,
                   envelope=Envelope(mach_range=(0.5, 3.0)))
    [status] = res.status
    assert str(status).startswith("diverged at t=0.000 s: Mach = 3.3")  # M ≈ 3.39 at 12 km
    assert res.n_done == 1


@pytest.mark.jsbsim
def test_jsbsim_altitude_floor_is_checked():
    plant = JSBSimPlant()
    res = simulate(plant, LADRC(plant.b0), Step(amplitude_deg=1.0), 1.0,
                   envelope=Envelope(altitude_range_m=(12_500.0, 40_000.0)))
    assert "altitude = 1.2e+04 m outside (12500, 40000)" in res.status[0].reason


class StoppingPlant:
    """A float plant whose simulator gives up after a few samples (like fdm.run() → False)."""

    h, n_runs, b0 = 1e-3, 1, -50.0

    def reset(self) -> Sample:
        self.k = 0
        return Sample(0.0, 0.0, 0.0, 1.0, 0.0)

    def step(self, u) -> Sample:
        self.k += 1
        return Sample(self.k * self.h, 0.01 * self.k, 0.0, 1.0, float(u),
                      status="JSBSim stopped the run" if self.k == 5 else None)

    def set_perturbation(self, name, value) -> None: ...

    def describe(self) -> dict:
        return {"plant": "stopping"}


def test_a_plant_that_stops_ends_the_run_with_its_status():
    res = simulate(StoppingPlant(), LADRC(-50.0), Step(amplitude_deg=1.0), 1.0)
    assert [str(st) for st in res.status] == ["diverged at t=0.005 s: JSBSim stopped the run"]
    assert res.n_done == 6 and res.channel("theta")[-1] == pytest.approx(0.05)


class NaNPlant(StoppingPlant):
    def step(self, u) -> Sample:
        self.k += 1
        return Sample(self.k * self.h, math.nan if self.k >= 3 else 0.0, 0.0, 1.0, float(u))


def test_a_non_finite_state_is_named_and_no_nan_reaches_the_metrics():
    res = simulate(NaNPlant(), LADRC(-50.0), Step(amplitude_deg=1.0), 1.0)
    assert [str(st) for st in res.status] == ["diverged at t=0.003 s: non-finite theta"]
    # the last sample (the NaN) is recorded for diagnosis; the metrics stay finite
    assert math.isnan(res.channel("theta")[-1]) and res.n_done == 4
    d = res.metrics.to_dict()
    assert all(v is None or isinstance(v, bool) or math.isfinite(v) for v in d.values()) or \
        pytest.fail(f"NaN metric: {d}")


def test_batch_flags_only_the_runs_that_left_and_says_why(stub_vehicle, case1_condition):
    """Run 1 gets a disturbance that drives it out; runs 0 and 2 stay in."""
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=3,
                              perturbations={"qdot_disturbance_deg_s2": [0.0, 5e4, 0.0]})
    res = simulate(plant, LADRC(plant.b0), Step(amplitude_deg=1.0), 1.0, record=False)
    assert res.status[0].ok and res.status[2].ok
    assert not res.status[1].ok and "outside" in res.status[1].reason


# --- the scenario's [envelope] table ----------------------------------------------------------

def test_scenario_envelope_reaches_the_loop(tmp_path):
    from asv_jsbsim.scenario.build import run_scenario
    from asv_jsbsim.scenario.load import load_scenario

    f = tmp_path / "tight.toml"
    f.write_text('name = "tight"\nduration_s = 1.0\n[envelope]\nmax_abs_theta_deg = 0.5\n'
                 '[controllers.ladrc]\nkind = "ladrc"\n')
    r = run_scenario(load_scenario(f), "reduced").results["ladrc"]
    assert not r.status[0].ok and "theta = 0.5" in r.status[0].reason
    assert np.max(np.abs(r.channel("theta")[:-1])) < 0.5 <= abs(r.channel("theta")[-1])


@pytest.mark.parametrize(("table", "needle"), [
    ("mach_range = [4.0, 2.0]", "mach_range: needs 0 <= low < high"),
    ("max_abs_alpha_deg = -1", "envelope.max_abs_alpha_deg"),
    ("altitude_range_m = [0.0]", "envelope.altitude_range_m")])
def test_scenario_envelope_rejects_bad_values(tmp_path, table, needle):
    from asv_jsbsim.errors import ScenarioError
    from asv_jsbsim.scenario.load import load_scenario

    f = tmp_path / "bad.toml"
    f.write_text(f'name = "bad"\n[envelope]\n{table}\n')
    with pytest.raises(ScenarioError, match="envelope") as err:
        load_scenario(f)
    assert needle in str(err.value)


def test_a_diverged_batch_run_keeps_finite_metrics_of_its_samples_inside(stub_vehicle,
                                                                        case1_condition):
    """Run 1 leaves the envelope; its AV covers only its samples before that, and runs 0 and
    2 get exactly the metrics they get alone."""
    dist = [0.0, 5e4, 0.0]
    plant = ReducedPitchModel(stub_vehicle, case1_condition, n_runs=3,
                              perturbations={"qdot_disturbance_deg_s2": dist})
    res = simulate(plant, LADRCPPC(plant.b0), Step(amplitude_deg=1.0), 1.0)
    alone = simulate(ReducedPitchModel(stub_vehicle, case1_condition), LADRCPPC(plant.b0),
                     Step(amplitude_deg=1.0), 1.0)
    assert res.metrics.run(0).to_dict() == res.metrics.run(2).to_dict() == \
        alone.metrics.to_dict()
    m1 = res.metrics.run(1)
    t_stop = res.status[1].t_s
    k_stop = round(t_stop / plant.h)
    e = res.channels["error"][:k_stop, 1]
    assert math.isfinite(m1.av_deg) and m1.av_deg == pytest.approx(np.mean(np.abs(e)),
                                                                   rel=1e-12)
    assert m1.acc_deg2_s == pytest.approx(np.sum(res.channels["u_cmd"][:k_stop, 1] ** 2)
                                          * plant.h, rel=1e-12)


def test_a_controller_sampled_at_another_rate_than_the_plant_is_refused(case1_condition):
    """The LESO is discretised for its own h (eq. 10): a plant stepping another h would give
    silently wrong estimates."""
    from asv_jsbsim import LADRC, ReducedPitchModel, simulate
    from asv_jsbsim.errors import ConfigurationError
    from asv_jsbsim.plants.vehicle import load_vehicle
    from asv_jsbsim.sim.commands import Step

    plant = ReducedPitchModel(load_vehicle(), case1_condition, h=1e-3)
    with pytest.raises(ConfigurationError, match="same h"):
        simulate(plant, LADRC(plant.b0, h=2e-3), Step(), 0.1)


@pytest.mark.parametrize("bad, match", [
    (lambda p, c: dict(controller=LADRCPPC(p.b0, h=2e-3)), "samples every 0.002 s"),
    (lambda p, c: dict(duration_s=float("nan")), "expected a finite number"),
    (lambda p, c: dict(duration_s=float("inf")), "expected a finite number"),
    (lambda p, c: dict(command=np.r_[np.ones(50), np.nan, np.ones(49)]), "non-finite"),
    (lambda p, c: dict(command=np.ones(7)), "expected \\(100,\\)"),
    (lambda p, c: dict(command=None), "expected a profile"),
])
@pytest.mark.parametrize("loop", ["python", "jsbsim"])
def test_inputs_a_run_cannot_fly_are_refused_by_both_loops(stub_vehicle, loop, bad, match):
    """The loop inside JSBSim checks what the Python loop checks: a controller sampling at
    another h flew with wrong gains there (AV 0.456 deg instead of 0.086, status ok); a NaN in a
    command array reached ACC as NaN; NaN durations raised NumPy's errors."""
    from asv_jsbsim.errors import ConfigurationError
    from asv_jsbsim.sim.inside import simulate_inside

    plant = JSBSimPlant() if loop == "jsbsim" else ReducedPitchModel(stub_vehicle)
    args = dict(controller=LADRCPPC(plant.b0), command=Step(amplitude_deg=1.0), duration_s=0.1)
    args |= bad(plant, args["controller"])
    if loop == "jsbsim" and isinstance(args["command"], np.ndarray | None):
        match = "needs a command profile"
    fly = simulate_inside if loop == "jsbsim" else simulate
    with pytest.raises(ConfigurationError, match=match):
        fly(plant, args["controller"], args["command"], args["duration_s"])


def test_events_and_envelopes_with_non_finite_values_are_refused():
    from asv_jsbsim.errors import ConfigurationError

    for t, v in ((float("nan"), 1.0), (1.0, float("nan")), (-1.0, 1.0), (1.0, float("inf"))):
        with pytest.raises(ConfigurationError, match="event"):
            Event(t, "rho_scale", v)
    for kw in ({"max_abs_alpha_deg": float("nan")}, {"max_abs_q_deg_s": -1.0},
               {"mach_range": (2.0, 1.0)}, {"altitude_range_m": (0.0, float("inf"))}):
        with pytest.raises(ConfigurationError, match="envelope"):
            Envelope(**kw)


def test_a_failed_start_of_the_loop_inside_leaves_the_plant_usable(monkeypatch):
    """A reset that fails after the loop inside switched the plant to its generated aircraft
    copy: the plant goes back to the shipped aircraft, and the Python loop flies it."""
    from asv_jsbsim.errors import TrimError
    from asv_jsbsim.sim.inside import simulate_inside

    p = JSBSimPlant()
    real = JSBSimPlant.reset

    def fail(self):
        raise TrimError("trim failed (test)")

    monkeypatch.setattr(JSBSimPlant, "reset", fail)
    with pytest.raises(TrimError):
        simulate_inside(p, LADRCPPC(p.b0), Step(amplitude_deg=1.0, start_s=0.05), 0.1)
    monkeypatch.setattr(JSBSimPlant, "reset", real)
    assert p.root is None
    assert simulate(p, LADRCPPC(p.b0), Step(amplitude_deg=1.0), 0.1).status[0].ok
