"""Nominal TCP motions the admittance is compliant about: hold a pose, follow a circle."""

from __future__ import annotations

from .base import Reference
from .circle import CircleGeometry, CircleReference, PathFollowing
from .factory import make_reference
from .hold import HoldReference

__all__ = [
    "CircleGeometry",
    "CircleReference",
    "HoldReference",
    "PathFollowing",
    "Reference",
    "make_reference",
]
