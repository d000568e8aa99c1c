"""The running step as an optimal-control problem: the seed's criteria, its passive-moment
penalty, the symmetric step at an imposed speed, and a synthetic running guess.

One step (half a stride, right heel strike to left heel strike) is collocated with hard
left/right symmetry (``staticdyn.gait.elements.half_cycle_symmetry``: the final state is the
initial one mirrored, pelvis_tx excepted), which replaces the seed's periodicity penalties
ε_θ and ε_ω; the mean speed is an endpoint constraint, the step time free within the seed's
± 1 SD. Built from the planar gait layer (:mod:`staticdyn.gait.elements`): implicit skeletal
dynamics with the Anderson 1999 passive joint moments in the residual, De Groote activation
dynamics, compliant tendons (De Groote 2016 implicit) by default, rigid as an option.

The criteria (seed §2c), per stride of the right leg's nine muscles, which under the step's
symmetry is per step over both legs' eighteen (∫_stride Σ_R = ∫_step Σ_R+L):

* OC1 MinCoT: E / (m Δx), E = ∫ (Σ_m Ė_m + 1.93 W/kg · m) dt (the seed squares it: same
  minimiser);
* OC2 MinAct: (1/t_stride) Σ_R ∫_stride a² dt = (1/(2 t_step)) Σ_R+L ∫_step a² dt;
* OC3 MinStress: (1/t_stride) Σ_R ∫_stride (F/PCSA)² dt, PCSA = F_max/σ, in MPa².

Each criterion is divided by its value at the common guess (the seed scaled each to the
tracking solution's magnitude, factors unstated) and the penalty 0.001 ε_pas added, ε_pas =
∫ Σ_j T_pas,j² dt (N² m² s) over hip, knee and ankle: the integral of the squared passive
moments (A&P 2001's form), where the seed's words ("sum of the squared passive joint moment
integrals") could also be read as Σ_j (∫ T_pas,j dt)².
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import casadi
import numpy as np

from staticdyn.gait.elements import (
    GaitLayout,
    _symbols,
    average_speed_constraint,
    design_variables,
    design_volume_constraint,
    displacement_of,
    displacement_parameter,
    gait_dynamics,
    gait_variables,
    half_cycle_symmetry,
    node_outputs,
    skeletal_residual,
    tendon_equilibrium,
)
from staticdyn.gait.problems import (
    GaitProblem,
    _derivative_controls,
    _with_parameters,
    with_tendon_force_guess,
)
from staticdyn.model.builtin import load_model
from staticdyn.model.design import DesignSpace
from staticdyn.model.multibody import evaluate_frames, forward_kinematics_function
from staticdyn.model.parametric import muscle_values
from staticdyn.model.passive import ligament_torques_function
from staticdyn.ocp.problem import (
    EndpointFunction,
    EndpointGoal,
    Guess,
    IntegralGoal,
    OptimalControlProblem,
    Variable,
)
from staticdyn.scenarios.running.model import (
    CONTACT_SOURCE,
    foot_scale,
    lumbar_coordinate,
    running_base_model,
)
from staticdyn.scenarios.running.spec import CRITERIA, RunningSpec

SX = casadi.SX

__all__ = ["RunningModel", "build_running_model", "criterion_integrands", "criterion_values",
           "running_problem", "synthetic_guess"]

PASSIVE_AXES = ("hip_flexion", "knee_angle", "ankle_angle")


def _value_path(model, coordinate: str) -> str:
    """The state name of ``coordinate``'s value (``/jointset/<joint>/<coordinate>/value``)."""
    joint = next(j for j in model.joints if coordinate in [c.name for c in j.coordinates])
    return f"/jointset/{joint.name}/{coordinate}/value"


@dataclass(frozen=True)
class RunningModel:
    """The model, its layout, bounds and the functions every criterion's problem shares."""

    spec: RunningSpec
    layout: GaitLayout
    states: tuple[Variable, ...]
    controls: tuple[Variable, ...]
    passive: casadi.Function  # (q, q̇) → (torque (n,), passive (3 per leg,))
    integrands: dict[str, casadi.Function]  # criterion → (x, u, p, t) → per-time integrand

    @property
    def model(self):
        return self.layout.model


_MODELS: dict[tuple, Any] = {}


def running_musculoskeletal_model(spec: RunningSpec):
    """The spec's model with its contact changes (stiffness factor, toe spheres), memoized
    (the model functions are cached per model object)."""
    moco = spec.contact_set == "moco"  # the stiffness factor and toe sphere are its own
    key = (spec.model, spec.contact_set, moco and spec.contact_stiffness_factor,
           moco and spec.toe_sphere, moco and spec.toe_sphere_radius)
    if key in _MODELS:
        return _MODELS[key]
    from staticdyn.model.model import ContactGeometry, SmoothSphereHalfSpaceForce

    model = running_base_model(spec.model, spec.contact_set)
    if not moco:
        _MODELS[key] = model
        return model
    # the toe sphere is placed in moco_2d_gait's calcn frame, scaled to the model's foot
    toe_scale = foot_scale(model, load_model(CONTACT_SOURCE))
    forces = [replace(f, parameters={**f.parameters, "stiffness": f.parameters["stiffness"]
                                     * spec.contact_stiffness_factor})
              for f in model.contact_forces]
    geometry = list(model.contact_geometry)
    if spec.toe_sphere is not None:
        template = forces[0]
        for side, sign in (("r", 1.0), ("l", -1.0)):
            x, y, z = (toe_scale * v for v in spec.toe_sphere)
            geometry.append(ContactGeometry(f"toe_{side}", "ContactSphere", f"calcn_{side}",
                                            (x, y, sign * z), (0.0, 0.0, 0.0),
                                            spec.toe_sphere_radius))
            forces.append(SmoothSphereHalfSpaceForce(f"contactToe_{side}", f"toe_{side}",
                                                     template.half_space,
                                                     dict(template.parameters)))
    model = replace(model, contact_geometry=tuple(geometry), contact_forces=tuple(forces))
    _MODELS[key] = model
    return model


def build_running_model(spec: RunningSpec | None = None,
                        design: DesignSpace | None = None) -> RunningModel:
    """The running model of ``spec``: variables, bounds and the criteria's integrands.

    ``design``: design parameters of the model (:class:`staticdyn.model.design.DesignSpace`
    of :func:`running_musculoskeletal_model`'s model), free in the problems of
    :func:`running_problem` (the first static parameters, ``/design/<name>``); the layout's
    model is then the designed model (``running.layout.designed``).
    """
    spec = spec or RunningSpec()
    model = running_musculoskeletal_model(spec)
    bounds = spec.coordinate_bounds()
    bounds[lumbar_coordinate(spec.model)] = bounds.pop("lumbar")
    states, controls, layout = gait_variables(model, bounds, tendon=spec.tendon, design=design)
    states = list(states)
    controls = list(controls)
    for k, variable in enumerate(states):
        if variable.name == _value_path(model, "pelvis_tx"):  # starts at 0
            states[k] = replace(variable, initial_lower=0.0, initial_upper=0.0, scale=1.0)
    for k, variable in enumerate(controls):
        if variable.name == "/forceset/lumbarAct":
            bound = spec.lumbar_torque_bound
            controls[k] = replace(variable, lower=-bound, upper=bound, scale=bound)
    passive, _ = ligament_torques_function(model, axes=PASSIVE_AXES)
    integrands = criterion_integrands(layout, spec)
    return RunningModel(spec, layout, tuple(states), tuple(controls), passive, integrands)


def criterion_integrands(layout: GaitLayout, spec: RunningSpec) -> dict[str, casadi.Function]:
    """Per-time integrands of the three criteria, (x, u, p, t) → scalar:

    ``mincot``: Σ_m Ė_m + standing_rate · m (W; divide its integral by m Δx; with a design,
    m is the design's own body mass);
    ``minact``: Σ a² (divide its integral by 2 t_step = t_stride);
    ``minstress``: Σ (σ F/F_max)² in MPa² (divide by t_stride).
    """
    from staticdyn.model.metabolics import basal_rate

    model = layout.model
    outputs, (x, u, p, t), _ = node_outputs(layout, metabolics=spec.metabolics)
    # the node function's rate includes the metabolic model's basal 1.2 W/kg: replaced
    mass = layout.body_mass(p)
    muscles = outputs["metabolic_rate"] - basal_rate(mass)
    gross = muscles + spec.standing_rate * mass
    _, _, a = layout.split_states(x)
    f0 = muscle_values(model, "max_isometric_force")  # (n,) N, an SX of the design with one
    f0 = layout.of_design(f0 if isinstance(f0, SX) else SX(f0), p)
    stress = spec.specific_tension * 1e-6 * outputs["muscle_force"] / f0  # MPa
    return {"mincot": casadi.Function("mincot_rate", [x, u, p, t], [gross]),
            "minact": casadi.Function("minact_rate", [x, u, p, t], [casadi.sumsqr(a)]),
            "minstress": casadi.Function("minstress_rate", [x, u, p, t],
                                         [casadi.sumsqr(stress)])}


def _trapezoid(time: np.ndarray, values: np.ndarray) -> float:
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(time)))


def criterion_values(running: RunningModel, time: np.ndarray, states: np.ndarray,
                     controls: np.ndarray, *, weights: np.ndarray | None = None,
                     design_values: np.ndarray | None = None) -> dict[str, float]:
    """OC1-OC3 (unscaled) and ε_pas of a step given at ``time`` (n,) with ``states`` (n,
    n_states) and ``controls`` (n, n_controls) in the layout's order.

    The integrals are Σ_k w_k f(t_k): trapezoidal by default, or the given quadrature
    ``weights`` (n,), e.g. Hermite-Simpson's for a solution's grid (s). With a design, at
    ``design_values`` (n_design,; the nominal design if None).

    Returns
    -------
    {"mincot": J/(kg m), "minact": (dimensionless, a² averaged over the stride),
     "minstress": MPa², "passive": N² m² s, "energy": J, "displacement": m}
    """
    layout, _spec = running.layout, running.spec
    if layout.designed is not None and design_values is None:
        design_values = layout.designed.space.nominal
    model = layout.numeric_model(design_values)
    time = np.asarray(time, dtype=float)
    n = layout.n_coordinates

    def integral(values):
        if weights is None:
            return _trapezoid(time, values)
        return float(np.dot(weights, values))

    frames_p = np.zeros((time.size, 0)) if design_values is None else \
        np.tile(np.asarray(design_values, dtype=float), (time.size, 1))
    rates = {name: evaluate_frames(f, states, controls, frames_p, time[:, None])[0][:, 0]
             for name, f in running.integrands.items()}
    from staticdyn.gait.musculoskeletal import centre_of_mass_function

    com = centre_of_mass_function(model)
    displacement = float(np.linalg.norm(np.asarray(com(states[-1, :n]) - com(states[0, :n]))))
    stride_time = 2.0 * (time[-1] - time[0])
    passive = evaluate_frames(running.passive, states[:, :n], states[:, n:2 * n])[1]
    energy = integral(rates["mincot"])
    return {"mincot": energy / (model.total_mass * displacement),
            "minact": integral(rates["minact"]) / stride_time,
            "minstress": integral(rates["minstress"]) / stride_time,
            "passive": integral(np.sum(passive**2, axis=1)),
            "energy": energy, "displacement": displacement}


def _speed_goal(weight: float, displacement: EndpointFunction) -> EndpointGoal:
    """− weight · d / (tf − t0): the mean speed, d the displacement parameter read by
    ``displacement`` (:func:`~staticdyn.gait.elements.displacement_parameter`'s reader)."""
    function = displacement.function
    x0, xf = SX.sym("x0", function.numel_in(0)), SX.sym("xf", function.numel_in(1))
    p, t0, tf = SX.sym("p", function.numel_in(2)), SX.sym("t0"), SX.sym("tf")
    return EndpointGoal("speed", casadi.Function(
        "mean_speed", [x0, xf, p, t0, tf], [-function(x0, xf, p, t0, tf) / (tf - t0)]), weight)


def _duration_times(factor: float, n_states: int) -> EndpointFunction:
    x0, xf = SX.sym("x0", n_states), SX.sym("xf", n_states)
    p, t0, tf = SX.sym("p", 1), SX.sym("t0"), SX.sym("tf")
    return EndpointFunction("stride_time", casadi.Function(
        "stride_time", [x0, xf, p, t0, tf], [factor * (tf - t0)]))


def running_problem(running: RunningModel, criterion: str, scale: float, guess: Guess,
                    *, name: str | None = None, staged: bool = True,
                    speed_weight: float = 0.0, design_values: np.ndarray | None = None,
                    max_volume_increase: float | None = 0.05) -> GaitProblem:
    """The predictive running step minimising ``criterion`` / ``scale`` + 0.001 ε_pas (+ the
    spec's two small regularizations), from ``guess``.

    ``scale``: the criterion's value at the common guess (:func:`criterion_values`), so the
    scaled criterion is 1 there. ``staged``: solved after the spec's quasi-Newton stage
    (:attr:`RunningSpec.quasi_newton_stage`; the criteria's solves), else in one solve (the
    common guess's). ``speed_weight`` (s/m): adds − speed_weight · v̄, v̄ = |Δr_com| /
    (tf − t0) the mean speed (a sprint maximising it, with the spec's ``speed`` None: free);
    0: no such term (the running scenario's criteria).

    With a design (``build_running_model(spec, design=...)``) the design parameters are free
    in their bounds, or fixed at ``design_values`` ((n_design,), a design from another solve);
    with PCSA factors the muscle volume may grow by at most ``max_volume_increase``
    (``design_volume_constraint``; None: unconstrained).
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, not {criterion!r}")
    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"criterion scale must be finite and > 0, not {scale}")
    spec, layout = running.spec, running.layout
    model = layout.model
    states, controls = list(running.states), list(running.controls)
    parameter, definition, displacement = displacement_parameter(layout)
    stride_time = _duration_times(2.0, len(states))
    integrand = running.integrands[criterion]
    x, u, p, t = _symbols(layout)
    if criterion == "mincot" and layout.designed is not None:  # per kg of the design's mass
        integrand = casadi.Function("mincot_rate_per_kg", [x, u, p, t],
                                    [integrand(x, u, p, t) / layout.body_mass(p)])
        goal = IntegralGoal("criterion", integrand, 1.0 / scale, displacement)
    elif criterion == "mincot":
        goal = IntegralGoal("criterion", integrand, 1.0 / (scale * model.total_mass),
                            displacement)
    else:
        goal = IntegralGoal("criterion", integrand, 1.0 / scale, stride_time)
    q, qd, _ = layout.split_states(x)
    excitation, actuator, qdd = layout.split_controls(u)
    passive_goal = IntegralGoal("passive", casadi.Function(
        "passive_penalty", [x, u, p, t], [casadi.sumsqr(running.passive(q, qd)[1])]),
        spec.passive_weight)
    goals = [goal, passive_goal]
    if spec.excitation_regularization:
        goals.append(IntegralGoal("excitations", casadi.Function(
            "excitation_effort", [x, u, p, t], [casadi.sumsqr(excitation)]),
            spec.excitation_regularization, stride_time))
    if not spec.lock_lumbar and spec.lumbar_effort:
        goals.append(IntegralGoal("lumbar", casadi.Function(
            "lumbar_effort", [x, u, p, t], [casadi.sumsqr(actuator)]), spec.lumbar_effort,
            stride_time))
    if spec.acceleration_regularization:
        goals.append(IntegralGoal("accelerations", casadi.Function(
            "accelerations", [x, u, p, t], [casadi.sumsqr(qdd)]),
            spec.acceleration_regularization))
    if speed_weight:
        goals.append(_speed_goal(speed_weight, displacement))
    pelvis_tx = _value_path(model, "pelvis_tx")
    # a locked lumbar angle is held by its bounds (its speed and acceleration follow from the
    # dynamics defects; pairing the fixed angle in the symmetry constraint gives all-zero
    # constraint Jacobian rows)
    lumbar = _value_path(model, lumbar_coordinate(spec.model))
    symmetry = half_cycle_symmetry(
        layout, states, controls,
        control_names=[c for c in layout.control_names
                       if c not in _derivative_controls(layout)],
        free_states=[pelvis_tx, lumbar] if spec.lock_lumbar else [pelvis_tx])
    start = layout.design_values_of(guess) if design_values is None else \
        np.asarray(design_values, dtype=float).ravel()
    design = dict(zip(layout.design_names, start, strict=True))
    volume = (design_volume_constraint(layout, max_increase=max_volume_increase),) \
        if layout.designed is not None and layout.designed.space.muscles \
        and max_volume_increase is not None else ()
    guess = with_tendon_force_guess(layout, guess)
    guess_displacement = displacement_of(layout, guess) if spec.speed is None \
        else spec.speed * (guess.time[-1] - guess.time[0])
    guess = _with_parameters(replace(guess, parameters=None, parameter_names=None)
                             if design_values is not None else guess,
                             {**design, "displacement": guess_displacement})
    speed = () if spec.speed is None else (average_speed_constraint(layout, spec.speed),)
    problem = OptimalControlProblem(
        name=name or f"running-{criterion}", states=states, controls=controls,
        parameters=[*design_variables(layout, design_values), parameter],
        dynamics=gait_dynamics(layout),
        path_constraints=(skeletal_residual(layout, ligaments=running.passive),
                          *((tendon_equilibrium(layout),) if layout.compliant_tendons else ())),
        goals=tuple(goals),
        endpoint_constraints=(symmetry, *speed, definition, *volume),
        initial_time=0.0, final_time=spec.step_time_bounds, guess=guess,
        derivative_controls=_derivative_controls(layout))
    speed_text = "free speed" if spec.speed is None else f"{spec.speed} m/s"
    description = (f"Miller et al. 2012 running step, {criterion} criterion, "
                   f"{speed_text}, step time in [{spec.step_time_bounds[0]:.3f}, "
                   f"{spec.step_time_bounds[1]:.3f}] s, {spec.model}")
    ipopt = {**spec.ipopt, **spec.criterion_ipopt.get(criterion, {})}
    stages: tuple = ()
    if staged and spec.quasi_newton_stage is not None:
        from staticdyn.gait.staging import SolveStage

        stage = spec.quasi_newton_stage
        stages = (SolveStage("quasi-newton", None,
                             {"hessian_approximation": "limited-memory",
                              "max_iterations": stage["max_iterations"]},
                             solve_options={"max_iterations": stage["max_iterations"],
                                            "ipopt_options": dict(stage["ipopt"])},
                             final_when_solved=spec.accepts_quasi_newton_optimum),)
    return GaitProblem(problem.name, problem, layout, description, ipopt,
                       mesh_intervals=spec.mesh_intervals, passive_torques=running.passive,
                       stages=stages, continued_ipopt_options=dict(spec.polish_ipopt))


# ----------------------------------------------------------------------------------------------
# the synthetic running guess
# ----------------------------------------------------------------------------------------------
def _bump(phase: np.ndarray, centre: float, width: float) -> np.ndarray:
    """A periodic Gaussian bump of the stride phase (period 1)."""
    d = (phase - centre + 0.5) % 1.0 - 0.5
    return np.exp(-0.5 * (d / width) ** 2)


def right_leg_pattern(phase: np.ndarray) -> dict[str, np.ndarray]:
    """Hand-set running angles (deg) of the right leg over the stride phase (0 = right heel
    strike), the shapes of typical running kinematics at 3-4 m/s: ``thigh`` the thigh's angle
    to the vertical in the sagittal plane (+ forward: 27° at strike, −22° at toe-off, 40° in
    late swing), ``knee_angle`` (OpenSim's, flexion −: 20° flexed at strike, 40° in
    mid-stance, 100° in swing), ``ankle_angle`` (dorsiflexion +: 5° at strike, 18° in
    mid-stance, −20° at toe-off), built from smooth periodic bumps. Only a starting point for
    the optimizer."""
    thigh = 9.0 + 31.0 * np.cos(2 * np.pi * (phase - 0.85))
    knee = -18.0 - 22.0 * _bump(phase, 0.15, 0.07) - 82.0 * _bump(phase, 0.62, 0.12)
    ankle = 3.0 + 15.0 * _bump(phase, 0.16, 0.07) - 25.0 * _bump(phase, 0.38, 0.07)
    return {"thigh": thigh, "knee_angle": knee, "ankle_angle": ankle}


def _lowest_sphere(model, q: np.ndarray, side: str) -> np.ndarray:
    """Height of the lowest point of the ``side`` foot's contact spheres (m) along q."""
    kinematics = forward_kinematics_function(model)
    origins, rotations = evaluate_frames(kinematics, q)[:2]
    names = model.body_names
    lowest = np.full(q.shape[0], np.inf)
    for geometry in model.contact_geometry:
        if geometry.radius is None or not geometry.frame.endswith(side):
            continue
        b = names.index(geometry.frame)
        origin = origins[:, 3 * b:3 * b + 3]
        rotation = rotations[:, 9 * b:9 * b + 9].reshape(-1, 3, 3)
        centre = origin + rotation @ np.asarray(geometry.location)
        lowest = np.minimum(lowest, centre[:, 1] - geometry.radius)
    return lowest


def synthetic_guess(running: RunningModel, n_times: int = 101, *,
                    stance_fraction: float = 0.34, flight_height: float = 0.02,
                    pelvis_tilt: float = -15.0, indentation: float = 0.01,
                    activation: float = 0.1) -> Guess:
    """A running step built by hand (no optimization): :func:`right_leg_pattern` for the
    right leg (hip flexion = thigh angle − pelvis tilt), the same half a stride later for the
    left, pelvis tilt constant, the pelvis moving forward at the spec's speed, its height set
    so that the right foot's lowest contact sphere sinks ``indentation`` into the floor
    during the right stance (``stance_fraction`` of the stride) and, in flight, a straight
    line to the left foot's strike plus an arc of ``flight_height``; speeds and
    accelerations by differentiating the periodic pattern; activations and excitations
    ``activation``."""
    spec, layout = running.spec, running.layout
    model = layout.numeric_model()  # the nominal design, with one
    n, m = model.n_coordinates, model.n_muscles
    step = spec.step_time
    time = np.linspace(0.0, step, n_times)
    dense = np.linspace(-step, 2 * step, 3 * (n_times - 1) + 1)  # periodic, for derivatives

    def angles(t):
        phase_r = (t / (2 * step)) % 1.0
        phase_l = (phase_r + 0.5) % 1.0
        q = np.zeros((t.size, n))
        for side, phase in (("_r", phase_r), ("_l", phase_l)):
            pattern = right_leg_pattern(phase)
            q[:, model.coordinate_index(f"hip_flexion{side}")] = np.deg2rad(
                pattern["thigh"] - pelvis_tilt)
            for joint in ("knee_angle", "ankle_angle"):
                q[:, model.coordinate_index(f"{joint}{side}")] = np.deg2rad(pattern[joint])
        q[:, model.coordinate_index("pelvis_tilt")] = np.deg2rad(pelvis_tilt)
        q[:, model.coordinate_index(lumbar_coordinate(spec.model))] = np.deg2rad(
            spec.lumbar_angle)
        q[:, model.coordinate_index("pelvis_tx")] = spec.speed * t
        return q

    # pelvis height over one step from the right foot's stance, then periodic
    one = angles(time)
    height = -_lowest_sphere(model, one, "_r") - indentation
    take_off = 2 * stance_fraction * step
    flying = time > take_off
    arc = np.sin(np.pi * np.clip((time - take_off) / (step - take_off), 0.0, 1.0))
    k = int(np.searchsorted(time, take_off))
    line = height[k] + (height[0] - height[k]) * np.clip((time - take_off)
                                                          / (step - take_off), 0.0, 1.0)
    height = np.where(flying, line + flight_height * arc, height)
    q_dense = angles(dense)
    ty = model.coordinate_index("pelvis_ty")
    q_dense[:, ty] = np.interp(dense % step, time, height)
    kernel = np.ones(9) / 9  # smooth the kinks at toe-off and strike
    q_dense[:, ty] = np.convolve(np.pad(q_dense[:, ty], 4, mode="edge"), kernel, "valid")
    qd_dense = np.gradient(q_dense, dense, axis=0)
    qdd_dense = np.gradient(qd_dense, dense, axis=0)
    inside = slice(n_times - 1, 2 * (n_times - 1) + 1)
    q, qd, qdd = q_dense[inside], qd_dense[inside], qdd_dense[inside]
    lumbar = model.coordinate_index(lumbar_coordinate(spec.model))
    qd[:, lumbar] = 0.0
    qdd[:, lumbar] = 0.0
    states = np.hstack([q, qd, np.full((n_times, m), activation)])
    controls = np.hstack([np.full((n_times, m), activation),
                          np.zeros((n_times, len(model.actuators))), qdd])
    return Guess(time, states, controls, state_names=layout.state_names[:states.shape[1]],
                 control_names=layout.control_names[:controls.shape[1]])
