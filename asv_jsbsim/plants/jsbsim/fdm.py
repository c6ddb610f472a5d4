"""Building, initialising, trimming and linearising the ASV JSBSim model (jsbsim 1.3.3).

Pitfalls handled here: ``set_dt`` before ``load_model`` (FCS
components cache dt), property nodes resolved once, longitudinal trim through the throttle
and ``fcs/pitch-trim-cmd-norm``, FCS integrators gated while trimming, and an optional
flat-like, non-rotating planet so that the 6-DOF matches the paper's flat model, eq. (1).
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import jsbsim
import numpy as np

from ...errors import JSBSimError, PropertyNotFoundError, TrimError
from ...resources import jsbsim_root
from ...units import FT, G0, PSF, SLUG_FT3
from ..vehicle import aircraft_dir, load_reset

__all__ = [
    "LogCapture",
    "LogRecord",
    "Properties",
    "TrimPoint",
    "capture_jsbsim_log",
    "create_fdm",
    "flat_planet_xml",
    "linearise",
    "load_aircraft",
    "quiet",
    "run_ic",
    "set_cruise_ic",
    "share_root_folders",
    "trim",
]

FLAT_EARTH_RADIUS_FACTOR = 1000.0
_WGS84_A_FT = 20925646.32546  # JSBSim's default semimajor axis


def quiet() -> None:
    """Silence JSBSim's banner and console messages in this process."""
    jsbsim.FGJSBBase().debug_lvl = 0


# --------------------------------------------------------------------------------------------
# Log capture


@dataclass(frozen=True)
class LogRecord:
    """One JSBSim log record."""

    level: jsbsim.LogLevel
    message: str
    location: str = ""


class LogCapture(jsbsim.FGLogger):
    """FGLogger that stores every record (JSBSim 1.3.x logging API, notes sect. 6)."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[LogRecord] = []
        self._level = jsbsim.LogLevel.INFO
        self._text: list[str] = []
        self._location = ""

    def set_level(self, level: jsbsim.LogLevel) -> None:
        self._level = level
        self._text = []
        self._location = ""

    def file_location(self, filename: str, line: int) -> None:
        self._location = f"{filename}:{line}"

    def message(self, message: str) -> None:
        self._text.append(message)

    def format(self, format: jsbsim.LogFormat) -> None:
        pass

    def flush(self) -> None:
        text = "".join(self._text)
        if text.strip():
            self.records.append(LogRecord(self._level, text, self._location))
        self._text = []
        self._location = ""

    @property
    def problems(self) -> list[LogRecord]:
        """WARN, ERROR and FATAL records (STDOUT = 6 is numerically above FATAL)."""
        lo, hi = jsbsim.LogLevel.WARN, jsbsim.LogLevel.FATAL
        return [r for r in self.records if lo <= r.level <= hi]


@contextmanager
def capture_jsbsim_log() -> Iterator[LogCapture]:
    """Route JSBSim's (process-wide) log to a :class:`LogCapture` inside the block."""
    previous = jsbsim.get_logger()
    capture = LogCapture()
    jsbsim.set_logger(capture)
    try:
        yield capture
    finally:
        jsbsim.set_logger(previous)


# --------------------------------------------------------------------------------------------
# Properties


class Properties:
    """Property nodes resolved once through the property manager (fast get/set in loops)."""

    def __init__(self, fdm: jsbsim.FGFDMExec, names: Iterable[str]) -> None:
        pm = fdm.get_property_manager()
        self._nodes: dict[str, jsbsim.FGPropertyNode] = {}
        missing = []
        for name in names:
            node = pm.get_node(name)
            if node is None:
                missing.append(name)
            else:
                self._nodes[name] = node
        if missing:
            raise PropertyNotFoundError(f"JSBSim property not found: {', '.join(missing)}")

    def node(self, name: str) -> jsbsim.FGPropertyNode:
        """Node with ``get_double_value``/``set_double_value``; KeyError if not resolved."""
        try:
            return self._nodes[name]
        except KeyError:
            raise PropertyNotFoundError(f"property {name!r} was not resolved by this "
                                        "Properties") from None

    def __getitem__(self, name: str) -> float:
        return self.node(name).get_double_value()

    def __setitem__(self, name: str, value: float) -> None:
        self.node(name).set_double_value(float(value))

    def __contains__(self, name: object) -> bool:
        return name in self._nodes

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._nodes)


# --------------------------------------------------------------------------------------------
# Building the FDM


def _planet_xml() -> str:
    radius = _WGS84_A_FT * FLAT_EARTH_RADIUS_FACTOR
    gm = (G0 / FT) * radius * radius
    return (
        "\n  <!-- injected by asv_jsbsim.plants.jsbsim.fdm.create_fdm(flat_earth=True): spherical, "
        "non-rotating, radius x1000, GM = g0 R^2 -->\n"
        '  <planet name="flat-like">\n'
        f'    <semimajor_axis unit="FT"> {radius!r} </semimajor_axis>\n'
        f'    <semiminor_axis unit="FT"> {radius!r} </semiminor_axis>\n'
        '    <rotation_rate unit="RAD/SEC"> 0.0 </rotation_rate>\n'
        f'    <GM unit="FT3/SEC2"> {gm!r} </GM>\n'
        "    <J2> 0.0 </J2>\n"
        "  </planet>\n"
    )


def flat_planet_xml() -> str:
    """The ``<planet>`` element of ``create_fdm(flat_earth=True)`` (for copies of the aircraft
    flown elsewhere, e.g. by the stock CLI)."""
    return _planet_xml()


def load_aircraft(fdm: jsbsim.FGFDMExec, name: str) -> None:
    """``fdm.load_model(name)`` from the root's ``aircraft/`` with a clear error, the
    aircraft's own file outputs (a stock aircraft's CSV log) sent to the null device: a flight
    of this tool writes only the files it lists."""
    fdm.set_aircraft_path("aircraft")
    try:
        loaded = fdm.load_model(name)
    except jsbsim.BaseError as exc:  # e.g. "Expecting a numeric attribute value, but got: nan"
        raise JSBSimError(f"JSBSim could not load aircraft {name!r} from {fdm.get_root_dir()}: "
                          f"{str(exc).strip()} (in aircraft/{name}/{name}.xml or a file it "
                          "includes)"
                          ) from None
    if not loaded:
        raise JSBSimError(f"JSBSim could not load aircraft {name!r} from {fdm.get_root_dir()}")
    for n in range(64):  # file outputs take a new name until run_ic() opens them
        if not fdm.get_output_filename(n):
            break
        fdm.set_output_filename(n, os.devnull)  # False for a socket output: left as it is


#: A JSBSim root's folders every aircraft of it may name (``<engine file=...>``, systems).
SHARED_FOLDERS = ("engine", "systems")


def share_root_folders(src_root: Path, dest_root: Path) -> None:
    """Give ``dest_root`` (a root holding a copy of an aircraft) the engine and systems folders
    of ``src_root`` (links, else copies): an aircraft may take its engines from there."""
    for name in SHARED_FOLDERS:
        src, dest = Path(src_root).resolve() / name, Path(dest_root) / name
        if not src.is_dir() or dest.exists():
            continue
        try:
            dest.symlink_to(src, target_is_directory=True)
        except OSError:  # no symbolic links here (e.g. Windows without the privilege)
            shutil.copytree(src, dest)


def create_fdm(
    dt: float = 1e-3,
    *,
    root: Path | None = None,
    flat_earth: bool = False,
    name: str = "asv",
    debug_level: int = 0,
) -> jsbsim.FGFDMExec:
    """Load the aircraft with ``dt`` set before ``load_model``; no output files.

    ``root`` is the JSBSim root containing ``aircraft/`` (default:
    :func:`~asv_jsbsim.resources.jsbsim_root`).
    ``flat_earth=True`` loads a temporary copy of the aircraft with an injected ``<planet>``:
    spherical, non-rotating, radius x1000 and GM = g0 R^2 (gravity g0 at sea level, J2 = 0).
    The 10 s theta drift V t / R of the round Earth then shrinks 1000x.  The copy is deleted
    after loading, so do not load reset files through JSBSim afterwards (use set_cruise_ic).
    ``debug_level`` is JSBSim's process-wide debug level (0 = silent).
    """
    jsbsim.FGJSBBase().debug_lvl = debug_level
    root = Path(root) if root is not None else jsbsim_root()
    folder = aircraft_dir(name, root)
    if not flat_earth:
        fdm = jsbsim.FGFDMExec(str(root))
        fdm.set_dt(dt)
        load_aircraft(fdm, name)
        return fdm
    with tempfile.TemporaryDirectory(prefix="asv-flat-") as tmp:
        shutil.copytree(folder, Path(tmp) / "aircraft" / name)
        share_root_folders(root, Path(tmp))
        xml = Path(tmp) / "aircraft" / name / f"{name}.xml"
        text = xml.read_text()
        if "<planet" in text:
            raise JSBSimError(f"{folder / (name + '.xml')} already has a <planet> element")
        match = re.search(r"<fdm_config\b[^>]*>", text)
        if match is None:
            raise JSBSimError(f"{xml}: no <fdm_config> element")
        xml.write_text(text[: match.end()] + _planet_xml() + text[match.end() :])
        fdm = jsbsim.FGFDMExec(tmp)
        fdm.set_dt(dt)
        load_aircraft(fdm, name)
    return fdm


def set_cruise_ic(
    fdm: jsbsim.FGFDMExec,
    altitude_m: float | None = None,
    speed_mps: float | None = None,
    *,
    reset: str = "cruise_12km",
    root: Path | None = None,
    name: str = "asv",
) -> None:
    """Level-flight initial condition (paper sect. 4.2), then ``run_ic``; not yet trimmed.

    Defaults for altitude, speed, heading and position come from the reset file
    ``aircraft/<name>/<reset>.xml`` (``root`` as in :func:`create_fdm`).
    """
    point = load_reset(reset, name, root)
    h = point.altitude_m if altitude_m is None else float(altitude_m)
    v = point.speed_mps if speed_mps is None else float(speed_mps)
    ic = Properties(
        fdm,
        [
            "ic/lat-geod-deg", "ic/lat-gc-deg", "ic/long-gc-deg", "ic/h-sl-ft", "ic/psi-true-deg",
            "ic/phi-deg", "ic/beta-deg", "ic/alpha-deg", "ic/vt-fps", "ic/gamma-deg",
            "ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec",
        ],
    )  # fmt: skip
    ic["ic/lat-geod-deg" if point.latitude_geodetic else "ic/lat-gc-deg"] = point.latitude_deg
    ic["ic/long-gc-deg"] = point.longitude_deg
    ic["ic/h-sl-ft"] = h / FT
    ic["ic/psi-true-deg"] = point.psi_deg
    ic["ic/phi-deg"] = 0.0
    ic["ic/beta-deg"] = 0.0
    ic["ic/alpha-deg"] = 0.0
    ic["ic/vt-fps"] = v / FT
    ic["ic/gamma-deg"] = point.gamma_deg
    for rate in ("ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec"):
        ic[rate] = 0.0
    run_ic(fdm)


_MISSING = re.compile(r"The property (\S+) does not exist")


def run_ic(fdm: jsbsim.FGFDMExec) -> None:
    """``fdm.run_ic()`` with JSBSim's failures as :class:`~asv_jsbsim.errors.JSBSimError`. A
    property the aircraft's functions read but nothing defines (a misspelt name; one only
    FlightGear defines) is named with where it is read; the missing nodes are created first:
    JSBSim would otherwise abort the whole process when the FDM is freed."""
    missing: list[str] = []
    for _ in range(64):
        try:
            ok = fdm.run_ic()
        except jsbsim.BaseError as exc:
            found = _MISSING.search(str(exc))
            if found is None or found.group(1) in missing:
                also = f" (and {', '.join(missing)} do not exist)" if missing else ""
                raise JSBSimError("JSBSim cannot initialise this aircraft: "
                                  + " ".join(str(exc).split()) + also) from None
            missing.append(found.group(1))
            fdm.get_property_manager().get_node(found.group(1), True)
            continue
        if not missing and not ok:
            raise JSBSimError("JSBSim run_ic() failed")
        break
    if missing:
        where = _read_at(Path(fdm.get_full_aircraft_path()), missing[0])
        raise JSBSimError(
            f"JSBSim cannot initialise this aircraft: {', '.join(missing)} "
            f"{'does' if len(missing) == 1 else 'do'} not exist{where}; nothing defines "
            f"{'it' if len(missing) == 1 else 'them'} (a misspelt property name, or one the "
            "aircraft's host defines, e.g. FlightGear)")


def _read_at(folder: Path, name: str) -> str:
    """' (read at FILE:LINE)' for the first aircraft file line naming property ``name``."""
    word = re.compile(rf"(?<![\w/.\[\]-]){re.escape(name)}(?![\w/.\[\]-])")
    for path in sorted(folder.rglob("*.xml")):
        try:
            lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError:
            continue
        for n, line in enumerate(lines, 1):
            if word.search(line):
                return f" (read at {path}:{n})"
    return ""


# --------------------------------------------------------------------------------------------
# Trim


@dataclass(frozen=True)
class TrimPoint:
    """Trimmed state.  qbar and rho include the ``asv/scale/rho`` hook (what the aero uses)."""

    alpha_deg: float
    theta_deg: float
    elevator_deg: float
    throttle: float
    qbar_pa: float
    rho_kg_m3: float
    mach: float
    speed_mps: float
    altitude_m: float


_TRIM_PROPS = (
    "aero/alpha-deg", "attitude/theta-deg", "fcs/elevator-pos-deg", "fcs/throttle-cmd-norm[0]",
    "fcs/throttle-pos-norm[0]", "asv/qbar-psf", "atmosphere/rho-slugs_ft3", "asv/scale/rho",
    "velocities/mach", "velocities/vt-fps", "position/h-sl-ft", "accelerations/udot-ft_sec2",
    "accelerations/wdot-ft_sec2", "accelerations/qdot-rad_sec2", "fcs/elevator-limit-deg",
    "fcs/elevator-cmd-deg", "fcs/elevator-cmd-norm", "asv/speed-hold/engage",
    "asv/speed-hold/target-fps", "asv/speed-hold/throttle-trim",
)  # fmt: skip


def trim(fdm: jsbsim.FGFDMExec) -> TrimPoint:
    """Longitudinal trim (wdot by alpha, udot by throttle, qdot by pitch trim).

    Before trimming, the speed hold is disengaged and the Python elevator deviation
    (``fcs/elevator-cmd-deg``, ``fcs/elevator-cmd-norm``) is zeroed, so the trim elevator sits
    entirely in ``fcs/pitch-trim-cmd-norm``.  Afterwards the speed-hold target and trim throttle
    are set from the result (engage it with ``asv/speed-hold/engage = 1``).  Raises
    :class:`TrimError` if JSBSim fails or the result saturates throttle or elevator.
    """
    p = Properties(fdm, _TRIM_PROPS)
    p["asv/speed-hold/engage"] = 0.0
    p["fcs/elevator-cmd-deg"] = 0.0
    p["fcs/elevator-cmd-norm"] = 0.0
    try:
        fdm.do_trim(int(jsbsim.TrimMode.LONGITUDINAL))
    except jsbsim.TrimFailureError as exc:
        raise TrimError(
            f"JSBSim longitudinal trim failed at h = {p['position/h-sl-ft'] * FT:.1f} m, "
            f"V = {p['velocities/vt-fps'] * FT:.2f} m/s: {exc}"
        ) from exc
    throttle = p["fcs/throttle-cmd-norm[0]"]
    elevator = p["fcs/elevator-pos-deg"]
    if not 0.0 < throttle < 1.0:
        raise TrimError(f"trim throttle {throttle:.4f} is saturated (needs 0 < throttle < 1)")
    if abs(elevator) >= p["fcs/elevator-limit-deg"]:
        raise TrimError(f"trim elevator {elevator:.3f} deg is at the travel limit")
    residual = (
        abs(p["accelerations/udot-ft_sec2"]),
        abs(p["accelerations/wdot-ft_sec2"]),
        abs(p["accelerations/qdot-rad_sec2"]),
    )
    if residual[0] > 1e-2 or residual[1] > 1e-2 or residual[2] > 1e-3:
        raise TrimError(f"trim residuals too large (udot, wdot, qdot) = {residual}")
    p["asv/speed-hold/target-fps"] = p["velocities/vt-fps"]
    p["asv/speed-hold/throttle-trim"] = throttle
    return TrimPoint(
        alpha_deg=p["aero/alpha-deg"],
        theta_deg=p["attitude/theta-deg"],
        elevator_deg=elevator,
        throttle=throttle,
        qbar_pa=p["asv/qbar-psf"] * PSF,
        rho_kg_m3=p["atmosphere/rho-slugs_ft3"] * SLUG_FT3 * p["asv/scale/rho"],
        mach=p["velocities/mach"],
        speed_mps=p["velocities/vt-fps"] * FT,
        altitude_m=p["position/h-sl-ft"] * FT,
    )


def linearise(
    fdm: jsbsim.FGFDMExec,
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], tuple[str, ...]]:
    """A, B of ``jsbsim.FGLinearization`` at the current (trimmed) state.

    States ``Vt`` (ft/s), ``Alpha``, ``Theta`` (rad), ``Q`` (rad/s), ...; inputs are normalised
    commands (``DeCmd`` = ``fcs/elevator-cmd-norm``, 1 = 20 deg).  Actuator dynamics are
    bypassed by JSBSim.  Needs the placeholder engine (segfaults without any engine).
    """
    lin = jsbsim.FGLinearization(fdm)
    A, B, _, _ = lin.state_space
    return np.array(A), np.array(B), tuple(lin.x_names), tuple(lin.u_names)
