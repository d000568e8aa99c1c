"""The maximum-height jump as data: the seed's Tables 1–2 and every choice where it is silent.

The seed (``max_height_jump.txt``, a student report) keeps its tables but lost all its
equations; each gap is filled here, once, with the reading note's suggestion unless said
otherwise (docs/scenarios/jump.md lists them). Nothing else in :mod:`staticdyn.scenarios.jump`
holds a modelling number.

Units: kg, m, rad, N, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

#: Named initial guesses (docs/scenarios/jump.md): the crouch held with weak or strong
#: excitations, the seed's hand-set baseline simulation, a straight line from the crouch to
#: upright (which converges to another, lower, local optimum: reported, not used by default).
GUESSES = ("crouch", "crouch-strong", "baseline", "linear")
#: The guesses ``staticdyn scenario jump`` solves from.
DEFAULT_GUESSES = ("crouch", "crouch-strong", "baseline")
DEFAULT_MESH_INTERVALS = 40
#: Excitation parametrisations: free per grid point, or the seed's 6 equal intervals (§3).
EXCITATIONS = ("continuous", "piecewise-constant")

__all__ = ["SegmentSpec", "MuscleSpec", "JumpSpec", "SEED_SEGMENTS", "SEED_MUSCLES",
           "SEED_LEG_MASS", "SEED_SEQUENCE"]


@dataclass(frozen=True)
class SegmentSpec:
    """One rigid segment: ``mass`` kg, ``length`` m (joint to joint)."""

    name: str
    mass: float
    length: float


@dataclass(frozen=True)
class MuscleSpec:
    """One musculotendon actuator (seed Table 2) and its path (seed Table 3, reading note).

    Attributes
    ----------
    name : seed abbreviation (SOL, OPF, TA, GAS, VAS, HAMS).
    pennation_angle_at_optimal : α0, rad.
    optimal_fiber_length : L0M, m.
    max_isometric_force : F0M, N.
    tendon_slack_length : LsT, m.
    tendon_strain_at_one_norm_force : ε0T, tendon strain at F0M (fraction, not %).
    path_type : seed Table 3's model: ``T1`` monoarticular, ``T2`` "biarticular" pulley,
        ``T3`` circular pulley at the knee.
    ankle_moment_arm, knee_moment_arm : m, signed generalized moment arms -∂l_MT/∂q about
        ``ankle_angle`` (dorsiflexion +) and ``knee_angle`` (extension +): a plantarflexor's
        ankle arm is negative, a knee extensor's knee arm positive.
    """

    name: str
    pennation_angle_at_optimal: float
    optimal_fiber_length: float
    max_isometric_force: float
    tendon_slack_length: float
    tendon_strain_at_one_norm_force: float
    path_type: str
    ankle_moment_arm: float = 0.0
    knee_moment_arm: float = 0.0


#: Seed Table 1 (foot, shank, thigh: mass kg, length m).
SEED_SEGMENTS = (
    SegmentSpec("foot", 2.2, 0.175),  # seed Table 1
    SegmentSpec("shank", 7.5, 0.435),  # seed Table 1
    SegmentSpec("thigh", 15.15, 0.400),  # seed Table 1
)
#: kg, the seed's one-leg model (Table 1's sum).
SEED_LEG_MASS = sum(segment.mass for segment in SEED_SEGMENTS)


def _muscle(name, alpha_deg, l0, f0, lts, strain_percent, path, ankle=0.0, knee=0.0):
    return MuscleSpec(name, math.radians(alpha_deg), l0, f0, lts, strain_percent / 100.0, path,
                      ankle, knee)


#: Seed Table 2 (α0 deg, L0M m, F0M N, LsT m, ε0T %), paths of Table 3, constant moment arms of
#: the reading note (TA 0.04 m at the ankle; VAS radius 0.045 m, HAMS 0.03 m at the knee) except
#: SOL/OPF/GAS: 0.04 m, not the note's 0.05 m (with 0.05 m SOL's 34 mm fibres reach 90°
#: pennation 37° of plantarflexion from their optimal length; docs/scenarios/jump.md).
#: GAS acts at the ankle only and HAMS at the knee only (Table 3).
SEED_MUSCLES = (
    _muscle("SOL", 20.0, 0.034, 4235.0, 0.360, 2.5, "T1", ankle=-0.04),  # seed Table 2
    _muscle("OPF", 10.0, 0.036, 3590.0, 0.405, 2.6, "T1", ankle=-0.04),  # seed Table 2
    _muscle("TA", 5.0, 0.070, 1400.0, 0.265, 2.7, "T1", ankle=0.04),  # seed Table 2
    _muscle("GAS", 12.0, 0.062, 2370.0, 0.411, 3.9, "T2", ankle=-0.04),  # seed Table 2
    _muscle("VAS", 10.0, 0.090, 5400.0, 0.206, 3.0, "T3", knee=0.045),  # seed Table 2
    _muscle("HAMS", 9.0, 0.106, 2350.0, 0.390, 2.6, "T2", knee=-0.03),  # seed Table 2
)

#: Seed §4.3's hand-set sequence: (muscle, the equal intervals (1-based, of 6) it is on) pairs:
#: HAMS at the 2nd, VAS for the last four, SOL and OPF for the last half, GAS "finally" (6th).
SEED_SEQUENCE = (("HAMS", (2,)), ("VAS", (3, 4, 5, 6)), ("SOL", (4, 5, 6)),
                 ("OPF", (4, 5, 6)), ("GAS", (6,)), ("TA", ()))


@dataclass(frozen=True)
class JumpSpec:
    """Everything the jump is built from.

    Attributes
    ----------
    segments, muscles : seed Tables 1–2.
    body_mass : kg, total; above the leg's 24.85 kg the rest is a point mass at the hip
        (``--body-mass``); None: the seed's leg alone.
    gravity : m/s².
    crouch_knee_flexion, crouch_ankle_dorsiflexion : rad, the static initial posture (reading
        note: knee 90°, ankle 20° dorsiflexed), held by the least activations (Σ a²) that
        keep it static; the note's a = a_min is not static (the leg falls). The ankle angle
        None (the default): the dorsiflexion that puts the whole-body COM
        ``crouch_com_margin`` in front of the heel in the static crouch (22° for the leg
        alone; with the note's 20° the sunk heel tilts the COM behind the heel and the toe
        would have to pull).
    crouch_com_margin : m, see above.
    body_crouch_knee_flexion : rad, the crouch's knee flexion of :meth:`with_body_mass`.
    minimum_activation : a_min of the seed's Eq. 12; the excitation u ∈ [0, 1] enters A&P Eq. 2
        as a_min + (1 − a_min) u, so a stays ≥ a_min.
    rise_time_constant, fall_time_constant : s, A&P 2001 Eq. 2 (22 ms, 200 ms).
    max_contraction_velocity : optimal fiber lengths per second (10).
    reference_ankle_angle, reference_knee_angle : rad, the pose where every muscle-tendon
        length is l_ref = LsT + L0M cos α0 (fiber at optimal length, tendon slack);
        l_MT = l_ref − Σ r_j (q_j − q_ref,j) (reading note's constant-arm paths).
    heel_stiffness : N/m², heel contact F = k δ² (1 − c ẏ), δ the (smoothed) penetration.
    heel_damping : c, s/m.
    heel_smoothing : m, width of the smoothed max(0, −y).
    limit_stiffness, limit_steepness, knee_extension_limit, ankle_limits : passive joint-limit
        torques k (exp(−s (q − lower)) − exp(s (q − upper))), N m and 1/rad; limits rad.
    passive_fiber_strain_at_one_norm_force : DeGroote–Fregly passive curve (0.6, its default).
    baseline_interval : s, length of each of the seed's 6 equal intervals in the hand-set run
        (the seed does not give it).
    baseline_extra_time : s, how long the baseline is continued (last interval's excitations)
        when it has not left the ground after the 6 intervals.
    final_time_bounds : s, the free lift-off time.
    body_final_time_bounds : s, the free lift-off time of :meth:`with_body_mass`: at 75 kg the
        optimum creeps (rises quasi-statically onto the toes) before it pushes and lifts off
        after ~1.1 s; with the leg's 0.8 s bound the bound was active (docs/scenarios/jump.md).
    sequence : (muscle, intervals on) pairs of the hand-set baseline (seed §4.3).
    unilateral_toe : the toe's vertical force ≥ 0 (the pin pushes, never pulls, so the centre
        of pressure stays on the foot); off: the seed's hinge, bilateral.
    free_crouch : the crouch's foot and ankle angles, activations and fiber lengths are
        decision variables (the knee's flexion stays the spec's), held static at the start
        (q̇ = 0, q̈ = 0, ȧ = 0, ṽM = 0): the static crouch at that knee flexion from which the
        jump goes highest. Off (the default): the fixed crouch of ``crouch_*``. From the
        fixed crouch the 75-kg optimum first creeps (load off the heel, heel raised at
        near-zero speed) and only then pushes; a free static start was tried against that
        and does not remove it (it still creeps, from a crouch on the toes;
        docs/scenarios/jump.md).
    squat_jump : a squat jump: the centre of mass never moves down (ẏ_com ≥ 0) and the knee
        only extends (knee speed ≥ 0): no countermovement and no rocking on the heel spring,
        which the optimizer otherwise finds from some guesses (pumping energy until the
        latest lift-off allowed, or rising on the toes while flexing the knee further).
    """

    segments: tuple[SegmentSpec, ...] = SEED_SEGMENTS
    muscles: tuple[MuscleSpec, ...] = SEED_MUSCLES
    body_mass: float | None = None
    gravity: float = 9.80665
    crouch_knee_flexion: float = math.radians(90.0)
    crouch_ankle_dorsiflexion: float | None = None
    crouch_com_margin: float = 0.02
    body_crouch_knee_flexion: float = math.radians(70.0)
    body_final_time_bounds: tuple[float, float] = (0.1, 3.0)
    minimum_activation: float = 0.01
    rise_time_constant: float = 0.022
    fall_time_constant: float = 0.200
    max_contraction_velocity: float = 10.0
    reference_ankle_angle: float = math.radians(20.0)
    reference_knee_angle: float = math.radians(-65.0)
    heel_stiffness: float = 1.0e7
    heel_damping: float = 0.5
    heel_smoothing: float = 1.0e-4
    limit_stiffness: float = 2.0
    limit_steepness: float = 50.0
    knee_extension_limit: float = math.radians(0.0)
    ankle_limits: tuple[float, float] = (math.radians(-20.0), math.radians(45.0))
    passive_fiber_strain_at_one_norm_force: float = 0.6
    baseline_interval: float = 0.1
    baseline_extra_time: float = 0.5
    final_time_bounds: tuple[float, float] = (0.1, 0.8)
    sequence: tuple[tuple[str, tuple[int, ...]], ...] = SEED_SEQUENCE
    squat_jump: bool = True
    unilateral_toe: bool = True
    free_crouch: bool = False

    def __post_init__(self) -> None:
        from staticdyn.errors import DataError

        if self.body_mass is not None and not self.body_mass >= self.leg_mass:
            raise DataError(f"--body-mass {self.body_mass} kg: must be at least the leg's "
                            f"{self.leg_mass:.2f} kg (seed Table 1)")

    @property
    def leg_mass(self) -> float:
        """kg, the segments' sum."""
        return sum(segment.mass for segment in self.segments)

    @property
    def point_mass(self) -> float:
        """kg at the hip (0 for the seed's leg alone)."""
        return 0.0 if self.body_mass is None else float(self.body_mass) - self.leg_mass

    @property
    def total_mass(self) -> float:
        """kg."""
        return self.leg_mass + self.point_mass

    @property
    def muscle_names(self) -> tuple[str, ...]:
        return tuple(muscle.name for muscle in self.muscles)

    def with_body_mass(self, body_mass: float | None) -> JumpSpec:
        """This spec with another ``body_mass`` (kg or None). With a body mass the crouch's
        knee flexion is ``body_crouch_knee_flexion``: the point mass at the hip cannot be held
        statically at 90° (TA cannot balance the plantarflexors' passive force at the ~40° of
        dorsiflexion that brings the COM over the foot), and the free lift-off time is bounded
        by ``body_final_time_bounds``."""
        if body_mass is None:
            return replace(self, body_mass=None)
        return replace(self, body_mass=body_mass,
                       crouch_knee_flexion=self.body_crouch_knee_flexion,
                       final_time_bounds=self.body_final_time_bounds)
