"""Figures like the paper's Figures 3–18 (matplotlib, Agg): one PNG per quantity, controllers
overlaid, funnel ±ρ(t) drawn for LADRC-PPC runs."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from .files import atomic_path
from .simulation import RunResult

COLOURS = {"ladrc": "tab:blue", "ladrc_ppc": "tab:orange", "ladrc_ppc_printed_gain": "tab:green"}

#: (file stem, y label, channel or function of the result, paper figure numbers)
PANELS = [
    ("pitch", "pitch angle ϑ − ϑ_op [deg]", "theta", "3, 11"),
    ("error", "tracking error e1 [deg]", "error", "4, 12"),
    ("rate", "pitch rate ωz [deg/s]", "q", "5, 13"),
    ("elevator", "elevator u = δ − δ_op [deg]", "u_cmd", "6, 14"),
    ("f_estimate", "total disturbance f, z3 [deg/s²]", "z3", "7–8, 15–16"),
    ("f_error", "estimation error f − z3 [deg/s²]", None, "9–10, 17–18"),
]


def _colour(name: str, i: int) -> str:
    return COLOURS.get(name, f"C{i + 3}")


def plot_comparison(results: dict[str, RunResult], out_dir: str | Path, *,
                    title: str = "") -> list[Path]:
    """Write one PNG per panel (and an overview) into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, ylabel, channel, figs in PANELS:
        fig, ax = plt.subplots(figsize=(7, 3.6))
        _draw(ax, results, stem, channel)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title} — cf. paper Fig. {figs}" if title else f"cf. paper Fig. {figs}",
                     fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        paths.append(_save(fig, out / f"{stem}.png"))
    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    for ax, (stem, ylabel, channel, _) in zip(axes.flat, PANELS, strict=False):
        _draw(ax, results, stem, channel)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title)
    paths.append(_save(fig, out / "overview.png"))
    return paths


def _draw(ax, results: dict[str, RunResult], stem: str, channel: str | None) -> None:
    for i, (name, r) in enumerate(results.items()):
        t, c = r.t[: r.n_done], _colour(name, i)
        ch = r.channels
        if stem == "f_error":
            if "f_true" in ch:
                ax.plot(t, r.channel("f_true") - r.channel("z3"), color=c, lw=1, label=name)
            continue
        ax.plot(t, r.channel(channel), color=c, lw=1.2, label=name)
        if stem == "pitch" and i == 0:
            ax.plot(t, r.channel("command"), "k--", lw=0.8, label="command x1c")
        if stem == "elevator" and "u_applied" in ch:
            ax.plot(t, r.channel("u_applied"), color=c, lw=0.6, ls=":", label=f"{name} applied")
        if stem == "f_estimate" and "f_true" in ch:
            ax.plot(t, r.channel("f_true"), color=c, lw=0.7, ls="--", label=f"{name} true f")
        if "rho" in ch and stem in ("pitch", "error"):
            centre = r.channel("command") if stem == "pitch" else 0.0
            rho = r.channel("rho")
            ax.fill_between(t, centre - rho, centre + rho, color=c, alpha=0.12,
                            label=f"{name} funnel ±ρ(t)")
    if stem == "error":
        ax.set_ylim(-0.5, 1.6)


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return path
