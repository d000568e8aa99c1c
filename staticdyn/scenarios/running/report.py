"""``staticdyn scenario running``'s run and output directory: the common guess, each criterion
from it, their metrics beside the seed's table, static optimization on each criterion's
kinematics, the figures, ``summary.json``, the solutions and ``index.html`` (written staged: no
half-written output).
"""

from __future__ import annotations

import dataclasses
import html
import time as wallclock
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from staticdyn.gait.outputs import GaitOutputs, gait_outputs
from staticdyn.gait.run import write_solution_or_last_iterate
from staticdyn.scenarios.page import figures_html, scenario_page
from staticdyn.scenarios.running.metrics import (
    STANCE_THRESHOLD,
    running_metrics,
    stride_series,
    vertical_grf,
)
from staticdyn.scenarios.running.problem import RunningModel
from staticdyn.scenarios.running.solve import RunningSolve, solve_running
from staticdyn.scenarios.running.spec import CRITERIA, SEED_TABLE, RunningSpec
from staticdyn.scenarios.running.static_comparison import compare_with_static

__all__ = ["EMG_NOTE", "LABELS", "criterion_summary", "run_running", "stride_from_strike"]

LABELS = {"mincot": "MinCoT", "minact": "MinAct", "minstress": "MinStress"}
COLOURS = {"mincot": "tab:green", "minact": "tab:blue", "minstress": "tab:red"}
#: The right leg's nine muscles, seed order (§2b).
LEG_MUSCLES = ("iliopsoas", "glut_max", "rect_fem", "vasti", "bifemsh", "hamstrings",
               "tib_ant", "soleus", "gastroc")
EMG_NOTE = ("The seed's activation-EMG cross-correlations (0.58 / 0.67 / 0.59) cannot be "
            "reproduced: there is no running EMG (nor running kinematics or GRF) in shared/; "
            "only the seed's own numbers are shown.")


def criterion_summary(solve: RunningSolve, metrics: dict[str, Any]) -> dict[str, Any]:
    """One entry of ``summary.json``'s ``criteria`` (the issue's keys first)."""
    solution = solve.solution
    stages = (solution.solver_statistics or {}).get("stages", [])
    iterations = solution.iterations + sum(int(s["iterations"]) for s in stages)
    return {
        "cost_of_transport_j_per_kg_m": metrics["cost_of_transport_j_per_kg_m"],
        "speed_m_per_s": metrics["speed_m_per_s"],
        "stride_length_m": metrics["stride_length_m"],
        "stride_frequency_hz": metrics["stride_frequency_hz"],
        "stance_fraction": metrics["stance_fraction"],
        "peak_vasti_activation": metrics["peak_vasti_activation"],
        "objective": solution.objective,
        "status": solution.status,
        "iterations": iterations,
        "solve_seconds": solution.solve_seconds,
        "max_constraint_violation": solution.max_constraint_violation,
        "wall_seconds": solve.wall_seconds,
        "stages": [{"stage": s["stage"], "status": s["status"], "iterations": s["iterations"],
                    "solve_seconds": s["solve_seconds"], "objective": s["objective"]}
                   for s in stages] + [{"stage": (solution.solver_statistics or {}).get(
                                            "final_stage",
                                            "exact-hessian" if stages else "single"),
                                        "status": solution.status,
                                        "iterations": solution.iterations,
                                        "objective": solution.objective}],
        "setup_seconds": solution.setup_seconds,
        "mesh_intervals": solution.mesh_intervals,
        "objective_terms": dict(solution.objective_terms),
        "criterion_scale": solve.scale,
        "step_time_s": metrics["step_time_s"],
        "flight_fraction": metrics["flight_fraction"],
        "double_support_fraction": metrics["double_support_fraction"],
        "peak_vertical_grf_bw": metrics["peak_vertical_grf_bw"],
        "criteria_values": metrics["criteria_values"],
    }


def stride_from_strike(outputs: GaitOutputs, grf: pd.DataFrame, right: pd.Series,
                       left: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """A right-side quantity over the stride (0-100 %) from right heel strike: the step's
    right values then its left ones (:func:`~.metrics.stride_series`), rolled so that 0 % is
    where the right foot's vertical force first rises above the stance threshold."""
    frame = pd.DataFrame({"r": right.to_numpy(), "l": left.to_numpy()},
                         index=outputs.coordinates.index)
    t, values = stride_series(frame, "r", "l")
    forces = pd.DataFrame({"r": grf["right"].to_numpy(), "l": grf["left"].to_numpy()},
                          index=outputs.coordinates.index)
    _, force = stride_series(forces, "r", "l")
    stance = force > STANCE_THRESHOLD
    rises = np.flatnonzero(stance & ~np.roll(stance, 1))
    shift = int(rises[0]) if rises.size else 0
    period = t[-1] + (t[1] - t[0])
    percent = 100.0 * t / period
    return percent, np.roll(values, -shift)


def _figures(directory: Path, running: RunningModel, results: dict[str, dict]) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from staticdyn.scenarios.page import figure_writer

    save, written = figure_writer(directory)

    # joint angles over the stride
    figure, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (joint, title, sign) in zip(axes, (("hip_flexion", "hip flexion (°)", 1.0),
                                               ("knee_angle", "knee flexion (°)", -1.0),
                                               ("ankle_angle", "ankle dorsiflexion (°)", 1.0)),
                                        strict=True):
        for criterion, result in results.items():
            outputs, grf = result["outputs"], result["grf"]
            percent, values = stride_from_strike(outputs, grf,
                                                 outputs.coordinates[f"{joint}_r"],
                                                 outputs.coordinates[f"{joint}_l"])
            ax.plot(percent, sign * np.rad2deg(values), color=COLOURS[criterion],
                    label=LABELS[criterion])
        ax.set_title(title)
        ax.set_xlabel("% stride from right foot strike")
    axes[0].legend()
    figure.suptitle("Right leg joint angles over the stride, three criteria, 3.65 m/s")
    figure.tight_layout()
    save(figure, "joint_angles.png")

    # activations
    figure, axes = plt.subplots(3, 3, figsize=(13, 9), sharex=True, sharey=True)
    for ax, muscle in zip(axes.ravel(), LEG_MUSCLES, strict=True):
        for criterion, result in results.items():
            outputs, grf = result["outputs"], result["grf"]
            percent, values = stride_from_strike(outputs, grf,
                                                 outputs.activations[f"{muscle}_r"],
                                                 outputs.activations[f"{muscle}_l"])
            ax.plot(percent, values, color=COLOURS[criterion], label=LABELS[criterion])
        ax.set_title(muscle)
        ax.set_ylim(0, 1.02)
    for ax in axes[-1]:
        ax.set_xlabel("% stride from right foot strike")
    axes[0, 0].legend()
    figure.suptitle("Right leg activations over the stride")
    figure.tight_layout()
    save(figure, "activations.png")

    # vertical ground reaction force
    figure, ax = plt.subplots(figsize=(7, 4))
    for criterion, result in results.items():
        outputs, grf = result["outputs"], result["grf"]
        percent, values = stride_from_strike(outputs, grf, grf["right"], grf["left"])
        ax.plot(percent, values, color=COLOURS[criterion], label=LABELS[criterion])
    ax.set_xlabel("% stride from right foot strike")
    ax.set_ylabel("right foot vertical GRF (body weights)")
    ax.legend()
    ax.set_title("Vertical ground reaction force")
    figure.tight_layout()
    save(figure, "vertical_grf.png")

    # static vs dynamic, per muscle
    figure, axes = plt.subplots(1, len(results), figsize=(4.5 * len(results), 4), sharey=True,
                                squeeze=False)
    for ax, (criterion, result) in zip(axes[0], results.items(), strict=True):
        static = result["static"]
        positions = np.arange(len(LEG_MUSCLES))
        for offset, kind in ((-0.2, "ideal"), (0.2, "flv")):
            values = [_stride_rms(static[kind]["muscles"], muscle) for muscle in LEG_MUSCLES]
            ax.bar(positions + offset, values, width=0.4, label=kind)
        ax.set_xticks(positions, LEG_MUSCLES, rotation=60, fontsize=8)
        ax.set_title(f"{LABELS[criterion]}: static − dynamic")
    axes[0, 0].set_ylabel("RMS muscle-force difference (F0)")
    axes[0, 0].legend()
    figure.tight_layout()
    save(figure, "static_vs_dynamic.png")
    return written


def _stride_rms(muscles: dict[str, dict], muscle: str, key: str = "rms_force_difference_f0"
                ) -> float:
    """RMS over the stride of a right-leg muscle: the right and left muscles' over the step."""
    return float(np.sqrt(0.5 * (muscles[f"{muscle}_r"][key] ** 2
                                + muscles[f"{muscle}_l"][key] ** 2)))


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "—"
    if isinstance(value, tuple):  # (mean, SD)
        return f"{value[0]:.{digits}f} ± {value[1]:.{digits}f}"
    return f"{value:.{digits}f}"


def seed_table_rows(summary: dict[str, Any]) -> list[list[str]]:
    """The seed's table beside ours: per quantity, human, then per criterion seed / ours."""
    rows = []
    criteria = summary["criteria"]
    for key, seed in SEED_TABLE.items():
        row = [key, _fmt(seed["human"])]
        for criterion in CRITERIA:
            seed_value = seed[criterion]
            if isinstance(seed_value, tuple):  # a range, not mean ± SD
                seed_text = f"{seed_value[0]:.2f}–{seed_value[1]:.2f}"
            else:
                seed_text = _fmt(seed_value)
            ours = criteria.get(criterion, {}).get(key)
            row.append(f"{seed_text} / {_fmt(ours)}")
        rows.append(row)
    return rows


def _index_html(summary: dict[str, Any], figures: Sequence[str]) -> str:
    head = ("<tr><th>quantity</th><th>human (seed)</th>"
            + "".join(f"<th>{LABELS[c]} seed / ours</th>" for c in CRITERIA) + "</tr>")
    body = "".join("<tr>" + "".join(f"<td>{html.escape(cell)}</td>" for cell in row) + "</tr>"
                   for row in seed_table_rows(summary))
    runs = "".join(
        f"<tr><td>{LABELS[c]}</td><td>{html.escape(v['status'])}</td><td>{v['iterations']}</td>"
        f"<td>{v['solve_seconds']:.1f}</td><td>{v['max_constraint_violation']:.1e}</td>"
        f"<td>{v['objective']:.4f}</td></tr>" for c, v in summary["criteria"].items())
    static_rows = "".join(
        f"<tr><td>{LABELS[c]}</td>"
        + "".join(f"<td>{v[kind]['mean_rms_force_difference_f0']:.3f}</td>"
                  f"<td>{v[kind]['mean_rms_activation_difference']:.3f}</td>"
                  for kind in ("ideal", "flv")) + "</tr>"
        for c, v in summary.get("static_optimization", {}).items())
    findings = "".join(f"<li>{html.escape(line)}</li>" for line in summary["findings"])
    return scenario_page(
        "running", "running criteria",
        "Optimality criteria for running (seed miller_2012_running_optimality.txt)",
        f"<p>{html.escape(summary['description'])}</p>"
        f"<table border='1'>{head}{body}</table><ul>{findings}</ul>"
        "<h3>Solves</h3><table border='1'><tr><th>criterion</th><th>status</th>"
        "<th>iterations</th><th>IPOPT s</th><th>max violation</th><th>objective</th></tr>"
        f"{runs}</table>"
        "<h3>Static optimization on each criterion's kinematics (mean over muscles of the "
        "RMS difference from the dynamic solution)</h3><table border='1'><tr><th>criterion"
        "</th><th>ideal: force (F0)</th><th>ideal: activation</th><th>FLV: force (F0)</th>"
        f"<th>FLV: activation</th></tr>{static_rows}</table>"
        f"<p>{html.escape(EMG_NOTE)}</p>" + figures_html(figures))


def _spheres_per_foot(running: RunningModel) -> int:
    return sum(1 for g in running.model.contact_geometry
               if g.radius is not None and g.frame.endswith("_r"))


def own_criterion_lowest(criteria: dict[str, dict]) -> dict[str, bool]:
    """Per criterion solved: whether its solution has the lowest value of its own criterion
    among the solutions (a check that each solve reached its own optimum region)."""
    return {c: all(v["criteria_values"][c] <= w["criteria_values"][c] + 1e-12
                   for w in criteria.values()) for c, v in criteria.items()}


def findings(summary: dict[str, Any]) -> list[str]:
    """The acceptance items in words, from the numbers."""
    criteria = summary["criteria"]
    lines = []
    cot = {c: v["cost_of_transport_j_per_kg_m"] for c, v in criteria.items()}
    if len(cot) == 3:
        order = sorted(cot, key=cot.get)
        lines.append("CoT order: " + " < ".join(f"{LABELS[c]} {cot[c]:.2f}" for c in order)
                     + " J/(kg m); the seed: MinCoT 3.6 < MinAct 4.4 < MinStress 4.7 (human "
                     "4.24 ± 0.90)")
    mean, sd = SEED_TABLE["cost_of_transport_j_per_kg_m"]["human"]
    for c, value in cot.items():
        inside = abs(value - mean) <= sd
        lines.append(f"{LABELS[c]} CoT {value:.2f}: {(value - mean) / sd:+.1f} SD from the "
                     f"human mean ({'within' if inside else 'outside'} 1 SD)")
    if len(criteria) > 1:
        lowest = own_criterion_lowest(criteria)
        lines.append("each solution has the lowest value of its own criterion: " + ", ".join(
            f"{LABELS[c]} {'yes' if ok else 'NO'}" for c, ok in lowest.items()))
    vasti = {c: v["peak_vasti_activation"] for c, v in criteria.items()}
    lines.append("peak stance vasti activation: " + ", ".join(
        f"{LABELS[c]} {100 * v:.0f} %" for c, v in vasti.items())
        + " (seed: MinCoT 49 %, MinAct 62 %, MinStress 24 %)")
    converged = all(v["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
                    and v["max_constraint_violation"] <= 1e-4 for v in criteria.values())
    lines.append(("all criteria converged" if converged else "NOT all criteria converged")
                 + " from the same guess (violation ≤ 1e-4)")
    return lines


def run_running(spec: RunningSpec | None = None, out: str | Path = "running",
                criteria: Sequence[str] = CRITERIA, *, mesh_intervals: int | None = None,
                progress: bool = True, figures: bool = True, static: bool = True
                ) -> dict[str, Any]:
    """Solve and write the running scenario into ``out`` (replaced as a whole on success).

    Returns the ``summary.json`` document.
    """
    from staticdyn.atomic import atomic_write_json, atomic_write_text, staged_directory

    spec = spec or RunningSpec()
    started = wallclock.perf_counter()
    out = Path(out)
    with staged_directory(out) as staging:
        logs = staging / "logs"
        logs.mkdir()
        running, common, solves = solve_running(spec, criteria, mesh_intervals=mesh_intervals,
                                                log_directory=logs, progress=progress)
        results: dict[str, dict] = {}
        summary: dict[str, Any] = {
            "scenario": "running",
            "seed": "miller_2012_running_optimality.txt",
            "description": (
                f"Predictive symmetric running step on {spec.model} "
                f"({running.model.total_mass:.1f} kg, 9 DeGrooteFregly2016 muscles per leg, "
                f"{spec.tendon} tendons, {_spheres_per_foot(running)} contact spheres per "
                f"foot, " + (f"moco_2d_gait's, stiffness ×{spec.contact_stiffness_factor:g}"
                             if spec.contact_set == "moco" else "PredSim's (Falisse 2022)")
                + f"), mean speed {spec.speed} m/s "
                f"imposed for every criterion, step time free in "
                f"[{spec.step_time_bounds[0]:.3f}, {spec.step_time_bounds[1]:.3f}] s, "
                f"{spec.metabolics} metabolics + {spec.standing_rate} W/kg, criterion scaled "
                f"by its value at the common guess + {spec.passive_weight} ε_pas."),
            "model": spec.model,
            "body_mass_kg": running.model.total_mass,
            "speed_imposed_m_per_s": spec.speed,
            "step_time_bounds_s": list(spec.step_time_bounds),
            "method": "hermite-simpson",
            "common_guess": {
                "criterion": spec.guess_criterion,
                "mesh_intervals": spec.guess_mesh_intervals,
                "status": common.solution.status if common.solution else None,
                "iterations": common.solution.iterations if common.solution else None,
                "solve_seconds": common.solution.solve_seconds if common.solution else None,
                "wall_seconds": common.seconds,
                "criteria_values": common.scales,
            },
            "criteria": {},
            "seed_table": {k: {c: list(v) if isinstance(v, tuple) else v
                               for c, v in row.items()} for k, row in SEED_TABLE.items()},
            "emg": EMG_NOTE,
            "spec": dataclasses.asdict(spec),
        }
        if common.solution is not None:
            (staging / "guess").mkdir()
            common.solution.to_sto(staging / "guess")
        static_summary = {}
        for criterion, solve in solves.items():
            solution = solve.solution
            outputs = gait_outputs(running.layout, solution, metabolics=spec.metabolics)
            metrics = running_metrics(running, solution, outputs)
            summary["criteria"][criterion] = criterion_summary(solve, metrics)
            directory = staging / criterion
            directory.mkdir()
            worst = write_solution_or_last_iterate(solution, directory)
            if worst is not None:
                summary["criteria"][criterion]["worst_constraint"] = worst
            result = {"outputs": outputs, "grf": vertical_grf(running, outputs)}
            if static:
                comparison = compare_with_static(running.model, outputs,
                                                 compliant=running.layout.compliant_tendons)
                tables = comparison.pop("tables")
                static_summary[criterion] = comparison
                table = pd.concat(tables, axis=1)
                table.columns = [f"{kind}_{name}" for kind, name in table.columns]
                table.to_csv(directory / "static_vs_dynamic.csv")
                result["static"] = comparison
            results[criterion] = result
        if static:
            summary["static_optimization"] = static_summary
        cot = {c: v["cost_of_transport_j_per_kg_m"] for c, v in summary["criteria"].items()}
        summary["cost_of_transport_order"] = sorted(cot, key=cot.get)
        summary["own_criterion_lowest"] = own_criterion_lowest(summary["criteria"])
        summary["findings"] = findings(summary)
        names = _figures(staging, running, results) if figures and static else []
        summary["wall_seconds"] = wallclock.perf_counter() - started
        atomic_write_json(staging / "summary.json", summary)
        atomic_write_text(staging / "index.html", _index_html(summary, names))
    return summary
