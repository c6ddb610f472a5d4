"""``asv-jsbsim validate``: the reduced model (eqs. 1–4) against JSBSim (docs/validation.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import EXIT_OK, UsageError
from ..files import output_folder
from ..scenario.build import controller_names
from ..scenario.load import find_scenario, load_scenario
from ..studies.validation import (
    CONFIGURATIONS,
    DEFAULT_CONTROLLER,
    DEFAULT_SCENARIOS,
    ablation_table,
    configuration,
    validate,
)
from . import gate
from .common import (
    GLOBAL_FLAGS,
    add_loop_flag,
    add_out_flags,
    add_telemetry_flags,
    close_after_failure,
    log,
    make_telemetry,
    recording_note,
    with_loop,
)

__all__ = ["DEFAULT_OUT", "cmd_validate", "register"]

DEFAULT_OUT = Path("out/validate")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate", parents=[GLOBAL_FLAGS],
        help="the reduced model against JSBSim: assumption ablation, linearisation sweep",
        description="Fly the same scenario and controller on the reduced model and on JSBSim "
        "with the reduced model's assumptions switched on one at a time; compare the "
        "responses, the metrics and JSBSim's own linearisation.")
    p.add_argument("--scenario", action="append", default=None, metavar="S",
                   help="a .toml file or a shipped scenario name; repeat for several "
                        "(default: case1_nominal and doublet)")
    p.add_argument("--controller", default=None,
                   help="a controller of every scenario (default: ladrc_ppc)")
    p.add_argument("--configuration", action="append", default=None, metavar="NAME",
                   help="restrict to these JSBSim configurations (paper_assumptions and full "
                        "are always run); default: all")
    p.add_argument("--jsbsim-dt", type=float, default=None, metavar="S",
                   help="JSBSim's dt (default: the scenario's, i.e. the sample period)")
    p.add_argument("--no-numerics", action="store_true",
                   help="skip the dt / latency study of paper_assumptions")
    p.add_argument("--no-sweep", action="store_true", help="skip the linearisation sweep")
    p.add_argument("--integrators", default=None, metavar="RATE,ATTITUDE",
                   help="JSBSim's integrators of the rotational rate and attitude, e.g. 1,4 "
                        "(1 Euler, 2 trapezoidal, 3 AB2, 4 AB3, 5 AB4; default JSBSim's 1,1)")
    add_loop_flag(p)
    add_out_flags(p, DEFAULT_OUT, overwrite_also="--junit, --summary or --write-baseline file")
    add_telemetry_flags(p)
    gate.add_gate_flags(p)
    p.set_defaults(func=cmd_validate)


def _integrators(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        rate, attitude = (int(x) for x in text.split(","))
    except ValueError:
        raise UsageError(f"--integrators {text!r}: give two integers RATE,ATTITUDE") from None
    if not (1 <= rate <= 5 and 1 <= attitude <= 5):
        raise UsageError(f"--integrators {text!r}: each is 1-5 (1 Euler, 2 trapezoidal, 3 AB2, "
                         "4 AB3, 5 AB4)")
    return rate, attitude


def cmd_validate(args: argparse.Namespace) -> int:
    if gate.requested(args):
        return gate.cmd_check(args)
    integrators = _integrators(args.integrators)
    scenarios = [with_loop(load_scenario(find_scenario(s)), args.loop, "jsbsim")
                 for s in (args.scenario or DEFAULT_SCENARIOS)]
    if integrators is not None:
        scenarios = [sc.model_copy(update={"plant": sc.plant.model_copy(
            update={"rotational_integrators": integrators})}) for sc in scenarios]
    controller = controller_names(scenarios[0], args.controller or DEFAULT_CONTROLLER)[0]
    for sc in scenarios[1:]:
        controller_names(sc, controller)
    if args.configuration:
        wanted = {configuration(n).name for n in args.configuration}
        wanted |= {"paper_assumptions", "full"}
        confs = [c for c in CONFIGURATIONS if c.name in wanted]
    else:
        confs = list(CONFIGURATIONS)
    gate.check_jsbsim_dt(args.jsbsim_dt, min(sc.sample_period_s for sc in scenarios))
    with output_folder(args.out or DEFAULT_OUT, overwrite=args.overwrite,
                       command="asv-jsbsim validate") as out:
        tel = make_telemetry(args, out, "validation", layout="validation")

        def observers(label: str):
            return [tel.observer(label)] if tel else []

        try:
            report = validate(scenarios, controller, out, configurations=confs,
                              jsbsim_dt=args.jsbsim_dt, numerics=not args.no_numerics,
                              sweep=not args.no_sweep, observers=observers if tel else None,
                              progress=log.info)
        except BaseException:
            close_after_failure(tel)
            raise
        rrd = tel.close() if tel else None
    print(ablation_table(report["scenarios"]))
    for line in report["summary"]:
        print("\n" + line)
    n = sum(1 for p in out.iterdir() if p.is_file() and not p.name.startswith("."))
    print(f"\nwrote {n} files to {out} (validation.json, validation.md, figures"
          + recording_note(out, rrd) + ")")
    return EXIT_OK
