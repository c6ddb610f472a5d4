"""Rerun telemetry: stream or save the closed-loop time series for the Rerun viewer.

One :class:`Telemetry` owns one Rerun recording; every controller of a comparison is logged
into it under its own label so the runs overlay in the same plots::

    with Telemetry(parse_rerun_mode("save=out/run.rrd"), recording_name="case1") as tel:
        for ctrl in (ladrc, ppc):
            simulate(plant, ctrl, cmd, 10.0, observers=[tel.observer(ctrl.name)])

Sinks (:func:`parse_rerun_mode`): ``spawn`` a native viewer (falls back to saving on a
headless machine), ``connect[=ADDR]`` to a running viewer, ``serve[=HOST:PORT[:WEB_PORT]]`` a
gRPC server with a web viewer (the stock ``rerun`` CLI, bound to 127.0.0.1 by default),
``save[=PATH.rrd]``, ``off``. Data are sent columnar (``send_columns``) on the ``sim_time``
timeline (integer nanoseconds); the 3D attitude is decimated to :data:`ATTITUDE_RATE_HZ`.
See docs/telemetry.md for the entity layout.
"""

from __future__ import annotations

import atexit
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .simulation import Observer, RunResult

APP_ID = "asv_jsbsim"
TIMELINE = "sim_time"
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"
DEFAULT_SERVE_HOST = "127.0.0.1"
DEFAULT_GRPC_PORT = 9876
DEFAULT_WEB_PORT = 9090
#: The mode CLIs use when ``--rerun`` is not given: save a recording in the output folder.
DEFAULT_MODE_TEXT = "save"
#: Rate of the 3D attitude transforms (the plots keep every sample).
ATTITUDE_RATE_HZ = 50.0
#: Viewer memory limit for ``spawn`` (Rerun's default is 75 % of system RAM).
VIEWER_MEMORY_LIMIT = "2GiB"
SERVER_MEMORY_LIMIT = "1GiB"

ModeKind = Literal["off", "save", "spawn", "connect", "serve"]
_MODES_HELP = "spawn, connect[=ADDR], serve[=HOST:PORT[:WEB_PORT]], save[=PATH.rrd], off"
_RERUN_SCHEMES = ("rerun", "rerun+http", "rerun+https")

RGB = tuple[int, int, int]
#: Colours per controller (label or controller name); others take :data:`_PALETTE` in turn.
CONTROLLER_COLOURS: dict[str, RGB] = {
    "ladrc": (31, 119, 180),  # blue
    "ladrc_ppc": (255, 127, 14),  # orange
    "ladrc_ppc_printed_gain": (44, 160, 44),  # green
}
_PALETTE: tuple[RGB, ...] = ((214, 39, 40), (148, 103, 189), (140, 86, 75), (227, 119, 194),
                             (188, 189, 34), (23, 190, 207), (127, 127, 127))
COMMAND_COLOUR: RGB = (40, 40, 40)


# -- modes -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RerunMode:
    """Where the recording goes; build it with :func:`parse_rerun_mode`."""

    kind: ModeKind
    path: Path | None = None  #: save: the .rrd file (None: Telemetry's default_path)
    url: str = DEFAULT_CONNECT_URL  #: connect: the viewer's gRPC proxy URL
    host: str = DEFAULT_SERVE_HOST  #: serve: bind address
    port: int = DEFAULT_GRPC_PORT  #: serve: gRPC port
    web_port: int = DEFAULT_WEB_PORT  #: serve: web-viewer HTTP port

    def __str__(self) -> str:
        if self.kind == "save":
            return f"save={self.path}" if self.path else "save"
        if self.kind == "connect":
            return f"connect={self.url}"
        if self.kind == "serve":
            host = f"[{self.host}]" if ":" in self.host else self.host
            return f"serve={host}:{self.port}:{self.web_port}"
        return self.kind


def _port(text: str, what: str, whole: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise ValueError(f"Rerun mode {whole!r}: {what} must be an integer 1..65535, got {text!r}")
    return int(text)


def _split_host_ports(value: str, whole: str) -> tuple[str, list[str]]:
    """'HOST:P:Q', '[v6]:P', ':P' or 'HOST' → (host or '', [ports])."""
    if value.startswith("["):
        host, sep, rest = value[1:].partition("]")
        if not sep or not host or (rest and not rest.startswith(":")):
            raise ValueError(f"Rerun mode {whole!r}: malformed [IPv6] host")
        return host, rest[1:].split(":") if rest else []
    host, *ports = value.split(":")
    if re.search(r"[\s/]", host):
        raise ValueError(f"Rerun mode {whole!r}: bad host {host!r}")
    return host, ports


def parse_rerun_mode(text: str) -> RerunMode:
    """Parse a ``--rerun`` value; raises ValueError with the accepted forms on bad input.

    ``spawn`` | ``connect`` | ``connect=rerun+http://HOST:PORT/proxy`` | ``connect=HOST:PORT`` |
    ``serve`` | ``serve=HOST[:PORT[:WEB_PORT]]`` | ``serve=:PORT`` | ``save`` | ``save=PATH.rrd``
    | ``off``.
    """
    whole = text
    key, sep, value = text.strip().partition("=")
    key, value = key.strip().lower(), value.strip()
    if not key:
        raise ValueError(f"empty Rerun mode; expected one of: {_MODES_HELP}")
    if key in ("off", "spawn"):
        if sep:
            raise ValueError(f"Rerun mode {whole!r}: {key!r} takes no value")
        return RerunMode(key)  # type: ignore[arg-type]
    if sep and not value:
        raise ValueError(f"Rerun mode {whole!r}: nothing after '='; use {key!r} alone for defaults")
    if key == "save":
        if not sep:
            return RerunMode("save")
        path = Path(value).expanduser()
        if path.suffix != ".rrd":
            raise ValueError(f"Rerun mode {whole!r}: the recording file must end in .rrd")
        return RerunMode("save", path=path)
    if key == "connect":
        return RerunMode("connect", url=_connect_url(value, whole) if sep else DEFAULT_CONNECT_URL)
    if key == "serve":
        if not sep:
            return RerunMode("serve")
        host, ports = _split_host_ports(value, whole)
        if len(ports) > 2:
            raise ValueError(f"Rerun mode {whole!r}: expected serve=HOST:PORT[:WEB_PORT]")
        grpc = _port(ports[0], "the gRPC port", whole) if ports else DEFAULT_GRPC_PORT
        web = _port(ports[1], "the web-viewer port", whole) if len(ports) > 1 else DEFAULT_WEB_PORT
        if grpc == web:
            raise ValueError(f"Rerun mode {whole!r}: gRPC and web-viewer ports must differ")
        return RerunMode("serve", host=host or DEFAULT_SERVE_HOST, port=grpc, web_port=web)
    raise ValueError(f"unknown Rerun mode {whole!r}; expected one of: {_MODES_HELP}")


def _connect_url(value: str, whole: str) -> str:
    if "://" not in value:  # HOST:PORT, :PORT or PORT
        host, ports = _split_host_ports(value if ":" in value else f":{value}", whole)
        if len(ports) != 1:
            raise ValueError(f"Rerun mode {whole!r}: expected connect=HOST:PORT or a URL")
        host = host or "127.0.0.1"
        host = f"[{host}]" if ":" in host else host
        return f"rerun+http://{host}:{_port(ports[0], 'the port', whole)}/proxy"
    u = urllib.parse.urlsplit(value)
    if u.scheme not in _RERUN_SCHEMES or not u.hostname or u.path != "/proxy":
        raise ValueError(f"Rerun mode {whole!r}: a viewer URL looks like {DEFAULT_CONNECT_URL} "
                         "(scheme rerun://, rerun+http:// or rerun+https://, path /proxy)")
    try:
        u.port  # noqa: B018 - validates the port
    except ValueError as exc:
        raise ValueError(f"Rerun mode {whole!r}: bad port ({exc})") from None
    return value


# -- layout ------------------------------------------------------------------------------------
def default_blueprint() -> rrb.Blueprint:
    """Pitch + funnel, error + funnel, elevator, disturbance estimate, and the 3D attitude."""
    plots = rrb.Vertical(
        rrb.TimeSeriesView(origin="/pitch", name="Pitch θ, command θ_cmd and PPC funnel (deg)"),
        rrb.TimeSeriesView(origin="/error", name="Tracking error e = θ_cmd − θ and ±ρ (deg)"),
        rrb.TimeSeriesView(origin="/elevator", name="Elevator command / applied (deg)"),
        rrb.Tabs(
            rrb.TimeSeriesView(origin="/leso", contents=["+ $origin/z3/**", "+ $origin/f_true/**"],
                               name="Disturbance: LESO z3 vs true f (deg/s²)"),
            rrb.TimeSeriesView(origin="/rate", name="Pitch rate q (deg/s)"),
            rrb.TimeSeriesView(origin="/alpha", name="Angle of attack α (deg)"),
            rrb.TimeSeriesView(origin="/leso", contents=["+ $origin/z1/**", "+ $origin/z2/**"],
                               name="LESO z1, z2"),
            rrb.TimeSeriesView(origin="/ppc", name="PPC ρ and λ"),
            rrb.Grid(
                rrb.TimeSeriesView(origin="/flight/speed", name="Speed V (m/s)"),
                rrb.TimeSeriesView(origin="/flight/altitude", name="Altitude h (m)"),
                rrb.TimeSeriesView(origin="/flight/mach", name="Mach"),
                rrb.TimeSeriesView(origin="/flight/gamma", name="Flight-path angle γ (deg)"),
                name="Flight condition",
            ),
            rrb.TimeSeriesView(origin="/attitude", name="Euler angles φ, ϑ, ψ (deg)"),
            active_tab=0,
        ),
    )
    attitude = rrb.Spatial3DView(origin="/vehicle", name="Attitude (φ, ϑ, ψ − ψ0)")
    return rrb.Blueprint(
        rrb.Horizontal(plots, attitude, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE),
    )


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "run"


def entity_label(label: str) -> str:
    """A run label as an entity sub-path: '/' separates levels ('case1/jsbsim/ladrc')."""
    return "/".join(_slug(part) for part in label.split("/") if part.strip()) or "run"


def _group(label: str) -> str:
    """The label without its last level: runs of one group share a command."""
    return entity_label(label).rpartition("/")[0]


def _shade(c: RGB, f: float) -> RGB:
    """Blend towards white (f > 0) or black (f < 0)."""
    if f >= 0:
        return tuple(round(v + (255 - v) * f) for v in c)  # type: ignore[return-value]
    return tuple(round(v * (1 + f)) for v in c)  # type: ignore[return-value]


@dataclass
class _Series:
    path: str
    name: str
    colour: tuple[int, ...]
    width: float
    values: Callable[[slice], np.ndarray]


#: Known channels → entity path prefix (the label is appended); the rest go to /extra/NAME.
_PATHS = {
    "theta": "/pitch/theta", "error": "/error", "q": "/rate/q", "alpha": "/alpha",
    "u_cmd": "/elevator/cmd", "u_applied": "/elevator/applied",
    "z1": "/leso/z1", "z2": "/leso/z2", "z3": "/leso/z3", "f_true": "/leso/f_true",
    "rho": "/ppc/rho", "lambda": "/ppc/lambda",
    "speed_mps": "/flight/speed", "altitude_m": "/flight/altitude", "mach": "/flight/mach",
    "gamma_deg": "/flight/gamma",
    "phi_deg": "/attitude/phi", "theta_abs_deg": "/attitude/theta", "psi_deg": "/attitude/psi",
}
_NAMES = {"theta": "θ", "error": "e", "u_cmd": "δ_cmd", "u_applied": "δ", "rho": "ρ",
          "lambda": "λ", "f_true": "f true", "alpha": "α", "phi_deg": "φ", "gamma_deg": "γ",
          "theta_abs_deg": "ϑ", "psi_deg": "ψ", "speed_mps": "V", "altitude_m": "h",
          "mach": "Ma"}


def series_for(result: RunResult, label: str, colour: RGB, *, run: int = 0,
               with_command: bool = True) -> list[_Series]:
    """Every scalar entity logged for one run (paths in docs/telemetry.md)."""
    ch, lab, group = result.channels, entity_label(label), _group(label)

    def col(name: str) -> Callable[[slice], np.ndarray]:
        return lambda sl: ch[name][sl, run]

    out: list[_Series] = []
    if with_command and "command" in ch:
        out.append(_Series(f"/pitch/command/{group}".rstrip("/"), f"θ_cmd {group}".rstrip(),
                           COMMAND_COLOUR, 1.5, col("command")))
    faint = (*_shade(colour, 0.35), 200)
    for name, arr in ch.items():
        if name == "command" or not np.issubdtype(np.asarray(arr).dtype, np.number):
            continue
        path = _PATHS.get(name, f"/extra/{_slug(name)}")
        width, c = 2.0, colour
        if name == "u_cmd":
            c, width = _shade(colour, 0.5), 1.5
        elif name == "f_true":
            c, width = _shade(colour, -0.45), 1.5
        out.append(_Series(f"{path}/{lab}", f"{_NAMES.get(name, name)} {label}", c, width,
                           col(name)))
    if "rho" in ch and "command" in ch:
        cmd, rho = ch["command"], ch["rho"]
        out += [
            _Series(f"/pitch/funnel_upper/{lab}", f"θ_cmd + ρ {label}", faint, 1.0,
                    lambda sl: cmd[sl, run] + rho[sl, run]),
            _Series(f"/pitch/funnel_lower/{lab}", f"θ_cmd − ρ {label}", faint, 1.0,
                    lambda sl: cmd[sl, run] - rho[sl, run]),
            _Series(f"/error/funnel/{lab}/upper", f"+ρ {label}", faint, 1.0,
                    lambda sl: rho[sl, run]),
            _Series(f"/error/funnel/{lab}/lower", f"−ρ {label}", faint, 1.0,
                    lambda sl: -rho[sl, run]),
        ]
    return out


def euler_to_quaternion_xyzw(phi_deg, theta_deg, psi_deg) -> np.ndarray:
    """Aerospace 3-2-1 (ψ, ϑ, φ) Euler angles → body-to-NED quaternions, shape (N, 4) xyzw."""
    hp, ht, hs = (np.radians(np.asarray(a, float)) / 2 for a in (phi_deg, theta_deg, psi_deg))
    cp, sp, ct, st, cs, ss = np.cos(hp), np.sin(hp), np.cos(ht), np.sin(ht), np.cos(hs), np.sin(hs)
    return np.stack([sp * ct * cs - cp * st * ss, cp * st * cs + sp * ct * ss,
                     cp * ct * ss - sp * st * cs, cp * ct * cs + sp * st * ss], axis=-1)


def _airframe(colour: RGB) -> rr.Boxes3D:
    """An 8 m fuselage, a delta-ish wing and a fin (body axes x forward, z down)."""
    body, wing, fin = _shade(colour, -0.2), colour, _shade(colour, 0.4)
    return rr.Boxes3D(half_sizes=[[4.0, 0.35, 0.35], [1.2, 2.2, 0.05], [0.7, 0.05, 0.8]],
                      centers=[[0.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [-3.2, 0.0, -0.9]],
                      colors=[body, wing, fin], fill_mode="solid")


# -- per-run logger ----------------------------------------------------------------------------
@dataclass
class _RunLog:
    """Streams one run (label) into the shared recording; an :class:`Observer`."""

    tel: Telemetry
    label: str
    result: RunResult | None = None
    sent: int = 0  # samples already sent
    seen: int = 0  # samples reported by the simulation
    series: list[_Series] = field(default_factory=list)
    t_ns: np.ndarray | None = None
    _last_send: float = 0.0
    _max_chunk: int = 0
    _wall0: float | None = None
    _sim0: float = 0.0
    _offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    _att_step: int = 1
    _psi0: float | None = None

    def _begin(self, result: RunResult) -> None:
        tel, rec = self.tel, self.tel.rec
        assert rec is not None
        self.result, self.sent, self.seen, self._wall0 = result, 0, 0, None
        self.t_ns = np.round(np.asarray(result.t, float) * 1e9).astype(np.int64)
        colour = tel.colour_for(self.label, result.controller)
        own_cmd = tel._command_owner.setdefault(_group(self.label), self.label) == self.label
        self.series = series_for(result, self.label, colour, run=tel.run, with_command=own_cmd)
        for s in self.series:
            rec.log(s.path, rr.SeriesLines(names=s.name, colors=[s.colour], widths=s.width),
                    static=True)
        lab = entity_label(self.label)
        self._offset = tel._vehicle_offset(self.label, result.controller)
        rec.log(f"/vehicle/{lab}", rr.TransformAxes3D(3.0), static=True)
        rec.log(f"/vehicle/{lab}/body", _airframe(colour), static=True)
        self._att_step = max(1, round(1.0 / (ATTITUDE_RATE_HZ * result.h)))
        self._psi0 = None
        props = {k: v for k, v in _flatten(result.params).items()
                 if isinstance(v, (bool, int, float, str))}
        if props:
            rec.send_property(lab, rr.AnyValues(**props))

    def on_chunk(self, result: RunResult, k0: int, k1: int) -> None:
        if result is not self.result:
            self._begin(result)
        self.seen = max(self.seen, k1)
        self._max_chunk = max(self._max_chunk, k1 - k0)
        now = time.perf_counter()
        final = k1 >= len(result.t) or k1 - k0 < self._max_chunk
        if final or self.tel.realtime or now - self._last_send >= self.tel.batch_s:
            self.flush()
        if self.tel.realtime:
            sim_end = k1 * result.h
            if self._wall0 is None:
                self._wall0, self._sim0 = now, sim_end
            delay = self._wall0 + (sim_end - self._sim0) - time.perf_counter()
            if delay > 0:
                time.sleep(delay)

    def flush(self) -> None:
        """Send every reported but unsent sample."""
        res, rec = self.result, self.tel.rec
        k0, k1 = self.sent, self.seen
        if res is None or rec is None or k1 <= k0 or self.t_ns is None:
            return
        sl = slice(k0, k1)
        idx = [rr.TimeColumn(TIMELINE, duration=self.t_ns[sl].astype("timedelta64[ns]"))]
        for s in self.series:
            vals = np.ascontiguousarray(s.values(sl), dtype=np.float64)
            rec.send_columns(s.path, indexes=idx, columns=rr.Scalars.columns(scalars=vals))
        self._send_attitude(res, k0, k1)
        self.sent, self._last_send = k1, time.perf_counter()

    def _send_attitude(self, res: RunResult, k0: int, k1: int) -> None:
        step, ch, run = self._att_step, res.channels, self.tel.run
        ks = np.arange(-(-k0 // step) * step, k1, step)
        if ks.size == 0 or not ch:
            return

        def angle(*names: str) -> np.ndarray:
            for n in names:
                if n in ch:
                    return ch[n][ks, run]
            return np.zeros(ks.size)

        psi = angle("psi_deg")
        if self._psi0 is None:
            self._psi0 = float(ch["psi_deg"][0, run]) if "psi_deg" in ch else 0.0
        quat = euler_to_quaternion_xyzw(angle("phi_deg"), angle("theta_abs_deg", "theta"),
                                        psi - self._psi0)
        quat[~np.all(np.isfinite(quat), axis=1)] = (0.0, 0.0, 0.0, 1.0)
        assert self.t_ns is not None and self.tel.rec is not None
        self.tel.rec.send_columns(
            f"/vehicle/{entity_label(self.label)}",
            indexes=[rr.TimeColumn(TIMELINE, duration=self.t_ns[ks].astype("timedelta64[ns]"))],
            columns=rr.Transform3D.columns(quaternion=quat,
                                           translation=np.tile(self._offset, (ks.size, 1))))


def _flatten(d: dict, prefix: str = "") -> dict:
    out: dict = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, f"{key}."))
        else:
            out[key] = v
    return out


class _NullObserver:
    def on_chunk(self, result: RunResult, k0: int, k1: int) -> None:
        pass


# -- the recording -----------------------------------------------------------------------------
class Telemetry:
    """One Rerun recording for one comparison; hands out per-run observers.

    ``default_path``: the .rrd used by ``save`` without a path and by the fallbacks (a headless
    ``spawn``, an unreachable ``connect``); a directory gets ``<recording_name>.rrd`` inside.
    ``realtime`` paces each run to wall-clock time. ``run`` selects which run of a vectorised
    batch is logged. ``keep_serving`` (serve): leave the web viewer running after
    :meth:`close` so it can still be browsed (its pid is printed); False stops it.
    """

    def __init__(self, mode: RerunMode | str, *, recording_name: str,
                 default_path: Path | str | None = None, realtime: bool = False,
                 app_id: str = APP_ID, run: int = 0, batch_s: float = 0.2,
                 keep_serving: bool = True) -> None:
        self.requested = parse_rerun_mode(mode) if isinstance(mode, str) else mode
        self.mode = self.requested
        self.recording_name, self.realtime, self.run = recording_name, realtime, run
        self.batch_s, self.keep_serving = batch_s, keep_serving
        self.default_path = Path(default_path) if default_path is not None else None
        self.path: Path | None = None
        self.web_url: str | None = None
        self.grpc_url: str | None = None
        self.server: subprocess.Popen | None = None
        self._runs: dict[str, _RunLog] = {}
        self._colours: dict[str, RGB] = {}  # run name (last label level) → base colour
        self._groups: dict[str, list[str]] = {}  # run name → groups seen
        self._command_owner: dict[str, str] = {}  # group → label that logs its command
        self.rec: rr.RecordingStream | None = None
        if self.mode.kind == "off":
            return
        if not re.fullmatch(r"[A-Za-z0-9_\- \[\]:]{1,180}", app_id):
            raise ValueError(f"invalid Rerun app id {app_id!r} (letters, digits, _ - space [ ] :)")
        self.rec = rr.RecordingStream(app_id, recording_id=str(uuid.uuid4()))
        self._open_sink()
        self.rec.send_recording_name(recording_name)
        self.rec.log("/vehicle", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)

    # sinks
    def _resolve_path(self, path: Path | None) -> Path:
        p = path or self.default_path
        if p is None:
            p = Path(tempfile.gettempdir())
        if p.is_dir() or not p.suffix:
            p = p / f"{_slug(self.recording_name)}.rrd"
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def _save(self, path: Path | None, why: str = "") -> None:
        assert self.rec is not None
        self.path = self._resolve_path(path)
        self.mode = RerunMode("save", path=self.path)
        if why:
            _say(f"{why}; saving the recording to {self.path} instead "
                 f"(open it with `rerun {self.path}`)")
        self.rec.save(self.path, default_blueprint=default_blueprint())

    def _open_sink(self) -> None:
        m, rec, bp = self.mode, self.rec, default_blueprint()
        assert rec is not None
        if m.kind == "save":
            self._save(m.path)
        elif m.kind == "spawn":
            if headless():
                self._save(None, "no display (DISPLAY and WAYLAND_DISPLAY are unset), "
                                 "cannot spawn a Rerun viewer")
                return
            rec.spawn(memory_limit=VIEWER_MEMORY_LIMIT, default_blueprint=bp)
        elif m.kind == "connect":
            u = urllib.parse.urlsplit(m.url)
            port = u.port or (443 if u.scheme == "rerun+https" else DEFAULT_GRPC_PORT)
            if not _listening(u.hostname or "127.0.0.1", port):
                self._save(None, f"no Rerun viewer is listening at {m.url} "
                                 "(start one with `rerun`)")
                return
            rec.connect_grpc(m.url, default_blueprint=bp)
        elif m.kind == "serve":
            self._serve(m, bp)

    def _serve(self, m: RerunMode, bp: rrb.Blueprint) -> None:
        assert self.rec is not None
        near = {"0.0.0.0": "127.0.0.1", "::": "::1"}.get(m.host, m.host)
        host = f"[{near}]" if ":" in near else near
        self.grpc_url = f"rerun+http://{host}:{m.port}/proxy"
        self.web_url = (f"http://{host}:{m.web_port}/?url="
                        f"{urllib.parse.quote(self.grpc_url, safe='')}")
        if _listening(near, m.port):
            _say(f"reusing the Rerun server already listening on {host}:{m.port}")
        else:
            self.server = _start_server(m)
            if not self.keep_serving:  # also on an exception or a crash of the caller
                atexit.register(self.stop_server)
        self.rec.connect_grpc(self.grpc_url, default_blueprint=bp)
        _say(f"Rerun web viewer: {self.web_url}  "
             f"(native viewer: `rerun --connect {self.grpc_url}`)")

    def _group_index(self, label: str, controller: str) -> tuple[int, int]:
        """(run-name index, group index) of a run, in order of appearance."""
        key = entity_label(label).rpartition("/")[2]
        self.base_colour(key, controller)
        groups = self._groups.setdefault(key, [])
        if _group(label) not in groups:
            groups.append(_group(label))
        return list(self._colours).index(key), groups.index(_group(label))

    def base_colour(self, name: str, controller: str = "") -> RGB:
        """One colour per run name (a label's last level): known controllers first, then the
        palette; ``controller`` (e.g. RunResult.controller) is the fallback key."""
        if name not in self._colours:
            used = set(self._colours.values())
            c = next((CONTROLLER_COLOURS[k] for k in (name, controller)
                      if k in CONTROLLER_COLOURS and CONTROLLER_COLOURS[k] not in used), None)
            if c is None:
                free = [p for p in (*CONTROLLER_COLOURS.values(), *_PALETTE) if p not in used]
                c = free[0] if free else _PALETTE[len(self._colours) % len(_PALETTE)]
            self._colours[name] = c
        return self._colours[name]

    def colour_for(self, label: str, controller: str = "") -> RGB:
        """The run name's colour, shaded for its 2nd, 3rd … group (case/plant)."""
        _, g = self._group_index(label, controller)
        base = self.base_colour(entity_label(label).rpartition("/")[2], controller)
        return _shade(base, (0.0, -0.35, 0.4, -0.6, 0.65)[g % 5])

    def _vehicle_offset(self, label: str, controller: str) -> np.ndarray:
        c, g = self._group_index(label, controller)
        return np.array([25.0 * g, 12.0 * c, 0.0])

    # public API
    def observer(self, label: str) -> Observer:
        """An observer for :func:`~asv_jsbsim.simulation.simulate` that streams run ``label``."""
        if self.rec is None:
            return _NullObserver()
        return self._runs.setdefault(label, _RunLog(self, label))

    def log_result(self, result: RunResult, label: str | None = None) -> None:
        """Log a finished run in one go (only its unsent part if it was streamed already)."""
        if self.rec is None:
            return
        label = label or result.controller
        log = self._runs.setdefault(label, _RunLog(self, label))
        if log.result is not result:
            log._begin(result)
        log.seen = max(log.seen, result.n_done)
        log.flush()

    def flush(self) -> None:
        """Send everything buffered by the observers."""
        for log in self._runs.values():
            log.flush()

    def close(self) -> Path | None:
        """Flush and finish the recording; returns the .rrd path when saved, else None."""
        if self.rec is None:
            return None
        self.flush()
        try:
            self.rec.flush(timeout_sec=10.0)
        except RuntimeError as exc:  # gRPC viewer went away
            _say(f"could not deliver all telemetry: {exc}")
        self.rec.disconnect()
        self.rec = None
        if self.server is not None:
            if self.keep_serving:
                _say(f"the Rerun web viewer keeps serving at {self.web_url} "
                     f"(pid {self.server.pid}; stop it with `kill {self.server.pid}`)")
            else:
                self.stop_server()
        return self.path

    def stop_server(self) -> None:
        """Stop the web viewer / gRPC server this object started (serve mode)."""
        proc, self.server = self.server, None
        if proc is None or proc.poll() is not None:
            return
        try:
            os.killpg(proc.pid, signal.SIGTERM)  # own session: the pgid is the pid
            proc.wait(timeout=5)
        except (ProcessLookupError, PermissionError):
            pass
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)

    def __enter__(self) -> Telemetry:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# -- helpers -----------------------------------------------------------------------------------
def _say(msg: str) -> None:
    print(f"rerun: {msg}", file=sys.stderr, flush=True)


def headless() -> bool:
    """True on Linux/BSD without an X11 or Wayland display (a spawned viewer would die)."""
    if sys.platform in ("darwin", "win32"):
        return False
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _listening(host: str, port: int, timeout: float = 0.3) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


def rerun_binary() -> str:
    """The real ``rerun`` executable (not the venv's Python wrapper, which forks it)."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform == "win32"
                                                 else "rerun")
        if exe.exists():
            return str(exe)
    except ImportError:
        pass
    found = shutil.which("rerun")
    if not found:
        raise RuntimeError("the `rerun` viewer binary was not found (install rerun-sdk)")
    return found


def _start_server(m: RerunMode, timeout_s: float = 15.0) -> subprocess.Popen:
    """Start ``rerun --serve-web --bind HOST`` in its own session; wait until it listens."""
    near = {"0.0.0.0": "127.0.0.1", "::": "::1"}.get(m.host, m.host)
    log = tempfile.NamedTemporaryFile(  # noqa: SIM115 - handed to the child
        "w+", prefix="rerun-serve-", suffix=".log", delete=False)
    cmd = [rerun_binary(), "--serve-web", "--bind", m.host, "--port", str(m.port),
           "--web-viewer-port", str(m.web_port), "--server-memory-limit", SERVER_MEMORY_LIMIT]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                            start_new_session=True)
    log.close()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            text = Path(log.name).read_text(errors="replace")
            tail = "\n".join(line for line in text.splitlines()[-5:] if line.strip())
            raise RuntimeError(f"the Rerun server exited (rc {proc.returncode}); is port "
                               f"{m.port} or {m.web_port} taken? Log {log.name}:\n{tail}")
        if _listening(near, m.port, 0.1) and _listening(near, m.web_port, 0.1):
            return proc
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGTERM)
    proc.wait(timeout=5)
    raise RuntimeError(f"the Rerun server did not listen on {m.host}:{m.port} within "
                       f"{timeout_s:g} s (log {log.name})")


__all__ = ["APP_ID", "ATTITUDE_RATE_HZ", "CONTROLLER_COLOURS", "DEFAULT_CONNECT_URL",
           "DEFAULT_MODE_TEXT", "TIMELINE", "RerunMode", "Telemetry", "default_blueprint",
           "euler_to_quaternion_xyzw", "headless", "parse_rerun_mode", "series_for"]

