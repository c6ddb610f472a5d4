"""A commented scenario file from a scenario (``asv-jsbsim init``): every field with its value,
meaning and unit from the schema, optional fields left as comments; loading the text back
gives the same scenario (tested)."""

from __future__ import annotations

import json
import math
from typing import Any

from pydantic import BaseModel

from .checks import restarts_on_step
from .schema import Scenario

__all__ = ["scenario_template"]


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isfinite(v) and v == int(v) and abs(v) < 1e15:
            return f"{v:.1f}"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


def _fields(model: BaseModel, *, skip: tuple[str, ...] = ()) -> list[str]:
    """``key = value  # description`` for every scalar field; None fields commented out."""
    out = []
    for name, info in type(model).model_fields.items():
        if name in skip:
            continue
        v = getattr(model, name)
        if isinstance(v, BaseModel | dict) and not isinstance(v, tuple):
            continue
        if isinstance(v, list) and v and isinstance(v[0], BaseModel):
            continue
        doc = f"  # {info.description}" if info.description else ""
        if v is None:
            out.append(f"# {name} = ...{doc}")
        else:
            out.append(f"{name} = {_value(list(v) if isinstance(v, tuple) else v)}{doc}")
    return out


def scenario_template(sc: Scenario, *, schema_path: str | None = None) -> str:
    """The scenario as a commented TOML file (with a ``#:schema`` directive for editors)."""
    lines = []
    if schema_path:
        lines.append(f"#:schema {schema_path}")
    lines += [f"# {sc.description or sc.name}",
              "# Scenario file of asv-jsbsim: `asv-jsbsim check FILE` validates it, "
              "`asv-jsbsim run FILE` flies it.", ""]
    lines += _fields(sc)
    for section in ("plant", "command", "sensor", "envelope"):
        lines += ["", f"[{section}]  # {Scenario.model_fields[section].description}",
                  *_fields(getattr(sc, section))]
    if sc.perturbations:
        lines += ["", f"[perturbations]  # {Scenario.model_fields['perturbations'].description}",
                  *(f"{k} = {_value(v)}" for k, v in sc.perturbations.items())]
    for ev in sc.events:
        lines += ["", "[[events]]  # at t_s, set one perturbation to value", *_fields(ev)]
    for name, c in sc.controllers.items():
        # every field is written, so "as set" becomes "set": the default of restart_on_step,
        # which depends on the command, is written as it acts
        c = c.model_copy(update={"restart_on_step": restarts_on_step(sc, c)})
        lines += ["", f"[controllers.{name}]", *_fields(c)]
    mc = sc.monte_carlo
    lines += ["", f"[monte_carlo]  # {Scenario.model_fields['monte_carlo'].description}",
              *_fields(mc)]
    if mc.dispersions:
        lines += ["", "[monte_carlo.dispersions]  # per-run random factors (docs/montecarlo.md)"]
        lines += [f"{k} = {_value(d.model_dump(exclude_none=True))}"
                  for k, d in mc.dispersions.items()]
    lines += ["", f"[outputs]  # {Scenario.model_fields['outputs'].description}",
              *_fields(sc.outputs)]
    return "\n".join(lines) + "\n"
