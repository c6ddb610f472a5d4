"""Validation of the reduced pitch model, eqs. (1)–(4), against the JSBSim 6-DOF (issue 5).

The same scenario and controller run on both plants. JSBSim runs in several *configurations*
that switch the reduced model's assumptions (paper §2.1: constant speed and altitude, θ = 0 so
α = ϑ, no gravity, flat non-rotating Earth, ideal elevator; eq. (2) has no pitch damping) on
one at a time; the reduced model is evaluated about each configuration's own JSBSim trim
(:func:`~asv_jsbsim.reduced_model.about_trim`) with the configuration's elevator. Three parts:

* :func:`validate_scenario`: per configuration max/RMS |Δϑ|, max |Δα| (JSBSim α − α_trim
  against the reduced model's α − α_op = x1), max |Δδ| and the differences of the metrics
  (eqs. 52–54);
* :func:`numerics_study`: in ``paper_assumptions`` the remaining difference is numerical (the
  outside loop's one-frame latency and JSBSim's Euler integrators); it shrinks ∝ JSBSim's dt;
* :func:`linearisation_point` / :func:`linearisation_sweep`: JSBSim's A[q, α], B[q, δ] and
  short-period poles against ∂f/∂α = K(mα + 2mα²α_trim), b = K·mδ of eq. (4).

Ablation switches are applied *after* the trim (``JSBSimPlant(ablation_after_trim=...)``): the
trim is the full-physics one (with the configuration's planet), and every switch leaves that
trim an equilibrium (lift balanced gravity, thrust balanced drag, q = 0, servo at rest). Applied
before the trim, as ``JSBSimPlant(ablation=...)`` does, cancel-gravity + cancel-lift +
ideal-speed make the trim fail or land on an arbitrary α (no force depends on α any more).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .actuator import Actuator
from .fdm import Properties, TrimPoint, create_fdm, linearise, set_cruise_ic, trim
from .jsbsim_plant import IDEAL_ACTUATOR, JSBSimPlant
from .plant import Plant, Sample
from .reduced_model import DEG, FlightCondition, about_trim, pitch_gain
from .runner import build_controller, flight_condition, scenario_events
from .scenario import Scenario
from .sensor import SensedPlant
from .simulation import Observer, RunResult, simulate
from .vehicle import Vehicle, load_vehicle

__all__ = [
    "CONFIGURATIONS",
    "DEFAULT_CONTROLLER",
    "DEFAULT_SCENARIOS",
    "PAPER_ABLATION",
    "Configuration",
    "InputDelay",
    "PairRun",
    "ScenarioValidation",
    "compare_runs",
    "configuration",
    "linearisation_point",
    "linearisation_sweep",
    "numerics_study",
    "run_pair",
    "validate",
    "validate_scenario",
]

DEFAULT_SCENARIOS = ("case1_nominal", "doublet")
DEFAULT_CONTROLLER = "ladrc_ppc"
METRIC_KEYS = ("ct_s", "ct_1e-3_s", "av_deg", "sd_deg", "acc_deg2_s", "max_e_over_rho")

GRAVITY, LIFT, SPEED = ("asv/ablation/cancel-gravity", "asv/ablation/cancel-lift",
                        "asv/ablation/ideal-speed")
IDEAL_ACT, DAMPING = IDEAL_ACTUATOR, "asv/ablation/pitch-damping"

#: The reduced model's assumptions as JSBSim switches (semantics in aircraft/asv/asv.xml and
#: Systems/elevator.xml): gravity and every force normal to the path cancelled (straight path,
#: so α − α_trim = ϑ − ϑ_trim, eq. 1 with θ = 0), drag − thrust along the path cancelled
#: (constant V and q̄), ideal elevator (travel limit kept), no Cmq (eq. 2).
PAPER_ABLATION: dict[str, float] = {GRAVITY: 1.0, LIFT: 1.0, SPEED: 1.0, IDEAL_ACT: 1.0,
                                    DAMPING: 0.0}
#: The aircraft's own values: full physics.
NEUTRAL: dict[str, float] = {GRAVITY: 0.0, LIFT: 0.0, SPEED: 0.0, IDEAL_ACT: 0.0, DAMPING: 1.0}


@dataclass(frozen=True)
class Configuration:
    """One JSBSim set-up: planet, speed hold and the ablation switches set after the trim."""

    name: str
    label: str
    flat_earth: bool = True
    speed_hold: bool = False
    ablation: Mapping[str, float] = field(default_factory=lambda: dict(PAPER_ABLATION))

    @property
    def ideal_actuator(self) -> bool:
        return self.ablation.get(IDEAL_ACT, 0.0) > 0.5

    def to_dict(self) -> dict:
        return {"label": self.label, "flat_earth": self.flat_earth,
                "speed_hold": self.speed_hold, "ablation_after_trim": dict(self.ablation)}


def _paper(**on: float) -> dict[str, float]:
    keys = {"gravity": GRAVITY, "lift": LIFT, "speed": SPEED, "actuator": IDEAL_ACT,
            "damping": DAMPING}
    return {**PAPER_ABLATION, **{keys[k]: v for k, v in on.items()}}


#: (a) the paper's assumptions, (b)…(f) one physical effect added back each, (g) everything.
#: Gravity alone and lift alone are unbalanced at the trim (free fall / pull-up at ≈ g);
#: ``path_curvature`` adds both, the physically meaningful flight-path (Zα) effect.
CONFIGURATIONS: tuple[Configuration, ...] = (
    Configuration("paper_assumptions", "all assumptions of §2.1 (flat Earth, no gravity, "
                  "straight path, constant V, ideal fin, no Cmq)"),
    Configuration("round_earth", "+ round rotating WGS84 Earth", flat_earth=False),
    Configuration("gravity", "+ gravity alone (lift still cancelled: unbalanced fall)",
                  ablation=_paper(gravity=0.0)),
    Configuration("lift", "+ lift alone (gravity still cancelled: unbalanced climb)",
                  ablation=_paper(lift=0.0)),
    Configuration("path_curvature", "+ gravity and lift (balanced flight-path dynamics, Zα)",
                  ablation=_paper(gravity=0.0, lift=0.0)),
    Configuration("speed_variation", "+ drag/thrust along the path, PI speed hold",
                  speed_hold=True, ablation=_paper(speed=0.0)),
    Configuration("actuator", "+ fin servo (lag, rate limit) on both plants",
                  ablation=_paper(actuator=0.0)),
    Configuration("pitch_damping", "+ pitch damping Cmq", ablation=_paper(damping=1.0)),
    Configuration("full", "everything: the plain aircraft", flat_earth=False, speed_hold=True,
                  ablation=dict(NEUTRAL)),
)
_BY_NAME = {c.name: c for c in CONFIGURATIONS}


def configuration(name: str) -> Configuration:
    """A configuration of :data:`CONFIGURATIONS` by name (KeyError listing the known ones)."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"unknown configuration {name!r}; known: {', '.join(_BY_NAME)}") from None


# --------------------------------------------------------------------------------------------
# Plants


class InputDelay:
    """A plant whose elevator command acts ``samples`` samples late (models the latency).

    Used to match the reduced model to the outside loop's one-frame latency on JSBSim
    (notes §5.3) when JSBSim's dt equals the sample period.
    """

    def __init__(self, plant: Plant, samples: int = 1) -> None:
        self.plant, self.samples = plant, int(samples)
        self.h, self.n_runs, self.b0 = plant.h, plant.n_runs, plant.b0
        self._queue: list = []

    def reset(self) -> Sample:
        self._queue = [0.0] * self.samples
        return self.plant.reset()

    def step(self, u: object) -> Sample:
        self._queue.append(u)
        return self.plant.step(self._queue.pop(0))

    def set_perturbation(self, name: str, value: object) -> None:
        self.plant.set_perturbation(name, value)

    def describe(self) -> dict:
        return self.plant.describe() | {"input_delay_samples": self.samples}

    def actuator_limits(self):
        return self.plant.actuator_limits()


def _actuator(sc: Scenario, vehicle: Vehicle, ideal: bool) -> Actuator:
    """The configuration's elevator for the reduced model (JSBSim's ideal path keeps travel)."""
    limit = sc.plant.elevator_limit_deg or vehicle.elevator_limit_deg
    if ideal:
        return Actuator(None, None, limit)
    return Actuator(vehicle.actuator_bandwidth_rad_s,
                    sc.plant.elevator_rate_limit_deg_s or vehicle.elevator_rate_limit_deg_s,
                    limit)


def _sensed(sc: Scenario, plant: Plant) -> Plant:
    s = sc.sensor
    if s.noise_std_deg or s.bias_deg or s.quantum_deg or s.delay_samples:
        return SensedPlant(plant, noise_std_deg=s.noise_std_deg, bias_deg=s.bias_deg,
                           quantum_deg=s.quantum_deg, delay_samples=s.delay_samples, seed=s.seed)
    return plant


def jsbsim_plant(sc: Scenario, conf: Configuration, *,
                 jsbsim_dt: float | None = None) -> JSBSimPlant:
    """JSBSim in configuration ``conf`` at the scenario's condition, perturbations and limits."""
    return JSBSimPlant(
        sc.plant.aircraft, flight_condition(sc), h=sc.sample_period_s,
        dt=jsbsim_dt or sc.plant.jsbsim_dt_s or sc.sample_period_s, speed_hold=conf.speed_hold,
        flat_earth=conf.flat_earth, perturbations=dict(sc.perturbations),
        elevator_limit_deg=sc.plant.elevator_limit_deg,
        elevator_rate_limit_deg_s=sc.plant.elevator_rate_limit_deg_s,
        ablation_after_trim=conf.ablation)


def reduced_plant(sc: Scenario, conf: Configuration, alpha_trim_deg: float, *,
                  input_delay: int = 0) -> Plant:
    """Eqs. (1)–(4) about JSBSim's trimmed α with the configuration's elevator."""
    vehicle = load_vehicle(sc.plant.aircraft)
    plant: Plant = about_trim(vehicle, alpha_trim_deg, condition=flight_condition(sc),
                              h=sc.sample_period_s, substeps=sc.plant.substeps,
                              actuator=_actuator(sc, vehicle, conf.ideal_actuator),
                              perturbations=dict(sc.perturbations))
    return InputDelay(plant, input_delay) if input_delay else plant


# --------------------------------------------------------------------------------------------
# Closed-loop comparison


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
        "samples_compared": n, "status_jsbsim": j.status[0], "status_reduced": r.status[0],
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
    cfg = sc.controllers[controller]
    h, events = sc.sample_period_s, scenario_events(sc)

    def run(plant: Plant, label: str) -> RunResult:
        ctrl = build_controller(controller, cfg, plant, h)
        res = simulate(_sensed(sc, plant), ctrl, sc.command, sc.duration_s, events=events,
                       observers=observers(label) if observers else ())
        res.params["scenario"] = sc.name
        return res

    pj = jsbsim_plant(sc, conf, jsbsim_dt=jsbsim_dt)
    tp = pj.trim_point
    rj = run(pj, "jsbsim")
    pr = reduced_plant(sc, conf, tp.alpha_deg, input_delay=input_delay)
    key = (sc.model_dump_json(), controller, tp.alpha_deg, conf.ideal_actuator, input_delay)
    if cache is not None and key in cache:
        rr = cache[key]
        for o in observers("reduced") if observers else ():
            o.on_chunk(rr, 0, rr.n_done)
    else:
        rr = run(pr, "reduced")
        if cache is not None:
            cache[key] = rr
    inner = pr.plant if isinstance(pr, InputDelay) else pr
    return PairRun(conf, rj, rr, tp, inner.delta_op, inner.alpha_op, pj.dt, input_delay)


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
        raise KeyError(f"scenario {sc.name!r} has no controller {controller!r}; "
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
    numerical: the command acts one JSBSim frame late (notes §5.3) and JSBSim integrates q and
    the attitude with rectangular Euler, both O(dt); the reduced model's RK4 is exact to
    ~1e-9 deg at h = 1 ms. A one-sample input delay is only meaningful when dt = h.
    """
    conf = _BY_NAME["paper_assumptions"]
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


# --------------------------------------------------------------------------------------------
# Linearisation


def _poles(a: np.ndarray) -> list[list[float]]:
    ev = sorted(np.linalg.eigvals(a), key=lambda z: (-z.imag, z.real))
    return [[float(z.real), float(z.imag)] for z in ev]


def _omega_zeta(a: np.ndarray) -> tuple[float, float]:
    """Natural frequency and damping of the 2×2 block's characteristic polynomial."""
    tr, det = float(np.trace(a)), float(np.linalg.det(a))
    wn = math.sqrt(det) if det > 0 else float("nan")
    return wn, -tr / (2.0 * wn) if det > 0 else float("nan")


def linearisation_point(speed_mps: float, altitude_m: float, *, aircraft: str = "asv",
                        vehicle: Vehicle | None = None) -> dict:
    """JSBSim's linear model at a level trim against the reduced model's (eq. 4).

    ``fdm.linearise`` gives A in rad, rad/s (states Alpha, Q, ...) and B per normalised
    elevator command (``DeCmd``, 1 = ``fcs/elevator-norm-to-deg`` = 20°). The reduced model:
    ẍ1 = ∂f/∂α·x1 + b·δ with ∂f/∂α = K(mα + 2mα²α_trim), b = K·mδ, K = q̄SL/Jz·180/π (deg/s² per
    deg = rad/s² per rad), poles s² − ∂f/∂α = 0. K uses JSBSim's trimmed q̄ (the ISA q̄ of
    :class:`FlightCondition` is reported beside it). Short-period poles of JSBSim from the
    (α, q) block [[Zα, 1 + Zq], [Mα, Mq]]; the ``paper_assumptions`` switches, set after the
    trim, remove Zα, Zq and Mq, and JSBSim's poles must then equal the reduced model's.
    """
    v = vehicle or load_vehicle(aircraft)
    out: dict = {"speed_mps": speed_mps, "altitude_m": altitude_m}
    for label, switches, flat in (("full", NEUTRAL, False),
                                  ("paper_assumptions", PAPER_ABLATION, True)):
        fdm = create_fdm(1e-3, flat_earth=flat)
        set_cruise_ic(fdm, altitude_m, speed_mps)
        tp = trim(fdm)
        props = Properties(fdm, [*switches, "fcs/elevator-norm-to-deg"])
        for name, value in switches.items():
            props[name] = value
        a, b, xs, us = linearise(fdm)
        ia, iq, iv = xs.index("Alpha"), xs.index("Q"), xs.index("Vt")
        de = us.index("DeCmd")
        norm_to_deg = props["fcs/elevator-norm-to-deg"]
        isa = FlightCondition(altitude_m, speed_mps)
        k = pitch_gain(v, isa) * tp.qbar_pa / isa.qbar  # K at JSBSim's trimmed q̄
        dfda = k * (v.m_alpha + 2.0 * v.m_alpha2 * tp.alpha_deg)
        b_red = k * v.m_delta
        b_jsb = b[iq, de] * DEG / norm_to_deg  # rad/s² per norm → deg/s² per deg
        block = a[np.ix_([ia, iq], [ia, iq])]
        wn, zeta = _omega_zeta(block)
        w_red = math.sqrt(-dfda) if dfda < 0 else float("nan")
        s_j = complex(*_poles(block)[0])
        # the terms eq. (1)-(4) leave out, from the aircraft data: Zα = −(∂L/∂α + T cos α)/(mV)
        # (T cos α = D in level trim; thrust turns with the body), Mq = q̄SL/Jz·Cmq·L/(2V)
        qs, vel = tp.qbar_pa * v.S_m2, tp.speed_mps
        drag = qs * (v.cd0 + v.cd_alpha2 * tp.alpha_deg**2)
        z_a = 0.0 if switches[LIFT] else -(qs * v.cl_alpha * DEG + drag) / (v.mass_kg * vel)
        m_q = (k / DEG * v.cmq * v.L_m / (2.0 * vel)) * switches[DAMPING]
        analytic = np.array([[z_a, 1.0], [dfda, m_q]])
        entry = {
            "mach": tp.mach, "trim_alpha_deg": tp.alpha_deg, "trim_elevator_deg": tp.elevator_deg,
            "qbar_pa": tp.qbar_pa,
            "qbar_isa_rel_diff": isa.qbar / tp.qbar_pa - 1.0,
            "K_per_s2": k, "A_q_alpha_per_s2": float(a[iq, ia]),
            "dfdalpha_reduced_per_s2": dfda, "A_q_alpha_rel_err": float(a[iq, ia] / dfda - 1.0),
            "B_q_delta_deg_s2_per_deg": float(b_jsb), "b_reduced_deg_s2_per_deg": b_red,
            "B_rel_err": float(b_jsb / b_red - 1.0),
            "Z_alpha_per_s": float(a[ia, ia]), "Z_q": float(a[ia, iq] - 1.0),
            "M_q_per_s": float(a[iq, iq]), "M_V_rad_s2_per_mps": float(a[iq, iv] / 0.3048),
            "Z_alpha_analytic_per_s": z_a, "M_q_analytic_per_s": m_q,
            "poles_analytic": _poles(analytic),
            "poles_analytic_rel_err": abs(s_j - complex(*_poles(analytic)[0])) / abs(s_j),
            "poles_jsbsim": _poles(block), "poles_reduced": [[0.0, w_red], [0.0, -w_red]],
            "omega_n_jsbsim_rad_s": wn, "zeta_jsbsim": zeta, "omega_reduced_rad_s": w_red,
            "omega_n_rel_diff": wn / w_red - 1.0,
            "pole_rel_err": abs(s_j - complex(0.0, w_red)) / w_red,
            "path_time_constant_s": -1.0 / a[ia, ia] if a[ia, ia] < 0 else None,
        }
        out[label] = entry
    return out


#: Grid around the paper's point (§4.2: V = 1000 m/s, H = 12 km).
SWEEP_SPEEDS = (800.0, 1000.0, 1200.0)
SWEEP_ALTITUDES = (10_000.0, 12_000.0, 14_000.0)
#: Wider altitude line (V = 1000 m/s) to see where the neglected damping grows.
WIDE_ALTITUDES = (2_000.0, 6_000.0, 17_000.0, 20_000.0)


def linearisation_sweep(speeds: Sequence[float] = SWEEP_SPEEDS,
                        altitudes: Sequence[float] = SWEEP_ALTITUDES, *,
                        aircraft: str = "asv") -> list[dict]:
    """:func:`linearisation_point` over the grid speeds × altitudes."""
    v = load_vehicle(aircraft)
    return [linearisation_point(s, h, aircraft=aircraft, vehicle=v)
            for h in altitudes for s in speeds]


def closed_loop_at(sc: Scenario, controller: str, speed_mps: float, altitude_m: float,
                   conf: str = "full") -> dict:
    """Max |Δϑ| and |Δα| of ``sc`` in configuration ``conf`` at another flight condition."""
    plant = sc.plant.model_copy(update={"speed_mps": speed_mps, "altitude_m": altitude_m})
    p = run_pair(sc.model_copy(update={"plant": plant}), _BY_NAME[conf], controller)
    c = p.comparison()
    return {k: c[k] for k in ("max_abs_dtheta_deg", "rms_dtheta_deg", "max_abs_dalpha_deg",
                              "status_jsbsim")}


# --------------------------------------------------------------------------------------------
# Output: figures and Markdown


def plot_scenario(v: ScenarioValidation, path: Path) -> Path:
    """Overlay of both plants in ``paper_assumptions`` and ``full``, and |Δϑ| of every config."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .files import atomic_path

    fig, axes = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    for name, colour in (("paper_assumptions", "tab:blue"), ("full", "tab:red")):
        p = v.runs.get(name)
        if p is None:
            continue
        for res, ls, plant, a0 in ((p.jsbsim, "-", "JSBSim", p.trim.alpha_deg),
                                   (p.reduced, "--", "reduced", p.alpha_op_reduced)):
            t = res.t[: res.n_done]
            lab = f"{plant} {name}"
            axes[0].plot(t, res.channel("theta"), ls, color=colour, lw=1.1, label=lab)
            axes[1].plot(t, res.channel("alpha") - a0, ls, color=colour, lw=1.1, label=lab)
            axes[2].plot(t, res.channel("u_cmd"), ls, color=colour, lw=1.1, label=lab)
    first = next(iter(v.runs.values())).jsbsim
    axes[0].plot(first.t[: first.n_done], first.channel("command"), "k:", lw=0.8,
                 label="command")
    for i, (name, p) in enumerate(v.runs.items()):
        n = min(p.jsbsim.n_done, p.reduced.n_done)
        d = np.abs(p.jsbsim.channel("theta")[:n] - p.reduced.channel("theta")[:n])
        axes[3].semilogy(p.jsbsim.t[:n], np.maximum(d, 1e-12), color=f"C{i}", lw=0.9,
                         label=name)
    labels = ("ϑ − ϑ_trim [deg]", "α − α_trim [deg]", "u = δ − δ_trim (command) [deg]",
              "|Δϑ| JSBSim − reduced [deg]")
    for ax, lab in zip(axes, labels, strict=True):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[3].set_ylim(1e-7, None)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{v.scenario.name}, {v.controller}: JSBSim (solid) vs reduced model (dashed)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def plot_poles(points: Sequence[dict], path: Path) -> Path:
    """Short-period poles of JSBSim (full physics) and of the reduced model over the sweep."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .files import atomic_path

    fig, ax = plt.subplots(figsize=(7, 5))
    for i, pt in enumerate(points):
        f = pt["full"]
        c = plt.cm.tab20(i % 20)
        lab = f"{pt['speed_mps']:.0f} m/s, {pt['altitude_m'] / 1000:.0f} km"
        pj, pr = np.array(f["poles_jsbsim"]), np.array(f["poles_reduced"])
        ax.plot(pj[:, 0], pj[:, 1], "o", color=c, label=lab)
        ax.plot(pr[:, 0], pr[:, 1], "x", color=c)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [rad/s]")
    ax.set_title("short-period poles: JSBSim full (o) vs reduced model s² = ∂f/∂α (x)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def _g(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "—"
    return f"{x:.{digits}g}"


def ablation_table(scenarios: Mapping[str, dict]) -> str:
    """Markdown: one row per configuration, max |Δϑ| (RMS) and max |Δα| per scenario."""
    names = list(scenarios)
    confs: list[str] = []
    for s in scenarios.values():
        confs += [c for c in s["configurations"] if c not in confs]
    head = ["configuration"]
    for n in names:
        head += [f"{n}: max\\|Δϑ\\| (RMS) [deg]", f"{n}: max\\|Δα\\| [deg]",
                 f"{n}: max\\|Δδ\\| (RMS) [deg]"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in confs:
        cells = [f"`{c}`"]
        for n in names:
            d = scenarios[n]["configurations"].get(c)
            if d is None:
                cells += ["—"] * 3
                continue
            cells += [f"{d['max_abs_dtheta_deg']:.3g} ({d['rms_dtheta_deg']:.2g})",
                      f"{d['max_abs_dalpha_deg']:.3g}",
                      f"{d['max_abs_delevator_deg']:.3g} ({d.get('rms_delevator_deg', 0):.2g})"]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def path_table(scenarios: Mapping[str, dict]) -> str:
    """Markdown: JSBSim's excursions in what eq. (1) holds fixed (V, H) or zero (γ)."""
    rows = ["| scenario | configuration | max\\|ΔV\\| [m/s] | max\\|ΔH\\| [m] | "
            "max\\|Δγ\\| [deg] |", "|---|---|---|---|---|"]
    for n, s in scenarios.items():
        for c, d in s["configurations"].items():
            rows.append(f"| {n} | `{c}` | {_g(d.get('max_abs_dspeed_mps'))} | "
                        f"{_g(d.get('max_abs_daltitude_m'))} | "
                        f"{_g(d.get('max_abs_dgamma_deg'))} |")
    return "\n".join(rows)


def metrics_table(name: str, s: dict) -> str:
    """Markdown: the metrics (eqs. 52–54) on both plants per configuration."""
    rows = ["| configuration | CT J / R [s] | CT(1e-3°) J / R [s] | AV J / R [deg] | "
            "SD J / R [deg] | ACC J / R [deg²s] | JSBSim change vs (a) [deg] |",
            "|---|---|---|---|---|---|---|"]
    for c, d in s["configurations"].items():
        mj, mr = d["metrics_jsbsim"], d["metrics_reduced"]
        cells = [f"{_g(mj.get(k), 4)} / {_g(mr.get(k), 4)}" for k in METRIC_KEYS[:5]]
        rows.append(f"| `{c}` | " + " | ".join(cells)
                    + f" | {_g(d.get('jsbsim_change_vs_paper_assumptions_deg'))} |")
    return f"**{name}** (J = JSBSim, R = reduced model)\n\n" + "\n".join(rows)


def numerics_table(rows: Sequence[dict]) -> str:
    out = ["| JSBSim dt [s] | reduced input delay [samples] | max\\|Δϑ\\| [deg] | "
           "RMS Δϑ [deg] | max\\|Δα\\| [deg] | max\\|Δδ\\| [deg] |",
           "|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['jsbsim_dt_s']:g} | {r['reduced_input_delay_samples']} | "
                   f"{r['max_abs_dtheta_deg']:.3g} | {r['rms_dtheta_deg']:.2g} | "
                   f"{r['max_abs_dalpha_deg']:.3g} | {r['max_abs_delevator_deg']:.3g} |")
    return "\n".join(out)


def linearisation_table(points: Sequence[dict]) -> str:
    out = ["| V [m/s] | H [km] | Mach | α_trim [deg] | A[q,α] [1/s²] | rel. err | "
           "B[q,δ] [1/s²] | rel. err | Zα [1/s] | Mq [1/s] | JSBSim poles | reduced ±jω | "
           "ζ JSBSim | ωn rel. diff | pole rel. err | (a) pole rel. err | closed-loop "
           "max\\|Δϑ\\| full [deg] |", "|" + "---|" * 17]
    for p in points:
        f, a = p["full"], p["paper_assumptions"]
        re_, im = f["poles_jsbsim"][0]
        cl = p.get("closed_loop_full", {}).get("max_abs_dtheta_deg")
        out.append(
            f"| {p['speed_mps']:.0f} | {p['altitude_m'] / 1000:g} | {f['mach']:.2f} | "
            f"{f['trim_alpha_deg']:.3f} | {f['A_q_alpha_per_s2']:.4f} | "
            f"{f['A_q_alpha_rel_err']:.1e} | {f['B_q_delta_deg_s2_per_deg']:.4f} | "
            f"{f['B_rel_err']:.1e} | {f['Z_alpha_per_s']:.3f} | {f['M_q_per_s']:.3f} | "
            f"{re_:.3f} ± {abs(im):.3f}j | ±{f['omega_reduced_rad_s']:.3f}j | "
            f"{f['zeta_jsbsim']:.3f} | {f['omega_n_rel_diff']:+.3f} | {f['pole_rel_err']:.3f} | "
            f"{a['pole_rel_err']:.1e} | {_g(cl)} |")
    return "\n".join(out)


#: A linear model is called a good description here if its short-period pole is within this
#: relative distance of JSBSim's (|s_J − s_R|/|s_R|).
POLE_TOLERANCE = 0.10


#: The effects that can be added back one at a time from a balanced trim.
SINGLE_EFFECTS = ("round_earth", "path_curvature", "speed_variation", "actuator",
                  "pitch_damping")


def _pct(a: float | None, b: float | None) -> str:
    return "—" if a is None or b in (None, 0) else f"{a / b - 1:+.1%}"


def _scenario_prose(name: str, s: dict) -> list[str]:
    c = s["configurations"]
    a, full = c.get("paper_assumptions"), c.get("full")
    if a is None or full is None:
        return []
    md = []
    num = {(r["jsbsim_dt_s"], r["reduced_input_delay_samples"]): r["max_abs_dtheta_deg"]
           for r in s.get("numerics", [])}
    h = s["h_s"]
    dt_text = ""
    if (h, 1) in num and (1e-4, 0) in num:
        dt_text = (f" It is numerical: delaying the reduced model's command by the outside "
                   f"loop's one frame leaves {num[h, 1]:.2g}° (the rest is JSBSim's Euler "
                   f"integration of q and attitude), and JSBSim at dt = 0.1 ms / 0.01 ms gives "
                   f"{num[1e-4, 0]:.2g}° / {num.get((1e-5, 0), float('nan')):.2g}°: first order "
                   f"in dt.")
    md.append(
        f"**{name}.** With every assumption of §2.1 enforced (`paper_assumptions`) the two "
        f"plants differ by at most {a['max_abs_dtheta_deg']:.2g}° in ϑ (RMS "
        f"{a['rms_dtheta_deg']:.1g}°) and as much in α, whose deviation equals ϑ's on the "
        f"straight path.{dt_text} With the full physics max |Δϑ| = "
        f"{full['max_abs_dtheta_deg']:.3g}° (RMS {full['rms_dtheta_deg']:.2g}°, at t = "
        f"{full['t_max_abs_dtheta_s']:.2f} s) for a peak |ϑ| of "
        f"{full['max_abs_theta_deg']:.2g}°, but max |Δα| = {full['max_abs_dalpha_deg']:.3g}°.")
    singles = sorted((k for k in SINGLE_EFFECTS if k in c),
                     key=lambda k: -c[k]["max_abs_dtheta_deg"])
    if singles:
        md.append(
            "Each effect alone on top of (a), max |Δϑ| / max |Δα| [deg]: " + "; ".join(
                f"`{k}` {c[k]['max_abs_dtheta_deg']:.3g} / {c[k]['max_abs_dalpha_deg']:.3g}"
                for k in singles) + f" (full: {full['max_abs_dtheta_deg']:.3g} / "
            f"{full['max_abs_dalpha_deg']:.3g}). The effects are not additive: the "
            f"controller reacts to each.")
    pc = c.get("path_curvature")
    if pc is not None:
        alone = ""
        if "gravity" in c and "lift" in c:
            alone = (f" Gravity alone ({c['gravity']['max_abs_dalpha_deg']:.3g}° in α) and "
                     f"lift alone ({c['lift']['max_abs_dalpha_deg']:.3g}°) are unbalanced at "
                     f"the trim (the path turns at ≈ g/V ≈ 0.56°/s) and only meaningful "
                     f"together.")
        md.append(
            f"The flight path is what breaks α = ϑ − θ with θ = 0 (eq. 1): in `path_curvature` "
            f"the lift turns the path after each pitch change, so α leaves the reduced model's "
            f"x1 by {pc['max_abs_dalpha_deg']:.3g}° while ϑ agrees to "
            f"{pc['max_abs_dtheta_deg']:.3g}°: the LESO takes the changed Mz(α) into z3 as "
            f"part of the total disturbance f (eq. 4).{alone}")
    mj, mr = full["metrics_jsbsim"], full["metrics_reduced"]
    text = (f"Metrics (full, JSBSim relative to the reduced model): AV "
            f"{_pct(mj['av_deg'], mr['av_deg'])}, SD {_pct(mj['sd_deg'], mr['sd_deg'])}, ACC "
            f"{_pct(mj['acc_deg2_s'], mr['acc_deg2_s'])}.")
    if pc is not None:
        pj, pr = pc["metrics_jsbsim"]["acc_deg2_s"], pc["metrics_reduced"]["acc_deg2_s"]
        if pr and abs(pj / pr - 1.0) > 0.1:
            text += (f" ACC = ∫u² is the most model-sensitive index ({_pct(pj, pr)} in "
                     f"`path_curvature` alone): on JSBSim α relaxes as the path turns, so the "
                     f"steady elevator that holds ϑ shrinks, whereas the reduced model keeps "
                     f"δ − δ_trim = −(mα·x1 + mα²·(2α_trim·x1 + x1²))/mδ (eq. 2).")
    ct_j, ct_r = mj.get("ct_s"), mr.get("ct_s")
    if ct_j is None and ct_r is not None:
        text += (f" CT (|e1| ≤ 1e-6°) is not reached on JSBSim ({ct_r:.3g} s on the reduced "
                 f"model): the slow drift left by the path or the Earth exceeds that tolerance"
                 f"; CT at 1e-3°: {_g(mj.get('ct_1e-3_s'))} / {_g(mr.get('ct_1e-3_s'))} s.")
    md.append(text)
    return md


def summary_prose(report: dict) -> list[str]:
    """Paragraphs explaining the ablation and the linearisation, numbers from ``report``."""
    md: list[str] = []
    for name, s in report["scenarios"].items():
        md += _scenario_prose(name, s)
    return md + _linearisation_prose(report)


def _linearisation_prose(report: dict) -> list[str]:
    md: list[str] = []
    lin = report.get("linearisation", {})
    paper = lin.get("paper_point")
    if paper:
        f, a = paper["full"], paper["paper_assumptions"]
        md.append(
            f"**Linearisation at the paper's point** (V = {paper['speed_mps']:.0f} m/s, "
            f"H = {paper['altitude_m'] / 1000:g} km, α_trim = {f['trim_alpha_deg']:.4f}°): "
            f"A[q,α] = {f['A_q_alpha_per_s2']:.6f} s⁻² against K(mα + 2mα²α_trim) = "
            f"{f['dfdalpha_reduced_per_s2']:.6f} (relative {f['A_q_alpha_rel_err']:.1e}); "
            f"B[q,δ] = {f['B_q_delta_deg_s2_per_deg']:.6f} against b = K·mδ = "
            f"{f['b_reduced_deg_s2_per_deg']:.6f} (relative {f['B_rel_err']:.1e}). The "
            f"stiffness and control terms are the same eq. (2). The reduced model's poles "
            f"±{f['omega_reduced_rad_s']:.3f}j are undamped; JSBSim's are "
            f"{f['poles_jsbsim'][0][0]:.3f} ± {abs(f['poles_jsbsim'][0][1]):.3f}j (ζ = "
            f"{f['zeta_jsbsim']:.3f}, ωn {f['omega_n_rel_diff']:+.1%}) because of Zα = "
            f"{f['Z_alpha_per_s']:.3f} s⁻¹ (path) and Mq = {f['M_q_per_s']:.3f} s⁻¹ "
            f"(Cmq): pole error {f['pole_rel_err']:.1%}. Adding Zα = −(q̄S·CLα + D)/(mV) and "
            f"Mq = K·Cmq·L/(2V), computed from the aircraft data, to the reduced model "
            f"reproduces JSBSim's poles to {f['poles_analytic_rel_err']:.1e}; with the "
            f"`paper_assumptions` switches JSBSim's poles equal the reduced model's to "
            f"{a['pole_rel_err']:.1e}.")
    grid = lin.get("grid", []) + lin.get("wide", [])
    if grid:
        zetas = [p["full"]["zeta_jsbsim"] for p in grid]
        errs = [p["full"]["pole_rel_err"] for p in grid]
        a_err = max(abs(p["full"]["A_q_alpha_rel_err"]) for p in grid)
        b_err = max(abs(p["full"]["B_rel_err"]) for p in grid)
        good = [p for p in grid if p["full"]["pole_rel_err"] <= POLE_TOLERANCE]
        lo = min(grid, key=lambda p: p["altitude_m"])
        hi = max(grid, key=lambda p: p["altitude_m"])
        md.append(
            f"**Over the sweep** ({len(grid)} trims) A[q,α] and B[q,δ] match the reduced "
            f"model to {max(a_err, b_err):.1e} everywhere. What the reduced model misses is "
            f"the damping: ζ = {min(zetas):.3f}–{max(zetas):.3f}, pole error "
            f"{min(errs):.1%}–{max(errs):.1%}. Both Zα = −q̄S·CLα/(mV) and Mq = "
            f"K·Cmq·L/(2V) scale, relative to ω = √(−∂f/∂α) ∝ √q̄, like √ρ: the error grows "
            f"downwards (H = {lo['altitude_m'] / 1000:g} km: ζ = "
            f"{lo['full']['zeta_jsbsim']:.3f}) and shrinks upwards (H = "
            f"{hi['altitude_m'] / 1000:g} km: ζ = {hi['full']['zeta_jsbsim']:.3f}); V enters "
            f"only through α_trim in mα + 2mα²α_trim (slower: larger α_trim, stiffer, less ζ). "
            f"As an open-loop short-period description the reduced model is within "
            f"{POLE_TOLERANCE:.0%} of JSBSim's pole at {len(good)} of {len(grid)} points"
            + (" (" + ", ".join(f"{p['speed_mps']:.0f} m/s, {p['altitude_m'] / 1000:g} km"
                                for p in good) + ")" if good else "") + ".")
    cl = [p for p in lin.get("grid", []) if "closed_loop_full" in p]
    if cl:
        d = [p["closed_loop_full"]["max_abs_dtheta_deg"] for p in cl]
        da = [p["closed_loop_full"]["max_abs_dalpha_deg"] for p in cl]
        worst = cl[int(np.argmax(d))]
        md.append(
            f"**In closed loop** ({lin.get('closed_loop_scenario')}, `full`, over the "
            f"{len(cl)}-point grid) the LESO treats the missing terms as part of f: max |Δϑ| = "
            f"{min(d):.3g}–{max(d):.3g}° (largest at {worst['speed_mps']:.0f} m/s, "
            f"{worst['altitude_m'] / 1000:g} km), while max |Δα| = {min(da):.3g}–{max(da):.3g}°"
            f": as a predictor of ϑ under this controller the reduced model holds over the "
            f"whole grid; as a predictor of α (and of anything α drives, such as the normal "
            f"load) it fails: α leaves x1 on the path time constant 1/|Zα| ≈ "
            f"{paper['full']['path_time_constant_s'] if paper else float('nan'):.1f} s.")
    return [p for p in md if p]


def _dt_text(dt: float | None) -> str:
    return "the sample period" if dt is None else f"{dt:g} s"


def write_report(report: dict, out: Path) -> None:
    """``validation.md`` from the report dict (``validation.json`` is written by the caller)."""
    from .files import write_text

    md = ["# Validation: reduced pitch model (eqs. 1–4) against JSBSim", "",
          f"Controller `{report['controller']}`; JSBSim dt = "
          f"{_dt_text(report['settings']['jsbsim_dt_s'])}. Δ = JSBSim − reduced "
          "model; ϑ and δ relative to the trim, α as α − α_trim (JSBSim) against x1 (reduced). "
          "The reduced model runs about each configuration's JSBSim trim with the "
          "configuration's elevator (ideal, or the aircraft's servo).", "",
          "## Configurations", "", "| name | what | flat Earth | PI speed hold |",
          "|---|---|---|---|"]
    for name, c in report["configurations"].items():
        md.append(f"| `{name}` | {c['label']} | {c['flat_earth']} | {c['speed_hold']} |")
    md += ["", "## Discrepancy per configuration", "", ablation_table(report["scenarios"]), ""]
    for name, s in report["scenarios"].items():
        md += [p for q in _scenario_prose(name, s) for p in (q, "")]
    md += ["### JSBSim's path: what eq. (1) holds constant", "", path_table(report["scenarios"])]
    md += ["", "## Metrics (eqs. 52–54) on both plants", ""]
    for name, s in report["scenarios"].items():
        md += [metrics_table(name, s), "", f"![{name}](validation_{name}.png)", ""]
    md += ["## Numerics of `paper_assumptions`", "",
           "Latency matching = the reduced model's command delayed by one sample (the outside "
           "loop's one-frame latency, notes §5.3).", ""]
    for name, s in report["scenarios"].items():
        if s.get("numerics"):
            md += [f"**{name}**", "", numerics_table(s["numerics"]), ""]
    lin = report.get("linearisation")
    if lin:
        md += ["## Linearisation", "", linearisation_table(lin["grid"] + lin.get("wide", [])),
               "", "![poles](validation_poles.png)", ""]
        md += [p for q in _linearisation_prose(report) for p in (q, "")]
    write_text(out / "validation.md", "\n".join(md) + "\n")


def validate(scenarios: Sequence[Scenario], controller: str, out: Path, *,
             configurations: Sequence[Configuration] = CONFIGURATIONS,
             jsbsim_dt: float | None = None, numerics: bool = True, sweep: bool = True,
             figures: bool = True,
             observers: Callable[[str], Sequence[Observer]] | None = None,
             progress: Callable[[str], None] | None = None) -> dict:
    """Everything of issue 5; writes validation.json, validation.md and PNGs into ``out``."""
    from .files import write_json

    say = progress or (lambda msg: None)
    report: dict = {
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
            plot_scenario(v, out / f"validation_{sc.name}.png")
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
