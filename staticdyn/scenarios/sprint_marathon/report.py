"""``staticdyn scenario sprint-marathon``'s output directory: the ten simulations' numbers in
``summary.json`` (the issue's keys), the seed's table with ours, the checks that follow from
the design, the figures (the optimized skeletons side by side, the PCSA changes per muscle,
speed and cost of every simulation) and ``index.html``; written staged (no half-written
output).
"""

from __future__ import annotations

import html
import time as wallclock
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from staticdyn.gait.run import write_solution_or_last_iterate
from staticdyn.scenarios.page import figures_html, scenario_page
from staticdyn.scenarios.running.solve import CommonGuess
from staticdyn.scenarios.sprint_marathon.solve import SimulationResult, run_simulations
from staticdyn.scenarios.sprint_marathon.spec import SIMULATIONS, SprintMarathonSpec

__all__ = ["CHECKS", "checks", "run_sprint_marathon", "simulation_summary", "table_rows"]

#: The checks that follow from the design (issue 16): name → (SIM a, quantity, relation,
#: SIM b), read "SIM a's quantity relation SIM b's".
CHECKS: dict[str, tuple[int, str, str, int]] = {
    "sim3_speed_ge_sim1": (3, "speed_m_per_s", ">=", 1),
    "sim7_speed_ge_sim1": (7, "speed_m_per_s", ">=", 1),
    "sim4_cost_le_sim2": (4, "cost_j_per_kg_m", "<=", 2),
    "sim8_cost_le_sim2": (8, "cost_j_per_kg_m", "<=", 2),
    "sim3_speed_gt_sim5": (3, "speed_m_per_s", ">", 5),
    "sim4_cost_lt_sim6": (4, "cost_j_per_kg_m", "<", 6),
    # the reading note's two more specialization signs (not acceptance items)
    "sim7_speed_gt_sim9": (7, "speed_m_per_s", ">", 9),
    "sim8_cost_lt_sim10": (8, "cost_j_per_kg_m", "<", 10),
}
_RELATIONS = {">=": np.greater_equal, "<=": np.less_equal, ">": np.greater, "<": np.less}
_TASK_OBJECTIVE = {"sprint": "max v̄ (+ 10⁻³ energy)", "marathon": "min CoT at 3.33 m/s"}


def simulation_summary(result: SimulationResult) -> dict[str, Any]:
    """One entry of ``summary.json``'s ``sims`` (the issue's keys first)."""
    solution, simulation, metrics = result.solution, result.simulation, result.metrics
    stages = (solution.solver_statistics or {}).get("stages", [])
    return {
        "task": simulation.task,
        "design": simulation.label,
        "speed_m_per_s": metrics["speed_m_per_s"],
        "cost_j_per_kg_m": metrics["cost_j_per_kg_m"],
        "body_mass_kg": metrics["body_mass_kg"],
        "status": solution.status,
        "iterations": solution.iterations + sum(int(s["iterations"]) for s in stages),
        "solve_seconds": solution.solve_seconds,
        "max_constraint_violation": solution.max_constraint_violation,
        "scale_factors": dict(result.scale_factors),
        "pcsa_factors": dict(result.pcsa_factors),
        "design_free": simulation.free_design,
        "design_from": simulation.design_from,
        "started_from": simulation.start_from,
        "objective": solution.objective,
        "objective_terms": dict(solution.objective_terms),
        "stages": [{"stage": s["stage"], "status": s["status"], "iterations": s["iterations"],
                    "solve_seconds": s["solve_seconds"]} for s in stages]
        + [{"stage": "exact-hessian" if stages else "single", "status": solution.status,
            "iterations": solution.iterations}],
        "setup_seconds": solution.setup_seconds,
        "wall_seconds": result.wall_seconds,
        "mesh_intervals": solution.mesh_intervals,
        **{k: metrics[k] for k in ("step_time_s", "stride_length_m", "stride_frequency_hz",
                                   "stance_fraction", "flight_fraction",
                                   "peak_vertical_grf_bw")},
    }


def checks(sims: dict[str, dict[str, Any]]) -> dict[str, bool | None]:
    """Each of :data:`CHECKS` on the simulations' numbers; None where a simulation is
    missing. Plus ``all_converged`` (status converged and violation ≤ 1e-4, every simulation
    present)."""
    result: dict[str, bool | None] = {}
    for name, (a, key, relation, b) in CHECKS.items():
        if str(a) not in sims or str(b) not in sims:
            result[name] = None
            continue
        result[name] = bool(_RELATIONS[relation](sims[str(a)][key], sims[str(b)][key]))
    result["all_converged"] = all(
        v["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        and v["max_constraint_violation"] <= 1e-4 for v in sims.values())
    return result


def _box(simulation, kind: str) -> str:
    if simulation.design != kind:
        return "1"
    if simulation.design_from is not None:
        return f"from SIM {simulation.design_from}"
    return "[0.8, 1.2]" if kind == "SKEL" else "[1, 1.2]"


def table_rows(sims: dict[str, dict[str, Any]]) -> list[list[str]]:
    """The seed's table (SIM, objective, s, PCSA factor, model) with our speed, cost, body
    mass, status, iterations and IPOPT seconds."""
    rows = []
    for simulation in SIMULATIONS:
        entry = sims.get(str(simulation.number))
        ours = ["—"] * 6 if entry is None else [
            f"{entry['speed_m_per_s']:.2f}", f"{entry['cost_j_per_kg_m']:.2f}",
            f"{entry['body_mass_kg']:.1f}", entry["status"], str(entry["iterations"]),
            f"{entry['solve_seconds']:.0f}"]
        rows.append([str(simulation.number), simulation.task, _box(simulation, "SKEL"),
                     _box(simulation, "MUSC"), simulation.label, *ours])
    return rows


TABLE_HEAD = ("SIM", "objective", "s", "PCSA factor", "model", "speed (m/s)",
              "CoT (J kg⁻¹ m⁻¹)", "body mass (kg)", "status", "iterations", "IPOPT s")


def _figures(directory: Path, results: dict[int, SimulationResult]) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from staticdyn.scenarios.page import figure_writer
    from staticdyn.stick_figure import body_origins, draw_stick_figure

    save, written = figure_writer(directory)

    # the skeletons side by side: the generic body, then each optimized skeleton, at the
    # neutral pose (all coordinates 0, the pelvis 1 m up) and at its own mid-step pose
    shown = [(n, label) for n, label in ((1, "GEN"), (3, "SPRINT_SKEL"), (4, "MARATHON_SKEL"))
             if n in results]
    if shown:
        figure, axes = plt.subplots(1, 2, figsize=(11, 5), sharey=True)
        for k, (number, label) in enumerate(shown):
            model = results[number].running.model
            q = np.zeros((1, model.n_coordinates))
            q[0, model.coordinate_index("pelvis_ty")] = 1.0
            draw_stick_figure(axes[0], model, body_origins(model, q)[0], offset=0.6 * k)
            axes[0].text(0.6 * k, 1.2, label, ha="center")
            coordinates = results[number].metrics["outputs"].coordinates
            middle = coordinates.iloc[[len(coordinates) // 2]]
            pose = middle[list(model.coordinate_names)].to_numpy(copy=True)
            pose[0, model.coordinate_index("pelvis_tx")] = 0.0
            draw_stick_figure(axes[1], model, body_origins(model, pose)[0], offset=1.0 * k)
            axes[1].text(1.0 * k, 1.2, f"SIM {number}", ha="center")
        for ax, title in zip(axes, ("neutral pose", "mid-step pose of its own simulation"),
                             strict=True):
            ax.set_aspect("equal")
            ax.set_ylim(-0.1, 1.3)
            ax.set_title(title)
            ax.set_xlabel("m")
        figure.suptitle("Skeletons (right side red, left blue)")
        figure.tight_layout()
        save(figure, "skeletons.png")

    # PCSA factor per muscle of the free muscle designs
    muscular = [n for n in (7, 8) if n in results and results[n].pcsa_factors]
    if muscular:
        names = list(results[muscular[0]].pcsa_factors)
        figure, ax = plt.subplots(figsize=(11, 4))
        positions = np.arange(len(names))
        width = 0.8 / len(muscular)
        for k, number in enumerate(muscular):
            factors = results[number].pcsa_factors
            ax.bar(positions + (k - (len(muscular) - 1) / 2) * width,
                   [100.0 * (factors[n] - 1.0) for n in names], width=width,
                   label=f"SIM {number} {results[number].simulation.label}")
        ax.set_xticks(positions, names, rotation=60, fontsize=8)
        ax.set_ylabel("PCSA change (%)")
        ax.legend()
        ax.set_title("PCSA change per muscle (box [0, +20 %], total volume ≤ +5 %)")
        figure.tight_layout()
        save(figure, "pcsa_changes.png")

    # speed and cost of every simulation
    numbers = sorted(results)
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, key, title in ((axes[0], "speed_m_per_s", "mean speed (m/s)"),
                           (axes[1], "cost_j_per_kg_m", "CoT (J kg⁻¹ m⁻¹)")):
        colours = ["tab:red" if results[n].simulation.task == "sprint" else "tab:blue"
                   for n in numbers]
        ax.bar([str(n) for n in numbers], [results[n].metrics[key] for n in numbers],
               color=colours)
        ax.set_xlabel("SIM (red sprint, blue marathon)")
        ax.set_title(title)
    figure.tight_layout()
    save(figure, "speed_and_cost.png")
    return written


def _index_html(summary: dict[str, Any], figures: Sequence[str]) -> str:
    head = "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in TABLE_HEAD) + "</tr>"
    body = "".join("<tr>" + "".join(f"<td>{html.escape(cell)}</td>" for cell in row) + "</tr>"
                   for row in table_rows(summary["sims"]))
    check_rows = "".join(
        f"<tr><td>{html.escape(name)}</td><td>{'—' if value is None else value}</td></tr>"
        for name, value in summary["checks"].items())
    notes = "".join(f"<li>{html.escape(line)}</li>" for line in summary["findings"])
    return scenario_page(
        "sprint-marathon", "sprint vs marathon",
        "Musculoskeletal specialization for sprinting and distance running "
        "(seed sprint_marathon_specialization.txt)",
        f"<p>{html.escape(summary['description'])}</p>"
        f"<table border='1'>{head}{body}</table>"
        f"<h3>Checks</h3><table border='1'>{check_rows}</table><ul>{notes}</ul>"
        + figures_html(figures))


def findings(summary: dict[str, Any]) -> list[str]:
    """The checks in words, from the numbers."""
    sims, result = summary["sims"], summary["checks"]
    lines = []
    for name, (a, key, relation, b) in CHECKS.items():
        if result.get(name) is None:
            lines.append(f"SIM {a} vs SIM {b}: not run")
            continue
        unit = "m/s" if key == "speed_m_per_s" else "J/(kg m)"
        line = (f"SIM {a} {key.split('_')[0]} {sims[str(a)][key]:.3f} {relation} SIM {b} "
                f"{sims[str(b)][key]:.3f} {unit}: {'holds' if result[name] else 'FAILS'}")
        started = sims[str(a)].get("started_from")
        if not result[name] and started == b and "objective" in sims[str(a)]:
            # a free design started at the generic body's solution, feasible in its box
            ours, theirs = sims[str(a)]["objective"], sims[str(b)]["objective"]
            line += (f" — its objective {ours:.5f} is {'above' if ours > theirs else 'not above'}"
                     f" SIM {b}'s {theirs:.5f}, its starting point"
                     + (": a worse local optimum" if ours > theirs else
                        ": the objective's other terms traded against this quantity"))
        lines.append(line)
    lines.append("all simulations converged (violation ≤ 1e-4)" if result["all_converged"]
                 else "NOT all simulations converged")
    return lines


def run_sprint_marathon(study: SprintMarathonSpec | None = None, out: str | Path = "sprint",
                        numbers: Sequence[int] | None = None, *,
                        mesh_intervals: int | None = None, progress: bool = True,
                        figures: bool = True,
                        guess_perturbation: tuple[float, int] | None = None) -> dict[str, Any]:
    """Solve and write the sprint vs marathon scenario into ``out`` (replaced as a whole on
    success). Returns the ``summary.json`` document. ``guess_perturbation``: see
    :func:`~staticdyn.scenarios.sprint_marathon.solve.run_simulations`."""
    from staticdyn.atomic import atomic_write_json, atomic_write_text, staged_directory

    study = study or SprintMarathonSpec()
    started = wallclock.perf_counter()
    with staged_directory(out) as staging:
        logs = staging / "logs"
        logs.mkdir()
        common, results = run_simulations(study, numbers, mesh_intervals=mesh_intervals,
                                          log_directory=logs, progress=progress,
                                          guess_perturbation=guess_perturbation)
        summary = _summary(study, common, results, mesh_intervals)
        summary["guess_perturbation"] = None if guess_perturbation is None \
            else list(guess_perturbation)
        (staging / "guess").mkdir()
        common.solution.to_sto(staging / "guess")
        for number, result in results.items():
            directory = staging / f"sim{number}"
            directory.mkdir()
            worst = write_solution_or_last_iterate(result.solution, directory)
            if worst is not None:
                summary["sims"][str(number)]["worst_constraint"] = worst
        names = _figures(staging, results) if figures else []
        summary["wall_seconds"] = wallclock.perf_counter() - started
        atomic_write_json(staging / "summary.json", summary)
        atomic_write_text(staging / "index.html", _index_html(summary, names))
    return summary


def _summary(study: SprintMarathonSpec, common: CommonGuess,
             results: dict[int, SimulationResult], mesh_intervals: int | None
             ) -> dict[str, Any]:
    running = study.running
    sims = {str(n): simulation_summary(r) for n, r in results.items()}
    summary: dict[str, Any] = {
        "scenario": "sprint-marathon",
        "seed": "sprint_marathon_specialization.txt",
        "description": (
            f"Predictive symmetric running step (half cycle) on {running.model} (planar, 10 "
            f"DOF, 18 DeGrooteFregly2016 muscles, {running.tendon} tendons, heel/MTP/toe "
            f"contact spheres), Hermite-Simpson {mesh_intervals or study.mesh_intervals} "
            f"intervals. Sprint: maximise the mean speed − v̄/{study.guess_speed} + "
            f"{study.energy_weight:g} CoT/CoT(guess), step time free in "
            f"{list(study.sprint_step_time_range)} s. Marathon: {study.marathon_speed} m/s "
            f"imposed, minimise CoT (Umberger 2003 + {running.standing_rate} W/kg per kg of "
            f"the body's own mass), step time free in {list(study.marathon_step_time_range)} "
            "s. Each from the simulation it derives from; crossed designs fixed."),
        "model": running.model,
        "method": "hermite-simpson",
        "mesh_intervals": mesh_intervals or study.mesh_intervals,
        "common_guess": {
            "criterion": running.guess_criterion, "speed_m_per_s": study.guess_speed,
            "mesh_intervals": running.guess_mesh_intervals,
            "status": common.solution.status, "iterations": common.solution.iterations,
            "solve_seconds": common.solution.solve_seconds, "wall_seconds": common.seconds,
            "cost_j_per_kg_m": common.scales["mincot"]},
        "sims": sims,
        "table": {"head": list(TABLE_HEAD), "rows": table_rows(sims)},
        "simulations_solve_seconds": sum(v["solve_seconds"] for v in sims.values()),
        "simulations_wall_seconds": sum(v["wall_seconds"] for v in sims.values()),
        "spec": study.describe(),
    }
    summary["checks"] = checks(sims)
    summary["findings"] = findings(summary)
    return summary
