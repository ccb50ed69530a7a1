"""The seed project's impedance controller, reproduced as the baseline qpctrl is compared with."""

from __future__ import annotations

from .seed_controller import SeedController, matched_alpha
from .waypoints import clik_circle_waypoints, clik_step

__all__ = ["SeedController", "clik_circle_waypoints", "clik_step", "matched_alpha"]
