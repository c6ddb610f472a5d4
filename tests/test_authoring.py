"""Writing a scenario: the JSON Schema documents every field and validates the shipped files
with a standard validator (what an editor does), `init` writes a file that checks and runs, and
the template round-trips every shipped scenario."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from asv_jsbsim.cli import main
from asv_jsbsim.resources import scenario_dir
from asv_jsbsim.scenario.load import json_schema, load_scenario, parse_scenario, shipped_scenarios
from asv_jsbsim.scenario.schema import SCHEMA_ID
from asv_jsbsim.scenario.template import scenario_template

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = json.loads(json_schema())


def _properties(node, path="$"):
    if isinstance(node, dict):
        for name, prop in node.get("properties", {}).items():
            yield f"{path}.{name}", prop
        for key, value in node.items():
            yield from _properties(value, f"{path}.{key}" if key != "properties" else path)
    elif isinstance(node, list):
        for v in node:
            yield from _properties(v, path)


def test_every_property_has_a_description_and_the_schema_an_id():
    props = list(_properties(SCHEMA))
    assert len(props) > 80
    missing = [p for p, prop in props if not prop.get("description")]
    assert not missing, missing
    assert SCHEMA["$id"] == SCHEMA_ID


def test_every_shipped_scenario_validates_against_the_schema():
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.Draft202012Validator(SCHEMA)
    files = shipped_scenarios()
    assert len(files) >= 9
    for f in files:
        errors = list(validator.iter_errors(tomllib.loads(f.read_text(encoding="utf-8"))))
        assert not errors, (f.name, [e.message for e in errors])
    bad = {"name": "x", "duration_s": "4.0"}  # a string is not a number: the editor says so
    assert list(validator.iter_errors(bad))


def test_the_editor_configuration_points_at_the_shipped_schema():
    conf = tomllib.loads((ROOT / ".taplo.toml").read_text())
    path = conf["rule"][0]["schema"]["path"]
    assert (ROOT / path).resolve() == (scenario_dir() / "scenario.schema.json").resolve()


@pytest.mark.parametrize("path", shipped_scenarios(), ids=lambda p: p.stem)
def test_the_template_round_trips(path):
    """The written file flies as the source: the same fields, and restart_on_step as it acts
    (its default depends on the command, so the template writes the acting value)."""
    from asv_jsbsim.scenario.checks import restarts_on_step

    def acting(s):
        return s.model_copy(update={"controllers": {
            n: c.model_copy(update={"restart_on_step": restarts_on_step(s, c)})
            for n, c in s.controllers.items()}})

    sc = load_scenario(path)
    assert acting(parse_scenario(tomllib.loads(scenario_template(sc)), path.name)) == acting(sc)


def test_init_from_a_continuous_command_with_ladrc_ppc(tmp_path: Path, monkeypatch):
    """A sine command with the default controllers: the funnel restart is off by default for
    it; the started file says so (it once said true, and was refused)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text('name = "s"\n[command]\nkind = "sine"\n')
    assert main(["init", "s2", "--from", "s.toml"]) == 0
    assert main(["check", "s2.toml"]) == 0
    assert "restart_on_step = false" in (tmp_path / "s2.toml").read_text()


def test_init_check_run(tmp_path: Path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "mine", "--from", "doublet"]) == 0
    text = (tmp_path / "mine.toml").read_text()
    assert text.startswith("#:schema ") and 'name = "mine"' in text and "(deg)" in text
    assert main(["check", "mine.toml"]) == 0
    assert main(["init", "mine"]) == 2  # exists
    assert "exists" in capsys.readouterr().err
    (tmp_path / "mine.toml").write_text(text.replace("duration_s = 4.0", "duration_s = 0.3"))
    assert main(["run", "mine.toml", "--plant", "reduced", "--rerun", "off"]) == 0
    assert (tmp_path / "out" / "mine-reduced" / "metrics.json").is_file()


def test_init_with_an_aircraft_root_of_ones_own_aircraft_only(tmp_path: Path, capsys,
                                                                  monkeypatch):
    """A root holding only the user's aircraft (no asv): init refused ("aircraft 'asv' not
    found"), so the starting file could not be written. It is written, with a warning to set
    [plant] aircraft, and checks once that is done."""
    import shutil

    from asv_jsbsim.resources import ROOT_ENV, default_jsbsim_root

    root = tmp_path / "root"
    mine = root / "aircraft" / "mine"
    shutil.copytree(default_jsbsim_root() / "aircraft" / "asv", mine)
    (mine / "asv.xml").rename(mine / "mine.xml")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(ROOT_ENV, str(root))
    assert main(["init", "qq"]) == 0
    assert "your aircraft root has no 'asv': set [plant] aircraft" in capsys.readouterr().err
    text = (tmp_path / "qq.toml").read_text()
    assert main(["check", "qq.toml"]) == 2  # as written, it names the shipped aircraft
    (tmp_path / "qq.toml").write_text(text.replace('aircraft = "asv"', 'aircraft = "mine"'))
    assert main(["check", "qq.toml"]) == 0


def test_init_shows_a_problem_of_the_users_own_asv(tmp_path: Path, capsys, monkeypatch):
    """A user's root with a broken asv (its reset file names an element the tool would
    ignore): init fell back to the shipped ASV, saying the root had no 'asv'."""
    import shutil

    from asv_jsbsim.resources import ROOT_ENV, default_jsbsim_root

    asv = tmp_path / "root" / "aircraft" / "asv"
    shutil.copytree(default_jsbsim_root() / "aircraft" / "asv", asv)
    reset = asv / "cruise_12km.xml"
    reset.write_text(reset.read_text().replace("</initialize>", "<mach> 3 </mach></initialize>"))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(ROOT_ENV, str(tmp_path / "root"))
    assert main(["init", "qq"]) == 2
    err = capsys.readouterr().err
    assert "<mach> is not used by this tool" in err and "has no 'asv'" not in err
    assert not (tmp_path / "qq.toml").exists()


def test_init_with_a_file_name_writes_that_file(tmp_path: Path, monkeypatch):
    """`init mine.toml` writes mine.toml named "mine" (it wrote mine.toml.toml)."""
    monkeypatch.chdir(tmp_path)
    assert main(["init", "mine.toml"]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["mine.toml"]
    assert 'name = "mine"' in (tmp_path / "mine.toml").read_text()
