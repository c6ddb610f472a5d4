"""The human-readable benchmark report: machine, each study, then targets vs measurements."""

from __future__ import annotations

from typing import Any

from ..output.tables import grid
from .config import STUDIES, TARGETS
from .inside import format_inside

__all__ = ["format_report"]



def _f(x: Any, fmt: str = ".3g") -> str:
    return "n/a" if x is None else format(x, fmt)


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
        *([f"host speed (fixed work, best of 5): a 1e6-iteration Python loop "
           f"{m['host_speed']['python_loop_1e6_ms']:.1f} ms, 2e6 NumPy exp "
           f"{m['host_speed']['numpy_exp_2e6_ms']:.1f} ms (compare absolute times only with "
           "these)"] if m.get("host_speed") else []),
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
        out.append(_FORMATTERS[name](s))
    out += ["", "Targets"]
    rows = []
    for t in TARGETS:
        r = rep["targets"][t.key]
        rows.append([t.key, _f(r["measured"]), f"{t.op} {t.value:.3g}", _met(r["met"]),
                     t.text])
    out.append(grid(["measurement", "value", "target", "status", "meaning"], rows,
                    indent="  "))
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
        grid(["controller", "record", "frames/sample", "us/frame", "us/sample",
                "rate/bare"], rows, indent="  "),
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
        grid(["N runs", "steps", "wall s", "us/step", "runs*steps/s"], rows, indent="  "),
        f"  Case 3 study ({s['scenario']}: {st['runs']} runs x {st['duration_s']:g} s per "
        f"controller, run_study in this process, best of {st['repeats']}):",
        grid(["controller", "wall s", "CPU s", "runs*steps/s", "failed runs"], srows,
             indent="  "),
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
        grid(["workers", "measured s", "lower bound s", "runs/s", "efficiency"], rows,
             indent="  "),
        f"  best of {s['repeats']}; cold = run_study(workers=2) starts its own pool (as the "
        f"CLI); warm = a pre-started pool ({s['warm_pool_start_s']:.2f} s to start, "
        f"{s['warm_pool_workers']} workers)",
        f"  scaling efficiency 2 workers (warm) vs 1: {s['scaling_efficiency_2_workers']:.3f}",
    ])


def _fmt_telemetry(s: dict) -> str:
    lr = s["long_run"]
    return "\n".join([
        f"4. Telemetry ({s['plant']}, {s['controller']}, {s['samples']} samples, record on, "
        f"Rerun sink: {s['sink']}, best of {s['repeats']})",
        f"  a run in a command's recording: off {s['off_s']:.3f} s, on {s['on_s']:.3f} s, "
        f"ratio {s['telemetry_overhead_ratio']:.3f}; .rrd {_f(s['rrd_bytes'], '.3g')} bytes",
        f"  a {lr['duration_s']:g} s run: off {lr['off_s']:.3f} s, on {lr['on_s']:.3f} s, "
        f"ratio {lr['ratio']:.3f}",
        f"  once per recording: Telemetry() {s['on_create_s'] * 1e3:.1f} ms + close() "
        f"{s['on_close_s'] * 1e3:.1f} ms (layout, flush, footer); a one-run command "
        f"{s['single_run_ratio']:.3f} ({lr['single_run_ratio']:.3f} for {lr['duration_s']:g} s)",
        f"  inside the observer: {s['observer_s'] * 1e3:.1f} ms per {s['duration_s']:g} s run "
        f"({100 * s['observer_fraction']:.1f} % of off; {100 * lr['observer_fraction']:.1f} % "
        f"for {lr['duration_s']:g} s)",
        f"  CPU time of this process (all threads; less disturbed by other jobs): a run "
        f"x{s['cpu_ratio']:.3f} ({lr['cpu_ratio']:.3f} for {lr['duration_s']:g} s), a one-run "
        f"command x{s['single_run_cpu_ratio']:.3f}",
        f"  extra wall time per run = {s['per_run_s'] * 1e3:.2f} ms + "
        f"{s['per_sample_us']:.3f} us per sample",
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
        grid(["study", "runs", "peak RSS MB", "growth MB", "rows MB", "beyond rows MB",
                "KiB/run"], rows, indent="  "),
        f"  reduced: Case 3, all controllers, 4 s; jsbsim: Case 3, LADRC-PPC, "
        f"{s['studies']['jsbsim']['duration_s']:g} s, in-process. A leak would show as "
        "growth beyond the result rows.",
    ])



def _fmt_mc_inside(s: dict) -> str:
    return _fmt_jsbsim_mc(s).replace("3. Monte Carlo on JSBSim (", "7. Monte Carlo on JSBSim "
                                     "with the loop inside (", 1)


_FORMATTERS = {"loop": _fmt_loop, "reduced": _fmt_reduced, "jsbsim_mc": _fmt_jsbsim_mc,
               "telemetry": _fmt_telemetry, "memory": _fmt_memory, "inside": format_inside,
               "jsbsim_mc_inside": _fmt_mc_inside}
