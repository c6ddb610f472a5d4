"""Pitch-attitude sensor between plant and controller: bias, seeded noise, quantisation, delay.

Wraps any :class:`~asv_jsbsim.plant.Plant`; the true ϑ stays in ``Sample.theta`` (metrics
use it), the controller reads ``Sample.extras["theta_measured"]``.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .plant import Plant, Sample


class SensedPlant:
    """``plant`` seen through a sensor: y = Q(ϑ + bias + noise) delayed by ``delay_samples``."""

    def __init__(self, plant: Plant, *, noise_std_deg: float = 0.0, bias_deg: float = 0.0,
                 quantum_deg: float = 0.0, delay_samples: int = 0, seed: int = 0) -> None:
        if noise_std_deg < 0 or quantum_deg < 0 or delay_samples < 0:
            raise ValueError("sensor noise, quantum and delay must be >= 0")
        self.plant = plant
        self.noise, self.bias, self.quantum = noise_std_deg, bias_deg, quantum_deg
        self.delay, self.seed = int(delay_samples), int(seed)
        self.h, self.n_runs, self.b0 = plant.h, plant.n_runs, plant.b0

    def _measure(self, s: Sample) -> Sample:
        y = np.asarray(s.theta, float) + self.bias
        if self.noise > 0:
            y = y + self._rng.normal(0.0, self.noise, np.shape(y))
        if self.quantum > 0:
            y = np.round(y / self.quantum) * self.quantum
        self._buffer.append(y)
        s.extras["theta_measured"] = self._buffer[0]
        return s

    def reset(self) -> Sample:
        self._rng = np.random.default_rng(self.seed)
        s = self.plant.reset()
        self._buffer: deque = deque(maxlen=self.delay + 1)
        # before the first delayed value exists the sensor repeats the first one
        y0 = np.asarray(s.theta, float) + self.bias
        for _ in range(self.delay):
            self._buffer.append(y0)
        return self._measure(s)

    def step(self, u) -> Sample:
        return self._measure(self.plant.step(u))

    def set_perturbation(self, name: str, value) -> None:
        self.plant.set_perturbation(name, value)

    def describe(self) -> dict:
        return {**self.plant.describe(), "sensor": {
            "noise_std_deg": self.noise, "bias_deg": self.bias, "quantum_deg": self.quantum,
            "delay_samples": self.delay, "seed": self.seed}}

    @property
    def record_extras(self) -> bool:
        """Forwarded to the wrapped plant (the loop switches extras off when not recording)."""
        return getattr(self.plant, "record_extras", True)

    @record_extras.setter
    def record_extras(self, value: bool) -> None:
        if hasattr(self.plant, "record_extras"):
            self.plant.record_extras = value

    def __getattr__(self, name):  # trim point, vehicle, ... of the wrapped plant
        return getattr(self.plant, name)
