"""Comparison metrics of static and dynamic solutions (Anderson & Pandy 2001 §3).

Positions along the movement are percent of the gait cycle for a symmetric half cycle (columns
``*_pct``; the right leg's full cycle from the half cycle by :func:`right_leg_cycle`) or, with
``half_cycle=False``, the times of a measured trial (columns ``*_s``; each leg its own data).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from staticdyn.gait_data import DEFAULT_CONTACT_THRESHOLD, contact_transitions


def percent_cycle(time: np.ndarray, t0: float, half_cycle: float) -> np.ndarray:
    """% of the gait cycle: a symmetric half cycle spans 0–50 %."""
    return 50.0 * (np.asarray(time) - t0) / half_cycle


def _suffix(half_cycle: bool) -> str:
    return "pct" if half_cycle else "s"


def muscle_table(dynamic: pd.DataFrame, static: dict[str, pd.DataFrame],
                 f0: dict[str, float], percent: np.ndarray, *,
                 half_cycle: bool = True) -> pd.DataFrame:
    """Per muscle: RMS(F_static − F_dynamic)/F0, correlation, peaks (N) and their timing
    (``peak_time_<solution>_pct``, % cycle; ``_s``, s, with ``half_cycle=False``).

    All tables on the same frames (``percent``: % cycle, or the trial's times in s).
    """
    unit = _suffix(half_cycle)
    rows = {}
    for muscle in dynamic.columns:
        d = dynamic[muscle].to_numpy()
        row = {"peak_dynamic_n": float(d.max()),
               f"peak_time_dynamic_{unit}": float(percent[int(np.argmax(d))])}
        for label, table in static.items():
            s = table[muscle].to_numpy()
            row[f"rms_over_f0_{label}"] = float(np.sqrt(np.mean((s - d) ** 2)) / f0[muscle])
            if np.std(s) > 0 and np.std(d) > 0:
                row[f"correlation_{label}"] = float(np.corrcoef(s, d)[0, 1])
            else:
                row[f"correlation_{label}"] = float("nan")
            row[f"peak_{label}_n"] = float(s.max())
            row[f"peak_time_{label}_{unit}"] = float(percent[int(np.argmax(s))])
        rows[muscle] = row
    columns = ["rms_over_f0_ideal", "rms_over_f0_flv", "correlation_ideal", "correlation_flv",
               "peak_dynamic_n", "peak_ideal_n", "peak_flv_n", f"peak_time_dynamic_{unit}",
               f"peak_time_ideal_{unit}", f"peak_time_flv_{unit}"]
    table = pd.DataFrame.from_dict(rows, orient="index")
    return table[[c for c in columns if c in table.columns]]


def right_leg_cycle(table: pd.DataFrame, percent: np.ndarray) -> tuple[pd.DataFrame, np.ndarray]:
    """The right leg over the full gait cycle from a symmetric half cycle of both legs.

    ``table`` holds ``<name>_r`` and ``<name>_l`` columns over the half cycle (``percent`` 0 to
    50); the result holds the ``_r`` columns over 0-100 %: the right leg's own values, then the
    left leg's shifted by 50 % (the symmetry of the half cycle). Tables without pairs are
    returned as they are.
    """
    from staticdyn.gait.mirror import swap_sides

    right = [c for c in table.columns if str(c).endswith("_r")]
    left = [str(c)[:-2] + "_l" for c in right]
    if not right or not all(c in table.columns for c in left):
        return table, np.asarray(percent, dtype=float)
    values = np.vstack([table[right].to_numpy(), swap_sides(table)[right].to_numpy()[1:]])
    cycle = np.concatenate([percent, np.asarray(percent[1:], dtype=float) + 50.0])
    return pd.DataFrame(values, columns=right), cycle


def contact_table(contact: dict[str, pd.DataFrame], percent: np.ndarray, *,
                  half_cycle: bool = True) -> pd.DataFrame:
    """Per joint (hip, knee, ankle; both legs pooled): peaks (BW), RMS differences of the static
    solutions from the dynamic one (BW) and where the difference peaks: in the right leg's gait
    cycle (``largest_difference_pct``, %, 0-100, :func:`right_leg_cycle`), or, with
    ``half_cycle=False``, at which time of the trial, either leg (``largest_difference_s``)."""
    unit = _suffix(half_cycle)
    rows = {}
    for joint in ("hip", "knee", "ankle"):
        columns = [c for c in contact["dynamic"].columns if c.startswith(joint + "_")]
        if not columns:
            continue
        row = {}
        for label, table in contact.items():
            row[f"peak_{label}_bw"] = float(table[columns].to_numpy().max())
        worst = 0.0
        for label in ("ideal", "flv"):
            difference = contact[label][columns].to_numpy() - contact["dynamic"][columns]
            difference = np.asarray(difference)
            row[f"rms_{label}_bw"] = float(np.sqrt(np.mean(difference ** 2)))
            cycle, cycle_percent = right_leg_cycle(
                pd.DataFrame(np.abs(difference), columns=columns), percent) if half_cycle \
                else (pd.DataFrame(np.abs(difference)), np.asarray(percent, dtype=float))
            peak = cycle.to_numpy().max(axis=1)
            if peak.max() >= worst:
                worst = float(peak.max())
                row[f"largest_difference_{unit}"] = float(cycle_percent[int(np.argmax(peak))])
        rows[joint] = row
    return pd.DataFrame.from_dict(rows, orient="index")


def difference_curve(dynamic: pd.DataFrame, static: pd.DataFrame,
                     f0: dict[str, float]) -> np.ndarray:
    """Mean over muscles of |F_static − F_dynamic|/F0 at each frame."""
    scale = np.array([f0[m] for m in dynamic.columns])
    return np.mean(np.abs(static[dynamic.columns].to_numpy() - dynamic.to_numpy()) / scale,
                   axis=1)


def difference_windows(dynamic: pd.DataFrame, static: dict[str, pd.DataFrame],
                       f0: dict[str, float], percent: np.ndarray,
                       count: int = 2, *, half_cycle: bool = True) -> pd.DataFrame:
    """The ``count`` stretches of the right leg's gait cycle (%, 0-100, from the symmetric half
    cycle by :func:`right_leg_cycle`; ``start_pct``, ``end_pct``) — or, with
    ``half_cycle=False``, of the trial's time (s; ``start_s``, ``end_s``; the mean over all
    muscles) — where static and dynamic forces differ most: contiguous frames where the mean
    |ΔF|/F0 (both static solutions averaged) exceeds its 75th percentile, ranked by their mean
    difference."""
    unit = _suffix(half_cycle)

    def along(table: pd.DataFrame) -> tuple[pd.DataFrame, np.ndarray]:
        if half_cycle:
            return right_leg_cycle(table, percent)
        return table, np.asarray(percent, dtype=float)

    dynamic_cycle, cycle_percent = along(dynamic)
    curve = np.mean([difference_curve(dynamic_cycle, along(table[dynamic.columns])[0], f0)
                     for table in static.values()], axis=0)
    percent = cycle_percent
    above = curve > np.percentile(curve, 75)
    windows = []
    start = None
    for i, flag in enumerate(np.append(above, False)):
        if flag and start is None:
            start = i
        elif not flag and start is not None:
            windows.append((start, i - 1))
            start = None
    rows = []
    for first, last in windows:
        rows.append({f"start_{unit}": float(percent[first]),
                     f"end_{unit}": float(percent[last]),
                     "mean_abs_difference_over_f0": float(curve[first:last + 1].mean())})
    rows.sort(key=lambda r: -r["mean_abs_difference_over_f0"])
    table = pd.DataFrame(rows[:count])
    if table.empty:
        return pd.DataFrame(columns=[f"start_{unit}", f"end_{unit}",
                                     "mean_abs_difference_over_f0"])
    table.index = [f"window {i + 1}" for i in range(len(table))]
    return table


def gait_events(vertical_grf: pd.DataFrame, percent: np.ndarray,
                threshold: float = DEFAULT_CONTACT_THRESHOLD) -> dict[str, float]:
    """Heel strike and toe off (% cycle) from the vertical ground reaction of each foot (N):
    the first frames where it rises above / falls below ``threshold``
    (:func:`staticdyn.gait_data.contact_transitions`); a right foot loaded at the first frame
    strikes there."""
    events = {}
    for side in ("right", "left"):
        vertical = vertical_grf[side].to_numpy()
        rises, falls = contact_transitions(vertical, threshold)
        if vertical[0] > threshold and side == "right":
            events["heel_strike_right_pct"] = float(percent[0])
        if rises.size:
            events[f"heel_strike_{side}_pct"] = float(percent[rises[0]])
        if falls.size:
            events[f"toe_off_{side}_pct"] = float(percent[falls[0]])
    return events
