"""``staticdyn scenario jump``'s run and output directory: the seed baseline, the optimum from
several guesses, its forward-simulation check, static optimization beside it, the figures,
``summary.json``, ``solution.sto``, ``ground_reactions.mot``, the stick-figure strip and
animation (:mod:`staticdyn.animation`) and ``index.html`` (written staged: no half-written
output).
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.gait.run import write_solution_or_last_iterate
from staticdyn.scenarios.jump.model import COORDINATES, JumpModel, jump_model
from staticdyn.scenarios.jump.problem import (
    DEFAULT_GUESSES,
    DEFAULT_MESH_INTERVALS,
    SEED_INTERVALS,
    JumpSolve,
    solve_jump,
)
from staticdyn.scenarios.jump.simulate import (
    interpolated_excitation,
    simulate,
    simulate_seed_baseline,
)
from staticdyn.scenarios.jump.spec import JumpSpec
from staticdyn.scenarios.jump.static_comparison import compare_with_static
from staticdyn.scenarios.page import figures_html, scenario_page, summary_table_html

__all__ = ["ONSET_THRESHOLD", "extensor_order", "ground_reactions", "onset_order", "run_jump"]

#: m, the seed's own hand-set result (§4.3, "~17 cm", with its own, lost, equations).
SEED_REPORTED_JUMP_HEIGHT = 0.17

#: An activation's onset: the first time it exceeds its value in the static crouch by this.
ONSET_THRESHOLD = 0.2


def onset_order(time: np.ndarray, activations: pd.DataFrame,
                threshold: float = ONSET_THRESHOLD) -> list[dict]:
    """Muscles in order of activation onset (first time a ≥ a(0) + ``threshold``: the crouch
    is held by some activations already), s; muscles that never rise so far come last with
    ``onset_s`` None."""
    onsets = []
    for name in activations.columns:
        values = activations[name].to_numpy()
        above = np.flatnonzero(values >= values[0] + threshold)
        onsets.append({"muscle": name.removesuffix("_activation"),
                       "onset_s": float(time[above[0]]) if above.size else None})
    return sorted(onsets, key=lambda item: (item["onset_s"] is None, item["onset_s"] or 0.0))


#: The extensors whose onsets Pandy & Zajac's proximal-to-distal finding orders: the knee's,
#: then the ankle's (HAMS and TA are the knee's and the ankle's flexors here, Table 3).
KNEE_EXTENSORS = ("VAS",)
ANKLE_EXTENSORS = ("GAS", "SOL", "OPF")
#: s, onsets closer than this count as simultaneous.
SIMULTANEOUS = 0.002


def extensor_order(order: list[dict]) -> str:
    """``proximal-to-distal`` when every recruited knee extensor's onset precedes every
    recruited ankle extensor's by more than :data:`SIMULTANEOUS`, ``distal-to-proximal`` for
    the reverse, ``simultaneous`` when all lie within it, else ``mixed`` (or ``not recruited``)."""
    onset = {item["muscle"]: item["onset_s"] for item in order}
    knee = [onset[m] for m in KNEE_EXTENSORS if onset.get(m) is not None]
    ankle = [onset[m] for m in ANKLE_EXTENSORS if onset.get(m) is not None]
    if not knee or not ankle:
        return "not recruited"
    if max(knee) < min(ankle) - SIMULTANEOUS:
        return "proximal-to-distal"
    if max(ankle) < min(knee) - SIMULTANEOUS:
        return "distal-to-proximal"
    if max(knee + ankle) - min(knee + ankle) <= SIMULTANEOUS:
        return "simultaneous"
    return "mixed"


def _figures(directory: Path, model: JumpModel, best: JumpSolve, baseline, static: dict) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from staticdyn.animation import solution_motion, write_motion_figures
    from staticdyn.atomic import atomic_path

    spec, solution = model.spec, best.solution
    time = solution.time
    written = []

    def save(figure, name):
        path = directory / name
        with atomic_path(path) as temporary:
            figure.savefig(temporary, format="png", dpi=100)
        plt.close(figure)
        written.append(name)

    figure, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for ax, name in zip(axes.ravel(), spec.muscle_names, strict=True):
        ax.plot(time, solution.controls[f"{name}_excitation"], color="0.6", label="excitation")
        ax.plot(time, solution.states[f"{name}_activation"], color="tab:red", label="activation")
        ax.set_title(name)
        ax.set_ylim(-0.05, 1.05)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle(f"Optimal jump: excitations and activations (lift-off {best.lift_off_time:.3f}"
                    " s)")
    figure.tight_layout()
    save(figure, "excitations_activations.png")

    figure, ax = plt.subplots(figsize=(9.5, 4))
    for colour, name in zip(("tab:blue", "tab:orange", "tab:green"), COORDINATES, strict=True):
        ax.plot(time, np.degrees(solution.states[name]), color=colour,
                label=f"{name} (optimum)")
        ax.plot(baseline.time, np.degrees(baseline.states[name]), color=colour,
                linestyle="--", label=f"{name} (seed baseline)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle (deg)")
    ax.set_title("Joint angles: foot (heel rise +), ankle (dorsiflexion +), knee (extension +)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.tight_layout()
    save(figure, "joint_angles.png")

    outputs = [model.outputs(x, u) for x, u in zip(solution.states.to_numpy(),
                                                   solution.controls.to_numpy(), strict=True)]
    force = np.array([float(o[0]) for o in outputs])
    heel = np.array([float(o[1]) for o in outputs])
    figure, ax = plt.subplots(figsize=(7, 4))
    ax.plot(time, force / (spec.total_mass * spec.gravity), label="vertical ground force")
    ax.plot(time, heel / (spec.total_mass * spec.gravity), label="of which heel")
    ax.axhline(0.0, color="0.6", linewidth=1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force (body weights)")
    ax.set_title("Ground force of the optimal jump (lift-off where it reaches zero)")
    ax.legend(fontsize=8)
    figure.tight_layout()
    save(figure, "ground_force.png")

    # the strip and the animation as `staticdyn animate` makes them from this directory
    # (skeleton.osim, solution.sto, ground_reactions.mot, written before the figures)
    motion = solution_motion(directory)
    written += list(write_motion_figures(motion, directory, frames=40, fps=10,
                                         title="Optimal jump, crouch to lift-off"))

    tables = static["tables"]
    figure, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for ax, name in zip(axes.ravel(), spec.muscle_names, strict=True):
        ax.plot(time, tables["dynamic"][name], color="tab:red", label="dynamic optimum")
        ax.plot(time, tables["ideal"][name], color="tab:blue", label="static, ideal")
        ax.plot(time, tables["flv"][name], color="tab:green", linestyle="--",
                label="static, FLV")
        ax.set_title(name)
        ax.set_ylim(-0.05, 1.05)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle("Activations: dynamic optimum vs static optimization on its motion")
    figure.tight_layout()
    save(figure, "static_vs_dynamic.png")
    return written


def ground_reactions(model: JumpModel, solution) -> pd.DataFrame:
    """The ground's force on the foot at each node, in the ExternalLoads columns
    (``ground_force_v[xyz]`` N, ``ground_force_p[xyz]`` m, ``ground_torque_[xyz]`` N m; time
    index): the vertical force of the toe pin and the heel contact together, at their centre
    of pressure on the floor (the toe at the ground origin, the heel below the ankle; the
    pin's horizontal reaction is not among the model's outputs, so the vector is vertical)."""
    from staticdyn.stick_figure import body_origins

    outputs = [model.outputs(x, u) for x, u in zip(solution.states.to_numpy(),
                                                   solution.controls.to_numpy(), strict=True)]
    total = np.array([float(o[0]) for o in outputs])
    heel = np.array([float(o[1]) for o in outputs])
    q = solution.states[list(model.skeleton.coordinate_names)].to_numpy()
    heel_x = body_origins(model.skeleton, q)[:, model.skeleton.body_names.index("shank"), 0]
    carried = np.abs(total) > 1e-9
    centre = np.where(carried, heel * heel_x / np.where(carried, total, 1.0), 0.0)
    zero = np.zeros_like(total)
    columns = {"ground_force_vx": zero, "ground_force_vy": total, "ground_force_vz": zero,
               "ground_force_px": centre, "ground_force_py": zero, "ground_force_pz": zero,
               "ground_torque_x": zero, "ground_torque_y": zero, "ground_torque_z": zero}
    return pd.DataFrame(columns, index=pd.Index(solution.time, name="time"))


def _index_html(summary: dict, figures: Sequence[str]) -> str:
    return scenario_page("jump", "max-height jump",
                         "Maximum-height jump (seed max_height_jump.txt)",
                         summary_table_html(summary) + figures_html(figures))


def _optimal_excitation(model: JumpModel, best: JumpSolve, excitations: str):
    """(t → (6,) excitations, breakpoints) of the optimum for the forward check: the grid's
    values interpolated linearly, or the 6 interval parameters exactly (piecewise-constant)."""
    solution = best.solution
    if excitations == "continuous":
        table = solution.controls[[f"{m}_excitation" for m in model.spec.muscle_names]]
        return interpolated_excitation(solution.time, table.to_numpy()), ()
    k = SEED_INTERVALS
    width = solution.parameters["duration"] / k
    values = np.array([[solution.parameters[f"{m}_excitation_{j + 1}"] for m in
                        model.spec.muscle_names] for j in range(k)])

    def excitation(t: float) -> np.ndarray:
        return values[min(int(t // width), k - 1)]

    return excitation, tuple(width * j for j in range(1, k))


def run_jump(spec: JumpSpec, out: str | Path, *, guesses: Sequence[str] = DEFAULT_GUESSES,
             mesh_intervals: int | None = None, progress: bool = True,
             figures: bool = True, excitations: str = "continuous") -> dict:
    """Solve and write the jump scenario into ``out`` (replaced as a whole on success).

    Parameters
    ----------
    spec : the jump (``body_mass`` None for the seed's leg alone).
    out : the output directory.
    guesses : named initial guesses (:data:`~.problem.GUESSES`), each solved; the best
        converged one is the reported optimum.
    mesh_intervals : of the transcription (default 40, Hermite–Simpson; 36, Radau-3, for
        piecewise-constant excitations).
    figures : write the PNG figures and index.html.
    excitations : ``continuous`` or ``piecewise-constant`` (the seed's 6 equal intervals).

    Returns
    -------
    dict, the ``summary.json`` document.
    """
    from staticdyn.atomic import atomic_write_json, atomic_write_text, staged_directory
    from staticdyn.io.storage import write_storage

    started = wallclock.perf_counter()
    if mesh_intervals is None:
        mesh_intervals = DEFAULT_MESH_INTERVALS if excitations == "continuous" else 36
    model = jump_model(spec)
    baseline = simulate_seed_baseline(model)
    solves = [solve_jump(model, kind, baseline=baseline, mesh_intervals=mesh_intervals,
                         progress=progress, excitations=excitations) for kind in guesses]
    converged = [s for s in solves if s.solution.success] or solves
    best = max(converged, key=lambda s: s.jump_height)
    solution = best.solution
    excitation, breakpoints = _optimal_excitation(model, best, excitations)
    check = simulate(model, excitation, 1.2 * best.lift_off_time, breakpoints=breakpoints,
                     min_lift_off_time=0.5 * best.lift_off_time,
                     initial_state=solution.states.iloc[0].to_numpy())  # free_crouch: its own
    static = compare_with_static(model, solution)
    activations = solution.states[[f"{m}_activation" for m in spec.muscle_names]]
    order = onset_order(solution.time, activations)
    heights = [s.jump_height for s in solves if s.solution.success]
    toe = [float(model.outputs(x, u)[2]) for x, u in zip(solution.states.to_numpy(),
                                                          solution.controls.to_numpy(),
                                                          strict=True)]
    summary = {
        "scenario": "jump",
        "excitations": excitations,
        "method": solution.method,
        "body_mass_kg": spec.total_mass,
        "point_mass_at_hip_kg": spec.point_mass,
        "jump_height_m": best.jump_height,
        "apex_height_m": best.apex_height,
        "standing_com_height_m": model.standing_com_height,
        "baseline_jump_height_m": baseline.jump_height,
        "seed_reported_jump_height_m": SEED_REPORTED_JUMP_HEIGHT,
        "baseline_lifted_off": baseline.lifted_off,
        "baseline_lift_off_time_s": baseline.lift_off_time,
        "lift_off_time_s": best.lift_off_time,
        "status": solution.status,
        "iterations": solution.iterations,
        "solve_seconds": solution.solve_seconds,
        "max_constraint_violation": solution.max_constraint_violation,
        "mesh_intervals": mesh_intervals,
        "lift_off_time_at_bound": bool(best.lift_off_time >= spec.final_time_bounds[1] - 1e-4),
        "min_toe_vertical_force_n": min(toe),
        "guess": best.guess,
        "guesses": [{"guess": s.guess, "status": s.solution.status,
                     "jump_height_m": s.jump_height, "lift_off_time_s": s.lift_off_time,
                     "iterations": s.solution.iterations,
                     "solve_seconds": s.solution.solve_seconds} for s in solves],
        "converged_height_spread_m": float(np.ptp(heights)) if heights else None,
        "muscle_onset_order": order,
        "onset_threshold": ONSET_THRESHOLD,
        "extensor_onset_order": extensor_order(order),
        "forward_simulation": {
            "lifted_off": check.lifted_off, "lift_off_time_s": check.lift_off_time,
            "jump_height_m": check.jump_height,
            "relative_height_difference": abs(check.jump_height - best.jump_height)
            / abs(best.jump_height)},
        "static_optimization": {key: value for key, value in static.items() if key != "tables"},
        "wall_seconds": None,
    }
    with staged_directory(out) as staging:
        worst = write_solution_or_last_iterate(solution, staging)
        if worst is not None:
            summary["worst_constraint"] = worst
        from staticdyn.model.osim import write_osim

        write_osim(model.skeleton, staging / "skeleton.osim")
        write_storage(ground_reactions(model, solution).reset_index(),
                      staging / "ground_reactions.mot", name="ground_reactions")
        baseline_table = pd.concat([baseline.states, baseline.excitations.add_suffix(
            "_excitation")], axis=1).reset_index()
        write_storage(baseline_table, staging / "baseline.sto", name="seed-baseline")
        comparison = pd.concat({kind: table for kind, table in static["tables"].items()},
                               axis=1)
        comparison.columns = [f"{kind}_{name}" for kind, name in comparison.columns]
        comparison.to_csv(staging / "static_vs_dynamic.csv")
        names = _figures(staging, model, best, baseline, static) if figures else []
        summary["wall_seconds"] = wallclock.perf_counter() - started
        atomic_write_json(staging / "summary.json", summary)
        if figures:
            atomic_write_text(staging / "index.html", _index_html(summary, names))
    return summary
