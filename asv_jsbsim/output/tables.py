"""Text and Markdown tables: one grid, one number format, the metric labels in one place.

Every table of the tool (run metrics, the paper's tables beside ours, Monte Carlo, validation,
robustness, bench) is drawn by :func:`grid` and formats numbers with :func:`num`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .. import paper

__all__ = ["LABELS", "SETTLE_KEYS", "comparison_table", "grid", "metrics_table", "num", "ratio",
           "settle_ratio"]

#: Human labels of every metric key the tool writes.
LABELS: dict[str, str] = {
    **paper.METRIC_LABELS,
    "ct_1e-3_s": "first within 1e-3 deg [s] (may leave again)",
    "settle_1e-3_s": "settled 1e-3 deg [s]",
    "settle_1e-4_s": "settled 1e-4 deg [s]",
    "settle_1e-6_s": "settled 1e-6 deg [s]",
    "acc_rad2_s": "ACC Q [rad²·s]",
    "max_e_over_rho": "max |e1|/ρ",
    "funnel_violation_time_s": "funnel violated [s]",
}
#: Settling tolerances of the tables, tightest first (deg) and their keys.
SETTLE_KEYS = (("settle_1e-6_s", 1e-6), ("settle_1e-4_s", 1e-4), ("settle_1e-3_s", 1e-3))

KEYS = ("ct_s", "av_deg", "sd_deg", "acc_deg2_s")


def num(x: Any, digits: int = 4, none: str = "—") -> str:
    """A number with ``digits`` significant digits; ``none`` for None; ints as they are."""
    if x is None:
        return none
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}"


def fmt(x: Any, digits: int = 4) -> str:
    """A metric value; None means "not converged" (CT)."""
    return num(x, digits, none="not conv.")


def ratio(num_: float | None, den: float | None) -> str:
    """'a : 1' with LADRC first for CT/AV/SD (bigger is worse), as the paper prints them."""
    if num_ is None or den is None or den == 0:
        return "—"
    return f"{num_ / den:.2f} : 1"


def grid(header: Sequence[str], rows: Sequence[Sequence[str]], markdown: bool = False,
         indent: str = "") -> str:
    """A table: Markdown (``| a | b |``; the body's cells escaped, the header as given) or
    aligned plain text with a rule under the header."""
    if markdown:  # a cell's line breaks and bars would break its row
        def cell(c: object) -> str:
            return " ".join(str(c).splitlines()).replace("|", "\\|")

        out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
        return "\n".join(out)
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows, strict=True)]

    def line(r: Sequence[str]) -> str:
        return indent + "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()

    return "\n".join([line(header), line(["-" * w for w in widths])] + [line(r) for r in rows])


def metrics_table(metrics: dict[str, dict], *, title: str = "", markdown: bool = False,
                  u_unit: str = "deg") -> str:
    """One row per metric, one column per controller (CT, AV, SD, ACC, funnel max|e|/ρ).
    ``u_unit``: the unit of the command (a stock aircraft's: ACC in unit² · s, no radian row).
    A settling tolerance that no run followed (the metrics inside JSBSim have no 1e-4°) has
    no row."""
    names = list(metrics)
    # None: CT not converged; AV, SD (and max |e1|/ρ) of a run with no sample in the envelope
    rows = [[LABELS[k]] + [(fmt if k == "ct_s" else num)(metrics[n].get(k)) for n in names]
            for k in KEYS]
    if u_unit != "deg":
        rows[-1][0] = "ACC Q [unit²·s]"
    settle = [[LABELS[k]] + [_settled(metrics[n], k, "not settled") for n in names]
              for k, _ in reversed(SETTLE_KEYS) if any(k in metrics[n] for n in names)]
    settle = [r for r in settle if any(c != "n/a" for c in r[1:])]
    rows[1:1] = [[LABELS["ct_1e-3_s"]] + [fmt(metrics[n].get("ct_1e-3_s")) for n in names],
                 *settle]
    if u_unit == "deg":
        rows.append([LABELS["acc_rad2_s"]] + [fmt(metrics[n].get("acc_rad2_s")) for n in names])
    if any("max_e_over_rho" in metrics[n] for n in names):
        rows.append([LABELS["max_e_over_rho"]] + [
            num(metrics[n].get("max_e_over_rho"), 3) if "max_e_over_rho" in metrics[n] else "—"
            for n in names])
        rows.append([LABELS["funnel_violation_time_s"]] + [
            fmt(metrics[n].get("funnel_violation_time_s"), 3)
            if "max_e_over_rho" in metrics[n] else "—" for n in names])
        rows.append(["λ clamped / funnel yielded [samples]"] + [
            f"{metrics[n].get('lambda_clamp_samples', 0)} / "
            f"{metrics[n].get('funnel_yield_samples', 0)}"
            if "max_e_over_rho" in metrics[n] else "—" for n in names])
    rows.append(["status"] + [metrics[n].get("status", "ok") for n in names])
    table = grid(["index", *names], rows, markdown)
    return f"{title}\n{table}" if title else table


def _tol(tol: float) -> str:
    """1e-4 as '1e-4' (not '0.0001')."""
    return f"{tol:.0e}".replace("e-0", "e-")


def _settled(m: dict, key: str, never: str) -> str:
    """A settling time, ``never`` if it did not settle, "n/a" if it was not followed (no last
    sample outside either: the metrics system of the loop inside JSBSim has no 1e-4°)."""
    if m.get(key) is None and m.get(key.replace("settle_", "last_out_")) is None:
        return "n/a"
    return num(m.get(key), 4, none=never)


def _bound(m: dict, key: str, h: float) -> float | None:
    """A lower bound of a settling time that was not reached: after the last sample outside."""
    last = m.get(key.replace("settle_", "last_out_"))
    return None if last is None else last + h


def settle_ratio(a: dict, b: dict, key: str, h: float) -> str:
    """LADRC : PPC of a settling time; '≥' (or '≤') when one of them never settles."""
    sa, sb = a.get(key), b.get(key)
    if sa is not None and sb is not None:
        return ratio(sa, sb)
    if sa is None and sb is not None and sb > 0:
        lb = _bound(a, key, h)
        return "—" if lb is None else f"≥ {lb / sb:.2f} : 1"
    if sb is None and sa is not None:
        lb = _bound(b, key, h)
        return "—" if not lb else f"≤ {sa / lb:.2f} : 1"
    return "—"


def comparison_table(ours: dict[str, dict], paper_table: dict[str, dict], *,
                     ppc: str = "ladrc_ppc", markdown: bool = False, horizon_s: float = 4.0,
                     h: float = 1e-3) -> str:
    """The paper's table beside ours: LADRC, LADRC-PPC and the LADRC : PPC ratio of each.

    CT is the paper's (|e1| ≤ 1e-6° for 10 samples, first time); the settling times hold to
    the end of the run. Where both do not reach the paper's CT, its ratio is that of the
    tightest tolerance at which at least one settles ('≥' when LADRC never does). A time not
    reached shows the horizon ("not in 4 s"). No first-entry time at a loose tolerance.
    """
    header = ["index", "paper LADRC", "paper PPC", "paper ratio", "ours LADRC", f"ours {ppc}",
              "ours ratio"]
    lad, pp = ours["ladrc"], ours[ppc]
    never = f"not in {horizon_s:g} s"
    rows = []
    for k in KEYS:
        pl, pr_ = paper_table["ladrc"][k], paper_table["ladrc_ppc"][k]
        ol, op = lad.get(k), pp.get(k)
        if k == "acc_deg2_s":  # the paper prints ACC as 1 : (PPC/LADRC)
            pr = f"1 : {pr_ / pl:.2f}"
            orr = "—" if ol is None or op is None else f"1 : {op / ol:.2f}"
        elif k == "ct_s" and (ol is None or op is None):
            orr = "—"
            for key, tol in SETTLE_KEYS:
                if lad.get(key) is not None or pp.get(key) is not None:
                    orr = f"{settle_ratio(lad, pp, key, h)} (settled {_tol(tol)}°)"
                    break
            pr = ratio(pl, pr_)
        else:
            pr, orr = ratio(pl, pr_), ratio(ol, op)
        show = (lambda x: num(x, 4, none=never)) if k == "ct_s" else fmt
        rows.append([LABELS[k] + (" (paper: 1e-6°, first 10 samples)" if k == "ct_s" else ""),
                     fmt(pl), fmt(pr_), pr, show(ol), show(op), orr])
        if k == "ct_s":
            for key, _ in SETTLE_KEYS:
                rows.append([LABELS[key] + " (to the end)", "—", "—", "—",
                             _settled(lad, key, never), _settled(pp, key, never),
                             settle_ratio(lad, pp, key, h)])
    return grid(header, rows, markdown)
