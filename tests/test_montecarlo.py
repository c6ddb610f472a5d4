"""Monte Carlo studies: seeding, dispersions, vectorised runs, resume, failures, executors, CLI."""

from __future__ import annotations

import concurrent.futures as cf
import copy
import json
import math
import sys
import tomllib
import types
from pathlib import Path
from statistics import NormalDist

import numpy as np
import pytest

import asv_jsbsim.studies.montecarlo as mc
import asv_jsbsim.studies.montecarlo.study as mc_study
from asv_jsbsim.cli import main
from asv_jsbsim.errors import StudyError
from asv_jsbsim.plants.reduced import ReducedPitchModel
from asv_jsbsim.resources import scenario_dir
from asv_jsbsim.scenario.build import PlantOptions, build_controller, build_plant
from asv_jsbsim.scenario.load import parse_scenario
from asv_jsbsim.scenario.schema import MAX_RUNS, Dispersion, Scenario
from asv_jsbsim.sim.loop import simulate
from asv_jsbsim.studies.montecarlo import RESULTS_FILE, RunSpec, StudyInterrupted, run_study

CASE3 = tomllib.loads((scenario_dir() / "case3_montecarlo.toml").read_text(encoding="utf-8"))


def make_scenario(duration: float = 0.3, runs: int = 10, dispersions: dict | None = None,
                  controllers: tuple[str, ...] = ("ladrc", "ladrc_ppc")) -> Scenario:
    """Case 3 with a short horizon (CT is then mostly 'not converged', which is fine here)."""
    d = copy.deepcopy(CASE3)
    d["duration_s"] = duration
    d["monte_carlo"]["runs"] = runs
    d["controllers"] = {k: v for k, v in d["controllers"].items() if k in controllers}
    d["monte_carlo"]["dispersions"].update(dispersions or {})
    return parse_scenario(d)


def rows_of(out: Path) -> list[dict]:
    lines = (out / RESULTS_FILE).read_text().splitlines()
    assert "header" in json.loads(lines[0])
    return sorted((json.loads(x) for x in lines[1:]), key=lambda r: (r["controller"], r["run"]))


def no_nan(text: str):
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))


# -- seeding --------------------------------------------------------------------------------------
def test_run_seed_is_the_spawned_child_of_the_root_seed():
    children = np.random.SeedSequence(2020).spawn(8)
    for i in (0, 3, 7):
        expected = int(children[i].generate_state(1, np.uint64)[0] >> np.uint64(11))
        assert mc.run_seed(2020, i) == expected < 2**53


def test_same_seed_same_rows_other_seed_other_samples(tmp_path: Path):
    sc = make_scenario(runs=6)
    a = run_study(sc, tmp_path / "a", chunk=4)
    b = run_study(sc, tmp_path / "b", chunk=1000)
    c = run_study(sc, tmp_path / "c", seed=2021)
    assert rows_of(tmp_path / "a") == rows_of(tmp_path / "b")
    assert a.summary == b.summary
    pa = {r["run"]: r["params"] for r in a.rows}
    pc = {r["run"]: r["params"] for r in c.rows}
    assert all(pa[i] != pc[i] for i in range(6))


def test_run_i_does_not_depend_on_n_or_the_chunking(tmp_path: Path):
    sc = make_scenario(runs=20, dispersions={"command_scale": {
        "dist": "normal", "mean": 1.0, "sigma": 0.05, "low": 0.9, "high": 1.1}})
    run_study(sc, tmp_path / "n20", chunk=7)
    run_study(sc, tmp_path / "n10", runs=10)
    r20 = [r for r in rows_of(tmp_path / "n20") if r["run"] < 10]
    assert r20 == rows_of(tmp_path / "n10")
    assert all(r["status"] == "ok" for r in r20)


def test_sensor_noise_is_per_run_so_chunking_does_not_matter(tmp_path: Path):
    d = copy.deepcopy(CASE3)
    d.update(duration_s=0.3, sensor={"noise_std_deg": 0.01, "seed": 4},
             controllers={"ladrc": d["controllers"]["ladrc"]})
    sc = parse_scenario(d)
    run_study(sc, tmp_path / "a", runs=6, chunk=4)
    run_study(sc, tmp_path / "b", runs=6)
    run_study(make_scenario(runs=6, controllers=("ladrc",)), tmp_path / "quiet")
    noisy = rows_of(tmp_path / "a")
    assert noisy == rows_of(tmp_path / "b")
    assert all(a["metrics"] != b["metrics"] for a, b in zip(noisy, rows_of(tmp_path / "quiet"),
                                                            strict=True))


# -- dispersions ----------------------------------------------------------------------------------
def _ks(x: np.ndarray, cdf) -> float:
    x = np.sort(x)
    f = np.array([cdf(v) for v in x])
    n = len(x)
    return float(max(np.max(np.arange(1, n + 1) / n - f), np.max(f - np.arange(n) / n)))


def test_truncated_normal_and_uniform_bounds_and_spread():
    n = 20_000
    disp = {"m0_scale": Dispersion(dist="normal", mean=1.0, sigma=0.2 / 3, low=0.8, high=1.2),
            "jz_scale": Dispersion(dist="uniform", low=0.9, high=1.1)}
    seeds = [mc.run_seed(7, i) for i in range(n)]
    x = np.array([[mc.sample_run(disp, s)[k] for k in ("m0_scale", "jz_scale")] for s in seeds])
    m0, jz = x[:, 0], x[:, 1]
    assert m0.min() >= 0.8 and m0.max() <= 1.2 and jz.min() >= 0.9 and jz.max() <= 1.1
    # N(1, σ) truncated at ±3σ: std = σ·sqrt(1 − 2·3·φ(3)/(Φ(3) − Φ(−3))) = 0.98658·σ.
    # The sample std of n draws has a standard error ≈ std·sqrt((kurtosis − 1)/(4n)) ≈ 0.0047·std
    # (kurtosis 2.84 for this truncation); 5 standard errors ≈ 2.4 %: a false alarm ~1e-6.
    sigma = 0.2 / 3
    nd = NormalDist()
    z = 3.0
    mass = nd.cdf(z) - nd.cdf(-z)
    std_trunc = sigma * math.sqrt(1 - 2 * z * nd.pdf(z) / mass)
    se = std_trunc * math.sqrt((2.84 - 1) / (4 * n))
    assert abs(np.std(m0, ddof=1) - std_trunc) < 5 * se
    assert abs(np.mean(m0) - 1.0) < 5 * std_trunc / math.sqrt(n)
    assert abs(np.std(m0, ddof=1) / sigma - 1) < 0.04  # "σ ≈ stated" (truncation: −1.3 %)
    # Kolmogorov–Smirnov against the exact CDFs; 1.95/sqrt(n) is the α = 0.001 critical value
    base = NormalDist(1.0, sigma)
    lo, hi = base.cdf(0.8), base.cdf(1.2)
    assert _ks(m0, lambda v: (base.cdf(v) - lo) / (hi - lo)) < 1.95 / math.sqrt(n)
    assert _ks(jz, lambda v: (v - 0.9) / 0.2) < 1.95 / math.sqrt(n)


def test_unusable_dispersion_is_a_clear_error(tmp_path: Path):
    sc = make_scenario(dispersions={"rho_scale": {"mean": 1.0, "sigma": 0.01, "low": 2.0,
                                                  "high": 3.0}})
    with pytest.raises(StudyError, match="rho_scale"):
        run_study(sc, tmp_path)


# -- the reduced plant --------------------------------------------------------------------------
def test_vectorised_run_equals_a_single_run_exactly(tmp_path: Path):
    sc = make_scenario(duration=1.0, runs=8, dispersions={"command_scale": {
        "dist": "normal", "mean": 1.0, "sigma": 0.05, "low": 0.9, "high": 1.1}})
    rows = run_study(sc, tmp_path).rows
    for r in rows:
        if r["run"] not in (0, 5):
            continue
        p = dict(r["params"])
        scale = p.pop("command_scale")
        plant = build_plant(sc, PlantOptions(kind="reduced", perturbations=p))
        ctrl = build_controller(sc, r["controller"], plant)
        t = np.arange(round(sc.duration_s / sc.sample_period_s)) * sc.sample_period_s
        single = simulate(plant, ctrl, sc.command.sample(t) * scale, sc.duration_s,
                          record=False)
        assert single.metrics.to_dict() == r["metrics"]
        assert [str(st) for st in single.status] == [r["status"]] == ["ok"]


# -- nothing lost: interruption, resume, torn line --------------------------------------------
def test_interrupted_study_resumes_to_the_uninterrupted_result(tmp_path: Path):
    sc = make_scenario(runs=12)
    full = run_study(sc, tmp_path / "full", chunk=5)
    seen: list[dict] = []

    def stop_after_7(row: dict) -> None:
        seen.append(row)
        if len(seen) == 7:
            raise KeyboardInterrupt

    with pytest.raises(StudyInterrupted) as stop:
        run_study(sc, tmp_path / "cut", chunk=5, on_row=stop_after_7)
    assert stop.value.finished < stop.value.total == 24
    kept = rows_of(tmp_path / "cut")
    assert len(kept) == 7
    ran: list[dict] = []
    again = run_study(sc, tmp_path / "cut", chunk=5, resume=True, on_row=ran.append)
    assert len(ran) == 24 - 7 == again.executed
    assert not {(r["run"], r["controller"]) for r in ran} & {
        (r["run"], r["controller"]) for r in kept}
    assert again.summary == full.summary
    assert rows_of(tmp_path / "cut") == rows_of(tmp_path / "full")


def test_torn_last_line_is_ignored_and_redone(tmp_path: Path):
    sc = make_scenario(runs=5)
    full = run_study(sc, tmp_path)
    path = tmp_path / RESULTS_FILE
    before = path.read_bytes()
    path.write_bytes(before[:-40])  # killed while writing the last row
    again = run_study(sc, tmp_path, resume=True)
    assert again.executed == 1
    assert path.read_bytes() == before
    assert again.summary == full.summary


def test_a_study_resumed_with_more_runs_has_the_header_of_a_fresh_one(tmp_path: Path):
    """--resume --runs 8 of a 6-run study: the two missing runs are flown and the header says
    8 runs (it kept 6), so the file reads as the fresh 8-run study's."""
    from asv_jsbsim.studies.montecarlo.results import read_results

    sc = make_scenario(runs=6)
    run_study(sc, tmp_path / "grown", runs=6)
    grown = run_study(sc, tmp_path / "grown", runs=8, resume=True)
    fresh = run_study(sc, tmp_path / "fresh", runs=8)
    assert grown.executed == 2 * len(sc.controllers) and grown.summary == fresh.summary
    (h1, r1, _), (h2, r2, _) = (read_results(tmp_path / d / RESULTS_FILE)
                                for d in ("grown", "fresh"))
    assert h1["runs"] == h2["runs"] == 8 and h1["controllers"] == h2["controllers"]
    key = sorted((r["run"], r["controller"], r["seed"]) for r in r1)
    assert key == sorted((r["run"], r["controller"], r["seed"]) for r in r2)
    assert run_study(sc, tmp_path / "grown", runs=8, resume=True).executed == 0


def test_resume_refuses_results_of_another_study(tmp_path: Path):
    sc = make_scenario(runs=3)
    run_study(sc, tmp_path)
    with pytest.raises(StudyError, match="seed"):
        run_study(sc, tmp_path, seed=1, resume=True)
    with pytest.raises(StudyError, match="scenario_sha256"):
        run_study(make_scenario(duration=0.2, runs=3), tmp_path, resume=True)
    with pytest.raises(StudyError, match="plant"):
        run_study(sc, tmp_path, plant="jsbsim", resume=True)
    (tmp_path / RESULTS_FILE).write_text('{"header": {}}\n{"run": 0}\n')
    with pytest.raises(StudyError, match=":2: not a Monte Carlo result row"):
        run_study(sc, tmp_path, resume=True)


def test_resume_refuses_runs_flown_with_other_aircraft_data(tmp_path: Path, monkeypatch):
    """2 runs on an aircraft root whose ASV has another m_alpha, resumed to 4 on the shipped
    one: the file mixed both aircraft in one summary, exit 0. The header records the
    aircraft's file digest and the resume is refused naming it."""
    import re
    import shutil

    from asv_jsbsim.resources import ROOT_ENV, jsbsim_root

    root = tmp_path / "root"
    shutil.copytree(jsbsim_root() / "aircraft" / "asv", root / "aircraft" / "asv")
    xml = root / "aircraft" / "asv" / "asv.xml"
    text, k = re.subn(r"(<property value=\")[^\"]+(\">\s*asv/aero/m-alpha-per-deg)",
                      r"\g<1>-0.036\2", xml.read_text())
    assert k == 1
    xml.write_text(text)
    sc = make_scenario(runs=4)
    monkeypatch.setenv(ROOT_ENV, str(root))
    first = run_study(sc, tmp_path / "o", runs=2)
    monkeypatch.delenv(ROOT_ENV)
    with pytest.raises(StudyError, match="aircraft: its files differ"):
        run_study(sc, tmp_path / "o", runs=4, resume=True)
    monkeypatch.setenv(ROOT_ENV, str(root))  # the same data again: resumed
    assert run_study(sc, tmp_path / "o", runs=4, resume=True).executed == 2 * len(sc.controllers)
    monkeypatch.delenv(ROOT_ENV)  # the edit matters: the shipped aircraft flies other numbers
    assert first.rows[0]["metrics"] != run_study(sc, tmp_path / "s", runs=2).rows[0]["metrics"]


# -- failures are recorded, not dropped ---------------------------------------------------------
def test_funnel_errors_are_recorded_per_run_and_counted(tmp_path: Path):
    # the step of 1°·command_scale starts outside ρ0 = 1.5° for command_scale ≥ 1.5
    sc = make_scenario(runs=16, dispersions={"command_scale": {
        "dist": "uniform", "low": 1.2, "high": 1.8}})
    study = run_study(sc, tmp_path, chunk=8)
    outside = {r["run"] for r in study.rows if r["params"]["command_scale"] >= 1.5 * (1 - 1e-6)}
    assert 0 < len(outside) < 16
    for r in study.rows:
        if r["controller"] == "ladrc_ppc" and r["run"] in outside:
            assert r["status"].startswith("error: FunnelError: initial tracking error")
            assert r["metrics"] is None
        else:
            assert r["status"] == "ok" and r["metrics"]["av_deg"] > 0
    s = study.summary
    assert s["failed"] == len(outside)
    assert s["ladrc_ppc"]["av_deg"]["n"] == 16 - len(outside) and s["ladrc"]["av_deg"]["n"] == 16
    mc.write_report(tmp_path, s, study.rows, scenario=sc, controllers=list(sc.controllers),
                    figures=False)
    no_nan((tmp_path / "summary.json").read_text())
    assert f"{len(outside)} of 16" in (tmp_path / "summary.md").read_text()


def test_a_run_raising_mid_flight_fails_alone(tmp_path: Path, monkeypatch):
    sc = make_scenario(runs=9, controllers=("ladrc",))
    clean = run_study(sc, tmp_path / "clean", chunk=9)
    bad_run = max(clean.rows, key=lambda r: r["params"]["m0_scale"])
    threshold = bad_run["params"]["m0_scale"]
    step = ReducedPitchModel.step

    def flaky_step(self, u):
        if self.t > 0.1 and np.any(self.p["m0_scale"] >= threshold):
            raise RuntimeError("actuator jammed")
        return step(self, u)

    monkeypatch.setattr(ReducedPitchModel, "step", flaky_step)
    study = run_study(sc, tmp_path / "flaky", chunk=9)
    by_run = {r["run"]: r for r in study.rows}
    assert by_run[bad_run["run"]]["status"] == "error: RuntimeError: actuator jammed"
    assert [r for r in study.rows if r["run"] != bad_run["run"]] == [
        r for r in clean.rows if r["run"] != bad_run["run"]]
    assert study.summary["failed"] == 1


# -- JSBSim through executors -------------------------------------------------------------------
@pytest.mark.jsbsim
def test_jsbsim_process_pool_equals_dask_cluster(tmp_path: Path):
    from distributed import Client, LocalCluster

    sc = make_scenario(duration=0.5, runs=4, controllers=("ladrc_ppc",))
    with mc.process_pool(2) as pool:
        assert isinstance(pool, cf.ProcessPoolExecutor)
        local = run_study(sc, tmp_path / "pool", plant="jsbsim", executor=pool)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        dask = run_study(sc, tmp_path / "dask", plant="jsbsim",
                         executor=client.get_executor(pure=False))
    assert rows_of(tmp_path / "pool") == rows_of(tmp_path / "dask")
    assert local.summary == dask.summary
    assert all(r["status"] == "ok" for r in local.rows) and len(local.rows) == 4


# -- the command line ---------------------------------------------------------------------------
def _toml(tmp_path: Path, runs: int = 6) -> Path:
    f = tmp_path / "tiny_mc.toml"
    f.write_text(
        "# tiny Monte Carlo test scenario\nname = \"tiny_mc\"\nduration_s = 0.3\n"
        f"[monte_carlo]\nruns = {runs}\nseed = 11\n[monte_carlo.dispersions]\n"
        "m0_scale = { mean = 1.0, sigma = 0.0666667, low = 0.8, high = 1.2 }\n"
        "jz_scale = { mean = 1.0, sigma = 0.0333333, low = 0.9, high = 1.1 }\n")
    return f


@pytest.mark.parametrize("runs", ["0", "-3", str(MAX_RUNS + 1)])
def test_cli_bad_runs_exit_2(tmp_path: Path, capsys, runs):
    rc = main(["montecarlo", str(_toml(tmp_path)), "--runs", runs, "--out",
               str(tmp_path / "o"), "--rerun", "off"])
    err = capsys.readouterr().err
    assert rc == 2 and "--runs must be between 1 and" in err and "Traceback" not in err


def test_cli_unknown_scenario_exit_2(tmp_path: Path, capsys):
    assert main(["montecarlo", "no_such_scenario", "--out", str(tmp_path / "o")]) == 2
    assert "no shipped scenario of that name" in capsys.readouterr().err


def test_cli_study_interrupt_resume_and_summary(tmp_path: Path, capsys, monkeypatch):
    f = _toml(tmp_path)
    args = ["montecarlo", str(f), "--chunk", "2", "--rerun", "off"]
    assert main([*args, "--out", str(tmp_path / "full")]) == 0
    printed = capsys.readouterr().out
    assert "paper LADRC" in printed and "ours ladrc_ppc" in printed
    full = no_nan((tmp_path / "full" / "summary.json").read_text())
    assert list(full) == ["runs", "failed", "errored", "seed", "plant", "ladrc", "ladrc_ppc",
                          "provenance"]
    assert (full["runs"], full["failed"], full["seed"], full["plant"]) == (6, 0, 11, "reduced")
    for name in ("ladrc", "ladrc_ppc"):
        assert list(full[name]) == ["ct_s", "ct_1e-3_s", "av_deg", "acc_deg2_s"]
        for stats in full[name].values():
            assert {"mean", "std", "n", "p5", "p50", "p95", "max", "worst_run"} <= set(stats)
    for k in ("ct_s", "ct_1e-3_s", "av_deg", "acc_deg2_s"):
        assert (tmp_path / "full" / f"mc_{k}.png").stat().st_size > 1000
    assert "Table 3" in (tmp_path / "full" / "summary.md").read_text()
    pd = pytest.importorskip("pandas")  # the nominal and worst runs' time series, one table
    df = pd.read_parquet(tmp_path / "full" / "timeseries.parquet")
    assert {"controller", "run", "selection", "t_s", "theta_deg", "u_cmd_deg"} <= set(df.columns)
    assert set(df["controller"]) == {"ladrc", "ladrc_ppc"}
    assert df.groupby(["controller", "run"])["t_s"].is_monotonic_increasing.all()

    calls = {"n": 0}
    execute = mc_study.execute_unit

    def interrupt_third(unit):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return execute(unit)

    monkeypatch.setattr(mc_study, "execute_unit", interrupt_third)
    assert main([*args, "--out", str(tmp_path / "cut")]) == 130
    assert "--resume" in capsys.readouterr().err
    assert len(rows_of(tmp_path / "cut")) == 4
    monkeypatch.setattr(mc_study, "execute_unit", execute)
    assert main([*args, "--out", str(tmp_path / "cut")]) == 2  # results exist: no silent redo
    assert "--overwrite" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "cut"), "--resume"]) == 0
    assert "8 (run, controller) pairs run now" in capsys.readouterr().out
    resumed = no_nan((tmp_path / "cut" / "summary.json").read_text())
    assert resumed.pop("provenance")["versions"] == full.pop("provenance")["versions"]
    assert resumed == full
    assert main([*args, "--out", str(tmp_path / "cut"), "--resume", "--seed", "3"]) == 2
    assert "another study" in capsys.readouterr().err


def test_recordings_use_the_same_run_parameters(tmp_path: Path):
    sc = make_scenario(runs=4, controllers=("ladrc",))
    study = run_study(sc, tmp_path)
    row = study.rows[2]
    rec = mc.simulate_runs(sc, "reduced", "ladrc", [RunSpec(row["run"], row["seed"],
                                                             row["params"])], record=True)
    assert rec.metrics.to_dict() == row["metrics"]
    assert "theta" in rec.channels


def test_cli_records_nominal_and_worst_runs_when_telemetry_exists(tmp_path: Path, monkeypatch):
    logged: list[str] = []

    class FakeTelemetry:
        def __init__(self, mode, **kw):
            self.path = kw["default_path"]
            assert kw["layout"] == "montecarlo"

        def log_result(self, result, label):
            assert result.n_done > 0 and "theta" in result.channels
            logged.append(label)

        def log_summary(self, markdown):
            assert "μ" in markdown

        def log_distributions(self, values, titles):
            assert set(values) <= set(titles) and all(values[k] for k in values)

        def close(self):
            return self.path

    fake = types.ModuleType("asv_jsbsim.output.telemetry")
    fake.Telemetry = FakeTelemetry
    fake.parse_rerun_mode = lambda mode: types.SimpleNamespace(kind=mode, path=None)
    monkeypatch.setitem(sys.modules, "asv_jsbsim.output.telemetry", fake)
    assert main(["montecarlo", str(_toml(tmp_path)), "--controller", "ladrc", "--out",
                 str(tmp_path / "o"), "--rerun", "save"]) == 0
    assert logged[0] == "ladrc/nominal"
    assert any("max AV" in label for label in logged) and len(logged) <= 3


def test_cli_exits_1_when_runs_errored_unless_tolerated(tmp_path: Path, capsys):
    """A study whose runs raised is not a success: exit 1 naming how many; --max-failed
    states the fraction of errored runs the caller accepts."""
    f = tmp_path / "err.toml"
    f.write_text('name = "err"\nduration_s = 0.2\n[controllers.ladrc_ppc]\nkind = "ladrc_ppc"\n'
                 '[monte_carlo]\nruns = 8\n[monte_carlo.dispersions]\n'
                 'command_scale = { dist = "uniform", low = 1.2, high = 1.8 }\n')
    args = ["montecarlo", str(f), "--rerun", "off", "--timeseries", "off"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 1
    err = capsys.readouterr().err
    errored = json.loads((tmp_path / "a" / "summary.json").read_text())["errored"]
    assert 0 < errored < 8 and f"{errored} of 8 runs errored" in err
    assert main([*args, "--out", str(tmp_path / "b"), "--max-failed", "0.9"]) == 0
