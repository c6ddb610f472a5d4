"""Flying the runs of a study (executed in workers): work units, rows, the process pool.

The reduced plant flies a chunk of runs in one vectorised flight per controller; the JSBSim
plant one run per task through any :class:`concurrent.futures.Executor`. Every flight is built
by :func:`asv_jsbsim.scenario.build.fly` from the scenario. Names here are pickled into
process-pool and Dask workers.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...files import jsonable
from ...scenario.build import PlantOptions, fly
from ...scenario.schema import Scenario
from ...sim.loop import RunResult
from .sampling import RunSpec

__all__ = ["Row", "WorkUnit", "execute_unit", "init_worker", "make_row", "process_pool",
           "quiet_jsbsim", "shutdown_pool", "simulate_runs"]

Row = dict[str, Any]



@dataclass(frozen=True)
class WorkUnit:
    """Runs flown together: a reduced-plant chunk, or one JSBSim run."""

    scenario: Scenario
    plant: str
    controller: str
    specs: tuple[RunSpec, ...]


@dataclass(frozen=True)
class _ScaledCommand:
    """The scenario's command profile times a per-run ``command_scale`` (shape (n, n_runs))."""

    profile: Any
    scale: np.ndarray

    def sample(self, t: np.ndarray) -> np.ndarray:
        return np.asarray(self.profile.sample(t), float).reshape(len(t), 1) * self.scale


def simulate_runs(sc: Scenario, plant: str, controller: str, specs: Sequence[RunSpec], *,
                  record: bool = False) -> RunResult:
    """Fly ``specs`` with ``controller``: one vectorised flight (reduced) or one run (JSBSim).

    A single reduced run is flown as a batch of two copies (unless ``record``), so every
    reduced run goes through the same vectorised code path whatever the chunking.
    """
    specs = list(specs)
    if plant == "jsbsim" and len(specs) != 1:
        raise ValueError("the JSBSim plant flies one run per call")
    if plant == "reduced" and len(specs) == 1 and not record:
        specs = specs * 2
    names = sorted({k for s in specs for k in s.params} - {"command_scale"})
    if plant == "jsbsim":
        pert: dict[str, Any] = {k: specs[0].params[k] for k in names}
    else:
        pert = {k: np.array([s.params[k] for s in specs]) for k in names}
    command: Any = None
    if any("command_scale" in s.params for s in specs):
        command = _ScaledCommand(sc.command, np.array(
            [s.params.get("command_scale", 1.0) for s in specs]))
    options = PlantOptions(kind=plant, n_runs=len(specs), perturbations=pert,
                           sensor_seeds=[s.seed for s in specs])
    return fly(sc, controller, options, command=command, record=record)


def make_row(spec: RunSpec, controller: str, metrics: dict | None, status: str) -> Row:
    """One results.jsonl line (non-finite metrics become null; the status says why)."""
    m = None if metrics is None else jsonable(metrics)
    return {"run": spec.run, "controller": controller, "seed": spec.seed,
            "params": dict(spec.params), "status": status, "metrics": m}


def _rows(unit: WorkUnit, specs: Sequence[RunSpec]) -> list[Row]:
    """Rows of ``specs``; a failing batch is bisected so only the failing runs get error rows."""
    try:
        res = simulate_runs(unit.scenario, unit.plant, unit.controller, specs)
    except Exception as err:
        if len(specs) == 1:
            return [make_row(specs[0], unit.controller, None,
                             f"error: {type(err).__name__}: {err}")]
        mid = len(specs) // 2
        return _rows(unit, specs[:mid]) + _rows(unit, specs[mid:])
    return [make_row(s, unit.controller, res.metrics.run(j).to_dict(), str(res.status[j]))
            for j, s in enumerate(specs)]


def quiet_jsbsim() -> None:
    """Silence JSBSim's banner and console messages in this process."""
    from ...plants.jsbsim.fdm import quiet

    quiet()


def init_worker(parent_pid: int | None = None) -> None:
    """Process-pool initializer: Ctrl-C and SIGTERM (sent to the whole process group by a
    terminal or ``timeout``) are handled by the parent only, which cancels the queued runs and
    lets the running ones finish; JSBSim is silent; the worker ends itself within a second of
    its parent's death (a killed study leaves no workers behind)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    quiet_jsbsim()
    if parent_pid is not None:
        threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()


def _watch_parent(pid: int, period_s: float = 0.5) -> None:
    while True:
        time.sleep(period_s)
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            os._exit(1)
        except PermissionError:  # the pid was reused by another user's process
            os._exit(1)


def execute_unit(unit: WorkUnit) -> list[Row]:
    """Fly one work unit and return its rows; exceptions of a run become its error row."""
    if unit.plant == "jsbsim":
        quiet_jsbsim()
    return _rows(unit, unit.specs)


def shutdown_pool(pool: cf.Executor, stopping: bool = False) -> None:
    """Cancel the queued work and wait for the running work (one run or chunk per worker; the
    workers ignore the signals), with SIGINT and SIGTERM held meanwhile in the main thread: an
    exception raised inside the executor's shutdown leaves its threads waiting at exit on
    workers that never get their stop. A signal held is delivered afterwards, unless
    ``stopping`` (the study is already unwinding from one)."""
    if threading.current_thread() is not threading.main_thread():
        pool.shutdown(wait=True, cancel_futures=True)
        return
    held: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        pool.shutdown(wait=True, cancel_futures=True)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if held and not stopping:
        signal.raise_signal(held[0])


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A local pool (forkserver: no fork of a threaded parent) with the quiet initializer.

    The forkserver is started with SIGTERM ignored (it inherits that, and so do the workers it
    forks): ``timeout`` or a job limit signals the whole process group, and a forkserver that
    died of it would break the pool under the parent while it waits for the running runs (the
    workers' status pipes go through it). It ends with the parent, as the workers do."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["asv_jsbsim.studies.montecarlo.execute"])
    if threading.current_thread() is threading.main_thread():
        from multiprocessing import forkserver

        previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
        try:
            forkserver.ensure_running()
        finally:
            signal.signal(signal.SIGTERM, previous)
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=init_worker,
                                  initargs=(os.getpid(),))

