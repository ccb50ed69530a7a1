"""Conversions between UR pose vectors and SE3, in the conventions the UR controller uses.

A UR pose vector is ``(x, y, z, rx, ry, rz)``: position [m] and rotation vector
(axis * angle) [rad] of a frame in the robot's ``base`` frame, as in ``actual_TCP_pose``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin


def se3_from_pose_vector(pose: npt.ArrayLike) -> pin.SE3:
    """SE3 of a UR pose vector ``(x, y, z, rx, ry, rz)`` [m, rad]."""
    p = np.asarray(pose, dtype=float)
    if p.shape != (6,):
        raise ValueError(f"a pose vector has 6 entries (x, y, z, rx, ry, rz), got shape {p.shape}")
    return pin.SE3(pin.exp3(p[3:]), p[:3].copy())


def pose_vector_from_se3(transform: pin.SE3, out: np.ndarray | None = None) -> np.ndarray:
    """UR pose vector ``(x, y, z, rx, ry, rz)`` [m, rad] of an SE3."""
    if out is None:
        out = np.empty(6)
    out[:3] = transform.translation
    out[3:] = pin.log3(transform.rotation)
    return out


def rotate_wrench(
    rotation: np.ndarray, wrench: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """Re-express a wrench ``(fx, fy, fz, tx, ty, tz)`` in another orientation (same point).

    ``rotation`` maps the wrench's current frame into the target frame, e.g. ``R_tool_base``
    turns a wrench in base orientation into one in tool orientation.
    """
    if out is None:
        out = np.empty(6)
    out[:3] = rotation @ wrench[:3]
    out[3:] = rotation @ wrench[3:]
    return out
