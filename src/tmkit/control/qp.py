"""The correction QP: velocity-level tracking with a workspace term (in the style of
mink and pink), solved by Clarabel, set up once and updated on every tick where a bound
is active (the other ticks have an exact answer in closed form: below).

Over the velocities ``v`` (k,) of the joints that move one end effector, per tick::

    minimize   ‖J v − t‖²_W  +  ‖v − v_ref‖²  +  λ‖v‖²
    subject to lo ≤ v ≤ hi

``J`` (6×k) is the end effector's Jacobian, ``t`` (6,) the twist it should have (the
plan's own motion plus a gain times the workspace error), ``W`` a diagonal weight
(zero rows switch the workspace term off), ``v_ref`` the velocity the joint reference
asks for, and ``lo``/``hi`` the box of position, velocity and acceleration limits. In
Clarabel's form ``½vᵀPv + qᵀv`` with ``P = JᵀWJ + (1+λ)I`` and ``q = −(JᵀWt + v_ref)``;
the box is ``[I; −I] v + s = [hi; −lo]``, ``s ≥ 0``. ``P`` is passed as its dense upper
triangle (structural zeros kept), so its pattern never changes and every tick is a
data update. Working in velocities (rad/s) rather than per-tick increments keeps the
numbers near 1, where the solver's tolerances are meant to work.

When every workspace weight is zero (no end-effector task: most ticks of a plan), ``P``
is ``(1+λ)I`` and the problem separates by joint: its exact minimizer is
``clip(v_ref / (1+λ), lo, hi)``, computed directly instead of by Clarabel (and
counted in ``separable``).

Otherwise the unconstrained minimizer ``−P⁻¹q`` comes first, by a Cholesky solve
(LAPACK ``dposv``, in place: ``P`` is positive definite since ``λ ≥ 0``). When it lies
in the box, no bound is active and it is the QP's exact minimizer (the KKT conditions
hold with zero multipliers), so it is the answer (counted in ``interior``). Only a tick
whose unconstrained step would leave the box goes to Clarabel.

Should Clarabel not solve (iteration or time limit: a guard against pathological data),
projected gradient on the same problem gives the answer (from ``v_ref`` clipped into the
box, a fixed number of steps of length 1/L, L a Gershgorin bound of P's largest
eigenvalue), and ``failures`` counts it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.control.errors import ControlError

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class QPSettings:
    """``regularization`` λ; solver tolerances; ``time_limit`` s per solve; steps of the
    fallback."""

    regularization: float = 1e-4
    tolerance: float = 1e-7
    max_iterations: int = 50
    time_limit: float = 0.05
    fallback_iterations: int = 200

    def __post_init__(self) -> None:
        if not self.regularization >= 0.0:
            raise ControlError(f"the QP regularization must be ≥ 0, got {self.regularization}")
        if not (
            self.tolerance > 0.0
            and self.max_iterations > 0
            and self.time_limit > 0.0
            and self.fallback_iterations > 0
        ):
            raise ControlError("QP tolerance, iteration and time limits must be above 0")


class CorrectionQP:
    """The QP over ``k`` joint velocities with a ``rows``-row workspace term."""

    def __init__(self, k: int, rows: int = 6, settings: QPSettings | None = None) -> None:
        import clarabel
        from scipy import sparse
        from scipy.linalg import lapack

        if k < 1 or rows < 1:
            raise ControlError(f"a QP needs at least one variable and row, got {k} and {rows}")
        self.k, self.rows = k, rows
        self.settings = settings or QPSettings()
        upper_rows, upper_cols = np.triu_indices(k)
        # CSC order of the upper triangle: column by column, rows ascending.
        order = np.lexsort((upper_rows, upper_cols))
        self._upper = (upper_rows[order] * k + upper_cols[order]).astype(np.intp)
        self._H = np.eye(k)
        self._H_flat = self._H.reshape(-1)
        self._H_diagonal = self._H_flat[:: k + 1]
        self._P_data = np.zeros(len(self._upper))
        self._q = np.zeros(k)
        self._b = np.zeros(2 * k)
        self._b_upper, self._b_lower = self._b[:k], self._b[k:]
        self._JW = np.zeros((rows, k))
        self._weights = np.zeros((rows, 1))
        self._weights_flat = self._weights.reshape(rows)
        self._JWt = self._JW.T
        self.x = np.zeros(k)
        self._gradient = np.zeros(k)
        self._H_abs = np.zeros((k, k))
        # The Cholesky solve works in place on Fortran-ordered copies of P and −q.
        self._dposv = lapack.dposv
        self._H_factor = np.zeros((k, k), order="F")
        self._x_free = np.zeros(k)
        self._outside = np.zeros(k, dtype=bool)
        self._row_sums = np.zeros(k)
        np.take(self._H_flat, self._upper, out=self._P_data, mode="clip")
        P = sparse.csc_matrix(
            (self._P_data.copy(), upper_rows[order], np.r_[0, np.cumsum(np.arange(1, k + 1))]),
            shape=(k, k),
        )
        A = sparse.vstack([sparse.eye(k), -sparse.eye(k)], format="csc")
        options = clarabel.DefaultSettings()
        options.verbose = False
        options.presolve_enable = False  # data updates need it off
        options.input_sparse_dropzeros = False
        options.chordal_decomposition_enable = False
        options.max_threads = 1
        # Iterative refinement of the KKT solves buys nothing at this size and these
        # tolerances (answers agree to 1e-4 rad/s) and costs a third of the p99.
        options.iterative_refinement_enable = False
        options.max_iter = self.settings.max_iterations
        options.time_limit = self.settings.time_limit
        tol = self.settings.tolerance
        options.tol_gap_abs = options.tol_gap_rel = options.tol_feas = tol
        self._b_upper[:], self._b_lower[:] = 1.0, 1.0
        self._solver = clarabel.DefaultSolver(
            P, self._q, A, self._b, [clarabel.NonnegativeConeT(2 * k)], options
        )
        self._solved = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
        self._damping = 1.0 + self.settings.regularization
        self._clock = time.perf_counter
        #: Time of the last update + solve, s; solver iterations; solves (in closed
        #: form; that fell back).
        self.last_time = 0.0
        self.iterations = 0
        self.solves = 0
        self.separable = 0  # solves without workspace rows, in closed form
        self.interior = 0  # solves whose unconstrained minimizer is in the box
        self.failures = 0
        self.last_failure: object = None  # Clarabel's status of the last failed solve

    def solve(
        self,
        J: FloatArray,
        twist: FloatArray,
        weights: FloatArray,
        v_ref: FloatArray,
        lo: FloatArray,
        hi: FloatArray,
    ) -> FloatArray:
        """The optimal ``v`` (the array :attr:`x`, overwritten by the next call).
        ``J`` (rows×k), ``twist`` and ``weights`` (rows,), ``v_ref``, ``lo``, ``hi`` (k,),
        with ``lo ≤ hi``. Allocates no arrays of its own."""
        start = self._clock()
        np.copyto(self._weights_flat, weights)
        if not self._weights_flat.any():
            np.divide(v_ref, self._damping, out=self.x)
            np.clip(self.x, lo, hi, out=self.x)
            self.separable += 1
            return self._answered_without_clarabel(start)
        np.multiply(J, self._weights, out=self._JW)
        np.matmul(self._JWt, J, out=self._H)
        np.add(self._H_diagonal, self._damping, out=self._H_diagonal)
        np.matmul(self._JWt, twist, out=self._q)
        np.add(self._q, v_ref, out=self._q)
        np.negative(self._q, out=self._q)
        if self._interior_minimizer(lo, hi):
            self.interior += 1
            return self._answered_without_clarabel(start)
        np.take(self._H_flat, self._upper, out=self._P_data, mode="clip")
        np.copyto(self._b_upper, hi)
        np.negative(lo, out=self._b_lower)
        solver = self._solver
        solver.update(P=self._P_data, q=self._q, b=self._b)
        solution = solver.solve()
        self.solves += 1
        if solution.status in self._solved:
            np.copyto(self.x, solution.x)
            np.clip(self.x, lo, hi, out=self.x)  # interior-point answers sit just inside
            self.iterations = solution.iterations
        else:
            self._projected_gradient(v_ref, lo, hi)
            self.failures += 1
            self.iterations = 0
            self.last_failure = solution.status
        self.last_time = self._clock() - start
        return self.x

    def _answered_without_clarabel(self, start: float) -> FloatArray:
        """The bookkeeping of a solve answered in closed form (x already set)."""
        self.solves += 1
        self.iterations = 0
        self.last_time = self._clock() - start
        return self.x

    def _interior_minimizer(self, lo: FloatArray, hi: FloatArray) -> bool:
        """x ← −P⁻¹q when that lies in ``[lo, hi]`` (True); False leaves x alone."""
        np.copyto(self._H_factor, self._H)
        np.negative(self._q, out=self._x_free)
        _, x_free, info = self._dposv(
            self._H_factor, self._x_free, lower=0, overwrite_a=1, overwrite_b=1
        )
        if info != 0:
            return False  # not positive definite in floating point: let Clarabel judge
        np.isfinite(x_free, out=self._outside)
        if not self._outside.all():
            return False
        np.less(x_free, lo, out=self._outside)
        if self._outside.any():
            return False
        np.greater(x_free, hi, out=self._outside)
        if self._outside.any():
            return False
        np.copyto(self.x, x_free)
        return True

    def _projected_gradient(self, v_ref: FloatArray, lo: FloatArray, hi: FloatArray) -> None:
        """x ← the box-constrained minimizer of ½xᵀHx − (…)ᵀx by projected gradient
        (H and q as set up for Clarabel; allocates nothing)."""
        H, x, g, q = self._H, self.x, self._gradient, self._q
        np.abs(H, out=self._H_abs)
        np.sum(self._H_abs, axis=1, out=self._row_sums)
        step = 1.0 / float(self._row_sums.max())
        np.clip(v_ref, lo, hi, out=x)
        for _ in range(self.settings.fallback_iterations):
            np.matmul(H, x, out=g)
            np.add(g, q, out=g)
            np.multiply(g, step, out=g)
            np.subtract(x, g, out=x)
            np.clip(x, lo, hi, out=x)
