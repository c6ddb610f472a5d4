"""Golden results of the project: every shipped scenario, every controller, on both plants,
against ``tests/golden/<scenario>.json`` (metrics, status, ϑ/α/u at 0.1, 0.5, 1, 2 s and the
last sample; for Case 3 the Monte Carlo summary of LADRC-PPC's first 20 runs on the reduced
model: its nominal flight is Case 1's).

Any numerical change of the project fails here with the changed fields listed (numbers within
max(1e-9, 1e-6 relative), sample counters exactly). After an intended change, regenerate:

    ./dev test tests/test_golden.py --asv-update-golden
"""

from __future__ import annotations

from pathlib import Path

import pytest

from asv_jsbsim.scenario.load import shipped_scenarios

GOLDEN = Path(__file__).parent / "golden"
SCENARIOS = [p.stem for p in shipped_scenarios()]
#: Case 3's nominal flight is Case 1's: only its Monte Carlo (one batch, ~1-3 s per controller).
RECORD = {"case3_montecarlo": {"plants": (), "monte_carlo_controllers": ("ladrc_ppc",)}}


@pytest.mark.jsbsim
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_golden(asv_golden, scenario):
    asv_golden(scenario, **RECORD.get(scenario, {}))


def test_every_golden_record_belongs_to_a_shipped_scenario():
    assert sorted(p.stem for p in GOLDEN.glob("*.json")) == sorted(SCENARIOS)
