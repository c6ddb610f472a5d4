"""Level trim of the point-mass + eq. (2) model, independent of JSBSim, and the check that a
flight condition can be trimmed at all (run before JSBSim is asked to)."""

from __future__ import annotations

import functools
import math

from ..errors import TrimError
from ..units import G0
from .vehicle import Vehicle

__all__ = ["closed_form_trim", "trim_problem"]

#: α range searched by the closed-form trim (deg).
ALPHA_RANGE_DEG = (-2.0, 15.0)


@functools.lru_cache(maxsize=256)  # pure; a Monte Carlo checks the same condition every run
def closed_form_trim(
    vehicle: Vehicle,
    qbar_pa: float,
    weight_n: float | None = None,
    *,
    gravity_mps2: float = G0,
) -> tuple[float, float]:
    """Level trim of the point-mass + eq. (2) model, independent of JSBSim.

    Solves Cm = m0 + m_a a + m_a2 a^2 + m_d d = 0 (eq. 2) together with the force balance
    along and normal to the velocity at gamma = 0, thrust along the body axis:
    T cos a = D and L + T sin a = W, i.e. L + D tan a = W.  Returns (alpha_deg, elevator_deg).
    ``weight_n`` defaults to mass * ``gravity_mps2``.
    """
    v = vehicle
    weight = v.mass_kg * gravity_mps2 if weight_n is None else weight_n
    qs = qbar_pa * v.S_m2

    def elevator(a: float) -> float:
        return -(v.m0 + v.m_alpha * a + v.m_alpha2 * a * a) / v.m_delta

    def residual(a: float) -> float:
        d = elevator(a)
        lift = qs * (v.cl_alpha * a + v.cl_delta * d)
        drag = qs * (v.cd0 + v.cd_alpha2 * a * a)
        return lift + drag * math.tan(math.radians(a)) - weight

    lo, hi = ALPHA_RANGE_DEG
    if residual(lo) * residual(hi) > 0.0:
        raise TrimError(f"no closed-form trim for alpha in [{lo}, {hi}] deg")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if residual(lo) * residual(mid) <= 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-13:
            break
    alpha = 0.5 * (lo + hi)
    return alpha, elevator(alpha)


def trim_problem(vehicle: Vehicle, qbar_pa: float, *, gravity_mps2: float = G0,
                 elevator_limit_deg: float | None = None) -> str | None:
    """Why level flight at dynamic pressure ``qbar_pa`` cannot be trimmed, or None.

    Needs a closed-form trim α in :data:`ALPHA_RANGE_DEG`, an elevator inside the travel (the
    aircraft's, or ``elevator_limit_deg`` when a scenario overrides it) and a thrust
    T = D/cos α between zero and the aircraft's maximum (the throttle JSBSim trims).
    """
    travel = vehicle.elevator_limit_deg if elevator_limit_deg is None else elevator_limit_deg
    try:
        alpha, elevator = closed_form_trim(vehicle, qbar_pa, gravity_mps2=gravity_mps2)
    except TrimError:
        lo, hi = ALPHA_RANGE_DEG
        return (f"no level trim with α in [{lo:g}, {hi:g}] deg at q̄ = {qbar_pa:.4g} Pa "
                "(lift cannot carry the weight: fly faster or lower)")
    if abs(elevator) >= travel:
        return f"the trim elevator {elevator:.3g} deg is beyond the ±{travel:g} deg travel"
    drag = qbar_pa * vehicle.S_m2 * (vehicle.cd0 + vehicle.cd_alpha2 * alpha * alpha)
    thrust = drag / math.cos(math.radians(alpha))
    if not 0.0 < thrust < vehicle.max_thrust_n:
        return (f"level flight needs {thrust / 1000:.4g} kN of thrust, the aircraft has "
                f"{vehicle.max_thrust_n / 1000:.4g} kN (fly slower or higher)")
    return None
