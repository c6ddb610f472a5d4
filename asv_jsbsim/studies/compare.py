"""Field-by-field comparison of two result files of the tool (``asv-jsbsim compare``).

Any JSON the tool writes (``reproduction.json``, ``validation.json``, a Monte Carlo
``summary.json`` or ``results.jsonl``, a run's ``metrics.json``, a gate baseline, a golden
record) is flattened to dotted paths (``case1.jsbsim.ladrc.ct_s``, ``runs[3].status``; the
lines of two ``.jsonl`` files by their ``[run=3, controller=ladrc]``) and compared leaf by
leaf: numbers within a threshold max(abs, rel·|A|) (the first matching per-field rule, else
the default; NaN equals only NaN), everything else exactly. Provenance and wall-clock fields
are ignored by default (:data:`DEFAULT_IGNORE`).
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..errors import UsageError
from ..output.tables import grid, num

__all__ = ["DEFAULT_IGNORE", "Change", "Comparison", "Threshold", "compare", "compare_files",
           "flatten", "load_result", "load_thresholds"]

#: Fields that differ between any two runs: where and when a result was made, how long it took.
DEFAULT_IGNORE = ("provenance", "provenance.*", "*.provenance", "*.provenance.*",
                  "*created_utc", "*created", "*wall_s", "*wall_s.*", "*elapsed_s", "*cpu_load*",
                  "*cpu_s", "*cpu_s.*", "tolerances_file")  # (where it was installed)


@dataclass(frozen=True)
class Threshold:
    """A number may differ by max(abs, rel·|A|)."""

    rel: float = 1e-9
    abs: float = 1e-12

    def allowed(self, a: float) -> float:
        return max(self.abs, self.rel * abs(a))


@lru_cache(maxsize=256)
def _glob(pattern: str) -> re.Pattern:
    """``*`` any text (dots too), ``?`` one character; everything else literal."""
    return re.compile("".join(".*" if c == "*" else "." if c == "?" else re.escape(c)
                              for c in pattern) + r"\Z")


def _match(path: str, patterns: Iterable[str]) -> bool:
    return any(_glob(p).match(path) for p in patterns)


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """``{dotted path: leaf}``; an empty dict or list is a leaf of its own."""
    if isinstance(obj, dict) and obj:
        out: dict[str, Any] = {}
        for k, v in obj.items():
            out |= flatten(v, f"{prefix}.{k}" if prefix else str(k))
        return out
    if isinstance(obj, list) and obj:
        out = {}
        for i, v in enumerate(obj):
            out |= flatten(v, f"{prefix}[{i}]")
        return out
    return {prefix or "(root)": obj}


def _is_num(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _within(va: float, vb: float, th: Threshold) -> tuple[bool, float | None]:
    """(B equals A within ``th``, the allowed difference); NaN equals only NaN, ±inf itself."""
    try:
        fa, fb = float(va), float(vb)
    except OverflowError:  # an integer too large for a float: compare exactly
        return va == vb, None
    if not (math.isfinite(fa) and math.isfinite(fb)):
        return fa == fb or (math.isnan(fa) and math.isnan(fb)), None
    lim = th.allowed(fa)
    return abs(fb - fa) <= lim, lim


@dataclass(frozen=True)
class Change:
    """One field that differs: ``kind`` is changed, only in A, only in B."""

    path: str
    a: Any
    b: Any
    kind: str = "changed"
    allowed: float | None = None

    def delta(self) -> str:
        if self.kind == "changed" and _is_num(self.a) and _is_num(self.b):
            try:
                d = float(self.b) - float(self.a)
            except OverflowError:
                return "differs"
            if math.isnan(d):
                return "differs"
            rel = d / abs(self.a) if self.a and math.isfinite(self.a) else None
            return f"{d:+.3g}" + ("" if rel is None else f" ({rel:+.2%})")
        return self.kind if self.kind != "changed" else "differs"


def _show(x: Any) -> str:
    if x is None:
        return "null"
    if _is_num(x):
        s = num(x, 6)
    else:
        s = json.dumps(x, ensure_ascii=False) if not isinstance(x, str) else x
    return s if len(s) <= 40 else s[:37] + "..."


@dataclass
class Comparison:
    """The outcome: every change, how many fields were compared and ignored."""

    a_name: str
    b_name: str
    changes: list[Change] = field(default_factory=list)
    compared: int = 0
    ignored: int = 0
    added_ok: bool = False

    @property
    def failures(self) -> list[Change]:
        return [c for c in self.changes if not (self.added_ok and c.kind == "only in B")]

    @property
    def ok(self) -> bool:
        return not self.failures

    def headline(self) -> str:
        verdict = "same" if self.ok else f"{len(self.failures)} field(s) changed"
        return (f"{self.a_name} vs {self.b_name}: {verdict} ({self.compared} fields compared, "
                f"{self.ignored} ignored)")

    def table(self, markdown: bool = False, max_rows: int = 0) -> str:
        rows = [[c.path, "—" if c.kind == "only in B" else _show(c.a),
                 "—" if c.kind == "only in A" else _show(c.b), c.delta(),
                 "—" if c.allowed is None else num(c.allowed, 3)] for c in self.failures]
        more = len(rows) - max_rows if max_rows and len(rows) > max_rows else 0
        text = grid(["field", "A", "B", "B − A", "allowed"], rows[:max_rows or None], markdown)
        return text + (f"\n… and {more} more (--max-rows 0 shows all)" if more else "")

    def report(self, max_rows: int = 50) -> str:
        return self.headline() + ("" if self.ok else "\n\n" + self.table(max_rows=max_rows))


def compare(a: Any, b: Any, *, default: Threshold = Threshold(),
            fields: Sequence[tuple[str, Threshold]] = (), ignore: Iterable[str] = DEFAULT_IGNORE,
            added_ok: bool = False, names: tuple[str, str] = ("A", "B")) -> Comparison:
    """Compare two JSON documents; ``fields``: (pattern, threshold), the first match wins."""
    fa, fb = _flat(a, names[0]), _flat(b, names[1])
    ignore = tuple(ignore)
    out = Comparison(*names, added_ok=added_ok)
    for path in list(fa) + [p for p in fb if p not in fa]:
        if _match(path, ignore):
            out.ignored += 1
            continue
        out.compared += 1
        if path not in fb:
            out.changes.append(Change(path, fa[path], None, "only in A"))
        elif path not in fa:
            out.changes.append(Change(path, None, fb[path], "only in B"))
        else:
            va, vb = fa[path], fb[path]
            if _is_num(va) and _is_num(vb):
                th = next((t for p, t in fields if _glob(p).match(path)), default)
                same, lim = _within(va, vb, th)
                if not same:
                    out.changes.append(Change(path, va, vb, allowed=lim))
            elif va != vb or type(va) is not type(vb):
                out.changes.append(Change(path, va, vb))
    return out


def _flat(doc: Any, name: str) -> dict[str, Any]:
    try:
        return flatten(doc)
    except RecursionError:
        raise UsageError(f"{name}: nested too deeply to compare") from None


def _keyed_rows(rows: list) -> dict[str, Any]:
    """The lines of a ``.jsonl`` by their (run, controller), else by their position."""
    out: dict[str, Any] = {}
    for i, row in enumerate(rows):
        key = f"[{i}]"
        if (isinstance(row, dict) and isinstance(row.get("run"), int | str)
                and isinstance(row.get("controller"), str)):
            key = base = f"[run={row['run']}, controller={row['controller']}]"
            n = 2
            while key in out:  # the same pair twice: number the repeats
                key, n = f"{base}#{n}", n + 1
        out[key] = row
    return out


def load_result(path: str | Path) -> Any:
    """A JSON file (``.jsonl``: one document per line, as a list); UsageError if unreadable."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UsageError(f"{p}: file not found") from None
    except IsADirectoryError:
        raise UsageError(f"{p}: is a folder; give a result file (metrics.json, summary.json, "
                         "results.jsonl, ...)") from None
    except UnicodeDecodeError:
        raise UsageError(f"{p}: not a text file; give a JSON or JSONL result file") from None
    except OSError as err:
        raise UsageError(f"{p}: cannot read it: {err.strerror or err}") from None
    try:
        if p.suffix == ".jsonl":
            return [json.loads(line) for line in text.splitlines() if line.strip()]
        return json.loads(text)
    except RecursionError:
        raise UsageError(f"{p}: nested too deeply to read") from None
    except ValueError as err:  # JSONDecodeError, or an integer of more than 4300 digits
        raise UsageError(f"{p}: not JSON ({err})") from None


def load_thresholds(path: str | Path) -> tuple[Threshold | None, list[tuple[str, Threshold]],
                                               list[str]]:
    """A thresholds TOML: ``rel``, ``abs``, ``ignore = [patterns]`` and
    ``[fields] "pattern" = { rel = .., abs = .. }``; returns (default, rules, ignore)."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise UsageError(f"{p}: cannot read the thresholds: {err}") from None
    problems: list[str] = []

    def th(where: str, d: Any, base: Threshold) -> Threshold:
        if not isinstance(d, dict) or set(d) - {"rel", "abs"}:
            problems.append(f"{where}: expected {{ rel = .., abs = .. }}")
            return base
        vals = {k: d[k] for k in ("rel", "abs") if k in d}
        if not all(_is_num(v) and 0 <= v < 1e300 for v in vals.values()):  # inf, 10**400
            problems.append(f"{where}: rel and abs must be finite numbers ≥ 0")
            return base
        return replace(base, **{k: float(v) for k, v in vals.items()})

    extra = set(doc) - {"rel", "abs", "ignore", "fields"}
    problems += [f"{k}: unknown key (allowed: rel, abs, ignore, fields)" for k in sorted(extra)]
    default = th("(top level)", {k: doc[k] for k in ("rel", "abs") if k in doc}, Threshold()) \
        if ("rel" in doc or "abs" in doc) else None
    ignore = doc.get("ignore", [])
    if not (isinstance(ignore, list) and all(isinstance(x, str) for x in ignore)):
        problems.append("ignore: expected a list of patterns")
        ignore = []
    fields_doc = doc.get("fields", {})
    if not isinstance(fields_doc, dict):
        problems.append('fields: expected a table [fields] "pattern" = { rel = .., abs = .. }')
    rules = [(k, th(f"fields.{k}", v, default or Threshold()))
             for k, v in (fields_doc.items() if isinstance(fields_doc, dict) else [])]
    if problems:
        raise UsageError(f"{p}: " + "; ".join(problems))
    return default, rules, list(ignore)


def compare_files(a: str | Path, b: str | Path, **kwargs: Any) -> Comparison:
    """:func:`compare` of two result files; ``.jsonl`` lines are matched by their (run,
    controller) where they have one (the order of a parallel study's lines varies)."""
    docs = [load_result(p) for p in (a, b)]
    lines = [Path(p).suffix == ".jsonl" for p in (a, b)]
    kinds = [d.get("format") if isinstance(d, dict) else None for d in docs]
    if lines[0] != lines[1] or (None not in kinds and kinds[0] != kinds[1]):
        what = [".jsonl rows" if j else (k or "a JSON result") for j, k in zip(lines, kinds,
                                                                               strict=True)]
        raise UsageError(f"{a} ({what[0]}) and {b} ({what[1]}) are different kinds of result; "
                         "compare a file with one of its own kind")
    if all(lines):
        docs = [_keyed_rows(d) for d in docs]
    return compare(*docs, names=(str(a), str(b)), **kwargs)
