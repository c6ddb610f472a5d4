"""Performance indexes (§4.4, eqs. 52–54) on synthetic signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asv_jsbsim.sim.metrics import (
    CT_HOLD_SAMPLES,
    CT_TOLERANCE_DEG,
    RAD2_PER_DEG2,
    MetricAccumulator,
    metrics_from_trace,
)


def test_paper_constants():
    assert CT_TOLERANCE_DEG == 1e-6  # §4.4 (1): |e1| ≤ 1e-6
    assert CT_HOLD_SAMPLES == 10  # "continues at least 10 sampling periods"
    assert math.isclose(RAD2_PER_DEG2, (math.pi / 180.0) ** 2, rel_tol=1e-15)


def test_av_sd_of_sampled_exponential_match_geometric_series():
    h, n = 0.01, 2000
    t = np.arange(n) * h
    e = np.exp(-t)
    m = metrics_from_trace(e, np.zeros(n), h)
    beta = math.exp(-h)
    av = (1.0 - beta**n) / (n * (1.0 - beta))  # (1/n)·Σ β^k, eq. (52)
    mean_sq = (1.0 - beta ** (2 * n)) / (n * (1.0 - beta**2))  # (1/n)·Σ β^{2k}
    sd = math.sqrt(mean_sq - av * av)  # eq. (53), population form
    # summation of 2000 terms in double precision: relative error ≲ 1e-12
    assert float(m.av_deg[0]) == pytest.approx(av, rel=1e-12)
    assert float(m.sd_deg[0]) == pytest.approx(sd, rel=1e-10)
    # sign does not matter (|e1| in eqs. 52–53)
    m_neg = metrics_from_trace(-e, np.zeros(n), h)
    assert float(m_neg.av_deg[0]) == pytest.approx(av, rel=1e-12)
    assert float(m_neg.sd_deg[0]) == pytest.approx(sd, rel=1e-10)
    # exp(−k·h) ≤ 1e-6 first at k = ceil(ln(1e6)/h) = 1382, and stays below: CT = 13.82 s
    k_first = math.ceil(math.log(1e6) / h)
    assert k_first == 1382
    assert float(m.ct_s[0]) == pytest.approx(k_first * h, rel=1e-12)


def test_sd_against_two_pass_formula_on_random_signal():
    rng = np.random.default_rng(7)
    e = rng.normal(0.05, 0.2, 4000)
    m = metrics_from_trace(e, np.zeros_like(e), 1e-3)
    a = np.abs(e)
    two_pass = math.sqrt(float(np.mean((a - a.mean()) ** 2)))
    # one-pass vs two-pass variance, SD ≈ AV here: agreement to ~1e-12 relative
    assert float(m.sd_deg[0]) == pytest.approx(two_pass, rel=1e-10)
    assert float(m.av_deg[0]) == pytest.approx(float(a.mean()), rel=1e-12)


def test_sd_of_constant_signal_is_zero_to_one_pass_resolution():
    # SD uses the one-pass form sqrt(mean(a²) − mean(a)²): for a constant c the cancellation
    # leaves ≲ sqrt(n·ε)·c = sqrt(4000·2.2e-16)·c ≈ 9.4e-7·c (measured 2.5e-7·c for c = 0.07)
    for c in (0.07, 0.1, 1.0, 3.3):
        m = metrics_from_trace(np.full(4000, c), np.zeros(4000), 1e-3)
        assert float(m.sd_deg[0]) <= 1e-6 * c
        assert float(m.av_deg[0]) == pytest.approx(c, rel=1e-12)


def crafted(n, zero_ranges, h=0.01, big=1.0):
    e = np.full(n, big)
    for a, b in zero_ranges:
        e[a:b] = 0.0
    return metrics_from_trace(e, np.zeros(n), h)


def test_ct_first_sample_of_ten_sample_hold():
    m = crafted(100, [(37, 100)])
    assert float(m.ct_s[0]) == pytest.approx(0.37, rel=1e-12)


def test_ct_ignores_a_dip_shorter_than_ten_samples():
    # zeros at 37..45 (9 samples), out again at 46, then converged from 60 on
    m = crafted(100, [(37, 46), (60, 100)])
    assert float(m.ct_s[0]) == pytest.approx(0.60, rel=1e-12)
    # exactly 10 samples is enough, even if it leaves afterwards (first entry time)
    m = crafted(100, [(20, 30), (60, 100)])
    assert float(m.ct_s[0]) == pytest.approx(0.20, rel=1e-12)


def test_ct_hold_at_the_end_of_the_horizon():
    assert float(crafted(100, [(90, 100)]).ct_s[0]) == pytest.approx(0.90, rel=1e-12)
    assert math.isnan(float(crafted(100, [(91, 100)]).ct_s[0]))  # only 9 samples left


def test_ct_threshold_is_inclusive():
    e = np.full(50, 1e-6)
    assert float(metrics_from_trace(e, np.zeros(50), 1e-3).ct_s[0]) == 0.0  # |e| ≤ 1e-6
    e = np.full(50, 1.0000001e-6)
    assert math.isnan(float(metrics_from_trace(e, np.zeros(50), 1e-3).ct_s[0]))


def test_never_converged_reports_none():
    h, n = 1e-3, 4000
    e = 1e-3 * np.cos(np.arange(n) * h)  # ≥ 1e-6 except near isolated zero crossings
    m = metrics_from_trace(e, np.ones(n), h)
    assert math.isnan(float(m.ct_s[0]))
    d = m.to_dict()
    assert d["ct_s"] is None and d["converged"] is False
    assert m.run(0).ct_s is None
    # a converged one for contrast
    d = crafted(100, [(37, 100)]).to_dict()
    assert d["converged"] is True and d["ct_s"] == pytest.approx(0.37)


def test_acc_of_constant_control_is_c2_T():
    h, n, c = 1e-3, 4000, -1.7
    m = metrics_from_trace(np.zeros(n), np.full(n, c), h)
    t_total = n * h  # each sample holds u for h: ∫u²dt = c²·n·h exactly
    assert float(m.acc_deg2_s[0]) == pytest.approx(c * c * t_total, rel=1e-12)
    assert float(m.acc_rad2_s[0]) == pytest.approx(c * c * t_total * (math.pi / 180) ** 2,
                                                   rel=1e-12)
    d = m.to_dict()
    assert d["acc_deg2_s"] == pytest.approx(c * c * t_total, rel=1e-12)
    assert d["acc_rad2_s"] == pytest.approx(d["acc_deg2_s"] * (math.pi / 180) ** 2, rel=1e-15)


def test_acc_of_linear_control_matches_riemann_sum_closed_form():
    h, n = 1e-3, 1000
    u = np.arange(n) * h  # u_k = k·h held: Σ (kh)²·h = h³·(n−1)n(2n−1)/6
    m = metrics_from_trace(np.zeros(n), u, h)
    assert float(m.acc_deg2_s[0]) == pytest.approx(h**3 * (n - 1) * n * (2 * n - 1) / 6,
                                                   rel=1e-12)


def test_funnel_statistics_on_crafted_signal():
    e = np.array([0.5, -1.0, 1.2, 0.1, -0.45, 0.2])
    rho = np.array([1.0, 1.0, 1.0, 0.2, 0.5, 0.1])
    # |e|/ρ = 0.5, 1.0, 1.2, 0.5, 0.9, 2.0: max 2.0; |e| ≥ ρ at samples 1, 2, 5 → 3
    m = metrics_from_trace(e, np.zeros_like(e), 0.01, rho=rho)
    assert float(m.max_e_over_rho[0]) == pytest.approx(2.0, rel=1e-15)
    assert int(m.funnel_violation_samples[0]) == 3
    d = m.to_dict()
    assert d["funnel_violation_samples"] == 3
    assert d["funnel_violation_time_s"] == pytest.approx(0.03)
    assert d["max_e_over_rho"] == pytest.approx(2.0)
    # without ρ there are no funnel entries
    assert "max_e_over_rho" not in metrics_from_trace(e, np.zeros_like(e), 0.01).to_dict()


def test_accumulator_and_trace_identical_for_batches():
    rng = np.random.default_rng(3)
    n, runs, h = 500, 4, 1e-3
    e = rng.normal(0, 0.1, (n, runs))
    e[300:, 1] = 0.0  # run 1 converges at sample 300
    u = rng.normal(0, 1.0, (n, runs))
    rho = 0.05 + rng.random((n, runs))
    acc = MetricAccumulator(runs, h, funnel=True)
    for k in range(n):
        acc.add(e[k], u[k], rho[k])
    a, b = acc.result(), metrics_from_trace(e, u, h, rho=rho)
    for name in ("ct_s", "av_deg", "sd_deg", "acc_deg2_s", "max_e_over_rho",
                 "funnel_violation_samples"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert float(a.ct_s[1]) == pytest.approx(0.3)
    # each run of the batch equals the single-run trace of its column exactly
    for i in range(runs):
        single = metrics_from_trace(e[:, i], u[:, i], h, rho=rho[:, i]).to_dict()
        assert b.run(i).to_dict() == single


def test_clamp_samples_are_passed_through():
    acc = MetricAccumulator(2, 1e-3, funnel=True)
    acc.add(np.array([0.1, 0.2]), np.array([0.0, 0.0]), np.array([1.0, 1.0]))
    m = acc.result(clamp_samples=np.array([3, 0]))
    assert m.run(0).clamp_samples == 3 and m.run(1).clamp_samples == 0
    assert m.run(0).to_dict()["lambda_clamp_samples"] == 3


# --- settling time (ours): inside 1e-3° from then to the end -------------------------------

def _settle(e, h=1e-3):
    return metrics_from_trace(np.asarray(e, float), np.zeros(len(e)), h).run(0).settle_s


def test_settle_is_the_last_entry_into_the_band_held_to_the_end():
    h = 1e-3
    # in at sample 5, out again at 30 (a later command step), back in at 41 for good
    e = [1.0] * 5 + [0.0] * 25 + [0.5] * 11 + [0.0] * 59
    assert _settle(e) == pytest.approx(41 * h, rel=1e-15)
    m = metrics_from_trace(np.asarray(e), np.zeros(len(e)), h).run(0)
    assert m.ct_loose_s == pytest.approx(5 * h)  # CT is the first convergence, before the step
    # the band is |e1| ≤ 1e-3° inclusive; exactly 10 samples at the end suffice, 9 do not
    assert _settle([1.0] * 10 + [1e-3] * 10) == pytest.approx(10 * h)
    assert _settle([1.0] * 11 + [1e-3] * 9) is None
    assert _settle([0.0] * 50 + [2e-3]) is None  # outside at the end
    assert _settle([0.0] * 50) == 0.0


def test_settle_in_a_batch_and_for_a_run_that_left_the_envelope():
    h = 1e-3
    acc = MetricAccumulator(3, h)
    for k in range(40):
        e = np.array([1.0 if k < 20 else 0.0, 0.0, 1.0 if k < 5 else 0.0])
        acc.add(e, np.zeros(3), active=np.array([True, True, k < 30]))
    m = acc.result()
    assert m.run(0).settle_s == pytest.approx(20 * h)
    assert m.run(1).settle_s == 0.0
    assert m.run(2).settle_s is None  # it left the envelope at sample 30: nothing to settle
    assert m.run(2).to_dict()["settle_1e-3_s"] is None


def test_settle_at_each_tolerance_and_the_last_sample_outside():
    """A staircase down through the tolerances: each settles when the last sample above it
    has passed; the paper's CT (first 10 samples ≤ 1e-6) can come before its settling."""
    h = 1e-3
    e = [1.0] * 10 + [5e-4] * 20 + [5e-5] * 20 + [5e-7] * 15 + [2e-6] + [1e-7] * 34
    d = metrics_from_trace(np.asarray(e), np.zeros(len(e)), h).run(0).to_dict()
    # (times are the decimal sample times: 9 · 0.001 would be 0.009000000000000001)
    assert d["settle_1e-3_s"] == 0.010 and d["last_out_1e-3_s"] == 0.009
    assert d["settle_1e-4_s"] == 0.030 and d["last_out_1e-4_s"] == 0.029
    assert d["settle_1e-6_s"] == 0.066 and d["last_out_1e-6_s"] == 0.065
    assert d["ct_s"] == 0.050  # 15 samples in before the excursion at sample 65
    never = metrics_from_trace(np.full(30, 0.5), np.zeros(30), h).run(0).to_dict()
    assert never["settle_1e-4_s"] is None and never["last_out_1e-4_s"] == 0.029
    always = metrics_from_trace(np.zeros(30), np.zeros(30), h).run(0).to_dict()
    assert always["settle_1e-6_s"] == 0.0 and always["last_out_1e-6_s"] is None


def test_times_are_sample_indices_without_float_noise():
    # 1279 · 0.001 = 1.2790000000000001 in binary floating point; the metrics print 1.279
    assert 1279 * 1e-3 != 1.279
    e = np.r_[np.ones(1279), np.zeros(100)]
    m = metrics_from_trace(e, np.zeros_like(e), 1e-3).run(0)
    assert m.ct_s == 1.279 and m.settle_s == 1.279 and m.ct_loose_s == 1.279
    assert repr(m.to_dict()["settle_1e-6_s"]) == "1.279"


def test_a_run_that_leaves_the_envelope_during_a_hold_gets_no_ct():
    """Run 1 is inside both tolerances from sample 0 but leaves the envelope at sample 5,
    before its 10-sample hold completes: no CT, however long the batch goes on; run 0 (the
    same errors, always inside the envelope) converges at 0."""
    acc = MetricAccumulator(2, 1e-3)
    for k in range(40):
        acc.add(np.zeros(2), np.zeros(2), active=np.array([True, k < 5]))
    m = acc.result()
    assert m.run(0).ct_s == 0.0 and m.run(0).ct_loose_s == 0.0
    assert m.run(1).ct_s is None and m.run(1).ct_loose_s is None
    assert m.run(1).av_deg == 0.0  # its five samples inside


def test_tolerance_and_funnel_boundaries_are_inclusive_as_documented():
    """|e| equal to a tolerance is inside it (1e-6, 1e-4, 1e-3°: no "last sample outside"),
    |e|/ρ equal to 1 is a violation (|e| ≥ ρ), a run outside only at sample 0 has its last
    sample outside at t = 0 (not "none"); the same in the batch and the single-run
    accumulators."""
    from asv_jsbsim.sim.metrics import ScalarMetricAccumulator

    h = 1e-3
    for tol in (1e-6, 1e-4, 1e-3):
        e = np.full(30, tol)
        e[0] = 1.0
        for acc in (MetricAccumulator(1, h, funnel=True), ScalarMetricAccumulator(h, funnel=True)):
            scalar = isinstance(acc, ScalarMetricAccumulator)
            for x in e:
                rho = 1.0 if x == 1.0 else tol  # |e|/ρ = 1 at every sample
                acc.add(float(x), 0.0, rho) if scalar else acc.add(
                    np.array([x]), np.zeros(1), np.array([rho]))
            m = acc.result()
            d = m.to_dict() if scalar else m.run(0).to_dict()
            key = {1e-6: "1e-6", 1e-4: "1e-4", 1e-3: "1e-3"}[tol]
            assert d[f"last_out_{key}_s"] == 0.0, (type(acc).__name__, tol)
            assert d[f"settle_{key}_s"] == pytest.approx(h), (type(acc).__name__, tol)
            assert d["funnel_violation_samples"] == 30  # |e|/ρ = 1 at every sample


def test_a_run_outside_the_envelope_keeps_its_funnel_maximum():
    """A masked (inactive) run with a non-finite ρ adds nothing to its max |e|/ρ."""
    acc = MetricAccumulator(2, 1e-3, funnel=True)
    active = np.array([True, True])
    acc._add_masked(np.array([0.5, 0.5]), np.zeros(2), np.array([1.0, 1.0]), active)
    acc._add_masked(np.array([0.5, np.nan]), np.zeros(2), np.array([1.0, np.nan]),
                    np.array([True, False]))
    np.testing.assert_array_equal(acc.max_ratio, [0.5, 0.5])
