"""asv-jsbsim: LADRC-PPC pitch control of an air-breathing supersonic vehicle on JSBSim."""

__version__ = "0.1.0"

from .runner import run_scenario
from .scenario import load_scenario

__all__ = ["__version__", "load_scenario", "run_scenario"]
