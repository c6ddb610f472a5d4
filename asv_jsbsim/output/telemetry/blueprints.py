"""The layout of each kind of recording (``run``, ``comparison``, ``validation``,
``montecarlo``): which view shows which entities, where the legends go."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import rerun.blueprint as rrb

from .layout import PANELS, TIMELINE

__all__ = ["RunView", "blueprint", "legend_corner"]


@dataclass
class RunView:
    """What the layout needs of one logged run."""

    label: str  #: entity label (levels separated by '/')
    data: str  #: entity label that holds its data (another run's when it repeats that run)
    group: str  #: label without the last level
    display: str  #: name in legends
    panels: list[str]  #: panels with data, e.g. pitch, error, extra:theta_measured
    values: Callable[[str], list[np.ndarray]] = field(repr=False)  #: panel → its 1-D series
    vehicle: bool = False  #: has a 3D vehicle

    def path(self, panel: str) -> str:
        if panel.startswith("extra:"):
            return f"/extra/{panel[6:]}/{self.data}"
        if panel == "command":
            return f"{PANELS['command']}/{self.group}".rstrip("/")
        return f"{PANELS[panel]}/{self.data}"


#: Titles of the time-series panels.
TITLES = {
    "pitch": "Pitch θ and command θ_cmd (deg)",
    "error": "Tracking error e = θ_cmd − θ, light: PPC funnel ±ρ (deg)",
    "elevator": "Elevator: applied δ, light: command δ_cmd (deg)",
    "disturbance": "Total disturbance: LESO estimate z3, dark: true f (deg/s²)",
    "rate": "Pitch rate q (deg/s)", "alpha": "Angle of attack α (deg)",
    "leso": "LESO z1 (deg), light: z2 (deg/s)", "ppc": "PPC λ",
    "speed": "Speed V (m/s)", "altitude": "Altitude h (m)",
    "gamma": "Flight-path angle γ (deg)", "attitude": "Roll φ, light: heading ψ (deg)",
}
_TABS = ("disturbance", "rate", "alpha", "leso", "ppc")
_FLIGHT = ("speed", "altitude", "gamma")


def legend_corner(arrays: Sequence[np.ndarray]) -> rrb.components.Corner2D:
    """The right-hand corner whose band (right 40 %, top or bottom 35 % of the y-range) the
    data cross least: the transient at the left stays clear."""
    finite = [a[np.isfinite(a)] for a in arrays if len(a)]
    finite = [a for a in finite if a.size]
    if not finite:
        return rrb.components.Corner2D.RightBottom
    lo = min(float(a.min()) for a in finite)
    hi = max(float(a.max()) for a in finite)
    span = hi - lo or 1.0
    top = bottom = 0
    for a in arrays:
        right = a[int(0.6 * len(a)):]
        right = (right[np.isfinite(right)] - lo) / span
        top += int(np.count_nonzero(right > 0.65))
        bottom += int(np.count_nonzero(right < 0.35))
    return (rrb.components.Corner2D.RightTop if top < bottom
            else rrb.components.Corner2D.RightBottom)


def _ts(panel: str, runs: Sequence[RunView], name: str | None = None, *,
        legend: bool | None = None) -> rrb.TimeSeriesView | None:
    """A time-series view of ``panel`` for ``runs`` (the pitch panel adds their commands).

    Only the pitch panel shows its legend by default: the colours are the same in every
    panel and the titles say what the tints mean; the others can be switched on in the view's
    selection panel."""
    legend = panel == "pitch" if legend is None else legend
    have = [r for r in runs if panel in r.panels]
    if not have:
        return None
    paths, arrays = [], []
    if panel == "pitch":
        for r in runs:
            if "command" in r.panels and r.path("command") not in paths:
                paths.append(r.path("command"))
                arrays += r.values("command")
    for r in have:
        paths.append(r.path(panel))
        arrays += r.values(panel)
    title = name or TITLES.get(panel, panel.removeprefix("extra:"))
    return rrb.TimeSeriesView(
        origin="/", contents=[f"+ {p}" for p in dict.fromkeys(paths)], name=title,
        plot_legend=rrb.PlotLegend(corner=legend_corner(arrays), visible=legend))


def _views(*views) -> list:
    return [v for v in views if v is not None]


def _stack(runs: Sequence[RunView], name: str | None = None) -> rrb.Vertical:
    """Pitch, error, elevator, and tabs with the rest: the panels of one run or one group."""
    tabs = _views(*(_ts(p, runs) for p in _TABS))
    flight = _views(*(_ts(p, runs) for p in _FLIGHT))
    if flight:
        tabs.append(rrb.Grid(*flight, name="Flight condition V, h, γ"))
    tabs += _views(_ts("attitude", runs))
    extras = dict.fromkeys(p for r in runs for p in r.panels if p.startswith("extra:"))
    tabs += _views(*(_ts(p, runs) for p in extras))
    main = _views(_ts("pitch", runs), _ts("error", runs), _ts("elevator", runs))
    parts = [*main, rrb.Tabs(*tabs, active_tab=0)] if tabs else main
    return rrb.Vertical(*parts, row_shares=[3] * len(main) + [2] * (len(parts) - len(main)),
                        name=name)


def _vehicle(r: RunView) -> rrb.Spatial3DView:
    """The run's vehicle seen from the right, nose to the right, NED world (z down)."""
    return rrb.Spatial3DView(
        origin="/vehicle", contents=["+ /vehicle", f"+ /vehicle/{r.data}/**"],
        name=f"{r.display}: attitude φ, ϑ, ψ − ψ0",
        eye_controls=rrb.EyeControls3D(position=[-2.5, 11.0, -2.2], look_target=[0.3, 0.0, 0.0],
                                       eye_up=[0.0, 0.0, -1.0]))


def _title(group: str) -> str:
    return group.replace("/", " · ") or "runs"


def _groups(runs: Sequence[RunView]) -> dict[str, list[RunView]]:
    out: dict[str, list[RunView]] = {}
    for r in runs:
        out.setdefault(r.group, []).append(r)
    return out


def _wildcard(vehicles: bool) -> rrb.Container:
    """Before any run is known (a file being loaded, a live viewer): every entity of each
    panel."""
    def view(panel: str, *more: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            origin="/", contents=[f"+ {PANELS[p]}/**" for p in (panel, *more)],
            name=TITLES[panel],
            plot_legend=rrb.PlotLegend(corner=rrb.components.Corner2D.RightBottom))

    plots = rrb.Vertical(view("pitch", "command"), view("error"), view("elevator"),
                         rrb.Tabs(*(view(p) for p in _TABS), active_tab=0),
                         row_shares=[3, 3, 3, 2])
    if not vehicles:
        return plots
    return rrb.Horizontal(plots, rrb.Spatial3DView(origin="/vehicle", name="Attitude"),
                          column_shares=[3, 1.25])


def _run(runs: Sequence[RunView]) -> rrb.Container:
    plots = _stack(runs)
    vehicles = [_vehicle(r) for r in runs if r.vehicle]
    if not vehicles:
        return plots
    return rrb.Horizontal(plots, rrb.Vertical(*vehicles), column_shares=[3, 1.25])


def _comparison(runs: Sequence[RunView]) -> rrb.Container:
    groups = _groups(runs)
    overview = [_ts("pitch", g, f"{_title(name)}: θ (deg)", legend=i == 0)
                for i, (name, g) in enumerate(groups.items())]
    tabs = [rrb.Grid(*_views(*overview), name="Overview: θ per case and plant")]
    tabs += [_stack(g, _title(name)) for name, g in groups.items()]
    return rrb.Tabs(*tabs, active_tab=0)


def _validation(runs: Sequence[RunView]) -> rrb.Container:
    """Per scenario and quantity, a grid of configurations: JSBSim and the reduced model."""
    by_scenario: dict[str, dict[str, list[RunView]]] = {}
    for name, g in _groups(runs).items():
        scenario, _, conf = name.partition("/")
        by_scenario.setdefault(scenario, {})[conf or scenario] = g
    tabs = []
    for scenario, confs in by_scenario.items():
        for panel, sym in (("pitch", "θ"), ("alpha", "α"), ("elevator", "δ")):
            cells = [_ts(panel, g, f"{conf}: {sym}", legend=i == 0)
                     for i, (conf, g) in enumerate(confs.items())]
            if any(cells):
                tabs.append(rrb.Grid(*_views(*cells), name=f"{scenario} · {sym}"))
    return rrb.Tabs(*tabs, active_tab=0)


def _montecarlo(runs: Sequence[RunView], metrics: Sequence[tuple[str, str]],
                summary: bool) -> rrb.Container:
    left = []
    if summary:
        left.append(rrb.TextDocumentView(origin="/montecarlo/summary", name="Summary (Table 3)"))
    if metrics:  # rows: metrics, columns: controllers (each binned over its own range)
        columns = len(dict.fromkeys(key.rpartition("/")[2] for key, _ in metrics))
        left.append(rrb.Grid(*[rrb.BarChartView(origin=f"/montecarlo/{key}", name=title,
                                                plot_legend=rrb.PlotLegend(visible=False))
                               for key, title in metrics], grid_columns=columns,
                             name="Distributions over the runs"))
    right = _views(_ts("pitch", runs, "Selected runs: θ and command (deg)"),
                   _ts("error", runs, "Selected runs: e and ±ρ (deg)"),
                   _ts("elevator", runs, "Selected runs: δ_cmd, δ (deg)"))
    plots = rrb.Vertical(*right, row_shares=[3, 2, 2][:len(right)])  # room for the legend
    if not left:
        return plots
    return rrb.Horizontal(rrb.Vertical(*left, row_shares=[2, 3][-len(left):]), plots,
                          column_shares=[2, 3])


def blueprint(kind: str, runs: Sequence[RunView], *,
              metrics: Sequence[tuple[str, str]] = (), summary: bool = False) -> rrb.Blueprint:
    """The layout of a recording of ``kind`` holding ``runs`` (``metrics``: Monte Carlo
    histograms as (entity key, title))."""
    if not runs and not metrics and not summary:
        root = _wildcard(kind == "run")
    elif kind == "comparison" and len(_groups(runs)) > 1:
        root = _comparison(runs)
    elif kind == "validation":
        root = _validation(runs)
    elif kind == "montecarlo":
        root = _montecarlo(runs, metrics, summary)
    else:
        root = _run(runs)
    return rrb.Blueprint(
        root, rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="paused"))
