"""The scenario schema: pydantic models of a scenario file (data only, nothing executed).

Defaults come from the classes they configure (controllers, envelope), not from copies.
Loading, validation messages and the JSON Schema are in :mod:`.load`.
"""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..control.controllers import LADRCPPC as _PPC
from ..plants.base import PERTURBATIONS
from ..sim.commands import Command, Step
from ..sim.envelope import DEFAULT_ENVELOPE

__all__ = ["MAX_DURATION_S", "MAX_RUNS", "ControllerConfig", "Dispersion", "EnvelopeConfig",
           "EventConfig", "MonteCarloConfig", "OutputConfig", "PlantConfig", "Scenario",
           "SensorConfig"]

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
PerturbationName = Literal[tuple(PERTURBATIONS)]  # type: ignore[valid-type]

#: Hard limits that catch typos (a 1e9-run study, a day-long 1 kHz run) before they start.
MAX_DURATION_S = 600.0
MAX_RUNS = 100_000
AIRCRAFT_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PlantConfig(_Model):
    """Which plant, and the flight condition (defaults: the aircraft's cruise reset file)."""

    kind: Literal["reduced", "jsbsim"] = "reduced"
    aircraft: str = "asv"
    altitude_m: Annotated[float, Field(gt=0, le=30_000, allow_inf_nan=False)] | None = None
    speed_mps: Annotated[float, Field(gt=50, le=3000, allow_inf_nan=False)] | None = None
    operating_point: Literal["paper", "trim"] = Field(
        "paper", description="reduced plant: 'paper' = start at α = 0 with u = δ (§4.2); "
        "'trim' = deviations about JSBSim's trimmed α and elevator")
    actuator: Literal["ideal", "aircraft"] = Field(
        "ideal", description="reduced plant: the paper's ideal elevator, or the aircraft XML's "
        "actuator (lag, rate and position limits). JSBSim always uses the aircraft's actuator "
        "unless ablation.ideal_actuator is set")
    elevator_limit_deg: Annotated[float, Field(gt=0, le=45, allow_inf_nan=False)] | None = Field(
        None, description="override the aircraft's |δ| limit (absolute deflection, deg)")
    elevator_rate_limit_deg_s: Positive | None = Field(
        None, description="override the aircraft's elevator rate limit (deg/s)")
    substeps: Annotated[int, Field(ge=1, le=100)] = 1
    jsbsim_dt_s: Positive | None = Field(None, description="JSBSim's dt (default: sample period)")
    speed_hold: bool = True
    flat_earth: bool = False

    @model_validator(mode="after")
    def _overrides(self):
        if self.actuator == "ideal" and self.kind == "reduced" and (
                self.elevator_limit_deg or self.elevator_rate_limit_deg_s):
            raise ValueError("elevator limit overrides need actuator = 'aircraft' "
                             "(the ideal elevator has no limits)")
        return self

    @field_validator("aircraft")
    @classmethod
    def _safe_name(cls, v: str) -> str:
        if not AIRCRAFT_NAME.match(v):
            raise ValueError("aircraft must be a plain folder name under aircraft/ "
                             "(letters, digits, '_' or '-'; no path)")
        return v


class SensorConfig(_Model):
    """Measurement of ϑ seen by the controller (the plant's true ϑ is logged as well)."""

    noise_std_deg: NonNeg = 0.0
    bias_deg: Finite = 0.0
    quantum_deg: NonNeg = 0.0
    delay_samples: Annotated[int, Field(ge=0, le=1000)] = 0
    seed: Annotated[int, Field(ge=0)] = 0


class ControllerConfig(_Model):
    """One controller of the comparison; ``kind`` chooses LADRC (eq. 51) or LADRC-PPC (eq. 19)."""

    kind: Literal["ladrc", "ladrc_ppc"]
    # defaults are the controllers' own (controllers.py), not copies
    omega_o: Positive = _PPC.omega_o
    omega_c: Positive = _PPC.omega_c
    leso: Literal["zoh", "euler"] = _PPC.discretisation
    leso_order: Literal[3, 4] = Field(
        _PPC.leso_order, description="LESO states: 3 = the paper's (ϑ, ωz, f); 4 adds ḟ and "
        "tracks a drifting f without lag (number of states, dimensionless)")
    rho0: Positive = _PPC.rho0
    rho_inf: Positive = _PPC.rho_inf
    kappa: Positive = _PPC.kappa
    kp_rule: Literal["wc2", "printed"] = _PPC.kp_rule
    clamp_margin: Annotated[float, Field(gt=0, lt=0.5)] = _PPC.clamp_margin
    restart_on_step: bool = _PPC.restart_on_step
    widen_rho0: bool = _PPC.widen_rho0
    yield_on_saturation: bool = _PPC.yield_on_saturation
    yield_lambda: Annotated[float, Field(gt=0, lt=0.999)] = _PPC.yield_lambda
    saturation_samples: Annotated[int, Field(ge=1, le=10_000)] = _PPC.saturation_samples

    @model_validator(mode="after")
    def _funnel(self):
        if self.kind == "ladrc_ppc" and not self.rho0 > self.rho_inf:
            raise ValueError("the funnel needs rho0 > rho_inf (eq. 14)")
        if self.yield_lambda >= 1.0 - self.clamp_margin:
            raise ValueError("yield_lambda must be below 1 - clamp_margin")
        return self


class EnvelopeConfig(_Model):
    """Sane flight envelope; a run that leaves it stops with status "diverged at t=…: why"."""

    max_abs_theta_deg: Positive = DEFAULT_ENVELOPE.max_abs_theta_deg
    max_abs_q_deg_s: Positive = DEFAULT_ENVELOPE.max_abs_q_deg_s
    max_abs_alpha_deg: Positive = DEFAULT_ENVELOPE.max_abs_alpha_deg
    mach_range: tuple[NonNeg, Positive] = DEFAULT_ENVELOPE.mach_range
    altitude_range_m: tuple[Finite, Finite] = DEFAULT_ENVELOPE.altitude_range_m

    @model_validator(mode="after")
    def _ranges(self):
        for name in ("mach_range", "altitude_range_m"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name}: the lower bound must be below the upper")
        return self


class EventConfig(_Model):
    """At ``t_s`` set one perturbation to ``value`` (held from then on)."""

    t_s: NonNeg
    set: PerturbationName  # type: ignore[valid-type]
    value: Finite


class Dispersion(_Model):
    """A random factor or offset per Monte Carlo run (see the Monte Carlo docs)."""

    dist: Literal["normal", "uniform"] = "normal"
    mean: Finite = 1.0
    sigma: NonNeg = 0.0
    low: Finite | None = None
    high: Finite | None = None

    @model_validator(mode="after")
    def _bounds(self):
        if self.dist == "uniform" and (self.low is None or self.high is None):
            raise ValueError("a uniform dispersion needs low and high")
        if self.low is not None and self.high is not None and self.low >= self.high:
            raise ValueError("low must be below high")
        return self


class MonteCarloConfig(_Model):
    runs: Annotated[int, Field(ge=1, le=MAX_RUNS)] = 1000
    seed: Annotated[int, Field(ge=0)] = 2020
    dispersions: dict[PerturbationName | Literal["command_scale"], Dispersion] = {}  # type: ignore[valid-type]


class OutputConfig(_Model):
    timeseries: bool = True
    figures: bool = True
    rerun: bool = True


def _default_controllers() -> dict[str, ControllerConfig]:
    return {"ladrc": ControllerConfig(kind="ladrc"),
            "ladrc_ppc": ControllerConfig(kind="ladrc_ppc")}


class Scenario(_Model):
    """A scripted flight scenario (see ``scenarios/*.toml``)."""

    name: Annotated[str, Field(min_length=1, max_length=100)]
    description: str = ""
    duration_s: Annotated[float, Field(gt=0, le=MAX_DURATION_S, allow_inf_nan=False)] = 4.0
    sample_period_s: Annotated[float, Field(ge=1e-5, le=0.1, allow_inf_nan=False)] = 1e-3
    plant: PlantConfig = PlantConfig()
    command: Command = Step()
    perturbations: dict[PerturbationName, Finite] = {}  # type: ignore[valid-type]
    events: list[EventConfig] = []
    sensor: SensorConfig = SensorConfig()
    envelope: EnvelopeConfig = EnvelopeConfig()
    controllers: dict[str, ControllerConfig] = Field(default_factory=_default_controllers)
    monte_carlo: MonteCarloConfig = MonteCarloConfig()
    outputs: OutputConfig = OutputConfig()

    @model_validator(mode="after")
    def _consistent(self):
        problems = []
        if self.duration_s / self.sample_period_s > 5_000_000:
            problems.append("duration_s / sample_period_s exceeds 5e6 samples")
        if not self.controllers:
            problems.append("controllers: at least one controller is needed")
        for name in self.controllers:
            if not re.match(r"^[a-z][a-z0-9_]*$", name):
                problems.append(f"controllers.{name}: names are lower-case letters, digits, _")
        for i, ev in enumerate(self.events):
            if ev.t_s >= self.duration_s:
                problems.append(f"events.{i}.t_s: {ev.t_s} s is not before duration_s")
        if problems:
            raise ValueError("; ".join(problems))
        return self
