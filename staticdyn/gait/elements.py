"""Gait optimal-control problems on a musculoskeletal model: building blocks.

States are named as OpenSim Moco names them, so solutions read like Moco's:
``/jointset/<joint>/<coordinate>/value`` and ``/speed``, ``/forceset/<muscle>/activation``;
controls ``/forceset/<muscle>`` (excitation), ``/forceset/<actuator>``, and, for the implicit
skeletal dynamics, ``/jointset/<joint>/<coordinate>/acceleration``.

The pieces (goals, symmetry pairs, references) are small functions; the named problems of
:mod:`staticdyn.gait.problems` assemble them.

The layout (names, variables, design parameters) is :mod:`staticdyn.gait.layout`,
re-exported here. With a design every function of (x, u, p, t) built here takes p (n_design,)
and passes it to the model functions.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi
import numpy as np

from staticdyn.gait.layout import (  # re-exported: the layout was part of this module
    SKELETAL_DYNAMICS as SKELETAL_DYNAMICS,
)
from staticdyn.gait.layout import GaitLayout as GaitLayout
from staticdyn.gait.layout import coordinate_paths as coordinate_paths
from staticdyn.gait.layout import design_variables as design_variables
from staticdyn.gait.layout import design_volume_constraint as design_volume_constraint
from staticdyn.gait.layout import gait_variables as gait_variables
from staticdyn.gait.mirror import Mirror, mirror_name
from staticdyn.gait.musculoskeletal import (
    centre_of_mass_function,
    node_function,
    solve_for_accelerations,
)
from staticdyn.model.activation import activation_dynamics_function
from staticdyn.model.model import Model
from staticdyn.ocp.problem import (
    EndpointConstraint,
    EndpointFunction,
    IntegralGoal,
    PathConstraint,
    Variable,
    symmetry_constraint,
)

SX = casadi.SX


# ----------------------------------------------------------------------------------------------
# dynamics and the skeletal residual
# ----------------------------------------------------------------------------------------------
def _symbols(layout: GaitLayout):
    x = SX.sym("x", len(layout.state_names))
    u = SX.sym("u", len(layout.control_names))
    return x, u, SX.sym("p", layout.n_design), SX.sym("t")


def _state_derivative(layout: GaitLayout, x, u, qdd, activation: str):
    """[q̇, q̈, ȧ, dF̃_T/dt] for given q̈ (SX)."""
    model = layout.model
    q, qd, a = layout.split_states(x)
    excitation, _, _ = layout.split_controls(u)
    if activation == "de_groote" and model.muscles:
        tau_a = [float(mu.parameters.get("activation_time_constant", 0.015))
                 for mu in model.muscles]
        tau_d = [float(mu.parameters.get("deactivation_time_constant", 0.06))
                 for mu in model.muscles]
        if len(set(tau_a)) == 1 and len(set(tau_d)) == 1:  # one pair: scalars, as before
            tau_a, tau_d = tau_a[0], tau_d[0]
        else:  # each muscle its own
            tau_a, tau_d = casadi.DM(tau_a), casadi.DM(tau_d)
        rate = activation_dynamics_function(
            model.n_muscles, "de_groote",
            activation_time_constant=tau_a, deactivation_time_constant=tau_d)
    else:
        rate = activation_dynamics_function(model.n_muscles, activation)
    adot = rate(excitation, a) if model.muscles else SX(0, 1)
    return casadi.vertcat(qd, qdd, adot, layout.tendon_force_derivatives(u))


def gait_dynamics(layout: GaitLayout, activation: str = "de_groote") -> casadi.Function:
    """ẋ = [q̇, q̈ (a control, or forward dynamics with explicit skeletal dynamics),
    ȧ(excitation, activation), dF̃_T/dt (a control, compliant tendons)] with De Groote's smooth
    activation dynamics (the muscles' time constants) or A&P 2001 Eq. 2
    (``"anderson_pandy"``)."""
    x, u, p, t = _symbols(layout)
    xdot = _state_derivative(layout, x, u, layout.accelerations(x, u, p), activation)
    return casadi.Function("gait_dynamics", [x, u, p, t], [xdot])


def gait_dynamics_jacobian(layout: GaitLayout, activation: str = "de_groote"
                           ) -> casadi.Function | None:
    """∂ẋ/∂[x; u; p; t] of :func:`gait_dynamics` for explicit skeletal dynamics, by implicit
    differentiation, or None for implicit dynamics (nothing to gain over AD).

    The residual r(x, u, q̈) = M(q) q̈ + r₀(x, u) vanishes along the forward dynamics, so
    ∂q̈/∂v = −M⁻¹ ∂r/∂v at q̈ = q̈(x, u), solved together with q̈ itself (one factorization
    of M for 1 + n_v right-hand sides). Same values as AD through the symbolic solve, in half
    its instructions (34 000 against 68 000 on moco_2d_gait).
    """
    if not layout.explicit:
        return None
    model = layout.model
    x, u, p, t = _symbols(layout)
    v = casadi.vertcat(x, u, p, t)
    q, qd, a = layout.split_states(x)
    excitation, control, _ = layout.split_controls(u)
    qdd = SX.sym("qdd", model.n_coordinates)
    node, _ = node_function(model, metabolics=None, tendon=layout.tendon)
    residual = node(q, qd, qdd, a, excitation, control, layout.tendon_forces(x),
                    layout.tendon_force_derivatives(u), *layout.design_arguments(p))[0]
    accelerations, acceleration_jacobian = solve_for_accelerations(
        residual, qdd, -casadi.jacobian(residual, v, {"allow_reverse": False}))
    xdot = _state_derivative(layout, x, u, qdd, activation)
    jacobian = casadi.jacobian(xdot, v) + casadi.mtimes(casadi.jacobian(xdot, qdd),
                                                        acceleration_jacobian)
    jacobian = casadi.substitute(jacobian, qdd, accelerations)
    return casadi.Function("gait_dynamics_jacobian", [x, u, p, t], [jacobian])


def node_outputs(layout: GaitLayout, metabolics: str | None = "bhargava2004"):
    """The node function evaluated on (x, u): a dict of SX of x, u and the symbols."""
    model = layout.model
    x, u, p, t = _symbols(layout)
    function, node_layout = node_function(model, metabolics=metabolics, tendon=layout.tendon)
    names = function.name_out()
    values = function(*layout.node_arguments(x, u, p))
    return dict(zip(names, values, strict=True)), (x, u, p, t), node_layout


def skeletal_residual(layout: GaitLayout, scale: float = 100.0,
                      ligaments: casadi.Function | None = None) -> PathConstraint:
    """ID(q, q̇, q̈; gravity, contact) − muscle moments − actuators (− ligament torques) = 0 at
    every node; ``ligaments`` is the (q, q̇) → torque function of
    :func:`staticdyn.model.passive.ligament_torques_function`. Implicit skeletal dynamics
    only (with explicit dynamics the residual vanishes by construction)."""
    if layout.explicit:
        raise ValueError("skeletal_residual: the layout has explicit skeletal dynamics (q̈ from "
                         "forward dynamics); the residual constraint is for implicit dynamics")
    outputs, (x, u, p, t), _ = node_outputs(layout, metabolics=None)
    residual = outputs["residual"]
    if ligaments is not None:
        q, qd, _ = layout.split_states(x)
        residual = residual - ligaments(q, qd)[0]
    labels = [f"residual {c}" for c in layout.model.coordinate_names]
    return PathConstraint("skeletal_dynamics",
                          casadi.Function("skeletal_dynamics", [x, u, p, t], [residual]),
                          0.0, 0.0, labels=labels, scale=scale)


def ligament_penalty_goal(layout: GaitLayout, ligaments: casadi.Function,
                          weight: float = 0.001) -> IntegralGoal:
    """A&P 2001 Eq. 8-9: weight · ∫ Σ T_lig² dt."""
    x, u, p, t = _symbols(layout)
    q, qd, _ = layout.split_states(x)
    ligament = ligaments(q, qd)[1]
    return IntegralGoal("ligament_penalty",
                        casadi.Function("ligament_penalty", [x, u, p, t],
                                        [casadi.sumsqr(ligament)]), weight)


def tendon_equilibrium(layout: GaitLayout) -> PathConstraint:
    """De Groote 2016's implicit fiber-tendon equilibrium, (a f_L f_V + f_PE + β ṽ) cos α −
    F̃_T = 0 for every muscle at every node (compliant tendons)."""
    outputs, (x, u, p, t), _ = node_outputs(layout, metabolics=None)
    labels = [f"equilibrium {m}" for m in layout.model.muscle_names]
    return PathConstraint("tendon_equilibrium",
                          casadi.Function("tendon_equilibrium", [x, u, p, t],
                                          [outputs["equilibrium_residual"]]),
                          0.0, 0.0, labels=labels)


# ----------------------------------------------------------------------------------------------
# references
# ----------------------------------------------------------------------------------------------
def dense_interpolant(name: str, time: np.ndarray, values: np.ndarray) -> casadi.Function:
    """A CasADi linear interpolant t → values (n_columns,) through densely sampled data."""
    # CasADi wants the outputs of each grid point together (row-major (n_grid, n_columns)).
    return casadi.interpolant(name, "linear", [np.asarray(time, dtype=float)],
                              np.ascontiguousarray(values, dtype=float).ravel())


def tracked_state_reference(model: Model, time: np.ndarray, coordinates: np.ndarray,
                            lowpass: float | None = 6.0, final_time: float | None = None):
    """The states Moco's MocoTrack tracks: filtered coordinate values and their speeds.

    As ``TabOpLowPassFilter`` + ``track_reference_position_derivatives``: pad, low-pass filter
    (OpenSim's 3rd-order Butterworth forward and backward, resampled to the smallest step) the
    coordinates, then speeds from the interpolating quintic spline of the filtered values.

    Returns
    -------
    time (n,), values (n, n_coordinates), speeds (n, n_coordinates), and a quintic spline
    object of [values, speeds] for evaluating the reference anywhere.
    """
    from staticdyn.signal import CoordinateSpline, opensim_lowpass

    if lowpass is not None:
        padded_time, padded = opensim_lowpass(time, coordinates, lowpass)
        # The resampled grid may sit a few 1e-8 s off the file's times; keep its rows that
        # fall within half a step of the data range (Moco keeps the same 50 rows).
        half_step = 0.5 * float(np.min(np.diff(padded_time)))
        inside = (padded_time >= time[0] - half_step) & (padded_time <= time[-1] + 1e-9)
        filtered_time, filtered = padded_time[inside], padded[inside]
    else:
        filtered_time, filtered = np.asarray(time, float), np.asarray(coordinates, float)
    speeds = CoordinateSpline(filtered_time, filtered).derivative(filtered_time, 1)
    table = np.hstack([filtered, speeds])
    return filtered_time, filtered, speeds, CoordinateSpline(filtered_time, table)


def state_tracking_goal(layout: GaitLayout, reference_time: np.ndarray,
                        reference_spline, weight: float, final_time: float,
                        samples: int = 4000, weights: Sequence[float] | None = None
                        ) -> IntegralGoal:
    """MocoStateTrackingGoal: ∫ Σ w_i (x_i − r_i(t))² dt over coordinate values and speeds
    (``weights`` (2 n_coordinates,): values then speeds, 0 leaves a state untracked; None: all
    1)."""
    n = layout.n_coordinates
    dense_time = np.linspace(reference_time[0], max(final_time, reference_time[-1]), samples)
    reference = dense_interpolant("state_reference", dense_time,
                                  reference_spline.value(dense_time))
    x, u, p, t = _symbols(layout)
    error = x[:2 * n] - reference(t)
    if weights is None:
        integrand = casadi.sumsqr(error)
    else:
        w = np.asarray(weights, dtype=float)
        if w.shape != (2 * n,):
            raise ValueError(f"state_tracking_goal: {w.size} weights, expected {2 * n}")
        integrand = casadi.dot(SX(w), error**2)
    return IntegralGoal("state_tracking",
                        casadi.Function("state_tracking", [x, u, p, t], [integrand]), weight)


def control_effort_goal(layout: GaitLayout, weight: float, exponent: float = 2,
                        divide_by: EndpointFunction | None = None) -> IntegralGoal:
    """MocoControlGoal: ∫ Σ |u_c|^p dt over excitations and actuator controls (not q̈)."""
    x, u, p, t = _symbols(layout)
    excitation, control, _ = layout.split_controls(u)
    controls = casadi.vertcat(excitation, control)
    if exponent == 2:
        integrand = casadi.sumsqr(controls)
    else:
        # |u|^p, smooth for the bounded excitations (positive) and the lumbar control.
        integrand = casadi.sum1(casadi.power(casadi.sqrt(controls**2 + 1e-12), exponent))
    return IntegralGoal("control_effort",
                        casadi.Function("control_effort", [x, u, p, t], [integrand]), weight,
                        divide_by)


def contact_groups(model: Model, sides: Sequence[tuple[str, str]] = (("right", "_r"),
                                                                  ("left", "_l"))
                   ) -> dict[str, tuple[str, ...]]:
    """The model's contact forces grouped per foot: ``{group: force names}``, a force in the
    group whose suffix its sphere's body (``calcn_r``, ``toes_r`` ...) ends with."""
    frame = {g.name: g.frame for g in model.contact_geometry}
    groups: dict[str, tuple[str, ...]] = {}
    for group, suffix in sides:
        members = tuple(f.name for f in model.contact_forces
                        if frame.get(f.sphere, "").endswith(suffix))
        if members:
            groups[group] = members
    return groups


def contact_tracking_goal(layout: GaitLayout, groups: dict[str, Sequence[str]],
                          reference: dict[str, tuple[np.ndarray, np.ndarray]], weight: float,
                          projection_normal: Sequence[float] = (0.0, 0.0, 1.0),
                          samples: int = 4000) -> IntegralGoal:
    """MocoContactTrackingGoal with ``plane`` projection: (1/(m g)) ∫ Σ_groups
    |P(F_model − F_ref)|² dt, F_model the sum of the group's sphere forces in ground."""
    model = layout.model
    outputs, (x, u, p, t), node_layout = node_outputs(layout, metabolics=None)
    force = outputs["contact_force"]
    normal = np.asarray(projection_normal, dtype=float)
    normal = normal / np.linalg.norm(normal)
    projector = SX(np.eye(3) - np.outer(normal, normal))
    weight_n = layout.body_mass(p) * float(np.linalg.norm(model.gravity))
    total = SX(0)
    for group, (ref_time, ref_force) in reference.items():
        members = groups[group]
        model_force = SX.zeros(3)
        for name in members:
            i = node_layout.contacts.index(name)
            model_force = model_force + force[3 * i:3 * i + 3]
        from staticdyn.signal import CoordinateSpline

        dense_time = np.linspace(ref_time[0], ref_time[-1], samples)
        spline = CoordinateSpline(ref_time, ref_force)
        interpolant = dense_interpolant(f"grf_{group}", dense_time, spline.value(dense_time))
        error = casadi.mtimes(projector, model_force - interpolant(t))
        total = total + casadi.sumsqr(error)
    return IntegralGoal("contact",
                        casadi.Function("contact_tracking", [x, u, p, t], [total / weight_n]),
                        weight)


def centre_of_mass_displacement(layout: GaitLayout) -> EndpointFunction:
    """|r_com(tf) − r_com(t0)| (m), as Moco's ``calcSystemDisplacement``."""
    n = layout.n_coordinates
    com = centre_of_mass_function(layout.model)
    x0 = SX.sym("x0", len(layout.state_names))
    xf = SX.sym("xf", len(layout.state_names))
    p, t0, tf = SX.sym("p", layout.n_design), SX.sym("t0"), SX.sym("tf")
    design = layout.design_arguments(p)
    distance = casadi.norm_2(com(xf[:n], *design) - com(x0[:n], *design))
    return EndpointFunction("displacement",
                            casadi.Function("displacement", [x0, xf, p, t0, tf], [distance]))


def displacement_parameter(layout: GaitLayout, index: int | None = None,
                           name: str = "displacement"
                           ) -> tuple[Variable, EndpointConstraint, EndpointFunction]:
    """The centre-of-mass displacement as a static parameter of the problem.

    Returns the parameter (m, bounds [1 mm, 10 m]), the endpoint constraint
    p[index] = |r_com(tf) − r_com(t0)| tying it to the motion, and an endpoint function reading
    it, to ``divide_by``. ∫ f dt / p is the same goal as ∫ f dt / |Δr_com| on every feasible
    point, but its Hessian couples the integrand's node variables with one parameter instead
    of with every coordinate at both endpoints: on moco-2d-metabolics (50 intervals) 66 000
    instead of 169 000 Lagrangian-Hessian nonzeros. ``index`` is the parameter's position
    (default: right after the design parameters, 0 without a design); the problem must have
    at least ``index + 1`` parameters.
    """
    index = layout.n_design if index is None else index
    displacement = centre_of_mass_displacement(layout).function
    n_x, n_u = len(layout.state_names), len(layout.control_names)
    x0, xf = SX.sym("x0", n_x), SX.sym("xf", n_x)
    u0, uf = SX.sym("u0", n_u), SX.sym("uf", n_u)
    p, t0, tf = SX.sym("p", index + 1), SX.sym("t0"), SX.sym("tf")
    constraint = EndpointConstraint(
        f"{name}_definition",
        casadi.Function(f"{name}_definition", [x0, xf, u0, uf, p, t0, tf],
                        [p[index] - displacement(x0, xf, p[:layout.n_design], t0, tf)]),
        0.0, 0.0, labels=[f"{name} = |r_com(tf) - r_com(t0)|"])
    reader = EndpointFunction(name, casadi.Function(name, [x0, xf, p, t0, tf], [p[index]]))
    return Variable(name, 1e-3, 10.0), constraint, reader


def displacement_of(layout: GaitLayout, guess) -> float:
    """|r_com(tf) − r_com(t0)| (m) of a guess's first and last coordinate rows (with a
    design, of the guess's design, nominal where it has none)."""
    com = centre_of_mass_function(layout.numeric_model(layout.design_values_of(guess)))
    names = layout.state_names[:layout.n_coordinates]
    column = {name: k for k, name in enumerate(guess.state_names or layout.state_names)}
    missing = [name for name in names if name not in column]
    if missing:
        from staticdyn.errors import DataError

        raise DataError(f"guess: no column for {', '.join(missing[:3])}"
                        + (" ..." if len(missing) > 3 else ""))
    first = [guess.states[0, column[name]] for name in names]
    last = [guess.states[-1, column[name]] for name in names]
    return float(np.linalg.norm(np.asarray(com(last) - com(first)).ravel()))


def metabolic_goal(layout: GaitLayout, weight: float, kind: str = "bhargava2004",
                   divide_by: EndpointFunction | None = None,
                   divide_by_mass: bool = True) -> IntegralGoal:
    """MocoOutputGoal on the total metabolic rate: ∫ Ė dt (/ ``divide_by``, e.g. the
    displacement) (/ mass)."""
    outputs, (x, u, p, t), _ = node_outputs(layout, metabolics=kind)
    rate = outputs["metabolic_rate"]
    if divide_by_mass:
        rate = rate / layout.body_mass(p)  # a design's own body mass
    return IntegralGoal("met", casadi.Function("metabolic_rate", [x, u, p, t], [rate]), weight,
                        divide_by)


def average_speed_constraint(layout: GaitLayout, speed: float) -> EndpointConstraint:
    """MocoAverageSpeedGoal as an endpoint constraint: speed − |Δr_com|/(tf − t0) = 0."""
    displacement = centre_of_mass_displacement(layout).function
    n_x, n_u = len(layout.state_names), len(layout.control_names)
    x0, xf = SX.sym("x0", n_x), SX.sym("xf", n_x)
    u0, uf = SX.sym("u0", n_u), SX.sym("uf", n_u)
    p, t0, tf = SX.sym("p", layout.n_design), SX.sym("t0"), SX.sym("tf")
    residual = speed - displacement(x0, xf, p, t0, tf) / (tf - t0)
    return EndpointConstraint("speed", casadi.Function("speed", [x0, xf, u0, uf, p, t0, tf],
                                                        [residual]), 0.0, 0.0,
                              labels=["average speed"])


# ----------------------------------------------------------------------------------------------
# symmetry (A&P 2001 Eqs. 3-6; Moco's MocoPeriodicityGoal of example2DWalking)
# ----------------------------------------------------------------------------------------------


def symmetry_pairs(names: Sequence[str], *, free: Sequence[str] = (),
                   mirror: Mirror | None = None) -> list[tuple[str, str, float]]:
    """(final, initial, sign) triples of a symmetric half cycle.

    Without ``mirror``: every ``_r`` name with its ``_l`` mirror and back, every other name
    with itself, sign +1, except names in ``free`` (the planar models). With a sign-aware
    :class:`staticdyn.gait.mirror.Mirror` (:func:`~staticdyn.gait.mirror.model_mirror`):
    its :meth:`~staticdyn.gait.mirror.Mirror.triples` (signs from the joint axes, advancing
    coordinates left out); on a planar model both give the same triples.
    """
    if mirror is not None:
        return mirror.triples(names, free=free)
    pairs = []
    available = set(names)
    for name in names:
        if name in free:
            continue
        mirror = mirror_name(name)
        if mirror is not None:
            if mirror in available:
                pairs.append((mirror, name, 1.0))
        else:
            pairs.append((name, name, 1.0))
    return pairs


def half_cycle_symmetry(layout: GaitLayout, states: Sequence[Variable],
                        controls: Sequence[Variable], *, control_names: Sequence[str] = (),
                        free_states: Sequence[str] = (),
                        mirror: Mirror | None = None) -> EndpointConstraint:
    """Endpoint equalities x_f = sign · mirror(x_0) for the states (and the listed controls);
    ``mirror`` as in :func:`symmetry_pairs`."""
    pairs_x = symmetry_pairs(layout.state_names, free=free_states, mirror=mirror)
    pairs_u = [pair for pair in symmetry_pairs(layout.control_names, mirror=mirror)
               if pair[1] in control_names]
    return symmetry_constraint(states, controls, pairs_x, pairs_u, name="symmetry")


def acceleration_regularization_goal(layout: GaitLayout, weight: float) -> IntegralGoal:
    """weight · ∫ Σ q̈² dt on the acceleration controls of the implicit dynamics (as Moco's
    ``minimize_implicit_multibody_accelerations``); it damps oscillating iterates."""
    x, u, p, t = _symbols(layout)
    qdd = layout.accelerations(x, u)
    return IntegralGoal("accelerations",
                        casadi.Function("accelerations", [x, u, p, t], [casadi.sumsqr(qdd)]),
                        weight)
