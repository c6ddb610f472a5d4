"""Tolerances of the regression gate (``asv-jsbsim validate --check``), read from TOML.

The shipped file is ``validation/tolerances.toml`` (:func:`default_tolerances_path`)::

    [gate]                         # what the gate runs; command-line flags override it
    controller = "ladrc_ppc"
    scenarios = ["case1_nominal", "doublet"]      # shipped names or paths (relative to here)
    configurations = ["paper_assumptions", "full"]
    linearisation = true           # JSBSim's linear model at the first scenario's condition
    [gate.quick]                   # --quick: replaces these keys of [gate]
    scenarios = ["case1_nominal"]

    [drift]                        # --baseline: a quantity may move by max(abs, rel·|baseline|)
    rel = 0.01
    abs = 1e-6
    quantities = { d_ct_s = { abs = 1.5e-3 } }    # per quantity

    [tolerances.case1_nominal.full]               # scenario (or "linearisation"), configuration
    max_dtheta_deg = { max = 0.0275, reason = "pitch damping: ..." }
    rel_d_acc_deg2_s = { min = -0.8, max = -0.65, reason = "..." }

``max`` alone bounds |value|; with ``min`` the value itself must lie in [min, max]. Every entry
states its ``reason``. Every problem of a file is reported at once (:class:`ToleranceError`).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ...errors import ToleranceError
from ...resources import validation_dir
from .configurations import CONFIGURATIONS
from .quantities import LINEARISATION, is_known

__all__ = ["DriftRule", "GateSettings", "Tolerance", "Tolerances", "default_tolerances_path",
           "load_tolerances", "parse_tolerances"]

_CONFIGS = tuple(c.name for c in CONFIGURATIONS)
_LINEARISED = ("paper_assumptions", "full")


def default_tolerances_path() -> Path:
    """The shipped tolerances file."""
    return validation_dir() / "tolerances.toml"


@dataclass(frozen=True)
class Tolerance:
    """Allowed range of one quantity: |value| ≤ ``max``, or ``min`` ≤ value ≤ ``max``."""

    max: float
    reason: str
    min: float | None = None

    def excess(self, value: float | None) -> float | None:
        """How far ``value`` lies outside (0 inside; None when there is no value). A value at
        its bound within float rounding (1e-9 of the bound: a difference of sample times such
        as 1.36 − 1.28 s) is at the bound, inside."""
        if value is None:
            return None
        if self.min is None:
            ex = max(abs(value) - self.max, 0.0)
        else:
            ex = max(self.min - value, value - self.max, 0.0)
        return 0.0 if ex <= 1e-9 * max(abs(self.max), abs(self.min or 0.0)) else ex

    def allows(self, value: float | None) -> bool:
        return value is not None and self.excess(value) == 0.0

    def text(self) -> str:
        return f"≤ {self.max:.4g}" if self.min is None else f"[{self.min:.4g}, {self.max:.4g}]"

    def to_dict(self) -> dict:
        return {"max": self.max, "reason": self.reason} | (
            {} if self.min is None else {"min": self.min})


@dataclass(frozen=True)
class DriftRule:
    """Allowed move from a baseline: max(abs, rel·|baseline|)."""

    rel: float = 0.01
    abs: float = 1e-6

    def allowed(self, baseline: float) -> float:
        return max(self.abs, self.rel * abs(baseline))


@dataclass(frozen=True)
class GateSettings:
    """What the gate runs."""

    controller: str = "ladrc_ppc"
    scenarios: tuple[str, ...] = ("case1_nominal", "doublet")
    configurations: tuple[str, ...] = ("paper_assumptions", "full")
    linearisation: bool = True
    jsbsim_dt_s: float | None = None


@dataclass(frozen=True)
class Tolerances:
    """A parsed tolerances file: settings, the quick profile, bounds and drift rules."""

    source: str
    settings: GateSettings = GateSettings()
    quick: GateSettings | None = None
    #: (scenario or "linearisation", configuration, quantity) → Tolerance, in file order
    limits: Mapping[tuple[str, str, str], Tolerance] = field(default_factory=dict)
    drift: DriftRule = DriftRule()
    drift_quantities: Mapping[str, DriftRule] = field(default_factory=dict)

    def profile(self, quick: bool = False) -> GateSettings:
        """The settings of the default or the quick profile."""
        if not quick:
            return self.settings
        return self.quick or replace(self.settings, scenarios=self.settings.scenarios[:1])

    def drift_rule(self, quantity: str) -> DriftRule:
        return self.drift_quantities.get(quantity, self.drift)


class _Problems(list):
    def number(self, where: str, v: Any, *, positive: bool = False) -> float | None:
        if isinstance(v, bool) or not isinstance(v, int | float) or not abs(v) < 1e300:
            self.append(f"{where}: expected a finite number, got {v!r:.40}")  # nan, 10**400
            return None
        if positive and v < 0:
            self.append(f"{where}: must not be negative, got {v!r}")
            return None
        return float(v)

    def table(self, where: str, v: Any) -> dict:
        if not isinstance(v, dict):
            self.append(f"{where}: expected a table, got {v!r}")
            return {}
        return v

    def unknown(self, where: str, d: dict, allowed: tuple[str, ...]) -> None:
        for k in d:
            if k not in allowed:
                self.append(f"{where}.{k}: unknown key (allowed: {', '.join(allowed)})")


def _settings(p: _Problems, where: str, d: dict, base: GateSettings,
              folder: Path | None) -> GateSettings:
    keys = ("controller", "scenarios", "configurations", "linearisation", "jsbsim_dt_s")
    p.unknown(where, d, (*keys, "quick") if where == "gate" else keys)
    out: dict[str, Any] = {}
    if "controller" in d:
        if isinstance(d["controller"], str) and d["controller"]:
            out["controller"] = d["controller"]
        else:
            p.append(f"{where}.controller: expected a controller name")
    for key in ("scenarios", "configurations"):
        if key in d:
            v = d[key]
            if not (isinstance(v, list) and v and all(isinstance(x, str) and x for x in v)):
                p.append(f"{where}.{key}: expected a non-empty list of names")
                continue
            out[key] = tuple(v)
    for name in out.get("configurations", ()):
        if name not in _CONFIGS:
            p.append(f"{where}.configurations: unknown configuration {name!r} "
                     f"(known: {', '.join(_CONFIGS)})")
    if folder is not None and "scenarios" in out:  # paths relative to the tolerances file
        out["scenarios"] = tuple(str(folder / s) if s.endswith(".toml") else s
                                 for s in out["scenarios"])
    if "linearisation" in d:
        if isinstance(d["linearisation"], bool):
            out["linearisation"] = d["linearisation"]
        else:
            p.append(f"{where}.linearisation: expected true or false")
    if "jsbsim_dt_s" in d:
        dt = p.number(f"{where}.jsbsim_dt_s", d["jsbsim_dt_s"], positive=True)
        if dt is not None and not 1e-5 <= dt <= 0.1:  # the JSBSim plant's bounds
            p.append(f"{where}.jsbsim_dt_s: expected 1e-5 to 0.1 s, got {dt:g}")
        elif dt is not None:
            out["jsbsim_dt_s"] = dt
    return replace(base, **out)


def _tolerance(p: _Problems, where: str, v: Any) -> Tolerance | None:
    if isinstance(v, int | float) and not isinstance(v, bool):
        p.append(f"{where}: give a table {{ max = {v}, reason = \"...\" }} (every bound states "
                 "its reason)")
        return None
    d = p.table(where, v)
    if not d:
        return None
    p.unknown(where, d, ("max", "min", "reason"))
    n0 = len(p)
    hi = p.number(f"{where}.max", d["max"]) if "max" in d else None
    if "max" not in d:
        p.append(f"{where}: missing 'max'")
    lo = p.number(f"{where}.min", d["min"]) if "min" in d else None
    reason = d.get("reason")
    if not (isinstance(reason, str) and reason.strip()):
        p.append(f"{where}: missing 'reason' (why this bound)")
    if hi is not None and lo is None and hi < 0:
        p.append(f"{where}.max: bounds |value|, must not be negative (give min for a range)")
    if hi is not None and lo is not None and lo > hi:
        p.append(f"{where}: min {lo:g} is above max {hi:g}")
    if len(p) > n0:
        return None
    return Tolerance(hi, reason.strip(), lo)


def _drift(p: _Problems, d: dict, where: str, base: DriftRule) -> DriftRule:
    p.unknown(where, d, ("rel", "abs", "quantities") if where == "drift" else ("rel", "abs"))
    kw = {}
    for key in ("rel", "abs"):
        if key in d:
            x = p.number(f"{where}.{key}", d[key], positive=True)
            if x is not None:
                kw[key] = x
    return replace(base, **kw)


def parse_tolerances(doc: dict, source: str = "<tolerances>",
                     folder: Path | None = None) -> Tolerances:
    """Check a tolerances document; :class:`ToleranceError` lists every problem."""
    p = _Problems()
    p.unknown("(top level)", doc, ("gate", "drift", "tolerances"))
    gate = p.table("gate", doc.get("gate", {}))
    settings = _settings(p, "gate", gate, GateSettings(), folder)
    quick = None
    if "quick" in gate:
        quick = _settings(p, "gate.quick", p.table("gate.quick", gate["quick"]), settings,
                          folder)
    drift_doc = p.table("drift", doc.get("drift", {}))
    drift = _drift(p, drift_doc, "drift", DriftRule())
    per_q = {q: _drift(p, p.table(f"drift.quantities.{q}", v), f"drift.quantities.{q}", drift)
             for q, v in p.table("drift.quantities", drift_doc.get("quantities", {})).items()}
    p += [f"drift.quantities.{q}: unknown quantity (see docs/validation.md, 'Regression gate')"
          for q in per_q if not any(is_known(s, q) for s in ("any scenario", LINEARISATION))]
    limits: dict[tuple[str, str, str], Tolerance] = {}
    for scope, confs in p.table("tolerances", doc.get("tolerances", {})).items():
        for conf, quantities in p.table(f"tolerances.{scope}", confs).items():
            where = f"tolerances.{scope}.{conf}"
            allowed = _LINEARISED if scope == LINEARISATION else _CONFIGS
            if conf not in allowed:
                p.append(f"{where}: unknown configuration {conf!r} (known here: "
                         f"{', '.join(allowed)})")
                continue
            for q, v in p.table(where, quantities).items():
                if not is_known(scope, q):
                    p.append(f"{where}.{q}: unknown quantity (see docs/validation.md, "
                             "'Regression gate')")
                    continue
                t = _tolerance(p, f"{where}.{q}", v)
                if t is not None:
                    limits[(scope, conf, q)] = t
    if not limits and not p:
        p.append("tolerances: no tolerance given; nothing to check")
    if p:
        raise ToleranceError(source, list(p))
    return Tolerances(source, settings, quick, limits, drift, per_q)


def load_tolerances(path: str | Path | None = None) -> Tolerances:
    """Read a tolerances file (default: the shipped one)."""
    path = Path(path) if path is not None else default_tolerances_path()
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ToleranceError(str(path), ["file not found"]) from None
    except (OSError, UnicodeDecodeError) as err:
        raise ToleranceError(str(path), [f"cannot read it: {err}"]) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ToleranceError(str(path), [f"not valid TOML: {err}"]) from None
    return parse_tolerances(doc, str(path), path.resolve().parent)
