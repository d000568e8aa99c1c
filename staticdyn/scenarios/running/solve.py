"""Solving the running study: the common guess, then each criterion from it.

1. :func:`~staticdyn.scenarios.running.problem.synthetic_guess` — a hand-set running step
   (no optimization).
2. The **common guess**: the spec's ``guess_criterion`` (MinAct) solved on the coarse mesh
   (``guess_mesh_intervals``) from the synthetic step, its criterion scaled by its value
   there. Walking solutions do not run: the synthetic step has the flight phase and the
   running joint ranges, and the coarse solve makes it dynamically consistent.
3. Each criterion on the full mesh from the common guess, its criterion divided by its value
   at the common guess (the seed's "scaled to the same magnitude"), in two stages (L-BFGS,
   then the exact Hessian: :attr:`RunningSpec.quasi_newton_stage`).
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from staticdyn.ocp.problem import Guess
from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.running.problem import (
    RunningModel,
    build_running_model,
    criterion_values,
    running_problem,
    synthetic_guess,
)
from staticdyn.scenarios.running.spec import CRITERIA, RunningSpec

__all__ = ["CommonGuess", "RunningSolve", "common_guess", "solve_criterion", "solve_running"]


@dataclass(frozen=True)
class CommonGuess:
    """The guess every criterion starts from, its criteria values (the scales) and how it was
    made."""

    guess: Guess
    scales: dict[str, float]
    solution: DynamicSolution | None
    seconds: float


@dataclass(frozen=True)
class RunningSolve:
    """One criterion's solve."""

    criterion: str
    solution: DynamicSolution
    scale: float
    wall_seconds: float
    extra: dict[str, Any] = field(default_factory=dict)


def _scales(running: RunningModel, guess: Guess) -> dict[str, float]:
    values = criterion_values(running, guess.time, _columns(running, guess, "states"),
                              _columns(running, guess, "controls"))
    return {c: float(values[c]) for c in CRITERIA}


def _columns(running: RunningModel, guess: Guess, kind: str):
    """The guess's states or controls in the layout's order (by name; zeros for missing)."""
    names = getattr(guess, f"{kind[:-1]}_names")
    array = getattr(guess, kind)
    wanted = getattr(running.layout, f"{kind[:-1]}_names")
    if names is None:
        return array
    column = {n: k for k, n in enumerate(names)}
    return np.column_stack([array[:, column[n]] if n in column else np.zeros(array.shape[0])
                            for n in wanted])


def common_guess(running: RunningModel, *, log_directory: Path | None = None,
                 progress: bool = False) -> CommonGuess:
    """The common guess: ``guess_criterion`` on ``guess_mesh_intervals`` from the synthetic
    running step (:mod:`module doc <staticdyn.scenarios.running.solve>`)."""
    spec = running.spec
    started = wallclock.perf_counter()
    synthetic = synthetic_guess(running)
    scale = _scales(running, synthetic)[spec.guess_criterion]
    gait = running_problem(running, spec.guess_criterion, scale, synthetic,
                           name=f"running-guess-{spec.guess_criterion}", staged=False)
    solution = gait.solve(spec.guess_mesh_intervals, max_iterations=spec.max_iterations,
                          tolerance=spec.tolerance, constraint_tolerance=spec.tolerance,
                          progress=progress,
                          log_file=None if log_directory is None
                          else Path(log_directory) / "guess_ipopt.log")
    guess = solution.to_guess()
    return CommonGuess(guess, _scales(running, guess), solution,
                       wallclock.perf_counter() - started)


def solve_criterion(running: RunningModel, criterion: str, common: CommonGuess, *,
                    mesh_intervals: int | None = None, log_directory: Path | None = None,
                    progress: bool = False) -> RunningSolve:
    """``criterion`` on the full mesh from the common guess."""
    spec = running.spec
    started = wallclock.perf_counter()
    gait = running_problem(running, criterion, common.scales[criterion], common.guess)
    solution = gait.solve(mesh_intervals or spec.mesh_intervals,
                          max_iterations=spec.max_iterations, tolerance=spec.tolerance,
                          constraint_tolerance=spec.tolerance, progress=progress,
                          log_file=None if log_directory is None
                          else Path(log_directory) / f"{criterion}_ipopt.log")
    return RunningSolve(criterion, solution, common.scales[criterion],
                        wallclock.perf_counter() - started)


def solve_running(spec: RunningSpec | None = None, criteria: Sequence[str] = CRITERIA, *,
                  mesh_intervals: int | None = None, log_directory: Path | None = None,
                  progress: bool = False) -> tuple[RunningModel, CommonGuess,
                                                   dict[str, RunningSolve]]:
    """The common guess, then each of ``criteria`` from it."""
    unknown = [c for c in criteria if c not in CRITERIA]
    if unknown:
        raise ValueError(f"unknown criteria {unknown}; expected of {CRITERIA}")
    running = build_running_model(spec)
    common = common_guess(running, log_directory=log_directory, progress=progress)
    solves = {c: solve_criterion(running, c, common, mesh_intervals=mesh_intervals,
                                 log_directory=log_directory, progress=progress)
              for c in criteria}
    return running, common, solves
