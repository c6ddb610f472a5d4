"""Plants whose elevator command acts late: whole samples, or a finer grid of the sample."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError
from .base import Plant, PlantWrapper, Sample

__all__ = ["FineInputDelay", "FractionalInputDelay", "InputDelay"]


class InputDelay(PlantWrapper):
    """``plant`` with its command delayed by ``samples`` samples (models transport latency).

    Validation uses it to give the reduced model the outside loop's one-frame latency on
    JSBSim when JSBSim's dt equals the sample period.
    """

    def __init__(self, plant: Plant, samples: int = 1) -> None:
        super().__init__(plant)
        self.samples = int(samples)
        self._queue: list = []

    def reset(self) -> Sample:
        self._queue = [0.0] * self.samples
        return self.plant.reset()

    def step(self, u: object) -> Sample:
        self._queue.append(u)
        return self.plant.step(self._queue.pop(0))

    def describe(self) -> dict:
        return self.plant.describe() | {"input_delay_samples": self.samples}


class FineInputDelay(PlantWrapper):
    """An input delay on a grid ``substeps`` times finer than the sample period.

    ``plant`` runs at h/substeps; each :meth:`step` holds the controller's u for one sample h
    (``substeps`` inner steps) and feeds the inner plant the command of ``delay`` inner steps
    earlier (an int, or one per run of a batch; zero before t = 0). The sample reports as
    ``u_applied`` the mean of the inner steps' applied elevator, as a plant with substeps does.
    """

    def __init__(self, plant: Plant, substeps: int, delay) -> None:
        super().__init__(plant)
        self.substeps = int(substeps)
        self.h = plant.h * self.substeps
        d = np.asarray(delay)
        if plant.n_runs == 1 and d.size == 1:
            d = d.reshape(())
        if d.dtype.kind not in "iu" or np.any(d < 0):
            raise ConfigurationError("the fine input delay is a whole number >= 0 of steps")
        if d.ndim and d.shape != (plant.n_runs,):
            raise ConfigurationError(f"one delay per run needed ({plant.n_runs})")
        self.delay = d
        self._length = int(np.max(d)) + 1

    def reset(self) -> Sample:
        n = self.plant.n_runs
        self._buffer = np.zeros((self._length, n)) if n > 1 else [0.0] * self._length
        self._j = 0
        return self.plant.reset()

    def step(self, u) -> Sample:
        buf, length, batch = self._buffer, self._length, self.plant.n_runs > 1
        cols = np.arange(self.plant.n_runs) if batch else None
        applied = 0.0
        for _ in range(self.substeps):
            slot = self._j % length
            buf[slot] = u
            back = (self._j - self.delay) % length
            s = self.plant.step(buf[back, cols] if batch else buf[int(back)])
            applied = applied + s.u_applied
            self._j += 1
        s.u_applied = applied / self.substeps
        s.t = self._j // self.substeps * self.h
        return s

    def describe(self) -> dict:
        return self.plant.describe() | {
            "h_s": self.h, "inner_h_s": self.plant.h, "delay_substeps": self.substeps,
            "input_delay_s": self.delay * self.plant.h}


class FractionalInputDelay(PlantWrapper):
    """``plant`` with its command delayed by ``delay_s`` (any delay ≥ 0; a float or one per run).

    With τ = m·h + τ' (0 ≤ τ' < h) the plant is driven over sample k by u[k−m−1] for τ' and by
    u[k−m] for the rest of the sample (zero before t = 0), exactly; ``plant`` must offer
    ``step_split`` (the reduced model does).
    """

    def __init__(self, plant: Plant, delay_s) -> None:
        super().__init__(plant)
        if not hasattr(plant, "step_split"):
            raise ConfigurationError("a fractional input delay needs a plant with step_split "
                                     "(the reduced model); use whole samples or a finer grid")
        tau = np.asarray(delay_s, float)
        if plant.n_runs == 1 and tau.size == 1:
            tau = tau.reshape(())
        if not (np.all(np.isfinite(tau)) and np.all(tau >= 0)):
            raise ConfigurationError("the input delay must be finite and >= 0")
        if tau.ndim and tau.shape != (plant.n_runs,):
            raise ConfigurationError(f"one delay per run needed ({plant.n_runs})")
        whole = np.floor(tau / self.h + 1e-9)
        self.samples = whole.astype(int)
        self.split = np.clip(tau - whole * self.h, 0.0, self.h)
        if not tau.ndim:
            self.samples, self.split = int(self.samples), float(self.split)
        self.delay_s = tau
        self._length = int(np.max(self.samples)) + 2
        #: whole samples only: one ordinary step (no split), as :class:`InputDelay`
        self._whole = bool(np.all(self.split == 0.0))

    def reset(self) -> Sample:
        n = self.plant.n_runs
        self._buffer = np.zeros((self._length, n)) if n > 1 else [0.0] * self._length
        self._cols = np.arange(n)
        self._k = 0
        return self.plant.reset()

    def step(self, u) -> Sample:
        buf, length, k = self._buffer, self._length, self._k
        buf[k % length] = u
        late, early = (k - self.samples) % length, (k - self.samples - 1) % length
        if self.plant.n_runs > 1:
            cols = self._cols
            u_late = buf[late, cols]
            u_early = None if self._whole else buf[early, cols]
        else:
            u_late, u_early = buf[int(late)], buf[int(early)]
        self._k = k + 1
        if self._whole:
            return self.plant.step(u_late)
        return self.plant.step_split(u_early, u_late, self.split)

    def describe(self) -> dict:
        return self.plant.describe() | {"input_delay_s": self.delay_s}
