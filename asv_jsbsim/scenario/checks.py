"""What a valid scenario must also satisfy beyond its fields' own bounds: the checks that need
several fields, the physics or the aircraft files, each reported with its path.

* the horizon holds at least one sample and at most :data:`~.schema.MAX_SAMPLES`; JSBSim's dt
  divides the sample period and the run stays below :data:`MAX_FRAMES` JSBSim frames;
* a forward-Euler LESO is stable (ωo·h < 2, eq. 10 discretised);
* LADRC-PPC's funnel contains the initial error (eq. 14, |e(0)| < ρ0) and, where it restarts,
  the largest command step, unless ``widen_rho0``; it does not restart on a continuous command;
* events happen before the end, perturbations (values, events and Monte Carlo supports) stay
  in :data:`~.schema.PERTURBATION_RANGES` (no zero density or inertia scale);
* the aircraft exists, and a JSBSim flight (or the reduced model about JSBSim's trim) has a
  trimmable level flight condition (:func:`~asv_jsbsim.plants.trim.trim_problem`) that starts
  inside the scenario's ``[envelope]``.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError, VehicleDataError
from ..plants.atmosphere import isa
from ..plants.reduced import FlightCondition
from ..plants.trim import closed_form_trim, trim_problem
from ..plants.vehicle import Vehicle, load_vehicle
from .schema import MAX_SAMPLES, PERTURBATION_RANGES, ControllerConfig, Scenario

__all__ = ["MAX_FRAMES", "flyable_problem", "restarts_on_step", "scenario_problems"]

#: JSBSim frames of one run (duration / dt) beyond which a run would take minutes.
MAX_FRAMES = 20_000_000
_COMMAND_SCALE = (-100.0, 100.0)
#: Keys of result files (metrics.json, summary.json, reproduction.json) beside the
#: controllers' names.
RESERVED_NAMES = ("scenario", "plant", "provenance", "runs", "failed", "errored", "seed",
                  "horizon_s", "K_factor", "command_deg", "status")


def _in(value: float, rng: tuple[float, float]) -> bool:
    return rng[0] <= value <= rng[1]


def _timing(sc: Scenario) -> list[str]:
    h, out = sc.sample_period_s, []
    n = round(sc.duration_s / h)
    if n < 1:
        out.append(f"duration_s: {sc.duration_s:g} s is shorter than one sample period "
                   f"(sample_period_s = {h:g} s)")
    elif n > MAX_SAMPLES:
        out.append(f"duration_s: {n:.3g} samples exceed {MAX_SAMPLES:.0e} (shorten the run or "
                   "raise sample_period_s)")
    dt = sc.plant.jsbsim_dt_s
    if dt is not None:
        ratio = h / dt
        if dt > h * (1 + 1e-9) or abs(ratio - round(ratio)) > 1e-6:
            out.append(f"plant.jsbsim_dt_s: {dt:g} s must divide sample_period_s = {h:g} s a "
                       "whole number of times")
        elif sc.duration_s / dt > MAX_FRAMES:
            out.append(f"plant.jsbsim_dt_s: {sc.duration_s / dt:.3g} JSBSim frames exceed "
                       f"{MAX_FRAMES:.0e}")
    return out


def restarts_on_step(sc: Scenario, c: ControllerConfig) -> bool:
    """Whether LADRC-PPC ``c`` restarts its funnel at command steps: as set, except that a
    continuous command (no steps) turns the default off."""
    return c.restart_on_step and ("restart_on_step" in c.model_fields_set
                                  or not sc.command.continuous)


def _largest_step(sc: Scenario) -> float:
    """The largest change of the command between two samples (deg)."""
    h = sc.sample_period_s
    r = sc.command.sample(np.arange(min(round(sc.duration_s / h), MAX_SAMPLES) + 1) * h)
    return float(np.max(np.abs(np.diff(r)), initial=0.0))


def _controllers(sc: Scenario) -> list[str]:
    h, out = sc.sample_period_s, []
    # the nominal flight; a Monte Carlo command_scale may push single runs outside (those runs
    # end with an error row, counted by the study)
    e0 = abs(float(sc.command.sample([0.0])[0]) - sc.sensor.bias_deg)
    jump = _largest_step(sc) if any(  # sampled only when a restarting funnel needs it
        c.kind == "ladrc_ppc" and not c.widen_rho0 and restarts_on_step(sc, c)
        for c in sc.controllers.values()) else 0.0
    if not sc.controllers:
        out.append("controllers: the table is empty; at least one controller is needed "
                   "(or leave [controllers] out for the paper's LADRC and LADRC-PPC)")
    for name, c in sc.controllers.items():
        if name in RESERVED_NAMES:
            out.append(f"controllers.{name}: the name is reserved for result files; "
                       "choose another")
        if c.leso == "euler" and c.omega_o * h >= 2.0:
            out.append(f"controllers.{name}.omega_o: a forward-Euler LESO is unstable for "
                       f"omega_o·h >= 2 (here {c.omega_o * h:.3g}); lower omega_o or use "
                       "leso = 'zoh'")
        if c.leso_order == 4 and sc.plant.loop == "jsbsim":
            out.append(f"controllers.{name}.leso_order: the loop inside JSBSim has the paper's "
                       "third-order LESO only; use plant.loop = 'python' for leso_order = 4")
        restart = restarts_on_step(sc, c)
        if c.kind == "ladrc_ppc" and restart and sc.command.continuous:
            out.append(f"controllers.{name}.restart_on_step: the {sc.command.kind} command "
                       "moves every sample, so the funnel would restart at every sample and "
                       "never shrink; set restart_on_step = false (the default for it)")
        elif c.kind == "ladrc_ppc" and restart and not c.widen_rho0 and (
                jump >= c.rho0 * (1 - c.clamp_margin)):
            out.append(f"controllers.{name}.rho0: the command jumps by {jump:.4g} deg, so the "
                       f"funnel restarted there (rho0 = {c.rho0:g} deg) cannot contain the "
                       "error; raise rho0 or set widen_rho0 = true")
        if c.kind == "ladrc_ppc" and not c.widen_rho0 and e0 >= c.rho0 * (1 - c.clamp_margin):
            out.append(f"controllers.{name}.rho0: the initial tracking error |x1c(0) − x1(0)| "
                       f"= {e0:.4g} deg is not inside the funnel rho0 = {c.rho0:g} deg (eq. 14 "
                       "needs |e(0)| < rho0); raise rho0 or set widen_rho0 = true")
    return out


def _perturbations(sc: Scenario) -> list[str]:
    out = []
    for name, v in sc.perturbations.items():
        lo, hi = PERTURBATION_RANGES[name]
        if not _in(v, (lo, hi)):
            out.append(f"perturbations.{name}: {v:g} is outside [{lo:g}, {hi:g}]")
    for i, ev in enumerate(sc.events):
        if ev.t_s >= sc.duration_s:
            out.append(f"events.{i}.t_s: {ev.t_s:g} s is not before duration_s")
        lo, hi = PERTURBATION_RANGES[ev.set]
        if not _in(ev.value, (lo, hi)):
            out.append(f"events.{i}.value: {ev.value:g} is outside [{lo:g}, {hi:g}] for "
                       f"{ev.set}")
    for name, d in sc.monte_carlo.dispersions.items():
        lo, hi = PERTURBATION_RANGES.get(name, _COMMAND_SCALE)
        s_lo, s_hi = d.support()
        if not (lo <= s_lo and s_hi <= hi):
            out.append(f"monte_carlo.dispersions.{name}: samples may reach [{s_lo:.4g}, "
                       f"{s_hi:.4g}], outside [{lo:g}, {hi:g}] (bound it with low/high)")
    return out


def flyable_problem(sc: Scenario, kind: str | None = None, vehicle: Vehicle | None = None
                    ) -> str | None:
    """Why the scenario's flight condition cannot be flown on plant ``kind`` (default: the
    scenario's), or None. JSBSim needs a trimmable level flight; so does the reduced model
    about JSBSim's trim (``operating_point = "trim"``). ``vehicle``: the scenario's aircraft,
    if already loaded."""
    kind = kind or sc.plant.kind
    v = vehicle or load_vehicle(sc.plant.aircraft)
    cond = FlightCondition(sc.plant.altitude_m or v.cruise_altitude_m,
                           sc.plant.speed_mps or v.cruise_speed_mps)
    if kind != "jsbsim" and sc.plant.operating_point != "trim":
        return None
    why = trim_problem(v, cond.qbar, elevator_limit_deg=sc.plant.elevator_limit_deg)
    if why is not None:
        return f"cannot trim at {cond.altitude_m:g} m, {cond.speed_mps:g} m/s: {why}"
    return _start_outside_envelope(sc, kind, v, cond)


def _start_outside_envelope(sc: Scenario, kind: str, v, cond: FlightCondition) -> str | None:
    """Why the trimmed flight starts outside ``[envelope]`` (every run would stop at t = 0)."""
    env = sc.envelope
    alpha, _ = closed_form_trim(v, cond.qbar)
    found = []
    if abs(alpha) >= env.max_abs_alpha_deg:
        found.append(f"α = {alpha:.4g} deg outside ±{env.max_abs_alpha_deg:g} "
                     "(envelope.max_abs_alpha_deg)")
    if kind == "jsbsim":
        lo, hi = env.altitude_range_m
        if not lo < cond.altitude_m < hi:
            found.append(f"altitude {cond.altitude_m:g} m outside ({lo:g}, {hi:g}) "
                         "(envelope.altitude_range_m)")
        mach = cond.speed_mps / isa(cond.altitude_m)[3]
        lo, hi = env.mach_range
        if not lo < mach < hi:
            found.append(f"Mach {mach:.4g} outside ({lo:g}, {hi:g}) (envelope.mach_range)")
    return ("the trimmed flight starts outside the envelope: " + "; ".join(found)
            if found else None)


def scenario_problems(sc: Scenario) -> list[str]:
    """Every problem of ``sc`` beyond its fields' own bounds, as 'path: message'."""
    out = _timing(sc) + _controllers(sc) + _perturbations(sc)
    try:
        why = flyable_problem(sc)
    except VehicleDataError as err:
        return [*out, f"plant.aircraft: {err}"]
    except ConfigurationError as err:  # outside the reduced model's atmosphere
        return [*out, f"plant.altitude_m: {err}"]
    if why:
        out.append(f"plant: {why}")
    return out
