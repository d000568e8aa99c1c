"""Solve a transcribed optimal-control problem with IPOPT (exact Hessian, MUMPS) via CasADi.

Progress comes from CasADi's iteration callback: each IPOPT iteration updates one progress
display (:class:`staticdyn.progress.Progress`: iteration, objective, constraint violation,
elapsed time) on stderr; IPOPT's own output goes to ``log_file`` (IPOPT's ``output_file``) when
one is given, and the solver's statistics come from ``solver.stats()`` onto the solution. A
failed solve still returns its last iterate (``success=False``) with the most violated
constraint named.
"""

from __future__ import annotations

import re
import sys
import time as wallclock
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import pandas as pd

from staticdyn.ocp.problem import Guess, OptimalControlProblem
from staticdyn.ocp.solution import ConstraintViolation, DynamicSolution
from staticdyn.ocp.transcription import Transcription, transcribe

__all__ = ["SUCCESS_STATUSES", "solve", "solve_transcription", "ipopt_options_for",
           "ipopt_assignments"]

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class _IterationCallback(casadi.Callback):
    """CasADi's ``iteration_callback``: called by IPOPT's intermediate callback with the
    current iterate (x, f, g, multipliers); updates the progress display with the objective
    and the largest constraint violation (of g; IPOPT keeps x within its bounds)."""

    def __init__(self, name: str, n_variables: int, n_constraints: int,
                 constraint_lower: np.ndarray, constraint_upper: np.ndarray,
                 progress) -> None:
        casadi.Callback.__init__(self)
        self.n_variables, self.n_constraints = n_variables, n_constraints
        self.lower, self.upper = constraint_lower, constraint_upper
        self.progress = progress
        self.iterations = 0
        self.construct(name, {})

    def get_n_in(self) -> int:
        return casadi.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, index: int) -> str:
        return casadi.nlpsol_out(index)

    def get_name_out(self, index: int) -> str:
        return "ret"

    def get_sparsity_in(self, index: int) -> casadi.Sparsity:
        name = casadi.nlpsol_out(index)
        if name == "f":
            return casadi.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return casadi.Sparsity.dense(self.n_variables)
        if name in ("g", "lam_g"):
            return casadi.Sparsity.dense(self.n_constraints)
        return casadi.Sparsity(0, 0)

    def eval(self, arguments):
        values = dict(zip((casadi.nlpsol_out(i) for i in range(casadi.nlpsol_n_out())),
                          arguments, strict=True))
        g = np.asarray(values["g"], dtype=float).reshape(-1)
        violation = float(np.max(np.maximum(np.maximum(self.lower - g, g - self.upper), 0.0),
                                 initial=0.0))
        if self.progress is not None:  # the first call is IPOPT's iteration 0
            self.progress.update(1 if self.iterations else 0, objective=float(values["f"]),
                                 violation=violation)
        self.iterations += 1
        return [0]


def _casadi_openblas() -> tuple[bool, Any]:
    """(whether CasADi bundles an OpenBLAS, the BLAS of its MUMPS; that library as a ctypes
    object if the process has loaded it already, else None). The wheel holds identical copies
    under several names; only the one loaded (``.so.0``, MUMPS's dependency) is looked up."""
    import ctypes
    import os

    paths = sorted(Path(casadi.__file__).parent.glob("libcasadi-tp-openblas*"))
    if not paths or not hasattr(os, "RTLD_NOLOAD"):
        return bool(paths), None
    for path in paths:
        try:
            return True, ctypes.CDLL(str(path), mode=os.RTLD_NOLOAD)
        except OSError:
            continue
    return True, None


@contextmanager
def _blas_threads(threads: int | None):
    """Limit CasADi's OpenBLAS (MUMPS's dense kernels) to ``threads`` threads (None: leave it).

    OpenBLAS takes its thread count from ``OPENBLAS_NUM_THREADS`` when it is loaded, which
    CasADi does when the first IPOPT solver is created: if it is not loaded yet, the variable
    is set for that moment (and restored; the library keeps the count). Set later through
    ``openblas_set_num_threads`` it limits the threads but keeps most of the cost of the
    multithreaded build (docs/solver_settings.md). Numpy's and SciPy's own OpenBLAS are
    not touched. (``threadpoolctl`` does not cover this case: it finds loaded libraries by
    their file-name prefix, and CasADi's is ``libcasadi-tp-openblas``, which it does not list;
    nor can it set a count before the library is loaded.)
    """
    import os

    bundled, library = _casadi_openblas() if threads is not None else (False, None)
    if not bundled:
        yield
        return
    if library is None:
        saved = os.environ.get("OPENBLAS_NUM_THREADS")
        os.environ["OPENBLAS_NUM_THREADS"] = str(int(threads))
        try:
            yield
        finally:
            if saved is None:
                os.environ.pop("OPENBLAS_NUM_THREADS", None)
            else:
                os.environ["OPENBLAS_NUM_THREADS"] = saved
        return
    try:
        previous = library.openblas_get_num_threads()
        library.openblas_set_num_threads(int(threads))
    except AttributeError:
        yield
        return
    try:
        yield
    finally:
        library.openblas_set_num_threads(previous)


def ipopt_assignments(assignments: Sequence[str] | None) -> dict[str, Any]:
    """``["max_cpu_time=60", "mu_strategy=adaptive"]`` → IPOPT options, numbers parsed (int,
    then float, else the text): the CLI's ``--ipopt`` and the benchmarks'.

    Raises
    ------
    DataError
        For an item that is not ``NAME=VALUE``.
    """
    from staticdyn.errors import DataError

    options: dict[str, Any] = {}
    for item in assignments or ():
        key, separator, text = item.partition("=")
        if not separator or not key.strip() or not text.strip():
            raise DataError(f"--ipopt {item!r}: expected NAME=VALUE, e.g. max_cpu_time=600")
        value: Any = text.strip()
        for convert in (int, float):
            try:
                value = convert(text)
                break
            except ValueError:
                continue
        options[key.strip()] = value
    return options


def ipopt_options_for(tolerance: float = 1e-4, constraint_tolerance: float = 1e-4,
                      max_iterations: int = 1000, print_level: int = 5,
                      ipopt_options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """CasADi ``nlpsol`` options for IPOPT: exact Hessian, MUMPS with METIS ordering (no
    matching-based scaling, 100 % extra workspace), and the tolerances as Moco sets them
    (``tol`` and ``dual_inf_tol`` = tolerance; ``constr_viol_tol`` and ``compl_inf_tol`` =
    constraint_tolerance). ``ipopt_options`` (IPOPT names, with or without the ``ipopt.``
    prefix) override these."""
    options: dict[str, Any] = {
        "ipopt.tol": tolerance,
        "ipopt.dual_inf_tol": tolerance,
        "ipopt.constr_viol_tol": constraint_tolerance,
        "ipopt.compl_inf_tol": constraint_tolerance,
        "ipopt.max_iter": int(max_iterations),
        "ipopt.hessian_approximation": "exact",
        "ipopt.linear_solver": "mumps",
        # METIS ordering: faster factorizations than IPOPT's automatic choice on the gait
        # problems, for every scheme (docs/solver_settings.md).
        "ipopt.mumps_pivot_order": 5,
        # No MC64 matching permutation/scaling (ICNTL(6) = 0) and 100 % (not 1000 %) extra
        # workspace: less MUMPS time per factorization (the large workspace's allocation alone
        # costs page faults), same solutions (docs/solver_settings.md). IPOPT enlarges the
        # workspace if MUMPS needs more.
        "ipopt.mumps_permuting_scaling": 0,
        "ipopt.mumps_mem_percent": 100,
        "ipopt.print_level": print_level,
        "ipopt.sb": "yes",
        "print_time": False,
        "error_on_fail": False,
    }
    for key, value in (ipopt_options or {}).items():
        options[key if key.startswith("ipopt.") else f"ipopt.{key}"] = value
    return options


def _variable_location(transcription: Transcription, index: int) -> tuple[str, str, int | None]:
    problem, n = transcription.problem, transcription.n_grid
    n_x, n_u = problem.n_states, problem.n_controls
    if index < n_x * n:
        return "bounds of state", problem.state_names[index % n_x], index // n_x
    index -= n_x * n
    if index < n_u * n:
        return "bounds of control", problem.control_names[index % n_u], index // n_u
    index -= n_u * n
    if index < problem.n_parameters:
        return "bounds of parameter", problem.parameter_names[index], None
    return "bounds of final time", "final_time", None


def _diagnose(transcription: Transcription, w: np.ndarray, g: np.ndarray,
              time: np.ndarray) -> tuple[float, ConstraintViolation | None, dict[str, float]]:
    """Max violation over constraints and variable bounds, where it is, and per block."""
    def distance(value, lower, upper):
        return np.maximum(np.maximum(lower - value, value - upper), 0.0)

    g_violation = distance(g, transcription.constraint_lower, transcription.constraint_upper)
    w_violation = distance(w, transcription.variable_lower, transcription.variable_upper)
    by_block = {block.name: float(g_violation[block.offset: block.offset + block.size].max())
                for block in transcription.blocks}
    worst_g = float(g_violation.max()) if g_violation.size else 0.0
    worst_w = float(w_violation.max()) if w_violation.size else 0.0
    if max(worst_g, worst_w) <= 0.0:
        return 0.0, None, by_block
    if worst_g >= worst_w:
        index = int(np.argmax(g_violation))
        block, label, node = transcription.locate(index)
        name, value = block.name, g[index]
        lower, upper = transcription.constraint_lower[index], transcription.constraint_upper[index]
    else:
        index = int(np.argmax(w_violation))
        name, label, node = _variable_location(transcription, index)
        value = w[index]
        lower, upper = transcription.variable_lower[index], transcription.variable_upper[index]
    worst = ConstraintViolation(name, label, node, None if node is None else float(time[node]),
                                float(value), float(lower), float(upper),
                                max(worst_g, worst_w))
    return max(worst_g, worst_w), worst, by_block


def solve_transcription(transcription: Transcription, *, guess: Guess | None = None,
                        tolerance: float = 1e-4, constraint_tolerance: float = 1e-4,
                        max_iterations: int = 1000, progress: bool = True,
                        log_file: str | Path | None = None,
                        ipopt_options: Mapping[str, Any] | None = None,
                        expand: bool = False,
                        solver_options: Mapping[str, Any] | None = None,
                        setup_seconds: float = 0.0,
                        node_derivatives: bool = True,
                        blas_threads: int | None = 1,
                        expected_iterations: int | None = None) -> DynamicSolution:
    """Solve an already transcribed problem; see :func:`solve` for the parameters.

    ``expand`` converts the whole NLP to SX (unrolls the mapped functions: faster
    evaluations, slower construction and more memory). ``solver_options`` are extra CasADi
    ``nlpsol`` options. ``setup_seconds`` is added to the solution's setup time.
    ``node_derivatives`` gives IPOPT the constraint Jacobian, the objective gradient and the
    Lagrangian Hessian assembled from per-node derivatives
    (:meth:`Transcription.derivative_functions`: the same values, 4-7 times cheaper to
    evaluate); False lets CasADi differentiate the whole NLP, as
    does ``expand``. ``blas_threads`` is the number of threads of CasADi's OpenBLAS (MUMPS's
    dense kernels): its initial count if this solve loads it (CasADi loads it with the first
    IPOPT solver), else a limit during the solve; None leaves it to ``OPENBLAS_NUM_THREADS``.
    """
    problem = transcription.problem
    start = wallclock.perf_counter()
    options = ipopt_options_for(tolerance, constraint_tolerance, max_iterations, 0,
                                ipopt_options)
    if log_file is not None:  # IPOPT writes its own log (print level 5)
        Path(log_file).parent.mkdir(parents=True, exist_ok=True)
        options["ipopt.output_file"] = str(log_file)
        options.setdefault("ipopt.file_print_level", 5)
    display = None
    callback = _IterationCallback(f"{_identifier(problem.name)}_iterations",
                                  transcription.variables.numel(),
                                  transcription.constraints.numel(),
                                  np.asarray(transcription.constraint_lower, dtype=float),
                                  np.asarray(transcription.constraint_upper, dtype=float),
                                  None)
    options["iteration_callback"] = callback
    options["expand"] = bool(expand)
    if node_derivatives and not expand:
        exact = options.get("ipopt.hessian_approximation", "exact") == "exact"
        options.update(transcription.derivative_functions(hessian=exact))
    options.update(solver_options or {})
    with _blas_threads(blas_threads):
        solver = casadi.nlpsol(f"{_identifier(problem.name)}_ipopt", "ipopt",
                               transcription.nlp(), options)
        setup_seconds += wallclock.perf_counter() - start
        w0 = transcription.initial_guess(guess)

        start = wallclock.perf_counter()
        if progress:
            from staticdyn.progress import Progress

            display = callback.progress = Progress(problem.name, unit="it",
                                                   total=expected_iterations)
        try:
            result = solver(x0=w0, lbx=transcription.variable_lower,
                            ubx=transcription.variable_upper,
                            lbg=transcription.constraint_lower,
                            ubg=transcription.constraint_upper)
        finally:
            if display is not None:
                display.close()
        solve_seconds = wallclock.perf_counter() - start
    stats = solver.stats()

    w = np.asarray(result["x"], dtype=float).reshape(-1)
    g = np.asarray(result["g"], dtype=float).reshape(-1)
    trajectory = transcription.unpack(w)
    goal_function = casadi.Function("goal_values", [transcription.variables],
                                    [transcription.goal_values])
    goal_values = np.asarray(goal_function(w), dtype=float).reshape(-1)
    violation, worst, by_block = _diagnose(transcription, w, g, trajectory.time)

    status = str(stats.get("return_status", "unknown"))
    success = status in SUCCESS_STATUSES
    iterations = int(stats.get("iter_count", 0))
    objective = float(result["f"])
    message = (f"{status}: {iterations} iterations, {solve_seconds:.3g} s, objective "
               f"{objective:.6g}, max constraint violation {violation:.2e}")
    if not success and worst is not None:
        message += f"; worst: {worst}"
    if progress:
        print(f"[{problem.name}] {message}", file=sys.stderr, flush=True)

    index = pd.Index(trajectory.time, name="time")
    return DynamicSolution(
        problem=problem, method=transcription.method, mesh_intervals=transcription.n_intervals,
        time=trajectory.time, is_mesh_point=transcription.is_mesh_point.copy(),
        states=pd.DataFrame(trajectory.states, index=index, columns=list(problem.state_names)),
        controls=pd.DataFrame(trajectory.controls, index=index,
                              columns=list(problem.control_names)),
        parameters=dict(zip(problem.parameter_names, map(float, trajectory.parameters),
                            strict=True)),
        objective=objective,
        objective_terms={goal.name: float(value)
                         for goal, value in zip(problem.goals, goal_values, strict=True)},
        status=status, success=success, message=message, iterations=iterations,
        solve_seconds=solve_seconds, setup_seconds=setup_seconds,
        max_constraint_violation=violation, worst_constraint=worst,
        constraint_violations=by_block, solver_statistics=_statistics(stats))


def _statistics(stats: Mapping[str, Any]) -> dict[str, Any]:
    """The JSON-ready part of CasADi's ``solver.stats()``: return status, iteration count,
    and per-function call counts and wall/CPU times (``n_call_<f>``, ``t_wall_<f>``,
    ``t_proc_<f>``; ``<f>`` = nlp_f, nlp_g, nlp_grad_f, nlp_jac_g, nlp_hess_l, total)."""
    kept = {}
    for key, value in stats.items():
        if isinstance(value, (bool, int, float, str)):
            kept[key] = value
    return kept


def solve(problem: OptimalControlProblem, mesh_intervals: int | Sequence[float] = 50,
          method: str = "hermite-simpson", tolerance: float = 1e-4,
          constraint_tolerance: float = 1e-4, max_iterations: int = 1000,
          progress: bool = True, log_file: str | Path | None = None,
          ipopt_options: Mapping[str, Any] | None = None, *, guess: Guess | None = None,
          expand: bool = False, solver_options: Mapping[str, Any] | None = None,
          parallelization: str = "serial", node_derivatives: bool = True,
          blas_threads: int | None = 1,
          expected_iterations: int | None = None) -> DynamicSolution:
    """Transcribe ``problem`` by direct collocation and solve it with IPOPT.

    Parameters
    ----------
    problem : the optimal-control problem.
    mesh_intervals : number of uniform mesh intervals, or mesh points as fractions (0 to 1).
    method : ``"hermite-simpson"`` (default), ``"trapezoidal"`` or ``"radau3"``.
    tolerance : IPOPT ``tol`` and ``dual_inf_tol``.
    constraint_tolerance : IPOPT ``constr_viol_tol`` and ``compl_inf_tol``.
    max_iterations : IPOPT ``max_iter``.
    progress : show the iterations on stderr (:class:`staticdyn.progress.Progress`: an
        updating line on a terminal, plain lines every 10 s otherwise: iteration, objective,
        constraint violation, elapsed) and a final status line.
    log_file : where IPOPT writes its full output (print level 5).
    ipopt_options : further IPOPT options, overriding these.
    guess : initial guess overriding ``problem.guess``.
    expand : convert the NLP to SX (see :func:`solve_transcription`).
    solver_options : further CasADi ``nlpsol`` options.
    parallelization : ``Function.map`` parallelization of the model functions.
    node_derivatives : Jacobian and Hessian from per-node derivatives (see
        :func:`solve_transcription`).
    blas_threads : threads of CasADi's OpenBLAS (see :func:`solve_transcription`). Default 1:
        MUMPS's fronts on these problems are a few hundred wide, too small to gain from
        threads, and a multithreaded OpenBLAS spends much of MUMPS's time in the kernel
        (docs/solver_settings.md); None leaves the setting alone.
    expected_iterations : iterations the solve is expected to take: the progress display then
        estimates the time left (IPOPT's own count decides when it stops).

    Returns
    -------
    DynamicSolution
        Always the last iterate; ``success`` is False unless IPOPT reports
        ``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``, and then ``worst_constraint``
        names the most violated constraint.
    """
    start = wallclock.perf_counter()
    transcription = transcribe(problem, mesh_intervals, method, parallelization=parallelization)
    return solve_transcription(
        transcription, guess=guess, tolerance=tolerance,
        constraint_tolerance=constraint_tolerance, max_iterations=max_iterations,
        progress=progress, log_file=log_file, ipopt_options=ipopt_options, expand=expand,
        solver_options=solver_options, setup_seconds=wallclock.perf_counter() - start,
        node_derivatives=node_derivatives, blas_threads=blas_threads,
        expected_iterations=expected_iterations)


def _identifier(name: str) -> str:
    """A CasADi-valid function name from a problem name (``moco-2d-tracking`` → ``moco_2d_...``)."""

    text = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_") or "problem"
    return text if text[0].isalpha() else f"p_{text}"
