"""Check a modified aircraft, controller or reduced model from your own test suite.

::

    from asv_jsbsim.testing import assert_agreement

    def test_reduced_model_still_predicts_pitch():
        assert_agreement("case1_nominal", "full")            # the shipped tolerances

:func:`assert_agreement` runs the regression gate (``asv-jsbsim validate --check``) for the
given scenario(s) and configuration(s) and raises :class:`AgreementError` listing every
quantity outside its tolerance. ``tolerances`` is a file, or inline ``{quantity: max}`` /
``{quantity: (min, max)}``. The pytest plugin (entry point ``pytest11``, active wherever
asv-jsbsim is installed) adds the fixtures

* ``asv_agreement``: :func:`assert_agreement`, with ``--asv-tolerances FILE`` as default;
* ``asv_aircraft``: a temporary copy of the aircraft that this test flies (``ASV_JSBSIM_ROOT``
  points at it), :class:`AircraftCopy` with ``set(property, value)``;
* ``asv_golden``: compare a scenario's results on both plants with the golden record
  ``golden/<scenario>.json`` beside the test file (``--asv-update-golden`` rewrites it).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .studies.compare import Threshold

__all__ = ["GOLDEN_FIELDS", "GOLDEN_THRESHOLD", "AgreementError", "AircraftCopy",
           "assert_agreement", "assert_golden", "check_agreement", "copy_aircraft",
           "golden_record"]


class AgreementError(AssertionError):
    """The reduced model and JSBSim no longer agree within the tolerances (``.result``)."""

    def __init__(self, result) -> None:
        self.result = result
        super().__init__(result.report())


@contextlib.contextmanager
def _aircraft_root(root: str | Path | None) -> Iterator[None]:
    from .resources import ROOT_ENV

    if root is None:
        yield
        return
    old = os.environ.get(ROOT_ENV)
    os.environ[ROOT_ENV] = str(Path(root).resolve())
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(ROOT_ENV, None)
        else:
            os.environ[ROOT_ENV] = old


def _inline(tolerances: Mapping[str, Any], scenarios: Sequence[str], configurations: Sequence[str]):
    from .studies.validation.quantities import LINEAR, LINEARISATION
    from .studies.validation.tolerances import parse_tolerances

    doc: dict = {}
    for q, v in tolerances.items():
        if isinstance(v, tuple | list) and len(v) != 2:
            from .errors import UsageError

            raise UsageError(f"tolerance of {q}: give max or (min, max), got {v!r}")
        lo, hi = (None, v) if not isinstance(v, tuple | list) else tuple(v)
        entry = {"max": hi, "reason": "given in the test"} | ({} if lo is None else {"min": lo})
        for scope in ([LINEARISATION] if q in LINEAR else scenarios):
            for conf in configurations:
                doc.setdefault(scope, {}).setdefault(conf, {})[q] = entry
    return parse_tolerances({"tolerances": doc}, "inline tolerances")


def check_agreement(scenario: Any = "case1_nominal",
                    configuration: str | Sequence[str] = "paper_assumptions",
                    tolerances: str | Path | Mapping[str, Any] | None = None, *,
                    controller: str | None = None, linearisation: bool = True,
                    jsbsim_dt: float | None = None, aircraft_root: str | Path | None = None):
    """Run the gate for ``scenario`` (a name, file, Scenario or a list of them) in
    ``configuration`` (one or several); the :class:`~.studies.validation.gate.GateResult`."""
    from .scenario.load import find_scenario, load_scenario
    from .scenario.schema import Scenario
    from .studies.validation.gate import run_gate
    from .studies.validation.tolerances import Tolerances, load_tolerances

    items = [scenario] if isinstance(scenario, str | Path | Scenario) else list(scenario)
    confs = [configuration] if isinstance(configuration, str) else list(configuration)
    with _aircraft_root(aircraft_root):
        scs = [s if isinstance(s, Scenario) else load_scenario(find_scenario(s)) for s in items]
        if isinstance(tolerances, Mapping):
            tol: Tolerances = _inline(tolerances, [s.name for s in scs], confs)
        else:
            tol = load_tolerances(tolerances)
        return run_gate(tol, scenarios=scs, configurations=confs, controller=controller,
                        jsbsim_dt=jsbsim_dt, linearisation=linearisation)


def assert_agreement(scenario: Any = "case1_nominal",
                     configuration: str | Sequence[str] = "paper_assumptions",
                     tolerances: str | Path | Mapping[str, Any] | None = None, **kwargs: Any):
    """:func:`check_agreement`; raises :class:`AgreementError` unless every quantity is inside."""
    result = check_agreement(scenario, configuration, tolerances, **kwargs)
    if not result.ok:
        raise AgreementError(result)
    return result


@dataclass(frozen=True)
class AircraftCopy:
    """A JSBSim root holding a copy of an aircraft (``root/aircraft/<name>/``)."""

    root: Path
    name: str = "asv"

    @property
    def folder(self) -> Path:
        return self.root / "aircraft" / self.name

    def _files(self) -> list[Path]:
        return [self.folder / f"{self.name}.xml", *sorted(self.folder.glob("Systems/*.xml"))]

    def _find(self, prop: str) -> tuple[Path, re.Match]:
        pat = re.compile(r'(<property\s+value=")([^"]*)("\s*>\s*' + re.escape(prop)
                         + r"\s*</property>)")
        for f in self._files():
            m = pat.search(f.read_text(encoding="utf-8"))
            if m:
                return f, m
        from .errors import VehicleDataError

        raise VehicleDataError(f"{self.folder}: no <property value=...> {prop} </property> "
                               f"in {self.name}.xml or its Systems files")

    def get(self, prop: str) -> float:
        """The value of a declared ``<property value="...">`` of the aircraft."""
        return float(self._find(prop)[1].group(2))

    def set(self, prop: str, value: float) -> None:
        """Change a declared property of the copy (e.g. ``asv/aero/cmq-per-rad``)."""
        f, m = self._find(prop)
        text = f.read_text(encoding="utf-8")
        f.write_text(text[:m.start(2)] + repr(float(value)) + text[m.end(2):], encoding="utf-8")


def copy_aircraft(dest: str | Path, name: str = "asv") -> AircraftCopy:
    """Copy the aircraft ``name`` of the current JSBSim root into ``dest/aircraft/``."""
    from .plants.vehicle import aircraft_dir

    root = Path(dest)
    shutil.copytree(aircraft_dir(name), root / "aircraft" / name)
    return AircraftCopy(root.resolve(), name)


# -- golden results -----------------------------------------------------------------------------
#: Times (s) at which the golden records keep theta, alpha and u_cmd (and the last sample).
GOLDEN_TIMES_S = (0.1, 0.5, 1.0, 2.0)
GOLDEN_CHANNELS = ("theta", "alpha", "u_cmd")


#: Golden comparison: numbers within max(1e-9, 1e-6 relative), sample counters exactly.
GOLDEN_THRESHOLD = Threshold(rel=1e-6, abs=1e-9)
GOLDEN_FIELDS = (("*_samples", Threshold(0.0, 0.0)),)


def _monte_carlo(sc, runs: int, controllers: Sequence[str] | None) -> dict:
    """The Monte Carlo summary of the first ``runs`` runs of ``sc`` on the reduced model."""
    from .studies.montecarlo import plan_runs, simulate_runs, summarize
    from .studies.montecarlo.execute import make_row

    specs = plan_runs(sc, sc.monte_carlo.seed, range(runs))
    rows, names = [], list(controllers or sc.controllers)
    for name in names:
        r = simulate_runs(sc, "reduced", name, specs)
        rows += [make_row(s, name, r.metrics.run(i).to_dict(), str(r.status[i]))
                 for i, s in enumerate(specs)]
    return summarize(rows, runs=runs, seed=sc.monte_carlo.seed, plant="reduced",
                     controllers=names)


def golden_record(scenario: Any, plants: Sequence[str] = ("reduced", "jsbsim"), *,
                  monte_carlo_runs: int = 20,
                  monte_carlo_controllers: Sequence[str] | None = None) -> dict:
    """Metrics, status and a few time-series checkpoints of every controller of ``scenario``
    on each plant, and for a scenario with dispersions the Monte Carlo summary of its first
    ``monte_carlo_runs`` runs on the reduced model (``monte_carlo_controllers``, default all):
    a small JSON to compare later runs with."""
    from .files import jsonable
    from .scenario.build import run_scenario
    from .scenario.load import find_scenario, load_scenario
    from .scenario.schema import Scenario

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(find_scenario(scenario))
    out: dict = {"scenario": sc.name, "duration_s": sc.duration_s, "plants": {}}
    for plant in plants:
        res = run_scenario(sc, plant=plant)
        per = {}
        for name, r in res.results.items():
            ks = sorted({min(round(t / r.h), r.n_done - 1) for t in GOLDEN_TIMES_S
                         if t < sc.duration_s} | {r.n_done - 1})
            cp = {"t_s": [float(r.t[k]) for k in ks]}
            cp |= {ch: [float(r.channel(ch)[k]) for k in ks] for ch in GOLDEN_CHANNELS}
            per[name] = {"status": str(r.status[0]), "metrics": r.metrics.to_dict(),
                         "checkpoints": cp}
        out["plants"][plant] = per
    if sc.monte_carlo.dispersions and monte_carlo_runs:
        out["monte_carlo_reduced"] = _monte_carlo(sc, monte_carlo_runs,
                                                  monte_carlo_controllers)
    return jsonable(out)


def assert_golden(scenario: Any, path: str | Path, *, update: bool = False,
                  **record: Any) -> None:
    """Compare :func:`golden_record` (``record``: its keyword arguments) with the file
    ``path`` (``update``: rewrite it instead).

    Numbers may differ by max(1e-9, 1e-6 relative), sample counters not at all; fields the
    record gained since are not a change."""
    from .files import write_json
    from .studies.compare import compare, load_result

    rec, p = golden_record(scenario, **record), Path(path)
    if update:
        write_json(p, rec)
        return
    if not p.exists():
        raise AssertionError(f"no golden record {p}; write it with --asv-update-golden")
    cmp = compare(load_result(p), rec, default=GOLDEN_THRESHOLD, fields=GOLDEN_FIELDS,
                  added_ok=True,
                  names=(str(p), "this run"))
    if not cmp.ok:
        raise AssertionError(cmp.report(max_rows=0) + "\n\nIf the change is intended, "
                             "regenerate with pytest --asv-update-golden")


# -- the pytest plugin (entry point pytest11: asv_jsbsim = asv_jsbsim.testing) -----------------
try:
    import pytest
except ImportError:  # pragma: no cover - the functions above work without pytest
    pytest = None


def pytest_addoption(parser) -> None:
    g = parser.getgroup("asv-jsbsim")
    g.addoption("--asv-tolerances", default=None, metavar="FILE",
                help="tolerances file of the asv_agreement fixture (default: the shipped one)")
    g.addoption("--asv-update-golden", action="store_true",
                help="rewrite the golden records of the asv_golden fixture")


if pytest is not None:

    @pytest.fixture
    def asv_agreement(request):
        """:func:`assert_agreement` with ``--asv-tolerances`` as the default tolerances."""
        default = request.config.getoption("asv_tolerances")

        def check(scenario="case1_nominal", configuration="paper_assumptions", tolerances=None,
                  **kwargs):
            return assert_agreement(scenario, configuration,
                                    default if tolerances is None else tolerances, **kwargs)

        return check

    @pytest.fixture
    def asv_aircraft(tmp_path, monkeypatch) -> AircraftCopy:
        """A copy of the aircraft in a temporary JSBSim root that this test flies."""
        from .resources import ROOT_ENV

        copy = copy_aircraft(tmp_path / "jsbsim-root")
        monkeypatch.setenv(ROOT_ENV, str(copy.root))
        return copy

    @pytest.fixture
    def asv_golden(request):
        """``check(scenario, **golden_record kwargs)`` against ``golden/<scenario>.json`` beside
        the test file."""
        update = request.config.getoption("asv_update_golden")
        folder = Path(str(request.path)).parent / "golden"

        def check(scenario, *, path=None, **record):
            name = getattr(scenario, "name", None) or Path(str(scenario)).stem
            assert_golden(scenario, path or folder / f"{name}.json", update=update, **record)

        return check
