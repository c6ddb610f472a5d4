"""``asv-jsbsim export``: the stock JSBSim CLI flies an exported scenario with no asv_jsbsim
(the loop inside JSBSim), and its CSV, scored by the project's metrics, reproduces the
project's own JSBSim flights."""

from __future__ import annotations

import subprocess

import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.errors import JSBSimError
from asv_jsbsim.scenario.build import PlantOptions, fly
from asv_jsbsim.scenario.load import find_scenario, load_scenario
from asv_jsbsim.studies.export import export_scenario, run_stock_cli, score_csv

pytestmark = pytest.mark.jsbsim


def _scenario(name: str):
    return load_scenario(find_scenario(name))


@pytest.fixture(scope="module")
def case1_export(tmp_path_factory):
    sc = _scenario("case1_nominal")
    exp = export_scenario(sc, "ladrc_ppc", tmp_path_factory.mktemp("export") / "case1")
    return sc, exp, score_csv(run_stock_cli(exp), exp)


def test_stock_cli_reproduces_the_projects_case1_metrics(case1_export):
    sc, _, (metrics, inside) = case1_export
    stock = metrics.to_dict()
    for loop in ("jsbsim", "python"):
        own = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop=loop), record=False)
        ref = own.metrics.to_dict()
        for k in ("av_deg", "sd_deg", "acc_deg2_s"):
            assert stock[k] == pytest.approx(ref[k], rel=0.01), (loop, k)
    # the CSV's 10 significant digits against the sums accumulated inside JSBSim
    assert stock["av_deg"] == pytest.approx(inside["av_deg"], rel=1e-8)
    assert stock["acc_deg2_s"] == pytest.approx(inside["acc_deg2_s"], rel=1e-8)


def test_the_script_refuses_the_cli_default_rate(case1_export):
    _, exp, _ = case1_export
    cmd = exp.command(str(run_stock_cli.__globals__["_python_dir"]()) + "/jsbsim")[:-2]
    res = subprocess.run([*cmd, "--nohighlight"], cwd=exp.folder, capture_output=True,
                         text=True, timeout=120)
    assert "simulation-rate 1000" in res.stdout + res.stderr
    with pytest.raises(JSBSimError, match="samples"):
        score_csv(exp.folder / exp.csv_name, exp)


def test_export_of_events_and_a_doublet_flies(tmp_path):
    """Case 2 (perturbations, the Δ2 event) and the doublet (a generated command system): the
    stock CLI's metrics equal the project's loop inside JSBSim."""
    for name in ("case2_perturbed", "doublet"):
        sc = _scenario(name)
        exp = export_scenario(sc, "ladrc_ppc", tmp_path / name)
        stock = score_csv(run_stock_cli(exp), exp)[0].to_dict()
        own = fly(sc, "ladrc_ppc", PlantOptions(kind="jsbsim", loop="jsbsim"),
                  record=False).metrics.to_dict()
        for k in ("av_deg", "sd_deg", "acc_deg2_s"):
            assert stock[k] == pytest.approx(own[k], rel=1e-6), (name, k)


def test_cli_export_writes_a_jsbsim_root(tmp_path, capsys):
    out = tmp_path / "x"
    assert main(["export", "case1_nominal", "--out", str(out)]) == 0
    assert "--simulation-rate 1000" in capsys.readouterr().out
    for f in ("scripts/case1_nominal.xml", "scripts/case1_nominal_output.xml", "export.json",
              "aircraft/asv/asv.xml", "aircraft/asv/ic_case1_nominal.xml"):
        assert (out / f).is_file(), f
    assert main(["export", "noisy_sensor", "--out", str(tmp_path / "y")]) == 2
