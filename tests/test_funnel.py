"""Prescribed performance function and error transformation, eqs. (6)–(9), (13)–(15)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asv_jsbsim.control.funnel import (
    DEFAULT_CLAMP_MARGIN,
    clamp_normalised_error,
    inverse_transform,
    ppf,
    transform,
)

RHO0, RHO_INF, KAPPA = 1.5, 0.05, 5.0  # §4.3
LAMBDAS = np.concatenate([np.linspace(-0.999999, 0.999999, 401), [0.0, 1e-12, -1e-12, 0.5]])


def eq9(lam: float) -> float:
    """ε = ½[ln(1 + λ) − ln(1 − λ)], eq. (9), computed with log1p (accurate near 0)."""
    return 0.5 * (math.log1p(lam) - math.log1p(-lam))


def eq8(eps: float) -> float:
    """T(ε) = (e^ε − e^−ε)/(e^ε + e^−ε), eq. (8) as printed."""
    return (math.exp(eps) - math.exp(-eps)) / (math.exp(eps) + math.exp(-eps))


def test_inverse_transform_is_eq9():
    for lam in LAMBDAS:
        # atanh and the log form agree to a few ulps of ε (|ε| ≤ 7.3 here)
        assert inverse_transform(float(lam)) == pytest.approx(eq9(float(lam)), rel=1e-12,
                                                              abs=1e-15)


def test_transform_is_eq8():
    for eps in np.linspace(-8.0, 8.0, 161):
        assert transform(float(eps)) == pytest.approx(eq8(float(eps)), rel=1e-13, abs=1e-16)


def test_transform_inverts_inverse_transform():
    lam = LAMBDAS
    back = transform(inverse_transform(lam))
    # T(T⁻¹(λ)) = λ; near |λ| → 1 the conditioning is 1/(1 − λ²) ≈ 5e5 at 1 − 1e-6: ≤ 1e-10
    np.testing.assert_allclose(back, lam, rtol=0, atol=1e-10)
    for x in lam:
        assert transform(inverse_transform(float(x))) == pytest.approx(float(x), abs=1e-10)


def test_transform_properties_of_section_2_2():
    eps = np.linspace(-20.0, 20.0, 2001)
    t = transform(eps)
    assert np.all(np.diff(t) >= 0) and np.all(np.diff(t[900:1100]) > 0)  # increasing
    assert np.all(np.abs(t) <= 1.0)
    assert transform(40.0) == pytest.approx(1.0, abs=1e-15)  # lim ε→+∞ T = 1
    assert transform(-40.0) == pytest.approx(-1.0, abs=1e-15)


def test_ppf_endpoints_and_monotone():
    assert ppf(0.0, RHO0, RHO_INF, KAPPA) == RHO0
    assert ppf(0, RHO0, RHO_INF, KAPPA) == RHO0  # int time
    t = np.linspace(0.0, 10.0, 10001)
    rho = ppf(t, RHO0, RHO_INF, KAPPA)
    assert np.all(np.diff(rho) <= 0)  # non-increasing everywhere in floating point ...
    # ... and strictly decreasing while (ρ0 − ρ∞)e^{−κt} is above rounding of ρ∞ (t ≤ 5 s)
    assert np.all(np.diff(rho[:5001]) < 0)
    assert np.all(rho >= RHO_INF) and np.all(rho[:5001] > RHO_INF)
    # ρ(10 s) − ρ∞ = (ρ0 − ρ∞)e^{−50} ≈ 3e-22: equals ρ∞ to rounding
    assert rho[-1] == pytest.approx(RHO_INF, rel=1e-14)
    # closed form at one time constant: ρ(1/κ) = (ρ0 − ρ∞)/e + ρ∞
    assert ppf(1.0 / KAPPA, RHO0, RHO_INF, KAPPA) == pytest.approx(
        (RHO0 - RHO_INF) / math.e + RHO_INF, rel=1e-15)


def test_ppf_float_and_array_agree():
    t = np.linspace(0.0, 4.0, 4001)
    arr = ppf(t, RHO0, RHO_INF, KAPPA)
    assert isinstance(ppf(0.3, RHO0, RHO_INF, KAPPA), float)
    # bit-identical: a single run (floats) must reproduce its column of a vectorised batch
    assert np.array_equal([ppf(float(x), RHO0, RHO_INF, KAPPA) for x in t], arr)


@pytest.mark.parametrize("lam", [1.0, -1.0, 5.0, -5.0, 1.0 - 1e-7, math.inf, -math.inf])
def test_clamp_keeps_lambda_inside_and_flags(lam):
    hi = 1.0 - DEFAULT_CLAMP_MARGIN
    c, flag = clamp_normalised_error(lam)
    assert flag is True
    assert abs(c) <= hi and math.copysign(1.0, c) == math.copysign(1.0, lam)
    eps = inverse_transform(c)
    assert math.isfinite(eps)
    # |ε| ≤ atanh(1 − δ) ≈ ½·ln(2/δ) = 7.25 for δ = 1e-6 (first-order expansion, error ~δ)
    assert abs(eps) <= 0.5 * math.log(2.0 / DEFAULT_CLAMP_MARGIN) + 1e-6
    ca, fa = clamp_normalised_error(np.array([lam]))
    assert fa.tolist() == [True] and ca.tolist() == [c]
    assert np.all(np.isfinite(inverse_transform(ca)))


@pytest.mark.parametrize("lam", [0.0, 0.5, -0.5, 0.999998, -0.999998])
def test_clamp_leaves_inside_values_alone(lam):
    c, flag = clamp_normalised_error(lam)
    assert flag is False and c == lam


def test_clamp_custom_margin():
    c, flag = clamp_normalised_error(0.95, margin=0.1)
    assert flag is True and c == pytest.approx(0.9, abs=1e-15)
    c, flag = clamp_normalised_error(0.85, margin=0.1)
    assert flag is False and c == 0.85


def test_clamp_float_and_array_give_same_numbers():
    lam = np.array([-5.0, -1.0, -0.99999, -0.3, 0.0, 0.2, 0.9999995, 1.0, 5.0])
    ca, fa = clamp_normalised_error(lam)
    singles = [clamp_normalised_error(float(x)) for x in lam]
    assert ca.tolist() == [c for c, _ in singles]
    assert fa.tolist() == [f for _, f in singles]
    # 0.9999995 > 1 − 1e-6 is outside the default margin
    assert fa.tolist() == [True, True, False, False, False, False, True, True, True]
    ea = inverse_transform(ca)
    es = [inverse_transform(c) for c, _ in singles]
    assert np.array_equal(ea, es)  # bit-identical (single run = its column of a batch)
    assert np.all(np.isfinite(ea))


def test_transform_float_and_array_agree():
    eps = np.linspace(-7.0, 7.0, 141)
    assert np.array_equal(transform(eps), [transform(float(x)) for x in eps])
    lam = np.linspace(-0.999, 0.999, 2001)
    assert np.array_equal(inverse_transform(lam), [inverse_transform(float(x)) for x in lam])
    assert isinstance(transform(0.5), float) and isinstance(inverse_transform(0.5), float)


def test_lambda_on_the_clamp_bound_is_not_clamped():
    """|λ| > 1 − margin is clamped; equal to it is not (scalar and array)."""
    m = 1e-6
    assert clamp_normalised_error(1 - m, m) == (1 - m, False)
    assert clamp_normalised_error(-(1 - m), m) == (-(1 - m), False)
    _, clamped = clamp_normalised_error(np.array([1 - m, -(1 - m)]), m)
    assert not clamped.any()
