"""LADRC (eq. 51) and LADRC-PPC (eqs. 12–19) pitch-attitude controllers.

Controllers are plant-agnostic small objects with explicit state. Each sample they receive the
measured pitch angle y = x1 (deg, relative to the operating point), the command r = x1c (deg),
the time t (s) and the elevator that actually acted over the last sample (deg), and return the
elevator command u (deg, relative to the operating point). Values may be Python floats (one run)
or NumPy arrays (one entry per Monte Carlo run).

Gains follow the bandwidth parametrisation: kd = 2ωc and kp from ``kp_rule``:

``"wc2"``      kp = ωc² — LADRC's own gain (eq. 51 with (s + ωc)²). For LADRC-PPC this is the
               choice that reproduces the *shape* of Tables 1–3 (PPC faster than LADRC).
``"printed"``  kp = ρ∞·ωc² — the value printed in §3.2 (after eq. 48). Near λ = 0 it makes
               kp·ε ≈ (ρ∞/ρ(t))·ωc²·e, a *smaller* gain than LADRC's until ρ has shrunk to ρ∞,
               so LADRC-PPC is then not faster than LADRC (measured; see the README).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np

from ..errors import ConfigurationError, FunnelError
from .funnel import DEFAULT_CLAMP_MARGIN, clamp_normalised_error, inverse_transform, ppf
from .leso import Discretisation, make_leso, positive_finite

__all__ = ["LADRC", "LADRCPPC", "MIN_YIELD_LAMBDA", "WIDEN_MARGIN", "ActuatorLimits", "Controller",
           "KpRule"]

KpRule = Literal["wc2", "printed"]

#: With ``widen_rho0`` the funnel starts at ρ0 = max(ρ0, |e0|/0.9): |λ(0)| ≤ 0.9.
WIDEN_MARGIN = 0.9
#: The smallest ``yield_lambda``: a yield restarts the funnel at ρ = |e|/yield_lambda (at most
#: 10 × the error; 1e-12 made it 1e12° and the controller silent).
MIN_YIELD_LAMBDA = 0.1


@dataclass(frozen=True)
class ActuatorLimits:
    """What the fin can deliver, in the controller's u (deviation from the operating point).

    ``u_min``/``u_max``: the travel (deg), None = unlimited; ``rate_deg_s``: the slew rate,
    None = unlimited. A plant reports them (``Plant.actuator_limits``) so that LADRC-PPC can
    tell a saturating command from one the fin merely lags.
    """

    u_min: float | None = None
    u_max: float | None = None
    rate_deg_s: float | None = None


@runtime_checkable
class Controller(Protocol):
    """What the closed loop needs of a controller (it never tests concrete classes).

    ``has_funnel``: the controller keeps a prescribed-performance funnel; the loop then reads
    ``rho`` after each :meth:`update` for the funnel metrics. :meth:`counters` returns the
    controller's event counts for the metrics (``clamp_samples``, ``yield_samples``; may be
    empty).
    """

    name: str
    h: float
    has_funnel: ClassVar[bool]

    def reset(self, y0: Any, r0: Any, t0: float = 0.0) -> None: ...

    def update(self, t: float, y: Any, r: Any, u_applied: Any) -> Any: ...

    def telemetry(self) -> dict: ...

    def counters(self) -> dict: ...

    def describe(self) -> dict: ...


@dataclass
class LADRC:
    """Baseline LADRC, eq. (51): u = (kp(x1c − z1) − kd·z2 − z3)/b0 with kp = ωc², kd = 2ωc.

    ``leso_order``: 3 = the paper's LESO (eq. 10), 4 = :class:`~.leso.LESO4` (z4 ≈ ḟ; the law
    is unchanged, z3 is its better estimate of f). ωo, ωc (and LADRC-PPC's ρ∞, κ) may be
    per-run arrays for a batch (a tuning grid flown as one vectorised run).
    """

    has_funnel: ClassVar[bool] = False

    b0: float
    h: float = 1e-3
    omega_o: float = 40.0
    omega_c: float = 10.0
    discretisation: Discretisation = "zoh"
    name: str = "ladrc"
    leso_order: int = 3

    def __post_init__(self) -> None:
        if not (isinstance(self.b0, int | float) and math.isfinite(self.b0) and self.b0 != 0):
            raise ConfigurationError(f"b0 must be a finite non-zero number (got {self.b0!r})")
        if not positive_finite(self.omega_c):
            raise ConfigurationError(f"omega_c must be finite and > 0 (got {self.omega_c!r})")
        self.kp = self.omega_c**2
        self.kd = 2.0 * self.omega_c
        self.leso = make_leso(self.leso_order, self.omega_o, self.b0, self.h,
                              self.discretisation)
        self._started = False

    #: gains that may hold one value per run of a batch
    PER_RUN: ClassVar[tuple[str, ...]] = ("b0", "omega_o", "omega_c")

    def reset(self, y0, r0, t0: float = 0.0) -> None:
        """Start a run at time t0 from the measured y0 (one per run of a batch) with command
        r0."""
        runs = np.size(y0)
        for name in self.PER_RUN:
            size = np.size(getattr(self, name))
            if size not in (1, runs):
                raise ConfigurationError(f"{name} has {size} per-run values but the plant flies "
                                         f"{runs} run(s)")
        self.leso.reset(y0)
        self._started = False

    def _estimate(self, y, u_applied):
        """(z1, z2, z3) at this sample: the LESO's initial state at the first one, then updated."""
        if self._started:
            return self.leso.update(y, u_applied)
        self._started = True
        return self.leso.z1, self.leso.z2, self.leso.z3

    def update(self, t: float, y, r, u_applied):
        """One sample: update the LESO with (y, applied u) and return the elevator command."""
        z1, z2, z3 = self._estimate(y, u_applied)
        return (self.kp * (r - z1) - self.kd * z2 - z3) / self.b0

    def telemetry(self) -> dict:
        """Controller-internal signals of the last sample, for logging (z4 ≈ ḟ: LESO4 only)."""
        leso = self.leso
        if self.leso_order == 4:
            return {"z1": leso.z1, "z2": leso.z2, "z3": leso.z3, "z4": leso.z4}
        return {"z1": leso.z1, "z2": leso.z2, "z3": leso.z3}

    def counters(self) -> dict:
        """Event counts for the metrics: none for LADRC."""
        return {}

    def describe(self) -> dict:
        return {"controller": self.name, "b0": self.b0, "h_s": self.h, "omega_o": self.omega_o,
                "omega_c": self.omega_c, "kp": self.kp, "kd": self.kd,
                "leso": self.discretisation, "leso_order": self.leso_order}


#: A funnel restarted at this many consecutive samples means a continuous command (refused).
RESTARTS_IN_A_ROW = 3


@dataclass
class LADRCPPC(LADRC):
    """LADRC with prescribed performance, eqs. (12)–(19).

    λ = (x1c − z1)/ρ(t) (eqs. 12–13), ε = atanh(λ) (eq. 15), u = (kp·ε − kd·z2 − z3)/b0 (eq. 19),
    ρ(t) = (ρ0 − ρ∞)e^{−κ(t − t_f)} + ρ∞ (eq. 14) with t_f the funnel start.

    Funnel edge: λ is clamped to ±(1 − ``clamp_margin``) so ε stays finite; clamped samples are
    counted in ``clamp_count``. ``restart_on_step``: when the command jumps by more than
    ``step_threshold`` (deg) the funnel restarts at the jump (the paper's funnel is defined for
    one constant command from t = 0). ``widen_rho0``: instead of rejecting an initial error
    outside ρ0, widen ρ0 to |e0|/0.9 and record it in ``rho0_used``. ``yield_on_saturation``
    (not in the paper): while the commands exceed the fin's ``limits`` (travel or slew rate,
    :class:`ActuatorLimits` in u coordinates, from the plant) for
    ``saturation_samples`` samples in a row and |λ| > ``yield_lambda``, the funnel restarts at
    the current error (``_maybe_yield``); counted in ``yield_count``. Without it a saturated
    fin meets an unbounded barrier gain. Without ``limits`` nothing is known to saturate.
    """

    has_funnel: ClassVar[bool] = True
    PER_RUN: ClassVar[tuple[str, ...]] = ("b0", "omega_o", "omega_c", "rho0", "rho_inf", "kappa")

    rho0: float = 1.5
    rho_inf: float = 0.05
    kappa: float = 5.0
    kp_rule: KpRule = "wc2"
    clamp_margin: float = DEFAULT_CLAMP_MARGIN
    restart_on_step: bool = True
    step_threshold: float = 1e-9
    widen_rho0: bool = False
    yield_on_saturation: bool = True
    yield_lambda: float = 0.9
    saturation_samples: int = 1
    limits: ActuatorLimits | None = None
    name: str = "ladrc_ppc"
    rho0_used: object = field(default=None, init=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (positive_finite(self.rho0) and positive_finite(self.rho_inf)
                and positive_finite(self.kappa) and np.all(np.greater(self.rho0, self.rho_inf))):
            raise ConfigurationError(
                "the funnel needs finite rho0 > rho_inf > 0 and kappa > 0 (eq. 14)")
        for name in ("clamp_margin", "yield_lambda", "step_threshold"):
            if not isinstance(getattr(self, name), int | float):
                raise ConfigurationError(f"{name} must be a number (got {getattr(self, name)!r})")
        if not 0 < self.clamp_margin < 1:
            raise ConfigurationError("clamp_margin must be in (0, 1)")
        if not MIN_YIELD_LAMBDA <= self.yield_lambda < 1 - self.clamp_margin:
            raise ConfigurationError(  # the yield restarts at ρ = |e|/yield_lambda
                f"yield_lambda must be in [{MIN_YIELD_LAMBDA:g}, 1 - clamp_margin)")
        if not (math.isfinite(self.step_threshold) and self.step_threshold >= 0):
            raise ConfigurationError(f"step_threshold must be finite and >= 0 (got "
                                     f"{self.step_threshold})")
        if not (isinstance(self.saturation_samples, int) and self.saturation_samples >= 1):
            raise ConfigurationError("saturation_samples must be an integer >= 1")
        if self.kp_rule == "printed":
            self.kp = self.rho_inf * self.omega_c**2
        elif self.kp_rule != "wc2":
            raise ConfigurationError(
                f"unknown kp_rule {self.kp_rule!r} (use 'wc2' or 'printed')")

    def reset(self, y0, r0, t0: float = 0.0) -> None:
        super().reset(y0, r0, t0)
        e0 = abs(r0 - y0)
        self._rho0 = self.rho0_used = self._check_inside(e0, self.rho0)
        self._t_funnel = t0 + 0.0 * e0
        self._r_prev = r0
        self._restarts_in_a_row = 0
        self.clamp_count = np.zeros(np.shape(e0), dtype=int) if np.ndim(e0) else 0
        self.yield_count = 0 * self.clamp_count
        self._u_prev = self._u_prev2 = 0.0 * e0
        self._sat_run = 0 * self.clamp_count
        self.rho = self._rho0
        self.lam = (r0 - y0) / self._rho0

    def _check_inside(self, err0, rho0: float, when: str = "initial"):
        """Reject (or, if asked, widen ρ0 for) an initial error outside the funnel (|λ| < 1).
        Runs whose state is no longer finite (left the envelope) are not judged."""
        worst = float(np.max(np.where(np.isfinite(err0), err0, 0.0)))
        if worst < rho0 * (1.0 - self.clamp_margin) and not (
                self.widen_rho0 and worst >= rho0 * WIDEN_MARGIN):
            return rho0 + 0.0 * err0
        if not self.widen_rho0:
            raise FunnelError(
                f"{when} tracking error |x1c - x1| = {worst:.6g} deg is not inside the funnel "
                f"rho0 = {rho0:g} deg (eq. 14 needs |e(0)| < rho0); raise rho0 or set widen_rho0"
            )
        return np.maximum(rho0, err0 / WIDEN_MARGIN)

    def update(self, t: float, y, r, u_applied):
        z1, z2, z3 = self._estimate(y, u_applied)
        if self.restart_on_step and (r != self._r_prev if type(r) is float
                                     else bool(np.not_equal(r, self._r_prev).any())):
            self._maybe_restart(t, r, z1)  # (NaN != NaN: a NaN command is judged there)
        else:
            self._restarts_in_a_row = 0
        self._r_prev = r
        rho = ppf(t - self._t_funnel, self._rho0, self.rho_inf, self.kappa)
        lam_raw = (r - z1) / rho
        lim = self.limits
        if self.yield_on_saturation and lim is not None and (
                lim.u_min is not None or lim.u_max is not None or lim.rate_deg_s is not None):
            rho, lam_raw = self._maybe_yield(t, r, z1, rho, lam_raw)  # (an ideal fin never)
        lam, clamped = clamp_normalised_error(lam_raw, self.clamp_margin)
        self.clamp_count = self.clamp_count + clamped
        self.rho, self.lam = rho, lam_raw
        eps = inverse_transform(lam)
        u = (self.kp * eps - self.kd * z2 - z3) / self.b0
        self._u_prev, self._u_prev2 = u, self._u_prev
        return u

    def _maybe_yield(self, t, r, z1, rho, lam):
        """Anti-windup of the funnel: while the fin cannot deliver the commands (travel or rate
        limit) and |λ| > ``yield_lambda``, restart the funnel at ρ0' = |x1c − z1|/λ_y.

        Without it, the barrier gain kp/(ρ(1 − λ²)) grows without bound at the edge the
        saturated fin cannot hold, and with a rate-limited fin the loop falls into a bang-bang
        limit cycle (measured on JSBSim). The funnel then decays again from ρ0' at κ.
        """
        saturated = self._saturation()
        if isinstance(lam, float):
            if not (saturated and abs(lam) > self.yield_lambda):
                return rho, lam
            self.yield_count += 1
            self._t_funnel, self._rho0 = t, abs(r - z1) / self.yield_lambda
            return self._rho0, math.copysign(self.yield_lambda, lam)
        mask = saturated & (np.abs(lam) > self.yield_lambda)
        if not np.any(mask):
            return rho, lam
        self.yield_count = self.yield_count + mask
        self._t_funnel = np.where(mask, t, self._t_funnel)
        self._rho0 = np.where(mask, np.abs(r - z1) / self.yield_lambda, self._rho0)
        return (np.where(mask, self._rho0, rho),
                np.where(mask, np.copysign(self.yield_lambda, lam), lam))

    def _saturation(self):
        """True where the last ``saturation_samples`` commands were each beyond the fin's travel
        or moved faster than its slew rate: the fin could not deliver them (a lag alone is not
        saturation). Uses the commands only, so the plant's latency does not matter."""
        lim, u, du = self.limits, self._u_prev, self._u_prev - self._u_prev2
        scalar = isinstance(u, float)
        beyond = False if scalar else np.zeros(np.shape(u), dtype=bool)
        if lim.u_min is not None:
            beyond = beyond | (u < lim.u_min)
        if lim.u_max is not None:
            beyond = beyond | (u > lim.u_max)
        if lim.rate_deg_s is not None:
            beyond = beyond | (abs(du) > lim.rate_deg_s * self.h * (1 + 1e-9))
        if scalar:
            self._sat_run = self._sat_run + 1 if beyond else 0
            return self._sat_run >= self.saturation_samples
        self._sat_run = np.where(beyond, self._sat_run + 1, 0)
        return self._sat_run >= self.saturation_samples

    def _maybe_restart(self, t, r, z1) -> None:
        jump = abs(r - self._r_prev)
        scalar = isinstance(jump, float)
        mask = jump > self.step_threshold
        moved = bool(mask) if scalar else bool(np.any(mask))
        self._restarts_in_a_row = self._restarts_in_a_row + 1 if moved else 0
        if self._restarts_in_a_row >= RESTARTS_IN_A_ROW:
            raise ConfigurationError(
                f"the command moved at {RESTARTS_IN_A_ROW} samples in a row (t = {t:.6g} s): a "
                "continuous command would restart the funnel at every sample, so it would never "
                "shrink; use restart_on_step=False for it")
        if scalar:
            if moved:
                self._t_funnel = t
                self._rho0 = self._check_inside(abs(r - z1), self.rho0,
                                                f"the command step at t = {t:.6g} s: the")
            return
        if moved:
            self._t_funnel = np.where(mask, t, self._t_funnel)
            new_rho0 = self._check_inside(np.where(mask, np.abs(r - z1), 0.0), self.rho0,
                                          f"the command step at t = {t:.6g} s: the")
            self._rho0 = np.where(mask, new_rho0, self._rho0)

    def funnel(self, t):
        """ρ(t) of this controller's nominal funnel from t = 0 (for plots)."""
        return ppf(t, self.rho0, self.rho_inf, self.kappa)

    def telemetry(self) -> dict:
        return {**super().telemetry(), "rho": self.rho, "lambda": self.lam}

    def counters(self) -> dict:
        """λ clamps and funnel yields so far (per run for a batch)."""
        return {"clamp_samples": self.clamp_count, "yield_samples": self.yield_count}

    def describe(self) -> dict:
        return {**super().describe(), "rho0": self.rho0, "rho_inf": self.rho_inf,
                "kappa": self.kappa, "kp_rule": self.kp_rule, "clamp_margin": self.clamp_margin,
                "restart_on_step": self.restart_on_step, "widen_rho0": self.widen_rho0,
                "yield_on_saturation": self.yield_on_saturation,
                "yield_lambda": self.yield_lambda, "saturation_samples": self.saturation_samples,
                "limits": None if self.limits is None else dataclasses.asdict(self.limits)}
