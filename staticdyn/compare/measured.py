"""The 3-D dynamic solution against subject01's measured walk: joint angles (A&P 2001 Fig. 3
compares theirs with experiment) and ground reactions against the force plates.

Both sides are sampled at the dynamic solution's nodes over the full cycle (the half cycle,
then its mirror: :func:`staticdyn.gait.ap2001_3d.right_leg_angle_cycle`,
:func:`staticdyn.gait.ap2001_3d.foot_force_cycle`), so the agreement numbers are those of the
dynamic solution's ``summary.json`` (``sagittal_vs_subject01``).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

#: Titles of the compared quantities (OpenSim sign conventions of gait2354).
ANGLE_TITLES = {
    "hip_flexion_r": "Hip flexion (+) / extension (−)",
    "hip_adduction_r": "Hip adduction (+) / abduction (−)",
    "hip_rotation_r": "Hip internal (+) / external (−) rotation",
    "knee_angle_r": "Knee extension (+) / flexion (−)",
    "ankle_angle_r": "Ankle dorsiflexion (+) / plantarflexion (−)",
}
GRF_TITLES = {"vertical": "Vertical ground reaction, right foot",
              "fore_aft": "Fore–aft ground reaction, right foot (+ forward)"}


@dataclass(frozen=True)
class MeasuredComparison:
    """The dynamic solution beside subject01 walk1.

    Attributes
    ----------
    angles : DataFrame, percent gait cycle index; columns ``(quantity, source)`` with
        quantity a right-leg coordinate of :data:`ANGLE_TITLES` and source ``predicted`` or
        ``subject01``; degrees.
    ground_reactions : DataFrame, the same index; columns ``(quantity, source)`` with quantity
        ``vertical`` or ``fore_aft``; body weights.
    table : DataFrame, index quantity; ``correlation``, ``rms``, ``unit``, ``peak_predicted``,
        ``peak_subject01``.
    """

    angles: pd.DataFrame
    ground_reactions: pd.DataFrame
    table: pd.DataFrame


def compare_with_subject01(ap, solution) -> MeasuredComparison:
    """:class:`MeasuredComparison` of an ``ap2001-3d`` solution (``ap``: its
    :class:`~staticdyn.gait.ap2001_3d.AndersonPandy3D`, e.g. from
    :func:`~staticdyn.gait.ap2001_3d.context_of`)."""
    from staticdyn.gait.ap2001_3d import agreement, foot_force_cycle, right_leg_angle_cycle

    predicted, measured = right_leg_angle_cycle(ap, solution)
    angles = pd.concat({name: pd.DataFrame({"predicted": predicted[name],
                                            "subject01": measured[name]})
                        for name in predicted.columns}, axis=1)
    forces = foot_force_cycle(ap, solution) / ap.layout.model.body_weight
    reactions = pd.concat({name: pd.DataFrame({"predicted": forces[f"{name}_predicted"],
                                               "subject01": forces[f"{name}_subject01"]})
                           for name in GRF_TITLES}, axis=1)
    rows = {}
    for table, unit in ((angles, "deg"), (reactions, "BW")):
        for name in table.columns.get_level_values(0).unique():
            ours, theirs = table[(name, "predicted")], table[(name, "subject01")]
            rows[name] = {**agreement(ours.to_numpy(), theirs.to_numpy()), "unit": unit,
                          "peak_predicted": float(ours.max()),
                          "peak_subject01": float(theirs.max())}
    return MeasuredComparison(angles, reactions,
                              pd.DataFrame.from_dict(rows, orient="index").rename_axis(
                                  "quantity"))


__all__ = ["ANGLE_TITLES", "GRF_TITLES", "MeasuredComparison", "compare_with_subject01"]
