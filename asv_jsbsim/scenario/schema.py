"""The scenario schema: pydantic models of a scenario file (data only, nothing executed).

Every field carries its unit and meaning (``description``, shipped in the JSON Schema for
editors); values are strict (``duration_s = true`` or ``"4.0"`` is an error, not 1 s or 4 s)
and bounded to what the models can fly. Defaults come from the classes they configure
(controllers, envelope), not from copies. Checks that need several fields or the aircraft
files (sample period vs JSBSim dt, observer stability, the funnel at t = 0, the aircraft, a
trimmable condition) are in :mod:`.checks`, run by :func:`.load.parse_scenario`.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from ..control.controllers import LADRCPPC as _PPC
from ..control.controllers import MIN_YIELD_LAMBDA
from ..plants.base import PERTURBATIONS
from ..sim.commands import MAX_ANGLE_DEG, MAX_TIME_S, Command, Step
from ..sim.envelope import DEFAULT_ENVELOPE

__all__ = ["MAX_DURATION_S", "MAX_RUNS", "MAX_SAMPLES", "PERTURBATION_RANGES", "SCHEMA_ID",
           "ControllerConfig", "Dispersion", "EnvelopeConfig", "EventConfig",
           "MonteCarloConfig", "OutputConfig", "PlantConfig", "Scenario", "SensorConfig"]

#: The schema's ``$id`` (also the ``#:schema`` an editor can be pointed at).
SCHEMA_ID = "https://asv-jsbsim.invalid/schema/scenario-1.json"
#: Hard limits that catch typos (a 1e9-run study, a day-long 1 kHz run) before they start.
MAX_DURATION_S = MAX_TIME_S
MAX_RUNS = 100_000
MAX_SAMPLES = 5_000_000
#: Allowed values of each perturbation (scenario values, events and Monte Carlo samples):
#: density and inertia scales must stay positive (they divide), the rest sane magnitudes.
PERTURBATION_RANGES: dict[str, tuple[float, float]] = {
    "m0_scale": (-100.0, 100.0), "m_alpha_scale": (-100.0, 100.0),
    "m_alpha2_scale": (-100.0, 100.0), "m_delta_scale": (-100.0, 100.0),
    "rho_scale": (1e-3, 100.0), "jz_scale": (1e-3, 100.0),
    "qdot_disturbance_deg_s2": (-1e6, 1e6), "gust_vertical_mps": (-500.0, 500.0),
}
assert set(PERTURBATION_RANGES) == set(PERTURBATIONS)

_NAME = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"
PerturbationName = Literal[tuple(PERTURBATIONS)]  # type: ignore[valid-type]


def _f(lo: float | None = None, hi: float | None = None, *, gt: float | None = None,
       lt: float | None = None, doc: str = ""):
    """A finite float bounded by ge/le (or gt/lt), with its description."""
    return Annotated[float, Field(ge=lo, le=hi, gt=gt, lt=lt, allow_inf_nan=False,
                                  description=doc or None)]


def _tuple(v):
    """TOML arrays arrive as lists; a pair is a tuple (strict mode takes no list for it)."""
    return tuple(v) if isinstance(v, list) else v


Pair = Annotated[tuple[float, float], BeforeValidator(_tuple)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class PlantConfig(_Model):
    """Which plant flies, and its flight condition (defaults: the aircraft's cruise reset
    file, 12 km and 1000 m/s for the shipped ASV)."""

    kind: Literal["reduced", "jsbsim"] = Field(
        "reduced", description="'reduced' = the paper's pitch model, eqs. (1)–(4); 'jsbsim' = "
        "the 6-DOF aircraft (the CLI's --plant overrides it)")
    aircraft: Annotated[str, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_-]{0,63}$")] = Field(
        "asv", description="folder name of the aircraft under aircraft/ (no path)")
    altitude_m: _f(gt=0, hi=20_000, doc="geometric altitude (m); the reduced model's "
                   "atmosphere covers 0–20 km") | None = Field(
        None, description="altitude (m), default: the aircraft's reset file")
    speed_mps: _f(gt=50, hi=3000) | None = Field(
        None, description="true airspeed (m/s), default: the aircraft's reset file")
    operating_point: Literal["paper", "trim"] = Field(
        "paper", description="reduced plant: 'paper' = start at α = 0 with u = δ (§4.2); "
        "'trim' = deviations about JSBSim's trimmed α and elevator")
    actuator: Literal["ideal", "aircraft"] = Field(
        "ideal", description="reduced plant: the paper's ideal elevator, or the aircraft XML's "
        "servo (lag, rate and position limits); JSBSim always flies the aircraft's servo")
    elevator_limit_deg: _f(gt=0, hi=45) | None = Field(
        None, description="override the aircraft's |δ| travel limit (absolute deflection, "
        "deg)")
    elevator_rate_limit_deg_s: _f(gt=0, hi=1e5) | None = Field(
        None, description="override the aircraft's elevator rate limit (deg/s)")
    substeps: Annotated[int, Field(ge=1, le=100, description="reduced plant: RK4 steps per "
                                   "sample period")] = 1
    jsbsim_dt_s: _f(1e-5, 0.1) | None = Field(
        None, description="JSBSim's time step (s); must divide the sample period a whole "
        "number of times (default: the sample period)")
    speed_hold: bool = Field(True, description="JSBSim: hold the airspeed with the throttle "
                             "(PI loop of the aircraft)")
    flat_earth: bool = Field(False, description="JSBSim: a non-rotating planet of 1000× Earth "
                             "radius (the paper's flat model, eq. 1)")
    rotational_integrators: Annotated[tuple[Annotated[int, Field(ge=1, le=5)],
                                            Annotated[int, Field(ge=1, le=5)]],
                                      BeforeValidator(_tuple)] | None = Field(
        None, description="JSBSim plant: (rate, attitude) integrators of the rotational "
        "equations, simulation/integrator/rate/rotational and .../position/rotational "
        "(1 rectangular Euler, 2 trapezoidal, 3 AB2, 4 AB3, 5 AB4; see docs/validation.md); "
        "default JSBSim's (1, 1)")
    loop: Literal["python", "jsbsim"] = Field(
        "python", description="JSBSim plant: where the loop runs - 'python' (controller in "
        "Python between fdm.run() calls) or 'jsbsim' (controller, command, events and metrics "
        "as JSBSim systems, Systems/ladrc_ppc.xml; Python only calls fdm.run())")

    @model_validator(mode="after")
    def _overrides(self):
        if self.actuator == "ideal" and self.kind == "reduced" and (
                self.elevator_limit_deg or self.elevator_rate_limit_deg_s):
            raise ValueError("elevator limit overrides need actuator = 'aircraft' "
                             "(the ideal elevator has no limits)")
        return self


class SensorConfig(_Model):
    """Measurement of ϑ seen by the controller (metrics use the plant's true ϑ)."""

    noise_std_deg: _f(0, 10, doc="white noise σ (deg), seeded") = 0.0
    bias_deg: _f(-MAX_ANGLE_DEG, MAX_ANGLE_DEG, doc="constant bias (deg)") = 0.0
    quantum_deg: _f(0, 10, doc="quantisation step (deg), 0 = none") = 0.0
    delay_samples: Annotated[int, Field(ge=0, le=1000, description="transport delay "
                                        "(samples)")] = 0
    seed: Annotated[int, Field(ge=0, lt=2**63, description="noise seed")] = 0


class ControllerConfig(_Model):
    """One controller of the comparison: LADRC (eq. 51) or LADRC-PPC (eqs. 12–19)."""

    kind: Literal["ladrc", "ladrc_ppc"] = Field(
        description="'ladrc' (eq. 51) or 'ladrc_ppc' (prescribed performance, eqs. 12–19)")
    omega_o: _f(gt=0, hi=1e5, doc="observer bandwidth ωo (rad/s), eq. 11") = _PPC.omega_o
    omega_c: _f(gt=0, hi=1e5, doc="controller bandwidth ωc (rad/s): kd = 2ωc") = _PPC.omega_c
    leso: Literal["zoh", "euler"] = Field(
        _PPC.discretisation, description="LESO discretisation: 'zoh' (exact chain, current "
        "correction) or 'euler' (forward Euler of eq. 10, stable for ωo·h < 2)")
    leso_order: Literal[3, 4] = Field(
        _PPC.leso_order, description="LESO states: 3 = the paper's (ϑ, ωz, f); 4 adds ḟ and "
        "tracks a drifting f without lag (number of states, dimensionless)")
    rho0: _f(gt=0, hi=180, doc="LADRC-PPC: funnel start ρ0 (deg), eq. 14") = _PPC.rho0
    rho_inf: _f(gt=0, hi=180, doc="LADRC-PPC: funnel end ρ∞ (deg), eq. 14") = _PPC.rho_inf
    kappa: _f(gt=0, hi=1e4, doc="LADRC-PPC: funnel decay κ (1/s), eq. 14") = _PPC.kappa
    kp_rule: Literal["wc2", "printed"] = Field(
        _PPC.kp_rule, description="LADRC-PPC gain: 'wc2' = ωc² (reproduces the tables) or "
        "'printed' = ρ∞·ωc² (as printed after eq. 48)")
    clamp_margin: _f(gt=0, lt=0.5, doc="LADRC-PPC: |λ| is clamped to 1 − margin") = (
        _PPC.clamp_margin)
    restart_on_step: bool = Field(_PPC.restart_on_step, description="LADRC-PPC: restart the "
                                  "funnel at a command step")
    widen_rho0: bool = Field(_PPC.widen_rho0, description="LADRC-PPC: widen ρ0 to |e0|/0.9 "
                             "instead of rejecting an initial error outside the funnel")
    yield_on_saturation: bool = Field(
        _PPC.yield_on_saturation, description="LADRC-PPC: restart the funnel while the fin "
        "saturates (not in the paper; false = the paper's law)")
    yield_lambda: _f(MIN_YIELD_LAMBDA, lt=0.999, doc="LADRC-PPC: |λ| above which a "
                     "saturated fin makes the funnel yield; it restarts at ρ = "
                     "|e1|/yield_lambda (at most 10 × the error)") = _PPC.yield_lambda
    saturation_samples: Annotated[int, Field(ge=1, le=10_000, description="LADRC-PPC: "
                                             "samples of saturation before a yield")] = (
        _PPC.saturation_samples)

    @model_validator(mode="after")
    def _funnel(self):
        if self.kind == "ladrc_ppc" and not self.rho0 > self.rho_inf:
            raise ValueError("the funnel needs rho0 > rho_inf (eq. 14)")
        if self.yield_lambda >= 1.0 - self.clamp_margin:
            raise ValueError("yield_lambda must be below 1 - clamp_margin")
        return self


class EnvelopeConfig(_Model):
    """Sane flight envelope; a run that leaves it stops with status "diverged at t=…: why"."""

    max_abs_theta_deg: _f(gt=0, hi=180, doc="|ϑ − ϑ_op| limit (deg)") = (
        DEFAULT_ENVELOPE.max_abs_theta_deg)
    max_abs_q_deg_s: _f(gt=0, hi=1e5, doc="|q| limit (deg/s)") = DEFAULT_ENVELOPE.max_abs_q_deg_s
    max_abs_alpha_deg: _f(gt=0, hi=180, doc="|α| limit (deg)") = (
        DEFAULT_ENVELOPE.max_abs_alpha_deg)
    mach_range: Pair = Field(DEFAULT_ENVELOPE.mach_range,
                             description="[low, high] Mach (JSBSim only)")
    altitude_range_m: Pair = Field(DEFAULT_ENVELOPE.altitude_range_m,
                                   description="[low, high] altitude (m, JSBSim only)")

    @model_validator(mode="after")
    def _ranges(self):
        for name, lo_min, hi_max in (("mach_range", 0.0, 50.0),
                                     ("altitude_range_m", -1000.0, 100_000.0)):
            lo, hi = getattr(self, name)
            if not lo_min <= lo < hi <= hi_max:
                raise ValueError(f"{name}: needs {lo_min:g} <= low < high <= {hi_max:g}")
        return self


class EventConfig(_Model):
    """At ``t_s`` set one perturbation to ``value`` (held from then on)."""

    t_s: _f(0, MAX_TIME_S, doc="time of the event (s), before duration_s")
    set: PerturbationName = Field(description="the perturbation to set")  # type: ignore[valid-type]
    value: _f(-1e6, 1e6, doc="its new value (units of the perturbation)")


class Dispersion(_Model):
    """A random factor or offset per Monte Carlo run (docs/montecarlo.md)."""

    dist: Literal["normal", "uniform"] = Field(
        "normal", description="'normal' (truncated to [low, high] if given) or 'uniform' "
        "(needs low and high)")
    mean: _f(-1e6, 1e6, doc="mean of the normal") = 1.0
    sigma: _f(0, 1e6, doc="standard deviation of the normal") = 0.0
    low: _f(-1e6, 1e6) | None = Field(None, description="lower bound (truncation)")
    high: _f(-1e6, 1e6) | None = Field(None, description="upper bound (truncation)")

    @model_validator(mode="after")
    def _bounds(self):
        if self.dist == "uniform" and (self.low is None or self.high is None):
            raise ValueError("a uniform dispersion needs low and high")
        if self.low is not None and self.high is not None and self.low >= self.high:
            raise ValueError("low must be below high")
        return self

    def support(self) -> tuple[float, float]:
        """The values a sample can take (a normal sample is at most ~8.3σ from its mean:
        u is kept in [2⁻⁵⁴, 1 − 2⁻⁵³]; 9σ is used)."""
        lo = self.low if self.low is not None else self.mean - 9.0 * self.sigma
        hi = self.high if self.high is not None else self.mean + 9.0 * self.sigma
        return lo, hi


class MonteCarloConfig(_Model):
    """The Monte Carlo study of the scenario (``asv-jsbsim montecarlo``)."""

    runs: Annotated[int, Field(ge=1, le=MAX_RUNS, description="runs per controller")] = 1000
    seed: Annotated[int, Field(ge=0, lt=2**63, description="root seed")] = 2020
    dispersions: dict[PerturbationName | Literal["command_scale"], Dispersion] = Field(  # type: ignore[valid-type]
        {}, description="per-run random perturbations (and a command scale factor)")


class OutputConfig(_Model):
    """Which result files ``run`` and ``montecarlo`` write by default (an explicit
    ``--timeseries`` or ``--rerun`` flag wins)."""

    timeseries: bool = Field(True, description="per-run time series (Parquet or CSV); false: "
                             "none unless --timeseries is given")
    figures: bool = Field(True, description="PNG figures")
    rerun: bool = Field(True, description="a Rerun recording (.rrd); false: none unless --rerun "
                        "is given")


def _default_controllers() -> dict[str, ControllerConfig]:
    return {"ladrc": ControllerConfig(kind="ladrc"),
            "ladrc_ppc": ControllerConfig(kind="ladrc_ppc")}


ControllerName = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]{0,39}$")]


class Scenario(_Model):
    """A scripted flight scenario (see ``scenarios/*.toml`` and ``asv-jsbsim init``)."""

    name: Annotated[str, Field(min_length=1, max_length=100, pattern=_NAME, description=(
        "a label (also used in file names): letters, digits, '_', '-', '.'; not a path"))]
    description: Annotated[str, Field(max_length=4000, description="one line on what the "
                                      "scenario shows")] = ""
    duration_s: _f(gt=0, hi=MAX_DURATION_S, doc="horizon of each run (s)") = 4.0
    sample_period_s: _f(1e-5, 0.1, doc="controller sample period h (s)") = 1e-3
    plant: PlantConfig = Field(default_factory=PlantConfig, description="plant and flight "
                               "condition")
    command: Command = Field(default_factory=Step, description="pitch command x1c(t) relative "
                             "to the operating point")
    perturbations: dict[PerturbationName, float] = Field(  # type: ignore[valid-type]
        {}, description="perturbations from t = 0 (scales are factors; the disturbance is "
        "Δ2 in deg/s²; the gust in m/s)")
    events: Annotated[list[EventConfig], Field(max_length=1000)] = Field(
        [], description="timed perturbation changes")
    sensor: SensorConfig = Field(default_factory=SensorConfig, description="the pitch sensor")
    envelope: EnvelopeConfig = Field(default_factory=EnvelopeConfig,
                                     description="limits beyond which a run has diverged")
    controllers: Annotated[dict[ControllerName, ControllerConfig], Field(max_length=20)] = Field(
        default_factory=_default_controllers, description="the controllers compared, by name")
    monte_carlo: MonteCarloConfig = Field(default_factory=MonteCarloConfig,
                                          description="the Monte Carlo study")
    outputs: OutputConfig = Field(default_factory=OutputConfig, description="result files")
