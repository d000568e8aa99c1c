"""The Anderson & Pandy (2001) comparison, end to end: dynamic solution → static solutions at
172 instants driven by its muscle joint moments → joint contact forces of all three →
comparison tables → report.
"""

from __future__ import annotations

import json
import time as wallclock
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from staticdyn.compare.anderson_pandy_2001 import PEAK_CONTACT_BW
from staticdyn.compare.findings import anderson_pandy_findings
from staticdyn.compare.inputs import ComparisonInputs
from staticdyn.compare.metrics import (
    contact_table,
    difference_windows,
    gait_events,
    muscle_table,
    percent_cycle,
)
from staticdyn.compare.muscle_groups import both_sides
from staticdyn.compare.report import write_report
from staticdyn.gait.outputs import gait_outputs
from staticdyn.gait.problems import build_problem
from staticdyn.inverse_dynamics import Kinematics
from staticdyn.joint_contact import JOINTS_OF_FIG7, joint_reactions
from staticdyn.model.contact import contact_forces_function
from staticdyn.model.multibody import evaluate_frames
from staticdyn.static.problem import StaticProblem
from staticdyn.static.solve import StaticSolution, solve_static_problem

PLANAR_NOTES = [
    "The planar model has 9 muscles per leg (A&P's 3-D model had 54 muscles in all) and no hip "
    "ab/adduction, so the hip abductors that dominate A&P's hip contact force are absent.",
    "A&P's ankle had a subtalar joint, which they suspected inflated their ankle contact force; "
    "this model welds it.",
    "Foot-ground contact is four smooth spheres per model (Moco's 2-D model); A&P's foot had "
    "viscoelastic springs under the hindfoot and toes.",
]
GAIT3D_NOTES = [
    "gait2354 has 54 muscles as A&P's model had, but lumps some of A&P's groups into one muscle "
    "(one hamstring, one vastus, one gastrocnemius; no peronei, adductor longus/brevis or toe "
    "muscles) and splits gluteus medius and maximus into three portions each; the muscle-group "
    "table shows the mapping.",
    "A&P's ankle had a subtalar joint, which they suspected inflated their ankle contact force; "
    "here subtalar and mtp are locked (19 degrees of freedom, 13 axes crossed by muscles).",
    "Foot-ground contact is 6 smooth Hunt-Crossley spheres per foot (Moco's 3-D set); A&P's "
    "foot had viscoelastic springs under the hindfoot and toes.",
    "Departures from A&P's problem, stated in staticdyn.gait.ap2001_3d: the pelvis's initial "
    "state (other than its forward position) is free, and the solve starts with a feasibility "
    "stage (the same constraints, an IK-tracking objective) before Eq. 9.",
]
#: The model a comparison runs on → its Anderson & Pandy problem.
COMPARISON_PROBLEMS = {"subject01_gait2354_3d_gait": "ap2001-3d", "moco_2d_gait": "ap2001-2d"}
#: The comparison ``staticdyn report`` runs without --model: the mission's 3-D one.
DEFAULT_MODEL = "subject01_gait2354_3d_gait"
#: The metabolic model of each problem when the caller names none.
DEFAULT_METABOLICS = {"ap2001-2d": "umberger_anderson", "ap2001-3d": "umberger_anderson"}
#: Which metabolic model A&P used and which this report's dynamic solution uses.
METABOLICS_NOTES = {
    "umberger_anderson": "A&P's metabolic model (Anderson 1999; Anderson & Pandy 2001, J Biomech "
                         "Eng 123:381) is not public; the dynamic solution uses Umberger "
                         "2003's activation, maintenance and shortening/lengthening heat with "
                         "Anderson 1999's shortening heat coefficient (0.25) and A&P's basal "
                         "term ('umberger_anderson').",
    "bhargava2004": "A&P's metabolic model (Anderson 1999) is not public; the dynamic solution "
                    "uses Bhargava et al. 2004's (smoothed, as OpenSim Moco's).",
    "umberger2003": "A&P's metabolic model (Anderson 1999) is not public; the dynamic solution "
                    "uses Umberger et al. 2003's.",
}
TENDON_NOTES = {
    "compliant": "The dynamic solution has compliant tendons (De Groote 2016's implicit tendon "
                 "dynamics on the model's DeGrooteFregly2016 muscles), as A&P's had; the FLV "
                 "static solution accounts for tendon compliance and pennation in the fiber "
                 "kinematics, as A&P's did.",
    "rigid": "The dynamic solution has rigid tendons (A&P's were compliant); the FLV static "
             "solution still accounts for tendon compliance and pennation in the fiber "
             "kinematics, as A&P's did.",
}


def _spline(time: np.ndarray, table: pd.DataFrame, at: np.ndarray) -> pd.DataFrame:
    values = CubicSpline(time, table.to_numpy(), axis=0)(at)
    return pd.DataFrame(values, columns=table.columns, index=pd.Index(at, name="time"))


def solve_dynamic(problem: str, mesh: int | None, metabolics: str | None,
                  say: Callable[[str], None], directory: Path):
    """The A&P predictive problem as ``staticdyn dynamic`` solves it (the tracking solve
    first, for the guess: :func:`staticdyn.gait.run.solve_named_problem`), written into
    ``directory`` as ``staticdyn dynamic --out`` writes it (with ``ipopt.log``).

    Returns
    -------
    gait, solution, seconds (the tracking and the predictive solves), the tracking solution,
    and the written ``summary.json`` as a dict.
    """
    from staticdyn.gait.problems import PROBLEM_OPTIONS
    from staticdyn.gait.run import read_summary, solve_named_problem, write_solution_directory

    build = {"metabolics": metabolics} if "metabolics" in PROBLEM_OPTIONS[problem] else {}
    say(f"[dynamic] {problem}: metabolic energy per distance + ligament penalty, from a "
        f"tracking solve ({mesh or 'default'} intervals)")
    named = solve_named_problem(problem, mesh, build_options=build, progress=True, say=say,
                                log_file=directory / "ipopt.log")
    write_solution_directory(directory, named)
    guess = named.guess_solution
    total = (guess.solve_seconds if guess is not None else 0.0) + named.solution.solve_seconds
    return named.gait, named.solution, total, guess, read_summary(directory)


def load_dynamic(directory: Path, metabolics: str | None):
    """A solution written by ``staticdyn dynamic`` (solution.sto + summary.json).

    Parameters
    ----------
    directory : the directory ``staticdyn dynamic --out`` wrote.
    metabolics : the metabolic model for a problem that takes one when its summary names none.

    Returns
    -------
    gait (the problem rebuilt from the summary's options), the solution (states, controls,
    status as the summary says), seconds (its solve and its guess's, when the summary has
    them), and the summary as a dict.

    Raises
    ------
    DataError
        When ``summary.json`` is missing or unreadable, names no known problem or does not say
        whether the solve succeeded, or when ``solution.sto`` lacks the problem's columns: a
        solution is never guessed to be of some problem, nor to have converged.
    """
    from staticdyn.errors import DataError
    from staticdyn.gait.problems import PROBLEM_OPTIONS, PROBLEMS
    from staticdyn.io.storage import read_storage

    summary_path = directory / "summary.json"
    if not summary_path.is_file():
        raise DataError(f"{summary_path}: no such file; a dynamic solution is a directory "
                        "written by `staticdyn dynamic` (solution.sto and summary.json, which "
                        "says the problem solved and whether it converged)")
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise DataError(f"{summary_path}: not a JSON summary ({error})") from None
    if not isinstance(summary, dict):
        raise DataError(f"{summary_path}: not a JSON summary (an object is expected)")
    problem_name = summary.get("problem")
    if problem_name not in PROBLEMS:
        raise DataError(f"{summary_path}: unknown problem {problem_name!r}; expected one of "
                        f"{', '.join(PROBLEMS)}")
    if not isinstance(summary.get("success"), bool):
        raise DataError(f"{summary_path}: no 'success' (true or false): whether the solve "
                        "converged is unknown")
    table = read_storage(directory / "solution.sto")
    # Compliant-tendon solutions carry the tendon-force states (Moco's names); implicit-dynamics
    # ones the q̈ controls (only Moco's problems have an explicit program). The summary says so
    # itself since both were recorded.
    tendon = summary.get("tendon") or ("compliant" if any(
        str(c).endswith("/normalized_tendon_force") for c in table.columns) else "rigid")
    skeletal = summary.get("skeletal_dynamics") or (
        "explicit" if problem_name.startswith("moco-") and not any(
            str(c).endswith("/acceleration") for c in table.columns) else "implicit")
    options = {"metabolics": summary.get("metabolics") or metabolics, "tendon": tendon,
               "skeletal_dynamics": skeletal,
               "initial_joint_states": summary.get("initial_joint_states")}
    accepted = PROBLEM_OPTIONS[problem_name]
    gait = build_problem(problem_name,
                         **{k: v for k, v in options.items() if k in accepted})
    missing = [c for c in gait.layout.state_names + gait.layout.control_names
               if c not in table.columns]
    if missing:
        raise DataError(f"{directory / 'solution.sto'}: not a solution of {problem_name} "
                        f"({tendon} tendons, {skeletal} skeletal dynamics, as "
                        f"{summary_path.name} says); missing columns {missing[:4]}")
    index = pd.Index(table["time"].to_numpy(), name="time")  # as DynamicSolution's tables
    solution = types.SimpleNamespace(
        problem=gait.problem,
        time=table["time"].to_numpy(),
        states=table[list(gait.layout.state_names)].set_axis(index),
        controls=table[list(gait.layout.control_names)].set_axis(index),
        objective=float(summary.get("objective", float("nan"))),
        solve_seconds=float(summary.get("solve_seconds", float("nan"))),
        status=str(summary.get("status", "unknown")),
        iterations=int(summary.get("iterations", 0)), success=summary["success"],
        objective_terms=summary.get("objective_terms", {}),
        solver_statistics=summary.get("solver_statistics"))
    # the cost of the dynamic solution: its guess's (tracking) solve too, when it ran
    seconds = solution.solve_seconds + float(summary.get("guess_solve_seconds") or 0.0)
    return gait, solution, seconds, summary


def _contact_bw(model, kinematics: Kinematics, tension: np.ndarray,
                tau_applied: np.ndarray) -> pd.DataFrame:
    """Hip, knee and ankle resultants (BW) of both legs under the model's own foot contact."""
    contact, bodies = contact_forces_function(model)
    force, point = evaluate_frames(contact, kinematics.q, kinematics.qd)
    reactions = joint_reactions(model, kinematics, tension, tau_applied, tuple(bodies), force,
                                point, np.zeros_like(force))
    return reactions.resultant_bw[[joint for joints in JOINTS_OF_FIG7.values()
                                   for joint in joints]]


def _problem_for(model_name: str) -> str:
    from staticdyn.errors import DataError

    if model_name not in COMPARISON_PROBLEMS:
        raise DataError(f"no built-in Anderson & Pandy comparison for model {model_name!r}; "
                        f"models: {', '.join(COMPARISON_PROBLEMS)} (a measured trial on any "
                        "model: give its --coordinates, --loads)")
    return COMPARISON_PROBLEMS[model_name]


def _passive_torques(gait, kinematics: Kinematics) -> np.ndarray:
    """(n_frames, n_coordinates) N m: the passive joint torques of the problem's skeletal
    residual (:attr:`GaitProblem.passive_torques`: ligaments, and damping in 3-D; zero for a
    problem without them)."""
    if gait.passive_torques is None:
        return np.zeros_like(kinematics.q)
    return evaluate_frames(gait.passive_torques, kinematics.q, kinematics.qd)[0]


def run_comparison(*, model_name: str | None = None, mesh: int | None = None,
                   frames: int = 172, metabolics: str | None = None,
                   dynamic_solution: Path | None = None,
                   progress: Callable[[str], None] | None = None,
                   work_directory: Path | None = None) -> ComparisonInputs:
    """Run the A&P 2001 protocol and return everything the report shows.

    Parameters
    ----------
    model_name : a key of :data:`COMPARISON_PROBLEMS`; default :data:`DEFAULT_MODEL` (3-D), or
        the model of ``dynamic_solution``.
    mesh : mesh intervals of the dynamic solve; default the problem's own (25 in 3-D, 50
        planar).
    frames : instants of the static solutions (A&P: 172).
    metabolics : metabolic model of the dynamic solve (planar problem only; the 3-D problem's is
        fixed); default :data:`DEFAULT_METABOLICS`.
    dynamic_solution : a directory written by ``staticdyn dynamic`` to use instead of solving.
    progress : a callable taking one line of text.
    work_directory : where the dynamic solution is written when it is solved (default: a new
        temporary directory); the report copies it into its ``dynamic/``.
    """
    import tempfile

    from staticdyn.errors import DataError

    say = progress or (lambda _: None)
    if dynamic_solution is not None:
        say(f"[1/4] reading the dynamic solution in {dynamic_solution}")
        gait, solution, dynamic_seconds, dynamic_summary = load_dynamic(
            Path(dynamic_solution), metabolics)
        solved_model = gait.layout.model.name
        if model_name is not None and model_name != solved_model:
            raise DataError(f"{dynamic_solution}: a solution on {solved_model}, not on "
                            f"--model {model_name}")
        model_name = solved_model
        problem_name = gait.name
        dynamic_directory = None
    else:
        model_name = model_name or DEFAULT_MODEL
        problem_name = _problem_for(model_name)
        from staticdyn.gait.problems import PROBLEM_OPTIONS

        if metabolics is not None and "metabolics" not in PROBLEM_OPTIONS[problem_name] \
                and metabolics != DEFAULT_METABOLICS[problem_name]:
            raise DataError(f"{problem_name} takes no metabolic model option (its spec fixes "
                            f"{DEFAULT_METABOLICS[problem_name]}); got {metabolics!r}")
        say(f"[1/4] dynamic optimization ({problem_name})")
        dynamic_directory = Path(work_directory or tempfile.mkdtemp(prefix="staticdyn-dynamic-"))
        gait, solution, dynamic_seconds, _, dynamic_summary = solve_dynamic(
            problem_name, mesh, metabolics or DEFAULT_METABOLICS[problem_name], say,
            dynamic_directory)
    three_d = model_name != "moco_2d_gait"
    metabolics = (dynamic_summary.get("metabolics") or metabolics
                  or DEFAULT_METABOLICS.get(problem_name, "umberger_anderson"))
    model = gait.layout.model
    outputs = gait_outputs(gait.layout, solution, metabolics=metabolics)
    node_time = outputs.coordinates.index.to_numpy()
    t0, half_cycle = float(node_time[0]), float(node_time[-1] - node_time[0])

    say(f"[2/4] static optimization at {frames} instants (ideal, FLV with tendon compliance)")
    instants = np.linspace(node_time[0], node_time[-1], frames)
    q = _spline(node_time, outputs.coordinates, instants)
    qd = _spline(node_time, outputs.speeds, instants)
    qdd = _spline(node_time, outputs.accelerations, instants)
    kinematics = Kinematics(model, instants, q.to_numpy(), qd.to_numpy(), qdd.to_numpy())
    moments = _spline(node_time, outputs.muscle_moments, instants)
    crossed = tuple(c for c, name in zip(model.coordinate_names, moments.columns, strict=True)
                    if np.abs(outputs.muscle_moments[name]).max() > 1e-9)
    static: dict[str, StaticSolution] = {}
    for label, muscles in (("ideal", "ideal"), ("flv", "flv-compliant")):
        problem = StaticProblem(model, muscles=muscles, coordinates=crossed)
        started = wallclock.perf_counter()
        static[label] = solve_static_problem(problem, kinematics, moments.to_numpy())
        say(f"    {label}: {static[label].message} "
            f"({wallclock.perf_counter() - started:.2f} s)")

    say("[3/4] joint contact forces of the three solutions")
    dynamic_forces = _spline(node_time, outputs.muscle_forces, instants)
    # Joint-level generalized forces that are not muscles: actuators, ligaments (and damping).
    control = _spline(node_time, outputs.actuator_controls, instants).to_numpy()
    tau_applied = np.zeros((frames, model.n_coordinates))
    for k, actuator in enumerate(model.actuators):
        tau_applied[:, model.coordinate_index(actuator.coordinate)] += \
            actuator.optimal_force * control[:, k]
    tau_applied = tau_applied + _passive_torques(gait, kinematics)
    contact = {"dynamic": _contact_bw(model, kinematics, dynamic_forces.to_numpy(),
                                      tau_applied)}
    for label, solution_static in static.items():
        contact[label] = _contact_bw(model, kinematics,
                                     solution_static.muscle_forces.to_numpy(), tau_applied)

    say("[4/4] comparison tables")
    percent = percent_cycle(instants, t0, half_cycle)
    f0 = {m.name: m.max_isometric_force for m in model.muscles}
    static_forces = {k: v.muscle_forces for k, v in static.items()}
    muscles = muscle_table(dynamic_forces, static_forces, f0, percent)
    contacts = contact_table(contact, percent)
    windows = difference_windows(dynamic_forces, static_forces, f0, percent)
    grf = outputs.contact_forces
    vertical = pd.DataFrame({
        "right": grf.filter(regex=r"_r_fy$").sum(axis=1),
        "left": grf.filter(regex=r"_l_fy$").sum(axis=1)}, index=grf.index)
    events = gait_events(vertical, percent_cycle(node_time, t0, half_cycle))
    static_seconds = {k: v.solve_seconds for k, v in static.items()}
    cost_ratio = dynamic_seconds / max(max(static_seconds.values()), 1e-9)
    findings = anderson_pandy_findings(
        contact, {"dynamic": dynamic_forces, **{k: v.set_axis(dynamic_forces.index)
                                               for k, v in static_forces.items()}},
        f0, percent, cost_ratio, grouped=three_d)
    measured = None
    if problem_name == "ap2001-3d":
        from staticdyn.compare.measured import compare_with_subject01
        from staticdyn.gait.ap2001_3d import context_of

        measured = compare_with_subject01(context_of(gait), solution)
    timing = pd.DataFrame({
        "solve_seconds": [dynamic_seconds, static_seconds["ideal"], static_seconds["flv"]],
        "iterations": [solution.iterations, static["ideal"].iterations,
                       static["flv"].iterations],
        "status": [solution.status, "all frames solved" if static["ideal"].success
                   else static["ideal"].message,
                   "all frames solved" if static["flv"].success else static["flv"].message],
        "max_residual": [float(outputs.skeletal_residual.max()),
                         float(static["ideal"].moment_residual.max()),
                         float(static["flv"].moment_residual.max())]},
        index=["dynamic", "ideal", "flv"])
    summary = {
        "model": model_name,
        "problem": problem_name,
        "protocol": gait.description,
        "mesh_intervals": dynamic_summary.get("mesh_intervals", mesh),
        "frames": frames,
        "static_coordinates": list(crossed),
        "metabolics": metabolics,
        "metabolics_of_anderson_pandy_2001": "Anderson 1999 (not public)",
        "dynamic": {"objective": float(solution.objective),
                    "objective_terms": dict(solution.objective_terms),
                    "solve_seconds": float(dynamic_seconds), "status": solution.status,
                    "iterations": int(solution.iterations),
                    **{k: dynamic_summary[k] for k in DYNAMIC_SUMMARY_KEYS
                       if k in dynamic_summary}},
        "static_ideal": {"solve_seconds": static_seconds["ideal"],
                         "max_moment_residual": float(static["ideal"].moment_residual.max())},
        "static_flv": {"solve_seconds": static_seconds["flv"],
                       "max_moment_residual": float(static["flv"].moment_residual.max())},
        "cost_ratio": float(cost_ratio),
        "muscle_force_rms_over_f0": {
            m: {"ideal": float(muscles.loc[m, "rms_over_f0_ideal"]),
                "flv": float(muscles.loc[m, "rms_over_f0_flv"])} for m in muscles.index},
        "contact_peak_bw": {
            joint: {label: float(contacts.loc[joint, f"peak_{label}_bw"])
                    for label in ("dynamic", "ideal", "flv")} for joint in contacts.index},
        "contact_rms_bw": {
            joint: {label: float(contacts.loc[joint, f"rms_{label}_bw"])
                    for label in ("ideal", "flv")} for joint in contacts.index},
        "anderson_pandy_2001_peaks_bw": dict(PEAK_CONTACT_BW),
        "gait_events_pct": events,
        "findings": findings.to_dict(orient="index"),
    }
    if measured is not None:
        summary["against_subject01"] = measured.table.to_dict(orient="index")
    if dynamic_solution is not None:
        summary["dynamic_solution_directory"] = str(dynamic_solution)
    notes = list(GAIT3D_NOTES if three_d else PLANAR_NOTES) + [TENDON_NOTES[gait.layout.tendon]]
    from staticdyn.model.metabolics import canonical_metabolics

    notes.append(METABOLICS_NOTES[canonical_metabolics(metabolics, warn=False)])
    if gait.name not in COMPARISON_PROBLEMS.values():
        notes.insert(0, f"The dynamic solution solves {gait.name} ({gait.description}), not "
                        "A&P's problem (metabolic energy per distance); the comparison of static "
                        "and dynamic solutions holds for it all the same.")
    if not solution.success:
        notes.insert(0, f"The dynamic optimization did not converge ({solution.status}); the "
                        "comparison uses its last iterate and is not conclusive.")
    return ComparisonInputs(
        model_name=model_name, body_weight=model.body_weight, max_isometric_force=f0,
        dynamic_muscle_forces=outputs.muscle_forces,
        static_muscle_forces=static_forces,
        dynamic_joint_moments=outputs.muscle_moments,
        contact_bw=contact, vertical_grf=vertical, muscle_table=muscles,
        contact_table=contacts, timing_table=timing, events=events,
        difference_windows=windows, summary=summary, notes=notes,
        muscle_groups=both_sides(model.muscle_names) if three_d else None,
        findings=findings, measured=measured, dynamic_summary=dynamic_summary,
        dynamic_directory=dynamic_directory)


#: Entries of the dynamic solution's summary.json the comparison's summary repeats.
DYNAMIC_SUMMARY_KEYS = (
    "speed_m_per_s", "stride_length_m", "cost_of_transport_j_per_kg_m", "stance_fraction",
    "vertical_grf", "sagittal_vs_subject01", "ligament_torque_peak_n_m",
    "ligament_torque_peak_axis", "regularization_share", "max_skeletal_residual",
    "max_constraint_violation", "guess_solve_seconds", "stages", "solver_strategy",
    "max_residual_actuator_force")


def comparison_report(out: str | Path, **options: Any) -> Path:
    """Run the comparison (:func:`run_comparison`, ``options`` are its) and write the report.

    Returns
    -------
    Path
        The report's ``index.html``.
    """
    inputs = run_comparison(**options)
    return write_report(inputs, out)


def compare_solutions(dynamic: Any, *static_solutions: StaticSolution,
                      labels: tuple[str, ...] = ("ideal", "flv")) -> dict[str, pd.DataFrame]:
    """Comparison tables of a dynamic solution and static solutions on the same instants.

    Parameters
    ----------
    dynamic : :class:`staticdyn.gait.outputs.GaitOutputs` (muscle forces over its nodes).
    static_solutions : StaticSolutions (their frames lie within the dynamic solution's time).
    labels : one label per static solution.

    Returns
    -------
    dict with ``muscle_table`` (RMS/F0, correlation, peaks and timing per muscle) and
    ``difference_windows`` (where in the cycle static and dynamic forces differ most).
    """
    node_time = dynamic.muscle_forces.index.to_numpy()
    first = static_solutions[0]
    instants = first.muscle_forces.index.to_numpy()
    forces = _spline(node_time, dynamic.muscle_forces, instants)
    model = first.problem.model
    f0 = {m.name: m.max_isometric_force for m in model.muscles}
    percent = percent_cycle(instants, float(node_time[0]), float(node_time[-1] - node_time[0]))
    static = {label: s.muscle_forces for label, s in zip(labels, static_solutions, strict=True)}
    return {"muscle_table": muscle_table(forces, static, f0, percent),
            "difference_windows": difference_windows(forces, static, f0, percent)}


#: The former names, kept for old call sites of this module (``staticdyn.compare`` and
#: ``staticdyn.compare.report`` are the subpackage and its module, not these functions).
report = comparison_report
compare = compare_solutions
