"""The JSBSim 6-DOF aircraft as a :class:`~asv_jsbsim.plants.base.Plant` (pitch closed outside).

Each reset builds a fresh FDM (dt set before load), trims it level at the flight condition, and
applies the scenario's perturbations (the paper's Δ1 acts from t = 0 on a nominally trimmed
vehicle). The controller sees the paper's variables relative to trim: x1 = ϑ − ϑ_trim, and its
u is added to the trimmed elevator (``fcs/elevator-cmd-deg`` adds to the trimmer's
``fcs/pitch-trim-cmd-norm`` path), so the trim elevator is the operating point.

Timing. A command written between two ``fdm.run()`` calls is used by the FCS of the next frame
but only integrated by Propagate one frame after that: an outside loop acts one frame later than
the same law inside JSBSim. The plant therefore reports as ``u_applied`` the elevator position
that actually drove each frame of the interval just simulated (JSBSim's own
``fcs/elevator-pos-deg``, after lag, rate and position limits), which is what the LESO needs.
"""

from __future__ import annotations

import math
import weakref
from pathlib import Path

from ...control.controllers import ActuatorLimits
from ...errors import ConfigurationError, JSBSimError, PropertyNotFoundError
from ...units import DEG, FT
from ..base import PERTURBATIONS, Sample, check_perturbation
from ..reduced import FlightCondition
from ..vehicle import Vehicle, load_vehicle
from .fdm import Properties, set_cruise_ic, trim
from .recycle import acquire_fdm, release_fdm

__all__ = ["IDEAL_ACTUATOR", "PROPERTY_OF", "ROTATIONAL_INTEGRATORS", "JSBSimPlant"]

#: Plant perturbation → (JSBSim property, factor, offset) so that prop = factor·value + offset.
PROPERTY_OF = {
    "m0_scale": ("asv/scale/m0", 1.0),
    "m_alpha_scale": ("asv/scale/m-alpha", 1.0),
    "m_alpha2_scale": ("asv/scale/m-alpha2", 1.0),
    "m_delta_scale": ("asv/scale/m-delta", 1.0),
    "rho_scale": ("asv/scale/rho", 1.0),
    "jz_scale": ("asv/scale/jz", 1.0),
    "qdot_disturbance_deg_s2": ("asv/disturbance/qdot-deg_sec2", 1.0),
    "gust_vertical_mps": ("atmosphere/wind-down-fps", -1.0 / FT),  # updraft = negative down
}
assert set(PROPERTY_OF) == set(PERTURBATIONS)

READ = {
    "theta": "attitude/theta-deg", "phi": "attitude/phi-deg", "psi": "attitude/psi-deg",
    "q": "velocities/q-rad_sec", "alpha": "aero/alpha-deg", "qdot": "accelerations/qdot-rad_sec2",
    "pos": "fcs/elevator-pos-deg", "vt": "velocities/vt-fps", "h": "position/h-sl-meters",
    "mach": "velocities/mach", "gamma": "flight-path/gamma-deg", "time": "simulation/sim-time-sec",
}
CMD = "fcs/elevator-cmd-deg"
#: JSBSim's integrator choices for the rotational rate and attitude (FGPropagate.h: 1 Euler,
#: 2 trapezoidal, 3 AB2, 4 AB3, 5 AB4, ...)
ROTATIONAL_INTEGRATORS = ("simulation/integrator/rate/rotational",
                          "simulation/integrator/position/rotational")
#: 1 = the aircraft's elevator bypasses the servo's lag and rate limit (Systems/elevator.xml)
IDEAL_ACTUATOR = "asv/ablation/ideal-actuator"


class JSBSimPlant:
    """Pitch channel of ``aircraft/<aircraft>`` in JSBSim, one run."""

    n_runs = 1

    def __init__(self, aircraft: str = "asv", condition: FlightCondition | None = None, *,
                 h: float = 1e-3, dt: float | None = None, speed_hold: bool = True,
                 flat_earth: bool = False, perturbations: dict | None = None,
                 elevator_limit_deg: float | None = None,
                 elevator_rate_limit_deg_s: float | None = None,
                 ablation: dict[str, float] | None = None,
                 ablation_after_trim: dict[str, float] | None = None,
                 root: Path | None = None,
                 integrators: tuple[int, int] | None = None,
                 vehicle: Vehicle | None = None) -> None:
        #: the aircraft's data (``vehicle``: already loaded from the same aircraft and root)
        self.vehicle = vehicle if vehicle is not None else load_vehicle(aircraft, root)
        self.aircraft = aircraft
        self.condition = condition or FlightCondition(self.vehicle.cruise_altitude_m,
                                                      self.vehicle.cruise_speed_mps)
        for name, value, lo in (("h", h, 1e-5), ("dt", h if dt is None else dt, 1e-5)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= lo):
                raise ConfigurationError(f"{name} = {value!r} s: expected a finite step >= {lo:g}")
        for name, value in (("elevator_limit_deg", elevator_limit_deg),
                            ("elevator_rate_limit_deg_s", elevator_rate_limit_deg_s)):
            if value is not None and not (isinstance(value, int | float)
                                          and math.isfinite(value) and value > 0):
                raise ConfigurationError(f"{name} = {value!r}: expected a finite limit > 0")
        if integrators is not None and not (
                len(integrators) == 2 and all(i in (1, 2, 3, 4, 5) for i in integrators)):
            raise ConfigurationError(f"integrators {integrators!r}: two of JSBSim's 1-5 (1 Euler, "
                                     "2 trapezoidal, 3 AB2, 4 AB3, 5 AB4)")
        self.h = float(h)
        self.dt = float(dt or h)
        ratio = self.h / self.dt
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ConfigurationError(f"the sample period h = {h} s must be a whole multiple of "
                                     f"JSBSim's dt = {self.dt} s")
        self.frames = round(ratio)
        self.speed_hold, self.flat_earth = speed_hold, flat_earth
        #: JSBSim root to load the aircraft from (None: the shipped one); see :meth:`use_systems`
        self.root = root
        #: the property the LESO of the ladrc-ppc system is fed with (its host interface)
        self.applied_property = READ["pos"]
        #: (rate, position) integrators of the rotational equations; None = JSBSim's
        self.integrators = None if integrators is None else tuple(int(i) for i in integrators)
        self.limits = (elevator_limit_deg, elevator_rate_limit_deg_s)
        self.ablation = dict(ablation or {})
        self.ablation_after_trim = dict(ablation_after_trim or {})
        self._nominal = dict(PERTURBATIONS)
        for name, value in (perturbations or {}).items():
            check_perturbation(name, value)
            self._nominal[name] = float(value)
        #: read the plant-specific channels (``Sample.extras``) each sample; the loop turns this
        #: off for runs that record nothing (Monte Carlo), saving ~10 property reads a sample
        self.record_extras = True
        self._fresh = False
        self.fdm = None
        self._lease: weakref.finalize | None = None
        self.reset()

    # -- Plant interface -------------------------------------------------------------------
    def reset(self) -> Sample:
        """A fresh FDM, trimmed, with the nominal perturbations; the sample at t = 0.

        A plant that has not moved since its last reset (no :meth:`step`, no ``fdm.run()``,
        no perturbation change) is reused as it is: trimming again would give the same state
        (tested bit-identical), and it saves a trim per Monte Carlo run.
        """
        if self._fresh and self._get["time"]() == self._fresh_time:
            self._apply_after_trim()
            return self._sample(self._pos_prev - self.delta_op)
        self._release()
        fdm, token = acquire_fdm(self.dt, flat_earth=self.flat_earth, root=self.root,
                                 name=self.aircraft)
        try:
            sample = self._set_up(fdm)
        except BaseException:
            # a set-up that failed (a trim that did not converge) may leave JSBSim's models in
            # a state its own reset does not undo: this FDM is dropped, never recycled
            self._release()
            raise
        self._lease = weakref.finalize(self, release_fdm, fdm, token)
        return sample

    def _set_up(self, fdm) -> Sample:
        """Initial conditions, trim, perturbations and property handles on ``fdm``."""
        set_cruise_ic(fdm, self.condition.altitude_m, self.condition.speed_mps, root=self.root,
                      name=self.aircraft)
        pm = fdm.get_property_manager()
        for name, value in self.ablation.items():
            if pm.get_node(name) is None:  # JSBSim would create a misspelt one silently
                raise PropertyNotFoundError(f"ablation switch {name!r}: JSBSim property not "
                                            f"found in {self.aircraft}")
            fdm[name] = float(value)
        lim, rate = self.limits  # the scenario's fin overrides hold in the trim too
        if lim is not None:
            fdm["fcs/elevator-limit-deg"] = float(lim)
        if rate is not None:
            fdm["fcs/elevator-rate-limit-deg_sec"] = float(rate)
        if self.integrators is not None:
            fdm[ROTATIONAL_INTEGRATORS[0]], fdm[ROTATIONAL_INTEGRATORS[1]] = self.integrators
        self.trim_point = trim(fdm)
        self.fdm = fdm
        self.props = Properties(fdm, [*READ.values(), CMD] + [p for p, _ in PROPERTY_OF.values()]
                                + ["asv/speed-hold/engage", "fcs/elevator-limit-deg",
                                   "fcs/elevator-rate-limit-deg_sec", IDEAL_ACTUATOR])
        self.r = {k: self.props.node(v) for k, v in READ.items()}
        self.cmd = self.props.node(CMD)
        # bound methods resolved once: the per-sample loop is dominated by such lookups
        self._get = {k: n.get_double_value for k, n in self.r.items()}
        self._cmd_set, self._run = self.cmd.set_double_value, fdm.run
        g = self._get
        self._pos_get, self._theta, self._q = g["pos"], g["theta"], g["q"]
        self._alpha, self._mach, self._alt = g["alpha"], g["mach"], g["h"]
        v, tp = self.vehicle, self.trim_point
        # the controller's nominal b = q̄SL·mδ/Jz (eq. 4) at JSBSim's trimmed q̄
        self.K = tp.qbar_pa * v.S_m2 * v.L_m / v.Jz_kgm2 * DEG
        self.b0 = self.K * v.m_delta
        self.theta_op, self.delta_op = tp.theta_deg, tp.elevator_deg
        self._set_limits()
        for name, value in self._nominal.items():
            self.set_perturbation(name, value)
        if self.speed_hold:
            self.props.node("asv/speed-hold/engage").set_double_value(1.0)
        self._apply_after_trim()
        self.cmd.set_double_value(0.0)
        self.t = 0.0
        self._pos_prev = self.r["pos"].get_double_value()
        self._fresh, self._fresh_time = True, self._get["time"]()
        return self._sample(self._pos_prev - self.delta_op)

    def _release(self) -> None:
        """Give the current FDM back for recycling (:func:`.recycle.acquire_fdm`). Property nodes
        taken from it (``props``, :meth:`node`) must not be used afterwards: another plant may
        fly it. Until a reset succeeds, the plant has no FDM (the next reset builds one)."""
        self._fresh = False
        lease, self._lease = self._lease, None
        if lease is not None and not self._healthy():
            lease.detach()  # a flight that ended non-finite: not recycled
            lease = None
        self.fdm = self.props = self.r = self.cmd = self._get = None
        self._cmd_set = self._run = self._pos_get = self._theta = self._q = None
        self._alpha = self._mach = self._alt = None
        if lease is not None:
            lease()

    def _healthy(self) -> bool:
        """The state of the current FDM is finite (attitude, rate, α, Mach, altitude)."""
        try:
            return all(math.isfinite(self._get[k]()) for k in ("theta", "q", "alpha", "mach",
                                                                "h"))
        except (TypeError, KeyError):  # no handles: a set-up that did not get that far
            return False

    def _apply_after_trim(self) -> None:
        """``ablation_after_trim`` switches: the trim is the full-physics one and each switch
        leaves it an equilibrium (validation); before the trim, as ``ablation``, the paper's
        set leaves no force depending on α and the trim fails. A misspelt name is a KeyError."""
        if self.ablation_after_trim:
            switches = Properties(self.fdm, self.ablation_after_trim)
            for name, value in self.ablation_after_trim.items():
                switches[name] = float(value)

    def _set_limits(self) -> None:
        lim, rate = self.limits
        if lim is not None:
            self.props.node("fcs/elevator-limit-deg").set_double_value(float(lim))
        if rate is not None:
            self.props.node("fcs/elevator-rate-limit-deg_sec").set_double_value(float(rate))

    def set_perturbation(self, name: str, value) -> None:
        check_perturbation(name, value)
        self._fresh = False
        prop, factor = PROPERTY_OF[name]
        v = float(value if not hasattr(value, "__len__") else value[0])
        self.props.node(prop).set_double_value(factor * v)

    def step(self, u) -> Sample:
        if type(u) is not float:
            u = float(u if not hasattr(u, "__len__") else u[0])
        self._fresh = False
        self._cmd_set(u)
        run, pos = self._run, self._pos_get
        acted = self._pos_prev
        if self.frames == 1:  # the common case, without the frame loop
            if not run():
                return self._sample(acted - self.delta_op,
                                    "JSBSim stopped the run (fdm.run() returned False)")
            self._pos_prev = pos()
            self.t += self.h
            return self._sample(acted - self.delta_op)
        for i in range(self.frames):
            if not run():
                return self._sample(acted / (i + 1) - self.delta_op,
                                    "JSBSim stopped the run (fdm.run() returned False)")
            if i < self.frames - 1:
                acted += pos()
        self._pos_prev = pos()
        self.t += self.h
        return self._sample(acted / self.frames - self.delta_op)

    def _sample(self, applied: float, status: str | None = None) -> Sample:
        theta = self._theta() - self.theta_op
        mach, alt = self._mach(), self._alt()
        extras = self._extras(theta, mach, alt) if self.record_extras else {}
        return Sample(self.t, theta, self._q() * DEG, self._alpha(), applied, extras, mach, alt,
                      status)

    def _extras(self, theta: float, mach: float, alt: float) -> dict:
        g, pos = self._get, self._pos_prev
        return {
            "f_true": g["qdot"]() * DEG - self.b0 * (pos - self.delta_op), "elevator_deg": pos,
            "speed_mps": g["vt"]() * FT, "altitude_m": alt, "mach": mach,
            "gamma_deg": g["gamma"](), "phi_deg": g["phi"](), "psi_deg": g["psi"](),
            "theta_abs_deg": theta + self.theta_op,
        }

    # -- the loop inside JSBSim (sim.inside) -------------------------------------------------
    def use_systems(self, systems: dict[str, str]) -> None:
        """Fly from the next reset on a copy of the aircraft with ``systems`` (name → XML text)
        included before the ladrc-ppc controller (:func:`.system.scenario_root`)."""
        from ...resources import jsbsim_root
        from .system import scenario_root

        root = scenario_root(jsbsim_root(), self.aircraft, systems) if systems else None
        if root != self.root:  # an untouched plant on the same aircraft is reused as it is
            self.root, self._fresh = root, False

    def node(self, name: str):
        """The JSBSim property node ``name`` (``get_double_value``/``set_double_value``)."""
        if self.fdm is None:
            raise JSBSimError("this JSBSim plant has no FDM (its last reset failed); reset() "
                              "builds one")
        node = self.fdm.get_property_manager().get_node(name)
        if node is None:
            raise PropertyNotFoundError(f"JSBSim property not found: {name}")
        return node

    def fin_limits(self) -> tuple[float, float, float | None]:
        """The fin's travel (absolute, deg) and slew rate (deg/s; None with the ideal actuator),
        as :meth:`actuator_limits` has them before the trim elevator is subtracted."""
        node = self.node
        lim = node("fcs/elevator-limit-deg").get_double_value()
        ideal = node(IDEAL_ACTUATOR).get_double_value() != 0.0
        rate = None if ideal else node("fcs/elevator-rate-limit-deg_sec").get_double_value()
        return -lim, lim, rate

    def observe(self, u_applied: float, theta_op: float) -> Sample:
        """The sample of the current state (after a frame flown by the loop inside JSBSim), ϑ
        relative to ``theta_op``; ``u_applied`` as the controller saw it."""
        self.theta_op = theta_op
        self._pos_prev = self._pos_get()
        return self._sample(u_applied)

    def actuator_limits(self) -> ActuatorLimits:
        """The fin's travel and rate as JSBSim has them now (overrides and ablations included),
        relative to the trim elevator."""
        lo, hi, rate = self.fin_limits()
        return ActuatorLimits(lo - self.delta_op, hi - self.delta_op, rate)

    def describe(self) -> dict:
        v, tp = self.vehicle, self.trim_point
        return {
            "plant": "jsbsim", "aircraft": self.aircraft, "S_m2": v.S_m2, "L_m": v.L_m,
            "Jz_kgm2": v.Jz_kgm2, "mass_kg": v.mass_kg, "m0": v.m0, "m_alpha_per_deg": v.m_alpha,
            "m_alpha2_per_deg2": v.m_alpha2, "m_delta_per_deg": v.m_delta,
            "altitude_m": self.condition.altitude_m, "speed_mps": self.condition.speed_mps,
            "rho_kg_m3": tp.rho_kg_m3, "qbar_pa": tp.qbar_pa, "mach": tp.mach,
            "qbar_S_L_over_Jz_per_s2": self.K / DEG, "b_deg_s2_per_deg": self.b0,
            "trim_alpha_deg": tp.alpha_deg, "trim_theta_deg": tp.theta_deg,
            "trim_elevator_deg": tp.elevator_deg, "trim_throttle": tp.throttle,
            "h_s": self.h, "jsbsim_dt_s": self.dt, "speed_hold": self.speed_hold,
            "flat_earth": self.flat_earth, "ablation": self.ablation,
            "rotational_integrators": self.integrators,
            "ablation_after_trim": self.ablation_after_trim,
            "actuator": {"bandwidth_rad_s": v.actuator_bandwidth_rad_s,
                         "rate_limit_deg_s": self.limits[1] or v.elevator_rate_limit_deg_s,
                         "limit_deg": self.limits[0] or v.elevator_limit_deg},
        }
