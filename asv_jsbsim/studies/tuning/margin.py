"""Delay margin by simulation: the largest input delay the closed loop still tolerates.

A run *tolerates* a delay when it stays in the envelope and its elevator activity decays at
the end: the RMS of u[k] − u[k−1] over the last window W = 1 s is below 0.95 × that of the
window before (or below 1e-9 deg, converged). Command increments see an oscillatory mode
whatever the slow convergence of e1. A funnel controller must also keep |λ| < 0.9 over the
last window: a limit cycle at the funnel edge (λ clamped) can lose 5 % of its RMS from one
window to the next (measured), but it rides the edge. Runs last until 2W after the
scenario's last event (+0.5 s), so that no event falls into the windows.

The reduced model flies many delays at once: every grid point tries a ladder of delays
(1 ms … 128 ms, doubling) in one vectorised batch, then the bracket of its first failing
delay is split into 8 parts twice (two more batches): a section search to 1/64 of the margin.
JSBSim runs one delay at a time: a ladder below and above a guess (the reduced model's
margin), then bisection. The delay margin is the largest delay tolerated below the first one
that is not (tolerance need not be monotonic beyond it).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...plants.base import PlantWrapper, Sample
from ...scenario.build import PlantOptions, build_flight
from ...scenario.schema import Scenario

__all__ = ["DECAY", "LADDER_S", "MAX_DELAY_S", "WINDOW_S", "Probe", "Tolerance", "fly_probed",
           "jsbsim_margin", "ladder", "margin_horizon", "section_search"]

WINDOW_S = 1.0
DECAY = 0.95
FLOOR_DEG = 1e-9
EDGE_LAMBDA = 0.9
#: The largest delay tried (s); a margin beyond it is reported as "≥".
MAX_DELAY_S = 0.128


def ladder(h: float) -> tuple[float, ...]:
    """0 and whole samples h·2^k up to :data:`MAX_DELAY_S` (no split sample: one RK4 step)."""
    return (0.0, *(h * 2**k for k in range(40) if h * 2**k <= MAX_DELAY_S * (1 + 1e-9)))


LADDER_S = ladder(1e-3)
SPLITS = (7, 7)


def margin_horizon(sc: Scenario) -> float:
    """The scenario's horizon, extended so that the two windows follow its last event (and
    t = 0) by at least 0.5 s."""
    last = max((e.t_s for e in sc.events), default=0.0)
    return max(sc.duration_s, last + 0.5 + 2.0 * WINDOW_S)


class Probe(PlantWrapper):
    """Observes the commands and the true ϑ (the plant itself is unchanged).

    ``rms``: RMS of u[k] − u[k−1] in the two last windows (deg); ``peak_rate``: max
    |u[k] − u[k−1]|/h over the run after the first command (deg/s); :meth:`tail_std`: the
    standard deviations of u and ϑ over the last window (the response to sensor noise).
    ``lam_of`` (optional) returns the controller's λ of the sample, checked in the last window.
    """

    def __init__(self, plant, n_samples: int, window: int, lam_of=None) -> None:
        super().__init__(plant)
        self.start, self.mid, self.window = n_samples - 2 * window, n_samples - window, window
        self.lam_of = lam_of

    def reset(self) -> Sample:
        s = self.plant.reset()
        z = 0.0 * np.asarray(s.theta, float)
        self._k, self._prev = 0, z
        self._energy, self.peak_rate, self.lam_max = [z, z], z, z
        self._sums = [z, z, z, z]  # Σu, Σu², Σϑ, Σϑ² over the last window
        return s

    def step(self, u) -> Sample:
        k = self._k
        du = np.abs(u - self._prev)
        if k:
            self.peak_rate = np.maximum(self.peak_rate, du / self.h)
        if k >= self.start:
            i = int(k >= self.mid)
            self._energy[i] = self._energy[i] + du * du
            if i and self.lam_of is not None:
                self.lam_max = np.maximum(self.lam_max, np.abs(self.lam_of()))
        self._prev, self._k = u, k + 1
        s = self.plant.step(u)
        if k >= self.mid:
            th = s.theta
            self._sums = [a + b for a, b in zip(self._sums, (u, u * u, th, th * th), strict=True)]
        return s

    def tail_std(self) -> tuple[Any, Any]:
        n = max(self._k - self.mid, 1)
        su, su2, st, st2 = (x / n for x in self._sums)
        return np.sqrt(np.maximum(su2 - su * su, 0.0)), np.sqrt(np.maximum(st2 - st * st, 0.0))

    @property
    def rms(self) -> list:
        return [np.sqrt(e / self.window) for e in self._energy]

    def decays(self):
        w1, w2 = self.rms
        return ((w2 < DECAY * w1) | (w2 < FLOOR_DEG)) & (self.lam_max < EDGE_LAMBDA)


@dataclass
class Tolerance:
    """One probed batch: the run result, its probe and which runs tolerated their delay."""

    result: Any
    probe: Probe
    tolerated: np.ndarray


def fly_probed(sc: Scenario, controller: str, options: PlantOptions, *,
               gains: Mapping[str, Any] | None = None,
               duration_s: float | None = None) -> Tolerance:
    """Fly one flight of ``sc`` (built by :func:`~asv_jsbsim.scenario.build.build_flight`)
    with a :class:`Probe` on its plant; ``tolerated`` per run."""
    duration = margin_horizon(sc) if duration_s is None else duration_s
    flight = build_flight(sc, controller, options, duration_s=duration, gains=gains)
    h = sc.sample_period_s
    ctrl = flight.controller
    lam_of = (lambda: ctrl.telemetry()["lambda"]) if ctrl.has_funnel else None
    probe = Probe(flight.plant, round(duration / h), round(WINDOW_S / h), lam_of)
    flight.plant = probe
    res = flight.run(record=False)
    ok = np.array([s.ok for s in res.status])
    return Tolerance(res, probe, ok & np.asarray(probe.decays()).reshape(-1))


def _first_failure(ok: np.ndarray, delays: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
    """Per row: the bracket (last tolerated before the first failure, first failure)."""
    for i, row in enumerate(ok):
        bad = np.flatnonzero(~row)
        if bad.size:
            j = bad[0]
            hi[i] = delays[i, j]
            if j:
                lo[i] = delays[i, j - 1]
        else:
            lo[i] = delays[i, -1]


def section_search(sc: Scenario, controller: str, gains: Mapping[str, np.ndarray],
                   n_points: int, *, splits=SPLITS) -> dict:
    """Delay margins of ``n_points`` reduced-model grid points (per-point ``gains``).

    Returns ``lo``/``hi`` (s): the largest delay tolerated and the first one not, per point;
    ``lo`` is NaN where even no delay is tolerated, ``hi`` inf where no ladder delay failed
    (the margin is then at least the largest one); ``runs``: flights flown. ``first`` is the
    first batch (:class:`Tolerance`, ``width`` runs per point, point i's delay-0 run at
    i·width): every delay of :func:`ladder` is whole samples, so its delay-0 runs are the
    undelayed flights, bit for bit.
    """
    lo, hi = np.full(n_points, np.nan), np.full(n_points, np.inf)
    delays = np.tile(np.asarray(ladder(sc.sample_period_s), float), (n_points, 1))
    todo = np.arange(n_points)
    runs, first = 0, None
    for k in range(len(splits) + 1):
        if k:  # split the brackets still open
            todo = np.flatnonzero(np.isfinite(hi) & np.isfinite(lo))
            if not todo.size:
                break
            parts = splits[k - 1] + 1
            frac = np.arange(1, parts) / parts
            delays = lo[todo, None] + (hi[todo] - lo[todo])[:, None] * frac
        width = delays.shape[1]
        g = {name: np.repeat(np.asarray(v)[todo], width) for name, v in gains.items()}
        options = PlantOptions(kind="reduced", n_runs=todo.size * width,
                               input_delay_s=delays.reshape(-1))
        tol = fly_probed(sc, controller, options, gains=g)
        first = first or {"tolerance": tol, "width": width}
        ok = tol.tolerated.reshape(todo.size, width)
        runs += ok.size
        sub_lo, sub_hi = lo[todo], hi[todo]  # copies (fancy indexing)
        _first_failure(ok, delays, sub_lo, sub_hi)
        lo[todo], hi[todo] = sub_lo, sub_hi
    return {"lo": lo, "hi": hi, "runs": runs, "first": first["tolerance"],
            "width": first["width"]}


def jsbsim_margin(sc: Scenario, controller: str, gains: Mapping[str, float], *,
                  substeps: int, guess_s: float | None = None, rel_tol: float = 0.02,
                  stable0: bool | None = None) -> dict:
    """The delay margin of one JSBSim point: the first failing delay of a ladder, then
    bisection to ``rel_tol``, on the grid dt = h/``substeps``.

    The delay is *extra* to the nominal loop's own latency of one JSBSim frame (h at dt = h):
    on the fine grid D steps of delay plus the one-frame latency dt act like an extra
    (D + 1)·dt − h. The ladder is (¼, ½, ¾, 1, 1.5, 2, 4)× ``guess_s`` (the reduced model's
    margin), or :func:`ladder`; tolerance is not assumed to be monotonic below the first
    failure (with the funnel yield it is not on JSBSim), so the ladder starts low.
    ``stable0``: whether the undelayed flight is tolerated, if already known.
    """
    h = sc.sample_period_s
    dt = h / substeps
    runs = [0]

    def snap(x: float) -> float:
        return round(x / dt) * dt

    def tolerates(extra_s: float) -> bool:
        steps = max(round((extra_s + h) / dt) - 1, 0)
        opts = PlantOptions(kind="jsbsim", delay_substeps=substeps, input_delay_s=steps * dt,
                            loop="python")
        runs[0] += 1
        return bool(fly_probed(sc, controller, opts, gains=gains).tolerated[0])

    out = {"lo": None, "hi": 0.0, "step_s": dt}
    if not (tolerates(0.0) if stable0 is None else stable0):
        return out | {"runs": runs[0]}
    tries = ([snap(guess_s * f) for f in (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0)]
             if guess_s else [snap(x) for x in ladder(h)[1:]])
    lo, hi = 0.0, None
    for cand in sorted({x for x in tries if x > 0}):
        if not tolerates(cand):
            hi = cand
            break
        lo = cand
    while hi is not None and hi - lo > max(dt, rel_tol * lo) * (1 + 1e-9):
        mid = snap((lo + hi) / 2)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if tolerates(mid) else (lo, mid)
    return out | {"lo": lo, "hi": hi, "runs": runs[0]}
