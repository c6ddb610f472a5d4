"""``asv-jsbsim compare A.json B.json``: the fields that differ between two result files."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import EXIT_DIVERGED, EXIT_OK, UsageError
from ..studies.compare import DEFAULT_IGNORE, Threshold, compare_files, load_thresholds
from .common import GLOBAL_FLAGS

__all__ = ["cmd_compare", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare", parents=[GLOBAL_FLAGS],
        help="diff two result files field by field (exit 1 when a field changed)",
        description="Compare two JSON result files of the tool (reproduce, validate, "
        "montecarlo summary.json/results.jsonl, run metrics.json, gate baselines) field by "
        "field (the lines of two .jsonl files matched by their run and controller). Numbers "
        "may differ by max(abs, rel·|A|), NaN equals only NaN; other values must be equal. "
        f"Ignored by default: {', '.join(DEFAULT_IGNORE)}.")
    p.add_argument("a", type=Path, metavar="A.json", help="the reference result file")
    p.add_argument("b", type=Path, metavar="B.json", help="the result file compared with it")
    p.add_argument("--rel", type=float, default=None, metavar="R",
                   help="default relative threshold (default 1e-9)")
    p.add_argument("--abs", type=float, default=None, metavar="X",
                   help="default absolute threshold (default 1e-12)")
    p.add_argument("--field", action="append", default=[], metavar="PATTERN=REL[,ABS]",
                   help="threshold of the fields matching PATTERN (* any text, e.g. "
                        "'*.ct_s=0,1e-3'); repeat; the first match wins")
    p.add_argument("--thresholds", type=Path, metavar="FILE.toml",
                   help="rel, abs, ignore = [...] and [fields] \"PATTERN\" = { rel, abs } "
                        "(default: none)")
    p.add_argument("--ignore", action="append", default=[], metavar="PATTERN",
                   help="also ignore the fields matching PATTERN; repeat")
    p.add_argument("--no-default-ignore", action="store_true",
                   help="compare provenance, wall-clock and tolerances-path fields too")
    p.add_argument("--allow-added", action="store_true",
                   help="fields only in B (new outputs) are not a change")
    p.add_argument("--max-rows", type=int, default=50, metavar="N",
                   help="changed fields shown (default 50; 0 = all)")
    p.set_defaults(func=cmd_compare)


def _rule(text: str) -> tuple[str, Threshold]:
    pattern, sep, values = text.rpartition("=")
    try:
        nums = [float(v) for v in values.split(",")]
        if not sep or not pattern or not 1 <= len(nums) <= 2 or not all(
                0 <= n < float("inf") for n in nums):
            raise ValueError
    except ValueError:
        raise UsageError(f"--field {text!r}: expected PATTERN=REL or PATTERN=REL,ABS with "
                         "finite numbers ≥ 0") from None
    return pattern, Threshold(nums[0], nums[1] if len(nums) == 2 else 0.0)


def cmd_compare(args: argparse.Namespace) -> int:
    for name in ("rel", "abs"):
        v = getattr(args, name)
        if v is not None and not 0 <= v < float("inf"):
            raise UsageError(f"--{name} {v}: must be a finite number ≥ 0")
    if args.max_rows < 0:
        raise UsageError(f"--max-rows {args.max_rows}: must be ≥ 0")
    rules = [_rule(f) for f in args.field]
    default, ignore = Threshold(), [*([] if args.no_default_ignore else DEFAULT_IGNORE)]
    if args.thresholds:
        file_default, file_rules, file_ignore = load_thresholds(args.thresholds)
        default = file_default or default
        rules += file_rules
        ignore += file_ignore
    default = Threshold(default.rel if args.rel is None else args.rel,
                        default.abs if args.abs is None else args.abs)
    result = compare_files(args.a, args.b, default=default, fields=rules,
                           ignore=[*ignore, *args.ignore], added_ok=args.allow_added)
    print(result.report(max_rows=args.max_rows))
    return EXIT_OK if result.ok else EXIT_DIVERGED
