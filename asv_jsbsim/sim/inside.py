"""The closed loop inside JSBSim: the controller, the command, the events and the metrics run
as JSBSim systems (``Systems/ladrc_ppc.xml``, ``ladrc_metrics.xml`` and a generated scenario
system, :mod:`.scenario_xml`); Python only calls ``fdm.run()`` and reads the results.

:func:`simulate_inside` takes the same arguments and returns the same
:class:`~.loop.RunResult` as :func:`~.loop.simulate` (channels, :class:`~.metrics.Metrics`,
status), for a JSBSim plant and a LADRC or LADRC-PPC controller. Timing: the system acts in
the frame it samples, so the one-frame latency of the outside loop is gone; sample k is the
state after frame 1 + k·m (m JSBSim frames per sample), i.e. the engage frame is sample 0.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..control.controllers import LADRC, LADRCPPC
from ..errors import ConfigurationError, FunnelError
from ..plants.base import PlantWrapper, Sample
from ..units import DEG
from .envelope import DEFAULT_ENVELOPE, Envelope
from .loop import (
    BASE_CHANNELS,
    OK,
    Event,
    Observer,
    RunResult,
    RunStatus,
    samples_of,
    store_rows,
)
from .metrics import (
    CT_HOLD_SAMPLES,
    CT_LOOSE_TOLERANCE_DEG,
    CT_TOLERANCE_DEG,
    ScalarMetricAccumulator,
)
from .scenario_xml import CMD_SCALE, constant_command, scenario_system, split_scaled

__all__ = ["controller_properties", "metrics_properties", "simulate_inside"]

#: Stand-in for "no limit" in the system's fin limits.
UNLIMITED = 1e30


def _props():
    from ..plants.jsbsim.system import P  # imports jsbsim: only when the loop runs inside

    return P


def controller_properties(controller: Any, fin: tuple[float, float, float | None],
                          frames: int) -> dict[str, float]:
    """The ladrc-ppc system's parameters for ``controller`` (LADRC or LADRC-PPC, exactly these
    classes) on a fin with absolute limits ``fin`` = (min, max, rate or None), sampling every
    ``frames`` JSBSim frames."""
    if type(controller) not in (LADRC, LADRCPPC) or controller.describe().get("leso") not in (
            "zoh", "euler") or controller.leso_order != 3:
        raise ConfigurationError(
            "the loop inside JSBSim flies the LADRC and LADRC-PPC of asv_jsbsim.control "
            f"(third-order LESO, ZOH or Euler), not {type(controller).__name__}"
            + (" with a fourth-order LESO" if getattr(controller, "leso_order", 3) != 3 else ""))
    P = _props()
    c = controller
    out = {P.ppc: 0.0, P.omega_o: c.omega_o, P.omega_c: c.omega_c, P.b0: c.b0,
           P.euler: float(c.discretisation == "euler"), P.frames: float(frames), P.h: c.h}
    if isinstance(c, LADRCPPC):
        lo, hi, rate = fin
        out |= {P.ppc: 1.0, P.rho0: c.rho0, P.rho_inf: c.rho_inf, P.kappa: c.kappa,
                P.kp_printed: float(c.kp_rule == "printed"), P.clamp_margin: c.clamp_margin,
                P.restart: float(c.restart_on_step), P.step_threshold: c.step_threshold,
                P.widen: float(c.widen_rho0), P.yield_on: float(c.yield_on_saturation),
                P.yield_lambda: c.yield_lambda,
                P.saturation_samples: float(c.saturation_samples),
                P.limits_known: float(c.limits is not None),
                P.u_min: -UNLIMITED if c.limits is None or c.limits.u_min is None else lo,
                P.u_max: UNLIMITED if c.limits is None or c.limits.u_max is None else hi,
                P.rate_max: UNLIMITED if c.limits is None or c.limits.rate_deg_s is None
                or rate is None else rate}
    return out


def metrics_properties(envelope: Envelope) -> dict[str, float]:
    """The ladrc-metrics system's parameters: the CT tolerances of :mod:`.metrics` and the
    flight envelope."""
    P = _props()
    e = envelope
    values = {"max_abs_theta_deg": e.max_abs_theta_deg, "max_abs_q_deg_s": e.max_abs_q_deg_s,
              "max_abs_alpha_deg": e.max_abs_alpha_deg, "mach_min": e.mach_range[0],
              "mach_max": e.mach_range[1], "altitude_min_m": e.altitude_range_m[0],
              "altitude_max_m": e.altitude_range_m[1]}
    return {P.m_tol: CT_TOLERANCE_DEG, P.m_tol_loose: CT_LOOSE_TOLERANCE_DEG,
            P.m_hold: float(CT_HOLD_SAMPLES)} | {P.env[k]: float(v) for k, v in values.items()}


def _jsbsim_plant(plant):
    if isinstance(plant, PlantWrapper):
        raise ConfigurationError(
            "sensor effects (noise, bias, quantisation, delay) and input delays are not "
            "modelled inside JSBSim: use [plant] loop = 'python' for this scenario")
    if not all(hasattr(plant, a) for a in ("use_systems", "node", "fin_limits", "observe",
                                           "applied_property")):
        raise ConfigurationError("the loop inside JSBSim needs the JSBSim plant")
    return plant


def simulate_inside(plant: Any, controller: Any, command: Any, duration_s: float, *,
                    events: Sequence[Event] = (), record: bool = True,
                    envelope: Envelope = DEFAULT_ENVELOPE, observers: Sequence[Observer] = (),
                    chunk: int = 250,
                    progress: Callable[[int, int], None] | None = None) -> RunResult:
    """:func:`~.loop.simulate` with the loop inside JSBSim (see the module doc)."""
    from ..plants.base import check_perturbation
    from ..plants.jsbsim.plant import PROPERTY_OF

    P = _props()
    plant = _jsbsim_plant(plant)
    h, m = plant.h, plant.frames
    n = samples_of(plant, controller, duration_s)
    profile, scale = split_scaled(command)
    system = scenario_system(profile, scale != 1.0, events, PROPERTY_OF, check_perturbation)
    plant.use_systems({} if system is None else {"ladrc_scenario": system})
    plant.record_extras = bool(record or observers)
    try:
        s0 = plant.reset()
    except BaseException:
        plant.use_systems({})  # the plant's next flight loads the aircraft as it is
        raise
    r0 = float(profile.sample(np.zeros(1))[0]) * scale
    controller.reset(0.0, r0, 0.0)  # the Python controller's own checks (funnel at t = 0)
    settings = controller_properties(controller, plant.fin_limits(), m)
    settings |= metrics_properties(envelope)
    const = constant_command(profile)
    settings[P.cmd] = r0 if const is not None else 0.0
    if system is not None:
        settings[CMD_SCALE] = scale
    for name, value in settings.items():
        plant.node(name).set_double_value(float(value))
    plant.node(P.engage).set_double_value(1.0)

    described = plant.describe()
    t = np.arange(n) * h
    result = RunResult(controller.name, described.get("plant", "?"), h, t, {}, None,
                       {"plant": described, "controller": controller.describe(),
                        "loop": "jsbsim"})
    fly = _Recorder(plant, controller, result, n, m, observers, chunk, s0) if (
        record or observers) else None
    status = (fly.run(progress) if fly else _run_bare(plant, n, m, chunk, progress))
    return _finish(plant, controller, result, n, status, envelope, progress,
                   recorded=fly is not None)


def _run_bare(plant, n: int, m: int, chunk: int, progress) -> RunStatus:
    """Record nothing: run the frames in blocks, stop early when the run left the envelope."""
    P = _props()
    run, diverged = plant.fdm.run, plant.node(P.m_diverged).get_double_value
    frames, done = 1 + (n - 1) * m, 0
    block = max(chunk * m, 1)
    while done < frames:
        k = min(block, frames - done)
        for i in range(k):
            if not run():  # frame done + i + 1 failed: the sample it belongs to
                return RunStatus(-(-(done + i) // m) * plant.h, "JSBSim stopped the run "
                                 "(fdm.run() returned False)")
        done += k
        if diverged() >= 0.0:
            break
        if progress is not None:
            progress(done // m, n)
    return OK


class _Recorder:
    """Reads every sample's channels (the same names as the Python loop's) after its frame."""

    def __init__(self, plant, controller, result, n, m, observers, chunk, s0: Sample) -> None:
        P = _props()
        self.plant, self.result, self.n, self.m = plant, result, n, m
        self.observers, self.chunk = observers, chunk
        self.tel = list(controller.telemetry())
        get = {k: plant.node(v).get_double_value for k, v in {
            "cmd": P.cmd, "u": P.u, "z1": P.z1, "z2": P.z2, "z3": P.z3, "rho": P.rho,
            "lambda": P.lam, "op": P.theta_op, "u_op": P.u_op, "mean": P.applied_mean,
            "div": P.m_diverged}.items()}
        self.get = get
        self.pos_before = s0.u_applied  # trim elevator - u_op = 0 at the first sample

    def run(self, progress) -> RunStatus:
        plant, res, n, m = self.plant, self.result, self.n, self.m
        run, g = plant.fdm.run, self.get
        pos = plant.node(plant.applied_property).get_double_value
        pos_prev = pos()
        rows, names = [], []
        for k in range(n):
            for _ in range(1 if k == 0 else m):
                if not run():
                    self._flush(rows, names, k)
                    return RunStatus(k * plant.h, "JSBSim stopped the run "
                                     "(fdm.run() returned False)")
            u_op = g["u_op"]()
            ua = (g["mean"]() if m > 1 and k else pos_prev) - u_op
            s = plant.observe(ua, g["op"]())
            tel = {"z1": g["z1"](), "z2": g["z2"](), "z3": g["z3"](), "rho": g["rho"](),
                   "lambda": g["lambda"]()}
            r, u = g["cmd"](), g["u"]()
            if k == 0:
                names = [*BASE_CHANNELS, *self.tel, *s.extras]
                for name in names:
                    res.channels[name] = np.zeros((n, 1))
            rows.append((r, s.theta, r - s.theta, s.q, s.alpha, u, s.u_applied,
                         *(tel[x] for x in self.tel), *s.extras.values()))
            pos_prev = pos()
            if (k + 1) % self.chunk == 0:
                self._flush(rows, names, k + 1)
            if progress is not None and k % 1000 == 0:
                progress(k, n)
            if g["div"]() >= 0.0:
                self._flush(rows, names, k + 1)
                return OK
        self._flush(rows, names, n)
        return OK

    def _flush(self, rows, names, k1) -> None:
        res = self.result
        k0 = store_rows(res, rows, names, k1)
        if self.observers and k1 > k0:
            for o in self.observers:
                o.on_chunk(res, k0, k1)


def _index(t_abs: float, t0: float, h: float) -> int:
    """The sample index of an absolute sim time recorded by the system (-1 for "none")."""
    return round((t_abs - t0) / h)


def _finish(plant, controller, result: RunResult, n: int, status: RunStatus,
            envelope: Envelope, progress, *, recorded: bool) -> RunResult:
    P = _props()
    v = lambda name: plant.node(name).get_double_value()  # noqa: E731
    h, t0 = plant.h, v(P.t0)
    if v(P.funnel_outside) > 0 and not getattr(controller, "widen_rho0", True):
        raise FunnelError(
            f"{controller.name}: the funnel was restarted with |x1c - z1| outside rho0 = "
            f"{controller.rho0:g} deg (eq. 14 needs |e| < rho0); raise rho0 or set widen_rho0")
    div_t = v(P.m_diverged)
    pre = ""
    done = n
    if div_t >= 0.0:  # left the envelope: the indexes as they were before that sample
        k_bad = _index(div_t, t0, h)
        pre = P.at_divergence
        s = Sample(k_bad * h, v(pre + "theta-deg") - v(P.theta_op),
                   v(pre + "q-rad_sec") * DEG, v(pre + "alpha-deg"), None,
                   mach=v(pre + "mach"), altitude_m=v(pre + "altitude-m"))
        status = RunStatus(k_bad * h, envelope.violation(s) or "outside the envelope")
        done = k_bad + 1
        if result.n_done:
            result.n_done = min(result.n_done, done)
    elif not status.ok:
        done = round(status.t_s / h) + 1
    name = {"sum-abs": P.m_sum_abs, "sum-sq": P.m_sum_sq, "sum-u2": P.m_sum_u2,
            "ct": P.m_ct, "ct-loose": P.m_ct_loose, "last-loose": P.m_last_out_loose,
            "last-tight": P.m_last_out, "in-tight": P.m_in_tight, "in-loose": P.m_in_loose,
            "max": P.m_max_ratio, "viol": P.m_violations, "clamps": P.clamps,
            "yields": P.yields}
    if pre:
        name = {k: pre + x.rsplit("/", 1)[1] for k, x in name.items()}
    val = {k: v(x) for k, x in name.items()}
    latest = done - 1 - (1 if pre else 0)  # the last sample added: outside now, the last outside

    def last_out(key: str, inside: str) -> int:
        return _index(val[key], t0, h) if val[inside] > 0.5 else latest
    acc = ScalarMetricAccumulator.from_totals(
        h, funnel=controller.has_funnel, n=done, skipped=1 if pre else 0,
        sum_abs=val["sum-abs"], sum_sq=val["sum-sq"], sum_u2=val["sum-u2"],
        ct_at=_index(val["ct"], t0, h) if val["ct"] >= 0 else -1,
        ct_loose_at=_index(val["ct-loose"], t0, h) if val["ct-loose"] >= 0 else -1,
        last_out_loose=last_out("last-loose", "in-loose"), max_ratio=val["max"],
        violations=round(val["viol"]), last_out_tight=last_out("last-tight", "in-tight"))
    counts = {"clamp_samples": round(val["clamps"]),
              "yield_samples": round(val["yields"])} if controller.has_funnel else {}
    result.metrics = acc.result(**counts)
    result.status = [status]
    if not recorded:  # the samples flown, as the Python loop says (recorded: those stored)
        result.n_done = done
    if progress is not None:
        progress(n, n)
    return result
