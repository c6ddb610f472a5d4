"""``asv-jsbsim bench``: the quick mode runs and writes valid JSON. No timing is asserted."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from asv_jsbsim.bench import STUDIES, TARGETS
from asv_jsbsim.cli import main
from asv_jsbsim.files import jsonable

HEADLINES = ("loop_rate_over_bare_rate", "reduced_mc_1000_wall_s",
             "jsbsim_mc_efficiency_2_workers", "telemetry_overhead_ratio")


def _finite_or_null(x) -> bool:
    return x is None or (isinstance(x, int | float) and not isinstance(x, bool)
                         and math.isfinite(x))


def _leaves(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _leaves(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _leaves(v)
    else:
        yield obj


def _strict_json(text: str):
    def refuse(c):
        raise ValueError(f"non-finite number {c} in the JSON")

    return json.loads(text, parse_constant=refuse)


def test_clean_turns_non_finite_into_null():
    np = pytest.importorskip("numpy")
    assert jsonable({"a": float("nan"), "b": [np.float64(2.5), float("inf")], "c": (1, "x")}) == {
        "a": None, "b": [2.5, None], "c": [1, "x"]}


def test_existing_json_is_not_replaced_without_overwrite(tmp_path: Path, capsys):
    out = tmp_path / "bench.json"
    out.write_text("{}")
    assert main(["bench", "--quick", "--only", "memory", "--json", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err and out.read_text() == "{}"  # before running


def test_json_path_that_is_a_folder_is_a_usage_error(tmp_path: Path, capsys):
    assert main(["bench", "--quick", "--json", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_unknown_study_is_rejected(capsys):
    assert main(["bench", "--only", "nonsense"]) == 2
    assert "invalid choice: 'nonsense'" in capsys.readouterr().err


@pytest.mark.jsbsim
@pytest.mark.slow
def test_quick_bench_runs_and_writes_valid_json(tmp_path: Path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--json", str(out)]) == 0
    rep = _strict_json(out.read_text())
    assert rep["mode"] == "quick"
    assert set(rep["studies"]) == set(STUDIES)
    assert not [n for n, s in rep["studies"].items() if "error" in s]
    for key in HEADLINES:
        assert key in rep and _finite_or_null(rep[key]), key
    # measured in quick mode too; the 1000-run wall time is not (quick runs 100)
    for key in ("loop_rate_over_bare_rate", "jsbsim_mc_efficiency_2_workers",
                "telemetry_overhead_ratio"):
        assert rep[key] is not None and rep[key] > 0, key
    assert rep["reduced_mc_1000_wall_s"] is None
    assert rep["studies"]["reduced"]["study"]["worst_wall_s"] > 0
    rss = rep["peak_rss_mb"]
    assert {"idle_import", "reduced_mc", "jsbsim_mc"} <= set(rss)
    assert all(isinstance(v, int | float) and v > 0 for v in rss.values())
    assert set(rep["targets"]) == {t.key for t in TARGETS}
    assert all(t["met"] in (True, False, None) for t in rep["targets"].values())
    assert all(_finite_or_null(x) or isinstance(x, str | bool) for x in _leaves(rep))
    assert rep["machine"]["versions"]["jsbsim"]
    text = capsys.readouterr().out
    assert "Targets" in text and "issue" not in text and "loop_rate_over_bare_rate" in text


@pytest.fixture
def no_bench(monkeypatch):
    """Record what would run instead of running it (an empty report)."""
    import asv_jsbsim.cli.bench as cli_bench

    calls = []
    monkeypatch.setattr(cli_bench, "run_benchmarks",
                        lambda cfg, only=None, progress=None: calls.append(only) or
                        {"studies": {}})
    monkeypatch.setattr(cli_bench, "format_report", lambda rep: "report")
    return calls


@pytest.mark.parametrize("target", ["afile/x.json", "/proc/x.json"])
def test_an_unwritable_json_target_is_refused_before_running(tmp_path, monkeypatch, capsys,
                                                             no_bench, target):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    assert main(["bench", "--quick", "--only", "reduced", "--json", target]) == 2
    assert f"--json={target}" in capsys.readouterr().err
    assert not no_bench


@pytest.mark.parametrize(("loop", "only"), [("python", ["inside"]),
                                            ("jsbsim", ["loop", "reduced"])])
def test_only_outside_the_chosen_loop_is_refused(capsys, no_bench, loop, only):
    argv = ["bench", "--loop", loop, *[a for s in only for a in ("--only", s)]]
    assert main(argv) == 2
    assert f"not a study of --loop {loop}" in capsys.readouterr().err
    assert not no_bench


def test_only_inside_the_chosen_loop_narrows_it(no_bench):
    assert main(["bench", "--loop", "jsbsim", "--only", "inside"]) == 0
    assert main(["bench", "--loop", "python"]) == 0
    assert no_bench == [["inside"], ["loop", "reduced", "jsbsim_mc", "telemetry", "memory"]]


def test_rates_of_flights_that_did_not_end_ok_are_not_reported(monkeypatch, capsys, tmp_path):
    """A user's aircraft whose benchmarked flights diverge stops early, so its loop ran "fast":
    the bench reported loop_rate 4.6 and inside_rate 2.8e9 as met. The study now fails and its
    target reads "not measured"."""
    import dataclasses

    import asv_jsbsim.bench.loop as bench_loop
    from asv_jsbsim.sim.loop import RunStatus

    real = bench_loop.simulate

    def diverging(*args, **kwargs):
        res = real(*args, **kwargs)
        bad = RunStatus(t_s=0.01, reason="alpha = 31 deg outside (-30, 30)")
        return dataclasses.replace(res, status=[bad] * len(res.status))

    monkeypatch.setattr(bench_loop, "simulate", diverging)
    out = tmp_path / "b.json"
    main(["bench", "--quick", "--only", "loop", "--json", str(out)])
    report = json.loads(out.read_text())
    assert "did not end ok (diverged at t=0.010 s" in report["studies"]["loop"]["error"]
    assert report["targets"]["loop_rate_over_bare_rate"]["met"] is None
