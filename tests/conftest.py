"""Shared fixtures: a stub vehicle with the paper's §4.2 coefficients and the Case 1 condition.

The stub stands in for :class:`asv_jsbsim.vehicle.Vehicle` (read from the aircraft XML): the
reduced model only reads these attributes. S, L, Jz and mass are the aircraft's values; the
aerodynamic coefficients are the paper's (§4.2), per degree.
"""

from __future__ import annotations

import re
import shutil
import types
from pathlib import Path

import pytest

#: Paper §4.2 coefficients plus the aircraft's geometry and inertia.
STUB_VEHICLE = {
    "name": "stub",
    "S_m2": 0.282743,
    "L_m": 8.0,
    "Jz_kgm2": 13333.33,
    "mass_kg": 2500,
    "m0": 0.0005,
    "m_alpha": -0.018,
    "m_alpha2": -0.003,
    "m_delta": -0.035,
    "cruise_altitude_m": 12000.0,
    "cruise_speed_mps": 1000.0,
}


def make_stub_vehicle(**overrides) -> types.SimpleNamespace:
    """A vehicle-like namespace; keyword arguments override single fields."""
    unknown = set(overrides) - set(STUB_VEHICLE)
    if unknown:
        raise KeyError(f"unknown vehicle fields {sorted(unknown)}")
    return types.SimpleNamespace(**(STUB_VEHICLE | overrides))


@pytest.fixture(scope="session")
def vehicle_factory():
    """:func:`make_stub_vehicle`, for module-scoped fixtures that build several vehicles."""
    return make_stub_vehicle


@pytest.fixture
def stub_vehicle() -> types.SimpleNamespace:
    """The paper's nominal vehicle (§4.2 coefficients)."""
    return make_stub_vehicle()


@pytest.fixture
def double_integrator_vehicle() -> types.SimpleNamespace:
    """m0 = mα = mα² = 0: eq. (4) gives f = 0, so the plant is ẍ1 = b·u exactly."""
    return make_stub_vehicle(m0=0.0, m_alpha=0.0, m_alpha2=0.0)


@pytest.fixture(scope="session")
def case1_condition():
    """The paper's flight condition (§4.2): H = 12 km, V = 1000 m/s."""
    from asv_jsbsim.plants.reduced import FlightCondition

    return FlightCondition(12000.0, 1000.0)


@pytest.fixture
def engine_root(tmp_path) -> Path:
    """A JSBSim root whose ASV takes its (0 W) engine and thruster from the root's engine/
    folder, the usual JSBSim layout, instead of declaring them inline as the shipped one."""
    from asv_jsbsim.resources import default_jsbsim_root

    root = tmp_path / "engine-root"
    xml = root / "aircraft" / "asv" / "asv.xml"
    shutil.copytree(default_jsbsim_root() / "aircraft" / "asv", xml.parent)
    text, k = re.subn(r'<engine name="throttle-holder">\s*(<electric_engine.*?</electric_engine>)'
                      r'\s*<thruster name="direct">\s*<direct name="direct"/>',
                      '<engine file="holder">\n<thruster file="direct">', xml.read_text(),
                      flags=re.S)
    assert k == 1
    xml.write_text(text)
    (root / "engine").mkdir()
    (root / "engine" / "holder.xml").write_text(
        '<electric_engine name="holder"> <power unit="WATTS"> 0 </power> </electric_engine>')
    (root / "engine" / "direct.xml").write_text('<direct name="direct"/>')
    return root
