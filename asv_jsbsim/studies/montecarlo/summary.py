"""Statistics and report of a study: summary.json, summary.md (Table 3 beside the paper's),
histograms."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ... import __version__
from ...files import write_json, write_text
from ...output.figures import plot_histograms
from ...output.tables import LABELS, grid, num
from ...paper import TABLE3
from ...provenance import provenance
from ...scenario.load import scenario_sha256
from ...scenario.schema import Scenario
from .execute import Row

__all__ = ["STAT_KEYS", "distribution_table", "latest_rows", "summarize", "summary_markdown",
           "table3", "worst_runs", "write_report"]

#: Table 3's indexes (summary.json keys per controller), plus CT at 1e-3° (ours): on JSBSim
#: the 1e-6° CT is never reached.
STAT_KEYS = ("ct_s", "ct_1e-3_s", "av_deg", "acc_deg2_s")


def _stats(values: list[tuple[int, float]]) -> dict:
    """mean, sample std (ddof = 1), n, percentiles, min and max with the worst run's index."""
    if not values:
        return {"mean": None, "std": None, "n": 0, "p5": None, "p50": None, "p95": None,
                "min": None, "max": None, "worst_run": None}
    values = sorted(values)
    runs = np.array([r for r, _ in values])
    x = np.array([v for _, v in values], float)
    p5, p50, p95 = (float(v) for v in np.percentile(x, [5, 50, 95]))
    k = int(np.argmax(x))
    return {"mean": float(np.mean(x)), "std": float(np.std(x, ddof=1)) if len(x) > 1 else None,
            "n": len(x), "p5": p5, "p50": p50, "p95": p95, "min": float(np.min(x)),
            "max": float(x[k]), "worst_run": int(runs[k])}


def latest_rows(rows: Iterable[Row], runs: int, controllers: Sequence[str]) -> list[Row]:
    """Rows of runs < ``runs`` for ``controllers``, one per (run, controller), sorted."""
    keep: dict[tuple[int, str], Row] = {}
    for r in rows:
        if r["run"] < runs and r["controller"] in controllers:
            keep.setdefault((r["run"], r["controller"]), r)
    order = {n: i for i, n in enumerate(controllers)}
    return sorted(keep.values(), key=lambda r: (order[r["controller"]], r["run"]))


def summarize(rows: Iterable[Row], *, runs: int, seed: int, plant: str,
              controllers: Sequence[str]) -> dict:
    """summary.json: ``{runs, failed, errored, seed, plant, <controller>: {<STAT_KEYS>}}``.

    Statistics use the runs with status "ok"; CT only the converged ones (``ct_s.n``, and
    ``ct_s.not_converged``). ``failed`` counts runs in which at least one controller failed
    (diverged or errored), ``errored`` those in which one raised an error.
    """
    rows = latest_rows(rows, runs, controllers)
    out: dict[str, Any] = {"runs": runs, "failed": len({r["run"] for r in rows
                                                        if r["status"] != "ok"}),
                           "errored": len({r["run"] for r in rows
                                           if r["status"].startswith("error")}),
                           "seed": seed, "plant": plant}
    for name in controllers:
        ok = [r for r in rows if r["controller"] == name and r["status"] == "ok"
              and r["metrics"] is not None]
        out[name] = {k: _stats([(r["run"], r["metrics"][k]) for r in ok
                                if r["metrics"].get(k) is not None]) for k in STAT_KEYS}
        out[name]["ct_s"]["not_converged"] = len(ok) - out[name]["ct_s"]["n"]
    return out


def table3(summary: dict, controllers: Sequence[str], *, markdown: bool = False) -> str:
    """Table 3 (μ and σ of CT, AV, ACC) of the paper beside ours, one column per controller."""
    header = ["index", "paper LADRC", "paper LADRC-PPC", *(f"ours {n}" for n in controllers)]
    rows = []
    for k in STAT_KEYS:
        for stat, sym in (("mean", "μ"), ("std", "σ")):
            paper = [TABLE3[c].get(k, {}).get(stat) for c in ("ladrc", "ladrc_ppc")]
            rows.append([f"{LABELS[k]} {sym}", *(num(x) for x in paper),
                         *(num(summary[n][k][stat]) for n in controllers)])
    rows.append(["runs ok / CT converged", "1000", "1000",
                 *(f"{summary[n]['av_deg']['n']} / {summary[n]['ct_s']['n']}"
                   for n in controllers)])
    return grid(header, rows, markdown)


def distribution_table(summary: dict, controllers: Sequence[str], *,
                       markdown: bool = False) -> str:
    """p5, p50, p95, min and max (with the worst run) of each index and controller."""
    header = ["controller", "index", "n", "p5", "p50", "p95", "min", "max", "worst run"]
    rows = [[n, LABELS[k], str(s["n"]), *(num(s[q]) for q in ("p5", "p50", "p95", "min",
                                                                "max")), num(s["worst_run"])]
            for n in controllers for k, s in ((k, summary[n][k]) for k in STAT_KEYS)]
    return grid(header, rows, markdown)


def summary_markdown(summary: dict, rows: Sequence[Row], *, scenario: Scenario,
                     controllers: Sequence[str]) -> str:
    """summary.md: Table 3 beside the paper's, distributions, failures, how it was sampled."""
    rows = latest_rows(rows, summary["runs"], controllers)
    failed = [r for r in rows if r["status"] != "ok"]
    per = {n: sum(r["controller"] == n for r in failed) for n in controllers}
    disp = scenario.monte_carlo.dispersions
    lines = [
        f"# Monte Carlo: {scenario.name} on the {summary['plant']} plant", "",
        f"N = {summary['runs']} runs per controller, root seed {summary['seed']} "
        f"(run i: SeedSequence({summary['seed']}).spawn(N)[i]); asv-jsbsim {__version__}.",
        "σ is the sample standard deviation (ddof = 1); CT statistics use the converged runs.",
        "", "## Table 3 beside the paper's", "",
        table3(summary, controllers, markdown=True), "",
        "## Distributions and worst cases", "",
        distribution_table(summary, controllers, markdown=True), "",
        "## Failed and not converged", "",
        f"Runs with at least one failed controller: {summary['failed']} of {summary['runs']}.",
        "",
        grid(["controller", "failed", "not converged (CT)"],
              [[n, str(per[n]), str(summary[n]["ct_s"]["not_converged"])]
               for n in controllers], True), "",
    ]
    if failed:
        lines += [f"- run {r['run']}, {r['controller']}: {r['status']}" for r in failed[:20]]
        lines += [f"- … and {len(failed) - 20} more (see results.jsonl)"] * (len(failed) > 20)
        lines.append("")
    lines += ["## Dispersions", "",
              grid(["parameter", "distribution", "mean", "σ", "low", "high"],
                    [[k, d.dist, num(d.mean), num(d.sigma), num(d.low), num(d.high)]
                     for k, d in sorted(disp.items())], True), "",
              "Normal dispersions with bounds are truncated normals (inverse CDF); see "
              "docs/montecarlo.md.", ""]
    return "\n".join(lines)


def plot_study_histograms(summary: dict, rows: Sequence[Row], out: str | Path,
                          controllers: Sequence[str]) -> list[Path]:
    """Histograms of CT, AV and ACC per controller (like Figures 19–24), one PNG per index."""
    rows = latest_rows(rows, summary["runs"], controllers)
    values = {k: {name: [r["metrics"][k] for r in rows if r["controller"] == name
                         and r["status"] == "ok" and r["metrics"]
                         and r["metrics"].get(k) is not None] for name in controllers}
              for k in STAT_KEYS}
    means = {name: {k: summary[name][k]["mean"] for k in STAT_KEYS} for name in controllers}
    paper = {name: {k: v["mean"] for k, v in TABLE3.get(name, {}).items()}
             for name in controllers}
    return plot_histograms(values, out, labels=LABELS, ours_mean=means, paper_mean=paper)


def write_report(out: str | Path, summary: dict, rows: Sequence[Row], *, scenario: Scenario,
                 controllers: Sequence[str], figures: bool = True) -> list[Path]:
    """Write summary.json (with its provenance), summary.md and (``figures``) the histograms;
    returns the paths."""
    out = Path(out)
    write_json(out / "summary.json", {**summary, "provenance": provenance(
        scenario_sha256=scenario_sha256(scenario), seed=summary["seed"])})
    write_text(out / "summary.md", summary_markdown(summary, rows, scenario=scenario,
                                                    controllers=controllers))
    paths = [out / "summary.json", out / "summary.md"]
    if figures:
        paths += plot_study_histograms(summary, rows, out, controllers)
    return paths


def worst_runs(summary: dict, controllers: Sequence[str]) -> list[tuple[str, int, str]]:
    """(controller, run, why) of the max-CT and max-AV run of each controller."""
    out = []
    for n in controllers:
        for k, why in (("ct_s", "max CT"), ("av_deg", "max AV")):
            r = summary[n][k]["worst_run"]
            if r is not None and (n, r) not in {(a, b) for a, b, _ in out}:
                out.append((n, r, why))
    return out

