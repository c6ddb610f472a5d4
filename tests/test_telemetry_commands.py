"""The recordings the commands write: each passes ``rerun rrd verify`` and carries its layout."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

import asv_jsbsim.output.telemetry as tm
from asv_jsbsim.cli import main


def verify(rrd: Path) -> set[str]:
    """``rerun rrd verify`` passes; returns the recording's entity paths."""
    assert rrd.is_file(), rrd
    r = subprocess.run([tm.rerun_binary(), "rrd", "verify", str(rrd)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert len(RrdReader(rrd).blueprints()) >= 1
    return {ch.entity_path for ch in RrdReader(rrd).stream().to_chunks()}


def _short(tmp_path: Path, duration: float = 0.5) -> Path:
    f = tmp_path / "short.toml"
    f.write_text(f'# short\nname = "short"\nduration_s = {duration}\n')
    return f


def test_run_writes_a_verified_recording(tmp_path: Path):
    out = tmp_path / "run"
    assert main(["run", str(_short(tmp_path)), "--plant", "reduced", "--out", str(out),
                 "--rerun-rate", "250"]) == 0
    ents = verify(out / "short-reduced.rrd")
    assert {"/pitch/theta/reduced/ladrc", "/vehicle/reduced/ladrc_ppc/body"} <= ents


def test_bad_rerun_rate_is_a_usage_error(tmp_path: Path, capsys):
    assert main(["run", str(_short(tmp_path)), "--plant", "reduced", "--out",
                 str(tmp_path / "o"), "--rerun-rate", "fast"]) == 2
    assert "--rerun-rate" in capsys.readouterr().err


@pytest.mark.slow
def test_reproduce_writes_a_verified_recording(tmp_path: Path):
    out = tmp_path / "rep"
    assert main(["reproduce", "--plant", "reduced", "--out", str(out)]) == 0
    ents = verify(out / "reproduction.rrd")
    assert {"/pitch/theta/case1/reduced/ladrc", "/pitch/theta/case2/reduced/ladrc_ppc",
            "/pitch/command/case2/reduced"} <= ents
    assert not any(e.startswith("/vehicle/") for e in ents)


@pytest.mark.jsbsim
def test_validate_writes_a_verified_recording(tmp_path: Path):
    out = tmp_path / "val"
    assert main(["validate", "--scenario", str(_short(tmp_path, 0.3)), "--configuration",
                 "pitch_damping", "--no-sweep", "--no-numerics", "--out", str(out)]) == 0
    ents = verify(out / "validation.rrd")
    assert {"/pitch/theta/short/jsbsim/full", "/pitch/theta/short/reduced/paper_assumptions",
            "/pitch/theta/short/jsbsim/paper_assumptions"} <= ents


def test_montecarlo_writes_a_verified_recording(tmp_path: Path):
    f = tmp_path / "mc.toml"
    f.write_text('# tiny Monte Carlo\nname = "tiny_mc"\nduration_s = 0.3\n'
                 "[monte_carlo]\nruns = 5\nseed = 11\n[monte_carlo.dispersions]\n"
                 "m0_scale = { mean = 1.0, sigma = 0.0666667, low = 0.8, high = 1.2 }\n")
    out = tmp_path / "mc"
    assert main(["montecarlo", str(f), "--controller", "ladrc", "--out", str(out)]) == 0
    ents = verify(out / "tiny_mc-mc-reduced.rrd")
    assert {"/montecarlo/summary", "/montecarlo/av_deg/ladrc",
            "/pitch/theta/ladrc/nominal"} <= ents


def test_a_run_interrupted_in_flight_keeps_a_verified_recording_of_it(tmp_path: Path, capsys,
                                                                     monkeypatch):
    """Ctrl-C after the first 0.5 s of a flight were streamed: the recording of them is
    finished, kept and said (a failure before any flight leaves none: test_third_party)."""
    from asv_jsbsim.errors import EXIT_INTERRUPTED
    from asv_jsbsim.output.telemetry.runlog import RunLog

    real = RunLog.on_chunk

    def interrupt(self, result, k0, k1):
        real(self, result, k0, k1)
        if k1 >= 500:
            raise KeyboardInterrupt

    monkeypatch.setattr(RunLog, "on_chunk", interrupt)
    out = tmp_path / "run"
    assert main(["run", str(_short(tmp_path, 2.0)), "--plant", "reduced", "--out", str(out),
                 "--controller", "ladrc"]) == EXIT_INTERRUPTED
    assert "recording of the flights before the failure is kept" in capsys.readouterr().err
    assert "/pitch/theta/reduced/ladrc" in verify(out / "short-reduced.rrd")
