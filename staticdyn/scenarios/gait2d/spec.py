"""Everything the predictive 2-D gait of seed ``predictive_2d_gait.txt`` is built from, as data:
the seed's task and every choice made where the seed is silent (docs/scenarios/gait2d.md).

Given by the seed: a planar model with 8 muscle groups per leg (Ilio, RF, Glu, Ham, Vas, Gas,
TA, Sol), muscle forces as design variables tied to the joint torques by constant moment arms
(Eq. 9, R f = τ), no muscle dynamics, 0 ≤ f ≤ f_max (Eq. 8), the ground reaction from the
zero-moment point (Eqs. 2–4), the objective Eq. 5, one symmetric step at v = 1.2 m/s and
L = 0.6 m (step time 0.5 s, derived).

Chosen here (each a field of :class:`Gait2DSpec`):

- the skeleton: the toolkit's planar ``moco_2d_gait`` (10 DOF: pelvis tilt, x, y; hip, knee,
  ankle per leg; lumbar) — the seed's has 12 (3 global + 9 body DOF, split not given): 2 DOF
  fewer, presumably in the spine and the feet (toes);
- the muscles: its 9 per leg less ``bifemsh`` (the seed's 8 groups have no short head);
  f_max = its max isometric forces; R = its moment arms at the standing pose (all joint
  angles 0), hip, knee and ankle rows (Eq. 9's scope); the lumbar is torque-driven;
- torque limits (Eq. 7, not given): ±150 N m hip and knee, ±100 N m ankle and lumbar;
- joint-angle limits (Eq. 6, not given): the model's coordinate ranges for the legs, Moco's
  example2DWalking bounds for the pelvis tilt and lumbar;
- the phases of the step and the double support (the seed defers them to its refs 25–26).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

__all__ = ["GROUNDS", "SEED_MUSCLE_GROUPS", "TORQUE_LIMITS", "Gait2DSpec"]

#: How the ground reaction is found: the seed's zero-moment point, or the toolkit's contact
#: spheres (``--ground``).
GROUNDS = ("zmp", "contact")

#: The seed's 8 muscle groups (its order, §2) → the muscle of ``moco_2d_gait`` (one leg).
SEED_MUSCLE_GROUPS = (
    ("Ilio", "iliopsoas"), ("RF", "rect_fem"), ("Glu", "glut_max"), ("Ham", "hamstrings"),
    ("Vas", "vasti"), ("Gas", "gastroc"), ("TA", "tib_ant"), ("Sol", "soleus"))

#: N m, |τ| ≤ limit (Eq. 7; the seed gives no values: the reading note's suggestion).
TORQUE_LIMITS = (("hip", 150.0), ("knee", 150.0), ("ankle", 100.0), ("lumbar", 100.0))


@dataclass(frozen=True)
class Gait2DSpec:
    """The step and every choice of the scenario.

    Attributes
    ----------
    model : the toolkit's built-in planar model whose skeleton and muscles are used.
    dropped_muscles : muscles of ``model`` left out (8 groups per leg remain).
    speed : m/s, the seed's walking speed (§5).
    step_length : m, the seed's step length (§5): pelvis_tx advances by it over the step, and
        the leading heel strikes it ahead of the other heel.
    ground : ``zmp`` (the seed's) or ``contact`` (the model's contact spheres).
    double_support_fraction : of the step, at its start (right heel strike to left toe-off):
        0.2 × 0.5 s = 0.1 s, i.e. 2 × 10 % = 20 % of the gait cycle in double support (the
        reading note's ~20 % of the cycle; stance 60 % of the cycle).
    trunk_bounds_degrees : (coordinate, (lower, upper)) of the trunk, deg: OpenSim Moco's
        example2DWalking bounds on the same skeleton (pelvis tilt −20° to −10°, lumbar 0° to
        20°); the model's ±90° ranges let the optimum fold the pelvis back and the trunk
        forward. The legs keep the model's ranges (Eq. 6; the seed's values are in its
        ref. 25).
    torque_limits : (joint, N m) pairs of Eq. 7, |τ| ≤ limit, for both sides; they are also
        the ranges τᵁ − τᴸ = 2 × limit of Eq. 5.
    standing_pose : rad, the joint angles where the constant moment arms R are evaluated
        (all 0: the model's upright default pose).
    friction_coefficient : |F_x| ≤ μ F_y of the zero-moment-point ground reaction (the
        contact model's own μ, 0.8).
    swing_clearance : m, the swing foot's toe stays above c sin(π s) over the swing, s its
        normalized time (the seed's "ground collision avoidance"); 0 at toe-off and heel
        strike.
    speed_bound : rad/s (m/s), |q̇| bound; acceleration_bound : rad/s² (m/s²), |q̈| bound.
    mesh_intervals : Hermite–Simpson intervals of the step (a multiple of 5 puts toe-off on
        a mesh point).
    tolerance : IPOPT's ``tol`` and ``constr_viol_tol``.
    """

    model: str = "moco_2d_gait"
    dropped_muscles: tuple[str, ...] = ("bifemsh_r", "bifemsh_l")
    speed: float = 1.2
    step_length: float = 0.6
    ground: str = "zmp"
    double_support_fraction: float = 0.2
    trunk_bounds_degrees: tuple[tuple[str, tuple[float, float]], ...] = (
        ("pelvis_tilt", (-20.0, -10.0)), ("lumbar", (0.0, 20.0)))
    torque_limits: tuple[tuple[str, float], ...] = TORQUE_LIMITS
    standing_pose: float = 0.0
    friction_coefficient: float = 0.8
    swing_clearance: float = 0.02
    speed_bound: float = 20.0
    acceleration_bound: float = 500.0
    mesh_intervals: int = 25
    tolerance: float = 1e-8
    muscle_groups: tuple[tuple[str, str], ...] = field(default=SEED_MUSCLE_GROUPS)

    def __post_init__(self) -> None:
        from staticdyn.errors import DataError

        if self.ground not in GROUNDS:
            raise DataError(f"ground must be one of {', '.join(GROUNDS)}, got {self.ground!r}")
        if not (self.speed > 0 and self.step_length > 0):
            raise DataError(f"speed {self.speed} m/s and step length {self.step_length} m must "
                            "be positive")
        if not 0.0 < self.double_support_fraction < 1.0:
            raise DataError(f"double_support_fraction {self.double_support_fraction}: must be "
                            "within (0, 1)")
        if self.mesh_intervals < 2:
            raise DataError(f"mesh_intervals {self.mesh_intervals}: at least 2")

    @property
    def step_time(self) -> float:
        """s, L / v (0.5 s)."""
        return self.step_length / self.speed

    @property
    def double_support_time(self) -> float:
        """s, from heel strike to the other foot's toe-off."""
        return self.double_support_fraction * self.step_time

    @property
    def stride_length(self) -> float:
        """m, two steps."""
        return 2.0 * self.step_length

    def torque_limit(self, coordinate: str) -> float | None:
        """N m of a coordinate (``hip_flexion_r``, ``lumbar``, ...), None for the pelvis's."""
        for joint, limit in self.torque_limits:
            if coordinate.startswith(joint):
                return float(limit)
        return None

    def toe_off_on_mesh(self) -> bool:
        """Whether toe-off (the double support's end) is a mesh point."""
        position = self.double_support_fraction * self.mesh_intervals
        return math.isclose(position, round(position), abs_tol=1e-9)

    def reduced(self, mesh_intervals: int = 10, tolerance: float = 1e-4) -> Gait2DSpec:
        """This spec on a coarser mesh (the CI's reduced solve)."""
        return replace(self, mesh_intervals=mesh_intervals, tolerance=tolerance)
