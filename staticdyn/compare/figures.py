"""Figures of the static-vs-dynamic optimization comparison, after Anderson & Pandy (2001).

The horizontal axis is the comparison's :class:`~staticdyn.compare.timeline.Timeline`. For the
predictive problems every figure shows the right leg over the full gait cycle (0–100 %, right
heel strike to right heel strike), as A&P's Figs 3–7 do: the solutions are half cycles of a
symmetric stride, so the second half of the cycle is the first half with right and left
swapped, shifted by 50 %. For a measured trial the axis is the trial's time (s), and the
contact forces are drawn for each leg. The dynamic solution is drawn as a thick black line,
the static solutions as markers: force–length–velocity ("physiological") muscles as circles and
ideal ("non-physiological") muscles as triangles, as in A&P's captions, with the same colours in
every figure. Gait events (A&P's HS heel strike, OTO opposite toe off, OHS opposite heel strike,
TO toe off; a trial's RHS, RTO, LHS, LTO from its force plates) are thin labelled vertical
lines.

Each ``*_figure`` function writes one PNG and returns its path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from staticdyn.compare.anderson_pandy_2001 import (  # noqa: E402
    DIFFERENCE_WINDOWS,
    PEAK_CONTACT_BW,
)
from staticdyn.compare.timeline import (  # noqa: E402, F401  (re-exported: the figures' names)
    EVENT_KEYS,
    EVENT_NAMES,
    CycleClock,
    Timeline,
    cycle_clock,
    full_stride,
    gait_events,
    right_leg_muscles,
    timeline_of,
)
from staticdyn.gait.mirror import mirror_name  # noqa: E402, F401

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from staticdyn.compare.inputs import ComparisonInputs

GRAVITY = 9.80665
"""m/s², to turn body weight (N) into body mass (kg)."""

SOLUTION_LABELS = {"dynamic": "dynamic optimization",
                   "ideal": "static, ideal muscles",
                   "flv": "static, force–length–velocity muscles"}

DYNAMIC_STYLE = {"color": "black", "lw": 2.2, "zorder": 3}
STATIC_STYLES = {
    "flv": {"marker": "o", "color": "#0072B2", "ms": 4.5, "mew": 1.1, "mfc": "none", "ls": "none",
            "zorder": 4},
    "ideal": {"marker": "^", "color": "#D55E00", "ms": 4.5, "mew": 1.1, "mfc": "none",
              "ls": "none", "zorder": 4},
}
EVENT_STYLE = {"color": "0.45", "lw": 0.8, "ls": "--", "zorder": 1}

MOMENT_PANELS = (
    ("hip_flexion_r_moment", "Hip flexion (+) / extension (−)"),
    ("hip_adduction_r_moment", "Hip adduction (+) / abduction (−)"),
    ("hip_rotation_r_moment", "Hip internal (+) / external (−) rotation"),
    ("knee_angle_r_moment", "Knee extension (+) / flexion (−)"),
    ("ankle_angle_r_moment", "Ankle dorsiflexion (+) / plantarflexion (−)"),
)
"""Right-leg moments A&P report (Figs 3–4) and their OpenSim sign conventions (gait2354 family:
``knee_angle`` is negative in flexion, ``ankle_angle`` positive in dorsiflexion)."""

CONTACT_JOINTS = ("hip", "knee", "ankle")

_MARKER_TARGET = 48
"""About this many markers per static curve over the full cycle, so the curves stay legible."""


# --------------------------------------------------------------------------------------------
# derived curves


def _on_grid(table: pd.DataFrame, grid: np.ndarray) -> pd.DataFrame:
    """Linear interpolation of every column of a table (indexed by the timeline's position)
    onto ``grid``."""
    x = table.index.to_numpy(dtype=float)
    return pd.DataFrame({c: np.interp(grid, x, table[c].to_numpy(dtype=float))
                         for c in table.columns}, index=pd.Index(grid, name=table.index.name))


def force_over_f0(inputs: ComparisonInputs, muscles: Sequence[str]
                  ) -> dict[str, pd.DataFrame]:
    """Dynamic and static muscle forces / F0 on the comparison's timeline: over the full
    stride (percent index) for a half cycle, over the time of a trial.

    Returns ``{"dynamic": ..., "ideal": ..., "flv": ...}`` with the ``muscles`` columns.
    """
    timeline = timeline_of(inputs)
    missing = [m for m in muscles if m not in inputs.max_isometric_force]
    if missing:
        raise KeyError(f"no maximum isometric force for {', '.join(missing)}")
    f0 = pd.Series({m: float(inputs.max_isometric_force[m]) for m in muscles})
    tables = {"dynamic": inputs.dynamic_muscle_forces, **inputs.static_muscle_forces}
    out = {}
    for solution, table in tables.items():
        absent = [m for m in muscles if m not in table.columns]
        if absent:
            raise KeyError(f"{solution} muscle forces lack {', '.join(absent)}")
        stride = timeline.over(table)[list(muscles)]
        out[solution] = stride / f0
    return out


def difference_curves(inputs: ComparisonInputs, muscles: Sequence[str] | None = None
                      ) -> pd.DataFrame:
    """Mean over muscles of |F_static − F_dynamic| / F0 along the cycle (or the trial).

    The dynamic forces are interpolated onto the static frames. Columns ``ideal`` and ``flv``
    (each static solution against the dynamic one) and ``flv_vs_ideal`` (|F_flv − F_ideal|/F0),
    index the timeline's position (percent gait cycle, or time in s; the ideal solution's
    frames). ``muscles`` defaults to :meth:`Timeline.muscles`: the right-leg muscles over a
    cycle, which over the full stride are every muscle of the half cycle; all of a trial's.
    """
    timeline = timeline_of(inputs)
    if muscles is None:
        muscles = timeline.muscles(list(inputs.dynamic_muscle_forces.columns))
    forces = force_over_f0(inputs, muscles)
    grid = forces["ideal"].index.to_numpy(dtype=float)
    dynamic = _on_grid(forces["dynamic"], grid).to_numpy()
    ideal = forces["ideal"].to_numpy()
    flv = _on_grid(forces["flv"], grid).to_numpy()
    return pd.DataFrame({"ideal": np.abs(ideal - dynamic).mean(axis=1),
                         "flv": np.abs(flv - dynamic).mean(axis=1),
                         "flv_vs_ideal": np.abs(flv - ideal).mean(axis=1)},
                        index=pd.Index(grid, name="percent_gait_cycle" if timeline.is_cycle
                                       else "time"))


def static_rms_between(inputs: ComparisonInputs) -> pd.Series:
    """RMS over the frames of (F_flv − F_ideal) / F0 per muscle (half cycle, all muscles)."""
    ideal = inputs.static_muscle_forces["ideal"]
    flv = inputs.static_muscle_forces["flv"]
    muscles = [m for m in ideal.columns if m in flv.columns]
    if not ideal.index.equals(flv.index):
        flv = pd.DataFrame({m: np.interp(ideal.index.to_numpy(float), flv.index.to_numpy(float),
                                         flv[m].to_numpy(float)) for m in muscles},
                           index=ideal.index)
    f0 = pd.Series({m: float(inputs.max_isometric_force[m]) for m in muscles})
    difference = (flv[muscles] - ideal[muscles]) / f0
    return np.sqrt((difference**2).mean())


# --------------------------------------------------------------------------------------------
# drawing helpers


def _markevery(n: int, offset: bool) -> tuple[int, int]:
    step = max(1, math.ceil(n / _MARKER_TARGET))
    return ((step // 2) if offset else 0, step)


def _draw_solutions(ax: Axes, curves: dict[str, pd.Series]) -> None:
    """Dynamic line, static markers (FLV circles, ideal triangles, staggered)."""
    if "dynamic" in curves:
        c = curves["dynamic"]
        ax.plot(c.index, c.to_numpy(), label=SOLUTION_LABELS["dynamic"], **DYNAMIC_STYLE)
    for solution in ("flv", "ideal"):
        if solution in curves:
            c = curves[solution]
            ax.plot(c.index, c.to_numpy(), label=SOLUTION_LABELS[solution],
                    markevery=_markevery(len(c), offset=solution == "ideal"),
                    **STATIC_STYLES[solution])


def _draw_events(ax: Axes, timeline: Timeline, *, labels: bool = True,
                 fontsize: float = 7.0) -> None:
    """Thin dashed vertical lines at the gait events, labelled just inside the top."""
    transform = ax.get_xaxis_transform()
    first, last = timeline.limits
    width = last - first
    for label, position in timeline.drawn_events():
        if not first <= position <= last:
            continue
        ax.axvline(position, **EVENT_STYLE)
        if labels:
            fraction = (position - first) / width
            ha = "left" if fraction < 0.02 else "right" if fraction > 0.98 else "center"
            shift = 0.008 * width * (1 if ha == "left" else -1 if ha == "right" else 0)
            ax.text(position + shift, 0.985, label, transform=transform, ha=ha, va="top",
                    fontsize=fontsize, color="0.3",
                    bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none",
                          "alpha": 0.8}, zorder=5)


def _axis(ax: Axes, timeline: Timeline, *, xlabel: bool = True) -> None:
    """The timeline's limits, ticks (every 20 % of a cycle) and label."""
    ax.set_xlim(*timeline.limits)
    if timeline.is_cycle:
        ax.set_xticks(np.arange(0, 101, 20))
    ax.grid(alpha=0.25, lw=0.6)
    if xlabel:  # also under a panel whose lower neighbour is an empty grid slot
        ax.set_xlabel(timeline.axis_label)
        ax.tick_params(labelbottom=True)


def _finish(fig: plt.Figure, axes: Axes, title: str, timeline: Timeline, *,
            ncol: int = 3, rename: dict[str, str] | None = None) -> None:
    """Title on top; one legend for the figure below the panels, titled with the gait events."""
    handles, labels = axes.get_legend_handles_labels()
    labels = [(rename or {}).get(label, label) for label in labels]
    fig.suptitle(title, fontsize=11)
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, frameon=False,
               fontsize=9, title=timeline.footnote(), title_fontsize=8)


def _save(fig: plt.Figure, path: str | Path, dpi: int = 120) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _half_f0_scale(peak: float) -> float:
    """A&P scale each panel to F0, or to F0/2 when that suffices; larger forces are shown."""
    if peak <= 0.47:
        return 0.5
    if peak <= 0.95:
        return 1.0
    return 1.08 * peak


def _title_name(muscle: str, strip_side: bool) -> str:
    return muscle[:-2] if strip_side and muscle.endswith("_r") else muscle


# --------------------------------------------------------------------------------------------
# figures


def joint_moments_figure(inputs: ComparisonInputs, path: str | Path) -> Path:
    """Hip, knee and ankle joint moments, right leg (A&P Figs 3–4), in N m per kg body mass
    (body mass = body weight / g), on the comparison's timeline.

    For a predictive half cycle these are the muscle moments Σ F r of the dynamic solution,
    the input of both static optimization problems (A&P Eq. 13); for a measured trial the
    inverse-dynamics moments, which the dynamic and both static solutions meet. Panels are the
    right-leg coordinates of :data:`MOMENT_PANELS` the model has.
    """
    timeline = timeline_of(inputs)
    moments = inputs.dynamic_joint_moments
    panels = [(c, t) for c, t in MOMENT_PANELS if c in moments.columns]
    if not panels:
        raise KeyError("dynamic_joint_moments has none of "
                       + ", ".join(c for c, _ in MOMENT_PANELS))
    stride = timeline.over(moments)
    mass = inputs.body_weight / GRAVITY
    ncols = min(len(panels), 3)
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows + 0.7),
                             squeeze=False, sharex=True, constrained_layout=True)
    for i, (ax, (column, title)) in enumerate(zip(axes.flat, panels, strict=False)):
        ax.axhline(0.0, color="0.6", lw=0.7, zorder=1)
        _draw_solutions(ax, {"dynamic": stride[column] / mass})
        _draw_events(ax, timeline)
        _axis(ax, timeline, xlabel=i >= len(panels) - ncols)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("moment (N m/kg)")
        bottom, top = ax.get_ylim()
        ax.set_ylim(bottom, top + 0.12 * (top - bottom))  # headroom for the event labels
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    label = SOLUTION_LABELS["dynamic"]
    if timeline.is_cycle:
        title = f"Joint moments of the dynamic solution — {inputs.model_name}"
        legend = f"{label} (muscle moments, the input of static optimization)"
    else:
        title = f"Joint moments by inverse dynamics — {inputs.model_name}"
        legend = "inverse dynamics (the moments the dynamic and static solutions meet)"
    _finish(fig, axes.flat[0], f"{title} (per kg body mass, {mass:.1f} kg)", timeline,
            rename={label: legend})
    return _save(fig, path)


def muscle_forces_figure(inputs: ComparisonInputs, path: str | Path,
                         muscles: Sequence[str] | None = None, *, title: str | None = None
                         ) -> Path:
    """One panel per muscle: force / F0 on the comparison's timeline, the dynamic solution as
    a line and the two static solutions as markers (A&P Figs 5–6).

    Parameters
    ----------
    inputs : ComparisonInputs
    path : path of the PNG.
    muscles : muscles to draw, in order; default every right-leg (``_r``) muscle. Over a
        half cycle each is drawn over the right leg's cycle: its own force in the first half,
        its contralateral twin's in the second (symmetric stride); over a trial, as measured.
    title : figure title; default names the model.

    Each panel's force axis spans F0 or F0/2 (as A&P's), or more when a force exceeds F0.
    """
    timeline = timeline_of(inputs)
    if muscles is None:
        muscles = right_leg_muscles(list(inputs.dynamic_muscle_forces.columns))
    muscles = list(muscles)
    if not muscles:
        raise ValueError("no muscles to draw")
    forces = force_over_f0(inputs, muscles)
    n = len(muscles)
    ncols = 3 if n <= 9 else 4 if n <= 16 else 5
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.3 * ncols, 2.35 * nrows + 1.0),
                             squeeze=False, sharex=True, constrained_layout=True)
    strip = all(m.endswith("_r") for m in muscles)
    for i, (ax, muscle) in enumerate(zip(axes.flat, muscles, strict=False)):
        curves = {s: table[muscle] for s, table in forces.items()}
        peak = max(float(np.nanmax(c.to_numpy())) for c in curves.values())
        low = min(0.0, min(float(np.nanmin(c.to_numpy())) for c in curves.values()))
        _draw_solutions(ax, curves)
        _draw_events(ax, timeline, fontsize=6.0)
        _axis(ax, timeline, xlabel=i >= n - ncols)
        scale = _half_f0_scale(peak)
        ax.set_ylim(low, 1.12 * scale)  # headroom for the event labels
        ax.set_yticks(np.linspace(0.0, scale, 6) if scale in (0.5, 1.0)
                      else ax.get_yticks()[ax.get_yticks() <= scale])
        ax.set_title(f"{_title_name(muscle, strip)}   "
                     f"(F0 {inputs.max_isometric_force[muscle]:.0f} N)", fontsize=9)
        if i % ncols == 0:
            ax.set_ylabel("force / F0")
        ax.tick_params(labelsize=8)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    side = "right leg, " if strip else ""
    _finish(fig, axes.flat[0], title or f"Muscle forces / max. isometric force F0 — "
            f"{inputs.model_name} ({side}{timeline.span})", timeline)
    return _save(fig, path)


def contact_forces_figure(inputs: ComparisonInputs, path: str | Path) -> Path:
    """Resultant hip, knee and ankle contact forces (body weights) of the three solutions
    (A&P Fig. 7), with A&P's peaks (4.0 / 2.7 / 6.0 BW, their 3-D 54-muscle model) as a
    labelled dotted reference line in each panel: the right leg over the full cycle of a half
    cycle; a row per leg (right, left) over a trial."""
    timeline = timeline_of(inputs)
    strides = {s: timeline.over(t) for s, t in inputs.contact_bw.items()}
    joints = [j for j in CONTACT_JOINTS if f"{j}_r" in strides["dynamic"].columns]
    if not joints:
        raise KeyError("contact_bw['dynamic'] has none of hip_r, knee_r, ankle_r")
    legs = [leg for leg in timeline.legs if f"{joints[0]}_{leg}" in strides["dynamic"].columns]
    fig, axes = plt.subplots(len(legs), len(joints), figsize=(4.3 * len(joints),
                                                               0.6 + 3.4 * len(legs)),
                             squeeze=False, sharex=True, constrained_layout=True)
    for row, leg in enumerate(legs):
        for ax, joint in zip(axes[row], joints, strict=True):
            column = f"{joint}_{leg}"
            curves = {s: t[column] for s, t in strides.items() if column in t.columns}
            _draw_solutions(ax, curves)
            _draw_events(ax, timeline)
            _axis(ax, timeline, xlabel=row == len(legs) - 1)
            reference = PEAK_CONTACT_BW[joint]
            ax.axhline(reference, color="0.25", lw=1.1, ls=":", zorder=2)
            ax.text(0.985, reference, f"A&P 2001 peak (3-D): {reference:.1f} BW", ha="right",
                    va="bottom", fontsize=7.5, color="0.2", zorder=6,
                    transform=ax.get_yaxis_transform(),
                    bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "none",
                          "alpha": 0.85})
            peaks = ", ".join(f"{'FLV' if s == 'flv' else s} {float(c.max()):.2f}"
                              for s, c in curves.items())
            top = max(reference, max(float(c.max()) for c in curves.values()))
            ax.set_ylim(0, 1.15 * top)
            side = "" if len(legs) == 1 else (", right" if leg == "r" else ", left")
            ax.set_title(f"{joint.capitalize()} contact force{side}\n", fontsize=10)
            ax.text(0.5, 1.015, f"peak (BW): {peaks}", transform=ax.transAxes, ha="center",
                    va="bottom", fontsize=8, color="0.25")
            ax.set_ylabel("resultant contact force (BW)")
    _finish(fig, axes.flat[0], f"Joint contact forces in body weights — {inputs.model_name} "
            f"(BW = {inputs.body_weight:.0f} N)", timeline)
    return _save(fig, path)


def differences_figure(inputs: ComparisonInputs, path: str | Path) -> Path:
    """Mean over the muscles (:meth:`Timeline.muscles`) of |F_static − F_dynamic| / F0 along
    the cycle or the trial, for both static solutions, and |F_flv − F_ideal| / F0 for
    reference; the windows of ``inputs.difference_windows`` are shaded and, over a cycle,
    A&P's (0–30 %, 55–62 %) hatched."""
    timeline = timeline_of(inputs)
    curves = difference_curves(inputs)
    fig, ax = plt.subplots(figsize=(10, 4.3), constrained_layout=True)
    top = 1.5 * float(curves.to_numpy().max()) if len(curves) else 1.0
    windows = inputs.difference_windows
    first, last = f"start_{timeline.suffix}", f"end_{timeline.suffix}"
    for i, (label, row) in enumerate(windows.iterrows()):
        ax.axvspan(row[first], row[last], color="#F0E442", alpha=0.35, lw=0,
                   zorder=0, label="largest static–dynamic difference (this study)"
                   if i == 0 else None)
        ax.text(0.5 * (row[first] + row[last]), 0.91, f"{label}\n"
                f"mean {row['mean_abs_difference_over_f0']:.3g} F0",
                transform=ax.get_xaxis_transform(), ha="center", va="top", fontsize=7.5,
                color="0.2", zorder=6, bbox={"boxstyle": "round,pad=0.2", "fc": "white",
                                             "ec": "none", "alpha": 0.85})
    if timeline.is_cycle:
        for i, (start, end) in enumerate(DIFFERENCE_WINDOWS):
            ax.axvspan(start, end, ymin=0, ymax=0.05, fc="none", ec="0.35", hatch="////",
                       lw=0.8, zorder=2,
                       label="A&P 2001 windows (0–30 %, 55–62 %)" if i == 0 else None)
    ax.plot(curves.index, curves["flv_vs_ideal"], color="0.55", lw=1.2, ls="-.", zorder=2,
            label="|FLV − ideal| (static vs static)")
    for solution in ("flv", "ideal"):
        style = {**STATIC_STYLES[solution], "ls": "-", "lw": 1.0}
        ax.plot(curves.index, curves[solution],
                markevery=_markevery(len(curves), offset=solution == "ideal"),
                label=f"|{'FLV' if solution == 'flv' else 'ideal'} − dynamic|", **style)
    _draw_events(ax, timeline)
    _axis(ax, timeline)
    ax.set_ylim(0, top)
    ax.set_ylabel("mean |ΔF| / F0 over muscles")
    n = len(timeline.muscles(list(inputs.dynamic_muscle_forces.columns)))
    which = "right-leg muscles" if timeline.is_cycle else "muscles"
    _finish(fig, ax, f"Where static and dynamic muscle forces differ — {inputs.model_name} "
            f"(mean over {n} {which})", timeline)
    return _save(fig, path)


__all__ = [
    "CycleClock", "Timeline", "contact_forces_figure",
    "cycle_clock", "difference_curves", "differences_figure",
    "force_over_f0", "full_stride", "gait_events", "joint_moments_figure", "mirror_name",
    "muscle_forces_figure", "right_leg_muscles", "static_rms_between",
]
