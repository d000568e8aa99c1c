"""How ``ap2001-3d`` is solved (a departure, stated in :mod:`staticdyn.gait.ap2001_3d`): the
stages, their IPOPT settings and where each one ends. Measured iterations and times:
docs/ap2001_3d.md."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

#: IPOPT settings of the predictive stage, started from the feasible stage-1 point: a small
#: initial barrier keeps IPOPT from pushing the activations to the middle of their bounds, and
#: L-BFGS (measured at 25 intervals from the same stage-1 point: Solve_Succeeded in 384
#: iterations, 310 s, 0.81 s/iteration; the exact Hessian had not converged after 300
#: iterations, 622 s, 2.1 s/iteration, violation 8.5e-3).
PREDICTIVE_IPOPT = {"mu_strategy": "monotone", "mu_init": 1e-4,
                    "hessian_approximation": "limited-memory",
                    "limited_memory_aug_solver": "extended",
                    **{f"acceptable_{k}": v for k, v in (
                        ("tol", 0.1), ("obj_change_tol", 1e-5), ("constr_viol_tol", 1e-4),
                        ("iter", 10))}}
# L-BFGS's tail: the objective settles to 6 digits long before the dual infeasibility reaches
# tol (measured at 5 intervals: 9.6621 from iteration ~180 to 600+, dual infeasibility
# 6e-3 to 1, docs/ap2001_3d.md). So the stage also stops, as Solved_To_Acceptable_Level (said
# so in the summary and on the CLI's last line), after 10 consecutive iterations that are
# feasible (violation ≤ 1e-4, the acceptance's bound), change the objective by ≤ 1e-5
# relative and have a scaled NLP error ≤ 0.1 (complementarity: IPOPT's acceptable 1e-2; the
# monotone barrier stays at μ₀ = 1e-4 under L-BFGS).
#: Iterations each stage typically takes at 25 intervals (docs/ap2001_3d.md, 2026-12-21): the
#: progress display's estimate of the time left.
EXPECTED_ITERATIONS = {"feasibility": 60, "predictive": 410}
#: Iteration limit of the feasibility stage.
FEASIBILITY_MAX_ITERATIONS = 300
#: IPOPT's optimality tolerance (tol, dual_inf_tol) of the feasibility stage (its constraint
#: tolerance stays the problem's 1e-4): its point only has to be feasible and near the IK.
FEASIBILITY_TOLERANCE = 1e-4
#: The feasibility stage also ends (Solved_To_Acceptable_Level) at its first iterate with a
#: scaled NLP error and dual infeasibility ≤ 1e-2 and a violation ≤ 1e-3: its tail oscillates
#: (violation 1e-4 to 1e-2 from iteration ~55 to 151) and stage 2 replaces its objective;
#: stage 2 took fewer iterations from that point too (docs/ap2001_3d.md, 2026-12-21).
FEASIBILITY_IPOPT = {f"acceptable_{k}": v for k, v in (
    ("tol", 1e-2), ("constr_viol_tol", 1e-3), ("dual_inf_tol", 1e-2), ("iter", 1))}


def _stage_record(solution) -> dict[str, Any]:
    """What ``solver_statistics`` keeps of a stage's solve (JSON-ready)."""
    return {"status": solution.status, "iterations": solution.iterations,
            "objective": solution.objective, "solve_seconds": solution.solve_seconds,
            "setup_seconds": solution.setup_seconds,
            "max_constraint_violation": solution.max_constraint_violation,
            # CasADi's wall times of the stage (function evaluations)
            **{k: v for k, v in (solution.solver_statistics or {}).items()
               if k.startswith("t_wall_")}}


def staged_gait_problem(gait, feasibility_problem: Callable[[], Any]):
    """``gait`` whose :meth:`solve` runs two stages (the departure stated in the module doc):

    1. **feasibility** (``feasibility_problem()`` builds it): the same constraints (A&P
       dynamics, compliant tendons, symmetry, fixed initial joint states) with the tracking
       problem's IK-tracking + effort objective, from the given guess (the tracking solution):
       the tracking solution violates the fixed initial joint states (residual 498 N at t0
       through the contact spheres), and from so infeasible a start IPOPT's barrier pushes every
       activation to about 0.5 while it restores feasibility (measured: 13 → 35 J/(kg m), then
       stalls); it ends at its first nearly feasible iterate (:data:`FEASIBILITY_IPOPT`);
    2. **predictive**: Eq. 9 from the stage-1 solution, :data:`PREDICTIVE_IPOPT`.

    ``ipopt_options`` given to :meth:`solve` apply to both stages (over each stage's own: a
    perturbation reaches both). The returned solution is stage 2's, with ``setup_seconds`` and
    ``solve_seconds`` both stages' sums and the first stage's numbers in
    ``solver_statistics["stage1"]``; stage 1's IPOPT log is ``<log>_stage1``."""
    from dataclasses import dataclass as _dataclass

    from staticdyn.gait.problems import GaitProblem

    @_dataclass(frozen=True)
    class StagedGaitProblem(GaitProblem):
        def solve(self, mesh_intervals=None, **options: Any):
            from pathlib import Path

            guess = options.pop("guess", None) or self.problem.guess
            given = dict(options.get("ipopt_options") or {})
            first_options = {k: v for k, v in options.items()
                             if k not in ("ipopt_options", "max_iterations", "tolerance",
                                          "expected_iterations")}
            if options.get("log_file") is not None:
                log = Path(options["log_file"])
                first_options["log_file"] = log.with_name(f"{log.stem}_stage1{log.suffix}")
            feasibility = feasibility_problem()
            first = GaitProblem.solve(feasibility, mesh_intervals, guess=guess,
                                      max_iterations=FEASIBILITY_MAX_ITERATIONS,
                                      tolerance=FEASIBILITY_TOLERANCE,
                                      ipopt_options={**FEASIBILITY_IPOPT, **given},
                                      **first_options)
            solution = GaitProblem.solve(self, mesh_intervals, guess=first.to_guess(),
                                         **options)
            statistics = {**(solution.solver_statistics or {}), "stage1": _stage_record(first)}
            return replace(solution, solver_statistics=statistics,
                           solve_seconds=solution.solve_seconds + first.solve_seconds,
                           setup_seconds=solution.setup_seconds + first.setup_seconds)

    fields = {f: getattr(gait, f) for f in gait.__dataclass_fields__}
    fields["ipopt_options"] = {**dict(gait.ipopt_options), **PREDICTIVE_IPOPT}
    return StagedGaitProblem(**fields)
