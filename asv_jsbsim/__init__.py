"""asv-jsbsim: LADRC-PPC pitch control of an air-breathing supersonic vehicle on JSBSim."""

__version__ = "0.1.0"
