"""Tuning study: input delays, the linearised loop, simulated delay margins against it, and
``asv-jsbsim tune`` end to end on a small grid.

Truths: the delay wrappers against whole-sample delays and the closed form of a split sample;
the linearised loop against the separation principle (observer poles ∪ state-feedback poles
for a = 0, b = b0); the simulated margin against the linearisation.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.control.leso import current_observer_gains
from asv_jsbsim.plants.delay import FineInputDelay, FractionalInputDelay, InputDelay
from asv_jsbsim.plants.reduced import ReducedPitchModel
from asv_jsbsim.plants.vehicle import load_vehicle
from asv_jsbsim.scenario.build import PlantOptions, fly
from asv_jsbsim.scenario.load import find_scenario, load_scenario, parse_scenario
from asv_jsbsim.studies.tuning.linear import LoopModel, closed_loop_matrix, linear_delay_margin
from asv_jsbsim.studies.tuning.margin import section_search
from asv_jsbsim.studies.tuning.study import loop_model

H = 1e-3


def plant(**kw):
    return ReducedPitchModel(load_vehicle("asv"), h=kw.pop("h", H), **kw)


def commands(n=60):
    return [0.3 * math.sin(0.2 * k) for k in range(n)]


def fly_open_loop(p, us):
    p.reset()
    return np.array([(s.theta, s.u_applied) for s in (p.step(u) for u in us)])


def test_a_whole_sample_fractional_delay_is_the_sample_delay():
    us = commands()
    frac = fly_open_loop(FractionalInputDelay(plant(), 3 * H), us)
    whole = fly_open_loop(InputDelay(plant(), 3), us)
    # identical inputs; the split sample averages δ·h/h (rounding only)
    np.testing.assert_allclose(frac, whole, rtol=0, atol=1e-13)


def test_a_split_sample_applies_each_command_for_its_share():
    us = commands()
    tau = 2 * H + 0.3 * H
    out = fly_open_loop(FractionalInputDelay(plant(), tau), us)
    expected = [0.3 * (us[k - 3] if k >= 3 else 0.0) + 0.7 * (us[k - 2] if k >= 2 else 0.0)
                for k in range(len(us))]
    np.testing.assert_allclose(out[:, 1], expected, rtol=0, atol=1e-15)
    # the finer-grid wrapper (plant at h/10, delay of 23 steps) flies the same input
    fine = fly_open_loop(FineInputDelay(plant(h=H / 10), 10, 23), us)
    np.testing.assert_allclose(fine[:, 1], expected, atol=1e-12)
    np.testing.assert_allclose(fine[:, 0], out[:, 0], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("order", [3, 4])
def test_linearised_loop_has_observer_and_feedback_poles_without_coupling(order):
    """a = 0, b = b0, no delay: separation holds, eig = (z − β)ⁿ ∪ eig(Φ − Γ·K) ∪ zeros."""
    b0, wo, wc = -53.0, 40.0, 10.0
    m = closed_loop_matrix(LoopModel(a=0.0, b=b0, b0=b0, h=H, omega_o=wo, omega_c=wc,
                                     kp_eff=wc**2, leso_order=order), 0.0)
    phi = np.array([[1.0, H], [0.0, 1.0]])
    gam = np.array([[0.5 * H * H * b0], [H * b0]])
    k = np.array([[wc**2, 2 * wc]]) / b0
    expected = np.r_[np.full(order, math.exp(-wo * H)), np.linalg.eigvals(phi - gam @ k)]
    eig = np.linalg.eigvals(m)
    nonzero = eig[np.abs(eig) > 1e-6]
    assert len(nonzero) == order + 2
    # an n-fold root perturbed by rounding ε moves by ~ε^(1/n): compare with 1e-3
    for z in expected:
        assert np.min(np.abs(nonzero - z)) < 1e-3
    assert current_observer_gains(wo, H)[0] == pytest.approx(1 - math.exp(-3 * wo * H))


def test_linear_margin_of_a_slow_loop_is_a_lower_bound():
    lm = LoopModel(a=0.0, b=-53.0, b0=-53.0, h=H, omega_o=10.0, omega_c=0.5, kp_eff=0.25)
    out = linear_delay_margin(lm, ladder=(1e-3, 2e-3))
    assert out["margin_s"] == 2e-3 and out["bounded"] is False


def short_case1():
    """Case 1 at h = 2 ms over 3 s: the same loop, 2.7× fewer samples (the linearisation is
    exact at any h)."""
    sc = load_scenario(find_scenario("case1_nominal"))
    return parse_scenario({**sc.model_dump(), "sample_period_s": 0.002, "duration_s": 3.0},
                          "short case 1")


@pytest.mark.slow
def test_simulated_delay_margins_agree_with_the_linearisation():
    """Section search in simulation (reduced model) vs the discrete-time linearisation at the
    paper's gains: LADRC and LADRC-PPC (kp = ωc²), both well inside 10 %."""
    sc = short_case1()
    point = {"omega_c": 10.0, "omega_o": 40.0, "rho_inf": 0.05, "kappa": 5.0}
    for name in ("ladrc", "ladrc_ppc"):
        sim = section_search(sc, name, {k: np.array([v]) for k, v in point.items()}, 1)
        lin = linear_delay_margin(loop_model(sc, name, point))["margin_s"]
        lo, hi = float(sim["lo"][0]), float(sim["hi"][0])
        # the margin lies in the simulated bracket, 1/64 of it wide (threshold bias ≤ 1 %)
        assert lo <= lin * 1.01 and hi >= lin * 0.99, (name, lo, hi, lin)
        assert abs(lo / lin - 1) < 0.03


@pytest.mark.slow
def test_tune_cli_writes_the_study(tmp_path: Path, capsys):
    f = tmp_path / "short.toml"
    sc = short_case1()
    f.write_text('name = "short"\nduration_s = 3.0\nsample_period_s = 0.002\n'
                 '[controllers.ladrc_ppc]\nkind = "ladrc_ppc"\n')
    out = tmp_path / "tune"
    rc = main(["tune", str(f), "--controller", "ladrc_ppc", "--omega-c", "10,20",
               "--omega-o", "40,80", "--rho-inf", "0.05,0.1", "--kappa", "5", "--workers", "1",
               "--out", str(out)])
    assert rc == 0
    doc = json.loads((out / "tuning.json").read_text())
    rows = doc["rows"]["reduced"]["ladrc_ppc"]
    assert len(rows) == 4 + 2 and {r["map"] for r in rows} == {"omega", "funnel"}
    paper_row = next(r for r in rows if r["map"] == "omega" and r["omega_c"] == 10.0
                     and r["omega_o"] == 40.0)
    # a grid point flown inside the batch is the scenario's own run, bit for bit
    single = fly(sc, "ladrc_ppc", PlantOptions(kind="reduced")).metrics.to_dict()
    for key in ("ct_s", "settle_1e-4_s", "av_deg", "acc_deg2_s", "max_e_over_rho"):
        assert paper_row[key] == single[key], key
    assert paper_row["delay_margin_s"] == pytest.approx(paper_row["delay_margin_linear_s"],
                                                        rel=0.1)
    assert doc["recommended"]["reduced"]["reason"]
    assert (out / "tuning.md").read_text().count("| omega |") == 4
    assert (out / "tune_reduced_ladrc_ppc_omega.png").stat().st_size > 10_000
    assert "recommended" in capsys.readouterr().out
    assert main(["tune", str(f), "--out", str(out), "--omega-c", "x"]) == 2


def test_summary_of_a_point_that_never_settles_nor_tolerates_zero_delay():
    """No settling time and no delay margin read as such, not as 'not s' and '0 ms'."""
    from types import SimpleNamespace

    from asv_jsbsim.studies.tuning.report import point_text, summary_text

    bad = {"settle_1e-4_s": None, "delay_margin_s": None, "noise_u_std_deg": 0.02}
    text = point_text(bad, 1e-3)
    assert "not settled to 1e-4° within the horizon" in text
    assert "not stable even at zero delay" in text and "0 ms" not in text
    assert "noise gain 20" in text
    good = {"settle_1e-4_s": 0.512, "delay_margin_s": 0.0123, "noise_u_std_deg": 0.002,
            "delay_margin_bracket_s": [0.0123, None]}
    assert point_text(good, 1e-3) == ("settled to 1e-4° at 0.512 s, delay margin ≥ 12.3 ms, "
                                      "noise gain 2")
    result = SimpleNamespace(scenario=load_scenario(find_scenario("case1_nominal")), rows={},
                             settings={"noise_std_deg": 1e-3})
    recs = {"jsbsim": {"reason": "no grid point meets every requirement", "paper_point": {
        "ladrc_ppc": {"point": bad, "fails": ["does not settle to 1e-3°"]}}}}
    line = summary_text(result, recs).splitlines()[1]
    assert "not s," not in line and "within the horizon" in line and "zero delay" in line


def test_a_diverged_grid_point_shows_no_numbers_it_does_not_have(tmp_path):
    """ωc = 9999 leaves the envelope at once: its noise statistics are null (they were 0.0),
    the table shows — (peak |u̇| showed nan) and its status, and it is never recommended."""
    from asv_jsbsim.cli import main

    out = tmp_path / "t"
    assert main(["tune", "case1_nominal", "--controller", "ladrc", "--omega-c", "9999",
                 "--omega-o", "40", "--out", str(out), "--no-figures"]) == 0
    rows = json.loads((out / "tuning.json").read_text())["rows"]["reduced"]["ladrc"]
    bad = [r for r in rows if r["omega_c"] == 9999]
    assert bad and all(r["status"].startswith("diverged") and r["noise_u_std_deg"] is None
                       and r["noise_theta_std_deg"] is None for r in bad)
    line = next(ln for ln in (out / "tuning.md").read_text().splitlines() if "| 9999 |" in ln)
    assert line.rstrip().endswith("| diverged |") and "nan" not in line
