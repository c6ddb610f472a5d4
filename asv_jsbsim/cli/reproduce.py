"""``asv-jsbsim reproduce``: the paper's Cases 1–2 beside Tables 1–2 (the main job)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import EXIT_OK
from ..files import output_folder
from ..resources import scenario_dir
from ..scenario.load import load_scenario
from ..studies.reproduce import CASES, print_tables, reproduce
from .common import (
    GLOBAL_FLAGS,
    add_loop_flag,
    add_out_flags,
    add_telemetry_flags,
    add_timeseries_flag,
    close_after_failure,
    log,
    make_telemetry,
    recording_note,
    timeseries_format,
    with_loop,
)

__all__ = ["cmd_reproduce", "register"]

DEFAULT_OUT = Path("out/reproduce")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", parents=[GLOBAL_FLAGS],
                       help="the paper's Cases 1-2 beside Tables 1-2 (main job)",
                       description="Fly the paper's Cases 1 and 2 with LADRC and LADRC-PPC on "
                       "the reduced model and/or JSBSim; print the tables beside the paper's and "
                       "write reproduction.json/.md, figures, time series and a recording.")
    p.add_argument("--plant", choices=["reduced", "jsbsim", "both"], default="both",
                   help="plant(s) to fly (default both)")
    add_out_flags(p, DEFAULT_OUT)
    add_timeseries_flag(p)
    add_loop_flag(p)
    p.add_argument("--leso-order", type=int, choices=(3, 4), default=None,
                   help="give every controller this LESO (4: with z4 ≈ ḟ; default: the "
                        "scenarios', 3)")
    add_telemetry_flags(p)
    p.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args: argparse.Namespace) -> int:
    plants = ["reduced", "jsbsim"] if args.plant == "both" else [args.plant]
    with output_folder(args.out or DEFAULT_OUT, overwrite=args.overwrite,
                       command="asv-jsbsim reproduce") as out:
        tel = make_telemetry(args, out, "reproduction", layout="comparison")
        try:
            cases = None if args.loop is None else {
                case: with_loop(load_scenario(scenario_dir() / f"{name}.toml"), args.loop,
                                "reduced" if args.plant == "reduced" else "jsbsim")
                for case, name in CASES.items()}
            report = reproduce(plants, out, telemetry=tel, progress=log.info,
                               timeseries=timeseries_format(args), cases=cases,
                               leso_order=args.leso_order)
        except BaseException:
            close_after_failure(tel)
            raise
        rrd = tel.close() if tel else None
    print(print_tables(report, plants))
    n = sum(1 for p in out.rglob("*") if p.is_file() and not p.name.startswith("."))
    print(f"\nwrote {n} files to {out} (reproduction.json, reproduction.md, time series, "
          "figures per case and plant" + recording_note(out, rrd) + ")")
    return EXIT_OK
