"""What a running solution means in the seed's terms: cost of transport, speed, stride length
and frequency, stance fraction, peak stance vasti activation, and the full stride.

A step (right heel strike to left heel strike) holds the stride under the symmetry: the right
leg's stride is the right leg over the step followed by the left leg over the step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from staticdyn.gait.outputs import GaitOutputs, gait_outputs
from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.running.problem import RunningModel, criterion_values

__all__ = ["STANCE_THRESHOLD", "quadrature_weights", "running_metrics", "stride_series",
           "vertical_grf"]

#: Vertical ground force (fraction of body weight) above which a foot is in stance: the
#: smooth contact model never reaches exactly zero (a few N of force in flight).
STANCE_THRESHOLD = 0.02


def quadrature_weights(solution: DynamicSolution) -> np.ndarray:
    """Hermite-Simpson weights of the solution's grid (mesh points and midpoints), s: the
    problem's own quadrature, so criteria recomputed here equal the solver's."""
    time = np.asarray(solution.time, dtype=float)
    weights = np.zeros(time.size)
    mesh = np.flatnonzero(solution.is_mesh_point)
    if solution.method != "hermite-simpson" or mesh.size * 2 - 1 != time.size:
        weights[1:] += 0.5 * np.diff(time)
        weights[:-1] += 0.5 * np.diff(time)
        return weights
    for i, j in zip(mesh[:-1], mesh[1:], strict=True):
        h = time[j] - time[i]
        weights[i] += h / 6
        weights[(i + j) // 2] += 4 * h / 6
        weights[j] += h / 6
    return weights


def vertical_grf(running: RunningModel, outputs: GaitOutputs) -> pd.DataFrame:
    """Vertical ground force per foot over the step, body weights: columns ``right``,
    ``left``."""
    model = running.model
    weight = model.total_mass * float(np.linalg.norm(model.gravity))
    frame = {g.name: g.frame for g in model.contact_geometry}
    result = {}
    for side, suffix in (("right", "_r"), ("left", "_l")):
        columns = [f"{f.name}_fy" for f in model.contact_forces
                   if frame.get(f.sphere, "").endswith(suffix)]
        result[side] = outputs.contact_forces[columns].sum(axis=1) / weight
    return pd.DataFrame(result)


def stride_series(step: pd.DataFrame, right: str, left: str) -> tuple[np.ndarray, np.ndarray]:
    """The right-side quantity over the stride from a step: ``right`` over the step, then
    ``left`` over the step (shifted by the step time). Returns (time from right heel strike
    (s), values); the shared point at the step's end appears once."""
    time = step.index.to_numpy()
    duration = time[-1] - time[0]
    t = np.concatenate([time - time[0], time[1:] - time[0] + duration])
    values = np.concatenate([step[right].to_numpy(), step[left].to_numpy()[1:]])
    return t, values


def _fraction_in_stance(time: np.ndarray, force: np.ndarray, weights: np.ndarray) -> float:
    return float(np.dot(weights, force > STANCE_THRESHOLD) / (time[-1] - time[0]))


def running_metrics(running: RunningModel, solution: DynamicSolution,
                    outputs: GaitOutputs | None = None) -> dict[str, Any]:
    """The seed's quantities of one criterion's solution (the keys of ``summary.json``'s
    ``criteria`` entries that describe the motion), plus the three criteria's values.

    - ``cost_of_transport_j_per_kg_m``: E / (m Δx_com), E the gross metabolic energy of the
      step (Umberger 2003 muscles + 1.93 W/kg), whatever the criterion solved;
    - ``speed_m_per_s``: Δx_com / t_step; ``stride_length_m``: 2 Δx_com;
      ``stride_frequency_hz``: 1 / (2 t_step);
    - ``stance_fraction``: the fraction of the stride the right foot carries more than
      :data:`STANCE_THRESHOLD` body weight (right over the step + left over the step);
    - ``peak_vasti_activation``: the largest vasti activation while its own foot is in stance;
    - ``criteria_values``: OC1-OC3 and ε_pas of this solution (unscaled).
    """
    outputs = outputs or gait_outputs(running.layout, solution,
                                      metabolics=running.spec.metabolics)
    x = solution.states[list(running.layout.state_names)].to_numpy()
    u = solution.controls[list(running.layout.control_names)].to_numpy()
    time = np.asarray(solution.time, dtype=float)
    weights = quadrature_weights(solution)
    values = criterion_values(running, time, x, u, weights=weights)
    duration = float(time[-1] - time[0])
    grf = vertical_grf(running, outputs)
    right = _fraction_in_stance(time, grf["right"].to_numpy(), weights)
    left = _fraction_in_stance(time, grf["left"].to_numpy(), weights)
    vasti = []
    for side, suffix in (("right", "_r"), ("left", "_l")):
        stance = grf[side].to_numpy() > STANCE_THRESHOLD
        activation = outputs.activations[f"vasti{suffix}"].to_numpy()
        vasti.append(float(activation[stance].max()) if stance.any() else 0.0)
    both = (grf["right"].to_numpy() > STANCE_THRESHOLD) & (grf["left"].to_numpy()
                                                           > STANCE_THRESHOLD)
    flight = (grf["right"].to_numpy() <= STANCE_THRESHOLD) & (grf["left"].to_numpy()
                                                              <= STANCE_THRESHOLD)
    return {
        "cost_of_transport_j_per_kg_m": values["mincot"],
        "speed_m_per_s": values["displacement"] / duration,
        "stride_length_m": 2.0 * values["displacement"],
        "stride_frequency_hz": 1.0 / (2.0 * duration),
        "stance_fraction": 0.5 * (right + left),
        "flight_fraction": float(np.dot(weights, flight) / duration),
        "double_support_fraction": float(np.dot(weights, both) / duration),
        "peak_vasti_activation": max(vasti),
        "peak_vertical_grf_bw": float(grf.to_numpy().max()),
        "step_time_s": duration,
        "criteria_values": {k: values[k] for k in ("mincot", "minact", "minstress",
                                                   "passive")},
    }
