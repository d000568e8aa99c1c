"""OpenSim's padding and low-pass filter: ``Storage::pad``, ``Signal::LowpassIIR`` and
``Storage::lowpassIIR`` (which resamples a non-uniform storage first).

The filter's recursion runs as ``scipy.signal.lfilter`` computes it (its transposed direct
form II, operation for operation, so the numbers are SciPy's bit for bit), evaluated by a
CasADi map over chunks of samples (:func:`_lfilter`): importing ``scipy.signal`` takes longer
than a whole static optimization of a trial (it parses hundreds of docstrings at import).
"""

from __future__ import annotations

import functools
import math
import warnings

import casadi
import numpy as np

from staticdyn.errors import DataError
from staticdyn.signal.samples import SIMTK_EPS, _as_2d, _check_time
from staticdyn.signal.splines import CoordinateSpline

# Storage::MAX_RESAMPLE_SIZE.
MAX_RESAMPLE_SIZE = 100_000


def _pad_once(signal: np.ndarray, pad: int) -> np.ndarray:
    """``Signal::Pad`` for ``0 < pad < len(signal)`` along axis 0."""
    size = signal.shape[0]
    head = 2.0 * signal[0] - signal[np.arange(pad, 0, -1)]
    tail = 2.0 * signal[-1] - signal[np.arange(size - 2, size - 2 - pad, -1)]
    return np.concatenate([head, signal, tail], axis=0)


def _pad_signal(signal: np.ndarray, pad: int) -> np.ndarray:
    """``Signal::Pad(int, Array<double>&)``, including its repeated padding when ``pad >= n``."""
    if pad <= 0:
        return signal
    size = signal.shape[0]
    new_size = size + 2 * pad
    if pad >= size:
        step = size - 1
        while size < new_size:
            if step <= 0:
                raise DataError("opensim_pad: cannot pad a single sample")
            signal = _pad_once(signal, step)
            size = signal.shape[0]
            step = (new_size - size) // 2
            if step >= size:
                step = size - 1
        return signal
    return _pad_once(signal, pad)


def opensim_pad(time: np.ndarray, values: np.ndarray,
                pad_size: int) -> tuple[np.ndarray, np.ndarray]:
    """``Storage::pad``: prepend and append ``pad_size`` reflected-and-negated samples.

    Each column, time included, gets ``2 y[0] - y[k]`` (k = pad_size .. 1) before and
    ``2 y[-1] - y[-1-k]`` (k = 1 .. pad_size) after, which keeps value and slope at both ends.

    Parameters
    ----------
    time : (n,) s
    values : (n,) or (n, m)
    pad_size : number of samples added at each end (OpenSim's tools use ``n // 2``).

    Returns
    -------
    time : (n + 2 pad_size,) s
    values : (n + 2 pad_size,) or (n + 2 pad_size, m)
    """
    t = _check_time(time)
    y, one_d = _as_2d(values, t.size)
    t_pad = _pad_signal(t, int(pad_size))
    y_pad = _pad_signal(y, int(pad_size))
    return t_pad, (y_pad[:, 0] if one_d else y_pad)


def _butterworth3_coefficients(dt: float, cutoff_frequency: float) -> tuple[np.ndarray, ...]:
    """Numerator ``a`` and denominator ``b`` of ``Signal::LowpassIIR`` (its own names)."""
    fs = 1.0 / dt
    fc = float(cutoff_frequency)
    if fc >= 0.5 * fs:
        fc = 0.49 * fs
        warnings.warn("Cutoff frequency should be less than half sample frequency; using "
                      f"0.49*(sample frequency) = {fc}", RuntimeWarning, stacklevel=3)
    wc = 2.0 * math.pi * fc
    wa = math.tan(wc * dt / 2.0)
    wa2 = wa * wa
    wa3 = wa * wa * wa
    denom = (wa + 1) * (wa * wa + wa + 1.0)
    a = np.array([wa3 / denom, 3 * wa3 / denom, 3 * wa3 / denom, wa3 / denom])
    b = np.array([1.0,
                  (3 * wa3 + 2 * wa2 - 2 * wa - 3) / denom,
                  (3 * wa3 - 2 * wa2 - 2 * wa + 3) / denom,
                  (wa - 1) * (wa2 - wa + 1) / denom])
    return a, b


def _iir_pass(a: np.ndarray, b: np.ndarray, x: np.ndarray, exact: bool) -> np.ndarray:
    """One pass of ``Signal::LowpassIIR``: ``y[:3] = x[:3]``, the recursion from sample 3 on.

    ``exact=False``: ``scipy.signal.lfilter``'s recursion (:func:`_lfilter`) started from that
    history (``lfiltic``), equal to rounding.  ``exact=True``: the direct-form recursion
    evaluated term by term in OpenSim's order (bit-identical, a Python loop over samples).
    """
    y = np.empty_like(x)
    y[:3] = x[:3]
    if exact:
        # sigf[i] = a0 s[i] + a1 s[i-1] + a2 s[i-2] + a3 s[i-3] - b1 f[i-1] - b2 f[i-2] - b3 f[i-3]
        forcing = a[0] * x[3:] + a[1] * x[2:-1] + a[2] * x[1:-2] + a[3] * x[:-3]
        for i in range(3, x.shape[0]):
            y[i] = forcing[i - 3] - b[1] * y[i - 1] - b[2] * y[i - 2] - b[3] * y[i - 3]
        return y
    zi = _initial_state(a, b, y[2::-1], x[2::-1])
    y[3:] = _lfilter(a, b, x[3:], zi)
    return y


#: Samples per call of the mapped recursion (:func:`_lfilter`).
_CHUNK = 64


@functools.lru_cache(maxsize=64)
def _recursion(n_columns: int) -> casadi.Function:
    """``_CHUNK`` steps of ``lfilter``'s 3rd-order recursion on ``n_columns`` signals at once
    (``Function.mapaccum``): (state (3, m), x (1, m _CHUNK), coefficients (7, _CHUNK)) →
    (states after each step (3, m _CHUNK), y (1, m _CHUNK))."""
    state = casadi.SX.sym("state", 3, n_columns)
    x = casadi.SX.sym("x", 1, n_columns)
    c = casadi.SX.sym("c", 7)
    b0, b1, b2, b3, a1, a2, a3 = (c[i] for i in range(7))
    # scipy/signal/_lfilter.c (DOUBLE_filt) with a[0] = 1: the same expressions, in order
    y = state[0, :] + b0 * x
    following = casadi.vertcat(state[1, :] + x * b1 - y * a1, state[2, :] + x * b2 - y * a2,
                               x * b3 - y * a3)
    step = casadi.Function("iir_step", [state, x, c], [following, y])
    return step.mapaccum("iir", _CHUNK).expand()


def _lfilter(numerator: np.ndarray, denominator: np.ndarray, x: np.ndarray,
             state: np.ndarray) -> np.ndarray:
    """``scipy.signal.lfilter(numerator, denominator, x, axis=0, zi=state)[0]`` for the
    3rd-order filters here (``denominator[0]`` = 1): x (n, m), state (3, m) → (n, m)."""
    n, m = x.shape
    out = np.empty((n, m))
    if n == 0 or m == 0:
        return out
    recursion = _recursion(m)
    current = np.ascontiguousarray(state.T)  # (m, 3): the (3, m) state column by column
    samples = np.zeros((_CHUNK, m))
    coefficients = np.ascontiguousarray(np.tile(
        np.concatenate([numerator[:4], denominator[1:4]]), (_CHUNK, 1)))
    states = np.empty((_CHUNK, m, 3))
    outputs = np.empty((_CHUNK, m))
    buffer, run = recursion.buffer()
    for i, array in enumerate((current, samples, coefficients)):
        buffer.set_arg(i, memoryview(array))
    buffer.set_res(0, memoryview(states))
    buffer.set_res(1, memoryview(outputs))
    for start in range(0, n, _CHUNK):
        count = min(_CHUNK, n - start)
        samples[:count] = x[start:start + count]
        samples[count:] = 0.0
        run()
        out[start:start + count] = outputs[:count]
        current[:] = states[count - 1]
    return out


def _initial_state(numerator: np.ndarray, denominator: np.ndarray, outputs: np.ndarray,
                   inputs: np.ndarray) -> np.ndarray:
    """``scipy.signal.lfiltic(numerator, denominator, y, x)`` for every column at once.

    ``outputs``, ``inputs`` : (3, m) past outputs and inputs, newest first. Returns the (3, m)
    state of ``lfilter``'s transposed direct form. Same arithmetic as ``lfiltic`` column by
    column (each sum over one contiguous row, in its order; ``denominator[0]`` is 1), without
    its per-call overhead.
    """
    past_outputs = np.ascontiguousarray(outputs.T)
    past_inputs = np.ascontiguousarray(inputs.T)
    m_order, n_order = numerator.size - 1, denominator.size - 1
    state = np.zeros((max(m_order, n_order), past_outputs.shape[0]))
    for m in range(m_order):
        state[m] = np.sum(numerator[m + 1:] * past_inputs[:, :m_order - m], axis=1)
    for m in range(n_order):
        state[m] -= np.sum(denominator[m + 1:] * past_outputs[:, :n_order - m], axis=1)
    return state


def lowpass_iir(values: np.ndarray, dt: float, cutoff_frequency: float, *,
                exact: bool = False) -> np.ndarray:
    """``Signal::LowpassIIR``: zero-phase 3rd-order Butterworth low-pass of uniform samples.

    Forward pass, reversal, second pass, reversal; each pass starts its recursion at sample 3
    with the first three outputs equal to the inputs (OpenSim's own initial conditions, not
    ``scipy.signal.filtfilt``'s).

    Parameters
    ----------
    values : (n,) or (n, m) samples, n >= 4.
    dt : sample interval, s.
    cutoff_frequency : Hz; clamped to 0.49 / dt (with a warning) when >= 0.5 / dt.
    exact : evaluate the recursion term by term as OpenSim does (bit-identical) instead of
        with ``scipy.signal.lfilter`` (equal to ~1e-15).

    Returns
    -------
    (n,) or (n, m) filtered samples.
    """
    arr = np.asarray(values, dtype=float)
    y, one_d = _as_2d(arr, arr.shape[0] if arr.ndim else 0)
    if y.shape[0] < 4:
        raise DataError(f"lowpass_iir: needs at least 4 samples, got {y.shape[0]}")
    if not dt > 0:
        raise DataError(f"lowpass_iir: the sample interval must be positive, got {dt}")
    a, b = _butterworth3_coefficients(float(dt), cutoff_frequency)
    forward = _iir_pass(a, b, y, exact)
    backward = _iir_pass(a, b, forward[::-1].copy(), exact)
    out = backward[::-1].copy()
    return out[:, 0] if one_d else out


def _resample(time: np.ndarray, values: np.ndarray, dt: float, degree: int = 5,
              exact: bool = False) -> tuple[np.ndarray, np.ndarray, float]:
    """``Storage::resample(dt, degree)``: GCVSplineSet values on ``t0, t0 + dt, ...``.

    The grid is accumulated (``x += dt``) while ``x <= t[-1]``, as in
    ``GCVSplineSet::constructStorage``; ``dt`` is enlarged when the range would need more than
    ``MAX_RESAMPLE_SIZE`` steps.
    """
    if time.size <= 1:
        return time, values, dt
    if (time[-1] - time[0]) / dt > MAX_RESAMPLE_SIZE:
        dt = (time[-1] - time[0]) / MAX_RESAMPLE_SIZE
    spline = CoordinateSpline(time, values, degree=degree, exact=exact)
    grid = []
    x = float(time[0])
    t_max = float(time[-1])
    while x <= t_max:
        grid.append(x)
        x += dt
    new_time = np.array(grid)
    return new_time, spline.value(new_time), dt


def opensim_lowpass(time: np.ndarray, values: np.ndarray, cutoff_frequency: float, *,
                    exact: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``Storage::pad(n // 2)`` followed by ``Storage::lowpassIIR(cutoff_frequency)``.

    This is what InverseDynamicsTool and AnalyzeTool do to the coordinates when a low-pass
    cut-off frequency is given.  The padded frames stay in the result, and when the input time
    step is not uniform to machine epsilon the padded signal is first resampled (quintic natural
    interpolating spline) on a grid of the smallest time step starting at the first padded time,
    so the returned times generally differ from the input times.

    Parameters
    ----------
    time : (n,) s, strictly increasing.
    values : (n,) or (n, m), any units (OpenSim filters degrees; the filter is linear).
    cutoff_frequency : Hz.
    exact : bit-exact ports of the recursion and of GCVSPL instead of SciPy (see
        :class:`CoordinateSpline`).

    Returns
    -------
    time : (n_out,) s, the padded (and possibly resampled) times.
    values : (n_out,) or (n_out, m) filtered values at those times.
    """
    t = _check_time(time)
    y, one_d = _as_2d(values, t.size)
    t_pad, y_pad = opensim_pad(t, y, t.size // 2)
    size = t_pad.size
    if size < 2:
        raise DataError("opensim_lowpass: needs at least 2 frames")
    dt_min = float(np.min(np.diff(t_pad)))
    avg_dt = (t_pad[-1] - t_pad[0]) / (size - 1)
    if dt_min < SIMTK_EPS:
        raise DataError("opensim_lowpass: times are not strictly increasing; the storage "
                        "cannot be resampled (Storage.lowpassIIR)")
    if (avg_dt - dt_min) > SIMTK_EPS:
        t_pad, y_pad, dt_min = _resample(t_pad, y_pad, dt_min, degree=5, exact=exact)
    if t_pad.size < 4:
        # Storage::lowpassIIR logs "too few data points to filter" and leaves the data as is.
        warnings.warn("opensim_lowpass: too few data points to filter", RuntimeWarning,
                      stacklevel=2)
        filtered = y_pad
    else:
        filtered = lowpass_iir(y_pad, dt_min, cutoff_frequency, exact=exact)
    return t_pad, (filtered[:, 0] if one_d else filtered)
