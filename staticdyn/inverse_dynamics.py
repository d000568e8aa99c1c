"""Inverse dynamics from files, as OpenSim's InverseDynamicsTool computes it.

Pipeline (see :mod:`staticdyn.signal` for OpenSim's exact steps): the coordinates are padded and
low-pass filtered (3rd-order Butterworth forward and backward) at the cutoff, fitted with
quintic splines whose derivatives give q̇ and q̈; the external loads (ground reactions) are
interpolated with cubic splines at the frame times and applied at their points; the generalized
forces come from recursive Newton-Euler
(:func:`staticdyn.model.multibody.inverse_dynamics_function`).
"""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd

from staticdyn.errors import DataError
from staticdyn.io.external_loads import ExternalLoads, read_external_loads
from staticdyn.model.model import GROUND, Model
from staticdyn.model.multibody import (
    evaluate_frames,
    forward_kinematics_function,
    inverse_dynamics_function,
)
from staticdyn.motion import (
    check_time_range,
    coordinate_matrix,
    file_values,
    generalized_force_names,
    load_coordinates,
)
from staticdyn.signal import interpolate_external_loads, process_coordinates


@dataclass(frozen=True)
class Kinematics:
    """Processed coordinates at the analysis frames, SI units, model coordinate order.

    ``time`` (n_frames,) s; ``q``, ``qd``, ``qdd`` (n_frames, n_coordinates) rad, rad/s, rad/s²
    (m, m/s, m/s² for translations).
    """

    model: Model
    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    source: str = ""

    def frame(self, name: str) -> pd.DataFrame:
        """One of ``q``, ``qd``, ``qdd`` as a DataFrame (time index, coordinate columns)."""
        return pd.DataFrame(getattr(self, name), columns=list(self.model.coordinate_names),
                            index=pd.Index(self.time, name="time"))


def process_kinematics(model: Model, coordinates: pd.DataFrame | str | Path, *,
                       lowpass: float | None = None, start: float | None = None,
                       end: float | None = None,
                       tool: Literal["inverse_dynamics", "analyze"] = "inverse_dynamics",
                       fill_missing: bool = False, exact: bool = False,
                       times: np.ndarray | None = None) -> Kinematics:
    """q, q̇, q̈ at the frames OpenSim's tools use, from a coordinates table or .mot file.

    Parameters
    ----------
    coordinates : DataFrame (``time`` + coordinate columns, ``attrs["in_degrees"]``) or path.
    lowpass : cutoff frequency (Hz) of OpenSim's low-pass filter; None for no filtering.
    start, end : time range (s); default the whole motion.
    tool : ``inverse_dynamics`` (q̈ = 2nd spline derivative) or ``analyze`` (AnalyzeTool's
        speeds and accelerations, used by OpenSim's Static Optimization).
    exact : False (default): SciPy's filter and splines, equal to OpenSim to rounding on q and
        to ~1e-9 / ~1e-8 of their range on q̇ / q̈.  True: bit-exact ports of OpenSim's IIR
        recursion and of GCVSPL (:mod:`staticdyn.signal`), OpenSim's numbers identically, far
        slower (``benchmarks/README.md``); choose it to reproduce an OpenSim result to the last
        digit.
    times : (k,) s within ``[start, end]``: q, q̇, q̈ of InverseDynamicsTool's quintic spline at
        these times instead of at the storage frames (``tool="inverse_dynamics"`` only; the
        collocation points of :func:`staticdyn.dynamic_inverse`).
    """
    table = load_coordinates(coordinates)
    source = str(table.attrs.get("source", coordinates if isinstance(coordinates, str | Path)
                                 else "coordinates"))
    raw_time, _ = coordinate_matrix(model, table, fill_missing=fill_missing, source=source)
    start, end = check_time_range(raw_time, start, end, source)
    if len(raw_time) < 6:
        raise DataError(f"{source}: {len(raw_time)} frames; at least 6 are needed for the "
                        "quintic splines of q̇ and q̈")
    in_degrees = bool(table.attrs.get("in_degrees"))
    # Filter in the file's units, then convert degrees, as OpenSim does.
    values = file_values(model, table)
    scale = np.array([np.pi / 180 if in_degrees and c.is_rotational else 1.0
                      for c in model.coordinates])
    if times is not None:
        times = np.asarray(times, dtype=float).reshape(-1)
        if times.size and (times[0] < start - 1e-9 or times[-1] > end + 1e-9):
            raise DataError(f"{source}: times {times[0]:g}–{times[-1]:g} s outside "
                            f"{start:g}–{end:g} s")
    time, q, qd, qdd = process_coordinates(raw_time, values, lowpass, start, end, tool=tool,
                                           column_scale=scale, exact=exact, times=times)
    return Kinematics(model, time, q, qd, qdd, source)


def external_load_arrays(model: Model, loads: ExternalLoads, time: np.ndarray,
                         q: np.ndarray) -> tuple[tuple[str, ...], np.ndarray, np.ndarray,
                                                 np.ndarray]:
    """Bodies, forces, points and torques of the external loads at the frames, in ground.

    Returns
    -------
    bodies : (k,) names of the bodies the loads act on.
    force, point, torque : (n_frames, 3 k) N, m, N m in ground.
    """
    source = loads.source or "external loads"
    data_time = loads.time
    tolerance = 1e-6
    if time[0] < data_time[0] - tolerance or time[-1] > data_time[-1] + tolerance:
        raise DataError(f"{source}: the data span {data_time[0]:g}–{data_time[-1]:g} s, not the "
                        f"motion's {time[0]:g}–{time[-1]:g} s")
    names = model.body_names
    origin, rotation, _, _ = evaluate_frames(forward_kinematics_function(model), q)

    def frame_rotation(body: str) -> np.ndarray:
        if body == GROUND:
            return np.broadcast_to(np.eye(3), (len(time), 3, 3))
        i = names.index(body)
        return rotation[:, 9 * i:9 * i + 9].reshape(-1, 3, 3)

    def frame_origin(body: str) -> np.ndarray:
        if body == GROUND:
            return np.zeros((len(time), 3))
        i = names.index(body)
        return origin[:, 3 * i:3 * i + 3]

    for force in loads.forces:
        for frame_name in (force.applied_to_body, force.force_expressed_in_body,
                           force.point_expressed_in_body):
            if frame_name != GROUND and frame_name not in names:
                raise DataError(f"{source}: ExternalForce {force.name!r} names body "
                                f"{frame_name!r}, which model {model.name!r} lacks")
    if not loads.forces:
        empty = np.zeros((len(time), 0))
        return (), empty, empty, empty
    # every force, torque and point column interpolated at once (the same spline per column)
    identifiers = [identifier for force in loads.forces for identifier, used in (
        (force.force_identifier, force.applies_force),
        (force.torque_identifier, force.applies_torque),
        (force.point_identifier, force.specifies_point)) if used]
    sampled = interpolate_external_loads(data_time, loads.stacked(identifiers), time)
    columns = {identifier: sampled[:, 3 * i:3 * i + 3] for i, identifier in
               enumerate(identifiers)}
    zero = np.zeros((len(time), 3))
    bodies, forces, points, torques = [], [], [], []
    for force in loads.forces:
        rotation_force = frame_rotation(force.force_expressed_in_body)
        f = columns[force.force_identifier] if force.applies_force else zero
        t = columns[force.torque_identifier] if force.applies_torque else zero
        f = np.einsum("nij,nj->ni", rotation_force, f)
        t = np.einsum("nij,nj->ni", rotation_force, t)
        if force.specifies_point:
            p = frame_origin(force.point_expressed_in_body) + np.einsum(
                "nij,nj->ni", frame_rotation(force.point_expressed_in_body),
                columns[force.point_identifier])
        else:
            p = frame_origin(force.applied_to_body)
        bodies.append(force.applied_to_body)
        forces.append(f)
        points.append(p)
        torques.append(t)
    return tuple(bodies), np.hstack(forces), np.hstack(points), np.hstack(torques)


def load_external_loads(loads: ExternalLoads | str | Path | None) -> ExternalLoads | None:
    """ExternalLoads from an object (as is) or an ExternalLoads .xml path."""
    if loads is None or isinstance(loads, ExternalLoads):
        return loads
    return read_external_loads(loads)


def generalized_forces(model: Model, kinematics: Kinematics,
                       loads: ExternalLoads | str | Path | None = None) -> np.ndarray:
    """Generalized forces (n_frames, n_coordinates) N m or N that produce ``kinematics`` with
    gravity and ``loads`` (recursive Newton-Euler)."""
    external = load_external_loads(loads)
    if external is not None:
        bodies, force, point, torque = external_load_arrays(model, external, kinematics.time,
                                                            kinematics.q)
    else:
        bodies = ()
        force = point = torque = np.zeros((len(kinematics.time), 0))
    function = inverse_dynamics_function(model, bodies)
    (tau,) = evaluate_frames(function, kinematics.q, kinematics.qd, kinematics.qdd, force,
                             point, torque)
    return tau


@dataclass(frozen=True)
class InverseDynamicsSolution:
    """Generalized forces per frame.

    Attributes
    ----------
    generalized_forces : DataFrame (n_frames, n_coordinates), time index, OpenSim columns
        ``<coordinate>_moment`` (N m) / ``<coordinate>_force`` (N).
    kinematics : the processed q, q̇, q̈.
    solve_seconds : wall time of the dynamics evaluation (s).
    units : column → unit.
    """

    generalized_forces: pd.DataFrame
    kinematics: Kinematics
    solve_seconds: float
    units: dict[str, str] = field(default_factory=dict)
    success: bool = True
    message: str = "inverse dynamics computed"

    def to_sto(self, path: str | Path) -> Path:
        """Write the generalized forces as an OpenSim .sto (atomically)."""
        from staticdyn.io.storage import write_storage

        table = self.generalized_forces.reset_index()
        write_storage(table, path, in_degrees=False, name="Inverse Dynamics Generalized Forces")
        return Path(path)


def inverse_dynamics(model: Model, coordinates: pd.DataFrame | str | Path,
                     loads: ExternalLoads | str | Path | None = None, *,
                     lowpass: float | None = None, start: float | None = None,
                     end: float | None = None, fill_missing: bool = False
                     ) -> InverseDynamicsSolution:
    """Generalized forces that reproduce a motion with gravity and external loads.

    Parameters
    ----------
    model : the model (see :func:`staticdyn.load_model`).
    coordinates : coordinates table or .mot path (time + coordinates; degrees per header).
    loads : ExternalLoads or its .xml path (e.g. ground reaction forces); None for none.
    lowpass : cutoff frequency (Hz) for the coordinates; None for no filtering.
    start, end : time range (s).

    Returns
    -------
    InverseDynamicsSolution with OpenSim's column names.
    """
    kinematics = process_kinematics(model, coordinates, lowpass=lowpass, start=start, end=end,
                                    fill_missing=fill_missing)
    started = wallclock.perf_counter()
    tau = generalized_forces(model, kinematics, loads)
    seconds = wallclock.perf_counter() - started
    columns = generalized_force_names(model)
    table = pd.DataFrame(tau, columns=columns, index=pd.Index(kinematics.time, name="time"))
    units = {c: ("N m" if c.endswith("_moment") else "N") for c in columns}
    return InverseDynamicsSolution(table, kinematics, seconds, units)
