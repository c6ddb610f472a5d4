"""From a scenario to a flight: the one place where a scenario's plant, sensor, controller,
command, events and envelope are put together. Every command and study builds its runs here;
what a study changes is stated as :class:`PlantOptions` (or a replaced command), so no study can
silently drop part of the scenario::

    from asv_jsbsim import PlantOptions, fly, load_scenario, run_scenario
    sc = load_scenario("scenarios/case1_nominal.toml")
    r = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim"))      # one RunResult
    res = run_scenario(sc, plant="reduced")                      # every controller
    print(res.table())
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ..control.controllers import LADRC, LADRCPPC, ActuatorLimits, Controller
from ..errors import ConfigurationError, UsageError
from ..plants.actuator import IDEAL, Actuator
from ..plants.base import Plant
from ..plants.delay import FineInputDelay, FractionalInputDelay, InputDelay
from ..plants.reduced import FlightCondition, ReducedPitchModel, trim_elevator
from ..plants.sensor import RunSeededSensor, SensedPlant
from ..plants.vehicle import Vehicle, load_vehicle
from ..resources import jsbsim_root
from ..sim.envelope import Envelope
from ..sim.loop import Event, Observer, RunResult, simulate
from .checks import flyable_problem, restarts_on_step
from .load import find_scenario, load_scenario
from .schema import ControllerConfig, Scenario

__all__ = ["LOOPS", "PLANTS", "Flight", "PlantOptions", "ScenarioResult", "build_controller",
           "build_flight", "build_plant", "controller_names", "flight_condition", "flight_loop",
           "fly", "make_controller", "run_scenario", "scenario_envelope", "scenario_events"]

PLANTS = ("reduced", "jsbsim")
#: Where the closed loop runs on the JSBSim plant (``[plant] loop``, ``PlantOptions.loop``).
LOOPS = ("python", "jsbsim")


@dataclass(frozen=True)
class PlantOptions:
    """Explicit changes to a scenario's ``[plant]`` for one flight (None = the scenario's).

    ``kind``: "reduced" or "jsbsim". ``n_runs``: runs flown together (reduced plant only).
    ``perturbations``: merged over the scenario's (values may be per-run arrays).
    JSBSim: ``jsbsim_dt_s``, ``flat_earth``, ``speed_hold``, ``ablation_after_trim`` (switches
    set after the trim, see :class:`~asv_jsbsim.plants.jsbsim.plant.JSBSimPlant`).
    Reduced model: ``alpha_op_deg`` evaluates it about that trimmed α (δ_op from eq. 2);
    ``actuator`` replaces the scenario's elevator; ``input_delay_samples`` delays the command.
    ``input_delay_s`` (float or one per run) delays the command: on the reduced model exactly
    (the input switches inside the sample); on JSBSim in whole steps of h/``delay_substeps``
    (JSBSim then runs at that step, its dt too unless given).
    ``sensor_seeds``: one seed per run for the sensor noise (Monte Carlo: run j's noise does
    not depend on its batch). ``loop``: "python" or "jsbsim" (JSBSim plant only: the loop runs
    inside JSBSim, :mod:`asv_jsbsim.sim.inside`). ``plant``: fly this plant instead of the
    scenario's (e.g. a stock JSBSim aircraft, :mod:`asv_jsbsim.plants.jsbsim.stock`); the
    scenario's sensor, controller, command, events and envelope still apply.
    """

    kind: str | None = None
    n_runs: int = 1
    perturbations: Mapping[str, Any] | None = None
    jsbsim_dt_s: float | None = None
    flat_earth: bool | None = None
    speed_hold: bool | None = None
    ablation_after_trim: Mapping[str, float] | None = None
    alpha_op_deg: float | None = None
    actuator: Actuator | None = None
    input_delay_samples: int = 0
    sensor_seeds: Sequence[int] | None = None
    loop: str | None = None
    plant: Plant | None = None
    input_delay_s: Any = 0.0
    delay_substeps: int = 1

    def __post_init__(self) -> None:
        for name, lo in (("n_runs", 1), ("input_delay_samples", 0), ("delay_substeps", 1)):
            v = getattr(self, name)
            if not (isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= lo):
                raise ConfigurationError(f"PlantOptions.{name} = {v!r}: expected an integer "
                                         f">= {lo}")
        delay = np.asarray(self.input_delay_s)
        if delay.dtype.kind not in "iuf" or not np.all(np.isfinite(delay)) or np.any(delay < 0):
            raise ConfigurationError(f"PlantOptions.input_delay_s = {self.input_delay_s!r}: "
                                     "expected finite delays >= 0 (s)")
        if self.jsbsim_dt_s is not None and not (isinstance(self.jsbsim_dt_s, int | float)
                                                 and math.isfinite(self.jsbsim_dt_s)
                                                 and self.jsbsim_dt_s > 0):
            raise ConfigurationError(f"PlantOptions.jsbsim_dt_s = {self.jsbsim_dt_s!r}: "
                                     "expected a finite step > 0 (s)")


def flight_condition(sc: Scenario, vehicle: Vehicle | None = None) -> FlightCondition:
    """The scenario's altitude and speed, defaulting to the aircraft's cruise reset file
    (``vehicle``: the scenario's aircraft, if already loaded)."""
    v = vehicle or load_vehicle(sc.plant.aircraft)
    return FlightCondition(sc.plant.altitude_m or v.cruise_altitude_m,
                           sc.plant.speed_mps or v.cruise_speed_mps)


@lru_cache(maxsize=16)
def _trim_alpha(aircraft: str, altitude_m: float, speed_mps: float, root: Path) -> float:
    from ..plants.jsbsim.fdm import create_fdm, set_cruise_ic, trim

    fdm = create_fdm(name=aircraft, root=root)
    set_cruise_ic(fdm, altitude_m, speed_mps, root=root, name=aircraft)
    return trim(fdm).alpha_deg


def jsbsim_trim_alpha(aircraft: str, altitude_m: float, speed_mps: float) -> float:
    """JSBSim's trimmed α (deg) at the flight condition (for the reduced model about trim)."""
    return _trim_alpha(aircraft, altitude_m, speed_mps, jsbsim_root())


def _reduced_actuator(sc: Scenario, vehicle) -> Actuator:
    cfg = sc.plant
    if cfg.actuator == "ideal":
        return IDEAL
    return Actuator(vehicle.actuator_bandwidth_rad_s,
                    cfg.elevator_rate_limit_deg_s or vehicle.elevator_rate_limit_deg_s,
                    cfg.elevator_limit_deg or vehicle.elevator_limit_deg)


def _plant_kind(sc: Scenario, kind: str | None) -> str:
    kind = kind or sc.plant.kind
    if kind not in PLANTS:
        raise UsageError(f"unknown plant {kind!r} (use 'reduced' or 'jsbsim')")
    return kind


def build_plant(sc: Scenario, options: PlantOptions = PlantOptions()) -> Plant:
    """The scenario's plant with ``options`` applied, sensor included."""
    kind = _plant_kind(sc, options.kind)
    cfg = sc.plant
    if options.plant is not None:  # a plant of its own (a stock aircraft): its own trim
        return _with_sensor(sc, options.plant, options)
    vehicle = None
    if kind != sc.plant.kind or options.alpha_op_deg is None:
        vehicle = load_vehicle(cfg.aircraft)
        why = flyable_problem(sc, kind, vehicle)
        if why:
            raise ConfigurationError(f"scenario {sc.name!r}: {why}")
    pert = {**sc.perturbations, **(options.perturbations or {})}
    vehicle = vehicle or load_vehicle(cfg.aircraft)
    cond = flight_condition(sc, vehicle)
    delayed = bool(np.any(np.asarray(options.input_delay_s) != 0))
    fine = kind == "jsbsim" and (options.delay_substeps > 1 or delayed)
    h = sc.sample_period_s / (options.delay_substeps if fine else 1)
    if kind == "reduced":
        actuator = options.actuator or _reduced_actuator(sc, vehicle)
        alpha_op = delta_op = 0.0
        if options.alpha_op_deg is not None:
            alpha_op = options.alpha_op_deg
        elif cfg.operating_point == "trim":
            alpha_op = jsbsim_trim_alpha(cfg.aircraft, cond.altitude_m, cond.speed_mps)
        if options.alpha_op_deg is not None or cfg.operating_point == "trim":
            delta_op = trim_elevator(vehicle, alpha_op)
        plant: Plant = ReducedPitchModel(
            vehicle, cond, h=h, n_runs=options.n_runs, substeps=cfg.substeps,
            alpha_op_deg=alpha_op, delta_op_deg=delta_op, actuator=actuator, perturbations=pert)
        if options.input_delay_samples:
            plant = InputDelay(plant, options.input_delay_samples)
        if delayed:
            plant = FractionalInputDelay(plant, options.input_delay_s)
    else:
        if options.n_runs != 1:
            raise ConfigurationError("the JSBSim plant flies one run at a time (n_runs = 1)")
        from ..plants.jsbsim.plant import JSBSimPlant

        plant = JSBSimPlant(
            aircraft=cfg.aircraft, condition=cond, h=h, vehicle=vehicle,
            dt=options.jsbsim_dt_s or (None if fine else cfg.jsbsim_dt_s) or h,
            speed_hold=cfg.speed_hold if options.speed_hold is None else options.speed_hold,
            flat_earth=cfg.flat_earth if options.flat_earth is None else options.flat_earth,
            perturbations=pert, elevator_limit_deg=cfg.elevator_limit_deg,
            elevator_rate_limit_deg_s=cfg.elevator_rate_limit_deg_s,
            ablation_after_trim=options.ablation_after_trim,
            integrators=cfg.rotational_integrators)
    if fine:
        plant = FineInputDelay(plant, options.delay_substeps,
                               _delay_steps(options.input_delay_s, h))
    return _with_sensor(sc, plant, options)


def _with_sensor(sc: Scenario, plant: Plant, options: PlantOptions) -> Plant:
    """``plant`` seen through the scenario's sensor (if it has one)."""
    s = sc.sensor
    if s.noise_std_deg or s.bias_deg or s.quantum_deg or s.delay_samples:
        kw = {"noise_std_deg": s.noise_std_deg, "bias_deg": s.bias_deg,
              "quantum_deg": s.quantum_deg, "delay_samples": s.delay_samples, "seed": s.seed}
        if options.sensor_seeds is not None:
            plant = RunSeededSensor(plant, seeds=options.sensor_seeds,
                                    n_samples=round(sc.duration_s / plant.h) + 1, **kw)
        else:
            plant = SensedPlant(plant, **kw)
    return plant


#: Controller parameters a study may give per run (arrays over a batch, e.g. a tuning grid).
PER_RUN_GAINS = ("omega_o", "omega_c", "rho_inf", "kappa")


def _delay_steps(delay_s, step: float):
    """A delay in s as whole steps of ``step`` (int, or an int array for per-run delays)."""
    d = np.asarray(delay_s, float) / step
    k = np.round(d)
    if not (np.all(np.isfinite(d)) and np.all(np.abs(d - k) <= 1e-6 * np.maximum(1.0, d))
            and np.all(k >= 0)):
        raise ConfigurationError(f"input delay {delay_s} s is not a whole number >= 0 of "
                                 f"the {step:g} s step")
    return k.astype(int) if k.ndim else int(k)


def make_controller(name: str, cfg: ControllerConfig, *, b0: float, h: float,
                    limits: ActuatorLimits | None = None,
                    gains: Mapping[str, Any] | None = None) -> Controller:
    """LADRC (eq. 51) or LADRC-PPC (eq. 19) from a scenario's controller table; ``gains``
    replaces some of :data:`PER_RUN_GAINS` (floats or per-run arrays)."""
    g = {"omega_o": cfg.omega_o, "omega_c": cfg.omega_c, "rho_inf": cfg.rho_inf,
         "kappa": cfg.kappa}
    unknown = set(gains or {}) - set(PER_RUN_GAINS)
    if unknown:
        raise ConfigurationError(f"not a per-run controller parameter: {', '.join(unknown)}")
    g |= dict(gains or {})
    common = {"b0": b0, "h": h, "omega_o": g["omega_o"], "omega_c": g["omega_c"],
              "discretisation": cfg.leso, "name": name, "leso_order": cfg.leso_order}
    if cfg.kind == "ladrc":
        return LADRC(**common)
    return LADRCPPC(**common, rho0=cfg.rho0, rho_inf=g["rho_inf"], kappa=g["kappa"],
                    kp_rule=cfg.kp_rule, clamp_margin=cfg.clamp_margin,
                    restart_on_step=cfg.restart_on_step, widen_rho0=cfg.widen_rho0,
                    yield_on_saturation=cfg.yield_on_saturation, yield_lambda=cfg.yield_lambda,
                    saturation_samples=cfg.saturation_samples, limits=limits)


def build_controller(sc: Scenario, name: str, plant: Plant,
                     gains: Mapping[str, Any] | None = None) -> Controller:
    """Controller ``name`` of ``sc`` for ``plant``: b0 (eq. 4) and the fin's limits (for
    LADRC-PPC's saturation yield) come from the plant; a user's plant without
    ``actuator_limits`` has no known limits. ``gains``: see :func:`make_controller`. With a
    continuous command (ramp, sine, linear piecewise) the funnel restart is off unless the
    scenario sets it (which :func:`~asv_jsbsim.scenario.checks.check_scenario` rejects)."""
    limits_of = getattr(plant, "actuator_limits", None)
    cfg = sc.controllers[controller_names(sc, [name])[0]]
    if cfg.restart_on_step and not restarts_on_step(sc, cfg):
        cfg = cfg.model_copy(update={"restart_on_step": False})  # no steps to restart at
    return make_controller(name, cfg,
                           b0=plant.b0, h=sc.sample_period_s,
                           limits=limits_of() if limits_of else None, gains=gains)


def controller_names(sc: Scenario, requested: Sequence[str] | str | None = None) -> list[str]:
    """The scenario's controllers, or the requested ones (``ladrc-ppc`` = ``ladrc_ppc``,
    ``all`` = every one); a name the scenario lacks is a :class:`UsageError`."""
    if requested is None or requested == "all" or (
            not isinstance(requested, str) and list(requested) == ["all"]):
        return list(sc.controllers)
    names = [requested] if isinstance(requested, str) else list(requested)
    names = [n.replace("-", "_") for n in names]
    unknown = [n for n in names if n not in sc.controllers]
    if unknown:
        raise UsageError(f"scenario {sc.name!r} has no controller {', '.join(unknown)}; "
                         f"it has {', '.join(sc.controllers)}")
    return names


def scenario_events(sc: Scenario) -> list[Event]:
    return [Event(e.t_s, e.set, e.value) for e in sc.events]


def scenario_envelope(sc: Scenario) -> Envelope:
    return Envelope(**sc.envelope.model_dump())


@dataclass
class Flight:
    """Everything one run needs, built from a scenario: call :meth:`run`."""

    scenario: Scenario
    plant: Plant
    controller: Controller
    command: Any
    duration_s: float
    events: list[Event] = field(default_factory=list)
    envelope: Envelope = field(default_factory=Envelope)
    loop: str = "python"

    def run(self, *, record: bool = True, observers: Sequence[Observer] = (),
            progress: Callable[[int, int], None] | None = None) -> RunResult:
        if self.loop == "jsbsim":
            from ..sim.inside import simulate_inside as run
        else:
            run = simulate
        res = run(self.plant, self.controller, self.command, self.duration_s,
                  events=self.events, envelope=self.envelope, record=record,
                  observers=observers, progress=progress)
        res.params["scenario"] = self.scenario.model_dump(mode="json")
        return res


def build_flight(sc: Scenario, controller: str, options: PlantOptions = PlantOptions(), *,
                 command: Any = None, duration_s: float | None = None,
                 gains: Mapping[str, Any] | None = None) -> Flight:
    """Controller ``controller`` of ``sc`` on its plant (with ``options``); ``command`` (a
    profile or an (n, n_runs) array) replaces the scenario's command, ``duration_s`` its
    horizon, ``gains`` some controller parameters (per run: a tuning grid). Events and
    envelope are always the scenario's."""
    plant = build_plant(sc, options)
    return Flight(sc, plant, build_controller(sc, controller, plant, gains),
                  sc.command if command is None else command,
                  sc.duration_s if duration_s is None else duration_s,
                  scenario_events(sc), scenario_envelope(sc), flight_loop(sc, options))


def flight_loop(sc: Scenario, options: PlantOptions = PlantOptions()) -> str:
    """Where the loop of this flight runs: ``options.loop`` or the scenario's ``[plant] loop``
    ("python" on the reduced plant, which has no JSBSim to run it in)."""
    loop = options.loop or sc.plant.loop
    if loop not in LOOPS:
        raise UsageError(f"unknown loop {loop!r} (use 'python' or 'jsbsim')")
    return loop if _plant_kind(sc, options.kind) == "jsbsim" else "python"


def fly(sc: Scenario, controller: str, options: PlantOptions = PlantOptions(), *,
        command: Any = None, duration_s: float | None = None, record: bool = True,
        observers: Sequence[Observer] = (),
        progress: Callable[[int, int], None] | None = None,
        gains: Mapping[str, Any] | None = None) -> RunResult:
    """:func:`build_flight` and run it."""
    return build_flight(sc, controller, options, command=command, duration_s=duration_s,
                        gains=gains).run(record=record, observers=observers,
                                                   progress=progress)


@dataclass
class ScenarioResult:
    """Every controller's :class:`~asv_jsbsim.sim.loop.RunResult` for one scenario on one
    plant; exports and plots delegate to :mod:`asv_jsbsim.output`."""

    scenario: Scenario
    plant: str
    results: dict[str, RunResult]
    #: the unit of the command u: the ASV's fin deflection in degrees, or a stock aircraft's
    #: command property (ACC is then in that unit² · s and has no radian form)
    u_unit: str = "deg"

    def metrics(self) -> dict[str, dict]:
        """``{controller: {ct_s, av_deg, sd_deg, acc_deg2_s, ...}}`` (the metrics.json keys;
        with another ``u_unit``, ``acc_deg2_s`` is in that unit² · s and ``acc_rad2_s`` is
        left out)."""
        out = {name: {**r.metrics.to_dict(), "status": str(r.status[0])}
               for name, r in self.results.items()}
        if self.u_unit != "deg":
            for m in out.values():
                m.pop("acc_rad2_s", None)
        return out

    def table(self, *, markdown: bool = False) -> str:
        from ..output.tables import metrics_table

        return metrics_table(self.metrics(), title=f"{self.scenario.name} on {self.plant}",
                             markdown=markdown, u_unit=self.u_unit)

    def to_pandas(self):
        """One tidy DataFrame of every controller's time series (needs pandas)."""
        from ..output.timeseries import to_pandas

        return to_pandas(self.results)

    def write_parquet(self, path) -> None:
        from ..output.timeseries import write_parquet

        write_parquet(self.results, path)

    def plot(self, out_dir, *, title: str | None = None):
        from ..output.figures import plot_comparison

        return plot_comparison(self.results, out_dir,
                               title=title or f"{self.scenario.name} on {self.plant}")


def run_scenario(
    scenario: Scenario | str | Path,
    plant: str | None = None,
    controllers: Sequence[str] | None = None,
    *,
    observers: Callable[[str], Sequence[Observer]] | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    record: bool = True,
    options: PlantOptions | None = None,
) -> ScenarioResult:
    """Run each controller of ``scenario`` (or the named subset) on a fresh plant."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(find_scenario(scenario))
    names = controller_names(sc, controllers)
    opts = options or PlantOptions()
    kind = _plant_kind(sc, plant or opts.kind)
    opts = replace(opts, kind=kind)
    out: dict[str, RunResult] = {}
    for name in names:
        obs = observers(name) if observers else ()
        prog = (lambda k, n, _name=name: progress(_name, k, n)) if progress else None
        out[name] = fly(sc, name, opts, observers=obs, progress=prog, record=record)
    return ScenarioResult(sc, kind, out)
