"""``asv-jsbsim montecarlo``: the paper's Case 3 (Table 3) as a resumable study.

    asv-jsbsim montecarlo case3_montecarlo                      # reduced plant, 1000 runs
    asv-jsbsim montecarlo case3_montecarlo --plant jsbsim --runs 200 --workers 2
    asv-jsbsim montecarlo case3_montecarlo --plant jsbsim --scheduler tcp://10.0.0.5:8786
    asv-jsbsim montecarlo case3_montecarlo --resume            # finish an interrupted study
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

from .scenario import MAX_RUNS


def register(sub: argparse._SubParsersAction, telemetry_flags: Callable) -> None:
    """Add the ``montecarlo`` subcommand to the ``asv-jsbsim`` parser."""
    from .montecarlo import DEFAULT_CHUNK

    p = sub.add_parser("montecarlo", help="Case 3: N dispersed runs per controller, "
                       "Table 3 beside the paper's (resumable)")
    p.add_argument("scenario", help="a .toml file or a shipped scenario name")
    p.add_argument("--runs", type=int, default=None,
                   help="runs per controller (default: the scenario's monte_carlo.runs)")
    p.add_argument("--plant", choices=["reduced", "jsbsim"], default=None)
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: 1 for reduced, CPU count for jsbsim)")
    p.add_argument("--scheduler", metavar="ADDR", default=None,
                   help="Dask scheduler address (tcp://host:8786): run on that cluster")
    p.add_argument("--seed", type=int, default=None,
                   help="root seed (default: the scenario's monte_carlo.seed)")
    p.add_argument("--controller", default="all",
                   help="a controller name of the scenario (ladrc, ladrc-ppc, ...) or all")
    p.add_argument("--chunk", type=int, default=DEFAULT_CHUNK,
                   help=f"reduced plant: runs per vectorised call (default {DEFAULT_CHUNK})")
    p.add_argument("--out", type=Path, default=None, help="output folder")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true",
                   help="finish the study in --out: run only the missing (run, controller) pairs")
    g.add_argument("--overwrite", action="store_true", help="replace earlier results in --out")
    telemetry_flags(p)
    p.set_defaults(func=cmd_montecarlo)


def _check_args(args: argparse.Namespace, UserError: type[Exception]) -> None:
    if args.runs is not None and not 1 <= args.runs <= MAX_RUNS:
        raise UserError(f"--runs must be between 1 and {MAX_RUNS} (got {args.runs})")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers must be at least 1 (got {args.workers})")
    if args.seed is not None and args.seed < 0:
        raise UserError(f"--seed must be >= 0 (got {args.seed})")
    if args.chunk < 1:
        raise UserError(f"--chunk must be at least 1 (got {args.chunk})")


def _recordings(args, out: Path, sc, plant: str, summary: dict, names: list[str]) -> str | None:
    """Re-run the nominal and worst runs with record=True and log them to Rerun, if available."""
    if getattr(args, "rerun", None) == "off" or not sc.outputs.rerun:
        return None
    try:
        from . import telemetry
    except ImportError:
        if args.rerun:
            print("asv-jsbsim montecarlo: note: asv_jsbsim.telemetry is not available; "
                  "no recordings written", file=sys.stderr)
        return None
    from .cli import _telemetry
    from .montecarlo import RunSpec, plan_runs, simulate_runs, worst_runs

    if not all(hasattr(telemetry, a) for a in ("Telemetry", "parse_rerun_mode")) or not hasattr(
            telemetry.Telemetry, "log_result"):
        return None
    tel = _telemetry(args, out, f"{sc.name}-mc-{plant}")
    if tel is None:
        return None
    for name in names:
        tel.log_result(simulate_runs(sc, plant, name, [RunSpec(-1, 0, {})], record=True),
                       f"{name}/nominal")
    for name, run, why in worst_runs(summary, names):
        spec = plan_runs(sc, summary["seed"], [run])[0]
        tel.log_result(simulate_runs(sc, plant, name, [spec], record=True),
                       f"{name}/run{run:05d} ({why})")
    return str(tel.close() or "")


def cmd_montecarlo(args: argparse.Namespace) -> int:
    from .cli import UserError, _progress_printer
    from .files import prepare_output_dir
    from .montecarlo import StudyError, StudyInterrupted, run_study, table3, write_report
    from .runner import find_scenario
    from .scenario import load_scenario

    _check_args(args, UserError)
    sc = load_scenario(find_scenario(args.scenario))
    names = list(sc.controllers) if args.controller in (None, "all") else [
        args.controller.replace("-", "_")]
    if names[0] not in sc.controllers:
        raise UserError(f"--controller {args.controller}: scenario {sc.name!r} has "
                        f"{', '.join(sc.controllers)}")
    plant = args.plant or sc.plant.kind
    out = prepare_output_dir(args.out or Path("out") / f"{sc.name}-mc-{plant}",
                             overwrite=args.overwrite, resume=args.resume)
    workers = args.workers or (1 if plant == "reduced" else os.cpu_count() or 1)
    client = executor = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise UserError("--scheduler needs dask[distributed] installed") from None
        try:
            client = Client(args.scheduler, timeout="10s")
        except OSError as err:
            raise UserError(f"--scheduler {args.scheduler}: cannot connect ({err})") from None
        executor = client.get_executor(pure=False)
    progress = _progress_printer()
    try:
        study = run_study(sc, out, plant=plant, runs=args.runs, seed=args.seed,
                          controllers=names, workers=workers, executor=executor,
                          resume=args.resume, chunk=args.chunk, progress=progress)
    except StudyInterrupted as stop:
        print(f"\nasv-jsbsim montecarlo: interrupted: {stop.finished} of {stop.total} rows of "
              f"this session finished and kept in {stop.path}; run the same command with "
              "--resume to finish", file=sys.stderr)
        return 130
    except StudyError as err:
        raise UserError(str(err)) from None
    finally:
        if client is not None:
            client.close()
    sys.stderr.write("\n")
    s = study.summary
    write_report(out, s, study.rows, scenario=sc, controllers=names,
                 figures=sc.outputs.figures)
    rrd = _recordings(args, out, sc, plant, s, names)
    rate = study.executed / study.wall_s if study.wall_s > 0 else 0.0
    print(f"Monte Carlo {sc.name} on {plant}: N = {s['runs']}, seed {s['seed']}, "
          f"{study.executed} (run, controller) pairs run now in {study.wall_s:.1f} s "
          f"({rate:.1f}/s), failed runs: {s['failed']}")
    print(table3(s, names))
    for n in names:
        ct = s[n]["ct_s"]
        print(f"  {n}: {s['runs'] - s[n]['av_deg']['n']} failed, "
              f"{ct['not_converged']} not converged; worst CT run {ct['worst_run']}, "
              f"worst AV run {s[n]['av_deg']['worst_run']}")
    print(f"\nwrote {out}/results.jsonl, summary.json, summary.md"
          + (", histograms" if sc.outputs.figures else "") + (f", {rrd}" if rrd else ""))
    return 0
