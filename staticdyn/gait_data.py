"""Facts of a gait trial that decide how a gait problem is posed: events, treadmill, constants.

Two facts of subject01 walk1 (``data/trials/subject01_walk1``, OpenSim's gait2354 example)
settled here (numbers in ``docs/subject01_3d.md``, checked by ``tests/test_gait_data.py``):

* **It is a treadmill walk.** ``pelvis_tx`` stays at 0.59 ± 0.01 m over the 0.4–1.6 s of the
  inverse kinematics while the right centre of pressure moves backward from 0.80 to 0.27 m over
  the stance and the stance foot moves backward at about 1.13 m/s. :func:`belt_speed` estimates
  the belt speed from the stance foot: the least-squares slope of the x coordinate of the
  stance-side calcaneus origin (the model's heel point, from the inverse kinematics by forward
  kinematics) over the middle 60 % (20–80 %) of the stance, whose start and end come from the
  force plates (:func:`gait_events`). The centre of pressure is not used for the speed: it
  rolls forward along the foot during stance (heel to forefoot), so its slope (−0.79 m/s for
  the right foot) underestimates the belt speed. :func:`overground_trial` then expresses the
  trial overground: ``pelvis_tx``, every centre of pressure x and (optionally) marker x
  advanced by v (t − t0), t0 the first time of the coordinates; forces and free torques are
  unchanged (a Galilean change of frame at constant velocity changes no force).
* **Subtalar and mtp are constant in the inverse kinematics** (subtalar 5.17° right, 14.95°
  left, mtp 0°; :func:`constant_coordinates`) although unlocked in the model, and no gait2354
  muscle crosses mtp. The 3-D gait model locks them as constants
  (:func:`staticdyn.model.preparation.lock_coordinates`, used by ``gait3d_model``): A&P 2001's
  17 ligament axes become 13 there.

Gait events (:func:`gait_events`; :func:`contact_transitions` is the one threshold test that the
comparison's events in % gait cycle, :func:`staticdyn.compare.metrics.gait_events`, use too): a
foot is on the ground while its force plate's vertical force exceeds a threshold (20 N, 2.8 % of
subject01's body weight, by default); each crossing time is linearly interpolated between the
two samples around it. For subject01 walk1 the half gait cycle used by the 3-D problems runs
from the right heel strike (0.618 s) to the next
left heel strike (1.245 s): :func:`half_cycle`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
import pandas as pd

from staticdyn.errors import DataError
from staticdyn.io.external_loads import ExternalLoads
from staticdyn.io.trials import Trial
from staticdyn.model.model import Model

__all__ = [
    "DEFAULT_CONTACT_THRESHOLD",
    "BeltSpeed",
    "GaitEvents",
    "belt_speed",
    "constant_coordinates",
    "contact_transitions",
    "gait_events",
    "half_cycle",
    "overground_trial",
]

#: Vertical ground-reaction force above which a foot is in contact, N.
DEFAULT_CONTACT_THRESHOLD = 20.0

Side = Literal["right", "left"]
_SUFFIX = {"right": "_r", "left": "_l"}


@dataclass(frozen=True)
class GaitEvents:
    """Foot contact events from the force plates, s (trial clock).

    ``strikes[side]`` and ``offs[side]`` are the times the vertical force of that side's plate
    rises above / falls below ``threshold`` N, sorted.
    """

    strikes: dict[str, tuple[float, ...]]
    offs: dict[str, tuple[float, ...]]
    threshold: float

    def stance(self, side: Side, after: float = -np.inf) -> tuple[float, float]:
        """(strike, off) of the first complete stance of ``side`` starting after ``after``."""
        for strike in self.strikes[side]:
            if strike > after:
                offs = [off for off in self.offs[side] if off > strike]
                if offs:
                    return strike, offs[0]
        raise DataError(f"no complete {side} stance after {after} s")


def _vertical_force(loads: ExternalLoads, side: Side) -> tuple[str, np.ndarray]:
    for force in loads.forces:
        if force.applied_to_body.endswith(_SUFFIX[side]) or force.name == side:
            return force.name, loads.force(force.name)[:, 1]
    raise DataError(f"no {side} ExternalForce (applied to a body ending in {_SUFFIX[side]})")


def contact_transitions(vertical_force: np.ndarray,
                        threshold: float = DEFAULT_CONTACT_THRESHOLD) -> tuple[np.ndarray, ...]:
    """Where a foot's contact starts and ends: the one threshold test of every gait event.

    Parameters
    ----------
    vertical_force : (n,) N, the vertical ground reaction of one foot, sample by sample.
    threshold : N; the foot is on the ground while the force exceeds it.

    Returns
    -------
    strikes, offs : int arrays, the first sample above (strike) / not above (off) the
        threshold after a sample on the other side, increasing.
    """
    above = np.asarray(vertical_force, dtype=float) > threshold
    strikes = np.flatnonzero(~above[:-1] & above[1:]) + 1
    offs = np.flatnonzero(above[:-1] & ~above[1:]) + 1
    return strikes, offs


def _crossings(time: np.ndarray, value: np.ndarray, threshold: float) -> tuple[list, list]:
    """Crossing times of :func:`contact_transitions`, linearly interpolated between samples."""

    def at(k: int) -> float:
        i = k - 1  # the last sample before the crossing
        return float(time[i] + (threshold - value[i]) * (time[i + 1] - time[i])
                     / (value[i + 1] - value[i]))

    strikes, offs = contact_transitions(value, threshold)
    return [at(k) for k in strikes], [at(k) for k in offs]


def gait_events(trial: Trial | ExternalLoads,
                threshold: float = DEFAULT_CONTACT_THRESHOLD) -> GaitEvents:
    """Heel strikes and toe-offs of both feet from the vertical ground reactions.

    Parameters
    ----------
    trial : a trial, or its ExternalLoads, with one force per foot (applied to ``*_r`` /
        ``*_l`` bodies), forces in ground with y up.
    threshold : N; contact while the vertical force exceeds it.

    Raises
    ------
    DataError
        When the loads have no force on a ``*_r`` or ``*_l`` body.
    """
    loads = trial if isinstance(trial, ExternalLoads) else trial.external_loads
    time = loads.time
    strikes, offs = {}, {}
    for side in ("right", "left"):
        _, vertical = _vertical_force(loads, side)  # type: ignore[arg-type]
        strikes[side], offs[side] = (tuple(v) for v in _crossings(time, vertical, threshold))
    return GaitEvents(strikes, offs, float(threshold))


def half_cycle(trial: Trial, threshold: float = DEFAULT_CONTACT_THRESHOLD) -> tuple[float, float]:
    """(right heel strike, next left heel strike), s: the first such half gait cycle inside the
    time range of the trial's coordinates."""
    events = gait_events(trial, threshold)
    time = trial.coordinates["time"].to_numpy(dtype=float)
    for strike in events.strikes["right"]:
        if strike >= time[0]:
            left = [t for t in events.strikes["left"] if t > strike]
            if left and left[0] <= time[-1]:
                return strike, left[0]
    raise DataError(f"{trial.name}: no right → left heel strike inside the coordinates' "
                    f"{time[0]}–{time[-1]} s")


def constant_coordinates(trial: Trial, model: Model,
                         tolerance: float = 1e-6) -> dict[str, float]:
    """Coordinates the trial holds constant, with their values in SI units (rad or m).

    Parameters
    ----------
    tolerance : largest range (max − min) still counted constant, rad or m (1e-6 rad:
        subtalar varies by 3e-7 rad in subject01 walk1's IK, written with 8 digits).
    """
    from staticdyn.motion import coordinate_matrix

    _, q = coordinate_matrix(model, trial.coordinates)
    spread = q.max(axis=0) - q.min(axis=0)
    return {name: float(np.mean(q[:, i])) for i, name in enumerate(model.coordinate_names)
            if spread[i] <= tolerance}


@dataclass(frozen=True)
class BeltSpeed:
    """A belt-speed estimate: ``speed`` m/s (> 0: the belt carries the stance foot towards −x),
    the ``side`` and ``window`` (s) it was fitted on, the ``point`` used, the RMS ``residual``
    of the linear fit (m), and the slope of that side's centre of pressure x over the same
    window (``cop_slope``, m/s, for comparison)."""

    speed: float
    side: str
    window: tuple[float, float]
    point: str
    residual: float
    cop_slope: float


def belt_speed(trial: Trial, model: Model, side: Side = "right",
               fraction: tuple[float, float] = (0.2, 0.8),
               threshold: float = DEFAULT_CONTACT_THRESHOLD) -> BeltSpeed:
    """Treadmill belt speed from the stance foot's motion in the inverse kinematics.

    The speed is minus the least-squares slope of the x coordinate (ground, m) of the stance
    side's calcaneus origin over ``fraction`` of the first complete stance inside the
    coordinates' time range (stance from :func:`gait_events`).

    Parameters
    ----------
    trial : the trial; model : the model of its inverse kinematics.
    side : the stance foot.
    fraction : start and end of the fit as fractions of the stance (0.2, 0.8: mid-stance, the
        foot flat on the belt).
    """
    from staticdyn.model.multibody import evaluate_frames, forward_kinematics_function
    from staticdyn.motion import coordinate_matrix

    time, q = coordinate_matrix(model, trial.coordinates)
    strike, off = gait_events(trial, threshold).stance(side, after=time[0])
    if off > time[-1]:
        raise DataError(f"{trial.name}: the {side} stance {strike:.3f}–{off:.3f} s ends after "
                        f"the coordinates ({time[-1]} s)")
    start, end = strike + fraction[0] * (off - strike), strike + fraction[1] * (off - strike)
    body = "calcn" + _SUFFIX[side]
    origin = evaluate_frames(forward_kinematics_function(model), q)[0]
    x = origin[:, 3 * model.body_names.index(body)]
    inside = (time >= start) & (time <= end)
    if inside.sum() < 3:
        raise DataError(f"{trial.name}: fewer than 3 frames in {start:.3f}–{end:.3f} s")
    slope, intercept = np.polyfit(time[inside], x[inside], 1)  # least squares x = a t + b
    residual = float(np.sqrt(np.mean((x[inside] - slope * time[inside] - intercept) ** 2)))
    loads = trial.external_loads
    name, _ = _vertical_force(loads, side)
    cop_time = loads.time
    cop_inside = (cop_time >= start) & (cop_time <= end)
    cop_slope = float(np.polyfit(cop_time[cop_inside], loads.point(name)[cop_inside, 0], 1)[0])
    return BeltSpeed(float(-slope), side, (float(start), float(end)), f"{body} origin",
                     residual, cop_slope)


def _shift(table: pd.DataFrame, columns: list[str], speed: float, t0: float) -> pd.DataFrame:
    shifted = table.copy()
    time = shifted["time"].to_numpy(dtype=float)
    for column in columns:
        shifted[column] = shifted[column].to_numpy(dtype=float) + speed * (time - t0)
    shifted.attrs.update(table.attrs)
    return shifted


def overground_trial(trial: Trial, speed: float | BeltSpeed | None = None, *,
                     model: Model | None = None, markers: pd.DataFrame | None = None,
                     marker_x_columns: list[str] | None = None,
                     ) -> tuple[Trial, pd.DataFrame | None, float]:
    """The treadmill trial expressed in a frame moving with the belt (overground walking).

    Every x (fore–aft, ground) position is advanced by ``speed · (t − t0)``, t0 the first time
    of the coordinates: ``pelvis_tx``, each ExternalForce's point x (centre of pressure) and
    the given marker columns. Forces, torques and all other coordinates are unchanged.

    Parameters
    ----------
    trial : the trial.
    speed : belt speed, m/s, or a :class:`BeltSpeed`; None: :func:`belt_speed` of the right
        foot (needs ``model``).
    model : the trial's model (only to estimate the speed).
    markers : optional (n_frames, 1 + k) table with ``time`` (s) and marker columns, m.
    marker_x_columns : the fore–aft marker columns to shift (default: those ending in ``_x``
        or ``_X``).

    Returns
    -------
    (overground trial, shifted markers or None, the speed used in m/s).
    """
    if speed is None:
        if model is None:
            raise DataError("overground_trial: give a speed or the model to estimate it")
        speed = belt_speed(trial, model)
    value = float(speed.speed if isinstance(speed, BeltSpeed) else speed)
    t0 = float(trial.coordinates["time"].iloc[0])
    if "pelvis_tx" not in trial.coordinates.columns:
        raise DataError(f"{trial.name}: no pelvis_tx column to shift")
    coordinates = _shift(trial.coordinates, ["pelvis_tx"], value, t0)
    loads = trial.external_loads
    points = [f.point_identifier + "x" for f in loads.forces if f.specifies_point]
    if any(f.point_expressed_in_body != "ground" for f in loads.forces if f.specifies_point):
        raise DataError(f"{trial.name}: points expressed in a body cannot be shifted")
    data = _shift(loads.data, points, value, t0)
    shifted_loads = ExternalLoads(loads.forces, data, loads.source)
    metadata = {**trial.metadata, "overground": {"belt_speed": value, "t0": t0}}
    result = replace(trial, coordinates=coordinates, external_loads=shifted_loads,
                     metadata=metadata)
    shifted_markers = None
    if markers is not None:
        columns = marker_x_columns or [c for c in markers.columns
                                       if str(c).endswith(("_x", "_X"))]
        shifted_markers = _shift(markers, columns, value, t0)
    return result, shifted_markers, value
