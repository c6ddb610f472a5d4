"""``asv-jsbsim export``: a scenario as a JSBSim run script the stock CLI flies with no Python
(the loop inside JSBSim); ``--run`` flies it with the stock CLI and scores its CSV."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from ..errors import EXIT_OK, UsageError
from ..files import output_folder
from ..output.tables import grid
from ..scenario.build import PlantOptions, fly
from ..studies.export import (
    export_scenario,
    find_stock_cli,
    run_stock_cli,
    score_csv,
    write_score,
)
from .common import GLOBAL_FLAGS, add_out_flags, log, scenario_and_controllers

__all__ = ["cmd_export", "register"]

METRICS = ("av_deg", "sd_deg", "acc_deg2_s", "ct_1e-3_s", "max_e_over_rho",
           "lambda_clamp_samples", "funnel_yield_samples")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", parents=[GLOBAL_FLAGS],
                       help="a scenario as a JSBSim run script for the stock jsbsim CLI",
                       description="Write a JSBSim root (aircraft copy, run script, output "
                       "definition) in which `jsbsim --root . --script scripts/<scenario>.xml` "
                       "flies the scenario with the controller inside JSBSim and writes a CSV; "
                       "--run flies it with the stock CLI and scores the CSV.")
    p.add_argument("scenario", help="a .toml file or a shipped scenario name")
    p.add_argument("--controller", default=None,
                   help="the one controller to fly (default: ladrc_ppc, else the first)")
    p.add_argument("--run", action="store_true",
                   help="run the stock jsbsim CLI on it, score its CSV and compare with this "
                        "tool's own flight (loop inside JSBSim)")
    p.add_argument("--jsbsim", default=None, metavar="PATH",
                   help="the stock jsbsim executable (default: the one beside this Python, "
                        "else on PATH)")
    add_out_flags(p, "out/export/<scenario>")
    p.set_defaults(func=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    sc, _ = scenario_and_controllers(args.scenario, args.controller)  # (names checked)
    out_dir = args.out if args.out is not None else Path("out") / "export" / sc.name
    exe, note = "jsbsim", "  (no jsbsim beside this Python or on PATH: use its path)"
    try:
        exe, note = find_stock_cli(args.jsbsim), ""
    except UsageError:
        if args.run or args.jsbsim is not None:  # a bad --jsbsim before anything is written
            raise
    with output_folder(out_dir, overwrite=args.overwrite, command="asv-jsbsim export") as out:
        exp = export_scenario(sc, args.controller, out, overwrite=args.overwrite)
        print(f"wrote {exp.folder}: {exp.script.relative_to(exp.folder)} (controller "
              f"{exp.controller}, {exp.samples} samples at h = {exp.h:g} s)\n"
              f"fly it:  cd {shlex.quote(str(exp.folder))} && {shlex.join(exp.command(exe))}"
              f"{note}")
        if not args.run:
            return EXIT_OK
        log.info("running the stock jsbsim CLI ...")
        metrics, inside = score_csv(run_stock_cli(exp, exe), exp)
        write_score(out / "score.json", exp, metrics, inside)
        own = fly(sc, exp.controller, PlantOptions(kind="jsbsim", loop="jsbsim"),
                  record=False).metrics.to_dict()
    stock = metrics.to_dict()
    rows = [[k, _f(stock.get(k)), _f(own.get(k)), _rel(stock.get(k), own.get(k))]
            for k in METRICS if k in stock]
    print(grid(["metric", "stock CLI (CSV)", "asv-jsbsim (loop inside)", "difference"], rows))
    return EXIT_OK


def _f(x) -> str:
    return "n/a" if x is None else f"{x:.6g}"


def _rel(a, b) -> str:
    if a is None or b is None or b == 0:
        return "—"
    return f"{(a - b) / abs(b):+.2%}"
