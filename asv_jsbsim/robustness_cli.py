"""``asv-jsbsim robustness``: Case 1 through degraded sensors (the table of docs/robustness.md).

    asv-jsbsim robustness                       # reduced plant, 8 runs per noisy setting
    asv-jsbsim robustness --plant jsbsim        # the same grid on the 6-DOF aircraft
    asv-jsbsim robustness --json out/robustness.json

Registered by :mod:`asv_jsbsim.cli` through ``register(sub, telemetry_flags)``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path


def register(sub: argparse._SubParsersAction, telemetry_flags: Callable | None = None) -> None:
    """Add the ``robustness`` subcommand to the ``asv-jsbsim`` parser (no telemetry flags)."""
    from .robustness import add_arguments

    p = sub.add_parser("robustness", help="sensor-degradation study: Case 1 with noise, bias, "
                       "quantisation and delay for LADRC and LADRC-PPC (Markdown table)")
    add_arguments(p)
    p.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="also write the rows as JSON (refuses an existing file without "
                   "--overwrite)")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=cmd_robustness)


def cmd_robustness(args: argparse.Namespace) -> int:
    from .cli import UserError
    from .files import write_json
    from .robustness import sensor_study, study_table

    if args.runs < 1:
        raise UserError(f"--runs must be at least 1 (got {args.runs})")
    if args.duration is not None and not 0 < args.duration <= 600:
        raise UserError(f"--duration must be in (0, 600] s (got {args.duration})")
    if args.json is not None and args.json.exists() and not args.overwrite:
        raise UserError(f"--json {args.json} exists (use --overwrite to replace it)")
    try:
        rows = sensor_study(args.scenario, runs=args.runs, plant=args.plant,
                            duration_s=args.duration)
    except KeyError as err:  # the scenario lacks a 'ladrc' or 'ladrc_ppc' controller
        raise UserError(f"scenario has no controller {err}") from None
    print(study_table(rows))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.json, {"plant": args.plant, "runs": args.runs, "rows": rows})
    return 0
