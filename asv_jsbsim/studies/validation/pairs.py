"""Validation of the reduced pitch model, eqs. (1)–(4), against the JSBSim 6-DOF.

The same scenario and controller run on both plants. JSBSim runs in several configurations
(:mod:`.configurations`) that switch the reduced model's assumptions on one at a time; the
reduced model is evaluated about each configuration's own JSBSim trim with the configuration's
elevator. Both runs are built by :func:`asv_jsbsim.scenario.build.fly` from the scenario (its
sensor, events and envelope included), the configuration stated as
:class:`~asv_jsbsim.scenario.build.PlantOptions`. Three parts:

* :func:`validate_scenario`: per configuration max/RMS |Δϑ|, max |Δα| (JSBSim α − α_trim
  against the reduced model's α − α_op = x1), max |Δδ| and the differences of the metrics
  (eqs. 52–54);
* :func:`numerics_study`: in ``paper_assumptions`` the remaining difference is numerical (the
  outside loop's one-frame latency and JSBSim's Euler integrators); it shrinks ∝ JSBSim's dt;
* :mod:`.linearisation`: JSBSim's A[q, α], B[q, δ] and short-period poles against
  ∂f/∂α = K(mα + 2mα²α_trim), b = K·mδ of eq. (4).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import ConfigurationError
from ...files import write_json
from ...output.figures import plot_poles, plot_validation
from ...plants.actuator import Actuator
from ...plants.jsbsim.fdm import TrimPoint
from ...plants.vehicle import load_vehicle
from ...provenance import provenance
from ...scenario.build import PlantOptions, build_flight, controller_names
from ...scenario.load import scenario_sha256
from ...scenario.schema import Scenario
from ...sim.loop import Observer, RunResult
from .configurations import CONFIGURATIONS, Configuration, configuration
from .linearisation import WIDE_ALTITUDES, linearisation_sweep
from .report import POLE_TOLERANCE, summary_prose, write_report

__all__ = ["DEFAULT_CONTROLLER", "DEFAULT_SCENARIOS", "NUMERICS_CASES", "PairRun",
           "ScenarioValidation", "closed_loop_at", "compare_runs", "numerics_study", "run_pair",
           "validate", "validate_scenario"]

DEFAULT_SCENARIOS = ("case1_nominal", "doublet")
DEFAULT_CONTROLLER = "ladrc_ppc"
METRIC_KEYS = ("ct_s", "ct_1e-3_s", "av_deg", "sd_deg", "acc_deg2_s", "max_e_over_rho")


def _actuator(sc: Scenario, ideal: bool) -> Actuator:
    """The configuration's elevator for the reduced model (JSBSim's ideal path keeps travel)."""
    vehicle = load_vehicle(sc.plant.aircraft)
    limit = sc.plant.elevator_limit_deg or vehicle.elevator_limit_deg
    if ideal:
        return Actuator(None, None, limit)
    return Actuator(vehicle.actuator_bandwidth_rad_s,
                    sc.plant.elevator_rate_limit_deg_s or vehicle.elevator_rate_limit_deg_s,
                    limit)


def _max(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else 0.0


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def _metric_diff(a: dict, b: dict) -> dict:
    out = {}
    for k in METRIC_KEYS:
        if k in a or k in b:
            va, vb = a.get(k), b.get(k)
            out[k] = None if va is None or vb is None else float(va) - float(vb)
    return out


def compare_runs(j: RunResult, r: RunResult, alpha_trim_j: float, alpha_op_r: float) -> dict:
    """Differences JSBSim − reduced over the samples both runs completed (deg)."""
    n = min(j.n_done, r.n_done)
    d_theta = j.channel("theta")[:n] - r.channel("theta")[:n]
    d_alpha = (j.channel("alpha")[:n] - alpha_trim_j) - (r.channel("alpha")[:n] - alpha_op_r)
    d_cmd = j.channel("u_cmd")[:n] - r.channel("u_cmd")[:n]
    d_app = j.channel("u_applied")[:n] - r.channel("u_applied")[:n]
    mj, mr = j.metrics.to_dict(), r.metrics.to_dict()
    k = int(np.argmax(np.abs(d_theta))) if n else 0
    path = {}  # what the reduced model holds constant (speed, altitude) or zero (γ), eq. (1)
    for key, ch in (("max_abs_dspeed_mps", "speed_mps"), ("max_abs_daltitude_m", "altitude_m"),
                    ("max_abs_dgamma_deg", "gamma_deg")):
        if ch in j.channels and n:
            x = j.channel(ch)[:n]
            path[key] = _max(x - x[0])
    return path | {
        "max_abs_dtheta_deg": _max(d_theta), "rms_dtheta_deg": _rms(d_theta),
        "t_max_abs_dtheta_s": float(k * j.h),
        "max_abs_dalpha_deg": _max(d_alpha), "max_abs_delevator_deg": _max(d_cmd),
        "rms_delevator_deg": _rms(d_cmd),
        "max_abs_delevator_applied_deg": _max(d_app),
        "max_abs_theta_deg": _max(j.channel("theta")[:n]),
        "max_abs_alpha_dev_jsbsim_deg": _max(j.channel("alpha")[:n] - alpha_trim_j),
        "metrics_jsbsim": mj, "metrics_reduced": mr,
        "metrics_difference": _metric_diff(mj, mr),
        "samples_compared": n, "status_jsbsim": str(j.status[0]),
        "status_reduced": str(r.status[0]),
    }


@dataclass
class PairRun:
    """One configuration: the JSBSim run, the reduced-model run and their trim."""

    configuration: Configuration
    jsbsim: RunResult
    reduced: RunResult
    trim: TrimPoint
    delta_op_reduced: float
    alpha_op_reduced: float
    jsbsim_dt: float
    input_delay: int = 0

    def comparison(self) -> dict:
        c = compare_runs(self.jsbsim, self.reduced, self.trim.alpha_deg, self.alpha_op_reduced)
        return c | {
            "trim_alpha_deg": self.trim.alpha_deg, "trim_elevator_deg": self.trim.elevator_deg,
            "reduced_delta_op_minus_jsbsim_trim_deg": self.delta_op_reduced
            - self.trim.elevator_deg,
            "jsbsim_dt_s": self.jsbsim_dt, "reduced_input_delay_samples": self.input_delay,
            "configuration": self.configuration.to_dict(),
        }


def run_pair(sc: Scenario, conf: Configuration, controller: str, *,
             jsbsim_dt: float | None = None, input_delay: int = 0,
             observers: Callable[[str], Sequence[Observer]] | None = None,
             cache: dict | None = None) -> PairRun:
    """Run ``controller`` of ``sc`` on JSBSim in ``conf`` and on the reduced model about its trim.

    ``input_delay`` delays the reduced model's command by whole samples (latency matching);
    ``observers(plant_label)`` may return telemetry observers for each run. ``cache`` (a dict
    kept by the caller) reuses reduced-model runs: they depend only on the scenario, the
    trimmed α, the elevator and the delay, which most flat-Earth configurations share.
    """
    controller_names(sc, [controller])

    def obs(label: str) -> Sequence[Observer]:
        return observers(label) if observers else ()

    fj = build_flight(sc, controller, conf.jsbsim_options(jsbsim_dt))
    pj = _unwrapped(fj.plant)
    tp = pj.trim_point
    rj = fj.run(observers=obs("jsbsim"))
    fr = build_flight(sc, controller, PlantOptions(
        kind="reduced", alpha_op_deg=tp.alpha_deg, input_delay_samples=input_delay,
        actuator=_actuator(sc, conf.ideal_actuator)))
    key = (sc.model_dump_json(), controller, tp.alpha_deg, conf.ideal_actuator, input_delay)
    if cache is not None and key in cache:
        rr = cache[key]
        for o in obs("reduced"):
            o.on_chunk(rr, 0, rr.n_done)
    else:
        rr = fr.run(observers=obs("reduced"))
        if cache is not None:
            cache[key] = rr
    inner = _unwrapped(fr.plant)
    return PairRun(conf, rj, rr, tp, inner.delta_op, inner.alpha_op, pj.dt, input_delay)


def _unwrapped(plant):
    return getattr(plant, "unwrapped", plant)


@dataclass
class ScenarioValidation:
    """Every configuration of one scenario."""

    scenario: Scenario
    controller: str
    runs: dict[str, PairRun]
    numerics: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        confs = {name: p.comparison() for name, p in self.runs.items()}
        ref = self.runs.get("paper_assumptions")
        if ref is not None:  # how much each effect changes JSBSim's own response
            base = ref.jsbsim.channel("theta")
            for name, p in self.runs.items():
                th = p.jsbsim.channel("theta")
                n = min(len(th), len(base))
                confs[name]["jsbsim_change_vs_paper_assumptions_deg"] = _max(th[:n] - base[:n])
        return {"description": self.scenario.description, "controller": self.controller,
                "loop": self.scenario.plant.loop,
                "rotational_integrators": self.scenario.plant.rotational_integrators,
                "duration_s": self.scenario.duration_s, "h_s": self.scenario.sample_period_s,
                "configurations": confs, "numerics": self.numerics}


def validate_scenario(sc: Scenario, controller: str = DEFAULT_CONTROLLER,
                      configurations: Sequence[Configuration] = CONFIGURATIONS, *,
                      jsbsim_dt: float | None = None,
                      observers: Callable[[str], Sequence[Observer]] | None = None,
                      progress: Callable[[str], None] | None = None,
                      cache: dict | None = None) -> ScenarioValidation:
    """Run ``controller`` in every configuration (``observers(label)`` for telemetry)."""
    cache = {} if cache is None else cache
    if controller not in sc.controllers:
        raise ConfigurationError(f"scenario {sc.name!r} has no controller {controller!r}; "
                                 f"it has {', '.join(sc.controllers)}")
    runs = {}
    for conf in configurations:
        if progress:
            progress(f"{sc.name}: {conf.name}")
        obs = None
        if observers is not None:
            def obs(plant: str, _c: str = conf.name) -> Sequence[Observer]:
                return observers(f"{sc.name}/{_c}/{plant}")
        runs[conf.name] = run_pair(sc, conf, controller, jsbsim_dt=jsbsim_dt, observers=obs,
                                   cache=cache)
    return ScenarioValidation(sc, controller, runs)


#: (JSBSim dt [s] or None = the sample period, reduced-model input delay [samples]).
NUMERICS_CASES: tuple[tuple[float | None, int], ...] = ((None, 0), (None, 1), (1e-4, 0),
                                                         (1e-5, 0))


def numerics_study(sc: Scenario, controller: str = DEFAULT_CONTROLLER,
                   cases: Sequence[tuple[float | None, int]] = NUMERICS_CASES, *,
                   cache: dict | None = None) -> list[dict]:
    """``paper_assumptions`` at several JSBSim dt, with and without latency matching.

    With every assumption enforced the two plants solve the same ODE, so what is left is
    numerical: the command acts one JSBSim frame late (the outside loop sets it between two
    frames) and JSBSim integrates q and the attitude with rectangular Euler, both O(dt); the
    reduced model's RK4 is exact to ~1e-9 deg at h = 1 ms. A one-sample input delay is only
    meaningful when dt = h.
    """
    conf = configuration("paper_assumptions")
    rows = []
    for dt, delay in cases:
        if delay and dt not in (None, sc.sample_period_s):
            raise ValueError("latency matching needs JSBSim dt = sample period")
        p = run_pair(sc, conf, controller, jsbsim_dt=dt, input_delay=delay, cache=cache)
        c = p.comparison()
        rows.append({"jsbsim_dt_s": p.jsbsim_dt, "reduced_input_delay_samples": delay,
                     **{k: c[k] for k in ("max_abs_dtheta_deg", "rms_dtheta_deg",
                                          "max_abs_dalpha_deg", "max_abs_delevator_deg")}})
    return rows


def closed_loop_at(sc: Scenario, controller: str, speed_mps: float, altitude_m: float,
                   conf: str = "full") -> dict:
    """Max |Δϑ| and |Δα| of ``sc`` in configuration ``conf`` at another flight condition."""
    plant = sc.plant.model_copy(update={"speed_mps": speed_mps, "altitude_m": altitude_m})
    p = run_pair(sc.model_copy(update={"plant": plant}), configuration(conf), controller)
    c = p.comparison()
    return {k: c[k] for k in ("max_abs_dtheta_deg", "rms_dtheta_deg", "max_abs_dalpha_deg",
                              "status_jsbsim")}


def validate(scenarios: Sequence[Scenario], controller: str, out: Path, *,
             configurations: Sequence[Configuration] = CONFIGURATIONS,
             jsbsim_dt: float | None = None, numerics: bool = True, sweep: bool = True,
             figures: bool = True,
             observers: Callable[[str], Sequence[Observer]] | None = None,
             progress: Callable[[str], None] | None = None) -> dict:
    """Every part of the validation; writes validation.json, validation.md and PNGs into
    ``out``."""
    say = progress or (lambda msg: None)
    report: dict = {
        "provenance": provenance(scenario_sha256={sc.name: scenario_sha256(sc)
                                                  for sc in scenarios}),
        "controller": controller,
        "settings": {"jsbsim_dt_s": jsbsim_dt, "scenarios": [s.name for s in scenarios]},
        "configurations": {c.name: c.to_dict() for c in configurations},
        "scenarios": {},
    }
    cache: dict = {}
    for sc in scenarios:
        v = validate_scenario(sc, controller, configurations, jsbsim_dt=jsbsim_dt,
                              observers=observers, progress=say, cache=cache)
        if numerics:
            say(f"{sc.name}: numerics (JSBSim dt, latency)")
            v.numerics = numerics_study(sc, controller, cache=cache)
        report["scenarios"][sc.name] = v.to_dict()
        if figures:
            plot_validation(v.runs, out / f"validation_{sc.name}.png",
                            title=f"{sc.name}, {controller}: JSBSim (solid) vs reduced model "
                                  "(dashed)")
    if sweep:
        say("linearisation sweep")
        grid = linearisation_sweep(aircraft=scenarios[0].plant.aircraft)
        for p in grid:
            p["closed_loop_full"] = closed_loop_at(scenarios[0], controller, p["speed_mps"],
                                                   p["altitude_m"])
        wide = linearisation_sweep((1000.0,), WIDE_ALTITUDES, aircraft=scenarios[0].plant.aircraft)
        paper = next((p for p in grid if p["speed_mps"] == 1000.0
                      and p["altitude_m"] == 12_000.0), grid[0])
        report["linearisation"] = {"grid": grid, "wide": wide, "paper_point": paper,
                                   "closed_loop_scenario": scenarios[0].name,
                                   "pole_tolerance": POLE_TOLERANCE}
        if figures:
            plot_poles(grid + wide, out / "validation_poles.png")
    report["summary"] = summary_prose(report)
    write_json(out / "validation.json", report)
    write_report(report, out)
    return report

