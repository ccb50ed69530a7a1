"""The box-QP solver protocol the controller calls once per cycle."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class BoxQPSolver(Protocol):
    """Solves ``min 1/2 x^T H x + g^T x  s.t.  lower <= x <= upper`` for x in R^n.

    Implementations keep their state between calls (warm start) and never raise for a
    numerical failure: they return False and leave ``x_out`` unspecified.
    """

    name: str

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        x_out: np.ndarray,
    ) -> bool:
        """Write the solution into ``x_out``; True if the solver reports success."""
        ...

    def reset(self) -> None:
        """Forget the warm start (e.g. after a fallback or a jump of the state)."""
        ...
