"""What the comparison report shows: :class:`ComparisonInputs`, computed by the pipeline.

Its own module so that the figures, the text and the HTML report all read it and none of them
imports another for it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd


@dataclass
class ComparisonInputs:
    """Everything the comparison report shows, computed by the pipeline.

    All DataFrames are indexed by time (s) over the solved half cycle (or the measured trial),
    unless stated otherwise; percent gait cycle is ``100 (t − t0) / (2 · half-cycle
    duration)``. Positions in the tables are % gait cycle (columns ``*_pct``) for a half cycle,
    the trial's time (columns ``*_s``, s) for a measured trial (``timeline``).

    Attributes
    ----------
    model_name : str
    body_weight : float
        N.
    max_isometric_force : dict
        Muscle → F0 (N).
    dynamic_muscle_forces : DataFrame
        (n_nodes, n_muscles) N, muscle-name columns.
    static_muscle_forces : dict
        ``{"ideal": ..., "flv": ...}``, (n_frames, n_muscles) N.
    dynamic_joint_moments : DataFrame
        (n_nodes, n_coordinates) N m, ``<coordinate>_moment`` columns: the dynamic solution's
        muscle moments (half cycle), or the inverse-dynamics moments every solution meets
        (measured trial).
    contact_bw : dict
        ``{"dynamic", "ideal", "flv"}`` → DataFrame with ``hip_r``, ``hip_l``, ``knee_r``,
        ``knee_l``, ``ankle_r``, ``ankle_l``: resultant joint contact force, body weights.
    vertical_grf : DataFrame or None
        (n_nodes, 2) N, columns ``right``, ``left``.
    muscle_table : DataFrame
        Index muscle; rms_over_f0_ideal, rms_over_f0_flv, correlation_ideal, correlation_flv,
        peak_dynamic_n, peak_ideal_n, peak_flv_n, peak_time_dynamic_pct, peak_time_ideal_pct,
        peak_time_flv_pct.
    contact_table : DataFrame
        Index joint (hip, knee, ankle); peak_dynamic_bw, peak_ideal_bw, peak_flv_bw,
        rms_ideal_bw, rms_flv_bw, largest_difference_pct.
    timing_table : DataFrame
        Index solution (dynamic, ideal, flv); solve_seconds, iterations, status, max_residual.
    events : dict
        ``heel_strike_right_pct``, ``toe_off_left_pct``, ``heel_strike_left_pct``,
        ``toe_off_right_pct`` (% gait cycle); for a measured trial
        ``heel_strike_right_s``, ... (s, :func:`staticdyn.compare.timeline.trial_events`).
    difference_windows : DataFrame
        Index window label; start_pct, end_pct, mean_abs_difference_over_f0.
    summary : dict
        The summary.json document.
    notes : list of str
        Sentences for the "what this shows" section (e.g. model caveats).
    muscle_groups : dict or None
        A&P's muscle groups (``"<GROUP>_<side>"`` → muscles,
        :func:`staticdyn.compare.muscle_groups.both_sides`) when the model has gait2354's
        muscles; the report then draws the groups (A&P Figs 5–6) and shows the mapping.
    findings : DataFrame or None
        A&P's stated numbers beside ours (:func:`staticdyn.compare.findings.
        anderson_pandy_findings`).
    measured : MeasuredComparison or None
        Joint angles and ground reactions against subject01's walk (3-D;
        :mod:`staticdyn.compare.measured`).
    dynamic_summary : dict
        The dynamic solution's ``summary.json``.
    dynamic_directory : Path or None
        The directory the dynamic solution was written to when the comparison solved it (the
        report copies it into ``dynamic/``); None when it was read from a user's directory.
    timeline : Timeline or None
        The horizontal axis (:class:`staticdyn.compare.timeline.Timeline`); None for a half
        gait cycle (its timeline follows from ``events`` and the nodes), a ``trial`` timeline
        for a measured trial.
    protocol : list of str or None
        The protocol section's items (HTML); None for the A&P predictive protocol.
    solution_directories : dict
        Name → directory of solution files (``staticdyn static`` / ``dynamic-inverse``
        outputs) the report copies in as ``<name>/``.
    """

    model_name: str
    body_weight: float
    max_isometric_force: dict[str, float]
    dynamic_muscle_forces: pd.DataFrame
    static_muscle_forces: dict[str, pd.DataFrame]
    dynamic_joint_moments: pd.DataFrame
    contact_bw: dict[str, pd.DataFrame]
    vertical_grf: pd.DataFrame
    muscle_table: pd.DataFrame
    contact_table: pd.DataFrame
    timing_table: pd.DataFrame
    events: dict[str, float]
    difference_windows: pd.DataFrame
    summary: dict
    notes: list[str]
    muscle_groups: dict[str, tuple[str, ...]] | None = None
    findings: pd.DataFrame | None = None
    measured: Any = None  # staticdyn.compare.measured.MeasuredComparison
    dynamic_summary: dict = field(default_factory=dict)
    dynamic_directory: Path | None = None
    timeline: Any = None  # staticdyn.compare.timeline.Timeline
    protocol: list[str] | None = None
    solution_directories: dict[str, Path] = field(default_factory=dict)


__all__ = ["ComparisonInputs"]
