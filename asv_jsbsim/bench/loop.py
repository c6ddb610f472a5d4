"""Benchmark 1: the JSBSim closed loop against bare ``fdm.run()`` on the same aircraft."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..scenario.build import PlantOptions, build_controller, build_plant
from ..sim.commands import Step
from ..sim.loop import simulate
from .config import FULL, LOOP_CONTROLLERS, BenchConfig
from .timing import Progress, Timing, best, case1, cpu, cpu_best, now, quiet, require_ok, say, wall

__all__ = ["bench_loop", "jsbsim_plant", "loop_controller", "time_bare", "time_reset"]


def _case(h: float):
    return case1().model_copy(update={"sample_period_s": h})


def jsbsim_plant(h: float = 1e-3, dt: float = 1e-3):
    """Case 1's JSBSim plant with controller period ``h`` and JSBSim step ``dt``."""
    return build_plant(_case(h), PlantOptions(kind="jsbsim", jsbsim_dt_s=dt))


def loop_controller(name: str, plant):
    """Case 1's controller ``name`` for ``plant`` (b0 and fin limits from the plant)."""
    return build_controller(_case(plant.h), name, plant)


def time_reset(plant) -> Timing:
    """A reset that rebuilds and trims the FDM (the plant is moved first: an untouched plant's
    reset is free, see JSBSimPlant.reset)."""
    plant.step(0.0)
    t0, c0 = now(), cpu()
    plant.reset()
    return now() - t0, cpu() - c0


def time_bare(plant, frames: int) -> Timing:
    """``frames`` bare ``fdm.run()`` calls on the freshly trimmed FDM of ``plant``."""
    plant.reset()
    run = plant.fdm.run
    t0, c0 = now(), cpu()
    for _ in range(frames):
        run()
    return now() - t0, cpu() - c0


class _Timed:
    """Wraps a bound method; accumulates the time spent inside it (for the loop breakdown)."""

    def __init__(self, fn: Callable) -> None:
        self.fn, self.total, self.calls = fn, 0.0, 0

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        t0 = now()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.total += now() - t0
            self.calls += 1


def _instrumented_run(plant, ctrl, cmd, dur: float) -> dict[str, float | None]:
    """Seconds spent in ``plant.step``, ``controller.update`` and ``controller.telemetry`` during
    one ``simulate`` (record off), by shadowing those methods on the instances; None for a method
    that simulate() did not call through the instance."""
    timed = {"plant_step": _Timed(plant.step), "controller_update": _Timed(ctrl.update),
             "controller_telemetry": _Timed(ctrl.telemetry)}
    plant.step, ctrl.update, ctrl.telemetry = (timed["plant_step"], timed["controller_update"],
                                               timed["controller_telemetry"])
    try:
        simulate(plant, ctrl, cmd, dur, record=False)
    finally:
        del plant.step, ctrl.update, ctrl.telemetry  # back to the class methods
    return {k: (t.total if t.calls else None) for k, t in timed.items()}


def bench_loop(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """Closed-loop JSBSim frames/s against bare ``fdm.run()`` frames/s (dt = 1 ms).

    For each repeat, in this order: ``plant.reset()`` (fresh FDM + trim) is timed; bare
    ``fdm.run()`` over the run's frames on the freshly trimmed FDM is timed; then
    ``simulate(plant, controller, Step(1°), duration)`` for each controller with ``record`` on
    and off, and for LADRC-PPC (record off) with the controller sampling every k frames
    (``JSBSimPlant(h=k·dt, dt=dt)``). Loop time = simulate wall time − one reset (simulate
    resets, i.e. rebuilds and trims, the plant itself). Ratio = bare time / loop time = loop
    frame rate / bare frame rate. Breakdown (LADRC-PPC, record off, h = dt): one more simulate
    with ``plant.step``, ``controller.update`` and ``controller.telemetry`` timed in place;
    the rest of the loop time is simulate()'s own work.
    """
    quiet()
    dt = 1e-3
    dur = cfg.loop_duration_s
    frames = round(dur / dt)
    cmd = Step(amplitude_deg=1.0)
    plants = {1: jsbsim_plant(dt, dt)}
    for k in cfg.decimations:
        plants[k] = jsbsim_plant(k * dt, dt)
    p1 = plants[1]
    cases = [(c, rec, 1) for c in LOOP_CONTROLLERS for rec in (True, False)]
    cases += [("ladrc_ppc", False, k) for k in cfg.decimations]
    times: dict[tuple, list[Timing]] = {c: [] for c in cases}
    reset_s: dict[int, list[Timing]] = {k: [] for k in plants}
    bare_s: list[Timing] = []
    parts: dict[str, list[float]] = {}
    status: set[str] = set()
    for rep in range(cfg.loop_repeats):
        say(progress, f"loop: repeat {rep + 1}/{cfg.loop_repeats}")
        for k, p in plants.items():
            reset_s[k].append(time_reset(p))
        bare_s.append(time_bare(p1, frames))
        for case in cases:
            name, rec, k = case
            p = plants[k]
            ctrl = loop_controller(name, p)
            p.step(0.0)  # so that simulate()'s reset rebuilds, as the subtracted reset did
            t0, c0 = now(), cpu()
            res = simulate(p, ctrl, cmd, dur, record=rec)
            times[case].append((now() - t0, cpu() - c0))
            status.update(str(st) for st in res.status)
        inner = _instrumented_run(p1, loop_controller("ladrc_ppc", p1), cmd, dur)
        for key, val in inner.items():
            if val is not None:
                parts.setdefault(key, []).append(val)

    require_ok(status, "loop")
    bare, bare_cpu = wall(bare_s), cpu_best(bare_s)
    resets = {k: wall(v) for k, v in reset_s.items()}
    rows = []
    for case in cases:
        name, rec, k = case
        loop = max(wall(times[case]) - resets[k], 1e-12)
        loop_cpu = max(cpu_best(times[case]) - cpu_best(reset_s[k]), 1e-12)
        rows.append({"controller": name, "record": rec, "frames_per_sample": k, "h_s": k * dt,
                     "simulate_wall_s": wall(times[case]), "loop_s": loop,
                     "us_per_frame": loop / frames * 1e6,
                     "us_per_sample": loop / (frames // k) * 1e6,
                     "rate_over_bare": bare / loop, "rate_over_bare_cpu": bare_cpu / loop_cpu})
    head = next(r for r in rows if r["controller"] == "ladrc_ppc" and not r["record"]
                and r["frames_per_sample"] == 1)
    us = lambda x: None if x is None else x / frames * 1e6  # noqa: E731
    bd: dict[str, float | None] = {"fdm_run": us(bare)}
    for key in ("plant_step", "controller_update", "controller_telemetry"):
        bd[key] = us(best(parts[key])) if key in parts else None
    bd["plant_wrapper"] = None if bd["plant_step"] is None else bd["plant_step"] - bd["fdm_run"]
    bd["simulate_rest"] = head["us_per_sample"] - sum(
        bd[k] or 0.0 for k in ("plant_step", "controller_update", "controller_telemetry"))
    return {
        "aircraft": p1.aircraft, "dt_s": dt, "duration_s": dur, "frames": frames,
        "repeats": cfg.loop_repeats, "command": "step 1 deg",
        "bare_s": bare, "bare_us_per_frame": us(bare), "bare_frames_per_s": frames / bare,
        "reset_ms": resets[1] * 1e3, "bare_cpu_s": bare_cpu,
        "cases": rows,
        "breakdown_us_per_sample": bd,
        "status": sorted(status),
        "loop_rate_over_bare_rate": head["rate_over_bare"],
        "loop_rate_over_bare_rate_cpu": head["rate_over_bare_cpu"],
        "headline": "LADRC-PPC, record=False (as Monte Carlo), controller every frame (h = dt)",
    }

