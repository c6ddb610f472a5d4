"""The sane flight envelope: a run that leaves it (or turns non-finite) has diverged."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigurationError
from ..plants.base import Sample

__all__ = ["DEFAULT_ENVELOPE", "Envelope"]


@dataclass(frozen=True)
class Envelope:
    """Limits of a run; θ and q are relative to the operating point, α is absolute. Mach and
    altitude are checked only for plants that report them (JSBSim)."""

    max_abs_theta_deg: float = 60.0
    max_abs_q_deg_s: float = 1000.0
    max_abs_alpha_deg: float = 30.0
    mach_range: tuple[float, float] = (0.5, 10.0)
    altitude_range_m: tuple[float, float] = (0.0, 40_000.0)

    def __post_init__(self) -> None:
        for name in ("max_abs_theta_deg", "max_abs_q_deg_s", "max_abs_alpha_deg"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigurationError(f"envelope {name} = {v!r}: expected a finite limit > 0")
        for name in ("mach_range", "altitude_range_m"):
            v = getattr(self, name)
            if not (len(v) == 2 and all(isinstance(x, int | float) and math.isfinite(x)
                                        for x in v) and v[0] < v[1]):
                raise ConfigurationError(f"envelope {name} = {v!r}: expected (low, high), "
                                         "finite, low < high")

    def violation(self, s: Sample) -> str | None:
        """Why the single-run sample ``s`` is outside the envelope, or None if it is inside."""
        checks = [("theta", s.theta, -self.max_abs_theta_deg, self.max_abs_theta_deg, "deg"),
                  ("q", s.q, -self.max_abs_q_deg_s, self.max_abs_q_deg_s, "deg/s"),
                  ("alpha", s.alpha, -self.max_abs_alpha_deg, self.max_abs_alpha_deg, "deg")]
        if s.mach is not None:
            checks.append(("Mach", s.mach, *self.mach_range, ""))
        if s.altitude_m is not None:
            checks.append(("altitude", s.altitude_m, *self.altitude_range_m, "m"))
        for name, value, lo, hi, unit in checks:
            v = float(value)
            if not math.isfinite(v):
                return f"non-finite {name}"
            if not lo < v < hi:
                return f"{name} = {v:.4g}{' ' + unit if unit else ''} outside ({lo:g}, {hi:g})"
        return None


DEFAULT_ENVELOPE = Envelope()
