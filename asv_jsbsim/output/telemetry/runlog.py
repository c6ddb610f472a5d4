"""One run streamed into a shared recording: the observer that decimates and sends its samples."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
from rerun.chunk import Chunk

from ...sim.loop import RunResult
from .blueprints import RunView
from .chunks import attitude_chunk, keep_indices, scalar_chunk, static_chunks
from .layout import Series, colour_key, entity_label, group_of, series_for, shade
from .vehicle import ATTITUDE_RATE_HZ, euler_to_quaternion_xyzw, vehicle_mesh

if TYPE_CHECKING:
    from .recorder import Telemetry

__all__ = ["RunLog"]


@dataclass
class RunLog:
    """Streams one run (label) into the shared recording; an :class:`Observer`."""

    tel: Telemetry
    label: str
    result: RunResult | None = None
    sent: int = 0  # samples already sent
    seen: int = 0  # samples reported by the simulation
    series: list[Series] = field(default_factory=list)
    t_ns: np.ndarray | None = None
    data: str = ""  # entity label holding the data (another run's if this one repeats it)
    display: str = ""
    vehicle: bool = False
    alias: bool = False  # shows another label's data
    _step: int = 1
    _att_step: int = 1
    _psi0: float | None = None
    _last_send: float = 0.0
    _max_chunk: int = 0
    _wall0: float | None = None
    _sim0: float = 0.0

    def _begin(self, result: RunResult) -> None:
        tel, rec = self.tel, self.tel.rec
        assert rec is not None
        self.result, self.sent, self.seen, self._wall0, self._psi0 = result, 0, 0, None, None
        self.t_ns = np.round(np.asarray(result.t, float) * 1e9).astype(np.int64)
        self._step = tel.decimation(result.h)
        self._att_step = max(self._step, round(1.0 / (ATTITUDE_RATE_HZ * result.h)), 1)
        lab = entity_label(self.label)
        if tel.layout == "validation" and lab.count("/") >= 2:
            # scenario/plant/configuration: every JSBSim entity sorts, and is drawn, before
            # every reduced-model one, in every configuration's panel
            *head, conf, plant = lab.split("/")
            lab = "/".join([*head, plant, conf])
        colour = tel.colour_for(self.label, result.controller)
        self.display = tel.display_name(self.label)
        own_cmd = tel.command_owner(group_of(self.label), self.label)
        first = tel.first_log_of(result, self)
        self.series = series_for(result, self.label, colour, display=self.display, run=tel.run,
                                 with_command=own_cmd, entity=lab)
        if tel.layout == "validation" and colour_key(self.label) == "jsbsim":
            for s in self.series:  # a wide light band under the reduced model's line: the
                if s.panel != "command":  # line leaves the band where the plants differ
                    s.width, s.colours = 5.0, [shade(c[:3], 0.45) for c in s.colours]
        self.alias = first is not None
        if first is not None:  # the very same run, logged already under another label
            self.data = first.data
            self.series = [s for s in self.series if s.panel == "command"]
        else:
            self.data = lab
        aircraft = (result.params.get("plant") or {}).get("aircraft", "asv")
        self.vehicle = (first is None and tel.layout == "run" and aircraft == "asv"  # its mesh
                        and ("theta" in result.channels or "theta_abs_deg" in result.channels))
        props = {lab.replace("/", "."): {k: json.dumps(v, sort_keys=True, default=_plain)
                                          for k, v in result.params.items()}}
        rr.send_chunks(static_chunks([(s.path, s.names, s.colours, s.width,
                                       s.step_interpolation) for s in self.series],
                                     props if first is None else None),
                       recording=rec)
        if self.vehicle:
            rec.log(f"/vehicle/{lab}", rr.TransformAxes3D(1.5), static=True)
            rec.log(f"/vehicle/{lab}/body", vehicle_mesh(colour), static=True)
        tel.run_started(self)

    def on_chunk(self, result: RunResult, k0: int, k1: int) -> None:
        if result is not self.result:
            self._begin(result)
        self.seen = max(self.seen, k1)
        self._max_chunk = max(self._max_chunk, k1 - k0)
        now = time.perf_counter()
        final = k1 >= len(result.t) or k1 - k0 < self._max_chunk
        live = self.tel.live and now - self._last_send >= self.tel.batch_s
        if final or self.tel.realtime or live:  # a file gets each run when it ends
            self.flush(final=final)
        if self.tel.realtime:
            sim_end = k1 * result.h
            if self._wall0 is None:
                self._wall0, self._sim0 = now, sim_end
            delay = self._wall0 + (sim_end - self._sim0) - time.perf_counter()
            if delay > 0:
                time.sleep(delay)

    def flush(self, final: bool = True) -> None:
        """Send the reported but unsent samples (``final``: all of them, else whole buckets)."""
        res, rec = self.result, self.tel.rec
        k0, k1 = self.sent, self.seen
        if not final:
            k1 = k0 + (k1 - k0) // self._step * self._step
        if res is None or rec is None or k1 <= k0 or self.t_ns is None:
            return
        sl, t = slice(k0, k1), self.t_ns[k0:k1]
        chunks = []
        for s in self.series:
            v = s.values(sl)
            idx = keep_indices(v, self._step, repeats=s.step_interpolation)
            chunks.append(scalar_chunk(s.path, t[idx], v[idx]))
        if self.vehicle:
            chunks += self._attitude(res, k0, k1)
        rr.send_chunks(chunks, recording=rec)
        self.sent, self._last_send = k1, time.perf_counter()

    def _attitude(self, res: RunResult, k0: int, k1: int) -> list[Chunk]:
        step, ch, run = self._att_step, res.channels, self.tel.run
        ks = np.arange(-(-k0 // step) * step, k1, step)
        if k1 == res.n_done and (not ks.size or ks[-1] != k1 - 1):
            ks = np.append(ks, k1 - 1)  # the run's last attitude too
        if ks.size == 0:
            return []

        def angle(*names: str) -> np.ndarray:
            for n in names:
                if n in ch:
                    return ch[n][ks, run]
            return np.zeros(ks.size)

        if self._psi0 is None:
            self._psi0 = float(ch["psi_deg"][0, run]) if "psi_deg" in ch else 0.0
        quat = euler_to_quaternion_xyzw(angle("phi_deg"), angle("theta_abs_deg", "theta"),
                                        angle("psi_deg") - self._psi0)
        quat[~np.all(np.isfinite(quat), axis=1)] = (0.0, 0.0, 0.0, 1.0)
        assert self.t_ns is not None
        return [attitude_chunk(f"/vehicle/{self.data}", self.t_ns[ks], quat)]

    def view(self) -> RunView:
        """What the blueprint needs of this run."""
        src = self.tel.log_of_data(self.data) or self
        panels = [s.panel for s in self.series if s.panel == "command"]
        panels += [s.panel for s in src.series if s.panel != "command"]

        def values(panel: str) -> list[np.ndarray]:
            log = self if panel == "command" else src
            n = log.result.n_done if log.result is not None else 0
            out = []
            for s in log.series:
                if s.panel == panel:
                    v = s.values(slice(0, n))
                    out += [v] if v.ndim == 1 else list(v.T)
            return out

        return RunView(entity_label(self.label), self.data, group_of(self.label), self.display,
                       panels, values, self.vehicle)


def _plain(obj: object) -> object:
    """JSON for what ``json`` does not know (NumPy scalars and arrays, tuples of them)."""
    return obj.tolist() if hasattr(obj, "tolist") else str(obj)
