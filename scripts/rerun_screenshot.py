#!/usr/bin/env python3
"""Serve a Rerun recording to the web viewer on 127.0.0.1 and screenshot it in headless Chromium.

    .venv/bin/python scripts/rerun_screenshot.py out/run/case1_nominal-jsbsim.rrd shot.png
    .venv/bin/python scripts/rerun_screenshot.py rec.rrd shot.png --size 1600x1000 --wait 25

The file is served over HTTP and the web viewer by the stock ``rerun --serve-web URL``, both on
127.0.0.1 and free ports. Chromium runs headless with software WebGL (SwiftShader) and the
viewer's ``renderer=webgl``, driven over the DevTools protocol on a pipe (no extra Python
packages). The waits are real time: the viewer renders only while time passes, a virtual-time
screenshot comes out blank. Screenshots are repeated until two in a row are equal (loaded and
drawn). The first tab of a layout is what the screenshot shows.
"""

from __future__ import annotations

import argparse
import base64
import functools
import http.server
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
import urllib.request
from pathlib import Path

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--use-gl=swiftshader",
                  "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                  "--hide-scrollbars", "--remote-debugging-pipe"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rerun_binary() -> str:
    """The tool's own lookup of the viewer binary (the rerun-sdk wheel's, else PATH)."""
    from asv_jsbsim.output.telemetry.server import rerun_binary as find

    try:
        return find()
    except RuntimeError as err:
        sys.exit(f"rerun_screenshot: {err}")


def wait_listening(port: int, proc: subprocess.Popen, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            sys.exit(f"rerun_screenshot: the Rerun server exited (rc {proc.returncode})")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.1)
    sys.exit(f"rerun_screenshot: nothing listens on 127.0.0.1:{port}")


class DevTools:
    """The Chrome DevTools protocol over ``--remote-debugging-pipe`` (fd 3 in, fd 4 out)."""

    def __init__(self, chromium: str, profile: Path, size: tuple[int, int]) -> None:
        to_child_r, self._w = os.pipe()
        self._r, from_child_w = os.pipe()
        # the child reads commands on fd 3 and writes replies on fd 4
        def child_fds() -> None:
            r, w = os.dup(to_child_r), os.dup(from_child_w)  # above 4: dup2 cannot clobber
            while r <= 4 or w <= 4:
                r, w = os.dup(r), os.dup(w)
            os.dup2(r, 3)
            os.dup2(w, 4)

        cmd = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
               f"--window-size={size[0]},{size[1]}", "about:blank"]
        self.proc = subprocess.Popen(cmd, preexec_fn=child_fds, close_fds=False,
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, start_new_session=True)
        os.close(to_child_r)
        os.close(from_child_w)
        self._buf = b""
        self._id = 0
        self.session: str | None = None
        self.console: list[str] = []

    def _recv(self) -> dict:
        while b"\0" not in self._buf:
            chunk = os.read(self._r, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe")
            self._buf += chunk
        msg, _, self._buf = self._buf.partition(b"\0")
        return json.loads(msg)

    def call(self, method: str, params: dict | None = None, *, browser: bool = False) -> dict:
        self._id += 1
        msg: dict = {"id": self._id, "method": method, "params": params or {}}
        if self.session and not browser:
            msg["sessionId"] = self.session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._recv()
            self._event(reply)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def _event(self, msg: dict) -> None:
        """Keep the page's console errors and warnings (``--console`` prints them)."""
        p = msg.get("params", {})
        if msg.get("method") == "Runtime.consoleAPICalled" and p.get("type") in ("error",
                                                                                  "warning"):
            self.console.append(" ".join(str(a.get("value", a.get("description", "")))
                                         for a in p.get("args", [])))
        elif msg.get("method") == "Runtime.exceptionThrown":
            self.console.append(p.get("exceptionDetails", {}).get("text", "exception"))

    def open_page(self, url: str, size: tuple[int, int]) -> None:
        target = self.call("Target.createTarget", {"url": "about:blank"}, browser=True)
        att = self.call("Target.attachToTarget", {"targetId": target["targetId"],
                                                  "flatten": True}, browser=True)
        self.session = att["sessionId"]
        self.call("Emulation.setDeviceMetricsOverride", {
            "width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False})
        self.call("Page.enable")
        self.call("Runtime.enable")
        self.call("Page.navigate", {"url": url})

    def screenshot(self) -> bytes:
        return base64.b64decode(self.call("Page.captureScreenshot", {"format": "png"})["data"])

    def close(self) -> None:
        try:
            self.call("Browser.close", browser=True)
            self.proc.wait(timeout=10)
        except Exception:  # make sure it is gone
            pass
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=10)
        os.close(self._w)
        os.close(self._r)


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


class _Files(http.server.SimpleHTTPRequestHandler):
    """The recording's folder, readable by the viewer's page (another port: CORS)."""

    def end_headers(self) -> None:
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def log_message(self, *args) -> None:  # quiet
        pass


def serve_file(rrd: Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    """An HTTP server on 127.0.0.1 (free port) for ``rrd``; returns it and the file's URL."""
    handler = functools.partial(_Files, directory=str(rrd.parent))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    return httpd, f"http://127.0.0.1:{httpd.server_address[1]}/{urllib.parse.quote(rrd.name)}"


def palette(png: Path, colors: int) -> None:
    """Rewrite ``png`` with a palette of ``colors`` colours (a screenshot: ~3× smaller)."""
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(png) as im:
        small = im.convert("RGB").quantize(colors=colors)
    small.save(png, optimize=True)


def shoot(rrd: Path, png: Path, *, size: tuple[int, int], wait_s: float, chromium: str,
          settle_s: float = 0.0, max_wait_s: float = 300.0, colors: int = 256,
          url_only: bool = False) -> None:
    """Serve ``rrd`` and the web viewer on 127.0.0.1, load it in Chromium, screenshot it."""
    httpd, file_url = serve_file(rrd.resolve())
    web = free_port()
    viewer = subprocess.Popen(
        [rerun_binary(), "--serve-web", file_url, "--bind", "127.0.0.1", "--web-viewer-port",
         str(web)], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        wait_listening(web, viewer)
        url = (f"http://127.0.0.1:{web}/?url={urllib.parse.quote(file_url, safe='')}"
               "&renderer=webgl")
        if url_only:
            print(url, flush=True)
            viewer.wait()
            return
        with tempfile.TemporaryDirectory(prefix="rerun-shot-") as profile:
            dt = DevTools(chromium, Path(profile), size)
            try:
                dt.open_page(url, size)
                t0 = time.monotonic()
                time.sleep(wait_s)  # real time: the viewer loads and renders meanwhile
                shot = dt.screenshot()
                while settle_s and time.monotonic() - t0 < max_wait_s:
                    time.sleep(settle_s)  # until the picture stops changing: loaded
                    shot, last = dt.screenshot(), shot
                    if shot == last:
                        break
                png.write_bytes(shot)
                if colors:
                    palette(png, colors)
                for line in dt.console:  # (the examples list needs the internet: not shown)
                    if "panic" in line.lower() or ("error" in line.lower()
                                                   and "Failed to fetch" not in line):
                        print(f"  console: {line[:300]}", file=sys.stderr)
                print(f"{png}: {png.stat().st_size / 1e3:.0f} kB after "
                      f"{time.monotonic() - t0:.1f} s", file=sys.stderr)
            finally:
                dt.close()
    finally:
        stop(viewer)
        httpd.shutdown()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rrd", type=Path, help="the recording (.rrd)")
    ap.add_argument("png", type=Path, nargs="?", help="the screenshot to write (.png)")
    ap.add_argument("--size", default="1600x1000", help="viewport WIDTHxHEIGHT (default 1600x1000)")
    ap.add_argument("--wait", type=float, default=20.0,
                    help="seconds of real time before the first screenshot (default 20)")
    ap.add_argument("--settle", type=float, default=10.0, metavar="S",
                    help="then every S seconds another one, until two in a row are identical "
                         "(the viewer has loaded and drawn everything); 0: take the first "
                         "(default 10)")
    ap.add_argument("--max-wait", type=float, default=300.0, metavar="S",
                    help="give up settling after S seconds in all (default 300)")
    ap.add_argument("--colors", type=int, default=256,
                    help="save with a palette of this many colours (default 256; 0: full RGB)")
    ap.add_argument("--chromium", default=shutil.which("chromium") or "/usr/bin/chromium",
                    help="the Chromium executable (default: chromium on PATH)")
    ap.add_argument("--serve-only", action="store_true",
                    help="print the viewer URL and keep serving (Ctrl-C stops)")
    args = ap.parse_args()
    if not args.rrd.is_file():
        sys.exit(f"rerun_screenshot: {args.rrd}: no such file")
    if args.png is None and not args.serve_only:
        sys.exit("rerun_screenshot: give the PNG path (or --serve-only)")
    w, _, h = args.size.partition("x")
    shoot(args.rrd, args.png, size=(int(w), int(h)), wait_s=args.wait, chromium=args.chromium,
          settle_s=args.settle, max_wait_s=args.max_wait, colors=args.colors,
          url_only=args.serve_only)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
