"""The tuning study's verdicts and files: recommended tuning per plant, the check of the
simulated delay margins against the linearisation, ``tuning.json`` and ``tuning.md``.

Recommendation (per plant; every threshold is recorded in ``tuning.json``): among the points
that are stable at zero delay, settle to 1e-3°, keep the funnel (max |e1|/ρ < 1), tolerate an
input delay of at least :data:`MIN_DELAY_MARGIN_S`, pass sensor noise to the elevator with a
gain ≤ :data:`MAX_NOISE_GAIN` (u std / σ over the last second) and spend no more than
:data:`MAX_ACC_RATIO` × the ACC of the scenario's LADRC, the one that settles to 1e-4° first
(1e-3° when none does); ties go to the larger delay margin.
"""

from __future__ import annotations

import math
from pathlib import Path

from ...files import jsonable, write_json, write_text
from ...output.figures import controller_label
from ...output.tables import grid, num
from ...provenance import provenance

__all__ = ["MAX_ACC_RATIO", "MAX_NOISE_GAIN", "MIN_DELAY_MARGIN_S", "agreement", "label",
           "point_text", "recommend", "summary_text", "write_report"]

MIN_DELAY_MARGIN_S = 5e-3
MAX_NOISE_GAIN = 20.0
MAX_ACC_RATIO = 1.10
#: A simulated margin agrees with the linearisation within this relative difference.
AGREEMENT = 0.10


def label(sc, controller: str) -> str:
    """The human name of a scenario controller (as in the figures)."""
    return controller_label(sc.controllers[controller].model_dump())


def _objective(r: dict) -> tuple:
    s4, s3 = r.get("settle_1e-4_s"), r.get("settle_1e-3_s")
    return (0, s4) if s4 is not None else (1, s3 if s3 is not None else math.inf)


def _reference(rows: dict[str, list[dict]], sc) -> dict[str, dict]:
    """Each controller's row at the scenario's own gains (the paper's point)."""
    out = {}
    for name, rs in rows.items():
        cfg = sc.controllers[name]
        for r in rs:
            if (r["map"] == "omega" and r["omega_c"] == cfg.omega_c
                    and r["omega_o"] == cfg.omega_o):
                out[name] = r
    return out


def _failures(r: dict, acc_cap: float | None, sigma: float) -> list[str]:
    why = []
    if not r.get("stable") or r.get("settle_1e-3_s") is None:
        why.append("does not settle to 1e-3°")
    if (r.get("max_e_over_rho") or 0.0) >= 1.0:
        why.append("leaves the funnel")
    if (r.get("delay_margin_s") or 0.0) < MIN_DELAY_MARGIN_S:
        why.append(f"delay margin < {MIN_DELAY_MARGIN_S * 1e3:g} ms")
    noise = r.get("noise_u_std_deg")
    if noise is None:  # the run with sensor noise left the envelope
        why.append("diverges with sensor noise")
    elif noise > MAX_NOISE_GAIN * sigma:
        why.append(f"noise gain > {MAX_NOISE_GAIN:g}")
    if acc_cap is not None and r.get("acc_deg2_s", math.inf) > acc_cap:
        why.append(f"ACC > {MAX_ACC_RATIO:g}× LADRC's")
    return why


def recommend(result) -> dict[str, dict]:
    """Per plant: the recommended controller and point, the reason and the paper's point."""
    sc, sigma = result.scenario, result.settings["noise_std_deg"]
    out = {}
    for plant, rows in result.rows.items():
        ref = _reference(rows, sc)
        lad = next((r for n, r in ref.items() if sc.controllers[n].kind == "ladrc"), None)
        acc_cap = None if lad is None else MAX_ACC_RATIO * lad["acc_deg2_s"]
        best = None
        for name, rs in rows.items():
            for r in rs:
                if _failures(r, acc_cap, sigma):
                    continue
                key = (*_objective(r), -(r["delay_margin_s"] or 0.0))
                if best is None or key < best[0]:
                    best = (key, name, r)
        paper_rows = {n: {"point": r, "fails": _failures(r, acc_cap, sigma)}
                      for n, r in ref.items()}
        if best is None:
            out[plant] = {"controller": None, "reason": "no grid point meets every requirement",
                          "paper_point": paper_rows}
            continue
        _, name, r = best
        s4 = r.get("settle_1e-4_s")
        what = (f"settles to 1e-4° at {num(s4, 3)} s" if s4 is not None else
                f"settles to 1e-3° at {num(r['settle_1e-3_s'], 3)} s")
        reason = (f"{label(sc, name)} at ωc = {r['omega_c']:g}, ωo = {r['omega_o']:g}"
                  + (f", ρ∞ = {r['rho_inf']:g}, κ = {r['kappa']:g}"
                     if sc.controllers[name].kind == "ladrc_ppc" else "")
                  + f" {what}, the fastest of the points with a delay margin ≥ "
                  f"{MIN_DELAY_MARGIN_S * 1e3:g} ms (it has {r['delay_margin_s'] * 1e3:.3g} ms),"
                  f" noise gain ≤ {MAX_NOISE_GAIN:g} (it has "
                  f"{r['noise_u_std_deg'] / sigma:.3g}), the funnel kept and ACC ≤ "
                  f"{MAX_ACC_RATIO:g}× LADRC's at the paper's point")
        out[plant] = {"controller": name, "label": label(sc, name), "point": r,
                      "reason": reason, "paper_point": paper_rows}
    return out


def agreement(rows: list[dict]) -> dict:
    """Simulated vs linearised delay margins over the points where both are finite.

    ``inside``: the linearisation at λ = 0, ρ = ρ(t) describes the test: LADRC, and funnel
    points whose nominal run kept |e1| < 0.9ρ with the funnel within 5 % of ρ∞ when the test
    windows start. ``edge``: the transient reaches the funnel edge, where the barrier gain
    kp/(ρ(1 − λ²)) is far above the linear one (the margin is lost in the transient).
    ``shrinking``: ρ still falls during the windows (slow κ), a time-varying gain.
    """
    groups: dict[str, list[float]] = {"inside": [], "edge": [], "shrinking": []}
    for r in rows:
        sim, lin = r.get("delay_margin_s"), r.get("delay_margin_linear_s")
        if not sim or not lin or not r.get("linear_bounded", True):
            continue
        if (r.get("delay_margin_bracket_s") or [None, None])[1] is None:
            continue
        group = ("edge" if (r.get("max_e_over_rho") or 0.0) >= 0.9 else
                 "shrinking" if r.get("rho_test_over_rho_inf", 1.0) > 1.05 else "inside")
        groups[group].append(sim / lin - 1.0)
    return {k: {"points": len(v), "max_abs_rel_diff": max((abs(x) for x in v), default=None),
                "within_10pct": sum(abs(x) <= AGREEMENT for x in v)}
            for k, v in groups.items()}


COLUMNS = (("map", "map", None), ("omega_c", "ωc", 4), ("omega_o", "ωo", 4),
           ("rho_inf", "ρ∞", 3), ("kappa", "κ", 3), ("ct_s", "CT 1e-6° [s]", 4),
           ("settle_1e-3_s", "settled 1e-3° [s]", 4), ("settle_1e-4_s", "settled 1e-4° [s]", 4),
           ("settle_1e-6_s", "settled 1e-6° [s]", 4), ("av_deg", "AV [deg]", 3),
           ("sd_deg", "SD [deg]", 3), ("acc_deg2_s", "ACC [deg²·s]", 4),
           ("peak_rate_deg_s", "peak \\|u̇\\| [deg/s]", 3), ("max_e_over_rho", "max \\|e1\\|/ρ", 3),
           ("delay_margin_s", "delay margin [ms]", 3),
           ("delay_margin_linear_s", "linearised [ms]", 3),
           ("noise_u_std_deg", "u std, noise [deg]", 3),
           ("noise_theta_std_deg", "ϑ std, noise [deg]", 3), ("status", "status", None))


def _cell(r: dict, key: str, digits) -> str:
    v = r.get(key)
    if key == "status":  # "diverged at t=0.001 s: q = ...": the word (the JSON has it all)
        noisy = r.get("noise_status", "ok")
        word = str(v).split(" at ")[0].split(":")[0]
        return word if noisy == "ok" or word != "ok" else f"ok; noise: {noisy.split(' at ')[0]}"
    if digits is None:
        return str(v)
    if v is None or (isinstance(v, float) and v != v):  # not measured (a diverged run)
        return "—"
    if key.startswith("delay_margin") and v is not None:
        ms = num(v * 1e3, digits)
        unbounded = (key == "delay_margin_s" and (r.get("delay_margin_bracket_s") or [0, 1])[1]
                     is None) or (key == "delay_margin_linear_s"
                                  and not r.get("linear_bounded", True))
        return f"≥ {ms}" if unbounded else ms
    if key.startswith("settle") and v is None:
        return "—"
    return num(v, digits)


def point_text(r: dict, sigma: float) -> str:
    """A grid point's settling time to 1e-4°, delay margin and noise gain, in words."""
    s4, margin = r.get("settle_1e-4_s"), r.get("delay_margin_s")
    settled = ("not settled to 1e-4° within the horizon" if s4 is None else
               f"settled to 1e-4° at {num(s4, 3)} s")
    if margin is None:
        delay = "no delay margin (not stable even at zero delay)"
    else:
        unbounded = (r.get("delay_margin_bracket_s") or [0, 1])[1] is None
        delay = f"delay margin {'≥ ' if unbounded else ''}{num(margin * 1e3, 3)} ms"
    noise = r.get("noise_u_std_deg")
    gain = "—" if noise is None or not sigma else f"{noise / sigma:.3g}"
    return f"{settled}, {delay}, noise gain {gain}"


def summary_text(result, recs: dict, *, markdown: bool = False) -> str:
    """The recommendations, the paper's point and the linearisation check."""
    out = []
    for plant, rec in recs.items():
        out.append(f"{plant}: recommended: {rec['reason']}.")
        for name, p in rec["paper_point"].items():
            r = p["point"]
            fails = "; ".join(p["fails"]) or "meets every requirement"
            out.append(f"  paper's point, {label(result.scenario, name)}: "
                       f"{point_text(r, result.settings['noise_std_deg'])} ({fails})")
        if plant == "reduced":
            for name, rs in result.rows[plant].items():
                a = agreement(rs)
                inside = a["inside"]
                extra = "".join(
                    f"; {what}: {a[k]['within_10pct']}/{a[k]['points']} (max "
                    f"{num(a[k]['max_abs_rel_diff'], 2)})"
                    for k, what in (("edge", "riding the funnel edge"),
                                    ("shrinking", "funnel still shrinking")) if a[k]["points"])
                out.append(
                    f"  delay margin, simulation vs linearisation, {label(result.scenario, name)}:"
                    f" {inside['within_10pct']}/{inside['points']} points within 10 %"
                    f" (max {num(inside['max_abs_rel_diff'], 2)}){extra}")
    sep = "\n\n" if markdown else "\n"
    return sep.join(out)


def write_report(result, out: Path) -> dict:
    """``tuning.json`` and ``tuning.md`` in ``out``; returns the JSON document."""
    recs = recommend(result)
    doc = {"scenario": result.scenario.name, "settings": result.settings,
           "requirements": {"min_delay_margin_s": MIN_DELAY_MARGIN_S,
                            "max_noise_gain": MAX_NOISE_GAIN, "max_acc_ratio": MAX_ACC_RATIO,
                            "agreement_rel": AGREEMENT},
           "recommended": recs, "wall_s": result.wall_s, "rows": result.rows,
           "agreement": {n: agreement(rs) for n, rs in result.rows.get("reduced", {}).items()},
           "provenance": provenance()}
    doc = jsonable(doc)
    write_json(out / "tuning.json", doc)
    md = [f"# Tuning study: {result.scenario.name}", "",
          "Every point flies the scenario with the gains of its row (delay margins: largest "
          "input delay tolerated, by simulation; 'linearised': the discrete-time "
          f"linearisation; noise: σ = {result.settings['noise_std_deg']:g}° white sensor "
          "noise, standard deviations over the last second). Thresholds of the "
          "recommendation are in `tuning.json`.", "", summary_text(result, recs, markdown=True),
          ""]
    for plant, rows in result.rows.items():
        for name, rs in rows.items():
            md += [f"## {plant}: {label(result.scenario, name)}", "",
                   grid([h for _, h, _ in COLUMNS],
                        [[_cell(r, k, d) for k, _, d in COLUMNS] for r in rs], markdown=True), ""]
    write_text(out / "tuning.md", "\n".join(md))
    return doc
