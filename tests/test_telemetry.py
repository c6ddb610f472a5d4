"""Rerun telemetry: modes, round trips through .rrd files, blueprint, headless and serve sinks."""

from __future__ import annotations

import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
import warnings
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from rerun.chunk import RrdReader

import asv_jsbsim.output.telemetry as tm
from asv_jsbsim.control.controllers import LADRC, LADRCPPC
from asv_jsbsim.output.telemetry import RerunMode, Telemetry, parse_rerun_mode
from asv_jsbsim.plants.base import Sample
from asv_jsbsim.sim.commands import Step
from asv_jsbsim.sim.loop import RunResult, simulate


@pytest.fixture(autouse=True)
def _strict():
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(False)


class StubPlant:
    """ẍ = −4x − ẋ + b·u (explicit Euler), a stand-in for the reduced model."""

    def __init__(self, h: float = 1e-3, b: float = -10.0) -> None:
        self.h, self.n_runs, self.b0 = h, 1, b

    def reset(self) -> Sample:
        self.x, self.v, self.u = np.zeros(1), np.zeros(1), np.zeros(1)
        return self._sample()

    def step(self, u) -> Sample:
        self.u = np.broadcast_to(np.asarray(u, float), (1,)).copy()
        f = -4.0 * self.x - self.v
        self.x, self.v = self.x + self.h * self.v, self.v + self.h * (f + self.b0 * self.u)
        return self._sample()

    def _sample(self) -> Sample:
        return Sample(t=0.0, theta=self.x.copy(), q=self.v.copy(), alpha=self.x + 2.0,
                      u_applied=self.u.copy(),
                      extras={"f_true": -4.0 * self.x - self.v, "psi_deg": np.full(1, 90.0),
                              "speed_mps": np.full(1, 1000.0)})

    def set_perturbation(self, name: str, value) -> None:
        pass

    def describe(self) -> dict:
        return {"plant": "stub", "h_s": self.h}


def run_pair(duration: float = 1.0, observers=None) -> list[RunResult]:
    """LADRC and LADRC-PPC on the stub plant; 1.0 s at 250-sample chunks ends on a partial one."""
    out = []
    for ctrl in (LADRC(b0=-10.0), LADRCPPC(b0=-10.0)):
        obs = [observers(ctrl.name)] if observers else []
        out.append(simulate(StubPlant(), ctrl, Step(amplitude_deg=1.0), duration,
                            observers=obs, chunk=300))
    return out


def read_scalars(rrd: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim_time ns, values (N, K)) of one Scalars entity, sorted by time."""
    idx, vals = [], []
    for ch in RrdReader(rrd).stream().filter(content=entity, is_static=False).to_chunks():
        rb = ch.to_record_batch()
        if ch.entity_path == entity and "Scalars:scalars" in rb.schema.names:
            idx.append(rb.column(tm.TIMELINE).cast(pa.int64()).to_numpy())
            vals += rb.column("Scalars:scalars").to_pylist()
    assert idx, f"no data for {entity}"
    i, v = np.concatenate(idx), np.array(vals, float)
    order = np.argsort(i, kind="stable")
    return i[order], v[order]


def entities(rrd: Path) -> set[str]:
    return {ch.entity_path for ch in RrdReader(rrd).stream().to_chunks()}


def static_names(rrd: Path, entity: str) -> list[str]:
    for ch in RrdReader(rrd).stream().filter(content=entity, is_static=True).to_chunks():
        rb = ch.to_record_batch()
        if ch.entity_path == entity and "SeriesLines:names" in rb.schema.names:
            return rb.column("SeriesLines:names").to_pylist()[0]
    return []


def expected(res: RunResult) -> dict[str, np.ndarray]:
    """Entity → values (N, K) of one run logged at every sample (docs/telemetry.md)."""
    c = {k: v[: res.n_done, 0] for k, v in res.channels.items()}
    lab = res.controller

    def cols(*names: str) -> np.ndarray:
        return np.stack([c[n] for n in names], axis=1)

    out = {"/pitch/command": cols("command"), f"/pitch/theta/{lab}": cols("theta"),
           f"/rate/q/{lab}": cols("q"), f"/alpha/{lab}": cols("alpha"),
           f"/elevator/{lab}": cols("u_cmd", "u_applied"), f"/leso/z/{lab}": cols("z1", "z2"),
           f"/leso/f/{lab}": cols("z3", "f_true"), f"/flight/speed/{lab}": cols("speed_mps"),
           f"/attitude/{lab}": cols("psi_deg"), f"/error/{lab}": cols("error")}
    if "rho" in c:
        out[f"/error/{lab}"] = np.stack([c["error"], c["rho"], -c["rho"]], axis=1)
        out[f"/ppc/lambda/{lab}"] = cols("lambda")
    return out


def check_recording(rrd: Path, results: list[RunResult]) -> None:
    """Every entity is there with exactly the run's samples (a recording at every sample)."""
    ents = entities(rrd)
    for res in results:
        t_ns = np.round(res.t[: res.n_done] * 1e9).astype(np.int64)
        for path, values in expected(res).items():
            assert path in ents, path
            t, v = read_scalars(rrd, path)
            np.testing.assert_array_equal(t, t_ns, err_msg=path)
            np.testing.assert_array_equal(v, values, err_msg=path)
        np.testing.assert_allclose(t_ns / 1e9, res.t[: res.n_done], rtol=0, atol=1e-12)
        assert {f"/vehicle/{res.controller}", f"/vehicle/{res.controller}/body"} <= ents
    assert not any("funnel" in e for e in ents)  # ρ is logged once, with the error
    assert "/ppc/lambda/ladrc" not in ents  # PPC only
    assert static_names(rrd, "/pitch/theta/ladrc_ppc") == ["θ ladrc_ppc"]
    assert static_names(rrd, "/error/ladrc_ppc") == ["e ladrc_ppc", "+ρ ladrc_ppc",
                                                     "−ρ ladrc_ppc"]
    (rec,) = RrdReader(rrd).recordings()
    assert rec.application_id == tm.APP_ID
    verify(rrd)


def verify(rrd: Path) -> None:
    """``rerun rrd verify``: every chunk decodes with Rerun's own types, the footer is there."""
    r = subprocess.run([tm.rerun_binary(), "rrd", "verify", str(rrd)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]


def test_observer_stream_roundtrip(tmp_path):
    path = tmp_path / "cmp.rrd"
    with Telemetry(parse_rerun_mode(f"save={path}"), recording_name="cmp", rate_hz=None) as tel:
        results = run_pair(observers=tel.observer)
        for r in results:  # already streamed: nothing is sent twice
            tel.log_result(r, r.controller)
    assert tel.path == path
    assert all(r.n_done == 1000 for r in results)
    check_recording(path, results)


def test_log_result_roundtrip_and_default_path(tmp_path):
    results = run_pair()
    tel = Telemetry(parse_rerun_mode("save"), recording_name="case 1", default_path=tmp_path,
                    rate_hz=None)
    for r in results:
        tel.log_result(r, r.controller)
    path = tel.close()
    assert path == tmp_path / "case_1.rrd"
    check_recording(path, results)


def test_default_rate_keeps_every_bucket_extreme(tmp_path):
    """At the default rate each 10 ms bucket keeps its min and max sample: the transient's
    peaks and edges are in the file at their exact times and values, in far fewer rows."""
    path = tmp_path / "dec.rrd"
    with Telemetry(RerunMode("save", path=path), recording_name="dec") as tel:
        results = run_pair(observers=tel.observer)
    step = round(1 / (tm.DEFAULT_RATE_HZ * 1e-3))
    for res in results:
        lab, n = res.controller, res.n_done
        t_all = np.round(res.t[:n] * 1e9).astype(np.int64)
        for path_, full in expected(res).items():
            t, v = read_scalars(path, path_)
            k = np.searchsorted(t_all, t)
            np.testing.assert_array_equal(t_all[k], t, err_msg=path_)  # exact sample times
            np.testing.assert_array_equal(v, full[k], err_msg=path_)  # and values
            assert k[0] == 0 and k[-1] == n - 1
            if path_.endswith("/command"):
                assert len(k) <= 3  # a step at t = 0, then constant: no repeats
                continue
            f32, kept = full.astype(np.float32), v.astype(np.float32)
            for b in range(0, n, step):  # every bucket's extremes are kept (or, dropped as a
                j0 = max(np.searchsorted(k, b) - 1, 0)  # repeat, equal to a kept neighbour)
                near = kept[j0:np.searchsorted(k, b + step) + 1]
                for c in range(full.shape[1]):
                    assert f32[b:b + step, c].max() in near[:, c], (path_, b)
                    assert f32[b:b + step, c].min() in near[:, c], (path_, b)
        _, theta = read_scalars(path, f"/pitch/theta/{lab}")
        assert len(theta) <= 2 * n / step + 2
    verify(path)


def test_keep_indices_chatter_constants_and_union():
    chatter = np.tile([1.0, -1.0], 50)  # sample-to-sample chatter survives decimation by 4
    k = tm.keep_indices(chatter, 4)
    assert set(chatter[k]) == {1.0, -1.0} and len(k) == 51  # 2 per bucket and the last
    const = np.full(100, 2.5)
    np.testing.assert_array_equal(tm.keep_indices(const, 10), [0, 99])
    two = np.stack([np.arange(20.0), -np.arange(20.0) ** 2], axis=1)
    k = tm.keep_indices(two, 5)
    np.testing.assert_array_equal(k, [0, 4, 5, 9, 10, 14, 15, 19])  # both series' extremes
    np.testing.assert_array_equal(tm.keep_indices(chatter, 1), np.arange(100))


def test_attitude_transforms_are_decimated(tmp_path):
    path = tmp_path / "att.rrd"
    with Telemetry(RerunMode("save", path=path), recording_name="att", rate_hz=None) as tel:
        (res,) = run_pair(observers=tel.observer)[:1]
    t, q = [], []
    for ch in RrdReader(path).stream().filter(content="/vehicle/ladrc").to_chunks():
        rb = ch.to_record_batch()
        if ch.entity_path == "/vehicle/ladrc" and "Transform3D:quaternion" in rb.schema.names:
            t.append(rb.column(tm.TIMELINE).cast(pa.int64()).to_numpy())
            q += rb.column("Transform3D:quaternion").to_pylist()
    t_all = np.concatenate(t)
    order = np.argsort(t_all)
    step = round(1 / (tm.ATTITUDE_RATE_HZ * res.h))
    ks = np.append(np.arange(0, 1000, step), 999)  # and the last sample
    np.testing.assert_array_equal(t_all[order], ks * 1_000_000)
    # heading is shown relative to the initial ψ (90° here): a pure pitch about body y
    theta = res.channel("theta")[ks]
    q = np.asarray(q)[order]
    want = tm.euler_to_quaternion_xyzw(0.0, theta, 0.0)
    np.testing.assert_allclose(q.reshape(-1, 4), want, atol=1e-6)


def test_vehicle_mesh_is_the_slender_airframe():
    mesh = tm.vehicle_mesh((31, 119, 180))
    v = np.array(mesh.vertex_positions.as_arrow_array().to_pylist())
    n = np.array(mesh.vertex_normals.as_arrow_array().to_pylist())
    span = v.max(axis=0) - v.min(axis=0)
    assert span[0] == pytest.approx(8.0)  # the aircraft's body length, nose along +x
    assert span[1] == pytest.approx(span[2]) and 1.2 < span[1] < 2.0  # cruciform, slender
    assert abs(v[:, 0].max() + v[:, 0].min()) < 1e-6  # centred on the CG (mid-body)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)


def test_euler_quaternion_convention():
    # +30° pitch turns the nose (body x) up: z < 0 in NED
    x, y, z, w = tm.euler_to_quaternion_xyzw(0.0, 30.0, 0.0)
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(r @ [1, 0, 0], [np.cos(np.pi / 6), 0, -0.5], atol=1e-12)
    # 3-2-1: R = Rz(ψ)Ry(ϑ)Rx(φ)
    phi, th, psi = np.radians([10.0, 20.0, 30.0])
    rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
    ry = np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]])
    rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
    x, y, z, w = tm.euler_to_quaternion_xyzw(10.0, 20.0, 30.0)
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(r, rz @ ry @ rx, atol=1e-12)


def blueprint_of(rrd: Path) -> dict[str, list]:
    """The last blueprint in the file (the one close() sends): column → values of all rows."""
    reader = RrdReader(rrd)

    def newest_row(store) -> bytes:  # row ids (TUIDs) grow with time
        return max(max(ch.to_record_batch().column(0).to_pylist())
                   for ch in reader.stream(store=store).to_chunks())

    bp = max(reader.blueprints(), key=newest_row)
    assert bp.application_id == tm.APP_ID
    found: dict[str, list] = {}
    for ch in reader.stream(store=bp).to_chunks():
        rb = ch.to_record_batch()
        for col in rb.schema.names:
            if ":" in col:
                for v in rb.column(col).to_pylist():
                    found.setdefault(col, []).extend(v if isinstance(v, list) else [v])
    return found


def test_blueprint_is_in_the_file(tmp_path):
    path = tmp_path / "bp.rrd"
    with Telemetry(RerunMode("save", path=path), recording_name="bp") as tel:
        run_pair(0.3, observers=tel.observer)
    bp = blueprint_of(path)
    names = set(bp["ViewBlueprint:display_name"])
    assert {"ladrc: attitude φ, ϑ, ψ − ψ0", "ladrc_ppc: attitude φ, ϑ, ψ − ψ0"} <= names
    assert any(n.startswith("Pitch θ") for n in names)
    queries = set(bp["ViewContents:query"])
    assert {"+ /pitch/theta/ladrc", "+ /pitch/command", "+ /error/ladrc_ppc",
            "+ /vehicle/ladrc/**"} <= queries
    assert bp["TimePanelBlueprint:timeline"] == [tm.TIMELINE]
    assert bp["TimePanelBlueprint:play_state"] == [1]  # paused: the cursor stays at the start
    # one legend (pitch) names the colours; the legends sit in a right-hand corner
    assert set(bp["PlotLegend:corner"]) <= {2, 4} and True in bp["PlotLegend:visible"]
    assert len(RrdReader(path).blueprints()) == 2  # a first layout at open, the final one


def comparison_results() -> dict[str, RunResult]:
    ladrc, ppc = run_pair(0.2)
    ladrc2, ppc2 = run_pair(0.2)
    return {"case1/reduced/ladrc": ladrc, "case1/reduced/ladrc_ppc": ppc,
            "case2/jsbsim/ladrc": ladrc2, "case2/jsbsim/ladrc_ppc": ppc2}


def test_comparison_layout_one_tab_per_group_same_colours(tmp_path):
    path = tmp_path / "cmp.rrd"
    with Telemetry(RerunMode("save", path=path), recording_name="g",
                   layout="comparison") as tel:
        for label, res in comparison_results().items():
            tel.log_result(res, label)
        blue = tm.CONTROLLER_COLOURS["ladrc"]
        assert tel.colour_for("case1/reduced/ladrc") == tel.colour_for("case2/jsbsim/ladrc") \
            == blue  # a controller has one colour in every case and plant
    ents = entities(path)
    assert {"/pitch/command/case1/reduced", "/pitch/command/case2/jsbsim",
            "/pitch/theta/case2/jsbsim/ladrc", "/error/case1/reduced/ladrc_ppc"} <= ents
    assert not any(e.startswith("/vehicle/") for e in ents)  # no 3D in a comparison
    bp = blueprint_of(path)
    assert {"Overview: θ per case and plant", "case1 · reduced", "case2 · jsbsim"} <= set(
        bp["ContainerBlueprint:display_name"])
    assert "case1 · reduced: θ (deg)" in bp["ViewBlueprint:display_name"]
    assert static_names(path, "/pitch/theta/case2/jsbsim/ladrc") == ["θ ladrc"]
    assert len(RrdReader(path).blueprints()) == 1  # rewritten with the final layout in front
    verify(path)


@pytest.mark.parametrize("layout", ["run", "comparison"])
def test_recording_is_written_under_a_partial_name_until_closed(tmp_path, layout):
    """A command killed mid-run leaves no truncated .rrd under the final name, only a hidden
    ``.partial`` file that the next command in the folder removes."""
    from asv_jsbsim.files import output_folder, remove_partials

    path = tmp_path / "run.rrd"
    tel = Telemetry(RerunMode("save", path=path), recording_name="p", layout=layout)
    for label, res in list(comparison_results().items())[:2]:
        tel.log_result(res, label)
    tel.flush()
    assert not path.exists()
    [partial] = [f for f in tmp_path.iterdir() if f.name.endswith(".partial")]
    assert partial.name.startswith(".run.rrd.")
    assert tel.close() == path and path.is_file()
    assert sorted(f.name for f in tmp_path.iterdir()) == ["run.rrd"]
    verify(path)
    # "killed": never closed, in a command's output folder (which journals the .partial)
    with output_folder(tmp_path):
        tel2 = Telemetry(RerunMode("save", path=tmp_path / "killed.rrd"), recording_name="k",
                         layout=layout)
        tel2.log_result(next(iter(comparison_results().values())), "x")
        tel2.flush()
    assert not (tmp_path / "killed.rrd").exists()
    assert next(f.name for f in remove_partials(tmp_path)).startswith(".killed.rrd.")


def test_a_run_logged_twice_is_stored_once(tmp_path):
    """Validation re-uses one reduced-model run for several configurations: one copy of the
    data, which each configuration's views show."""
    ladrc, _ = run_pair(0.2)
    path = tmp_path / "val.rrd"
    with Telemetry(RerunMode("save", path=path), recording_name="v",
                   layout="validation") as tel:
        for conf in ("paper_assumptions", "gravity"):
            tel.observer(f"short/{conf}/reduced").on_chunk(ladrc, 0, ladrc.n_done)
    ents = entities(path)  # scenario/plant/configuration: JSBSim is drawn before
    assert "/pitch/theta/short/reduced/paper_assumptions" in ents
    assert "/pitch/theta/short/reduced/gravity" not in ents
    assert "/pitch/command/short/gravity" in ents  # each configuration keeps its command
    bp = blueprint_of(path)
    assert "gravity: θ" in bp["ViewBlueprint:display_name"]
    queries = bp["ViewContents:query"]
    assert queries.count("+ /pitch/theta/short/reduced/paper_assumptions") == 2
    verify(path)


def test_montecarlo_layout_histograms_summary_and_selected_runs(tmp_path):
    ladrc, ppc = run_pair(0.2)
    path = tmp_path / "mc.rrd"
    with Telemetry(RerunMode("save", path=path), recording_name="mc",
                   layout="montecarlo") as tel:
        tel.log_summary("| index | ours |\n|---|---|\n| AV | 0.1 |")
        tel.log_distributions({"av_deg": {"ladrc": [0.1, 0.2, None, 0.15],
                                          "ladrc_ppc": [0.05, float("nan"), 0.07]},
                               "ct_s": {"ladrc": [None, None]}}, {"av_deg": "AV (deg)"})
        tel.log_result(ladrc, "ladrc/nominal")
        tel.log_result(ppc, "ladrc_ppc/nominal")
        tel.log_result(ladrc, "ladrc/run00003 (max AV)")
        assert tel.colour_for("ladrc/nominal") == tm.CONTROLLER_COLOURS["ladrc"]
        assert tel.colour_for("ladrc/run00003 (max AV)") != tm.CONTROLLER_COLOURS["ladrc"]
    ents = entities(path)
    assert {"/montecarlo/summary", "/montecarlo/av_deg/ladrc", "/montecarlo/av_deg/ladrc_ppc",
            "/pitch/theta/ladrc/nominal"} <= ents
    assert "/montecarlo/ct_s/ladrc" not in ents  # no finite value: no histogram
    counts = []
    for ch in RrdReader(path).stream().filter(content="/montecarlo/av_deg/ladrc").to_chunks():
        rb = ch.to_record_batch()
        if "BarChart:values" in rb.schema.names:
            counts = rb.column("BarChart:values").to_pylist()[0][0]["buffer"]
    assert sum(counts) == 3  # None and NaN skipped
    bp = blueprint_of(path)
    assert "ladrc: AV (deg)" in bp["ViewBlueprint:display_name"]
    assert static_names(path, "/pitch/theta/ladrc/nominal") == ["θ ladrc nominal"]
    verify(path)


def test_rate_and_layout_are_checked():
    with pytest.raises(ValueError, match="layout"):
        Telemetry("off", recording_name="x", layout="grid")
    with pytest.raises(ValueError, match="rate"):
        Telemetry("off", recording_name="x", rate_hz=0.0)
    tel = Telemetry("off", recording_name="x", rate_hz=250.0)
    assert tel.decimation(1e-3) == 4 and tel.decimation(0.01) == 1


def test_headless_spawn_falls_back_to_save(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    res = run_pair(0.1)[0]
    t0 = time.perf_counter()
    tel = Telemetry(parse_rerun_mode("spawn"), recording_name="hl",
                    default_path=tmp_path / "hl.rrd")
    tel.log_result(res)
    path = tel.close()
    assert time.perf_counter() - t0 < 3.0  # no 11 s stall waiting for a viewer
    assert path == tmp_path / "hl.rrd" and tel.mode.kind == "save"
    err = capsys.readouterr().err
    assert "no display" in err and str(path) in err
    assert "/pitch/theta/ladrc" in entities(path)


def _no_x_server(monkeypatch) -> None:
    """A DISPLAY that names no X server (a viewer binds its port, then cannot open a window)."""
    monkeypatch.setenv("DISPLAY", ":97531")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")


def test_spawn_whose_viewer_cannot_open_a_window_falls_back_to_save(tmp_path, monkeypatch,
                                                                    capsys):
    """DISPLAY set but no X server: the real viewer starts, binds its port and exits; the
    recording goes to a file instead of being streamed to nobody, and the reason is said."""
    _no_x_server(monkeypatch)
    t0 = time.perf_counter()
    tel = Telemetry(RerunMode("spawn", port=free_port()), recording_name="nox",
                    default_path=tmp_path / "nox.rrd")
    tel.log_result(run_pair(0.1)[0])
    path = tel.close()
    assert time.perf_counter() - t0 < 10.0  # not Rerun's 11 s bind wait + 5 s drop
    assert path == tmp_path / "nox.rrd" and tel.mode.kind == "save"
    err = capsys.readouterr().err
    assert "cannot spawn a Rerun viewer (the Rerun viewer exited" in err and str(path) in err
    assert "\x1b[" not in err  # the viewer's colour codes are not passed on
    assert "/pitch/theta/ladrc" in entities(path)


def test_spawn_without_a_viewer_binary_or_with_its_port_taken_falls_back(tmp_path, monkeypatch,
                                                                          capsys):
    import asv_jsbsim.output.telemetry.server as server

    _no_x_server(monkeypatch)

    def missing():
        raise RuntimeError("the `rerun` viewer binary was not found (install rerun-sdk)")

    monkeypatch.setattr(server, "rerun_binary", missing)
    tel = Telemetry(RerunMode("spawn", port=free_port()), recording_name="nobin",
                    default_path=tmp_path)
    assert tel.close() == tmp_path / "nobin.rrd"
    assert "viewer binary was not found" in capsys.readouterr().err
    with _NotRerun() as other:
        tel = Telemetry(RerunMode("spawn", port=other.port), recording_name="taken",
                        default_path=tmp_path)
        assert tel.close() == tmp_path / "taken.rrd"
    assert f"port {other.port} is taken by a program that is not a Rerun viewer" in (
        capsys.readouterr().err)


def test_spawn_streams_to_the_viewer_it_started_and_reuses_it(tmp_path, monkeypatch):
    """A stand-in viewer (the real ``rerun`` as a windowless gRPC server, started through the
    same spawn path): the recording is streamed, not saved; a second spawn on the same port
    reuses the viewer instead of starting another."""
    import asv_jsbsim.output.telemetry.server as server

    _no_x_server(monkeypatch)
    real, port = tm.rerun_binary(), free_port()
    fake = tmp_path / "viewer"
    fake.write_text(f'#!/bin/sh\nexec "{real}" --serve-grpc --port {port}\n')
    fake.chmod(0o755)
    monkeypatch.setattr(server, "rerun_binary", lambda: str(fake))
    started = len(server._CHILDREN)
    tel = Telemetry(RerunMode("spawn", port=port), recording_name="live",
                    default_path=tmp_path / "unused.rrd")
    viewer = server._CHILDREN[-1]
    try:
        assert len(server._CHILDREN) == started + 1 and tel.mode.kind == "spawn"
        tel.log_result(run_pair(0.1)[0])
        assert tel.close() is None and not (tmp_path / "unused.rrd").exists()
        assert viewer.poll() is None  # the viewer stays open for the user
        got = tmp_path / "got"
        got.mkdir()
        assert _delivered(f"rerun+http://127.0.0.1:{port}/proxy", got)
        again = Telemetry(RerunMode("spawn", port=port), recording_name="again")
        assert len(server._CHILDREN) == started + 1 and again.mode.kind == "spawn"
        again.close()
    finally:
        server.stop(viewer)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_connect_without_viewer_falls_back_to_save(tmp_path, capsys):
    tel = Telemetry(parse_rerun_mode(f"connect=127.0.0.1:{free_port()}"), recording_name="c",
                    default_path=tmp_path)
    assert tel.close() == tmp_path / "c.rrd"
    assert "no Rerun viewer is listening" in capsys.readouterr().err


class _NotRerun:
    """A TCP listener that is not a Rerun viewer (it answers like an HTTP/1.1 server)."""

    def __enter__(self):
        import threading

        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.port = self.sock.getsockname()[1]

        def serve():
            while True:
                try:
                    conn, _ = self.sock.accept()
                except OSError:
                    return
                with conn:
                    conn.recv(64)
                    conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")

        threading.Thread(target=serve, daemon=True).start()
        return self

    def __exit__(self, *exc):
        self.sock.close()


def test_connect_to_something_that_is_not_rerun_falls_back_to_save(tmp_path, capsys):
    """A port that is open but does not answer gRPC's HTTP/2 handshake: the telemetry goes to a
    file (streaming it there would lose it), and that is said; a real Rerun server passes the
    same probe (test_serve_binds_to_localhost_and_delivers)."""
    from asv_jsbsim.output.telemetry.server import speaks_grpc

    with _NotRerun() as other:
        assert not speaks_grpc("127.0.0.1", other.port)
        tel = Telemetry(parse_rerun_mode(f"connect=127.0.0.1:{other.port}"),
                        recording_name="c", default_path=tmp_path)
        tel.log_result(run_pair(0.1)[0])
        assert tel.close() == tmp_path / "c.rrd"
    assert "does not answer as a Rerun viewer" in capsys.readouterr().err
    assert "/pitch/theta/ladrc" in entities(tmp_path / "c.rrd")


def test_a_tls_viewer_url_is_not_probed_with_plain_http2(monkeypatch, tmp_path):
    """rerun+https:// speaks TLS first: the plain HTTP/2 probe would fail on a real viewer, so
    it is not used for it (the stream is opened as asked)."""
    import asv_jsbsim.output.telemetry.recorder as recorder

    def fail(*a, **k):
        raise AssertionError("probed")

    opened = []
    monkeypatch.setattr(recorder, "speaks_grpc", fail)
    monkeypatch.setattr(recorder, "listening", lambda host, port: True)
    monkeypatch.setattr(recorder.rr.RecordingStream, "connect_grpc",
                        lambda self, url, **kw: opened.append(url))
    url = "rerun+https://viewer.example:9876/proxy"
    tel = Telemetry(parse_rerun_mode(f"connect={url}"), recording_name="tls",
                    default_path=tmp_path)
    assert opened == [url] and tel.path is None  # streaming as asked, no file fallback
    tel.rec = None


def test_serve_on_a_port_taken_by_another_program_is_a_clear_error(tmp_path):
    from asv_jsbsim.errors import TelemetryError

    with _NotRerun() as other:
        with pytest.raises(TelemetryError, match=f"port {other.port} .* not a Rerun server"):
            Telemetry(parse_rerun_mode(f"serve=127.0.0.1:{other.port}:{free_port()}"),
                      recording_name="s")
        with pytest.raises(TelemetryError, match=f"port {other.port} .* is taken"):
            Telemetry(parse_rerun_mode(f"serve=127.0.0.1:{free_port()}:{other.port}"),
                      recording_name="s")


def test_off_mode_does_nothing(tmp_path):
    with Telemetry(parse_rerun_mode("off"), recording_name="off",
                   default_path=tmp_path) as tel:
        run_pair(0.1, observers=tel.observer)
    assert tel.close() is None and not list(tmp_path.iterdir())


def test_realtime_paces_to_wall_clock(tmp_path):
    with Telemetry(RerunMode("save", path=tmp_path / "rt.rrd"), recording_name="rt",
                   realtime=True) as tel:
        t0 = time.perf_counter()
        simulate(StubPlant(), LADRC(b0=-10.0), Step(), 0.4, observers=[tel.observer("ladrc")],
                 chunk=100)
        elapsed = time.perf_counter() - t0
    assert 0.28 <= elapsed < 2.0  # the first chunk starts the clock: ≥ 0.3 s of pacing


def _listen_addresses(port: int) -> set[str]:
    """Local IPv4 addresses listening on ``port`` (Linux /proc/net/tcp)."""
    out = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        ip_hex, port_hex = local.split(":")
        if state == "0A" and int(port_hex, 16) == port:
            out.add(socket.inet_ntoa(bytes.fromhex(ip_hex)[::-1]))
    return out


def _delivered(url: str, folder: Path) -> bool:
    """Whether a client downloading from the gRPC server at ``url`` gets the ladrc run."""
    dl = subprocess.Popen([tm.rerun_binary(), "download", url, "-o", str(folder)],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            time.sleep(0.2)
            for f in folder.glob("*.rrd"):
                try:
                    with warnings.catch_warnings():  # no footer yet
                        warnings.simplefilter("ignore")
                        if "/pitch/theta/ladrc" in entities(f):
                            return True
                except Exception:  # file still being written
                    pass
        return False
    finally:
        dl.kill()
        dl.wait(timeout=5)


def test_serve_binds_to_localhost_and_delivers(tmp_path, capsys):
    logs_before = set(Path(tempfile.gettempdir()).glob("rerun-*"))
    grpc, web = free_port(), free_port()
    if grpc == web:
        pytest.skip("could not get two free ports")
    try:
        tel = Telemetry(parse_rerun_mode(f"serve=:{grpc}:{web}"), recording_name="srv")
    except RuntimeError as exc:
        pytest.skip(f"could not bind the serve ports: {exc}")
    server = tel.server
    assert server is not None
    from asv_jsbsim.output.telemetry.server import speaks_grpc

    assert speaks_grpc("127.0.0.1", grpc) and not speaks_grpc("127.0.0.1", web)
    try:
        assert tel.web_url is not None and tel.web_url in capsys.readouterr().err
        if Path("/proc/net/tcp").exists():
            assert _listen_addresses(grpc) == {"127.0.0.1"}
            assert _listen_addresses(web) == {"127.0.0.1"}
        with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=5) as page:
            assert page.status == 200
        tel.log_result(run_pair(0.1)[0])
        assert tel.close() is None  # flushes; the server keeps serving (keep_serving=True)
        assert f"kill {server.pid}" in capsys.readouterr().err
        assert server.poll() is None
        # a late client still gets the buffered recording
        assert _delivered(tel.grpc_url, tmp_path), "the served recording did not reach a client"
    finally:
        tel.server = server
        tel.stop_server()
    assert server.poll() is not None
    assert set(Path(tempfile.gettempdir()).glob("rerun-*")) == logs_before  # no log left
    for port in (grpc, web):  # released
        with socket.socket() as s:
            s.bind(("127.0.0.1", port))


@pytest.mark.parametrize(("text", "mode"), [
    ("spawn", RerunMode("spawn")),
    (" Spawn ", RerunMode("spawn")),
    ("off", RerunMode("off")),
    ("connect", RerunMode("connect", url=tm.DEFAULT_CONNECT_URL)),
    ("connect=10.0.0.5:9877", RerunMode("connect", url="rerun+http://10.0.0.5:9877/proxy")),
    ("connect=9877", RerunMode("connect", url="rerun+http://127.0.0.1:9877/proxy")),
    ("connect=rerun+https://viewer.lan:443/proxy",
     RerunMode("connect", url="rerun+https://viewer.lan:443/proxy")),
    ("serve", RerunMode("serve", host="127.0.0.1", port=9876, web_port=9090)),
    ("serve=0.0.0.0:9000", RerunMode("serve", host="0.0.0.0", port=9000, web_port=9090)),
    ("serve=:9000:9001", RerunMode("serve", host="127.0.0.1", port=9000, web_port=9001)),
    ("serve=[::1]:9000", RerunMode("serve", host="::1", port=9000, web_port=9090)),
    ("serve=localhost", RerunMode("serve", host="localhost")),
    ("save", RerunMode("save")),
    ("save=out/run.rrd", RerunMode("save", path=Path("out/run.rrd"))),
])
def test_parse_accepts(text, mode):
    assert parse_rerun_mode(text) == mode
    assert parse_rerun_mode(str(mode)) == mode  # str() round-trips


@pytest.mark.parametrize(("text", "msg"), [
    ("", "empty"),
    ("viewer", "unknown Rerun mode"),
    ("spawn=1", "takes no value"),
    ("off=x", "takes no value"),
    ("save=", "nothing after"),
    ("save=run.txt", "must end in .rrd"),
    ("connect=http://host:9876/proxy", "scheme"),
    ("connect=rerun+http://host:9876/", "path /proxy"),
    ("connect=host:99999", "1..65535"),
    ("connect=host:x", "integer"),
    ("serve=:0", "1..65535"),
    ("serve=h:1:2:3", "HOST:PORT"),
    ("serve=:9000:9000", "must differ"),
    ("serve=[::1", "IPv6"),
    ("serve=a b:1", "bad host"),
])
def test_parse_rejects(text, msg):
    with pytest.raises(ValueError, match=msg):
        parse_rerun_mode(text)


def test_colours_are_distinct_per_controller():
    tel = Telemetry("off", recording_name="c")
    names = ["ladrc", "ladrc_ppc", "ladrc_ppc_printed_gain", "x", "y"]
    cols = [tel.colour_for(n) for n in names]
    assert len(set(cols)) == len(cols)
    assert cols[:3] == [tm.CONTROLLER_COLOURS[n] for n in names[:3]]
