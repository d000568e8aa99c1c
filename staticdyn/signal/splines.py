"""``GCVSplineSet`` with error variance 0: the natural interpolating splines OpenSim fits."""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from staticdyn.errors import DataError
from staticdyn.signal.gcvspl import Gcvspl
from staticdyn.signal.samples import _as_2d, _check_time


class CoordinateSpline:
    """``GCVSplineSet(degree, storage)`` with error variance 0, one spline per column.

    GCVSPL with variance 0 yields (up to a tiny smoothing) the natural interpolating spline of
    odd ``degree = 2 h - 1``: knots at every sample, derivatives of order ``h .. 2h - 2`` zero
    at both ends.  Outside ``[time[0], time[-1])`` it continues as ``splder`` does, by the
    polynomial of degree ``h - 1`` through the end value and its first ``h - 1`` derivatives.

    ``exact=False`` (default) fits that interpolating spline with
    ``scipy.interpolate.make_interp_spline``.  OpenSim's smoothing parameter is not 0 but
    where GCVSPL's search stops in rounding noise (``p * el`` ~ 1e-14 .. 1e-13); the difference
    is ~1e-15 relative on values, ~1e-9 on 1st and ~1e-8 on 2nd derivatives (relative to the
    column's largest magnitude).  ``exact=True`` runs a bit-exact port of Simbody's
    ``gcvspl.cpp`` / ``splder`` instead (identical numbers to OpenSim, far slower: a Python
    loop per sample; timings in ``benchmarks/README.md``).

    Parameters
    ----------
    time : (n,) s, strictly increasing, n >= degree + 1.
    values : (n,) or (n, m) samples.
    degree : 1, 3, 5 or 7 (OpenSim's coordinates use 5, ExternalForce uses 3).
    exact : use the GCVSPL port.
    """

    def __init__(self, time: np.ndarray, values: np.ndarray, degree: int = 5, *,
                 exact: bool = False):
        t = _check_time(time)
        y, one_d = _as_2d(values, t.size)
        if degree not in (1, 3, 5, 7):
            raise DataError(f"CoordinateSpline: degree must be 1, 3, 5 or 7, got {degree}")
        if t.size < degree + 1:
            raise DataError(f"CoordinateSpline: a degree-{degree} GCVSpline needs at least "
                            f"{degree + 1} samples, got {t.size}")
        if np.any(np.diff(t) <= 0):
            raise DataError("CoordinateSpline: times must be strictly increasing")
        if not np.all(np.isfinite(y)):
            raise DataError("CoordinateSpline: values contain NaN or infinite entries")
        self.time = t
        self.degree = degree
        self.half_order = h = (degree + 1) // 2
        self.exact = exact
        self.n_columns = y.shape[1]
        self._one_d = one_d
        if exact:
            self._gcvspl = Gcvspl(t, y, degree)
            return
        natural = [(order, np.zeros(y.shape[1])) for order in range(h, 2 * h - 1)]
        self._bspline: BSpline = make_interp_spline(
            t, y, k=degree, bc_type=(natural, natural) if natural else None, axis=0)
        self._end_derivatives: list[np.ndarray] | None = None

    @property
    def _ends(self) -> list[np.ndarray]:
        """Derivatives 0 .. h-1 at both ends for GCVSPL's polynomial continuation (computed
        when first needed: most evaluations lie inside the data)."""
        if self._end_derivatives is None:
            self._end_derivatives = [
                np.stack([self._bspline(x_end, nu=d) for d in range(self.half_order)])
                for x_end in (self.time[0], self.time[-1])]
        return self._end_derivatives

    def _derivative_2d(self, tq: np.ndarray, order: int) -> np.ndarray:
        h = self.half_order
        if order >= 2 * h:
            return np.zeros((tq.size, self.n_columns))
        if self.exact:
            return self._gcvspl.evaluate(tq, order)
        out = np.asarray(self._bspline(tq, nu=order), dtype=float).reshape(
            tq.size, self.n_columns)
        for mask, x_end, end in ((tq < self.time[0], self.time[0], 0),
                                 (tq >= self.time[-1], self.time[-1], 1)):
            if not np.any(mask):
                continue
            derivs = self._ends[end]
            dx = (tq[mask] - x_end)[:, None]
            ext = np.zeros((int(mask.sum()), self.n_columns))
            for j in range(h - order):
                ext += derivs[order + j] * dx**j / math.factorial(j)
            out[mask] = ext
        return out

    def derivative(self, t: np.ndarray | float, order: int = 1) -> np.ndarray:
        """Derivative of the given order (0 = value) at times ``t``.

        Parameters
        ----------
        t : scalar or (k,) s.
        order : >= 0.

        Returns
        -------
        (k, m) array (or (k,) for 1-D input values; a scalar ``t`` drops the time axis), in
        value units per s**order.
        """
        if order < 0:
            raise DataError(f"CoordinateSpline.derivative: order must be >= 0, got {order}")
        t_arr = np.asarray(t, dtype=float)
        out = self._derivative_2d(np.atleast_1d(t_arr).ravel(), int(order))
        if self._one_d:
            out = out[:, 0]
        return out[0] if t_arr.ndim == 0 else out

    def value(self, t: np.ndarray | float) -> np.ndarray:
        """Spline values at ``t``; see :meth:`derivative`."""
        return self.derivative(t, 0)

    __call__ = value
