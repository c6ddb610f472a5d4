"""``asv-jsbsim tune``: the tuning study (ωc × ωo, ρ∞ × κ) with delay margins and noise.

    asv-jsbsim tune case1_nominal                      # reduced model, 8 × 8 (+ 5 × 5 funnel)
    asv-jsbsim tune case1_nominal --plant both         # and JSBSim (5 × 5 + 3 × 3)
    asv-jsbsim tune case1_nominal --omega-c 5,10,20 --omega-o 20,40,80 --leso-order 4
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import EXIT_OK, UsageError
from ..files import output_folder
from ..studies.tuning.report import summary_text, write_report
from ..studies.tuning.study import JSBSIM_GRID, NOISE_STD_DEG, TuneGrid, tune, with_leso_order
from .common import GLOBAL_FLAGS, add_out_flags, log, scenario_and_controllers

__all__ = ["cmd_tune", "register"]


def _floats(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"not a comma-separated list of numbers: {text!r}") from None
    if not values or not all(0 < v < 1e4 for v in values):
        raise argparse.ArgumentTypeError(f"give positive values below 1e4: {text!r}")
    return tuple(sorted(set(values)))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("tune", parents=[GLOBAL_FLAGS],
                       help="tuning study: ωc × ωo (and ρ∞ × κ) maps with delay margins, noise "
                            "response and a recommended tuning per plant",
                       description="Fly the scenario's controllers over a grid of gains on the "
                       "reduced model (vectorised) and/or JSBSim (parallel); write tuning.json, "
                       "tuning.md and heat maps.")
    p.add_argument("scenario", help="a .toml file or a shipped scenario name")
    p.add_argument("--plant", choices=["reduced", "jsbsim", "both"], default="reduced",
                   help="plant(s) (default reduced)")
    p.add_argument("--controller", default="all",
                   help="controllers of the scenario, comma-separated, or all (default all)")
    p.add_argument("--omega-c", type=_floats, default=None, metavar="LIST",
                   help="ωc values, comma-separated (default 2.5 … 28.3, ×√2)")
    p.add_argument("--omega-o", type=_floats, default=None, metavar="LIST",
                   help="ωo values (default 10 … 113, ×√2)")
    p.add_argument("--rho-inf", type=_floats, default=None, metavar="LIST",
                   help="ρ∞ values for funnel controllers, deg (default 0.0125 … 0.2)")
    p.add_argument("--kappa", type=_floats, default=None, metavar="LIST",
                   help="κ values for funnel controllers, 1/s (default 1.25 … 20)")
    p.add_argument("--leso-order", type=int, choices=(3, 4), default=None,
                   help="give every controller this LESO (default: the scenario's)")
    p.add_argument("--noise", type=float, default=NOISE_STD_DEG, metavar="DEG",
                   help=f"sensor noise σ of the noise response (default {NOISE_STD_DEG:g} deg)")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    p.add_argument("--jsbsim-substeps", type=int, default=2, metavar="S",
                   help="JSBSim delay grid h/S (default 2: 0.5 ms at h = 1 ms)")
    p.add_argument("--no-figures", action="store_true", help="skip the heat maps")
    add_out_flags(p, "out/tune-<scenario>")
    p.set_defaults(func=cmd_tune)


def _grid(args: argparse.Namespace, base: TuneGrid) -> TuneGrid:
    pick = {k: getattr(args, k) for k in ("omega_c", "omega_o", "rho_inf", "kappa")}
    return TuneGrid(**{k: v if v is not None else getattr(base, k) for k, v in pick.items()})


def cmd_tune(args: argparse.Namespace) -> int:
    if not 1 <= args.workers <= 64:
        raise UsageError(f"--workers must be between 1 and 64 (got {args.workers})")
    if not 1 <= args.jsbsim_substeps <= 20:
        raise UsageError(f"--jsbsim-substeps must be between 1 and 20 "
                         f"(got {args.jsbsim_substeps})")
    if not 0 < args.noise <= 1.0:
        raise UsageError(f"--noise must be in (0, 1] deg (got {args.noise})")
    sc, names = scenario_and_controllers(args.scenario, args.controller.split(","))
    grid, jsbsim_grid = _grid(args, TuneGrid()), _grid(args, JSBSIM_GRID)
    top = max(max(grid.rho_inf), max(jsbsim_grid.rho_inf))
    for name in names:
        c = sc.controllers[name]
        if c.kind == "ladrc_ppc" and top >= c.rho0:
            raise UsageError(f"rho_inf {top:g} (--rho-inf): the funnel of {name} needs "
                             f"rho_inf < rho0 = {c.rho0:g} deg (eq. 14)")
    if args.leso_order is not None:
        sc = with_leso_order(sc, args.leso_order)
    plants = ["reduced", "jsbsim"] if args.plant == "both" else [args.plant]
    out_dir = args.out or Path(f"out/tune-{sc.name}")
    with output_folder(out_dir, overwrite=args.overwrite, command="asv-jsbsim tune") as out:
        t0 = time.perf_counter()
        result = tune(sc, plants, names, grid=grid, jsbsim_grid=jsbsim_grid,
                      noise_std_deg=args.noise,
                      workers=args.workers, jsbsim_substeps=args.jsbsim_substeps,
                      progress=log.info)
        doc = write_report(result, out)
        if not args.no_figures:
            result.plot(out, recommended=doc["recommended"])
        wall = time.perf_counter() - t0
    print(summary_text(result, doc["recommended"]))
    print(f"\n{wall:.1f} s; wrote tuning.json, tuning.md"
          + ("" if args.no_figures else " and heat maps") + f" to {out}")
    return EXIT_OK
