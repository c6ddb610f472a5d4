"""``asv-jsbsim robustness``: Case 1 through degraded sensors (the table of docs/robustness.md).

    asv-jsbsim robustness                       # reduced plant, 8 runs per noisy setting
    asv-jsbsim robustness --plant jsbsim        # the same grid on the 6-DOF aircraft
    asv-jsbsim robustness --json out/robustness.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import EXIT_OK, UsageError
from ..files import write_json
from ..provenance import provenance
from ..studies.robustness import add_arguments, sensor_study, study_table
from .common import GLOBAL_FLAGS, check_file_target

__all__ = ["cmd_robustness", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robustness", parents=[GLOBAL_FLAGS],
                       help="sensor-degradation study: Case 1 with noise, bias, quantisation "
                            "and delay for LADRC and LADRC-PPC (Markdown table)")
    add_arguments(p)
    p.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="also write the rows as JSON (refuses an existing file without "
                   "--overwrite; default: print only)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --json file (default: refuse)")
    p.set_defaults(func=cmd_robustness)


def cmd_robustness(args: argparse.Namespace) -> int:
    if not 1 <= args.runs <= 10_000:
        raise UsageError(f"--runs must be between 1 and 10000 (got {args.runs})")
    if args.duration is not None and not 0 < args.duration <= 600:
        raise UsageError(f"--duration must be in (0, 600] s (got {args.duration})")
    if args.json is not None:
        check_file_target(args.json, "--json", overwrite=args.overwrite)
    rows = sensor_study(args.scenario, runs=args.runs, plant=args.plant,
                        duration_s=args.duration)
    print(study_table(rows))
    if args.json is not None:
        write_json(args.json, {"plant": args.plant, "runs": args.runs, "rows": rows,
                               "provenance": provenance()})
        print(f"wrote {args.json}")
    return EXIT_OK
