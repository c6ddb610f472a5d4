"""From a scenario to results: build the plant and the controllers, run each controller.

This is the Python API behind ``asv-jsbsim run``::

    from asv_jsbsim import load_scenario, run_scenario
    res = run_scenario(load_scenario("scenarios/case1_nominal.toml"), plant="reduced")
    print(res.table())
    res.results["ladrc_ppc"].channel("theta")
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .actuator import IDEAL, Actuator
from .controllers import LADRC, LADRCPPC
from .plant import Envelope, Plant
from .reduced_model import FlightCondition, ReducedPitchModel, trim_elevator
from .scenario import ControllerConfig, Scenario, load_scenario
from .sensor import SensedPlant
from .simulation import Event, RunResult, simulate
from .vehicle import load_vehicle

REPO_ROOT = Path(__file__).resolve().parent.parent
SCENARIO_DIR = REPO_ROOT / "scenarios"


def find_scenario(name_or_path: str | Path) -> Path:
    """A scenario file by path, or a shipped one by name (``case1_nominal``)."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        return p
    shipped = SCENARIO_DIR / f"{p.name}.toml"
    return shipped if shipped.exists() else p


def shipped_scenarios() -> list[Path]:
    return sorted(SCENARIO_DIR.glob("*.toml"))


def flight_condition(sc: Scenario) -> FlightCondition:
    v = load_vehicle(sc.plant.aircraft)
    return FlightCondition(sc.plant.altitude_m or v.cruise_altitude_m,
                           sc.plant.speed_mps or v.cruise_speed_mps)


@lru_cache(maxsize=16)
def jsbsim_trim_alpha(aircraft: str, altitude_m: float, speed_mps: float) -> float:
    """JSBSim's trimmed α (deg) at the flight condition (for the reduced model about trim)."""
    from .fdm import create_fdm, set_cruise_ic, trim

    fdm = create_fdm(name=aircraft)
    set_cruise_ic(fdm, altitude_m, speed_mps)
    return trim(fdm).alpha_deg


def build_plant(sc: Scenario, kind: str | None = None, *, n_runs: int = 1,
                perturbations: dict | None = None) -> Plant:
    """The scenario's plant (``kind`` overrides ``[plant].kind``), sensor included."""
    kind = kind or sc.plant.kind
    cfg = sc.plant
    pert = {**sc.perturbations, **(perturbations or {})}
    vehicle = load_vehicle(cfg.aircraft)
    cond = flight_condition(sc)
    h = sc.sample_period_s
    if kind == "reduced":
        actuator = IDEAL if cfg.actuator == "ideal" else Actuator(
            vehicle.actuator_bandwidth_rad_s,
            cfg.elevator_rate_limit_deg_s or vehicle.elevator_rate_limit_deg_s,
            cfg.elevator_limit_deg or vehicle.elevator_limit_deg)
        alpha_op = delta_op = 0.0
        if cfg.operating_point == "trim":
            alpha_op = jsbsim_trim_alpha(cfg.aircraft, cond.altitude_m, cond.speed_mps)
            delta_op = trim_elevator(vehicle, alpha_op)
        plant: Plant = ReducedPitchModel(
            vehicle, cond, h=h, n_runs=n_runs, substeps=cfg.substeps, alpha_op_deg=alpha_op,
            delta_op_deg=delta_op, actuator=actuator, perturbations=pert)
    elif kind == "jsbsim":
        if n_runs != 1:
            raise ValueError("the JSBSim plant runs one flight at a time (n_runs = 1)")
        from .jsbsim_plant import JSBSimPlant

        plant = JSBSimPlant(aircraft=cfg.aircraft, condition=cond, h=h,
                            dt=cfg.jsbsim_dt_s or h, speed_hold=cfg.speed_hold,
                            flat_earth=cfg.flat_earth, perturbations=pert,
                            elevator_limit_deg=cfg.elevator_limit_deg,
                            elevator_rate_limit_deg_s=cfg.elevator_rate_limit_deg_s)
    else:
        raise ValueError(f"unknown plant {kind!r} (use 'reduced' or 'jsbsim')")
    s = sc.sensor
    if s.noise_std_deg or s.bias_deg or s.quantum_deg or s.delay_samples:
        plant = SensedPlant(plant, noise_std_deg=s.noise_std_deg, bias_deg=s.bias_deg,
                            quantum_deg=s.quantum_deg, delay_samples=s.delay_samples,
                            seed=s.seed)
    return plant


def build_controller(name: str, cfg: ControllerConfig, plant: Plant | float,
                     h: float) -> LADRC:
    """LADRC (eq. 51) or LADRC-PPC (eq. 19) from a scenario's controller table.

    ``plant`` gives b0 (eq. 4) and the fin's limits (for LADRC-PPC's saturation yield); a bare
    number is taken as b0 with no known limits.
    """
    if isinstance(plant, int | float):
        b0, limits = float(plant), None
    else:
        limits_of = getattr(plant, "actuator_limits", None)  # optional for a user's own plant
        b0, limits = plant.b0, limits_of() if limits_of else None
    common = {"b0": b0, "h": h, "omega_o": cfg.omega_o, "omega_c": cfg.omega_c,
              "discretisation": cfg.leso, "name": name}
    if cfg.kind == "ladrc":
        return LADRC(**common)
    return LADRCPPC(**common, rho0=cfg.rho0, rho_inf=cfg.rho_inf, kappa=cfg.kappa,
                    kp_rule=cfg.kp_rule, clamp_margin=cfg.clamp_margin,
                    restart_on_step=cfg.restart_on_step, widen_rho0=cfg.widen_rho0,
                    yield_on_saturation=cfg.yield_on_saturation, yield_lambda=cfg.yield_lambda,
                    saturation_samples=cfg.saturation_samples, limits=limits)


def scenario_events(sc: Scenario) -> list[Event]:
    return [Event(e.t_s, e.set, e.value) for e in sc.events]


def scenario_envelope(sc: Scenario) -> Envelope:
    return Envelope(**sc.envelope.model_dump())


@dataclass
class ScenarioResult:
    """Every controller's :class:`RunResult` for one scenario on one plant."""

    scenario: Scenario
    plant: str
    results: dict[str, RunResult]

    def metrics(self) -> dict[str, dict]:
        """``{controller: {ct_s, av_deg, sd_deg, acc_deg2_s, ...}}`` (the metrics.json keys)."""
        return {name: {**r.metrics.to_dict(), "status": r.status[0]}
                for name, r in self.results.items()}

    def table(self) -> str:
        from .report import metrics_table

        return metrics_table(self.metrics(), title=f"{self.scenario.name} on {self.plant}")


def run_scenario(
    scenario: Scenario | str | Path,
    plant: str | None = None,
    controllers: Sequence[str] | None = None,
    *,
    observers: Callable[[str], Sequence] | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    record: bool = True,
) -> ScenarioResult:
    """Run each controller of ``scenario`` (or the named subset) on a fresh plant."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(find_scenario(scenario))
    names = list(controllers or sc.controllers)
    unknown = [n for n in names if n not in sc.controllers]
    if unknown:
        raise KeyError(f"scenario {sc.name!r} has no controller {unknown}; "
                       f"it has {list(sc.controllers)}")
    kind = plant or sc.plant.kind
    out: dict[str, RunResult] = {}
    for name in names:
        p = build_plant(sc, kind)
        ctrl = build_controller(name, sc.controllers[name], p, sc.sample_period_s)
        obs = observers(name) if observers else ()
        prog = (lambda k, n, _name=name: progress(_name, k, n)) if progress else None
        res = simulate(p, ctrl, sc.command, sc.duration_s, events=scenario_events(sc),
                       envelope=scenario_envelope(sc),
                       observers=obs, progress=prog, record=record)
        res.params["scenario"] = sc.model_dump(mode="json")
        out[name] = res
    return ScenarioResult(sc, kind, out)
