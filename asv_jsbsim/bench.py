"""Benchmarks (``asv-jsbsim bench``): how fast the loop, the studies and the telemetry run.

One function per study, each returning a plain dict (JSON-ready; unmeasured values are None):

* :func:`bench_loop` — the JSBSim closed loop against bare ``fdm.run()`` on the same aircraft and
  dt (the physical limit of a loop closed outside JSBSim), for LADRC and LADRC-PPC, with and
  without recording, and with the controller sampling every k JSBSim frames.
* :func:`bench_reduced` — the vectorised reduced model: runs·steps/s for N runs at once, and the
  wall time of the Case 3 study per controller (:func:`asv_jsbsim.montecarlo.run_study`, the code
  ``asv-jsbsim montecarlo case3_montecarlo`` runs).
* :func:`bench_jsbsim_mc` — a JSBSim Monte Carlo study with 1 and 2 workers against the lower
  bound N × (one run's bare JSBSim time) / workers.
* :func:`bench_telemetry` — a recorded JSBSim run with Rerun logging (saved to a .rrd) and without.
* :func:`bench_memory` — peak RSS of studies, each in a fresh Python process, at two N.

Timings are wall-clock (``time.perf_counter``), best (minimum) of several repeats, measured in
this process with the garbage collector on, as in a real run. Only public APIs of the other
modules are used, so the numbers follow whatever those modules do. See docs/benchmarks.md.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from . import __version__

FORMAT = "asv-jsbsim-bench/1"
STUDIES = ("loop", "reduced", "jsbsim_mc", "telemetry", "memory")
#: Controllers of the loop study (both fly the paper's Case 1 gains: ωo = 40, ωc = 10).
LOOP_CONTROLLERS = ("ladrc", "ladrc_ppc")
#: The reduced-model throughput and the Case 3 study use this shipped scenario.
CASE3 = "case3_montecarlo"
#: RSS growth allowed beyond the in-memory result rows (allocator arenas, caches).
MEMORY_SLACK_MB = 8.0

Progress = Callable[[str], None]


@dataclass(frozen=True)
class BenchConfig:
    """Sizes of every study (:data:`FULL` and :data:`QUICK`)."""

    quick: bool
    loop_duration_s: float  # simulated seconds per loop measurement (dt = 1 ms)
    loop_repeats: int
    decimations: tuple[int, ...]  # JSBSim frames per controller sample (besides 1)
    reduced_ns: tuple[int, ...]  # vectorised batch sizes
    reduced_duration_s: float
    reduced_repeats: int
    study_runs: int  # Case 3 reduced study, runs per controller
    study_repeats: int
    mc_runs: int  # JSBSim Monte Carlo study
    mc_duration_s: float
    mc_repeats: int
    telemetry_duration_s: float
    telemetry_repeats: int
    mem_reduced_runs: tuple[int, int]  # (small N, large N)
    mem_jsbsim_runs: tuple[int, int]
    mem_jsbsim_duration_s: float


FULL = BenchConfig(
    quick=False, loop_duration_s=4.0, loop_repeats=5, decimations=(2, 5, 10),
    reduced_ns=(1, 100, 1000, 10000), reduced_duration_s=1.0, reduced_repeats=3,
    study_runs=1000, study_repeats=3, mc_runs=32, mc_duration_s=4.0, mc_repeats=2,
    telemetry_duration_s=4.0, telemetry_repeats=3,
    mem_reduced_runs=(250, 1000), mem_jsbsim_runs=(20, 80), mem_jsbsim_duration_s=1.0)

QUICK = BenchConfig(
    quick=True, loop_duration_s=1.0, loop_repeats=2, decimations=(2, 5, 10),
    reduced_ns=(1, 100, 1000, 10000), reduced_duration_s=0.1, reduced_repeats=2,
    study_runs=100, study_repeats=1, mc_runs=4, mc_duration_s=1.0, mc_repeats=1,
    telemetry_duration_s=1.0, telemetry_repeats=2,
    mem_reduced_runs=(25, 100), mem_jsbsim_runs=(3, 9), mem_jsbsim_duration_s=0.5)


@dataclass(frozen=True)
class Target:
    """A headline measurement and its target (from the issue)."""

    key: str
    op: str  # ">=" or "<="
    value: float
    text: str

    def met(self, measured: float | None) -> bool | None:
        if measured is None:
            return None
        return measured >= self.value if self.op == ">=" else measured <= self.value


TARGETS = (
    Target("loop_rate_over_bare_rate", ">=", 0.8,
           "closed loop (LADRC-PPC, record off, h = dt) >= 0.8 x bare fdm.run() rate"),
    Target("reduced_mc_1000_wall_s", "<=", 1.0,
           "1000-run Case 3 reduced study <= 1 s per controller (worst controller)"),
    Target("jsbsim_mc_efficiency_2_workers", ">=", 1 / 1.3,
           "JSBSim study, 2 workers, within 1.3 x of N x bare run / workers"),
    Target("telemetry_overhead_ratio", "<=", 1.1,
           "Rerun logging on / off <= 1.1"),
    Target("memory_growth_beyond_results_mb", "<=", MEMORY_SLACK_MB,
           f"RSS growth with N minus the result rows <= {MEMORY_SLACK_MB:g} MB (worst study)"),
)


# -- helpers ----------------------------------------------------------------------------------
def _now() -> float:
    return time.perf_counter()


def _cpu() -> float:
    return time.process_time()


def _best(xs: Iterable[float]) -> float:
    return min(xs)


Timing = tuple[float, float]  # (wall s, CPU s of this process)


def _wall(xs: Iterable[Timing]) -> float:
    """Best wall time of several (wall, cpu) measurements."""
    return min(w for w, _ in xs)


def _cpu_best(xs: Iterable[Timing]) -> float:
    """Best CPU time of several (wall, cpu) measurements."""
    return min(c for _, c in xs)


def clean(obj: Any) -> Any:
    """JSON-ready copy: NumPy scalars to Python, non-finite floats to None, tuples to lists."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [clean(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, str | bytes):  # NumPy scalar
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or b == 0:
        return None
    return a / b


def _say(progress: Progress | None, msg: str) -> None:
    if progress is not None:
        progress(msg)


def _case3():
    from .runner import find_scenario
    from .scenario import load_scenario

    return load_scenario(find_scenario(CASE3))


def _quiet() -> None:
    from .montecarlo import quiet_jsbsim

    quiet_jsbsim()


def machine_info() -> dict:
    """Platform, CPU, load, versions and the git commit of the checkout (if any)."""
    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS
        usable = os.cpu_count()
    versions = {"python": platform.python_version(), "asv_jsbsim": __version__}
    for mod, key in (("jsbsim", "jsbsim"), ("numpy", "numpy"), ("rerun", "rerun_sdk")):
        try:
            versions[key] = __import__(mod).__version__
        except Exception:  # a missing or broken package is reported, not fatal
            versions[key] = None
    commit = None
    root = Path(__file__).resolve().parent.parent
    with contextlib.suppress(OSError, subprocess.SubprocessError):
        r = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                           capture_output=True, text=True, timeout=5, check=False)
        if r.returncode == 0:
            commit = r.stdout.strip()
            d = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=5, check=False)
            if d.returncode == 0 and d.stdout.strip():
                commit += "+modified"
    return {
        "platform": platform.platform(), "cpu": cpu, "cpu_count": os.cpu_count(),
        "cpus_usable": usable, "loadavg": [round(x, 2) for x in os.getloadavg()],
        "memory_total_mb": _mem_total_mb(), "versions": versions, "commit": commit,
    }


def _machine_busy_s() -> float | None:
    """CPU seconds all processes of this (virtual) machine have used since boot (/proc/stat)."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        f = Path("/proc/stat").read_text().splitlines()[0].split()
        user, nice, system, _idle, _iowait, irq, softirq = (int(x) for x in f[1:8])
        return (user + nice + system + irq + softirq) / os.sysconf("SC_CLK_TCK")
    return None


def _own_cpu_s() -> float:
    """CPU seconds of this process and of its waited-for children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _cpu_load(busy0: float | None, own0: float, wall: float) -> dict:
    """Cores in use on the machine during ``wall`` seconds, by this bench and by others."""
    busy1 = _machine_busy_s()
    if busy0 is None or busy1 is None or wall <= 0:
        return {"machine_busy_cores": None, "this_process_cores": None, "other_cores": None}
    busy = (busy1 - busy0) / wall
    own = (_own_cpu_s() - own0) / wall
    return {"machine_busy_cores": busy, "this_process_cores": own,
            "other_cores": max(busy - own, 0.0)}


def _mem_total_mb() -> float | None:
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 1024, 1)
    return None


# -- 1. loop overhead -------------------------------------------------------------------------
def _controller(name: str, plant):
    """The shipped defaults, with the plant's b0 and fin limits (as ``run`` builds them)."""
    from .controllers import LADRC, LADRCPPC

    if name == "ladrc":
        return LADRC(b0=plant.b0, h=plant.h, name=name)
    return LADRCPPC(b0=plant.b0, h=plant.h, name=name, limits=plant.actuator_limits())


def _time_reset(plant) -> Timing:
    """A reset that rebuilds and trims the FDM (the plant is moved first: an untouched plant's
    reset is free, see JSBSimPlant.reset)."""
    plant.step(0.0)
    t0, c0 = _now(), _cpu()
    plant.reset()
    return _now() - t0, _cpu() - c0


def _time_bare(plant, frames: int) -> Timing:
    """``frames`` bare ``fdm.run()`` calls on the freshly trimmed FDM of ``plant``."""
    plant.reset()
    run = plant.fdm.run
    t0, c0 = _now(), _cpu()
    for _ in range(frames):
        run()
    return _now() - t0, _cpu() - c0


class _Timed:
    """Wraps a bound method; accumulates the time spent inside it (for the loop breakdown)."""

    def __init__(self, fn: Callable) -> None:
        self.fn, self.total, self.calls = fn, 0.0, 0

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        t0 = _now()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.total += _now() - t0
            self.calls += 1


def _instrumented_run(plant, ctrl, cmd, dur: float) -> dict[str, float | None]:
    """Seconds spent in ``plant.step``, ``controller.update`` and ``controller.telemetry`` during
    one ``simulate`` (record off), by shadowing those methods on the instances; None for a method
    that simulate() did not call through the instance."""
    from .simulation import simulate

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
    from .commands import Step
    from .jsbsim_plant import JSBSimPlant
    from .simulation import simulate

    _quiet()
    dt = 1e-3
    dur = cfg.loop_duration_s
    frames = round(dur / dt)
    cmd = Step(amplitude_deg=1.0)
    plants = {1: JSBSimPlant(h=dt, dt=dt)}
    for k in cfg.decimations:
        plants[k] = JSBSimPlant(h=k * dt, dt=dt)
    p1 = plants[1]
    cases = [(c, rec, 1) for c in LOOP_CONTROLLERS for rec in (True, False)]
    cases += [("ladrc_ppc", False, k) for k in cfg.decimations]
    times: dict[tuple, list[Timing]] = {c: [] for c in cases}
    reset_s: dict[int, list[Timing]] = {k: [] for k in plants}
    bare_s: list[Timing] = []
    parts: dict[str, list[float]] = {}
    status: set[str] = set()
    for rep in range(cfg.loop_repeats):
        _say(progress, f"loop: repeat {rep + 1}/{cfg.loop_repeats}")
        for k, p in plants.items():
            reset_s[k].append(_time_reset(p))
        bare_s.append(_time_bare(p1, frames))
        for case in cases:
            name, rec, k = case
            p = plants[k]
            ctrl = _controller(name, p)
            p.step(0.0)  # so that simulate()'s reset rebuilds, as the subtracted reset did
            t0, c0 = _now(), _cpu()
            res = simulate(p, ctrl, cmd, dur, record=rec)
            times[case].append((_now() - t0, _cpu() - c0))
            status.update(res.status)
        inner = _instrumented_run(p1, _controller("ladrc_ppc", p1), cmd, dur)
        for key, val in inner.items():
            if val is not None:
                parts.setdefault(key, []).append(val)

    bare, bare_cpu = _wall(bare_s), _cpu_best(bare_s)
    resets = {k: _wall(v) for k, v in reset_s.items()}
    rows = []
    for case in cases:
        name, rec, k = case
        loop = max(_wall(times[case]) - resets[k], 1e-12)
        loop_cpu = max(_cpu_best(times[case]) - _cpu_best(reset_s[k]), 1e-12)
        rows.append({"controller": name, "record": rec, "frames_per_sample": k, "h_s": k * dt,
                     "simulate_wall_s": _wall(times[case]), "loop_s": loop,
                     "us_per_frame": loop / frames * 1e6,
                     "us_per_sample": loop / (frames // k) * 1e6,
                     "rate_over_bare": bare / loop, "rate_over_bare_cpu": bare_cpu / loop_cpu})
    head = next(r for r in rows if r["controller"] == "ladrc_ppc" and not r["record"]
                and r["frames_per_sample"] == 1)
    us = lambda x: None if x is None else x / frames * 1e6  # noqa: E731
    bd: dict[str, float | None] = {"fdm_run": us(bare)}
    for key in ("plant_step", "controller_update", "controller_telemetry"):
        bd[key] = us(_best(parts[key])) if key in parts else None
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


# -- 2. reduced model -------------------------------------------------------------------------
def bench_reduced(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """Vectorised reduced-model throughput, and the Case 3 study wall time per controller.

    Throughput: ``simulate`` (record off) of LADRC-PPC on the Case 3 plant with N runs at
    once; runs·steps/s = N × samples / wall (plant built once; the time includes its reset).
    Study: :func:`~asv_jsbsim.montecarlo.run_study` of Case 3 (dispersions, 4 s, h = 1 ms) with
    ``cfg.study_runs`` runs, one controller at a time, in this process (results.jsonl to a
    temporary folder; no report or figures), best of ``cfg.study_repeats``.
    """
    from .montecarlo import run_study
    from .runner import build_controller, build_plant
    from .simulation import simulate

    sc = _case3()
    h = sc.sample_period_s
    steps = round(cfg.reduced_duration_s / h)
    thr = []
    for n in cfg.reduced_ns:
        _say(progress, f"reduced: throughput N = {n}")
        p = build_plant(sc, "reduced", n_runs=n)
        ctrl = build_controller("ladrc_ppc", sc.controllers["ladrc_ppc"], p, h)
        ts = []
        for _ in range(cfg.reduced_repeats):
            t0 = _now()
            simulate(p, ctrl, sc.command, cfg.reduced_duration_s, record=False)
            ts.append(_now() - t0)
        t = _best(ts)
        thr.append({"n_runs": n, "steps": steps, "wall_s": t, "us_per_step": t / steps * 1e6,
                    "runs_steps_per_s": n * steps / t})
    runs_t: dict[str, list[Timing]] = {name: [] for name in sc.controllers}
    failed: dict[str, int] = {}
    with tempfile.TemporaryDirectory(prefix="asv-bench-") as tmp:
        for rep in range(cfg.study_repeats):  # controllers interleaved within each repeat
            for name in sc.controllers:
                _say(progress, f"reduced: Case 3 study, {cfg.study_runs} runs, {name} "
                     f"(repeat {rep + 1}/{cfg.study_repeats})")
                t0, c0 = _now(), _cpu()
                res = run_study(sc, Path(tmp) / f"{name}-{rep}", plant="reduced",
                                runs=cfg.study_runs, controllers=[name], workers=1)
                runs_t[name].append((_now() - t0, _cpu() - c0))
                failed[name] = res.summary["failed"]
    study = {name: _wall(v) for name, v in runs_t.items()}
    study_cpu = {name: _cpu_best(v) for name, v in runs_t.items()}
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


# -- 3. Monte Carlo on JSBSim -----------------------------------------------------------------
def warm_worker(hold_s: float = 0.0) -> int:
    """Pool warm-up task: import and build a JSBSim plant once (then hold, so that every worker
    of the pool gets one task); returns the worker's pid."""
    from .jsbsim_plant import JSBSimPlant

    _quiet()
    JSBSimPlant()
    time.sleep(hold_s)
    return os.getpid()


def bench_jsbsim_mc(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """A JSBSim Case 3 study (LADRC-PPC) with 1 and 2 workers against its lower bound.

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
    from . import montecarlo as mc
    from .runner import build_plant

    _quiet()
    sc = _case3().model_copy(update={"duration_s": cfg.mc_duration_s})
    n = cfg.mc_runs
    _say(progress, "jsbsim_mc: bare run time")
    plant = build_plant(sc, "jsbsim")
    frames = round(sc.duration_s / plant.dt)
    bares: list[float] = []

    def time_bare_run() -> None:  # cheap: measured again before every timed study
        r = _time_reset(plant)
        bares.append(r[0] + _time_bare(plant, frames)[0])

    for _ in range(3):
        time_bare_run()
    times: dict[str, list[float]] = {"1_worker": [], "2_workers_cold": [], "2_workers_warm": []}
    failed = 0
    with tempfile.TemporaryDirectory(prefix="asv-bench-") as tmp, mc.process_pool(2) as pool:
        t0 = _now()
        pids = {f.result() for f in [pool.submit(warm_worker, 0.3) for _ in range(2)]}
        pool_start = _now() - t0

        def study(label: str, rep: int, **kw) -> None:
            nonlocal failed
            time_bare_run()
            _say(progress, f"jsbsim_mc: {n} runs, {label.replace('_', ' ')} "
                 f"(repeat {rep + 1}/{cfg.mc_repeats})")
            t0 = _now()
            res = mc.run_study(sc, Path(tmp) / f"{label}-{rep}", plant="jsbsim", runs=n,
                               controllers=["ladrc_ppc"], **kw)
            times[label].append(_now() - t0)
            failed += res.summary["failed"]

        for rep in range(cfg.mc_repeats):  # interleaved, best of the repeats
            study("1_worker", rep, workers=1)
            study("2_workers_cold", rep, workers=2)
            study("2_workers_warm", rep, executor=pool)
    measured = {k: _best(v) for k, v in times.items()}
    bare = _best(bares)
    lb = {"1_worker": n * bare, "2_workers_cold": n * bare / 2, "2_workers_warm": n * bare / 2}
    eff = {k: lb[k] / measured[k] for k in measured}
    rate = {k: n / v for k, v in measured.items()}
    return {
        "scenario": sc.name, "controller": "ladrc_ppc", "runs": n,
        "duration_s": sc.duration_s, "frames_per_run": frames,
        "repeats": cfg.mc_repeats, "bare_run_s": bare, "lower_bound_s": lb,
        "measured_s": measured, "measured_all_s": times,
        "runs_per_s": rate, "efficiency": eff,
        "scaling_efficiency_2_workers": rate["2_workers_warm"] / (2 * rate["1_worker"]),
        "warm_pool_start_s": pool_start, "warm_pool_workers": len(pids),
        "failed_runs": failed,
        "jsbsim_mc_efficiency_2_workers": eff["2_workers_warm"],
        "jsbsim_mc_efficiency_2_workers_cold": eff["2_workers_cold"],
        "jsbsim_mc_efficiency_1_worker": eff["1_worker"],
    }


# -- 4. telemetry -----------------------------------------------------------------------------
def bench_telemetry(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """A recorded JSBSim run (LADRC-PPC, h = dt = 1 ms) with and without Rerun logging.

    Off: ``simulate(record=True)``. On: ``Telemetry("save=<tmp>.rrd")`` + the same
    ``simulate`` with its observer + ``close()`` (which flushes the recording to disk). The two
    alternate in each repeat; ratio = best on / best off.
    """
    try:
        from .telemetry import Telemetry
    except ImportError as err:
        return {"error": f"telemetry unavailable: {err}", "telemetry_overhead_ratio": None}
    from .commands import Step
    from .jsbsim_plant import JSBSimPlant
    from .simulation import simulate

    _quiet()
    plant = JSBSimPlant()
    cmd = Step(amplitude_deg=1.0)

    def measure(dur: float, repeats: int, tmp: str) -> dict:
        off, on, sizes, setup, close = [], [], [], [], []
        for rep in range(repeats):
            _say(progress, f"telemetry: {dur:g} s runs, repeat {rep + 1}/{repeats}")
            t0 = _now()
            simulate(plant, _controller("ladrc_ppc", plant), cmd, dur, record=True)
            off.append(_now() - t0)
            path = Path(tmp) / f"bench{dur:g}-{rep}.rrd"
            t0 = _now()
            tel = Telemetry(f"save={path}", recording_name="bench")
            t1 = _now()
            simulate(plant, _controller("ladrc_ppc", plant), cmd, dur, record=True,
                     observers=[tel.observer("ladrc_ppc")])
            t2 = _now()
            tel.close()
            t3 = _now()
            on.append(t3 - t0)
            setup.append(t1 - t0)
            close.append(t3 - t2)
            sizes.append(path.stat().st_size if path.exists() else None)
        return {"duration_s": dur, "samples": round(dur / plant.h), "off_s": _best(off),
                "on_s": _best(on), "on_create_s": _best(setup), "on_close_s": _best(close),
                "rrd_bytes": sizes[-1], "ratio": _best(on) / _best(off)}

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


# -- 5. memory --------------------------------------------------------------------------------
def _deep_size(obj: Any, seen: set[int] | None = None) -> int:
    """Approximate in-memory size of nested dicts/lists/scalars (bytes)."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return 0
    seen.add(id(obj))
    size = sys.getsizeof(obj)
    if isinstance(obj, dict):
        size += sum(_deep_size(k, seen) + _deep_size(v, seen) for k, v in obj.items())
    elif isinstance(obj, list | tuple | set):
        size += sum(_deep_size(v, seen) for v in obj)
    return size


def peak_rss_mb() -> float:
    """This process's peak resident set size (MB).

    Linux: ``VmHWM`` of /proc/self/status, the high-water mark of this process image.
    ``getrusage(RUSAGE_SELF).ru_maxrss`` is not used there: it keeps the maximum across
    ``execve``, and a child started by ``subprocess`` (vfork + exec) reports the parent's peak.
    Elsewhere ``ru_maxrss`` (bytes on macOS, KiB on the BSDs).
    """
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024 / (1024 if sys.platform == "darwin" else 1)


def memory_child(spec_json: str) -> None:
    """Entry point of a fresh process: run one study and write its peak RSS as JSON.

    ``spec``: ``{"kind": "idle" | "reduced" | "jsbsim", "runs": N, "duration_s": T,
    "out": PATH}``. Idle imports the package, JSBSim and NumPy and loads the scenario only.
    """
    spec = json.loads(spec_json)
    from . import montecarlo as mc

    mc.quiet_jsbsim()
    import jsbsim  # noqa: F401 - part of the idle baseline
    import numpy  # noqa: F401

    from . import jsbsim_plant, runner  # noqa: F401

    sc = _case3()
    out: dict[str, Any] = {"kind": spec["kind"], "runs": spec.get("runs", 0)}
    if spec["kind"] != "idle":
        if spec.get("duration_s"):
            sc = sc.model_copy(update={"duration_s": spec["duration_s"]})
        names = list(sc.controllers) if spec["kind"] == "reduced" else ["ladrc_ppc"]
        with tempfile.TemporaryDirectory(prefix="asv-bench-") as tmp:
            t0 = _now()
            res = mc.run_study(sc, tmp, plant=spec["kind"], runs=spec["runs"],
                               controllers=names, workers=1)
            out["wall_s"] = _now() - t0
        out["controllers"] = names
        out["rows"] = len(res.rows)
        out["rows_mb"] = _deep_size(res.rows) / 2**20
        out["failed_runs"] = res.summary["failed"]
    out["peak_rss_mb"] = peak_rss_mb()
    Path(spec["out"]).write_text(json.dumps(out))


def _child(spec: dict, timeout_s: float = 300.0) -> dict:
    with tempfile.TemporaryDirectory(prefix="asv-bench-") as tmp:
        out = Path(tmp) / "child.json"
        code = ("import sys; from asv_jsbsim.bench import memory_child; "
                "memory_child(sys.argv[1])")
        r = subprocess.run([sys.executable, "-c", code, json.dumps({**spec, "out": str(out)})],
                           capture_output=True, text=True, timeout=timeout_s, check=False)
        if r.returncode != 0 or not out.exists():
            tail = "\n".join((r.stderr or r.stdout).strip().splitlines()[-5:])
            raise RuntimeError(f"memory child {spec['kind']} failed (rc {r.returncode}): {tail}")
        return json.loads(out.read_text())


def bench_memory(cfg: BenchConfig = FULL, progress: Progress | None = None) -> dict:
    """Peak RSS (:func:`peak_rss_mb`) of studies, each in a fresh process, at a small and a large N.

    Reduced: the Case 3 study with all three controllers (what ``asv-jsbsim montecarlo
    case3_montecarlo`` runs, without report/figures), one vectorised chunk. JSBSim: the Case 3
    study, LADRC-PPC, in-process (workers = 1), of ``mem_jsbsim_duration_s``. Growth beyond the
    results = (RSS at large N − RSS at small N) − (size of the extra result rows held in
    memory); it must stay within :data:`MEMORY_SLACK_MB` (allocator noise).
    """
    _say(progress, "memory: idle process")
    idle = _child({"kind": "idle"})
    studies = {}
    for kind, (n_small, n_big), dur in (
            ("reduced", cfg.mem_reduced_runs, None),
            ("jsbsim", cfg.mem_jsbsim_runs, cfg.mem_jsbsim_duration_s)):
        res = {}
        for n in (n_small, n_big):
            _say(progress, f"memory: {kind} study, {n} runs (fresh process)")
            res[n] = _child({"kind": kind, "runs": n, "duration_s": dur})
        small, big = res[n_small], res[n_big]
        growth = big["peak_rss_mb"] - small["peak_rss_mb"]
        rows_growth = big["rows_mb"] - small["rows_mb"]
        studies[kind] = {
            "duration_s": dur or _case3().duration_s, "controllers": big["controllers"],
            "runs_small": n_small, "runs_large": n_big,
            "peak_rss_mb_small": small["peak_rss_mb"], "peak_rss_mb_large": big["peak_rss_mb"],
            "wall_s_small": small["wall_s"], "wall_s_large": big["wall_s"],
            "rss_growth_mb": growth, "rows_mb_large": big["rows_mb"],
            "rows_growth_mb": rows_growth,
            "growth_beyond_results_mb": growth - rows_growth,
            "growth_kib_per_run": growth * 1024 / (n_big - n_small),
            "rows_kib_per_run": big["rows_mb"] * 1024 / big["rows"],
            "over_idle_mb": big["peak_rss_mb"] - idle["peak_rss_mb"],
            "peak_rss_mb_1000_extrapolated": (small["peak_rss_mb"] + max(growth, 0.0)
                                              * (1000 - n_small) / (n_big - n_small)),
        }
    worst = max(s["growth_beyond_results_mb"] for s in studies.values())
    return {
        "idle_peak_rss_mb": idle["peak_rss_mb"],
        "studies": studies,
        "peak_rss_mb": {"idle_import": idle["peak_rss_mb"],
                        "reduced_mc": studies["reduced"]["peak_rss_mb_large"],
                        "jsbsim_mc": studies["jsbsim"]["peak_rss_mb_large"]},
        "peak_rss_runs": {"reduced_mc": cfg.mem_reduced_runs[1],
                          "jsbsim_mc": cfg.mem_jsbsim_runs[1]},
        "memory_growth_beyond_results_mb": worst,
    }


# -- all together -----------------------------------------------------------------------------
BENCHES: dict[str, Callable[[BenchConfig, Progress | None], dict]] = {
    "loop": bench_loop, "reduced": bench_reduced, "jsbsim_mc": bench_jsbsim_mc,
    "telemetry": bench_telemetry, "memory": bench_memory,
}
#: Headline key → the study that measures it.
HEADLINE_OF = {"loop_rate_over_bare_rate": "loop", "reduced_mc_1000_wall_s": "reduced",
               "jsbsim_mc_efficiency_2_workers": "jsbsim_mc",
               "telemetry_overhead_ratio": "telemetry",
               "memory_growth_beyond_results_mb": "memory"}


def run_benchmarks(cfg: BenchConfig = FULL, only: Iterable[str] | None = None,
                   progress: Progress | None = None) -> dict:
    """Run the studies (all, or ``only``) and return the report (JSON-ready, see module doc).

    A study that raises is recorded as ``{"error": ...}`` and its headline is None.
    """
    chosen = list(only or STUDIES)
    unknown = [s for s in chosen if s not in BENCHES]
    if unknown:
        raise ValueError(f"unknown benchmark {unknown}; known: {', '.join(STUDIES)}")
    t_start = _now()
    report: dict[str, Any] = {
        "format": FORMAT, "mode": "quick" if cfg.quick else "full",
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "machine": machine_info(),
        "config": asdict(cfg), "studies": {},
    }
    for name in STUDIES:
        if name not in chosen:
            continue
        t0, busy0, own0 = _now(), _machine_busy_s(), _own_cpu_s()
        try:
            res = BENCHES[name](cfg, progress)
        except Exception as err:  # the bench reports the failure and goes on
            res = {"error": f"{type(err).__name__}: {err}"}
            _say(progress, f"{name}: FAILED: {res['error']}")
        res["bench_wall_s"] = _now() - t0
        res["cpu_load"] = _cpu_load(busy0, own0, res["bench_wall_s"])
        if name == "jsbsim_mc":  # its pool workers are the forkserver's children, not ours
            res["cpu_load"]["other_cores"] = None
        report["studies"][name] = res
    st = report["studies"]
    for key, study in HEADLINE_OF.items():
        report[key] = st.get(study, {}).get(key)
    report["peak_rss_mb"] = st.get("memory", {}).get("peak_rss_mb", {
        "idle_import": None, "reduced_mc": None, "jsbsim_mc": None})
    report["targets"] = {
        t.key: {"op": t.op, "target": t.value, "measured": report[t.key],
                "met": t.met(report[t.key]), "description": t.text} for t in TARGETS}
    report["wall_s"] = _now() - t_start
    report["machine"]["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    return clean(report)


# -- text report ------------------------------------------------------------------------------
def _f(x: Any, fmt: str = ".3g") -> str:
    return "n/a" if x is None else format(x, fmt)


def _table(header: list[str], rows: list[list[str]], indent: str = "  ") -> str:
    w = [max(len(c) for c in col) for col in zip(header, *rows, strict=True)]
    line = lambda r: indent + "  ".join(c.ljust(n) for c, n in zip(r, w, strict=True)).rstrip()  # noqa: E731
    return "\n".join([line(header), line(["-" * n for n in w])] + [line(r) for r in rows])


def _met(m: bool | None) -> str:
    return {True: "met", False: "NOT met", None: "not measured"}[m]


def format_report(rep: dict) -> str:
    """The human-readable bench output: machine, each study, then targets vs measurements."""
    m = rep["machine"]
    v = m["versions"]
    out = [
        f"asv-jsbsim bench ({rep['mode']}), {rep['created']}, commit {m['commit'] or 'n/a'}",
        f"machine: {m['platform']}; {m['cpu']}; {m['cpu_count']} CPUs "
        f"({m['cpus_usable']} usable); {_f(m['memory_total_mb'], '.0f')} MB RAM; "
        f"load average at start {' '.join(str(x) for x in m['loadavg'])}",
        f"versions: python {v['python']}, jsbsim {v['jsbsim']}, numpy {v['numpy']}, "
        f"rerun-sdk {v['rerun_sdk']}, asv-jsbsim {v['asv_jsbsim']}",
        "timings: wall clock, best of the repeats; ratios > 1 mean faster than the reference",
    ]
    st = rep["studies"]
    for name in STUDIES:
        if name not in st:
            continue
        s = st[name]
        out.append("")
        if "error" in s:
            out.append(f"{name}: FAILED: {s['error']}")
            continue
        out.append(globals()[f"_fmt_{name}"](s))
    out += ["", "Targets (issue 9)"]
    rows = []
    for t in TARGETS:
        r = rep["targets"][t.key]
        rows.append([t.key, _f(r["measured"]), f"{t.op} {t.value:.3g}", _met(r["met"]),
                     t.text])
    out.append(_table(["measurement", "value", "target", "status", "meaning"], rows))
    rss = ", ".join(f"{k} {_f(x, '.0f')} MB" for k, x in rep["peak_rss_mb"].items())
    out.append(f"  peak RSS: {rss}")
    loads = []
    for name in STUDIES:
        cl = st.get(name, {}).get("cpu_load", {})
        if cl.get("other_cores") is not None:
            loads.append(f"{name} {cl['other_cores']:.2f}")
        elif cl.get("machine_busy_cores") is not None:
            loads.append(f"{name} n/a (machine {cl['machine_busy_cores']:.2f} incl. workers)")
    if loads:
        out.append(f"  CPU cores used by other processes during each study (of "
                   f"{m['cpu_count']}): {', '.join(loads)}")
    end = " ".join(str(x) for x in m.get("loadavg_end", []))
    out.append(f"\nbench wall time {rep['wall_s']:.1f} s; load average at the end {end} "
               f"(a load near the CPU count means other work shared the cores)")
    return "\n".join(out)


def _fmt_loop(s: dict) -> str:
    rows = [[r["controller"], "on" if r["record"] else "off", str(r["frames_per_sample"]),
             _f(r["us_per_frame"], ".1f"), _f(r["us_per_sample"], ".1f"),
             _f(r["rate_over_bare"], ".3f")] for r in s["cases"]]
    b = s["breakdown_us_per_sample"]
    return "\n".join([
        f"1. Loop overhead: JSBSim closed loop vs bare fdm.run() ({s['aircraft']}, "
        f"dt = {s['dt_s'] * 1e3:g} ms, {s['frames']} frames, best of {s['repeats']})",
        f"  bare fdm.run(): {s['bare_us_per_frame']:.2f} us/frame "
        f"({s['bare_frames_per_s']:.0f} frames/s, the limit of any outside loop); "
        f"plant.reset() (FDM + trim) {s['reset_ms']:.1f} ms, subtracted from each loop time",
        _table(["controller", "record", "frames/sample", "us/frame", "us/sample",
                "rate/bare"], rows),
        f"  where a sample goes (LADRC-PPC, record off, h = dt; us): fdm.run "
        f"{_f(b['fdm_run'], '.1f')} + rest of plant.step {_f(b['plant_wrapper'], '.1f')} + "
        f"controller.update {_f(b['controller_update'], '.1f')} + controller.telemetry "
        f"{_f(b['controller_telemetry'], '.1f')} + simulate() itself "
        f"{_f(b['simulate_rest'], '.1f')}",
        f"  headline loop_rate_over_bare_rate = {s['loop_rate_over_bare_rate']:.3f} "
        f"({s['headline']}); the same by CPU time of this process (insensitive to other "
        f"load): {_f(s.get('loop_rate_over_bare_rate_cpu'), '.3f')}; run status "
        f"{', '.join(s['status'])}",
    ])


def _fmt_reduced(s: dict) -> str:
    rows = [[str(r["n_runs"]), str(r["steps"]), _f(r["wall_s"], ".3f"),
             _f(r["us_per_step"], ".1f"), _f(r["runs_steps_per_s"], ".3g")]
            for r in s["throughput"]]
    st = s["study"]
    srows = [[n, _f(t, ".3f"), _f(st["cpu_s"][n], ".3f"), _f(st["runs_steps_per_s"][n], ".3g"),
              str(st["failed_runs"][n])] for n, t in st["wall_s"].items()]
    return "\n".join([
        f"2. Reduced model (vectorised, {s['controller']}, record off, h = "
        f"{s['h_s'] * 1e3:g} ms)",
        _table(["N runs", "steps", "wall s", "us/step", "runs*steps/s"], rows),
        f"  Case 3 study ({s['scenario']}: {st['runs']} runs x {st['duration_s']:g} s per "
        f"controller, run_study in this process, best of {st['repeats']}):",
        _table(["controller", "wall s", "CPU s", "runs*steps/s", "failed runs"], srows),
        "  (CPU s: this process's CPU time in the best repeat; wall well above it means other "
        "work shared the core)",
    ] + ([] if s["reduced_mc_1000_wall_s"] is not None else
         [f"  (quick mode: {st['runs']} runs, not the 1000 of the target)"]))


def _fmt_jsbsim_mc(s: dict) -> str:
    rows = [[k.replace("_", " "), _f(s["measured_s"][k], ".2f"), _f(s["lower_bound_s"][k], ".2f"),
             _f(s["runs_per_s"][k], ".2f"), _f(s["efficiency"][k], ".3f")]
            for k in s["measured_s"]]
    return "\n".join([
        f"3. Monte Carlo on JSBSim ({s['scenario']}, {s['controller']}, {s['runs']} runs x "
        f"{s['duration_s']:g} s)",
        f"  bare run (reset/trim + {s['frames_per_run']} fdm.run(), no controller) "
        f"{s['bare_run_s'] * 1e3:.1f} ms; lower bound = N x bare / workers",
        _table(["workers", "measured s", "lower bound s", "runs/s", "efficiency"], rows),
        f"  best of {s['repeats']}; cold = run_study(workers=2) starts its own pool (as the "
        f"CLI); warm = a pre-started pool ({s['warm_pool_start_s']:.2f} s to start, "
        f"{s['warm_pool_workers']} workers)",
        f"  scaling efficiency 2 workers (warm) vs 1: {s['scaling_efficiency_2_workers']:.3f}",
    ])


def _fmt_telemetry(s: dict) -> str:
    return "\n".join([
        f"4. Telemetry ({s['plant']}, {s['controller']}, {s['samples']} samples, record on, "
        f"Rerun sink: {s['sink']}, best of {s['repeats']})",
        f"  off {s['off_s']:.3f} s, on {s['on_s']:.3f} s (of which Telemetry() "
        f"{s['on_create_s']:.3f} s and close() {s['on_close_s']:.3f} s), ratio "
        f"{s['telemetry_overhead_ratio']:.3f}; .rrd {_f(s['rrd_bytes'], '.3g')} bytes",
        f"  a {s['long_run']['duration_s']:g} s run: off {s['long_run']['off_s']:.3f} s, on "
        f"{s['long_run']['on_s']:.3f} s, ratio {s['long_run']['ratio']:.3f}",
        f"  extra wall time = {s['fixed_s'] * 1e3:.1f} ms fixed (open, blueprint, close) + "
        f"{s['per_sample_us']:.2f} us per sample (Rerun encoding ~25 series)",
    ])


def _fmt_memory(s: dict) -> str:
    rows = []
    for kind, m in s["studies"].items():
        rows.append([kind, f"{m['runs_small']} -> {m['runs_large']}",
                     f"{m['peak_rss_mb_small']:.1f} -> {m['peak_rss_mb_large']:.1f}",
                     f"{m['rss_growth_mb']:+.2f}", f"{m['rows_growth_mb']:.2f}",
                     f"{m['growth_beyond_results_mb']:+.2f}",
                     f"{m['growth_kib_per_run']:+.1f}"])
    return "\n".join([
        f"5. Memory: peak RSS of studies, each in a fresh process; idle import "
        f"{s['idle_peak_rss_mb']:.1f} MB",
        _table(["study", "runs", "peak RSS MB", "growth MB", "rows MB", "beyond rows MB",
                "KiB/run"], rows),
        f"  reduced: Case 3, all controllers, 4 s; jsbsim: Case 3, LADRC-PPC, "
        f"{s['studies']['jsbsim']['duration_s']:g} s, in-process. A leak would show as "
        "growth beyond the result rows.",
    ])


def config(quick: bool = False, **overrides: Any) -> BenchConfig:
    """:data:`QUICK` or :data:`FULL`, with fields overridden."""
    return replace(QUICK if quick else FULL, **overrides)
