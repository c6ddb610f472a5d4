"""The closed loop: one controller on one plant, sample by sample (Figure 2 of the paper).

At each sample t_k = k·h: apply the events due, measure y = x1, compute u from the controller
(which is fed the elevator that actually acted over the previous sample), record, step the
plant with u held for h. Metrics (eqs. 52–54) are accumulated online; recording the time series
is optional (a 1000-run vectorised Monte Carlo does not record). Two loops, the same arithmetic
(tested bit-identical): :func:`_single_run` for a plant that returns Python floats (no NumPy
per sample) and :func:`_batch` for arrays of runs. The loop knows the controller only through
:class:`~asv_jsbsim.control.controllers.Controller` and the plant through
:class:`~asv_jsbsim.plants.base.Plant`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..control.controllers import Controller
from ..errors import ConfigurationError
from ..plants.base import Plant, Sample
from .envelope import DEFAULT_ENVELOPE, Envelope
from .metrics import MetricAccumulator, Metrics, ScalarMetricAccumulator

__all__ = ["BASE_CHANNELS", "OK", "Event", "Observer", "RunResult", "RunStatus", "command_samples",
           "samples_of", "simulate"]


@dataclass(frozen=True)
class Event:
    """At time ``t_s`` set plant perturbation ``name`` to ``value`` (see plants.PERTURBATIONS)."""

    t_s: float
    name: str
    value: float

    def __post_init__(self) -> None:
        if not (isinstance(self.t_s, int | float) and math.isfinite(self.t_s) and self.t_s >= 0
                and np.all(np.isfinite(np.asarray(self.value, float)))):
            raise ConfigurationError(f"event {self.name!r} at t = {self.t_s!r} s, value "
                                     f"{self.value!r}: the time must be finite and >= 0, the "
                                     "value finite")


@dataclass(frozen=True)
class RunStatus:
    """How a run ended: ok, or diverged at ``t_s`` for ``reason``. ``str()`` is the text used in
    result files (``"ok"`` or ``"diverged at t=1.234 s: alpha = 31 deg outside (-30, 30)"``)."""

    t_s: float | None = None
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.t_s is None

    def __str__(self) -> str:
        return "ok" if self.ok else f"diverged at t={self.t_s:.3f} s: {self.reason}"


OK = RunStatus()


class Observer(Protocol):
    """Receives the recorded channels as the run goes (e.g. live telemetry)."""

    def on_chunk(self, result: RunResult, k0: int, k1: int) -> None: ...


#: Channels always recorded (shape (n_samples, n_runs)); controller telemetry (z1, z2, z3,
#: rho, lambda), plant extras and the sensor's ``theta_measured`` are added when present.
BASE_CHANNELS = ("command", "theta", "error", "q", "alpha", "u_cmd", "u_applied")


@dataclass
class RunResult:
    """Time series, metrics and every parameter of one controller on one plant.

    ``channels[name]`` has shape (n_samples, n_runs); ``n_done`` samples were flown.
    Exports and plots are delegated to :mod:`asv_jsbsim.output`.
    """

    controller: str
    plant: str
    h: float
    t: np.ndarray
    channels: dict[str, np.ndarray]
    metrics: Metrics
    params: dict
    status: list[RunStatus] = field(default_factory=list)  # one per run
    n_done: int = 0

    def channel(self, name: str, run: int = 0) -> np.ndarray:
        """The samples flown of channel ``name`` of run ``run``."""
        self.require_channels()
        if name not in self.channels:
            raise ConfigurationError(f"no channel {name!r} in this result; it has "
                                     f"{', '.join(sorted(self.channels))}")
        return self.channels[name][: self.n_done, run]

    def require_channels(self) -> None:
        """Exports and plots need the time series: a run flown with record=False has none."""
        if not self.channels:
            raise ConfigurationError(f"{self.controller}: this run was flown with record=False "
                                     "(metrics only); fly it with record=True to export or plot "
                                     "its time series")

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.status)

    def write_csv(self, path, run: int = 0) -> None:
        """One row per sample: t and every recorded channel of run ``run`` (atomic)."""
        from ..output.timeseries import write_csv

        write_csv(self, path, run)

    def write_parquet(self, path) -> None:
        """Every run and channel as one tidy Parquet table (atomic)."""
        from ..output.timeseries import write_parquet

        write_parquet({self.controller: self}, path)

    def to_pandas(self, run: int | None = None):
        """A tidy DataFrame (columns ``run``, ``controller``, ``t_s`` and the channels with their
        units); ``run`` selects one run of a batch. Needs pandas."""
        from ..output.timeseries import to_pandas

        return to_pandas({self.controller: self}, run=run)

    def plot(self, out_dir, *, title: str = ""):
        """The paper-style figures of this run (PNG files in ``out_dir``)."""
        from ..output.figures import plot_comparison

        return plot_comparison({self.controller: self}, out_dir, title=title)


@dataclass
class _Loop:
    """Everything one run of the loop needs (built once by :func:`simulate`)."""

    plant: Plant
    controller: Controller
    r_all: np.ndarray  # (n, n_runs) command samples
    events: list[Event]
    record: bool
    envelope: Envelope
    observers: Sequence[Observer]
    chunk: int
    progress: Callable[[int, int], None] | None
    result: RunResult


def simulate(
    plant: Plant,
    controller: Controller,
    command: Any,
    duration_s: float,
    *,
    events: Sequence[Event] = (),
    record: bool = True,
    envelope: Envelope = DEFAULT_ENVELOPE,
    observers: Sequence[Observer] = (),
    chunk: int = 250,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Run ``controller`` on ``plant`` for ``duration_s`` with the command profile ``command``.

    ``command`` is a profile from :mod:`asv_jsbsim.sim.commands` or an array of shape (n,) or
    (n, n_runs) of command samples. Returns a :class:`RunResult`. A run that leaves
    ``envelope`` (or whose plant sets ``Sample.status``) stops there with that status; a
    batch keeps the other runs going and flags the diverged ones.
    """
    h, n_runs = plant.h, plant.n_runs
    n = samples_of(plant, controller, duration_s)
    t = np.arange(n) * h
    r_all = command_samples(command, t, n_runs)
    if hasattr(plant, "record_extras"):
        plant.record_extras = bool(record or observers)
    s = plant.reset()
    described = plant.describe()
    result = RunResult(controller.name, described.get("plant", "?"), h, t, {},
                       None, {"plant": described, "controller": controller.describe()})
    spec = _Loop(plant, controller, r_all, sorted(events, key=lambda e: e.t_s), record,
                 envelope, observers, chunk, progress, result)
    loop = _single_run if n_runs == 1 and isinstance(s.theta, float) else _batch
    with np.errstate(all="ignore"):
        status, acc = loop(spec, s)
    done = result.n_done
    if observers and done % chunk:
        for o in observers:
            o.on_chunk(result, done - done % chunk, done)
    result.metrics = acc.result(**controller.counters())
    result.status = status
    if progress is not None:
        progress(n, n)
    return result


def samples_of(plant, controller, duration_s: float) -> int:
    """The samples of a run of ``duration_s`` (checked: finite, at least one sample, the
    controller sampling at the plant's h)."""
    h = plant.h
    if not (isinstance(duration_s, int | float) and math.isfinite(duration_s)):
        raise ConfigurationError(f"duration {duration_s!r} s: expected a finite number")
    n = round(duration_s / h)
    if n < 1:
        raise ConfigurationError(
            f"duration {duration_s} s is shorter than one sample period {h} s")
    if not math.isclose(controller.h, h, rel_tol=1e-9):
        raise ConfigurationError(f"the controller samples every {controller.h} s but the plant "
                                 f"steps {h} s: build them with the same h")
    return n


def command_samples(command, t: np.ndarray, n_runs: int) -> np.ndarray:
    """The command at the sample times ``t``, shape (n, n_runs): a profile's samples, or an
    array of n samples (one column, or one per run); finite."""
    n = len(t)
    if hasattr(command, "sample"):
        r = np.asarray(command.sample(t), float)
    else:
        try:
            r = np.asarray(command, float) if command is not None else None
        except (TypeError, ValueError):
            r = None
        if r is None:
            raise ConfigurationError(f"command {type(command).__name__}: expected a profile "
                                     "(asv_jsbsim.sim.commands) or an array of samples")
        if r.ndim not in (1, 2) or r.shape[0] != n or (r.ndim == 2
                                                       and r.shape[1] not in (1, n_runs)):
            per_run = f" or ({n}, {n_runs})" if n_runs > 1 else ""
            raise ConfigurationError(f"command array of shape {r.shape}: expected ({n},) or "
                                     f"({n}, 1){per_run} samples")
    if not np.all(np.isfinite(r)):
        raise ConfigurationError("the command has non-finite samples (NaN or inf)")
    return np.broadcast_to(r.reshape(n, -1), (n, n_runs))


def _due_events(plant, pending, ev: int, tk: float) -> int:
    while ev < len(pending) and pending[ev].t_s <= tk + 1e-9:
        plant.set_perturbation(pending[ev].name, pending[ev].value)
        ev += 1
    return ev


def _single_run(spec: _Loop, s: Sample) -> tuple[list[RunStatus], ScalarMetricAccumulator]:
    """One run on a plant that returns Python floats (JSBSim, a single reduced run): no NumPy in
    the per-sample path.

    Same arithmetic, in the same order, as :func:`_batch` (tested bit-identical); channels are
    buffered as rows and written to the result arrays chunk by chunk.
    """
    plant, controller, result, envelope = spec.plant, spec.controller, spec.result, spec.envelope
    record, observers, chunk, progress, pending = (spec.record, spec.observers, spec.chunk,
                                                   spec.progress, spec.events)
    h, n = result.h, len(result.t)
    r_list = spec.r_all[:, 0].tolist()
    t_list = result.t.tolist()
    measured = s.measured is not None
    controller.reset(float(s.measured) if measured else s.theta, r_list[0], 0.0)
    funnel = controller.has_funnel
    acc = ScalarMetricAccumulator(h, funnel=funnel)
    add, update, step = acc.add, controller.update, plant.step
    th_max, q_max, al_max = (envelope.max_abs_theta_deg, envelope.max_abs_q_deg_s,
                             envelope.max_abs_alpha_deg)
    m_lo, m_hi = envelope.mach_range
    h_lo, h_hi = envelope.altitude_range_m
    rows: list[tuple] = []
    names: list[str] = []
    status = OK
    ev, n_ev = 0, len(pending)
    flush_at = chunk if (record or observers) else n + 1
    for k in range(n):
        tk = t_list[k]
        if ev < n_ev:
            ev = _due_events(plant, pending, ev, tk)
        r = r_list[k]
        theta = s.theta
        u = update(tk, float(s.measured) if measured else theta, r, s.u_applied)
        e = r - theta
        bad = not (-th_max < theta < th_max and -q_max < s.q < q_max
                   and -al_max < s.alpha < al_max)
        if not bad and s.mach is not None:
            bad = not (m_lo < s.mach < m_hi and h_lo < s.altitude_m < h_hi)
        if bad or s.status is not None:
            # recorded for diagnosis, but kept out of the metrics (which stay finite)
            status = RunStatus(tk, s.status or envelope.violation(s))
            acc.skip()
        else:
            add(e, u, controller.rho if funnel else None)
        if record:
            tel = controller.telemetry()
            if k == 0:
                names = [*BASE_CHANNELS, *tel, *s.extras] + (["theta_measured"] * measured)
                for name in names:
                    result.channels[name] = np.zeros((n, 1))
            row = (r, theta, e, s.q, s.alpha, u, s.u_applied, *tel.values(), *s.extras.values(),
                   *((s.measured,) if measured else ()))
            if len(row) != len(names):
                raise ConfigurationError("the plant's extras changed keys during the run")
            rows.append(row)
        if k + 1 == flush_at or not status.ok:
            _flush(result, rows, names, k + 1, observers, chunk)
            flush_at += chunk
        if progress is not None and k % 1000 == 0:
            progress(k, n)
        if not status.ok:
            return [status], acc
        s = step(u)
    _flush(result, rows, names, n, None, chunk)
    return [status], acc


def store_rows(result: RunResult, rows: list, names: list[str], k1: int) -> int:
    """Write buffered single-run rows (samples result.n_done … k1−1) into the channels and
    empty ``rows``; returns the first sample written."""
    k0 = result.n_done
    if rows:
        block = np.array(rows, dtype=float)
        for j, name in enumerate(names):
            result.channels[name][k0:k1, 0] = block[:, j]
        rows.clear()
    result.n_done = k1
    return k0


def _flush(result: RunResult, rows: list, names: list[str], k1: int, observers, chunk) -> None:
    """Write buffered rows into the channels (:func:`store_rows`); notify observers."""
    store_rows(result, rows, names, k1)
    if observers and k1 % chunk == 0:
        for o in observers:
            o.on_chunk(result, k1 - chunk, k1)


def _first(x):
    """The value of a one-run batch as a Python float."""
    return float(np.asarray(x).reshape(-1)[0])


def _batch(spec: _Loop, s: Sample) -> tuple[list[RunStatus], MetricAccumulator]:
    """Any plant, n_runs ≥ 1 (the vectorised reduced model): NumPy arrays throughout."""
    plant, controller, result, envelope = spec.plant, spec.controller, spec.result, spec.envelope
    r_all, observers, chunk = spec.r_all, spec.observers, spec.chunk
    h, n, n_runs = result.h, len(result.t), plant.n_runs
    scalar = n_runs == 1
    t = result.t
    measured = s.measured is not None
    r0 = float(r_all[0, 0]) if scalar else r_all[0]
    y0 = s.measured if measured else s.theta
    controller.reset(_first(y0) if scalar else y0, r0, 0.0)
    acc = MetricAccumulator(n_runs, h, funnel=controller.has_funnel)
    rec = result.channels
    diverged_at = np.full(n_runs, np.nan)
    alive, everyone = np.ones(n_runs, dtype=bool), True  # runs inside the envelope so far
    reason = [""] * n_runs
    ev = 0
    for k in range(n):
        tk = t[k]
        ev = _due_events(plant, spec.events, ev, tk)
        r = r_all[k, 0] if scalar else r_all[k]
        y = s.measured if measured else s.theta
        y = _first(y) if scalar else y
        ua = _first(s.u_applied) if scalar else s.u_applied
        u = controller.update(float(tk), y, r, ua)
        tel = controller.telemetry()
        e = r_all[k] - s.theta
        bad = np.ones(n_runs, dtype=bool) if s.status is not None else _outside(envelope, s)
        if bad is not None:
            new = bad & alive
            for i in np.flatnonzero(new):
                reason[i] = s.status or _violation(envelope, s, i)
            diverged_at = np.where(new, tk, diverged_at)
            alive &= ~bad
        # a run's indexes cover its samples inside the envelope (recorded all the same)
        acc.add(e, u, tel.get("rho"), None if bad is None and everyone else alive)
        everyone = everyone and bad is None
        if spec.record:
            row = {"command": r_all[k], "theta": s.theta, "error": e, "q": s.q,
                   "alpha": s.alpha, "u_cmd": u, "u_applied": s.u_applied, **tel, **s.extras}
            if measured:
                row["theta_measured"] = s.measured
            if k == 0:
                for name in row:
                    rec[name] = np.zeros((n, n_runs))
            for name, value in row.items():
                rec[name][k] = value
        result.n_done = k + 1
        if observers and (k + 1) % chunk == 0:
            for o in observers:
                o.on_chunk(result, k + 1 - chunk, k + 1)
        if spec.progress is not None and k % 1000 == 0:
            spec.progress(k, n)
        if scalar and bad is not None:
            break
        s = plant.step(u)
    return [OK if np.isnan(d) else RunStatus(float(d), why)
            for d, why in zip(diverged_at, reason, strict=True)], acc


def _outside(envelope: Envelope, s: Sample):
    """Where the batch sample ``s`` is outside the envelope (NaN is outside), or None if every
    run is inside. Without Mach and altitude (the reduced model) the maxima are tested first
    (NaN propagates through them), so the usual sample costs a few reductions."""
    e = envelope
    if (s.mach is None and np.abs(s.theta).max() < e.max_abs_theta_deg
            and np.abs(s.q).max() < e.max_abs_q_deg_s
            and np.abs(s.alpha).max() < e.max_abs_alpha_deg):
        return None
    limits = ((s.theta, e.max_abs_theta_deg), (s.q, e.max_abs_q_deg_s),
              (s.alpha, e.max_abs_alpha_deg))
    ok = np.ones(np.shape(s.theta), dtype=bool)
    for x, limit in limits:
        ok &= np.abs(x) < limit
    if s.mach is not None:
        (m_lo, m_hi), (h_lo, h_hi) = envelope.mach_range, envelope.altitude_range_m
        ok &= (m_lo < s.mach) & (s.mach < m_hi) & (h_lo < s.altitude_m) & (s.altitude_m < h_hi)
    return None if ok.all() else ~ok


def _violation(envelope: Envelope, s: Sample, i: int) -> str:
    """The envelope violation of run i of a batch sample."""
    def pick(x):
        return None if x is None else np.asarray(x).reshape(-1)[i if np.size(x) > 1 else 0]
    one = Sample(s.t, pick(s.theta), pick(s.q), pick(s.alpha), None, {}, pick(s.mach),
                 pick(s.altitude_m))
    return envelope.violation(one) or "outside the envelope"
