"""``staticdyn scenario gait2d``'s run and output directory: the optimal step, static
optimization beside it, ``summary.json``, ``solution.sto``, the ground reactions over two
strides as OpenSim ExternalLoads (``ground_reactions.mot`` + ``.xml``), the figures of the
seed's Figs. 3–6 and ``index.html`` (written staged: no half-written output).

Two strides are shown as the seed shows them, from left heel strike to the next-but-one: the
solved step (right heel strike to left heel strike) and its mirror (left and right swapped,
pelvis_tx and every x advanced by one step length), alternating.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.gait.run import write_solution_or_last_iterate
from staticdyn.scenarios.gait2d.model import GaitModel, gait_model
from staticdyn.scenarios.gait2d.problem import (
    CONTACT_GUESS_SINK,
    GaitSolve,
    _function,
    contact_guess,
    ground_reaction_function,
    node_torques,
    solve_gait,
)
from staticdyn.scenarios.gait2d.spec import Gait2DSpec
from staticdyn.scenarios.gait2d.static_comparison import (
    compare_with_static,
    external_loads,
    ground_reaction_table,
)
from staticdyn.scenarios.page import figures_html, scenario_page, summary_table_html

__all__ = ["SEED_SOLVE_SECONDS", "StepOutputs", "double_hump", "ground_difference",
           "left_cycle", "run_gait2d", "step_outputs", "two_strides"]

#: s, the seed's only number (§5: "about 30 seconds" to the optimum, SQP on B-splines).
SEED_SOLVE_SECONDS = 30.0
#: Steps shown (two strides, the seed's Fig. 3).
STEPS_SHOWN = 4


class StepOutputs:
    """The step's mechanics at its grid points.

    Attributes
    ----------
    time : (n,) s; q, qd, qdd : (n, 10); forces : (n, 16) N; torques : (n, 10) N m (N);
    loads : (n, 6) [F_x, F_y, M_z] right then left foot (N, N m about the origin).
    """

    def __init__(self, model: GaitModel, solve: GaitSolve) -> None:
        solution = solve.solution
        names = list(model.coordinates)
        self.time = solution.time.copy()
        self.q = solution.states[names].to_numpy(dtype=float)
        self.qd = solution.states[[f"{c}_speed" for c in names]].to_numpy(dtype=float)
        self.qdd = solution.controls[[f"{c}_acceleration" for c in names]].to_numpy(
            dtype=float)
        self.forces = solution.controls[[f"{m}_force" for m in model.muscles]].to_numpy(
            dtype=float)
        x = solution.states.to_numpy(dtype=float)
        u = solution.controls.to_numpy(dtype=float)
        torque = _function(model, "node_torques",
                           lambda q, qd, qdd, f, t: node_torques(model, q, qd, qdd, t))
        loads = ground_reaction_function(model)
        self.torques = np.array([np.asarray(torque(a, b, [], t), dtype=float).reshape(-1)
                                 for a, b, t in zip(x, u, self.time, strict=True)])
        self.loads = np.array([np.asarray(loads(a, b, [], t), dtype=float).reshape(-1)
                               for a, b, t in zip(x, u, self.time, strict=True)])


def step_outputs(model: GaitModel, solve: GaitSolve) -> StepOutputs:
    """:class:`StepOutputs` of a solved step."""
    return StepOutputs(model, solve)


def _swap_loads(loads: np.ndarray) -> np.ndarray:
    return np.hstack([loads[:, 3:6], loads[:, 0:3]])


def two_strides(model: GaitModel, outputs: StepOutputs, steps: int = STEPS_SHOWN
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time (m,) s, q (m, 10), loads (m, 6)) over ``steps`` steps from left heel strike:
    the mirrored step first, then the solved one, alternating, each advanced by a step
    length (the mirror of a load moves its foot; M_z follows the x shift)."""
    spec = model.spec
    mirror = model.mirror_index()
    tx = model.index("pelvis_tx")
    times, poses, loads = [], [], []
    for k in range(steps):
        swapped = k % 2 == 0
        q = outputs.q[:, mirror].copy() if swapped else outputs.q.copy()
        load = _swap_loads(outputs.loads) if swapped else outputs.loads.copy()
        shift = k * spec.step_length
        q[:, tx] += shift
        load[:, 2] += shift * load[:, 1]
        load[:, 5] += shift * load[:, 4]
        rows = slice(0, None) if k == 0 else slice(1, None)  # the junction once
        times.append(outputs.time[rows] + k * spec.step_time)
        poses.append(q[rows])
        loads.append(load[rows])
    return np.concatenate(times), np.vstack(poses), np.vstack(loads)


def left_cycle(right: np.ndarray, left: np.ndarray) -> np.ndarray:
    """A left-leg quantity over one gait cycle from left heel strike: the right leg's over
    the solved step (its mirror is the left's first half cycle), then the left leg's."""
    return np.concatenate([right, left[1:]])


def double_hump(cycle: np.ndarray, vertical: np.ndarray, weight: float,
                stance: float) -> dict:
    """Peaks and trough of one foot's vertical force (N) over its stance (cycle fraction
    ``stance``): the first peak in the stance's first half, the second in its second half,
    the trough between them, in body weights; ``double_hump`` when both peaks exceed the
    trough by at least 5 % of body weight."""
    inside = cycle <= stance + 1e-9
    c, f = cycle[inside], vertical[inside] / weight
    half = c <= stance / 2
    first = int(np.argmax(np.where(half, f, -np.inf)))
    second = int(np.argmax(np.where(~half, f, -np.inf)))
    trough = float(f[first:second + 1].min()) if second > first else float("nan")
    return {"first_peak_bw": float(f[first]), "first_peak_cycle": float(c[first]),
            "trough_bw": trough, "second_peak_bw": float(f[second]),
            "second_peak_cycle": float(c[second]),
            "double_hump": bool(second > first and min(f[first], f[second]) - trough >= 0.05)}


def _figures(directory: Path, model: GaitModel, outputs: StepOutputs, static: dict) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from staticdyn.atomic import atomic_path
    from staticdyn.stick_figure import body_origins, draw_stick_figure

    spec, skeleton = model.spec, model.skeleton
    weight = skeleton.body_weight
    written = []
    ground = {"zmp": "zero-moment point", "contact": "contact spheres"}[spec.ground]

    def save(figure, name):
        with atomic_path(directory / name) as temporary:
            figure.savefig(temporary, format="png", dpi=100)
        plt.close(figure)
        written.append(name)

    # Fig. 3: two strides, the ZMP (the total ground reaction's centre of pressure) as stars
    time, q, loads = two_strides(model, outputs)
    origins = body_origins(skeleton, q)
    figure, ax = plt.subplots(figsize=(15, 3.6))
    picks = np.unique(np.round(np.linspace(0, len(time) - 1, 33)).astype(int))
    for k in picks:
        draw_stick_figure(ax, skeleton, origins[k], alpha=0.85)
    vertical = loads[:, 1] + loads[:, 4]
    carried = vertical > 0.02 * weight
    zmp = (loads[:, 2] + loads[:, 5])[carried] / vertical[carried]
    ax.plot(zmp[::2], np.zeros_like(zmp[::2]), "*", color="black", markersize=6,
            label="ZMP (centre of pressure of the total ground reaction)")
    ax.axhline(0.0, color="0.5", linewidth=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("fore-aft position x (m)")
    ax.set_ylabel("height y (m)")
    ax.set_title(f"Two strides from left heel strike, {spec.speed:g} m/s, "
                 f"{spec.step_length:g} m steps (right leg red, left blue; ground: {ground})")
    ax.legend(loc="upper left", fontsize=8)
    figure.tight_layout()
    save(figure, "stick_figure.png")

    cycle = np.concatenate([outputs.time, outputs.time[1:] + spec.step_time])
    percent = 100.0 * cycle / (2.0 * spec.step_time)
    # left toe-off, % of the cycle: imposed by the ZMP phases; found from the force otherwise
    toe_off = 100.0 * (1.0 + spec.double_support_fraction) / 2.0
    if spec.ground == "contact":
        left = left_cycle(outputs.loads[:, 1], outputs.loads[:, 4])
        unloaded = np.flatnonzero((percent > 50.0) & (left < 0.01 * weight))
        toe_off = float(percent[unloaded[0]]) if unloaded.size else toe_off
    index = model.index

    # Fig. 4: hip and knee torques of the left leg over its cycle
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, joint, label in ((axes[0], "hip_flexion", "hip (flexion +)"),
                             (axes[1], "knee_angle", "knee (extension +)")):
        values = left_cycle(outputs.torques[:, index(f"{joint}_r")],
                            outputs.torques[:, index(f"{joint}_l")])
        ax.plot(percent, values, color="tab:blue")
        ax.axhline(0.0, color="0.6", linewidth=0.8)
        ax.axvline(toe_off, color="0.6", linestyle=":", label="toe-off")
        limit = spec.torque_limit(f"{joint}_l")
        ax.set_title(f"left {label} torque (limit ±{limit:g} N m)")
        ax.set_xlabel("gait cycle (% from left heel strike)")
        ax.set_ylabel("joint torque (N m)")
        ax.legend(fontsize=8)
    figure.tight_layout()
    save(figure, "joint_torques.png")

    # Fig. 5: vertical and fore-aft ground reaction of the left foot over its cycle
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, column, label in ((axes[0], 1, "vertical"), (axes[1], 0, "fore-aft")):
        left = left_cycle(outputs.loads[:, column], outputs.loads[:, 3 + column])
        right = left_cycle(outputs.loads[:, 3 + column], outputs.loads[:, column])
        ax.plot(percent, left / weight, color="tab:blue", label="left foot")
        ax.plot(percent, right / weight, color="tab:red", linestyle="--", linewidth=1,
                label="right foot")
        ax.axhline(0.0, color="0.6", linewidth=0.8)
        ax.axvline(toe_off, color="0.6", linestyle=":")
        ax.set_title(f"{label} ground reaction ({ground})")
        ax.set_xlabel("gait cycle (% from left heel strike)")
        ax.set_ylabel("force (body weights)")
        ax.legend(fontsize=8)
    figure.tight_layout()
    save(figure, "ground_reactions.png")

    # Fig. 6: normalized left-leg muscle forces, with static optimization on the same motion
    tables = static["tables"]
    figure, axes = plt.subplots(2, 4, figsize=(13, 5.5), sharex=True, sharey=True)
    top = max(0.3, 1.08 * float((outputs.forces / model.max_forces).max()))
    for ax, (group, muscle) in zip(axes.ravel(), spec.muscle_groups, strict=True):
        j_r, j_l = model.muscles.index(f"{muscle}_r"), model.muscles.index(f"{muscle}_l")
        f_max = model.max_forces[j_l]
        dynamic = left_cycle(outputs.forces[:, j_r], outputs.forces[:, j_l]) / f_max
        static_values = left_cycle(tables["static"][f"{muscle}_r"].to_numpy(),
                                   tables["static"][f"{muscle}_l"].to_numpy()) / f_max
        ax.plot(percent, dynamic, color="tab:blue", label="predictive (Eq. 5)")
        ax.plot(percent[::3], static_values[::3], "o", color="tab:orange", markersize=3,
                label="static optimization")
        ax.axvline(toe_off, color="0.6", linestyle=":")
        ax.set_title(f"{group} ({muscle}, f_max {f_max:g} N)", fontsize=9)
        ax.set_ylim(-0.02, top)
    for ax in axes[1]:
        ax.set_xlabel("gait cycle (%)")
    for ax in axes[:, 0]:
        ax.set_ylabel("force / f_max")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle(f"Normalized left-leg muscle forces over a gait cycle (left toe-off "
                    f"dotted, {toe_off:.0f} %)")
    figure.tight_layout()
    save(figure, "muscle_forces.png")
    return written


def _index_html(summary: dict, figures: Sequence[str]) -> str:
    return scenario_page("gait2d", "predictive 2-D gait",
                         "Predictive 2-D gait with muscle forces as design variables (seed "
                         "predictive_2d_gait.txt)",
                         summary_table_html(summary) + figures_html(figures))


def _summary(model: GaitModel, solve: GaitSolve, outputs: StepOutputs, static: dict) -> dict:
    spec, solution = model.spec, solve.solution
    weight = model.skeleton.body_weight
    cycle = np.concatenate([outputs.time, outputs.time[1:] + spec.step_time])
    cycle = cycle / (2.0 * spec.step_time)
    vertical = left_cycle(outputs.loads[:, 1], outputs.loads[:, 4])
    stance = (1.0 + spec.double_support_fraction) / 2.0
    mirror = model.muscle_mirror_index()
    force_symmetry = float(np.abs(outputs.forces[-1] - outputs.forces[0, mirror]).max())
    statistics = solution.solver_statistics
    return {
        "scenario": "gait2d",
        "status": solution.status,
        "iterations": solution.iterations,
        "solve_seconds": solution.solve_seconds,
        "objective": solution.objective,
        "max_constraint_violation": solution.max_constraint_violation,
        "speed_m_per_s": spec.speed,
        "step_length_m": spec.step_length,
        "step_time_s": spec.step_time,
        "ground": spec.ground,
        "objective_terms": solution.objective_terms,
        "seed_solve_seconds": SEED_SOLVE_SECONDS,
        "setup_seconds": solution.setup_seconds,
        "function_seconds": float(sum(v for k, v in statistics.items()
                                      if k.startswith("t_wall_nlp"))),
        "method": solution.method,
        "mesh_intervals": solution.mesh_intervals,
        "tolerance": spec.tolerance,
        "model": spec.model,
        "degrees_of_freedom": len(model.coordinates),
        "seed_degrees_of_freedom": 12,
        "muscles": list(model.muscles),
        "seed_muscle_groups": {group: muscle for group, muscle in spec.muscle_groups},
        "double_support_fraction_of_step": spec.double_support_fraction,
        "double_support_seconds": spec.double_support_time,
        "torque_limits_n_m": dict(spec.torque_limits),
        "moment_arms_m": {muscle: {c: float(model.moment_arms[i, j])
                                   for i, c in enumerate(model.muscle_joints)
                                   if model.moment_arms[i, j] != 0.0}
                          for j, muscle in enumerate(model.muscles)},
        "max_pelvis_residual": float(np.abs(outputs.torques[:, :3]).max()),
        "max_abs_torque_n_m": {c: float(np.abs(outputs.torques[:, model.index(c)]).max())
                               for c in model.joints},
        "left_vertical_grf": double_hump(cycle, vertical, weight, stance),
        "muscle_force_symmetry_max_n": force_symmetry,
        "static_optimization": {k: v for k, v in static.items() if k != "tables"},
        "wall_seconds": None,
    }


def ground_difference(zmp_model: GaitModel, zmp: GaitSolve, model: GaitModel,
                      outputs: StepOutputs) -> dict:
    """The contact step beside the ZMP step (same mesh): objectives and their terms, the
    largest differences of the vertical and fore-aft ground reactions (body weights), of the
    joint angles (deg) and torques (N m), and both left-foot vertical-force humps."""
    reference = step_outputs(zmp_model, zmp)
    spec = model.spec
    weight = model.skeleton.body_weight
    cycle = np.concatenate([outputs.time, outputs.time[1:] + spec.step_time])
    cycle = cycle / (2.0 * spec.step_time)
    stance = (1.0 + spec.double_support_fraction) / 2.0
    joints = [model.index(c) for c in model.joints]
    return {
        "zmp_status": zmp.solution.status, "zmp_iterations": zmp.solution.iterations,
        "zmp_solve_seconds": zmp.solution.solve_seconds,
        "zmp_objective": zmp.solution.objective,
        "zmp_objective_terms": zmp.solution.objective_terms,
        "max_abs_vertical_grf_difference_bw": float(np.abs(
            outputs.loads[:, [1, 4]] - reference.loads[:, [1, 4]]).max() / weight),
        "max_abs_fore_aft_grf_difference_bw": float(np.abs(
            outputs.loads[:, [0, 3]] - reference.loads[:, [0, 3]]).max() / weight),
        "max_abs_joint_angle_difference_deg": float(np.degrees(np.abs(
            outputs.q[:, joints] - reference.q[:, joints]).max())),
        "max_abs_joint_torque_difference_n_m": float(np.abs(
            outputs.torques[:, joints] - reference.torques[:, joints]).max()),
        "zmp_left_vertical_grf": double_hump(
            cycle, left_cycle(reference.loads[:, 1], reference.loads[:, 4]), weight, stance),
    }


def run_gait2d(spec: Gait2DSpec, out: str | Path, *, progress: bool = True,
               figures: bool = True) -> dict:
    """Solve and write the scenario into ``out`` (replaced as a whole on success).

    Returns
    -------
    dict, the ``summary.json`` document.
    """
    from staticdyn.atomic import atomic_write_json, atomic_write_text, staged_directory
    from staticdyn.io.external_loads import write_external_loads
    from staticdyn.io.storage import write_storage
    from staticdyn.model.osim import write_osim

    started = wallclock.perf_counter()
    model = gait_model(spec)
    zmp = None
    if spec.ground == "contact":  # from the ZMP step: the spheres need a walking guess
        zmp_model = gait_model(replace(spec, ground="zmp"))
        zmp = solve_gait(zmp_model, progress=progress)
        solve = solve_gait(model, progress=progress, guess=contact_guess(zmp.solution))
    else:
        solve = solve_gait(model, progress=progress)
    solution = solve.solution
    outputs = step_outputs(model, solve)
    step_loads = ground_reaction_table(outputs.time, outputs.loads)
    static = compare_with_static(model, solution, external_loads(step_loads))
    summary = _summary(model, solve, outputs, static)
    if zmp is not None:
        summary["guess"] = "the zmp step (same mesh), pelvis lowered by " \
                           f"{CONTACT_GUESS_SINK * 1e3:g} mm"
        summary["zmp_comparison"] = ground_difference(zmp_model, zmp, model, outputs)
    time, _, loads = two_strides(model, outputs)
    strides = external_loads(ground_reaction_table(time, loads))
    with staged_directory(out) as staging:
        worst = write_solution_or_last_iterate(solution, staging)
        if worst is not None:
            summary["worst_constraint"] = worst
        write_osim(model.skeleton, staging / "skeleton.osim")
        write_external_loads(strides, staging / "ground_reactions.xml",
                             staging / "ground_reactions.mot", name="gait2d ground reactions")
        torques = pd.DataFrame(outputs.torques, columns=[
            f"{c}_{'force' if c in ('pelvis_tx', 'pelvis_ty') else 'moment'}"
            for c in model.coordinates], index=pd.Index(outputs.time, name="time"))
        write_storage(torques.reset_index(), staging / "joint_torques.sto",
                      name="gait2d joint torques")
        comparison = pd.concat(static["tables"], axis=1)
        comparison.columns = [f"{kind}_{name}" for kind, name in comparison.columns]
        comparison.to_csv(staging / "static_vs_dynamic.csv")
        names = _figures(staging, model, outputs, static) if figures else []
        summary["wall_seconds"] = wallclock.perf_counter() - started
        atomic_write_json(staging / "summary.json", summary)
        if figures:
            atomic_write_text(staging / "index.html", _index_html(summary, names))
    return summary

