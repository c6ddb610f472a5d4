"""``asv-jsbsim`` command line: run, reproduce, montecarlo, validate, robustness, bench, scenarios,
schema, check.

User mistakes (bad scenario, bad flag value, existing output folder, initial error outside the
funnel) end with one clear message on stderr and exit status 2, never a traceback. A run that
left the flight envelope keeps its results and `run` exits with status 1.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from . import __version__

EXIT_USAGE = 2


class UserError(Exception):
    """A mistake in the user's input: reported as one message, exit status 2."""


def _progress_printer(stream=sys.stderr):
    """A minimal progress line (updates in place on a terminal, sparse lines in CI logs)."""
    tty = stream.isatty()
    state = {"t0": time.monotonic(), "last": 0.0}

    def show(label: str, k: int, n: int) -> None:
        now = time.monotonic()
        if k == 0:
            state["t0"] = now
        if now - state["last"] < (0.2 if tty else 5.0) and k:
            return
        state["last"] = now
        frac = k / max(n, 1)
        el = now - state["t0"]
        eta = el / frac - el if frac > 0 else float("nan")
        msg = f"{label}: {100 * frac:5.1f} %  elapsed {el:5.1f} s  eta {eta:5.1f} s"
        stream.write(("\r" + msg) if tty else msg + "\n")
        stream.flush()

    return show


def _telemetry(args, out: Path, name: str):
    mode = getattr(args, "rerun", None)
    if mode == "off":
        return None
    try:
        from .telemetry import Telemetry, parse_rerun_mode
    except ImportError as err:  # rerun-sdk missing or broken: run on, say so
        print(f"note: Rerun telemetry unavailable ({err}); no recording", file=sys.stderr)
        return None
    try:
        parsed = parse_rerun_mode(mode or "save")
    except ValueError as err:
        raise UserError(f"--rerun: {err}") from None
    return Telemetry(parsed, recording_name=name, default_path=out / f"{name}.rrd",
                     realtime=getattr(args, "realtime", False))


def cmd_run(args) -> int:
    from .figures import plot_comparison
    from .files import prepare_output_dir, write_json
    from .runner import find_scenario, run_scenario
    from .scenario import load_scenario

    sc = load_scenario(find_scenario(args.scenario))
    names = None if args.controller in (None, "all") else [args.controller.replace("-", "_")]
    if names and names[0] not in sc.controllers:
        raise UserError(f"--controller {args.controller}: scenario {sc.name!r} has "
                        f"{', '.join(sc.controllers)}")
    plant = args.plant or sc.plant.kind
    out = prepare_output_dir(args.out or Path("out") / f"{sc.name}-{plant}",
                             overwrite=args.overwrite)
    tel = _telemetry(args, out, f"{sc.name}-{plant}") if sc.outputs.rerun else None
    prog = _progress_printer() if sc.duration_s >= 2.0 or plant == "jsbsim" else None
    observers = (lambda name: [tel.observer(f"{plant}/{name}")]) if tel else None
    res = run_scenario(sc, plant, names, observers=observers, progress=prog)
    if prog:
        sys.stderr.write("\n")
    metrics = res.metrics()
    write_json(out / "metrics.json", {"scenario": sc.name, "plant": plant, **metrics})
    if sc.outputs.timeseries:
        for name, r in res.results.items():
            r.write_csv(out / f"timeseries_{name}.csv")
    if sc.outputs.figures:
        plot_comparison(res.results, out, title=f"{sc.name} on {plant}")
    rrd = tel.close() if tel else None
    print(res.table())
    print(f"\nwrote {out}/metrics.json" + (f", {rrd}" if rrd else ""))
    left = [name for name, r in res.results.items() if not r.ok]
    if left:
        sys.stderr.write(f"note: {', '.join(left)} left the flight envelope (status above; "
                         "data kept up to that sample); exit status 1\n")
        return 1
    return 0


def cmd_reproduce(args) -> int:
    from .files import prepare_output_dir
    from .reproduce import print_tables, reproduce

    plants = ["reduced", "jsbsim"] if args.plant == "both" else [args.plant]
    out = prepare_output_dir(args.out, overwrite=args.overwrite)
    tel = _telemetry(args, out, "reproduction")
    report = reproduce(plants, out, telemetry=tel,
                       progress=lambda m: print(m, file=sys.stderr, flush=True))
    rrd = tel.close() if tel else None
    print(print_tables(report, plants))
    print(f"\nwrote {out}/reproduction.json, {out}/reproduction.md, figures"
          + (f", {rrd}" if rrd else ""))
    return 0


def cmd_scenarios(args) -> int:
    from .runner import shipped_scenarios
    from .scenario import scenario_purpose

    for p in shipped_scenarios():
        print(f"{p.stem:22s} {scenario_purpose(p)}")
    return 0


def cmd_schema(args) -> int:
    from .scenario import json_schema

    text = json_schema()
    if args.output:
        from .files import write_text

        write_text(args.output, text)
    else:
        sys.stdout.write(text)
    return 0


def cmd_check(args) -> int:
    """Validate scenario files without running them."""
    from .scenario import load_scenario

    for f in args.files:
        sc = load_scenario(f)
        print(f"{f}: ok ({sc.name})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="asv-jsbsim", description="LADRC / LADRC-PPC pitch control of an air-breathing "
        "supersonic vehicle (Ming & Wang 2020) on a reduced model and on JSBSim.")
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def telemetry_flags(p):
        p.add_argument("--rerun", metavar="MODE", default=None,
                       help="spawn | connect[=ADDR] | serve[=HOST[:PORT[:WEB_PORT]]] | "
                            "save[=PATH.rrd] | off (default: save a .rrd in the output folder)")
        p.add_argument("--realtime", action="store_true",
                       help="pace the simulation to wall-clock time (live viewing)")

    p = sub.add_parser("run", help="run a scenario, print metrics, write results")
    p.add_argument("scenario", help="a .toml file or a shipped scenario name")
    p.add_argument("--plant", choices=["jsbsim", "reduced"], default=None)
    p.add_argument("--controller", default="all",
                   help="a controller name of the scenario (ladrc, ladrc-ppc, ...) or all")
    p.add_argument("--out", type=Path, default=None, help="output folder")
    p.add_argument("--overwrite", action="store_true", help="replace earlier results in --out")
    telemetry_flags(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("reproduce", help="the paper's Cases 1-2 beside Tables 1-2 (main job)")
    p.add_argument("--plant", choices=["reduced", "jsbsim", "both"], default="both")
    p.add_argument("--out", type=Path, default=Path("out/reproduce"))
    p.add_argument("--overwrite", action="store_true")
    telemetry_flags(p)
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("scenarios", help="list the shipped scenarios and their purpose")
    p.set_defaults(func=cmd_scenarios)

    p = sub.add_parser("check", help="validate scenario files")
    p.add_argument("files", nargs="+", type=Path)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("schema", help="print (or write) the scenario JSON Schema")
    p.add_argument("--output", "-o", type=Path, default=None)
    p.set_defaults(func=cmd_schema)

    from . import bench_cli, montecarlo_cli, robustness_cli, validate_cli

    for mod in (montecarlo_cli, validate_cli, robustness_cli, bench_cli):
        mod.register(sub, telemetry_flags)
    return ap


def main(argv: list[str] | None = None) -> int:
    from .controllers import FunnelError
    from .files import OutputExistsError
    from .scenario import ScenarioError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (UserError, ScenarioError, OutputExistsError, FunnelError) as err:
        print(f"asv-jsbsim {args.command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"\nasv-jsbsim {args.command}: interrupted; finished results were kept",
              file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
