"""``asv-jsbsim stock``: a scenario on a stock JSBSim aircraft with the ladrc-ppc system
installed into a copy of it (docs/third_party_aircraft.md)."""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import replace
from pathlib import Path

from ..errors import (
    EXIT_DIVERGED,
    EXIT_OK,
    OutputExistsError,
    ScenarioError,
    UsageError,
    VehicleDataError,
)
from ..files import output_folder, write_json
from ..output.figures import plot_comparison
from ..plants.jsbsim.stock import HOSTS, HostAircraft, stock_root
from ..plants.jsbsim.system import PROPERTY_NAME, check_destination
from ..plants.vehicle import aircraft_dir
from ..resources import ROOT_ENV
from ..scenario.load import parse_scenario
from ..scenario.schema import Scenario
from ..studies.third_party import STOCK_CASES, fly_stock
from .common import (
    GLOBAL_FLAGS,
    add_out_flags,
    add_telemetry_flags,
    aircraft_fallback,
    close_after_failure,
    folder_argument,
    log,
    make_telemetry,
    scenario_and_controllers,
    written_summary,
)

__all__ = ["cmd_stock", "register"]

#: --mach and --altitude-ft: the flight conditions a stock aircraft may be asked to trim at.
MACH_RANGE = (0.0, 10.0)
ALTITUDE_FT_RANGE = (-1_000.0, 250_000.0)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("stock", parents=[GLOBAL_FLAGS],
                       help="fly a scenario on a stock JSBSim aircraft (Concorde, f16, ...) "
                            "with the controller installed into a copy of it",
                       description="Install Systems/ladrc_ppc.xml into a copy of a stock "
                       "JSBSim aircraft (the jsbsim wheel's, or --source ROOT), trim it with "
                       "JSBSim's longitudinal trim, identify b0 from a command step, and fly "
                       "the scenario's controllers (loop inside JSBSim).")
    p.add_argument("aircraft", help="a folder of the source root's aircraft/ "
                   f"(tested: {', '.join(STOCK_CASES)})")
    p.add_argument("--scenario", default="case1_nominal",
                   help="command, horizon, sample period and controllers (default "
                        "case1_nominal); its perturbations and events are the ASV's")
    p.add_argument("--controller", default="all",
                   help="a controller of the scenario or all (default all)")
    p.add_argument("--mach", type=float, default=None,
                   help="flight condition (default for the tested aircraft: "
                        + ", ".join(f"{a} {c['mach']:g}" for a, c in STOCK_CASES.items()) + ")")
    p.add_argument("--altitude-ft", type=float, default=None,
                   help="altitude above sea level, ft (default for the tested aircraft: "
                        + ", ".join(f"{a} {c['altitude_ft']:g}" for a, c in STOCK_CASES.items())
                        + ")")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="JSBSim's and the controller's rate (default: 1 / the scenario's "
                        "sample period)")
    p.add_argument("--loop", choices=["jsbsim", "python"], default="jsbsim",
                   help="where the loop runs (default jsbsim)")
    p.add_argument("--source", type=folder_argument, default=None, metavar="ROOT",
                   help="JSBSim root holding the aircraft (default: the jsbsim wheel's; "
                        "--aircraft-root names your own ASV, not this)")
    w = p.add_argument_group("wiring into the host (defaults: the tested aircraft's)")
    w.add_argument("--command", dest="host_command", metavar="PROP", default=None,
                   help="the host property u is written to (added to its pitch path: the "
                        "stick; default fcs/elevator-cmd-norm)")
    w.add_argument("--applied", metavar="PROP", default=None,
                   help="the host property the LESO is fed: the pitch input as it acted, in "
                        "the units of --command (default fcs/elevator-pos-norm)")
    w.add_argument("--travel", type=float, nargs=2, metavar=("LO", "HI"), default=None,
                   help="the travel of --applied, for the funnel's yield to a saturated "
                        "input (default -1 1)")
    add_out_flags(p, "out/stock-<aircraft>")
    add_telemetry_flags(p)
    p.set_defaults(func=cmd_stock)


def cmd_stock(args: argparse.Namespace) -> int:
    sc, names = _scenario(args)
    _known_aircraft(args)  # an unknown name first
    known = STOCK_CASES.get(args.aircraft, {})
    mach = args.mach if args.mach is not None else known.get("mach")
    alt = args.altitude_ft if args.altitude_ft is not None else known.get("altitude_ft")
    if mach is None or alt is None:
        raise UsageError(f"give --mach and --altitude-ft for {args.aircraft!r}")
    if not (math.isfinite(mach) and MACH_RANGE[0] < mach <= MACH_RANGE[1]):
        raise UsageError(f"--mach {mach:g}: expected a Mach number > {MACH_RANGE[0]:g} and "
                         f"<= {MACH_RANGE[1]:g}")
    if not (math.isfinite(alt) and ALTITUDE_FT_RANGE[0] <= alt <= ALTITUDE_FT_RANGE[1]):
        raise UsageError(f"--altitude-ft {alt:g}: expected {ALTITUDE_FT_RANGE[0]:g} to "
                         f"{ALTITUDE_FT_RANGE[1]:g} ft")
    if args.rate is not None:
        sc = _at_rate(sc, args.rate)
    host = _host(args)
    out_dir = args.out if args.out is not None else Path("out") / f"stock-{args.aircraft}"
    label = f"{sc.name} on {args.aircraft}"
    with output_folder(out_dir, overwrite=args.overwrite, command="asv-jsbsim stock") as out:
        _, copy = check_destination(args.source or stock_root(), args.aircraft, out / "jsbsim")
        if copy.exists() and not args.overwrite:  # not an earlier result's: somebody's files
            raise OutputExistsError(f"{copy} exists; pass --overwrite to replace it or choose "
                                    "another --out")
        tel = make_telemetry(args, out, f"stock-{args.aircraft}", enabled=sc.outputs.rerun)
        observers = (lambda name: [tel.observer(f"{args.aircraft}/{name}")]) if tel else None
        try:
            log.info(f"installing the controller into a copy of {args.aircraft} ...")
            res = fly_stock(sc, args.aircraft, out / "jsbsim", mach=mach, altitude_ft=alt,
                            controllers=names, loop=args.loop, observers=observers,
                            source=args.source, host=host)
        except BaseException:
            close_after_failure(tel)
            raise
        rrd = tel.close() if tel else None
        first = next(iter(res.results.values()))
        write_json(out / "metrics.json", {"scenario": sc.name, "aircraft": args.aircraft,
                                          "loop": args.loop, "plant": first.params["plant"],
                                          **res.metrics()})
        written = ["metrics.json"]
        for name, r in res.results.items() if sc.outputs.timeseries else ():
            r.write_csv(out / f"timeseries_{name}.csv")
            written.append(f"timeseries_{name}.csv")
        if sc.outputs.figures:
            written += [p.name for p in plot_comparison(res.results, out, title=label)]
        if rrd:
            written.append(rrd)
    p = first.params["plant"]
    print(f"{args.aircraft}: Mach {p['trim']['mach']:.3f}, {p['trim']['altitude_ft']:.0f} ft, "
          f"trim alpha {p['trim']['alpha_deg']:.3f} deg; b0 = {p['b_deg_s2_per_unit']:.4g} "
          f"deg/s^2 per unit of {p['host']['command']} (identified)")
    print(res.table())
    print("\n" + written_summary(out, [out / f for f in written])
          + " (and the installed copy in jsbsim/)")
    return EXIT_OK if all(r.ok for r in res.results.values()) else EXIT_DIVERGED


def _scenario(args: argparse.Namespace) -> tuple[Scenario, list[str]]:
    """The scenario and its controllers; its plant section is the ASV's and is not flown on a
    stock aircraft, so a user's aircraft root without it falls back to the shipped ASV."""
    return aircraft_fallback(lambda: scenario_and_controllers(args.scenario, args.controller))[0]


def _known_aircraft(args: argparse.Namespace) -> None:
    """Refuse an aircraft the source root lacks (naming --source if the user gave an aircraft
    root: stock does not look there)."""
    try:
        aircraft_dir(args.aircraft, args.source or stock_root())
    except VehicleDataError as err:
        if args.source is None and os.environ.get(ROOT_ENV):
            raise VehicleDataError(f"{err}; stock aircraft come from --source ROOT (default "
                                   "the jsbsim wheel's), not from --aircraft-root or "
                                   f"${ROOT_ENV}") from None
        raise


def _host(args: argparse.Namespace) -> HostAircraft | None:
    """The tested aircraft's wiring (or the default) with --command / --applied / --travel."""
    if args.host_command is None and args.applied is None and args.travel is None:
        return None
    base = HOSTS.get(args.aircraft, HostAircraft())
    for flag, prop in (("--command", args.host_command), ("--applied", args.applied)):
        if prop is not None and not PROPERTY_NAME.match(prop):
            raise UsageError(f"{flag} {prop!r}: not a JSBSim property name")
    if args.travel is not None:
        lo, hi = args.travel
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise UsageError(f"--travel {lo:g} {hi:g}: expected finite LO < HI")
    i = base.interface
    interface = replace(i, command=args.host_command or i.command,
                        applied=args.applied or i.applied)
    return replace(base, interface=interface,
                   travel=tuple(args.travel) if args.travel else base.travel,
                   note="wired from the command line")


def _at_rate(sc: Scenario, rate: float) -> Scenario:
    """``sc`` at ``--rate`` Hz (sample period 1/rate), validated like a scenario file."""
    if not (math.isfinite(rate) and rate > 0):
        raise UsageError(f"--rate {rate:g}: expected a rate in Hz > 0")
    h = 1.0 / rate
    try:
        return parse_scenario({**sc.model_dump(), "sample_period_s": h},
                              f"{sc.name} at --rate {rate:g}")
    except ScenarioError as err:
        raise UsageError(f"--rate {rate:g} (sample period {h:.3g} s): "
                         + "; ".join(err.problems)) from None
