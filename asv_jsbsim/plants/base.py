"""The plant interface that the reduced model and the JSBSim aircraft both implement.

A plant advances one controller sample period h per :meth:`Plant.step`. Angles are degrees and
relative to the plant's operating point (the paper's variables): ``theta`` is x1 = ϑ − ϑ_op,
``u`` is the elevator deviation δ − δ_op. Values are floats for one run, or arrays of shape
(n_runs,) for a vectorised batch of runs. :class:`PlantWrapper` is the base of plants that
change one aspect of another (sensor, input delay), as Gymnasium's wrappers do.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..control.controllers import ActuatorLimits
from ..errors import ConfigurationError, UnknownPerturbationError

__all__ = ["PERTURBATIONS", "Plant", "PlantWrapper", "Sample", "check_perturbation"]

#: Perturbations every plant understands (names used by scenario events and dispersions).
#: Scales are multiplicative factors on the nominal value; the disturbance is the paper's Δ2
#: (deg/s², eq. 55) and the gust a vertical wind (m/s, positive up, raises α).
PERTURBATIONS: dict[str, float] = {
    "m0_scale": 1.0,
    "m_alpha_scale": 1.0,
    "m_alpha2_scale": 1.0,
    "m_delta_scale": 1.0,
    "rho_scale": 1.0,
    "jz_scale": 1.0,
    "qdot_disturbance_deg_s2": 0.0,
    "gust_vertical_mps": 0.0,
}


@dataclass(slots=True)
class Sample:
    """What the controller and the logger see at one sample time t_k.

    ``mach`` and ``altitude_m`` are None for plants that hold them constant (the reduced
    model). ``status`` is set by a plant that cannot go on (e.g. JSBSim stopped); the loop
    then ends the run with that status. ``extras`` must have the same keys at every sample.
    ``measured`` is what a sensor reports of ``theta`` (None: the controller sees ``theta``);
    the metrics always use the true ``theta``.
    """

    t: float
    theta: Any  # x1, pitch angle relative to the operating point (deg)
    q: Any  # x2, pitch rate (deg/s)
    alpha: Any  # angle of attack, absolute (deg)
    u_applied: Any  # elevator deviation that drove the plant over [t_{k-1}, t_k] (deg)
    extras: dict[str, Any] = field(default_factory=dict)  # plant-specific channels
    mach: Any = None
    altitude_m: Any = None
    status: str | None = None
    measured: Any = None  # sensor output for the controller (deg), None = theta


@runtime_checkable
class Plant(Protocol):
    """A pitch channel closed by an outside controller."""

    h: float  #: controller sample period (s)
    n_runs: int  #: runs advanced together
    b0: float  #: nominal control effectiveness b (deg/s² per deg, eq. 4) for the controller

    def reset(self) -> Sample:
        """Start (or restart) the run(s) and return the sample at t = 0."""
        ...

    def step(self, u) -> Sample:
        """Hold the elevator command ``u`` (deg) for one period h; return the next sample."""
        ...

    def set_perturbation(self, name: str, value) -> None:
        """Change one of :data:`PERTURBATIONS` from now on."""
        ...

    def describe(self) -> dict:
        """Every parameter that defines this plant, for result files."""
        ...

    def actuator_limits(self) -> ActuatorLimits:
        """The fin's travel and rate in u coordinates (may be unlimited). Optional: without it
        LADRC-PPC knows of no saturation (``scenario.build.build_controller``)."""
        ...


class PlantWrapper:
    """A plant that forwards everything to ``plant``; subclasses override one hook.

    ``unwrapped`` is the innermost plant; attributes not defined here (trim point, vehicle,
    ...) are read from the wrapped plant.
    """

    def __init__(self, plant: Plant) -> None:
        self.plant = plant
        self.h, self.n_runs, self.b0 = plant.h, plant.n_runs, plant.b0

    @property
    def unwrapped(self) -> Plant:
        p = self.plant
        return p.unwrapped if isinstance(p, PlantWrapper) else p

    def reset(self) -> Sample:
        return self.plant.reset()

    def step(self, u) -> Sample:
        return self.plant.step(u)

    def set_perturbation(self, name: str, value) -> None:
        self.plant.set_perturbation(name, value)

    def describe(self) -> dict:
        return self.plant.describe()

    def actuator_limits(self) -> ActuatorLimits:
        limits = getattr(self.plant, "actuator_limits", None)
        return limits() if limits is not None else ActuatorLimits()

    @property
    def record_extras(self) -> bool:
        """Forwarded to the wrapped plant (the loop switches extras off when not recording)."""
        return getattr(self.plant, "record_extras", True)

    @record_extras.setter
    def record_extras(self, value: bool) -> None:
        if hasattr(self.plant, "record_extras"):
            self.plant.record_extras = value

    def __getattr__(self, name: str):  # trim point, vehicle, ... of the wrapped plant
        if name == "plant":  # not yet set (unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.plant, name)


def check_perturbation(name: str, value=None) -> None:
    """Raise a clear error for an unknown perturbation name, or a value (one or one per run)
    that is not finite."""
    if name not in PERTURBATIONS:
        known = ", ".join(sorted(PERTURBATIONS))
        raise UnknownPerturbationError(f"unknown perturbation {name!r}; known: {known}")
    if value is not None:
        try:
            finite = bool(np.all(np.isfinite(np.asarray(value, float))))
        except (TypeError, ValueError):
            finite = False
        if not finite:
            raise ConfigurationError(f"perturbation {name} = {value!r}: expected finite numbers")
