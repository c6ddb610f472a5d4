"""The reproduction report: what defines its numbers is in reproduction.json, its figures
carry human labels and a log-|e1| panel, and on the 6-DOF the tables say what happened
(LADRC-PPC settles, LADRC does not)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from asv_jsbsim.output.figures import _funnels, controller_label
from asv_jsbsim.output.tables import settle_ratio
from asv_jsbsim.scenario.build import PlantOptions, fly, run_scenario
from asv_jsbsim.scenario.load import find_scenario, load_scenario, parse_scenario
from asv_jsbsim.studies.reproduce import reproduce


def short(name: str, duration: float = 0.5):
    sc = load_scenario(find_scenario(name))
    d = sc.model_dump() | {"duration_s": duration, "events": []}
    return parse_scenario(d, f"short {name}")


def test_reproduction_json_records_horizon_command_and_definitions(tmp_path: Path):
    reproduce(["reduced"], tmp_path, figures=False, with_sensitivity=False,
              cases={"case1": short("case1_nominal"), "case2": short("case2_perturbed")})
    doc = json.loads((tmp_path / "reproduction.json").read_text())
    case = doc["cases"]["case1"]
    assert case["horizon_s"] == 0.5 and case["sample_period_s"] == 0.001
    assert case["command"] == {"kind": "step", "amplitude_deg": 1.0, "start_s": 0.0}
    assert doc["definitions"]["settle_tolerances_deg"] == [1e-3, 1e-4, 1e-6]
    assert "1e-6" in doc["definitions"]["ct"] and "10" in doc["definitions"]["ct"]
    m = case["reduced"]["ladrc_ppc"]
    assert {"settle_1e-3_s", "settle_1e-4_s", "settle_1e-6_s", "last_out_1e-4_s"} <= set(m)
    md = (tmp_path / "reproduction.md").read_text()
    assert "settled 1e-4" in md and "first within" not in md


def test_controller_labels_and_one_funnel_band_when_identical():
    assert controller_label({"kind": "ladrc"}) == "LADRC"
    assert controller_label({"kind": "ladrc_ppc", "kp_rule": "wc2"}) == "LADRC-PPC (kp = ωc²)"
    assert controller_label({"kp_rule": "printed", "leso_order": 4}) == (
        "LADRC-PPC (printed kp = ρ∞ωc²) + LESO4")
    res = run_scenario(short("case1_nominal", 0.3), "reduced")
    groups = _funnels(res.results)
    # the two LADRC-PPC variants share ρ0, ρ∞, κ on the reduced model: one band
    assert [sorted(g) for g, _ in groups] == [["ladrc_ppc", "ladrc_ppc_printed_gain"]]
    other = parse_scenario(short("case1_nominal", 0.3).model_dump() | {
        "controllers": {"a": {"kind": "ladrc_ppc"}, "b": {"kind": "ladrc_ppc", "kappa": 2.0}}},
        "two funnels")
    assert len(_funnels(run_scenario(other, "reduced").results)) == 2


@pytest.mark.jsbsim
def test_on_the_6dof_ladrc_ppc_settles_and_ladrc_does_not():
    """Case 1 on JSBSim, 4 s: the table's claims (regression guard on measured values: LADRC
    last outside 1e-3° at the end, PPC settled at 1.276 s; AV 1.56 : 1; ACC 1 : 1.01)."""
    sc = load_scenario(find_scenario("case1_nominal"))
    m = {n: fly(sc, n, PlantOptions(kind="jsbsim"), record=False).metrics.to_dict()
         for n in ("ladrc", "ladrc_ppc")}
    lad, ppc = m["ladrc"], m["ladrc_ppc"]
    assert lad["settle_1e-3_s"] is None and lad["ct_1e-3_s"] < ppc["settle_1e-3_s"]
    assert ppc["settle_1e-3_s"] == pytest.approx(1.276, abs=0.05)
    text = settle_ratio(lad, ppc, "settle_1e-3_s", sc.sample_period_s)
    assert text.startswith("≥ ") and float(text[2:].split(" :")[0]) >= 2.0
    assert lad["av_deg"] / ppc["av_deg"] >= 1.4
    assert 1.0 <= ppc["acc_deg2_s"] / lad["acc_deg2_s"] <= 1.1
    assert np.isfinite(lad["last_out_1e-3_s"]) and lad["last_out_1e-3_s"] > 3.9


@pytest.mark.jsbsim
def test_the_loop_inside_jsbsim_reports_the_settling_it_follows():
    """Its metrics system follows 1e-3° and 1e-6°: those settling times equal the recorded
    trace's; 1e-4° is not followed, so it is unknown (None with no last sample), never 0."""
    from asv_jsbsim.sim.metrics import metrics_from_trace

    sc = short("case1_nominal", 2.0)
    r = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"))
    inside = r.metrics.to_dict()
    trace = metrics_from_trace(r.channel("error"), r.channel("u_cmd"), sc.sample_period_s)
    trace = trace.run(0).to_dict()
    for key in ("settle_1e-3_s", "last_out_1e-3_s", "settle_1e-6_s", "last_out_1e-6_s"):
        assert inside[key] == trace[key], key
    assert inside["settle_1e-4_s"] is None and inside["last_out_1e-4_s"] is None


@pytest.mark.parametrize("plant", ["jsbsim", "both"])
def test_reproduce_and_validate_accept_the_loop_inside_jsbsim(tmp_path, monkeypatch, capsys,
                                                             plant):
    """`reproduce --loop jsbsim` and `validate --loop jsbsim` (documented) were refused: the
    loop was checked against the shipped scenarios' reduced plant, not the plant flown."""
    import asv_jsbsim.cli.reproduce as cli_reproduce
    from asv_jsbsim.cli import main

    seen = {}

    def stop(plants, out, *, cases, **kwargs):
        seen.update(plants=plants, loops={c: sc.plant.loop for c, sc in cases.items()})
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_reproduce, "reproduce", stop)
    assert main(["reproduce", "--plant", plant, "--loop", "jsbsim", "--out",
                 str(tmp_path / "r"), "--rerun", "off"]) == 130  # stopped once the cases were made
    assert set(seen["loops"].values()) == {"jsbsim"}
    assert main(["reproduce", "--plant", "reduced", "--loop", "jsbsim", "--out",
                 str(tmp_path / "r2")]) == 2  # means nothing for the reduced model
    short = tmp_path / "short.toml"
    short.write_text('name = "short"\nduration_s = 0.2\n')
    out = tmp_path / "v"
    assert main(["validate", "--scenario", str(short), "--loop", "jsbsim", "--no-sweep",
                 "--no-numerics", "--out", str(out), "--rerun", "off"]) == 0
    assert '"loop": "jsbsim"' in (out / "validation.json").read_text()
