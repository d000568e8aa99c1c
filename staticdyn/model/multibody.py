"""Multibody mechanics of a :class:`Model` as CasADi functions.

Forward kinematics of every body frame, body velocities and accelerations, centre of mass,
inverse dynamics by recursive Newton-Euler on the joint tree (with external loads applied at
points in ground, and gravity), joint reaction loads, and the mass matrix. Every function is
built once per model (cached) as a ``casadi.Function`` of SX expressions; evaluate over many
frames with :func:`evaluate_frames` (``Function.map``).

A designed model's numbers (frame translations, masses, centres of mass, inertias) may be SX
expressions of design parameters (:mod:`staticdyn.model.parametric`); its functions then take
them as a last input ``design``.

Conventions (as OpenSim/Simbody): a joint connects its parent frame F (an offset frame on the
parent body) to its child frame M (an offset frame on the child body); ``X_FM(q)`` is the joint
transform. CustomJoint rotations are applied in sequence about body-fixed axes, translations are
along axes of F. Offset-frame orientations are body-fixed X-Y-Z angles. Quantities are in ground.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi
import numpy as np

from staticdyn.errors import UnsupportedModelError
from staticdyn.model.evaluation import evaluate_frames as evaluate_frames  # re-exported
from staticdyn.model.evaluation import register
from staticdyn.model.functions import evaluate
from staticdyn.model.model import GROUND, Joint, Model
from staticdyn.model.parametric import (
    design_arguments,
    design_inputs,
    inertia_tensor,
    is_designed,
    total_mass,
    vector,
)

SX = casadi.SX


# ----------------------------------------------------------------------------------------------
# rotations
# ----------------------------------------------------------------------------------------------
def axis_rotation(axis: Any, angle: Any) -> SX:
    """Rotation matrix (3, 3) of ``angle`` (rad) about unit ``axis`` (Rodrigues; exact
    elementary rotations about ±x, ±y, ±z, with structural zeros and ones)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    nonzero = np.flatnonzero(axis)
    if nonzero.size == 1:
        k = int(nonzero[0])
        i, j = (k + 1) % 3, (k + 2) % 3
        cos, sin = casadi.cos(angle), float(np.sign(axis[k])) * casadi.sin(angle)
        rotation = SX.eye(3)
        rotation[i, i], rotation[i, j], rotation[j, i], rotation[j, j] = cos, -sin, sin, cos
        return rotation
    cross = SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]],
                         [-axis[1], axis[0], 0]]))
    outer = SX(np.outer(axis, axis))
    return casadi.cos(angle) * SX.eye(3) + casadi.sin(angle) * cross + (
        1 - casadi.cos(angle)) * outer


def body_fixed_xyz(angles: Any) -> np.ndarray:
    """Rotation (3, 3) for body-fixed X-Y-Z angles (rad), OpenSim's frame orientation."""
    a, b, c = (float(v) for v in angles)
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rx @ ry @ rz


def vee(skew: SX) -> SX:
    """Vector (3,) of the skew-symmetric part of a (3, 3) matrix."""
    return 0.5 * casadi.vertcat(skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0],
                                skew[1, 0] - skew[0, 1])


def inertia_matrix(inertia: Any) -> np.ndarray:
    """(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) → symmetric (3, 3) matrix."""
    xx, yy, zz, xy, xz, yz = (float(v) for v in inertia)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


# ----------------------------------------------------------------------------------------------
# joint transforms
# ----------------------------------------------------------------------------------------------
def joint_transform(joint: Joint, q: dict[str, Any]) -> tuple[SX, SX]:
    """``R_FM`` (3, 3) and ``p_FM`` (3,) of a joint, as expressions of its coordinates.

    Parameters
    ----------
    joint : the joint.
    q : coordinate name → expression (rad or m).
    """
    if joint.kind == "WeldJoint":
        return SX.eye(3), SX.zeros(3)
    if joint.kind == "PinJoint":
        return axis_rotation([0, 0, 1], q[joint.coordinates[0].name]), SX.zeros(3)
    if joint.kind == "PlanarJoint":
        rz, tx, ty = (q[c.name] for c in joint.coordinates)
        return axis_rotation([0, 0, 1], rz), casadi.vertcat(tx, ty, 0)
    if joint.kind != "CustomJoint":
        raise UnsupportedModelError(f"joint {joint.name!r}: type {joint.kind} not supported")
    rotation = SX.eye(3)
    translation = SX.zeros(3)
    for index, axis in enumerate(joint.transform_axes):
        if len(axis.coordinates) > 1:
            raise UnsupportedModelError(
                f"joint {joint.name!r} axis {axis.name}: functions of several coordinates are "
                "not supported")
        argument = q[axis.coordinates[0]] if axis.coordinates else SX(0)
        value = evaluate(axis.function, argument)
        if index < 3:
            rotation = casadi.mtimes(rotation, axis_rotation(axis.axis, value))
        else:
            direction = np.asarray(axis.axis, dtype=float)
            translation = translation + value * SX(direction / np.linalg.norm(direction))
    return rotation, translation


def joint_velocity(joint: Joint, q: dict[str, Any], qd: dict[str, Any]) -> tuple[SX, SX]:
    """Angular velocity of M relative to F and ``d/dt p_FM`` (3,) each, both in F.

    Built from the joint's structure (Ṙ_FM R_FMᵀ of a sequence of body-fixed rotations is a
    sum of the rotated axes times the angle rates) rather than by differentiating ``R_FM``, so
    the expressions are exact and short: a pin joint's angular velocity is ``(0, 0, q̇)``.

    Parameters
    ----------
    joint : the joint.
    q, qd : coordinate name → value and speed expressions.
    """
    if joint.kind == "WeldJoint":
        return SX.zeros(3), SX.zeros(3)
    if joint.kind == "PinJoint":
        return casadi.vertcat(0, 0, qd[joint.coordinates[0].name]), SX.zeros(3)
    if joint.kind == "PlanarJoint":
        rz, tx, ty = (qd[c.name] for c in joint.coordinates)
        return casadi.vertcat(0, 0, rz), casadi.vertcat(tx, ty, 0)
    if joint.kind != "CustomJoint":
        raise UnsupportedModelError(f"joint {joint.name!r}: type {joint.kind} not supported")
    rotation = SX.eye(3)
    angular = SX.zeros(3)
    linear = SX.zeros(3)
    for index, axis in enumerate(joint.transform_axes):
        if len(axis.coordinates) > 1:
            raise UnsupportedModelError(
                f"joint {joint.name!r} axis {axis.name}: functions of several coordinates are "
                "not supported")
        direction = np.asarray(axis.axis, dtype=float)
        direction = SX(direction / np.linalg.norm(direction))
        if axis.coordinates:
            argument = q[axis.coordinates[0]]
            value = evaluate(axis.function, argument)
            rate = casadi.jtimes(value, argument, qd[axis.coordinates[0]])
        else:
            value, rate = evaluate(axis.function, SX(0)), SX(0)
        if index < 3:
            angular = angular + casadi.mtimes(rotation, direction) * rate
            rotation = casadi.mtimes(rotation, axis_rotation(axis.axis, value))
        else:
            linear = linear + rate * direction
    return angular, linear


# ----------------------------------------------------------------------------------------------
# the symbolic model
# ----------------------------------------------------------------------------------------------
@dataclass
class Symbolic:
    """SX symbols and expressions of a model's kinematics (built once, cached).

    ``rotation[b]`` (3, 3), ``origin[b]`` (3,), ``com[b]`` (3,) in ground as functions of ``q``;
    ``joint_origin[j]`` (3,) the child frame M origin; ``joint_partials[j]`` (6, n_j) the
    partial angular (rows 0-2) and linear (rows 3-5, of the point at M) velocities of the child
    relative to the parent with respect to the joint's coordinate speeds;
    ``joint_frame[j]`` (R_F (3, 3), p_FM in ground (3,)) the parent frame's orientation and the
    vector from the F to the M origin; ``joint_relative[j]`` (ω, v, ω̇, v̇) the child's angular
    velocity relative to the parent and the velocity of M's origin relative to F, expressed in F
    (so ``v = d/dt p_FM`` in F), with their derivatives in F (functions of q, q̇, q̈).
    """

    q: SX
    qd: SX
    qdd: SX
    rotation: dict[str, SX]
    origin: dict[str, SX]
    com: dict[str, SX]
    joint_origin: dict[str, SX]
    joint_partials: dict[str, SX]
    joint_coordinate_indices: dict[str, list[int]]
    joint_frame: dict[str, tuple[SX, SX]] = field(default_factory=dict)
    joint_relative: dict[str, tuple[SX, SX, SX, SX]] = field(default_factory=dict)


def _z_offset(orientation: Any) -> float | None:
    """The angle of an offset frame's orientation if it is a rotation about z, else None."""
    a, b, c = (float(v) for v in orientation)
    return c if a == 0.0 and b == 0.0 else None


def _joint_z_angle(joint: Joint, q: dict[str, Any]) -> SX | None:
    """The angle of ``R_FM`` if the joint only rotates about F's z axis (pin, planar, weld, or a
    custom joint whose rotations are about ±z or constant zero), else None."""
    if joint.kind == "WeldJoint":
        return SX(0)
    if joint.kind == "PinJoint":
        return q[joint.coordinates[0].name]
    if joint.kind == "PlanarJoint":
        return q[joint.coordinates[0].name]
    if joint.kind != "CustomJoint":
        return None
    angle = SX(0)
    for axis in joint.transform_axes[:3]:
        if len(axis.coordinates) > 1:
            return None
        argument = q[axis.coordinates[0]] if axis.coordinates else SX(0)
        value = evaluate(axis.function, argument)
        if isinstance(value, SX) and value.is_zero() or not isinstance(value, SX) \
                and float(value) == 0.0:
            continue
        direction = np.asarray(axis.axis, dtype=float)
        direction = direction / np.linalg.norm(direction)
        if direction[0] != 0.0 or direction[1] != 0.0:
            return None
        angle = angle + float(np.sign(direction[2])) * value
    return angle


def _rotation_about_z(angle: SX) -> SX:
    return axis_rotation([0.0, 0.0, 1.0], angle)


def build_symbolic(model: Model) -> Symbolic:
    """Forward kinematics of every body as SX expressions of the coordinates."""
    n = model.n_coordinates
    q = SX.sym("q", n)
    qd = SX.sym("qd", n)
    qdd = SX.sym("qdd", n)
    index = {name: i for i, name in enumerate(model.coordinate_names)}
    q_by_name = {name: q[i] for name, i in index.items()}
    qd_by_name = {name: qd[i] for name, i in index.items()}
    rotation: dict[str, SX] = {GROUND: SX.eye(3)}
    origin: dict[str, SX] = {GROUND: SX.zeros(3)}
    com: dict[str, SX] = {}
    joint_origin: dict[str, SX] = {}
    joint_partials: dict[str, SX] = {}
    joint_indices: dict[str, list[int]] = {}
    joint_frame: dict[str, tuple[SX, SX]] = {}
    joint_relative: dict[str, tuple[SX, SX, SX, SX]] = {}
    # Frames that only rotate about the ground's z axis (planar models) keep their angle, so
    # that a chain's rotation is Rz(sum of angles), not a product of matrices: the same
    # numbers, shorter expressions and derivatives.
    angle: dict[str, SX | None] = {GROUND: SX(0)}
    for joint in model.joints:
        frame, child = joint.parent_frame, joint.child_frame
        parent_rotation = rotation[frame.parent]
        origin_f = origin[frame.parent] + casadi.mtimes(parent_rotation,
                                                        vector(frame.translation))
        offset_f, offset_b = _z_offset(frame.orientation), _z_offset(child.orientation)
        angle_f = angle_m = angle_b = None
        if angle[frame.parent] is not None and offset_f is not None:
            angle_f = angle[frame.parent] + offset_f
            rotation_f = _rotation_about_z(angle_f)
        else:
            rotation_f = casadi.mtimes(parent_rotation, SX(body_fixed_xyz(frame.orientation)))
        rotation_fm, position_fm = joint_transform(joint, q_by_name)
        joint_angle = _joint_z_angle(joint, q_by_name)
        if angle_f is not None and joint_angle is not None:
            angle_m = angle_f + joint_angle
            rotation_m = _rotation_about_z(angle_m)
        else:
            rotation_m = casadi.mtimes(rotation_f, rotation_fm)
        origin_m = origin_f + casadi.mtimes(rotation_f, position_fm)
        if angle_m is not None and offset_b is not None:
            angle_b = angle_m - offset_b
            rotation_b = _rotation_about_z(angle_b)
        else:
            rotation_b = casadi.mtimes(rotation_m, SX(body_fixed_xyz(child.orientation)).T)
        origin_b = origin_m - casadi.mtimes(rotation_b, vector(child.translation))
        body = model.body(joint.child_body)
        angle[body.name] = angle_b
        rotation[body.name] = rotation_b
        origin[body.name] = origin_b
        com[body.name] = origin_b + casadi.mtimes(rotation_b, vector(body.mass_center))
        joint_origin[joint.name] = origin_m
        joint_frame[joint.name] = (rotation_f, casadi.mtimes(rotation_f, position_fm))
        indices = [index[c.name] for c in joint.coordinates]
        joint_indices[joint.name] = indices
        angular, linear = joint_velocity(joint, q_by_name, qd_by_name)
        if indices:
            joint_q = casadi.vertcat(*[q[i] for i in indices], *[qd[i] for i in indices])
            joint_rate = casadi.vertcat(*[qd[i] for i in indices], *[qdd[i] for i in indices])
            qd_joint = joint_q[len(indices):]
            joint_relative[joint.name] = (angular, linear,
                                          casadi.jtimes(angular, joint_q, joint_rate),
                                          casadi.jtimes(linear, joint_q, joint_rate))
            joint_partials[joint.name] = casadi.mtimes(
                casadi.diagcat(rotation_f, rotation_f),
                casadi.jacobian(casadi.vertcat(angular, linear), qd_joint))
        else:
            joint_relative[joint.name] = (angular, linear, SX.zeros(3), SX.zeros(3))
            joint_partials[joint.name] = SX.zeros(6, 0)
    return Symbolic(q, qd, qdd, rotation, origin, com, joint_origin, joint_partials,
                    joint_indices, joint_frame, joint_relative)


_CACHE: dict[int, tuple[Model, dict[str, Any]]] = {}


def cached(model: Model, key: str, build, *, persist: bool = False) -> Any:
    """Per-model cache of built functions (models are immutable).

    With ``persist`` (a ``casadi.Function``), the function is also kept in the disk cache
    (:mod:`staticdyn.cache`, keyed by the model's content, ``key`` and the code version):
    loaded from there when another process built it, saved there when built here, and
    registered for compiled evaluation (:mod:`staticdyn.model.evaluation`).
    """
    entry = _CACHE.get(id(model))
    if entry is None or entry[0] is not model:
        entry = (model, {})
        _CACHE[id(model)] = entry
    store = entry[1]
    if key not in store:
        persist = persist and not is_designed(model)
        store[key] = _persisted(model, key, build) if persist else build()
    return store[key]


def _persisted(model: Model, key: str, build) -> casadi.Function:
    """``build()`` through the disk cache."""
    from staticdyn import cache

    if not cache.cache_enabled():
        return build()
    digest = cached(model, "content_digest", lambda: cache.model_digest(model))
    entry_key = cache.entry_key(digest, key)
    function = cache.load_function(entry_key)
    if function is None:
        function = build()
        cache.save_function(entry_key, function)
    register(function, entry_key)
    return function


def symbolic(model: Model) -> Symbolic:
    """The model's cached :class:`Symbolic` kinematics."""
    return cached(model, "symbolic", lambda: build_symbolic(model))


# ----------------------------------------------------------------------------------------------
# public functions
# ----------------------------------------------------------------------------------------------
def forward_kinematics_function(model: Model) -> casadi.Function:
    """``casadi.Function`` q (n,) → origin (3 nb,), rotation (9 nb,), com (3 nb,), model_com (3,).

    Bodies in :attr:`Model.body_names` order; rotations flattened row by row (R00, R01, ...).
    A designed model's function takes ``design`` (n_design,) too.
    """
    def build():
        s = symbolic(model)
        names = model.body_names
        origin = casadi.vertcat(*[s.origin[b] for b in names])
        rotation = casadi.vertcat(*[casadi.reshape(s.rotation[b].T, 9, 1) for b in names])
        com = casadi.vertcat(*[s.com[b] for b in names])
        total = sum(model.body(b).mass * s.com[b] for b in names) / total_mass(model)
        extra, extra_names = design_inputs(model)
        return casadi.Function("forward_kinematics", [s.q, *extra],
                               [origin, rotation, com, total], ["q", *extra_names],
                               ["origin", "rotation", "com", "model_com"])
    return cached(model, "forward_kinematics", build, persist=True)


def _body_motion(model: Model):
    """Angular velocity, angular acceleration, COM velocity and acceleration and origin velocity
    per body (SX, in ground), by propagating velocities and accelerations down the joint tree
    (each body's from its parent's and its joint's relative motion)."""
    s = symbolic(model)
    zero = SX.zeros(3)
    # body → (ω, α, velocity and acceleration of the body origin)
    state: dict[str, tuple[SX, SX, SX, SX]] = {GROUND: (zero, zero, zero, zero)}

    def point_motion(omega, alpha, velocity, acceleration, offset):
        """Velocity and acceleration of the point at ``offset`` from a frame's origin."""
        spin = casadi.cross(omega, offset)
        return (velocity + spin,
                acceleration + casadi.cross(alpha, offset) + casadi.cross(omega, spin))

    motion = {}
    for joint in model.joints:
        omega_p, alpha_p, velocity_p, acceleration_p = state[joint.parent_frame.parent]
        rotation_p = s.rotation[joint.parent_frame.parent]
        offset_f = casadi.mtimes(rotation_p, vector(joint.parent_frame.translation))
        velocity_f, acceleration_f = point_motion(omega_p, alpha_p, velocity_p, acceleration_p,
                                                  offset_f)
        rotation_f, offset_m = s.joint_frame[joint.name]
        angular, linear, angular_rate, linear_rate = s.joint_relative[joint.name]
        omega_rel = casadi.mtimes(rotation_f, angular)
        velocity_rel = casadi.mtimes(rotation_f, linear)
        omega = omega_p + omega_rel
        alpha = alpha_p + casadi.cross(omega_p, omega_rel) + casadi.mtimes(rotation_f,
                                                                           angular_rate)
        velocity_m, acceleration_m = point_motion(omega_p, alpha_p, velocity_f, acceleration_f,
                                                  offset_m)
        velocity_m = velocity_m + velocity_rel
        acceleration_m = (acceleration_m + 2 * casadi.cross(omega_p, velocity_rel)
                          + casadi.mtimes(rotation_f, linear_rate))
        body = model.body(joint.child_body)
        rotation_b = s.rotation[body.name]
        offset_b = -casadi.mtimes(rotation_b, vector(joint.child_frame.translation))
        velocity_b, acceleration_b = point_motion(omega, alpha, velocity_m, acceleration_m,
                                                  offset_b)
        state[body.name] = (omega, alpha, velocity_b, acceleration_b)
        com_velocity, com_acceleration = point_motion(
            omega, alpha, velocity_b, acceleration_b,
            casadi.mtimes(rotation_b, vector(body.mass_center)))
        motion[body.name] = (omega, alpha, com_velocity, com_acceleration, velocity_b)
    return {name: motion[name] for name in model.body_names}


def body_velocities_function(model: Model) -> casadi.Function:
    """``casadi.Function`` (q, qd) → angular_velocity (3 nb,), origin_velocity (3 nb,),
    com_velocity (3 nb,), all in ground (rad/s, m/s)."""
    def build():
        s = symbolic(model)
        motion = cached(model, "body_motion", lambda: _body_motion(model))
        names = model.body_names
        extra, extra_names = design_inputs(model)
        return casadi.Function(
            "body_velocities", [s.q, s.qd, *extra],
            [casadi.vertcat(*[motion[b][0] for b in names]),
             casadi.vertcat(*[motion[b][4] for b in names]),
             casadi.vertcat(*[motion[b][2] for b in names])],
            ["q", "qd", *extra_names], ["angular_velocity", "origin_velocity", "com_velocity"])
    return cached(model, "body_velocities", build)


def _newton_euler(model: Model, applied: dict[str, tuple[SX, SX]]):
    """Backward pass: spatial force each joint transmits to its child subtree.

    ``applied[body] = (force, moment about ground origin)`` of loads other than gravity and
    inertia acting on the body. Returns joint name → (force (3,), moment about M origin (3,)).
    """
    s = symbolic(model)
    motion = cached(model, "body_motion", lambda: _body_motion(model))
    gravity = SX(np.asarray(model.gravity, dtype=float))
    total_force: dict[str, SX] = {}
    total_moment: dict[str, SX] = {}
    for name in model.body_names:
        body = model.body(name)
        omega, alpha, _, com_acceleration, _ = motion[name]
        rotation = s.rotation[name]
        inertia = casadi.mtimes([rotation, inertia_tensor(body.inertia), rotation.T])
        force = body.mass * (com_acceleration - gravity)
        moment = (casadi.cross(s.com[name], force) + casadi.mtimes(inertia, alpha)
                  + casadi.cross(omega, casadi.mtimes(inertia, omega)))
        if name in applied:
            force = force - applied[name][0]
            moment = moment - applied[name][1]
        total_force[name] = force
        total_moment[name] = moment
    transmitted = {}
    for joint in reversed(model.joints):
        child = joint.child_body
        force, moment = total_force[child], total_moment[child]
        if joint.parent_body != GROUND:
            total_force[joint.parent_body] = total_force[joint.parent_body] + force
            total_moment[joint.parent_body] = total_moment[joint.parent_body] + moment
        point = s.joint_origin[joint.name]
        transmitted[joint.name] = (force, moment - casadi.cross(point, force))
    return transmitted


def generalized_forces_from_transmitted(model: Model, transmitted) -> SX:
    """τ_j = S_jᵀ [moment; force] for every joint's coordinates, in model coordinate order."""
    s = symbolic(model)
    tau = [SX(0)] * model.n_coordinates
    for joint in model.joints:
        indices = s.joint_coordinate_indices[joint.name]
        if not indices:
            continue
        force, moment = transmitted[joint.name]
        projected = casadi.mtimes(s.joint_partials[joint.name].T, casadi.vertcat(moment, force))
        for k, i in enumerate(indices):
            tau[i] = projected[k]
    return casadi.vertcat(*tau)


def inverse_dynamics_function(model: Model, load_bodies: tuple[str, ...] = ()) -> casadi.Function:
    """``casadi.Function`` (q, qd, qdd, force, point, torque) → generalized forces (n,).

    Parameters
    ----------
    model : the model.
    load_bodies : bodies receiving external loads, one per load; the inputs ``force`` (3 k,) N,
        ``point`` (3 k,) m and ``torque`` (3 k,) N m are in ground, the force applied at the
        point (e.g. ground reaction forces at the centre of pressure).

    Returns
    -------
    casadi.Function whose output ``tau`` holds, per coordinate, the generalized force (N m or N)
    that produces the motion with gravity and the external loads: OpenSim's inverse dynamics.
    A designed model's function takes ``design`` (n_design,) last.
    """
    load_bodies = tuple(load_bodies)

    def build():
        s = symbolic(model)
        k = len(load_bodies)
        force = SX.sym("force", 3 * k)
        point = SX.sym("point", 3 * k)
        torque = SX.sym("torque", 3 * k)
        applied: dict[str, tuple[SX, SX]] = {}
        for i, body in enumerate(load_bodies):
            model.body(body)  # validates the name
            f, p, t = force[3 * i:3 * i + 3], point[3 * i:3 * i + 3], torque[3 * i:3 * i + 3]
            previous = applied.get(body, (SX.zeros(3), SX.zeros(3)))
            applied[body] = (previous[0] + f, previous[1] + casadi.cross(p, f) + t)
        transmitted = _newton_euler(model, applied)
        tau = generalized_forces_from_transmitted(model, transmitted)
        extra, extra_names = design_inputs(model)
        return casadi.Function("inverse_dynamics",
                               [s.q, s.qd, s.qdd, force, point, torque, *extra], [tau],
                               ["q", "qd", "qdd", "force", "point", "torque", *extra_names],
                               ["tau"])
    return cached(model, f"inverse_dynamics:{','.join(load_bodies)}", build, persist=True)


def mass_matrix_function(model: Model) -> casadi.Function:
    """``casadi.Function`` q (n,) → mass matrix M(q) (n, n), kg m² / kg (∂τ/∂q̈ of RNEA)."""
    def build():
        s = symbolic(model)
        tau = inverse_dynamics_function(model)(s.q, s.qd, s.qdd, SX(0, 1), SX(0, 1), SX(0, 1),
                                               *design_arguments(model))
        matrix = casadi.jacobian(tau, s.qdd)
        matrix = casadi.substitute(matrix, casadi.vertcat(s.qd, s.qdd),
                                   SX.zeros(2 * model.n_coordinates))
        extra, extra_names = design_inputs(model)
        return casadi.Function("mass_matrix", [s.q, *extra], [matrix], ["q", *extra_names],
                               ["M"])
    return cached(model, "mass_matrix", build)
