"""A scenario's command profile and timed events as a JSBSim system (the loop inside JSBSim).

The profile x1c(t) of :mod:`.commands` and the events of :class:`~.loop.Event` become JSBSim
functions of the controller's sample time t = simulation/sim-time-sec − ladrc/t0-sec (0 in the
engage frame), evaluated before the controller in every frame while ``ladrc/engage`` is set:
the same expressions as the profiles' ``sample(t)`` and the loop's event rule
(``t_s ≤ t + 1e-9``). A constant command and no events need no system at all
(:func:`constant_command`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..errors import ConfigurationError
from .commands import Doublet, Piecewise, Ramp, Sine, Step
from .loop import Event

__all__ = ["CMD_SCALE", "command_function", "constant_command", "scenario_system",
           "split_scaled"]

CMD = "ladrc/cmd-deg"
#: Per-run factor on the command (Monte Carlo ``command_scale``), set before engaging.
CMD_SCALE = "ladrc/scenario/cmd-scale"
T_PROP = "ladrc/scenario/t-sec"
#: t of the sample: 0 in the engage frame (the controller's next-frame, set in the previous
#: frame when engaged, is not this one), then sim time − t0.
T_EXPR = ("<ifthen> <eq> <p> ladrc/next-frame </p> <p> simulation/frame </p> </eq> "
          "<difference> <p> simulation/sim-time-sec </p> <p> ladrc/t0-sec </p> </difference> "
          "<v> 0 </v> </ifthen>")


def _v(x: float) -> str:
    return f"<v> {float(x)!r} </v>"


def _plus(t: str, c: float) -> str:
    return f"<sum> {t} {_v(c)} </sum>"


def _nest(cases: Sequence[tuple[str, str]], default: str) -> str:
    """ifthen(c1, v1, ifthen(c2, v2, ... default))."""
    out = default
    for cond, value in reversed(cases):
        out = f"<ifthen> {cond} {value} {out} </ifthen>"
    return out


def command_function(profile: Any, t: str) -> str:
    """The JSBSim expression of ``profile.sample(t)`` for the time expression ``t``."""
    if isinstance(profile, Step):
        return (f"<ifthen> <ge> {t} {_v(profile.start_s - 1e-12)} </ge> "
                f"{_v(profile.amplitude_deg)} {_v(0.0)} </ifthen>")
    if isinstance(profile, Doublet):
        a, t0, w = profile.amplitude_deg, profile.start_s, profile.width_s
        tt = _plus(t, 1e-12)
        return _nest([(f"<lt> {tt} {_v(t0)} </lt>", _v(0.0)),
                      (f"<lt> {tt} {_v(t0 + w)} </lt>", _v(a)),
                      (f"<lt> {tt} {_v(t0 + 2 * w)} </lt>", _v(-a))], _v(0.0))
    if isinstance(profile, Ramp):
        clipped = f"<min> <max> {t} {_v(profile.start_s)} </max> {_v(profile.end_s)} </min>"
        return (f"<product> {_v(profile.rate_deg_s)} <difference> {clipped} "
                f"{_v(profile.start_s)} </difference> </product>")
    if isinstance(profile, Sine):
        import numpy as np

        c = 2 * np.pi * profile.frequency_hz
        s = (f"<sum> {_v(profile.offset_deg)} <product> {_v(profile.amplitude_deg)} <sin> "
             f"<product> {_v(c)} <difference> {t} {_v(profile.start_s)} </difference> "
             f"</product> </sin> </product> </sum>")
        return f"<ifthen> <ge> {t} {_v(profile.start_s)} </ge> {s} {_v(0.0)} </ifthen>"
    if isinstance(profile, Piecewise):
        tt, vv = profile.times_s, profile.values_deg
        if profile.interpolation == "hold":  # the last breakpoint with t_i <= t + 1e-12
            tp = _plus(t, 1e-12)
            return _nest([(f"<ge> {tp} {_v(ti)} </ge>", _v(vi))
                          for ti, vi in reversed(list(zip(tt, vv, strict=True)))], _v(0.0))
        left = 0.0 if tt[0] > 0 else vv[0]  # np.interp(t, tt, vv, left=...) as sample() does
        cases = [(f"<lt> {t} {_v(tt[0])} </lt>", _v(left))]
        for j in range(len(tt) - 1):
            slope = (vv[j + 1] - vv[j]) / (tt[j + 1] - tt[j])
            seg = (f"<sum> <product> {_v(slope)} <difference> {t} {_v(tt[j])} </difference> "
                   f"</product> {_v(vv[j])} </sum>")
            cases.append((f"<lt> {t} {_v(tt[j + 1])} </lt>", seg))
        return _nest(cases, _v(vv[-1]))
    raise ConfigurationError(
        f"the loop inside JSBSim flies the command profiles of asv_jsbsim.sim.commands, not "
        f"{type(profile).__name__}")


def split_scaled(command: Any) -> tuple[Any, float]:
    """(profile, scale): a profile times a per-run factor (``.profile``, ``.scale`` with one
    value, as a Monte Carlo run's scaled command) or a plain profile (scale 1)."""
    if hasattr(command, "profile") and hasattr(command, "scale"):
        import numpy as np

        scale = np.asarray(command.scale, float).reshape(-1)
        if scale.size != 1:
            raise ConfigurationError("the loop inside JSBSim flies one run at a time")
        return command.profile, float(scale[0])
    if not hasattr(command, "sample"):
        raise ConfigurationError("the loop inside JSBSim needs a command profile (sim.commands), "
                                 "not an array of samples")
    return command, 1.0


def constant_command(profile: Any) -> float | None:
    """The value of a profile that is constant from t = 0 (a step at t ≤ 0), else None."""
    if isinstance(profile, Step) and profile.start_s - 1e-12 <= 0.0:
        return profile.amplitude_deg
    return None


def scenario_system(profile: Any, scaled: bool, events: Sequence[Event],
                    property_of: Mapping[str, tuple[str, float]],
                    check: Callable[[str], None]) -> str | None:
    """The system XML computing ``ladrc/cmd-deg`` (unless the command is constant) and the
    events' perturbation properties; None when neither is needed.

    ``property_of[name] = (property, factor)`` maps a perturbation to its JSBSim property
    (property value = factor · value); ``check(name)`` rejects unknown perturbations.
    """
    comps = []
    by_prop: dict[str, list[tuple[float, float]]] = {}
    for ev in sorted(events, key=lambda e: e.t_s):
        check(ev.name)
        prop, factor = property_of[ev.name]
        by_prop.setdefault(prop, []).append((ev.t_s, factor * float(ev.value)))
    needs_cmd = constant_command(profile) is None
    if not needs_cmd and not by_prop:
        return None
    t = f"<p> {T_PROP} </p>" if by_prop and needs_cmd else T_EXPR
    if t != T_EXPR:
        comps.append(f'<fcs_function name="{T_PROP}"> <function> {T_EXPR} </function> '
                     "</fcs_function>")
    if needs_cmd:
        f = command_function(profile, t)
        if scaled:
            f = f"<product> {f} <p> {CMD_SCALE} </p> </product>"
        comps.append(f'<fcs_function name="ladrc/scenario/cmd"> <function> {f} </function> '
                     f"<output> {CMD} </output> </fcs_function>")
    for i, (prop, changes) in enumerate(by_prop.items()):
        tt = _plus(t, 1e-9)  # the loop applies an event when t_s <= t_k + 1e-9
        f = _nest([(f"<ge> {tt} {_v(ts)} </ge>", _v(v)) for ts, v in reversed(changes)],
                  f"<p> {prop} </p>")
        comps.append(f'<fcs_function name="ladrc/scenario/event-{i}"> <function> {f} '
                     f"</function> <output> {prop} </output> </fcs_function>")
    body = "\n    ".join(comps)
    return ('<?xml version="1.0"?>\n<!-- generated by asv_jsbsim.sim.scenario_xml: a scenario\'s '
            'command and timed events -->\n<system name="ladrc-scenario">\n'
            f'  <property value="1"> {CMD_SCALE} </property>\n'
            "  <property> ladrc/engage </property>\n"
            '  <channel name="ladrc-scenario" execute="ladrc/engage">\n'
            f"    {body}\n  </channel>\n</system>\n")
