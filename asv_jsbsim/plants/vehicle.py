"""Vehicle data of the ASV, read from the JSBSim aircraft files (the single source of truth).

The reduced pitch model of the paper, eqs. (1)-(4), and the JSBSim 6-DOF aircraft must use the
same numbers; this module parses them from ``aircraft/<name>/<name>.xml``, the system files it
references and the reset file, converting JSBSim ``unit=`` attributes to SI.  Nothing here
holds a second copy of a vehicle number.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import re
import stat
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ..errors import VehicleDataError
from ..resources import ROOT_ENV, jsbsim_root
from ..units import FT as _FT
from ..units import LB as _LB
from ..units import SLUG as _SLUG

__all__ = [
    "ResetPoint",
    "Vehicle",
    "aircraft_dir",
    "aircraft_record",
    "load_reset",
    "load_vehicle",
]

_LENGTH = {"M": 1.0, "FT": _FT, "IN": 0.0254, "CM": 0.01, "KM": 1000.0}
_AREA = {"M2": 1.0, "FT2": _FT**2}
_MASS = {"KG": 1.0, "LBS": _LB, "SLUG": _SLUG}
_INERTIA = {"KG*M2": 1.0, "SLUG*FT2": _SLUG * _FT**2}
_SPEED = {
    "M/S": 1.0,
    "M/SEC": 1.0,
    "FT/S": _FT,
    "FT/SEC": _FT,
    "KTS": 1852.0 / 3600.0,
    "KM/H": 1000.0 / 3600.0,
}
_ANGLE = {"DEG": 1.0, "RAD": 57.29577951308232}
_NAME_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")


@dataclass(frozen=True)
class Vehicle:
    """ASV data in SI units; pitch coefficients per degree as in eq. (2) (paper sect. 4.2)."""

    name: str
    S_m2: float  # reference area (body cross-section)
    L_m: float  # pitch reference length (body length), eq. (2)
    span_m: float  # lateral reference length
    mass_kg: float
    Ixx_kgm2: float
    Jz_kgm2: float  # pitch inertia (JSBSim iyy), eq. (1)
    Izz_kgm2: float  # yaw inertia (JSBSim izz)
    m0: float
    m_alpha: float  # per deg
    m_alpha2: float  # per deg^2
    m_delta: float  # per deg
    cl_alpha: float  # per deg
    cl_delta: float  # per deg
    cd0: float
    cd_alpha2: float  # per deg^2
    cmq: float  # per rad, times q L / (2V)
    elevator_limit_deg: float
    elevator_rate_limit_deg_s: float
    actuator_bandwidth_rad_s: float
    cruise_altitude_m: float  # from the reset file
    cruise_speed_mps: float  # from the reset file
    max_thrust_n: float = math.inf  # maximum thrust of the throttle (N)


@dataclass(frozen=True)
class ResetPoint:
    """Initial condition of a JSBSim reset (``<initialize>``) file, SI and degrees."""

    name: str
    altitude_m: float  # geometric, above sea level
    speed_mps: float  # true airspeed
    gamma_deg: float
    psi_deg: float
    latitude_deg: float
    longitude_deg: float
    latitude_geodetic: bool = False  # JSBSim: geocentric unless type="geod"


def _validate_name(name: str, what: str) -> None:
    if not isinstance(name, str) or not _NAME_RE.match(name) or ".." in name:
        raise VehicleDataError(
            f"invalid {what} name {name!r}: use a plain file name without '/', '\\' or '..'"
        )


def aircraft_dir(name: str = "asv", root: Path | None = None) -> Path:
    """Folder ``<root>/aircraft/<name>`` (``root`` = a JSBSim root; default
    :func:`~asv_jsbsim.resources.jsbsim_root`)."""
    _validate_name(name, "aircraft")
    base, folder = _resolved(str(Path(root) if root is not None else jsbsim_root()), name,
                             os.getcwd())
    if folder.parent != base:
        raise VehicleDataError(f"aircraft name {name!r} escapes the aircraft folder {base}")
    xml = folder / f"{name}.xml"
    if not xml.is_file():
        known = sorted(d.name for d in base.iterdir() if (d / f"{d.name}.xml").is_file()) \
            if base.is_dir() else []
        env = os.environ.get(ROOT_ENV, "").strip() if root is None else ""
        raise VehicleDataError(f"aircraft {name!r} not found: no "
                               + (str(xml) if folder.is_dir() else f"folder {folder}")
                               + (f" (known aircraft: {', '.join(known)})" if known else "")
                               + (f"; --aircraft-root or ${ROOT_ENV} names this root"
                                  if env else ""))
    return folder


@functools.lru_cache(maxsize=64)
def _resolved(root: str, name: str, cwd: str) -> tuple[Path, Path]:
    """(root/aircraft resolved, its folder ``name``), asked once per file read in a Monte Carlo;
    the folder itself may be a symbolic link (a plain name cannot leave the aircraft folder)."""
    base = (Path(root) / "aircraft").resolve()
    return base, base / name


def _parse(path: Path) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise VehicleDataError(f"{path}: cannot read XML ({exc})") from exc


def _number(path: Path, el: ET.Element, table: dict[str, float], default_unit: str) -> float:
    unit = (el.get("unit") or default_unit).strip().upper()
    if unit not in table:
        raise VehicleDataError(
            f"{path}: <{el.tag}> has unsupported unit {unit!r} (known: {', '.join(table)})"
        )
    try:
        value = float((el.text or "").strip())
    except ValueError as exc:
        raise VehicleDataError(f"{path}: <{el.tag}> is not a number: {el.text!r}") from exc
    if not math.isfinite(value):
        raise VehicleDataError(f"{path}: <{el.tag}> is not a finite number: {el.text!r}")
    return value * table[unit]


def _element(path: Path, root: ET.Element, xpath: str) -> ET.Element:
    el = root.find(xpath)
    if el is None:
        raise VehicleDataError(f"{path}: missing element <{xpath}>")
    return el


def _declare(props: dict[str, float], path: Path, el: ET.Element, *, override: bool) -> None:
    """Add the ``<property [value=...]>name</property>`` children of ``el`` to ``props`` as
    JSBSim does (FGPropertyReader): a name already declared keeps its value unless
    ``override`` (the including element's own properties); no value means 0."""
    for child in el.findall("property"):
        name, value = (child.text or "").strip(), child.get("value")
        try:
            number = float(value) if value is not None else 0.0
        except ValueError:
            raise VehicleDataError(f"{path}: property {name!r} value {value!r}") from None
        if not math.isfinite(number):
            raise VehicleDataError(f"{path}: property {name!r} value {value!r} is not a finite "
                                   "number")
        if override or name not in props:
            props[name] = number


#: The aircraft file's sections in the order JSBSim loads them (FGFDMExec::LoadModel): the
#: first of each, every <system>.
_SECTIONS = ("metrics", "mass_balance", "ground_reactions", "external_reactions",
             "buoyant_forces", "propulsion", "system", "autopilot", "flight_control",
             "aerodynamics")


def _model_file(path: Path, folder: Path, base: Path, tag: str, file: str) -> Path:
    """The file a section's ``file`` attribute names, found where JSBSim looks: the aircraft
    folder, and for a <system> then its Systems/ and systems/ and the root's systems/
    (FGModel/FGFCS::FindFullPathName; ``base`` is the root); ``.xml`` added unless given."""
    _validate_name(file, f"{tag} file")
    name = file if file.endswith(".xml") else f"{file}.xml"
    dirs = [folder]
    if tag == "system":
        dirs += [folder / "Systems", folder / "systems", base / "systems"]
    for d in dirs:
        if (d / name).is_file():
            return d / name
    raise VehicleDataError(f"{path}: {tag} file {file!r} not found (looked in "
                           f"{', '.join(str(d) for d in dirs)})")


def _declared_properties(path: Path, doc: ET.Element, folder: Path,
                         base: Path | None = None) -> dict[str, float]:
    """The property values JSBSim declares from aircraft file ``path`` (in ``folder``, of the
    root ``base``, default the folder's grandparent): its sections in JSBSim's order; a
    section read from a file declares the file's properties, then the including element's
    override them (FGModel::Upload). The first declaration of a name wins otherwise, as in
    JSBSim ("already defined ... will not be overridden")."""
    props: dict[str, float] = {}
    for tag in _SECTIONS:
        for el in doc.findall(tag) if tag == "system" else [doc.find(tag)]:
            if el is None:
                continue
            file = el.get("file")
            if not file:
                _declare(props, path, el, override=False)
                continue
            model = _model_file(path, folder, base or folder.parent.parent, tag, file)
            _declare(props, model, _parse(model), override=False)
            _declare(props, path, el, override=True)
    return props


def _system_declarations(path: Path) -> dict[str, float]:
    """The property values a system file alone declares (its own defaults)."""
    props: dict[str, float] = {}
    _declare(props, path, _parse(path), override=False)
    return props


#: A reset file's angles without a unit attribute: JSBSim reads them in these units.
_ANGLE_UNIT = {"gamma": "DEG", "winddir": "DEG", "alpha": "DEG", "beta": "DEG", "psi": "RAD",
               "phi": "RAD", "theta": "RAD", "latitude": "RAD", "longitude": "RAD"}
#: Reset file elements read, or harmless (the trim sets α and θ; the terrain is far below).
_RESET_USED = {"latitude", "longitude", "altitudeMSL", "vt", "gamma", "psi", "running", "trim",
               "theta", "alpha", "elevation", "winddir"}
#: Elements the tool's level, wings-level, calm-air start holds at 0: only 0 is accepted.
_RESET_ZERO = {"phi", "beta", "ubody", "vbody", "wbody", "vnorth", "veast", "vdown", "vwind",
               "hwind", "xwind"}


def load_reset(
    reset: str = "cruise_12km", name: str = "asv", root: Path | None = None
) -> ResetPoint:
    """Parse the reset file ``aircraft/<name>/<reset>.xml`` (JSBSim initialisation format v1)."""
    _validate_name(reset, "reset file")
    path = aircraft_dir(name, root) / f"{reset}.xml"
    try:
        st = path.stat()
    except OSError:
        st = None
    if st is None or not stat.S_ISREG(st.st_mode):
        raise VehicleDataError(f"reset file not found: {path}")
    return _load_reset(path, reset, st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=32)
def _load_reset(path: Path, reset: str, mtime_ns: int, size: int) -> ResetPoint:
    """The reset file parsed once per version (size and modification time)."""
    doc = _parse(path)
    if doc.tag != "initialize":
        raise VehicleDataError(f"{path}: root element is <{doc.tag}>, expected <initialize>")
    alt = doc.find("altitudeMSL")
    if alt is None:
        raise VehicleDataError(f"{path}: missing element <altitudeMSL>")
    vt = _element(path, doc, "vt")
    for el in doc:
        if el.tag in _RESET_ZERO and _reset_number(path, el) != 0:
            raise VehicleDataError(f"{path}: <{el.tag}> must be 0: the tool starts a trimmed, "
                                   "wings-level flight in calm air")
        if el.tag in _RESET_USED - {"running", "trim"}:
            _reset_number(path, el)  # a number in a known unit, as JSBSim requires
        if el.tag not in _RESET_USED | _RESET_ZERO:
            raise VehicleDataError(
                f"{path}: <{el.tag}> is not used by this tool (it flies the trimmed flight at "
                "<altitudeMSL> and <vt>, heading <psi>, climbing at <gamma>, from <latitude>, "
                "<longitude>): remove it")

    def angle(tag: str) -> float:  # without a unit, in JSBSim's unit for it (FGInitialCondition)
        el = doc.find(tag)
        return 0.0 if el is None else _number(path, el, _ANGLE, _ANGLE_UNIT[tag])

    altitude_m = _number(path, alt, _LENGTH, "FT")
    terrain = doc.find("elevation")
    if terrain is not None and _reset_number(path, terrain) >= altitude_m:
        raise VehicleDataError(f"{path}: <elevation> (the terrain) is not below <altitudeMSL>")
    if abs(angle("latitude")) > 90:
        raise VehicleDataError(f"{path}: <latitude> outside -90 to 90 deg")
    return ResetPoint(
        name=reset,
        altitude_m=altitude_m,
        speed_mps=_number(path, vt, _SPEED, "KTS"),
        gamma_deg=angle("gamma"),
        psi_deg=angle("psi"),
        latitude_deg=angle("latitude"),
        longitude_deg=angle("longitude"),
        latitude_geodetic=doc.find("latitude") is not None
        and doc.find("latitude").get("type") in ("geod", "geodetic"),
    )


def _reset_number(path: Path, el: ET.Element) -> float:
    """A reset file element's value in the tool's units (deg, m, m/s; JSBSim's default units
    without a unit attribute)."""
    if el.tag in _ANGLE_UNIT:
        return _number(path, el, _ANGLE, _ANGLE_UNIT[el.tag])
    if el.tag in ("altitudeMSL", "elevation"):
        return _number(path, el, _LENGTH, "FT")
    return _number(path, el, _SPEED, "KTS" if el.tag in ("vt", "vwind", "hwind", "xwind")
                   else "FT/SEC")


def load_vehicle(
    name: str = "asv", root: Path | None = None, *, reset: str = "cruise_12km"
) -> Vehicle:
    """Read the vehicle data from the aircraft, its system files and the reset file.

    ``root`` is a JSBSim root directory (containing ``aircraft/``); default
    :func:`~asv_jsbsim.resources.jsbsim_root`.
    Raises :class:`VehicleDataError` naming the file and element when something is missing.
    Parsed once per set of file versions (the XML files' sizes and modification times), so a
    Monte Carlo that builds a plant per run does not re-read the XML.
    """
    folder = aircraft_dir(name, root)
    base = Path(root) if root is not None else jsbsim_root()
    versions = (file_versions(folder), file_versions(folder / "systems"),
                file_versions(base / "systems"))
    try:
        return _load_vehicle(folder, name, root, reset, versions)
    except VehicleDataError as err:
        if name == "asv":
            raise
        raise VehicleDataError(
            f"{err} ([plant] aircraft names an aircraft built like the shipped asv: eq. 2's "
            "data as properties, its systems and reset file; a stock JSBSim aircraft flies "
            "with `asv-jsbsim stock NAME --source ROOT`)") from None


def aircraft_record(name: str = "asv", root: Path | None = None) -> dict[str, str]:
    """``{name, folder, sha256}`` of the aircraft a result was flown with: the SHA-256 of its
    XML files (below its folder, and in its root's engine/ and systems/, which JSBSim may
    load; relative paths and contents; an editor's swap file or a .git folder do not count),
    so a result says which data made it and a resumed study can refuse an edited aircraft."""
    folder = aircraft_dir(name, root)
    base = Path(root) if root is not None else jsbsim_root()
    files = [*folder.rglob("*.xml"), *(f for d in ("engine", "systems")
                                      for f in (base / d).glob("*.xml"))]
    h = hashlib.sha256()
    for f in sorted(files):
        try:
            data = f.read_bytes()
        except OSError as err:
            raise VehicleDataError(f"cannot read {f}: {err.strerror or err}") from None
        rel = f.relative_to(folder if f.is_relative_to(folder) else base).as_posix()
        h.update(rel.encode() + b"\0" + hashlib.sha256(data).digest())
    return {"name": name, "folder": str(folder), "sha256": h.hexdigest()}


def file_versions(folder: Path, *, recursive: bool = False) -> tuple:
    """(path, mtime, size) of the aircraft's XML files (``folder/*.xml`` and ``Systems/*.xml``,
    or every XML file below ``folder``): what a cache of it is keyed on."""
    files = sorted(folder.rglob("*.xml") if recursive else
                   [*folder.glob("*.xml"), *folder.glob("Systems/*.xml")])
    return tuple((str(f), st.st_mtime_ns, st.st_size) for f in files for st in [f.stat()])


@functools.lru_cache(maxsize=32)
def _load_vehicle(folder: Path, name: str, root: Path | None, reset: str,
                  versions: tuple) -> Vehicle:
    path = folder / f"{name}.xml"
    doc = _parse(path)
    if doc.tag != "fdm_config":
        raise VehicleDataError(f"{path}: root element is <{doc.tag}>, expected <fdm_config>")

    props = _declared_properties(path, doc, folder, Path(root) if root is not None
                                 else jsbsim_root())

    def prop(pname: str) -> float:
        if pname not in props:
            raise VehicleDataError(
                f"{path}: property {pname!r} is not declared in {name}.xml or its system files"
            )
        return props[pname]

    def num(xpath: str, table: dict[str, float], default_unit: str) -> float:
        return _number(path, _element(path, doc, xpath), table, default_unit)

    def positive(xpath: str, table: dict[str, float], default_unit: str) -> float:
        value = num(xpath, table, default_unit)
        if value <= 0:
            raise VehicleDataError(f"{path}: <{xpath}> must be > 0 (it is {value:g} in SI "
                                   "units)")
        return value

    cruise = load_reset(reset, name, root)
    return Vehicle(
        name=name,
        S_m2=positive("metrics/wingarea", _AREA, "FT2"),
        L_m=positive("metrics/chord", _LENGTH, "FT"),
        span_m=num("metrics/wingspan", _LENGTH, "FT"),
        mass_kg=positive("mass_balance/emptywt", _MASS, "LBS"),
        Ixx_kgm2=positive("mass_balance/ixx", _INERTIA, "SLUG*FT2"),
        Jz_kgm2=positive("mass_balance/iyy", _INERTIA, "SLUG*FT2"),
        Izz_kgm2=positive("mass_balance/izz", _INERTIA, "SLUG*FT2"),
        m0=prop("asv/aero/m0"),
        m_alpha=prop("asv/aero/m-alpha-per-deg"),
        m_alpha2=prop("asv/aero/m-alpha2-per-deg2"),
        m_delta=prop("asv/aero/m-delta-per-deg"),
        cl_alpha=prop("asv/aero/cl-alpha-per-deg"),
        cl_delta=prop("asv/aero/cl-delta-per-deg"),
        cd0=prop("asv/aero/cd0"),
        cd_alpha2=prop("asv/aero/cd-alpha2-per-deg2"),
        cmq=prop("asv/aero/cmq-per-rad"),
        elevator_limit_deg=prop("fcs/elevator-limit-deg"),
        elevator_rate_limit_deg_s=prop("fcs/elevator-rate-limit-deg_sec"),
        actuator_bandwidth_rad_s=prop("fcs/elevator-lag-rad_sec"),
        max_thrust_n=prop("asv/propulsion/max-thrust-N"),
        cruise_altitude_m=cruise.altitude_m,
        cruise_speed_mps=cruise.speed_mps,
    )
