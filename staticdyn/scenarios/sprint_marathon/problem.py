"""The two tasks as optimal-control problems on the running scenario's step
(:func:`staticdyn.scenarios.running.problem.running_problem`), and what a solution means in
the seed's terms.

* **sprint**: J = − v̄ / v_ref + w_E · CoT / CoT(guess) (+ the running problem's ε_pas and
  regularizations), v̄ = |Δr_com| / t_step free, the step time free in a wide range
  (reading note: −v̄ + 10⁻³ J_marathon / J_marathon(guess));
* **marathon**: v̄ = 3.33 m/s imposed, J = CoT / CoT(guess) (+ the same), CoT = E / (m Δx_com),
  E the Umberger 2003 muscle energy + 1.93 W/kg (the running scenario's MinCoT), per kg of
  the body's own mass.

Both are the running scenario's MinCoT problem: the sprint's energy term is MinCoT scaled by
CoT(guess) / w_E, plus the speed term (``running_problem``'s ``speed_weight``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from staticdyn.gait.elements import design_volume_constraint
from staticdyn.gait.outputs import gait_outputs
from staticdyn.gait.problems import GaitProblem
from staticdyn.ocp.problem import Guess
from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.running.metrics import running_metrics
from staticdyn.scenarios.running.problem import (
    RunningModel,
    criterion_integrands,
    running_problem,
)
from staticdyn.scenarios.sprint_marathon.spec import TASKS, SprintMarathonSpec

__all__ = ["design_values", "numeric_running_model", "simulation_metrics", "task_problem"]


def task_problem(study: SprintMarathonSpec, running: RunningModel, task: str,
                 guess_cost: float, guess: Guess, *, name: str | None = None,
                 fixed_design: np.ndarray | None = None) -> GaitProblem:
    """``task``'s running step on ``running`` (built from :meth:`SprintMarathonSpec.task_spec`,
    with or without a design) from ``guess``.

    Parameters
    ----------
    guess_cost : CoT of the common guess, J/(kg m): the energy term's scale.
    fixed_design : (n_design,) the design parameters fixed at these values (a crossed
        design: their bounds collapsed onto them, the guess's set to them); None: free in
        their box, with the muscle-volume constraint (≤ ``volume_increase``) where the
        design has PCSA factors.
    """
    if task not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, not {task!r}")
    layout = running.layout
    if fixed_design is not None:
        if layout.designed is None or np.size(fixed_design) != layout.n_design:
            raise ValueError(f"fixed_design: {np.size(fixed_design)} values for a layout "
                             f"with {layout.n_design} design parameters")
        guess = _with_design(guess, layout.design_names, np.asarray(fixed_design, float))
    if task == "sprint":
        gait = running_problem(running, "mincot", guess_cost / study.energy_weight, guess,
                               name=name or "sprint", speed_weight=1.0 / study.guess_speed)
    else:
        gait = running_problem(running, "mincot", guess_cost, guess, name=name or "marathon")
    if layout.designed is None:
        return gait
    problem = gait.problem
    if fixed_design is not None:
        value = dict(zip(layout.design_names, map(float, fixed_design), strict=True))
        parameters = [replace(v, lower=value[v.name], upper=value[v.name])
                      if v.name in value else v for v in problem.parameters]
        problem = replace(problem, parameters=parameters)
    elif layout.designed.space.muscles:
        problem = replace(problem, endpoint_constraints=(
            *problem.endpoint_constraints,
            design_volume_constraint(layout, study.volume_increase)))
    return replace(gait, problem=problem)


def _with_design(guess: Guess, names: tuple[str, ...], values: np.ndarray) -> Guess:
    """``guess`` with its design parameters (``names``) set to ``values``."""
    given = dict(zip(guess.parameter_names or (), guess.parameters
                     if guess.parameters is not None else (), strict=True))
    given.update(zip(names, map(float, values), strict=True))
    return Guess(guess.time, guess.states, guess.controls,
                 np.array(list(given.values()), dtype=float), guess.state_names,
                 guess.control_names, tuple(given))


def design_values(running: RunningModel, solution: DynamicSolution) -> np.ndarray:
    """(n_design,) the solution's design parameters (empty without a design)."""
    return np.array([solution.parameters[name] for name in running.layout.design_names],
                    dtype=float)


def numeric_running_model(running: RunningModel, values: np.ndarray) -> RunningModel:
    """The running model of one design as a plain model (its numbers floats): what a
    solution's metrics, outputs and figures are computed on. Without a design,
    ``running`` itself."""
    layout = running.layout
    if layout.designed is None:
        return running
    plain = layout.at(values)
    return replace(running, layout=plain, integrands=criterion_integrands(plain, running.spec))


def simulation_metrics(running: RunningModel, solution: DynamicSolution
                       ) -> tuple[RunningModel, dict[str, Any]]:
    """The plain model of the solution's design (:func:`numeric_running_model`) and the
    solution's speed (Δx_com / t_step, m/s), cost (CoT: E / (m Δx_com), J/(kg m), m the
    design's own body mass), body mass, step time, stride, stance, peak vertical GRF
    (:func:`staticdyn.scenarios.running.metrics.running_metrics`) and outputs."""
    plain = numeric_running_model(running, design_values(running, solution))
    outputs = gait_outputs(plain.layout, solution, metabolics=plain.spec.metabolics)
    metrics = running_metrics(plain, solution, outputs)
    return plain, {"speed_m_per_s": metrics["speed_m_per_s"],
                   "cost_j_per_kg_m": metrics["cost_of_transport_j_per_kg_m"],
                   "body_mass_kg": plain.model.total_mass,
                   "step_time_s": metrics["step_time_s"],
                   "stride_length_m": metrics["stride_length_m"],
                   "stride_frequency_hz": metrics["stride_frequency_hz"],
                   "stance_fraction": metrics["stance_fraction"],
                   "flight_fraction": metrics["flight_fraction"],
                   "peak_vertical_grf_bw": metrics["peak_vertical_grf_bw"],
                   "outputs": outputs}
