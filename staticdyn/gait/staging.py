"""Staged solves: a named problem solved after one or more preliminary problems, each started
from the previous one's end point (a continuation).

A :class:`SolveStage` is declared with the problem (:attr:`GaitProblem.stages
<staticdyn.gait.problems.GaitProblem.stages>`); :func:`solve_in_stages` runs the stages and
then the problem itself, and returns the problem's solution with ``solve_seconds`` and
``setup_seconds`` summed over every stage and each stage's figures in
``solver_statistics["stages"]`` (what ``summary.json``'s ``solver_strategy`` reports).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from staticdyn.gait.problems import GaitProblem
    from staticdyn.ocp.solution import DynamicSolution

__all__ = ["SolveStage", "solve_in_stages", "stage_record"]

#: The coarsest mesh a stage with a ``mesh_fraction`` is solved on by default.
MIN_STAGE_INTERVALS = 5


@dataclass(frozen=True)
class SolveStage:
    """A preliminary problem solved before a named problem, from the previous end point.

    Attributes
    ----------
    name : the stage's name (its IPOPT log is ``<stem>_<name><suffix>``).
    build : builds the stage's problem (same states, controls and parameters as the final
        one; built only when the stage is solved); None: the final problem itself (e.g. on a
        coarser mesh).
    changes : what differs from the final problem, as data (e.g. ``{"effort_regularization":
        1.0}``), recorded in the solution's statistics.
    solve_options : :meth:`GaitProblem.solve` options of the stage (``max_iterations``,
        ``tolerance``, ``ipopt_options``), over the stage problem's own.
    mesh_fraction : the stage's mesh intervals as a fraction of the final solve's (a coarser
        mesh: ``round(fraction · n)``, uniform); None: the final solve's mesh.
    min_intervals : a stage whose mesh would have fewer intervals is not solved (a mesh too
        coarse for the motion; the final solve then starts where the stage would have).
    final_when_solved : when this stage (the last one, on the final problem and mesh)
        converges, its solution is the result and the final solve is not run (e.g. an L-BFGS
        stage that already meets the tolerances); False: the final solve always runs.
    """

    name: str
    build: Callable[[], GaitProblem] | None = field(default=None, repr=False)
    changes: Mapping[str, Any] = field(default_factory=dict)
    solve_options: Mapping[str, Any] = field(default_factory=dict)
    mesh_fraction: float | None = None
    min_intervals: int = MIN_STAGE_INTERVALS
    final_when_solved: bool = False

    def mesh(self, final: int | Sequence[float]) -> int | Sequence[float] | None:
        """The stage's mesh for a final solve on ``final`` (intervals, or mesh points as
        fractions); None when the stage is not solved on that mesh (``min_intervals``)."""
        if self.mesh_fraction is None:
            return final
        intervals = final if isinstance(final, int) else len(final) - 1
        coarse = round(self.mesh_fraction * intervals)
        return coarse if coarse >= self.min_intervals else None


def stage_record(stage: SolveStage, solution: DynamicSolution) -> dict[str, Any]:
    """What ``summary.json`` says of one stage's solve (JSON-ready)."""
    return {"stage": stage.name, "changes": dict(stage.changes),
            "mesh_intervals": solution.mesh_intervals, "status": solution.status,
            "objective": solution.objective, "iterations": solution.iterations,
            "solve_seconds": solution.solve_seconds, "setup_seconds": solution.setup_seconds,
            "max_constraint_violation": solution.max_constraint_violation}


def solve_in_stages(gait: GaitProblem, stages: Sequence[SolveStage],
                    mesh_intervals: int | Sequence[float] | None = None,
                    **options: Any) -> DynamicSolution:
    """Solve each of ``stages`` in turn, then ``gait`` itself, each from the previous end point.

    Parameters
    ----------
    gait : the final problem (its own :meth:`~GaitProblem.solve`, without its stages, is the
        last solve, with its ``continued_ipopt_options`` over its ``ipopt_options``).
    stages : the stages, in order.
    mesh_intervals : the mesh of the final solve (default: the problem's own) and of each stage
        without a ``mesh_fraction``; a stage's guess is interpolated onto the next mesh.
    options : :meth:`GaitProblem.solve` options: ``guess`` starts the first stage (default: the
        final problem's guess); the others (``max_iterations``, ``tolerance``,
        ``ipopt_options``, ``blas_threads``, ``node_derivatives``, ``log_file`` ...) apply to
        every solve, a stage's own ``solve_options`` over them (its ``ipopt_options`` under the
        given ones, so a perturbation or a user's setting reaches every solve).

    Returns
    -------
    DynamicSolution
        The final solve's, with ``solve_seconds`` and ``setup_seconds`` the sums over every
        solve and ``solver_statistics["stages"]`` a :func:`stage_record` per stage solved. A
        stage that fails still hands its last iterate on (its status is recorded). When no
        stage is solved on this mesh (:attr:`SolveStage.min_intervals`), the one solve of
        ``gait`` without its stages.
    """
    final = replace(gait, stages=())
    solved = [(stage, stage.mesh(mesh_intervals or gait.mesh_intervals)) for stage in stages]
    solved = [(stage, mesh) for stage, mesh in solved if mesh is not None]
    if not solved:
        return final.solve(mesh_intervals, **options)
    guess = options.pop("guess", None) or gait.problem.guess
    log_file = options.get("log_file")
    shared = dict(options)
    records, solve_seconds, setup_seconds = [], 0.0, 0.0
    for stage, mesh in solved:
        stage_options = {**shared, **stage.solve_options}
        stage_options["ipopt_options"] = {**(stage.solve_options.get("ipopt_options") or {}),
                                          **(shared.get("ipopt_options") or {})}
        if log_file is not None:
            log = Path(log_file)
            stage_options["log_file"] = log.with_name(f"{log.stem}_{stage.name}{log.suffix}")
        stage_gait = stage.build() if stage.build is not None else final
        solution = stage_gait.solve(mesh, guess=guess, **stage_options)
        records.append(stage_record(stage, solution))
        solve_seconds += solution.solve_seconds
        setup_seconds += solution.setup_seconds
        guess = solution.to_guess()
    last, _ = solved[-1]
    if last.final_when_solved and solution.success and last.build is None \
            and last.mesh_fraction is None:
        statistics = {**(solution.solver_statistics or {}), "stages": records[:-1],
                      "final_stage": last.name}
        return replace(solution, solver_statistics=statistics, solve_seconds=solve_seconds,
                       setup_seconds=setup_seconds)
    options["ipopt_options"] = {**gait.continued_ipopt_options,
                                **(options.get("ipopt_options") or {})}
    # the problem's expected iterations are a solve's from its own guess, not a continuation's
    options.setdefault("expected_iterations", None)
    solution = final.solve(mesh_intervals, guess=guess, **options)
    statistics = {**(solution.solver_statistics or {}), "stages": records}
    return replace(solution, solver_statistics=statistics,
                   solve_seconds=solution.solve_seconds + solve_seconds,
                   setup_seconds=solution.setup_seconds + setup_seconds)
