"""Reproduce the paper's Cases 1–2 (Tables 1–2) on the reduced model and/or JSBSim.

The cases are the shipped scenario files ``case1_nominal`` and ``case2_perturbed``; every
parameter used lands in ``reproduction.json``, the tables beside the paper's in
``reproduction.md``, figures per case and plant, and a sensitivity study of the choices the
paper leaves open (q̄SL/Jz, the command, the horizon) on the reduced model.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .. import paper
from ..files import write_json, write_text
from ..output.figures import plot_comparison
from ..output.tables import comparison_table, fmt
from ..output.timeseries import write_timeseries
from ..provenance import provenance
from ..resources import scenario_dir
from ..scenario.build import PlantOptions, build_plant, fly, run_scenario
from ..scenario.load import load_scenario, scenario_sha256
from ..scenario.schema import Scenario
from ..sim.metrics import CT_DEFINITION, SETTLE_TOLERANCES_DEG
from .variants import with_leso_order

__all__ = ["CASES", "print_tables", "reproduce", "sensitivity"]

CASES = {"case1": "case1_nominal", "case2": "case2_perturbed"}
#: The LADRC-PPC variants compared with LADRC: (controller, label).
PPC_VARIANTS = (("ladrc_ppc", "kp = ωc², the tables' gain"),
                ("ladrc_ppc_printed_gain", "kp = ρ∞·ωc², the printed gain"))
SENS_K_FACTORS = (0.5, 0.75, 1.0, 1.5, 2.0)
SENS_COMMANDS_DEG = (0.5, 1.0, 1.4)
SENS_HORIZONS_S = (3.0, 4.0, 5.0)
#: Plants flown again over a longer horizon: on the 6-DOF LADRC settles after 4 s.
LONG_HORIZON_S = {"jsbsim": 10.0}
#: How the tables' times are defined (recorded in reproduction.json).
DEFINITIONS = {
    "ct": CT_DEFINITION,
    "settle": "time from which |e1| <= tol deg holds to the end of the run (at least 10 "
              "samples); null if |e1| is outside at the end; last_out_<tol>_s is the time of "
              "the last sample outside",
    "settle_tolerances_deg": list(SETTLE_TOLERANCES_DEG),
    "ct_1e-3_s": "first time |e1| <= 1e-3 deg for 10 samples (a first entry: it may leave "
                 "again; not used in the tables)",
    "times": "sample index × h, rounded to 1e-12 s",
    "ratio": "LADRC : LADRC-PPC; for CT not reached by both, the ratio of the tightest "
             "settling tolerance at which one settles; '≥' when LADRC has not settled (bound: "
             "the time after its last sample outside)",
}


def sensitivity(sc: Scenario, controllers: Sequence[str] = ("ladrc", "ladrc_ppc")) -> dict:
    """CT/AV/ACC on the reduced model over q̄SL/Jz × command × horizon (one vectorised run
    per controller and horizon; K is scaled through the pitch-inertia scale, K ∝ 1/Jz)."""
    grid = [(kf, c) for kf in SENS_K_FACTORS for c in SENS_COMMANDS_DEG]
    jz = np.array([1.0 / kf for kf, _ in grid])
    amp = np.array([c for _, c in grid])
    rows = []
    for horizon in SENS_HORIZONS_S:
        out = {}
        options = PlantOptions(kind="reduced", n_runs=len(grid), perturbations={"jz_scale": jz})
        n = round(horizon / sc.sample_period_s)
        cmd = np.outer(np.ones(n), amp)
        for name in controllers:
            out[name] = fly(sc, name, options, command=cmd, duration_s=horizon,
                            record=False).metrics
        for i, (kf, c) in enumerate(grid):
            row = {"horizon_s": horizon, "K_factor": kf, "command_deg": c}
            for name, m in out.items():
                row[name] = {k: v for k, v in m.run(i).to_dict().items()
                             if k in ("ct_s", "av_deg", "sd_deg", "acc_deg2_s")}
            rows.append(row)
    k0 = build_plant(sc, PlantOptions(kind="reduced")).describe()["qbar_S_L_over_Jz_per_s2"]
    return {"K_nominal_per_s2": k0,
            "note": "K = q̄SL/Jz is varied through Jz (K_factor = 1/jz_scale)", "rows": rows}


def _quotient(a: float | None, b: float | None, digits: int) -> str:
    """a / b, or — when either is missing (a run with no sample in the envelope) or b is 0."""
    return "—" if a is None or not b else f"{a / b:.{digits}f}"


def _sensitivity_md(sens: dict) -> str:
    lines = ["| horizon [s] | K/K0 | command [deg] | LADRC CT | PPC CT | CT ratio | LADRC AV | "
             "PPC AV | AV ratio | ACC ratio PPC/LADRC |", "|" + "---|" * 10]
    for r in sens["rows"]:
        a, b = r["ladrc"], r["ladrc_ppc"]
        ctr = (f"{a['ct_s'] / b['ct_s']:.2f}" if a["ct_s"] and b["ct_s"] else "—")
        lines.append(
            f"| {r['horizon_s']:g} | {r['K_factor']:g} | {r['command_deg']:g} | {fmt(a['ct_s'])}"
            f" | {fmt(b['ct_s'])} | {ctr} | {fmt(a['av_deg'])} | {fmt(b['av_deg'])} | "
            f"{_quotient(a['av_deg'], b['av_deg'], 2)} | "
            f"{_quotient(b['acc_deg2_s'], a['acc_deg2_s'], 3)} |")
    return "\n".join(lines)


def _case_record(sc: Scenario) -> dict:
    """What defines a case's numbers, beside its results in reproduction.json."""
    return {"scenario": sc.name, "description": sc.description, "horizon_s": sc.duration_s,
            "sample_period_s": sc.sample_period_s, "command": sc.command.model_dump(),
            "perturbations": dict(sc.perturbations),
            "events": [e.model_dump() for e in sc.events]}


def _tables(metrics: dict, case: str, plant: str, horizon_s: float, h: float,
            markdown: bool) -> list[tuple[str, str]]:
    """(title, table) of each LADRC-PPC variant beside LADRC and the paper."""
    out = []
    for ppc, label in PPC_VARIANTS:
        if "ladrc" in metrics and ppc in metrics:
            out.append((f"{plant}, {horizon_s:g} s ({label})",
                        comparison_table(metrics, paper.TABLES[case], ppc=ppc,
                                         markdown=markdown, horizon_s=horizon_s, h=h)))
    return out


def reproduce(plants: Sequence[str], out_dir: Path, *, telemetry=None,
              progress: Callable[[str], None] | None = None, figures: bool = True,
              cases: dict[str, Scenario] | None = None, timeseries: str = "parquet",
              leso_order: int | None = None, long_horizons: dict[str, float] | None = None,
              with_sensitivity: bool = True) -> dict:
    """Run Cases 1–2 on ``plants``; write reproduction.json/.md, figures and the time series
    (``timeseries``: parquet, csv, both or off; see output.timeseries.write_timeseries).

    ``cases`` replaces the shipped case scenarios (``{"case1": sc, "case2": sc}``); the
    sensitivity study (``with_sensitivity``) runs on case 1. ``leso_order`` gives every
    controller that LESO.
    ``long_horizons`` (default :data:`LONG_HORIZON_S`): plants flown a second time over a
    longer horizon (same scenario otherwise), so slow settling is visible.
    """
    scenarios = {case: load_scenario(scenario_dir() / f"{name}.toml")
                 for case, name in CASES.items()} | (cases or {})
    if leso_order is not None:
        scenarios = {c: with_leso_order(sc, leso_order) for c, sc in scenarios.items()}
    longer = LONG_HORIZON_S if long_horizons is None else long_horizons
    say = progress or (lambda msg: None)
    report: dict = {"paper": {"citation": paper.CITATION, "tables": paper.TABLES},
                    "definitions": DEFINITIONS, "cases": {}, "parameters": {},
                    "provenance": provenance(scenario_sha256={
                        case: scenario_sha256(sc) for case, sc in scenarios.items()})}
    series: list = []
    md = ["# Reproduction of Ming & Wang (2020), Tables 1–2", "",
          f"Plants: {', '.join(plants)}. Every parameter is in `reproduction.json`. "
          f"CT is the paper's: {CT_DEFINITION}. 'settled' times hold to the end of the run; "
          "a ratio with ≥ means that LADRC had not settled by the end (its bound is the time "
          "after its last sample outside the tolerance).", ""]
    for case, sc in scenarios.items():
        report["cases"][case] = _case_record(sc)
        md += [f"## {case}: {sc.description}", "",
               f"Horizon {sc.duration_s:g} s, h = {sc.sample_period_s:g} s, command "
               f"{sc.command.model_dump()}.", ""]
        for plant in plants:
            say(f"{case} on {plant} ...")
            obs = None
            if telemetry is not None:
                def obs(name, _p=f"{case}/{plant}"):
                    return [telemetry.observer(f"{_p}/{name}")]
            res = run_scenario(sc, plant, observers=obs)
            metrics = res.metrics()
            report["cases"][case][plant] = metrics
            report["parameters"].setdefault(case, {})[plant] = {
                name: r.params["plant"] | {"controller": r.params["controller"]}
                for name, r in res.results.items()} | {
                "command": sc.command.model_dump(), "horizon_s": sc.duration_s,
                "h_s": sc.sample_period_s, "perturbations": dict(sc.perturbations),
                "events": [e.model_dump() for e in sc.events]}
            case_dir = out_dir / case / plant
            if figures:
                plot_comparison(res.results, case_dir, title=f"{case} on {plant}")
            series += [({"case": case, "plant": plant, "controller": name}, r)
                       for name, r in res.results.items()]
            for title, table in _tables(metrics, case, plant, sc.duration_s,
                                        sc.sample_period_s, True):
                md += [f"### {title}", "", table, ""]
            for name, m in metrics.items():
                if m.get("max_e_over_rho") is not None:
                    md.append(f"- {plant} {name}: max |e1|/ρ = {m['max_e_over_rho']:.3f}, "
                              f"funnel violated {m['funnel_violation_time_s']:.3f} s, "
                              f"λ clamped in {m['lambda_clamp_samples']} samples")
            md.append("")
            if plant in longer:
                horizon = longer[plant]
                say(f"{case} on {plant}, {horizon:g} s ...")
                long = {}
                for name in sc.controllers:
                    r = fly(sc, name, PlantOptions(kind=plant), duration_s=horizon,
                            record=False)
                    long[name] = {**r.metrics.to_dict(), "status": str(r.status[0])}
                report["cases"][case][f"{plant}_{horizon:g}s"] = long | {"horizon_s": horizon}
                md += [f"#### Longer horizon ({horizon:g} s; AV, SD and ACC over {horizon:g} s, "
                       "not the paper's horizon)", ""]
                for title, table in _tables(long, case, plant, horizon, sc.sample_period_s,
                                            True):
                    md += [f"##### {title}", "", table, ""]
    if with_sensitivity:
        say("sensitivity on the reduced model ...")
        sens = sensitivity(scenarios["case1"])
        report["sensitivity"] = sens
        md += ["## Sensitivity (reduced model, Case 1, LADRC vs LADRC-PPC with kp = ωc²)", "",
               f"Nominal K = q̄SL/Jz = {sens['K_nominal_per_s2']:.2f} s⁻². {sens['note']}.",
               "", _sensitivity_md(sens), ""]
    write_timeseries(series, out_dir, timeseries)
    write_json(out_dir / "reproduction.json", report)
    write_text(out_dir / "reproduction.md", "\n".join(md))
    return report


def print_tables(report: dict, plants: Sequence[str]) -> str:
    """The console version: per case and plant (and longer horizon), the paper's table beside
    ours."""
    out = []
    for case, rec in report["cases"].items():
        h = rec["sample_period_s"]
        for key, m in rec.items():
            plant = key.split("_")[0]
            if plant not in plants or not isinstance(m, dict) or "ladrc" not in m:
                continue
            horizon = m.get("horizon_s", rec["horizon_s"])
            for title, table in _tables(m, case, plant, horizon, h, False):
                out += [f"\n{case.upper()} on {title}", table]
    return "\n".join(out)
