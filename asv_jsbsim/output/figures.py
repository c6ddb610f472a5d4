"""Every figure of the tool (PNG): runs like the paper's Figures 3–18, Monte Carlo histograms
(Figures 19–24), the validation overlays and poles.

Matplotlib's object API only (``matplotlib.figure.Figure``): importing this module does not
touch pyplot or the process's backend, and nothing draws on a screen. Matplotlib itself is
imported on the first figure, so commands that draw none start fast.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..files import atomic_path

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..sim.loop import RunResult

__all__ = ["COLOURS", "TOLERANCES_DEG", "controller_label", "plot_comparison", "plot_histograms",
           "plot_poles", "plot_tuning_maps", "plot_validation", "save"]

COLOURS = {"ladrc": "tab:blue", "ladrc_ppc": "tab:orange", "ladrc_ppc_printed_gain": "tab:green"}
#: Tolerance lines of the log-|e1| panel: the settling tolerance and the paper's CT (deg).
TOLERANCES_DEG = (1e-3, 1e-6)
_FUNNEL_STYLES = ("--", ":", "-.", (0, (5, 1)))

#: (file stem, y label, channel or function of the result, paper figure numbers)
PANELS = [
    ("pitch", "pitch angle ϑ − ϑ_op [deg]", "theta", "3, 11"),
    ("error", "tracking error e1 [deg]", "error", "4, 12"),
    ("log_error", "|e1| [deg] (log scale)", "error", "4, 12"),
    ("rate", "pitch rate ωz [deg/s]", "q", "5, 13"),
    ("elevator", "elevator u = δ − δ_op [deg]", "u_cmd", "6, 14"),
    ("f_estimate", "total disturbance f, z3 [deg/s²]", "z3", "7–8, 15–16"),
    ("f_error", "estimation error f − z3 [deg/s²]", None, "9–10, 17–18"),
]


def _figure(**kwargs: Any) -> Figure:
    """A new figure (imports Matplotlib's object API on first use)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def _colormap(name: str) -> Any:
    import matplotlib

    return matplotlib.colormaps[name]


def save(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG atomically (no half-written file under the final name)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path


def _colour(name: str, i: int) -> str:
    return COLOURS.get(name, f"C{i + 3}")


def controller_label(desc: dict) -> str:
    """A human name from a controller's ``describe()`` or its scenario table: "LADRC",
    "LADRC-PPC (kp = ωc²)", "LADRC-PPC (printed kp = ρ∞ωc²)", "+ LESO4" for z4."""
    if desc.get("kind", "ladrc_ppc" if "kp_rule" in desc else "ladrc") == "ladrc":
        base = "LADRC"
    elif desc.get("kp_rule") == "printed":
        base = "LADRC-PPC (printed kp = ρ∞ωc²)"
    else:
        base = "LADRC-PPC (kp = ωc²)"
    return base + (" + LESO4" if desc.get("leso_order") == 4 else "")


def _labels(results: dict[str, RunResult]) -> dict[str, str]:
    """Human labels; the internal name is added where two controllers would share one."""
    lab = {n: controller_label(r.params.get("controller", {})) for n, r in results.items()}
    return {n: v if list(lab.values()).count(v) == 1 else f"{v} [{n}]" for n, v in lab.items()}


def _funnels(results: dict[str, RunResult]) -> list[tuple[list[str], RunResult]]:
    """Controllers grouped by identical ρ(t): one band per distinct funnel."""
    groups: list[tuple[list[str], RunResult]] = []
    for name, r in results.items():
        if "rho" not in r.channels:
            continue
        rho = r.channel("rho")
        for names, first in groups:
            if first.n_done == r.n_done and np.array_equal(first.channel("rho"), rho):
                names.append(name)
                break
        else:
            groups.append(([name], r))
    return groups


def plot_comparison(results: dict[str, RunResult], out_dir: str | Path, *,
                    title: str = "") -> list[Path]:
    """Write one PNG per panel (and an overview) into ``out_dir``; returns the paths.

    Solid lines are each controller's signal; the legend names every other style (applied
    elevator, true f, funnel bands, tolerance lines). The log-|e1| panel shows convergence
    against the 1e-3° and 1e-6° lines (the paper's CT tolerance) and the funnels' ρ(t).
    """
    for r in results.values():
        r.require_channels()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    labels = _labels(results)
    paths = []
    for stem, ylabel, channel, figs in PANELS:
        fig = _figure(figsize=(7, 3.6), layout="tight")
        ax = fig.subplots()
        _draw(ax, results, labels, stem, channel)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title} — cf. paper Fig. {figs}" if title else f"cf. paper Fig. {figs}",
                     fontsize=9)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:  # (a channel the plant does not record: empty)
            ax.legend(fontsize=7)
        paths.append(save(fig, out / f"{stem}.png"))
    fig = _figure(figsize=(12, 12), layout="tight")
    axes = fig.subplots(4, 2, sharex=True)
    for ax, (stem, ylabel, channel, _) in zip(axes.flat, PANELS, strict=False):
        _draw(ax, results, labels, stem, channel)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    axes.flat[-1].set_axis_off()
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title)
    paths.append(save(fig, out / "overview.png"))
    return paths


def _draw(ax, results: dict[str, RunResult], labels: dict[str, str], stem: str,
          channel: str | None) -> None:
    for i, (name, r) in enumerate(results.items()):
        t, c, lab = r.t[: r.n_done], _colour(name, i), labels[name]
        ch = r.channels
        if stem == "f_error":
            if "f_true" in ch:
                ax.plot(t, r.channel("f_true") - r.channel("z3"), color=c, lw=1, label=lab)
            continue
        if stem == "log_error":
            ax.semilogy(t, np.maximum(np.abs(r.channel("error")), 1e-16), color=c, lw=1.1,
                        label=f"{lab} |e1|")
            continue
        ax.plot(t, r.channel(channel), color=c, lw=1.2, label=lab)
        if stem == "pitch" and i == 0:
            ax.plot(t, r.channel("command"), "k--", lw=0.8, label="command x1c (black dashed)")
        if stem == "elevator" and "u_applied" in ch:
            ax.plot(t, r.channel("u_applied"), color=c, lw=0.6, ls=":",
                    label=f"{lab}: applied (dotted)")
        if stem == "f_estimate" and "f_true" in ch:
            ax.plot(t, r.channel("f_true"), color=c, lw=0.7, ls="--",
                    label=f"{lab}: true f (dashed)")
    if stem in ("pitch", "error", "log_error"):
        _draw_funnels(ax, results, labels, stem)
    if stem == "log_error":
        for tol, ls in zip(TOLERANCES_DEG, ("-.", ":"), strict=True):
            name = f"{tol:.0e}".replace("e-0", "e-")
            ax.axhline(tol, color="0.35", lw=0.8, ls=ls,
                       label=f"{name}° ({'settling' if tol > 1e-6 else 'paper CT'}, grey)")
        ax.set_ylim(1e-9, 3.0)
    if stem == "error":
        ax.set_ylim(-0.5, 1.6)


def _draw_funnels(ax, results, labels, stem: str) -> None:
    """ρ(t): one band (or, on the log panel, one line) per distinct funnel, each its style."""
    names = list(results)
    for j, (group, r) in enumerate(_funnels(results)):
        t, rho = r.t[: r.n_done], r.channel("rho")
        c = _colour(group[0], names.index(group[0])) if len(group) == 1 else "0.4"
        ls = _FUNNEL_STYLES[j % len(_FUNNEL_STYLES)]
        who = " = ".join(labels[g] for g in group)
        if stem == "log_error":
            ax.semilogy(t, rho, color=c, lw=0.9, ls=ls, label=f"ρ(t) of {who}")
            continue
        centre = r.channel("command") if stem == "pitch" else 0.0
        ax.fill_between(t, centre - rho, centre + rho, facecolor=c, alpha=0.10, edgecolor=c,
                        linestyle=ls, lw=0.8, label=f"funnel ±ρ(t) of {who}")


# -- Monte Carlo --------------------------------------------------------------------------------
def plot_histograms(values: dict[str, dict[str, list[float]]], out: str | Path, *,
                    labels: dict[str, str], ours_mean: dict[str, dict[str, float | None]],
                    paper_mean: dict[str, dict[str, float]]) -> list[Path]:
    """Histograms per index (one PNG each, one panel per controller), like Figures 19–24.

    ``values[index][controller]``: the runs' values; ``ours_mean``/``paper_mean``
    ``[controller][index]``: vertical lines (absent = not drawn).
    """
    paths = []
    for k, per in values.items():
        names = list(per)
        fig = _figure(figsize=(7, 2.4 * len(names)), layout="tight")
        axes = fig.subplots(len(names), 1, squeeze=False)
        for ax, name in zip(axes[:, 0], names, strict=True):
            x = per[name]
            if x:
                ax.hist(x, bins=40, color="tab:blue", alpha=0.8)
                mean = ours_mean.get(name, {}).get(k)
                if mean is not None:
                    ax.axvline(mean, color="k", label="ours μ")
            else:
                ax.text(0.5, 0.5, "no run reached this index", ha="center", va="center",
                        transform=ax.transAxes, fontsize=9, color="0.4")
            if k in paper_mean.get(name, {}):
                ax.axvline(paper_mean[name][k], color="tab:red", ls="--", label="paper μ")
            ax.set_title(f"{name}: {labels[k]} (n = {len(x)})", fontsize=9)
            ax.set_ylabel("runs")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
        axes[-1, 0].set_xlabel(labels[k])
        paths.append(save(fig, Path(out) / f"mc_{k}.png"))
    return paths


# -- validation ---------------------------------------------------------------------------------
def plot_validation(pairs: dict[str, Any], path: Path, *, title: str) -> Path:
    """Both plants in ``paper_assumptions`` and ``full``, and |Δϑ| of every configuration.

    ``pairs[configuration]`` has ``jsbsim``/``reduced`` RunResults, ``trim.alpha_deg`` and
    ``alpha_op_reduced`` (:class:`~asv_jsbsim.studies.validation.pairs.PairRun`).
    """
    fig = _figure(figsize=(9, 11), layout="tight")
    axes = fig.subplots(4, 1, sharex=True)
    for name, colour in (("paper_assumptions", "tab:blue"), ("full", "tab:red")):
        p = pairs.get(name)
        if p is None:
            continue
        for res, ls, plant, a0 in ((p.jsbsim, "-", "JSBSim", p.trim.alpha_deg),
                                   (p.reduced, "--", "reduced", p.alpha_op_reduced)):
            t = res.t[: res.n_done]
            lab = f"{plant} {name}"
            axes[0].plot(t, res.channel("theta"), ls, color=colour, lw=1.1, label=lab)
            axes[1].plot(t, res.channel("alpha") - a0, ls, color=colour, lw=1.1, label=lab)
            axes[2].plot(t, res.channel("u_cmd"), ls, color=colour, lw=1.1, label=lab)
    first = next(iter(pairs.values())).jsbsim
    axes[0].plot(first.t[: first.n_done], first.channel("command"), "k:", lw=0.8,
                 label="command")
    for i, (name, p) in enumerate(pairs.items()):
        n = min(p.jsbsim.n_done, p.reduced.n_done)
        d = np.abs(p.jsbsim.channel("theta")[:n] - p.reduced.channel("theta")[:n])
        axes[3].semilogy(p.jsbsim.t[:n], np.maximum(d, 1e-12), color=f"C{i}", lw=0.9,
                         label=name)
    labels = ("ϑ − ϑ_trim [deg]", "α − α_trim [deg]", "u = δ − δ_trim (command) [deg]",
              "|Δϑ| JSBSim − reduced [deg]")
    for ax, lab in zip(axes, labels, strict=True):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[3].set_ylim(1e-7, None)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    return save(fig, path)


def plot_poles(points: Sequence[dict], path: Path) -> Path:
    """Short-period poles of JSBSim (full physics) and of the reduced model over the sweep."""
    fig = _figure(figsize=(7, 5), layout="tight")
    ax = fig.subplots()
    cmap = _colormap("tab20")
    for i, pt in enumerate(points):
        f = pt["full"]
        c = cmap(i % 20)
        lab = f"{pt['speed_mps']:.0f} m/s, {pt['altitude_m'] / 1000:.0f} km"
        pj, pr = np.array(f["poles_jsbsim"]), np.array(f["poles_reduced"])
        ax.plot(pj[:, 0], pj[:, 1], "o", color=c, label=lab)
        ax.plot(pr[:, 0], pr[:, 1], "x", color=c)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [rad/s]")
    ax.set_title("short-period poles: JSBSim full (o) vs reduced model s² = ∂f/∂α (x)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=3)
    return save(fig, path)


# -- tuning maps --------------------------------------------------------------------------------
#: (row key, panel title, scale to the plotted unit)
MAP_PANELS = (
    ("settle_1e-4_s", "settled 1e-4° [s]", 1.0), ("settle_1e-3_s", "settled 1e-3° [s]", 1.0),
    ("delay_margin_s", "delay margin [ms]", 1e3), ("noise_u_std_deg", "u std, noise [deg]", 1.0),
    ("acc_deg2_s", "ACC [deg²·s]", 1.0), ("peak_rate_deg_s", "peak |u̇| [deg/s]", 1.0),
    ("max_e_over_rho", "max |e1|/ρ", 1.0),
)
MAP_AXES = {"omega": ("omega_c", "omega_o", "ωc [rad/s]", "ωo [rad/s]"),
            "funnel": ("rho_inf", "kappa", "ρ∞ [deg]", "κ [1/s]")}


def plot_tuning_maps(result: Any, out_dir: str | Path, *,
                     recommended: dict | None = None) -> list[Path]:
    """Heat maps of every (plant, controller, map) of a tuning study, one PNG each.

    Grey cells with "—": not settled, unstable or not measured. The paper's point (★) is on
    every map; the recommended point of the plant (○), when it lies on the map.
    """
    from .. import paper

    out = Path(out_dir)
    paths = []
    for plant, rows in result.rows.items():
        rec = (recommended or {}).get(plant) or {}
        for name, rs in rows.items():
            for map_name, (xk, yk, xl, yl) in MAP_AXES.items():
                pts = [r for r in rs if r["map"] == map_name]
                if not pts:
                    continue
                funnel = any(r.get("max_e_over_rho") is not None for r in pts)
                panels = [p for p in MAP_PANELS if funnel or p[0] != "max_e_over_rho"]
                # fixed margins: a layout engine would draw the 450 cell labels twice
                fig = _figure(figsize=(4.2 * 4, 3.6 * 2))
                fig.subplots_adjust(left=0.04, right=0.99, bottom=0.08, top=0.9, wspace=0.3,
                                    hspace=0.35)
                axes = list(fig.subplots(2, 4, squeeze=False).flat)
                xs, ys = sorted({r[xk] for r in pts}), sorted({r[yk] for r in pts})
                star = (paper.GAINS[xk], paper.GAINS[yk])
                mine = rec.get("point") if rec.get("controller") == name else None
                for ax, (key, title, scale) in zip(axes, panels, strict=False):
                    _heat(ax, pts, xs, ys, xk, yk, key, scale)
                    ax.set_title(title, fontsize=9)
                    ax.set_xlabel(xl, fontsize=8)
                    ax.set_ylabel(yl, fontsize=8)
                    _mark(ax, xs, ys, star, "*", "paper's point (ωo = 40, ωc = 10"
                          + (", ρ∞ = 0.05, κ = 5)" if map_name == "funnel" else ")"))
                    if mine is not None and mine["map"] == map_name:
                        _mark(ax, xs, ys, (mine[xk], mine[yk]), "o", "recommended")
                spare = axes[len(panels):]
                for ax in spare:
                    ax.set_axis_off()
                handles, names = axes[0].get_legend_handles_labels()
                (spare[0] if spare else fig).legend(handles, names, loc="center", fontsize=8,
                                                    title="markers (every panel)")
                where = ("" if map_name == "omega" else
                         f" at ωc = {pts[0]['omega_c']:g}, ωo = {pts[0]['omega_o']:g}")
                who = controller_label(result.scenario.controllers[name].model_dump())
                fig.suptitle(f"{result.scenario.name} on {plant}: {who}{where}")
                paths.append(save(fig, out / f"tune_{plant}_{name}_{map_name}.png", dpi=90))
    return paths


def _heat(ax, pts, xs, ys, xk, yk, key, scale) -> None:
    z = np.full((len(ys), len(xs)), np.nan)
    for r in pts:
        v = r.get(key)
        if v is not None and (key != "delay_margin_s" or r.get("stable")):
            z[ys.index(r[yk]), xs.index(r[xk])] = v * scale
    ax.set_facecolor("0.85")
    im = ax.imshow(np.ma.masked_invalid(z), origin="lower", aspect="auto", cmap="viridis")
    ax.figure.colorbar(im, ax=ax, shrink=0.85)
    for (i, j), v in np.ndenumerate(z):
        text = "—" if np.isnan(v) else f"{v:.0f}" if abs(v) >= 1000 else f"{v:.3g}"
        ax.text(j, i, text, ha="center", va="center", fontsize=6,
                color="k" if np.isnan(v) else "w")
    ax.set_xticks(range(len(xs)), [f"{x:.3g}" for x in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [f"{y:.3g}" for y in ys], fontsize=7)


def _mark(ax, xs, ys, point, marker: str, label: str) -> None:
    """A marker at a grid point (index coordinates; interpolated between grid values)."""
    x, y = (float(np.interp(np.log(v), np.log(grid), np.arange(len(grid))))
            for v, grid in zip(point, (xs, ys), strict=True))
    ax.plot([x], [y], marker, ms=18 if marker == "*" else 20, mfc="none",
            mec="red" if marker == "*" else "magenta", mew=1.6, ls="", label=label)
