"""Benchmarks (``asv-jsbsim bench``): how fast the loop, the studies and the telemetry run.

One function per study (:mod:`.loop`, :mod:`.studies`, :mod:`.memory`), each returning a plain
dict (JSON-ready; unmeasured values are None):

* ``loop`` — the JSBSim closed loop against bare ``fdm.run()`` on the same aircraft and dt (the
  physical limit of a loop closed outside JSBSim), for LADRC and LADRC-PPC, with and without
  recording, and with the controller sampling every k JSBSim frames.
* ``reduced`` — the vectorised reduced model: runs·steps/s for N runs at once, and the wall time
  of the Case 3 study per controller (the code ``asv-jsbsim montecarlo case3_montecarlo`` runs).
* ``jsbsim_mc`` — a JSBSim Monte Carlo study with 1 and 2 workers against the lower bound
  N × (one run's bare JSBSim time) / workers.
* ``telemetry`` — a recorded JSBSim run with Rerun logging (saved to a .rrd) and without.
* ``memory`` — peak RSS of studies, each in a fresh Python process, at two N.

Timings are wall-clock (``time.perf_counter``), best (minimum) of several repeats, measured in
this process with the garbage collector on, as in a real run. Only public APIs of the other
modules are used, so the numbers follow whatever those modules do. See docs/benchmarks.md.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict
from typing import Any

from ..files import jsonable
from ..provenance import provenance
from .config import FORMAT, FULL, STUDIES, TARGETS, BenchConfig, config
from .inside import bench_inside
from .loop import bench_loop
from .machine import cpu_load, machine_busy_s, machine_info, own_cpu_s
from .memory import bench_memory
from .report import format_report
from .studies import bench_jsbsim_mc, bench_reduced, bench_telemetry
from .timing import Progress, now, say

__all__ = ["BENCHES", "STUDIES", "TARGETS", "config", "format_report", "run_benchmarks"]

BENCHES: dict[str, Callable[[BenchConfig, Progress | None], dict]] = {
    "loop": bench_loop, "reduced": bench_reduced, "jsbsim_mc": bench_jsbsim_mc,
    "telemetry": bench_telemetry, "memory": bench_memory, "inside": bench_inside,
    "jsbsim_mc_inside": lambda cfg, progress: bench_jsbsim_mc(cfg, progress, loop="jsbsim"),
}
#: Headline key → the study that measures it.
HEADLINE_OF = {"loop_rate_over_bare_rate": "loop", "reduced_mc_1000_wall_s": "reduced",
               "jsbsim_mc_efficiency_2_workers": "jsbsim_mc",
               "telemetry_overhead_ratio": "telemetry",
               "memory_growth_beyond_results_mb": "memory",
               "inside_rate_over_bare_rate": "inside",
               "inside_controller_rate_over_bare_rate": "inside",
               "jsbsim_mc_inside_efficiency_2_workers": "jsbsim_mc_inside"}


def run_benchmarks(cfg: BenchConfig = FULL, only: Iterable[str] | None = None,
                   progress: Progress | None = None) -> dict:
    """Run the studies (all, or ``only``) and return the report (JSON-ready, see module doc).

    A study that raises is recorded as ``{"error": ...}`` and its headline is None.
    """
    chosen = list(only or STUDIES)
    unknown = [s for s in chosen if s not in BENCHES]
    if unknown:
        raise ValueError(f"unknown benchmark {unknown}; known: {', '.join(STUDIES)}")
    t_start = now()
    report: dict[str, Any] = {
        "format": FORMAT, "mode": "quick" if cfg.quick else "full",
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "machine": machine_info(),
        "config": asdict(cfg), "studies": {}, "provenance": provenance(),
    }
    for name in STUDIES:
        if name not in chosen:
            continue
        t0, busy0, own0 = now(), machine_busy_s(), own_cpu_s()
        try:
            res = BENCHES[name](cfg, progress)
        except Exception as err:  # the bench reports the failure and goes on
            res = {"error": f"{type(err).__name__}: {err}"}
            say(progress, f"{name}: FAILED: {res['error']}")
        res["bench_wall_s"] = now() - t0
        res["cpu_load"] = cpu_load(busy0, own0, res["bench_wall_s"])
        if name.startswith("jsbsim_mc"):  # its pool workers are the forkserver's children, not ours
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
    report["wall_s"] = now() - t_start
    report["machine"]["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    return jsonable(report)

