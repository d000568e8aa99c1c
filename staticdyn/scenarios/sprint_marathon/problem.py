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

from typing import Any

from staticdyn.gait.outputs import gait_outputs
from staticdyn.gait.problems import GaitProblem
from staticdyn.ocp.problem import Guess
from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.running.metrics import running_metrics
from staticdyn.scenarios.running.problem import RunningModel, running_problem
from staticdyn.scenarios.sprint_marathon.spec import TASKS, SprintMarathonSpec

__all__ = ["simulation_metrics", "task_problem"]


def task_problem(study: SprintMarathonSpec, running: RunningModel, task: str,
                 guess_cost: float, guess: Guess, *, name: str | None = None) -> GaitProblem:
    """``task``'s running step on ``running`` (built from :meth:`SprintMarathonSpec.task_spec`)
    from ``guess``.

    Parameters
    ----------
    guess_cost : CoT of the common guess, J/(kg m): the energy term's scale.
    """
    if task not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, not {task!r}")
    if task == "sprint":
        return running_problem(running, "mincot", guess_cost / study.energy_weight, guess,
                               name=name or "sprint", speed_weight=1.0 / study.guess_speed)
    return running_problem(running, "mincot", guess_cost, guess, name=name or "marathon")


def simulation_metrics(running: RunningModel, solution: DynamicSolution) -> dict[str, Any]:
    """Speed (Δx_com / t_step, m/s), cost (CoT: E / (m Δx_com), J/(kg m), m the body's own
    mass), body mass, step time, stride, stance, peak vertical GRF of a solution
    (:func:`staticdyn.scenarios.running.metrics.running_metrics`)."""
    outputs = gait_outputs(running.layout, solution, metabolics=running.spec.metabolics)
    metrics = running_metrics(running, solution, outputs)
    return {"speed_m_per_s": metrics["speed_m_per_s"],
            "cost_j_per_kg_m": metrics["cost_of_transport_j_per_kg_m"],
            "body_mass_kg": running.model.total_mass,
            "step_time_s": metrics["step_time_s"],
            "stride_length_m": metrics["stride_length_m"],
            "stride_frequency_hz": metrics["stride_frequency_hz"],
            "stance_fraction": metrics["stance_fraction"],
            "flight_fraction": metrics["flight_fraction"],
            "peak_vertical_grf_bw": metrics["peak_vertical_grf_bw"],
            "outputs": outputs}
