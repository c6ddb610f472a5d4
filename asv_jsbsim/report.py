"""Text and Markdown tables: our metrics, and ours beside the paper's with ratios."""

from __future__ import annotations

from .paper import METRIC_LABELS

KEYS = ("ct_s", "av_deg", "sd_deg", "acc_deg2_s")


def fmt(x, digits: int = 4) -> str:
    if x is None:
        return "not conv."
    return f"{x:.{digits}g}"


def ratio(num, den) -> str:
    """'a : 1' with LADRC first for CT/AV/SD (bigger is worse), as the paper prints them."""
    if num is None or den is None or den == 0:
        return "—"
    return f"{num / den:.2f} : 1"


def _grid(header: list[str], rows: list[list[str]], markdown: bool) -> str:
    if markdown:
        out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        out += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(out)
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows, strict=False)]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=False))  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in widths])] + [line(r) for r in rows])


def metrics_table(metrics: dict[str, dict], *, title: str = "", markdown: bool = False) -> str:
    """One row per metric, one column per controller (CT, AV, SD, ACC, funnel max|e|/ρ)."""
    names = list(metrics)
    rows = [[METRIC_LABELS[k]] + [fmt(metrics[n].get(k)) for n in names] for k in KEYS]
    rows.insert(1, ["CT at 1e-3 deg [s]"] + [fmt(metrics[n].get("ct_1e-3_s")) for n in names])
    rows.insert(2, ["settled 1e-3 deg [s]"] + [fmt(metrics[n].get("settle_1e-3_s"), 4)
                                               if metrics[n].get("settle_1e-3_s") is not None
                                               else "not settled" for n in names])
    rows.append(["ACC Q [rad²·s]"] + [fmt(metrics[n].get("acc_rad2_s")) for n in names])
    if any("max_e_over_rho" in metrics[n] for n in names):
        rows.append(["max |e1|/ρ"] + [fmt(metrics[n].get("max_e_over_rho"), 3)
                                      if "max_e_over_rho" in metrics[n] else "—" for n in names])
        rows.append(["funnel violated [s]"] + [
            fmt(metrics[n].get("funnel_violation_time_s"), 3)
            if "max_e_over_rho" in metrics[n] else "—" for n in names])
        rows.append(["λ clamped / funnel yielded [samples]"] + [
            f"{metrics[n].get('lambda_clamp_samples', 0)} / "
            f"{metrics[n].get('funnel_yield_samples', 0)}"
            if "max_e_over_rho" in metrics[n] else "—" for n in names])
    rows.append(["status"] + [metrics[n].get("status", "ok") for n in names])
    table = _grid(["index", *names], rows, markdown)
    return f"{title}\n{table}" if title else table


def comparison_table(ours: dict[str, dict], paper: dict[str, dict], *, ppc: str = "ladrc_ppc",
                     markdown: bool = False) -> str:
    """The paper's table beside ours: LADRC, LADRC-PPC and the LADRC : PPC ratio of each."""
    header = ["index", "paper LADRC", "paper PPC", "paper ratio", "ours LADRC", f"ours {ppc}",
              "ours ratio"]
    rows = []
    for k in KEYS:
        pl, pp = paper["ladrc"][k], paper["ladrc_ppc"][k]
        ol, op = ours["ladrc"].get(k), ours[ppc].get(k)
        if k == "acc_deg2_s":  # the paper prints ACC as 1 : (PPC/LADRC)
            pr = f"1 : {pp / pl:.2f}"
            orr = "—" if ol is None or op is None else f"1 : {op / ol:.2f}"
        else:
            pr, orr = ratio(pl, pp), ratio(ol, op)
        rows.append([METRIC_LABELS[k], fmt(pl), fmt(pp), pr, fmt(ol), fmt(op), orr])
        if k == "ct_s":
            ol, op = ours["ladrc"].get("ct_1e-3_s"), ours[ppc].get("ct_1e-3_s")
            rows.append(["CT at 1e-3 deg [s]", "—", "—", "—", fmt(ol), fmt(op), ratio(ol, op)])
    return _grid(header, rows, markdown)
