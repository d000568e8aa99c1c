"""Static optimization on the optimal step's kinematics, beside its muscle forces: the known
equivalence of the seed's formulation, frame by frame.

The muscle forces enter the seed's problem only through its objective's Σ (f/f_max)² and
R f = τ at each instant (Eqs. 5, 8, 9), so at every grid point the optimum's forces are the
static optimum of that point's torques: static optimization with ideal muscles (F = a F0,
so a = f/f_max and Σ a² is the seed's muscle term), the same constant moment arms
(:attr:`~staticdyn.static.problem.StaticProblem.moment_arms`) and the hip, knee and ankle
moments must give the same forces. Here the moments come from the toolkit's inverse dynamics
(:func:`staticdyn.inverse_dynamics.generalized_forces`) of the step's q, q̇, q̈ with its ground
reactions as OpenSim ExternalLoads (``ground_reactions.mot``'s columns), and the static
problem is solved by :func:`staticdyn.static.solve.solve_static_problem` (DAQP, exact).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from staticdyn.inverse_dynamics import Kinematics, generalized_forces
from staticdyn.io.external_loads import ExternalForce, ExternalLoads
from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.gait2d.model import FEET, GaitModel
from staticdyn.static.problem import StaticProblem
from staticdyn.static.solve import StaticSolution, solve_static_problem

__all__ = ["FOOT_NAMES", "compare_with_static", "external_loads", "ground_reaction_table",
           "static_forces"]

#: ExternalLoads force name (and column prefix) of each foot body.
FOOT_NAMES = {"calcn_r": "right", "calcn_l": "left"}


def ground_reaction_table(time: np.ndarray, loads: np.ndarray) -> pd.DataFrame:
    """The feet's loads (n, 6: [F_x, F_y, M_z] right then left, N and N m about the ground
    origin) as ExternalLoads columns ``<foot>_force_v[xyz]`` N, ``<foot>_force_p[xyz]`` m (the
    centre of pressure on the floor, M_z/F_y; 0 where the foot carries nothing) and
    ``<foot>_torque_[xyz]`` N m (0: no free moment), ``time`` first."""
    columns: dict[str, np.ndarray] = {"time": np.asarray(time, dtype=float)}
    zero = np.zeros(len(time))
    for k, foot in enumerate(FEET):
        fx, fy, mz = loads[:, 3 * k], loads[:, 3 * k + 1], loads[:, 3 * k + 2]
        carried = np.abs(fy) > 1e-9
        centre = np.where(carried, mz / np.where(carried, fy, 1.0), 0.0)
        prefix = FOOT_NAMES[foot]
        columns.update({f"{prefix}_force_vx": fx, f"{prefix}_force_vy": fy,
                        f"{prefix}_force_vz": zero, f"{prefix}_force_px": centre,
                        f"{prefix}_force_py": zero, f"{prefix}_force_pz": zero,
                        f"{prefix}_torque_x": zero, f"{prefix}_torque_y": zero,
                        f"{prefix}_torque_z": zero})
    return pd.DataFrame(columns)


def external_loads(table: pd.DataFrame, source: str = "ground_reactions.mot") -> ExternalLoads:
    """The ExternalLoads of :func:`ground_reaction_table`'s columns (in ground, on the
    calcanei)."""
    forces = tuple(ExternalForce(name, foot, force_identifier=f"{name}_force_v",
                                 point_identifier=f"{name}_force_p",
                                 torque_identifier=f"{name}_torque_")
                   for foot, name in FOOT_NAMES.items())
    return ExternalLoads(forces, table, source=source)


def step_kinematics(model: GaitModel, solution: DynamicSolution) -> Kinematics:
    """The step's q, q̇, q̈ at its grid points (the solution's own values)."""
    names = list(model.coordinates)
    return Kinematics(model.skeleton, solution.time.copy(),
                      solution.states[names].to_numpy(dtype=float),
                      solution.states[[f"{c}_speed" for c in names]].to_numpy(dtype=float),
                      solution.controls[[f"{c}_acceleration" for c in names]].to_numpy(
                          dtype=float), source=f"{solution.problem.name} solution")


def static_forces(model: GaitModel, solution: DynamicSolution,
                  loads: ExternalLoads) -> StaticSolution:
    """Static optimization (ideal muscles, Σ a², the constant R; hip, knee and ankle moments
    by the toolkit's inverse dynamics with ``loads``) at the step's grid points."""
    kinematics = step_kinematics(model, solution)
    target = generalized_forces(model.skeleton, kinematics, loads)
    problem = StaticProblem(model.skeleton, muscles="ideal", criterion="activation",
                            exponent=2.0, coordinates=model.muscle_joints,
                            moment_arms=tuple(map(tuple, model.moment_arms_full.tolist())))
    return solve_static_problem(problem, kinematics, target, backend="daqp")


def compare_with_static(model: GaitModel, solution: DynamicSolution,
                        loads: ExternalLoads) -> dict:
    """The optimum's muscle forces beside static optimization's, in numbers.

    Returns
    -------
    dict, JSON-ready: frames, the static solve's status, the largest |difference| in N and
    in f_max, per muscle the RMS difference (N) and the peaks; plus ``tables`` (not JSON):
    ``dynamic`` and ``static`` forces (N, time index, muscle columns).
    """
    static = static_forces(model, solution, loads)
    dynamic = solution.controls[[f"{m}_force" for m in model.muscles]].to_numpy(dtype=float)
    forces = static.muscle_forces.to_numpy(dtype=float)
    difference = forces - dynamic
    normalized = difference / model.max_forces
    index = pd.Index(solution.time, name="time")
    muscles = {name: {"rms_difference_n": float(np.sqrt(np.mean(difference[:, j] ** 2))),
                      "peak_dynamic_n": float(dynamic[:, j].max()),
                      "peak_static_n": float(forces[:, j].max())}
               for j, name in enumerate(model.muscles)}
    return {
        "frames": int(solution.time.size),
        "criterion": "sum (f/f_max)^2 (ideal muscles, activation criterion, exponent 2)",
        "moment_arms": "constant, the dynamic problem's R",
        "static_success": bool(static.success),
        "static_backend": static.backend,
        "max_moment_residual_n_m": float(static.moment_residual.max()),
        "max_abs_difference_n": float(np.abs(difference).max()),
        "max_abs_difference_of_f_max": float(np.abs(normalized).max()),
        "muscles": muscles,
        "tables": {"dynamic": pd.DataFrame(dynamic, index=index, columns=list(model.muscles)),
                   "static": pd.DataFrame(forces, index=index, columns=list(model.muscles))},
    }
