"""Monte Carlo studies (the paper's Case 3, Table 3): dispersed runs, resumable results, summary.

Each run i draws its dispersions from its own generator, seeded by
``SeedSequence(root_seed).spawn(N)[i]``, so a run's sample and result do not depend on N, the
chunking, the number of workers or the executor. The reduced plant flies a chunk of runs in one
vectorised :func:`~asv_jsbsim.simulation.simulate` call per controller; the JSBSim plant flies
one run per task through any :class:`concurrent.futures.Executor` (a local process pool, or
``distributed.Client(addr).get_executor(pure=False)``). Every finished (run, controller) pair is
appended to ``results.jsonl`` (header line first) and fsync'd, so an interrupted study resumes
where it stopped. See ``docs/montecarlo.md``. Python API::

    from asv_jsbsim.montecarlo import run_study, write_report
    study = run_study(load_scenario("scenarios/case3_montecarlo.toml"), "out/mc", runs=200)
    write_report("out/mc", study.summary, study.rows)
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import math
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np

from . import __version__
from .files import atomic_path, write_json, write_text
from .paper import TABLE3
from .plant import PERTURBATIONS, Sample
from .scenario import MAX_RUNS, Dispersion, Scenario, SensorConfig
from .sensor import SensedPlant
from .simulation import RunResult

RESULTS_FILE = "results.jsonl"
FORMAT = "asv-jsbsim-montecarlo/1"
#: Runs per vectorised reduced-plant call (memory grows linearly with it).
DEFAULT_CHUNK = 1000
#: Each run draws one uniform per name, in this order, whether dispersed or not; adding or
#: removing a dispersion leaves the other parameters' samples unchanged.
DISPERSION_ORDER: tuple[str, ...] = (*PERTURBATIONS, "command_scale")
#: Table 3's indexes (summary.json keys per controller).
#: Table 3's indexes, plus CT at 1e-3° (ours): on JSBSim the 1e-6° CT is never reached.
STAT_KEYS = ("ct_s", "ct_1e-3_s", "av_deg", "acc_deg2_s")
LABELS = {"ct_s": "CT t_c [s]", "ct_1e-3_s": "CT at 1e-3 deg [s]", "av_deg": "AV μe [deg]",
          "acc_deg2_s": "ACC Q [deg²·s]"}
_U_OFFSET = 2.0**-54  # rng.random() is k·2⁻⁵³ in [0, 1); + 2⁻⁵⁴ puts u strictly inside (0, 1)

Row = dict[str, Any]
Progress = Callable[[str, int, int], None]


class StudyError(Exception):
    """A study that cannot start or resume (bad dispersion, results of another study, ...)."""


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: ``finished`` of ``total`` (run, controller) rows are on disk."""

    def __init__(self, finished: int, total: int, path: Path) -> None:
        self.finished, self.total, self.path = finished, total, path
        super().__init__(f"{finished} of {total} rows finished and kept in {path}")


# -- seeds and dispersions --------------------------------------------------------------------
def run_seed(root_seed: int, run: int) -> int:
    """Run ``run``'s seed: ``SeedSequence(root_seed).spawn(N)[run]`` as a 53-bit (JSON-safe) int."""
    ss = np.random.SeedSequence(root_seed, spawn_key=(run,))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(11))


def check_dispersions(dispersions: dict[str, Dispersion]) -> None:
    """Raise :class:`StudyError` for a dispersion that cannot be sampled as written."""
    problems = []
    for name, d in dispersions.items():
        if name not in DISPERSION_ORDER:
            problems.append(f"{name}: not a perturbation or command_scale")
        elif d.dist == "normal" and d.sigma == 0:
            if (d.low is not None and d.mean < d.low) or (d.high is not None and d.mean > d.high):
                problems.append(f"{name}: sigma = 0 but the mean lies outside [low, high]")
        elif d.dist == "normal" and _mass(d) < 1e-9:
            problems.append(f"{name}: [low, high] holds almost none of N({d.mean}, {d.sigma})")
    if problems:
        raise StudyError("monte_carlo.dispersions: " + "; ".join(problems))


def _cdf_bounds(d: Dispersion) -> tuple[float, float]:
    nd = NormalDist(d.mean, d.sigma)
    return (0.0 if d.low is None else nd.cdf(d.low), 1.0 if d.high is None else nd.cdf(d.high))


def _mass(d: Dispersion) -> float:
    lo, hi = _cdf_bounds(d)
    return hi - lo


def draw(d: Dispersion, u: float) -> float:
    """The value of dispersion ``d`` at uniform ``u`` ∈ (0, 1), by inverse CDF.

    Normal with bounds: truncated normal, x = F⁻¹(F(low) + u·(F(high) − F(low))), exact in
    distribution and one draw per parameter (no rejection loop). Uniform: low + u·(high − low).
    """
    if d.dist == "uniform":
        return float(d.low + (d.high - d.low) * u)  # type: ignore[operator]
    if d.sigma == 0:
        return float(d.mean)
    lo, hi = _cdf_bounds(d)
    x = NormalDist(d.mean, d.sigma).inv_cdf(min(max(lo + (hi - lo) * u, 1e-300), 1 - 2**-53))
    if d.low is not None:
        x = max(x, d.low)
    if d.high is not None:
        x = min(x, d.high)
    return float(x)


def sample_run(dispersions: dict[str, Dispersion], seed: int) -> dict[str, float]:
    """Run parameters from ``default_rng(seed)``: ``{name: value}`` sorted by name."""
    u = np.random.default_rng(seed).random(len(DISPERSION_ORDER)) + _U_OFFSET
    return {name: draw(dispersions[name], float(u[DISPERSION_ORDER.index(name)]))
            for name in sorted(dispersions)}


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: index, seed and sampled parameters (picklable, small)."""

    run: int
    seed: int
    params: dict[str, float]


def plan_runs(sc: Scenario, root_seed: int, runs: Iterable[int]) -> list[RunSpec]:
    """The :class:`RunSpec` of each run index (independent of how many runs there are)."""
    disp = sc.monte_carlo.dispersions
    out = []
    for i in runs:
        s = run_seed(root_seed, i)
        out.append(RunSpec(i, s, sample_run(disp, s)))
    return out


# -- simulating runs (executed in workers) ----------------------------------------------------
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


class RunSeededSensor(SensedPlant):
    """:class:`SensedPlant` whose noise for run j comes from run j's own stream.

    The base class draws one (n_runs,) vector per sample from a single generator, which ties
    run j's noise to the chunk it is flown in; here run j's noise sequence is
    ``default_rng([seed_j, sensor.seed]).normal(0, σ, n_samples)`` whatever the chunk.
    """

    def __init__(self, plant: Any, cfg: SensorConfig, seeds: Sequence[int],
                 n_samples: int) -> None:
        super().__init__(plant, noise_std_deg=cfg.noise_std_deg, bias_deg=cfg.bias_deg,
                         quantum_deg=cfg.quantum_deg, delay_samples=cfg.delay_samples,
                         seed=cfg.seed)
        self._table = np.column_stack([
            np.random.default_rng([s, cfg.seed]).normal(0.0, cfg.noise_std_deg, n_samples)
            for s in seeds]) if cfg.noise_std_deg > 0 else None
        self._k = 0

    def reset(self) -> Sample:
        self._k = 0
        return super().reset()

    def _measure(self, s: Sample) -> Sample:  # SensedPlant._measure with the per-run noise
        y = np.asarray(s.theta, float) + self.bias
        if self._table is not None:
            y = y + self._table[min(self._k, len(self._table) - 1)].reshape(np.shape(y))
            self._k += 1
        if self.quantum > 0:
            y = np.round(y / self.quantum) * self.quantum
        self._buffer.append(y)
        s.extras["theta_measured"] = self._buffer[0]
        return s


def _has_sensor(cfg: SensorConfig) -> bool:
    return bool(cfg.noise_std_deg or cfg.bias_deg or cfg.quantum_deg or cfg.delay_samples)


def simulate_runs(sc: Scenario, plant: str, controller: str, specs: Sequence[RunSpec], *,
                  record: bool = False) -> RunResult:
    """Fly ``specs`` with ``controller``: one vectorised call (reduced) or one run (JSBSim).

    A single reduced run is flown as a batch of two copies (unless ``record``), so every
    reduced run goes through the same vectorised code path whatever the chunking.
    """
    from .runner import build_controller, build_plant, scenario_envelope, scenario_events
    from .simulation import simulate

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
    sensed = _has_sensor(sc.sensor)
    base = sc.model_copy(update={"sensor": SensorConfig()}) if sensed else sc
    p = build_plant(base, plant, n_runs=len(specs), perturbations=pert)
    if sensed:
        p = RunSeededSensor(p, sc.sensor, [s.seed for s in specs],
                            round(sc.duration_s / sc.sample_period_s) + 1)
    ctrl = build_controller(controller, sc.controllers[controller], p, sc.sample_period_s)
    command: Any = sc.command
    if any("command_scale" in s.params for s in specs):
        command = _ScaledCommand(sc.command, np.array(
            [s.params.get("command_scale", 1.0) for s in specs]))
    return simulate(p, ctrl, command, sc.duration_s, events=scenario_events(sc),
                    envelope=scenario_envelope(sc), record=record)


def _finite(x: Any) -> Any:
    return None if isinstance(x, float) and not math.isfinite(x) else x


def make_row(spec: RunSpec, controller: str, metrics: dict | None, status: str) -> Row:
    """One results.jsonl line (non-finite metrics become null; the status says why)."""
    m = None if metrics is None else {k: _finite(v) for k, v in metrics.items()}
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
    return [make_row(s, unit.controller, res.metrics.run(j).to_dict(), res.status[j])
            for j, s in enumerate(specs)]


def quiet_jsbsim() -> None:
    """Silence JSBSim's banner and console messages in this process."""
    try:
        import jsbsim
    except ImportError:  # pragma: no cover - jsbsim is a dependency
        return
    jsbsim.FGJSBBase().debug_lvl = 0


def init_worker() -> None:
    """Process-pool initializer: Ctrl-C is handled by the parent only; JSBSim is silent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    quiet_jsbsim()


def execute_unit(unit: WorkUnit) -> list[Row]:
    """Fly one work unit and return its rows; exceptions of a run become its error row."""
    if unit.plant == "jsbsim":
        quiet_jsbsim()
    return _rows(unit, unit.specs)


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A local pool (forkserver: no fork of a threaded parent) with the quiet initializer."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["asv_jsbsim.montecarlo", "asv_jsbsim.runner"])
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=init_worker)


# -- results file -----------------------------------------------------------------------------
def scenario_digest(sc: Scenario) -> str:
    """SHA-256 of the scenario's content without ``monte_carlo.runs``/``seed`` (flags override)."""
    d = sc.model_dump(mode="json")
    d["monte_carlo"] = {k: v for k, v in d["monte_carlo"].items() if k not in ("runs", "seed")}
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def make_header(sc: Scenario, plant: str, seed: int, runs: int,
                controllers: Sequence[str]) -> dict:
    return {"format": FORMAT, "scenario": sc.name, "scenario_sha256": scenario_digest(sc),
            "seed": seed, "plant": plant, "runs": runs, "controllers": list(controllers),
            "version": __version__, "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def read_results(path: Path) -> tuple[dict | None, list[Row], int]:
    """(header, rows, bytes of complete lines) of a results file.

    A last line without its newline (the process was killed while writing it) is ignored;
    any other unreadable line is an error.
    """
    data = path.read_bytes()
    header, rows, good, pos = None, [], 0, 0
    lines = data.split(b"\n")
    for no, raw in enumerate(lines[:-1], start=1):  # lines[-1] is '' or a torn line
        pos += len(raw) + 1
        if not raw.strip():
            good = pos
            continue
        try:
            obj = json.loads(raw)
        except ValueError:
            raise StudyError(f"{path}:{no}: not a JSON line; the file is damaged") from None
        if no == 1 and isinstance(obj, dict) and "header" in obj:
            header = obj["header"]
        elif not (isinstance(obj, dict) and {"run", "controller", "status"} <= set(obj)):
            raise StudyError(f"{path}:{no}: not a Monte Carlo result row")
        else:
            rows.append(obj)
        good = pos
    if rows and header is None:
        raise StudyError(f"{path}: no header line; not written by asv-jsbsim montecarlo")
    return header, rows, good


def check_header(header: dict, expected: dict, path: Path) -> None:
    """Refuse to resume ``path`` for another scenario, seed or plant."""
    bad = [f"{k}: file has {header.get(k)!r}, this study {expected[k]!r}"
           for k in ("format", "scenario", "scenario_sha256", "seed", "plant")
           if header.get(k) != expected[k]]
    if bad:
        raise StudyError(f"cannot resume {path}: it belongs to another study ("
                         + "; ".join(bad) + "); use --overwrite or another --out")


class ResultsLog:
    """Append-only results.jsonl: one JSON line per row, flushed and fsync'd per batch."""

    def __init__(self, path: Path, *, header: dict | None = None, keep_bytes: int = 0) -> None:
        self.path = path
        if header is not None:
            self.fh = open(path, "wb")  # noqa: SIM115 - closed by close()
            self._write({"header": header})
            self.sync()
        else:
            os.truncate(path, keep_bytes)  # drop a torn last line
            self.fh = open(path, "ab")  # noqa: SIM115

    def _write(self, obj: dict) -> None:
        self.fh.write((json.dumps(obj, allow_nan=False) + "\n").encode())
        self.fh.flush()

    def append(self, rows: Iterable[Row], on_row: Callable[[Row], None] | None = None) -> int:
        n = 0
        try:
            for r in rows:
                self._write(r)
                n += 1
                if on_row is not None:
                    on_row(r)
        finally:
            self.sync()
        return n

    def sync(self) -> None:
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self) -> None:
        self.fh.close()


# -- the study ----------------------------------------------------------------------------------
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
    if plant not in ("reduced", "jsbsim"):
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
            header = old_header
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

    def report(rows: list[Row]) -> None:
        log.append(rows, on_row)
        new.extend(rows)
        if progress is not None:
            progress(f"montecarlo {sc.name} on {plant}", len(new), total)

    own = None
    if executor is None and workers > 1 and len(units) > 1:
        executor = own = process_pool(min(workers, len(units)))
    interrupted = False
    try:
        if executor is None:
            for u in units:
                report(execute_unit(u))
        else:
            _run_executor(executor, units, report)
    except KeyboardInterrupt:
        interrupted = True
        raise StudyInterrupted(len(new), total, path) from None
    finally:
        log.close()
        if own is not None:  # after Ctrl-C, running tasks finish in the background
            own.shutdown(wait=not interrupted, cancel_futures=True)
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


# -- statistics and report --------------------------------------------------------------------
def _stats(values: list[tuple[int, float]]) -> dict:
    """mean, sample std (ddof = 1), n, percentiles, min and max with the worst run's index."""
    if not values:
        return {"mean": None, "std": None, "n": 0, "p5": None, "p50": None, "p95": None,
                "min": None, "max": None, "worst_run": None}
    values = sorted(values)
    runs = np.array([r for r, _ in values])
    x = np.array([v for _, v in values], float)
    p5, p50, p95 = (float(v) for v in np.percentile(x, [5, 50, 95]))
    k = int(np.argmax(x))
    return {"mean": float(np.mean(x)), "std": float(np.std(x, ddof=1)) if len(x) > 1 else None,
            "n": len(x), "p5": p5, "p50": p50, "p95": p95, "min": float(np.min(x)),
            "max": float(x[k]), "worst_run": int(runs[k])}


def latest_rows(rows: Iterable[Row], runs: int, controllers: Sequence[str]) -> list[Row]:
    """Rows of runs < ``runs`` for ``controllers``, one per (run, controller), sorted."""
    keep: dict[tuple[int, str], Row] = {}
    for r in rows:
        if r["run"] < runs and r["controller"] in controllers:
            keep.setdefault((r["run"], r["controller"]), r)
    order = {n: i for i, n in enumerate(controllers)}
    return sorted(keep.values(), key=lambda r: (order[r["controller"]], r["run"]))


def summarize(rows: Iterable[Row], *, runs: int, seed: int, plant: str,
              controllers: Sequence[str]) -> dict:
    """summary.json: ``{runs, failed, seed, plant, <controller>: {ct_s, av_deg, acc_deg2_s}}``.

    Statistics use the runs with status "ok"; CT only the converged ones (``ct_s.n``, and
    ``ct_s.not_converged``). ``failed`` counts runs in which at least one controller failed.
    """
    rows = latest_rows(rows, runs, controllers)
    out: dict[str, Any] = {"runs": runs, "failed": len({r["run"] for r in rows
                                                        if r["status"] != "ok"}),
                           "seed": seed, "plant": plant}
    for name in controllers:
        ok = [r for r in rows if r["controller"] == name and r["status"] == "ok"
              and r["metrics"] is not None]
        out[name] = {k: _stats([(r["run"], r["metrics"][k]) for r in ok
                                if r["metrics"].get(k) is not None]) for k in STAT_KEYS}
        out[name]["ct_s"]["not_converged"] = len(ok) - out[name]["ct_s"]["n"]
    return out


def _fmt(x: Any, digits: int = 4) -> str:
    return "—" if x is None else f"{x:.{digits}g}" if isinstance(x, float) else str(x)


def _grid(header: list[str], rows: list[list[str]], markdown: bool) -> str:
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])
    w = [max(len(c) for c in col) for col in zip(header, *rows, strict=True)]
    line = lambda r: "  ".join(c.ljust(n) for c, n in zip(r, w, strict=True)).rstrip()  # noqa: E731
    return "\n".join([line(header), line(["-" * n for n in w])] + [line(r) for r in rows])


def table3(summary: dict, controllers: Sequence[str], *, markdown: bool = False) -> str:
    """Table 3 (μ and σ of CT, AV, ACC) of the paper beside ours, one column per controller."""
    header = ["index", "paper LADRC", "paper LADRC-PPC", *(f"ours {n}" for n in controllers)]
    rows = []
    for k in STAT_KEYS:
        for stat, sym in (("mean", "μ"), ("std", "σ")):
            paper = [TABLE3[c].get(k, {}).get(stat) for c in ("ladrc", "ladrc_ppc")]
            rows.append([f"{LABELS[k]} {sym}", *(_fmt(x) for x in paper),
                         *(_fmt(summary[n][k][stat]) for n in controllers)])
    rows.append(["runs ok / CT converged", "1000", "1000",
                 *(f"{summary[n]['av_deg']['n']} / {summary[n]['ct_s']['n']}"
                   for n in controllers)])
    return _grid(header, rows, markdown)


def distribution_table(summary: dict, controllers: Sequence[str], *,
                       markdown: bool = False) -> str:
    """p5, p50, p95, min and max (with the worst run) of each index and controller."""
    header = ["controller", "index", "n", "p5", "p50", "p95", "min", "max", "worst run"]
    rows = [[n, LABELS[k], str(s["n"]), *(_fmt(s[q]) for q in ("p5", "p50", "p95", "min",
                                                                "max")), _fmt(s["worst_run"])]
            for n in controllers for k, s in ((k, summary[n][k]) for k in STAT_KEYS)]
    return _grid(header, rows, markdown)


def summary_markdown(summary: dict, rows: Sequence[Row], *, scenario: Scenario,
                     controllers: Sequence[str]) -> str:
    """summary.md: Table 3 beside the paper's, distributions, failures, how it was sampled."""
    rows = latest_rows(rows, summary["runs"], controllers)
    failed = [r for r in rows if r["status"] != "ok"]
    per = {n: sum(r["controller"] == n for r in failed) for n in controllers}
    disp = scenario.monte_carlo.dispersions
    lines = [
        f"# Monte Carlo: {scenario.name} on the {summary['plant']} plant", "",
        f"N = {summary['runs']} runs per controller, root seed {summary['seed']} "
        f"(run i: SeedSequence({summary['seed']}).spawn(N)[i]); asv-jsbsim {__version__}.",
        "σ is the sample standard deviation (ddof = 1); CT statistics use the converged runs.",
        "", "## Table 3 beside the paper's", "",
        table3(summary, controllers, markdown=True), "",
        "## Distributions and worst cases", "",
        distribution_table(summary, controllers, markdown=True), "",
        "## Failed and not converged", "",
        f"Runs with at least one failed controller: {summary['failed']} of {summary['runs']}.",
        "",
        _grid(["controller", "failed", "not converged (CT)"],
              [[n, str(per[n]), str(summary[n]["ct_s"]["not_converged"])]
               for n in controllers], True), "",
    ]
    if failed:
        lines += [f"- run {r['run']}, {r['controller']}: {r['status']}" for r in failed[:20]]
        lines += [f"- … and {len(failed) - 20} more (see results.jsonl)"] * (len(failed) > 20)
        lines.append("")
    lines += ["## Dispersions", "",
              _grid(["parameter", "distribution", "mean", "σ", "low", "high"],
                    [[k, d.dist, _fmt(d.mean), _fmt(d.sigma), _fmt(d.low), _fmt(d.high)]
                     for k, d in sorted(disp.items())], True), "",
              "Normal dispersions with bounds are truncated normals (inverse CDF); see "
              "docs/montecarlo.md.", ""]
    return "\n".join(lines)


def plot_histograms(summary: dict, rows: Sequence[Row], out: str | Path,
                    controllers: Sequence[str]) -> list[Path]:
    """Histograms of CT, AV and ACC per controller (like Figures 19–24), one PNG per index."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = latest_rows(rows, summary["runs"], controllers)
    paths = []
    for k in STAT_KEYS:
        fig, axes = plt.subplots(len(controllers), 1, figsize=(7, 2.4 * len(controllers)),
                                 squeeze=False)
        for ax, name in zip(axes[:, 0], controllers, strict=True):
            x = [r["metrics"][k] for r in rows if r["controller"] == name and r["status"] == "ok"
                 and r["metrics"] and r["metrics"].get(k) is not None]
            if x:
                ax.hist(x, bins=40, color="tab:blue", alpha=0.8)
                ax.axvline(summary[name][k]["mean"], color="k", label="ours μ")
            if k in TABLE3.get(name, {}):
                ax.axvline(TABLE3[name][k]["mean"], color="tab:red", ls="--", label="paper μ")
            ax.set_title(f"{name}: {LABELS[k]} (n = {len(x)})", fontsize=9)
            ax.set_ylabel("runs")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
        axes[-1, 0].set_xlabel(LABELS[k])
        fig.tight_layout()
        path = Path(out) / f"mc_{k}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
        plt.close(fig)
        paths.append(path)
    return paths


def write_report(out: str | Path, summary: dict, rows: Sequence[Row], *, scenario: Scenario,
                 controllers: Sequence[str], figures: bool = True) -> list[Path]:
    """Write summary.json, summary.md and (``figures``) the histograms; returns the paths."""
    out = Path(out)
    write_json(out / "summary.json", summary)
    write_text(out / "summary.md", summary_markdown(summary, rows, scenario=scenario,
                                                    controllers=controllers))
    paths = [out / "summary.json", out / "summary.md"]
    if figures:
        paths += plot_histograms(summary, rows, out, controllers)
    return paths


def worst_runs(summary: dict, controllers: Sequence[str]) -> list[tuple[str, int, str]]:
    """(controller, run, why) of the max-CT and max-AV run of each controller."""
    out = []
    for n in controllers:
        for k, why in (("ct_s", "max CT"), ("av_deg", "max AV")):
            r = summary[n][k]["worst_run"]
            if r is not None and (n, r) not in {(a, b) for a, b, _ in out}:
                out.append((n, r, why))
    return out
