"""Muscle analysis from files: muscle-tendon lengths, lengthening speeds and moment arms per
frame, and the fiber and tendon states (fiber lengths and velocities, pennation angles, tendon
lengths, velocities and forces) at the muscles' equilibrium, as OpenSim's MuscleAnalysis
(AnalyzeTool with ``solve_for_equilibrium_for_auxiliary_states``) reports them.

The fiber states depend on an activation: each muscle's ``default_activation`` unless one is
given (e.g. a static optimization's ``activations.sto``); see :mod:`staticdyn.fiber_equilibrium`.
Without equilibrium OpenSim reports the state's defaults instead (every fiber 0.1 m long, fiber
velocities of hundreds of m/s): not something to reproduce.
"""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.errors import DataError
from staticdyn.fiber_equilibrium import FiberStates
from staticdyn.inverse_dynamics import Kinematics, process_kinematics
from staticdyn.model.model import Model
from staticdyn.model.paths import muscle_paths


@dataclass(frozen=True)
class MuscleAnalysis:
    """Muscle path quantities per frame.

    Attributes
    ----------
    lengths : DataFrame (n_frames, n_muscles) m, muscle-tendon lengths.
    lengthening_speeds : DataFrame (n_frames, n_muscles) m/s.
    moment_arms : coordinate name → DataFrame (n_frames, n_muscles) m.
    kinematics : the processed coordinates.
    solve_seconds : wall time of the path evaluation (s).
    fibers : name → DataFrame (n_frames, n_muscles) of the fiber and tendon states
        (:data:`FIBER_QUANTITIES`: m, rad, m/s, N), or None when not computed.
    activations : DataFrame (n_frames, n_muscles), the activations the fibers are at, or None.
    unequilibrated : (muscle, time s) pairs where the equilibrium did not converge (OpenSim
        warns there too); their states are the last iterate.
    """

    lengths: pd.DataFrame
    lengthening_speeds: pd.DataFrame
    moment_arms: dict[str, pd.DataFrame]
    kinematics: Kinematics
    solve_seconds: float
    success: bool = True
    message: str = "muscle analysis computed"
    fibers: dict[str, pd.DataFrame] | None = None
    activations: pd.DataFrame | None = None
    unequilibrated: tuple[tuple[str, float], ...] = ()

    def to_sto(self, directory: str | Path) -> dict[str, Path]:
        """Write ``lengths.sto``, ``lengthening_speeds.sto``, ``moment_arms/<coord>.sto`` and,
        with fiber states, ``<quantity>.sto`` for each of :data:`FIBER_QUANTITIES`."""
        from staticdyn.io.storage import write_storage

        directory = Path(directory)
        written = {}
        tables = [("lengths", self.lengths), ("lengthening_speeds", self.lengthening_speeds)]
        tables += list((self.fibers or {}).items())
        for name, table in tables:
            path = directory / f"{name}.sto"
            write_storage(table.reset_index(), path, in_degrees=False, name=name)
            written[name] = path
        for coordinate, table in self.moment_arms.items():
            path = directory / "moment_arms" / f"{coordinate}.sto"
            write_storage(table.reset_index(), path, in_degrees=False,
                          name=f"moment arms about {coordinate}")
            written[f"moment_arms/{coordinate}"] = path
        return written


#: The fiber and tendon states written (file stem → :class:`FiberStates` field), with
#: OpenSim's MuscleAnalysis name of each in the comment.
FIBER_QUANTITIES = {
    "fiber_lengths": "fiber_length",  # FiberLength, m
    "normalized_fiber_lengths": "normalized_fiber_length",  # NormalizedFiberLength
    "pennation_angles": "pennation_angle",  # PennationAngle, rad
    "fiber_velocities": "fiber_velocity",  # FiberVelocity, m/s
    "normalized_fiber_velocities": "normalized_fiber_velocity",  # NormFiberVelocity
    "tendon_lengths": "tendon_length",  # TendonLength, m
    "tendon_velocities": "tendon_velocity",  # −TendonPower / TendonForce, m/s
    "tendon_forces": "tendon_force",  # TendonForce, N
}


def _activation_table(model: Model, activations: pd.DataFrame | str | Path,
                      time: np.ndarray) -> np.ndarray:
    """(n_frames, n_muscles) activations from a table or .sto with muscle-name columns (or
    ``/forceset/<muscle>/activation``), interpolated at ``time``."""
    from staticdyn.io.storage import read_storage

    source = str(activations) if not isinstance(activations, pd.DataFrame) else "activations"
    table = activations if isinstance(activations, pd.DataFrame) else read_storage(activations)
    table = table.rename(columns={c: c.split("/")[2] for c in table.columns
                                  if str(c).startswith("/forceset/")
                                  and str(c).endswith("/activation")})
    if "time" not in table.columns:
        raise DataError(f"{source}: no 'time' column")
    missing = [m for m in model.muscle_names if m not in table.columns]
    if missing:
        raise DataError(f"{source}: no activation column for muscle {missing[0]!r}")
    clock = table["time"].to_numpy(dtype=float)
    if time[0] < clock[0] - 1e-9 or time[-1] > clock[-1] + 1e-9:
        raise DataError(f"{source}: activations cover {clock[0]:g}-{clock[-1]:g} s, the "
                        f"motion {time[0]:g}-{time[-1]:g} s")
    values = np.column_stack([np.interp(time, clock, table[m].to_numpy(dtype=float))
                              for m in model.muscle_names])
    bad = ~np.isfinite(values) | (values < 0.0) | (values > 1.0)
    if bad.any():
        frame, muscle = np.argwhere(bad)[0]
        raise DataError(f"{source}: activation of {model.muscle_names[muscle]} at "
                        f"{time[frame]:g} s is {values[frame, muscle]:g}, not in [0, 1]")
    return values


def muscle_analysis(model: Model, coordinates: pd.DataFrame | str | Path, *,
                    lowpass: float | None = None, start: float | None = None,
                    end: float | None = None, fibers: bool = True,
                    activations: pd.DataFrame | str | Path | None = None) -> MuscleAnalysis:
    """Muscle-tendon lengths, lengthening speeds and moment arms along a motion, and the fiber
    and tendon states at equilibrium.

    The coordinates are processed as OpenSim's AnalyzeTool does (padding, low-pass filter,
    resampling to a uniform step; speeds from the quintic spline), so the frames and values
    match OpenSim's MuscleAnalysis.

    Parameters
    ----------
    coordinates : coordinates table or .mot path.
    lowpass : cutoff frequency (Hz); None for no filtering.
    start, end : time range (s).
    fibers : also the fiber and tendon states (:data:`FIBER_QUANTITIES`); skipped (None) for a
        model with compliant-tendon muscles other than Thelen2003Muscle
        (:func:`staticdyn.fiber_equilibrium.unsupported_muscle` says which).
    activations : activations the fibers are at (table or .sto, muscle-name columns,
        interpolated at the frames); None: each muscle's ``default_activation``.
    """
    from staticdyn.fiber_equilibrium import fiber_states, unsupported_muscle

    kinematics = process_kinematics(model, coordinates, lowpass=lowpass, start=start, end=end,
                                    tool="analyze")
    started = wallclock.perf_counter()
    paths = muscle_paths(model, kinematics.q, kinematics.qd)
    seconds = wallclock.perf_counter() - started
    index = pd.Index(kinematics.time, name="time")
    muscles = list(model.muscle_names)
    moment_arms = {
        coordinate: pd.DataFrame(paths["moment_arms"][:, :, j], columns=muscles, index=index)
        for j, coordinate in enumerate(model.coordinate_names)
    }
    tables, activation_table, unequilibrated = None, None, ()
    if fibers and unsupported_muscle(model) is None:
        activation = (None if activations is None
                      else _activation_table(model, activations, kinematics.time))
        states: FiberStates = fiber_states(model, paths["length"], paths["lengthening_speed"],
                                           activation)
        tables = {name: pd.DataFrame(getattr(states, field), columns=muscles, index=index)
                  for name, field in FIBER_QUANTITIES.items()}
        if activation is not None:
            activation_table = pd.DataFrame(activation, columns=muscles, index=index)
        unequilibrated = tuple((muscles[j], float(kinematics.time[i]))
                               for i, j in np.argwhere(~states.converged))
    elif activations is not None:
        raise DataError(f"--activations: no fiber states for model {model.name!r} (muscle "
                        f"{unsupported_muscle(model)})")
    return MuscleAnalysis(
        lengths=pd.DataFrame(paths["length"], columns=muscles, index=index),
        lengthening_speeds=pd.DataFrame(paths["lengthening_speed"], columns=muscles,
                                        index=index),
        moment_arms=moment_arms,
        kinematics=kinematics,
        solve_seconds=seconds,
        fibers=tables, activations=activation_table, unequilibrated=unequilibrated,
    )


def summary(analysis: MuscleAnalysis) -> pd.DataFrame:
    """Per muscle: length range (m) and the largest |moment arm| (m) with its coordinate."""
    rows = []
    for muscle in analysis.lengths.columns:
        lengths = analysis.lengths[muscle]
        arms = {c: float(np.abs(t[muscle]).max()) for c, t in analysis.moment_arms.items()}
        coordinate = max(arms, key=arms.get)
        rows.append({"muscle": muscle, "min_length_m": float(lengths.min()),
                     "max_length_m": float(lengths.max()),
                     "largest_moment_arm_m": arms[coordinate],
                     "about_coordinate": coordinate})
    return pd.DataFrame(rows).set_index("muscle")
