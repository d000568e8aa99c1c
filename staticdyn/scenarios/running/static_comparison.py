"""Static optimization on each criterion's running step, beside its dynamic solution: is
Anderson & Pandy (2001)'s equivalence of static and dynamic optimization still true at
3.65 m/s?

As the A&P comparison (:mod:`staticdyn.compare.pipeline`): at every grid point of the dynamic
solution, the muscles' joint moments of the solution (Σ_m r_jm F_m, hip, knee and ankle of
both legs: the coordinates the muscles cross) are met by activations minimising Σ a²
(:class:`staticdyn.static.problem.StaticProblem`, the project's per-frame QP) with two muscle
models: ``ideal`` (F = a F0) and ``flv`` (F = a F0 f_L f_V cos α with the dynamic problem's
tendons: ``flv-compliant``, the fibre states from the tendon's compliance as A&P's, for
compliant tendons; a rigid tendon otherwise). Per muscle: the RMS and peak differences of the
forces (in F0) and activations against the dynamic solution's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from staticdyn.gait.outputs import GaitOutputs
from staticdyn.inverse_dynamics import Kinematics
from staticdyn.static.problem import StaticProblem
from staticdyn.static.solve import StaticSolution, solve_static_problem

__all__ = ["STATIC_MODELS", "compare_with_static", "static_solutions"]

#: The static-optimization muscle models compared (A&P 2001 Eqs. 11-12).
STATIC_MODELS = ("ideal", "flv")


def static_solutions(model, outputs: GaitOutputs, *, compliant: bool = False
                     ) -> dict[str, StaticSolution]:
    """Static optimization (ideal, flv) at the dynamic solution's grid points, for the
    solution's own muscle moments; ``compliant``: flv with compliant tendons."""
    time = outputs.coordinates.index.to_numpy()
    kinematics = Kinematics(model, time, outputs.coordinates.to_numpy(),
                            outputs.speeds.to_numpy(), outputs.accelerations.to_numpy(),
                            source="running dynamic solution")
    moments = outputs.muscle_moments
    crossed = tuple(c for c, name in zip(model.coordinate_names, moments.columns, strict=True)
                    if np.abs(moments[name].to_numpy()).max() > 1e-9)
    muscles = {"ideal": "ideal", "flv": "flv-compliant" if compliant else "flv"}
    return {kind: solve_static_problem(StaticProblem(model, muscles=muscles[kind],
                                                     coordinates=crossed),
                                       kinematics, moments.to_numpy())
            for kind in STATIC_MODELS}


def compare_with_static(model, outputs: GaitOutputs,
                        static: dict[str, StaticSolution] | None = None, *,
                        compliant: bool = False) -> dict[str, Any]:
    """Per static model and muscle: RMS and peak of |F_static − F_dynamic| / F0 and of the
    activation difference; the frames the QP could not meet; the mean over muscles.

    Returns a JSON-ready dict (``tables`` holds the DataFrames, not JSON).
    """
    static = static or static_solutions(model, outputs, compliant=compliant)
    f0 = np.array([m.max_isometric_force for m in model.muscles])
    dynamic_force = outputs.muscle_forces.to_numpy()
    dynamic_activation = outputs.activations.to_numpy()
    result: dict[str, Any] = {"frames": int(dynamic_force.shape[0]), "tables": {}}
    for kind, solution in static.items():
        force = solution.muscle_forces.to_numpy()
        activation = solution.activations[list(model.muscle_names)].to_numpy()
        dforce = (force - dynamic_force) / f0
        dact = activation - dynamic_activation
        muscles = {}
        for j, name in enumerate(model.muscle_names):
            muscles[name] = {
                "rms_force_difference_f0": float(np.sqrt(np.mean(dforce[:, j] ** 2))),
                "max_force_difference_f0": float(np.abs(dforce[:, j]).max()),
                "rms_activation_difference": float(np.sqrt(np.mean(dact[:, j] ** 2))),
                "peak_activation_dynamic": float(dynamic_activation[:, j].max()),
                "peak_activation_static": float(activation[:, j].max()),
            }
        solved = solution.status.to_numpy() == "solved"
        result[kind] = {
            "muscle_model": solution.problem.muscles,
            "infeasible_frames": int(np.sum(~solved)),
            "max_moment_residual": float(np.abs(solution.moment_residual.to_numpy()).max()),
            "mean_rms_force_difference_f0": float(np.mean(
                [m["rms_force_difference_f0"] for m in muscles.values()])),
            "mean_rms_activation_difference": float(np.mean(
                [m["rms_activation_difference"] for m in muscles.values()])),
            "muscles": muscles,
        }
        result["tables"][kind] = pd.DataFrame(activation, index=outputs.activations.index,
                                              columns=list(model.muscle_names))
    result["tables"]["dynamic"] = outputs.activations
    return result
