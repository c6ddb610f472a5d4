"""``asv-jsbsim scenarios``, ``init``, ``check`` and ``schema``: the shipped scenarios, a new
scenario file, validating files, the JSON Schema."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from ..errors import EXIT_OK, EXIT_USAGE, AsvError, UsageError
from ..files import write_text
from ..resources import scenario_dir
from ..scenario.load import (
    find_scenario,
    json_schema,
    load_scenario,
    parse_scenario,
    scenario_purpose,
    shipped_scenarios,
)
from ..scenario.schema import Scenario
from ..scenario.template import scenario_template
from .common import GLOBAL_FLAGS, aircraft_fallback, log

__all__ = ["cmd_check", "cmd_init", "cmd_scenarios", "cmd_schema", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenarios", parents=[GLOBAL_FLAGS],
                       help="list the shipped scenarios and their purpose")
    p.set_defaults(func=cmd_scenarios)

    p = sub.add_parser("init", parents=[GLOBAL_FLAGS], help="write a new, commented scenario "
                       "file to start from",
                       description="Write NAME.toml: every field of a scenario with its value, "
                       "meaning and unit, copied from a shipped scenario; edit it, then "
                       "`asv-jsbsim check NAME.toml` and `asv-jsbsim run NAME.toml`.")
    p.add_argument("name", help="the new scenario's name (letters, digits, '_', '-', '.'); the "
                   "file is NAME.toml")
    p.add_argument("--from", dest="source", default="case1_nominal", metavar="SCENARIO",
                   help="start from this shipped scenario or file (default case1_nominal)")
    p.add_argument("--output", "-o", type=Path, default=None, metavar="FILE",
                   help="the file to write (default: NAME.toml in the current folder)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing file (default: refuse)")
    p.set_defaults(func=cmd_init)

    p = sub.add_parser("check", parents=[GLOBAL_FLAGS], help="validate scenario files",
                       description="Validate scenario files without running them; every "
                       "problem of every file is listed. Exit 0 if all are valid, 2 if not.")
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="scenario files (.toml) or shipped scenario names")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("schema", parents=[GLOBAL_FLAGS],
                       help="print (or write) the scenario JSON Schema",
                       description="The JSON Schema of scenario files, for editors (see the "
                       "README: Taplo / Even Better TOML).")
    p.add_argument("--output", "-o", type=Path, default=None, metavar="FILE",
                   help="write the schema to FILE (default: print it)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --output file (default: refuse)")
    p.set_defaults(func=cmd_schema)


def cmd_scenarios(args: argparse.Namespace) -> int:
    found = shipped_scenarios()
    if not found:
        raise AsvError("no shipped scenarios found (the installation lacks its data files)")
    for p in found:
        print(f"{p.stem:22s} {scenario_purpose(p)}")
    return EXIT_OK


def cmd_check(args: argparse.Namespace) -> int:
    """Validate scenario files without running them; report every bad file, not the first."""
    bad = 0
    for f in args.files:
        try:
            sc = load_scenario(find_scenario(f))
        except AsvError as err:
            bad += 1
            print(f"asv-jsbsim check: error: {err}", file=sys.stderr)
            continue
        print(f"{f}: ok ({sc.name})")
    if bad:
        log.warning(f"{bad} of {len(args.files)} file(s) invalid")
    return EXIT_USAGE if bad else EXIT_OK


def _target(path: Path | None, default: Path, overwrite: bool) -> Path:
    out = path if path is not None else default
    if str(out).strip() in ("", "."):
        raise UsageError("give a file name")
    if out.is_dir():
        raise UsageError(f"{out}: is a folder; give a file path")
    if out.exists() and not overwrite:
        raise UsageError(f"{out} exists (use --overwrite to replace it)")
    return out


def cmd_init(args: argparse.Namespace) -> int:
    if args.name.endswith(".toml") and len(args.name) > 5:  # `init mine.toml`: the name is mine
        args.name = args.name[:-5]
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}", args.name) or ".." in args.name:
        raise UsageError(f"scenario name {args.name!r}: use letters, digits, '_', '-', '.' "
                         "(it is a label, not a path)")
    out = _target(args.output, Path(f"{args.name}.toml"), args.overwrite)

    def make() -> tuple[Scenario, Scenario]:
        base = load_scenario(find_scenario(args.source))
        return base, parse_scenario({
            **base.model_dump(mode="json", exclude_unset=True), "name": args.name,
            "description": f"{base.description} (started from {base.name})"
            if base.description else f"started from {base.name}"}, args.name)

    (base, sc), shipped = aircraft_fallback(make)
    if shipped:
        log.warning(f"your aircraft root has no {sc.plant.aircraft!r}: set [plant] aircraft in "
                    f"{out} to one of yours before flying it")
    schema = (scenario_dir() / "scenario.schema.json").resolve()
    write_text(out, scenario_template(sc, schema_path=str(schema) if schema.is_file() else None))
    print(f"wrote {out} (from {base.name}); check it with `asv-jsbsim check {out}` and fly it "
          f"with `asv-jsbsim run {out}`")
    return EXIT_OK


def cmd_schema(args: argparse.Namespace) -> int:
    text = json_schema()
    if args.output is None:
        sys.stdout.write(text)
        return EXIT_OK
    out = _target(args.output, args.output, args.overwrite)
    write_text(out, text)
    print(f"wrote {out}")
    return EXIT_OK
