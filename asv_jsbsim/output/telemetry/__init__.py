"""Rerun telemetry: modes (:mod:`.modes`), entity paths and colours (:mod:`.layout`), the
blueprints (:mod:`.blueprints`), the 3D vehicle (:mod:`.vehicle`), decimation and chunks
(:mod:`.chunks`), the recorder (:mod:`.recorder`, :mod:`.runlog`) and the web-viewer server
(:mod:`.server`)."""

from .blueprints import blueprint
from .chunks import keep_indices
from .layout import CONTROLLER_COLOURS, LAYOUTS, TIMELINE
from .modes import DEFAULT_CONNECT_URL, DEFAULT_MODE_TEXT, RerunMode, parse_rerun_mode
from .recorder import APP_ID, DEFAULT_RATE_HZ, Telemetry
from .server import headless, rerun_binary
from .vehicle import ATTITUDE_RATE_HZ, euler_to_quaternion_xyzw, vehicle_mesh

__all__ = ["APP_ID", "ATTITUDE_RATE_HZ", "CONTROLLER_COLOURS", "DEFAULT_CONNECT_URL",
           "DEFAULT_MODE_TEXT", "DEFAULT_RATE_HZ", "LAYOUTS", "TIMELINE", "RerunMode",
           "Telemetry", "blueprint", "euler_to_quaternion_xyzw", "headless", "keep_indices",
           "parse_rerun_mode", "rerun_binary", "vehicle_mesh"]
