"""One ProxSuite dense QP with box constraints, created once, updated in place, warm-started."""

from __future__ import annotations

import numpy as np
import proxsuite

#: Absolute stopping tolerance on the primal and dual residuals [units of g, rad/s].
#: ProxSuite's default 1e-5 lets a warm start stop on the previous cycle's solution: from one
#: 2 ms cycle to the next the gradient moves by only ~1e-4..1e-3, so the old solution already
#: "converges" and the command lags the target. 1e-9 is far below any per-cycle change and
#: still well above double precision for the 6x6 problem.
EPS_ABS = 1e-9
#: Relative tolerance: 0 so that the absolute tolerance alone decides (no scale-dependent stop).
EPS_REL = 0.0
#: ProxSuite does not check complementarity by default: with box constraints it then reports
#: PROXQP_SOLVED at points up to ~4e-5 away from the optimum (residuals 1e-10, a box bound
#: "active" in the dual but not in the primal). Checking the duality gap removes that.
EPS_DUALITY_GAP_ABS = 1e-9
#: Proximal regularisation of the primal variable (default 1e-6). A warm start keeps the
#: previous x as the proximal centre; 1e-10 lets one iteration leave it instead of two on
#: the circle (measured: 2 -> 1 iteration, ~13 -> ~10 us, solution error 3e-11 -> 5e-11 rad/s).
RHO = 1e-10
#: Iteration caps (outer and inner; ProxSuite's defaults are 10000 and 1500): a 6-variable box
#: QP converges in 1-8 iterations here; hitting a cap is a failure reported as such, not a
#: stall of the control loop (with the defaults a NaN Hessian takes ~1 s).
MAX_ITER = 50
MAX_ITER_IN = 20

_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


class ProxsuiteBoxSolver:
    """ProxSuite ``proxqp.dense.QP(n, 0, 0, box_constraints=True)`` used every cycle.

    Args:
        n: Number of variables.
        eps_abs, eps_rel: Stopping tolerances on the residuals (see :data:`EPS_ABS`).
        eps_duality_gap_abs: Duality-gap tolerance; ``None`` leaves ProxSuite's default (no
            duality-gap check).
        rho: Proximal regularisation (see :data:`RHO`; ProxSuite's default is 1e-6).

    The first call initialises the QP; each later call updates ``H``, ``g`` and the box in
    place and warm-starts from the previous primal-dual solution.
    """

    name = "proxsuite"

    def __init__(
        self,
        n: int = 6,
        eps_abs: float = EPS_ABS,
        eps_rel: float = EPS_REL,
        eps_duality_gap_abs: float | None = EPS_DUALITY_GAP_ABS,
        rho: float = RHO,
    ) -> None:
        self.n = n
        self.eps_abs = eps_abs
        self.eps_rel = eps_rel
        self.eps_duality_gap_abs = eps_duality_gap_abs
        self.rho = rho
        # Iterations of a failed solve, kept across the reset that follows it.
        self._failed_iterations: int | None = None
        self._set_qp(self._make_qp())

    @property
    def iterations(self) -> int:
        """Iterations of the last solve (0 before the first one)."""
        if self._failed_iterations is not None:
            return self._failed_iterations
        return int(self._info.iter)

    def _set_qp(self, qp: proxsuite.proxqp.dense.QP) -> None:
        self._qp = qp
        self._initialised = False
        # Live views of the results (they keep the QP alive and follow every solve): reading
        # them costs no binding call per cycle.
        self._x = qp.results.x
        self._info = qp.results.info

    def _make_qp(self) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(self.n, 0, 0, True)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = self.eps_rel
        qp.settings.max_iter = MAX_ITER
        qp.settings.max_iter_in = MAX_ITER_IN
        qp.settings.default_rho = self.rho
        if self.eps_duality_gap_abs is not None:
            qp.settings.check_duality_gap = True
            qp.settings.eps_duality_gap_abs = self.eps_duality_gap_abs
            qp.settings.eps_duality_gap_rel = 0.0
        qp.settings.verbose = False
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        return qp

    def reset(self) -> None:
        """Start the next solve cold, from a freshly created QP."""
        self._set_qp(self._make_qp())

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        x_out: np.ndarray,
    ) -> bool:
        """Solve the box QP; True when ProxSuite reports PROXQP_SOLVED."""
        qp = self._qp
        try:
            if self._initialised:
                qp.update(H=H, g=g, l_box=lower, u_box=upper)
            else:
                qp.init(H, g, None, None, None, None, None, lower, upper)
                self._initialised = True
                self._failed_iterations = None
            qp.solve()
        except (RuntimeError, ValueError):
            # ProxSuite raises on malformed input (e.g. NaN detected in checks); start over.
            self._failed_iterations = self.iterations
            self.reset()
            return False
        x_out[:] = self._x
        if self._info.status != _SOLVED:
            # A bad iterate must not seed the next cycle.
            self._failed_iterations = int(self._info.iter)
            self.reset()
            return False
        return True
