"""Validation of the reduced model against the JSBSim 6-DOF: configurations
(:mod:`.configurations`), closed-loop pairs (:mod:`.pairs`), linearisation
(:mod:`.linearisation`), the report (:mod:`.report`) and the regression gate (:mod:`.gate`,
:mod:`.tolerances`, :mod:`.quantities`)."""

from .configurations import CONFIGURATIONS, PAPER_ABLATION, Configuration, configuration
from .gate import GateResult, run_gate
from .linearisation import linearisation_point, linearisation_sweep
from .pairs import (
    DEFAULT_CONTROLLER,
    DEFAULT_SCENARIOS,
    PairRun,
    ScenarioValidation,
    compare_runs,
    numerics_study,
    run_pair,
    validate,
    validate_scenario,
)
from .report import ablation_table
from .tolerances import Tolerances, load_tolerances

__all__ = ["CONFIGURATIONS", "DEFAULT_CONTROLLER", "DEFAULT_SCENARIOS", "PAPER_ABLATION",
           "Configuration", "GateResult", "PairRun", "ScenarioValidation", "Tolerances",
           "ablation_table", "compare_runs", "configuration", "linearisation_point",
           "linearisation_sweep", "load_tolerances", "numerics_study", "run_gate", "run_pair",
           "validate", "validate_scenario"]
