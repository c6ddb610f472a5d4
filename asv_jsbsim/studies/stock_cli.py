"""The stock JSBSim command line (``jsbsim``, the wheel's script or the C++ program) run on an
export (:mod:`.export`): found, run in the export's folder with a timeout, killed with this
process, its CSV written under a journaled temporary name, its failure told in its own words."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import JSBSimError, UsageError
from ..files import PARTIAL_SUFFIX, check_no_link, note_partial, note_written

if TYPE_CHECKING:
    from .export import Export

__all__ = ["find_stock_cli", "run_stock_cli"]


def find_stock_cli(jsbsim: str | None) -> str:
    """The absolute path of the stock CLI: ``jsbsim`` (a path, relative to the current folder,
    or a name on PATH), by default the one beside this Python, else the one on PATH."""
    if jsbsim is None:
        found = shutil.which(str(Path(_python_dir()) / "jsbsim")) or shutil.which("jsbsim")
        if found is None:
            raise UsageError("the stock JSBSim executable was not found (give --jsbsim PATH)")
        return os.path.abspath(found)
    if not jsbsim.strip():
        raise UsageError("--jsbsim: empty path")
    p = Path(jsbsim).expanduser()
    if os.sep in jsbsim or (os.altsep and os.altsep in jsbsim) or p.exists():
        if not p.is_file() or not os.access(p, os.X_OK):
            raise UsageError(f"--jsbsim {jsbsim}: not an executable file")
        return str(p.resolve())
    found = shutil.which(jsbsim)
    if found is None:
        raise UsageError(f"--jsbsim {jsbsim}: no such executable on PATH")
    return os.path.abspath(found)


def _die_with_parent():
    """A ``preexec_fn`` that makes the child get SIGKILL when this process dies (Linux
    ``prctl(PR_SET_PDEATHSIG)``; a killed command leaves no stock JSBSim writing into its
    folder), or None elsewhere. libc is loaded here, before the fork: the child only calls it."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes

        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # pragma: no cover - no prctl
        return None
    parent = os.getpid()

    def arm() -> None:
        prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent died before that: go at once
            os._exit(1)

    return arm


def _kill(proc: subprocess.Popen) -> None:
    """Kill ``proc`` and everything it started (its own session), and reap it."""
    try:
        if hasattr(os, "killpg"):
            os.killpg(proc.pid, signal.SIGKILL)
        else:  # pragma: no cover - Windows
            proc.kill()
    except (ProcessLookupError, PermissionError):
        pass
    proc.communicate()


def run_stock_cli(exp: Export, jsbsim: str | None = None, timeout_s: float = 600.0) -> Path:
    """Run the stock ``jsbsim`` executable (see :func:`find_stock_cli`) on the export, in its
    folder, for at most ``timeout_s``; the CSV's path. JSBSim writes the CSV under a journaled
    temporary name (its ``--outputlogfile``), renamed when it has finished: a killed command
    leaves no truncated CSV under the final name."""
    exe = find_stock_cli(jsbsim)
    path = exp.folder / exp.csv_name
    path.unlink(missing_ok=True)  # never score the CSV of an earlier run
    tmp = exp.folder / f".{exp.csv_name}.{os.getpid()}{PARTIAL_SUFFIX}"
    check_no_link(tmp)
    note_partial(tmp)
    try:
        proc = subprocess.Popen([*exp.command(exe), "--nohighlight",
                                 f"--outputlogfile={tmp.name}"], cwd=exp.folder,
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, errors="replace",
                                start_new_session=True, preexec_fn=_die_with_parent())
    except OSError as err:
        raise UsageError(f"cannot run the stock JSBSim executable {exe}: "
                         f"{err.strerror or err}") from None
    try:
        stdout, stderr = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        _kill(proc)
        tmp.unlink(missing_ok=True)
        raise JSBSimError(f"{exe} did not finish within the timeout of {timeout_s:g} s "
                          "(stopped)") from None
    except BaseException:  # Ctrl-C, SIGTERM: the stock CLI goes, and its partial CSV
        _kill(proc)
        tmp.unlink(missing_ok=True)
        raise
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        raise JSBSimError(f"{exe} exited with {proc.returncode}: {_failure(stderr, stdout)}")
    if not tmp.is_file():
        raise JSBSimError(f"{exe} wrote no {exp.csv_name} in {exp.folder}")
    os.replace(tmp, path)
    note_written(path)
    return path


#: A line of JSBSim's log (the wheel's CLI prints it on stdout) naming the first cause.
_CAUSE = re.compile(r"Could not open file|could not be read|failed to open|does not exist|"
                    r"has problems in file|FATAL ERROR", re.IGNORECASE)


def _failure(stderr: str, stdout: str = "") -> str:
    """What made the stock CLI fail: the first cause JSBSim logged on stdout (with where, if
    it said), then the last meaningful lines of its errors (of a traceback, the message)."""
    message = _last_error(stderr)
    log = [ln.strip() for ln in stdout.splitlines()]
    at = next((i for i, ln in enumerate(log) if _CAUSE.search(ln)), None)
    if at is None or log[at] in message:
        return message
    cause = log[at]  # where: the nearest "In file ...: line N" before it
    where = next((ln for ln in reversed(log[:at + 1]) if re.match(r"In file .*: line \d+$", ln)),
                 None)
    return f"{cause}{f' ({where})' if where else ''}; then: {message}"


def _last_error(stderr: str) -> str:
    """The last meaningful lines of ``stderr`` (of a traceback, the message)."""
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    frames = [i for i, ln in enumerate(lines) if re.match(r'\s*File ".*", line \d+', ln)]
    if frames:  # the message: from the first unindented line after the last frame on
        rest = lines[frames[-1] + 1:]
        start = next((i for i, ln in enumerate(rest) if not ln[:1].isspace()), len(rest) - 1)
        lines = [re.sub(r"^[\w.]*(?:Error|Exception):\s*", "", ln) for ln in rest[start:]]
        lines = [ln for ln in lines if ln.strip()]
    return " | ".join(ln.strip() for ln in lines[-3:])[-500:] or "(no error message)"


def _python_dir() -> str:
    return str(Path(sys.executable).parent)
