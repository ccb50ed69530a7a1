"""Robots qpctrl drives: a simulated UR5e on MuJoCo and the real arm through ur_rtde."""

from __future__ import annotations

from .robot import Robot, RobotState

__all__ = ["Robot", "RobotState"]
