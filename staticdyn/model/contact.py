"""Smooth foot–ground contact: OpenSim's SmoothSphereHalfSpaceForce as CasADi functions.

Each :class:`~staticdyn.model.model.SmoothSphereHalfSpaceForce` of a model is a sphere (radius R,
centre fixed to a body) against a half-space (x > 0 of a frame fixed to a body or ground; the
floor of OpenSim's gait models is ground's half-space rotated −90° about z, so its x axis points
down and the walkable side is y > 0). The force is Serrancoli et al. 2019's smooth Hunt–Crossley
contact with smooth friction, exactly as Simbody's ``SmoothSphereHalfSpaceForceImpl::calcForce``
(simbody ``Simbody/src/SmoothSphereHalfSpaceForce.cpp``, used by OpenSim 4.6) computes it:

* normal n = R_GH x̂_H (the half-space frame's x axis in ground, pointing into the half-space);
  indentation δ = (c − o_H)·n + R with c the sphere centre and o_H the half-space origin;
* contact point p = c + R n − δ/2 n (midway between the surfaces, Sherman et al. 2011);
* v = velocity of the sphere body's station at p minus that of the half-space body's station;
  v_n = v·n, v_t = v − v_n n;
* Hertz: k = ½ E^(2/3), f_H = (4/3) k √(R k) (√(δ² + c_f))^(3/2) (½ + ½ tanh(b_d δ));
* Hunt–Crossley: f = f_H (1 + 3/2 c v_n) (½ + ½ tanh(b_v (v_n + 2/(3c))));
* friction: v_s = √(|v_t|² + c_f), v_r = v_s/v_trans,
  f_f = f (min(v_r, 1) (μ_d + 2 (μ_s − μ_d)/(1 + v_r²)) + μ_v v_s);
* the force on the half-space is F = f n + f_f v_t/v_s, applied at p; the sphere's body gets −F
  at p (what :func:`contact_forces_function` returns).

Parameters by OpenSim property name: ``stiffness`` E (N/m²), ``dissipation`` c (s/m),
``static_friction`` μ_s, ``dynamic_friction`` μ_d, ``viscous_friction`` μ_v (s/m),
``transition_velocity`` v_trans (m/s), ``constant_contact_force`` c_f (1e-5),
``hertz_smoothing`` b_d (1/m), ``hunt_crossley_smoothing`` b_v (s/m).

Pitfall: OpenSim 4.6 has no ``derivative_smoothing`` property (older Moco models, e.g.
``moco_2D_gait.osim``, carry one); 4.6 ignores it and uses ``constant_contact_force`` (default
1e-5). So does this module.
"""

from __future__ import annotations

from typing import Any

import casadi
import numpy as np

from staticdyn.errors import DataError
from staticdyn.model.model import GROUND, ContactGeometry, Model, SmoothSphereHalfSpaceForce
from staticdyn.model.multibody import body_fixed_xyz, cached, evaluate_frames, symbolic, vee
from staticdyn.model.parametric import design_inputs, vector

__all__ = ["DEFAULT_PARAMETERS", "contact_bodies", "contact_forces", "contact_forces_function",
           "contact_spheres"]

SX = casadi.SX

#: OpenSim 4.6 SmoothSphereHalfSpaceForce::constructProperties defaults.
DEFAULT_PARAMETERS: dict[str, float] = {
    "stiffness": 1.0,
    "dissipation": 0.0,
    "static_friction": 0.0,
    "dynamic_friction": 0.0,
    "viscous_friction": 0.0,
    "transition_velocity": 0.01,
    "constant_contact_force": 1e-5,
    "hertz_smoothing": 300.0,
    "hunt_crossley_smoothing": 50.0,
}


def _geometry(model: Model, name: str, kind: str, where: str) -> ContactGeometry:
    for geometry in model.contact_geometry:
        if geometry.name == name:
            if geometry.kind != kind:
                raise DataError(f"{where}: {name!r} is a {geometry.kind}, expected {kind}")
            return geometry
    raise DataError(f"{where}: model {model.name!r} has no contact geometry {name!r}")


def _parameters(force: SmoothSphereHalfSpaceForce) -> dict[str, float]:
    parameters = dict(DEFAULT_PARAMETERS)
    for key, value in force.parameters.items():
        if key in parameters:  # 'derivative_smoothing' and other names OpenSim 4.6 ignores
            parameters[key] = float(value)
    return parameters


def _station_velocity(model: Model, body: str, point: SX) -> SX:
    """Ground velocity (3,) of the station of ``body`` located at ground point ``point``."""
    if body == GROUND:
        return SX.zeros(3)
    s = symbolic(model)
    rotation = s.rotation[body]
    omega = vee(casadi.mtimes(casadi.jtimes(rotation, s.q, s.qd), rotation.T))
    origin_velocity = casadi.jtimes(s.origin[body], s.q, s.qd)
    return origin_velocity + casadi.cross(omega, point - s.origin[body])


def _frame(model: Model, frame: str) -> tuple[SX, SX]:
    s = symbolic(model)
    if frame != GROUND:
        model.body(frame)  # validates the name
    return s.rotation[frame], s.origin[frame]


def _sphere_geometry(model: Model, force: SmoothSphereHalfSpaceForce
                     ) -> tuple[SX, SX, SX, float, ContactGeometry, ContactGeometry]:
    """(sphere centre (3,) m, half-space normal n (3,), indentation δ (SX), radius m, sphere,
    half-space) of one contact force, in ground."""
    where = f"SmoothSphereHalfSpaceForce {force.name!r}"
    sphere = _geometry(model, force.sphere, "ContactSphere", where)
    half_space = _geometry(model, force.half_space, "ContactHalfSpace", where)
    if sphere.radius is None:
        raise DataError(f"{where}: sphere {sphere.name!r} has no radius")
    radius = float(sphere.radius)
    sphere_rotation, sphere_origin = _frame(model, sphere.frame)
    centre = sphere_origin + casadi.mtimes(sphere_rotation, vector(sphere.location))
    half_rotation, half_origin = _frame(model, half_space.frame)
    frame_rotation = body_fixed_xyz(half_space.orientation)
    normal = casadi.mtimes(half_rotation, SX(frame_rotation[:, 0]))  # x axis of the half-space
    plane_origin = half_origin + casadi.mtimes(half_rotation, vector(half_space.location))
    indentation = casadi.dot(centre - plane_origin, normal) + radius  # δ along n
    return centre, normal, indentation, radius, sphere, half_space


def _force_on_sphere(model: Model, force: SmoothSphereHalfSpaceForce) -> tuple[SX, SX]:
    """(force on the sphere's body (3,), N; application point (3,), m), both in ground."""
    centre, normal, indentation, radius, sphere, half_space = _sphere_geometry(model, force)
    p = _parameters(force)
    point = centre + radius * normal - 0.5 * indentation * normal  # midway (Sherman 2011)
    velocity = (_station_velocity(model, sphere.frame, point)
                - _station_velocity(model, half_space.frame, point))
    normal_velocity = casadi.dot(velocity, normal)
    tangential_velocity = velocity - normal_velocity * normal

    cf = p["constant_contact_force"]
    k = 0.5 * p["stiffness"] ** (2.0 / 3.0)
    hertz = ((4.0 / 3.0) * k * np.sqrt(radius * k)
             * casadi.sqrt(indentation**2 + cf) ** 1.5)  # Hertz, |δ| smoothed by c_f
    hertz = hertz * (0.5 + 0.5 * casadi.tanh(p["hertz_smoothing"] * indentation))  # δ > 0 step
    c = p["dissipation"]
    hunt_crossley = hertz * (1.0 + 1.5 * c * normal_velocity)  # Hunt–Crossley damping
    if c != 0.0:
        hunt_crossley = hunt_crossley * (0.5 + 0.5 * casadi.tanh(
            p["hunt_crossley_smoothing"] * (normal_velocity + 2.0 / (3.0 * c))))  # f ≥ 0 step
    # (c = 0: OpenSim's tanh(b_v (v_n + 2/(3c))) is tanh(+inf) = 1.)
    slip_speed = casadi.sqrt(casadi.sumsqr(tangential_velocity) + cf)
    relative_slip = slip_speed / p["transition_velocity"]
    static, dynamic = p["static_friction"], p["dynamic_friction"]
    friction = hunt_crossley * (
        casadi.fmin(relative_slip, 1.0)
        * (dynamic + 2.0 * (static - dynamic) / (1.0 + relative_slip**2))
        + p["viscous_friction"] * slip_speed)  # smooth Stribeck + viscous friction
    on_half_space = hunt_crossley * normal + friction * tangential_velocity / slip_speed
    return -on_half_space, point


def contact_bodies(model: Model) -> tuple[str, ...]:
    """Body of each contact sphere, in :attr:`Model.contact_forces` order."""
    bodies = []
    for force in model.contact_forces:
        sphere = _geometry(model, force.sphere, "ContactSphere",
                           f"SmoothSphereHalfSpaceForce {force.name!r}")
        bodies.append(sphere.frame)
    return tuple(bodies)


def contact_forces_function(model: Model) -> tuple[casadi.Function, tuple[str, ...]]:
    """Every SmoothSphereHalfSpaceForce of the model as one ``casadi.Function``.

    Parameters
    ----------
    model : a model with ``contact_forces`` (spheres on bodies, half-spaces on bodies or ground).

    Returns
    -------
    function : ``casadi.Function`` (q (n,) rad or m, qd (n,) rad/s or m/s) →
        ``force`` (3 k,) N, the force on each sphere's body, in ground;
        ``point`` (3 k,) m, where each force acts, in ground.
        Forces in :attr:`Model.contact_forces` order (k of them), xyz per force. A designed
        model's function takes ``design`` (n_design,) last.
    bodies : (k,) the body each force acts on; pass as
        ``inverse_dynamics_function(model, load_bodies=bodies)`` with ``torque`` = 0.

    The half-space's body receives the opposite force at the same point (nothing to apply when
    it is ground). The moment about the sphere body's origin, as OpenSim's
    ``getRecordValues`` reports it, is ``(point - origin) × force``.
    """
    def build() -> casadi.Function:
        s = symbolic(model)
        forces, points = [], []
        for contact in model.contact_forces:
            force, point = _force_on_sphere(model, contact)
            forces.append(force)
            points.append(point)
        force = casadi.vertcat(*forces) if forces else SX(0, 1)
        point = casadi.vertcat(*points) if points else SX(0, 1)
        extra, extra_names = design_inputs(model)
        return casadi.Function("contact_forces", [s.q, s.qd, *extra], [force, point],
                               ["q", "qd", *extra_names], ["force", "point"])
    return cached(model, "contact_forces", build), contact_bodies(model)


def contact_forces(model: Model, q: Any, qd: Any) -> dict[str, Any]:
    """Evaluate every contact force over frames.

    Parameters
    ----------
    q : (n_frames, n_coordinates) rad or m, in :attr:`Model.coordinate_names` order.
    qd : (n_frames, n_coordinates) rad/s or m/s.

    Returns
    -------
    dict with ``force`` (n_frames, k, 3) N on the sphere bodies and ``point`` (n_frames, k, 3)
    m, in ground; ``names`` (k,) force names and ``bodies`` (k,).
    """
    function, bodies = contact_forces_function(model)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qd = np.atleast_2d(np.asarray(qd, dtype=float))
    force, point = evaluate_frames(function, q, qd)
    k = len(bodies)
    return {"force": force.reshape(-1, k, 3), "point": point.reshape(-1, k, 3),
            "names": tuple(f.name for f in model.contact_forces), "bodies": bodies}


def contact_spheres(model: Model, q: Any) -> dict[str, Any]:
    """Where each contact sphere is over frames: the geometry :func:`contact_forces` starts
    from (the same CasADi expressions).

    Parameters
    ----------
    q : (n_frames, n_coordinates) rad or m, in :attr:`Model.coordinate_names` order.

    Returns
    -------
    dict with ``centre`` (n_frames, k, 3) m in ground, ``indentation`` (n_frames, k) m (δ: how
    far the sphere's surface reaches past its half-space's plane; negative when clear of it, so
    the lowest point of a sphere on the floor is at height −δ), ``radius`` (k,) m, ``names``
    (k,) force names and ``bodies`` (k,), in :attr:`Model.contact_forces` order.
    """
    def build() -> casadi.Function:
        s = symbolic(model)
        centres, indentations = [], []
        for contact in model.contact_forces:
            centre, _, indentation, *_ = _sphere_geometry(model, contact)
            centres.append(centre)
            indentations.append(indentation)
        extra, extra_names = design_inputs(model)
        return casadi.Function(
            "contact_spheres", [s.q, *extra],
            [casadi.vertcat(*centres) if centres else SX(0, 1),
             casadi.vertcat(*indentations) if indentations else SX(0, 1)],
            ["q", *extra_names], ["centre", "indentation"])

    function = cached(model, "contact_spheres", build)
    bodies = contact_bodies(model)
    radius = np.array([_geometry(model, f.sphere, "ContactSphere", f.name).radius
                       for f in model.contact_forces], dtype=float)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    k = len(bodies)
    if k == 0:
        return {"centre": np.zeros((q.shape[0], 0, 3)), "indentation": np.zeros((q.shape[0], 0)),
                "radius": radius, "names": (), "bodies": ()}
    centre, indentation = evaluate_frames(function, q)
    return {"centre": centre.reshape(-1, k, 3), "indentation": indentation.reshape(-1, k),
            "radius": radius, "names": tuple(f.name for f in model.contact_forces),
            "bodies": bodies}
