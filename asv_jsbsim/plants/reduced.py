"""Reduced pitch model of the paper, eqs. (1)–(4), vectorised over runs.

    ẋ1 = x2,   ẋ2 = f + b·δ,   α = ϑ − θ (θ = 0),
    f = q̄SL(m0 + mα·α + mα²·α²)/Jz + Δ,   b = q̄SL·mδ/Jz           (eq. 4)

in degrees (α, δ in deg, coefficients per deg as in §4.2, x2 in deg/s). S, L, Jz and the
coefficients are read from the aircraft XML (:mod:`asv_jsbsim.plants.vehicle`); q̄ = ½ρV² from the
1976 standard atmosphere at the flight condition. Perturbations (coefficient, density and
inertia scales, Δ2, vertical gust) are per-run arrays (Python floats for a single run, the fast
path of the closed loop). The plant is integrated with classical
RK4 over ``substeps`` sub-intervals of each controller period, the elevator command held (ZOH).

Operating point: the paper starts at α = 0 with u = δ (``alpha_op_deg = delta_op_deg = 0``).
To compare with JSBSim about its trim, use :func:`about_trim`: x1 and u are then deviations
from the trimmed α and elevator, as the closed loop on JSBSim sees them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.controllers import ActuatorLimits
from ..errors import ConfigurationError
from ..units import DEG
from .actuator import IDEAL, Actuator
from .atmosphere import isa
from .base import PERTURBATIONS, Sample, check_perturbation
from .vehicle import Vehicle

__all__ = ["FlightCondition", "ReducedPitchModel", "about_trim", "control_effectiveness",
           "pitch_gain", "trim_elevator"]


@dataclass(frozen=True)
class FlightCondition:
    """Geometric altitude (m) and true airspeed (m/s) of the flight: finite, speed > 0."""

    altitude_m: float
    speed_mps: float

    def __post_init__(self) -> None:
        h, v = self.altitude_m, self.speed_mps
        if not (isinstance(h, int | float) and isinstance(v, int | float) and math.isfinite(h)
                and math.isfinite(v) and v > 0):
            raise ConfigurationError(f"flight condition: altitude {h!r} m and speed {v!r} m/s "
                                     "must be finite numbers, the speed > 0")

    @property
    def rho(self) -> float:
        return isa(self.altitude_m)[2]

    @property
    def qbar(self) -> float:
        return 0.5 * self.rho * self.speed_mps**2


def pitch_gain(vehicle: Vehicle, condition: FlightCondition) -> float:
    """K = q̄·S·L/Jz·(180/π): angular acceleration (deg/s²) per unit pitching-moment coefficient."""
    return condition.qbar * vehicle.S_m2 * vehicle.L_m / vehicle.Jz_kgm2 * DEG


def control_effectiveness(vehicle: Vehicle, condition: FlightCondition) -> float:
    """b = q̄SL·mδ/Jz of eq. (4), in deg/s² per deg."""
    return pitch_gain(vehicle, condition) * vehicle.m_delta


def trim_elevator(vehicle: Vehicle, alpha_deg: float) -> float:
    """Elevator (deg) that makes eq. (2) zero at α: δ = −(m0 + mα·α + mα²·α²)/mδ."""
    v = vehicle
    return -(v.m0 + v.m_alpha * alpha_deg + v.m_alpha2 * alpha_deg**2) / v.m_delta


class ReducedPitchModel:
    """Eqs. (1)–(4) as a :class:`~asv_jsbsim.plants.base.Plant` for ``n_runs`` runs at once."""

    def __init__(
        self,
        vehicle: Vehicle,
        condition: FlightCondition | None = None,
        *,
        h: float = 1e-3,
        n_runs: int = 1,
        substeps: int = 1,
        alpha_op_deg: float = 0.0,
        delta_op_deg: float = 0.0,
        actuator: Actuator = IDEAL,
        perturbations: dict | None = None,
        theta0_deg=0.0,
        q0_deg_s=0.0,
    ) -> None:
        if not (math.isfinite(h) and h > 0) or substeps < 1 or n_runs < 1:
            raise ConfigurationError("need h > 0, substeps >= 1 and n_runs >= 1")
        self.vehicle = vehicle
        self.condition = condition or FlightCondition(
            vehicle.cruise_altitude_m, vehicle.cruise_speed_mps)
        self.h, self.n_runs, self.substeps = float(h), int(n_runs), int(substeps)
        self.alpha_op, self.delta_op = float(alpha_op_deg), float(delta_op_deg)
        self.actuator = actuator
        self.K = pitch_gain(vehicle, self.condition)
        self.b0 = self.K * vehicle.m_delta
        self._initial = (theta0_deg, q0_deg_s)
        self._nominal = dict(PERTURBATIONS)
        for name, value in (perturbations or {}).items():
            check_perturbation(name, value)
            self._nominal[name] = value
        self.reset()

    # -- Plant interface -------------------------------------------------------------------
    def _per_run(self, value):
        """``value`` as one entry per run: an array of shape (n_runs,), or a Python float for
        a single run (then the whole model runs on floats: same IEEE operations in the same
        order, so bit-identical to that run inside a batch, and ~10× faster than NumPy)."""
        a = np.broadcast_to(np.asarray(value, float), (self.n_runs,)).copy()
        return float(a[0]) if self.n_runs == 1 else a

    def reset(self) -> Sample:
        self.p = {k: self._per_run(v) for k, v in self._nominal.items()}
        self.t = 0.0
        self.x1 = self._per_run(0.0 + np.asarray(self._initial[0], float))
        self.x2 = self._per_run(0.0 + np.asarray(self._initial[1], float))
        self.delta = self._per_run(0.0)  # actuator output, deviation from delta_op
        self._refresh()
        return self._sample(self.delta)

    def set_perturbation(self, name: str, value) -> None:
        check_perturbation(name, value)
        self.p[name] = self._per_run(value)
        self._refresh()

    def _refresh(self) -> None:
        """Terms that change only with the perturbations, computed once, not per RK4 stage."""
        p = self.p
        # NumPy's arctan2 for a single run too (math.atan2 may differ in the last bit)
        self._gust_deg = self._per_run(
            np.degrees(np.arctan2(p["gust_vertical_mps"], self.condition.speed_mps)))
        self._k_true = self.K * p["rho_scale"] / p["jz_scale"]
        self._b_true = self._k_true * self.vehicle.m_delta * p["m_delta_scale"]
        v = self.vehicle  # the perturbed coefficients of eq. (2)
        c0, c1, c2 = (v.m0 * p["m0_scale"], v.m_alpha * p["m_alpha_scale"],
                      v.m_alpha2 * p["m_alpha2_scale"])
        # f of eq. (4) as P0 + x1 (P1 + P2 x1): expanded about α = s + x1 (s = α_op + α_gust)
        # once per perturbation, not per RK4 stage; ẍ1 = f + b(δ_op + δ)
        k, s = self._k_true, self.alpha_op + self._gust_deg
        self._poly = (k * (c0 + c1 * s + c2 * s * s) + p["qdot_disturbance_deg_s2"],
                      k * (c1 + 2.0 * c2 * s), k * c2)
        self._accel0 = self._poly[0] + self._b_true * self.delta_op  # ẍ1 at x1 = δ = 0

    def step(self, u) -> Sample:
        if type(u) is not float and not (self.n_runs > 1 and type(u) is np.ndarray
                                         and u.shape == (self.n_runs,) and u.dtype == np.float64):
            u = self._per_run(u)  # (the command is only read: a batch's array is not copied)
        dt = self.h / self.substeps
        applied = 0.0 if self.n_runs == 1 else np.zeros(self.n_runs)
        for _ in range(self.substeps):
            self._advance_actuator(u, dt)
            applied += self.delta
            self._rk4(dt)
            self.t += dt
        self.t = round(self.t / self.h) * self.h
        return self._sample(applied / self.substeps)

    def step_split(self, u_early, u_late, t_split) -> Sample:
        """One sample with the command switching inside it: ``u_early`` for the first
        ``t_split`` s (0 ≤ t_split ≤ h, a float or one per run), then ``u_late`` — an input
        delay that is not a whole number of samples (:class:`~.delay.FractionalInputDelay`).
        Each part is integrated like :meth:`step` (``substeps`` RK4 steps, actuator first)."""
        applied = 0.0
        for u, span in ((u_early, t_split), (u_late, self.h - t_split)):
            if type(u) is not float and np.shape(u) != (self.n_runs,):
                u = self._per_run(u)
            dt = span / self.substeps
            for _ in range(self.substeps):
                self._advance_actuator(u, dt)
                applied = applied + self.delta * dt
                self._rk4(dt)
        self.t = round((self.t + self.h) / self.h) * self.h
        return self._sample(applied / self.h)

    def actuator_limits(self) -> ActuatorLimits:
        """The actuator's travel (absolute, so shifted by the operating point) and rate."""
        a, op = self.actuator, self.delta_op
        lim = a.limit_deg
        return ActuatorLimits(None if lim is None else -lim - op,
                              None if lim is None else lim - op, a.rate_limit_deg_s)

    def describe(self) -> dict:
        v, c = self.vehicle, self.condition
        return {
            "plant": "reduced",
            "vehicle": v.name, "S_m2": v.S_m2, "L_m": v.L_m, "Jz_kgm2": v.Jz_kgm2,
            "mass_kg": v.mass_kg, "m0": v.m0, "m_alpha_per_deg": v.m_alpha,
            "m_alpha2_per_deg2": v.m_alpha2, "m_delta_per_deg": v.m_delta,
            "altitude_m": c.altitude_m, "speed_mps": c.speed_mps, "rho_kg_m3": c.rho,
            "qbar_pa": c.qbar, "qbar_S_L_over_Jz_per_s2": self.K / DEG,
            "b_deg_s2_per_deg": self.b0, "h_s": self.h, "substeps": self.substeps,
            "integrator": "rk4", "alpha_op_deg": self.alpha_op, "delta_op_deg": self.delta_op,
            "actuator": {"bandwidth_rad_s": self.actuator.bandwidth_rad_s,
                         "rate_limit_deg_s": self.actuator.rate_limit_deg_s,
                         "limit_deg": self.actuator.limit_deg},
        }

    # -- dynamics ----------------------------------------------------------------------------
    def alpha(self, x1):
        """α = α_op + x1 − θ + α_gust, θ = 0 (eq. 1); the gust adds atan(w/V)."""
        return self.alpha_op + x1 + self._gust_deg

    def total_disturbance_true(self, x1):
        """f of eq. (4) with the true (perturbed) coefficients, deg/s²."""
        p0, p1, p2 = self._poly
        return p0 + x1 * (p1 + p2 * x1)

    def b_true(self):
        return self._b_true

    def _accel(self, x1, delta):
        """ẍ1 = f(x1) + b(δ_op + δ) (eqs. 3–4, true coefficients)."""
        _, p1, p2 = self._poly
        return self._accel0 + x1 * (p1 + p2 * x1) + self._b_true * delta

    def _rk4(self, dt: float) -> None:
        x1, x2 = self.x1, self.x2
        _, p1, p2 = self._poly
        c = self._accel0 + self._b_true * self.delta  # δ holds over the step
        h2 = 0.5 * dt
        k1x, k1v = x2, c + x1 * (p1 + p2 * x1)
        y = x1 + h2 * k1x
        k2x, k2v = x2 + h2 * k1v, c + y * (p1 + p2 * y)
        y = x1 + h2 * k2x
        k3x, k3v = x2 + h2 * k2v, c + y * (p1 + p2 * y)
        y = x1 + dt * k3x
        k4x, k4v = x2 + dt * k3v, c + y * (p1 + p2 * y)
        self.x1 = x1 + dt / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
        self.x2 = x2 + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)

    def _advance_actuator(self, u, dt: float) -> None:
        op = self.delta_op
        self.delta = self.actuator.advance(op + self.delta, op + u, dt) - op

    def _sample(self, applied) -> Sample:
        # the f that z3 estimates: ẋ2 − b0·u (eqs. 3–4 with the controller's nominal b0)
        f = self._accel(self.x1, self.delta) - self.b0 * self.delta
        return Sample(
            t=self.t, theta=_own(self.x1), q=_own(self.x2), alpha=self.alpha(self.x1),
            u_applied=_own(applied),
            extras={"f_true": f, "elevator_deg": self.delta_op + self.delta},
        )


def _own(x):
    """A float as it is, an array copied: a sample must not alias the state arrays."""
    return x if isinstance(x, float) else x.copy()


def about_trim(vehicle: Vehicle, alpha_trim_deg: float, **kwargs) -> ReducedPitchModel:
    """The reduced model evaluated about a trimmed α (e.g. JSBSim's trim).

    x1 and u become deviations from α_trim and the Cm = 0 elevator, like the JSBSim plant.
    """
    return ReducedPitchModel(vehicle, alpha_op_deg=alpha_trim_deg,
                             delta_op_deg=trim_elevator(vehicle, alpha_trim_deg), **kwargs)
