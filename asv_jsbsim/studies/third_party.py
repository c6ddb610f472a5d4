"""A scenario on an aircraft nobody here wrote: the ladrc-ppc system installed into a copy of a
stock JSBSim aircraft (:class:`~asv_jsbsim.plants.jsbsim.stock.StockAircraftPlant`), b0
identified by a command step, flown by the scenario's controllers (loop inside JSBSim by
default). Figures and results: docs/third_party_aircraft.md."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from ..errors import ConfigurationError
from ..plants.jsbsim.stock import HostAircraft, StockAircraftPlant, jsbsim_failures
from ..scenario.build import (
    PlantOptions,
    ScenarioResult,
    build_flight,
    controller_names,
    scenario_envelope,
)
from ..scenario.schema import Scenario
from ..sim.loop import Observer

__all__ = ["STOCK_CASES", "STOCK_MACH_FACTORS", "fly_stock", "stock_envelope"]

#: The stock aircraft and flight conditions of the docs and tests (JSBSim's trim works there).
STOCK_CASES = {"Concorde": {"mach": 2.0, "altitude_ft": 55_000.0},
               "f16": {"mach": 0.9, "altitude_ft": 30_000.0},
               "737": {"mach": 0.78, "altitude_ft": 35_000.0},
               "787-8": {"mach": 0.85, "altitude_ft": 35_000.0}}


#: A stock aircraft's Mach range, as factors of its trim Mach, where the scenario leaves
#: ``[envelope] mach_range`` at its default (the ASV's (0.5, 10) around Mach 3.4).
STOCK_MACH_FACTORS = (0.15, 3.0)


def stock_envelope(sc: Scenario, mach: float) -> Scenario:
    """``sc`` with its Mach range around ``mach`` (:data:`STOCK_MACH_FACTORS`) unless the
    scenario sets ``mach_range`` itself: the default is the ASV's."""
    if "mach_range" in sc.envelope.model_fields_set:
        return sc
    lo, hi = STOCK_MACH_FACTORS
    env = sc.envelope.model_copy(update={"mach_range": (lo * mach, hi * mach)})
    return sc.model_copy(update={"envelope": env})


def fly_stock(sc: Scenario, aircraft: str, root: Path, *, mach: float, altitude_ft: float,
              controllers: Sequence[str] | None = None, jsbsim_dt_s: float | None = None,
              loop: str = "jsbsim", host: HostAircraft | None = None, record: bool = True,
              observers: Callable[[str], Sequence[Observer]] | None = None,
              source: Path | None = None) -> ScenarioResult:
    """Install the system into a copy of ``aircraft`` under ``root`` (a JSBSim root of its
    own) and fly ``sc``'s controllers on it. The scenario's plant section (the ASV's flight
    condition, perturbations, events) does not apply to another aircraft: perturbations and
    events are refused; the flight condition is ``mach`` / ``altitude_ft``, and the envelope's
    Mach range is taken around it (:func:`stock_envelope`). If a flight fails, the installed
    copy is removed again."""
    sc = stock_envelope(sc, mach)
    if sc.perturbations or sc.events:
        raise ConfigurationError(f"scenario {sc.name!r}: perturbations and events act on the "
                                 "ASV's hooks; a stock aircraft has none")
    with jsbsim_failures(aircraft):  # its files may fail while b0 is identified
        plant = StockAircraftPlant(aircraft, root, mach=mach, altitude_ft=altitude_ft,
                                   h=sc.sample_period_s, dt=jsbsim_dt_s, host=host,
                                   source=source)
    options = PlantOptions(kind="jsbsim", loop=loop, plant=plant)
    out = {}
    try:
        why = scenario_envelope(sc).violation(plant.reset())
        if why is not None:  # every run would stop at its first sample
            raise ConfigurationError(
                f"{aircraft} trimmed at Mach {mach:g}, {altitude_ft:g} ft starts outside the "
                f"flight envelope ({why}); choose another condition or widen [envelope] in "
                "the scenario (--scenario FILE)")
        with jsbsim_failures(aircraft):  # or in flight
            for name in controller_names(sc, controllers):
                obs = observers(name) if observers else ()
                out[name] = build_flight(sc, name, options).run(record=record, observers=obs)
    except BaseException:
        plant.discard()
        raise
    return ScenarioResult(sc, f"{aircraft} (JSBSim)", out, u_unit=plant.host.interface.command)
