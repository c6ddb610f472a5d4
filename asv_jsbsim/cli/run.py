"""``asv-jsbsim run``: one scenario on one plant, every controller (or one); metrics table,
metrics.json, time series, figures, a Rerun recording."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import EXIT_DIVERGED, EXIT_OK
from ..files import output_folder, write_json
from ..output.figures import plot_comparison
from ..output.timeseries import write_timeseries
from ..plants.vehicle import aircraft_record
from ..provenance import provenance
from ..scenario.build import PLANTS, run_scenario
from ..scenario.load import scenario_sha256
from .common import (
    GLOBAL_FLAGS,
    add_loop_flag,
    add_out_flags,
    add_telemetry_flags,
    add_timeseries_flag,
    close_after_failure,
    log,
    make_telemetry,
    progress_printer,
    scenario_and_controllers,
    timeseries_format,
    with_loop,
    written_summary,
)

__all__ = ["cmd_run", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", parents=[GLOBAL_FLAGS],
                       help="run a scenario, print metrics, write results",
                       description="Fly every controller of a scenario (or one) on a plant; "
                       "print the metrics table and write metrics.json, time series, figures "
                       "and a Rerun recording into the output folder.")
    p.add_argument("scenario", help="a .toml file or a shipped scenario name "
                   "(`asv-jsbsim scenarios` lists them)")
    p.add_argument("--plant", choices=PLANTS, default=None,
                   help="plant to fly (default: the scenario's [plant].kind)")
    p.add_argument("--controller", default="all",
                   help="a controller of the scenario (ladrc, ladrc-ppc, ...) or all "
                        "(default all)")
    add_loop_flag(p)
    add_out_flags(p, "out/<scenario>-<plant>")
    add_timeseries_flag(p)
    add_telemetry_flags(p)
    p.set_defaults(func=cmd_run)


def cmd_run(args: argparse.Namespace) -> int:
    sc, names = scenario_and_controllers(args.scenario, args.controller)
    sc = with_loop(sc, args.loop, args.plant)
    plant = args.plant or sc.plant.kind
    out_dir = args.out if args.out is not None else Path("out") / f"{sc.name}-{plant}"
    with output_folder(out_dir, overwrite=args.overwrite, command="asv-jsbsim run") as out:
        tel = make_telemetry(args, out, f"{sc.name}-{plant}", enabled=sc.outputs.rerun)
        prog = progress_printer() if sc.duration_s >= 2.0 or plant == "jsbsim" else None
        observers = (lambda name: [tel.observer(f"{plant}/{name}")]) if tel else None
        try:
            res = run_scenario(sc, plant, names, observers=observers, progress=prog)
        except BaseException:
            close_after_failure(tel)
            raise
        rrd = tel.close() if tel else None
        written = [out / "metrics.json"]
        write_json(written[0], {"scenario": sc.name, "plant": plant, **res.metrics(),
                                "provenance": provenance(scenario_sha256=scenario_sha256(sc),
                                                         aircraft=aircraft_record(
                                                             sc.plant.aircraft))})
        fmt = timeseries_format(args, sc.outputs.timeseries)
        if fmt != "off":
            written += write_timeseries(res.results, out, fmt)
        if sc.outputs.figures:
            written += plot_comparison(res.results, out, title=f"{sc.name} on {plant}")
        if rrd:
            written.append(Path(rrd))
    print(res.table())
    print("\n" + written_summary(out, written))
    left = [name for name, r in res.results.items() if not r.ok]
    if left:
        log.warning(f"note: {', '.join(left)} left the flight envelope (status above; "
                    "data kept up to that sample); exit status 1")
        return EXIT_DIVERGED
    return EXIT_OK
