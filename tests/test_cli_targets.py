"""Output files named on the command line are checked before any flight (robustness)."""

from __future__ import annotations

import pytest

import asv_jsbsim.cli.robustness as cli_robustness
from asv_jsbsim.cli import main


@pytest.fixture
def no_study(monkeypatch):
    calls = []
    monkeypatch.setattr(cli_robustness, "sensor_study",
                        lambda *a, **k: calls.append(a) or pytest.fail("the study ran"))
    return calls


@pytest.mark.parametrize("target", ["afile/x.json", "/proc/x.json", "."])
def test_robustness_refuses_an_unwritable_json_before_the_study(tmp_path, monkeypatch, capsys,
                                                                no_study, target):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    assert main(["robustness", "case1_nominal", "--runs", "1", "--json", target]) == 2
    err = capsys.readouterr().err
    assert f"--json={target}" in err and "Traceback" not in err
    assert not no_study


def test_robustness_refuses_an_existing_json_without_overwrite(tmp_path, capsys, no_study):
    f = tmp_path / "r.json"
    f.write_text("{}")
    assert main(["robustness", "--runs", "1", "--json", str(f)]) == 2
    assert "--overwrite" in capsys.readouterr().err and f.read_text() == "{}"
    assert not no_study
