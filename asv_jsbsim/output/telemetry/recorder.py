"""Rerun telemetry: stream or save the closed-loop time series for the Rerun viewer.

One :class:`Telemetry` owns one Rerun recording; every run of a command is logged into it under
its own label, so the runs overlay in the same plots::

    with Telemetry(parse_rerun_mode("save=out/run.rrd"), recording_name="case1") as tel:
        for ctrl in (ladrc, ppc):
            simulate(plant, ctrl, cmd, 10.0, observers=[tel.observer(ctrl.name)])

Sinks (:func:`~.modes.parse_rerun_mode`): ``spawn`` a native viewer (falls back to saving when none
starts), ``connect[=ADDR]`` to a running viewer, ``serve[=HOST:PORT[:WEB_PORT]]`` a
gRPC server with a web viewer (the stock ``rerun`` CLI, bound to 127.0.0.1 by default),
``save[=PATH.rrd]``, ``off``. Samples are decimated to ``rate_hz`` (min/max buckets) and sent
as chunks on the ``sim_time`` timeline (integer nanoseconds); the layout (``layout``: run,
comparison, validation, montecarlo) is sent when the recording closes. See docs/telemetry.md.
"""

from __future__ import annotations

import atexit
import os
import re
import subprocess
import tempfile
import urllib.parse
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from ...errors import TelemetryError
from ...files import PARTIAL_SUFFIX, check_no_link, note_partial, note_written
from ...sim.loop import Observer, RunResult
from .blueprints import blueprint
from .layout import CONTROLLER_COLOURS, LAYOUTS, PALETTE, RGB, colour_key, entity_label, shade, slug
from .modes import DEFAULT_GRPC_PORT, RerunMode, parse_rerun_mode
from .runlog import RunLog
from .server import headless, listening, say, speaks_grpc, start_server, start_viewer, stop

__all__ = ["APP_ID", "DEFAULT_RATE_HZ", "Telemetry"]

APP_ID = "asv_jsbsim"
#: Default logging rate: 10 ms min/max buckets keep a 1 kHz transient's peaks and edges.
DEFAULT_RATE_HZ = 100.0
_SHADES = (0.0, 0.4, 0.6, -0.35, 0.7)


class _NullObserver:
    def on_chunk(self, result: RunResult, k0: int, k1: int) -> None:
        pass


class Telemetry:
    """One Rerun recording for one command; hands out per-run observers.

    ``default_path``: the .rrd used by ``save`` without a path and by the fallbacks (a headless
    ``spawn``, an unreachable ``connect``); a directory gets ``<recording_name>.rrd`` inside.
    ``realtime`` paces each run to wall-clock time. ``run`` selects which run of a vectorised
    batch is logged. ``keep_serving`` (serve): leave the web viewer running after
    :meth:`close` so it can still be browsed (its pid is printed); False stops it.
    ``layout`` picks the blueprint (run, comparison, validation, montecarlo); ``rate_hz`` the
    logging rate (min/max buckets of 1/rate_hz; None logs every sample).
    """

    def __init__(self, mode: RerunMode | str, *, recording_name: str,
                 default_path: Path | str | None = None, realtime: bool = False,
                 app_id: str = APP_ID, run: int = 0, batch_s: float = 0.2,
                 keep_serving: bool = True, layout: str = "run",
                 rate_hz: float | None = DEFAULT_RATE_HZ) -> None:
        if layout not in LAYOUTS:
            raise ValueError(f"unknown telemetry layout {layout!r}; expected one of "
                             f"{', '.join(LAYOUTS)}")
        if rate_hz is not None and not (rate_hz > 0 and np.isfinite(rate_hz)):
            raise ValueError(f"telemetry rate must be a positive number of Hz, got {rate_hz!r}")
        self.requested = parse_rerun_mode(mode) if isinstance(mode, str) else mode
        self.mode = self.requested
        self.recording_name, self.realtime, self.run = recording_name, realtime, run
        self.batch_s, self.keep_serving = batch_s, keep_serving
        self.layout, self.rate_hz = layout, rate_hz
        self.default_path = Path(default_path) if default_path is not None else None
        self.path: Path | None = None
        self.web_url: str | None = None
        self.grpc_url: str | None = None
        self.server: subprocess.Popen | None = None
        self._runs: dict[str, RunLog] = {}
        self._by_result: dict[int, RunLog] = {}  # id(RunResult) → the log that holds its data
        self._colours: dict[str, RGB] = {}  # colour key (controller or plant) → base colour
        self._variants: dict[str, list[str]] = {}  # colour key → label tails seen (shades)
        self._command_owner: dict[str, str] = {}  # group → label that logs its command
        self._metrics: list[tuple[str, str]] = []  # Monte Carlo histograms: (key, title)
        self._summary = False
        self.rec: rr.RecordingStream | None = None
        self._writing: Path | None = None  #: the .partial file being streamed to (save)
        if self.mode.kind == "off":
            return
        if not re.fullmatch(r"[A-Za-z0-9_\- \[\]:]{1,180}", app_id):
            raise ValueError(f"invalid Rerun app id {app_id!r} (letters, digits, _ - space [ ] :)")
        self.rec = rr.RecordingStream(app_id, recording_id=str(uuid.uuid4()))
        self._open_sink()
        self.rec.send_recording_name(recording_name)
        if layout == "run":
            self.rec.log("/vehicle", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)

    @property
    def live(self) -> bool:
        """Streaming to a viewer (spawn, connect, serve) rather than to a file."""
        return self.mode.kind in ("spawn", "connect", "serve")

    # sinks
    def _resolve_path(self, path: Path | None) -> Path:
        p = path or self.default_path
        if p is None:
            p = Path(tempfile.gettempdir())
        if p.is_dir() or not p.suffix:
            p = p / f"{slug(self.recording_name)}.rrd"
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def _save(self, path: Path | None, why: str = "") -> None:
        assert self.rec is not None
        self.path = self._resolve_path(path)
        self.mode = RerunMode("save", path=self.path)
        if why:
            say(f"{why}; saving the recording to {self.path} instead "
                 f"(open it with `rerun {self.path}`)")
        # one run: a first layout now (a viewer opening the file sees it while the data load)
        # and the final one, which knows the runs, in close(); the other layouts differ too
        # much from a first guess: close() rewrites the file with the final layout in front
        first = blueprint(self.layout, []) if self.layout == "run" else None
        # written under a hidden ``.partial`` name, renamed in close(): a killed command
        # leaves no truncated .rrd under the final name (the next run in the folder removes it)
        self._writing = self.path.with_name(f".{self.path.name}.{os.getpid()}{PARTIAL_SUFFIX}")
        check_no_link(self._writing)
        note_partial(self._writing)
        self.rec.save(self._writing, default_blueprint=first)

    def _open_sink(self) -> None:
        m, rec = self.mode, self.rec
        assert rec is not None
        if m.kind == "save":
            self._save(m.path)
            return
        bp = blueprint(self.layout, [])
        if m.kind == "spawn":
            if headless():
                self._save(None, "no display (DISPLAY and WAYLAND_DISPLAY are unset), "
                                 "cannot spawn a Rerun viewer")
                return
            try:
                url = start_viewer(m.port)
            except TelemetryError as exc:
                self._save(None, f"cannot spawn a Rerun viewer ({exc})")
                return
            rec.connect_grpc(url, default_blueprint=bp)
        elif m.kind == "connect":
            u = urllib.parse.urlsplit(m.url)
            port = u.port or (443 if u.scheme == "rerun+https" else DEFAULT_GRPC_PORT)
            host = u.hostname or "127.0.0.1"
            if not listening(host, port):
                self._save(None, f"no Rerun viewer is listening at {m.url} "
                                 "(start one with `rerun`)")
                return
            if u.scheme == "rerun+http" and not speaks_grpc(host, port):  # (TLS: not probed)
                self._save(None, f"what listens at {m.url} does not answer as a Rerun viewer "
                                 "(no gRPC)")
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
        if listening(near, m.port):
            if not speaks_grpc(near, m.port):
                raise TelemetryError(
                    f"--rerun serve: port {m.port} on {m.host} is taken by a program that is "
                    f"not a Rerun server; choose others with serve=HOST:PORT:WEB_PORT")
            say(f"reusing the Rerun server already listening on {host}:{m.port}")
        else:
            if listening(near, m.web_port):
                raise TelemetryError(
                    f"--rerun serve: the web viewer's port {m.web_port} on {m.host} is taken; "
                    f"choose another with serve=HOST:PORT:WEB_PORT")
            self.server = start_server(m)
            if not self.keep_serving:  # also on an exception or a crash of the caller
                atexit.register(self.stop_server)
        self.rec.connect_grpc(self.grpc_url, default_blueprint=bp)
        say(f"Rerun web viewer: {self.web_url}  "
             f"(native viewer: `rerun --connect {self.grpc_url}`)")

    def _blueprint(self) -> rrb.Blueprint:
        views = [log.view() for log in self._runs.values() if log.result is not None]
        return blueprint(self.layout, views, metrics=self._metrics, summary=self._summary)

    def _send_blueprint(self) -> None:
        assert self.rec is not None
        self.rec.send_blueprint(self._blueprint(), make_active=True, make_default=True)

    def _layout_in_front(self) -> None:
        """Rewrite the saved file as its layout followed by its data: the viewer shows the
        final layout, paused at t = 0, from the first chunk on."""
        assert self.path is not None and self.rec is not None and self._writing is not None
        src, tmp = self._writing, self.path.with_name(f".{self.path.name}.tmp{PARTIAL_SUFFIX}")
        note_partial(tmp)
        out = rr.RecordingStream(self.rec.get_application_id() or APP_ID,
                                 recording_id=self.rec.get_recording_id())
        try:
            out.save(tmp, default_blueprint=self._blueprint())
            rr.send_chunks(RrdReader(src).stream(), recording=out)
            out.disconnect()
            os.replace(tmp, src)
        except (OSError, ValueError, RuntimeError) as exc:  # keep the file as written
            say(f"could not put the layout in front of {self.path} ({exc}); "
                "the viewer lays it out")
            tmp.unlink(missing_ok=True)

    # what the run logs ask
    def decimation(self, h: float) -> int:
        """Samples per min/max bucket for sample period ``h``."""
        if self.rate_hz is None:
            return 1
        return max(1, int(1.0 / (self.rate_hz * h) + 1e-9))

    def base_colour(self, key: str) -> RGB:
        """One colour per controller or plant: the known ones first, then the palette."""
        if key not in self._colours:
            used = set(self._colours.values())
            c = CONTROLLER_COLOURS.get(key)
            if c is None or c in used:
                free = [p for p in (*PALETTE, *CONTROLLER_COLOURS.values()) if p not in used]
                c = free[0] if free else PALETTE[len(self._colours) % len(PALETTE)]
            self._colours[key] = c
        return self._colours[key]

    def colour_for(self, label: str, controller: str = "") -> RGB:
        """The colour of the label's controller (or plant), the same in every panel and group;
        runs that differ below it (Monte Carlo: nominal, worst runs) get lighter shades."""
        key = colour_key(label, controller)
        base = self.base_colour(key)
        parts = entity_label(label).split("/")
        tail = "/".join(parts[parts.index(key) + 1:]) if key in parts else ""
        if not tail:
            return base
        seen = self._variants.setdefault(key, [])
        if tail not in seen:
            seen.append(tail)
        return shade(base, _SHADES[seen.index(tail) % len(_SHADES)])

    def display_name(self, label: str) -> str:
        """The run's name in legends: its last level (the whole label in a Monte Carlo)."""
        parts = [p.strip() for p in label.split("/") if p.strip()] or ["run"]
        return " ".join(parts) if self.layout == "montecarlo" else parts[-1]

    def command_owner(self, group: str, label: str) -> bool:
        """Whether run ``label`` logs the command of its group (the group's first run does)."""
        return self._command_owner.setdefault(group, label) == label

    def first_log_of(self, result: RunResult, log: RunLog) -> RunLog | None:
        """The log that already holds this very run (the same RunResult under another label)."""
        first = self._by_result.get(id(result))
        if first is not None and first is not log and first.result is result:
            return first
        self._by_result[id(result)] = log
        return None

    def log_of_data(self, data: str) -> RunLog | None:
        return next((g for g in self._runs.values() if g.data == data and not g.alias), None)

    def run_started(self, log: RunLog) -> None:
        if self.live:  # a viewer is watching: lay out the runs known so far
            self._send_blueprint()

    # public API
    def observer(self, label: str) -> Observer:
        """An observer for :func:`~asv_jsbsim.sim.loop.simulate` that streams run ``label``."""
        if self.rec is None:
            return _NullObserver()
        return self._runs.setdefault(label, RunLog(self, label))

    def log_result(self, result: RunResult, label: str | None = None) -> None:
        """Log a finished run in one go (only its unsent part if it was streamed already)."""
        if self.rec is None:
            return
        label = label or result.controller
        log = self._runs.setdefault(label, RunLog(self, label))
        if log.result is not result:
            log._begin(result)
        log.seen = max(log.seen, result.n_done)
        log.flush()

    def log_distributions(self, values: Mapping[str, Mapping[str, Sequence[float | None]]],
                          titles: Mapping[str, str] | None = None, bins: int = 20) -> None:
        """Histograms of per-run results, ``values[metric][controller]`` (None and NaN are
        skipped): one bar chart per metric and controller, binned over its own range."""
        if self.rec is None:
            return
        for metric, per in values.items():
            for c, v in per.items():
                x = np.array([np.nan if a is None else a for a in v], float)
                x = x[np.isfinite(x)]
                if x.size == 0:
                    continue
                lo, hi = float(x.min()), float(x.max())
                pad = 0.5 * (hi - lo) / bins if hi > lo else 0.5 * max(abs(lo), 1e-9)
                counts, edges = np.histogram(x, bins=bins, range=(lo - pad, hi + pad))
                key = f"{slug(metric)}/{slug(c)}"
                self.rec.log(f"/montecarlo/{key}",
                             rr.BarChart(counts.astype(np.float64),
                                         abscissa=(edges[:-1] + edges[1:]) / 2,
                                         widths=np.full(bins, 0.9 * (edges[1] - edges[0]),
                                                        np.float32),
                                         color=self.base_colour(colour_key(c))),
                             static=True)
                title = (titles or {}).get(metric, metric)
                self._metrics.append((key, f"{c}: {title}"))

    def log_summary(self, markdown: str) -> None:
        """A Markdown text shown beside the runs (the Monte Carlo summary table)."""
        if self.rec is None:
            return
        self.rec.log("/montecarlo/summary",
                     rr.TextDocument(markdown, media_type=rr.MediaType.MARKDOWN), static=True)
        self._summary = True

    def flush(self) -> None:
        """Send everything buffered by the observers."""
        for log in self._runs.values():
            log.flush()

    def close(self, *, failed: bool = False) -> Path | None:
        """Flush, send the layout and finish the recording; returns the .rrd path when saved,
        else None. ``failed``: the command is failing; a saved recording that holds no flight
        is removed (nothing was flown), one that does is kept, and that is said."""
        if self.rec is None:
            return None
        if failed and self._writing is not None and not self._summary and not any(
                log.seen for log in self._runs.values()):  # a file holding no flight
            self.rec.disconnect()
            self._writing.unlink(missing_ok=True)
            self._writing = self.rec = None
            return None
        if failed and self.mode.kind == "save":
            say(f"the recording of the flights before the failure is kept: {self.path}")
        self.flush()
        rewrite = self.mode.kind == "save" and self.layout != "run"
        if not rewrite:
            self._send_blueprint()
        try:
            self.rec.flush(timeout_sec=10.0)
        except RuntimeError as exc:  # gRPC viewer went away
            say(f"could not deliver all telemetry: {exc}")
        self.rec.disconnect()
        if rewrite:
            self._layout_in_front()
        if self._writing is not None:
            os.replace(self._writing, self.path)
            note_written(self.path)
            self._writing = None
        self.rec = None
        if self.server is not None:
            if self.keep_serving:
                say(f"the Rerun web viewer keeps serving at {self.web_url} "
                     f"(pid {self.server.pid}; stop it with `kill {self.server.pid}`)")
            else:
                self.stop_server()
        return self.path

    def stop_server(self) -> None:
        """Stop the web viewer / gRPC server this object started (serve mode)."""
        proc, self.server = self.server, None
        if proc is not None:
            stop(proc)

    def __enter__(self) -> Telemetry:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

