"""The static-vs-dynamic comparison on a measured trial: ``staticdyn report --model M
--coordinates ik.mot --loads grf.xml [--reserves actuators.xml]``.

Anderson & Pandy (2001)'s question asked of the user's data, on the same prescribed motion:

1. **Dynamic optimization** on the measured kinematics (:func:`staticdyn.dynamic_inverse`,
   MocoInverse's problem): the motion splined as inverse dynamics does, muscle + reserve
   moments equal to the inverse-dynamics moments at every collocation point (A&P Eq. 13),
   activation dynamics (A&P Eq. 2 by default) and, with ``flv-compliant`` muscles (default),
   De Groote 2016's tendon force states; ∫ Σ a² dt plus the reserves as OpenSim weights them.
2. **Static optimization** at the same collocation points, on the same kinematics and the same
   moments: ideal muscles (F = a F0, Eq. 11) and force–length–velocity muscles (Eq. 12, with the
   dynamic solution's tendon model), Σ a² (Eq. 14) plus the same reserves, frame by frame.
3. **Joint contact forces** of the three solutions with the measured ground reactions and each
   solution's reserve forces (:func:`staticdyn.joint_contact.joint_contact_forces`), hip, knee
   and ankle resultants in body weights.
4. The comparison (:mod:`staticdyn.compare.metrics`) on the trial's
   :class:`~staticdyn.compare.timeline.Timeline` (time in s, the force plates' gait events),
   written by :func:`staticdyn.compare.report.write_report` as the predictive comparison is:
   ``index.html``, ``summary.json``, ``figures/``, ``tables/``, and the three solutions as
   ``staticdyn dynamic-inverse`` / ``static --contact`` write them (``dynamic/``,
   ``static_ideal/``, ``static_flv/``).
"""

from __future__ import annotations

import html
import tempfile
import time as wallclock
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from staticdyn.compare.anderson_pandy_2001 import PEAK_CONTACT_BW
from staticdyn.compare.inputs import ComparisonInputs
from staticdyn.compare.metrics import contact_table, difference_windows, muscle_table
from staticdyn.compare.report import write_report
from staticdyn.compare.timeline import trial_events, trial_timeline
from staticdyn.compare.trial_options import TRIAL_ACTIVATIONS, TRIAL_MUSCLES
from staticdyn.errors import DataError
from staticdyn.inverse.solve import DEFAULT_MESH_INTERVAL

ACTIVATION_TEXT = {"anderson_pandy": "A&amp;P 2001 Eq. 2 activation dynamics (22 / 200 ms)",
                   "de_groote": "De Groote 2016 activation dynamics (each muscle's time "
                                "constants)"}
TENDON_TEXT = {"flv-compliant": "compliant tendons (De Groote 2016's normalized tendon force "
                                "states on DeGrooteFregly2016 muscles, each keeping its tendon "
                                "strain)",
               "flv": "rigid tendons"}


def _muscle_groups(model) -> dict[str, tuple[str, ...]] | None:
    """A&P's muscle groups when the model has gait2354's muscles, else None."""
    from staticdyn.compare.muscle_groups import both_sides

    try:
        return both_sides(model.muscle_names) or None
    except ValueError:  # a muscle in no A&P group: not gait2354's muscles
        return None


def _protocol(name: str, model, dynamic, frames: int, muscles: str, activation: str,
              n_reserves: int) -> list[str]:
    problem = dynamic.problem
    criterion = "excitation" if problem.criterion == "excitation" else "activation"
    span = f"{dynamic.time[0]:.3f}–{dynamic.time[-1]:.3f} s"
    return [
        f"<b>Dynamic optimization</b> on the measured motion <code>{html.escape(name)}</code> "
        f"({span}) of <code>{html.escape(model.name)}</code> ({model.n_muscles} muscles): "
        "kinematics prescribed, muscle "
        f"and reserve moments equal to the inverse-dynamics moments at each of the {frames} "
        f"collocation points (A&amp;P Eq. 13; {dynamic.dynamic.mesh_intervals} "
        f"{dynamic.dynamic.method} intervals), {ACTIVATION_TEXT[activation]}, "
        f"{TENDON_TEXT[muscles]}; minimize ∫ Σ {criterion}² dt plus the reserves "
        "(staticdyn.dynamic_inverse, MocoInverse's problem).",
        f"<b>Static optimization</b> at the same {frames} instants, on the same kinematics and "
        "joint moments: minimize Σ a² subject to Σ F r = T (Eqs 13–14) frame by frame, no "
        "activation dynamics.",
        "Two static solutions: <b>ideal</b> muscles F = a F0 (Eq. 11) and "
        "<b>force–length–velocity</b> (FLV) muscles F = a f(F0, l, v) (Eq. 12) with the "
        f"dynamic solution's {'compliant' if muscles == 'flv-compliant' else 'rigid'} "
        "tendons.",
        f"The same {n_reserves} reserve and residual actuators in all three; resultant hip, "
        "knee and ankle <b>contact forces</b> (body weights, each leg) from each solution's "
        "muscle and reserve forces with the measured ground reactions.",
        "Compared per muscle (RMS/F0, correlation, peaks) and per joint over the trial's time; "
        "gait events from the force plates (vertical force above 20 N).",
    ]


def run_trial_comparison(model: Any, coordinates: pd.DataFrame | str | Path,
                         loads: Any, *, reserves: Any = None, start: float | None = None,
                         end: float | None = None, lowpass: float | None = None,
                         muscles: str = "flv-compliant", activation: str = "anderson_pandy",
                         mesh_interval: float = DEFAULT_MESH_INTERVAL,
                         name: str | None = None, progress: Callable[[str], None] | None = None,
                         work_directory: Path | None = None) -> ComparisonInputs:
    """Static and dynamic optimization of a measured trial, compared (module docstring).

    Parameters
    ----------
    model : a :class:`~staticdyn.Model`, a built-in model name or an ``.osim`` path; with
        ``flv-compliant`` its muscles become DeGrooteFregly2016 muscles for all three
        solutions (:func:`staticdyn.model.preparation.degroote_muscles`).
    coordinates : coordinates table or ``.mot`` path (inverse kinematics).
    loads : ExternalLoads or ``.xml`` path: the ground reactions, for inverse dynamics and the
        joint contact forces.
    reserves : actuator ``.xml`` (e.g. CMC's: coordinate reserves, pelvis residuals), specs or
        ``{coordinate: optimal_force}``; the same for every solution.
    start, end : s, default the whole motion; lowpass : Hz, the coordinates' filter.
    muscles : the dynamic solution's and the FLV static solution's muscles, ``flv-compliant``
        (default, A&P's) or ``flv`` (rigid tendons).
    activation : ``anderson_pandy`` (A&P 2001 Eq. 2, default) or ``de_groote``.
    mesh_interval : s, of the dynamic solution's mesh (default 0.02 s, Moco's).
    name : the trial's name in the report (default the coordinates file's name).
    progress : a callable taking one line of text; IPOPT's iterations go to stderr when given.
    work_directory : where the three solutions' directories are written (the report copies
        them in); None writes none.

    Returns
    -------
    ComparisonInputs
        With a ``trial`` timeline; ``summary`` is the report's ``summary.json``: the time range,
        the solvers' status, times and residuals (N m), ``cost_ratio`` (dynamic ÷ the slower
        static solve), per-muscle RMS/F0, the contact peaks (BW) of each solution, their RMS
        and peak differences from the dynamic one (BW), the difference windows and gait events.

    Raises
    ------
    DataError, FileFormatError, FileNotFoundError
        On bad input (unknown option, unreadable file, time range outside the data, ...), before
        any solve.
    """
    from staticdyn.inverse.solve import dynamic_inverse
    from staticdyn.inverse_dynamics import load_external_loads
    from staticdyn.joint_contact import joint_contact_forces
    from staticdyn.model.builtin import load_model
    from staticdyn.static.problem import StaticProblem
    from staticdyn.static.solve import load_reserves, solve_static_problem

    if muscles not in TRIAL_MUSCLES:
        raise DataError(f"muscles must be one of {', '.join(TRIAL_MUSCLES)}, got {muscles!r}")
    if activation not in TRIAL_ACTIVATIONS:
        raise DataError(f"activation must be one of {', '.join(TRIAL_ACTIVATIONS)}, got "
                        f"{activation!r}")
    say = progress or (lambda _: None)
    model = load_model(model)
    if muscles == "flv-compliant" and any(m.kind != "DeGrooteFregly2016Muscle"
                                          for m in model.muscles):
        from staticdyn.model.preparation import degroote_muscles

        model = degroote_muscles(model, tendon="compliant")
    external = load_external_loads(loads)
    specs = load_reserves(model, reserves)
    name = name or (Path(coordinates).name if isinstance(coordinates, str | Path) else "trial")

    say(f"[1/4] dynamic optimization on {name} ({muscles}, {activation} activation, mesh "
        f"{mesh_interval:g} s)")
    started = wallclock.perf_counter()
    dynamic = dynamic_inverse(model, coordinates, loads=external, reserves=specs, start=start,
                              end=end, lowpass=lowpass, muscles=muscles, activation=activation,
                              mesh_interval=mesh_interval, progress=progress is not None)
    dynamic_wall = wallclock.perf_counter() - started
    say(f"    {dynamic.message}")
    model = dynamic.problem.model
    kinematics, target = dynamic.kinematics, dynamic.target_moments.to_numpy()
    frames = len(dynamic.time)

    say(f"[2/4] static optimization at the same {frames} instants (ideal, FLV)")
    static, walls = {}, {"dynamic": dynamic_wall}
    for label, kind in (("ideal", "ideal"), ("flv", muscles)):
        begun = wallclock.perf_counter()
        static[label] = solve_static_problem(
            StaticProblem(model, muscles=kind, reserves=dynamic.problem.reserves),
            kinematics, target)
        walls[label] = wallclock.perf_counter() - begun
        say(f"    {label}: {static[label].message} ({static[label].solve_seconds:.2f} s)")

    say("[3/4] joint contact forces of the three solutions")
    solutions = {"dynamic": dynamic, **static}
    reactions = {label: joint_contact_forces(model, kinematics, solution.forces, external,
                                             reserves=solution.problem.reserves)
                 for label, solution in solutions.items()}
    contact = {label: r.fig7() for label, r in reactions.items()}

    say("[4/4] comparison tables")
    directories = {}
    if work_directory is not None:
        from staticdyn.io.muscle_outputs import write_muscle_outputs

        for label, solution in solutions.items():
            directory = Path(work_directory) / (label if label == "dynamic"
                                                else f"static_{label}")
            # total_seconds in its summary.json: that solution's own wall time and the writing
            write_muscle_outputs(directory, solution, reactions[label],
                                 wallclock.perf_counter() - walls[label])
            directories[directory.name] = directory
    time = dynamic.time
    f0 = {m.name: m.max_isometric_force for m in model.muscles}
    dynamic_forces = dynamic.muscle_forces
    static_forces = {k: v.muscle_forces for k, v in static.items()}
    muscle_rows = muscle_table(dynamic_forces, static_forces, f0, time, half_cycle=False)
    contacts = contact_table(contact, time, half_cycle=False)
    windows = difference_windows(dynamic_forces, static_forces, f0, time, half_cycle=False)
    events = trial_events(external, float(time[0]), float(time[-1]))
    static_seconds = {k: v.solve_seconds for k, v in static.items()}
    cost_ratio = dynamic.solve_seconds / max(max(static_seconds.values()), 1e-9)
    timing = pd.DataFrame({
        "solve_seconds": [dynamic.solve_seconds, static_seconds["ideal"], static_seconds["flv"]],
        "iterations": [dynamic.iterations, static["ideal"].iterations, static["flv"].iterations],
        "status": [dynamic.status] + ["all frames solved" if s.success else s.message
                                      for s in static.values()],
        "max_residual": [float(s.moment_residual.max()) for s in solutions.values()]},
        index=["dynamic", "ideal", "flv"])
    labels = ("dynamic", "ideal", "flv")
    summary = {
        "kind": "measured_trial",
        "trial": name,
        "model": model.name,
        "time_range_s": [float(time[0]), float(time[-1])],
        "lowpass_hz": lowpass,
        "instants": frames,
        "muscles": muscles,
        "activation": activation,
        "reserves": [r.name for r in dynamic.problem.reserves],
        "dynamic": {**dynamic.summary(), "wall_seconds": dynamic_wall},
        "static_ideal": {**static["ideal"].summary(), "wall_seconds": walls["ideal"]},
        "static_flv": {**static["flv"].summary(), "wall_seconds": walls["flv"]},
        "cost_ratio": float(cost_ratio),
        "cost_ratio_definition": "dynamic solve seconds (IPOPT) / the slower static solve",
        "mean_rms_over_f0": {k: float(muscle_rows[f"rms_over_f0_{k}"].mean())
                             for k in ("ideal", "flv")},
        "muscle_force_rms_over_f0": {
            m: {"ideal": float(muscle_rows.loc[m, "rms_over_f0_ideal"]),
                "flv": float(muscle_rows.loc[m, "rms_over_f0_flv"])} for m in muscle_rows.index},
        "contact_peak_bw": {j: {k: float(contacts.loc[j, f"peak_{k}_bw"]) for k in labels}
                            for j in contacts.index},
        "contact_peak_difference_bw": {
            j: {k: float(contacts.loc[j, f"peak_{k}_bw"] - contacts.loc[j, "peak_dynamic_bw"])
                for k in ("ideal", "flv")} for j in contacts.index},
        "contact_rms_bw": {j: {k: float(contacts.loc[j, f"rms_{k}_bw"]) for k in ("ideal", "flv")}
                           for j in contacts.index},
        "difference_windows_s": windows.to_dict(orient="index"),
        "gait_events_s": events,
        "anderson_pandy_2001_peaks_bw": dict(PEAK_CONTACT_BW),
    }
    notes = [
        "The dynamic solution prescribes the measured motion (A&P's predicted it), so all "
        "three solutions share the kinematics and the joint moments; they differ only in how "
        "the muscles share the moments.",
        f"Contact forces include the reserve and residual actuators' loads "
        f"({len(dynamic.problem.reserves)} actuators).",
    ]
    if not dynamic.success:
        notes.insert(0, f"The dynamic optimization did not converge ({dynamic.status}); the "
                        "comparison uses its last iterate and is not conclusive.")
    return ComparisonInputs(
        model_name=model.name, body_weight=model.body_weight, max_isometric_force=f0,
        dynamic_muscle_forces=dynamic_forces, static_muscle_forces=static_forces,
        dynamic_joint_moments=dynamic.target_moments, contact_bw=contact, vertical_grf=None,
        muscle_table=muscle_rows, contact_table=contacts, timing_table=timing, events=events,
        difference_windows=windows, summary=summary, notes=notes,
        muscle_groups=_muscle_groups(model), dynamic_summary=summary["dynamic"],
        timeline=trial_timeline(time, events),
        protocol=_protocol(name, model, dynamic, frames, muscles, activation,
                           len(dynamic.problem.reserves)),
        solution_directories=directories)


def trial_comparison_report(out: str | Path, model: Any, coordinates: pd.DataFrame | str | Path,
                            loads: Any, **options: Any) -> Path:
    """Run :func:`run_trial_comparison` (``options`` are its) and write the report into
    ``out`` (replaced atomically: a failure leaves ``out`` as it was).

    Returns
    -------
    Path
        The report's ``index.html`` (beside it ``summary.json``, ``figures/``, ``tables/``,
        ``dynamic/``, ``static_ideal/``, ``static_flv/``).
    """
    with tempfile.TemporaryDirectory(prefix="staticdyn-trial-") as work:
        inputs = run_trial_comparison(model, coordinates, loads, work_directory=Path(work),
                                      **options)
        return write_report(inputs, out)


__all__ = ["TRIAL_ACTIVATIONS", "TRIAL_MUSCLES", "run_trial_comparison",
           "trial_comparison_report"]
