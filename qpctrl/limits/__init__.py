"""Limits: hard bounds on joint velocity, reduced to one never-empty box per cycle."""

from __future__ import annotations

from .acceleration_limit import AccelerationLimit
from .joint_box import JointBox, joint_box
from .limit import Limit
from .position_limit import PositionLimit
from .velocity_limit import VelocityLimit

__all__ = [
    "AccelerationLimit",
    "JointBox",
    "Limit",
    "PositionLimit",
    "VelocityLimit",
    "joint_box",
]
