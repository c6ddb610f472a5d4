"""Benchmark: the closed loop inside JSBSim (Systems/ladrc_ppc.xml) against bare ``fdm.run()``
and against the Python loop, on the same aircraft and dt (Case 1, LADRC-PPC, record off)."""

from __future__ import annotations

from ..scenario.build import PlantOptions, build_plant
from ..sim.commands import Step
from ..sim.inside import controller_properties, simulate_inside
from ..sim.loop import simulate
from .config import FULL, BenchConfig
from .loop import jsbsim_plant, loop_controller, time_bare, time_reset
from .timing import Progress, Timing, case1, cpu, cpu_best, now, quiet, say, wall

__all__ = ["bench_inside", "controller_only_plant", "time_controller_only"]


def controller_only_plant(dt: float = 1e-3):
    """Case 1's JSBSim plant on a copy of the aircraft without the ladrc-metrics system: the
    controller alone, as a host that only flies it would include it."""
    from ..plants.jsbsim.system import scenario_root
    from ..resources import jsbsim_root

    plant = build_plant(case1(), PlantOptions(kind="jsbsim", jsbsim_dt_s=dt))
    plant.root = scenario_root(jsbsim_root(), plant.aircraft, {}, metrics=False)
    plant.step(0.0)  # the next reset loads the copy
    return plant


def time_controller_only(plant, frames: int) -> Timing:
    """Reset (untimed), set the LADRC-PPC parameters and engage, then ``frames`` fdm.run()."""
    plant.step(0.0)
    plant.reset()
    ctrl = loop_controller("ladrc_ppc", plant)
    for name, value in controller_properties(ctrl, plant.fin_limits(), plant.frames).items():
        plant.node(name).set_double_value(float(value))
    plant.node("ladrc/cmd-deg").set_double_value(1.0)
    plant.node("ladrc/engage").set_double_value(1.0)
    run = plant.fdm.run
    t0, c0 = now(), cpu()
    for _ in range(frames):
        run()
    return now() - t0, cpu() - c0


def bench_inside(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """Frames/s of the loop inside JSBSim against bare ``fdm.run()`` (dt = h = 1 ms).

    Each repeat, interleaved: a reset (fresh FDM + trim) is timed; bare ``fdm.run()`` over the
    run's frames on the freshly trimmed FDM; ``simulate`` (the Python loop) and
    ``simulate_inside`` (controller, command and metrics inside JSBSim), both record off, minus
    one reset (both reset the plant themselves); and the controller alone (a copy of the
    aircraft without the metrics system, parameters set, engaged, frames run; reset not timed).
    Ratio = bare time / loop time = loop frame rate / bare frame rate; best of the repeats.
    """
    quiet()
    dt = 1e-3
    dur = cfg.loop_duration_s
    frames = round(dur / dt)
    cmd = Step(amplitude_deg=1.0)
    plant, alone = jsbsim_plant(dt, dt), controller_only_plant(dt)
    t: dict[str, list[Timing]] = {k: [] for k in ("reset", "bare", "python", "inside",
                                                  "controller_only")}
    status: set[str] = set()
    for rep in range(cfg.loop_repeats):
        say(progress, f"inside: repeat {rep + 1}/{cfg.loop_repeats}")
        t["reset"].append(time_reset(plant))
        t["bare"].append(time_bare(plant, frames))
        for key, fn in (("python", simulate), ("inside", simulate_inside)):
            plant.step(0.0)  # so that the loop's own reset rebuilds, as the subtracted one did
            t0, c0 = now(), cpu()
            res = fn(plant, loop_controller("ladrc_ppc", plant), cmd, dur, record=False)
            t[key].append((now() - t0, cpu() - c0))
            status.update(str(s) for s in res.status)
        t["controller_only"].append(time_controller_only(alone, frames))
    bare, reset = wall(t["bare"]), wall(t["reset"])
    loops = {"python": wall(t["python"]) - reset, "inside": wall(t["inside"]) - reset,
             "controller_only": wall(t["controller_only"])}
    loops_cpu = {"python": cpu_best(t["python"]) - cpu_best(t["reset"]),
                 "inside": cpu_best(t["inside"]) - cpu_best(t["reset"]),
                 "controller_only": cpu_best(t["controller_only"])}
    us = {k: v / frames * 1e6 for k, v in loops.items()}
    return {
        "aircraft": plant.aircraft, "dt_s": dt, "duration_s": dur, "frames": frames,
        "repeats": cfg.loop_repeats, "command": "step 1 deg", "controller": "ladrc_ppc",
        "bare_us_per_frame": bare / frames * 1e6, "reset_ms": reset * 1e3,
        "us_per_frame": us,
        "rate_over_bare": {k: bare / max(v, 1e-12) for k, v in loops.items()},
        "rate_over_bare_cpu": {k: cpu_best(t["bare"]) / max(v, 1e-12)
                               for k, v in loops_cpu.items()},
        "inside_over_python_rate": loops["python"] / max(loops["inside"], 1e-12),
        "status": sorted(status),
        "inside_rate_over_bare_rate": bare / max(loops["inside"], 1e-12),
        "inside_controller_rate_over_bare_rate": bare / max(loops["controller_only"], 1e-12),
    }


def format_inside(s: dict) -> str:
    """The report section of :func:`bench_inside`."""
    r, u, c = s["rate_over_bare"], s["us_per_frame"], s["rate_over_bare_cpu"]
    return "\n".join([
        f"6. Loop inside JSBSim ({s['aircraft']}, {s['controller']}, dt = h = "
        f"{s['dt_s'] * 1e3:g} ms, {s['frames']} frames, record off, best of {s['repeats']})",
        f"  bare fdm.run() {s['bare_us_per_frame']:.2f} us/frame",
        f"  Python loop          {u['python']:6.2f} us/frame  rate/bare {r['python']:.3f} "
        f"(CPU {c['python']:.3f})",
        f"  inside JSBSim        {u['inside']:6.2f} us/frame  rate/bare {r['inside']:.3f} "
        f"(CPU {c['inside']:.3f}): controller, command and metrics as systems",
        f"  controller alone     {u['controller_only']:6.2f} us/frame  rate/bare "
        f"{r['controller_only']:.3f} (CPU {c['controller_only']:.3f}): the system as a host "
        "flies it (no metrics system)",
        f"  inside / Python loop rate {s['inside_over_python_rate']:.2f}; run status "
        f"{', '.join(s['status'])}",
    ])
