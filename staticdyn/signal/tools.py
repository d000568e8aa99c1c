"""What OpenSim's tools do to a ``.mot`` and to ground-reaction data, step for step.

:func:`process_coordinates` is the InverseDynamicsTool / AnalyzeTool pipeline (pad, filter,
spline, frames, derivatives); :func:`interpolate_external_loads` is ``ExternalForce``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from staticdyn.errors import DataError
from staticdyn.signal.filters import opensim_lowpass
from staticdyn.signal.samples import _as_2d, _check_time
from staticdyn.signal.splines import CoordinateSpline

# PiecewiseLinearFunction's TINY_NUMBER guard on zero-width intervals.
_TINY_NUMBER = 1.0e-10


def _find_index(time: np.ndarray, t: float) -> int:
    """``Storage::findIndex``: the last frame with ``time <= t`` (0 if none)."""
    return max(int(np.searchsorted(time, t, side="right")) - 1, 0)


def select_frames(time: np.ndarray, start: float, end: float) -> np.ndarray:
    """Indices of the frames InverseDynamicsTool (and AnalyzeTool) report for ``[start, end]``.

    ``start``/``end`` are clamped to the storage's first/last time, then both are mapped with
    ``Storage::findIndex`` (the last frame at or before the time); every frame in between is
    taken, both ends included.  A start between two frames therefore begins one frame early.

    Parameters
    ----------
    time : (n,) s, the processed (padded / resampled) storage times.
    start, end : s.

    Returns
    -------
    (k,) int indices into ``time``.
    """
    t = _check_time(time)
    start_time = max(float(t[0]), float(start))
    final_time = min(float(t[-1]), float(end))
    i0 = _find_index(t, start_time)
    i1 = _find_index(t, final_time)
    return np.arange(i0, i1 + 1)


def process_coordinates(
    time: np.ndarray,
    values: np.ndarray,
    cutoff_frequency: float | None,
    start: float = -math.inf,
    end: float = math.inf,
    *,
    tool: Literal["inverse_dynamics", "analyze"] = "inverse_dynamics",
    column_scale: np.ndarray | float | None = None,
    exact: bool = False,
    times: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Frames, q, qdot and qddot exactly as OpenSim's tools derive them from a ``.mot``.

    ``tool="inverse_dynamics"`` (InverseDynamicsTool): q, qdot, qddot are the value and the
    1st and 2nd derivatives of the quintic GCVSpline of the (filtered) coordinates.

    ``tool="analyze"`` (AnalyzeTool: StaticOptimization, MuscleAnalysis, JointReaction):
    q are the stored samples, qdot the q spline's 1st derivative at the storage frames (the
    speeds of the states storage) and qddot the 1st derivative of a quintic GCVSpline of those
    speed samples over the whole (padded) storage, the acceleration StaticOptimization
    constrains to.  The two qddot are not the same numbers: on 60 Hz data filtered at 6 Hz
    they differ by ~3e-4 of their range, on unfiltered noisy data by as much as their range.

    The default range ``(-inf, inf)`` reports every storage frame, padded ones included, as
    InverseDynamicsTool does for a time range wider than the data.

    Parameters
    ----------
    time : (n,) s, the .mot times.
    values : (n,) or (n, m) coordinates as in the file (degrees or m).
    cutoff_frequency : Hz, or None / negative for no filtering (no padding, no resampling).
    start, end : s, the tool's time range (``initial_time`` / ``final_time``).
    tool : "inverse_dynamics" or "analyze".
    column_scale : scalar or (m,) factors applied after filtering and before the spline, as
        OpenSim's ``convertDegreesToRadians`` does (``pi / 180`` for rotational coordinates,
        1 for translational); None keeps the file's units.
    exact : bit-exact ports of OpenSim's recursion and GCVSPL (identical numbers, slower)
        instead of SciPy (1st / 2nd derivatives within ~1e-9 / ~1e-8 relative).
    times : (k,) s, with ``tool="inverse_dynamics"`` only: evaluate the quintic spline (value,
        1st and 2nd derivative) at these times instead of the storage frames (e.g. the
        collocation points of a dynamic optimization); ``start`` and ``end`` are then unused.

    Returns
    -------
    time_out : (k,) s, the reported frames (storage times after padding / resampling).
    q : (k,) or (k, m) in the (scaled) units of ``values``.
    qdot : same shape, per s.
    qddot : same shape, per s**2.
    """
    if tool not in ("inverse_dynamics", "analyze"):
        raise DataError(f"process_coordinates: tool must be 'inverse_dynamics' or 'analyze', "
                        f"got {tool!r}")
    t = _check_time(time)
    y, one_d = _as_2d(values, t.size)
    if np.any(np.diff(t) <= 0):
        raise DataError("process_coordinates: times must be strictly increasing")
    if cutoff_frequency is not None and cutoff_frequency >= 0:
        t_proc, y_proc = opensim_lowpass(t, y, float(cutoff_frequency), exact=exact)
    else:
        t_proc, y_proc = t, y
    if column_scale is not None:
        scale = np.broadcast_to(np.asarray(column_scale, dtype=float), (y_proc.shape[1],))
        y_proc = y_proc * scale
    q_spline = CoordinateSpline(t_proc, y_proc, degree=5, exact=exact)
    if times is not None:
        if tool != "inverse_dynamics":
            raise DataError("process_coordinates: times= needs tool='inverse_dynamics'")
        t_out = np.asarray(times, dtype=float).reshape(-1)
        q, qdot, qddot = (q_spline.value(t_out), q_spline.derivative(t_out, 1),
                          q_spline.derivative(t_out, 2))
        if one_d:
            q, qdot, qddot = q[:, 0], qdot[:, 0], qddot[:, 0]
        return t_out, q, qdot, qddot
    frames = select_frames(t_proc, start, end)
    t_out = t_proc[frames]
    if tool == "inverse_dynamics":
        q = q_spline.value(t_out)
        qdot = q_spline.derivative(t_out, 1)
        qddot = q_spline.derivative(t_out, 2)
    else:
        speeds = q_spline.derivative(t_proc, 1)
        u_spline = CoordinateSpline(t_proc, speeds, degree=5, exact=exact)
        q = y_proc[frames]
        qdot = speeds[frames]
        qddot = u_spline.derivative(t_out, 1)
    if one_d:
        q, qdot, qddot = q[:, 0], qdot[:, 0], qddot[:, 0]
    return t_out, q, qdot, qddot



def _piecewise_linear(x: np.ndarray, y: np.ndarray, tq: np.ndarray) -> np.ndarray:
    """``PiecewiseLinearFunction::calcValue``: linear, continued by the end slopes."""
    slopes = np.diff(y, axis=0) / np.maximum(_TINY_NUMBER, np.diff(x))[:, None]
    k = np.clip(np.searchsorted(x, tq, side="right") - 1, 0, x.size - 2)
    below = tq < x[0]
    above = tq > x[-1]
    out = y[k] + (tq - x[k])[:, None] * slopes[k]
    out[below] = y[0] + (tq[below] - x[0])[:, None] * slopes[0]
    out[above] = y[-1] + (tq[above] - x[-1])[:, None] * slopes[-1]
    return out


def interpolate_external_loads(data_time: np.ndarray, data_values: np.ndarray,
                               times: np.ndarray | float, *, exact: bool = False) -> np.ndarray:
    """Ground-reaction data at ``times`` as ``ExternalForce`` evaluates them.

    ``ExternalForce::extendConnectToModel``: per component a ``GCVSpline(3, ...)`` (natural
    interpolating cubic spline, continued linearly outside the data) for 4 or more rows, a
    ``PiecewiseLinearFunction`` for 2-3 rows, a ``Constant`` for 1 row; evaluated by
    ``getForceAtTime`` / ``getPointAtTime`` / ``getTorqueAtTime``.  Force, point and torque
    columns are all treated alike, so pass any set of columns.

    Parameters
    ----------
    data_time : (n,) s, the data file's times.
    data_values : (n,) or (n, m) e.g. N, m, N m.
    times : scalar or (k,) s.
    exact : use the GCVSPL port (see :class:`CoordinateSpline`); the SciPy spline already
        agrees to ~1e-15 here.

    Returns
    -------
    (k, m) (or (k,) for 1-D data; a scalar time drops the time axis).
    """
    t = _check_time(data_time, "data_time")
    y, one_d = _as_2d(data_values, t.size, "data_values")
    tq_arr = np.asarray(times, dtype=float)
    scalar = tq_arr.ndim == 0
    tq = np.atleast_1d(tq_arr)
    if t.size == 1:
        out = np.repeat(y[:1], tq.size, axis=0)
    elif t.size <= 3:
        out = _piecewise_linear(t, y, tq)
    else:
        spline = CoordinateSpline(t, y, degree=3, exact=exact)
        out = np.asarray(spline.value(tq)).reshape(tq.size, -1)
    if one_d:
        out = out[:, 0]
    return out[0] if scalar else out
