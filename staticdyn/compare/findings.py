"""Every number Anderson & Pandy (2001) state about their comparison, beside ours.

One row per finding: A&P's value (or direction), the dynamic and the two static solutions'
values, how ours relate to theirs, and the model or method differences that may explain a
difference. The report shows the table; ``tables/findings.csv`` holds it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from staticdyn.compare.anderson_pandy_2001 import COST_RATIO, PEAK_CONTACT_BW
from staticdyn.compare.metrics import right_leg_cycle
from staticdyn.compare.muscle_groups import both_sides, group_f0, group_forces

#: A&P's window after heel strike (% gait cycle) where the knee contact force and the GMAXM /
#: HAMS forces differ between the solutions (Fig. 5 caption, Fig. 7, §4).
AFTER_HEEL_STRIKE = (0.0, 30.0)
#: A&P: the static knee contact force exceeds the dynamic one by about 0.5 BW there (§3).
KNEE_STATIC_EXCESS_BW = 0.5

#: Why the 3-D model's numbers may differ from A&P's, per finding.
REASONS = {
    "hip": "gait2354 has one gluteus medius in three portions and no adductor longus/brevis; "
           "A&P's hip force was dominated by the abductors (their Fig. 5)",
    "knee": "gait2354 lumps the hamstrings into one muscle (bifemlh) and the vasti into one "
            "(vas_int); A&P's knee had a patella",
    "ankle": "A&P's subtalar joint was free (they suspected it inflated their ankle force); "
             "here it is locked, and the foot contacts the floor through 6 spheres per foot",
    "knee_excess": "A&P attribute it to HAMS (biarticular) replacing GMAXM in the static "
                   "solutions",
    "GMAXM": "gait2354's glut_max2 + glut_max3 stand for A&P's medial portion (a choice, "
             "see the muscle-group table)",
    "HAMS": "gait2354's bifemlh stands for A&P's three hamstrings",
    "cost": "A&P: ~10 000 CPU-hours of parallel simulated annealing (1990s hardware) against "
            "seconds per static frame; here both run on today's gradient-based solvers",
}


def _window_mean(table: pd.DataFrame, percent: np.ndarray, column: str,
                 window: tuple[float, float]) -> float:
    """Mean of the right leg's ``column`` over ``window`` (% of the full cycle)."""
    cycle, cycle_percent = right_leg_cycle(table, percent)
    inside = (cycle_percent >= window[0]) & (cycle_percent <= window[1])
    return float(cycle[column].to_numpy()[inside].mean())


def anderson_pandy_findings(contact_bw: Mapping[str, pd.DataFrame],
                            muscle_forces: Mapping[str, pd.DataFrame],
                            max_isometric_force: Mapping[str, float], percent: np.ndarray,
                            cost_ratio: float, *, grouped: bool = True) -> pd.DataFrame:
    """A&P's findings beside ours.

    Parameters
    ----------
    contact_bw : ``{"dynamic", "ideal", "flv"}`` → (n_frames, 6) joint contact forces (BW),
        ``hip_r`` … ``ankle_l`` columns, on the static frames.
    muscle_forces : the same keys → (n_frames, n_muscles) N, on the same frames.
    max_isometric_force : muscle → F0 (N).
    percent : (n_frames,) % gait cycle of the frames (0–50, a half cycle).
    cost_ratio : dynamic ÷ static solve time.
    grouped : add the GMAXM and HAMS rows (A&P's muscle groups; needs gait2354's muscles).

    Returns
    -------
    DataFrame, index finding; columns ``anderson_pandy_2001`` (value or direction), ``dynamic``,
    ``ideal``, ``flv``, ``ours_vs_theirs`` (text), ``reason`` (text).
    """
    rows: dict[str, dict[str, object]] = {}
    solutions = ("dynamic", "ideal", "flv")
    for joint in ("hip", "knee", "ankle"):
        columns = [c for c in contact_bw["dynamic"].columns if c.startswith(f"{joint}_")]
        peaks = {s: float(contact_bw[s][columns].to_numpy().max()) for s in solutions}
        theirs = PEAK_CONTACT_BW[joint]
        rows[f"peak {joint} contact force (BW)"] = {
            "anderson_pandy_2001": theirs, **peaks,
            "ours_vs_theirs": f"dynamic {100 * peaks['dynamic'] / theirs:.0f} % of A&P's",
            "reason": REASONS[joint]}
    excess = {s: _window_mean(contact_bw[s] - contact_bw["dynamic"], percent, "knee_r",
                              AFTER_HEEL_STRIKE) for s in ("ideal", "flv")}
    same = all(v > 0 for v in excess.values())
    rows["knee contact, static − dynamic, mean over 0–30 % (BW)"] = {
        "anderson_pandy_2001": KNEE_STATIC_EXCESS_BW, "dynamic": np.nan, **excess,
        "ours_vs_theirs": ("static above dynamic, as A&P" if same else
                           "static not above dynamic in both (unlike A&P)"),
        "reason": REASONS["knee_excess"]}
    if grouped:
        groups = both_sides(list(muscle_forces["dynamic"].columns))
        f0 = group_f0(max_isometric_force, groups)
        normalized = {s: group_forces(muscle_forces[s], groups) / pd.Series(f0)
                      for s in solutions}
        for group, direction, larger in (("GMAXM", "dynamic ≫ static", "dynamic"),
                                         ("HAMS", "static ≫ dynamic", "static")):
            if f"{group}_r" not in normalized["dynamic"].columns:
                continue
            means = {s: _window_mean(normalized[s], percent, f"{group}_r", AFTER_HEEL_STRIKE)
                     for s in solutions}
            static = max(means["ideal"], means["flv"]) if larger == "dynamic" else \
                min(means["ideal"], means["flv"])
            holds = (means["dynamic"] > static) if larger == "dynamic" else \
                (static > means["dynamic"])
            rows[f"{group} force / F0, mean over 0–30 %"] = {
                "anderson_pandy_2001": direction, **means,
                "ours_vs_theirs": ("same direction as A&P" if holds
                                   else "opposite direction to A&P"),
                "reason": REASONS[group]}
    rows["cost ratio (dynamic ÷ static solve time)"] = {
        "anderson_pandy_2001": f"≥ {COST_RATIO:.0f}", "dynamic": float(cost_ratio),
        "ideal": np.nan, "flv": np.nan,
        "ours_vs_theirs": ("≥ 1000, as A&P" if cost_ratio >= COST_RATIO
                           else "below A&P's 1000 (a finding, not a target)"),
        "reason": REASONS["cost"]}
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("finding")


__all__ = ["AFTER_HEEL_STRIKE", "KNEE_STATIC_EXCESS_BW", "anderson_pandy_findings"]
