"""Monte Carlo studies (the paper's Case 3, Table 3): dispersed runs, resumable results.

See :mod:`.sampling` (seeds), :mod:`.execute` (flying runs), :mod:`.results` (the results
file) and :mod:`.summary` (statistics and report); ``docs/montecarlo.md``. Python API::

    from asv_jsbsim import load_scenario
    from asv_jsbsim.studies.montecarlo import run_study, write_report
    sc = load_scenario("scenarios/case3_montecarlo.toml")
    study = run_study(sc, "out/mc", runs=200)
    write_report("out/mc", study.summary, study.rows, scenario=sc, controllers=list(sc.controllers))
"""

from __future__ import annotations

import concurrent.futures as cf
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ...errors import StudyError, Terminated
from ...scenario.build import PLANTS
from ...scenario.schema import MAX_RUNS, Scenario
from .execute import Row, WorkUnit, execute_unit, process_pool, shutdown_pool
from .results import (
    RESULTS_FILE,
    ResultsLog,
    check_header,
    make_header,
    read_results,
    rewrite_header,
)
from .sampling import RunSpec, check_dispersions, plan_runs
from .summary import summarize

__all__ = ["DEFAULT_CHUNK", "StudyInterrupted", "StudyResult", "run_study"]

#: Runs per vectorised reduced-plant call (memory grows linearly with it).
DEFAULT_CHUNK = 1000
Progress = Callable[[str, int, int], None]


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM: ``terminated``) during a study: ``finished`` of ``total``
    (run, controller) rows are on disk."""

    def __init__(self, finished: int, total: int, path: Path, terminated: bool = False) -> None:
        self.finished, self.total, self.path = finished, total, path
        self.terminated = terminated
        super().__init__(f"{finished} of {total} rows finished and kept in {path}")


@dataclass
class StudyResult:
    """A finished study: every row (earlier and new), the summary, and what this call ran."""

    rows: list[Row]
    summary: dict
    executed: int
    wall_s: float
    path: Path
    header: dict = field(default_factory=dict)


def _units(sc: Scenario, plant: str, todo: dict[str, list[int]], specs: dict[int, RunSpec],
           chunk: int) -> list[WorkUnit]:
    units = []
    if plant == "reduced":
        for name, idx in todo.items():
            for k in range(0, len(idx), chunk):
                units.append(WorkUnit(sc, plant, name, tuple(specs[i] for i in idx[k:k + chunk])))
    else:  # run-major, so an interrupted study holds complete runs
        sets = {name: set(idx) for name, idx in todo.items()}
        for i in sorted(set().union(*sets.values())):
            units += [WorkUnit(sc, plant, name, (specs[i],)) for name in todo if i in sets[name]]
    return units


def run_study(
    sc: Scenario,
    out: str | Path,
    *,
    plant: str | None = None,
    runs: int | None = None,
    seed: int | None = None,
    controllers: Sequence[str] | None = None,
    workers: int = 1,
    executor: cf.Executor | None = None,
    resume: bool = False,
    chunk: int = DEFAULT_CHUNK,
    progress: Progress | None = None,
    on_row: Callable[[Row], None] | None = None,
) -> StudyResult:
    """Run (or, with ``resume``, finish) a Monte Carlo study of ``sc`` into ``out``.

    ``executor`` (any :class:`concurrent.futures.Executor`) runs the work units; without one,
    ``workers > 1`` starts a local process pool and ``workers == 1`` runs them in this process.
    Raises :class:`StudyInterrupted` on Ctrl-C (finished rows stay on disk) and
    :class:`StudyError` for a study that cannot start or resume.
    """
    plant = plant or sc.plant.kind
    runs = sc.monte_carlo.runs if runs is None else runs
    seed = sc.monte_carlo.seed if seed is None else seed
    names = list(controllers or sc.controllers)
    if plant not in PLANTS:
        raise StudyError(f"unknown plant {plant!r} (use 'reduced' or 'jsbsim')")
    if not 1 <= runs <= MAX_RUNS:
        raise StudyError(f"runs must be between 1 and {MAX_RUNS} (got {runs})")
    if seed < 0 or chunk < 1 or workers < 1:
        raise StudyError("seed must be >= 0, chunk and workers >= 1")
    unknown = [n for n in names if n not in sc.controllers]
    if unknown:
        raise StudyError(f"scenario {sc.name!r} has no controller {unknown}; "
                         f"it has {list(sc.controllers)}")
    check_dispersions(sc.monte_carlo.dispersions)

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RESULTS_FILE
    header = make_header(sc, plant, seed, runs, names)
    old: list[Row] = []
    log: ResultsLog
    if resume and path.exists():
        old_header, old, good = read_results(path)
        if old_header is None:
            log = ResultsLog(path, header=header)
        else:
            check_header(old_header, header, path)
            study = {"runs": runs, "controllers": list(names)}  # as a fresh study's header
            if any(old_header.get(k) != v for k, v in study.items()):
                good = rewrite_header(path, {**old_header, **study}, good)
            header = {**old_header, **study}
            log = ResultsLog(path, keep_bytes=good)
    else:
        log = ResultsLog(path, header=header)

    done = {(r["run"], r["controller"]) for r in old}
    todo = {n: [i for i in range(runs) if (i, n) not in done] for n in names}
    todo = {n: idx for n, idx in todo.items() if idx}
    specs = {s.run: s for s in plan_runs(sc, seed, sorted({i for v in todo.values() for i in v}))}
    units = _units(sc, plant, todo, specs, chunk)
    total = sum(len(u.specs) for u in units)
    new: list[Row] = []
    t0 = time.perf_counter()

    label = f"montecarlo {sc.name} on {plant}"

    def report(rows: list[Row]) -> None:
        log.append(rows, on_row)
        new.extend(rows)
        if progress is not None:
            progress(label, len(new), total)

    if progress is not None:
        progress(label, 0, total)

    own = None
    if executor is None and workers > 1 and len(units) > 1:
        executor = own = process_pool(min(workers, len(units)))
    stopping = False
    try:
        if executor is None:
            for u in units:
                report(execute_unit(u))
        else:
            _run_executor(executor, units, report)
    except KeyboardInterrupt as stop:
        stopping = True
        raise StudyInterrupted(len(new), total, path, isinstance(stop, Terminated)) from None
    finally:
        log.close()
        if own is not None:  # after Ctrl-C: the queued runs are cancelled, the running ones
            shutdown_pool(own, stopping)  # are waited for
    rows = old + new
    summary = summarize(rows, runs=runs, seed=seed, plant=plant, controllers=names)
    return StudyResult(rows, summary, len(new), time.perf_counter() - t0, path, header)


def _run_executor(executor: cf.Executor, units: list[WorkUnit],
                  report: Callable[[list[Row]], None]) -> None:
    futures = {executor.submit(execute_unit, u): u for u in units}
    written: set[cf.Future] = set()
    lost: list[str] = []
    try:
        for fut in cf.as_completed(futures):
            written.add(fut)
            err = fut.exception()
            if err is not None:  # the executor failed (not the run: runs catch their errors)
                lost.append(f"{type(err).__name__}: {err}")
                continue
            report(fut.result())
    except KeyboardInterrupt:
        for f in futures:
            f.cancel()
        for f in futures:  # keep what finished meanwhile
            if f not in written and f.done() and not f.cancelled() and f.exception() is None:
                written.add(f)
                report(f.result())
        raise
    if lost:
        raise StudyError(f"{len(lost)} work unit(s) were lost to executor failures (first: "
                         f"{lost[0]}); finished rows are kept, run again with --resume")

