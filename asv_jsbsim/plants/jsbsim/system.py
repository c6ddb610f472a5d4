"""The ladrc-ppc JSBSim system (``aircraft/asv/Systems/ladrc_ppc.xml``) from Python: its property
names, its host interface, and copies of an aircraft with it (and scenario systems) installed.

The system files are the single source of the in-JSBSim controller; this module only names
their properties and rewrites the three host-interface names when the system is installed into
another aircraft (the host's files are never modified: everything goes into a copy).
"""

from __future__ import annotations

import atexit
import hashlib
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from ...errors import ConfigurationError, JSBSimError
from ...files import atomic_path, replace_folder, write_text
from ...resources import default_jsbsim_root
from ..vehicle import aircraft_dir
from .fdm import share_root_folders

__all__ = [
    "ASV_HOST",
    "CONTROLLER_SYSTEM",
    "METRICS_SYSTEM",
    "PROPERTY_NAME",
    "SCENARIO_SYSTEM",
    "HostInterface",
    "P",
    "check_aircraft_file",
    "check_destination",
    "include_systems",
    "install",
    "remove_network_io",
    "scenario_root",
    "system_text",
]

CONTROLLER_SYSTEM = "ladrc_ppc"
METRICS_SYSTEM = "ladrc_metrics"
#: A generated system (command profile and timed events of a scenario), run before the
#: controller.
SCENARIO_SYSTEM = "ladrc_scenario"


class P:
    """Property names of the ladrc-ppc and ladrc-metrics systems (documented in the files)."""

    engage = "ladrc/engage"
    cmd = "ladrc/cmd-deg"
    ppc = "ladrc/ppc"
    omega_o = "ladrc/omega-o-rad_sec"
    omega_c = "ladrc/omega-c-rad_sec"
    b0 = "ladrc/b0"
    euler = "ladrc/leso-euler"
    frames = "ladrc/frames-per-sample"
    h = "ladrc/h-sec"
    rho0 = "ladrc/rho0-deg"
    rho_inf = "ladrc/rho-inf-deg"
    kappa = "ladrc/kappa-per_sec"
    kp_printed = "ladrc/kp-printed"
    clamp_margin = "ladrc/clamp-margin"
    restart = "ladrc/restart-on-step"
    step_threshold = "ladrc/step-threshold-deg"
    widen = "ladrc/widen-rho0"
    yield_on = "ladrc/yield-on-saturation"
    yield_lambda = "ladrc/yield-lambda"
    saturation_samples = "ladrc/saturation-samples"
    limits_known = "ladrc/limits-known"
    u_min = "ladrc/u-min"
    u_max = "ladrc/u-max"
    rate_max = "ladrc/rate-max_sec"
    # outputs and state
    u = "ladrc/u"
    z1, z2, z3 = "ladrc/z1-deg", "ladrc/z2-deg_sec", "ladrc/z3-deg_sec2"
    rho, lam = "ladrc/rho-deg", "ladrc/lambda"
    clamps, yields = "ladrc/clamp-count", "ladrc/yield-count"
    funnel_outside = "ladrc/funnel-outside-count"
    theta_op, u_op, t0 = "ladrc/theta-op-deg", "ladrc/u-op", "ladrc/t0-sec"
    applied_mean = "ladrc/applied-mean"
    next_frame = "ladrc/next-frame"
    # ladrc_metrics
    m_tol, m_tol_loose = "ladrc/m/tol-deg", "ladrc/m/tol-loose-deg"
    m_hold = "ladrc/m/hold-samples"
    env: ClassVar[dict[str, str]] = {"max_abs_theta_deg": "ladrc/m/env/theta-max-deg",
           "max_abs_q_deg_s": "ladrc/m/env/q-max-deg_sec",
           "max_abs_alpha_deg": "ladrc/m/env/alpha-max-deg",
           "mach_min": "ladrc/m/env/mach-min", "mach_max": "ladrc/m/env/mach-max",
           "altitude_min_m": "ladrc/m/env/altitude-min-m",
           "altitude_max_m": "ladrc/m/env/altitude-max-m"}
    m_sum_abs, m_sum_sq, m_sum_u2 = "ladrc/m/sum-abs-e", "ladrc/m/sum-sq-e", "ladrc/m/sum-u2"
    m_last_out, m_ct = "ladrc/m/last-out-sec", "ladrc/m/ct-sec"
    m_last_out_loose, m_ct_loose = "ladrc/m/last-out-loose-sec", "ladrc/m/ct-loose-sec"
    m_in_tight, m_in_loose = "ladrc/m/in-tight", "ladrc/m/in-loose"
    m_max_ratio, m_violations = "ladrc/m/max-e-over-rho", "ladrc/m/violations"
    m_diverged = "ladrc/m/diverged-sec"
    #: the indexes as they were before the first sample outside the envelope
    at_divergence = "ladrc/m/at-divergence/"


@dataclass(frozen=True)
class HostInterface:
    """The three aircraft-specific property names of the system (see the file's header).

    ``measured``: pitch attitude (deg); ``applied``: the elevator that acted in the last frame,
    in the units of the command; ``command``: where u is written (added by the host's FCS to
    its pitch path).
    """

    measured: str = "attitude/theta-deg"
    applied: str = "fcs/elevator-pos-deg"
    command: str = "fcs/elevator-cmd-deg"


#: The names the shipped files use (the ASV's own elevator path).
ASV_HOST = HostInterface()
#: What a JSBSim property name may hold.
PROPERTY_NAME = re.compile(r"^[A-Za-z0-9_./\[\]-]+$")


def system_text(name: str, host: HostInterface = ASV_HOST, *, source: Path | None = None) -> str:
    """The text of system file ``name`` (``ladrc_ppc`` or ``ladrc_metrics``) of folder
    ``source`` (default: the shipped ASV's ``Systems/``, whatever the user's aircraft root) with
    the host interface names replaced by ``host``'s."""
    folder = (Path(source) if source is not None
              else aircraft_dir("asv", default_jsbsim_root()) / "Systems")
    text = (folder / f"{name}.xml").read_text(encoding="utf-8")
    for field in ("measured", "applied", "command"):
        old, new = getattr(ASV_HOST, field), getattr(host, field)
        if not PROPERTY_NAME.match(new):
            raise JSBSimError(f"host property {new!r} is not a JSBSim property name")
        text = text.replace(f" {old} ", f" {new} ")
    return text


_COMMENT = re.compile(r"<!--[\s\S]*?(?:-->|$)|<!\[CDATA\[[\s\S]*?(?:\]\]>|$)")


def _masked(text: str) -> str:
    """``text`` with its comments and CDATA sections blanked (same length): a search in it
    finds only real markup (a host may comment an element out: the 787-8's ``<!-- system``)."""
    return _COMMENT.sub(lambda m: " " * len(m.group()), text)


def _read(path: Path) -> tuple[str, str]:
    """(text, encoding) of an XML file, in the encoding its declaration names (UTF-8 if none)."""
    data = path.read_bytes()
    m = re.match(rb"<\?xml[^>]*encoding=[\"']([A-Za-z0-9._-]+)", data)
    enc = m.group(1).decode() if m else "utf-8"
    try:
        return data.decode(enc), enc
    except (LookupError, UnicodeDecodeError):
        raise JSBSimError(f"{path.name}: not {enc} text, as XML without an encoding "
                          "declaration must be") from None


def _write(path: Path, text: str, enc: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(text.encode(enc))


def check_aircraft_file(path: Path) -> None:
    """Refuse what JSBSim could not load as an aircraft: an unreadable or malformed XML file,
    or one whose root element is not ``<fdm_config>`` (naming the file)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise JSBSimError(f"{path}: not well-formed XML ({err})") from None
    except OSError as err:
        raise JSBSimError(f"{path}: {err.strerror}") from None
    if root.tag != "fdm_config":
        raise JSBSimError(f"{path}: not a JSBSim aircraft file of this format (its root "
                          f"element is <{root.tag}>, not <fdm_config>)")


def _refuse_installed(main_xml: Path) -> None:
    """Refuse an aircraft that already includes the controller (the ASV, an export's copy):
    installed twice, JSBSim would keep the first definitions and the second copy's outputs
    would fight them."""
    masked = _masked(_read(main_xml)[0])
    names = f"{CONTROLLER_SYSTEM}|{METRICS_SYSTEM}"
    found = re.search(rf"""<system\b[^>]*\bfile\s*=\s*["']({names})(\.xml)?["']""", masked)
    if found:
        raise ConfigurationError(
            f"{main_xml} already includes the controller system ({found.group(1)}): it flies "
            "with it as it is (the ASV: asv-jsbsim run; an export's copy: its script); give an "
            "aircraft without it")


def include_systems(main_xml: Path, names: list[str], *, before: str | None) -> None:
    """Include ``<system file=NAME/>`` for each name, before the element matching ``before``
    (a regex) or, if None, before the first ``<system``/``<autopilot``/``<flight_control``
    (outside comments), else before ``</fdm_config>``."""
    text, enc = _read(main_xml)
    masked = _masked(text)
    pattern = before or r"<(system|autopilot|flight_control)\b"
    match = re.search(pattern, masked) or re.search(r"</fdm_config\s*>", masked)
    if match is None:
        raise JSBSimError(f"{main_xml.name}: no <fdm_config> element (not a JSBSim aircraft "
                          "file of this format)")
    lines = "".join(f'<system file="{n}"/>\n  ' for n in names)
    _write(main_xml, text[: match.start()] + lines + text[match.start():], enc)


_TAG = re.compile(r"<(/?)([A-Za-z_][\w.:-]*)[^>]*?(/?)>")


def _top_level(masked: str, names: tuple[str, ...]) -> list[tuple[int, int]]:
    """Spans of the root element's children called one of ``names`` (an FCS component's own
    ``<input>``/``<output>`` children are deeper and kept)."""
    spans, depth, start = [], 0, None
    for m in _TAG.finditer(masked):
        closing, name, empty = m.group(1), m.group(2), m.group(3)
        if closing:
            depth -= 1
            if depth == 1 and start is not None:
                spans.append((start, m.end()))
                start = None
            continue
        if depth == 1 and name in names:
            if empty:
                spans.append((m.start(), m.end()))
            else:
                start = m.start()
        if not empty:
            depth += 1
    return spans


def remove_network_io(main_xml: Path) -> list[str]:
    """Remove the aircraft file's own ``<input>`` and ``<output>`` elements (children of
    ``<fdm_config>``, outside comments): a JSBSim input opens a listening socket whose ``set``
    commands would change the flight being scored, an output sends or writes data nobody asked
    for. The opening tags removed."""
    text, enc = _read(main_xml)
    spans = _top_level(_masked(text), ("input", "output"))
    removed = [text[a:b].split(">", 1)[0] + ">" for a, b in spans]
    for a, b in reversed(spans):
        text = text[:a] + text[b:]
    if spans:
        _write(main_xml, text, enc)
    return removed


def check_destination(src_root: Path, aircraft: str, dest_root: Path) -> tuple[Path, Path]:
    """(source folder, copy folder) of installing ``aircraft`` from ``src_root`` into
    ``dest_root``; refuses a copy that is the source, inside it or around it."""
    src = aircraft_dir(aircraft, src_root).resolve()
    dest = Path(dest_root) / "aircraft" / aircraft
    real = dest.resolve()
    if real == src or real.is_relative_to(src) or src.is_relative_to(real):
        raise ConfigurationError(
            f"installing {aircraft!r} into {dest} would overwrite its source {src}; give a "
            "destination root of its own")
    return src, dest


def install(src_root: Path, aircraft: str, dest_root: Path, *, host: HostInterface,
            metrics: bool = True, systems: Mapping[str, str] | None = None,
            keep_io: bool = True) -> Path:
    """Copy ``src_root/aircraft/<aircraft>`` to ``dest_root/aircraft/<aircraft>`` and install the
    ladrc-ppc system (and ladrc-metrics) into the copy, with ``host``'s interface names, before
    the aircraft's first system / flight-control element. ``systems`` (name → XML text) are
    installed before the controller (e.g. a scenario's command). Unless ``keep_io``, the
    aircraft's own inputs and outputs are removed (:func:`remove_network_io`: a copy flown by
    this tool). Returns the copy's folder. The source folder is not touched: a destination
    that is the source, or inside it, or holds it, is refused; the copy is built beside the
    destination and replaces an earlier one only when complete."""
    src, dest = check_destination(src_root, aircraft, dest_root)
    check_aircraft_file(src / f"{aircraft}.xml")
    _refuse_installed(src / f"{aircraft}.xml")

    def edit(copy: Path) -> None:
        (copy / "Systems").mkdir(exist_ok=True)
        names = []
        for name, text in (systems or {}).items():
            write_text(copy / "Systems" / f"{name}.xml", text)
            names.append(name)
        for name in (CONTROLLER_SYSTEM, METRICS_SYSTEM) if metrics else (CONTROLLER_SYSTEM,):
            write_text(copy / "Systems" / f"{name}.xml", system_text(name, host))
            names.append(name)
        include_systems(copy / f"{aircraft}.xml", names, before=None)
        if not keep_io:
            remove_network_io(copy / f"{aircraft}.xml")

    replace_folder(src, dest, edit)
    return dest


_CACHE: dict[str, Path] = {}
_TMP: list[tempfile.TemporaryDirectory] = []


def scenario_root(src_root: Path, aircraft: str, systems: Mapping[str, str], *,
                  metrics: bool = True) -> Path:
    """A JSBSim root whose ``aircraft/<aircraft>`` is a copy of the shipped one (which already
    includes the controller) with ``systems`` (name → XML text) included before it, and
    without the ladrc-metrics system if not ``metrics`` (the controller alone, benchmarks).

    Copies are made once per process and content (a Monte Carlo study loads the same copy for
    every run) in a temporary folder removed at exit.
    """
    src = aircraft_dir(aircraft, src_root)
    key = hashlib.sha256(repr((str(src), sorted(systems.items()), metrics)).encode()
                         ).hexdigest()[:16]
    if key in _CACHE and _CACHE[key].is_dir():
        return _CACHE[key]
    if not _TMP:
        _TMP.append(tempfile.TemporaryDirectory(prefix="asv-ladrc-"))
        atexit.register(_TMP[0].cleanup)
    root = Path(_TMP[0].name) / key
    dest = root / "aircraft" / aircraft
    shutil.copytree(src, dest)
    share_root_folders(src_root, root)
    for name, text in systems.items():
        write_text(dest / "Systems" / f"{name}.xml", text)
    main = dest / f"{aircraft}.xml"
    if systems:
        include_systems(main, list(systems), before=rf'<system file="{CONTROLLER_SYSTEM}"\s*/>')
    if not metrics:
        write_text(main, re.sub(rf'<system file="{METRICS_SYSTEM}"\s*/>', "",
                                main.read_text(encoding="utf-8")))
    _CACHE[key] = root
    return root
