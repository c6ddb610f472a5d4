"""What every subcommand shares: logging, progress, output folders, telemetry, scenario and
controller selection, shared flags."""

from __future__ import annotations

import argparse
import logging
import os
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from ..errors import ScenarioError, UsageError
from ..output.timeseries import TIMESERIES_FORMATS
from ..scenario.build import controller_names
from ..scenario.load import find_scenario, load_scenario
from ..scenario.schema import Scenario

T = TypeVar("T")

__all__ = [
    "GLOBAL_FLAGS",
    "add_loop_flag",
    "add_out_flags",
    "add_telemetry_flags",
    "add_timeseries_flag",
    "aircraft_fallback",
    "check_file_target",
    "folder",
    "folder_argument",
    "log",
    "make_telemetry",
    "progress_printer",
    "recording_note",
    "scenario_and_controllers",
    "timeseries_format",
    "use_aircraft_root",
    "with_loop",
    "written_summary",
]

log = logging.getLogger("asv_jsbsim")


def folder_argument(text: str) -> Path:
    """A folder argument: ``~`` expanded, an empty string refused (it would mean '.')."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a folder, got an empty string")
    return Path(text).expanduser()


#: -v/-q accepted after the subcommand too (``asv-jsbsim run x -v``).
GLOBAL_FLAGS = argparse.ArgumentParser(add_help=False)
GLOBAL_FLAGS.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                          help="more messages (-v: debug messages and tracebacks of failures)")
GLOBAL_FLAGS.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                          help="only warnings and errors (no progress)")
GLOBAL_FLAGS.add_argument("--aircraft-root", type=folder_argument, default=argparse.SUPPRESS,
                          metavar="DIR",
                          help="a JSBSim root folder holding your own aircraft/<name>/ "
                               "(default: $ASV_JSBSIM_ROOT, else the aircraft shipped with "
                               "the tool)")


def use_aircraft_root(root: Path | None, *, announce: bool = True) -> None:
    """Make ``root`` the JSBSim root of this process and of the worker processes it starts;
    ``announce`` a root other than the shipped one (stock flies from --source instead)."""
    from ..resources import ROOT_ENV, jsbsim_root

    if root is not None:
        if not (root / "aircraft").is_dir():
            raise UsageError(f"--aircraft-root {root}: no aircraft/ folder in it (a JSBSim root "
                             "holds aircraft/<name>/<name>.xml)")
        os.environ[ROOT_ENV] = str(root.resolve())
    if announce and os.environ.get(ROOT_ENV, "").strip():  # a forgotten variable changes all
        log.info(f"aircraft from {jsbsim_root()} (--aircraft-root or ${ROOT_ENV})")


def add_telemetry_flags(p: argparse.ArgumentParser) -> None:
    """``--rerun MODE``, ``--rerun-rate HZ`` and ``--realtime``."""
    p.add_argument("--rerun", metavar="MODE", default=None,
                   help="spawn | connect[=ADDR] | serve[=HOST[:PORT[:WEB_PORT]]] | "
                        "save[=PATH.rrd] | off (default: save a .rrd in the output folder, "
                        "unless the scenario's outputs.rerun is false)")
    p.add_argument("--rerun-rate", metavar="HZ", default=None,
                   help="logging rate of the recording: the min and max of each 1/HZ bucket are "
                        "kept, so peaks and edges stay (default 100; 'full' logs every sample)")
    p.add_argument("--realtime", action="store_true",
                   help="pace the simulation to wall-clock time (live viewing; needs --rerun "
                        "spawn, connect or serve)")


def folder(text: str) -> Path:
    """argparse type of an output folder: a non-empty path."""
    if not text.strip():
        raise argparse.ArgumentTypeError("the folder must not be empty")
    if "\0" in text:
        raise argparse.ArgumentTypeError("the folder name contains a NUL byte")
    return Path(text)


def add_out_flags(p: argparse.ArgumentParser, default: str | Path, *,
                  resume: bool = False, overwrite_also: str = "") -> None:
    """``--out DIR`` (default: None, i.e. ``default`` as described) and ``--overwrite`` (and
    ``--resume``); ``overwrite_also``: other files --overwrite replaces, for its help."""
    p.add_argument("--out", type=folder, default=None, metavar="DIR",
                   help=f"output folder (default: {default})")
    if resume:
        g = p.add_mutually_exclusive_group()
        g.add_argument("--resume", action="store_true",
                       help="finish the study in --out: run only the missing (run, controller) "
                            "pairs")
        g.add_argument("--overwrite", action="store_true",
                       help="replace earlier results in --out")
    else:
        p.add_argument("--overwrite", action="store_true",
                       help="replace earlier results in --out" + (
                           f" and an existing {overwrite_also}" if overwrite_also else "")
                       + " (default: refuse)")


def add_timeseries_flag(p: argparse.ArgumentParser) -> None:
    """``--timeseries {parquet,csv,both,off}``."""
    p.add_argument("--timeseries", choices=TIMESERIES_FORMATS, default=None,
                   help="time-series files: one tidy timeseries.parquet (columns with units; "
                        "pandas.read_parquet loads it), CSV per run, both, or off "
                        "(default parquet, unless the scenario's outputs.timeseries is false)")


def _in(out: Path, f) -> str | None:
    """``f`` relative to ``out``, or None for a file elsewhere."""
    try:
        return Path(f).resolve().relative_to(out.resolve()).as_posix()
    except ValueError:
        return None


def written_summary(out: Path, files) -> str:
    """"wrote N files to OUT: a, b" (paths relative to OUT); a file written elsewhere (a
    ``--rerun save=PATH`` recording) is named with its own path."""
    rel = [(f, _in(out, f)) for f in files]
    inside = [r for _, r in rel if r is not None]
    outside = [str(f) for f, r in rel if r is None]
    text = f"wrote {len(inside)} files to {out}: " + ", ".join(inside)
    return text + (f"; and {', '.join(outside)}" if outside else "")


def recording_note(out: Path, rrd) -> str:
    """", NAME.rrd" for a recording in ``out``, "; and the recording PATH" for one elsewhere,
    "" for none."""
    if not rrd:
        return ""
    rel = _in(out, rrd)
    return f", {rel}" if rel is not None else f"; and the recording {rrd}"


def timeseries_format(args: argparse.Namespace, enabled: bool = True) -> str:
    """The --timeseries format; without the flag, parquet or (``enabled`` false: the
    scenario's outputs.timeseries) off. An explicit flag wins over the scenario."""
    fmt = getattr(args, "timeseries", None)
    return fmt if fmt is not None else ("parquet" if enabled else "off")


def add_loop_flag(p: argparse.ArgumentParser) -> None:
    """``--loop python|jsbsim``: where the JSBSim plant's loop runs (overrides [plant] loop)."""
    p.add_argument("--loop", choices=["python", "jsbsim"], default=None,
                   help="JSBSim plant: run the controller, command, events and metrics in "
                        "Python between fdm.run() calls, or inside JSBSim as its systems "
                        "(default: the scenario's [plant] loop, python)")


def with_loop(sc: Scenario, loop: str | None, plant: str | None = None) -> Scenario:
    """``sc`` with ``[plant] loop`` set to ``loop`` (unchanged for None); ``plant``: the plant
    the command flies (``--loop jsbsim`` means nothing for the reduced model: refused)."""
    if loop is None:
        return sc
    if loop == "jsbsim" and (plant or sc.plant.kind) == "reduced":
        raise UsageError("--loop jsbsim: the loop inside JSBSim needs the JSBSim plant "
                         "(--plant jsbsim); this command flies the reduced model")
    return sc.model_copy(update={"plant": sc.plant.model_copy(update={"loop": loop})})


def aircraft_fallback(load: Callable[[], T]) -> tuple[T, bool]:
    """``load()`` (reads a scenario); if it fails because the user's aircraft root
    (--aircraft-root, $ASV_JSBSIM_ROOT) has no folder of the scenario's aircraft, ``load()``
    again against the shipped aircraft. Returns (result, whether it fell back), for commands
    that do not fly the scenario's aircraft (``stock``) or only write a file (``init``)."""
    from ..resources import ROOT_ENV, shipped_aircraft

    try:
        return load(), False
    except ScenarioError as err:
        missing = re.compile(r"plant\.aircraft: aircraft '[^']+' not found: no folder ")
        if not os.environ.get(ROOT_ENV, "").strip() or not any(
                missing.match(p) for p in err.problems):
            raise  # another problem (a broken aircraft of the user's) is the user's to see
    with shipped_aircraft():
        return load(), True


def scenario_and_controllers(name: str, controller: str | None) -> tuple[Scenario, list[str]]:
    """Load a scenario (file or shipped name) and the requested controllers of it."""
    sc = load_scenario(find_scenario(name))
    return sc, controller_names(sc, controller)


def _rate(text: str) -> float | None:
    """``--rerun-rate``: Hz (> 0), or ``full`` (None: every sample)."""
    if text.strip().lower() in ("full", "all"):
        return None
    try:
        rate = float(text)
    except ValueError:
        rate = float("nan")
    if not 0 < rate < float("inf"):
        raise UsageError(f"--rerun-rate {text!r}: expected a rate in Hz > 0, or 'full'")
    return rate


def make_telemetry(args: argparse.Namespace, out: Path, name: str, *, enabled: bool = True,
                   layout: str = "run"):
    """The Rerun recording asked for by ``--rerun`` (None for ``off``, or without the flag
    for a disabled output: ``enabled`` false);
    ``layout`` is the kind of recording (run, comparison, validation, montecarlo)."""
    mode = getattr(args, "rerun", None)
    realtime = getattr(args, "realtime", False)
    if mode == "off" or (mode is None and not enabled):  # an explicit --rerun wins
        if realtime:
            log.warning("--realtime has no effect without telemetry (--rerun off or "
                        "outputs.rerun = false)")
        return None
    from ..output.telemetry import Telemetry, parse_rerun_mode

    try:
        parsed = parse_rerun_mode("save" if mode is None else mode)
    except ValueError as err:
        raise UsageError(f"--rerun: {err}") from None
    if realtime and parsed.kind == "save":
        log.warning("--realtime paces a live view; with --rerun save it only slows the run")
    if parsed.kind == "save" and parsed.path is not None:
        check_file_target(parsed.path, "--rerun save", overwrite=getattr(
            args, "overwrite", False) or getattr(args, "resume", False))
    rate = getattr(args, "rerun_rate", None)
    extra = {} if rate is None else {"rate_hz": _rate(rate)}
    return Telemetry(parsed, recording_name=name, default_path=out / f"{name}.rrd",
                     realtime=realtime, layout=layout, **extra)


def close_after_failure(tel) -> None:
    """Close a command's recording while the command fails (``Telemetry.close(failed=True)``);
    a problem closing it is a warning, so that the command's own error is the one reported."""
    if tel is None:
        return
    try:
        tel.close(failed=True)
    except Exception as err:
        log.warning(f"could not finish the recording: {type(err).__name__}: {err}")


def check_file_target(path: Path, what: str, *, overwrite: bool | None = None) -> None:
    """A file the user named for writing: its folder must be creatable and writable; with
    ``overwrite`` given, an existing file is refused unless it is true."""
    from ..files import check_folder_path

    if path.is_dir():
        raise UsageError(f"{what}={path}: is a folder; give a file path")
    try:
        check_folder_path(path.parent)
    except UsageError as err:
        raise UsageError(f"{what}={path}: {err}") from None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UsageError(f"{what}={path}: cannot create {path.parent} "
                         f"({err.strerror or err})") from None
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise UsageError(f"{what}={path}: the folder {path.parent} is not writable")
    if overwrite is not None and path.exists() and not overwrite:
        raise UsageError(f"{what}={path}: the file exists; use --overwrite to replace it")


def progress_printer(stream=None) -> Callable[[str, int, int], None]:
    """Progress of each labelled task: a tqdm bar (percentage, elapsed, ETA) redrawn in place on
    a terminal; in a log, a plain line at the start, every 5 s and at the end; none with -q."""
    stream = stream or sys.stderr
    tty = stream.isatty()
    bars: dict[str, object] = {}
    lines: dict[str, list[float]] = {}

    def bar(label: str, k: int, n: int) -> None:
        from tqdm import tqdm

        b = bars.get(label)
        if b is None:
            b = bars[label] = tqdm(total=n, desc=label, file=stream, unit="", leave=True,
                                   mininterval=0.2, dynamic_ncols=True,
                                   bar_format="{desc}: {percentage:5.1f}% |{bar:20}| "
                                              "{n_fmt}/{total_fmt} [{elapsed}<{remaining}]")
        b.update(max(min(k, n) - b.n, 0))  # type: ignore[attr-defined]
        if k >= n:
            b.close()  # type: ignore[attr-defined]
            del bars[label]

    def line(label: str, k: int, n: int) -> None:
        now = time.monotonic()
        t0, last = lines.setdefault(label, [now, -1e9])
        done = k >= n
        if not done and k and now - last < 5.0:
            return
        lines[label][1] = now
        frac, el = min(k / max(n, 1), 1.0), now - t0
        eta = f", eta {el / frac - el:.1f} s" if 0 < frac < 1 else ""
        stream.write(f"{label}: {100 * frac:5.1f} % ({k}/{n}), elapsed {el:.1f} s{eta}\n")
        stream.flush()
        if done:
            del lines[label]

    def show(label: str, k: int, n: int) -> None:
        if log.isEnabledFor(logging.INFO):
            (bar if tty else line)(label, k, n)

    return show
