"""Timing helpers of the benchmarks: wall and CPU clocks, best of repeats, the shipped Case 3
scenario, progress."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

from ..errors import JSBSimError
from ..scenario.load import find_scenario, load_scenario
from .config import CASE1, CASE3

__all__ = ["Progress", "Timing", "best", "case1", "case3", "cpu", "cpu_best", "now", "quiet",
           "ratio", "require_ok", "say", "wall"]

Progress = Callable[[str], None]


def now() -> float:
    return time.perf_counter()


def cpu() -> float:
    return time.process_time()


def best(xs: Iterable[float]) -> float:
    return min(xs)


Timing = tuple[float, float]  # (wall s, CPU s of this process)


def wall(xs: Iterable[Timing]) -> float:
    """Best wall time of several (wall, cpu) measurements."""
    return min(w for w, _ in xs)


def cpu_best(xs: Iterable[Timing]) -> float:
    """Best CPU time of several (wall, cpu) measurements."""
    return min(c for _, c in xs)


def ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or b == 0:
        return None
    return a / b


def require_ok(status: set[str], study: str) -> None:
    """Refuse rates measured on flights that did not end ok: a diverged flight stops early,
    so its rate is not the loop's (a user's aircraft that diverges is reported as a failure)."""
    bad = sorted(status - {"ok"})
    if bad:
        raise JSBSimError(f"{study}: {len(bad)} kind(s) of timed flight did not end ok ({bad[0]}"
                          f"{', ...' if len(bad) > 1 else ''}), so their rates are not measured; "
                          "bench the shipped aircraft or one that holds the step")


def say(progress: Progress | None, msg: str) -> None:
    if progress is not None:
        progress(msg)


def case3():
    """The shipped Case 3 scenario (Monte Carlo studies)."""
    return load_scenario(find_scenario(CASE3))


def case1():
    """The shipped Case 1 scenario (the loop and telemetry benchmarks fly its controllers)."""
    return load_scenario(find_scenario(CASE1))


def quiet() -> None:
    """Silence JSBSim in this process."""
    from ..plants.jsbsim.fdm import quiet as quiet_jsbsim

    quiet_jsbsim()

