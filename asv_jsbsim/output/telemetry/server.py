"""Serving a recording to the web viewer (the stock ``rerun`` binary, bound to 127.0.0.1 by
default) and the probes around it."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ...errors import TelemetryError
from .modes import RerunMode

__all__ = ["SERVER_MEMORY_LIMIT", "VIEWER_MEMORY_LIMIT", "headless", "listening", "rerun_binary",
           "say", "start_server"]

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


def start_server(m: RerunMode, timeout_s: float = 15.0) -> subprocess.Popen:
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
            raise TelemetryError(f"the Rerun server exited (rc {proc.returncode}); is port "
                                 f"{m.port} or {m.web_port} taken? Log {log.name}:\n{tail}")
        if listening(near, m.port, 0.1) and listening(near, m.web_port, 0.1):
            proc.log_path = Path(log.name)  # type: ignore[attr-defined]  # removed on stop
            return proc
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGTERM)
    proc.wait(timeout=5)
    raise TelemetryError(f"the Rerun server did not listen on {m.host}:{m.port} within "
                         f"{timeout_s:g} s (log {log.name})")

