"""``asv-jsbsim montecarlo``: the paper's Case 3 (Table 3) as a resumable study.

    asv-jsbsim montecarlo case3_montecarlo                      # reduced plant, 1000 runs
    asv-jsbsim montecarlo case3_montecarlo --plant jsbsim --runs 200 --workers 2
    asv-jsbsim montecarlo case3_montecarlo --plant jsbsim --scheduler tcp://10.0.0.5:8786
    asv-jsbsim montecarlo case3_montecarlo --resume            # finish an interrupted study
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..errors import EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_OK, EXIT_TERMINATED, UsageError
from ..files import output_folder
from ..output.timeseries import TIMESERIES_FORMATS, write_timeseries
from ..scenario.build import PLANTS
from ..scenario.schema import MAX_RUNS
from ..studies.montecarlo.execute import simulate_runs
from ..studies.montecarlo.sampling import RunSpec, plan_runs
from ..studies.montecarlo.study import DEFAULT_CHUNK, StudyInterrupted, run_study
from ..studies.montecarlo.summary import latest_rows, table3, worst_runs, write_report
from .common import (
    GLOBAL_FLAGS,
    add_loop_flag,
    add_out_flags,
    add_telemetry_flags,
    close_after_failure,
    log,
    make_telemetry,
    progress_printer,
    scenario_and_controllers,
    timeseries_format,
    with_loop,
    written_summary,
)

__all__ = ["cmd_montecarlo", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("montecarlo", parents=[GLOBAL_FLAGS],
                       help="Case 3: N dispersed runs per controller, Table 3 beside the "
                            "paper's (resumable)",
                       description="A Monte Carlo study of a scenario's monte_carlo table: "
                       "results.jsonl (resumable), summary.json/.md, histograms and a "
                       "recording of the nominal and worst runs.")
    p.add_argument("scenario", help="a .toml file or a shipped scenario name")
    p.add_argument("--runs", type=int, default=None,
                   help="runs per controller (default: the scenario's monte_carlo.runs)")
    p.add_argument("--plant", choices=PLANTS, default=None,
                   help="plant to fly (default: the scenario's [plant].kind)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: 1 for reduced, CPU count for jsbsim)")
    p.add_argument("--scheduler", metavar="ADDR", default=None,
                   help="Dask scheduler address (tcp://host:8786): run on that cluster "
                        "(default: local)")
    p.add_argument("--seed", type=int, default=None,
                   help="root seed (default: the scenario's monte_carlo.seed)")
    p.add_argument("--controller", default="all",
                   help="a controller of the scenario (ladrc, ladrc-ppc, ...) or all "
                        "(default all)")
    p.add_argument("--chunk", type=int, default=DEFAULT_CHUNK,
                   help=f"reduced plant: runs per vectorised call (default {DEFAULT_CHUNK})")
    p.add_argument("--max-failed", type=float, default=0.0, metavar="FRACTION",
                   help="exit 0 while at most this fraction of runs errored (default 0: any "
                        "errored run makes the exit status 1)")
    add_loop_flag(p)
    add_out_flags(p, "out/<scenario>-mc-<plant>", resume=True)
    p.add_argument("--timeseries", choices=TIMESERIES_FORMATS, default=None,
                   help="time series of the nominal run and of each controller's max-CT and "
                        "max-AV runs (flown again, every channel): timeseries.parquet, CSV, "
                        "both or off (default parquet, unless the scenario's "
                        "outputs.timeseries is false)")
    add_telemetry_flags(p)
    p.set_defaults(func=cmd_montecarlo)


def _check_args(args: argparse.Namespace) -> None:
    if args.runs is not None and not 1 <= args.runs <= MAX_RUNS:
        raise UsageError(f"--runs must be between 1 and {MAX_RUNS} (got {args.runs})")
    if args.workers is not None and not 1 <= args.workers <= 512:
        raise UsageError(f"--workers must be between 1 and 512 (got {args.workers})")
    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise UsageError(f"--seed must be in [0, 2^63) (got {args.seed})")
    if not 1 <= args.chunk <= MAX_RUNS:
        raise UsageError(f"--chunk must be between 1 and {MAX_RUNS} (got {args.chunk})")
    if not 0.0 <= args.max_failed <= 1.0:
        raise UsageError(f"--max-failed must be a fraction in [0, 1] (got {args.max_failed})")


def _client(address: str):
    """A Dask client for ``address`` (a clear error if it cannot be reached)."""
    try:
        from distributed import Client
    except ImportError:
        raise UsageError("--scheduler needs dask[distributed] installed") from None
    if "://" not in address and ":" not in address:
        raise UsageError(f"--scheduler {address!r}: expected an address like "
                         "tcp://HOST:8786")
    try:
        return Client(address, timeout="10s")
    except (OSError, ValueError, TypeError) as err:
        raise UsageError(f"--scheduler {address}: cannot connect ({err})") from None


#: Per-run results shown as histograms in the recording (Table 3's indexes): key → title.
HISTOGRAMS = {"ct_s": "CT (s)", "av_deg": "AV (deg)", "acc_deg2_s": "ACC (deg²·s)"}


def _selected_runs(sc, plant: str, summary: dict, names: list[str]) -> list:
    """The nominal run (no dispersion, run -1) and the max-CT / max-AV runs of each controller,
    flown again with every channel recorded: [(tags, RunResult)], tags controller, selection
    ("nominal", "max CT", "max AV") and run."""
    out = []
    for name in names:
        out.append(({"controller": name, "selection": "nominal", "run": -1},
                    simulate_runs(sc, plant, name, [RunSpec(-1, 0, {})], record=True)))
    for name, run, why in worst_runs(summary, names):
        spec = plan_runs(sc, summary["seed"], [run])[0]
        res = simulate_runs(sc, plant, name, [spec], record=True)
        out.append(({"controller": name, "selection": why, "run": run}, res))
    return out


def _histograms(summary: dict, rows: list, names: list[str]) -> dict:
    """Per-run CT, AV and ACC of the runs that ended ok (CT at 1e-3 deg when no run reached the
    1e-6 deg CT, as on JSBSim): {metric: {controller: values}}."""
    ok = [r for r in latest_rows(rows, summary["runs"], names) if r["status"] == "ok"]

    def values(key: str) -> dict:
        return {n: [r["metrics"].get(key) for r in ok if r["controller"] == n] for n in names}

    out = {k: values(k) for k in HISTOGRAMS}
    if not any(x is not None for v in out["ct_s"].values() for x in v):
        out = {"ct_1e-3_s": values("ct_1e-3_s"), **{k: v for k, v in out.items() if k != "ct_s"}}
    return out


def _recordings(args, out: Path, sc, plant: str, summary: dict, names: list[str], rows: list,
                selected: list) -> str | None:
    """Table 3, histograms of the study and its selected runs in a Rerun recording (unless
    --rerun off or outputs.rerun = false)."""
    tel = make_telemetry(args, out, f"{sc.name}-mc-{plant}", enabled=sc.outputs.rerun,
                         layout="montecarlo")
    if tel is None:
        return None
    try:
        tel.log_summary(f"# {sc.name} on {plant}, N = {summary['runs']}\n\n"
                        + table3(summary, names, markdown=True))
        tel.log_distributions(_histograms(summary, rows, names),
                              {**HISTOGRAMS, "ct_1e-3_s": "CT at 1e-3 deg (s)"})
        for tags, res in selected:
            what = "nominal" if tags["run"] < 0 else f"run{tags['run']:05d} ({tags['selection']})"
            tel.log_result(res, f"{tags['controller']}/{what}")
    except BaseException:
        close_after_failure(tel)
        raise
    path = tel.close()
    return str(path) if path else None


def cmd_montecarlo(args: argparse.Namespace) -> int:
    _check_args(args)
    sc, names = scenario_and_controllers(args.scenario, args.controller)
    sc = with_loop(sc, args.loop, args.plant)
    plant = args.plant or sc.plant.kind
    out_dir = args.out if args.out is not None else Path("out") / f"{sc.name}-mc-{plant}"
    if args.scheduler and args.workers:
        log.warning("--workers is ignored with --scheduler (the cluster's workers run the study)")
    if plant == "jsbsim" and args.chunk != DEFAULT_CHUNK:
        log.warning("--chunk is ignored on the JSBSim plant (it flies one run per task)")
    client = _client(args.scheduler) if args.scheduler else None
    workers = args.workers or (1 if plant == "reduced" else os.cpu_count() or 1)
    try:
        with output_folder(out_dir, overwrite=args.overwrite, resume=args.resume,
                           command="asv-jsbsim montecarlo") as out:
            try:
                study = run_study(sc, out, plant=plant, runs=args.runs, seed=args.seed,
                                  controllers=names, workers=workers,
                                  executor=client.get_executor(pure=False) if client else None,
                                  resume=args.resume, chunk=args.chunk,
                                  progress=progress_printer())
            except StudyInterrupted as stop:
                how = "terminated (SIGTERM)" if stop.terminated else "interrupted"
                log.warning(f"\nasv-jsbsim montecarlo: {how}: {stop.finished} of "
                            f"{stop.total} rows of this session finished and kept in "
                            f"{stop.path}; run the same command with --resume to finish")
                return EXIT_TERMINATED if stop.terminated else EXIT_INTERRUPTED
            s = study.summary
            written = write_report(out, s, study.rows, scenario=sc, controllers=names,
                                   figures=sc.outputs.figures)
            fmt = timeseries_format(args, sc.outputs.timeseries)
            want_rrd = args.rerun != "off" and (sc.outputs.rerun or args.rerun is not None)
            selected = _selected_runs(sc, plant, s, names) if fmt != "off" or want_rrd else []
            if fmt != "off":
                written += write_timeseries(selected, out, fmt)
            rrd = _recordings(args, out, sc, plant, s, names, study.rows, selected)
    finally:
        if client is not None:
            client.close()
    rate = study.executed / study.wall_s if study.wall_s > 0 else 0.0
    print(f"Monte Carlo {sc.name} on {plant}: N = {s['runs']}, seed {s['seed']}, "
          f"{study.executed} (run, controller) pairs run now in {study.wall_s:.1f} s "
          f"({rate:.1f}/s), failed runs: {s['failed']}")
    print(table3(s, names))
    for n in names:
        ct, av = s[n]["ct_s"], s[n]["av_deg"]
        worst = (f"worst CT run {ct['worst_run']}" if ct["worst_run"] is not None
                 else "no run reached the CT tolerance")
        print(f"  {n}: {s['runs'] - av['n']} failed, {ct['not_converged']} not converged; "
              f"{worst}, worst AV run {av['worst_run']}")
    files = [study.path, *written] + ([Path(rrd)] if rrd else [])
    print("\n" + written_summary(out, files))
    errored = s.get("errored", 0)
    if errored and errored > args.max_failed * s["runs"]:
        log.warning(f"asv-jsbsim montecarlo: {errored} of {s['runs']} runs errored (see their "
                    "status in results.jsonl and summary.md); exit status 1")
        return EXIT_DIVERGED
    return EXIT_OK
