"""A scenario for the stock JSBSim command line: ``jsbsim --root DIR --script FILE`` flies it
with no Python (the loop inside JSBSim, :mod:`asv_jsbsim.sim.inside`), and its CSV is scored
with the project's metrics (:func:`score_csv`).

The export folder is a JSBSim root: ``aircraft/asv/`` (a copy of the aircraft, with the
scenario's command/events system and a reset file at its flight condition), the source root's
``engine/`` and ``systems/`` if any, ``scripts/`` (the run script and its output definition).
The CLI writes the CSV in the folder it runs in (``cd DIR && jsbsim --root . --script
scripts/<scenario>.xml``). The rate: the C++ CLI uses the script's ``<run dt>``; the wheel's
``jsbsim`` its default, 120 Hz, unless given ``--simulation-rate`` (:meth:`Export.command`
passes it; the script stops in its first frame at any other rate). The script declares the
fin's limits and the rotational integrators (set before the trim, as in the tool's plant),
trims longitudinally, then in its first frame engages the speed hold, sets the perturbations
and the controller's and metrics' parameters, and engages.
"""

from __future__ import annotations

import csv
import dataclasses
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from ..errors import ConfigurationError, JSBSimError, OutputExistsError, UsageError
from ..files import (
    replace_folder,
    write_json,
    write_text,
)
from ..plants.jsbsim.fdm import SHARED_FOLDERS, flat_planet_xml
from ..plants.jsbsim.plant import PROPERTY_OF, ROTATIONAL_INTEGRATORS
from ..plants.jsbsim.system import CONTROLLER_SYSTEM, SCENARIO_SYSTEM, P, include_systems
from ..plants.vehicle import aircraft_dir
from ..resources import jsbsim_root
from ..scenario.build import (
    PlantOptions,
    build_flight,
    controller_names,
    flight_condition,
    scenario_events,
)
from ..scenario.schema import Scenario
from ..sim.inside import controller_properties, metrics_properties
from ..sim.metrics import Metrics, metrics_from_trace
from ..sim.scenario_xml import CMD_SCALE, constant_command, scenario_system
from .stock_cli import find_stock_cli, run_stock_cli

__all__ = ["CSV_COLUMNS", "Export", "export_scenario", "find_stock_cli", "run_stock_cli",
           "score_csv", "write_score"]

#: CSV caption → property, one row per frame (the output rate is the frame rate).
CSV_COLUMNS = {
    "sample": "ladrc/sample", "engaged": P.engage, "cmd_deg": P.cmd,
    "theta_deg": "attitude/theta-deg", "theta_op_deg": P.theta_op, "u_deg": P.u,
    "rho_deg": P.rho, "alpha_deg": "aero/alpha-deg", "q_rad_s": "velocities/q-rad_sec",
    "elevator_deg": "fcs/elevator-pos-deg", "sum_abs_e": P.m_sum_abs, "sum_sq_e": P.m_sum_sq,
    "sum_u2": P.m_sum_u2, "u_op_deg": P.u_op, "clamps": P.clamps, "yields": P.yields,
}


@dataclass(frozen=True)
class Export:
    """What :func:`export_scenario` wrote, and how to fly and score it."""

    folder: Path
    script: Path
    csv_name: str
    controller: str
    h: float
    samples: int
    has_funnel: bool
    dt: float = 1e-3

    def command(self, jsbsim: str = "jsbsim") -> list[str]:
        """The stock CLI command line, to run in :attr:`folder`."""
        return [jsbsim, "--root", ".", "--script", str(self.script.relative_to(self.folder)),
                "--simulation-rate", f"{1.0 / self.dt:.12g}"]


def _check(sc: Scenario) -> None:
    s = sc.sensor
    if s.noise_std_deg or s.bias_deg or s.quantum_deg or s.delay_samples:
        raise ConfigurationError("sensor effects are not modelled inside JSBSim: the stock CLI "
                                 "cannot fly this scenario")


def _reset_file(name: str, altitude_m: float, speed_mps: float, template: Path) -> str:
    """The aircraft's reset file at the scenario's altitude and speed (longitudinal trim)."""
    text = template.read_text(encoding="utf-8")
    text = _replace(text, "altitudeMSL", f'<altitudeMSL unit="M"> {altitude_m!r} </altitudeMSL>')
    text = _replace(text, "vt", f'<vt unit="M/S"> {speed_mps!r} </vt>')
    return re.sub(r'<initialize name="[^"]*"', f'<initialize name="{name}"', text, count=1)


def _replace(text: str, tag: str, new: str) -> str:
    out, n = re.subn(rf"<{tag}\b[^>]*>.*?</{tag}>", new, text, count=1, flags=re.S)
    if n != 1:
        raise JSBSimError(f"the reset file has no <{tag}> element")
    return out


#: Characters XML 1.0 does not allow (a TOML string may hold them as escapes).
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def _xml_text(text: str) -> str:
    """``text`` as XML character data: escaped, characters XML cannot hold replaced."""
    return escape(_NOT_XML.sub(" ", text))


def _outputs(sc: Scenario) -> dict[str, bool]:
    """What an export of ``sc`` (and its stock-CLI run) writes in its folder → is a folder."""
    return {"aircraft": True, f"aircraft/{sc.plant.aircraft}": True, "scripts": True,
            **dict.fromkeys(SHARED_FOLDERS, True),
            "export.json": False, "score.json": False, f"{sc.name}.csv": False,
            f"scripts/{sc.name}.xml": False, f"scripts/{sc.name}_output.xml": False}


def _earlier_export(sc: Scenario, out: Path) -> list[str]:
    """What in ``out`` an export of ``sc`` (or its stock-CLI run) would replace: an earlier
    one's files, and engine/ or systems/ if the source root has them (copied whole)."""
    shared = [n for n in SHARED_FOLDERS if (jsbsim_root() / n).is_dir()]
    return [n for n, d in _outputs(sc).items()
            if (not d or "/" in n or n in shared) and (out / n).exists()]


def _copy_aircraft(src: Path, dest: Path, edit) -> None:
    """Copy the aircraft folder ``src`` to ``dest``, replacing it, after ``edit(copy)``
    (``dest`` appears only complete), and its root's engines and systems, which it may name."""
    real, source = dest.resolve(), src.resolve()
    if real == source or real.is_relative_to(source) or source.is_relative_to(real):
        raise UsageError(f"the export's copy {dest} would overwrite its source aircraft {src}; "
                         "choose another --out")
    replace_folder(src, dest, edit)
    for shared in (n for n in SHARED_FOLDERS if (src.parent.parent / n).is_dir()):
        replace_folder(src.parent.parent / shared, dest.parent.parent / shared, lambda _: None)


def export_scenario(sc: Scenario, controller: str | None, out: Path, *,
                    overwrite: bool = False) -> Export:
    """Write the stock-CLI version of ``sc`` flown by ``controller`` into ``out`` (a JSBSim
    root, see the module doc). The plant is built and trimmed once here for b0 and the fin's
    limits; the CLI trims again from the same reset file. An earlier export in ``out`` is
    refused unless ``overwrite`` (then its aircraft copy, scripts, CSV and score are replaced).
    A failed export removes what it created.
    """
    _check(sc)
    if controller == "all":
        raise UsageError("export flies one controller, not all: give one of "
                         f"{', '.join(sc.controllers)}")
    found = _earlier_export(sc, out)
    if found and not overwrite:
        raise OutputExistsError(f"output folder {out} already holds results ({', '.join(found)})"
                                "; pass --overwrite to replace them or choose another --out")
    default = "ladrc_ppc" if "ladrc_ppc" in sc.controllers else next(iter(sc.controllers))
    name = controller_names(sc, [controller or default])[0]
    flight = build_flight(sc, name, PlantOptions(kind="jsbsim", loop="jsbsim"))
    for rel, folder in _outputs(sc).items():  # what blocks it, before anything is written
        if ((p := out / rel).exists() or p.is_symlink()) and p.is_dir() != folder:
            raise UsageError(f"cannot export into {out}: {p} is a {'file' if folder else 'folder'}"
                             "; remove it or choose another --out")
    new = [out / p for p in _outputs(sc) if not (out / p).exists()]
    try:
        return _write(sc, name, flight, out, f"{sc.name}.csv")
    except BaseException as err:
        for p in reversed(new):  # what this export created, files first
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p, ignore_errors=True)
            else:
                p.unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise UsageError(f"cannot write the export into {out}: {err.strerror or err} "
                             f"({err.filename or '?'})") from None
        raise


def _write(sc: Scenario, name: str, flight, out: Path, csv_name: str) -> Export:
    """The files of :func:`export_scenario`."""
    plant, ctrl, profile = flight.plant, flight.controller, sc.command
    r0 = float(profile.sample(np.zeros(1))[0])
    ctrl.reset(0.0, r0, 0.0)  # the funnel's own check at t = 0
    settings = controller_properties(ctrl, plant.fin_limits(), plant.frames)
    settings |= metrics_properties(flight.envelope)
    settings[P.cmd] = r0 if constant_command(profile) is not None else 0.0
    system = scenario_system(profile, False, flight.events, PROPERTY_OF, lambda n: None)
    if system is not None:
        settings[CMD_SCALE] = 1.0

    src = aircraft_dir(sc.plant.aircraft, jsbsim_root())
    cond = flight_condition(sc)
    ic = f"ic_{sc.name}"  # referenced as ic_<name>.xml: JSBSim takes a '.' as an extension

    def edit(ac: Path) -> None:
        if system is not None:
            write_text(ac / "Systems" / f"{SCENARIO_SYSTEM}.xml", system)
            include_systems(ac / f"{sc.plant.aircraft}.xml", [SCENARIO_SYSTEM],
                            before=rf'<system file="{CONTROLLER_SYSTEM}"\s*/>')
        if sc.plant.flat_earth:
            main = ac / f"{sc.plant.aircraft}.xml"
            text = main.read_text(encoding="utf-8")
            i = text.index(">", text.index("<fdm_config")) + 1
            write_text(main, text[:i] + flat_planet_xml() + text[i:])
        write_text(ac / f"{ic}.xml", _reset_file(ic, cond.altitude_m, cond.speed_mps,
                                                 src / "cruise_12km.xml"))

    for stale in ("score.json", csv_name):  # results of the export replaced here
        (out / stale).unlink(missing_ok=True)
    _copy_aircraft(src, out / "aircraft" / sc.plant.aircraft, edit)

    # set before the trim, as the tool's plant does (JSBSim sets a script's declarations then)
    before = [("fcs/elevator-limit-deg", sc.plant.elevator_limit_deg),
              ("fcs/elevator-rate-limit-deg_sec", sc.plant.elevator_rate_limit_deg_s),
              *zip(ROTATIONAL_INTEGRATORS, sc.plant.rotational_integrators or (None, None),
                   strict=True)]
    sets = [("asv/speed-hold/engage", 1.0)] if sc.plant.speed_hold else []
    sets += [(PROPERTY_OF[k][0], PROPERTY_OF[k][1] * float(v)) for k, v in sc.perturbations.items()]
    sets += [*((k, float(v)) for k, v in settings.items()), (P.engage, 1.0)]
    h, dt = sc.sample_period_s, plant.dt
    n = round(sc.duration_s / h)
    end = (1 + (n - 1) * plant.frames) * dt
    scripts = out / "scripts"
    scripts.mkdir(parents=True, exist_ok=True)
    props = "\n".join(f'    <property caption="{c}"> {p} </property>'
                      for c, p in CSV_COLUMNS.items())
    write_text(scripts / f"{sc.name}_output.xml",
               '<?xml version="1.0"?>\n<!-- every frame: the samples, the command, the state '
               'and the metric sums -->\n'
               f'<output name={quoteattr(csv_name)} type="CSV" rate="{1.0 / dt!r}">\n{props}\n'
               '</output>\n')
    declared = "".join(f'    <property value="{float(v)!r}"> {k} </property>\n'
                       for k, v in before if v is not None)
    lines = "\n".join(f'      <set name="{k}" value="{v!r}"/>' for k, v in sets)
    rate_msg = f"needs dt = {dt!r} s: run the CLI with simulation-rate {1.0 / dt:.12g}"
    script = scripts / f"{sc.name}.xml"
    write_text(script, f'''<?xml version="1.0"?>
<!-- Generated by asv-jsbsim export: the scenario of the runscript name below, controller
     {name}, loop inside JSBSim (Systems/ladrc_ppc.xml). Run the stock jsbsim CLI in the folder
     above this one as export.json's command says (its rate: the CLI's default is 120 Hz); it
     writes the CSV named in the output file. -->
<runscript name={quoteattr(f"{sc.name} {name}")}>
  <description>{_xml_text(sc.description or sc.name)}</description>
  <use aircraft={quoteattr(sc.plant.aircraft)} initialize={quoteattr(f"{ic}.xml")}/>
  <output file={quoteattr(f"{sc.name}_output.xml")}/>
  <run start="0.0" end="{end!r}" dt="{dt!r}">
{declared}    <event name="wrong rate">
      <description>not the scenario's rate (the CLI's default is 120 Hz): stop</description>
      <condition logic="OR">
        simulation/dt lt {dt * (1 - 1e-9)!r}
        simulation/dt gt {dt * (1 + 1e-9)!r}
      </condition>
      <set name="simulation/terminate" value="1"/>
      <notify> <description>{rate_msg}</description> </notify>
    </event>
    <event name="engage">
      <description>first frame after the trim: speed hold, perturbations, parameters, engage
      </description>
      <condition logic="AND">
        simulation/sim-time-sec ge 0.0
        simulation/dt ge {dt * (1 - 1e-9)!r}
        simulation/dt le {dt * (1 + 1e-9)!r}
      </condition>
{lines}
    </event>
  </run>
</runscript>
''')
    info = Export(out, script, csv_name, name, h, n, ctrl.has_funnel, dt)
    write_json(out / "export.json", {
        "scenario": sc.name, "controller": name, "script": str(script.relative_to(out)),
        "csv": csv_name, "h_s": h, "jsbsim_dt_s": dt, "samples": n, "b0": ctrl.b0,
        "command": " ".join(info.command()), "trim_elevator_deg": plant.trim_point.elevator_deg,
        "altitude_m": cond.altitude_m, "speed_mps": cond.speed_mps,
        "events": [e.__dict__ for e in scenario_events(sc)]})
    return info


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    """The columns of a CSV the stock CLI wrote; a malformed one is a :class:`JSBSimError`
    naming the file, the line and the problem."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = [(n, r) for n, r in enumerate(csv.reader(f), 1) if r]
    except (UnicodeDecodeError, csv.Error) as err:
        raise JSBSimError(f"{path}: not a readable CSV ({err})") from None
    if not rows:
        raise JSBSimError(f"{path}: empty (no header line); did the stock CLI fail?")
    if len(rows) < 2:
        raise JSBSimError(f"{path}: no samples (did the CLI run at the scenario's rate?)")
    head = [c.strip() for c in rows[0][1]]
    missing = [c for c in CSV_COLUMNS if c not in head]
    if missing:
        raise JSBSimError(f"{path}: no column {', '.join(missing)} (not the CSV of this "
                          "export's output file)")
    data = np.empty((len(rows) - 1, len(head)))
    for i, (n, r) in enumerate(rows[1:]):
        if len(r) != len(head):
            raise JSBSimError(f"{path}, line {n}: {len(r)} values, the header names {len(head)}")
        try:
            data[i] = [float(x) for x in r]
        except ValueError as err:
            raise JSBSimError(f"{path}, line {n}: a value is not a number ({err})") from None
    return {c: data[:, head.index(c)] for c in CSV_COLUMNS}


def score_csv(path: Path, exp: Export) -> tuple[Metrics, dict]:
    """The metrics (eqs. 52–54) of the samples in the stock CLI's CSV, by the project's own
    accumulator (:func:`~asv_jsbsim.sim.metrics.metrics_from_trace`) and the funnel's counters
    logged there, and the trim elevator and sums found inside JSBSim (for a cross-check)."""
    col = _read_csv(path)
    mask = (col["sample"] > 0.5) & (col["engaged"] > 0.5)
    k = np.flatnonzero(mask)[: exp.samples]
    if len(k) < exp.samples:
        raise JSBSimError(f"{path}: {len(k)} samples, expected {exp.samples}")
    e = col["cmd_deg"][k] - (col["theta_deg"][k] - col["theta_op_deg"][k])
    m = metrics_from_trace(e, col["u_deg"][k], exp.h,
                           rho=col["rho_deg"][k] if exp.has_funnel else None)
    last = k[-1]
    if exp.has_funnel:
        m = dataclasses.replace(m, clamp_samples=round(col["clamps"][last]),
                                yield_samples=round(col["yields"][last]))
    inside = {"av_deg": col["sum_abs_e"][last] / exp.samples,
              "acc_deg2_s": col["sum_u2"][last] * exp.h,
              "trim_elevator_deg": col["u_op_deg"][k[0]]}
    return m, inside


def write_score(path: Path, exp: Export, metrics: Metrics, inside: dict) -> None:
    """``score.json``: the CSV's metrics, and the trim elevator and sums found inside JSBSim."""
    write_json(path, {"csv": exp.csv_name, "metrics": metrics.to_dict(), "inside_jsbsim": inside})
