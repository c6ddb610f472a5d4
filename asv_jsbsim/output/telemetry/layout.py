"""What a recording holds: entity paths, names and colours of the series of one run."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...sim.loop import RunResult

__all__ = ["COMMAND_COLOUR", "CONTROLLER_COLOURS", "LAYOUTS", "PALETTE", "PANELS", "RGB",
           "TIMELINE", "Series", "colour_key", "entity_label", "group_of", "series_for", "shade",
           "slug"]

TIMELINE = "sim_time"
#: Kinds of recording, each with its own blueprint (see :mod:`.blueprints`).
LAYOUTS = ("run", "comparison", "validation", "montecarlo")
RGB = tuple[int, int, int]
#: Colours per controller or plant (a label's level); others take :data:`PALETTE` in turn.
CONTROLLER_COLOURS: dict[str, RGB] = {
    "ladrc": (31, 119, 180),  # blue
    "ladrc_ppc": (255, 127, 14),  # orange
    "ladrc_ppc_printed_gain": (44, 160, 44),  # green
    "jsbsim": (31, 119, 180),  # validation: the 6-DOF aircraft in blue
    "reduced": (214, 39, 40),  # and the reduced model in red
}
PALETTE: tuple[RGB, ...] = ((148, 103, 189), (140, 86, 75), (227, 119, 194), (188, 189, 34),
                             (23, 190, 207), (127, 127, 127), (214, 39, 40))
COMMAND_COLOUR: RGB = (40, 40, 40)

#: Panel → entity path prefix (the run label follows); ``extra`` channels go to /extra/NAME.
PANELS = {
    "command": "/pitch/command", "pitch": "/pitch/theta", "error": "/error",
    "elevator": "/elevator", "disturbance": "/leso/f", "leso": "/leso/z", "rate": "/rate/q",
    "alpha": "/alpha", "ppc": "/ppc/lambda", "speed": "/flight/speed",
    "altitude": "/flight/altitude", "gamma": "/flight/gamma", "attitude": "/attitude",
}
#: Channels logged alone: channel → (panel, symbol).
_SINGLE = {"theta": ("pitch", "θ"), "q": ("rate", "q"), "alpha": ("alpha", "α"),
           "lambda": ("ppc", "λ"), "speed_mps": ("speed", "V"), "altitude_m": ("altitude", "h"),
           "gamma_deg": ("gamma", "γ")}
#: Channels not logged: shown elsewhere (ρ in the error panel) or a constant offset of another
#: channel (the elevator and pitch angle with the trim added), or derivable (Mach from V).
_SKIP = {"command", "rho", "elevator_deg", "theta_abs_deg", "mach", "error", "u_cmd",
         "u_applied", "z1", "z2", "z3", "f_true", "phi_deg", "psi_deg"}


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "run"


def entity_label(label: str) -> str:
    """A run label as an entity sub-path: '/' separates levels ('case1/jsbsim/ladrc')."""
    return "/".join(slug(part) for part in label.split("/") if part.strip()) or "run"


def group_of(label: str) -> str:
    """The label without its last level: runs of one group share a command."""
    return entity_label(label).rpartition("/")[0]


def colour_key(label: str, controller: str = "") -> str:
    """The level of a label that picks its colour: the last one naming a known controller or
    plant (``case1/jsbsim/ladrc`` → ladrc, ``ladrc/nominal`` → ladrc), else the last level."""
    parts = entity_label(label).split("/")
    for p in reversed(parts):
        if p in CONTROLLER_COLOURS:
            return p
    return controller if controller in CONTROLLER_COLOURS else parts[-1]


def shade(c: RGB, f: float) -> RGB:
    """Blend towards white (f > 0) or black (f < 0)."""
    if f >= 0:
        return tuple(round(v + (255 - v) * f) for v in c)  # type: ignore[return-value]
    return tuple(round(v * (1 + f)) for v in c)  # type: ignore[return-value]


@dataclass
class Series:
    """One entity: ``values(slice)`` gives shape (n,) or (n, K) for K named sub-series."""

    panel: str
    path: str
    names: list[str]
    colours: list[tuple[int, ...]]
    width: float
    values: Callable[[slice], np.ndarray]
    step_interpolation: bool = False


def _wrapped(arrays: list[np.ndarray], run: int) -> Callable[[slice], np.ndarray]:
    """Angles in (−180, 180] deg: a heading of −1e-13 deg is not drawn as 360."""
    return lambda sl: np.stack([(a[sl, run] + 180.0) % 360.0 - 180.0 for a in arrays], 1)


def series_for(result: RunResult, label: str, colour: RGB, *, display: str, run: int = 0,
               with_command: bool = True, entity: str | None = None) -> list[Series]:
    """Every scalar entity logged for one run (paths in docs/telemetry.md); ``display`` is the
    run's name in legends, ``entity`` the sub-path of its entities (default: the label's)."""
    ch, group = result.channels, group_of(label)
    lab = entity or entity_label(label)

    def col(*names: str, f: Callable[[np.ndarray], np.ndarray] | None = None):
        if len(names) == 1:
            a = ch[names[0]]
            return (lambda sl: a[sl, run]) if f is None else (lambda sl: f(a[sl, run]))
        arrays = [ch[n] for n in names]
        return lambda sl: np.stack([a[sl, run] for a in arrays], axis=1)

    faint = (*shade(colour, 0.45), 255)
    out: list[Series] = []
    if with_command and "command" in ch:
        out.append(Series("command", f"{PANELS['command']}/{group}".rstrip("/"),
                          ["θ_cmd"], [COMMAND_COLOUR], 1.5, col("command"),
                          step_interpolation=True))
    for name, (panel, sym) in _SINGLE.items():
        if name in ch:
            out.append(Series(panel, f"{PANELS[panel]}/{lab}", [f"{sym} {display}"], [colour],
                              2.0, col(name)))
    if "error" in ch:
        if "rho" in ch:
            e, rho = ch["error"], ch["rho"]
            out.append(Series("error", f"{PANELS['error']}/{lab}",
                              [f"e {display}", f"+ρ {display}", f"−ρ {display}"],
                              [colour, faint, faint], 2.0,
                              lambda sl: np.stack([e[sl, run], rho[sl, run], -rho[sl, run]], 1)))
        else:
            out.append(Series("error", f"{PANELS['error']}/{lab}", [f"e {display}"], [colour],
                              2.0, col("error")))
    pairs = (("elevator", ("u_cmd", "u_applied"), ("δ_cmd", "δ"), (shade(colour, 0.5), colour)),
             ("disturbance", ("z3", "f_true"), ("z3", "f true"), (colour, shade(colour, -0.45))),
             ("leso", ("z1", "z2"), ("z1", "z2"), (colour, shade(colour, 0.45))),
             ("attitude", ("phi_deg", "psi_deg"), ("φ", "ψ"), (colour, shade(colour, 0.45))))
    for panel, names, syms, cols in pairs:
        have = [n for n in names if n in ch]
        if not have:
            continue
        idx = [names.index(n) for n in have]
        values = _wrapped([ch[n] for n in have], run) if panel == "attitude" else col(*have)
        out.append(Series(panel, f"{PANELS[panel]}/{lab}",
                          [f"{syms[i]} {display}" for i in idx], [cols[i] for i in idx],
                          2.0 if panel != "elevator" else 1.8, values))
    for name, arr in ch.items():
        if name in _SKIP or name in _SINGLE or not np.issubdtype(np.asarray(arr).dtype,
                                                                   np.number):
            continue
        out.append(Series(f"extra:{slug(name)}", f"/extra/{slug(name)}/{lab}",
                          [f"{name} {display}"], [colour], 1.5, col(name)))
    return out
