"""The paper's published results (Ming & Wang 2020, Tables 1–3), for side-by-side reports."""

from __future__ import annotations

CITATION = ("Ming & Wang (2020), A Novel Linear Active Disturbance Rejection Control Design for "
            "Air-Breathing Supersonic Vehicle Attitude System with Prescribed Performance, "
            "Int. J. Aerospace Eng.")

#: Tables 1 (Case 1, nominal) and 2 (Case 2, perturbed + Δ2 step). Units: s, deg, deg, (u² s).
TABLES: dict[str, dict[str, dict[str, float]]] = {
    "case1": {
        "ladrc": {"ct_s": 2.65, "av_deg": 0.07, "sd_deg": 0.18, "acc_deg2_s": 1.26},
        "ladrc_ppc": {"ct_s": 0.99, "av_deg": 0.03, "sd_deg": 0.14, "acc_deg2_s": 1.30},
    },
    "case2": {
        "ladrc": {"ct_s": 2.74, "av_deg": 0.07, "sd_deg": 0.18, "acc_deg2_s": 1.06},
        "ladrc_ppc": {"ct_s": 1.10, "av_deg": 0.03, "sd_deg": 0.14, "acc_deg2_s": 1.10},
    },
}

#: Table 3 (Case 3, 1000-run Monte Carlo): mean μ and σ of CT, AV and ACC.
TABLE3: dict[str, dict[str, dict[str, float]]] = {
    "ladrc": {"ct_s": {"mean": 2.7257, "std": 0.1022}, "av_deg": {"mean": 0.0641, "std": 0.0015},
              "acc_deg2_s": {"mean": 1.2270, "std": 0.2253}},
    "ladrc_ppc": {"ct_s": {"mean": 1.0710, "std": 0.0750},
                  "av_deg": {"mean": 0.0374, "std": 0.0007},
                  "acc_deg2_s": {"mean": 1.2880, "std": 0.2353}},
}

METRIC_LABELS = {"ct_s": "CT t_c [s]", "av_deg": "AV μe [deg]", "sd_deg": "SD σe [deg]",
                 "acc_deg2_s": "ACC Q [deg²·s]"}

#: The paper's controller parameters (§4.2): bandwidths and funnel (marked on tuning maps).
GAINS = {"omega_o": 40.0, "omega_c": 10.0, "rho0": 1.5, "rho_inf": 0.05, "kappa": 5.0}
