"""``asv-jsbsim bench``: loop overhead, reduced and JSBSim studies, telemetry and memory.

    asv-jsbsim bench                    # full: about a minute on a 2-core machine
    asv-jsbsim bench --quick            # small N and short runs (a smoke test)
    asv-jsbsim bench --json out/bench.json --only loop --only telemetry
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..bench import STUDIES, config, format_report, run_benchmarks
from ..errors import EXIT_DIVERGED, EXIT_OK, UsageError
from ..files import write_json
from .common import GLOBAL_FLAGS, check_file_target, log

__all__ = ["LOOP_STUDIES", "cmd_bench", "register"]

#: ``--loop``: the studies of one loop (the JSBSim loop's beside the Python loop's figures).
LOOP_STUDIES = {"python": ["loop", "reduced", "jsbsim_mc", "telemetry", "memory"],
                "jsbsim": ["loop", "jsbsim_mc", "inside", "jsbsim_mc_inside"]}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", parents=[GLOBAL_FLAGS],
                       help="benchmarks: loop vs bare JSBSim, reduced and JSBSim Monte Carlo, "
                            "telemetry, memory; measurements beside the targets")
    p.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="also write the measurements as JSON (atomically; refuses an existing "
                   "file without --overwrite; default: print only)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --json file (default: refuse)")
    p.add_argument("--quick", action="store_true",
                   help="small N and short runs (well under a minute); not the target sizes")
    p.add_argument("--only", action="append", choices=STUDIES, default=None, metavar="STUDY",
                   help=f"run only this study (repeatable): {', '.join(STUDIES)} (default all)")
    p.add_argument("--loop", choices=["python", "jsbsim"], default=None,
                   help="only the studies of that loop: python = the loop outside JSBSim; "
                        "jsbsim = the loop inside JSBSim beside the Python loop's loop and "
                        "Monte Carlo figures (default: all); with --only, every --only "
                        "study must be one of that loop's")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    if args.only and args.loop:
        other = [s for s in dict.fromkeys(args.only) if s not in LOOP_STUDIES[args.loop]]
        if other:
            raise UsageError(f"--only {', '.join(other)}: not a study of --loop {args.loop} "
                             f"({', '.join(LOOP_STUDIES[args.loop])}); drop --loop or --only")
    if args.json is not None:
        check_file_target(args.json, "--json", overwrite=args.overwrite)
    t0 = time.monotonic()

    def progress(msg: str) -> None:
        log.info(f"bench [{time.monotonic() - t0:6.1f} s] {msg}")

    only = args.only or (LOOP_STUDIES[args.loop] if args.loop else None)
    report = run_benchmarks(config(quick=args.quick), only=only, progress=progress)
    print(format_report(report))
    if args.json is not None:
        write_json(args.json, report)
        print(f"wrote {args.json}")
    failed = [n for n, s in report["studies"].items() if "error" in s]
    return EXIT_DIVERGED if failed else EXIT_OK
