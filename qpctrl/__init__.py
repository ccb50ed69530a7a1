"""qpctrl: a QP-based admittance controller for Universal Robots e-Series arms.

The public API: compose a :class:`VelocityController` from costs and limits, feed it through an
:class:`AdmittanceController` (wrench filter + admittance + reference), and run it on a
:class:`SimulatedUR5e` or a :class:`URRobot` with :func:`run_loop`.
"""

from __future__ import annotations

import os

# Every matrix of a cycle is 6x6 or smaller: BLAS threads only add latency (and, next to a
# simulator or sim-server on two cores, stalls of tens of ms). Set before numpy loads; a value
# the user exported wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .admittance_controller import AdmittanceController
from .baseline import SeedController
from .controller import ControlStep, SolveStatus, VelocityController
from .costs import Cost, DampingCost, FrameCost, PostureCost, ResidualCost
from .exceptions import (
    ConfigurationError,
    LogFormatError,
    ModelError,
    NotStillError,
    QpctrlError,
    RobotConnectionError,
    RobotError,
    SafetyStopError,
    SimServerError,
    TaskFileError,
)
from .limits import (
    AccelerationLimit,
    JointBox,
    Limit,
    PositionLimit,
    VelocityLimit,
    joint_box,
)
from .logfiles import WrenchLog, read_wrench_log
from .model import JOINT_NAMES, RobotModel, default_urdf_path
from .references import CircleReference, HoldReference
from .robots import (
    ConstantForce,
    HandSpring,
    Push,
    Robot,
    RobotState,
    SimConfig,
    SimulatedUR5e,
    URRobot,
)
from .runner import CycleCommand, CycleController, RunResult, run_loop
from .solvers import SOLVER_NAMES, make_solver
from .spatial import pose_vector_from_se3, rotate_wrench, se3_from_pose_vector
from .taskfile import TaskSpec, load_task
from .wrench import (
    Admittance,
    AdmittanceOffset,
    BiasCalibration,
    ButterworthFilter,
    Deadband,
    ExponentialMovingAverage,
    FilterChain,
    KalmanWrenchFilter,
    NoFilter,
    Saturation,
    ToolPayload,
    WrenchFilter,
    calibrate_bias,
    make_filter,
)

__all__ = [
    "JOINT_NAMES",
    "SOLVER_NAMES",
    "AccelerationLimit",
    "Admittance",
    "AdmittanceController",
    "AdmittanceOffset",
    "BiasCalibration",
    "ButterworthFilter",
    "CircleReference",
    "ConfigurationError",
    "ConstantForce",
    "ControlStep",
    "Cost",
    "CycleCommand",
    "CycleController",
    "DampingCost",
    "Deadband",
    "ExponentialMovingAverage",
    "FilterChain",
    "FrameCost",
    "HandSpring",
    "HoldReference",
    "JointBox",
    "KalmanWrenchFilter",
    "Limit",
    "LogFormatError",
    "ModelError",
    "NoFilter",
    "NotStillError",
    "PositionLimit",
    "PostureCost",
    "Push",
    "QpctrlError",
    "ResidualCost",
    "Robot",
    "RobotConnectionError",
    "RobotError",
    "RobotModel",
    "RobotState",
    "RunResult",
    "SafetyStopError",
    "Saturation",
    "SeedController",
    "SimConfig",
    "SimServerError",
    "SimulatedUR5e",
    "SolveStatus",
    "TaskFileError",
    "TaskSpec",
    "ToolPayload",
    "URRobot",
    "VelocityController",
    "VelocityLimit",
    "WrenchFilter",
    "WrenchLog",
    "calibrate_bias",
    "default_urdf_path",
    "joint_box",
    "load_task",
    "make_filter",
    "make_solver",
    "pose_vector_from_se3",
    "read_wrench_log",
    "rotate_wrench",
    "run_loop",
    "se3_from_pose_vector",
]
