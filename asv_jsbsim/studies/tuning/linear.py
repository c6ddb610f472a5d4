"""Discrete-time linearisation of the closed loop on the reduced model, with an input delay.

About the final equilibrium (x1 = x1c, λ = 0) the loop is linear: the plant ẋ1 = x2,
ẋ2 = a·x1 + b·δ (a = ∂f/∂x1 of eq. 4 at the final α, b the true control effectiveness), the
LESO of eq. (10) (three or four states, ZOH-current or Euler, as in ``control.leso``), and the
law u = (−kp_eff·z1 − kd·z2 − z3)/b0 of eq. (51) — for LADRC-PPC kp_eff = kp/ρ∞, the slope of
kp·atanh(e/ρ) at λ = 0, ρ = ρ∞ (eq. 19). The plant input is delayed by τ = m·h + τ': over
sample k it is u[k−m−1] for τ' and u[k−m] after; the elevator follows the command exactly
(ideal) or through the first-order lag discretised as the reduced model does (advanced, then
held over each step); the LESO is fed the mean applied elevator of the sample, as the plants
report it. The plant part is the exact ZOH (the simulation integrates it by RK4).

Everything here is written from these equations, not from the simulation code, so that the
delay margin found by simulation can be checked against it.
"""

from __future__ import annotations

import math

import numpy as np

from ...control.leso import (
    current_observer_gains,
    current_observer_gains4,
    observer_gains,
    observer_gains4,
)

__all__ = ["LADDER_S", "LoopModel", "closed_loop_matrix", "linear_delay_margin", "spectral_radius"]


class LoopModel:
    """The numbers that define the linearised loop (one grid point)."""

    def __init__(self, *, a: float, b: float, b0: float, h: float, omega_o: float,
                 omega_c: float, kp_eff: float, leso_order: int = 3,
                 discretisation: str = "zoh", actuator_bandwidth_rad_s: float | None = None):
        self.a, self.b, self.b0, self.h = a, b, b0, h
        self.omega_o, self.kd, self.kp_eff = omega_o, 2.0 * omega_c, kp_eff
        self.order, self.disc = leso_order, discretisation
        self.lag = actuator_bandwidth_rad_s


def _plant_zoh(a: float, b: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH of ẋ = [[0, 1], [a, 0]]·x + [0, b]·δ over dt (series of the exponential)."""
    m = np.zeros((3, 3))
    m[0, 1], m[1, 0], m[1, 2] = 1.0, a, b
    m *= dt
    e, term = np.eye(3), np.eye(3)
    for i in range(1, 30):  # ‖m‖ ≲ 0.1 at the steps used: converged far below 1e-16
        term = term @ m / i
        e = e + term
    return e[:2, :2], e[:2, 2]


def closed_loop_matrix(model: LoopModel, delay_s: float, substeps: int = 1) -> np.ndarray:
    """The one-sample map X[k] → X[k+1] of the linearised loop with an input delay τ.

    X = (x1, x2, δ, z1 … zn, ua, y[k−1], u[k−1] … u[k−m−1]): plant, elevator, LESO, the
    elevator the LESO is fed, the previous measurement (Euler LESO) and the delayed commands;
    τ = m·h + τ'. Each part of the sample (τ' with u[k−m−1], h − τ' with u[k−m]) is split into
    ``substeps`` steps, the elevator advanced at the start of each (as the reduced model).
    """
    md, h, n = model, model.h, model.order
    m = int(np.floor(delay_s / h + 1e-9))
    split = min(max(delay_s - m * h, 0.0), h)
    size = 3 + n + 2 + m + 1
    eye = np.eye(size)
    x = [eye[0], eye[1]]
    d = eye[2]
    z = [eye[3 + i] for i in range(n)]
    ua, y_prev = eye[3 + n], eye[4 + n]
    past = [eye[5 + n + i] for i in range(m + 1)]  # past[i] = u[k−1−i]
    y = x[0]
    if md.disc == "zoh":  # predict with the exact chain, correct with y[k]
        gains = (current_observer_gains if n == 3 else current_observer_gains4)(md.omega_o, h)
        bu = md.b0 * ua
        p = [sum(h**(c - r) / math.factorial(c - r) * z[c] for c in range(r, n)) for r in range(n)]
        p[0] = p[0] + 0.5 * h * h * bu
        p[1] = p[1] + h * bu
        err = y - p[0]
        zn = [p[i] + gains[i] * err for i in range(n)]
    else:  # forward Euler of eq. (10) with y[k−1]
        beta = (observer_gains if n == 3 else observer_gains4)(md.omega_o)
        err = y_prev - z[0]
        nxt = [z[i + 1] if i + 1 < n else 0.0 * err for i in range(n)]
        zn = [z[i] + h * (nxt[i] + beta[i] * err) for i in range(n)]
        zn[1] = zn[1] + h * md.b0 * ua
    u = (-md.kp_eff * zn[0] - md.kd * zn[1] - zn[2]) / md.b0
    cmds = [u, *past]  # cmds[i] = u[k−i]
    acc = 0.0 * ua
    for c, span in ((cmds[m + 1], split), (cmds[m], h - split)):
        if span <= 0.0:
            continue
        dt = span / substeps
        phi, gam = _plant_zoh(md.a, md.b, dt)
        keep = 1.0 if md.lag is None else 1.0 - math.exp(-md.lag * dt)
        for _ in range(substeps):
            d = d + keep * (c - d)
            x = [phi[0, 0] * x[0] + phi[0, 1] * x[1] + gam[0] * d,
                 phi[1, 0] * x[0] + phi[1, 1] * x[1] + gam[1] * d]
            acc = acc + d * dt
    rows = [x[0], x[1], d, *zn, acc / h, y, u, *past[:m]]
    return np.vstack(rows)


def spectral_radius(mat: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(mat))))


#: Delays tried before bisecting (s): the first unstable one brackets the margin.
LADDER_S = (0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3, 8e-3, 16e-3, 32e-3, 64e-3, 128e-3)


def linear_delay_margin(model: LoopModel, *, substeps: int = 1, rel_tol: float = 1e-3,
                        ladder=LADDER_S) -> dict:
    """Largest input delay τ (s) with every closed-loop pole inside the unit circle.

    The first unstable delay of ``ladder`` brackets the margin (stability is not assumed to
    be monotonic beyond it); inside the bracket the crossing of the spectral radius r(τ) = 1
    is found by the Illinois variant of regula falsi to ``rel_tol`` (r is continuous in τ).
    ``margin_s`` is None when the loop is unstable without delay; ``bounded`` is False when no
    ladder delay destabilises it (the margin is then at least the last one).
    """
    def excess(tau: float) -> float:
        return spectral_radius(closed_loop_matrix(model, tau, substeps)) - 1.0

    if excess(0.0) >= 0.0:
        return {"margin_s": None, "bounded": True}
    lo, f_lo = 0.0, excess(0.0)
    hi = f_hi = None
    for tau in ladder:
        f = excess(tau)
        if f >= 0.0:
            hi, f_hi = tau, f
            break
        lo, f_lo = tau, f
    if hi is None:
        return {"margin_s": lo, "bounded": False}
    side = 0
    while hi - lo > rel_tol * max(lo, 1e-4):
        mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        mid = min(max(mid, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))
        f = excess(mid)
        if f < 0.0:
            lo, f_lo = mid, f
            f_hi = f_hi / 2 if side == -1 else f_hi  # Illinois: halve the stale end
            side = -1
        else:
            hi, f_hi = mid, f
            f_lo = f_lo / 2 if side == 1 else f_lo
            side = 1
    return {"margin_s": lo, "bounded": True, "bracket_s": (lo, hi)}
