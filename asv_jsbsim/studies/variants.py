"""Scenario variants the studies fly: another LESO for every controller, a noisy sensor."""

from __future__ import annotations

from ..scenario.load import parse_scenario
from ..scenario.schema import Scenario

__all__ = ["with_leso_order", "with_sensor_noise"]


def with_leso_order(sc: Scenario, order: int) -> Scenario:
    """``sc`` with every controller's LESO of ``order`` (3: eq. 10; 4: with z4 ≈ ḟ)."""
    d = sc.model_dump()
    for c in d["controllers"].values():
        c["leso_order"] = order
    return parse_scenario(d, f"{sc.name} (LESO order {order})")


def with_sensor_noise(sc: Scenario, sigma_deg: float, seed: int) -> Scenario:
    """``sc`` measured through white noise of σ = ``sigma_deg`` (its other sensor effects kept)."""
    d = sc.model_dump()
    d["sensor"] = d["sensor"] | {"noise_std_deg": sigma_deg, "seed": seed}
    return parse_scenario(d, f"{sc.name} (sensor noise {sigma_deg:g} deg)")
