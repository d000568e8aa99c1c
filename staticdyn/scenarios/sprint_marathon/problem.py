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
        design; ``running_problem``'s ``design_values``); None: free in their box, with the
        muscle-volume constraint (≤ ``volume_increase``) where the design has PCSA factors.
    """
    if task not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, not {task!r}")
    layout = running.layout
    if fixed_design is not None and (layout.designed is None
                                     or np.size(fixed_design) != layout.n_design):
        raise ValueError(f"fixed_design: {np.size(fixed_design)} values for a layout with "
                         f"{layout.n_design} design parameters")
    options = {"design_values": fixed_design, "max_volume_increase": study.volume_increase}
    if task == "sprint":
        return running_problem(running, "mincot", guess_cost / study.energy_weight, guess,
                               name=name or "sprint", speed_weight=1.0 / study.guess_speed,
                               **options)
    return running_problem(running, "mincot", guess_cost, guess, name=name or "marathon",
                           **options)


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
