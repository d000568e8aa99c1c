"""Where along the movement the comparison's values lie: the horizontal axis of its figures and
the positions in its tables (:class:`Timeline`).

Two kinds:

* ``gait_cycle`` — the predictive problems solve a symmetric half gait cycle; the report shows
  the right leg over the full cycle, 0–100 % (right heel strike to right heel strike): the half
  cycle, then the half cycle with right and left swapped (what
  :func:`staticdyn.gait.outputs.full_cycle` does), shifted by 50 % (:func:`full_stride`). Gait
  events HS heel strike, OTO opposite toe off, OHS opposite heel strike, TO toe off (A&P's).
* ``trial`` — a measured trial (``staticdyn report --coordinates``) over its own time, s: each
  leg is its own data (nothing is mirrored), and the gait events of both feet come from the
  force plates (RHS / RTO right heel strike / toe off, LHS / LTO the left's;
  :func:`trial_events`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from staticdyn.compare import metrics
from staticdyn.gait.mirror import Mirror, swap_sides

if TYPE_CHECKING:
    from staticdyn.compare.inputs import ComparisonInputs

EVENT_KEYS = {"heel_strike_right_pct": "HS", "toe_off_left_pct": "OTO",
              "heel_strike_left_pct": "OHS", "toe_off_right_pct": "TO"}
"""Keys of ``ComparisonInputs.events`` and A&P's labels for them (right leg)."""

EVENT_NAMES = {"HS": "heel strike", "OTO": "opposite toe off", "OHS": "opposite heel strike",
               "TO": "toe off"}

TRIAL_EVENT_LABELS = {"heel_strike_right": "RHS", "toe_off_right": "RTO",
                      "heel_strike_left": "LHS", "toe_off_left": "LTO"}
"""A measured trial's events (``ComparisonInputs.events`` keys ``<event>[_<k>]_s``, k ≥ 2 for
the k-th occurrence) and their labels."""

TRIAL_EVENT_NAMES = {"RHS": "right heel strike", "RTO": "right toe off",
                     "LHS": "left heel strike", "LTO": "left toe off"}


# --------------------------------------------------------------------------------------------
# the half gait cycle


@dataclass(frozen=True)
class CycleClock:
    """Maps solution time onto percent of the gait cycle.

    Attributes
    ----------
    start : float
        Time of the first node of the half cycle (s), right heel strike.
    half_duration : float
        Duration of the half cycle (s); the full stride lasts twice as long.
    """

    start: float
    half_duration: float

    def percent(self, time: Sequence[float] | np.ndarray | pd.Index) -> np.ndarray:
        """``100 (t − t0) / (2 · half_duration)``: a half cycle spans 0–50 %."""
        return 100.0 * (np.asarray(time, dtype=float) - self.start) / (2.0 * self.half_duration)


def cycle_clock(dynamic: pd.DataFrame) -> CycleClock:
    """The clock of a half-cycle solution: its first node is 0 %, its last 50 %."""
    time = dynamic.index.to_numpy(dtype=float)
    if len(time) < 2 or not time[-1] > time[0]:
        raise ValueError("the dynamic solution needs at least two nodes with increasing time")
    return CycleClock(start=float(time[0]), half_duration=float(time[-1] - time[0]))


def full_stride(table: pd.DataFrame, clock: CycleClock, mirror: Mirror | None = None
                ) -> pd.DataFrame:
    """A half-cycle table over the full stride, indexed by percent gait cycle.

    The first half is ``table`` at ``clock.percent(time)``; the second half is ``table`` with
    right and left columns swapped at ``percent + 50`` (a column without a mirror is repeated;
    with a sign-aware ``mirror``, as :func:`staticdyn.gait.mirror.swap_sides`).
    A second-half row that coincides with the last first-half row (the symmetric end node) is
    dropped.
    """
    percent = clock.percent(table.index)
    first = table.copy()
    first.index = pd.Index(percent, name="percent_gait_cycle")
    second = swap_sides(table, mirror)
    second.index = pd.Index(percent + 50.0, name="percent_gait_cycle")
    second = second[second.index > first.index.max() + 1e-9]
    return pd.concat([first, second])


def right_leg_muscles(names: Sequence[str]) -> list[str]:
    """The right-side names (``_r``) in order, or all names when none is right-sided."""
    right = [n for n in names if str(n).endswith("_r")]
    return right or list(names)


def gait_events(inputs: ComparisonInputs) -> dict[str, float]:
    """Right-leg gait events over the full cycle (label → % cycle), HS at 0 and 100 %.

    Taken from ``inputs.events`` (:data:`EVENT_KEYS`); a missing toe off of the right leg is the
    left leg's plus 50 % (symmetry). Events still missing come from the half cycle's vertical
    ground reactions (:func:`staticdyn.compare.metrics.gait_events`): OTO the left toe off, TO
    50 % after it, OHS the left heel strike after OTO (else 50 %, the half cycle's end), HS 0 %.
    """
    events = {label: float(inputs.events[key]) for key, label in EVENT_KEYS.items()
              if key in inputs.events and inputs.events[key] is not None
              and np.isfinite(inputs.events[key])}
    if "TO" not in events and "OTO" in events:
        events["TO"] = events["OTO"] + 50.0
    if len(events) < len(EVENT_KEYS) and inputs.vertical_grf is not None:
        clock = cycle_clock(inputs.dynamic_muscle_forces)
        measured = metrics.gait_events(inputs.vertical_grf,
                                       clock.percent(inputs.vertical_grf.index))
        found: dict[str, float] = {"HS": 0.0, "OHS": 50.0}
        if "toe_off_left_pct" in measured:
            found["OTO"] = measured["toe_off_left_pct"]
            found["TO"] = found["OTO"] + 50.0
            if measured.get("heel_strike_left_pct", -math.inf) > found["OTO"]:
                found["OHS"] = measured["heel_strike_left_pct"]
        for label, value in found.items():
            events.setdefault(label, value)
    events.setdefault("HS", 0.0)
    return dict(sorted(events.items(), key=lambda item: item[1]))


# --------------------------------------------------------------------------------------------
# a measured trial


def trial_events(loads, start: float, end: float) -> dict[str, float]:
    """Heel strikes and toe offs of both feet within ``[start, end]`` s, from the force plates
    (:func:`staticdyn.gait_data.gait_events`: 20 N threshold), as ``ComparisonInputs.events``
    of a measured trial: ``heel_strike_right_s``, ``toe_off_left_s``, ..., a second occurrence
    ``heel_strike_right_2_s``; sorted by time. Empty when the loads have no force per foot
    (applied to ``*_r`` / ``*_l`` bodies)."""
    from staticdyn.errors import DataError
    from staticdyn.gait_data import gait_events as plate_events

    try:
        events = plate_events(loads)
    except DataError:
        return {}
    found = {}
    for kind, by_side in (("heel_strike", events.strikes), ("toe_off", events.offs)):
        for side in ("right", "left"):
            inside = [t for t in by_side[side] if start <= t <= end]
            for k, t in enumerate(inside, start=1):
                found[f"{kind}_{side}{'' if k == 1 else f'_{k}'}_s"] = float(t)
    return dict(sorted(found.items(), key=lambda item: item[1]))


def _trial_label(key: str) -> str:
    base = key[:-2]  # "_s"
    for event, label in TRIAL_EVENT_LABELS.items():
        if base == event or base.startswith(event + "_"):
            return label
    return base


# --------------------------------------------------------------------------------------------
# the axis


@dataclass(frozen=True)
class Timeline:
    """The horizontal axis of a comparison.

    Attributes
    ----------
    kind : ``gait_cycle`` (% of the right leg's cycle, from a symmetric half cycle) or
        ``trial`` (s, a measured trial).
    events : ((label, position), ...) sorted by position, in the axis's unit.
    limits : (first, last) position drawn.
    clock : the half cycle's clock (``gait_cycle`` only).
    """

    kind: str
    events: tuple[tuple[str, float], ...]
    limits: tuple[float, float]
    clock: CycleClock | None = None

    @property
    def is_cycle(self) -> bool:
        """A half gait cycle shown as the right leg's full cycle."""
        return self.kind == "gait_cycle"

    @property
    def unit(self) -> str:
        return "%" if self.is_cycle else "s"

    @property
    def suffix(self) -> str:
        """The ending of the position columns of the tables (``peak_time_dynamic_pct``/``_s``)."""
        return "pct" if self.is_cycle else "s"

    @property
    def axis_label(self) -> str:
        return "gait cycle (%)" if self.is_cycle else "time (s)"

    @property
    def position_column(self) -> str:
        """The events table's column."""
        return "percent_gait_cycle" if self.is_cycle else "time_s"

    @property
    def legs(self) -> tuple[str, ...]:
        """The legs the figures draw: the right one over the cycle (whose second half is the
        left leg's half cycle), each leg of a trial."""
        return ("r",) if self.is_cycle else ("r", "l")

    @property
    def span(self) -> str:
        """What the axis covers, in words."""
        if self.is_cycle:
            return "full gait cycle"
        return f"{self.limits[0]:.2f}–{self.limits[1]:.2f} s"

    def over(self, table: pd.DataFrame) -> pd.DataFrame:
        """``table`` (time index, the solution's nodes or frames) on this axis: the full stride
        for the cycle (:func:`full_stride`), as it is for a trial."""
        if self.is_cycle:
            return full_stride(table, self.clock)
        return table

    def where(self, position: float) -> str:
        """A position in words: ``23 % of the cycle`` or ``0.73 s``."""
        if self.is_cycle:
            return f"{float(position):.0f} % of the cycle"
        return f"{float(position):.2f} s"

    def between(self, first: float, last: float) -> str:
        """A stretch in words: ``23–31 %`` or ``0.62–0.70 s``."""
        if self.is_cycle:
            return f"{float(first):.0f}–{float(last):.0f} %"
        return f"{float(first):.2f}–{float(last):.2f} s"

    def muscles(self, names: Sequence[str]) -> list[str]:
        """The muscles a mean over "every muscle" takes: the right leg's over the cycle (the
        mirrored half holds the left's), all of a trial's."""
        return right_leg_muscles(names) if self.is_cycle else list(names)

    def drawn_events(self) -> list[tuple[str, float]]:
        """The events drawn as lines: those of :attr:`events`, and for the cycle the closing
        heel strike at 100 %."""
        return list(self.events) + ([("HS", 100.0)] if self.is_cycle else [])

    def footnote(self) -> str:
        """The events in words, under the figures' legend."""
        if self.is_cycle:
            names = ", ".join(f"{label} {EVENT_NAMES[label]} ({value:.0f} %)"
                              for label, value in self.events if label in EVENT_NAMES)
            return f"Right leg; gait events: {names}."
        if not self.events:
            return "No gait events (the ground reactions have no force per foot)."
        names = ", ".join(f"{label} {TRIAL_EVENT_NAMES.get(label, label)} ({value:.2f} s)"
                          for label, value in self.events)
        return f"Gait events from the force plates: {names}."


def cycle_timeline(inputs: ComparisonInputs) -> Timeline:
    """The ``gait_cycle`` timeline of a half-cycle comparison (:func:`gait_events`)."""
    return Timeline("gait_cycle", tuple(gait_events(inputs).items()), (0.0, 100.0),
                    cycle_clock(inputs.dynamic_muscle_forces))


def trial_timeline(time: np.ndarray, events: dict[str, float]) -> Timeline:
    """The ``trial`` timeline over ``time`` (s, the solutions' instants) with the events of
    :func:`trial_events`."""
    time = np.asarray(time, dtype=float)
    if len(time) < 2 or not time[-1] > time[0]:
        raise ValueError("a trial needs at least two instants with increasing time")
    return Timeline("trial", tuple((_trial_label(k), float(v)) for k, v in events.items()),
                    (float(time[0]), float(time[-1])))


def timeline_of(inputs: ComparisonInputs) -> Timeline:
    """``inputs.timeline``, or (a predictive comparison, which leaves it None) the half cycle's
    :func:`cycle_timeline`."""
    return inputs.timeline if inputs.timeline is not None else cycle_timeline(inputs)


__all__ = [
    "EVENT_KEYS", "EVENT_NAMES", "TRIAL_EVENT_LABELS", "TRIAL_EVENT_NAMES", "CycleClock",
    "Timeline", "cycle_clock", "cycle_timeline", "full_stride", "gait_events",
    "right_leg_muscles", "timeline_of", "trial_events", "trial_timeline",
]
