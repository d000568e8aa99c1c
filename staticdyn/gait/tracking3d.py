"""``subject01-3d-tracking``: a muscle-driven 3-D tracking half gait cycle of subject01 walk1.

The problem (:func:`tracking_problem`, declared by :class:`Tracking3DSpec`):

- **model**: :func:`staticdyn.model.preparation.gait3d_model` — gait2354 with 54
  DeGrooteFregly2016 muscles (rigid tendons by default), subtalar and mtp **locked** at the
  IK's constants (welds: 19 DOF; the IK holds them constant and no muscle crosses mtp, so they
  are constants of the problem, not tracked, not in the symmetry), 12 smooth Hunt–Crossley
  contact spheres, ligament torques on 13 axes (``passive_torques_function``) in the
  skeletal residual; each muscle's own activation time constants (gait2354: 10 / 40 ms, the
  model's, as Moco runs it; the tracking reproduces measured motion, not A&P's protocol).
- **window**: right heel strike 0.6182 s to left heel strike 1.2452 s (force plates, 20 N;
  :func:`staticdyn.gait_data.half_cycle`), in the trial's own clock; the trial expressed
  overground (:func:`staticdyn.gait_data.overground_trial`, belt speed 1.128 m/s).
- **goals**: tracking of the 6 Hz low-pass IK coordinates (values, and speeds with a small
  weight) normalized by ``angle_tolerance`` (rotations) — every rotational coordinate the IK
  does not hold constant; pelvis_ty (height) and pelvis_tx untracked, pelvis_tz weakly;
  ground reactions of both feet (fore–aft and vertical: the plane projection with normal z)
  normalized by body weight; control effort (mean squared excitation).
- **constraints**: implicit skeletal dynamics (q̈ controls; inverse dynamics − muscle moments −
  passive torques = 0 at every node); sign-aware half-cycle symmetry
  (:func:`staticdyn.gait.mirror.model_mirror`: right/left swap, pelvis_list,
  pelvis_rotation, pelvis_tz, lumbar_bending, lumbar_rotation negated, pelvis_tx advancing);
  the average forward pelvis speed equal to the IK's over the window.
- **residual actuators**: none by default (``pelvis_residuals`` > 0 adds six on the pelvis,
  penalised by that weight).
- **guess**: the filtered IK trajectory plus static-optimization activations of the same trial
  (:func:`staticdyn.static.solve.static_optimization`, with pelvis reserves).
- **transcription**: Hermite–Simpson, 25 mesh intervals by default; variables scaled by their
  bounds; exact Hessian from per-node derivatives, IPOPT's adaptive barrier.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import casadi
import numpy as np

from staticdyn.gait.elements import (
    GaitLayout,
    contact_groups,
    contact_tracking_goal,
    control_effort_goal,
    gait_dynamics,
    gait_variables,
    half_cycle_symmetry,
    skeletal_residual,
    state_tracking_goal,
    tracked_state_reference,
)
from staticdyn.gait.mirror import Mirror, model_mirror
from staticdyn.gait.outputs3d import (  # re-exported: the outputs live in their own module
    coordinate_table as coordinate_table,
)
from staticdyn.gait.outputs3d import foot_loads as foot_loads
from staticdyn.gait.outputs3d import full_cycle_table as full_cycle_table
from staticdyn.gait.outputs3d import grf_errors as grf_errors
from staticdyn.gait.outputs3d import ground_reactions_table as ground_reactions_table
from staticdyn.gait.outputs3d import mirrored_cycle as mirrored_cycle
from staticdyn.gait.outputs3d import solve_and_write as solve_and_write
from staticdyn.gait.outputs3d import summary_of as summary_of
from staticdyn.gait.outputs3d import tracked_coordinates as tracked_coordinates
from staticdyn.gait.outputs3d import tracking_errors as tracking_errors
from staticdyn.gait.outputs3d import write_outputs as write_outputs
from staticdyn.model.model import CoordinateActuator, Model
from staticdyn.ocp.problem import (
    EndpointConstraint,
    Guess,
    IntegralGoal,
    OptimalControlProblem,
)

SX = casadi.SX

NAME = "subject01-3d-tracking"


@dataclass(frozen=True)
class Tracking3DSpec:
    """Everything that defines the 3-D tracking problem.

    Attributes
    ----------
    trial : the trial (IK coordinates and ExternalLoads).
    window : (t0, t1) s in the trial's clock; None: right → left heel strike from the plates.
    speed : belt speed m/s; None: :func:`staticdyn.gait_data.belt_speed` (1.128 m/s).
    lowpass : Hz, the IK filter (OpenSim's Butterworth, forward and backward).
    tendon : "rigid" or "compliant".
    activation_time_constants : "model" (each muscle's own) or "anderson_pandy_2001".
    angle_tolerance : rad; the tracking term is Σ ((q − q_ref)/tolerance)² per coordinate.
    speed_tolerance : rad/s for the speeds' term (0 or inf: speeds untracked).
    translation_tolerance : m for pelvis_tz (pelvis_tx and pelvis_ty are untracked).
    grf_tolerance : fraction of body weight for the ground-reaction term.
    tracking_weight, grf_weight, effort_weight : weights (effort: mean squared excitation).
    pelvis_residuals : weight of the pelvis residual actuators' ∫ Σ u² (0: no residuals).
    residual_optimal_force : N m / N per unit control of the pelvis residuals.
    mirror_overrides : coordinate → (partner, sign), replacing the model-derived entries.
    initial_joint_states : "free", or "reference": the joint angles and speeds at t0 fixed to
        the reference's (:func:`with_initial_joint_states`, as ``ap2001-3d`` fixes them).
    mesh_intervals, method : the default transcription.
    ipopt : IPOPT options.
    """

    name: str = NAME
    trial: str = "subject01_walk1"
    base_model: str = "subject01_gait2354"
    window: tuple[float, float] | None = None
    speed: float | None = None
    lowpass: float = 6.0
    tendon: str = "rigid"
    activation_time_constants: str = "model"
    angle_tolerance: float = float(np.deg2rad(2.0))
    speed_tolerance: float = float(np.deg2rad(60.0))
    translation_tolerance: float = 0.02
    grf_tolerance: float = 0.05
    tracking_weight: float = 1.0
    grf_weight: float = 1.0
    effort_weight: float = 10.0
    pelvis_residuals: float = 0.0
    residual_optimal_force: float = 100.0
    mirror_overrides: dict[str, tuple[str, float]] = field(default_factory=dict)
    initial_joint_states: str = "free"
    mesh_intervals: int = 25
    method: str = "hermite-simpson"
    ipopt: dict[str, Any] = field(default_factory=lambda: {"mu_strategy": "adaptive"})
    #: typical IPOPT iterations at the default mesh (docs/subject01_3d.md, docs/ap2001_3d.md):
    #: the progress display's estimate of the time left; None: 55 with free initial joint
    #: states, 76 with them fixed
    expected_iterations: int | None = None


PELVIS = ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty",
          "pelvis_tz")


@dataclass(frozen=True)
class TrackingReference:
    """The data the problem tracks, in the overground frame, trial clock."""

    window: tuple[float, float]
    speed: float  # belt speed, m/s
    time: np.ndarray  # filtered IK times
    values: np.ndarray  # (n, n_coordinates) model order
    speeds: np.ndarray
    spline: Any  # [values, speeds]
    loads: Any  # overground ExternalLoads
    constant: dict[str, float]  # coordinates the IK holds constant (locked)
    trial: Any

    def at(self, time: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, q̈ of the filtered reference at ``time``."""
        n = self.values.shape[1]
        table = self.spline.value(time)
        return table[:, :n], table[:, n:], self.spline.derivative(time, 1)[:, n:]


def prepared_model(spec: Tracking3DSpec) -> Model:
    """The spec's :func:`~staticdyn.model.preparation.gait3d_model`, with pelvis residual
    actuators when ``pelvis_residuals`` > 0."""
    from staticdyn.model.preparation import gait3d_model

    model = gait3d_model(spec.base_model, tendon=spec.tendon,  # type: ignore[arg-type]
                         activation_time_constants=spec.activation_time_constants)  # type: ignore[arg-type]
    if spec.pelvis_residuals > 0:
        residuals = tuple(CoordinateActuator(f"residual_{c}", c, spec.residual_optimal_force,
                                             -10.0, 10.0) for c in PELVIS)
        model = replace(model, actuators=tuple(model.actuators) + residuals)
    return model


def tracking_reference(spec: Tracking3DSpec, model: Model) -> TrackingReference:
    """The overground, 6 Hz-filtered IK and the ground reactions over the spec's window."""
    from staticdyn.gait_data import belt_speed, constant_coordinates, half_cycle, overground_trial
    from staticdyn.io.trials import load_trial
    from staticdyn.model.builtin import load_model
    from staticdyn.motion import coordinate_matrix

    trial = load_trial(spec.trial)
    base = load_model(spec.base_model)
    speed = spec.speed if spec.speed is not None else belt_speed(trial, base).speed
    window = spec.window or half_cycle(trial)
    overground, _, speed = overground_trial(trial, speed)
    table = overground.coordinates
    table = table[["time"] + list(model.coordinate_names)]
    time, q = coordinate_matrix(model, table)  # SI units
    reference_time, values, speeds, spline = tracked_state_reference(model, time, q,
                                                                     spec.lowpass)
    constant = constant_coordinates(trial, base)
    return TrackingReference(tuple(map(float, window)), float(speed), reference_time, values,
                             speeds, spline, overground.external_loads, constant, overground)


def _coordinate_bounds(model: Model, reference: TrackingReference, mirror: Mirror
                       ) -> dict[str, tuple[float, float]]:
    """The reference's range over the window widened by 20° (rotations) or 0.2 m, within
    the model's ranges, and made mirror-consistent (each coordinate's bounds contain its
    partner's mirrored ones); pelvis_ty [0.7, 1.3] m."""
    t0, t1 = reference.window
    inside = (reference.time >= t0 - 0.05) & (reference.time <= t1 + 0.05)
    bounds = {}
    for j, coordinate in enumerate(model.coordinates):
        values = reference.values[inside, j]
        margin = np.deg2rad(20.0) if coordinate.is_rotational else 0.2
        low, high = float(values.min() - margin), float(values.max() + margin)
        low, high = max(low, coordinate.range[0]), min(high, coordinate.range[1])
        bounds[coordinate.name] = (low, high)
    for name, (partner, sign) in mirror.coordinates.items():  # mirror-consistent bounds
        if name in mirror.advancing:
            continue
        plow, phigh = bounds[partner]
        images = sorted((sign * plow, sign * phigh))
        bounds[name] = (min(bounds[name][0], images[0]), max(bounds[name][1], images[1]))
    bounds["pelvis_ty"] = (0.7, 1.3)
    return bounds


def with_initial_joint_states(states: list, model: Model, reference: TrackingReference,
                              fixed_pelvis: tuple[str, ...] = ()) -> list:
    """``states`` with every non-pelvis joint angle and speed at t0 bounded to the reference's
    (subject01 at right heel strike: A&P 2001 took their initial state from data), and
    pelvis_tx(t0) fixed (the translation null space); the other pelvis values and speeds
    free unless named in ``fixed_pelvis``."""
    q0, qd0, _ = reference.at(np.array([reference.window[0]]))
    fixed = [c.name for c in model.coordinates
             if not c.name.startswith("pelvis_") or c.name in fixed_pelvis]
    states = list(states)
    for k, variable in enumerate(states):
        parts = variable.name.split("/")
        if variable.name.startswith("/jointset/") and parts[-2] in model.coordinate_names:
            coordinate, kind = parts[-2], parts[-1]
            j = model.coordinate_index(coordinate)
            if coordinate in fixed or (coordinate == "pelvis_tx" and kind == "value"):
                value = float((q0 if kind == "value" else qd0)[0, j])
                states[k] = replace(variable, initial_lower=value, initial_upper=value)
    return states


def _tracking_weights(spec: Tracking3DSpec, model: Model) -> np.ndarray:
    """Per-state weights (values then speeds) of the tracking term."""
    n = model.n_coordinates
    weights = np.zeros(2 * n)
    speed_weight = 0.0 if not (np.isfinite(spec.speed_tolerance) and spec.speed_tolerance > 0) \
        else 1.0 / spec.speed_tolerance**2
    for j, coordinate in enumerate(model.coordinates):
        if coordinate.is_rotational:
            weights[j] = 1.0 / spec.angle_tolerance**2
            weights[n + j] = speed_weight
        elif coordinate.name == "pelvis_tz":
            weights[j] = 1.0 / spec.translation_tolerance**2
    return weights / max(1, sum(c.is_rotational for c in model.coordinates))


def pelvis_speed_constraint(layout: GaitLayout, speed: float,
                            coordinate: str = "pelvis_tx") -> EndpointConstraint:
    """(q_f − q_0)/(t_f − t_0) = speed for the advancing coordinate (m/s)."""
    index = layout.model.coordinate_index(coordinate)
    n_x, n_u = len(layout.state_names), len(layout.control_names)
    x0, xf = SX.sym("x0", n_x), SX.sym("xf", n_x)
    u0, uf = SX.sym("u0", n_u), SX.sym("uf", n_u)
    p, t0, tf = SX.sym("p", 0), SX.sym("t0"), SX.sym("tf")
    residual = (xf[index] - x0[index]) / (tf - t0) - speed
    return EndpointConstraint("speed", casadi.Function("speed", [x0, xf, u0, uf, p, t0, tf],
                                                        [residual]), 0.0, 0.0,
                              labels=[f"average {coordinate} speed"])


def mean_effort_goal(layout: GaitLayout, weight: float) -> IntegralGoal:
    """weight · ∫ mean(e²) dt over the muscle excitations (and actuator controls)."""
    return control_effort_goal(layout, weight / max(1, layout.n_muscles))


def residual_goal(layout: GaitLayout, weight: float) -> IntegralGoal:
    """weight · ∫ Σ u_res² dt over the residual actuators' controls."""
    x, u = SX.sym("x", len(layout.state_names)), SX.sym("u", len(layout.control_names))
    _, control, _ = layout.split_controls(u)
    return IntegralGoal("residuals", casadi.Function("residuals", [x, u, SX.sym("p", 0),
                                                                   SX.sym("t")],
                                                     [casadi.sumsqr(control)]), weight)


def static_optimization_guess(model: Model, reference: TrackingReference,
                              time: np.ndarray, lowpass: float = 6.0) -> np.ndarray:
    """Activations (len(time), n_muscles) from the project's static optimization of the same
    (overground, 6 Hz) trial, with pelvis and lumbar reserves, interpolated onto ``time``."""
    from staticdyn.static.solve import static_optimization

    plain = replace(model, contact_forces=(), contact_geometry=(),
                    actuators=tuple(a for a in model.actuators
                                    if not a.name.startswith("residual_")))
    table = reference.trial.coordinates
    table = table[["time"] + list(plain.coordinate_names)]
    reserves = {c: 1.0 for c in PELVIS}
    t0, t1 = reference.window
    solution = static_optimization(plain, table, loads=reference.loads, reserves=reserves,
                                   start=t0 - 0.05, end=t1 + 0.05, lowpass=lowpass)
    activations = solution.activations[list(plain.muscle_names)]
    so_time = activations.index.to_numpy(dtype=float)
    values = activations.to_numpy(dtype=float)
    return np.column_stack([np.interp(time, so_time, values[:, i])
                            for i in range(values.shape[1])])


def tracking_guess(layout: GaitLayout, reference: TrackingReference,
                   activations: np.ndarray | None = None, samples: int = 101,
                   lowpass: float = 6.0) -> Guess:
    """The filtered IK (q, q̇, q̈) over the window plus activations (and equal excitations)
    from static optimization (``activations`` given on the same samples) or 0.1."""
    model = layout.model
    t0, t1 = reference.window
    time = np.linspace(t0, t1, samples)
    q, qd, qdd = reference.at(time)
    if activations is None:
        activations = static_optimization_guess(model, reference, time, lowpass)
    low = np.array([m.min_control for m in model.muscles])
    activations = np.clip(activations, low, 1.0)
    states = np.hstack([q, qd, activations])
    controls = np.hstack([activations, np.zeros((time.size, len(model.actuators))), qdd])
    return Guess(time, states, controls, state_names=layout.state_names[:states.shape[1]],
                 control_names=layout.control_names[:controls.shape[1]])


def tracking_problem(spec: Tracking3DSpec | None = None, *, guess: bool | Guess = True):
    """The 3-D tracking problem as a :class:`staticdyn.gait.problems.GaitProblem`.

    ``guess``: True builds the IK + static-optimization guess, False none (bounds' midpoints),
    or a given :class:`Guess`.
    """
    from staticdyn.gait.problems import GaitProblem, _derivative_controls
    from staticdyn.model.preparation import passive_torques_function

    spec = spec or Tracking3DSpec()
    model = prepared_model(spec)
    reference = tracking_reference(spec, model)
    mirror = model_mirror(model, spec.mirror_overrides or None)
    states, controls, layout = gait_variables(model,
                                              _coordinate_bounds(model, reference, mirror),
                                              tendon=spec.tendon, skeletal_dynamics="implicit")
    if spec.initial_joint_states == "reference":
        states = with_initial_joint_states(states, model, reference)
    elif spec.initial_joint_states != "free":
        raise ValueError(f"initial_joint_states must be 'free' or 'reference', not "
                         f"{spec.initial_joint_states!r}")
    passive, ligament_axes = passive_torques_function(model)
    t0, t1 = reference.window
    body_weight = model.total_mass * float(np.linalg.norm(model.gravity))
    groups = contact_groups(model)
    loads = reference.loads
    grf = {group: (loads.time, loads.force(group)) for group in groups}
    goals = [
        state_tracking_goal(layout, reference.time, reference.spline, spec.tracking_weight,
                            t1, weights=_tracking_weights(spec, model)),
        contact_tracking_goal(layout, groups, grf,
                              spec.grf_weight / (spec.grf_tolerance**2 * body_weight)),
        mean_effort_goal(layout, spec.effort_weight),
    ]
    if spec.pelvis_residuals > 0:
        goals.append(residual_goal(layout, spec.pelvis_residuals))
    symmetry = half_cycle_symmetry(layout, states, controls, mirror=mirror)
    q0, _, _ = reference.at(np.array([t0, t1]))
    forward = model.coordinate_index(mirror.advancing[0]) if mirror.advancing else None
    speed = float((q0[1, forward] - q0[0, forward]) / (t1 - t0)) if forward is not None else 0.0
    constraints = [symmetry]
    if forward is not None:
        constraints.append(pelvis_speed_constraint(layout, speed, mirror.advancing[0]))
    path_constraints = (skeletal_residual(layout, ligaments=passive),)
    if isinstance(guess, Guess):
        initial = guess
    elif guess:
        initial = tracking_guess(layout, reference, lowpass=spec.lowpass)
    else:
        initial = None
    problem = OptimalControlProblem(
        name=spec.name, states=states, controls=controls, parameters=(),
        dynamics=gait_dynamics(layout, "de_groote"), path_constraints=path_constraints,
        goals=tuple(goals), endpoint_constraints=tuple(constraints), initial_time=t0,
        final_time=t1, guess=initial, derivative_controls=_derivative_controls(layout))
    description = (f"subject01 walk1 3-D tracking, half cycle {t0:.4f}-{t1:.4f} s overground "
                   f"(belt {reference.speed:.3f} m/s), {model.n_muscles} DeGroote muscles, "
                   f"{spec.tendon} tendons, {model.n_coordinates} DOF, {len(ligament_axes)} "
                   f"ligament axes, IK {spec.lowpass:g} Hz and GRF tracking, effort, "
                   "sign-aware symmetry, pelvis "
                   + ("residuals" if spec.pelvis_residuals > 0 else "unactuated"))
    gait = GaitProblem(spec.name, problem, layout, description, dict(spec.ipopt),
                       mesh_intervals=spec.mesh_intervals, method=spec.method,
                       expected_iterations=spec.expected_iterations or (
                           55 if spec.initial_joint_states == "free" else 76),
                       passive_torques=passive, parallelization="thread")
    tracking = Tracking3D(gait, spec, reference, mirror, speed)
    return tracking.with_outputs()


@dataclass(frozen=True)
class Tracking3D:
    """The built problem with what its outputs need."""

    gait: Any  # GaitProblem
    spec: Tracking3DSpec
    reference: TrackingReference
    mirror: Mirror
    pelvis_speed: float

    @property
    def problem(self) -> OptimalControlProblem:
        return self.gait.problem

    @property
    def layout(self) -> GaitLayout:
        return self.gait.layout

    def solve(self, mesh_intervals: int | None = None, **options: Any):
        """Solve at the spec's mesh (or ``mesh_intervals``) and method."""
        return self.gait.solve(mesh_intervals, **options)

    def with_outputs(self) -> Tracking3D:
        """This problem with its gait problem's ``outputs`` set to :func:`write_outputs`."""
        from dataclasses import replace

        gait = replace(self.gait, outputs=lambda solution, directory: write_outputs(
            self, solution, directory, common=False))
        return replace(self, gait=gait)


def build_problem(name: str = NAME, **options: Any):
    """Registry entry: the named 3-D problem (``options`` replace fields of the spec)."""
    if name != NAME:
        from staticdyn.errors import DataError

        raise DataError(f"unknown 3-D problem {name!r}")
    return tracking_problem(Tracking3DSpec(**options)).gait
