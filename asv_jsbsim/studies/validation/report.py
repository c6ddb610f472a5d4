"""The validation report: Markdown tables and the prose generated from the measured numbers."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ...files import write_text
from ...output.tables import num

__all__ = ["POLE_TOLERANCE", "ablation_table", "linearisation_table", "metrics_table",
           "numerics_table", "path_table", "summary_prose", "write_report"]

METRIC_KEYS = ("ct_s", "ct_1e-3_s", "av_deg", "sd_deg", "acc_deg2_s", "max_e_over_rho")


def ablation_table(scenarios: Mapping[str, dict]) -> str:
    """Markdown: one row per configuration, max |Δϑ| (RMS) and max |Δα| per scenario."""
    names = list(scenarios)
    confs: list[str] = []
    for s in scenarios.values():
        confs += [c for c in s["configurations"] if c not in confs]
    head = ["configuration"]
    for n in names:
        head += [f"{n}: max\\|Δϑ\\| (RMS) [deg]", f"{n}: max\\|Δα\\| [deg]",
                 f"{n}: max\\|Δδ\\| (RMS) [deg]"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in confs:
        cells = [f"`{c}`"]
        for n in names:
            d = scenarios[n]["configurations"].get(c)
            if d is None:
                cells += ["—"] * 3
                continue
            cells += [f"{d['max_abs_dtheta_deg']:.3g} ({d['rms_dtheta_deg']:.2g})",
                      f"{d['max_abs_dalpha_deg']:.3g}",
                      f"{d['max_abs_delevator_deg']:.3g} ({d.get('rms_delevator_deg', 0):.2g})"]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def path_table(scenarios: Mapping[str, dict]) -> str:
    """Markdown: JSBSim's excursions in what eq. (1) holds fixed (V, H) or zero (γ)."""
    rows = ["| scenario | configuration | max\\|ΔV\\| [m/s] | max\\|ΔH\\| [m] | "
            "max\\|Δγ\\| [deg] |", "|---|---|---|---|---|"]
    for n, s in scenarios.items():
        for c, d in s["configurations"].items():
            rows.append(f"| {n} | `{c}` | {num(d.get('max_abs_dspeed_mps'), 3)} | "
                        f"{num(d.get('max_abs_daltitude_m'), 3)} | "
                        f"{num(d.get('max_abs_dgamma_deg'), 3)} |")
    return "\n".join(rows)


def metrics_table(name: str, s: dict) -> str:
    """Markdown: the metrics (eqs. 52–54) on both plants per configuration."""
    rows = ["| configuration | CT J / R [s] | CT(1e-3°) J / R [s] | AV J / R [deg] | "
            "SD J / R [deg] | ACC J / R [deg²s] | JSBSim change vs (a) [deg] |",
            "|---|---|---|---|---|---|---|"]
    for c, d in s["configurations"].items():
        mj, mr = d["metrics_jsbsim"], d["metrics_reduced"]
        cells = [f"{num(mj.get(k), 4)} / {num(mr.get(k), 4)}" for k in METRIC_KEYS[:5]]
        rows.append(f"| `{c}` | " + " | ".join(cells)
                    + f" | {num(d.get('jsbsim_change_vs_paper_assumptions_deg'), 3)} |")
    return f"**{name}** (J = JSBSim, R = reduced model)\n\n" + "\n".join(rows)


def numerics_table(rows: Sequence[dict]) -> str:
    out = ["| JSBSim dt [s] | reduced input delay [samples] | max\\|Δϑ\\| [deg] | "
           "RMS Δϑ [deg] | max\\|Δα\\| [deg] | max\\|Δδ\\| [deg] |",
           "|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['jsbsim_dt_s']:g} | {r['reduced_input_delay_samples']} | "
                   f"{r['max_abs_dtheta_deg']:.3g} | {r['rms_dtheta_deg']:.2g} | "
                   f"{r['max_abs_dalpha_deg']:.3g} | {r['max_abs_delevator_deg']:.3g} |")
    return "\n".join(out)


def linearisation_table(points: Sequence[dict]) -> str:
    out = ["| V [m/s] | H [km] | Mach | α_trim [deg] | A[q,α] [1/s²] | rel. err | "
           "B[q,δ] [1/s²] | rel. err | Zα [1/s] | Mq [1/s] | JSBSim poles | reduced ±jω | "
           "ζ JSBSim | ωn rel. diff | pole rel. err | (a) pole rel. err | closed-loop "
           "max\\|Δϑ\\| full [deg] |", "|" + "---|" * 17]
    for p in points:
        f, a = p["full"], p["paper_assumptions"]
        re_, im = f["poles_jsbsim"][0]
        cl = p.get("closed_loop_full", {}).get("max_abs_dtheta_deg")
        out.append(
            f"| {p['speed_mps']:.0f} | {p['altitude_m'] / 1000:g} | {f['mach']:.2f} | "
            f"{f['trim_alpha_deg']:.3f} | {f['A_q_alpha_per_s2']:.4f} | "
            f"{f['A_q_alpha_rel_err']:.1e} | {f['B_q_delta_deg_s2_per_deg']:.4f} | "
            f"{f['B_rel_err']:.1e} | {f['Z_alpha_per_s']:.3f} | {f['M_q_per_s']:.3f} | "
            f"{re_:.3f} ± {abs(im):.3f}j | ±{f['omega_reduced_rad_s']:.3f}j | "
            f"{f['zeta_jsbsim']:.3f} | {f['omega_n_rel_diff']:+.3f} | {f['pole_rel_err']:.3f} | "
            f"{a['pole_rel_err']:.1e} | {num(cl, 3)} |")
    return "\n".join(out)


#: A linear model is called a good description here if its short-period pole is within this
#: relative distance of JSBSim's (|s_J − s_R|/|s_R|).
POLE_TOLERANCE = 0.10
#: The effects that can be added back one at a time from a balanced trim.
SINGLE_EFFECTS = ("round_earth", "path_curvature", "speed_variation", "actuator",
                  "pitch_damping")


def _pct(a: float | None, b: float | None) -> str:
    return "—" if a is None or b in (None, 0) else f"{a / b - 1:+.1%}"


def _scenario_prose(name: str, s: dict) -> list[str]:
    c = s["configurations"]
    a, full = c.get("paper_assumptions"), c.get("full")
    if a is None or full is None:
        return []
    md = []
    by_dt = {(r["jsbsim_dt_s"], r["reduced_input_delay_samples"]): r["max_abs_dtheta_deg"]
             for r in s.get("numerics", [])}
    h = s["h_s"]
    dt_text = ""
    if s.get("loop") == "jsbsim" and (h, 0) in by_dt and (1e-4, 0) in by_dt:
        dt_text = (f" It is numerical: the loop runs inside JSBSim (no latency; JSBSim's "
                   f"rotational integrators {s.get('rotational_integrators') or (1, 1)}), and "
                   f"JSBSim at dt = 0.1 ms / 0.01 ms gives {by_dt[1e-4, 0]:.2g}° / "
                   f"{by_dt.get((1e-5, 0), float('nan')):.2g}°: first order in dt.")
    elif (h, 1) in by_dt and (1e-4, 0) in by_dt:
        dt_text = (f" It is numerical: delaying the reduced model's command by the outside "
                   f"loop's one frame leaves {by_dt[h, 1]:.2g}° (the rest is JSBSim's Euler "
                   f"integration of q and attitude), and JSBSim at dt = 0.1 ms / 0.01 ms gives "
                   f"{by_dt[1e-4, 0]:.2g}° / {by_dt.get((1e-5, 0), float('nan')):.2g}°: first "
                   f"order in dt.")
    md.append(
        f"**{name}.** With every assumption of §2.1 enforced (`paper_assumptions`) the two "
        f"plants differ by at most {a['max_abs_dtheta_deg']:.2g}° in ϑ (RMS "
        f"{a['rms_dtheta_deg']:.1g}°) and as much in α, whose deviation equals ϑ's on the "
        f"straight path.{dt_text} With the full physics max |Δϑ| = "
        f"{full['max_abs_dtheta_deg']:.3g}° (RMS {full['rms_dtheta_deg']:.2g}°, at t = "
        f"{full['t_max_abs_dtheta_s']:.2f} s) for a peak |ϑ| of "
        f"{full['max_abs_theta_deg']:.2g}°, but max |Δα| = {full['max_abs_dalpha_deg']:.3g}°.")
    singles = sorted((k for k in SINGLE_EFFECTS if k in c),
                     key=lambda k: -c[k]["max_abs_dtheta_deg"])
    if singles:
        md.append(
            "Each effect alone on top of (a), max |Δϑ| / max |Δα| [deg]: " + "; ".join(
                f"`{k}` {c[k]['max_abs_dtheta_deg']:.3g} / {c[k]['max_abs_dalpha_deg']:.3g}"
                for k in singles) + f" (full: {full['max_abs_dtheta_deg']:.3g} / "
            f"{full['max_abs_dalpha_deg']:.3g}). The effects are not additive: the "
            f"controller reacts to each.")
    pc = c.get("path_curvature")
    if pc is not None:
        alone = ""
        if "gravity" in c and "lift" in c:
            alone = (f" Gravity alone ({c['gravity']['max_abs_dalpha_deg']:.3g}° in α) and "
                     f"lift alone ({c['lift']['max_abs_dalpha_deg']:.3g}°) are unbalanced at "
                     f"the trim (the path turns at ≈ g/V ≈ 0.56°/s) and only meaningful "
                     f"together.")
        md.append(
            f"The flight path is what breaks α = ϑ − θ with θ = 0 (eq. 1): in `path_curvature` "
            f"the lift turns the path after each pitch change, so α leaves the reduced model's "
            f"x1 by {pc['max_abs_dalpha_deg']:.3g}° while ϑ agrees to "
            f"{pc['max_abs_dtheta_deg']:.3g}°: the LESO takes the changed Mz(α) into z3 as "
            f"part of the total disturbance f (eq. 4).{alone}")
    mj, mr = full["metrics_jsbsim"], full["metrics_reduced"]
    text = (f"Metrics (full, JSBSim relative to the reduced model): AV "
            f"{_pct(mj['av_deg'], mr['av_deg'])}, SD {_pct(mj['sd_deg'], mr['sd_deg'])}, ACC "
            f"{_pct(mj['acc_deg2_s'], mr['acc_deg2_s'])}.")
    if pc is not None:
        pj, pr = pc["metrics_jsbsim"]["acc_deg2_s"], pc["metrics_reduced"]["acc_deg2_s"]
        if pr and abs(pj / pr - 1.0) > 0.1:
            text += (f" ACC = ∫u² is the most model-sensitive index ({_pct(pj, pr)} in "
                     f"`path_curvature` alone): on JSBSim α relaxes as the path turns, so the "
                     f"steady elevator that holds ϑ shrinks, whereas the reduced model keeps "
                     f"δ − δ_trim = −(mα·x1 + mα²·(2α_trim·x1 + x1²))/mδ (eq. 2).")
    ct_j, ct_r = mj.get("ct_s"), mr.get("ct_s")
    if ct_j is None and ct_r is not None:
        text += (f" CT (|e1| ≤ 1e-6°) is not reached on JSBSim ({ct_r:.3g} s on the reduced "
                 f"model): the slow drift left by the path or the Earth exceeds that tolerance"
                 f"; CT at 1e-3°: {num(mj.get('ct_1e-3_s'), 3)} / {num(mr.get('ct_1e-3_s'), 3)} s.")
    md.append(text)
    return md


def summary_prose(report: dict) -> list[str]:
    """Paragraphs explaining the ablation and the linearisation, numbers from ``report``."""
    md: list[str] = []
    for name, s in report["scenarios"].items():
        md += _scenario_prose(name, s)
    return md + _linearisation_prose(report)


def _linearisation_prose(report: dict) -> list[str]:
    md: list[str] = []
    lin = report.get("linearisation", {})
    paper = lin.get("paper_point")
    if paper:
        f, a = paper["full"], paper["paper_assumptions"]
        md.append(
            f"**Linearisation at the paper's point** (V = {paper['speed_mps']:.0f} m/s, "
            f"H = {paper['altitude_m'] / 1000:g} km, α_trim = {f['trim_alpha_deg']:.4f}°): "
            f"A[q,α] = {f['A_q_alpha_per_s2']:.6f} s⁻² against K(mα + 2mα²α_trim) = "
            f"{f['dfdalpha_reduced_per_s2']:.6f} (relative {f['A_q_alpha_rel_err']:.1e}); "
            f"B[q,δ] = {f['B_q_delta_deg_s2_per_deg']:.6f} against b = K·mδ = "
            f"{f['b_reduced_deg_s2_per_deg']:.6f} (relative {f['B_rel_err']:.1e}). The "
            f"stiffness and control terms are the same eq. (2). The reduced model's poles "
            f"±{f['omega_reduced_rad_s']:.3f}j are undamped; JSBSim's are "
            f"{f['poles_jsbsim'][0][0]:.3f} ± {abs(f['poles_jsbsim'][0][1]):.3f}j (ζ = "
            f"{f['zeta_jsbsim']:.3f}, ωn {f['omega_n_rel_diff']:+.1%}) because of Zα = "
            f"{f['Z_alpha_per_s']:.3f} s⁻¹ (path) and Mq = {f['M_q_per_s']:.3f} s⁻¹ "
            f"(Cmq): pole error {f['pole_rel_err']:.1%}. Adding Zα = −(q̄S·CLα + D)/(mV) and "
            f"Mq = K·Cmq·L/(2V), computed from the aircraft data, to the reduced model "
            f"reproduces JSBSim's poles to {f['poles_analytic_rel_err']:.1e}; with the "
            f"`paper_assumptions` switches JSBSim's poles equal the reduced model's to "
            f"{a['pole_rel_err']:.1e}.")
    grid = lin.get("grid", []) + lin.get("wide", [])
    if grid:
        zetas = [p["full"]["zeta_jsbsim"] for p in grid]
        errs = [p["full"]["pole_rel_err"] for p in grid]
        a_err = max(abs(p["full"]["A_q_alpha_rel_err"]) for p in grid)
        b_err = max(abs(p["full"]["B_rel_err"]) for p in grid)
        good = [p for p in grid if p["full"]["pole_rel_err"] <= POLE_TOLERANCE]
        lo = min(grid, key=lambda p: p["altitude_m"])
        hi = max(grid, key=lambda p: p["altitude_m"])
        md.append(
            f"**Over the sweep** ({len(grid)} trims) A[q,α] and B[q,δ] match the reduced "
            f"model to {max(a_err, b_err):.1e} everywhere. What the reduced model misses is "
            f"the damping: ζ = {min(zetas):.3f}–{max(zetas):.3f}, pole error "
            f"{min(errs):.1%}–{max(errs):.1%}. Both Zα = −q̄S·CLα/(mV) and Mq = "
            f"K·Cmq·L/(2V) scale, relative to ω = √(−∂f/∂α) ∝ √q̄, like √ρ: the error grows "
            f"downwards (H = {lo['altitude_m'] / 1000:g} km: ζ = "
            f"{lo['full']['zeta_jsbsim']:.3f}) and shrinks upwards (H = "
            f"{hi['altitude_m'] / 1000:g} km: ζ = {hi['full']['zeta_jsbsim']:.3f}); V enters "
            f"only through α_trim in mα + 2mα²α_trim (slower: larger α_trim, stiffer, less ζ). "
            f"As an open-loop short-period description the reduced model is within "
            f"{POLE_TOLERANCE:.0%} of JSBSim's pole at {len(good)} of {len(grid)} points"
            + (" (" + ", ".join(f"{p['speed_mps']:.0f} m/s, {p['altitude_m'] / 1000:g} km"
                                for p in good) + ")" if good else "") + ".")
    cl = [p for p in lin.get("grid", []) if "closed_loop_full" in p]
    if cl:
        d = [p["closed_loop_full"]["max_abs_dtheta_deg"] for p in cl]
        da = [p["closed_loop_full"]["max_abs_dalpha_deg"] for p in cl]
        worst = cl[int(np.argmax(d))]
        md.append(
            f"**In closed loop** ({lin.get('closed_loop_scenario')}, `full`, over the "
            f"{len(cl)}-point grid) the LESO treats the missing terms as part of f: max |Δϑ| = "
            f"{min(d):.3g}–{max(d):.3g}° (largest at {worst['speed_mps']:.0f} m/s, "
            f"{worst['altitude_m'] / 1000:g} km), while max |Δα| = {min(da):.3g}–{max(da):.3g}°"
            f": as a predictor of ϑ under this controller the reduced model holds over the "
            f"whole grid; as a predictor of α (and of anything α drives, such as the normal "
            f"load) it fails: α leaves x1 on the path time constant 1/|Zα| ≈ "
            f"{paper['full']['path_time_constant_s'] if paper else float('nan'):.1f} s.")
    return [p for p in md if p]


def _dt_text(dt: float | None) -> str:
    return "the sample period" if dt is None else f"{dt:g} s"


def write_report(report: dict, out: Path) -> None:
    """``validation.md`` from the report dict (``validation.json`` is written by the caller)."""
    md = ["# Validation: reduced pitch model (eqs. 1–4) against JSBSim", "",
          f"Controller `{report['controller']}`; JSBSim dt = "
          f"{_dt_text(report['settings']['jsbsim_dt_s'])}. Δ = JSBSim − reduced "
          "model; ϑ and δ relative to the trim, α as α − α_trim (JSBSim) against x1 (reduced). "
          "The reduced model runs about each configuration's JSBSim trim with the "
          "configuration's elevator (ideal, or the aircraft's servo).", "",
          "## Configurations", "", "| name | what | flat Earth | PI speed hold |",
          "|---|---|---|---|"]
    for name, c in report["configurations"].items():
        md.append(f"| `{name}` | {c['label']} | {c['flat_earth']} | {c['speed_hold']} |")
    md += ["", "## Discrepancy per configuration", "", ablation_table(report["scenarios"]), ""]
    for name, s in report["scenarios"].items():
        md += [p for q in _scenario_prose(name, s) for p in (q, "")]
    md += ["### JSBSim's path: what eq. (1) holds constant", "", path_table(report["scenarios"])]
    md += ["", "## Metrics (eqs. 52–54) on both plants", ""]
    for name, s in report["scenarios"].items():
        md += [metrics_table(name, s), "", f"![{name}](validation_{name}.png)", ""]
    md += ["## Numerics of `paper_assumptions`", "",
           "Latency matching = the reduced model's command delayed by one sample (the outside "
           "loop's one-frame latency: a command set between two `fdm.run()` calls acts one "
           "frame later than one computed inside JSBSim).", ""]
    for name, s in report["scenarios"].items():
        if s.get("numerics"):
            md += [f"**{name}**", "", numerics_table(s["numerics"]), ""]
    lin = report.get("linearisation")
    if lin:
        md += ["## Linearisation", "", linearisation_table(lin["grid"] + lin.get("wide", [])),
               "", "![poles](validation_poles.png)", ""]
        md += [p for q in _linearisation_prose(report) for p in (q, "")]
    write_text(out / "validation.md", "\n".join(md) + "\n")

