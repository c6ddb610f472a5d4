"""Benchmark: the closed loop inside JSBSim (Systems/ladrc_ppc.xml) against bare ``fdm.run()``
and against the Python loop, on the same aircraft and dt (Case 1, LADRC-PPC, record off)."""

from __future__ import annotations

import statistics

from ..scenario.build import PlantOptions, build_plant
from ..sim.commands import Step
from ..sim.inside import controller_properties, simulate_inside
from ..sim.loop import simulate
from .config import FULL, BenchConfig
from .loop import jsbsim_plant, loop_controller, time_bare, time_reset
from .timing import Progress, Timing, case1, cpu, now, quiet, require_ok, say, wall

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


def time_controller_only(plant, bare_plant, frames: int, blocks: int = 8
                         ) -> tuple[Timing, Timing]:
    """Reset both plants (untimed); set the LADRC-PPC parameters on ``plant`` and engage; then
    ``frames`` fdm.run() of each, alternating blocks of ``frames // blocks`` (bare first), so
    that both see the same host speed. Returns (bare, controller) timings."""
    plant.step(0.0)
    plant.reset()
    bare_plant.reset()
    ctrl = loop_controller("ladrc_ppc", plant)
    for name, value in controller_properties(ctrl, plant.fin_limits(), plant.frames).items():
        plant.node(name).set_double_value(float(value))
    plant.node("ladrc/cmd-deg").set_double_value(1.0)
    plant.node("ladrc/engage").set_double_value(1.0)
    runs = (bare_plant.fdm.run, plant.fdm.run)
    acc = [[0.0, 0.0], [0.0, 0.0]]
    k = max(frames // blocks, 1)
    for _ in range(max(frames // k, 1)):
        for i, run in enumerate(runs):
            t0, c0 = now(), cpu()
            for _ in range(k):
                run()
            acc[i][0] += now() - t0
            acc[i][1] += cpu() - c0
    return (acc[0][0], acc[0][1]), (acc[1][0], acc[1][1])


class _SampleClock:
    """A loop's progress callback: the samples flown and the wall and CPU time between its
    first report after sample 0 and its last one before the end (the loop's steady state,
    without the reset, the setup and the results)."""

    def __init__(self, n: int) -> None:
        self.n, self.marks = n, []

    def __call__(self, k: int, n: int) -> None:
        if 0 < k < self.n:
            self.marks.append((k, now(), cpu()))

    def window(self, total: Timing, reset: Timing) -> tuple[int, float, float]:
        """(samples, wall, CPU); a run too short for two reports: all of it minus a reset."""
        if len(self.marks) < 2:
            return self.n, total[0] - reset[0], total[1] - reset[1]
        (k0, w0, c0), (k1, w1, c1) = self.marks[0], self.marks[-1]
        return k1 - k0, w1 - w0, c1 - c0


def bench_inside(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """Frames/s of the loop inside JSBSim against bare ``fdm.run()`` (dt = h = 1 ms).

    Each repeat, interleaved: a reset (fresh FDM + trim) is timed; bare ``fdm.run()`` over the
    run's frames on the freshly trimmed FDM; ``simulate`` (the Python loop) and
    ``simulate_inside`` (controller, command and metrics inside JSBSim), both record off, timed
    between their progress reports (the frame loop, without the reset they do themselves); and
    the controller alone (a copy of the aircraft without the metrics system, parameters set,
    engaged), timed in blocks alternating with bare blocks. Ratio = bare time / loop time =
    loop frame rate / bare frame rate, one per repeat from measurements adjacent in time (the
    host's speed drifts on a shared machine); the headline is the median over the repeats
    (``rate_over_bare_best``: best times instead).
    """
    quiet()
    dt = 1e-3
    dur = cfg.loop_duration_s
    frames = round(dur / dt)
    cmd = Step(amplitude_deg=1.0)
    plant, alone = jsbsim_plant(dt, dt), controller_only_plant(dt)
    t: dict[str, list[Timing]] = {k: [] for k in ("reset", "bare", "python", "inside",
                                                  "controller_only", "bare_paired")}
    window: dict[str, list[tuple[int, float, float]]] = {"python": [], "inside": []}
    status: set[str] = set()
    for rep in range(cfg.loop_repeats):
        say(progress, f"inside: repeat {rep + 1}/{cfg.loop_repeats}")
        t["reset"].append(time_reset(plant))
        t["bare"].append(time_bare(plant, frames))
        for key, fn in (("python", simulate), ("inside", simulate_inside)):
            plant.step(0.0)  # so that the loop's own reset rebuilds (a fresh FDM, as bare's)
            clock = _SampleClock(frames)
            t0, c0 = now(), cpu()
            res = fn(plant, loop_controller("ladrc_ppc", plant), cmd, dur, record=False,
                     progress=clock)
            t[key].append((now() - t0, cpu() - c0))
            window[key].append(clock.window(t[key][-1], t["reset"][-1]))
            status.update(str(s) for s in res.status)
        bare_paired, alone_t = time_controller_only(alone, plant, frames)
        t["bare_paired"].append(bare_paired)
        t["controller_only"].append(alone_t)
    require_ok(status, "inside")
    per_rep = {k: [] for k in ("python", "inside", "controller_only")}
    per_rep_cpu = {k: [] for k in per_rep}
    for i in range(cfg.loop_repeats):
        for k in ("python", "inside"):  # the loop's frames between its progress reports
            samples, w, c = window[k][i]
            per_rep[k].append(t["bare"][i][0] * samples / frames / max(w, 1e-12))
            per_rep_cpu[k].append(t["bare"][i][1] * samples / frames / max(c, 1e-12))
        per_rep["controller_only"].append(t["bare_paired"][i][0]
                                          / max(t["controller_only"][i][0], 1e-12))
        per_rep_cpu["controller_only"].append(t["bare_paired"][i][1]
                                              / max(t["controller_only"][i][1], 1e-12))
    bare, reset = wall(t["bare"]), wall(t["reset"])
    per_frame = {k: min(w / n for n, w, _ in window[k]) for k in window}
    per_frame["controller_only"] = wall(t["controller_only"]) / frames
    best_bare = {"python": bare, "inside": bare, "controller_only": wall(t["bare_paired"])}
    us = {k: v * 1e6 for k, v in per_frame.items()}
    rate = {k: statistics.median(v) for k, v in per_rep.items()}
    return {
        "aircraft": plant.aircraft, "dt_s": dt, "duration_s": dur, "frames": frames,
        "repeats": cfg.loop_repeats, "command": "step 1 deg", "controller": "ladrc_ppc",
        "bare_us_per_frame": bare / frames * 1e6, "reset_ms": reset * 1e3,
        "us_per_frame": us,
        "rate_over_bare": rate,
        "rate_over_bare_per_repeat": per_rep,
        "rate_over_bare_best": {k: best_bare[k] / frames / max(v, 1e-15)
                                for k, v in per_frame.items()},
        "rate_over_bare_cpu": {k: statistics.median(v) for k, v in per_rep_cpu.items()},
        "inside_over_python_rate": rate["inside"] / max(rate["python"], 1e-12),
        "status": sorted(status),
        "inside_rate_over_bare_rate": rate["inside"],
        "inside_controller_rate_over_bare_rate": rate["controller_only"],
    }


def format_inside(s: dict) -> str:
    """The report section of :func:`bench_inside`."""
    r, u, c = s["rate_over_bare"], s["us_per_frame"], s["rate_over_bare_cpu"]
    b = s["rate_over_bare_best"]
    return "\n".join([
        f"6. Loop inside JSBSim ({s['aircraft']}, {s['controller']}, dt = h = "
        f"{s['dt_s'] * 1e3:g} ms, {s['frames']} frames, record off, {s['repeats']} repeats; "
        "rate/bare: median of the repeats' ratios, each from measurements adjacent in time)",
        f"  bare fdm.run() {s['bare_us_per_frame']:.2f} us/frame (best)",
        f"  Python loop          {u['python']:6.2f} us/frame  rate/bare {r['python']:.3f} "
        f"(CPU {c['python']:.3f}; of best times {b['python']:.3f})",
        f"  inside JSBSim        {u['inside']:6.2f} us/frame  rate/bare {r['inside']:.3f} "
        f"(CPU {c['inside']:.3f}; of best times {b['inside']:.3f}): controller, command and "
        "metrics as systems",
        f"  controller alone     {u['controller_only']:6.2f} us/frame  rate/bare "
        f"{r['controller_only']:.3f} (CPU {c['controller_only']:.3f}; of best times "
        f"{b['controller_only']:.3f}): the system as a host flies it (no metrics system), in "
        "blocks alternating with bare ones",
        f"  inside / Python loop rate {s['inside_over_python_rate']:.2f}; run status "
        f"{', '.join(s['status'])}",
    ])
