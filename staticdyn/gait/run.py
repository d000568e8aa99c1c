"""A named dynamic problem solved as the CLI, the report and the benchmarks solve it, and the
directory ``staticdyn dynamic`` writes.

:func:`solve_named_problem` is the one path from a problem name to a solution: it solves the
problem whose solution is the guess first where the problem starts from one
(:data:`~staticdyn.gait.problems.GUESS_PROBLEM`), then the problem with its own IPOPT
settings, and records what the solver did (:class:`NamedSolve.strategy`).
:func:`write_solution_directory` writes the result; a failed solve is written as such (its
last iterate as ``last_iterate.sto``, never ``solution.sto``, and ``diagnostics.json``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from staticdyn.gait.problems import (
    GUESS_OPTIONS,
    GUESS_PROBLEM,
    GaitProblem,
    build_problem,
    complete_guess,
)
from staticdyn.ocp.problem import Guess
from staticdyn.ocp.solution import DynamicSolution

__all__ = ["NamedSolve", "solve_named_problem", "write_solution_directory",
           "write_solution_or_last_iterate", "FAILED_SOLUTION_FILE", "DIAGNOSTICS_FILE"]

#: What a failed solve's last iterate is written as (a converged one is ``solution.sto``).
FAILED_SOLUTION_FILE = "last_iterate.sto"
#: The failed solve's diagnostics: status, worst constraint, violation per constraint block.
DIAGNOSTICS_FILE = "diagnostics.json"


def write_solution_or_last_iterate(solution: DynamicSolution, directory: Path) -> str | None:
    """A converged solution's files (``solution.to_sto``) in ``directory``, or a failed solve's
    last iterate as :data:`FAILED_SOLUTION_FILE` (never ``solution.sto``), as ``staticdyn
    dynamic`` does. Returns the failed solve's worst constraint (text), None when converged."""
    if solution.success:
        solution.to_sto(directory)
        return None
    from staticdyn.io.storage import write_storage

    write_storage(solution.table(), Path(directory) / FAILED_SOLUTION_FILE,
                  name=solution.problem.name)
    return str(solution.worst_constraint)


@dataclass(frozen=True)
class NamedSolve:
    """A named problem, its solution and how it was reached.

    Attributes
    ----------
    gait : the problem as built (layout, description, IPOPT settings).
    solution : the solution (or the last iterate of a failed solve).
    guess_solution : the solution of :data:`GUESS_PROBLEM`'s problem that started it, or None.
    strategy : what the solver did, for ``summary.json``: ``starts`` (IPOPT runs of this
        problem whose best is kept), ``restarts`` (runs continued from an earlier end point),
        ``guess`` (where the initial guess came from), ``hessian_approximation``,
        ``mu_strategy``, ``skeletal_dynamics``, ``guess_solve_seconds`` /
        ``guess_iterations`` / ``guess_status`` of the guess's own solve, and for a staged
        solve (:attr:`GaitProblem.stages`) ``stages`` (each stage's changes, status, objective,
        iterations, seconds: :func:`staticdyn.gait.staging.stage_record`) and
        ``iterations_all_stages``; the solution's ``solve_seconds`` covers every stage.
    """

    gait: GaitProblem
    solution: DynamicSolution
    guess_solution: DynamicSolution | None
    strategy: dict[str, Any] = field(default_factory=dict)


def guess_from_file(gait: GaitProblem, path: str | Path) -> Guess:
    """A guess for ``gait`` read from a solution ``.sto`` (columns matched by name)."""
    from staticdyn.io.storage import read_storage

    table = read_storage(path)
    names = [c for c in table.columns if c != "time"]
    state_names = [c for c in names if c in gait.layout.state_names]
    control_names = [c for c in names if c in gait.layout.control_names]
    return complete_guess(gait, Guess(
        table["time"].to_numpy(), table[state_names].to_numpy(),
        table[control_names].to_numpy(), state_names=tuple(state_names),
        control_names=tuple(control_names)))


def solve_named_problem(name: str, mesh_intervals: int | None = None, *,
                        method: str | None = None,
                        build_options: Mapping[str, Any] | None = None,
                        guess_file: str | Path | None = None,
                        guess_solution: DynamicSolution | None = None,
                        progress: bool = True, log_file: str | Path | None = None,
                        say=None, guess_transform=None,
                        guess_solve_options: Mapping[str, Any] | None = None,
                        **solve_options: Any) -> NamedSolve:
    """Solve the named problem as ``staticdyn dynamic`` does.

    Parameters
    ----------
    name : one of :data:`staticdyn.gait.problems.PROBLEMS`.
    mesh_intervals : mesh intervals of the solve (and of the guess problem's solve); default:
        the problem's own (:attr:`GaitProblem.mesh_intervals`).
    method : transcription; default: the problem's own.
    build_options : keyword arguments of :func:`build_problem` (metabolics, tendon, ...).
    guess_file : a solution ``.sto`` to start from instead of the problem's own guess (then
        no guess problem is solved).
    guess_solution : a solution to start from (likewise).
    progress, log_file : as :func:`staticdyn.ocp.solve`; ``log_file`` is the problem's
        IPOPT log (the guess problem's goes beside it as ``<stem>_guess<suffix>``).
    say : a callable taking one line of text, for stage messages (default: none).
    guess_transform : a callable Guess → Guess applied to each solve's initial guess (the guess
        problem's and this problem's), e.g. ``lambda g: g.perturbed(1e-9, seed)``.
    guess_solve_options : :meth:`GaitProblem.solve` options of the guess problem's solve.
    solve_options : further :meth:`GaitProblem.solve` options (``max_iterations``,
        ``ipopt_options``, ``guess`` is not accepted: use ``guess_file``/``guess_solution``).

    Returns
    -------
    NamedSolve
    """
    build_options = dict(build_options or {})
    strategy: dict[str, Any] = {"starts": 1, "restarts": 0}
    guess_problem = GUESS_PROBLEM.get(name)
    if guess_file is None and guess_solution is None and guess_problem is not None:
        guess_options = GUESS_OPTIONS.get(name, {})
        first = build_problem(guess_problem, **guess_options)
        if say is not None:
            say(f"solving {guess_problem} first, for the guess "
                f"({mesh_intervals or first.mesh_intervals} intervals)")
        guess_log = None
        if log_file is not None:
            log_file = Path(log_file)
            guess_log = log_file.with_name(f"{log_file.stem}_guess{log_file.suffix}")
        first_guess = (guess_transform(first.problem.guess) if guess_transform is not None
                       else None)
        first_options = dict(guess_solve_options or {})
        if method is not None:
            first_options["method"] = method
        guess_solution = first.solve(mesh_intervals, progress=progress, log_file=guess_log,
                                     guess=first_guess, **first_options)
        strategy.update(guess=f"{guess_problem} solution" + "".join(
                            f", {k}={v}" for k, v in guess_options.items()),
                        guess_status=guess_solution.status,
                        guess_iterations=guess_solution.iterations,
                        guess_solve_seconds=guess_solution.solve_seconds)
    elif guess_file is not None:
        strategy["guess"] = f"file {guess_file}"
    elif guess_solution is not None:
        strategy["guess"] = "given solution"
    else:
        strategy["guess"] = "the problem's reference (tracked states, constant activations)"
    if guess_problem is not None and guess_solution is not None:
        build_options["guess_solution"] = guess_solution
    gait = build_problem(name, **build_options)
    guess = guess_from_file(gait, guess_file) if guess_file is not None else None
    if guess_transform is not None:
        guess = guess_transform(guess if guess is not None else gait.problem.guess)
    if say is not None:
        say(f"solving {name} ({mesh_intervals or gait.mesh_intervals} intervals, "
            f"{method or gait.method})")
    if method is not None:
        solve_options["method"] = method
    solution = gait.solve(mesh_intervals, progress=progress, log_file=log_file, guess=guess,
                          **solve_options)
    ipopt = {**gait.ipopt_options, **(solve_options.get("ipopt_options") or {})}
    strategy.update(hessian_approximation=ipopt.get("hessian_approximation", "exact"),
                    mu_strategy=ipopt.get("mu_strategy", "monotone"),
                    skeletal_dynamics=gait.layout.skeletal_dynamics)
    stages = (solution.solver_statistics or {}).get("stages")
    if stages:  # a staged solve (GaitProblem.stages): solve_seconds covers every stage
        strategy.update(stages=stages, final_stage_iterations=solution.iterations,
                        final_stage_ipopt=dict(gait.continued_ipopt_options),
                        iterations_all_stages=solution.iterations
                        + sum(s["iterations"] for s in stages))
    return NamedSolve(gait, solution, guess_solution, strategy)


def solution_summary(named: NamedSolve, **extra: Any) -> dict[str, Any]:
    """The ``summary.json`` of a named solve (``extra`` keys added; JSON-ready values)."""
    solution, gait = named.solution, named.gait
    model = gait.layout.model
    summary = {
        "problem": gait.name, "description": gait.description, "model": model.name,
        "n_muscles": model.n_muscles, "n_coordinates": model.n_coordinates,
        "status": solution.status, "success": solution.success,
        "outcome": "converged" if solution.success else "failed",
        "acceptable_only": solution.status == "Solved_To_Acceptable_Level",
        "objective": solution.objective, "objective_terms": solution.objective_terms,
        "iterations": solution.iterations, "solve_seconds": solution.solve_seconds,
        "setup_seconds": solution.setup_seconds,
        "max_constraint_violation": solution.max_constraint_violation,
        "worst_constraint": None if solution.worst_constraint is None
        else str(solution.worst_constraint),
        "mesh_intervals": solution.mesh_intervals, "transcription": solution.method,
        "final_time": solution.final_time, "tendon": gait.layout.tendon,
        "skeletal_dynamics": gait.layout.skeletal_dynamics,
        "metabolics": gait.options.get("metabolics"),
        "initial_joint_states": gait.options.get("initial_joint_states"),
        "parameters": solution.parameters,
        "solver_strategy": named.strategy,
    }
    summary.update(extra)
    return summary


def write_solution_directory(out: str | Path, named: NamedSolve, **extra: Any) -> Path:
    """Write a named solve into ``out`` (created; files replaced atomically, as one set).

    Converged: ``solution.sto`` (states and controls), the mechanical outputs
    (``muscle_forces.sto``, ``muscle_moments.sto``, ``contact_forces.sto``, ``kinematics.sto``,
    ``activations.sto``) and ``summary.json``. Failed (IPOPT's status not a success): the last
    iterate as ``last_iterate.sto`` (no ``solution.sto``, no mechanical outputs),
    ``diagnostics.json`` (status, iterations, worst constraint, max violation per constraint
    block) and ``summary.json`` with ``"outcome": "failed"``. ``ipopt.log`` (written by the
    solve) stays. A ``solution.sto`` of an earlier run in ``out`` is removed when the new solve
    failed, so the directory never holds a stale solution beside a failure.

    Returns
    -------
    Path
        The written state file (``solution.sto`` or ``last_iterate.sto``).
    """
    from staticdyn.atomic import atomic_write_json, staged_directory
    from staticdyn.gait.outputs import gait_outputs
    from staticdyn.io.storage import write_storage

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    solution = named.solution
    staged = out / ".results"
    with staged_directory(staged) as staging:
        if solution.success:
            state_file = solution.to_sto(staging)
            # no metabolic rates: none of the written files holds them (and the model's
            # metabolic node function need not be built for a solution directory)
            outputs = gait_outputs(named.gait.layout, solution, metabolics=None)
            outputs.to_sto(staging)
            extra = {"max_skeletal_residual": float(outputs.skeletal_residual.max()), **extra}
            if named.gait.outputs is not None:  # the problem's own files (e.g. 3-D cycles)
                extra = {**named.gait.outputs(solution, staging), **extra}
        else:
            state_file = write_storage(solution.table(), staging / FAILED_SOLUTION_FILE,
                                       in_degrees=False,
                                       name=f"{named.gait.name} last iterate ({solution.status})")
            diagnostics = {
                "status": solution.status, "iterations": solution.iterations,
                "message": solution.message,
                "max_constraint_violation": solution.max_constraint_violation,
                "worst_constraint": None if solution.worst_constraint is None
                else str(solution.worst_constraint),
                "constraint_violations": solution.constraint_violations,
            }
            atomic_write_json(staging / DIAGNOSTICS_FILE, diagnostics)
        atomic_write_json(staging / "summary.json", solution_summary(named, **extra))
    stale = (FAILED_SOLUTION_FILE, DIAGNOSTICS_FILE) if solution.success else (
        "solution.sto", "muscle_forces.sto", "muscle_moments.sto", "contact_forces.sto",
        "kinematics.sto", "activations.sto", "full_cycle.mot", "ground_reactions.mot")
    for name in stale:
        (out / name).unlink(missing_ok=True)
    for item in staged.iterdir():
        item.replace(out / item.name)
    staged.rmdir()
    return out / state_file.name


def read_summary(directory: str | Path) -> dict[str, Any]:
    """``directory/summary.json`` as a dict (``{}`` when absent)."""
    path = Path(directory) / "summary.json"
    return json.loads(path.read_text()) if path.is_file() else {}
