"""What a 3-D gait solution (``subject01-3d-tracking``, ``ap2001-3d``) writes and measures: its
coordinates, per-foot ground reactions, tracking and GRF errors against subject01, the full
cycle from the half, ``full_cycle.mot``, ``ground_reactions.mot`` and the summary entries.

Split from :mod:`staticdyn.gait.tracking3d` (which re-exports these names); ``tracking``
arguments are its :class:`~staticdyn.gait.tracking3d.Tracking3D` (or
:class:`~staticdyn.gait.ap2001_3d.AndersonPandy3D`'s ``tracking``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from staticdyn.gait.elements import GaitLayout, contact_groups, coordinate_paths
from staticdyn.gait.mirror import Mirror

if TYPE_CHECKING:
    from staticdyn.model.model import Model

NAME = "subject01-3d-tracking"


def tracked_coordinates(model: Model) -> tuple[str, ...]:
    """Coordinates whose tracking error the acceptance measures: the rotational ones (the
    constant ones are locked out of the model already)."""
    return tuple(c.name for c in model.coordinates if c.is_rotational)


def coordinate_table(layout: GaitLayout, solution) -> pd.DataFrame:
    """Coordinates (rad / m) of a solution, coordinate-name columns, time index."""
    paths = coordinate_paths(layout.model, "value")
    table = solution.states[paths].copy()
    table.columns = list(layout.model.coordinate_names)
    return table


def tracking_errors(tracking: Any, solution) -> dict[str, float]:
    """RMS (degrees) of solution − filtered IK per tracked rotational coordinate, over the
    grid nodes, and ``"pooled"``."""
    model = tracking.layout.model
    table = coordinate_table(tracking.layout, solution)
    q, _, _ = tracking.reference.at(table.index.to_numpy(dtype=float))
    errors = {}
    squares = []
    for name in tracked_coordinates(model):
        j = model.coordinate_index(name)
        e = np.rad2deg(table[name].to_numpy() - q[:, j])
        errors[name] = float(np.sqrt(np.mean(e**2)))
        squares.append(e**2)
    errors["pooled"] = float(np.sqrt(np.mean(np.concatenate(squares))))
    return errors


def foot_loads(tracking: Any, solution, floor_height: float | None = None
               ) -> dict[str, pd.DataFrame]:
    """Per foot: force (N), centre of pressure on the floor (m) and free torque about the
    vertical (N m) in ground, as ExternalLoads give them (``fx fy fz px py pz tx ty tz``)."""
    from staticdyn.model.contact import contact_forces_function
    from staticdyn.model.multibody import evaluate_frames

    model = tracking.layout.model
    table = coordinate_table(tracking.layout, solution)
    speeds = solution.states[coordinate_paths(model, "speed")].to_numpy()
    function, _ = contact_forces_function(model)
    force, point = evaluate_frames(function, table.to_numpy(), speeds)
    if floor_height is None:
        floor = [g for g in model.contact_geometry if g.kind == "ContactHalfSpace"]
        floor_height = float(floor[0].location[1]) if floor else 0.0
    names = [c.name for c in model.contact_forces]
    result = {}
    for group, members in contact_groups(model).items():
        total = np.zeros((len(table), 3))
        moment = np.zeros((len(table), 3))
        for name in members:
            i = names.index(name)
            f, p = force[:, 3 * i:3 * i + 3], point[:, 3 * i:3 * i + 3]
            total += f
            moment += np.cross(p, f)
        fx, fy, fz = total.T
        py = np.full(len(table), floor_height)
        loaded = fy > 1e-3
        safe = np.where(loaded, fy, 1.0)
        px = np.where(loaded, (moment[:, 2] + py * fx) / safe, 0.0)
        pz = np.where(loaded, (py * fz - moment[:, 0]) / safe, 0.0)
        ty = np.where(loaded, moment[:, 1] - (pz * fx - px * fz), 0.0)
        result[group] = pd.DataFrame(
            {"fx": fx, "fy": fy, "fz": fz, "px": px, "py": py, "pz": pz,
             "tx": np.zeros_like(fx), "ty": ty, "tz": np.zeros_like(fx)}, index=table.index)
    return result


def grf_errors(tracking: Any, solution) -> dict[str, float]:
    """RMS of model − force plate (percent body weight) per foot and component (fx, fy), and
    the vertical pooled over both feet (``vertical``)."""
    model = tracking.layout.model
    body_weight = model.total_mass * float(np.linalg.norm(model.gravity))
    loads = tracking.reference.loads
    feet = foot_loads(tracking, solution)
    errors, vertical = {}, []
    for group, table in feet.items():
        time = table.index.to_numpy(dtype=float)
        measured = loads.force(group)
        for k, axis in ((0, "fx"), (1, "fy")):
            plate = np.interp(time, loads.time, measured[:, k])
            e = 100.0 * (table[axis].to_numpy() - plate) / body_weight
            errors[f"{group}_{axis}"] = float(np.sqrt(np.mean(e**2)))
            if axis == "fy":
                vertical.append(e)
    errors["vertical"] = float(np.sqrt(np.mean(np.concatenate(vertical)**2)))
    return errors


def full_cycle_table(tracking: Any, solution) -> pd.DataFrame:
    """The whole gait cycle from the half (coordinates, rad / m): the second half is the first
    seen in the mirror (:meth:`Mirror.mirror_table`: right/left swapped, signs), time shifted
    by the half cycle and the advancing coordinates continued by their displacement."""
    table = coordinate_table(tracking.layout, solution)
    return mirrored_cycle(table, tracking.mirror)


def mirrored_cycle(table: pd.DataFrame, mirror: Mirror) -> pd.DataFrame:
    """A full cycle from a half-cycle table (time index) and its mirror
    (:func:`staticdyn.gait.outputs.full_cycle`); the half's last row (the mirrored first
    row) is not repeated."""
    from staticdyn.gait.outputs import full_cycle

    return full_cycle(table, mirror=mirror)


def write_outputs(tracking: Any, solution, directory, *,
                  common: bool = True) -> dict[str, Any]:
    """``full_cycle.mot`` (degrees, coordinate names, with the locked coordinates at their
    constants so it loads with the full gait2354 and with the exported model) and
    ``ground_reactions.mot`` (per foot force, point, torque, ExternalLoads columns); with
    ``common`` also ``solution.sto`` (OpenSim state names, radians, trial clock) and
    ``summary.json`` (the CLI writes those itself: ``common=False``). Returns the 3-D summary
    entries (:func:`summary_of`)."""
    from pathlib import Path

    from staticdyn.atomic import atomic_write_json
    from staticdyn.io.storage import write_storage

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    summary = summary_of(tracking, solution)
    if common:
        solution.to_sto(directory)
        atomic_write_json(directory / "summary.json", summary)
    model = tracking.layout.model
    cycle = full_cycle_table(tracking, solution)
    degrees = cycle.copy()
    for coordinate in model.coordinates:
        if coordinate.is_rotational:
            degrees[coordinate.name] = np.rad2deg(degrees[coordinate.name])
    write_storage(degrees.reset_index(), directory / "full_cycle.mot", in_degrees=True,
                  name="full_cycle")
    feet = foot_loads(tracking, solution)
    write_storage(ground_reactions_table(feet).reset_index(),
                  directory / "ground_reactions.mot", in_degrees=False,
                  name="ground_reactions")
    return summary


def ground_reactions_table(feet: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """ExternalLoads columns of the trial's convention: right ``ground_force_v[xyz]``,
    ``ground_force_p[xyz]``, ``ground_torque_[xyz]``; left with the ``1_`` prefix."""
    columns = {}
    for prefix, group in (("", "right"), ("1_", "left")):
        table = feet[group]
        for axis in "xyz":
            columns[f"{prefix}ground_force_v{axis}"] = table[f"f{axis}"]
        for axis in "xyz":
            columns[f"{prefix}ground_force_p{axis}"] = table[f"p{axis}"]
        for axis in "xyz":
            columns[f"{prefix}ground_torque_{axis}"] = table[f"t{axis}"]
    return pd.DataFrame(columns)


def summary_of(tracking: Any, solution) -> dict[str, Any]:
    """summary.json: the issue's keys plus tracking and GRF errors."""
    from staticdyn.gait.outputs import gait_outputs

    model = tracking.layout.model
    outputs = gait_outputs(tracking.layout, solution, metabolics=None)
    residual_force = 0.0
    if model.actuators:
        controls = solution.controls[[f"/forceset/{a.name}" for a in model.actuators]]
        forces = controls.to_numpy() * np.array([a.optimal_force for a in model.actuators])
        residual_force = float(np.abs(forces).max())
    return {
        "problem": tracking.spec.name,
        "model": model.name,
        "n_muscles": model.n_muscles,
        "n_coordinates": model.n_coordinates,
        "objective": solution.objective,
        "objective_terms": solution.objective_terms,
        "iterations": solution.iterations,
        "solve_seconds": solution.solve_seconds,
        "setup_seconds": solution.setup_seconds,
        "status": solution.status,
        "max_constraint_violation": solution.max_constraint_violation,
        "max_skeletal_residual": float(outputs.skeletal_residual.max()),
        "max_residual_actuator_force": residual_force,
        "mesh_intervals": solution.mesh_intervals,
        "transcription": solution.method,
        "window": list(tracking.reference.window),
        "belt_speed": tracking.reference.speed,
        "pelvis_speed": tracking.pelvis_speed,
        "tracking_rms_degrees": tracking_errors(tracking, solution),
        "grf_rms_percent_body_weight": grf_errors(tracking, solution),
    }


def solve_and_write(directory, mesh_intervals: int | None = None, **options: Any):
    """Build, solve and write ``directory`` as ``staticdyn dynamic --problem
    subject01-3d-tracking --out DIR`` does (:func:`staticdyn.gait.run.solve_named_problem`,
    :func:`staticdyn.gait.run.write_solution_directory`). Returns (solution, summary)."""
    import json
    from pathlib import Path

    from staticdyn.gait.run import solve_named_problem, write_solution_directory

    options.setdefault("log_file", Path(directory) / "ipopt.log")
    named = solve_named_problem(NAME, mesh_intervals, **options)
    write_solution_directory(directory, named)
    summary = json.loads((Path(directory) / "summary.json").read_text())
    return named.solution, summary
