"""The plant interface that the reduced model and the JSBSim aircraft both implement.

A plant advances one controller sample period h per :meth:`Plant.step`. Angles are degrees and
relative to the plant's operating point (the paper's variables): ``theta`` is x1 = ϑ − ϑ_op,
``u`` is the elevator deviation δ − δ_op. Values are floats for one run, or arrays of shape
(n_runs,) for a vectorised batch of runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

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


@dataclass(frozen=True)
class Envelope:
    """Sane flight envelope: a run that leaves it (or turns non-finite) has diverged.

    θ and q are relative to the operating point, α is absolute. Mach and altitude are checked
    only for plants that report them (JSBSim).
    """

    max_abs_theta_deg: float = 60.0
    max_abs_q_deg_s: float = 1000.0
    max_abs_alpha_deg: float = 30.0
    mach_range: tuple[float, float] = (0.5, 10.0)
    altitude_range_m: tuple[float, float] = (0.0, 40_000.0)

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
        LADRC-PPC knows of no saturation (``runner.build_controller``)."""
        ...


def check_perturbation(name: str) -> None:
    """Raise a clear error for an unknown perturbation name."""
    if name not in PERTURBATIONS:
        known = ", ".join(sorted(PERTURBATIONS))
        raise KeyError(f"unknown perturbation {name!r}; known: {known}")
