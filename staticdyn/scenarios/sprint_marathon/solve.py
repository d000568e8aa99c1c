"""Solving the ten simulations in the seed's order, each from the one it derives from.

1. The **common guess**: the running scenario's (MinAct on its coarse mesh from the synthetic
   running step, :func:`staticdyn.scenarios.running.solve.common_guess`) at the study's
   ``guess_speed``; its CoT scales both tasks' energy terms.
2. SIM 1 (sprint) and SIM 2 (marathon) on the generic body from the common guess.
3. Every other simulation from the generic body's solution of its task (SIM 1 for sprints,
   SIM 2 for marathons: :attr:`Simulation.start_from`), with its design free in its box or
   fixed at the simulation it is crossed from (:attr:`Simulation.design_from`).
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.running.problem import RunningModel, build_running_model
from staticdyn.scenarios.running.solve import CommonGuess, common_guess
from staticdyn.scenarios.sprint_marathon.problem import simulation_metrics, task_problem
from staticdyn.scenarios.sprint_marathon.spec import (
    SIMULATIONS,
    Simulation,
    SprintMarathonSpec,
)

__all__ = ["SimulationResult", "required_simulations", "run_simulations", "solve_simulation"]

CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class SimulationResult:
    """One simulation's solve and what it means."""

    simulation: Simulation
    solution: DynamicSolution
    running: RunningModel
    metrics: dict[str, Any]
    wall_seconds: float
    scale_factors: dict[str, float] = field(default_factory=dict)
    pcsa_factors: dict[str, float] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        """IPOPT converged and the constraints hold to 1e-4."""
        return (self.solution.status in CONVERGED
                and self.solution.max_constraint_violation <= 1e-4)


def required_simulations(numbers: Sequence[int]) -> list[int]:
    """``numbers`` with every simulation they derive from (warm start, crossed design), in
    the seed's order."""
    by_number = {s.number: s for s in SIMULATIONS}
    unknown = sorted(set(numbers) - set(by_number))
    if unknown:
        raise ValueError(f"unknown simulations {unknown}; the seed's are 1-10")
    wanted: set[int] = set()
    pending = list(numbers)
    while pending:
        number = pending.pop()
        if number in wanted:
            continue
        wanted.add(number)
        simulation = by_number[number]
        pending.extend(n for n in (simulation.start_from, simulation.design_from)
                       if n is not None)
    return sorted(wanted)


def _design_unavailable(simulation: Simulation) -> None:
    if simulation.design != "GEN":
        raise NotImplementedError(
            f"SIM {simulation.number} ({simulation.label}): the design parameters "
            "(staticdyn.model.design) are not in this build")


def solve_simulation(study: SprintMarathonSpec, simulation: Simulation, common: CommonGuess,
                     results: dict[int, SimulationResult], *,
                     mesh_intervals: int | None = None, log_directory: Path | None = None,
                     progress: bool = False) -> SimulationResult:
    """One simulation from the solution it derives from (``results``) or the common guess."""
    _design_unavailable(simulation)
    started = wallclock.perf_counter()
    running = build_running_model(study.task_spec(simulation.task))
    guess = common.guess if simulation.start_from is None \
        else results[simulation.start_from].solution.to_guess()
    gait = task_problem(study, running, simulation.task, common.scales["mincot"], guess,
                        name=f"sim{simulation.number}-{simulation.task}")
    spec = running.spec
    solution = gait.solve(mesh_intervals or study.mesh_intervals,
                          max_iterations=spec.max_iterations, tolerance=spec.tolerance,
                          constraint_tolerance=spec.tolerance, progress=progress,
                          log_file=None if log_directory is None
                          else Path(log_directory) / f"sim{simulation.number}_ipopt.log")
    metrics = simulation_metrics(running, solution)
    return SimulationResult(simulation, solution, running, metrics,
                            wallclock.perf_counter() - started)


def run_simulations(study: SprintMarathonSpec | None = None,
                    numbers: Sequence[int] | None = None, *, mesh_intervals: int | None = None,
                    log_directory: Path | None = None, progress: bool = False,
                    guess_perturbation: tuple[float, int] | None = None
                    ) -> tuple[CommonGuess, dict[int, SimulationResult]]:
    """The common guess, then ``numbers`` (default all ten) and what they derive from, in the
    seed's order.

    ``guess_perturbation``: (relative, seed): the common guess's every value multiplied by
    (1 + relative · ε) (:meth:`~staticdyn.ocp.problem.Guess.perturbed`) before the
    simulations start from it: a rounding-level robustness check (e.g. (1e-9, 1)).
    """
    study = study or SprintMarathonSpec()
    wanted = required_simulations(numbers if numbers is not None
                                  else [s.number for s in SIMULATIONS])
    common = common_guess(build_running_model(study.guess_spec()),
                          log_directory=log_directory, progress=progress)
    if guess_perturbation is not None:
        relative, seed = guess_perturbation
        common = replace(common, guess=common.guess.perturbed(relative, seed))
    results: dict[int, SimulationResult] = {}
    for simulation in SIMULATIONS:
        if simulation.number in wanted:
            results[simulation.number] = solve_simulation(
                study, simulation, common, results, mesh_intervals=mesh_intervals,
                log_directory=log_directory, progress=progress)
    return common, results
