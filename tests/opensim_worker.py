"""OpenSim 4.6 reference worker: run one OpenSim computation described by a JSON task file.

Usage::

    python tests/opensim_worker.py TASK.json

This script is the only place where the project imports ``opensim``. It must never import
``staticdyn`` or ``casadi`` (``opensim`` and ``casadi`` cannot live in one process: their
bundled CasADi libraries clash with ``ImportError: undefined symbol``). Tests and benchmarks
call it through ``tests/opensim_reference.py`` and exchange files with it.

Task file
---------
A JSON object with ``"task"`` (one of :data:`TASKS`) and the task's parameters (see each
``task_*`` function), plus optional keys common to all tasks:

``output_dir``
    Directory for every output (created if missing). Default: next to the task file, a
    directory named after the task file's stem.
``result_file``
    Where the result JSON is written. Default: ``<output_dir>/<task>_result.json``.
``log_level``
    OpenSim log level (``"info"`` by default); the log goes to ``<output_dir>/opensim.log``.

Relative paths in the task resolve against the worker's current directory.

Result
------
The result JSON (written to ``result_file``; the exit status is 0 on success, 1 on error, and
then the result holds ``"error"`` and ``"traceback"`` and the traceback is on stderr) holds:

``task``, ``opensim_version``
    The task name and ``opensim.GetVersionAndDate()``.
``wall_time_s``
    Wall time in seconds of the OpenSim computation itself (``tool.run()`` for the tool tasks,
    the per-frame loop for the state-based tasks), without process start-up and model loading.
``load_time_s``
    Wall time of loading the model / constructing the tool.
``outputs``
    Names mapped to absolute paths of the files written.

plus task-specific entries.

Coordinate files
----------------
``.sto``/``.mot`` files in OpenSim Storage format (header ending in ``endheader``, a
tab-separated label row starting with ``time``, then one row per frame). Columns are matched to
coordinates by name, or by the state path (``/jointset/hip_r/hip_flexion_r/value``, ``/speed``).
Values are radians and metres (speeds rad/s, m/s; accelerations rad/s², m/s²); if the header says
``inDegrees=yes``, columns of rotational coordinates are converted from degrees. Frames are used
exactly as given: no filtering, no resampling, no assembly. A missing coordinate is an error
unless the task sets ``"missing": "default"`` (then its default value is used, speeds and
accelerations 0).

The state's generalized coordinates are set directly (``State.setQ``), not with
``Coordinate.setValue``: ``setValue`` skips locked coordinates and clamps clamped ones, which
would silently change the given values. Speeds are the mobility speeds ``u`` (equal to the
coordinate time derivatives for Pin, Slider, Custom and Weld joints, which is all the project's
models use; not for Ball/Free/Ellipsoid joints, where ``u`` is an angular velocity).
"""

from __future__ import annotations

import glob
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

import numpy as np
import opensim as osim

MOTION_TYPES = {1: "rotational", 2: "translational", 3: "coupled"}


# --------------------------------------------------------------------------------------------
# Storage files
# --------------------------------------------------------------------------------------------


def read_storage(path: str | Path) -> tuple[list[str], np.ndarray, bool]:
    """Read an OpenSim Storage (.sto/.mot) file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    labels : list of str
        Column labels, ``labels[0]`` is ``time``.
    data : (n_frames, n_columns) float array
        The numbers, time in column 0.
    in_degrees : bool
        Whether the header says ``inDegrees=yes``.
    """
    lines = Path(path).read_text().splitlines()
    in_degrees = False
    start = None
    for i, line in enumerate(lines):
        key = line.strip().lower().replace(" ", "")
        if key.startswith("indegrees="):
            in_degrees = key.endswith("yes")
        if key == "endheader":
            start = i + 1
            break
    if start is None:
        raise ValueError(f"{path}: no 'endheader' line; not an OpenSim Storage file")
    while start < len(lines) and not lines[start].strip():
        start += 1
    if start >= len(lines):
        raise ValueError(f"{path}: no column labels after 'endheader'")
    labels = lines[start].strip("\n").split("\t")
    labels = [label.strip() for label in labels]
    if labels[0].lower() != "time":
        raise ValueError(f"{path}: first column is {labels[0]!r}, expected 'time'")
    rows = [line.split() for line in lines[start + 1 :] if line.strip()]
    data = np.array(rows, dtype=float).reshape(len(rows), -1)
    if data.shape[1] != len(labels):
        raise ValueError(f"{path}: {len(labels)} labels but {data.shape[1]} numbers per row")
    return labels, data, in_degrees


def write_storage(
    path: Path, name: str, labels: list[str], time_column: np.ndarray, values: np.ndarray
) -> Path:
    """Write an OpenSim Storage file (``inDegrees=no``) with full double precision.

    Parameters
    ----------
    path : Path
        Destination (written to a temporary file, then renamed).
    name : str
        First header line.
    labels : list of str
        Column labels after ``time``.
    time_column : (n_frames,) s
    values : (n_frames, len(labels))
    """
    values = np.asarray(values, dtype=float).reshape(len(time_column), len(labels))
    out = [
        name,
        "version=1",
        f"nRows={len(time_column)}",
        f"nColumns={len(labels) + 1}",
        "inDegrees=no",
        "endheader",
        "\t".join(["time", *labels]),
    ]
    for t, row in zip(time_column, values, strict=True):
        out.append("\t".join(repr(float(x)) for x in (t, *row)))
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(out) + "\n")
    os.replace(tmp, path)
    return path


# --------------------------------------------------------------------------------------------
# Model helpers
# --------------------------------------------------------------------------------------------


def load_model(path: str | Path, disable_forces: bool = False) -> tuple[Any, Any]:
    """Load a model, optionally switch off every force component, and init the system.

    Forces are looked up among all components, not only the ForceSet: Moco models such as
    ``moco_2D_gait.osim`` keep their muscles and contact forces under ``<components>``.

    Returns
    -------
    model : opensim.Model
    state : opensim.State
        The default state from ``initSystem()``.
    """
    model = osim.Model(str(path))
    if disable_forces:
        for force_path in [f.getAbsolutePathString() for f in force_list(model)]:
            osim.Force.safeDownCast(model.updComponent(force_path)).set_appliesForce(False)
    state = model.initSystem()
    return model, state


def force_list(model: Any) -> list[Any]:
    """Every Force component of the model (ForceSet and ``<components>``), in tree order."""
    found = []
    for component in model.getComponentsList():
        force = osim.Force.safeDownCast(component)
        if force is not None:
            found.append(force)
    return found


def muscle_list(model: Any) -> list[Any]:
    """Every Muscle component of the model (ForceSet and ``<components>``), in tree order.

    For a model whose muscles are all in the ForceSet this is ForceSet order, the column order
    of OpenSim's MuscleAnalysis and StaticOptimization outputs.
    """
    return list(model.getMuscleList())


def coordinate_list(model: Any) -> list[Any]:
    """Coordinates in model (CoordinateSet) order."""
    coordinates = model.getCoordinateSet()
    return [coordinates.get(i) for i in range(coordinates.getSize())]


def mobility_indices(model: Any, state: Any) -> list[int]:
    """Index into the state's Q (and U) vector of each coordinate, in CoordinateSet order.

    Simbody numbers Q and U by mobilized body (tree order: a body after its parent), then by
    the coordinate's index within its mobilizer. That is not CoordinateSet order: in gait2354
    the left hip comes before the right knee. The mapping is checked on the state.
    """
    coords = coordinate_list(model)
    n = len(coords)
    if state.getNQ() != n or state.getNU() != n:
        raise RuntimeError(
            f"model has {n} coordinates but nq={state.getNQ()}, nu={state.getNU()} "
            "(quaternion mobilizers are not supported)"
        )
    order = sorted(
        range(n), key=lambda i: (coords[i].getBodyIndex(), coords[i].getMobilizerQIndex())
    )
    index = [0] * n
    for k, i in enumerate(order):
        index[i] = k
    probe = state.__class__(state)
    marks = 0.001 * (np.arange(n) + 1.0)
    probe.setQ(osim.Vector.createFromMat(marks))
    probe.setU(osim.Vector.createFromMat(-marks))
    model.realizeVelocity(probe)
    for i, c in enumerate(coords):
        if c.getValue(probe) != marks[index[i]] or c.getSpeedValue(probe) != -marks[index[i]]:
            raise RuntimeError(f"could not map coordinate {c.getName()} to its mobility")
    return index


def coordinate_table(
    model: Any, path: str | Path, kind: str, missing: str = "error"
) -> tuple[np.ndarray, np.ndarray]:
    """Read coordinate values, speeds or accelerations from a Storage file.

    Parameters
    ----------
    model : opensim.Model
    path : str or Path
    kind : {"value", "speed", "accel"}
        What the columns are; selects the state-path suffix accepted and the missing default.
    missing : {"error", "default"}
        What to do with a coordinate that has no column.

    Returns
    -------
    time : (n_frames,) s
    values : (n_frames, n_coordinates) in CoordinateSet order; rad or m (per s, per s²)
    """
    labels, data, in_degrees = read_storage(path)
    column = {label: j for j, label in enumerate(labels)}
    coords = coordinate_list(model)
    values = np.zeros((data.shape[0], len(coords)))
    absent = []
    for i, c in enumerate(coords):
        names = [c.getName(), f"{c.getAbsolutePathString()}/{kind}"]
        j = next((column[n] for n in names if n in column), None)
        if j is None:
            absent.append(c.getName())
            values[:, i] = c.getDefaultValue() if kind == "value" else 0.0
            continue
        values[:, i] = data[:, j]
        if in_degrees and c.getMotionType() == 1:
            values[:, i] = np.deg2rad(values[:, i])
    if absent and missing != "default":
        raise ValueError(f"{path}: no column for coordinate(s) {', '.join(absent)}")
    return data[:, 0].copy(), values


def same_times(reference: np.ndarray, other: np.ndarray, what: str) -> None:
    """Raise if two time columns differ (they must come from the same frames)."""
    if reference.shape != other.shape or not np.allclose(reference, other, rtol=0, atol=1e-9):
        raise ValueError(f"{what}: time column differs from the coordinates file")


def vec3(v: Any) -> list[float]:
    """A SimTK Vec3 as a list."""
    return [float(v.get(i)) for i in range(3)]


def mat33(rotation: Any) -> list[list[float]]:
    """A SimTK Rotation as a nested list, rows first (ground-from-body)."""
    m = rotation.asMat33()
    return [[float(m.get(i, j)) for j in range(3)] for i in range(3)]


def set_state(state: Any, index: list[int], t: float, q: np.ndarray, u: np.ndarray | None) -> None:
    """Set time, Q and (optionally) U from CoordinateSet-ordered arrays."""
    state.setTime(float(t))
    qv = np.empty(len(index))
    qv[index] = q
    state.setQ(osim.Vector.createFromMat(qv))
    if u is not None:
        uv = np.empty(len(index))
        uv[index] = u
        state.setU(osim.Vector.createFromMat(uv))


def output_path(task: dict, name: str) -> Path:
    """Absolute path of an output file in the task's output directory."""
    return Path(task["output_dir"]) / name


# --------------------------------------------------------------------------------------------
# State-based tasks
# --------------------------------------------------------------------------------------------


def task_model_info(task: dict) -> dict:
    """Describe a model at its default pose.

    Task: ``{"task": "model_info", "model": PATH}``.

    Result ``info`` (also written to ``model_info.json``): ``name``, ``total_mass`` kg,
    ``gravity`` m/s², ``mass_center`` (model COM in ground at the default pose, m),
    ``coordinates`` (CoordinateSet order: ``name, joint, motion_type`` in
    rotational/translational/coupled, ``default_value, range, locked, clamped,
    mobility_index``), ``mobility_order`` (coordinate names in Simbody Q/U order), ``bodies``
    (``name, mass, mass_center, inertia [xx yy zz xy xz yz] about the COM in body axes,
    origin_in_ground, rotation_in_ground`` 3×3 rows, ground-from-body), ``joints`` (``name,
    class, parent_body, child_body, coordinates``), ``muscles`` (``name, class,
    max_isometric_force, optimal_fiber_length, tendon_slack_length,
    pennation_angle_at_optimal, max_contraction_velocity, path_points`` with their body),
    ``forces`` (``name, class``) and ``constraints``.
    """
    t0 = time.perf_counter()
    model, state = load_model(task["model"])
    load = time.perf_counter() - t0
    t0 = time.perf_counter()
    model.realizePosition(state)
    index = mobility_indices(model, state)
    coords = coordinate_list(model)
    coordinates = [
        {
            "name": c.getName(),
            "joint": c.getJoint().getName(),
            "motion_type": MOTION_TYPES.get(int(c.getMotionType()), "undefined"),
            "default_value": c.getDefaultValue(),
            "range": [c.getRangeMin(), c.getRangeMax()],
            "locked": bool(c.getDefaultLocked()),
            "clamped": bool(c.getDefaultClamped()),
            "mobility_index": index[i],
        }
        for i, c in enumerate(coords)
    ]
    mobility_order = [None] * len(coords)
    for i, c in enumerate(coords):
        mobility_order[index[i]] = c.getName()
    bodies = []
    body_set = model.getBodySet()
    for i in range(body_set.getSize()):
        b = body_set.get(i)
        bodies.append(
            {
                "name": b.getName(),
                "mass": b.getMass(),
                "mass_center": vec3(b.getMassCenter()),
                "inertia": [float(b.get_inertia().get(k)) for k in range(6)],
                "origin_in_ground": vec3(b.getPositionInGround(state)),
                "rotation_in_ground": mat33(b.getTransformInGround(state).R()),
            }
        )
    joints = []
    joint_set = model.getJointSet()
    for i in range(joint_set.getSize()):
        j = joint_set.get(i)
        joints.append(
            {
                "name": j.getName(),
                "class": j.getConcreteClassName(),
                "parent_body": j.getParentFrame().findBaseFrame().getName(),
                "child_body": j.getChildFrame().findBaseFrame().getName(),
                "coordinates": [j.get_coordinates(k).getName() for k in range(j.numCoordinates())],
            }
        )
    muscles = []
    for m in muscle_list(model):
        points = m.getGeometryPath().getPathPointSet()
        muscles.append(
            {
                "name": m.getName(),
                "class": m.getConcreteClassName(),
                "max_isometric_force": m.getMaxIsometricForce(),
                "optimal_fiber_length": m.getOptimalFiberLength(),
                "tendon_slack_length": m.getTendonSlackLength(),
                "pennation_angle_at_optimal": m.getPennationAngleAtOptimalFiberLength(),
                "max_contraction_velocity": m.getMaxContractionVelocity(),
                "path_points": [
                    {
                        "name": points.get(k).getName(),
                        "class": points.get(k).getConcreteClassName(),
                        "body": points.get(k).getParentFrame().findBaseFrame().getName(),
                    }
                    for k in range(points.getSize())
                ],
            }
        )
    forces = [
        {"name": f.getName(), "class": f.getConcreteClassName(), "path": f.getAbsolutePathString()}
        for f in force_list(model)
    ]
    constraint_set = model.getConstraintSet()
    constraints = [
        {
            "name": constraint_set.get(i).getName(),
            "class": constraint_set.get(i).getConcreteClassName(),
        }
        for i in range(constraint_set.getSize())
    ]
    info = {
        "name": model.getName(),
        "total_mass": model.getTotalMass(state),
        "gravity": vec3(model.getGravity()),
        "mass_center": vec3(model.calcMassCenterPosition(state)),
        "coordinates": coordinates,
        "mobility_order": mobility_order,
        "bodies": bodies,
        "joints": joints,
        "muscles": muscles,
        "forces": forces,
        "constraints": constraints,
    }
    wall = time.perf_counter() - t0
    path = output_path(task, "model_info.json")
    path.write_text(json.dumps(info, indent=1))
    return {
        "load_time_s": load,
        "wall_time_s": wall,
        "outputs": {"model_info": str(path)},
        "info": info,
    }


def task_body_kinematics(task: dict) -> dict:
    """Body poses (and velocities) in ground, frame by frame.

    Task: ``{"task": "body_kinematics", "model": PATH, "coordinates_sto": PATH,
    "speeds_sto": PATH (optional), "missing": "error"}``.

    Output ``body_kinematics.npz`` with ``time (n,)`` s, ``body_names (nb,)`` (BodySet order,
    ground excluded), ``position (n, nb, 3)`` m (body origin), ``rotation (n, nb, 3, 3)``
    (ground-from-body: columns are the body axes in ground), ``mass_center_position (n, nb, 3)``
    m, ``com_position (n, 3)`` m (whole model); with speeds also ``angular_velocity (n, nb, 3)``
    rad/s, ``linear_velocity (n, nb, 3)`` m/s (body origin) and ``com_velocity (n, 3)``, all
    in ground.
    """
    t0 = time.perf_counter()
    model, state = load_model(task["model"])
    load = time.perf_counter() - t0
    missing = task.get("missing", "error")
    times, q = coordinate_table(model, task["coordinates_sto"], "value", missing)
    u = None
    if task.get("speeds_sto"):
        t_u, u = coordinate_table(model, task["speeds_sto"], "speed", missing)
        same_times(times, t_u, task["speeds_sto"])
    t0 = time.perf_counter()
    index = mobility_indices(model, state)
    body_set = model.getBodySet()
    bodies = [body_set.get(i) for i in range(body_set.getSize())]
    n, nb = len(times), len(bodies)
    position = np.zeros((n, nb, 3))
    rotation = np.zeros((n, nb, 3, 3))
    mass_center = np.zeros((n, nb, 3))
    com = np.zeros((n, 3))
    angular = np.zeros((n, nb, 3))
    linear = np.zeros((n, nb, 3))
    com_velocity = np.zeros((n, 3))
    for k in range(n):
        set_state(state, index, times[k], q[k], None if u is None else u[k])
        if u is None:
            model.realizePosition(state)
        else:
            model.realizeVelocity(state)
        for b, body in enumerate(bodies):
            position[k, b] = body.getPositionInGround(state).to_numpy()
            rotation[k, b] = mat33(body.getTransformInGround(state).R())
            mass_center[k, b] = body.findStationLocationInGround(
                state, body.getMassCenter()
            ).to_numpy()
            if u is not None:
                angular[k, b] = body.getAngularVelocityInGround(state).to_numpy()
                linear[k, b] = body.getLinearVelocityInGround(state).to_numpy()
        com[k] = model.calcMassCenterPosition(state).to_numpy()
        if u is not None:
            com_velocity[k] = model.calcMassCenterVelocity(state).to_numpy()
    wall = time.perf_counter() - t0
    arrays = {
        "time": times,
        "body_names": np.array([b.getName() for b in bodies]),
        "position": position,
        "rotation": rotation,
        "mass_center_position": mass_center,
        "com_position": com,
    }
    if u is not None:
        arrays.update(angular_velocity=angular, linear_velocity=linear, com_velocity=com_velocity)
    path = output_path(task, "body_kinematics.npz")
    np.savez(path, **arrays)
    return {
        "load_time_s": load,
        "wall_time_s": wall,
        "n_frames": n,
        "outputs": {"body_kinematics": str(path)},
    }


def task_generalized_forces(task: dict) -> dict:
    """Generalized forces from ``opensim.InverseDynamicsSolver``, frame by frame.

    Task: ``{"task": "generalized_forces", "model": PATH, "q_sto": PATH, "qdot_sto": PATH,
    "qddot_sto": PATH, "mass_matrix": false, "model_forces": false, "missing": "error"}``.

    Gravity is on; no external loads; every Force component (muscles, contact, springs,
    actuators) is switched off unless ``model_forces`` is true (muscles at their default state
    would otherwise push).
    The solver's result (mobility order) is mapped back to CoordinateSet order:
    ``tau = M(q) qddot + c(q, qdot) - g(q)``.

    Outputs ``generalized_forces.sto`` (column per coordinate name, N·m or N) and
    ``generalized_forces.npz`` with ``time (n,)``, ``coordinate_names (nc,)``,
    ``generalized_forces (n, nc)`` and, if ``mass_matrix``, ``mass_matrix (n, nc, nc)`` from
    ``SimbodyMatterSubsystem.calcM`` in CoordinateSet order (kg·m², kg·m, kg).
    """
    t0 = time.perf_counter()
    model, state = load_model(task["model"], disable_forces=not task.get("model_forces", False))
    load = time.perf_counter() - t0
    missing = task.get("missing", "error")
    times, q = coordinate_table(model, task["q_sto"], "value", missing)
    t_u, u = coordinate_table(model, task["qdot_sto"], "speed", missing)
    t_a, udot = coordinate_table(model, task["qddot_sto"], "accel", missing)
    same_times(times, t_u, task["qdot_sto"])
    same_times(times, t_a, task["qddot_sto"])
    want_mass = bool(task.get("mass_matrix", False))
    t0 = time.perf_counter()
    index = mobility_indices(model, state)
    solver = osim.InverseDynamicsSolver(model)
    matter = model.getMatterSubsystem()
    n, nc = q.shape
    tau = np.zeros((n, nc))
    mass = np.zeros((n, nc, nc)) if want_mass else None
    mass_buffer = osim.Matrix()
    for k in range(n):
        set_state(state, index, times[k], q[k], u[k])
        a = np.empty(nc)
        a[index] = udot[k]
        result = solver.solve(state, osim.Vector.createFromMat(a)).to_numpy()
        tau[k] = result[index]
        if mass is not None:
            matter.calcM(state, mass_buffer)
            mass[k] = mass_buffer.to_numpy()[np.ix_(index, index)]
    wall = time.perf_counter() - t0
    names = [c.getName() for c in coordinate_list(model)]
    sto = write_storage(
        output_path(task, "generalized_forces.sto"), "GeneralizedForces", names, times, tau
    )
    arrays = {"time": times, "coordinate_names": np.array(names), "generalized_forces": tau}
    if mass is not None:
        arrays["mass_matrix"] = mass
    npz = output_path(task, "generalized_forces.npz")
    np.savez(npz, **arrays)
    return {
        "load_time_s": load,
        "wall_time_s": wall,
        "n_frames": n,
        "coordinate_names": names,
        "outputs": {"generalized_forces": str(sto), "npz": str(npz)},
    }


def spanned_coordinates(model: Any) -> dict[str, list[str]] | None:
    """For each muscle, the coordinates that can change its path, or None if unsure.

    A coordinate spans a muscle if its joint lies on the kinematic-tree path between bodies the
    path depends on (path points, wrap objects) or if a moving or conditional path point depends
    on it. Returns None (compute every moment arm) if the model has constraints (a coupler can
    make any coordinate move a path) or a kinematic loop, or a path that is not a GeometryPath.
    """
    if model.getConstraintSet().getSize() > 0:
        return None
    joint_set = model.getJointSet()
    ground = model.getGround().getName()
    neighbours: dict[str, list[tuple[str, list[str]]]] = {}
    for i in range(joint_set.getSize()):
        j = joint_set.get(i)
        a = j.getParentFrame().findBaseFrame().getName()
        b = j.getChildFrame().findBaseFrame().getName()
        names = [j.get_coordinates(k).getName() for k in range(j.numCoordinates())]
        neighbours.setdefault(a, []).append((b, names))
        neighbours.setdefault(b, []).append((a, names))
    parent: dict[str, tuple[str, list[str], int] | None] = {ground: None}
    stack = [ground]
    edge_id = 0
    while stack:
        body = stack.pop()
        for other, names in neighbours.get(body, []):
            if other in parent:
                continue
            parent[other] = (body, names, edge_id)
            edge_id += 1
            stack.append(other)
    if edge_id != joint_set.getSize():
        return None
    coordinates_of_edge: dict[int, list[str]] = {}

    def root_path(body: str) -> set[int]:
        edges = set()
        while parent.get(body) is not None:
            up, names, eid = parent[body]
            coordinates_of_edge[eid] = names
            edges.add(eid)
            body = up
        return edges

    result: dict[str, list[str]] = {}
    for muscle in muscle_list(model):
        path = osim.GeometryPath.safeDownCast(muscle.getPath())
        if path is None:
            return None
        bodies = set()
        extra = set()
        points = path.getPathPointSet()
        for k in range(points.getSize()):
            point = points.get(k)
            bodies.add(point.getParentFrame().findBaseFrame().getName())
            moving = osim.MovingPathPoint.safeDownCast(point)
            if moving is not None:
                for axis in ("X", "Y", "Z"):
                    if getattr(moving, f"has{axis}Coordinate")():
                        extra.add(getattr(moving, f"get{axis}Coordinate")().getName())
            conditional = osim.ConditionalPathPoint.safeDownCast(point)
            if conditional is not None and moving is None:
                extra.add(conditional.getCoordinate().getName())
        wraps = path.getWrapSet()
        for k in range(wraps.getSize()):
            bodies.add(wraps.get(k).getWrapObject().getFrame().findBaseFrame().getName())
        paths = [root_path(b) for b in bodies]
        edges = set.union(*paths) - set.intersection(*paths) if paths else set()
        spanned = set(extra)
        for eid in edges:
            spanned.update(coordinates_of_edge[eid])
        result[muscle.getName()] = sorted(spanned)
    return result


def task_muscle_paths(task: dict) -> dict:
    """Muscle-tendon lengths and moment arms at given poses, with no filtering or assembly.

    Task: ``{"task": "muscle_paths", "model": PATH, "coordinates_sto": PATH,
    "coordinates": [names] (default: all), "moment_arms": "spanned" | "all" | "none",
    "missing": "error"}``.

    Per frame the state's Q is set, the model realized to Position, then for each muscle the
    path length ``Muscle.getLength`` and ``Muscle.computeMomentArm(state, coordinate)``.
    With ``"spanned"`` (default) a moment arm is computed only for the coordinates a muscle
    spans (see :func:`spanned_coordinates`; the rest are written as exact zeros); with
    ``"all"`` for every pair.

    Outputs ``lengths.sto`` (column per muscle, m) and ``moment_arms/<coordinate>.sto``
    (column per muscle, m for rotational coordinates, m/m for translational ones).
    Result ``spanned`` maps muscles to the coordinates computed.
    """
    t0 = time.perf_counter()
    model, state = load_model(task["model"])
    load = time.perf_counter() - t0
    times, q = coordinate_table(
        model, task["coordinates_sto"], "value", task.get("missing", "error")
    )
    mode = task.get("moment_arms", "spanned")
    if mode not in ("spanned", "all", "none"):
        raise ValueError(f"moment_arms must be 'spanned', 'all' or 'none', not {mode!r}")
    t0 = time.perf_counter()
    index = mobility_indices(model, state)
    coords = coordinate_list(model)
    by_name = {c.getName(): c for c in coords}
    wanted = task.get("coordinates") or [c.getName() for c in coords]
    unknown = [name for name in wanted if name not in by_name]
    if unknown:
        raise ValueError(f"unknown coordinate(s): {', '.join(unknown)}")
    muscles = muscle_list(model)
    names = [m.getName() for m in muscles]
    spans = spanned_coordinates(model) if mode == "spanned" else None
    pairs: list[tuple[int, int, Any, Any]] = []
    if mode != "none":
        for jm, muscle in enumerate(muscles):
            for jc, cname in enumerate(wanted):
                if spans is None or cname in spans[muscle.getName()]:
                    pairs.append((jm, jc, muscle, by_name[cname]))
    n = len(times)
    lengths = np.zeros((n, len(muscles)))
    arms = np.zeros((len(wanted), n, len(muscles)))
    for k in range(n):
        set_state(state, index, times[k], q[k], None)
        model.realizePosition(state)
        for jm, muscle in enumerate(muscles):
            lengths[k, jm] = muscle.getLength(state)
        for jm, jc, muscle, coordinate in pairs:
            arms[jc, k, jm] = muscle.computeMomentArm(state, coordinate)
    wall = time.perf_counter() - t0
    outputs = {
        "lengths": str(
            write_storage(output_path(task, "lengths.sto"), "Length", names, times, lengths)
        )
    }
    if mode != "none":
        folder = output_path(task, "moment_arms")
        folder.mkdir(exist_ok=True)
        for jc, cname in enumerate(wanted):
            path = write_storage(
                folder / f"{cname}.sto", f"MomentArm_{cname}", names, times, arms[jc]
            )
            outputs[f"moment_arm_{cname}"] = str(path)
    spanned = {names[jm]: [] for jm in range(len(muscles))}
    for jm, jc, _, _ in pairs:
        spanned[names[jm]].append(wanted[jc])
    return {
        "load_time_s": load,
        "wall_time_s": wall,
        "n_frames": n,
        "n_moment_arms_per_frame": len(pairs),
        "spanned": spanned,
        "outputs": outputs,
    }


# --------------------------------------------------------------------------------------------
# Tool tasks (run exactly like a user with a setup file)
# --------------------------------------------------------------------------------------------


def time_range(task: dict, coordinates: str | Path) -> tuple[float, float]:
    """``start``/``end`` from the task, defaulting to the coordinates file's first/last time."""
    start, end = task.get("start"), task.get("end")
    if start is None or end is None:
        _, data, _ = read_storage(coordinates)
        start = float(data[0, 0]) if start is None else start
        end = float(data[-1, 0]) if end is None else end
    return float(start), float(end)


def xml_path(value: str | Path) -> str:
    """An absolute, XML-escaped path."""
    return escape(str(Path(value).resolve()))


def write_analyze_setup(task: dict, name: str, analysis_xml: str) -> Path:
    """Write an AnalyzeTool setup file like the reference ``setup_*.xml`` (absolute paths).

    ``analysis_xml`` is the AnalysisSet content, with ``{start}``/``{end}`` placeholders.
    """
    coordinates = task["coordinates_mot"]
    start, end = time_range(task, coordinates)
    analysis_xml = analysis_xml.format(start=repr(start), end=repr(end))
    actuators = task.get("actuators_xml")
    external = task.get("external_loads_xml")
    replace = "true" if task.get("replace_force_set", False) else "false"
    equilibrium = "true" if task.get("solve_for_equilibrium", False) else "false"
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<OpenSimDocument Version="40000">',
        f'<AnalyzeTool name="{escape(name)}">',
        f"  <model_file>{xml_path(task['model'])}</model_file>",
        f"  <replace_force_set>{replace}</replace_force_set>",
        f"  <force_set_files>{xml_path(actuators) if actuators else ''}</force_set_files>",
        f"  <results_directory>{xml_path(task['output_dir'])}</results_directory>",
        f"  <output_precision>{int(task.get('output_precision', 10))}</output_precision>",
        f"  <initial_time>{start!r}</initial_time>",
        f"  <final_time>{end!r}</final_time>",
        f"  <solve_for_equilibrium_for_auxiliary_states>{equilibrium}"
        "</solve_for_equilibrium_for_auxiliary_states>",
        f'  <AnalysisSet name="Analyses"><objects>{analysis_xml}</objects><groups/></AnalysisSet>',
        '  <ControllerSet name="Controllers"><objects/><groups/></ControllerSet>',
        f"  <external_loads_file>{xml_path(external) if external else ''}</external_loads_file>",
        f"  <coordinates_file>{xml_path(coordinates)}</coordinates_file>",
        "  <lowpass_cutoff_frequency_for_coordinates>"
        f"{float(task.get('lowpass', -1))!r}</lowpass_cutoff_frequency_for_coordinates>",
        "</AnalyzeTool>",
        "</OpenSimDocument>",
    ]
    setup = output_path(task, f"setup_{name}.xml")
    setup.write_text("\n".join(lines) + "\n")
    return setup


def run_analyze_tool(task: dict, name: str, analysis_xml: str,
                     timings: dict | None = None) -> tuple[float, float, Path]:
    """Write an AnalyzeTool setup (see :func:`write_analyze_setup`), construct it, run it.

    Returns
    -------
    load_time_s, wall_time_s : float
        Construction (model and force set loading) and ``tool.run()`` (which also reads,
        filters and splines the coordinates and applies the external loads) times.
    setup : Path
        The setup file written to the output directory.

    ``timings``, if given, receives ``cpu_time_s``: the process's CPU seconds in ``tool.run()``
    (all threads), for comparisons on a loaded machine.
    """
    setup = write_analyze_setup(task, name, analysis_xml)
    t0 = time.perf_counter()
    tool = osim.AnalyzeTool(str(setup))
    load = time.perf_counter() - t0
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    ok = tool.run()
    wall = time.perf_counter() - t0
    if timings is not None:
        timings["cpu_time_s"] = time.process_time() - cpu0
    if ok is False:
        raise RuntimeError(f"AnalyzeTool {name} returned false; see opensim.log")
    return load, wall, setup


def id_tool_accelerations(
    model: Any, task: dict, names: list[str], times: np.ndarray
) -> np.ndarray:
    """Coordinate accelerations as InverseDynamicsTool computes them.

    The coordinates are padded and low-pass filtered like the tools do, converted to radians,
    fitted with ``GCVSplineSet(5, ...)`` and the splines' second derivatives evaluated at
    ``times``. Returns (n_frames, n_coordinates) rad/s² or m/s², CoordinateSet order.
    """
    store = osim.Storage(str(Path(task["coordinates_mot"]).resolve()))
    if float(task.get("lowpass", -1)) >= 0:
        store.pad(store.getSize() // 2)
        store.lowpassIIR(float(task["lowpass"]))
    if store.isInDegrees():
        model.getSimbodyEngine().convertDegreesToRadians(store)
    splines = osim.GCVSplineSet(5, store)
    second = osim.StdVectorInt([0, 0])
    accelerations = np.zeros((len(times), len(names)))
    for j, name in enumerate(names):
        spline = splines.get(name)
        for k, t in enumerate(times):
            accelerations[k, j] = spline.calcDerivative(second, osim.Vector(1, float(t)))
    return accelerations


def task_tool_states(task: dict) -> dict:
    """The states an AnalyzeTool analysis sees: coordinates after OpenSim's filtering.

    Task: ``{"task": "tool_states", "model": PATH, "coordinates_mot": PATH, "lowpass": 6,
    "start": s, "end": s}`` (same keys as the AnalyzeTool tasks).

    The tool reads the coordinates, pads them (half their length at each end), low-pass
    filters them (IIR) which resamples at the file's smallest time step, then fits GCV
    splines (degree 5) for values and speeds. The frames analysed are the resampled ones from
    ``findIndex(start)`` (last time <= start) to ``findIndex(end)``: for subject01 walk1,
    0.49999972 ... 1.59999928 s, not 0.5 ... 1.6.

    Outputs ``q.sto`` (rad, m), ``u.sto`` (rad/s, m/s), ``udot.sto`` (rad/s², m/s²; from
    :func:`id_tool_accelerations`; ``generalized_forces`` on q, u, udot reproduces
    InverseDynamicsTool without external loads to its 10 printed digits) with a column per
    coordinate name, and ``states.sto`` with every state column under its state path (muscle
    activations and fiber lengths at the model defaults), all exact doubles over the analysed
    frames.
    """
    setup = write_analyze_setup(task, "states", "")
    t0 = time.perf_counter()
    tool = osim.AnalyzeTool(str(setup))
    model = tool.getModel()
    state = model.initSystem()
    load = time.perf_counter() - t0
    t0 = time.perf_counter()
    tool.loadStatesFromFile(state)
    store = tool.getStatesStorage()
    start, end = time_range(task, task["coordinates_mot"])
    first, last = store.findIndex(start), store.findIndex(end)
    labels_array = store.getColumnLabels()
    labels = [labels_array.get(i) for i in range(1, labels_array.getSize())]
    times = np.zeros(last - first + 1)
    values = np.zeros((len(times), len(labels)))
    for k, row in enumerate(range(first, last + 1)):
        vector = store.getStateVector(row)
        data = vector.getData()
        times[k] = vector.getTime()
        values[k] = [data.get(j) for j in range(len(labels))]
    column = {label: j for j, label in enumerate(labels)}
    coords = coordinate_list(model)
    names = [c.getName() for c in coords]
    q = values[:, [column[f"{c.getAbsolutePathString()}/value"] for c in coords]]
    u = values[:, [column[f"{c.getAbsolutePathString()}/speed"] for c in coords]]
    udot = id_tool_accelerations(model, task, names, times)
    wall = time.perf_counter() - t0
    outputs = {
        "q": str(write_storage(output_path(task, "q.sto"), "Coordinates", names, times, q)),
        "u": str(write_storage(output_path(task, "u.sto"), "Speeds", names, times, u)),
        "udot": str(
            write_storage(output_path(task, "udot.sto"), "Accelerations", names, times, udot)
        ),
        "states": str(
            write_storage(output_path(task, "states.sto"), "States", labels, times, values)
        ),
        "setup": str(setup.resolve()),
    }
    return {"load_time_s": load, "wall_time_s": wall, "n_frames": len(times), "outputs": outputs}


def analysis_header(kind: str, task: dict) -> str:
    """Opening of an analysis element with the common properties (times filled in later)."""
    in_degrees = "true" if task.get("in_degrees", True) else "false"
    return (
        f'<{kind} name="{kind}"><on>true</on><start_time>{{start}}</start_time>'
        f"<end_time>{{end}}</end_time><step_interval>1</step_interval>"
        f"<in_degrees>{in_degrees}</in_degrees>"
    )


def analysis_outputs(task: dict, name: str, kind: str) -> dict[str, str]:
    """Files ``<name>_<kind>_<Quantity>.sto`` in the output directory, keyed by Quantity."""
    prefix = f"{name}_{kind}_"
    found = glob.glob(str(Path(task["output_dir"]) / f"{glob.escape(prefix)}*"))
    return {
        Path(p).name[len(prefix) :].rsplit(".", 1)[0]: str(Path(p).resolve()) for p in sorted(found)
    }


def task_inverse_dynamics(task: dict) -> dict:
    """Run ``opensim.InverseDynamicsTool`` from a setup file, like a user.

    Task: ``{"task": "inverse_dynamics", "model": PATH, "coordinates_mot": PATH,
    "external_loads_xml": PATH (optional), "lowpass": 6 (default -1: no filter),
    "start": s, "end": s (default: the file's range), "forces_to_exclude": ["Muscles"],
    "output_precision": 10}``. Muscles must be excluded (the default here, and OpenSim GUI's):
    with none excluded, muscles at their default state add forces (kN at the pelvis).

    Output ``outputs["inverse_dynamics"]``: ``id.sto`` with columns ``<coordinate>_moment`` /
    ``<coordinate>_force`` in CoordinateSet order.
    """
    coordinates = task["coordinates_mot"]
    start, end = time_range(task, coordinates)
    exclude = task.get("forces_to_exclude", ["Muscles"])
    external = task.get("external_loads_xml")
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<OpenSimDocument Version="40000">',
        '<InverseDynamicsTool name="id">',
        f"  <results_directory>{xml_path(task['output_dir'])}</results_directory>",
        f"  <model_file>{xml_path(task['model'])}</model_file>",
        f"  <time_range>{start!r} {end!r}</time_range>",
        f"  <forces_to_exclude>{escape(' '.join(exclude))}</forces_to_exclude>",
    ]
    if external:
        lines.append(f"  <external_loads_file>{xml_path(external)}</external_loads_file>")
    lines += [
        f"  <coordinates_file>{xml_path(coordinates)}</coordinates_file>",
        "  <lowpass_cutoff_frequency_for_coordinates>"
        f"{float(task.get('lowpass', -1))!r}</lowpass_cutoff_frequency_for_coordinates>",
        "  <output_gen_force_file>id.sto</output_gen_force_file>",
        "</InverseDynamicsTool>",
        "</OpenSimDocument>",
    ]
    setup = output_path(task, "setup_id.xml")
    setup.write_text("\n".join(lines) + "\n")
    # The tool has no precision property; it writes with the global IO precision (8 digits
    # by default). The reference id.sto has 10, like the AnalyzeTool setups.
    osim.IO.SetPrecision(int(task.get("output_precision", 10)))
    t0 = time.perf_counter()
    tool = osim.InverseDynamicsTool(str(setup))
    load = time.perf_counter() - t0
    t0 = time.perf_counter()
    ok = tool.run()
    wall = time.perf_counter() - t0
    out = output_path(task, "id.sto")
    if ok is False or not out.exists():
        raise RuntimeError("InverseDynamicsTool failed; see opensim.log")
    return {
        "load_time_s": load,
        "wall_time_s": wall,
        "outputs": {"inverse_dynamics": str(out.resolve()), "setup": str(setup.resolve())},
    }


def task_muscle_analysis(task: dict) -> dict:
    """AnalyzeTool with a MuscleAnalysis (all muscles, moment arms about all coordinates).

    Task: ``{"task": "muscle_analysis", "model": PATH, "coordinates_mot": PATH,
    "lowpass": 6, "start": s, "end": s, "external_loads_xml": PATH (optional),
    "actuators_xml": PATH (optional), "in_degrees": true}`` (mirrors ``setup_ma.xml``).

    ``outputs`` maps each quantity to ``ma_MuscleAnalysis_<Quantity>.sto``: ``Length``,
    ``FiberLength``, ``TendonLength``, ``FiberVelocity``, ``NormalizedFiberLength``,
    ``PennationAngle``, ... and ``MomentArm_<coordinate>``, ``Moment_<coordinate>``.
    """
    body = analysis_header("MuscleAnalysis", task) + (
        "<muscle_list>all</muscle_list><moment_arm_coordinate_list>all</moment_arm_coordinate_list>"
        "<compute_moments>true</compute_moments></MuscleAnalysis>"
    )
    load, wall, setup = run_analyze_tool(task, "ma", body)
    outputs = analysis_outputs(task, "ma", "MuscleAnalysis")
    outputs["setup"] = str(setup.resolve())
    return {"load_time_s": load, "wall_time_s": wall, "outputs": outputs}


def task_static_optimization(task: dict) -> dict:
    """AnalyzeTool with StaticOptimization (mirrors ``setup_so_flv.xml``).

    Task: ``{"task": "static_optimization", "model": PATH, "coordinates_mot": PATH,
    "external_loads_xml": PATH, "actuators_xml": PATH, "lowpass": 6, "start": s, "end": s,
    "use_muscle_physiology": true, "activation_exponent": 2, "convergence": 1e-4,
    "max_iterations": 100, "in_degrees": true}``.

    ``outputs``: ``activation`` (``so_StaticOptimization_activation.sto``), ``force``
    (``so_StaticOptimization_force.sto``), ``controls`` (``.xml``).
    """
    physiology = "true" if task.get("use_muscle_physiology", True) else "false"
    body = analysis_header("StaticOptimization", task) + (
        "<use_model_force_set>true</use_model_force_set>"
        f"<activation_exponent>{float(task.get('activation_exponent', 2))!r}</activation_exponent>"
        f"<use_muscle_physiology>{physiology}</use_muscle_physiology>"
        "<optimizer_convergence_criterion>"
        f"{float(task.get('convergence', 1e-4))!r}</optimizer_convergence_criterion>"
        "<optimizer_max_iterations>"
        f"{int(task.get('max_iterations', 100))}</optimizer_max_iterations>"
        "</StaticOptimization>"
    )
    timings: dict = {}
    load, wall, setup = run_analyze_tool(task, "so", body, timings)
    outputs = analysis_outputs(task, "so", "StaticOptimization")
    outputs["setup"] = str(setup.resolve())
    return {"load_time_s": load, "wall_time_s": wall, **timings, "outputs": outputs}


def _names(value: str | list[str], keyword: str) -> str:
    """A list property: a keyword like ``all`` becomes OpenSim's ``ALL``, lists are joined."""
    if isinstance(value, str):
        return keyword if value.lower() == keyword.lower() else escape(value)
    return escape(" ".join(value))


def task_joint_reaction(task: dict) -> dict:
    """AnalyzeTool with JointReaction (mirrors ``setup_jr_flv.xml``).

    Task: ``{"task": "joint_reaction", "model": PATH, "coordinates_mot": PATH,
    "external_loads_xml": PATH, "actuators_xml": PATH, "forces_sto": PATH (an SO force
    file; optional), "lowpass": 6, "start": s, "end": s, "joints": "all" | [names],
    "on": "child" | "parent" | [..], "in": "ground" | "child" | "parent" | [frames],
    "in_degrees": true}``.

    ``outputs["ReactionLoads"]``: ``jr_JointReaction_ReactionLoads.sto`` with columns
    ``<joint>_on_<body>_in_<frame>_{fx,fy,fz,mx,my,mz,px,py,pz}``.
    """
    forces = task.get("forces_sto")
    body = analysis_header("JointReaction", task) + (
        f"<forces_file>{xml_path(forces) if forces else ''}</forces_file>"
        f"<joint_names>{_names(task.get('joints', 'all'), 'ALL')}</joint_names>"
        f"<apply_on_bodies>{_names(task.get('on', 'child'), 'child')}</apply_on_bodies>"
        f"<express_in_frame>{_names(task.get('in', 'ground'), 'ground')}</express_in_frame>"
        "</JointReaction>"
    )
    load, wall, setup = run_analyze_tool(task, "jr", body)
    outputs = analysis_outputs(task, "jr", "JointReaction")
    outputs["setup"] = str(setup.resolve())
    return {"load_time_s": load, "wall_time_s": wall, "outputs": outputs}


TASKS: dict[str, Callable[[dict], dict]] = {
    "model_info": task_model_info,
    "body_kinematics": task_body_kinematics,
    "generalized_forces": task_generalized_forces,
    "inverse_dynamics": task_inverse_dynamics,
    "muscle_paths": task_muscle_paths,
    "muscle_analysis": task_muscle_analysis,
    "static_optimization": task_static_optimization,
    "joint_reaction": task_joint_reaction,
    "tool_states": task_tool_states,
}


def _finite(value: Any) -> Any:
    """Replace non-finite floats (JSON has none) by None, recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def main(argv: list[str]) -> int:
    """Run the task in ``argv[1]``; write its result JSON; return the exit status."""
    if len(argv) != 2:
        print(f"usage: {argv[0]} TASK.json", file=sys.stderr)
        return 2
    task_file = Path(argv[1]).resolve()
    task = json.loads(task_file.read_text())
    output_dir = Path(task.get("output_dir") or task_file.with_suffix("")).resolve()
    output_dir.mkdir(parents=True, exist_ok=True)
    task["output_dir"] = str(output_dir)
    name = task.get("task")
    result_file = Path(task.get("result_file") or output_dir / f"{name}_result.json").resolve()
    osim.Logger.removeFileSink()
    osim.Logger.addFileSink(str(output_dir / "opensim.log"))
    osim.Logger.setLevelString(task.get("log_level", "info"))
    result: dict[str, Any] = {"task": name, "opensim_version": osim.GetVersionAndDate()}
    status = 0
    try:
        if name not in TASKS:
            raise ValueError(f"unknown task {name!r}; expected one of {', '.join(TASKS)}")
        result.update(TASKS[name](task))
    except Exception as error:  # reported to the caller in the result, then exit 1
        result["error"] = f"{type(error).__name__}: {error}"
        result["traceback"] = traceback.format_exc()
        print(result["traceback"], file=sys.stderr)
        status = 1
    tmp = result_file.with_name(result_file.name + ".tmp")
    tmp.write_text(json.dumps(_finite(result), indent=1))
    os.replace(tmp, result_file)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv))
