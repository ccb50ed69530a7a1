"""A simulated UR5e behind the UR controller's own network interfaces (RTDE, dashboard, script).

The unmodified ur_rtde client drives it over TCP as it drives the real arm.
"""

from __future__ import annotations

from .controller import CONTROLLER_VERSION, EmulatedController
from .process import SimServerProcess
from .server import DASHBOARD_PORT, RTDE_PORT, SCRIPT_PORT, SimServer

__all__ = [
    "CONTROLLER_VERSION",
    "DASHBOARD_PORT",
    "RTDE_PORT",
    "SCRIPT_PORT",
    "EmulatedController",
    "SimServer",
    "SimServerProcess",
]
