"""Benchmarks 2–4: the vectorised reduced model and its Case 3 study, a JSBSim Monte Carlo
against its lower bound, and Rerun telemetry on and off."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from ..scenario.build import PlantOptions, build_controller, build_plant
from ..sim.commands import Step
from ..sim.loop import simulate
from ..studies.montecarlo import execute as mc_execute
from ..studies.montecarlo.study import run_study
from .config import FULL, BenchConfig
from .loop import jsbsim_plant, loop_controller, time_bare, time_reset
from .timing import Progress, Timing, best, case3, cpu, cpu_best, now, quiet, say, wall

__all__ = ["bench_jsbsim_mc", "bench_reduced", "bench_telemetry", "warm_worker"]



def bench_reduced(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """Vectorised reduced-model throughput, and the Case 3 study wall time per controller.

    Throughput: ``simulate`` (record off) of LADRC-PPC on the Case 3 plant with N runs at
    once; runs·steps/s = N × samples / wall (plant built once; the time includes its reset).
    Study: :func:`~asv_jsbsim.montecarlo.run_study` of Case 3 (dispersions, 4 s, h = 1 ms) with
    ``cfg.study_runs`` runs, one controller at a time, in this process (results.jsonl to a
    temporary folder; no report or figures), best of ``cfg.study_repeats``.
    """
    sc = case3()
    h = sc.sample_period_s
    steps = round(cfg.reduced_duration_s / h)
    thr = []
    for n in cfg.reduced_ns:
        say(progress, f"reduced: throughput N = {n}")
        p = build_plant(sc, PlantOptions(kind="reduced", n_runs=n))
        ctrl = build_controller(sc, "ladrc_ppc", p)
        ts = []
        for _ in range(cfg.reduced_repeats):
            t0 = now()
            simulate(p, ctrl, sc.command, cfg.reduced_duration_s, record=False)
            ts.append(now() - t0)
        t = best(ts)
        thr.append({"n_runs": n, "steps": steps, "wall_s": t, "us_per_step": t / steps * 1e6,
                    "runs_steps_per_s": n * steps / t})
    runs_t: dict[str, list[Timing]] = {name: [] for name in sc.controllers}
    failed: dict[str, int] = {}
    with tempfile.TemporaryDirectory(prefix="asv-bench-") as tmp:
        for rep in range(cfg.study_repeats):  # controllers interleaved within each repeat
            for name in sc.controllers:
                say(progress, f"reduced: Case 3 study, {cfg.study_runs} runs, {name} "
                     f"(repeat {rep + 1}/{cfg.study_repeats})")
                t0, c0 = now(), cpu()
                res = run_study(sc, Path(tmp) / f"{name}-{rep}", plant="reduced",
                                runs=cfg.study_runs, controllers=[name], workers=1)
                runs_t[name].append((now() - t0, cpu() - c0))
                failed[name] = res.summary["failed"]
    study = {name: wall(v) for name, v in runs_t.items()}
    study_cpu = {name: cpu_best(v) for name, v in runs_t.items()}
    worst = max(study.values()) if study else None
    return {
        "scenario": sc.name, "h_s": h, "controller": "ladrc_ppc",
        "throughput": thr,
        "study": {"runs": cfg.study_runs, "duration_s": sc.duration_s,
                  "repeats": cfg.study_repeats, "wall_s": study, "cpu_s": study_cpu,
                  "failed_runs": failed,
                  "worst_wall_s": worst,
                  "runs_steps_per_s": {n: cfg.study_runs * round(sc.duration_s / h) / t
                                       for n, t in study.items()}},
        "reduced_mc_1000_wall_s": worst if cfg.study_runs == 1000 else None,
    }


def warm_worker(hold_s: float = 0.0) -> int:
    """Pool warm-up task: import and build a JSBSim plant once (then hold, so that every worker
    of the pool gets one task); returns the worker's pid."""
    quiet()
    jsbsim_plant()
    time.sleep(hold_s)
    return os.getpid()


def bench_jsbsim_mc(cfg: BenchConfig = FULL, progress: Progress | None = None,
                    loop: str = "python") -> dict:
    """A JSBSim Case 3 study (LADRC-PPC) with 1 and 2 workers against its lower bound; ``loop``
    "jsbsim" flies it with the loop inside JSBSim (headline key ``jsbsim_mc_inside_…``).

    Bare run = ``plant.reset()`` (fresh FDM, trim) + the run's frames of ``fdm.run()``, no
    controller, measured here (best of 3 + one before each timed study). Lower bound for w
    workers = N × bare / w.
    Measured: ``run_study(workers=1)`` (in this process, as the CLI does for one worker);
    ``run_study(workers=2)`` "cold", which starts its own process pool as the CLI does; and
    "warm", on a pool started beforehand whose workers have already built a plant. The three
    are interleaved, best of ``cfg.mc_repeats``. (The process's forkserver is started with the
    warm pool, so "cold" counts the workers' start and first JSBSim load, not the forkserver.)
    Efficiency = lower bound / measured; the headline uses the warm 2-worker time (the steady
    state of a long study). Scaling = rate(2 workers, warm) / (2 × rate(1 worker)).
    """
    quiet()
    sc = case3()
    sc = sc.model_copy(update={"duration_s": cfg.mc_duration_s, "plant": sc.plant.model_copy(
        update={"loop": loop})})
    key = "jsbsim_mc_inside" if loop == "jsbsim" else "jsbsim_mc"
    n = cfg.mc_runs
    say(progress, "jsbsim_mc: bare run time")
    plant = build_plant(sc, PlantOptions(kind="jsbsim"))
    frames = round(sc.duration_s / plant.dt)
    bares: list[float] = []

    def time_bare_run() -> None:  # cheap: measured again before every timed study
        r = time_reset(plant)
        bares.append(r[0] + time_bare(plant, frames)[0])

    for _ in range(3):
        time_bare_run()
    times: dict[str, list[float]] = {"1_worker": [], "2_workers_cold": [], "2_workers_warm": []}
    failed = 0
    with (tempfile.TemporaryDirectory(prefix="asv-bench-") as tmp,
          mc_execute.process_pool(2) as pool):
        t0 = now()
        pids = {f.result() for f in [pool.submit(warm_worker, 0.3) for _ in range(2)]}
        pool_start = now() - t0

        def study(label: str, rep: int, **kw) -> None:
            nonlocal failed
            time_bare_run()
            say(progress, f"{key}: {n} runs, {label.replace('_', ' ')} "
                 f"(repeat {rep + 1}/{cfg.mc_repeats})")
            t0 = now()
            res = run_study(sc, Path(tmp) / f"{label}-{rep}", plant="jsbsim", runs=n,
                               controllers=["ladrc_ppc"], **kw)
            times[label].append(now() - t0)
            failed += res.summary["failed"]

        for rep in range(cfg.mc_repeats):  # interleaved, best of the repeats
            study("1_worker", rep, workers=1)
            study("2_workers_cold", rep, workers=2)
            study("2_workers_warm", rep, executor=pool)
    measured = {k: best(v) for k, v in times.items()}
    bare = best(bares)
    lb = {"1_worker": n * bare, "2_workers_cold": n * bare / 2, "2_workers_warm": n * bare / 2}
    eff = {k: lb[k] / measured[k] for k in measured}
    rate = {k: n / v for k, v in measured.items()}
    return {
        "scenario": sc.name, "controller": "ladrc_ppc", "runs": n, "loop": loop,
        "duration_s": sc.duration_s, "frames_per_run": frames,
        "repeats": cfg.mc_repeats, "bare_run_s": bare, "lower_bound_s": lb,
        "measured_s": measured, "measured_all_s": times,
        "runs_per_s": rate, "efficiency": eff,
        "scaling_efficiency_2_workers": rate["2_workers_warm"] / (2 * rate["1_worker"]),
        "warm_pool_start_s": pool_start, "warm_pool_workers": len(pids),
        "failed_runs": failed,
        f"{key}_efficiency_2_workers": eff["2_workers_warm"],
        f"{key}_efficiency_2_workers_cold": eff["2_workers_cold"],
        f"{key}_efficiency_1_worker": eff["1_worker"],
    }


def bench_telemetry(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """A recorded JSBSim run (LADRC-PPC, h = dt = 1 ms) with and without Rerun logging.

    Off: ``simulate(record=True)``. On: ``Telemetry("save=<tmp>.rrd")`` + the same
    ``simulate`` with its observer + ``close()`` (which flushes the recording to disk). The two
    alternate in each repeat; ratio = best on / best off.
    """
    from ..output.telemetry import Telemetry

    quiet()
    plant = jsbsim_plant()
    cmd = Step(amplitude_deg=1.0)

    def measure(dur: float, repeats: int, tmp: str) -> dict:
        off, on, sizes, setup, close = [], [], [], [], []
        for rep in range(repeats):
            say(progress, f"telemetry: {dur:g} s runs, repeat {rep + 1}/{repeats}")
            t0 = now()
            simulate(plant, loop_controller("ladrc_ppc", plant), cmd, dur, record=True)
            off.append(now() - t0)
            path = Path(tmp) / f"bench{dur:g}-{rep}.rrd"
            t0 = now()
            tel = Telemetry(f"save={path}", recording_name="bench")
            t1 = now()
            simulate(plant, loop_controller("ladrc_ppc", plant), cmd, dur, record=True,
                     observers=[tel.observer("ladrc_ppc")])
            t2 = now()
            tel.close()
            t3 = now()
            on.append(t3 - t0)
            setup.append(t1 - t0)
            close.append(t3 - t2)
            sizes.append(path.stat().st_size if path.exists() else None)
        return {"duration_s": dur, "samples": round(dur / plant.h), "off_s": best(off),
                "on_s": best(on), "on_create_s": best(setup), "on_close_s": best(close),
                "rrd_bytes": sizes[-1], "ratio": best(on) / best(off)}

    dur = cfg.telemetry_duration_s
    with tempfile.TemporaryDirectory(prefix="asv-bench-") as tmp:
        short = measure(dur, cfg.telemetry_repeats, tmp)
        long = measure(5 * dur, max(1, cfg.telemetry_repeats - 1), tmp)
    # extra wall time = fixed (open + close the recording) + per sample (encode and send)
    extra_s, extra_l = short["on_s"] - short["off_s"], long["on_s"] - long["off_s"]
    per_sample = (extra_l - extra_s) / (long["samples"] - short["samples"])
    return {
        "plant": "jsbsim", "controller": "ladrc_ppc", "duration_s": dur,
        "samples": short["samples"], "repeats": cfg.telemetry_repeats,
        "sink": "save (.rrd file)", "off_s": short["off_s"], "on_s": short["on_s"],
        "on_create_s": short["on_create_s"], "on_close_s": short["on_close_s"],
        "rrd_bytes": short["rrd_bytes"], "long_run": long,
        "fixed_s": extra_s - per_sample * short["samples"], "per_sample_us": per_sample * 1e6,
        "telemetry_overhead_ratio": short["ratio"],
    }

