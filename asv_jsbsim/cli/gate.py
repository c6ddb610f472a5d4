"""``asv-jsbsim validate --check``: the regression gate's flags and its run (docs/validation.md,
"Regression gate"). Exit 0 when every quantity is inside its tolerance (and, with
``--baseline``, none moved beyond the drift rule), 1 otherwise, 2 on bad input."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import EXIT_DIVERGED, EXIT_OK, UsageError
from ..files import jsonable, write_json, write_text
from ..studies.validation.configurations import CONFIGURATIONS, configuration
from ..studies.validation.gate import load_baseline, run_gate
from ..studies.validation.tolerances import load_tolerances
from .common import check_file_target, log

__all__ = ["add_gate_flags", "check_jsbsim_dt", "cmd_check", "requested"]

_DEFAULT = "(shipped)"


def add_gate_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("regression gate (fails with exit status 1)")
    g.add_argument("--check", nargs="?", const=_DEFAULT, default=None, metavar="TOLERANCES",
                   help="check the agreement against a tolerances file (default: the shipped "
                        "validation/tolerances.toml); runs only the gate: no figures, no "
                        "telemetry, no output folder (--out, --loop, --integrators, "
                        "--no-sweep and --no-numerics are refused)")
    g.add_argument("--quick", action="store_true",
                   help="the file's quick profile (shipped: Case 1 only)")
    g.add_argument("--junit", type=Path, metavar="FILE",
                   help="write a JUnit XML report (default: none)")
    g.add_argument("--summary", type=Path, metavar="FILE",
                   help="write a Markdown summary (default: none)")
    g.add_argument("--baseline", type=Path, metavar="FILE",
                   help="also fail when a quantity moved from this baseline by more than the "
                        "file's [drift] rule (default: no baseline)")
    g.add_argument("--write-baseline", type=Path, metavar="FILE",
                   help="store every quantity and the full comparison as a baseline "
                        "(default: none)")


def requested(args: argparse.Namespace) -> bool:
    """Whether any gate flag was given (each implies ``--check``)."""
    return any(getattr(args, k, None) for k in ("check", "quick", "junit", "summary",
                                                "baseline", "write_baseline"))


def check_jsbsim_dt(dt: float | None, h: float) -> None:
    """``--jsbsim-dt`` must be at least 1e-5 s (the JSBSim plant's bound) and divide the
    sample period ``h``."""
    if dt is None:
        return
    ratio = h / dt if dt > 0 else 0.0
    if not (1e-5 <= dt <= h) or abs(ratio - round(ratio)) > 1e-6:
        raise UsageError(f"--jsbsim-dt {dt}: must be at least 1e-5 s and divide the sample "
                         f"period {h} s a whole number of times")


#: Flags of ``validate`` that the gate does not use: refused with ``--check``.
_NOT_WITH_CHECK = (("integrators", "--integrators"), ("loop", "--loop"),
                   ("no_sweep", "--no-sweep"), ("no_numerics", "--no-numerics"),
                   ("out", "--out"))


def _outputs(args: argparse.Namespace) -> list[Path]:
    """The files the gate will write, checked before any flight."""
    named = [(flag, f) for flag, f in (("--junit", args.junit), ("--summary", args.summary),
                                       ("--write-baseline", args.write_baseline))
             if f is not None]
    base = args.baseline.resolve() if args.baseline is not None else None
    for i, (flag, f) in enumerate(named):
        is_base = f.resolve() == base  # --write-baseline may update the baseline in place
        check_file_target(f, flag, overwrite=None if is_base else args.overwrite)
        same = [g for g, other in named[:i] if other.resolve() == f.resolve()]
        if same:
            raise UsageError(f"{same[0]} and {flag} name the same file {f}")
        if is_base and flag != "--write-baseline":
            raise UsageError(f"{flag}={f}: is the --baseline file; give another file")
    return [f for _, f in named]


def _configurations(names: list[str] | None) -> list[str] | None:
    """``--configuration``: the named ones plus paper_assumptions and full (always run)."""
    if not names:
        return None
    wanted = {configuration(n).name for n in names} | {"paper_assumptions", "full"}
    return [c.name for c in CONFIGURATIONS if c.name in wanted]


def cmd_check(args: argparse.Namespace) -> int:
    for key, flag in _NOT_WITH_CHECK:
        if getattr(args, key, None):
            raise UsageError(f"{flag} has no effect with --check (the gate flies the "
                             "tolerances file's settings); drop it")
    _outputs(args)
    configurations = _configurations(args.configuration)
    path = None if args.check in (None, _DEFAULT) else Path(args.check)
    tol = load_tolerances(path)
    if args.baseline:
        load_baseline(args.baseline)  # a bad baseline fails before the runs
    if getattr(args, "rerun", None) or getattr(args, "realtime", False):
        log.warning("--rerun/--realtime have no effect with --check")
    from ..scenario.load import find_scenario, load_scenario

    scenarios = ([load_scenario(find_scenario(s)) for s in args.scenario]
                 if args.scenario else None)
    if args.jsbsim_dt is not None:
        names = scenarios or [load_scenario(find_scenario(s))
                              for s in tol.profile(args.quick).scenarios]
        check_jsbsim_dt(args.jsbsim_dt, min(sc.sample_period_s for sc in names))
    result = run_gate(tol, quick=args.quick, scenarios=scenarios,
                      controller=args.controller, configurations=configurations,
                      jsbsim_dt=args.jsbsim_dt, baseline=args.baseline, progress=log.info)
    print(result.report())
    written = []
    if args.junit:
        write_text(args.junit, result.junit())
        written.append(f"JUnit XML {args.junit}")
    if args.summary:
        write_text(args.summary, result.markdown())
        written.append(f"summary {args.summary}")
    if args.write_baseline:
        write_json(args.write_baseline, jsonable(result.to_dict()))
        written.append(f"baseline {args.write_baseline}")
    if written:
        print("wrote " + ", ".join(written))
    return EXIT_OK if result.ok else EXIT_DIVERGED
