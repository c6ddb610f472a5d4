"""The tuning study: each controller over an ωc × ωo map (and, with a funnel, a ρ∞ × κ map at
the scenario's ωc, ωo) on the reduced model and/or JSBSim.

Per grid point: the paper's CT and the settling times (1e-3, 1e-4, 1e-6 deg), AV, SD, ACC,
the peak elevator command rate, max |e1|/ρ, the delay margin (by simulation; on the reduced
model also from the discrete-time linearisation, :mod:`.linear`) and the response to sensor
noise σ (elevator and pitch standard deviation over the last second, ACC). The reduced model
flies each map as one vectorised batch (per-run gains); JSBSim one point per task in a process
pool. Every flight is built by :func:`asv_jsbsim.scenario.build.build_flight`.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ... import paper
from ...control.funnel import ppf
from ...output.figures import plot_tuning_maps
from ...scenario.build import PlantOptions, build_plant, controller_names
from ...scenario.schema import Scenario
from ..montecarlo.execute import process_pool, shutdown_pool
from ..variants import with_leso_order, with_sensor_noise
from .linear import LoopModel, linear_delay_margin
from .margin import WINDOW_S, fly_probed, jsbsim_margin, margin_horizon, section_search

__all__ = ["JSBSIM_GRID", "NOISE_STD_DEG", "TuneGrid", "TuningResult", "loop_model", "tune",
           "with_leso_order"]

#: Sensor noise of the noise response (deg, 1σ, white): a fifth of the paper's ρ∞.
NOISE_STD_DEG = 0.01
NOISE_SEED = 16
_W2 = 2.0 ** 0.5


@dataclass(frozen=True)
class TuneGrid:
    """The maps: ωc × ωo for every controller, ρ∞ × κ for funnel controllers."""

    omega_c: tuple[float, ...] = tuple(round(10.0 * _W2**k, 4) for k in range(-4, 4))
    omega_o: tuple[float, ...] = tuple(round(40.0 * _W2**k, 4) for k in range(-4, 4))
    rho_inf: tuple[float, ...] = (0.0125, 0.025, 0.05, 0.1, 0.2)
    kappa: tuple[float, ...] = (1.25, 2.5, 5.0, 10.0, 20.0)

    def points(self, sc: Scenario, controller: str) -> list[dict]:
        """One dict per point: its map and the four gains (the other map's at the scenario's)."""
        cfg = sc.controllers[controller]
        base = {"omega_c": cfg.omega_c, "omega_o": cfg.omega_o, "rho_inf": cfg.rho_inf,
                "kappa": cfg.kappa}
        pts = [base | {"map": "omega", "omega_c": c, "omega_o": o}
               for o in self.omega_o for c in self.omega_c]
        if cfg.kind == "ladrc_ppc":
            pts += [base | {"map": "funnel", "rho_inf": r, "kappa": k}
                    for k in self.kappa for r in self.rho_inf if r < cfg.rho0]
        return pts


#: A smaller default grid for JSBSim (one run per point and delay).
JSBSIM_GRID = TuneGrid(omega_c=(5.0, 7.0711, 10.0, 14.1421, 20.0),
                       omega_o=(20.0, 28.2843, 40.0, 56.5685, 80.0),
                       rho_inf=(0.025, 0.05, 0.1), kappa=(2.5, 5.0, 10.0))

_GAIN_KEYS = ("omega_c", "omega_o", "rho_inf", "kappa")
_METRIC_KEYS = ("ct_s", "settle_1e-3_s", "settle_1e-4_s", "settle_1e-6_s", "av_deg", "sd_deg",
                "acc_deg2_s", "max_e_over_rho", "funnel_yield_samples")


@dataclass
class TuningResult:
    """Rows per (plant, controller) and what defined them; plots and tables delegate."""

    scenario: Scenario
    rows: dict[str, dict[str, list[dict]]]
    settings: dict
    wall_s: dict = field(default_factory=dict)

    def plot(self, out_dir, *, recommended: dict | None = None) -> list:
        """The heat maps (PNG) of every plant, controller and map."""
        return plot_tuning_maps(self, out_dir, recommended=recommended)


def _row(point: dict, metrics: dict, probe_rate: float) -> dict:
    row = {k: point[k] for k in ("map", *_GAIN_KEYS)}
    row |= {k: metrics.get(k) for k in _METRIC_KEYS}
    row["peak_rate_deg_s"] = probe_rate if math.isfinite(probe_rate) else None
    return row


def loop_model(sc: Scenario, controller: str, point: dict) -> LoopModel:
    """The linearised loop of a reduced-model point about its final command (a = ∂f/∂x1).

    LADRC-PPC's slope kp/ρ is taken at ρ(t) where the simulated test compares its two
    windows (t = horizon − W; ρ∞ to < 2 % for κ ≥ 2.5, not for a slow funnel).
    """
    plant = build_plant(sc, PlantOptions(kind="reduced"))
    cfg = sc.controllers[controller]
    r_end = float(np.asarray(sc.command.sample(np.array([sc.duration_s]))).reshape(-1)[0])
    da = 1e-3
    a = (plant.total_disturbance_true(r_end + da) - plant.total_disturbance_true(r_end - da)) / (
        2 * da)
    kp = point["omega_c"] ** 2
    if cfg.kind == "ladrc_ppc":
        rho = ppf(margin_horizon(sc) - WINDOW_S, cfg.rho0, point["rho_inf"], point["kappa"])
        kp = (point["rho_inf"] * kp if cfg.kp_rule == "printed" else kp) / rho
    return LoopModel(a=float(a), b=float(plant.b_true()), b0=plant.b0, h=sc.sample_period_s,
                     omega_o=point["omega_o"], omega_c=point["omega_c"], kp_eff=kp,
                     leso_order=cfg.leso_order, discretisation=cfg.leso,
                     actuator_bandwidth_rad_s=plant.actuator.bandwidth_rad_s)


def _reduced(sc: Scenario, controller: str, points: list[dict], sigma: float) -> list[dict]:
    """The simulated part of a reduced-model map: the margin search (whose first batch holds
    the undelayed flights when the margin runs last the scenario's horizon) and the noise
    response, each a vectorised batch."""
    n = len(points)
    gains = {k: np.array([p[k] for p in points]) for k in _GAIN_KEYS}
    margins = section_search(sc, controller, gains, n)
    if margin_horizon(sc) == sc.duration_s:
        nominal, stride = margins["first"], margins["width"]
    else:
        nominal = fly_probed(sc, controller, PlantOptions(kind="reduced", n_runs=n),
                             gains=gains, duration_s=sc.duration_s)
        stride = 1
    noisy = fly_probed(with_sensor_noise(sc, sigma, NOISE_SEED), controller,
                       PlantOptions(kind="reduced", n_runs=n, sensor_seeds=[0] * n),
                       gains=gains, duration_s=sc.duration_s)
    u_std, th_std = (np.atleast_1d(x) for x in noisy.probe.tail_std())
    rate = np.atleast_1d(nominal.probe.peak_rate)  # one point: a single run on floats
    rows = []
    for i, p in enumerate(points):
        j = i * stride
        row = _row(p, nominal.result.metrics.run(j).to_dict(), float(rate[j]))
        row["stable"] = bool(nominal.tolerated[j])
        row["status"] = str(nominal.result.status[j])
        lo, hi = margins["lo"][i], margins["hi"][i]
        row["delay_margin_s"] = None if np.isnan(lo) else float(lo)
        row["delay_margin_bracket_s"] = [None if np.isnan(lo) else float(lo),
                                         None if np.isinf(hi) else float(hi)]
        if sc.controllers[controller].kind == "ladrc_ppc":  # funnel at the first test window
            rho = ppf(margin_horizon(sc) - 2 * WINDOW_S, sc.controllers[controller].rho0,
                      p["rho_inf"], p["kappa"])
            row["rho_test_over_rho_inf"] = rho / p["rho_inf"]
        m, ok = noisy.result.metrics.run(i), noisy.result.status[i].ok
        row |= {"noise_acc_deg2_s": m.acc_deg2_s,  # the tail std of a diverged run: none
                "noise_u_std_deg": float(u_std[i]) if ok else None,
                "noise_theta_std_deg": float(th_std[i]) if ok else None,
                "noise_status": str(noisy.result.status[i])}
        rows.append(row)
    return rows


def _linear(sc: Scenario, controller: str, points: list[dict]) -> list[dict]:
    """The linearised delay margin of each point (:func:`.linear.linear_delay_margin`)."""
    out = []
    for p in points:
        lin = linear_delay_margin(loop_model(sc, controller, p), substeps=sc.plant.substeps)
        out.append({"delay_margin_linear_s": lin["margin_s"], "linear_bounded": lin["bounded"]})
    return out


def jsbsim_point(sc: Scenario, controller: str, point: dict, sigma: float, substeps: int,
                 guess_s: float | None) -> dict:
    """One JSBSim grid point (a process-pool task)."""
    from ..montecarlo.execute import quiet_jsbsim

    quiet_jsbsim()
    gains = {k: point[k] for k in _GAIN_KEYS}
    nominal = fly_probed(sc, controller, PlantOptions(kind="jsbsim", loop="python"), gains=gains,
                         duration_s=sc.duration_s)
    noisy = fly_probed(with_sensor_noise(sc, sigma, NOISE_SEED), controller,
                       PlantOptions(kind="jsbsim", loop="python"),
                       gains=gains, duration_s=sc.duration_s)
    row = _row(point, nominal.result.metrics.to_dict(), float(nominal.probe.peak_rate))
    row["stable"] = bool(nominal.tolerated[0])
    row["status"] = str(nominal.result.status[0])
    known = bool(nominal.tolerated[0]) if margin_horizon(sc) == sc.duration_s else None
    mg = jsbsim_margin(sc, controller, gains, substeps=substeps, guess_s=guess_s,
                       stable0=known)
    row["delay_margin_s"] = mg["lo"]
    row["delay_margin_bracket_s"] = [mg["lo"], mg["hi"]]
    row["delay_margin_step_s"] = mg["step_s"]
    u_std, th_std = noisy.probe.tail_std()
    ok = noisy.result.status[0].ok
    row |= {"noise_acc_deg2_s": noisy.result.metrics.to_dict()["acc_deg2_s"],
            "noise_u_std_deg": float(u_std) if ok else None,
            "noise_theta_std_deg": float(th_std) if ok else None,
            "noise_status": str(noisy.result.status[0])}
    return row


def _timed(fn, *args):
    """``fn(*args)`` and the CPU seconds it took in its worker."""
    t0 = time.process_time()
    out = fn(*args)
    return out, time.process_time() - t0


class _Inline(cf.Executor):
    """Runs each task at once in this process (``workers = 1``: no pool to start)."""

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        f: cf.Future = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as err:  # handed to the caller by the future, as a pool does
            f.set_exception(err)
        return f


def tune(sc: Scenario, plants: Sequence[str] = ("reduced",),
         controllers: Sequence[str] | None = None, *, grid: TuneGrid | None = None,
         jsbsim_grid: TuneGrid | None = None, noise_std_deg: float = NOISE_STD_DEG,
         workers: int = 2, jsbsim_substeps: int = 2,
         progress: Callable[[str], None] | None = None) -> TuningResult:
    """Fly the maps of ``controllers`` (default all of ``sc``) on ``plants``.

    The reduced model's controllers run in parallel (``workers`` processes; 1: in this
    process); JSBSim points are tasks of the same pool, their margin search seeded by the
    reduced model's margin at the same point when it was flown.
    """
    say = progress or (lambda msg: None)
    names = controller_names(sc, controllers)
    grids = {"reduced": grid or TuneGrid(), "jsbsim": jsbsim_grid or grid or JSBSIM_GRID}
    cpu = {"reduced": 0.0, "jsbsim": 0.0}
    # the workers are the parallelism: one BLAS thread each (a threaded eig of a 140×140 loop
    # matrix was 15× slower than a single thread on a busy 2-core machine)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    pool = process_pool(workers) if workers > 1 else _Inline()
    try:
        rows, wall, cpu = _fly_grids(pool, sc, plants, names, grids, noise_std_deg,
                                     jsbsim_substeps, say, cpu)
    except BaseException:  # Ctrl-C: drop the queued points instead of flying them all
        shutdown_pool(pool, stopping=True)
        raise
    shutdown_pool(pool)
    settings = {"grid": {p: grids[p].__dict__ for p in plants}, "noise_std_deg": noise_std_deg,
                "noise_seed": NOISE_SEED, "jsbsim_delay_step_s": sc.sample_period_s /
                jsbsim_substeps, "paper_gains": paper.GAINS, "controllers": names,
                "plants": list(plants), "workers": workers,
                "cpu_s": {p: cpu[p] for p in plants}}
    return TuningResult(sc, rows, settings, wall)


def _fly_grids(pool, sc, plants, names, grids, noise_std_deg, jsbsim_substeps, say, cpu):
    """The grid points of each plant, flown on ``pool``: (rows, wall times, CPU times)."""
    rows: dict[str, dict[str, list[dict]]] = {}
    wall: dict[str, float] = {}
    if "reduced" in plants:
        t0 = time.perf_counter()
        say(f"reduced model: {', '.join(names)} ...")
        # one task per controller (both maps in one batch: the per-sample cost of a batch
        # is mostly a fixed overhead), the linearisation in chunks of 16 points
        pts = {n: grids["reduced"].points(sc, n) for n in names}
        sims = {n: [pool.submit(_timed, _reduced, sc, n, pts[n], noise_std_deg)]
                for n in names}
        lins = {n: [pool.submit(_timed, _linear, sc, n, pts[n][i:i + 16])
                    for i in range(0, len(pts[n]), 16)] for n in names}
        rows["reduced"] = {}
        for n in names:
            sim = [f.result() for f in sims[n]]
            lin = [f.result() for f in lins[n]]
            cpu["reduced"] += sum(c for _, c in sim + lin)
            rows["reduced"][n] = [a | b for a, b in zip(
                [r for rs, _ in sim for r in rs], [r for rs, _ in lin for r in rs],
                strict=True)]
        wall["reduced"] = time.perf_counter() - t0
    if "jsbsim" in plants:
        t0 = time.perf_counter()
        guess = {(n, tuple(r[k] for k in _GAIN_KEYS)): r["delay_margin_s"]
                 for n, rs in rows.get("reduced", {}).items() for r in rs}
        jobs = {n: [pool.submit(_timed, jsbsim_point, sc, n, p, noise_std_deg,
                                jsbsim_substeps,
                                guess.get((n, tuple(p[k] for k in _GAIN_KEYS))))
                    for p in grids["jsbsim"].points(sc, n)] for n in names}
        say(f"JSBSim: {sum(len(v) for v in jobs.values())} points ...")
        done = {n: [f.result() for f in fs] for n, fs in jobs.items()}
        rows["jsbsim"] = {n: [r for r, _ in v] for n, v in done.items()}
        cpu["jsbsim"] = sum(c for v in done.values() for _, c in v)
        wall["jsbsim"] = time.perf_counter() - t0
    return rows, wall, cpu
