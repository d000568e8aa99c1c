"""Solving all frames of a static-optimization problem at once.

Every frame is the same small problem (A&P 2001 Eqs. 13-14)::

    minimise Σ_i w_ki x_i^p   subject to   A_k x = b_k,   lower ≤ x ≤ upper

The frames are independent, so they are stacked into one sparse block-diagonal problem and
solved in a single call of the backend:

- ``osqp`` (p = 2): OSQP on the block-diagonal QP with solution polishing, which makes the
  active set exact; frames where OSQP reports infeasibility are re-solved one by one so the
  infeasible ones are named and the rest keep their solution.
- ``daqp`` (p = 2, the default): DAQP's dual active-set method frame by frame, each frame
  warm-started from the previous frame's active set; exact (no tolerance-limited iterate) and
  the fastest measured here (see benchmarks/static_vs_opensim.py).
- ``cvxpy`` (any p ≥ 1): the same problem through CVXPY (Clarabel by default; p = 2 as a
  QP, p ≠ 2 with power cones).
- ``auto`` (the default of :func:`solve_frames` and ``static_optimization``):
  :func:`choose_backend` — ``daqp`` for p = 2, ``cvxpy`` otherwise; the backend used is in
  :attr:`QPResult.backend`.

Frames that no activation pattern can meet are reported as infeasible; their activations are
the least-squares compromise (the moment residual that remains is reported).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sparse

from staticdyn.errors import DataError
from staticdyn.static.problem import FrameData

BACKENDS = ("daqp", "osqp", "cvxpy")
#: Backends that solve p = 2 only.
QUADRATIC_BACKENDS = ("daqp", "osqp")
_BIG = 1e30  # DAQP takes finite bounds


@dataclass(frozen=True)
class QPResult:
    """Per-frame solution of the stacked problem.

    Attributes
    ----------
    x : (n_frames, n_variables) activations then reserve controls.
    status : (n_frames,) solver status per frame (``solved``, ``infeasible``, ...).
    residual : (n_frames,) max |A_k x_k − b_k| (N m or N).
    iterations : solver iterations (total).
    solve_seconds : wall time of the solver call(s).
    backend : the backend used.
    """

    x: np.ndarray
    status: np.ndarray
    residual: np.ndarray
    iterations: int
    solve_seconds: float
    backend: str


def _block_matrices(data: FrameData):
    a_frames = data.constraint_matrices()
    n_frames, n_rows, n_variables = a_frames.shape
    blocks = sparse.block_diag([sparse.csc_matrix(a) for a in a_frames], format="csc")
    return a_frames, blocks, n_frames, n_rows, n_variables


def residuals(data: FrameData, x: np.ndarray, a_frames: np.ndarray | None = None) -> np.ndarray:
    """(n_frames,) max |A_k x_k − b_k| over coordinates (``a_frames``: the stacked A_k if
    already built)."""
    a_frames = data.constraint_matrices() if a_frames is None else a_frames
    return np.abs(np.einsum("kjn,kn->kj", a_frames, x) - data.right_hand_sides()).max(axis=1)


def _least_squares_fallback(a: np.ndarray, b: np.ndarray, lower: np.ndarray,
                            upper: np.ndarray) -> np.ndarray:
    """The bounded least-squares compromise for an infeasible frame."""
    from scipy.optimize import lsq_linear

    return lsq_linear(a, b, bounds=(lower, upper), method="bvls").x


def _solve_osqp(data: FrameData, tolerance: float) -> QPResult:
    import time

    import osqp

    a_frames, blocks, n_frames, n_rows, n_variables = _block_matrices(data)
    b = data.right_hand_sides().ravel()
    lower = np.tile(data.lower, n_frames)
    upper = np.tile(data.upper, n_frames)
    hessian = sparse.diags(2.0 * data.weights.ravel(), format="csc")
    constraints = sparse.vstack([blocks, sparse.identity(n_frames * n_variables)], format="csc")
    l_bound = np.concatenate([b, lower])
    u_bound = np.concatenate([b, upper])
    started = time.perf_counter()
    solver = osqp.OSQP()
    solver.setup(P=sparse.triu(hessian, format="csc"), q=np.zeros(n_frames * n_variables),
                 A=constraints, l=l_bound, u=u_bound, verbose=False, eps_abs=tolerance,
                 eps_rel=tolerance, max_iter=20000, polishing=True, polish_refine_iter=10,
                 adaptive_rho=True, scaling=15)
    result = solver.solve(raise_error=False)
    seconds = time.perf_counter() - started
    status_text = str(result.info.status)
    iterations = int(result.info.iter)
    if result.x is None or "infeasible" in status_text.lower() or result.x[0] is None:
        return _solve_per_frame_osqp(data, tolerance, iterations, seconds)
    x = np.asarray(result.x, dtype=float).reshape(n_frames, n_variables)
    x = np.clip(x, data.lower, data.upper)
    residual = residuals(data, x)
    status = np.where(residual <= 1e-6, "solved", "inaccurate").astype(object)
    return QPResult(x, status, residual, iterations, seconds, "osqp")


def _solve_per_frame_osqp(data: FrameData, tolerance: float, iterations: int,
                          seconds: float) -> QPResult:
    """Frame by frame, so that infeasible frames are isolated and named."""
    import time

    import osqp

    a_frames = data.constraint_matrices()
    b_frames = data.right_hand_sides()
    n_frames, _, n_variables = a_frames.shape
    x = np.zeros((n_frames, n_variables))
    status = np.empty(n_frames, dtype=object)
    started = time.perf_counter()
    for k in range(n_frames):
        solver = osqp.OSQP()
        constraints = sparse.vstack([sparse.csc_matrix(a_frames[k]),
                                     sparse.identity(n_variables)], format="csc")
        solver.setup(P=sparse.diags(2.0 * data.weights[k], format="csc"),
                     q=np.zeros(n_variables), A=constraints,
                     l=np.concatenate([b_frames[k], data.lower]),
                     u=np.concatenate([b_frames[k], data.upper]), verbose=False,
                     eps_abs=tolerance, eps_rel=tolerance, max_iter=20000, polishing=True)
        result = solver.solve(raise_error=False)
        iterations += int(result.info.iter)
        text = str(result.info.status).lower()
        if result.x is None or "infeasible" in text or result.x[0] is None:
            x[k] = _least_squares_fallback(a_frames[k], b_frames[k], data.lower, data.upper)
            status[k] = "infeasible"
        else:
            x[k] = np.clip(result.x, data.lower, data.upper)
            status[k] = "solved"
    residual = residuals(data, x)
    status[(status == "solved") & (residual > 1e-6)] = "inaccurate"
    return QPResult(x, status, residual, iterations, seconds + time.perf_counter() - started,
                    "osqp")


def _polish(data: FrameData, x: np.ndarray) -> np.ndarray:
    """Project an interior-point iterate onto its frame's moment constraints.

    Variables at a bound stay there; the free ones take the least-norm correction that makes
    ``A_k x_k = b_k`` exact (as OSQP's polishing does with the active set).
    """
    a_frames = data.constraint_matrices()
    b_frames = data.right_hand_sides()
    span = np.maximum(1.0, np.abs(np.where(np.isfinite(data.upper), data.upper, 1.0)))
    polished = x.copy()
    for k in range(x.shape[0]):
        lower_active = np.abs(x[k] - data.lower) < 1e-7 * span
        upper_active = np.abs(x[k] - data.upper) < 1e-7 * span
        candidate = x[k].copy()
        for _ in range(20):
            candidate[lower_active] = data.lower[lower_active]
            candidate[upper_active] = data.upper[upper_active]
            free = ~(lower_active | upper_active)
            defect = b_frames[k] - a_frames[k] @ candidate
            correction, *_ = np.linalg.lstsq(a_frames[k][:, free], defect, rcond=None)
            candidate[free] += correction
            below = candidate < data.lower - 1e-12
            above = candidate > data.upper + 1e-12
            if not (below.any() or above.any()):
                polished[k] = candidate
                break
            lower_active |= below
            upper_active |= above
    return polished


def _solve_cvxpy(data: FrameData, exponent: float, solver: str | None) -> QPResult:
    import time

    import cvxpy as cp

    a_frames, blocks, n_frames, n_rows, n_variables = _block_matrices(data)
    b = data.right_hand_sides().ravel()
    x = cp.Variable(n_frames * n_variables)
    weights = data.weights.ravel()
    if exponent == 2:
        objective = cp.sum_squares(cp.multiply(np.sqrt(weights), x))
    else:
        objective = cp.sum(cp.multiply(weights, cp.power(cp.abs(x), exponent)))
    lower = np.tile(data.lower, n_frames)
    upper = np.tile(data.upper, n_frames)
    constraints = [blocks @ x == b]
    finite_lower = np.isfinite(lower)
    finite_upper = np.isfinite(upper)
    if finite_lower.any():
        constraints.append(x[np.flatnonzero(finite_lower)] >= lower[finite_lower])
    if finite_upper.any():
        constraints.append(x[np.flatnonzero(finite_upper)] <= upper[finite_upper])
    problem = cp.Problem(cp.Minimize(objective), constraints)
    started = time.perf_counter()
    try:
        if solver in (None, cp.CLARABEL) and exponent == 2:
            # Tight tolerances and a small static regularization: the reserves dominate the
            # objective, so Clarabel's defaults leave activations ~1e-5 from the optimum.
            problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-14, tol_gap_rel=1e-14,
                          tol_feas=1e-14, max_iter=1000, static_regularization_constant=1e-12)
        else:
            problem.solve(solver=solver or cp.CLARABEL)
    except cp.error.SolverError as error:
        raise DataError(f"CVXPY solver failed: {error}") from None
    seconds = time.perf_counter() - started
    if x.value is None:
        if exponent != 2:
            raise DataError(f"CVXPY: problem {problem.status}; infeasible frames can be "
                            "isolated with exponent 2 (backend osqp)")
        fallback = _solve_per_frame_osqp(data, 1e-9, 0, seconds)
        return QPResult(fallback.x, fallback.status, fallback.residual, fallback.iterations,
                        fallback.solve_seconds, "cvxpy")
    values = np.clip(np.asarray(x.value).reshape(n_frames, n_variables), data.lower,
                     data.upper)
    values = _polish(data, values)
    residual = residuals(data, values)
    status = np.where(residual <= 1e-6, "solved", "inaccurate").astype(object)
    iterations = int(getattr(problem.solver_stats, "num_iters", 0) or 0)
    return QPResult(values, status, residual, iterations, seconds, "cvxpy")


def _solve_daqp(data: FrameData) -> QPResult:
    import time

    import daqp

    a_frames = data.constraint_matrices()
    b_frames = data.right_hand_sides()
    n_frames, n_rows, n_variables = a_frames.shape
    lower_bounds = np.clip(data.lower, -_BIG, _BIG)
    upper_bounds = np.clip(data.upper, -_BIG, _BIG)
    sense = np.concatenate([np.zeros(n_variables), np.full(n_rows, 5)]).astype(np.int32)
    f = np.zeros(n_variables)
    x = np.zeros((n_frames, n_variables))
    status = np.empty(n_frames, dtype=object)
    iterations = 0
    dual = None
    # Every frame's bounds in one go. DAQP reads raw C-contiguous memory, so they are built
    # C-ordered (np.hstack of a broadcast array is not).
    hessian_diagonals = 2.0 * data.weights
    uppers = np.empty((n_frames, n_variables + n_rows))
    uppers[:, :n_variables] = upper_bounds
    uppers[:, n_variables:] = b_frames
    lowers = np.empty((n_frames, n_variables + n_rows))
    lowers[:, :n_variables] = lower_bounds
    lowers[:, n_variables:] = b_frames
    hessian = np.zeros((n_variables, n_variables))  # DAQP reads it, never writes it
    diagonal = np.diag_indices(n_variables)
    started = time.perf_counter()
    for k in range(n_frames):
        arguments = {} if dual is None else {"dual_start": dual}
        hessian[diagonal] = hessian_diagonals[k]
        solution, _, exitflag, info = daqp.solve(hessian, f, a_frames[k], uppers[k],
                                                 lowers[k], sense.copy(), **arguments)
        iterations += int(info["iterations"])
        if exitflag >= 1:
            x[k] = solution
            status[k] = "solved"
            dual = np.asarray(info["lam"], dtype=float)
        else:
            x[k] = _least_squares_fallback(a_frames[k], b_frames[k], data.lower, data.upper)
            status[k] = "infeasible"
            dual = None
    seconds = time.perf_counter() - started
    x = np.clip(x, data.lower, data.upper)
    residual = residuals(data, x, a_frames)
    status[(status == "solved") & (residual > 1e-6)] = "inaccurate"
    return QPResult(x, status, residual, iterations, seconds, "daqp")


def choose_backend(exponent: float, backend: str = "auto") -> str:
    """The backend that solves criterion exponent ``exponent``.

    Parameters
    ----------
    exponent : criterion exponent p.
    backend : ``auto`` (``daqp``, the fastest measured, for p = 2; ``cvxpy``, which solves any
        p ≥ 1, otherwise) or one of :data:`BACKENDS`, returned as given.

    Returns
    -------
    str
        One of :data:`BACKENDS`.
    """
    if backend == "auto":
        return "daqp" if exponent == 2 else "cvxpy"
    if backend not in BACKENDS:
        raise DataError(f"backend must be 'auto' or one of {BACKENDS}, got {backend!r}")
    return backend


def solve_frames(data: FrameData, *, exponent: float = 2.0, backend: str = "auto",
                 tolerance: float = 1e-9, solver: str | None = None) -> QPResult:
    """Solve every frame of ``data``.

    Parameters
    ----------
    exponent : criterion exponent p (``daqp`` and ``osqp`` need p = 2).
    backend : ``auto`` (default, :func:`choose_backend`), ``daqp``, ``osqp`` or ``cvxpy``.
    tolerance : OSQP's absolute/relative tolerance before polishing.
    solver : CVXPY solver name (default Clarabel).
    """
    backend = choose_backend(exponent, backend)
    if backend == "daqp":
        if exponent != 2:
            raise DataError(f"backend 'daqp' solves exponent 2 only (got {exponent}); "
                            "use backend='cvxpy'")
        return _solve_daqp(data)
    if backend == "osqp":
        if exponent != 2:
            raise DataError(f"backend 'osqp' solves exponent 2 only (got {exponent}); "
                            "use backend='cvxpy'")
        return _solve_osqp(data, tolerance)
    return _solve_cvxpy(data, exponent, solver)
