"""The musculoskeletal model at one collocation node, as one CasADi function.

Implicit skeletal dynamics (q̈ is a control, the inverse-dynamics residual a path constraint),
muscle forces from activations with a rigid tendon (the fiber state follows from the path) or a
compliant tendon in De Groote et al. (2016)'s implicit form (normalized tendon force a state, its
derivative a control, the fiber-tendon equilibrium a path constraint, as Moco's
DeGrooteFregly2016Muscle with ``tendon_compliance_dynamics_mode`` "implicit"), smooth
foot-ground contact, coordinate actuators and metabolic rate.
Built once per model and option set, then ``map``-ped over the mesh by the transcription.
A designed model's node function (:mod:`staticdyn.model.design`: geometry, masses and muscle
parameters SX expressions of design parameters) takes them as a last input ``design``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi
import numpy as np

from staticdyn.model.contact import contact_forces_function
from staticdyn.model.metabolics import metabolic_rate_function
from staticdyn.model.model import Model
from staticdyn.model.multibody import cached, inverse_dynamics_function, symbolic
from staticdyn.model.muscles import muscle_model, parameters_from_opensim
from staticdyn.model.parametric import design_arguments, design_inputs, total_mass, vector
from staticdyn.model.paths import muscle_tendon_length_expression

SX = casadi.SX


@dataclass(frozen=True)
class NodeLayout:
    """Sizes and names of the node function's inputs and outputs."""

    coordinates: tuple[str, ...]
    muscles: tuple[str, ...]
    actuators: tuple[str, ...]
    contacts: tuple[str, ...]
    contact_bodies: tuple[str, ...]


TENDONS = ("rigid", "compliant")

#: tanh smoothing b of the Umberger and Anderson switches (u > a, l̃ > 1, v_M > 0 in m/s) in
#: the optimization: staticdyn's choice, the value Moco uses for its Bhargava 2004 velocity and
#: heat-rate smoothing (Bhargava has no u > a or l̃ > 1 switch). With the exact switches IPOPT
#: does not converge on ap2001-2d; with b = 10 it does (docs/solver_settings.md). The dynamic
#: solution's reported metabolic rates are these smoothed ones. Bhargava 2004 keeps Moco's own
#: smoothing.
METABOLIC_SMOOTHING = 10.0


def _optimization_settings(kind: str):
    from staticdyn.model.metabolics import (
        Umberger2003Settings,
        UmbergerAndersonSettings,
        canonical_metabolics,
    )

    kind = canonical_metabolics(kind) if kind is not None else None
    if kind == "umberger_anderson":
        return UmbergerAndersonSettings(smoothing=METABOLIC_SMOOTHING)
    if kind == "umberger2003":
        return Umberger2003Settings(smoothing=METABOLIC_SMOOTHING)
    return None


def compliant_fiber_state(parameters, muscle_tendon_length, lengthening_speed,
                          tendon_force, tendon_force_derivative):
    """Fiber state of a DeGrooteFregly2016 muscle from its normalized tendon force state.

    De Groote et al. 2016 (implicit tendon dynamics), as Moco's ``DeGrooteFregly2016Muscle``
    (``calcMuscleLengthInfoHelper``/``calcFiberVelocityInfoHelper`` with
    ``tendon_compliance_dynamics_mode`` "implicit"): l̃_T = f_T⁻¹(F̃_T); the fiber projection
    along the tendon l_M cos α = l_MT − l_T with constant fiber width w = l_opt sin α_opt;
    v_T = l_s dF̃_T/dt / (df_T/dl̃_T) and v_M = (v_MT − v_T) cos α.

    Parameters
    ----------
    parameters : DeGrooteFregly2016MuscleParameters.
    muscle_tendon_length, lengthening_speed : path length (m) and its rate (m/s).
    tendon_force, tendon_force_derivative : F̃_T (normalized by F0) and dF̃_T/dt (1/s).

    Returns
    -------
    normalized fiber length l̃_M, normalized fiber velocity ṽ_M (by v_max l_opt), cos α.
    """
    impl = muscle_model(parameters)
    if not hasattr(impl, "normalized_tendon_length"):
        raise ValueError(f"compliant tendons in the dynamic problem need "
                         f"DeGrooteFregly2016Muscle, not {impl.opensim_class_name} "
                         f"({parameters.name})")
    slack = parameters.tendon_slack_length
    tendon_length = impl.normalized_tendon_length(parameters, tendon_force) * slack
    width = parameters.optimal_fiber_length * np.sin(parameters.pennation_angle_at_optimal)
    along_tendon = muscle_tendon_length - tendon_length
    fiber_length = casadi.sqrt(along_tendon**2 + width**2)
    cos_alpha = along_tendon / fiber_length
    # df_T/dl̃_T = c1 kT exp(kT (l̃_T − c2)) = kT (F̃_T + c3)
    stiffness = impl.tendon_stiffness_parameter(parameters) * (tendon_force + impl.TENDON_C3)
    tendon_velocity = slack * tendon_force_derivative / stiffness
    fiber_velocity = (lengthening_speed - tendon_velocity) * cos_alpha
    return (fiber_length / parameters.optimal_fiber_length,
            fiber_velocity / (parameters.max_contraction_velocity
                              * parameters.optimal_fiber_length),
            cos_alpha)


def node_function(model: Model, *, metabolics: str | None = "bhargava2004",
                  path_smoothing: float | None = None,
                  tendon: str = "rigid") -> tuple[casadi.Function, NodeLayout]:
    """``casadi.Function`` of one node.

    Inputs: ``q``, ``qd``, ``qdd`` (n_coordinates,), ``activation``, ``excitation``
    (n_muscles,), ``actuator_control`` (n_actuators,), ``normalized_tendon_force`` and
    ``normalized_tendon_force_derivative`` (n_muscles,) with compliant tendons, (0,) with
    rigid ones.

    Outputs: ``residual`` (n_coordinates,) N m or N: ID(q, q̇, q̈; gravity, contact) − muscle
    moments − actuator forces, zero on a dynamically consistent motion; ``muscle_force``
    (n_muscles,) N (tendon force); ``muscle_moments`` (n_coordinates,) Σ_m r_jm F_m;
    ``contact_force`` (3 k,) N on the sphere bodies in ground; ``metabolic_rate`` (1,) W
    (basal included; 0 without metabolics); ``muscle_metabolic_rates`` (n_muscles,) W;
    ``muscle_tendon_length`` (n_muscles,) m; ``normalized_fiber_length``,
    ``normalized_fiber_velocity`` (n_muscles,); ``equilibrium_residual`` (n_muscles,) or (0,):
    (a f_L f_V + f_PE + β ṽ) cos α − F̃_T, the fiber-tendon force balance in units of F0
    (De Groote 2016), zero on a consistent compliant-tendon state.

    ``tendon``: ``"rigid"`` or ``"compliant"`` (for every muscle, whatever the model's
    ``ignore_tendon_compliance``).

    A designed model (:func:`staticdyn.model.design.designed_model`) gives a function with one
    more, last, input ``design`` (n_design,): the design parameters its geometry, masses and
    muscle parameters are expressions of.
    """
    if tendon not in TENDONS:
        raise ValueError(f"tendon must be one of {TENDONS}, not {tendon!r}")
    key = f"gait_node:{metabolics}:{path_smoothing}:{tendon}"

    def build():
        s = symbolic(model)
        n, m = model.n_coordinates, model.n_muscles
        compliant = tendon == "compliant"
        m_c = m if compliant else 0
        activation = SX.sym("activation", m)
        excitation = SX.sym("excitation", m)
        control = SX.sym("actuator_control", len(model.actuators))
        tendon_force = SX.sym("normalized_tendon_force", m_c)
        tendon_force_derivative = SX.sym("normalized_tendon_force_derivative", m_c)
        lengths = casadi.vertcat(*[muscle_tendon_length_expression(model, muscle,
                                                                   path_smoothing)
                                   for muscle in model.muscles]) if m else SX(0, 1)
        jacobian = casadi.jacobian(lengths, s.q)
        speeds = casadi.mtimes(jacobian, s.qd)
        forces, fiber_lengths, fiber_velocities = [], [], []
        active_forces, passive_forces, active_multipliers, equilibrium = [], [], [], []
        for i, muscle in enumerate(model.muscles):
            parameters = parameters_from_opensim(muscle.kind, muscle.parameters)
            impl = muscle_model(parameters)
            if compliant:
                lm, vm, cos_alpha = compliant_fiber_state(
                    parameters, lengths[i], speeds[i], tendon_force[i],
                    tendon_force_derivative[i])
            else:
                lm, vm, cos_alpha = impl.rigid_tendon_fiber_state(parameters, lengths[i],
                                                                  speeds[i])
            f0 = parameters.max_isometric_force
            fl = impl.active_force_length_multiplier(parameters, lm)
            fv = impl.force_velocity_multiplier(parameters, vm, activation[i])
            passive = impl.passive_force_length_multiplier(parameters, lm) + \
                impl._damping(parameters) * vm
            active_forces.append(f0 * activation[i] * fl * fv)
            passive_forces.append(f0 * passive)
            if compliant:
                forces.append(f0 * tendon_force[i])
                # De Groote 2016 Eq. 1 (implicit): fiber force along the tendon = tendon force
                equilibrium.append((activation[i] * fl * fv + passive) * cos_alpha
                                   - tendon_force[i])
            else:
                forces.append(impl.muscle_tendon_force(parameters, activation[i], lengths[i],
                                                       speeds[i]))
            fiber_lengths.append(lm)
            fiber_velocities.append(vm)
            active_multipliers.append(fl)
        force = casadi.vertcat(*forces) if m else SX(0, 1)
        muscle_moments = -casadi.mtimes(jacobian.T, force) if m else SX.zeros(n)
        actuator_forces = SX.zeros(n)
        for k, actuator in enumerate(model.actuators):
            j = model.coordinate_index(actuator.coordinate)
            actuator_forces[j] += actuator.optimal_force * control[k]
        design = design_arguments(model)
        if model.contact_forces:
            contact, bodies = contact_forces_function(model)
            contact_force, contact_point = contact(s.q, s.qd, *design)
        else:
            bodies = ()
            contact_force = contact_point = SX(0, 1)
        inverse = inverse_dynamics_function(model, tuple(bodies))
        torque = SX.zeros(contact_force.numel())
        tau = inverse(s.q, s.qd, s.qdd, contact_force, contact_point, torque, *design)
        residual = tau - muscle_moments - actuator_forces
        if metabolics and m:
            rate = metabolic_rate_function(model, metabolics,
                                           _optimization_settings(metabolics))
            optimal = vector([mu.parameters["optimal_fiber_length"] for mu in model.muscles])
            vmax = SX(np.array([float(mu.parameters.get("max_contraction_velocity", 10.0))
                                for mu in model.muscles]))
            fiber_velocity_si = casadi.vertcat(*fiber_velocities) * optimal * vmax
            total, per_muscle, _ = rate(excitation, activation, casadi.vertcat(*fiber_lengths),
                                        fiber_velocity_si, casadi.vertcat(*active_forces),
                                        casadi.vertcat(*passive_forces),
                                        casadi.vertcat(*active_multipliers), *design)
        else:
            total, per_muscle = SX(0), SX.zeros(m)
        extra, extra_names = design_inputs(model)
        function = casadi.Function(
            "musculoskeletal_node",
            [s.q, s.qd, s.qdd, activation, excitation, control, tendon_force,
             tendon_force_derivative, *extra],
            [residual, force, muscle_moments, contact_force, total, per_muscle, lengths,
             casadi.vertcat(*fiber_lengths) if m else SX(0, 1),
             casadi.vertcat(*fiber_velocities) if m else SX(0, 1),
             casadi.vertcat(*equilibrium) if equilibrium else SX(0, 1)],
            ["q", "qd", "qdd", "activation", "excitation", "actuator_control",
             "normalized_tendon_force", "normalized_tendon_force_derivative", *extra_names],
            ["residual", "muscle_force", "muscle_moments", "contact_force", "metabolic_rate",
             "muscle_metabolic_rates", "muscle_tendon_length", "normalized_fiber_length",
             "normalized_fiber_velocity", "equilibrium_residual"])
        layout = NodeLayout(model.coordinate_names, model.muscle_names,
                            tuple(a.name for a in model.actuators),
                            tuple(c.name for c in model.contact_forces), tuple(bodies))
        return function, layout
    return cached(model, key, build)


def solve_for_accelerations(residual, qdd, right_hand_sides=None):
    """q̈ from a residual linear in q̈, r = M(q) q̈ + r(q̈ = 0) = 0: q̈ = −M⁻¹ r(q̈ = 0), with
    M = ∂r/∂q̈ (SX). ``right_hand_sides`` (n_coordinates × k), when given, are solved with the
    same factorization of M: returns (q̈, M⁻¹ right_hand_sides)."""
    mass = casadi.jacobian(residual, qdd)
    at_rest = casadi.substitute(residual, qdd, SX.zeros(qdd.numel()))
    if right_hand_sides is None:
        return casadi.solve(mass, -at_rest)
    solved = casadi.solve(mass, casadi.horzcat(-at_rest, right_hand_sides))
    return solved[:, 0], solved[:, 1:]


def forward_dynamics_function(model: Model, *, path_smoothing: float | None = None,
                              tendon: str = "rigid") -> casadi.Function:
    """``casadi.Function`` of the explicit skeletal dynamics q̈ = M(q)⁻¹ (τ_applied − b(q, q̇)).

    The node function's residual is linear in q̈, ID − τ = M(q) q̈ + r(q, q̇, …), so
    q̈ = −M⁻¹ r(q̈ = 0) with M = ∂residual/∂q̈ (the mass matrix), solved symbolically (sparse
    QR of the 10 × 10 planar mass matrix). Inputs: the node function's without ``qdd``
    (q, qd, activation, excitation, actuator_control, normalized_tendon_force,
    normalized_tendon_force_derivative, and ``design`` for a designed model); output ``qdd``
    (n_coordinates,).
    """
    key = f"forward_dynamics:{path_smoothing}:{tendon}"

    def build():
        node, _ = node_function(model, metabolics=None, path_smoothing=path_smoothing,
                                tendon=tendon)
        symbols = [SX.sym(node.name_in(i), node.sparsity_in(i)) for i in range(node.n_in())]
        qdd = symbols[2]
        residual = node.call(symbols)[0]
        accelerations = solve_for_accelerations(residual, qdd)
        inputs = symbols[:2] + symbols[3:]
        return casadi.Function("forward_dynamics", inputs, [accelerations],
                               [node.name_in(i) for i in range(node.n_in()) if i != 2],
                               ["qdd"])
    return cached(model, key, build)


def centre_of_mass_function(model: Model) -> casadi.Function:
    """``casadi.Function`` q (and ``design`` for a designed model) → model centre of mass
    (3,) in ground, m."""
    def build():
        s = symbolic(model)
        total = sum(model.body(b).mass * s.com[b] for b in model.body_names) / total_mass(model)
        extra, extra_names = design_inputs(model)
        return casadi.Function("centre_of_mass", [s.q, *extra], [total], ["q", *extra_names],
                               ["com"])
    return cached(model, "centre_of_mass", build)
