"""Scenario loader: every shipped file validates, errors list every problem with its path."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from asv_jsbsim.errors import ScenarioError
from asv_jsbsim.resources import scenario_dir
from asv_jsbsim.scenario.load import (
    json_schema,
    load_scenario,
    parse_scenario,
    scenario_purpose,
    shipped_scenarios,
)

REQUIRED = {"case1_nominal", "case2_perturbed", "case3_montecarlo", "doublet", "sine_tracking",
            "large_step", "gust", "actuator_saturation"}


def test_all_required_scenarios_ship_with_a_purpose():
    names = {p.stem for p in shipped_scenarios()}
    assert names >= REQUIRED
    for p in shipped_scenarios():
        sc = load_scenario(p)
        assert sc.name == p.stem
        assert len(scenario_purpose(p)) > 20, p


def test_bad_document_reports_every_problem_at_once(tmp_path: Path):
    bad = tmp_path / "bad.toml"
    bad.write_text('''
name = "bad"
duration_s = -1.0
sample_period_s = 0.001
rnus = 3
[plant]
kind = "reduced"
aircraft = "../../etc"
[command]
kind = "step"
amplitude_deg = nan
[controllers.ladrc]
kind = "ladrc"
omega_o = -40
[[events]]
t_s = 1.0
set = "no_such_thing"
value = 1.0
''')
    with pytest.raises(ScenarioError) as exc:
        load_scenario(bad)
    paths = [p.split(":")[0] for p in exc.value.problems]
    for expected in ("duration_s", "rnus", "plant.aircraft", "command.amplitude_deg",
                     "controllers.ladrc.omega_o", "events.0.set"):
        assert expected in paths, (expected, exc.value.problems)
    assert str(bad) in str(exc.value)


@pytest.mark.parametrize("text, fragment", [
    ("name = 'x'\nduration_s = 'long'", "duration_s"),
    ("name = 'x'\n[monte_carlo]\nruns = 10000000", "monte_carlo.runs"),
    ("name = 'x'\n[command]\nkind = 'ramp'\nstart_s = 2\nend_s = 1", "end_s must be after"),
    ("name = 'x'\n[plant]\naircraft = 'nope'\n", "aircraft 'nope' not found"),  # at check time
    ("name = 'x'\n[controllers.p]\nkind = 'ladrc_ppc'\nrho0 = 0.01\nrho_inf = 0.05", "rho0"),
    ("name = 'x'\nduration_s = 2\n[[events]]\nt_s = 5\nset = 'rho_scale'\nvalue = 1", "events.0"),
    ("name = = 'x'", "not valid TOML"),
    # a later step the restarted funnel cannot contain (it would stop the run half-way)
    ("name = 'x'\n[command]\nkind = 'step'\namplitude_deg = 2\nstart_s = 0.5\n"
     "[controllers.p]\nkind = 'ladrc_ppc'", "the command jumps by 2 deg"),
    ("name = 'x'\n[command]\nkind = 'doublet'\n[controllers.p]\nkind = 'ladrc_ppc'",
     "the command jumps by 2 deg"),
    # a restart at every sample of a moving command would keep the funnel at rho0
    ("name = 'x'\n[plant]\nkind = 'jsbsim'\nelevator_limit_deg = 0.5", "beyond the ±0.5 deg"),
    # an envelope the trimmed flight is already outside: every run would stop at t = 0
    ("name = 'x'\n[plant]\nkind = 'jsbsim'\n[envelope]\nmax_abs_alpha_deg = 1.0",
     "starts outside the envelope: α = 1.286 deg"),
    ("name = 'x'\n[plant]\nkind = 'jsbsim'\n[envelope]\nmach_range = [0.5, 3.0]",
     "Mach 3.389 outside (0.5, 3)"),
    ("name = 'x'\n[command]\nkind = 'sine'\n[controllers.p]\nkind = 'ladrc_ppc'\n"
     "restart_on_step = true", "restart_on_step: the sine command moves every sample"),
    ("name = 'x'\n[command]\namplitude_deg = 2\n", "command: kind is missing: say which "
     "kind this table is (step, doublet, ramp, sine, piecewise)"),
    # an empty table: no controller to fly (montecarlo and export failed on it)
    ("name = 'x'\n[controllers]\n", "controllers: the table is empty"),
    # names that are keys of summary.json / metrics.json beside the controllers'
    *[(f"name = 'x'\n[controllers.{n}]\nkind = 'ladrc'\n", f"controllers.{n}: the name is "
       "reserved") for n in ("seed", "runs", "failed", "errored", "plant", "provenance")],
])
def test_individual_errors(tmp_path: Path, text: str, fragment: str | None):
    f = tmp_path / "s.toml"
    f.write_text(text)
    if fragment is None:
        load_scenario(f)
        return
    with pytest.raises(ScenarioError) as exc:
        load_scenario(f)
    assert fragment in str(exc.value)


def test_unreadable_and_non_table(tmp_path: Path):
    with pytest.raises(ScenarioError, match="no such file, and no shipped scenario"):
        load_scenario(tmp_path / "missing.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ScenarioError):
        load_scenario(tmp_path / "bin.toml")
    with pytest.raises(ScenarioError, match="table"):
        parse_scenario([1, 2])  # type: ignore[arg-type]


def test_shipped_json_schema_is_up_to_date():
    shipped = scenario_dir() / "scenario.schema.json"
    assert shipped.read_text() == json_schema(), "regenerate: asv-jsbsim schema -o " + str(shipped)
    schema = json.loads(shipped.read_text())
    assert schema["additionalProperties"] is False
    assert "duration_s" in schema["properties"]


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                     st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
_keys = st.sampled_from(["name", "duration_s", "sample_period_s", "plant", "command", "events",
                         "controllers", "monte_carlo", "kind", "amplitude_deg", "runs", "x",
                         "envelope", "mach_range", "max_abs_alpha_deg", "sensor",
                         "noise_std_deg", "yield_lambda", "saturation_samples"])
_docs = st.recursive(_scalars, lambda c: st.one_of(st.lists(c, max_size=3),
                                                   st.dictionaries(_keys, c, max_size=5)),
                     max_leaves=20)


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(_keys, _docs, max_size=8))
def test_random_documents_give_a_scenario_or_a_scenario_error(doc):
    try:
        sc = parse_scenario(doc)
    except ScenarioError as err:
        assert err.problems and all(isinstance(p, str) and p for p in err.problems)
    else:
        assert sc.duration_s > 0


@pytest.mark.parametrize("command", [
    {"kind": "sine", "amplitude_deg": 0.5, "frequency_hz": 0.5},
    {"kind": "ramp", "rate_deg_s": 0.5, "start_s": 0.0, "end_s": 2.0},
    {"kind": "piecewise", "times_s": [0.0, 1.0], "values_deg": [0.0, 0.5],
     "interpolation": "linear"},
])
def test_a_continuous_command_keeps_the_funnel_shrinking(command):
    """With the default settings the funnel of a moving command is not restarted at every
    sample: ρ follows eq. 14 from t = 0 (ρ(2.5 s) = (ρ0 − ρ∞)e^{−12.5} + ρ∞)."""
    from asv_jsbsim import fly
    from asv_jsbsim.control.funnel import ppf
    from asv_jsbsim.scenario.load import parse_scenario

    sc = parse_scenario({"name": "t", "duration_s": 3.0, "command": command})
    rho = fly(sc, "ladrc_ppc").channel("rho")
    assert rho[2500] == pytest.approx(ppf(2.5, 1.5, 0.05, 5.0), rel=1e-12)


def test_the_python_api_refuses_a_restart_on_a_continuous_command(case1_condition):
    from asv_jsbsim import LADRCPPC, ReducedPitchModel, simulate
    from asv_jsbsim.errors import ConfigurationError
    from asv_jsbsim.plants.vehicle import load_vehicle
    from asv_jsbsim.sim.commands import Sine

    plant = ReducedPitchModel(load_vehicle(), case1_condition)
    with pytest.raises(ConfigurationError, match="restart_on_step=False"):
        simulate(plant, LADRCPPC(plant.b0), Sine(), 0.1)
    r = simulate(plant, LADRCPPC(plant.b0, restart_on_step=False), Sine(), 0.1)
    assert r.ok


def test_a_run_that_left_the_envelope_does_not_stop_the_batch_at_a_step():
    """Two runs, the second with a reversed elevator (it diverges): at the later command step
    LADRC-PPC flags only that run, as LADRC does, instead of failing the whole batch."""
    import numpy as np

    from asv_jsbsim import PlantOptions, fly
    from asv_jsbsim.scenario.load import parse_scenario

    sc = parse_scenario({"name": "t", "duration_s": 3.0,
                         "command": {"kind": "step", "amplitude_deg": 1.0, "start_s": 2.0}})
    opts = PlantOptions(n_runs=2, perturbations={"m_delta_scale": np.array([1.0, -1.0])})
    for name in ("ladrc", "ladrc_ppc"):
        r = fly(sc, name, opts, record=False)
        assert r.status[0].ok and not r.status[1].ok, (name, r.status)


def test_rotational_integrators_from_a_toml_array(tmp_path: Path):
    """TOML has no tuple: [plant] rotational_integrators = [1, 4] is the pair (1, 4), which
    the JSBSim plant sets on FGPropagate; 0 (no integration) and 6+ are refused."""
    from asv_jsbsim.scenario.build import PlantOptions, build_plant

    f = tmp_path / "i.toml"
    f.write_text("name = 'i'\n[plant]\nkind = 'jsbsim'\nrotational_integrators = [1, 4]\n")
    sc = load_scenario(f)
    assert sc.plant.rotational_integrators == (1, 4)
    plant = build_plant(sc, PlantOptions(kind="jsbsim"))
    plant.reset()
    assert plant.fdm["simulation/integrator/rate/rotational"] == 1
    assert plant.fdm["simulation/integrator/position/rotational"] == 4
    for bad in ("[0, 1]", "[1, 6]", "[1]", "[1, 2, 3]"):
        f.write_text(f"name = 'i'\n[plant]\nkind = 'jsbsim'\nrotational_integrators = {bad}\n")
        with pytest.raises(ScenarioError, match="rotational_integrators"):
            load_scenario(f)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_an_endless_input_is_cut_at_the_size_limit():
    """The 1 MB limit holds for what is not a regular file (a device, a pipe): it once read
    /dev/zero until the memory ran out."""
    with pytest.raises(ScenarioError, match="larger than 1000000 bytes"):
        load_scenario("/dev/zero")


def test_load_scenario_takes_a_shipped_name(tmp_path, monkeypatch):
    """The Python API as the README shows it works from any folder (an installed wheel has
    no scenarios/ folder beside the user): a shipped name, with or without .toml, loads the
    shipped file; a file of that name in the current folder wins; a path never falls back."""
    from asv_jsbsim.scenario.load import find_scenario, load_scenario, shipped_scenarios

    monkeypatch.chdir(tmp_path)
    shipped = {p.stem: p for p in shipped_scenarios()}
    assert load_scenario("case1_nominal").name == "case1_nominal"
    assert find_scenario("case1_nominal.toml") == shipped["case1_nominal"]
    (tmp_path / "case1_nominal.toml").write_text('name = "mine"\n')
    assert load_scenario("case1_nominal.toml").name == "mine"
    assert find_scenario("case1_nominal") == shipped["case1_nominal"]  # the bare name
    assert find_scenario("sub/case1_nominal.toml") == Path("sub/case1_nominal.toml")
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario("no_such_scenario")
