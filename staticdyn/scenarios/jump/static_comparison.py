"""Static optimization on the optimal jump's kinematics and muscle moments, beside its
activations: what the per-frame solution misses without activation dynamics.

Per grid point of the dynamic solution, the ankle and knee moments of the muscles (R F_T of the
optimum) are met by activations minimising Σ a² (A&P 2001 Eqs. 13–14), with the project's
per-frame QP (:func:`staticdyn.static.qp.solve_frames`) and two muscle models (A&P 2001 Eqs.
11–12): ``ideal`` (F = a F0M) and ``flv`` (F = a F0M f_L f_V cos α, rigid tendon at the
optimum's muscle-tendon lengths and speeds, DeGroote–Fregly curves).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from staticdyn.model.muscles.degroote2016 import DeGrooteFregly2016Model
from staticdyn.ocp.solution import DynamicSolution
from staticdyn.scenarios.jump.model import JumpModel
from staticdyn.static.problem import FrameData
from staticdyn.static.qp import solve_frames

__all__ = ["static_activations", "compare_with_static", "rigid_tendon_fiber_velocities"]

_MUSCLE = DeGrooteFregly2016Model()


def _node_outputs(model: JumpModel, solution: DynamicSolution) -> dict[str, np.ndarray]:
    x = solution.states.to_numpy()
    u = solution.controls.to_numpy()
    names = model.outputs.name_out()
    rows = [model.outputs(xi, ui) for xi, ui in zip(x, u, strict=True)]
    return {name: np.array([np.asarray(row[k]).reshape(-1) for row in rows])
            for k, name in enumerate(names)}


def rigid_tendon_fiber_velocities(model: JumpModel, solution: DynamicSolution) -> np.ndarray:
    """(n_nodes, 6) normalized fiber velocities (v_max units) a rigid tendon would impose on
    the optimum's muscle-tendon lengths and speeds (below −1: faster than v_max, no force)."""
    outputs = _node_outputs(model, solution)
    qd = solution.states.iloc[:, 3:6].to_numpy()
    speed = -(qd @ model.moment_arms)
    length = outputs["muscle_tendon_length"]
    return np.column_stack([
        _MUSCLE.rigid_tendon_fiber_state(params, length[:, i], speed[:, i])[1]
        for i, params in enumerate(model.parameters)])


def static_activations(model: JumpModel, solution: DynamicSolution, muscles: str
                       ) -> tuple[pd.DataFrame, pd.Series]:
    """Static-optimization activations on the solution's grid.

    Parameters
    ----------
    model, solution : the jump and its optimum.
    muscles : ``ideal`` or ``flv``.

    Returns
    -------
    activations : DataFrame (n_nodes, 6), time index (s).
    status : Series (n_nodes,) per-frame solver status (``solved``, ``infeasible``).
    """
    outputs = _node_outputs(model, solution)
    time = solution.time
    n_frames = time.size
    arms = model.moment_arms[1:]  # ankle and knee rows (no muscle crosses the toe)
    target = outputs["muscle_torque"][:, 1:]
    qd = solution.states.iloc[:, 3:6].to_numpy()
    speed = -(qd @ model.moment_arms)  # l̇_MT = −Rᵀ q̇ (constant-arm paths)
    length = outputs["muscle_tendon_length"]
    if muscles == "ideal":
        force = np.broadcast_to([p.max_isometric_force for p in model.parameters],
                                (n_frames, model.n_muscles)).copy()  # A&P 2001 Eq. 11
    elif muscles == "flv":
        force = np.empty((n_frames, model.n_muscles))
        for i, params in enumerate(model.parameters):
            _, _, cos_alpha = _MUSCLE.rigid_tendon_fiber_state(params, length[:, i], speed[:, i])
            force[:, i] = _MUSCLE.static_optimization_force_per_activation(
                params, length[:, i], speed[:, i]) * cos_alpha  # A&P 2001 Eq. 12
    else:
        raise ValueError(f"muscles must be 'ideal' or 'flv', got {muscles!r}")
    data = FrameData(time=time, moment_arms=np.broadcast_to(arms, (n_frames, *arms.shape)),
                     force_per_activation=force, passive_force=np.zeros_like(force),
                     reserve_columns=np.zeros((n_frames, 2, 0)), target=target,
                     lower=np.zeros(model.n_muscles), upper=np.ones(model.n_muscles),
                     weights=np.ones((n_frames, model.n_muscles)))
    result = solve_frames(data, exponent=2.0)
    index = pd.Index(time, name="time")
    return (pd.DataFrame(result.x, index=index, columns=list(model.spec.muscle_names)),
            pd.Series(result.status, index=index, name="status"))


def compare_with_static(model: JumpModel, solution: DynamicSolution) -> dict:
    """The optimum's activations beside static optimization's (both muscle models), in numbers.

    Returns
    -------
    dict, JSON-ready: per muscle model, ``infeasible_frames``, per muscle the peak activation
    (dynamic, static), the RMS difference, and ``max_rise_rate`` (1/s) of the static
    activations beside the fastest rise A&P Eq. 2 allows from the same activation
    ((1 − a)(1/τ_rise + 1/τ_fall), u = 1), with the fraction of intervals whose static rise is
    faster than that bound, and (``flv``) the fraction of frames where a rigid tendon would
    make the fiber shorten faster than v_max; plus the activations (``tables``, not JSON).
    """
    spec = model.spec
    dynamic = solution.states[[f"{m}_activation" for m in spec.muscle_names]].to_numpy()
    time = solution.time
    result: dict = {"frames": int(time.size), "tables": {}}
    ceiling = 1.0 / spec.rise_time_constant + 1.0 / spec.fall_time_constant
    rigid = rigid_tendon_fiber_velocities(model, solution)
    for kind in ("ideal", "flv"):
        activations, status = static_activations(model, solution, kind)
        static = activations.to_numpy()
        dt = np.diff(time)
        rise = np.diff(static, axis=0) / dt[:, None]
        allowed = (1.0 - static[:-1]) * ceiling  # A&P 2001 Eq. 2 with u = 1
        muscles = {}
        for j, name in enumerate(spec.muscle_names):
            muscles[name] = {
                "peak_dynamic": float(dynamic[:, j].max()),
                "peak_static": float(static[:, j].max()),
                "rms_difference": float(np.sqrt(np.mean((static[:, j] - dynamic[:, j]) ** 2))),
                "max_rise_rate_static_per_s": float(rise[:, j].max()),
                "fraction_faster_than_activation_dynamics": float(
                    np.mean(rise[:, j] > allowed[:, j] + 1e-9)),
            }
            if kind == "flv":
                muscles[name]["fraction_rigid_tendon_faster_than_vmax"] = float(
                    np.mean(rigid[:, j] < -1.0))
        result[kind] = {"infeasible_frames": int(np.sum(status.to_numpy() != "solved")),
                        "muscles": muscles,
                        "mean_rms_difference": float(np.mean(
                            [m["rms_difference"] for m in muscles.values()]))}
        result["tables"][kind] = activations
    result["tables"]["dynamic"] = pd.DataFrame(dynamic, index=pd.Index(time, name="time"),
                                               columns=list(spec.muscle_names))
    return result
