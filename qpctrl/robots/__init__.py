"""Robots qpctrl drives: a simulated UR5e on MuJoCo and the real arm through ur_rtde."""

from __future__ import annotations

from .disturbances import ConstantForce, Disturbance, HandSpring, Push
from .robot import Robot, RobotState
from .sim_config import HOME_Q_RAD, SimConfig
from .simulated_ur5e import SimulatedUR5e
from .ur_rtde_robot import URRobot

__all__ = [
    "HOME_Q_RAD",
    "ConstantForce",
    "Disturbance",
    "HandSpring",
    "Push",
    "Robot",
    "RobotState",
    "SimConfig",
    "SimulatedUR5e",
    "URRobot",
]
