"""Costs: the soft, weighted least-squares terms of the velocity QP."""

from __future__ import annotations

from .cost import Cost, ResidualCost
from .damping_cost import DampingCost
from .frame_cost import FrameCost
from .posture_cost import PostureCost

__all__ = ["Cost", "DampingCost", "FrameCost", "PostureCost", "ResidualCost"]
