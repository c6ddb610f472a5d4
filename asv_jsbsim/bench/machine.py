"""The machine a benchmark ran on: platform, CPU, versions, commit, load and memory probes."""

from __future__ import annotations

import contextlib
import os
import platform
import resource
import sys
import time
from pathlib import Path

__all__ = ["cpu_load", "host_speed", "machine_busy_s", "machine_info", "own_cpu_s",
           "peak_rss_mb"]


def machine_info() -> dict:
    """Platform, CPU, load, versions and the git commit of the checkout (if any)."""
    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS
        usable = os.cpu_count()
    from ..provenance import git_commit, versions

    ver = dict(versions())
    commit = git_commit()
    return {
        "platform": platform.platform(), "cpu": cpu, "cpu_count": os.cpu_count(),
        "cpus_usable": usable, "loadavg": [round(x, 2) for x in os.getloadavg()],
        "memory_total_mb": _mem_total_mb(), "versions": ver, "commit": commit,
        "host_speed": host_speed(),
    }


def host_speed(repeats: int = 5) -> dict:
    """Fixed work timed on this host (best of ``repeats``): 1e6 iterations of a pure-Python
    loop and 200 NumPy exp over 1e4 floats, in ms. On a shared VM these move by several times
    between hours; compare benches by their ratios, and their absolute times only with these."""
    import numpy as np

    def py() -> None:
        s = 0
        for i in range(1_000_000):
            s += i

    x = np.linspace(0.0, 1.0, 10_000)

    def npy() -> None:
        for _ in range(200):
            np.exp(x)

    def best(f) -> float:
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            f()
            times.append(time.perf_counter() - t)
        return round(min(times) * 1e3, 2)

    return {"python_loop_1e6_ms": best(py), "numpy_exp_2e6_ms": best(npy)}


def machine_busy_s() -> float | None:
    """CPU seconds all processes of this (virtual) machine have used since boot (/proc/stat)."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        f = Path("/proc/stat").read_text().splitlines()[0].split()
        user, nice, system, _idle, _iowait, irq, softirq = (int(x) for x in f[1:8])
        return (user + nice + system + irq + softirq) / os.sysconf("SC_CLK_TCK")
    return None


def own_cpu_s() -> float:
    """CPU seconds of this process and of its waited-for children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def cpu_load(busy0: float | None, own0: float, wall: float) -> dict:
    """Cores in use on the machine during ``wall`` seconds, by this bench and by others."""
    busy1 = machine_busy_s()
    if busy0 is None or busy1 is None or wall <= 0:
        return {"machine_busy_cores": None, "this_process_cores": None, "other_cores": None}
    busy = (busy1 - busy0) / wall
    own = (own_cpu_s() - own0) / wall
    return {"machine_busy_cores": busy, "this_process_cores": own,
            "other_cores": max(busy - own, 0.0)}


def _mem_total_mb() -> float | None:
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 1024, 1)
    return None


def peak_rss_mb() -> float:
    """This process's peak resident set size (MB).

    Linux: ``VmHWM`` of /proc/self/status, the high-water mark of this process image.
    ``getrusage(RUSAGE_SELF).ru_maxrss`` is not used there: it keeps the maximum across
    ``execve``, and a child started by ``subprocess`` (vfork + exec) reports the parent's peak.
    Elsewhere ``ru_maxrss`` (bytes on macOS, KiB on the BSDs).
    """
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024 / (1024 if sys.platform == "darwin" else 1)

