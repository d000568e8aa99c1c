"""The planar skeleton, its 16 muscles, and the CasADi functions of the predictive 2-D gait.

Skeleton: the toolkit's ``moco_2d_gait`` (10 DOF; docs/scenarios/gait2d.md states the
difference from the seed's 12) with ``bifemsh`` dropped and the muscles' lower control bound
0 (the seed's Eq. 8: 0 ≤ f ≤ f_max). The mechanics — inverse dynamics (recursive
Newton–Euler with external loads), kinematics, centres of mass, contact spheres — are the
toolkit's own (:mod:`staticdyn.model.multibody`, :mod:`staticdyn.model.contact`).

Muscles (seed Eq. 9): f_max their max isometric forces, R their moment arms (−∂l/∂q,
:func:`staticdyn.model.paths.muscle_paths`) at the standing pose, kept constant, on the hip,
knee and ankle rows.

Ground reaction by the zero-moment point (seed §3, Eqs. 2–4), planar: inverse dynamics without
any ground load gives the load the ground must supply — the pelvis's generalized forces
(pelvis_tx, pelvis_ty: the force F°; pelvis_tilt: its moment about the pelvis origin, moved to
the ground origin as M°_z = τ_tilt + (p_pelvis × F°)_z); the ZMP on the floor (y = 0) is
x_zmp = M°_z / F°_y (Eq. 2, the seed's z being this model's x), and the ground reaction is
F° applied there with no free moment (Eqs. 3–4). The feet receive it as the step's phases say
(:mod:`.problem`); the joint torques are the inverse dynamics with those loads (Eq. 1, step 5
of §3), whose pelvis rows vanish when the feet's loads add up to F° and M°_z. A load F at
(x, 0) is applied as F at the ground origin plus the torque x F_y (the same generalized
forces, and no division by F_y).

Vectors: x = [q (10), q̇ (10)], u = [q̈ (10), f (16)] (rad, m, s; N).
"""

from __future__ import annotations

import functools
from dataclasses import replace

import casadi
import numpy as np

from staticdyn.model.builtin import load_model
from staticdyn.model.contact import contact_forces_function
from staticdyn.model.model import Model
from staticdyn.model.multibody import inverse_dynamics_function, symbolic
from staticdyn.scenarios.gait2d.spec import Gait2DSpec

__all__ = ["FEET", "GaitModel", "gait_model", "scenario_skeleton"]

#: The foot bodies, right then left (the ground reaction's bodies).
FEET = ("calcn_r", "calcn_l")
#: Contact points of a foot, as spheres of the model: the heel and the forefoot sphere's lowest
#: point in the calcaneus frame (a fixed body point: the foot pivots about it).
_FOOT_SPHERES = {"heel": "heel", "toe": "front"}


def scenario_skeleton(spec: Gait2DSpec) -> Model:
    """``spec.model`` without ``spec.dropped_muscles``, every muscle's control bounds [0, 1]."""
    base = load_model(spec.model)
    muscles = tuple(replace(m, min_control=0.0, max_control=1.0,
                            parameters={**m.parameters, "min_control": 0.0})
                    for m in base.muscles if m.name not in spec.dropped_muscles)
    missing = set(spec.dropped_muscles) - set(base.muscle_names)
    if missing:
        from staticdyn.errors import DataError

        raise DataError(f"model {spec.model!r} has no muscles {sorted(missing)}")
    return replace(base, name=f"{base.name} (gait2d: {len(muscles)} muscles)", muscles=muscles)


class GaitModel:
    """The scenario's model and functions, built once per spec (use :func:`gait_model`).

    Attributes
    ----------
    spec, skeleton : the spec and its Model.
    coordinates : coordinate names (10); joints : the 7 torque-carrying ones (hips, knees,
        ankles, lumbar); muscle_joints : the 6 the muscles cross (Eq. 9's rows).
    muscles : muscle names (16, right leg then left); max_forces : (16,) N, f_max.
    moment_arms : (6, 16) m, constant R on :attr:`muscle_joints` (τ = R f).
    moment_arms_full : (10, 16) m, the same in all coordinates (zero rows elsewhere).
    foot_points : {"heel"|"toe": (x, y) m in the calcaneus frame}.
    flat_foot_length : m, horizontal heel-to-toe distance with both points on the floor.
    functions (casadi.Function, SX):
        ``ground`` (q, qd, qdd) → (F°_x, F°_y, M°_z about the ground origin) N, N m;
        ``loaded_torques`` (q, qd, qdd, loads) → τ (10,) with the feet's loads
        [F_x, F_y, M_z]_right, [...]_left (N, N m about the ground origin; a force F at
        (x, 0) is M_z = x F_y);
        ``contact_torques`` (q, qd, qdd) → τ (10,) with the contact spheres' loads;
        ``contact_loads`` (q, qd) → per foot (F_x, F_y, M_z about the ground origin) (6,);
        ``foot_point_function`` (q) → [heel_r, toe_r, heel_l, toe_l] (x, y) (8,) m.
    """

    def __init__(self, spec: Gait2DSpec) -> None:
        self.spec = spec
        self.skeleton = skeleton = scenario_skeleton(spec)
        self.coordinates = skeleton.coordinate_names
        self.joints = tuple(c for c in self.coordinates if spec.torque_limit(c) is not None)
        self.muscle_joints = tuple(c for c in self.joints if c != "lumbar")
        self.muscles = skeleton.muscle_names
        self.max_forces = np.array([m.max_isometric_force for m in skeleton.muscles])
        self.moment_arms_full = self._standing_moment_arms()
        rows = [self.coordinates.index(c) for c in self.muscle_joints]
        self.moment_arms = self.moment_arms_full[rows]
        self.foot_points = self._foot_points()
        heel, toe = self.foot_points["heel"], self.foot_points["toe"]
        self.flat_foot_length = float(np.hypot(*(np.subtract(toe, heel))))
        self._build()

    # -- pieces -------------------------------------------------------------------------
    def index(self, coordinate: str) -> int:
        return self.coordinates.index(coordinate)

    def _standing_moment_arms(self) -> np.ndarray:
        """(10, 16) m at the standing pose (pelvis at rest, joint angles spec.standing_pose)."""
        from staticdyn.model.paths import muscle_paths

        q = np.full((1, len(self.coordinates)), float(self.spec.standing_pose))
        for name in ("pelvis_tilt", "pelvis_tx", "pelvis_ty"):
            q[0, self.index(name)] = 0.0
        arms = muscle_paths(self.skeleton, q)["moment_arms"][0].T  # (n_coordinates, n_m)
        arms[np.abs(arms) < 1e-12] = 0.0  # rounding of the pelvis rows
        return arms

    def _foot_points(self) -> dict[str, tuple[float, float]]:
        points = {}
        spheres = {g.name: g for g in self.skeleton.contact_geometry}
        for point, sphere in _FOOT_SPHERES.items():
            geometry = spheres[f"{sphere}_r"]
            x, y, _ = geometry.location
            points[point] = (float(x), float(y) - float(geometry.radius))
        return points

    def _build(self) -> None:
        skeleton = self.skeleton
        s = symbolic(skeleton)
        q, qd, qdd = s.q, s.qd, s.qdd
        empty = casadi.SX(0, 1)
        free = inverse_dynamics_function(skeleton)(q, qd, qdd, empty, empty, empty)
        force = casadi.vertcat(free[self.index("pelvis_tx")], free[self.index("pelvis_ty")])
        pelvis = s.origin["pelvis"]
        moment = (free[self.index("pelvis_tilt")] + pelvis[0] * force[1]
                  - pelvis[1] * force[0])  # M°_z about the ground origin
        ground = casadi.vertcat(force, moment)
        loads = casadi.SX.sym("loads", 6)  # per foot: F_x, F_y N, M_z N m about the origin
        zero = casadi.SX.zeros(1)
        torques = inverse_dynamics_function(skeleton, FEET)(
            q, qd, qdd, casadi.vertcat(loads[0], loads[1], zero, loads[3], loads[4], zero),
            casadi.SX.zeros(6), casadi.vertcat(zero, zero, loads[2], zero, zero, loads[5]))
        self.ground = casadi.Function("gait2d_zmp_load", [q, qd, qdd], [ground],
                                      ["q", "qd", "qdd"], ["load"])
        self.loaded_torques = casadi.Function("gait2d_loaded_torques", [q, qd, qdd, loads],
                                              [torques], ["q", "qd", "qdd", "loads"], ["tau"])

        points = []
        for side in ("r", "l"):
            rotation, origin = s.rotation[f"calcn_{side}"], s.origin[f"calcn_{side}"]
            for name in ("heel", "toe"):
                local = casadi.DM([*self.foot_points[name], 0.0])
                points.append((origin + casadi.mtimes(rotation, local))[:2])
        self.foot_point_function = casadi.Function("gait2d_foot_points", [q],
                                                   [casadi.vertcat(*points)], ["q"], ["points"])

        contact, bodies = contact_forces_function(skeleton)
        contact_force, contact_point = contact(q, qd)
        k = len(bodies)
        contact_tau = inverse_dynamics_function(skeleton, bodies)(
            q, qd, qdd, contact_force, contact_point, casadi.SX.zeros(3 * k))
        per_foot = []
        for foot in FEET:
            members = [i for i, body in enumerate(bodies) if body == foot]
            fx = sum(contact_force[3 * i] for i in members)
            fy = sum(contact_force[3 * i + 1] for i in members)
            mz = sum(contact_point[3 * i] * contact_force[3 * i + 1]
                     - contact_point[3 * i + 1] * contact_force[3 * i] for i in members)
            per_foot += [fx, fy, mz]
        self.contact_torques = casadi.Function("gait2d_contact_torques", [q, qd, qdd],
                                               [contact_tau], ["q", "qd", "qdd"], ["tau"])
        self.contact_loads = casadi.Function("gait2d_contact_loads", [q, qd],
                                             [casadi.vertcat(*per_foot)], ["q", "qd"],
                                             ["loads"])

    # -- numbers ------------------------------------------------------------------------
    def zmp_of(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, float]:
        """((F°_x, F°_y) N, x_zmp m) of one pose (the seed's Eq. 2)."""
        fx, fy, mz = np.asarray(self.ground(q, qd, qdd), dtype=float).reshape(-1)
        return np.array([fx, fy]), float(mz / fy)

    def centre_of_mass(self, q: np.ndarray) -> np.ndarray:
        """(3,) m, the whole-body centre of mass in ground."""
        from staticdyn.model.multibody import forward_kinematics_function

        return np.asarray(forward_kinematics_function(self.skeleton)(q)[3],
                          dtype=float).reshape(-1)

    def foot_positions(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """{"heel_r", "toe_r", "heel_l", "toe_l": (x, y) m} of one pose."""
        values = np.asarray(self.foot_point_function(q), dtype=float).reshape(4, 2)
        return dict(zip(("heel_r", "toe_r", "heel_l", "toe_l"), values, strict=True))

    def mirror_index(self) -> list[int]:
        """Coordinate indices with right and left swapped (pelvis, lumbar: themselves)."""
        from staticdyn.gait.mirror import mirror_name

        names = list(self.coordinates)
        return [names.index(mirror_name(c) or c) for c in names]

    def muscle_mirror_index(self) -> list[int]:
        from staticdyn.gait.mirror import mirror_name

        names = list(self.muscles)
        return [names.index(mirror_name(m) or m) for m in names]


@functools.lru_cache(maxsize=4)
def gait_model(spec: Gait2DSpec) -> GaitModel:
    """The cached :class:`GaitModel` of ``spec``."""
    return GaitModel(spec)
