"""Solving the ten simulations in the seed's order, each from the one it derives from.

1. The **common guess**: the running scenario's (MinAct on its coarse mesh from the synthetic
   running step, :func:`staticdyn.scenarios.running.solve.common_guess`) at the study's
   ``guess_speed``; its CoT scales both tasks' energy terms.
2. SIM 1 (sprint) and SIM 2 (marathon) on the generic body from the common guess.
3. Every other simulation from the solution named by :attr:`Simulation.start_from` (the
   generic body's of its task; for a crossed skeleton the one on that skeleton), with its
   design free in its box or fixed at the simulation it is crossed from
   (:attr:`Simulation.design_from`): one exact-Hessian solve from a solution of the same
   task, the two stages from the other task's.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.running.problem import (
    RunningModel,
    build_running_model,
    running_musculoskeletal_model,
)
from staticdyn.scenarios.running.solve import CommonGuess, common_guess
from staticdyn.scenarios.sprint_marathon.problem import (
    design_values,
    simulation_metrics,
    task_problem,
)
from staticdyn.scenarios.sprint_marathon.spec import (
    SIMULATIONS,
    Simulation,
    SprintMarathonSpec,
)

__all__ = ["SimulationResult", "required_simulations", "run_simulations", "solve_simulation"]

CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class SimulationResult:
    """One simulation's solve and what it means: ``running`` is the plain model of its
    design (the generic one for GEN); ``scale_factors`` (``<segment>/<axis>``) and
    ``pcsa_factors`` (``<muscle>``, left and right together) its design, ``design_values``
    the design vector (empty for GEN)."""

    simulation: Simulation
    solution: DynamicSolution
    running: RunningModel
    metrics: dict[str, Any]
    wall_seconds: float
    scale_factors: dict[str, float] = field(default_factory=dict)
    pcsa_factors: dict[str, float] = field(default_factory=dict)
    design_values: np.ndarray = field(default_factory=lambda: np.zeros(0))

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


def solve_simulation(study: SprintMarathonSpec, simulation: Simulation, common: CommonGuess,
                     results: dict[int, SimulationResult], *,
                     mesh_intervals: int | None = None, log_directory: Path | None = None,
                     progress: bool = False) -> SimulationResult:
    """One simulation from the solution it derives from (``results``) or the common guess,
    its design free in its box or fixed at the simulation it is crossed from."""
    started = wallclock.perf_counter()
    same_task = simulation.start_from is not None \
        and results[simulation.start_from].simulation.task == simulation.task
    spec = study.task_spec(simulation.task, warm=same_task)
    space = study.design_space(simulation.design, running_musculoskeletal_model(spec))
    running = build_running_model(spec, design=space)
    guess = common.guess if simulation.start_from is None \
        else results[simulation.start_from].solution.to_guess()
    fixed = None if simulation.design_from is None \
        else results[simulation.design_from].design_values
    gait = task_problem(study, running, simulation.task, common.scales["mincot"], guess,
                        name=f"sim{simulation.number}-{simulation.task}", fixed_design=fixed)
    solution = gait.solve(mesh_intervals or study.mesh_intervals,
                          max_iterations=spec.max_iterations, tolerance=spec.tolerance,
                          constraint_tolerance=spec.tolerance, progress=progress,
                          log_file=None if log_directory is None
                          else Path(log_directory) / f"sim{simulation.number}_ipopt.log")
    plain, metrics = simulation_metrics(running, solution)
    values = design_values(running, solution)
    table = space.table(values) if space is not None else {}
    scale_factors = {k.removeprefix("scale/"): v for k, v in table.items()
                     if k.startswith("scale/")}
    pcsa_factors = {k.removeprefix("pcsa/"): v for k, v in table.items()
                    if k.startswith("pcsa/")}
    return SimulationResult(simulation, solution, plain, metrics,
                            wallclock.perf_counter() - started, scale_factors, pcsa_factors,
                            values)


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
