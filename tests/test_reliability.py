"""Every input a user can give ends as one message and exit 2 (or a correct result): a corpus
of malformed scenario files and bad command lines, a property-based fuzz of scenario documents,
output folders that are locked and never escaped, files that are complete under their final
names after a SIGKILL, and pool workers that end with their parent.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
import tomllib
import uuid
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asv_jsbsim.cli import main

HERE = Path(__file__).resolve().parent
CORPUS = sorted((HERE / "corpus" / "scenarios").glob("*.toml"))
TINY = 'name = "tiny"\nduration_s = 0.2\n'


def _expect(path: Path) -> str:
    return path.read_text(encoding="utf-8").splitlines()[0].removeprefix("# expect: ")


def _cli(args: list[str], capsys) -> tuple[int, str, str]:
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out, err
    return rc, out, err


# -- malformed scenario files ------------------------------------------------------------------
def test_the_corpus_is_large_enough():
    assert len(CORPUS) >= 100


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_malformed_scenario_is_one_message_and_exit_2(path: Path, tmp_path: Path, capsys):
    fragment = _expect(path)
    rc, _, err = _cli(["check", path], capsys)
    assert rc == 2 and fragment in err, err
    rc, _, err = _cli(["run", path, "--plant", "reduced", "--out", tmp_path / "o",
                       "--rerun", "off"], capsys)
    assert rc == 2 and fragment in err, err
    assert not (tmp_path / "o").exists()  # a failed start leaves no folder behind


def test_huge_and_binary_files(tmp_path: Path, capsys):
    big = tmp_path / "big.toml"
    big.write_text('name = "big"\ndescription = "' + "x" * 2_000_000 + '"\n')
    rc, _, err = _cli(["check", big], capsys)
    assert rc == 2 and "larger than" in err
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\x00\xff\xfe" * 100)
    rc, _, err = _cli(["check", binary], capsys)
    assert rc == 2 and "cannot read" in err
    rc, _, err = _cli(["check", tmp_path], capsys)
    assert rc == 2 and "folder" in err


def test_check_reports_every_bad_file(tmp_path: Path, capsys):
    good = tmp_path / "good.toml"
    good.write_text(TINY)
    rc, out, err = _cli(["check", CORPUS[0], good, CORPUS[1], tmp_path / "missing.toml"],
                        capsys)
    assert rc == 2 and "good.toml: ok" in out
    assert err.count("error:") == 3 and "3 of 4 file(s) invalid" in err


# -- bad command lines -------------------------------------------------------------------------
def _setup(tmp: Path) -> dict[str, Path]:
    """Files the bad command lines refer to."""
    (tmp / "tiny.toml").write_text(TINY)
    (tmp / "a_file").write_text("x")
    (tmp / "a_dir").mkdir()
    (tmp / "done").mkdir()
    (tmp / "done" / "metrics.json").write_text("{}")
    (tmp / "existing.json").write_text("{}")
    mc_dir = tmp / "mc_dir"
    (mc_dir / "results.jsonl").mkdir(parents=True)
    bad_rows = tmp / "bad_rows"
    bad_rows.mkdir()
    (bad_rows / "results.jsonl").write_text(
        json.dumps({"header": {"format": "asv-jsbsim-montecarlo/1"}}) + "\n"
        + json.dumps({"run": "zero", "controller": 1, "status": "ok", "metrics": {}}) + "\n")
    no_metrics = tmp / "no_metrics"  # a hand-edited row: ok, but its metrics are gone
    no_metrics.mkdir()
    (no_metrics / "results.jsonl").write_text(
        json.dumps({"header": {"format": "asv-jsbsim-montecarlo/1"}}) + "\n"
        + json.dumps({"run": 0, "controller": "ladrc", "status": "ok", "metrics": None}) + "\n")
    (tmp / "old.rrd").write_bytes(b"an earlier recording")
    return {"no_metrics": no_metrics, "rrd": tmp / "old.rrd", "tiny": tmp / "tiny.toml",
            "file": tmp / "a_file", "dir": tmp / "a_dir", "done": tmp / "done",
            "json": tmp / "existing.json", "mc_dir": mc_dir, "bad_rows": bad_rows}


#: (arguments, fragment of the message); {tiny} etc. are replaced by _setup's paths.
BAD_LINES: list[tuple[list[str], str]] = [
    (["frobnicate"], "invalid choice"),
    ([], "required"),
    (["run"], "required"),
    (["run", "no_such_scenario"], "no shipped scenario of that name"),
    (["run", "{dir}"], "folder"),
    (["run", "{tiny}", "--plant", "xplane"], "invalid choice"),
    (["run", "{tiny}", "--controller", "pid"], "no controller pid"),
    (["run", "{tiny}", "--out", ""], "must not be empty"),
    (["run", "{tiny}", "--out", "{file}/sub"], "is not a folder"),
    (["run", "{tiny}", "--out", "/proc/asv_test"], "/proc"),
    (["run", "{tiny}", "--out", "/sys/asv_test"], "/sys"),
    (["run", "{tiny}", "--out", "{done}"], "--overwrite"),
    (["run", "{tiny}", "--rerun", "bogus"], "unknown Rerun mode"),
    (["run", "{tiny}", "--rerun", "save=x.txt"], "must end in .rrd"),
    (["run", "{tiny}", "--rerun", "save=/proc/x.rrd"], "/proc"),
    (["run", "{tiny}", "--rerun", "save={dir}"], "must end in .rrd"),
    (["run", "{tiny}", "--rerun", "serve=localhost:99999"], "1..65535"),
    (["run", "{tiny}", "--rerun", "serve=:9090:9090"], "must differ"),
    (["run", "{tiny}", "--rerun", "connect=ftp://x/proxy"], "viewer URL"),
    (["run", "{tiny}", "--rerun", "spawn=now"], "takes no value"),
    (["run", "{tiny}", "--rerun", ""], "empty Rerun mode"),
    (["run", "{tiny}", "--timeseries", "xml"], "invalid choice"),
    (["--aircraft-root", "/no/such/root", "run", "{tiny}"], "no aircraft/ folder"),
    (["--aircraft-root", "{file}", "run", "{tiny}"], "no aircraft/ folder"),
    (["montecarlo", "{tiny}", "--runs", "0"], "--runs"),
    (["montecarlo", "{tiny}", "--runs", "-5"], "--runs"),
    (["montecarlo", "{tiny}", "--runs", "many"], "invalid int value"),
    (["montecarlo", "{tiny}", "--workers", "0"], "--workers"),
    (["montecarlo", "{tiny}", "--seed", "-1"], "--seed"),
    (["montecarlo", "{tiny}", "--chunk", "0"], "--chunk"),
    (["montecarlo", "{tiny}", "--max-failed", "2"], "--max-failed"),
    (["montecarlo", "{tiny}", "--scheduler", "not a url"], "--scheduler"),
    (["montecarlo", "{tiny}", "--resume", "--overwrite"], "not allowed with"),
    (["montecarlo", "{tiny}", "--resume", "--out", "{mc_dir}"], "is a folder"),
    (["montecarlo", "{tiny}", "--resume", "--out", "{bad_rows}"], "not a Monte Carlo result"),
    (["montecarlo", "{tiny}", "--resume", "--out", "{no_metrics}"], "must have its metrics"),
    (["run", "{tiny}", "--rerun", "save={rrd}"], "the file exists; use --overwrite"),
    (["montecarlo", "{tiny}", "--controller", "nope"], "no controller nope"),
    (["montecarlo", "{tiny}", "--plant", "both"], "invalid choice"),
    (["validate", "--scenario", "no_such.toml"], "no such file"),
    (["validate", "--scenario", "{tiny}", "--configuration", "nope"], "unknown configuration"),
    (["validate", "--scenario", "{tiny}", "--controller", "nope"], "no controller nope"),
    (["validate", "--scenario", "{tiny}", "--jsbsim-dt", "0"], "--jsbsim-dt"),
    (["validate", "--scenario", "{tiny}", "--jsbsim-dt", "-1"], "--jsbsim-dt"),
    (["validate", "--scenario", "{tiny}", "--jsbsim-dt", "3e-4"], "--jsbsim-dt"),
    (["validate", "--scenario", "{tiny}", "--jsbsim-dt", "1e-9"], "--jsbsim-dt"),
    (["validate", "--scenario", "{tiny}", "--out", "{file}"], "is not a folder"),
    (["robustness", "--runs", "0"], "--runs"),
    (["robustness", "--duration", "0"], "--duration"),
    (["robustness", "--duration", "1000"], "--duration"),
    (["robustness", "--json", "{dir}"], "is a folder"),
    (["robustness", "--json", "{json}"], "exists"),
    (["robustness", str(CORPUS[0])], "not valid TOML"),
    (["bench", "--only", "nonsense"], "invalid choice"),
    (["bench", "--json", "{dir}"], "is a folder"),
    (["bench", "--json", "{json}"], "exists"),
    (["schema", "-o", "{dir}"], "is a folder"),
    (["schema", "-o", "{json}"], "exists"),
    (["init", "../escape"], "not a path"),
    (["init", "x", "--from", "no_such_scenario"], "no shipped scenario"),
    (["tune", "case1_nominal", "--rho-inf", "5", "--omega-c", "10"], "rho_inf < rho0 = 1.5"),
    (["init", "x", "-o", "{json}"], "exists"),
    (["reproduce", "--plant", "nope"], "invalid choice"),
    (["reproduce", "--out", "{file}"], "is not a folder"),
    (["check"], "required"),
    (["run", "{tiny}", "--loop", "jsbsim"], "needs the JSBSim plant"),
    (["montecarlo", "{tiny}", "--plant", "reduced", "--loop", "jsbsim"], "needs the JSBSim"),
    (["compare", "{json}", "{json}", "--max-rows", "-1"], "--max-rows -1"),
    (["validate", "--scenario", "{tiny}", "--integrators", "0,1"], "each is 1-5"),
]


def test_enough_bad_command_lines():
    assert len(BAD_LINES) >= 50


@pytest.mark.parametrize("args, fragment", BAD_LINES,
                         ids=[" ".join(a)[:60] or "(none)" for a, _ in BAD_LINES])
def test_bad_command_line_is_one_message_and_exit_2(args, fragment, tmp_path: Path, capsys,
                                                     monkeypatch):
    paths = _setup(tmp_path)
    monkeypatch.chdir(tmp_path)
    real = [a.format(**paths) if "{" in a else a for a in args]
    rc, _, err = _cli(real, capsys)
    assert rc == 2 and fragment in err, err


# -- nothing outside the output folder -----------------------------------------------------------
def _files(root: Path) -> set[Path]:
    return {p for p in root.rglob("*") if p.is_file()}


def test_run_writes_only_into_out(tmp_path: Path, capsys, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    (work / "s.toml").write_text(TINY)
    monkeypatch.chdir(work)
    before = _files(tmp_path)
    rc, _, _ = _cli(["run", "s.toml", "--plant", "reduced", "--rerun", "save"], capsys)
    assert rc == 0
    new = _files(tmp_path) - before
    assert new and all(p.is_relative_to(work / "out" / "tiny-reduced") for p in new), new


# -- property-based: random documents never crash, hang or escape ------------------------------
_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["../x", "/tmp/x", "a b", "asv", "reduced", "jsbsim", "step", "euler"]))
_SCALARS = {
    "duration_s": st.one_of(st.floats(0.001, 0.3), _VALUES),
    "sample_period_s": st.one_of(st.sampled_from([1e-3, 2e-3, 0.01]), _VALUES),
    "name": st.one_of(st.sampled_from(["fz", "fz.1", "f-z"]), _VALUES),
    "description": _VALUES,
}
_TABLES = {
    "plant": st.fixed_dictionaries({}, optional={
        "kind": st.one_of(st.just("reduced"), _VALUES), "aircraft": _VALUES,
        "altitude_m": _VALUES, "speed_mps": _VALUES, "actuator": _VALUES,
        "jsbsim_dt_s": _VALUES, "operating_point": _VALUES}),
    "command": st.fixed_dictionaries({"kind": st.sampled_from(
        ["step", "doublet", "ramp", "sine", "piecewise", "zigzag"])}, optional={
        "amplitude_deg": _VALUES, "start_s": _VALUES, "width_s": _VALUES,
        "times_s": st.lists(_VALUES, max_size=3), "values_deg": st.lists(_VALUES, max_size=3)}),
    "sensor": st.fixed_dictionaries({}, optional={
        "noise_std_deg": _VALUES, "bias_deg": _VALUES, "delay_samples": _VALUES}),
    "perturbations": st.dictionaries(st.sampled_from(
        ["jz_scale", "rho_scale", "m0_scale", "gust_vertical_mps", "bogus"]), _VALUES,
        max_size=3),
    "controllers": st.dictionaries(st.sampled_from(["c", "ladrc", "X", "provenance"]),
                                   st.fixed_dictionaries({"kind": st.sampled_from(
                                       ["ladrc", "ladrc_ppc", "pid"])}, optional={
                                       "omega_o": _VALUES, "omega_c": _VALUES,
                                       "rho0": _VALUES, "leso": _VALUES}), max_size=2),
}


def _toml(v) -> str | None:
    """A TOML value (None: leave the key out; NaN/inf as TOML's nan/inf)."""
    if v is None:
        return None
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if v != v else ("inf" if v > 0 else "-inf") if abs(v) == float("inf") \
            else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        items = [_toml(x) for x in v]
        return "[" + ", ".join(x for x in items if x is not None) + "]"
    raise TypeError(v)


def _document(scalars: dict, tables: dict) -> str:
    lines = [f"{k} = {t}" for k, v in scalars.items() if (t := _toml(v)) is not None]
    for name, table in tables.items():
        if name == "controllers":
            for c, body in table.items():
                lines.append(f"[controllers.{c}]")
                lines += [f"{k} = {t}" for k, v in body.items() if (t := _toml(v)) is not None]
            continue
        lines.append(f"[{name}]")
        lines += [f"{k} = {t}" for k, v in table.items() if (t := _toml(v)) is not None]
    return "\n".join(lines) + "\n"


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture,
                                 HealthCheck.too_slow])
@given(scalars=st.fixed_dictionaries({}, optional=_SCALARS),
       tables=st.fixed_dictionaries({}, optional=_TABLES))
def test_random_scenarios_never_crash_hang_or_escape(scalars, tables, tmp_path_factory, capsys):
    root = tmp_path_factory.mktemp("fuzz")
    work = root / "work"
    work.mkdir()
    doc = work / "s.toml"
    doc.write_text(_document(scalars, tables), encoding="utf-8")
    before = _files(root)
    signal.signal(signal.SIGALRM, lambda *a: (_ for _ in ()).throw(TimeoutError("hang")))
    signal.alarm(60)
    try:
        rc_check, _, _ = _cli(["check", doc], capsys)
        assert rc_check in (0, 2)
        rc, _, _ = _cli(["run", doc, "--plant", "reduced", "--out", work / "out",
                         "--rerun", "off"], capsys)
    finally:
        signal.alarm(0)
    assert rc in ((0, 1) if rc_check == 0 else (2,)), (rc_check, rc, doc.read_text())
    new = _files(root) - before
    assert all(p.is_relative_to(work / "out") for p in new), new


# -- locks, kills and workers (subprocesses) ----------------------------------------------------
def _cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "asv_jsbsim", *args]


def _env(**extra: str) -> dict[str, str]:
    return {**os.environ, "MPLBACKEND": "Agg", **extra}


def _mc_scenario(tmp: Path, runs: int = 4000) -> Path:
    f = tmp / "mc.toml"
    f.write_text('name = "lockmc"\nduration_s = 1.0\n[monte_carlo]\n'
                 f'runs = {runs}\n[monte_carlo.dispersions]\n'
                 'm0_scale = { mean = 1.0, sigma = 0.05, low = 0.8, high = 1.2 }\n')
    return f


def _wait_for(cond, timeout: float = 60.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.05)
    return False


def test_a_second_writer_of_an_output_folder_fails_fast(tmp_path: Path):
    sc, out = _mc_scenario(tmp_path), tmp_path / "out"
    first = subprocess.Popen(_cmd("-q", "montecarlo", str(sc), "--chunk", "50", "--out",
                                  str(out), "--rerun", "off"), env=_env(),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: (out / "results.jsonl").exists())
        t0 = time.monotonic()
        for extra in (["--overwrite", "--seed", "3"], ["--resume"]):
            second = subprocess.run(_cmd("montecarlo", str(sc), "--out", str(out),
                                         "--rerun", "off", *extra), env=_env(),
                                    capture_output=True, text=True, timeout=120)
            assert second.returncode == 2, second.stderr
            assert "in use by pid" in second.stderr and str(first.pid) in second.stderr
        assert time.monotonic() - t0 < 60  # fast: no study was started
        assert first.poll() is None  # the first is not disturbed
    finally:
        first.kill()
        first.wait()
    # the holder is dead: the folder is free again, and --resume finishes the study
    done = subprocess.run(_cmd("-q", "montecarlo", str(sc), "--out", str(out), "--resume",
                               "--runs", "60", "--rerun", "off"), env=_env(),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr


def _complete(path: Path) -> bool:
    """A file under its final name is whole: JSON/Parquet/PNG/CSV parse to the end."""
    if path.suffix == ".json":
        json.loads(path.read_text())
    elif path.suffix == ".parquet":
        import pyarrow.parquet as pq

        pq.read_table(path)
    elif path.suffix == ".png":
        assert path.read_bytes().endswith(b"IEND\xaeB`\x82")
    elif path.suffix in (".csv", ".md"):
        assert path.read_bytes().endswith(b"\n")
    elif path.suffix == ".jsonl":  # a journal: only its last line may be torn (resume drops it)
        lines = path.read_bytes().split(b"\n")
        for line in lines[:-1]:
            json.loads(line)
    return True


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_sigkill_at_a_random_time_leaves_no_truncated_file(tmp_path: Path, seed: int):
    rng = random.Random(seed)
    (tmp_path / "run.toml").write_text('name = "killrun"\nduration_s = 3.0\n')
    for args in (["run", str(tmp_path / "run.toml"), "--plant", "reduced", "--timeseries",
                  "both"],
                 ["montecarlo", str(_mc_scenario(tmp_path, runs=600)), "--chunk", "20"]):
        out = tmp_path / f"out-{args[0]}"
        p = subprocess.Popen(_cmd("-q", *args, "--out", str(out), "--rerun", "off"),
                             env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(1.0, 6.0))
        p.send_signal(signal.SIGKILL)
        p.wait()
        for f in out.rglob("*") if out.exists() else []:
            if f.is_file() and not f.name.startswith("."):
                assert _complete(f), f


def _marked(marker: str) -> list[int]:
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if marker.encode() in (d / "environ").read_bytes():
                pids.append(int(d.name))
        except OSError:
            continue
    return pids


@pytest.mark.jsbsim
@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs /proc")
def test_pool_workers_end_with_a_killed_parent(tmp_path: Path):
    marker = f"ASV_TEST_MARK={uuid.uuid4()}"
    key, value = marker.split("=")
    p = subprocess.Popen(_cmd("-q", "montecarlo", str(_mc_scenario(tmp_path, runs=400)),
                              "--plant", "jsbsim", "--workers", "2", "--out",
                              str(tmp_path / "o"), "--rerun", "off"), env=_env(**{key: value}),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        # parent, resource tracker, forkserver and the two workers
        assert _wait_for(lambda: len(_marked(marker)) >= 5, timeout=180)
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    assert _wait_for(lambda: not _marked(marker), timeout=15), _marked(marker)


def test_the_corpus_files_are_what_the_generator_writes():
    """tests/corpus/make_corpus.py regenerates the corpus; the files match it."""
    sys.path.insert(0, str(HERE / "corpus"))
    try:
        import make_corpus
    finally:
        sys.path.pop(0)
    assert len(make_corpus.CASES) == len(CORPUS)
    for path, (slug, fragment, _) in zip(CORPUS, make_corpus.CASES, strict=True):
        assert path.stem.endswith(slug) and _expect(path) == fragment
    for path in CORPUS[:20]:  # each file also parses as TOML or is meant not to
        text = path.read_text()
        if "not valid TOML" not in text.splitlines()[0] and "nested" not in text \
                and "levels deep" not in text:
            tomllib.loads(text)


def test_overwrite_removes_the_earlier_results_and_nothing_else(tmp_path: Path, capsys):
    """--overwrite replaces the previous command's files: a run with three controllers, then
    one with a single controller and CSV time series leaves only the second run's files (and
    a file of the user's in the folder stays)."""
    (tmp_path / "s.toml").write_text(TINY)
    out = tmp_path / "out"
    args = ["run", str(tmp_path / "s.toml"), "--plant", "reduced", "--out", str(out),
            "--rerun", "off"]
    assert _cli(args, capsys)[0] == 0
    first = {p.name for p in out.iterdir()}
    assert "timeseries.parquet" in first and ".asv-jsbsim-files" in first
    (out / "notes.txt").write_text("mine")
    assert _cli([*args, "--overwrite", "--controller", "ladrc", "--timeseries", "csv"],
                capsys)[0] == 0
    second = {p.name for p in out.iterdir()}
    assert "timeseries.parquet" not in second and "notes.txt" in second
    assert {n for n in second if n.startswith("timeseries")} == {"timeseries_ladrc.csv"}
    listed = set((out / ".asv-jsbsim-files").read_text().split())
    assert listed == second - {"notes.txt", ".asv-jsbsim-files"}


def test_a_failed_start_removes_every_folder_it_created(tmp_path: Path):
    from asv_jsbsim.files import output_folder

    with pytest.raises(RuntimeError), output_folder(tmp_path / "a" / "b" / "c"):
        raise RuntimeError("the flight failed before writing anything")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "mine").mkdir()  # a folder the user had is kept
    with pytest.raises(RuntimeError), output_folder(tmp_path / "mine" / "x"):
        raise RuntimeError
    assert [p.name for p in tmp_path.iterdir()] == ["mine"] and not any(
        (tmp_path / "mine").iterdir())


def test_the_next_command_removes_only_the_temporary_files_a_killed_one_journaled(tmp_path):
    """A command killed while writing leaves a hidden ``.partial`` file; the next command in the
    folder removes that one — and neither a user's own ``.partial`` file nor the temporary
    file of another command writing a folder nested inside (a nested live recording was once
    deleted that way)."""
    import sys

    from asv_jsbsim.files import PARTIALS_FILE, output_folder

    out = tmp_path / "out"
    killed = subprocess.run([sys.executable, "-c", (
        "import os, sys\n"
        "from pathlib import Path\n"
        "from asv_jsbsim.files import atomic_path, output_folder\n"
        "out = Path(sys.argv[1])\n"
        "with output_folder(out), atomic_path(out / 'sub' / 'metrics.json') as tmp:\n"
        "    tmp.write_text('{')\n"
        "    print(tmp)\n"
        "    os._exit(9)  # as a SIGKILL: no clean-up\n"), str(out)],
        capture_output=True, text=True, timeout=60)
    assert killed.returncode == 9, killed.stderr
    left = Path(killed.stdout.strip())
    assert left.is_file() and left.parent == out / "sub" and (out / PARTIALS_FILE).is_file()
    user = out / "data" / ".download.partial"
    nested = out / "inner" / ".run.rrd.123.partial"  # journaled in its own folder's journal
    for f in (user, nested):
        f.parent.mkdir(parents=True)
        f.write_text("keep")
    (out / "inner" / PARTIALS_FILE).write_text(".run.rrd.123.partial\n")
    with output_folder(out):
        assert not left.exists()
    assert user.read_text() == nested.read_text() == "keep"
    assert not (out / PARTIALS_FILE).exists()


def test_a_symbolic_link_inside_the_output_folder_is_never_written_through(tmp_path):
    """A subfolder of --out replaced by a link to another folder: writing into it is refused
    (exit 2 from a command), and --overwrite does not delete the files it points to."""
    from asv_jsbsim.errors import UsageError
    from asv_jsbsim.files import output_folder, write_text

    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    with output_folder(out):
        write_text(out / "case1" / "reduced" / "pitch.png", "result")
        write_text(out / "metrics.json", "{}")
    elsewhere.mkdir()
    (elsewhere / "pitch.png").write_text("important")
    for f in (out / "case1" / "reduced").iterdir():
        f.unlink()
    (out / "case1" / "reduced").rmdir()
    (out / "case1" / "reduced").symlink_to(elsewhere)
    with pytest.raises(UsageError, match="symbolic link"), output_folder(out, overwrite=True):
        assert not (out / "metrics.json").exists()  # the earlier result, replaced
        write_text(out / "case1" / "reduced" / "pitch.png", "new")
    assert sorted(f.name for f in elsewhere.iterdir()) == ["pitch.png"]
    assert (elsewhere / "pitch.png").read_text() == "important"
    # the CLI: a clear message and exit 2
    r = subprocess.run(_cmd("reproduce", "--plant", "reduced", "--out", str(out), "--rerun",
                            "off", "--timeseries", "off", "--overwrite"),
                       env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "symbolic link" in r.stderr and "Traceback" not in r.stderr
    assert (elsewhere / "pitch.png").read_text() == "important"


# -- the Python API: a wrong argument is an AsvError naming it, never a silent wrong run ------
def _api_cases():
    import numpy as np

    from asv_jsbsim.control.controllers import LADRC, LADRCPPC
    from asv_jsbsim.plants.jsbsim.plant import JSBSimPlant
    from asv_jsbsim.plants.reduced import FlightCondition
    from asv_jsbsim.scenario.build import PlantOptions

    nan = float("nan")
    return [
        ("LADRC('x')", lambda: LADRC("x"), "b0"),
        ("LADRC(None)", lambda: LADRC(None), "b0"),
        ("omega_c='10'", lambda: LADRC(-50.0, omega_c="10"), "omega_c"),
        ("omega_c=True", lambda: LADRC(-50.0, omega_c=True), "omega_c"),
        ("rho0=inf", lambda: LADRCPPC(-50.0, rho0=float("inf")), "rho0"),
        ("step_threshold=nan", lambda: LADRCPPC(-50.0, step_threshold=nan), "step_threshold"),
        ("step_threshold<0", lambda: LADRCPPC(-50.0, step_threshold=-1.0), "step_threshold"),
        ("speed<0", lambda: FlightCondition(12_000.0, -1000.0), "speed"),
        ("h=0", lambda: JSBSimPlant(h=0), "h = 0"),
        ("h<0", lambda: JSBSimPlant(h=-1e-3), "h = -0.001"),
        ("dt=nan", lambda: JSBSimPlant(dt=nan), "dt = nan"),
        ("limit=nan", lambda: JSBSimPlant(elevator_limit_deg=nan), "elevator_limit_deg"),
        ("rate=0", lambda: JSBSimPlant(elevator_rate_limit_deg_s=0.0), "elevator_rate"),
        ("integrators", lambda: JSBSimPlant(integrators=(99, 99)), "integrators"),
        ("ablation", lambda: JSBSimPlant(ablation={"bogus": 1.0}), "ablation switch 'bogus'"),
        ("after trim", lambda: JSBSimPlant(ablation_after_trim={"bogus/x": 1.0}), "bogus/x"),
        ("perturbation", lambda: JSBSimPlant(perturbations={"rho_scale": nan}), "rho_scale"),
        ("delay<0", lambda: PlantOptions(input_delay_samples=-1), "input_delay_samples"),
        ("substeps=0", lambda: PlantOptions(input_delay_s=0.002, delay_substeps=0),
         "delay_substeps"),
        ("delay=nan", lambda: PlantOptions(input_delay_s=np.array([0.0, nan])), "input_delay_s"),
    ]


@pytest.mark.parametrize("what, call, fragment", _api_cases(), ids=[c[0] for c in _api_cases()])
def test_a_wrong_api_argument_is_an_asv_error_naming_it(what, call, fragment):
    from asv_jsbsim.errors import AsvError

    with pytest.raises(AsvError) as err:
        call()
    assert fragment in str(err.value)


def test_a_metrics_only_run_refuses_exports_and_names_its_channels(tmp_path):
    """record=False keeps no time series: an export or a plot says so (it wrote files with
    only t_s); an unknown channel lists the recorded ones."""
    from asv_jsbsim.errors import ConfigurationError
    from asv_jsbsim.scenario.build import run_scenario
    from asv_jsbsim.scenario.load import find_scenario, load_scenario

    sc = load_scenario(find_scenario("case1_nominal")).model_copy(update={"duration_s": 0.05})
    bare = next(iter(run_scenario(sc, plant="reduced", record=False).results.values()))
    for call in (lambda: bare.write_csv(tmp_path / "x.csv"), lambda: bare.channel("theta"),
                 lambda: bare.write_parquet(tmp_path / "x.parquet"),
                 lambda: bare.plot(tmp_path / "fig")):
        with pytest.raises(ConfigurationError, match="record=False"):
            call()
    assert not list(tmp_path.iterdir())
    full = next(iter(run_scenario(sc, plant="reduced").results.values()))
    with pytest.raises(ConfigurationError, match=r"no channel 'bogus'.*theta"):
        full.channel("bogus")


def test_sigterm_unwinds_like_ctrl_c_and_a_killed_commands_files_are_listed(tmp_path: Path):
    """`kill`/`timeout` send SIGTERM: the command cleans up as for Ctrl-C (its temporary
    aircraft copy is removed) and exits 143 with one line. A file written before a SIGKILL is
    in the folder's list at once, so --overwrite removes it (it stayed beside new results)."""
    import glob
    import tempfile

    sc = tmp_path / "long.toml"
    sc.write_text('name = "long"\nduration_s = 120.0\n[plant]\nkind = "jsbsim"\nloop = "jsbsim"\n'
                  '[command]\nkind = "sine"\n[controllers.ladrc_ppc]\nkind = "ladrc_ppc"\n')
    before = set(glob.glob(os.path.join(tempfile.gettempdir(), "asv-ladrc-*")))
    p = subprocess.Popen(_cmd("-q", "run", str(sc), "--out", str(tmp_path / "o"), "--rerun",
                              "off"), env=_env(), stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    time.sleep(4.0)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143 and "terminated (SIGTERM)" in err and "Traceback" not in err
    assert set(glob.glob(os.path.join(tempfile.gettempdir(), "asv-ladrc-*"))) <= before

    out = tmp_path / "k"
    killed = subprocess.run([sys.executable, "-c", (
        "import os, sys\n"
        "from pathlib import Path\n"
        "from asv_jsbsim.files import output_folder, write_text\n"
        "out = Path(sys.argv[1])\n"
        "with output_folder(out):\n"
        "    write_text(out / 'timeseries_a.csv', 't_s\\n0\\n')\n"
        "    write_text(out / 'metrics.json', '{}')\n"
        "    os._exit(9)  # as a SIGKILL\n"), str(out)], capture_output=True, text=True,
        timeout=60)
    assert killed.returncode == 9, killed.stderr
    from asv_jsbsim.files import output_folder, write_text

    with output_folder(out, overwrite=True):
        write_text(out / "metrics.json", "{}")
    assert sorted(f.name for f in out.iterdir()) == [".asv-jsbsim-files", "metrics.json"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_killed_export_run_leaves_no_csv_under_its_final_name(tmp_path: Path):
    """The stock CLI writes the CSV under a journaled temporary name (--outputlogfile),
    renamed when it has finished: a SIGKILLed ``export --run`` leaves no truncated CSV where a
    reader would take it for a result, its stock child dies with it, and the next command in
    the folder removes the temporary file."""
    fake = tmp_path / "jsbsim"
    fake.write_text('#!/bin/sh\nfor a; do case "$a" in --outputlogfile=*) f="${a#*=}";; '
                    'esac; done\necho $$ > "$0.pid"\nprintf "Time,x\\n0,1\\n" > "$f"\n'
                    "exec sleep 60\n")
    fake.chmod(0o755)
    out = tmp_path / "ex"
    p = subprocess.Popen(_cmd("-q", "export", "case1_nominal", "--out", str(out), "--run",
                              "--jsbsim", str(fake)), env=_env(),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: list(out.glob(".case1_nominal.csv.*.partial")), 120)
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    child = int((tmp_path / "jsbsim.pid").read_text())
    assert _wait_for(lambda: not Path(f"/proc/{child}").exists()
                     or "zombie" in Path(f"/proc/{child}/status").read_text().lower(), 15)
    assert not (out / "case1_nominal.csv").exists()
    r = subprocess.run(_cmd("-q", "export", "case1_nominal", "--out", str(out), "--overwrite"),
                       env=_env(), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert not [f for f in out.rglob("*") if f.name.endswith(".partial")]


@pytest.mark.jsbsim
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_pool_study_stopped_as_timeout_stops_it_exits_cleanly(tmp_path: Path, sig):
    """`timeout` signals the command and then its whole process group (workers, forkserver):
    a 2-worker JSBSim study exits 143 (SIGTERM) or 130 (Ctrl-C) with the --resume hint, no
    traceback from the pool's threads, no hang, and the kept rows resume."""
    out = tmp_path / "o"
    args = ("-q", "montecarlo", "case3_montecarlo", "--plant", "jsbsim", "--runs", "60",
            "--workers", "2", "--out", str(out), "--rerun", "off")
    p = subprocess.Popen(_cmd(*args), env=_env(), stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        results = out / "results.jsonl"
        assert _wait_for(lambda: results.exists() and results.read_text().count("\n") >= 4, 120)
        os.kill(p.pid, sig)
        os.killpg(p.pid, sig)  # the group: the study's own processes too, as timeout does
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    want, how = (143, "terminated (SIGTERM)") if sig == signal.SIGTERM else (130, "interrupted")
    assert p.returncode == want, err
    assert f"montecarlo: {how}:" in err and "--resume" in err
    assert "Traceback" not in err and "Exception in thread" not in err, err
    r = subprocess.run(_cmd(*args, "--resume"), env=_env(), capture_output=True, text=True,
                       timeout=300)
    assert r.returncode in (0, 1), r.stderr
    rows = [json.loads(line) for line in results.read_text().splitlines()[1:]]
    keys = {(r["run"], r["controller"]) for r in rows}
    runs, ctrls = {r["run"] for r in rows}, {r["controller"] for r in rows}
    assert len(keys) == len(rows) == 60 * len(ctrls) and runs == set(range(60))  # all, once


def test_an_unwritable_folder_is_reported_with_the_file_asked_for(tmp_path, monkeypatch):
    """The temporary file beside it cannot be made: the error names the file the user asked
    for, not the hidden temporary name."""
    import tempfile

    from asv_jsbsim.files import write_text

    def refuse(*a, dir=None, **k):
        raise PermissionError(13, "Permission denied", f"{dir}/.foo.toml.x1y2.partial")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(PermissionError) as err:
        write_text(tmp_path / "ro" / "foo.toml", "x")
    assert err.value.filename == str(tmp_path / "ro" / "foo.toml")
