"""Sensor-degradation study: Case 1 for LADRC and LADRC-PPC through an imperfect sensor.

:func:`sensor_study` flies the Case 1 scenario (1° step, h = 1 ms, the scenario's controller
parameters) on the reduced model (or on JSBSim) once per sensor setting of
:data:`DEFAULT_CASES` — clean, white noise, a constant bias, quantisation, a transport
delay — and returns one row per (setting, controller). A noisy setting is flown as a
vectorised batch of ``runs`` runs whose noise comes from the one seeded generator of
:class:`~asv_jsbsim.plants.sensor.SensedPlant`, so the numbers are reproducible; deterministic
settings need one run.

The metrics are those of the paper (eqs. 52–54) computed on the **true** pitch angle
(``Sample.theta``), not on the measurement the controller sees: a bias b, which the
controller cannot know about, shows up as a steady true error of b and no convergence.
``asv-jsbsim robustness`` prints the table of docs/robustness.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..output.tables import grid, num
from ..scenario.build import PlantOptions, controller_names, fly
from ..scenario.load import find_scenario, load_scenario, parse_scenario
from ..scenario.schema import Scenario, SensorConfig

__all__ = ["CASE1", "CONTROLLERS", "DEFAULT_CASES", "SensorCase", "run_case", "sensor_study",
           "study_table"]

#: Default scenario of the study (the paper's Case 1).
CASE1 = "case1_nominal"
#: Controllers of the study (names in the Case 1 scenario).
CONTROLLERS = ("ladrc", "ladrc_ppc")


@dataclass(frozen=True)
class SensorCase:
    """One sensor setting of the study: a label and the scenario's ``[sensor]`` table."""

    label: str
    sensor: SensorConfig

    @property
    def random(self) -> bool:
        return self.sensor.noise_std_deg > 0


DEFAULT_CASES: tuple[SensorCase, ...] = (
    SensorCase("clean", SensorConfig()),
    SensorCase("noise σ = 0.005°", SensorConfig(noise_std_deg=0.005)),
    SensorCase("noise σ = 0.02°", SensorConfig(noise_std_deg=0.02)),
    SensorCase("noise σ = 0.05°", SensorConfig(noise_std_deg=0.05)),
    SensorCase("bias 0.1°", SensorConfig(bias_deg=0.1)),
    SensorCase("quantum 0.01°", SensorConfig(quantum_deg=0.01)),
    SensorCase("quantum 0.05°", SensorConfig(quantum_deg=0.05)),
    SensorCase("delay 1 sample", SensorConfig(delay_samples=1)),
    SensorCase("delay 5 samples", SensorConfig(delay_samples=5)),
    SensorCase("delay 10 samples", SensorConfig(delay_samples=10)),
)

#: Columns of :func:`study_table`: (row key, header, digits).
COLUMNS = (
    ("ct_1e-3_s", "CT at 1e-3° [s]", 3),
    ("av_deg", "AV [deg]", 3),
    ("sd_deg", "SD [deg]", 3),
    ("acc_deg2_s", "ACC [deg²·s]", 4),
    ("tail_abs_e_deg", "max \\|e1\\| last 1 s [deg]", 3),
    ("max_abs_u_deg", "max \\|u\\| [deg]", 3),
    ("clamp_samples", "λ clamps", 0),
    ("yield_samples", "funnel yields", 0),
    ("max_e_over_rho", "max \\|e1\\|/ρ", 3),
)


def _with(sc: Scenario, **changes) -> Scenario:
    """``sc`` with top-level fields replaced, validated again (a bad override is reported)."""
    return parse_scenario({**sc.model_dump(), **changes}, f"{sc.name} (robustness study)")


def _over_runs(reduce, x) -> float | None:  # None: no run had a sample inside the envelope
    x = np.asarray(x, float)
    return float(reduce(x)) if np.any(~np.isnan(x)) else None


def _mean(x) -> float | None:
    return _over_runs(np.nanmean, x)


def run_case(sc: Scenario, case: SensorCase, controller: str, *, runs: int = 8,
             plant: str = "reduced") -> dict:
    """Fly ``controller`` of ``sc`` through ``case``'s sensor; one summary row (floats/None).

    A noisy case on the reduced plant runs ``runs`` runs in one vectorised batch (one seeded
    noise generator, so each run sees its own realisation); otherwise a single run. Means are
    over the runs; ``max_abs_u_deg``, ``tail_abs_e_deg`` (max |e1| over the last second:
    whether the loop settled or oscillates), ``max_e_over_rho``, ``clamp_samples`` (λ clamped
    at the funnel edge) and ``yield_samples`` (funnel restarted for a saturated fin) are the
    worst run. CT (|e1| ≤ 1e-3° for 10 samples, first entry) is the mean over the runs that
    converged (``converged`` counts them; None if none did).
    """
    n = runs if case.random and plant == "reduced" else 1
    sc = _with(sc, sensor=case.sensor.model_dump())
    res = fly(sc, controller, PlantOptions(kind=plant, n_runs=n))
    m = res.metrics
    ct = np.asarray(m.ct_loose_s, float).reshape(-1)
    u = res.channels["u_cmd"][: res.n_done]
    tail = res.channels["error"][max(res.n_done - round(1.0 / sc.sample_period_s), 0): res.n_done]
    ok = sum(s.ok for s in res.status)
    row = {
        "case": case.label, "controller": controller, "runs": n,
        "sensor": case.sensor.model_dump(),
        "converged": int(np.sum(~np.isnan(ct))),
        "ct_1e-3_s": float(np.nanmean(ct)) if np.any(~np.isnan(ct)) else None,
        "av_deg": _mean(m.av_deg), "sd_deg": _mean(m.sd_deg), "acc_deg2_s": _mean(m.acc_deg2_s),
        "tail_abs_e_deg": float(np.max(np.abs(tail))),
        "max_abs_u_deg": float(np.max(np.abs(u))),
        "finite": bool(np.all(np.isfinite(u)) and np.all(np.isfinite(res.channels["theta"]))),
        "status": "ok" if ok == len(res.status) else f"{len(res.status) - ok}/{n} diverged",
        "max_e_over_rho": None, "clamp_samples": None, "yield_samples": None,
    }
    if m.max_e_over_rho is not None:
        row["max_e_over_rho"] = _over_runs(np.nanmax, m.max_e_over_rho)
        row["clamp_samples"] = int(np.max(m.clamp_samples))
        yields = getattr(m, "yield_samples", None)
        row["yield_samples"] = None if yields is None else int(np.max(yields))
    return row


def sensor_study(scenario: Scenario | str | Path = CASE1,
                 cases: Sequence[SensorCase] = DEFAULT_CASES,
                 controllers: Sequence[str] = CONTROLLERS, *, runs: int = 8,
                 plant: str = "reduced", duration_s: float | None = None) -> list[dict]:
    """Every (case, controller) row of the study, in the order of ``cases``.

    ``scenario`` supplies the command, horizon (``duration_s`` overrides it), sample period,
    plant and controller parameters; its own ``[sensor]`` table is replaced by each case's.
    ``plant`` is ``"reduced"`` or ``"jsbsim"`` (one run per case). Pure: nothing is written;
    the same arguments give the same numbers.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(find_scenario(scenario))
    if duration_s is not None:
        sc = _with(sc, duration_s=float(duration_s))
    controller_names(sc, list(controllers))
    return [run_case(sc, case, name, runs=runs, plant=plant)
            for case in cases for name in controllers]


def study_table(rows: Sequence[dict]) -> str:
    """The rows as a Markdown table (one line per setting and controller)."""
    header = ["sensor", "controller", *(h for _, h, _ in COLUMNS), "status"]
    body = []
    for r in rows:
        ct = num(r["ct_1e-3_s"], 3) if r["ct_1e-3_s"] is not None else "not conv."
        if r["runs"] > 1 and r["ct_1e-3_s"] is not None and r["converged"] < r["runs"]:
            ct += f" ({r['converged']}/{r['runs']})"
        body.append([r["case"], r["controller"], ct,
                     *(num(r[k], d) for k, _, d in COLUMNS[1:]), r["status"]])
    return grid(header, body, markdown=True)


def add_arguments(ap) -> None:
    """The study's command-line options (``asv-jsbsim robustness``)."""
    ap.add_argument("scenario", nargs="?", default=CASE1,
                    help=f"a .toml file or a shipped scenario name (default {CASE1})")
    ap.add_argument("--runs", type=int, default=8,
                    help="reduced plant: runs per noisy setting (default 8)")
    ap.add_argument("--plant", choices=["reduced", "jsbsim"], default="reduced",
                    help="plant to fly the study on (default reduced)")
    ap.add_argument("--duration", type=float, default=None, metavar="S",
                    help="horizon in s (default: the scenario's)")
