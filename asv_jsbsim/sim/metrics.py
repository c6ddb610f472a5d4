"""Performance indexes of §4.4, eqs. (52)–(54), plus funnel statistics.

CT   convergence time: the first sample time from which |e1| ≤ 1e-6 deg holds for at least
     10 consecutive samples; ``None`` ("not converged") if that never happens in the horizon.
TS   settling time (ours, not the paper's): the time from which |e1| ≤ tol holds to the end of
     the run (at least 10 samples), for tol = 1e-3, 1e-4 and 1e-6 deg; ``None`` if it is
     outside at the end (the time of its last sample outside is reported: the settling time is
     later than that). Unlike CT it sees every later command change, and a trajectory that
     merely passes through zero does not count.
AV   μe = (1/n)·Σ|e1(i)|                     (eq. 52), deg
SD   σe = sqrt((1/n)·Σ(|e1(i)| − μe)²)       (eq. 53), deg (population form, as printed)
ACC  Q = ∫u² dt                              (eq. 54), deg²·s with u in deg (held over each
     sample, so the integral is Σu²·h exactly); also reported in rad²·s (× (π/180)²).

e1 = x1c − x1 is the true tracking error at the samples t_k = k·h, k = 0 … n−1. Times are
sample indices times h, rounded to 1e-12 s (1279 samples of 1 ms are 1.279 s, not
1.2790000000000001). For LADRC-PPC runs, max|e1|/ρ(t) and the samples (and time) with
|e1| ≥ ρ(t) are funnel violations.

:class:`MetricAccumulator` updates these online, so a vectorised Monte Carlo never stores
time series; :func:`metrics_from_trace` runs the same accumulator over recorded arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..units import RAD2_PER_DEG2

__all__ = ["CT_DEFINITION", "CT_HOLD_SAMPLES", "CT_LOOSE_TOLERANCE_DEG", "CT_TOLERANCE_DEG",
           "SETTLE_TOLERANCES_DEG", "MetricAccumulator", "Metrics", "ScalarMetricAccumulator",
           "metrics_from_trace", "sample_time", "settle_key"]

CT_TOLERANCE_DEG = 1e-6
#: A second, looser CT (|e1| ≤ 1e-3 deg) is reported beside the paper's: on the full 6-DOF
#: the slowly changing path-curvature disturbance keeps |e1| above 1e-6 deg for many seconds.
CT_LOOSE_TOLERANCE_DEG = 1e-3
CT_HOLD_SAMPLES = 10
#: Settling tolerances (deg): |e1| ≤ tol from the settling time to the end of the run.
SETTLE_TOLERANCES_DEG = (1e-3, 1e-4, 1e-6)
#: The paper's CT, §4.4 (1), as recorded in result files.
CT_DEFINITION = ("first sample time t_c from which |e1| <= 1e-6 deg holds for at least 10 "
                 "consecutive samples (Ming & Wang 2020, §4.4 (1)); null if not reached")
#: "Last sample outside" of a tolerance that was not followed (results: None, None).
UNKNOWN = -2
_TIGHT = 1e-4  # the middle settling tolerance (the scalar loop tests it only when |e1| > 1e-6)
assert SETTLE_TOLERANCES_DEG == (CT_LOOSE_TOLERANCE_DEG, _TIGHT, CT_TOLERANCE_DEG)


def settle_key(tol: float) -> str:
    """The result-file key of the settling time at ``tol`` deg (1e-4 → 'settle_1e-4_s')."""
    return f"settle_{tol:.0e}".replace("e-0", "e-") + "_s"


def sample_time(k, h: float):
    """k·h for sample indices k (NaN stays NaN), without float noise (rounded to 1e-12 s)."""
    return np.round(np.asarray(k, float) * h, 12)


@dataclass(frozen=True)
class Metrics:
    """Indexes of one run (floats) or of a batch (arrays, NaN = not converged for CT)."""

    ct_s: object
    av_deg: object
    sd_deg: object
    acc_deg2_s: object
    max_e_over_rho: object = None
    funnel_violation_samples: object = None
    clamp_samples: object = None
    h: float = 1e-3
    ct_loose_s: object = None
    yield_samples: object = None
    settle_s: object = None
    #: settling at 1e-4 and 1e-6 deg (NaN/None: not settled), and the time of the last sample
    #: outside each tolerance (NaN/None: never outside)
    settle_1e4_s: object = None
    settle_1e6_s: object = None
    last_out_1e3_s: object = None
    last_out_1e4_s: object = None
    last_out_1e6_s: object = None

    @property
    def acc_rad2_s(self):
        return self.acc_deg2_s * RAD2_PER_DEG2

    def run(self, i: int) -> Metrics:
        """The metrics of run i of a batch, as plain floats/ints (CT None if not converged; AV,
        SD and max |e1|/ρ None for a run with no sample inside the envelope)."""
        def pick(x, cast=float):
            return None if x is None else cast(np.asarray(x).reshape(-1)[i])
        def real(x):  # NaN: None
            t = pick(x)
            return None if t is None or math.isnan(t) else t

        return Metrics(
            ct_s=real(self.ct_s), ct_loose_s=real(self.ct_loose_s), settle_s=real(self.settle_s),
            av_deg=real(self.av_deg), sd_deg=real(self.sd_deg),
            acc_deg2_s=pick(self.acc_deg2_s), max_e_over_rho=real(self.max_e_over_rho),
            funnel_violation_samples=pick(self.funnel_violation_samples, int),
            clamp_samples=pick(self.clamp_samples, int),
            yield_samples=pick(self.yield_samples, int), h=self.h,
            settle_1e4_s=real(self.settle_1e4_s), settle_1e6_s=real(self.settle_1e6_s),
            last_out_1e3_s=real(self.last_out_1e3_s), last_out_1e4_s=real(self.last_out_1e4_s),
            last_out_1e6_s=real(self.last_out_1e6_s))

    def settle_at(self, tol: float):
        """(settling time, last sample outside) at one of :data:`SETTLE_TOLERANCES_DEG`."""
        i = SETTLE_TOLERANCES_DEG.index(tol)
        return ((self.settle_s, self.settle_1e4_s, self.settle_1e6_s)[i],
                (self.last_out_1e3_s, self.last_out_1e4_s, self.last_out_1e6_s)[i])

    def to_dict(self) -> dict:
        """JSON-ready dict of one run; ``ct_s`` is null and ``converged`` false if not converged.

        ``ct_1e-3_s`` is a first entry (|e1| may leave again); ``settle_<tol>_s`` holds to the
        end, ``last_out_<tol>_s`` is the last sample outside (a not-settled run settles, if
        ever, after it).
        """
        m = self.run(0) if np.ndim(self.av_deg) else self
        d = {"ct_s": m.ct_s, "converged": m.ct_s is not None, "ct_1e-3_s": m.ct_loose_s,
             "settle_1e-3_s": m.settle_s}
        for tol in SETTLE_TOLERANCES_DEG:
            settle, last = m.settle_at(tol)
            d[settle_key(tol)] = settle
            d[settle_key(tol).replace("settle_", "last_out_")] = last
        d |= {"av_deg": m.av_deg, "sd_deg": m.sd_deg, "acc_deg2_s": m.acc_deg2_s,
              "acc_rad2_s": m.acc_rad2_s}
        if m.funnel_violation_samples is not None:
            d |= {"max_e_over_rho": m.max_e_over_rho,
                  "funnel_violation_samples": m.funnel_violation_samples,
                  "funnel_violation_time_s": m.funnel_violation_samples * m.h,
                  "lambda_clamp_samples": m.clamp_samples,
                  "funnel_yield_samples": m.yield_samples}
        return d


class MetricAccumulator:
    """Online CT/AV/SD/ACC (and funnel statistics) over the samples of n_runs runs."""

    def __init__(self, n_runs: int, h: float, funnel: bool = False) -> None:
        self.h, self.funnel, self.n = h, funnel, 0
        z = np.zeros(n_runs)
        self.sum_abs, self.sum_sq, self.sum_u2 = z.copy(), z.copy(), z.copy()
        self.ct, self.ct_loose = np.full(n_runs, np.nan), np.full(n_runs, np.nan)
        self.max_ratio, self.violations = z.copy(), np.zeros(n_runs, dtype=int)
        self.skipped = np.zeros(n_runs, dtype=int)  # samples of runs that had left the envelope
        self.last_out = np.full(n_runs, -1)  # last sample with |e1| > the loose tolerance
        self.last_out4 = np.full(n_runs, -1)  # ... > 1e-4 deg
        self.last_out6 = np.full(n_runs, -1)  # ... > 1e-6 deg
        self._a, self._x = z.copy(), z.copy()  # work arrays
        self._out = np.zeros(n_runs, dtype=bool)

    def add(self, e, u, rho=None, active=None) -> None:
        """Add sample k = self.n: tracking error e (deg), control u (deg), funnel ρ (deg).

        ``active`` (bool per run, default all): runs marked False (diverged) skip the sample,
        so their indexes cover only the samples before they left the envelope; a run once
        inactive stays so.
        """
        if active is not None and not np.all(active):
            self._add_masked(e, u, rho, np.asarray(active, bool))
            return
        a, x, out = np.abs(e, out=self._a), self._x, self._out
        self.sum_abs += a
        self.sum_sq += np.multiply(a, a, out=x)
        self.sum_u2 += np.multiply(u, u, out=x)
        for last, tol in ((self.last_out, CT_LOOSE_TOLERANCE_DEG), (self.last_out4, _TIGHT),
                          (self.last_out6, CT_TOLERANCE_DEG)):
            np.logical_not(np.less_equal(a, tol, out=out), out=out)  # outside (NaN too)
            np.copyto(last, self.n, where=out)
        self._convergence(self.last_out, self.ct_loose)
        self._convergence(self.last_out6, self.ct)
        if self.funnel and rho is not None:
            ratio = np.divide(a, rho, out=x)
            np.maximum(self.max_ratio, ratio, out=self.max_ratio)
            self.violations += ratio >= 1.0
        self.n += 1

    def _add_masked(self, e, u, rho, active) -> None:
        a = np.where(active, np.abs(e), 0.0)
        uu = np.where(active, u, 0.0)
        self.sum_abs += a
        self.sum_sq += a * a
        self.sum_u2 += uu * uu
        for last, tol in ((self.last_out, CT_LOOSE_TOLERANCE_DEG), (self.last_out4, _TIGHT),
                          (self.last_out6, CT_TOLERANCE_DEG)):
            np.copyto(last, self.n, where=~(a <= tol) & active)
        self._convergence(self.last_out, self.ct_loose, active)
        self._convergence(self.last_out6, self.ct, active)
        if self.funnel and rho is not None:
            ratio = np.where(active, a / rho, 0.0)
            self.max_ratio = np.maximum(self.max_ratio, ratio)
            self.violations += ratio >= 1.0
        self.skipped += ~active
        self.n += 1

    def _convergence(self, last_out, ct, active=None) -> None:
        """Set CT (in place) where this sample completes CT_HOLD_SAMPLES samples inside the
        tolerance, i.e. the last sample outside it was CT_HOLD_SAMPLES samples ago."""
        hit = last_out == self.n - CT_HOLD_SAMPLES
        if not hit.any():  # most samples: no hold completes
            return
        hit &= np.isnan(ct)
        if active is not None:
            hit &= active
        if hit.any():
            ct[hit] = sample_time(self.n - CT_HOLD_SAMPLES + 1, self.h)

    def result(self, clamp_samples=None, yield_samples=None) -> Metrics:
        """The indexes so far; the funnel counters come from the controller (λ clamps, yields)."""
        counted = self.n - self.skipped
        n = np.maximum(counted, 1) if np.any(self.skipped) else max(self.n, 1)
        # no sample inside the envelope (a run that starts outside it): no mean, no maximum
        none = np.broadcast_to(counted <= 0, np.shape(self.sum_abs))
        av = np.where(none, np.nan, self.sum_abs / n)
        sd = np.where(none, np.nan, np.sqrt(np.maximum(self.sum_sq / n - av * av, 0.0)))
        kw = {}
        if self.funnel:
            kw = {"max_e_over_rho": np.where(none, np.nan, self.max_ratio),
                  "funnel_violation_samples": self.violations,
                  "clamp_samples": np.zeros_like(self.violations) if clamp_samples is None
                  else np.asarray(clamp_samples),
                  "yield_samples": np.zeros_like(self.violations) if yield_samples is None
                  else np.asarray(yield_samples)}
        # settled: inside from last_out + 1 to the end, for at least CT_HOLD_SAMPLES samples;
        # a run that left the envelope has no end state to settle in
        settle, last = [], []
        for out in (self.last_out, self.last_out4, self.last_out6):  # 1e-3, 1e-4, 1e-6 deg
            settled = ((out <= self.n - 1 - CT_HOLD_SAMPLES) & (self.skipped == 0)
                       & (out != UNKNOWN))
            settle.append(np.where(settled, sample_time(out + 1, self.h), np.nan))
            last.append(np.where(out >= 0, sample_time(out, self.h), np.nan))
        return Metrics(ct_s=self.ct.copy(), av_deg=av, sd_deg=sd, acc_deg2_s=self.sum_u2 * self.h,
                       h=self.h, ct_loose_s=self.ct_loose.copy(), settle_s=settle[0],
                       settle_1e4_s=settle[1], settle_1e6_s=settle[2], last_out_1e3_s=last[0],
                       last_out_1e4_s=last[1], last_out_1e6_s=last[2], **kw)


class ScalarMetricAccumulator(MetricAccumulator):
    """The same accumulator for one run on Python floats (the single-run fast path).

    Same operations in the same order as the array version, so the results are bit-identical
    (tested); about 20× cheaper per sample than NumPy on length-1 arrays.
    """

    def __init__(self, h: float, funnel: bool = False) -> None:
        self.h, self.funnel, self.n = h, funnel, 0
        self._abs = self._sq = self._u2 = self._max_ratio = 0.0
        self._len = self._len_loose = self._violations = self._skipped = 0
        self._last_out = self._last_out4 = self._last_out6 = -1
        self._ct = self._ct_loose = math.nan

    def add(self, e, u, rho=None) -> None:
        a = abs(e)
        self._abs += a
        self._sq += a * a
        self._u2 += u * u
        if a <= CT_TOLERANCE_DEG:
            self._len += 1
            if self._len == CT_HOLD_SAMPLES and self._ct != self._ct:  # NaN: not yet converged
                self._ct = float(sample_time(self.n - CT_HOLD_SAMPLES + 1, self.h))
        else:
            self._len = 0
            self._last_out6 = self.n
            if a > _TIGHT:
                self._last_out4 = self.n
        if a <= CT_LOOSE_TOLERANCE_DEG:
            self._len_loose += 1
            if self._len_loose == CT_HOLD_SAMPLES and self._ct_loose != self._ct_loose:
                self._ct_loose = float(sample_time(self.n - CT_HOLD_SAMPLES + 1, self.h))
        else:
            self._len_loose = 0
            self._last_out = self.n
        if self.funnel and rho is not None:
            ratio = a / rho
            if ratio > self._max_ratio:
                self._max_ratio = ratio
            if ratio >= 1.0:
                self._violations += 1
        self.n += 1

    def skip(self) -> None:
        """A sample outside the envelope: counted, kept out of the indexes (as ``active``)."""
        self._skipped += 1
        self.n += 1

    @classmethod
    def from_totals(cls, h: float, *, funnel: bool, n: int, skipped: int, sum_abs: float,
                    sum_sq: float, sum_u2: float, ct_at: int, ct_loose_at: int,
                    last_out_loose: int, max_ratio: float = 0.0, violations: int = 0,
                    last_out_tight: int = UNKNOWN) -> ScalarMetricAccumulator:
        """The accumulator after ``n`` samples (``skipped`` of them outside the envelope) from
        totals accumulated elsewhere (the ladrc-metrics JSBSim system): the sums, the sample
        index at which each CT hold was completed (−1: never) and the last sample outside the
        loose (1e-3°) and the CT (1e-6°) tolerance (−1: none). The system does not follow
        1e-4°: its settling time is unknown (None, and so is its last sample outside)."""
        acc = cls(h, funnel=funnel)
        acc.n, acc._skipped = n, skipped
        acc._abs, acc._sq, acc._u2 = sum_abs, sum_sq, sum_u2
        acc._ct = (float(sample_time(ct_at - CT_HOLD_SAMPLES + 1, h)) if ct_at >= 0
                   else math.nan)
        acc._ct_loose = (float(sample_time(ct_loose_at - CT_HOLD_SAMPLES + 1, h))
                         if ct_loose_at >= 0 else math.nan)
        acc._last_out, acc._max_ratio, acc._violations = last_out_loose, max_ratio, violations
        acc._last_out4, acc._last_out6 = UNKNOWN, last_out_tight
        return acc

    def result(self, clamp_samples=None, yield_samples=None) -> Metrics:
        one = np.ones(1)
        self.sum_abs, self.sum_sq, self.sum_u2 = self._abs * one, self._sq * one, self._u2 * one
        self.ct, self.ct_loose = self._ct * one, self._ct_loose * one
        self.max_ratio = self._max_ratio * one
        self.violations = np.full(1, self._violations)
        self.skipped = np.full(1, self._skipped)
        self.last_out = np.full(1, self._last_out)
        self.last_out4 = np.full(1, self._last_out4)
        self.last_out6 = np.full(1, self._last_out6)
        return super().result(clamp_samples, yield_samples)


def metrics_from_trace(e, u, h: float, rho=None) -> Metrics:
    """Metrics of recorded traces, arrays of shape (n_samples,) or (n_samples, n_runs)."""
    e, u = np.asarray(e, float), np.asarray(u, float)
    e2 = e.reshape(e.shape[0], -1)
    acc = MetricAccumulator(e2.shape[1], h, funnel=rho is not None)
    u2 = np.broadcast_to(u.reshape(u.shape[0], -1), e2.shape)
    r2 = None if rho is None else np.broadcast_to(
        np.asarray(rho, float).reshape(len(e2), -1), e2.shape)
    for k in range(e2.shape[0]):
        acc.add(e2[k], u2[k], None if r2 is None else r2[k])
    return acc.result()
