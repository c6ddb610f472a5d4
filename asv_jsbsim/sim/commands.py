"""Pitch-command profiles x1c(t) (deg, relative to the operating point).

Each profile is a small frozen pydantic model (so scenario files validate it, strictly and
within sane bounds) with a pure ``sample(t)`` that evaluates the command at an array of
sample times.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["MAX_ANGLE_DEG", "MAX_TIME_S", "Command", "Doublet", "Piecewise", "Ramp", "Sine",
           "Step"]

#: Bounds of command values and times (a pitch command beyond ±90° or a time beyond the
#: longest allowed run is a typo).
MAX_ANGLE_DEG = 90.0
MAX_TIME_S = 600.0

Angle = Annotated[float, Field(ge=-MAX_ANGLE_DEG, le=MAX_ANGLE_DEG, allow_inf_nan=False)]
Time = Annotated[float, Field(ge=0, le=MAX_TIME_S, allow_inf_nan=False)]
Duration = Annotated[float, Field(gt=0, le=MAX_TIME_S, allow_inf_nan=False)]


class _Profile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    @property
    def continuous(self) -> bool:
        """The command moves every sample (no steps): LADRC-PPC's funnel restart at a command
        step does not apply to it."""
        return False

    def sample(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class Step(_Profile):
    """x1c = amplitude for t ≥ start (the paper's constant command, Cases 1–3)."""

    kind: Literal["step"] = Field("step", description="the command profile")
    amplitude_deg: Angle = Field(1.0, description="step size (deg)")
    start_s: Time = Field(0.0, description="time of the step (s)")

    def sample(self, t):
        return np.where(np.asarray(t) >= self.start_s - 1e-12, self.amplitude_deg, 0.0)


class Doublet(_Profile):
    """+amplitude for ``width_s``, then −amplitude for ``width_s``, then 0."""

    kind: Literal["doublet"] = Field("doublet", description="the command profile")
    amplitude_deg: Angle = Field(1.0, description="amplitude of each half (deg)")
    start_s: Time = Field(0.0, description="start (s)")
    width_s: Duration = Field(1.0, description="width of each half (s)")

    def sample(self, t):
        t = np.asarray(t) + 1e-12
        a, t0, w = self.amplitude_deg, self.start_s, self.width_s
        return np.where((t >= t0) & (t < t0 + w), a,
                        np.where((t >= t0 + w) & (t < t0 + 2 * w), -a, 0.0))


class Ramp(_Profile):
    """Slope ``rate_deg_s`` from ``start_s`` to ``end_s``, then held."""

    kind: Literal["ramp"] = Field("ramp", description="the command profile")
    rate_deg_s: Annotated[float, Field(ge=-1000, le=1000, allow_inf_nan=False)] = Field(
        1.0, description="slope (deg/s)")
    start_s: Time = Field(0.0, description="start of the ramp (s)")
    end_s: Duration = Field(1.0, description="end of the ramp (s); held afterwards")

    @model_validator(mode="after")
    def _order(self):
        if self.end_s <= self.start_s:
            raise ValueError("end_s must be after start_s")
        if abs(self.rate_deg_s) * (self.end_s - self.start_s) > MAX_ANGLE_DEG:
            raise ValueError(f"the ramp ends beyond ±{MAX_ANGLE_DEG:g} deg")
        return self

    @property
    def continuous(self) -> bool:
        return True

    def sample(self, t):
        t = np.clip(np.asarray(t, float), self.start_s, self.end_s)
        return self.rate_deg_s * (t - self.start_s)


class Sine(_Profile):
    """amplitude·sin(2π·f·(t − start)) + offset for t ≥ start."""

    kind: Literal["sine"] = Field("sine", description="the command profile")
    amplitude_deg: Angle = Field(0.5, description="amplitude (deg)")
    frequency_hz: Annotated[float, Field(gt=0, le=1000, allow_inf_nan=False)] = Field(
        0.5, description="frequency (Hz)")
    offset_deg: Angle = Field(0.0, description="offset (deg)")
    start_s: Time = Field(0.0, description="start (s); 0 before it")

    @property
    def continuous(self) -> bool:
        return True

    def sample(self, t):
        t = np.asarray(t, float)
        s = self.offset_deg + self.amplitude_deg * np.sin(
            2 * np.pi * self.frequency_hz * (t - self.start_s))
        return np.where(t >= self.start_s, s, 0.0)


class Piecewise(_Profile):
    """Breakpoints (times_s, values_deg), held between them or linearly interpolated."""

    kind: Literal["piecewise"] = Field("piecewise", description="the command profile")
    times_s: list[Time] = Field(min_length=1, max_length=10_000,
                                description="breakpoint times (s), strictly increasing")
    values_deg: list[Angle] = Field(min_length=1, max_length=10_000,
                                    description="command at each breakpoint (deg)")
    interpolation: Literal["hold", "linear"] = Field(
        "hold", description="'hold' each value until the next breakpoint, or 'linear'")

    @model_validator(mode="after")
    def _shape(self):
        if len(self.times_s) != len(self.values_deg):
            raise ValueError("times_s and values_deg must have the same length")
        if any(b <= a for a, b in zip(self.times_s, self.times_s[1:], strict=False)):
            raise ValueError("times_s must be strictly increasing")
        return self

    @property
    def continuous(self) -> bool:
        return self.interpolation == "linear"

    def sample(self, t):
        t = np.asarray(t, float)
        tt, vv = np.asarray(self.times_s), np.asarray(self.values_deg)
        if self.interpolation == "linear":
            return np.interp(t, tt, vv, left=0.0 if tt[0] > 0 else vv[0])
        idx = np.searchsorted(tt, t + 1e-12, side="right") - 1
        return np.where(idx >= 0, vv[np.clip(idx, 0, None)], 0.0)


Command = Annotated[Step | Doublet | Ramp | Sine | Piecewise, Field(discriminator="kind")]
