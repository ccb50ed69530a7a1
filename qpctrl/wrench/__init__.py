"""The wrench pipeline: bias, filters, admittance (one cycle: bias -> filter -> admittance).

The input everywhere is ``wrench_tcp_base``: force [N] and torque [Nm] at the TCP in base
orientation, as the UR reports ``actual_TCP_force``.
"""

from __future__ import annotations

from .admittance import Admittance, AdmittanceOffset
from .bias import BiasCalibration, NotStillError, ToolPayload, calibrate_bias
from .butterworth import ButterworthFilter
from .chain import FilterChain
from .factory import FILTERS, make_filter
from .filter import (
    DEFAULT_VALID_RANGE,
    SENSOR_RANGE_WRENCH,
    UR_NOISE_STD_WRENCH,
    WrenchFilter,
)
from .kalman import KalmanWrenchFilter
from .simple import ExponentialMovingAverage, NoFilter
from .steps import Deadband, Saturation

__all__ = [
    "DEFAULT_VALID_RANGE",
    "FILTERS",
    "SENSOR_RANGE_WRENCH",
    "UR_NOISE_STD_WRENCH",
    "Admittance",
    "AdmittanceOffset",
    "BiasCalibration",
    "ButterworthFilter",
    "Deadband",
    "ExponentialMovingAverage",
    "FilterChain",
    "KalmanWrenchFilter",
    "NoFilter",
    "NotStillError",
    "Saturation",
    "ToolPayload",
    "WrenchFilter",
    "calibrate_bias",
    "make_filter",
]
