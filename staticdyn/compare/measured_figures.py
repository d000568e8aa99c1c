"""Figures of the 3-D dynamic solution against subject01's walk (A&P 2001 Fig. 3 compares
their joint angles with experiment): right-leg joint angles and ground reactions over the full
cycle, the prediction as the thick black line of the comparison figures
(:mod:`staticdyn.compare.figures`), subject01 as a grey line.

Each ``*_figure`` function writes one PNG and returns its path.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt

from staticdyn.compare.figures import DYNAMIC_STYLE, _axis, _draw_events, _finish, _save
from staticdyn.compare.measured import ANGLE_TITLES, GRF_TITLES
from staticdyn.compare.timeline import cycle_timeline

if TYPE_CHECKING:
    from staticdyn.compare.inputs import ComparisonInputs

MEASURED_STYLE = {"color": "0.5", "lw": 1.6, "ls": "--", "zorder": 2}
PREDICTED_LABEL = "dynamic optimization (predicted)"
MEASURED_LABEL = "subject01 walk1 (measured)"


def _panel(ax, table, name: str, unit: str, row) -> None:
    ax.plot(table.index, table[(name, "predicted")], label=PREDICTED_LABEL, **DYNAMIC_STYLE)
    ax.plot(table.index, table[(name, "subject01")], label=MEASURED_LABEL, **MEASURED_STYLE)
    ax.text(0.02, 0.04, f"r {row['correlation']:.2f}, RMS {row['rms']:.2g} {unit}",
            transform=ax.transAxes, fontsize=8, color="0.2",
            bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})


def joint_angles_figure(inputs: ComparisonInputs, path: str | Path) -> Path:
    """Right hip (3 axes), knee and ankle angles (degrees) of the dynamic solution and of
    subject01, full cycle, with their correlation and RMS difference in each panel."""
    measured = inputs.measured
    if measured is None:
        raise ValueError("the comparison has no measured walk to draw (3-D problems only)")
    names = [n for n in ANGLE_TITLES if n in measured.angles.columns.get_level_values(0)]
    timeline = cycle_timeline(inputs)
    ncols = 3
    nrows = math.ceil(len(names) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.1 * nrows + 0.8),
                             squeeze=False, sharex=True, constrained_layout=True)
    for i, (ax, name) in enumerate(zip(axes.flat, names, strict=False)):
        _panel(ax, measured.angles, name, "°", measured.table.loc[name])
        _draw_events(ax, timeline)
        _axis(ax, timeline, xlabel=i >= len(names) - ncols)
        ax.set_title(ANGLE_TITLES[name], fontsize=10)
        ax.set_ylabel("angle (deg)")
        bottom, top = ax.get_ylim()
        ax.set_ylim(bottom, top + 0.12 * (top - bottom))
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    _finish(fig, axes.flat[0], f"Joint angles, predicted vs measured — {inputs.model_name}",
            timeline, ncol=2)
    return _save(fig, path)


def ground_reactions_figure(inputs: ComparisonInputs, path: str | Path) -> Path:
    """Vertical and fore–aft ground reaction of the right foot (body weights), dynamic
    solution vs subject01's force plates, full cycle."""
    measured = inputs.measured
    if measured is None:
        raise ValueError("the comparison has no measured walk to draw (3-D problems only)")
    timeline = cycle_timeline(inputs)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.1), squeeze=False, constrained_layout=True)
    for ax, name in zip(axes.flat, GRF_TITLES, strict=True):
        ax.axhline(0.0, color="0.6", lw=0.7, zorder=1)
        if name == "vertical":
            ax.axhline(1.0, color="0.25", lw=0.9, ls=":", zorder=1)
            ax.text(99, 1.0, "1 BW", ha="right", va="bottom", fontsize=7.5, color="0.25")
        _panel(ax, measured.ground_reactions, name, "BW", measured.table.loc[name])
        _draw_events(ax, timeline)
        _axis(ax, timeline)
        ax.set_title(GRF_TITLES[name], fontsize=10)
        ax.set_ylabel("force (BW)")
        bottom, top = ax.get_ylim()
        ax.set_ylim(bottom, top + 0.12 * (top - bottom))
    _finish(fig, axes.flat[0], f"Ground reactions, predicted vs force plates — "
            f"{inputs.model_name} (BW = {inputs.body_weight:.0f} N)", timeline, ncol=2)
    return _save(fig, path)


__all__ = ["ground_reactions_figure", "joint_angles_figure"]
