"""qpctrl: a QP-based admittance controller for Universal Robots e-Series arms."""

from __future__ import annotations

from .exceptions import ConfigurationError, ModelError, QpctrlError
from .model import JOINT_NAMES, RobotModel, default_urdf_path
from .spatial import pose_vector_from_se3, rotate_wrench, se3_from_pose_vector

__all__ = [
    "JOINT_NAMES",
    "ConfigurationError",
    "ModelError",
    "QpctrlError",
    "RobotModel",
    "default_urdf_path",
    "pose_vector_from_se3",
    "rotate_wrench",
    "se3_from_pose_vector",
]
