"""``asv-jsbsim`` command line: one module per command, one error boundary here.

Every error a user can cause (bad scenario, flag, file, aircraft, output folder, an
untrimmable condition, an initial error outside the funnel) ends with one message on stderr and
exit status 2, never a traceback; a run that left the flight envelope keeps its results and
exits 1; Ctrl-C exits 130 keeping finished results. Anything else is a bug of the tool: one
line (the traceback with ``-v``) and exit status 3.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
import time
import traceback

from .. import __version__
from ..errors import (
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USAGE,
    AsvError,
    Terminated,
)
from . import (
    bench,
    catalogue,
    compare,
    export,
    montecarlo,
    reproduce,
    robustness,
    run,
    stock,
    tune,
    validate,
)
from .common import folder_argument, log, use_aircraft_root

__all__ = ["build_parser", "main"]

#: Exit status when stdout's reader went away (as a shell reports SIGPIPE: 128 + 13).
EXIT_BROKEN_PIPE = 141

#: Subcommand modules in the order of ``--help``; each has ``register(subparsers)``.
COMMANDS = (run, reproduce, montecarlo, validate, compare, robustness, tune, bench, export,
            stock, catalogue)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="asv-jsbsim", description="LADRC / LADRC-PPC pitch control of an air-breathing "
        "supersonic vehicle (Ming & Wang 2020) on a reduced model and on JSBSim.",
        epilog="Run `asv-jsbsim COMMAND --help` for a command's options.")
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    ap.add_argument("-v", "--verbose", action="count", default=0,
                    help="more messages (-v: debug messages and tracebacks of failures)")
    ap.add_argument("-q", "--quiet", action="store_true",
                    help="only warnings and errors (no progress)")
    ap.add_argument("--aircraft-root", type=folder_argument, default=None, metavar="DIR",
                    help="a JSBSim root folder holding your own aircraft/<name>/ (default: "
                         "$ASV_JSBSIM_ROOT, else the aircraft shipped with the tool)")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for mod in COMMANDS:
        mod.register(sub)
    return ap


def _configure_logging(verbose: int, quiet: bool) -> None:
    level = logging.WARNING if quiet else logging.DEBUG if verbose else logging.INFO
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    log.handlers[:] = [handler]
    log.setLevel(level)
    log.propagate = False


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as stop:  # argparse: --help (0) or a usage error (2)
        return int(stop.code or 0)
    _configure_logging(args.verbose, args.quiet)
    previous = _on_signals()
    try:
        use_aircraft_root(args.aircraft_root, announce=args.command != "stock")
        return int(args.func(args))
    except Terminated:
        print(f"\nasv-jsbsim {args.command}: terminated (SIGTERM); the files it had completed "
              "are kept", file=sys.stderr)
        return EXIT_TERMINATED
    except AsvError as err:
        print(f"asv-jsbsim {args.command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"\nasv-jsbsim {args.command}: interrupted; the files it had completed are kept",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # `asv-jsbsim ... | head`: the reader has what it wanted
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout
        return EXIT_BROKEN_PIPE
    except OSError as err:  # a file or folder the user named cannot be read or written
        where = f" ({err.filename})" if getattr(err, "filename", None) else ""
        print(f"asv-jsbsim {args.command}: error: {err.strerror or err}{where}",
              file=sys.stderr)
        return EXIT_USAGE
    except Exception as err:
        if args.verbose:
            traceback.print_exc()
        print(f"asv-jsbsim {args.command}: internal error: {type(err).__name__}: {err}"
              + ("" if args.verbose else " (run with -v for the traceback)")
              + "; please report it", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


#: A signal repeated within this time is the same stop delivered twice (``timeout`` signals
#: the command and then its whole process group, the command included).
_REPEAT_S = 0.5


def _on_signals() -> dict:
    """In the main thread: SIGTERM raises :class:`Terminated` (once: a repeated SIGTERM only
    asks again for what is under way), SIGINT raises KeyboardInterrupt (a repeat within
    ``_REPEAT_S`` is dropped, a later one interrupts the clean-up as usual). An exception
    raised a second time in the middle of the clean-up would skip it, or leave a process pool
    waiting on its workers at exit. Returns the previous handlers."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    state = {"terminated": False, "interrupted": -1e9}

    def stop(signum, frame):
        if not state["terminated"]:
            state["terminated"] = True
            raise Terminated()

    def interrupt(signum, frame):
        t = time.monotonic()
        repeat, state["interrupted"] = t - state["interrupted"] < _REPEAT_S, t
        if not repeat:
            raise KeyboardInterrupt

    return {signal.SIGTERM: signal.signal(signal.SIGTERM, stop),
            signal.SIGINT: signal.signal(signal.SIGINT, interrupt)}
