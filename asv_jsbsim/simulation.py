"""The closed loop: one controller on one plant, sample by sample (Figure 2 of the paper).

At each sample t_k = k·h: apply the events due, measure y = x1, compute u from the controller
(which is fed the elevator that actually acted over the previous sample), record, step the
plant with u held for h. Metrics (eqs. 52–54) are accumulated online; recording the time series
is optional (a 1000-run vectorised Monte Carlo does not record).
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .controllers import LADRC, LADRCPPC
from .metrics import MetricAccumulator, Metrics
from .plant import Plant


@dataclass(frozen=True)
class Event:
    """At time ``t_s`` set plant perturbation ``name`` to ``value`` (see plant.PERTURBATIONS)."""

    t_s: float
    name: str
    value: float


@dataclass(frozen=True)
class Envelope:
    """A run whose |x1| or |x2| leaves these bounds (or turns non-finite) has diverged."""

    max_abs_theta_deg: float = 60.0
    max_abs_q_deg_s: float = 1000.0


class Observer(Protocol):
    """Receives the recorded channels as the run goes (e.g. live telemetry)."""

    def on_chunk(self, result: RunResult, k0: int, k1: int) -> None: ...


#: Channels always recorded (shape (n_samples, n_runs)); plant extras and controller
#: telemetry (z1, z2, z3, rho, lambda) are added when present.
BASE_CHANNELS = ("command", "theta", "error", "q", "alpha", "u_cmd", "u_applied")


@dataclass
class RunResult:
    """Time series, metrics and every parameter of one controller on one plant."""

    controller: str
    plant: str
    h: float
    t: np.ndarray
    channels: dict[str, np.ndarray]
    metrics: Metrics
    params: dict
    status: list[str] = field(default_factory=list)  # per run: "ok" or "diverged at t=…"
    n_done: int = 0

    def channel(self, name: str, run: int = 0) -> np.ndarray:
        return self.channels[name][: self.n_done, run]

    @property
    def ok(self) -> bool:
        return all(s == "ok" for s in self.status)

    def write_csv(self, path, run: int = 0) -> None:
        """One row per sample: t and every recorded channel of run ``run``."""
        names = list(self.channels)
        cols = [self.t[: self.n_done]] + [self.channel(n, run) for n in names]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t_s", *names])
            w.writerows(np.column_stack(cols).tolist())


def simulate(
    plant: Plant,
    controller: LADRC,
    command,
    duration_s: float,
    *,
    events: Sequence[Event] = (),
    record: bool = True,
    envelope: Envelope = Envelope(),
    observers: Sequence[Observer] = (),
    chunk: int = 250,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Run ``controller`` on ``plant`` for ``duration_s`` with the command profile ``command``.

    ``command`` is a profile from :mod:`asv_jsbsim.commands` or an array of shape (n,) or
    (n, n_runs) of command samples. Returns a :class:`RunResult`.
    """
    h, n_runs = plant.h, plant.n_runs
    n = round(duration_s / h)
    if n < 1:
        raise ValueError(f"duration {duration_s} s is shorter than one sample period {h} s")
    t = np.arange(n) * h
    r_all = np.asarray(command.sample(t) if hasattr(command, "sample") else command, float)
    r_all = np.broadcast_to(r_all.reshape(n, -1), (n, n_runs))
    scalar = n_runs == 1
    pending = sorted(events, key=lambda e: e.t_s)

    s = plant.reset()
    r0 = float(r_all[0, 0]) if scalar else r_all[0]
    y0 = s.extras.get("theta_measured", s.theta)
    y0 = float(np.asarray(y0).reshape(-1)[0]) if scalar else y0
    controller.reset(y0, r0, 0.0)
    funnel = isinstance(controller, LADRCPPC)
    acc = MetricAccumulator(n_runs, h, funnel=funnel)
    result = RunResult(controller.name, plant.describe().get("plant", "?"), h, t, {},
                       None, {"plant": plant.describe(), "controller": controller.describe()})
    rec = result.channels
    diverged_at = np.full(n_runs, np.nan)
    ev = 0
    with np.errstate(all="ignore"):
        for k in range(n):
            tk = t[k]
            while ev < len(pending) and pending[ev].t_s <= tk + 1e-9:
                plant.set_perturbation(pending[ev].name, pending[ev].value)
                ev += 1
            r = r_all[k, 0] if scalar else r_all[k]
            y = s.extras.get("theta_measured", s.theta)
            y = float(np.asarray(y).reshape(-1)[0]) if scalar else y
            ua = float(np.asarray(s.u_applied).reshape(-1)[0]) if scalar else s.u_applied
            u = controller.update(float(tk), y, r, ua)
            tel = controller.telemetry()
            e = r_all[k] - s.theta
            acc.add(e, u, tel.get("rho"))
            bad = ~((np.abs(s.theta) < envelope.max_abs_theta_deg)
                    & (np.abs(s.q) < envelope.max_abs_q_deg_s))
            if "diverged" in s.extras:
                bad = np.ones(n_runs, dtype=bool)
            if np.any(bad):
                diverged_at = np.where(bad & np.isnan(diverged_at), tk, diverged_at)
            if record:
                row = {"command": r_all[k], "theta": s.theta, "error": e, "q": s.q,
                       "alpha": s.alpha, "u_cmd": u, "u_applied": s.u_applied, **tel,
                       **{k_: v for k_, v in s.extras.items() if k_ != "diverged"}}
                if k == 0:
                    for name in row:
                        rec[name] = np.zeros((n, n_runs))
                for name, value in row.items():
                    rec[name][k] = value
            result.n_done = k + 1
            if observers and (k + 1) % chunk == 0:
                for o in observers:
                    o.on_chunk(result, k + 1 - chunk, k + 1)
            if progress is not None and k % 1000 == 0:
                progress(k, n)
            if scalar and np.any(bad):
                break
            s = plant.step(u)
    if observers and result.n_done % chunk:
        for o in observers:
            o.on_chunk(result, result.n_done - result.n_done % chunk, result.n_done)
    result.metrics = acc.result(getattr(controller, "clamp_count", None))
    result.status = ["ok" if np.isnan(d) else f"diverged at t={d:.3f} s" for d in diverged_at]
    return result
