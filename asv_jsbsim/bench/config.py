"""Sizes of the benchmark studies and the targets they are measured against."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

__all__ = ["CASE1", "CASE3", "FORMAT", "FULL", "LOOP_CONTROLLERS", "MEMORY_SLACK_MB", "QUICK",
           "STUDIES", "TARGETS", "BenchConfig", "Target", "config"]

FORMAT = "asv-jsbsim-bench/1"
STUDIES = ("loop", "reduced", "jsbsim_mc", "telemetry", "memory", "inside", "jsbsim_mc_inside")
#: Controllers of the loop study (both fly the paper's Case 1 gains: ωo = 40, ωc = 10).
LOOP_CONTROLLERS = ("ladrc", "ladrc_ppc")
#: The reduced-model throughput and the Case 3 study use this shipped scenario.
CASE3 = "case3_montecarlo"
#: The loop and telemetry benchmarks fly this scenario's controllers on JSBSim.
CASE1 = "case1_nominal"
#: RSS growth allowed beyond the in-memory result rows (allocator arenas, caches).
MEMORY_SLACK_MB = 8.0


@dataclass(frozen=True)
class BenchConfig:
    """Sizes of every study (:data:`FULL` and :data:`QUICK`)."""

    quick: bool
    loop_duration_s: float  # simulated seconds per loop measurement (dt = 1 ms)
    loop_repeats: int
    decimations: tuple[int, ...]  # JSBSim frames per controller sample (besides 1)
    reduced_ns: tuple[int, ...]  # vectorised batch sizes
    reduced_duration_s: float
    reduced_repeats: int
    study_runs: int  # Case 3 reduced study, runs per controller
    study_repeats: int
    mc_runs: int  # JSBSim Monte Carlo study
    mc_duration_s: float
    mc_repeats: int
    telemetry_duration_s: float
    telemetry_repeats: int
    mem_reduced_runs: tuple[int, int]  # (small N, large N)
    mem_jsbsim_runs: tuple[int, int]
    mem_jsbsim_duration_s: float
FULL = BenchConfig(
    quick=False, loop_duration_s=4.0, loop_repeats=5, decimations=(2, 5, 10),
    reduced_ns=(1, 100, 1000, 10000), reduced_duration_s=1.0, reduced_repeats=3,
    study_runs=1000, study_repeats=3, mc_runs=32, mc_duration_s=4.0, mc_repeats=2,
    telemetry_duration_s=4.0, telemetry_repeats=3,
    mem_reduced_runs=(250, 1000), mem_jsbsim_runs=(20, 80), mem_jsbsim_duration_s=1.0)
QUICK = BenchConfig(
    quick=True, loop_duration_s=1.0, loop_repeats=2, decimations=(2, 5, 10),
    reduced_ns=(1, 100, 1000, 10000), reduced_duration_s=0.1, reduced_repeats=2,
    study_runs=100, study_repeats=1, mc_runs=4, mc_duration_s=1.0, mc_repeats=1,
    telemetry_duration_s=1.0, telemetry_repeats=2,
    mem_reduced_runs=(25, 100), mem_jsbsim_runs=(3, 9), mem_jsbsim_duration_s=0.5)


@dataclass(frozen=True)
class Target:
    """A headline measurement and its target."""

    key: str
    op: str  # ">=" or "<="
    value: float
    text: str

    def met(self, measured: float | None) -> bool | None:
        if measured is None:
            return None
        return measured >= self.value if self.op == ">=" else measured <= self.value
TARGETS = (
    Target("loop_rate_over_bare_rate", ">=", 0.8,
           "closed loop (LADRC-PPC, record off, h = dt) >= 0.8 x bare fdm.run() rate"),
    Target("reduced_mc_1000_wall_s", "<=", 1.0,
           "1000-run Case 3 reduced study <= 1 s per controller (worst controller)"),
    Target("jsbsim_mc_efficiency_2_workers", ">=", 1 / 1.3,
           "JSBSim study, 2 workers, within 1.3 x of N x bare run / workers"),
    Target("telemetry_overhead_ratio", "<=", 1.1,
           "Rerun logging on / off <= 1.1"),
    Target("memory_growth_beyond_results_mb", "<=", MEMORY_SLACK_MB,
           f"RSS growth with N minus the result rows <= {MEMORY_SLACK_MB:g} MB (worst study)"),
    Target("inside_rate_over_bare_rate", ">=", 0.85,
           "loop inside JSBSim (LADRC-PPC with the metrics, record off, 1 ms) >= 0.85 x bare"),
    Target("inside_controller_rate_over_bare_rate", ">=", 0.85,
           "the ladrc-ppc system alone (no metrics system) >= 0.85 x bare fdm.run() rate"),
    Target("jsbsim_mc_inside_efficiency_2_workers", ">=", 0.8,
           "JSBSim study with the loop inside, 2 workers, >= 0.8 x of N x bare run / workers"),
)


def config(quick: bool = False, **overrides: Any) -> BenchConfig:
    """:data:`QUICK` or :data:`FULL`, with fields overridden."""
    return replace(QUICK if quick else FULL, **overrides)

