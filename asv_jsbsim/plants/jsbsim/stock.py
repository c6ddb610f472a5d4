"""Aircraft nobody here wrote: a stock JSBSim aircraft (the wheel's ``aircraft/`` folder, or any
JSBSim root) with the ladrc-ppc system installed into a copy of it, as a
:class:`~asv_jsbsim.plants.base.Plant` for the loop inside JSBSim (or the Python loop).

Nothing of the host is known but its property names (:class:`~.system.HostInterface`) and
the travel of its pitch command: the flight condition is trimmed by JSBSim's longitudinal trim,
and b0 is identified by a short command step (:func:`identify_b0`) — the paper's claim that
the controller "does not need the knowledge of the flight dynamic model".
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import jsbsim
import numpy as np

from ...control.controllers import ActuatorLimits
from ...errors import (
    ConfigurationError,
    JSBSimError,
    PropertyNotFoundError,
    TrimError,
    UnknownPerturbationError,
)
from ...units import DEG, FT
from ..base import Sample
from .fdm import load_aircraft, run_ic
from .system import HostInterface, P, check_destination, install

__all__ = ["HOSTS", "HostAircraft", "StockAircraftPlant", "identify_b0", "jsbsim_failures",
           "stock_root"]


def stock_root() -> Path:
    """The JSBSim root shipped in the jsbsim wheel (``aircraft/``, ``engine/``, ``systems/``)."""
    return Path(jsbsim.get_default_root_dir())


@dataclass(frozen=True)
class HostAircraft:
    """How the system is wired into a host aircraft: its interface names, the travel of the
    applied command (absolute, units of the command; used by the funnel yield) and how b0 is
    identified (:func:`identify_b0`: the pitch acceleration per unit of the applied input at
    its extreme within ``identify_window_s`` of a command step of ``identify_step``)."""

    interface: HostInterface = field(default_factory=lambda: HostInterface(
        applied="fcs/elevator-pos-norm", command="fcs/elevator-cmd-norm"))
    travel: tuple[float, float] = (-1.0, 1.0)
    identify_step: float = 0.01
    identify_window_s: float = 0.02
    note: str = "the stick (fcs/elevator-cmd-norm) drives the elevator directly"


#: Wiring of the stock aircraft this project flies (tests, docs/third_party_aircraft.md).
HOSTS: dict[str, HostAircraft] = {
    "Concorde": HostAircraft(note="stick + pitch trim, clipped to +-1, straight to the elevator "
                             "(no servo lag)"),
    # fly-by-wire: the stick commands a pitch-rate / g CAS (PI, rate-limited surface); u goes
    # into the CAS's command path and the LESO gets the stick as the CAS received it
    "f16": HostAircraft(
        interface=HostInterface(applied="fcs/elevator-cmd-limiter",
                                command="fcs/elevator-cmd-norm"),
        travel=(-1.0, 0.44),
        note="stick + pitch trim after the CAS's g limiter (fcs/elevator-cmd-limiter, -1 .. "
             "0.44) into the pitch CAS; b0 identified through the CAS"),
    # the stick reaches the surface through a lag (60/s) and a hysteresis (0.05 rad): the
    # LESO gets the pitch input before them (stick + trim + autopilot, clipped to +-1)
    "c172x": HostAircraft(
        interface=HostInterface(applied="fcs/pitch-trim-sum", command="fcs/elevator-cmd-norm"),
        note="stick + pitch trim + autopilot, clipped to +-1 (fcs/pitch-trim-sum), before the "
             "elevator's lag and hysteresis; b0 identified through them"),
}


def _load(root: Path, name: str, dt: float, engines: Path) -> jsbsim.FGFDMExec:
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(root))
    fdm.set_dt(dt)  # before load_model: FCS components cache dt
    fdm.set_engine_path(str(engines / "engine"))
    fdm.set_systems_path(str(engines / "systems"))
    load_aircraft(fdm, name)
    return fdm


def _trim(fdm: jsbsim.FGFDMExec, mach: float, altitude_ft: float) -> None:
    fdm["ic/h-sl-ft"] = altitude_ft
    fdm["ic/mach"] = mach
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["propulsion/set-running"] = -1  # every engine running
    run_ic(fdm)  # a FlightGear property the aircraft reads: a clear error
    try:
        fdm.do_trim(int(jsbsim.TrimMode.LONGITUDINAL))
    except jsbsim.TrimFailureError as exc:
        raise TrimError(f"JSBSim's longitudinal trim failed at Mach {mach}, {altitude_ft} ft: "
                        f"{exc}") from exc
    except jsbsim.BaseError as exc:
        raise JSBSimError(f"JSBSim cannot trim this aircraft: {_one_line(exc)}") from None


@contextlib.contextmanager
def jsbsim_failures(aircraft: str) -> Iterator[None]:
    """Within the block, an error JSBSim raises from ``aircraft``'s files (while b0 is
    identified or in flight) becomes a :class:`~asv_jsbsim.errors.JSBSimError` saying so."""
    try:
        yield
    except jsbsim.BaseError as exc:
        raise JSBSimError(f"JSBSim failed flying {aircraft}: {_one_line(exc)}") from None


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def identify_b0(fresh: Callable[[], jsbsim.FGFDMExec], host: HostAircraft,
                attempts: int = 3) -> tuple[float, float, float]:
    """b0 (deg/s² per unit of the applied input the LESO is fed) of a trimmed flight, with the
    step and window that gave it: ``fresh()`` makes a trimmed FDM; two are flown side by
    side, one with the command stepped by ``host.identify_step``, and over
    ``host.identify_window_s`` b0 = Δq̇ / Δapplied at the frame of the extreme Δq̇ (both
    differences between the twins: the flight's own drift is removed; dividing by the applied
    change, not the step, covers a servo's lag). When the applied input did not follow (less
    than a fifth of the step: an actuator's hysteresis swallows a small step) the step and the
    window grow fivefold, up to ``attempts`` times; then ConfigurationError."""
    i = host.interface
    step, window = host.identify_step, host.identify_window_s
    for _ in range(attempts):
        moved, still = fresh(), fresh()
        moved[i.command] = moved[i.command] + step
        frames = max(1, round(window / moved.get_delta_t()))
        dq, du = np.empty(frames), np.empty(frames)
        for k in range(frames):
            moved.run()
            still.run()
            dq[k] = moved["accelerations/qdot-rad_sec2"] - still["accelerations/qdot-rad_sec2"]
            du[k] = moved[i.applied] - still[i.applied]
        k = int(np.argmax(np.abs(dq)))
        if abs(du[k]) >= 0.2 * abs(step) and dq[k] != 0.0:
            return float(dq[k] * DEG / du[k]), step, window
        step, window = 5.0 * step, 5.0 * window
    raise ConfigurationError(
        f"b0 could not be identified: {i.applied} did not follow a step of {i.command} (last "
        f"tried {step / 5:g} over {window / 5:g} s): is it the pitch input as it acts, in the "
        "command's units? (`asv-jsbsim stock --applied PROP`; a larger first step: "
        "HostAircraft(identify_step=..., identify_window_s=...))")


class StockAircraftPlant:
    """A copy of ``source/aircraft/<aircraft>`` with the ladrc-ppc and ladrc-metrics systems,
    under ``dest`` (the host's files are not touched), trimmed at Mach / altitude; one run.
    If it cannot be built, the copy is removed again (:meth:`discard`)."""

    n_runs = 1

    def __init__(self, aircraft: str, dest: Path, *, mach: float, altitude_ft: float,
                 h: float = 1e-3, dt: float | None = None, host: HostAircraft | None = None,
                 source: Path | None = None) -> None:
        self.aircraft, self.dest = aircraft, Path(dest)
        self.source = Path(source).resolve() if source is not None else stock_root()
        self.host = host or HOSTS.get(aircraft, HostAircraft())
        self.mach, self.altitude_ft = float(mach), float(altitude_ft)
        self.h, self.dt = float(h), float(dt or h)
        ratio = self.h / self.dt
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ConfigurationError(f"the sample period h = {h} s must be a whole multiple of "
                                     f"JSBSim's dt = {self.dt} s")
        self.frames = round(ratio)
        self.record_extras = True
        #: the host property the LESO is fed with (read by the loop inside JSBSim)
        self.applied_property = self.host.interface.applied
        self._systems: dict[str, str] = {}
        check_destination(self.source, aircraft, self.dest)  # before anything is removed
        copy = self.dest / "aircraft" / aircraft
        #: the outermost folder of the copy's path that the installation creates
        self._created = next((d for d in (self.dest, copy.parent, copy) if not d.exists()),
                             None)
        self._check_wiring()
        try:
            self._install()
            self.b0, *self.identification = identify_b0(self._fresh_fdm, self.host)
            self.fdm = None
            self.reset()
        except BaseException:
            self.discard()
            raise

    def discard(self) -> None:
        """Remove the installed copy, and the empty folders above it that it created."""
        self.fdm = None
        copy = self.dest / "aircraft" / self.aircraft
        shutil.rmtree(copy, ignore_errors=True)
        top = self._created
        if top is None or top == copy:
            return
        for d in (copy.parent, self.dest):
            try:
                d.rmdir()  # only when empty
            except OSError:
                return
            if d == top:
                return

    # -- building ---------------------------------------------------------------------------
    def _check_wiring(self) -> None:
        """The host's properties exist in the aircraft as shipped, the command writable: once
        installed, the system's output would create a misspelt command property itself."""
        fdm = _load(self.source, self.aircraft, self.dt, self.source)
        pm, i = fdm.get_property_manager(), self.host.interface
        for what, name in (("the measured attitude", i.measured), ("--applied", i.applied),
                           ("--command", i.command)):
            if pm.get_node(name) is None:
                raise PropertyNotFoundError(f"{self.aircraft} has no property {name} (the "
                                            f"host's wiring: {what})")
        if not pm.get_node(i.command).get_attribute(jsbsim.Attribute.WRITE):
            raise ConfigurationError(f"{i.command} is read-only in {self.aircraft}: --command "
                                     "names an input the host's FCS reads (its pitch stick)")

    def _install(self) -> None:
        install(self.source, self.aircraft, self.dest, host=self.host.interface,
                systems=self._systems, keep_io=False)

    def _fresh_fdm(self) -> jsbsim.FGFDMExec:
        fdm = _load(self.dest, self.aircraft, self.dt, self.source)
        if fdm.get_property_manager().get_node(P.ppc) is None:
            raise JSBSimError(f"{self.aircraft}: the installed controller system was not loaded "
                              f"(see {self.dest / 'aircraft' / self.aircraft / self.aircraft}"
                              ".xml)")
        _trim(fdm, self.mach, self.altitude_ft)
        return fdm

    def use_systems(self, systems: dict[str, str]) -> None:
        """Fly from the next reset with ``systems`` (name → XML) before the controller."""
        if systems != self._systems:
            self._systems = dict(systems)
            self._install()

    def reset(self) -> Sample:
        fdm = self._fresh_fdm()
        self.fdm = fdm
        i = self.host.interface
        self._applied = fdm.get_property_manager().get_node(i.applied)
        self._command = fdm.get_property_manager().get_node(i.command)
        if self._applied is None or self._command is None:
            raise JSBSimError(f"{self.aircraft}: host property {i.applied} or {i.command} "
                              "not found")
        self.theta_op = fdm["attitude/theta-deg"]
        self.delta_op = self._applied.get_double_value()
        self.command_op = self._command.get_double_value()
        self.trim = {"alpha_deg": fdm["aero/alpha-deg"], "theta_deg": self.theta_op,
                     "applied": self.delta_op, "pitch_trim": fdm["fcs/pitch-trim-cmd-norm"],
                     "mach": fdm["velocities/mach"], "altitude_ft": fdm["position/h-sl-ft"]}
        self._pos_prev = self.delta_op
        return self.observe(0.0, self.theta_op)

    # -- the loop ----------------------------------------------------------------------------
    def node(self, name: str):
        node = self.fdm.get_property_manager().get_node(name)
        if node is None:
            raise PropertyNotFoundError(f"JSBSim property not found: {name}")
        return node

    def step(self, u) -> Sample:
        """Python loop: hold the command ``u`` (deviation) for one sample period."""
        self._command.set_double_value(self.command_op + float(u))
        acted = 0.0
        for _ in range(self.frames):
            acted += self._applied.get_double_value()
            if not self.fdm.run():
                return self.observe(acted / self.frames - self.delta_op, self.theta_op,
                                    "JSBSim stopped the run (fdm.run() returned False)")
        return self.observe(acted / self.frames - self.delta_op, self.theta_op)

    def observe(self, u_applied: float, theta_op: float, status: str | None = None) -> Sample:
        f = self.fdm
        theta = f["attitude/theta-deg"] - theta_op
        mach, alt = f["velocities/mach"], f["position/h-sl-meters"]
        extras = {"elevator": self._applied.get_double_value(),
                  "speed_mps": f["velocities/vt-fps"] * FT, "altitude_m": alt, "mach": mach,
                  "gamma_deg": f["flight-path/gamma-deg"],
                  "theta_abs_deg": f["attitude/theta-deg"]} if self.record_extras else {}
        return Sample(0.0, theta, f["velocities/q-rad_sec"] * DEG, f["aero/alpha-deg"],
                      u_applied, extras, mach, alt, status)

    def set_perturbation(self, name: str, value) -> None:
        raise UnknownPerturbationError(
            f"perturbation {name!r}: the stock aircraft {self.aircraft} has none of the ASV's "
            "perturbation hooks")

    def fin_limits(self) -> tuple[float, float, float | None]:
        lo, hi = self.host.travel
        return lo, hi, None

    def actuator_limits(self) -> ActuatorLimits:
        lo, hi, _ = self.fin_limits()
        return ActuatorLimits(lo - self.delta_op, hi - self.delta_op, None)

    def describe(self) -> dict:
        i = self.host.interface
        return {"plant": "jsbsim", "aircraft": self.aircraft, "source": str(self.source),
                "installed_copy": str(self.dest), "mach": self.mach,
                "altitude_ft": self.altitude_ft, "h_s": self.h, "jsbsim_dt_s": self.dt,
                "b_deg_s2_per_unit": self.b0, "b0_identification": {
                    "step": self.identification[0], "window_s": self.identification[1]},
                "host": {"measured": i.measured, "applied": i.applied, "command": i.command,
                         "travel": list(self.host.travel), "note": self.host.note},
                "trim": self.trim}
