"""The quintic smoothstep used to start motions smoothly, with its derivative and integral.

``S(x) = 6x^5 - 15x^4 + 10x^3`` on [0, 1] goes from 0 to 1 with zero first and second
derivatives at both ends, so a motion scaled by it starts and ends with zero velocity and
acceleration and a bounded jerk.
"""

from __future__ import annotations


def smoothstep(x: float) -> float:
    """S(x), clamped to 0 below 0 and 1 above 1."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def smoothstep_rate(x: float) -> float:
    """dS/dx = 30 x^2 (1 - x)^2 on [0, 1], 0 outside."""
    if x <= 0.0 or x >= 1.0:
        return 0.0
    return 30.0 * x * x * (1.0 - x) * (1.0 - x)


def smoothstep_integral(x: float) -> float:
    """Integral of S from 0 to x: x^6 - 3x^5 + 2.5x^4 on [0, 1], then 0.5 + (x - 1)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 0.5 + (x - 1.0)
    return x * x * x * x * (2.5 + x * (-3.0 + x))
