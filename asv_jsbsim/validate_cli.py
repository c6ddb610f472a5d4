"""``asv-jsbsim validate``: the reduced model (eqs. 1–4) against JSBSim (see docs/validation.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DEFAULT_OUT = Path("out/validate")


def cmd_validate(args: argparse.Namespace) -> int:
    from .cli import UserError, _telemetry
    from .files import prepare_output_dir
    from .runner import find_scenario
    from .scenario import load_scenario
    from .validate import CONFIGURATIONS, DEFAULT_SCENARIOS, ablation_table, configuration, validate

    scenarios = [load_scenario(find_scenario(s)) for s in (args.scenario or DEFAULT_SCENARIOS)]
    controller = args.controller.replace("-", "_")
    for sc in scenarios:
        if controller not in sc.controllers:
            raise UserError(f"--controller {args.controller}: scenario {sc.name!r} has "
                            f"{', '.join(sc.controllers)}")
    if args.configuration:
        try:
            wanted = {configuration(n).name for n in args.configuration}
        except KeyError as err:
            raise UserError(f"--configuration: {err.args[0]}") from None
        wanted |= {"paper_assumptions", "full"}
        confs = [c for c in CONFIGURATIONS if c.name in wanted]
    else:
        confs = list(CONFIGURATIONS)
    if args.jsbsim_dt is not None:
        h = min(sc.sample_period_s for sc in scenarios)
        ratio = h / args.jsbsim_dt
        if not args.jsbsim_dt > 0 or abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise UserError(f"--jsbsim-dt {args.jsbsim_dt}: must divide the sample period "
                            f"{h} s a whole number of times")
    out = prepare_output_dir(args.out, overwrite=args.overwrite)
    tel = _telemetry(args, out, "validation")

    def observers(label: str):
        return [tel.observer(label)] if tel else []

    def say(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    report = validate(scenarios, controller, out, configurations=confs,
                      jsbsim_dt=args.jsbsim_dt, numerics=not args.no_numerics,
                      sweep=not args.no_sweep, observers=observers if tel else None,
                      progress=say)
    rrd = tel.close() if tel else None
    print(ablation_table(report["scenarios"]))
    for line in report["summary"]:
        print("\n" + line)
    print(f"\nwrote {out}/validation.json, {out}/validation.md, figures"
          + (f", {rrd}" if rrd else ""))
    return 0


def register(sub, telemetry_flags) -> None:
    """Add the ``validate`` subcommand to the CLI's subparsers."""
    p = sub.add_parser(
        "validate", help="the reduced model against JSBSim: assumption ablation, "
        "linearisation sweep (issue 5)")
    p.add_argument("--scenario", action="append", default=None, metavar="S",
                   help="a .toml file or a shipped scenario name; repeat for several "
                        "(default: case1_nominal and doublet)")
    p.add_argument("--controller", default="ladrc_ppc",
                   help="a controller of every scenario (default: ladrc_ppc)")
    p.add_argument("--configuration", action="append", default=None, metavar="NAME",
                   help="restrict to these JSBSim configurations (paper_assumptions and full "
                        "are always run); default: all")
    p.add_argument("--jsbsim-dt", type=float, default=None, metavar="S",
                   help="JSBSim's dt (default: the scenario's, i.e. the sample period)")
    p.add_argument("--no-numerics", action="store_true",
                   help="skip the dt / latency study of paper_assumptions")
    p.add_argument("--no-sweep", action="store_true", help="skip the linearisation sweep")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    p.add_argument("--overwrite", action="store_true", help="replace earlier results in --out")
    telemetry_flags(p)
    p.set_defaults(func=cmd_validate)
