"""Linear extended state observer, eqs. (10)–(11), in discrete time at the sample period h.

Two discretisations are offered (the paper gives only the continuous eq. 10):

``"zoh"`` (default)
    The exact zero-order-hold model of the observer's integrator chain with a *current*
    correction (Miklosovic, Radke & Gao, ACC 2006): predict with the exact discrete chain
    Ad = exp(A·h), Bd, then correct with the newest measurement y[k]. The gains place all three
    error poles exactly at exp(−ωo·h), the image of the paper's triple pole −ωo, for any h; and
    the control law at sample k uses y[k] (no extra sample of delay).
``"euler"``
    Forward Euler of eq. (10): z[k] = z[k−1] + h·(ż from z[k−1], y[k−1], u[k−1]). It is what
    a literal implementation of the paper does; its error poles are at 1 − ωo·h (stable only for
    ωo·h < 2, accurate for ωo·h ≪ 1).

Both converge to eq. (10) as h → 0 (tested). States: z1 ≈ x1, z2 ≈ x2, z3 ≈ f (eq. 4).
Values may be Python floats (one run) or NumPy arrays (one entry per Monte Carlo run).

:class:`LESO4` (ours, not the paper's) extends the state by z4 ≈ ḟ: f is modelled as a ramp
instead of a constant, so a drifting f is tracked without the third-order lag ≈ 3ḟ/ωo
(the "generalised" ESO of the ADRC literature). Same two discretisations, quadruple pole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import ConfigurationError

__all__ = ["LESO", "LESO4", "Discretisation", "current_observer_gains", "current_observer_gains4",
           "make_leso", "observer_gains", "observer_gains4", "per_run", "positive_finite"]

Discretisation = Literal["zoh", "euler"]


def positive_finite(x) -> bool:
    """x (a number, or a per-run array of numbers) is finite and > 0 everywhere."""
    a = np.asarray(x)
    if a.dtype.kind not in "iuf":  # not numbers (a string, None, a bool)
        return False
    return bool(a.size and np.all(np.isfinite(a)) and np.all(a > 0))


def per_run(gains, omega_o, *args) -> tuple:
    """``gains(omega_o, *args)``; for per-run ωo (an array: a tuning grid in one batch) each
    run's gains are the scalar function's, so run i equals a single run with ωo[i] bit for bit."""
    if not np.ndim(omega_o):
        return gains(omega_o, *args)
    return tuple(np.array(g) for g in zip(*(gains(float(w), *args) for w in omega_o),
                                            strict=True))


def observer_gains(omega_o: float) -> tuple[float, float, float]:
    """Bandwidth parametrisation β = (3ωo, 3ωo², ωo³) of eq. (11): poles of eq. (21) at −ωo."""
    return 3.0 * omega_o, 3.0 * omega_o**2, omega_o**3


def current_observer_gains(omega_o: float, h: float) -> tuple[float, float, float]:
    """Gains L of the ZOH current observer with all error poles at β = exp(−ωo·h).

    The error obeys e[k] = (I − L·C)·Ad·e[k−1]; with Ad the exact discrete integrator chain, the
    characteristic polynomial is (z − β)³ for L = [1 − β³, 3(1 − β)²(1 + β)/(2h), (1 − β)³/h²].
    """
    beta = math.exp(-omega_o * h)
    return (
        1.0 - beta**3,
        1.5 * (1.0 - beta) ** 2 * (1.0 + beta) / h,
        (1.0 - beta) ** 3 / h**2,
    )


@dataclass
class LESO:
    """Third-order LESO for ẋ1 = x2, ẋ2 = f + b0·u (eqs. 3, 10) with explicit state."""

    omega_o: float
    b0: float
    h: float
    discretisation: Discretisation = "zoh"

    def __post_init__(self) -> None:
        if not (positive_finite(self.omega_o) and positive_finite(self.h)):
            raise ConfigurationError(
                f"LESO needs finite omega_o > 0 and h > 0 (got {self.omega_o}, {self.h})")
        if self.discretisation not in ("zoh", "euler"):
            raise ConfigurationError(f"unknown LESO discretisation {self.discretisation!r}")
        if self.discretisation == "euler" and np.any(np.multiply(self.omega_o, self.h) >= 2.0):
            raise ConfigurationError(
                f"forward-Euler LESO is unstable for omega_o*h >= 2 (here {self.omega_o * self.h})"
            )
        self.beta = per_run(observer_gains, self.omega_o)
        self.gains = per_run(current_observer_gains, self.omega_o, self.h)
        self.z1 = self.z2 = self.z3 = 0.0
        self._y_prev = 0.0

    def reset(self, y0, z2=0.0, z3=0.0) -> None:
        """Start at z = (y0, z2, z3); the paper's runs start from rest with z3 = 0."""
        self.z1 = y0 * 1.0
        self.z2 = z2 + 0.0 * y0
        self.z3 = z3 + 0.0 * y0
        self._y_prev = y0 * 1.0

    def update(self, y, u_applied):
        """Advance from sample k−1 to k and return (z1, z2, z3) at k.

        ``u_applied`` is the input that actually drove the plant over [t_{k−1}, t_k] (the elevator
        after actuator limits), so the observer does not wind up when the actuator saturates.
        """
        h, bu = self.h, self.b0 * u_applied
        z1, z2, z3 = self.z1, self.z2, self.z3
        if self.discretisation == "zoh":
            # predict with the exact chain, then correct with the newest measurement
            w = z3 + bu
            p1 = z1 + h * z2 + 0.5 * h * h * w
            p2 = z2 + h * w
            err = y - p1
            l1, l2, l3 = self.gains
            self.z1, self.z2, self.z3 = p1 + l1 * err, p2 + l2 * err, z3 + l3 * err
        else:
            b1, b2, b3 = self.beta
            err = self._y_prev - z1
            self.z1 = z1 + h * (z2 + b1 * err)
            self.z2 = z2 + h * (z3 + b2 * err + bu)
            self.z3 = z3 + h * (b3 * err)
        self._y_prev = y
        return self.z1, self.z2, self.z3


def observer_gains4(omega_o: float) -> tuple[float, float, float, float]:
    """β = (4ωo, 6ωo², 4ωo³, ωo⁴): the fourth-order error matrix has (s + ωo)⁴."""
    return 4.0 * omega_o, 6.0 * omega_o**2, 4.0 * omega_o**3, omega_o**4


def current_observer_gains4(omega_o: float, h: float) -> tuple[float, float, float, float]:
    """Gains of the fourth-order ZOH current observer with all error poles at β = exp(−ωo·h).

    With the exact chain Ad (x1, x2, f, ḟ), det(zI − (I − L·C)·Ad) = (z − β)⁴ for
    L = [1 − β⁴, (1 − β)²(11β² + 14β + 11)/(6h), 2(1 − β)³(1 + β)/h², (1 − β)⁴/h³].
    """
    beta = math.exp(-omega_o * h)
    return (
        1.0 - beta**4,
        (1.0 - beta) ** 2 * (11.0 * beta**2 + 14.0 * beta + 11.0) / (6.0 * h),
        2.0 * (1.0 - beta) ** 3 * (1.0 + beta) / h**2,
        (1.0 - beta) ** 4 / h**3,
    )


@dataclass
class LESO4(LESO):
    """Fourth-order LESO: ẋ1 = x2, ẋ2 = f + b0·u, ḟ = x4, ẋ4 = 0 (states z1 … z4).

    With z4 frozen at 0 and the third-order gains its equations are exactly :class:`LESO`'s
    (tested bit for bit); :meth:`update` returns (z1, z2, z3) like the third-order observer.
    """

    def __post_init__(self) -> None:
        super().__post_init__()  # checks ωo, h (Euler: I + h·M has the eigenvalue 1 − ωo·h)
        self.beta = per_run(observer_gains4, self.omega_o)
        self.gains = per_run(current_observer_gains4, self.omega_o, self.h)
        self.z4 = 0.0

    def reset(self, y0, z2=0.0, z3=0.0, z4=0.0) -> None:
        super().reset(y0, z2, z3)
        self.z4 = z4 + 0.0 * y0

    def update(self, y, u_applied):
        h, bu = self.h, self.b0 * u_applied
        z1, z2, z3, z4 = self.z1, self.z2, self.z3, self.z4
        if self.discretisation == "zoh":
            hh = 0.5 * h * h
            p1 = z1 + h * z2 + hh * (z3 + bu) + hh * h / 3.0 * z4
            p2 = z2 + h * (z3 + bu) + hh * z4
            p3 = z3 + h * z4
            err = y - p1
            l1, l2, l3, l4 = self.gains
            self.z1, self.z2, self.z3 = p1 + l1 * err, p2 + l2 * err, p3 + l3 * err
            self.z4 = z4 + l4 * err
        else:
            b1, b2, b3, b4 = self.beta
            err = self._y_prev - z1
            self.z1 = z1 + h * (z2 + b1 * err)
            self.z2 = z2 + h * (z3 + b2 * err + bu)
            self.z3 = z3 + h * (z4 + b3 * err)
            self.z4 = z4 + h * (b4 * err)
        self._y_prev = y
        return self.z1, self.z2, self.z3


def make_leso(order: int, omega_o: float, b0: float, h: float,
              discretisation: Discretisation = "zoh") -> LESO:
    """The third-order LESO of eq. (10) (``order`` 3) or :class:`LESO4` (``order`` 4)."""
    if order not in (3, 4):
        raise ConfigurationError(f"LESO order must be 3 or 4 (got {order!r})")
    return (LESO if order == 3 else LESO4)(omega_o, b0, h, discretisation)
