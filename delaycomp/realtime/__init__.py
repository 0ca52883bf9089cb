"""A real-time loop across processes: the plant and the controller in two processes exchanging
y(k) and u(k) over UDP at a wall-clock period, with an optional injected network delay.

Protocol, timing rules and the equivalence to the simulator: docs/methods/realtime.md.
"""

from .controller_server import run_controller
from .link import Link, parse_address
from .messages import Datagram, Kind
from .network import DelayLine, NetworkDelay
from .pacing import Ticker, jitter_stats
from .peers import ControllerLike, PlantLike, load_controller, load_plant, warm_up
from .plant_server import DEADLINE, run_plant
from .records import ControllerRecord, PlantRecord
from .reference import case_name, simulated_case
from .report import LoopReport, expected_u_index, loop_report, replay_controller, replay_plant
from .session import RealtimeRun, full_report, record_paths, run_realtime, steps_for

__all__ = [
    "DEADLINE",
    "ControllerLike",
    "ControllerRecord",
    "Datagram",
    "DelayLine",
    "Kind",
    "Link",
    "LoopReport",
    "NetworkDelay",
    "PlantLike",
    "PlantRecord",
    "RealtimeRun",
    "Ticker",
    "case_name",
    "expected_u_index",
    "full_report",
    "jitter_stats",
    "load_controller",
    "load_plant",
    "loop_report",
    "parse_address",
    "record_paths",
    "replay_controller",
    "replay_plant",
    "run_controller",
    "run_plant",
    "run_realtime",
    "simulated_case",
    "steps_for",
    "warm_up",
]
