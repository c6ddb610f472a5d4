"""Example: your own pytest suite checks a modified ASV (or controller) against the reduced model.

asv-jsbsim's pytest plugin comes with the package (fixtures ``asv_agreement``, ``asv_aircraft``,
``asv_golden``; options ``--asv-tolerances FILE``, ``--asv-update-golden``). Run it with
``pytest docs/examples``; the project's CI does (tests/test_gate.py).
"""

from asv_jsbsim.testing import assert_agreement, check_agreement


def test_the_reduced_model_still_predicts_the_6dof():
    assert_agreement("case1_nominal", ["paper_assumptions", "full"])  # the shipped tolerances


def test_my_own_bound(asv_agreement):
    asv_agreement("case1_nominal", "full", {"max_dtheta_deg": 0.03}, linearisation=False)


def test_twice_the_pitch_damping_is_caught(asv_aircraft):
    cmq = asv_aircraft.get("asv/aero/cmq-per-rad")
    asv_aircraft.set("asv/aero/cmq-per-rad", 2 * cmq)  # this test flies the modified copy
    result = check_agreement("case1_nominal", ["paper_assumptions", "full"])
    failed = {(c.configuration, c.quantity) for c in result.failures}
    assert ("full", "max_dtheta_deg") in failed
    assert not any(conf == "paper_assumptions" for conf, _ in failed)
