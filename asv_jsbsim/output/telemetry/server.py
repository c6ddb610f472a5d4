"""Serving a recording to the web viewer (the stock ``rerun`` binary, bound to 127.0.0.1 by
default) and the probes around it."""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ...errors import TelemetryError
from .modes import DEFAULT_GRPC_PORT, RerunMode

__all__ = ["SERVER_MEMORY_LIMIT", "VIEWER_MEMORY_LIMIT", "headless", "listening", "rerun_binary",
           "say", "speaks_grpc", "start_server", "start_viewer", "stop"]

#: Viewer memory limit for ``spawn`` (Rerun's default is 75 % of system RAM).
VIEWER_MEMORY_LIMIT = "2GiB"
SERVER_MEMORY_LIMIT = "1GiB"


def say(msg: str) -> None:
    print(f"rerun: {msg}", file=sys.stderr, flush=True)


def headless() -> bool:
    """True on Linux/BSD without an X11 or Wayland display (a spawned viewer would die)."""
    if sys.platform in ("darwin", "win32"):
        return False
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def listening(host: str, port: int, timeout: float = 0.3) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


#: HTTP/2's client connection preface and an empty SETTINGS frame (RFC 9113, sect. 3.4)
_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])


def speaks_grpc(host: str, port: int, timeout: float = 1.0) -> bool:
    """Whether what listens at host:port answers as an HTTP/2 (gRPC) server does: with a
    SETTINGS frame. Rerun's viewer and server do; a web server or another service on that port
    does not, and streaming to it would lose the telemetry."""
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            sock.settimeout(timeout)
            sock.sendall(_H2_PREFACE)
            head = b""
            while len(head) < 9:
                part = sock.recv(9 - len(head))
                if not part:
                    return False
                head += part
    except OSError:
        return False
    return head[3] == 4  # frame type SETTINGS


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


_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _last_words(log, n: int = 3) -> str:
    """What a child wrote to the anonymous file ``log``, in one line: its ``Error`` lines if
    any, else its last ``n`` non-blank ones (colour codes removed)."""
    log.flush()
    log.seek(0)
    lines = [_ANSI.sub("", line).strip() for line in log.read().splitlines()]
    lines = [line for line in lines if line]
    errors = [line for line in lines if line.lower().startswith("error")]
    return " / ".join(errors or lines[-n:]) or "no output"


def _wait_listening(proc: subprocess.Popen, log, ports: list[tuple[str, int]], what: str,
                    timeout_s: float, settle_s: float) -> None:
    """Wait until ``proc`` listens on every (host, port) and still runs ``settle_s`` later;
    else stop it and raise TelemetryError with its last words."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise TelemetryError(f"{what} exited (rc {proc.returncode}): {_last_words(log)}")
        if all(listening(host, port, 0.1) for host, port in ports):
            settled = time.monotonic() + settle_s
            while time.monotonic() < settled:  # a viewer without a window binds, then exits
                if proc.poll() is not None:
                    raise TelemetryError(f"{what} exited right after starting (rc "
                                         f"{proc.returncode}): {_last_words(log)}")
                time.sleep(0.02)
            return
        time.sleep(0.05)
    _stop(proc)
    raise TelemetryError(f"{what} did not listen on "
                         f"{', '.join(f'{h}:{p}' for h, p in ports)} within {timeout_s:g} s: "
                         f"{_last_words(log)}")


def _stop(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)  # own session: the pgid is the pid
        proc.wait(timeout=5)
    except (ProcessLookupError, PermissionError):
        pass
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=5)


def _launch(args: list[str]):
    """``rerun ARGS`` in its own session (it outlives the command), its output in an anonymous
    file (nothing is left behind); (process, log)."""
    try:
        exe = rerun_binary()
    except RuntimeError as exc:
        raise TelemetryError(str(exc)) from None
    log = tempfile.TemporaryFile("w+", errors="replace")  # noqa: SIM115 - handed to the child
    try:
        proc = subprocess.Popen([exe, *args], stdin=subprocess.DEVNULL, stdout=log,
                                stderr=log, start_new_session=True)
    except OSError as exc:
        log.close()
        raise TelemetryError(f"could not start the Rerun viewer {exe}: {exc}") from None
    _CHILDREN.append(proc)
    return proc, log


#: Viewers and servers started by this process: they outlive it on purpose (the user watches).
_CHILDREN: list[subprocess.Popen] = []


def start_viewer(port: int = DEFAULT_GRPC_PORT, timeout_s: float = 15.0,
                 settle_s: float = 0.5) -> str:
    """The gRPC URL of a native viewer on 127.0.0.1:``port``: the one already listening there,
    or a new ``rerun --port PORT`` (own session: it stays open after the command, as Rerun's
    own spawn leaves it), once it listens and still runs ``settle_s`` later. A viewer that
    cannot open its window (DISPLAY set but no X server) binds its port, then exits: that,
    a missing ``rerun`` binary or a port held by another program raise TelemetryError."""
    url = f"rerun+http://127.0.0.1:{port}/proxy"
    if listening("127.0.0.1", port):
        if speaks_grpc("127.0.0.1", port):
            return url
        raise TelemetryError(f"port {port} is taken by a program that is not a Rerun viewer")
    proc, log = _launch(["--port", str(port), "--memory-limit", VIEWER_MEMORY_LIMIT,
                         "--expect-data-soon"])
    with log:
        _wait_listening(proc, log, [("127.0.0.1", port)], "the Rerun viewer", timeout_s,
                        settle_s)
    return url


def start_server(m: RerunMode, timeout_s: float = 15.0) -> subprocess.Popen:
    """Start ``rerun --serve-web --bind HOST`` in its own session; wait until it listens."""
    near = {"0.0.0.0": "127.0.0.1", "::": "::1"}.get(m.host, m.host)
    proc, log = _launch(["--serve-web", "--bind", m.host, "--port", str(m.port),
                         "--web-viewer-port", str(m.web_port),
                         "--server-memory-limit", SERVER_MEMORY_LIMIT])
    with log:
        try:
            _wait_listening(proc, log, [(near, m.port), (near, m.web_port)],
                            "the Rerun server", timeout_s, 0.0)
        except TelemetryError as exc:
            raise TelemetryError(f"{exc} (is port {m.port} or {m.web_port} taken?)") from None
    return proc


def stop(proc: subprocess.Popen) -> None:
    """Stop a viewer or server started here, if it still runs."""
    if proc.poll() is None:
        _stop(proc)
