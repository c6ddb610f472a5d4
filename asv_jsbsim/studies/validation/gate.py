"""The regression gate: the reduced model against JSBSim, checked against tolerances as data.

:func:`run_gate` flies the gate's scenarios in its configurations on both plants
(:func:`.pairs.validate_scenario`, no figures), linearises JSBSim at the first scenario's
flight condition, forms the :mod:`.quantities` and checks every one that has a tolerance
(:mod:`.tolerances`). With a baseline (an earlier :meth:`GateResult.to_dict`) it also flags
every quantity that moved by more than the drift rule, inside its tolerance or not.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ...errors import AsvError, ToleranceError, UsageError
from ...output.junit import JUnitCase, junit_xml
from ...output.tables import grid, num
from ...provenance import provenance
from ...scenario.build import controller_names, flight_condition
from ...scenario.load import find_scenario, load_scenario, shipped_scenarios
from ...scenario.schema import Scenario
from .configurations import configuration
from .linearisation import linearisation_point
from .pairs import validate_scenario
from .quantities import LINEARISATION, closed_loop_quantities, describe, linear_quantities
from .tolerances import Tolerance, Tolerances, load_tolerances

__all__ = ["BASELINE_FORMAT", "Check", "Drift", "GateResult", "load_baseline", "run_gate"]

BASELINE_FORMAT = "asv-jsbsim gate baseline"
_MISSING = "not measured"


@dataclass(frozen=True)
class Check:
    """One quantity against its tolerance."""

    scenario: str
    configuration: str
    quantity: str
    measured: float | None
    tolerance: Tolerance
    present: bool = True

    @property
    def ok(self) -> bool:
        return self.present and self.tolerance.allows(self.measured)

    def outside_by(self) -> str:
        if not self.present:
            return _MISSING
        ex = self.tolerance.excess(self.measured)
        if ex is None:
            return "null (not formed on one plant)"
        t = self.tolerance
        bound = t.max if t.min is None or self.measured > t.max else t.min
        if not bound:
            return num(ex, 3)
        r = ex / abs(bound)
        return f"{num(ex, 3)} ({r:.0%} beyond)" if r < 10 else f"{num(ex, 3)} ({r + 1:.3g}×)"

    def to_dict(self) -> dict:
        return {"scenario": self.scenario, "configuration": self.configuration,
                "quantity": self.quantity, "measured": self.measured,
                "allowed": self.tolerance.to_dict(), "ok": self.ok,
                "excess": self.tolerance.excess(self.measured) if self.present else None}


@dataclass(frozen=True)
class Drift:
    """One quantity against its baseline value."""

    scenario: str
    configuration: str
    quantity: str
    baseline: float | None
    measured: float | None
    allowed: float
    present: bool = True
    #: the baseline has the quantity (False: a baseline of another gate, e.g. a --quick one)
    in_baseline: bool = True

    @property
    def ok(self) -> bool:
        if not (self.present and self.in_baseline):
            return False
        if self.baseline is None or self.measured is None:
            return self.baseline is None and self.measured is None
        return abs(self.measured - self.baseline) <= self.allowed

    def moved(self) -> str:
        if not self.in_baseline:
            return "not in the baseline"
        if not self.present:
            return _MISSING
        if self.baseline is None or self.measured is None:
            return "null ↔ number"
        d = self.measured - self.baseline
        rel = f" ({d / abs(self.baseline):+.1%})" if self.baseline else ""
        return f"{d:+.3g}{rel}"


@dataclass
class GateResult:
    """Everything one gate run measured and checked; :meth:`to_dict` is a baseline file."""

    settings: dict
    tolerances_file: str
    measured: dict[str, dict[str, dict[str, float | None]]]
    comparisons: dict
    checks: list[Check]
    drift: list[Drift] = field(default_factory=list)
    unchecked: list[str] = field(default_factory=list)
    not_run: int = 0
    elapsed_s: float = 0.0

    @property
    def failures(self) -> list[Check]:
        return [c for c in self.checks if not c.ok]

    @property
    def drifted(self) -> list[Drift]:
        return [d for d in self.drift if not d.ok]

    @property
    def ok(self) -> bool:
        return not self.failures and not self.drifted

    def headline(self) -> str:
        n, f = len(self.checks), len(self.failures)
        out = (f"gate {'passed' if self.ok else 'FAILED'}: {n - f} of {n} quantities inside "
               f"their tolerance")
        if self.drift:
            new = [d for d in self.drift if not d.in_baseline]
            compared = len(self.drift) - len(new)
            out += (f"; {len(self.drifted) - len(new)} of {compared} moved beyond the drift "
                    "rule")
            if new:
                where = sorted({d.scenario for d in new})
                out += (f"; {len(new)} not in the baseline ({', '.join(where)}: a baseline of "
                        "another gate?)")
        return out + f" ({self.elapsed_s:.1f} s; tolerances {self.tolerances_file})"

    def failure_table(self, markdown: bool = False) -> str:
        rows = [[c.scenario, c.configuration, c.quantity, num(c.measured), c.tolerance.text(),
                 c.outside_by()] for c in self.failures]
        return grid(["scenario", "configuration", "quantity", "measured", "allowed",
                     "outside by"], rows, markdown)

    def drift_table(self, markdown: bool = False) -> str:
        rows = [[d.scenario, d.configuration, d.quantity, num(d.baseline), num(d.measured),
                 d.moved(), num(d.allowed, 3)] for d in self.drifted]
        return grid(["scenario", "configuration", "quantity", "baseline", "measured", "moved",
                     "allowed move"], rows, markdown)

    def report(self) -> str:
        """Plain text for the terminal: the headline and what failed."""
        parts = [self.headline()]
        if self.failures:
            parts.append("outside the tolerance:\n" + self.failure_table())
        if self.drifted:
            parts.append("moved from the baseline:\n" + self.drift_table())
        if self.unchecked:
            parts.append("measured but without a tolerance: " + ", ".join(self.unchecked))
        if self.not_run:
            parts.append(f"{self.not_run} tolerances of the file apply to scenarios or "
                         "configurations this gate did not run")
        return "\n\n".join(parts)

    def markdown(self) -> str:
        """The Markdown summary: verdict, failures, drift and every check with its reason."""
        md = ["# Regression gate: reduced model against JSBSim", "", self.headline(), ""]
        if self.failures:
            md += ["## Outside the tolerance", "", self.failure_table(True), ""]
        if self.drifted:
            md += ["## Moved from the baseline", "", self.drift_table(True), ""]
        rows = [[c.scenario, f"`{c.configuration}`", f"`{c.quantity}`", num(c.measured),
                 c.tolerance.text(), "ok" if c.ok else "**FAIL**", c.tolerance.reason]
                for c in self.checks]
        md += ["## Every check", "", grid(["scenario", "configuration", "quantity", "measured",
                                           "allowed", "", "reason"], rows, True), ""]
        return "\n".join(md)

    def junit(self) -> str:
        suites: dict[str, list[JUnitCase]] = {}
        for c in self.checks:
            msg = None if c.ok else (f"{c.quantity} = {num(c.measured)} outside "
                                     f"{c.tolerance.text()} by {c.outside_by()}")
            suites.setdefault(f"validate.{c.scenario}.{c.configuration}", []).append(JUnitCase(
                f"validate.{c.scenario}.{c.configuration}", c.quantity, msg,
                f"{describe(c.quantity)}\nmeasured {num(c.measured, 6)}, allowed "
                f"{c.tolerance.text()}\nreason: {c.tolerance.reason}"))
        for d in self.drift:
            msg = None if d.ok else (f"{d.quantity} moved {d.moved()} from {num(d.baseline)} "
                                     f"(allowed {num(d.allowed, 3)})")
            suites.setdefault("validate.drift", []).append(JUnitCase(
                f"validate.drift.{d.scenario}.{d.configuration}", d.quantity, msg,
                f"baseline {num(d.baseline, 6)}, measured {num(d.measured, 6)}"))
        return junit_xml(suites, name="asv-jsbsim validate --check", time_s=self.elapsed_s)

    def to_dict(self) -> dict:
        """The baseline: settings, every quantity, every check and the full comparison."""
        return {"format": BASELINE_FORMAT, "version": 1, "provenance": provenance(),
                "settings": self.settings, "tolerances_file": self.tolerances_file,
                "ok": self.ok, "quantities": self.measured,
                "checks": [c.to_dict() for c in self.checks], "comparisons": self.comparisons}


def _number_or_null(v: object) -> bool:
    if v is None:
        return True
    if isinstance(v, bool) or not isinstance(v, int | float):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer too large for a float
        return False


def _short(v: object) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def _baseline_problems(doc: object) -> list[str]:
    """What makes ``doc`` unusable as a baseline (empty if nothing)."""
    if not (isinstance(doc, dict) and doc.get("format") == BASELINE_FORMAT):
        return ["not a baseline of asv-jsbsim validate --check (write one with "
                "--write-baseline)"]
    problems = []
    if not isinstance(doc.get("settings", {}), dict):
        problems.append("settings: expected a table")
    quantities = doc.get("quantities")
    if not isinstance(quantities, dict):
        return [*problems, "quantities: expected a table {scenario: {configuration: "
                           "{quantity: number}}}"]
    for scope, confs in quantities.items():
        if not isinstance(confs, dict):
            problems.append(f"quantities.{scope}: expected a table of configurations, got "
                            f"{_short(confs)}")
            continue
        for conf, values in confs.items():
            if not isinstance(values, dict):
                problems.append(f"quantities.{scope}.{conf}: expected a table of quantities, "
                                f"got {_short(values)}")
                continue
            problems += [f"quantities.{scope}.{conf}.{q}: expected a finite number or null, "
                         f"got {_short(v)}" for q, v in values.items() if not _number_or_null(v)]
    if len(problems) > 10:
        problems[10:] = [f"... and {len(problems) - 10} more"]
    return problems


def load_baseline(path: str | Path) -> dict:
    """A baseline written by ``--write-baseline`` (:class:`ToleranceError` if it is not one)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ToleranceError(str(p), ["baseline file not found"]) from None
    except RecursionError:
        raise ToleranceError(str(p), ["nested too deeply to be a baseline"]) from None
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ToleranceError(str(p), [f"cannot read it as JSON: {err}"]) from None
    problems = _baseline_problems(doc)
    if problems:
        raise ToleranceError(str(p), problems)
    return doc


def _check_compatible(baseline: dict, settings: dict, source: str) -> None:
    base = baseline.get("settings", {})
    bad = [f"the baseline was measured with {k} = {base.get(k)!r}, this gate runs "
           f"{settings[k]!r}" for k in ("controller", "jsbsim_dt_s") if base.get(k) != settings[k]]
    if bad:
        raise ToleranceError(source, bad)


def _drift(measured: dict, baseline: dict, tol: Tolerances) -> list[Drift]:
    out = []
    for scope, confs in measured.items():
        for conf, values in confs.items():
            base = baseline["quantities"].get(scope, {}).get(conf)
            base = base if isinstance(base, dict) else {}
            for q, b in base.items():
                rule = tol.drift_rule(q)
                out.append(Drift(scope, conf, q, b, values.get(q), 0.0 if b is None else
                                 rule.allowed(b), present=q in values))
            # measured here but not in the baseline: not drift-checked, so not passed
            out += [Drift(scope, conf, q, None, v, 0.0, in_baseline=False)
                    for q, v in values.items() if q not in base]
    return out


def _scenario(s: str | Scenario) -> Scenario:
    return s if isinstance(s, Scenario) else load_scenario(find_scenario(s))


def _check_scopes(tol: Tolerances, names: Sequence[str]) -> None:
    """Refuse a tolerance for a scenario no gate profile, run or shipped scenario is named:
    a misspelt section (``[tolerances.case1_nominl.full]``) would never be checked."""
    known = {LINEARISATION, *names, *(p.stem for p in shipped_scenarios())}
    for s in (*tol.settings.scenarios, *(tol.quick.scenarios if tol.quick else ())):
        if s in known:  # a shipped or run name: nothing to read
            continue
        with contextlib.suppress(AsvError):  # (its own problem is reported when it is run)
            known.add(_scenario(s).name)
    stray = sorted({scope for scope, _, _ in tol.limits} - known)
    if stray:
        raise ToleranceError(tol.source, [
            f"tolerances.{s}: no scenario of that name in the gate's profiles or the shipped "
            "ones (a misspelt name?)" for s in stray])


def run_gate(tolerances: Tolerances | str | Path | None = None, *, quick: bool = False,
             scenarios: Sequence[str | Scenario] | None = None, controller: str | None = None,
             configurations: Sequence[str] | None = None, jsbsim_dt: float | None = None,
             linearisation: bool | None = None, baseline: str | Path | dict | None = None,
             progress: Callable[[str], None] | None = None) -> GateResult:
    """Run the gate of ``tolerances`` (default: the shipped file); arguments override its
    ``[gate]`` settings (``quick``: its ``[gate.quick]`` profile). ``baseline``: a file written
    by ``--write-baseline`` (or its dict) to check the drift against."""
    t0 = time.perf_counter()
    source = "baseline"
    if isinstance(baseline, str | Path):
        source, baseline = str(baseline), load_baseline(baseline)
    elif baseline is not None and _baseline_problems(baseline):
        raise ToleranceError(source, _baseline_problems(baseline))
    tol = tolerances if isinstance(tolerances, Tolerances) else load_tolerances(tolerances)
    prof = tol.profile(quick)
    scs = [_scenario(s) for s in (scenarios or prof.scenarios)]
    names = [sc.name for sc in scs]
    if len(set(names)) != len(names):
        raise UsageError(f"scenarios named twice: {', '.join(names)}")
    if LINEARISATION in names:
        raise UsageError(f"a scenario named {LINEARISATION!r}: the gate keeps that name for the "
                         "linearisation's quantities; rename the scenario")
    _check_scopes(tol, names)
    ctrl = controller_names(scs[0], controller or prof.controller)[0]
    for sc in scs[1:]:
        controller_names(sc, ctrl)
    confs = [configuration(n) for n in dict.fromkeys(configurations or prof.configurations)]
    dt = jsbsim_dt if jsbsim_dt is not None else prof.jsbsim_dt_s
    lin = prof.linearisation if linearisation is None else linearisation
    settings = {"controller": ctrl, "scenarios": names, "configurations": [c.name for c in confs],
                "linearisation": lin, "jsbsim_dt_s": dt}
    if baseline is not None:
        _check_compatible(baseline, settings, source)
    measured: dict = {}
    comparisons: dict = {}
    cache: dict = {}
    for sc in scs:
        d = validate_scenario(sc, ctrl, confs, jsbsim_dt=dt, progress=progress,
                              cache=cache).to_dict()
        comparisons[sc.name] = d
        measured[sc.name] = {c: closed_loop_quantities(x) for c, x in d["configurations"].items()}
    linearised = [c.name for c in confs if c.name in ("paper_assumptions", "full")]
    if lin and linearised:
        if progress:
            progress("linearisation at the cruise point")
        cond = flight_condition(scs[0])
        lp = linearisation_point(cond.speed_mps, cond.altitude_m, aircraft=scs[0].plant.aircraft)
        comparisons[LINEARISATION] = lp
        measured[LINEARISATION] = {c: linear_quantities(lp[c]) for c in linearised}
    checks, not_run = [], 0
    for (scope, conf, q), t in tol.limits.items():
        values = measured.get(scope, {}).get(conf)
        if values is None:
            not_run += 1
            continue
        checks.append(Check(scope, conf, q, values.get(q), t, present=q in values))
    if not checks:
        raise ToleranceError(tol.source, [f"no tolerance applies to what the gate ran "
                                          f"(scenarios {', '.join(measured)}; configurations "
                                          f"{', '.join(settings['configurations'])})"])
    with_tol = {(s, c) for s, c, _ in tol.limits}
    unchecked = [f"{s}/{c}" for s, confs_ in measured.items() for c in confs_
                 if (s, c) not in with_tol]
    result = GateResult(settings, tol.source, measured, comparisons, checks,
                        unchecked=unchecked, not_run=not_run)
    if baseline is not None:
        result.drift = _drift(measured, baseline, tol)
    result.elapsed_s = time.perf_counter() - t0
    return result
