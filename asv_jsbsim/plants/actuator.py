"""Elevator actuator: first-order lag, rate limit and position limit.

The same structure as the aircraft's JSBSim ``<actuator>`` (lag c1/(s + c1), ``rate_limit``,
``clipto``), so the reduced model and JSBSim see comparable elevators. ``None`` for a field
means "no such limit"; :data:`IDEAL` is the paper's ideal elevator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["IDEAL", "Actuator"]


@dataclass(frozen=True)
class Actuator:
    bandwidth_rad_s: float | None = None  #: lag corner c1; None = no lag
    rate_limit_deg_s: float | None = None
    limit_deg: float | None = None  #: |δ| ≤ limit on the absolute deflection

    @property
    def ideal(self) -> bool:
        return self.bandwidth_rad_s is None and self.rate_limit_deg_s is None

    def advance(self, delta, command, dt: float):
        """Absolute deflection after dt with the command held (deg).

        The lag is integrated exactly over dt, then the increment is rate-limited, then the
        position is clipped: the order of JSBSim's actuator (lag, rate limit, clip).
        """
        scalar = isinstance(delta, float) and isinstance(command, float)
        step = command - delta if scalar else np.asarray(command, float) - delta
        if self.bandwidth_rad_s is not None:
            keep = (math.exp(-self.bandwidth_rad_s * dt) if isinstance(dt, float | int)
                    else np.exp(-self.bandwidth_rad_s * dt))  # dt per run: a split sample
            step = step * (1.0 - keep)
        if self.rate_limit_deg_s is not None:
            step = _clip(step, -self.rate_limit_deg_s * dt, self.rate_limit_deg_s * dt)
        return self.clip(delta + step)

    def clip(self, delta):
        if self.limit_deg is None:
            return delta
        return _clip(delta, -self.limit_deg, self.limit_deg)


def _clip(x, lo: float, hi: float):
    """np.clip, without NumPy for a Python float (clipping rounds nothing: identical results)."""
    if isinstance(x, float):
        return lo if x < lo else hi if x > hi else x
    return np.clip(x, lo, hi)


IDEAL = Actuator()
