"""The quantities the regression gate checks, taken from a validation comparison.

Two scopes: a scenario (the closed loop on both plants, :func:`.pairs.compare_runs`) and
``linearisation`` (JSBSim's linear model at the cruise point against eq. 4,
:func:`.linearisation.linearisation_point`). Closed-loop quantities are the response
differences of :data:`RESPONSE` and, for every numeric metric K of both runs (eqs. 52–54 and
ours), ``d_K`` = JSBSim − reduced and ``rel_d_K`` = (JSBSim − reduced)/|reduced|. A quantity
that cannot be formed (a CT that did not converge, a zero reference) is None.
"""

from __future__ import annotations

import re
from functools import lru_cache

from ...sim.metrics import MetricAccumulator

__all__ = ["LINEAR", "LINEARISATION", "RESPONSE", "closed_loop_quantities", "describe",
           "is_known", "linear_quantities", "metric_keys"]

#: The scope name of the linearisation quantities in tolerance and baseline files.
LINEARISATION = "linearisation"

#: name → (key of the comparison dict, description); Δ = JSBSim − reduced model.
RESPONSE: dict[str, tuple[str, str]] = {
    "max_dtheta_deg": ("max_abs_dtheta_deg", "max |Δϑ| [deg]"),
    "rms_dtheta_deg": ("rms_dtheta_deg", "RMS Δϑ [deg]"),
    "max_dalpha_deg": ("max_abs_dalpha_deg", "max |Δα| (α − α_trim against x1) [deg]"),
    "max_ddelta_deg": ("max_abs_delevator_deg", "max |Δδ| of the command [deg]"),
    "rms_ddelta_deg": ("rms_delevator_deg", "RMS Δδ of the command [deg]"),
}
#: name → (key of a linearisation_point entry, description).
LINEAR: dict[str, tuple[str, str]] = {
    "a_q_alpha_rel_err": ("A_q_alpha_rel_err", "JSBSim A[q,α] / reduced ∂f/∂α − 1"),
    "b_q_delta_rel_err": ("B_rel_err", "JSBSim B[q,δ] / reduced b − 1"),
    "pole_rel_err": ("pole_rel_err", "|s_JSBSim − s_reduced| / |s_reduced|, short period"),
    "pole_analytic_rel_err": ("poles_analytic_rel_err",
                              "JSBSim's pole against reduced + Zα, Mq from the aircraft data"),
    "omega_n_rel_diff": ("omega_n_rel_diff", "JSBSim ωn / reduced ω − 1"),
    "zeta_jsbsim": ("zeta_jsbsim", "JSBSim's short-period damping ζ (reduced model: 0)"),
    "z_alpha_per_s": ("Z_alpha_per_s", "JSBSim's Zα [1/s] (reduced model: 0)"),
    "m_q_per_s": ("M_q_per_s", "JSBSim's Mq [1/s] (reduced model: 0)"),
}
_METRIC = re.compile(r"^(rel_)?d_([A-Za-z0-9_.-]+)$")


@lru_cache(maxsize=1)
def metric_keys() -> tuple[str, ...]:
    """The numeric metric keys a LADRC-PPC run reports (from the metrics code itself)."""
    acc = MetricAccumulator(1, 1e-3, funnel=True)
    acc.add(0.0, 0.0, 1.0)
    d = acc.result().to_dict()
    return tuple(k for k, v in d.items() if not isinstance(v, bool))


def is_known(scope: str, name: str) -> bool:
    """Whether ``name`` is a quantity of ``scope`` (a scenario or :data:`LINEARISATION`)."""
    if scope == LINEARISATION:
        return name in LINEAR
    m = _METRIC.match(name)
    return name in RESPONSE or (m is not None and m.group(2) in metric_keys())


def describe(name: str) -> str:
    """A one-line description of a quantity."""
    if name in RESPONSE:
        return RESPONSE[name][1]
    if name in LINEAR:
        return LINEAR[name][1]
    m = _METRIC.match(name)
    if m:
        return (f"({m.group(2)} JSBSim − reduced) / |reduced|" if m.group(1)
                else f"{m.group(2)}: JSBSim − reduced")
    return name


def _num(x) -> float | None:
    return None if x is None or isinstance(x, bool) else float(x)


def closed_loop_quantities(comparison: dict) -> dict[str, float | None]:
    """Every closed-loop quantity of one configuration's comparison dict."""
    out = {name: _num(comparison.get(key)) for name, (key, _) in RESPONSE.items()}
    mj, mr = comparison["metrics_jsbsim"], comparison["metrics_reduced"]
    for k in mj:
        if k not in mr or isinstance(mj[k], bool) or isinstance(mr[k], bool):
            continue
        j, r = _num(mj[k]), _num(mr[k])
        d = None if j is None or r is None else j - r
        out[f"d_{k}"] = d
        out[f"rel_d_{k}"] = None if d is None or r == 0 else d / abs(r)
    return out


def linear_quantities(entry: dict) -> dict[str, float | None]:
    """Every linearisation quantity of one configuration of a linearisation_point."""
    return {name: _num(entry.get(key)) for name, (key, _) in LINEAR.items()}
