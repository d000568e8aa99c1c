"""``ap2001-3d``: Anderson & Pandy (2001)'s predictive half gait cycle on subject01's 3-D model.

A&P 2001 §2.2 (J Biomech 34:153, Eqs. 1-9) on :func:`staticdyn.model.preparation.gait3d_model`
(gait2354, 54 DeGrooteFregly2016 muscles, subtalar and mtp locked: 19 DOF, 12 contact
spheres, ligament torques on 13 axes):

- **objective** (Eq. 9, divided by body mass m, which changes the value, not the optimum):
  ``∫ Ė dt / (m Δx_com) + (0.001 / m) ∫ Σ T_lig² dt``, Ė the whole-body metabolic rate
  (:data:`METABOLICS`; basal + Σ muscles' activation, maintenance, shortening heat and work),
  Δx_com the centre-of-mass displacement along the direction of progression (ground x; a
  static parameter tied to the motion by an endpoint constraint), T_lig the ligament torques
  about the 13 axes that remain of A&P's 17 with subtalar and mtp locked (Eq. 8). The first
  term is the cost of transport in J/(kg m).
- **regularizations**, separate reported terms (their share of the objective is in the
  summary): ``effort_regularization · ∫ mean(u²) dt`` on the excitations and
  ``acceleration_regularization · ∫ Σ q̈² dt`` on the implicit accelerations (IPOPT's iterates
  oscillate without them, as on the planar problem).
- **dynamics**: A&P Eq. 2 activation dynamics (τ_rise 22 ms, τ_fall 200 ms); compliant tendons
  (De Groote 2016's implicit formulation: normalized tendon forces states, their derivatives
  controls, fiber-tendon equilibrium a path constraint; ``tendon="rigid"`` as an option);
  implicit skeletal dynamics (q̈ controls; inverse dynamics − muscle − passive torques = 0).
- **symmetry** (Eqs. 3-6): the sign-aware mirror of :mod:`staticdyn.gait.mirror` on q, q̇
  (pelvis_tx advancing, left out), activations, tendon forces and excitations.
- **time**: fixed to subject01's half cycle, right heel strike 0.6182 s → left heel strike
  1.2452 s (0.627 s), trial clock.
- **initial state** (A&P took theirs from data): the joint angles and angular velocities of
  every non-pelvis coordinate at t0 equal subject01 walk1's (overground, 6 Hz IK and its spline
  derivative) at right heel strike; pelvis_tx(t0) fixed at its overground value (removes the
  translation null space). Departure, stated: the pelvis's other initial values and speeds
  (tilt, list, rotation, height, tz) are free, as on the planar problem. The initial
  activations are free (A&P's a_m(0) controls).
- **speed** emerges: no speed constraint.
- **actuators**: none (no residuals or reserves; the pelvis is driven by contact and muscles).
- **guess**: the ``subject01-3d-tracking`` solution with the same initial joint states fixed
  (:data:`staticdyn.gait.problems.GUESS_PROBLEM`, ``GUESS_OPTIONS``), its excitations
  re-derived for Eq. 2 from its activations (:func:`anderson_pandy_excitations`), tendon forces
  from the rigid-tendon muscle forces.
- **solve, a departure** (:func:`staged_gait_problem`): a feasibility stage (these
  constraints, the tracking problem's IK + effort objective) first, from the guess: the
  tracking solution is not consistent with A&P Eq. 2's activation dynamics and compliant
  tendons, and from an infeasible start IPOPT's barrier pushed every activation to ≈ 0.5 (13 →
  35 J/(kg m), measured with the exact Hessian and with L-BFGS); it ends at its first nearly
  feasible iterate (:data:`FEASIBILITY_IPOPT`); then Eq. 9 from that point (monotone barrier,
  μ₀ = 1e-4, L-BFGS, IPOPT's acceptable termination on L-BFGS's flat tail:
  :data:`PREDICTIVE_IPOPT`). Measured iterations and times: docs/ap2001_3d.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import casadi
import numpy as np
import pandas as pd

from staticdyn.gait.ap2001_3d_strategy import (  # noqa: F401  (the strategy's names, here too)
    EXPECTED_ITERATIONS,
    FEASIBILITY_IPOPT,
    PREDICTIVE_IPOPT,
    staged_gait_problem,
)
from staticdyn.gait.elements import (
    GaitLayout,
    acceleration_regularization_goal,
    gait_dynamics,
    gait_variables,
    half_cycle_symmetry,
    ligament_penalty_goal,
    metabolic_goal,
    skeletal_residual,
    tendon_equilibrium,
)
from staticdyn.gait.mirror import model_mirror
from staticdyn.gait.musculoskeletal import centre_of_mass_function
from staticdyn.gait.tracking3d import (
    Tracking3D,
    Tracking3DSpec,
    _coordinate_bounds,
    coordinate_table,
    foot_loads,
    mean_effort_goal,
    prepared_model,
    tracking_guess,
    tracking_reference,
    with_initial_joint_states,
    write_outputs,
)
from staticdyn.ocp.problem import (
    EndpointConstraint,
    EndpointFunction,
    Guess,
    OptimalControlProblem,
    Variable,
)

SX = casadi.SX

NAME = "ap2001-3d"
#: The metabolic model (A&P's Ḃ + Σ(Ȧ + Ṁ + Ṡ + Ẇ); see staticdyn.model.metabolics).
METABOLICS = "umberger_anderson"  # Umberger 2003 heat rates, Anderson 1999 shortening heat
#: A&P 2001 Eq. 8's weight w.
LIGAMENT_WEIGHT = 0.001
#: The sagittal joint angles compared with subject01's walk.
SAGITTAL = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")


@dataclass(frozen=True)
class AndersonPandy3DSpec:
    """Everything that defines ``ap2001-3d`` (see the module doc).

    Attributes
    ----------
    tendon : "compliant" (A&P's) or "rigid".
    metabolics : metabolic model name (:func:`staticdyn.model.metabolics.metabolic_rate_function`).
    ligament_weight : A&P Eq. 8's w (the objective is Eq. 9 divided by body mass).
    effort_regularization : weight of ∫ mean(u²) dt (excitations).
    acceleration_regularization : weight of ∫ Σ q̈² dt.
    initial_joint_states : "reference" (subject01's at right heel strike) or "free".
    fixed_pelvis : pelvis coordinates whose initial value and speed are also fixed to the data
        (pelvis_tx's value is fixed whenever the joints are).
    stage : "predictive" (the problem) or "feasibility": the same constraints with the
        tracking problem's IK-tracking and effort objective, solved first from the tracking
        solution to reach a feasible start.
    staged : the predictive problem's ``solve`` runs the feasibility stage first
        (:func:`staged_gait_problem`); False: one IPOPT run from the guess.
    """

    name: str = NAME
    trial: str = "subject01_walk1"
    base_model: str = "subject01_gait2354"
    tendon: str = "compliant"
    metabolics: str = METABOLICS
    ligament_weight: float = LIGAMENT_WEIGHT
    effort_regularization: float = 1.0
    acceleration_regularization: float = 1e-6
    initial_joint_states: str = "reference"
    fixed_pelvis: tuple[str, ...] = ()
    stage: str = "predictive"
    staged: bool = True
    mesh_intervals: int = 25
    method: str = "hermite-simpson"
    ipopt: dict[str, Any] = field(default_factory=lambda: {"mu_strategy": "adaptive"})

    def tracking_spec(self) -> Tracking3DSpec:
        """The 3-D spec whose model, reference and outputs this problem shares."""
        return Tracking3DSpec(name=self.name, trial=self.trial, base_model=self.base_model,
                              tendon=self.tendon,
                              activation_time_constants="anderson_pandy_2001")


def progression_displacement(layout: GaitLayout, name: str = "displacement"
                             ) -> tuple[Variable, EndpointConstraint, EndpointFunction]:
    """Δx_com along ground x as a static parameter: the parameter (m, [0.05, 5]), the endpoint
    constraint p = x_com(tf) − x_com(t0), and an endpoint function reading p (to divide by)."""
    n = layout.n_coordinates
    com = centre_of_mass_function(layout.model)
    n_x, n_u = len(layout.state_names), len(layout.control_names)
    x0, xf = SX.sym("x0", n_x), SX.sym("xf", n_x)
    u0, uf = SX.sym("u0", n_u), SX.sym("uf", n_u)
    p, t0, tf = SX.sym("p", 1), SX.sym("t0"), SX.sym("tf")
    dx = com(xf[:n])[0] - com(x0[:n])[0]
    constraint = EndpointConstraint(
        f"{name}_definition",
        casadi.Function(f"{name}_definition", [x0, xf, u0, uf, p, t0, tf], [p[0] - dx]),
        0.0, 0.0, labels=[f"{name} = x_com(tf) - x_com(t0)"])
    reader = EndpointFunction(name, casadi.Function(name, [x0, xf, p, t0, tf], [p[0]]))
    return Variable(name, 0.05, 5.0, scale=1.0), constraint, reader


def anderson_pandy_excitations(time: np.ndarray, activations: np.ndarray,
                               low: float = 0.01) -> np.ndarray:
    """Excitations that make ``activations`` (n, m) satisfy A&P Eq. 2 along ``time``: the
    positive root u of u²/τ_r + u (1/τ_f − a/τ_r) − (a/τ_f + ȧ) = 0, ȧ by finite differences,
    clipped to [low, 1] (where the activations fall faster than exp(−t/τ_f) allows, u = low).
    A guess made with other activation dynamics (the tracking's De Groote 10/40 ms) then starts
    with small activation defects."""
    from staticdyn.model.activation import (
        ANDERSON_PANDY_FALL_TIME_CONSTANT as tau_f,
    )
    from staticdyn.model.activation import (
        ANDERSON_PANDY_RISE_TIME_CONSTANT as tau_r,
    )

    a = np.asarray(activations, dtype=float)
    adot = np.gradient(a, np.asarray(time, dtype=float), axis=0)
    b = 1.0 / tau_f - a / tau_r
    c = -(a / tau_f + adot)
    u = (-b + np.sqrt(np.maximum(b**2 - 4.0 * c / tau_r, 0.0))) / (2.0 / tau_r)
    return np.clip(u, low, 1.0)


def with_anderson_pandy_excitations(layout: GaitLayout, guess: Guess) -> Guess:
    """``guess`` with its excitations replaced by :func:`anderson_pandy_excitations` of its
    activations (when it has both)."""
    model = layout.model
    activation = [f"/forceset/{m}/activation" for m in model.muscle_names]
    excitation = [f"/forceset/{m}" for m in model.muscle_names]
    states = list(guess.state_names or ())
    controls = list(guess.control_names or ())
    if not all(n in states for n in activation) or not all(n in controls for n in excitation):
        return guess
    a = guess.states[:, [states.index(n) for n in activation]]
    low = min(m.min_control for m in model.muscles)
    u = anderson_pandy_excitations(guess.time, a, low)
    new = np.array(guess.controls, dtype=float, copy=True)
    new[:, [controls.index(n) for n in excitation]] = u
    return replace(guess, controls=new)


def progression_of(layout: GaitLayout, guess: Guess) -> float:
    """x_com(last row) − x_com(first row) of a guess (m)."""
    com = centre_of_mass_function(layout.model)
    names = layout.state_names[:layout.n_coordinates]
    column = {name: k for k, name in enumerate(guess.state_names or layout.state_names)}
    first = [guess.states[0, column[c]] for c in names]
    last = [guess.states[-1, column[c]] for c in names]
    return float(com(last)[0] - com(first)[0])


@dataclass(frozen=True)
class AndersonPandy3D:
    """The built problem with what its outputs need."""

    gait: Any  # GaitProblem
    spec: AndersonPandy3DSpec
    tracking: Tracking3D  # the shared model, reference and mirror (outputs)
    guess_solve_seconds: float | None = None

    @property
    def problem(self) -> OptimalControlProblem:
        return self.gait.problem

    @property
    def layout(self) -> GaitLayout:
        return self.gait.layout


def anderson_pandy_3d(spec: AndersonPandy3DSpec | None = None, *, guess_solution=None
                      ) -> AndersonPandy3D:
    """Build ``ap2001-3d`` (``guess_solution``: a solution to start from, e.g. the tracking's;
    None: the filtered IK with activations 0.1)."""
    from staticdyn.gait.problems import GaitProblem, _derivative_controls
    from staticdyn.model.preparation import passive_torques_function

    spec = spec or AndersonPandy3DSpec()
    if spec.initial_joint_states not in ("reference", "free"):
        raise ValueError(f"initial_joint_states must be 'reference' or 'free', not "
                         f"{spec.initial_joint_states!r}")
    base = spec.tracking_spec()
    model = prepared_model(base)
    reference = tracking_reference(base, model)
    mirror = model_mirror(model)
    states, controls, layout = gait_variables(model, _coordinate_bounds(model, reference, mirror),
                                              tendon=spec.tendon, skeletal_dynamics="implicit")
    t0, t1 = reference.window
    if spec.initial_joint_states == "reference":
        states = with_initial_joint_states(states, model, reference, spec.fixed_pelvis)
    passive, ligament_axes = passive_torques_function(model)
    symmetry = half_cycle_symmetry(
        layout, states, controls,
        control_names=[c for c in layout.control_names[:model.n_muscles]], mirror=mirror)
    parameter, definition, displacement = progression_displacement(layout)
    mass = model.total_mass
    goals = (metabolic_goal(layout, 1.0, spec.metabolics, divide_by=displacement,
                            divide_by_mass=True),
             ligament_penalty_goal(layout, passive, spec.ligament_weight / mass),
             mean_effort_goal(layout, spec.effort_regularization),
             acceleration_regularization_goal(layout, spec.acceleration_regularization))
    goals = tuple(g for g in goals if g.weight > 0)
    if spec.stage == "feasibility":  # same constraints, the tracking problem's IK objective
        from staticdyn.gait.elements import state_tracking_goal
        from staticdyn.gait.tracking3d import _tracking_weights

        goals = (state_tracking_goal(layout, reference.time, reference.spline, 1.0, t1,
                                     weights=_tracking_weights(base, model)),
                 mean_effort_goal(layout, 10.0))
    elif spec.stage != "predictive":
        raise ValueError(f"stage must be 'predictive' or 'feasibility', not {spec.stage!r}")
    path_constraints = (skeletal_residual(layout, ligaments=passive),)
    if layout.compliant_tendons:
        path_constraints += (tendon_equilibrium(layout),)
    if guess_solution is not None:
        guess = guess_solution.to_guess()
    else:
        guess = tracking_guess(layout, reference,
                               activations=np.full((101, model.n_muscles), 0.1))
    guess = complete_ap_guess(layout, guess)
    problem = OptimalControlProblem(
        name=spec.name if spec.stage == "predictive" else f"{spec.name} stage 1 (feasibility)",
        states=states, controls=controls, parameters=[parameter],
        dynamics=gait_dynamics(layout, "anderson_pandy"), path_constraints=path_constraints,
        goals=goals, endpoint_constraints=(symmetry, definition), initial_time=t0,
        final_time=t1, guess=guess, derivative_controls=_derivative_controls(layout))
    description = (f"Anderson & Pandy 2001 on subject01's 3-D model: metabolic energy per "
                   f"distance ({spec.metabolics}) + ligament penalty ({len(ligament_axes)} axes), "
                   f"Eq. 2 activation dynamics (22/200 ms), {spec.tendon} tendons, "
                   f"{model.n_muscles} muscles, {model.n_coordinates} DOF, half cycle "
                   f"{t0:.4f}-{t1:.4f} s fixed, speed free, sign-aware symmetry, "
                   + ("initial joint states of subject01 at right heel strike (pelvis free)"
                      if spec.initial_joint_states == "reference" else "free initial states")
                   + ", no residual actuators")
    gait = GaitProblem(spec.name, problem, layout, description, dict(spec.ipopt),
                       mesh_intervals=spec.mesh_intervals, method=spec.method,
                       guess_completion=lambda given: complete_ap_guess(layout, given),
                       expected_iterations=EXPECTED_ITERATIONS[spec.stage],
                       passive_torques=passive, parallelization="thread")
    tracking = Tracking3D(gait, base, reference, mirror, 0.0)
    seconds = None if guess_solution is None else float(guess_solution.solve_seconds)
    built = AndersonPandy3D(gait, spec, tracking, seconds)
    gait = replace(gait, outputs=lambda solution, directory: write_ap_outputs(
        built, solution, directory))
    if spec.stage == "predictive" and spec.staged:
        gait = staged_gait_problem(gait, lambda: anderson_pandy_3d(
            replace(spec, stage="feasibility")).gait)
    return replace(built, gait=gait, tracking=replace(tracking, gait=gait))


def complete_ap_guess(layout: GaitLayout, guess: Guess) -> Guess:
    """A guess (e.g. the tracking solution) made ready for ``ap2001-3d``: excitations for A&P
    Eq. 2 (:func:`with_anderson_pandy_excitations`), tendon forces from the rigid-tendon muscle
    forces (:func:`staticdyn.gait.problems.with_tendon_force_guess`), the displacement
    parameter from the motion (x_com progression)."""
    from staticdyn.gait.problems import _with_parameters, with_tendon_force_guess

    guess = with_anderson_pandy_excitations(layout, guess)
    guess = with_tendon_force_guess(layout, guess)
    value = max(0.1, progression_of(layout, guess))
    names = list(guess.parameter_names or ())
    if "displacement" in names and guess.parameters is not None:
        parameters = np.array(guess.parameters, dtype=float, copy=True)
        parameters[names.index("displacement")] = value
        return replace(guess, parameters=parameters)
    return _with_parameters(guess, {"displacement": value})


def build_problem(name: str = NAME, *, guess_solution=None, **options: Any):
    """Registry entry: ``ap2001-3d`` as a GaitProblem (``options`` replace spec fields)."""
    if name != NAME:
        from staticdyn.errors import DataError

        raise DataError(f"unknown problem {name!r}")
    return anderson_pandy_3d(AndersonPandy3DSpec(**options), guess_solution=guess_solution).gait


# ----------------------------------------------------------------------------------------------
# metrics and outputs
# ----------------------------------------------------------------------------------------------
#: The right leg's joint angles compared with subject01's in the report (A&P Fig. 3 compares
#: the sagittal ones with experiment).
RIGHT_LEG_ANGLES = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r",
                    "ankle_angle_r")


def context_of(gait, spec: AndersonPandy3DSpec | None = None) -> AndersonPandy3D:
    """The :class:`AndersonPandy3D` of an already built ``ap2001-3d`` GaitProblem (e.g. one
    rebuilt to read a solution directory): its spec's reference (subject01's overground IK
    and force plates) and the model's mirror, without building the problem again."""
    spec = spec or AndersonPandy3DSpec()
    base = spec.tracking_spec()
    model = gait.layout.model
    reference = tracking_reference(base, model)
    return AndersonPandy3D(gait, spec, Tracking3D(gait, base, reference, model_mirror(model),
                                                   0.0))


def agreement(ours: np.ndarray, theirs: np.ndarray) -> dict[str, float]:
    """Pearson correlation and RMS difference of two equally sampled curves (their units)."""
    ours, theirs = np.asarray(ours, dtype=float), np.asarray(theirs, dtype=float)
    return {"correlation": float(np.corrcoef(ours, theirs)[0, 1]),
            "rms": float(np.sqrt(np.mean((ours - theirs)**2)))}


def _percent_index(time: np.ndarray, start: float, duration: float) -> pd.Index:
    return pd.Index(100.0 * (np.asarray(time, dtype=float) - start) / (2.0 * duration),
                    name="percent_gait_cycle")


def right_leg_angle_cycle(ap: AndersonPandy3D, solution, names: tuple[str, ...] =
                          RIGHT_LEG_ANGLES) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The right leg's joint angles (degrees) over the full cycle, predicted and subject01
    walk1's (filtered overground IK), both at the solution's nodes: the half cycle, then its
    mirror (:func:`~staticdyn.gait.tracking3d.mirrored_cycle`: the left leg's over the same
    half). Index: percent gait cycle (0 = right heel strike)."""
    from staticdyn.gait.tracking3d import mirrored_cycle

    model = ap.layout.model
    predicted = coordinate_table(ap.layout, solution)
    time = predicted.index.to_numpy(dtype=float)
    q, _, _ = ap.tracking.reference.at(time)
    measured = pd.DataFrame(q, columns=list(model.coordinate_names), index=predicted.index)
    out = []
    for table in (predicted, measured):
        cycle = mirrored_cycle(table, ap.tracking.mirror)[list(names)]
        cycle = np.rad2deg(cycle)
        cycle.index = _percent_index(cycle.index.to_numpy(), time[0], time[-1] - time[0])
        out.append(cycle)
    return out[0], out[1]


def foot_force_cycle(ap: AndersonPandy3D, solution) -> pd.DataFrame:
    """The right foot's ground reaction (N, ground frame) over the full cycle, predicted and
    subject01 walk1's force plate, at the solution's nodes: the right foot over the half cycle,
    then the left foot over it (symmetry). Columns ``vertical_predicted``,
    ``fore_aft_predicted``, ``vertical_subject01``, ``fore_aft_subject01``; index percent gait
    cycle."""
    feet = foot_loads(ap.tracking, solution)
    loads = ap.tracking.reference.loads
    time = feet["right"].index.to_numpy(dtype=float)
    columns = {}
    for axis, label in (("fy", "vertical"), ("fx", "fore_aft")):
        k = "xyz".index(axis[1])
        right, left = feet["right"][axis].to_numpy(), feet["left"][axis].to_numpy()
        columns[f"{label}_predicted"] = np.concatenate([right, left[1:]])
        plates = [np.interp(time, loads.time, loads.force(group)[:, k])
                  for group in ("right", "left")]
        columns[f"{label}_subject01"] = np.concatenate([plates[0], plates[1][1:]])
    duration = time[-1] - time[0]
    cycle_time = np.concatenate([time, time[1:] + duration])
    return pd.DataFrame(columns, index=_percent_index(cycle_time, time[0], duration))


def _fraction_above(time: np.ndarray, values: np.ndarray, threshold: float) -> float:
    """Share of [time[0], time[-1]] where the (linearly interpolated) values exceed threshold."""
    fine = np.linspace(time[0], time[-1], 20001)
    return float(np.mean(np.interp(fine, time, values) > threshold))


def gait_metrics(ap: AndersonPandy3D, solution) -> dict[str, Any]:
    """What makes the predicted walk comparable with a person's (module doc; issue 11)."""
    from staticdyn.model.preparation import passive_torques_function

    layout = ap.layout
    model = layout.model
    mass = model.total_mass
    body_weight = mass * float(np.linalg.norm(model.gravity))
    table = coordinate_table(layout, solution)
    time = table.index.to_numpy(dtype=float)
    duration = float(time[-1] - time[0])
    com = centre_of_mass_function(model)
    q = table.to_numpy()
    progression = float(com(q[-1])[0] - com(q[0])[0])
    speed = progression / duration
    terms = dict(solution.objective_terms)
    regularization = {k: v for k, v in terms.items() if k in ("control_effort", "accelerations")}
    objective = float(solution.objective)
    # ground reactions: the full cycle's right foot = right over the half, then left (mirror)
    forces = foot_force_cycle(ap, solution)
    cycle_time = forces.index.to_numpy() / 100.0 * 2.0 * duration
    cycle_fy = forces["vertical_predicted"].to_numpy()
    stance = _fraction_above(cycle_time, cycle_fy, 20.0)
    loaded = cycle_fy > 20.0
    peaks: dict[str, Any] = {}
    if loaded.any():
        first = int(np.argmax(loaded))
        last = len(loaded) - 1 - int(np.argmax(loaded[::-1]))
        stance_fy = cycle_fy[first:last + 1] / body_weight
        half = len(stance_fy) // 2
        i1 = int(np.argmax(stance_fy[:half])) if half > 0 else 0
        i2 = half + int(np.argmax(stance_fy[half:]))
        between = stance_fy[i1:i2 + 1]
        peaks = {"first_peak_bw": float(stance_fy[i1]), "second_peak_bw": float(stance_fy[i2]),
                 "midstance_minimum_bw": float(between.min()) if between.size else None,
                 "first_peak_cycle_fraction": float(cycle_time[first + i1] / (2 * duration)),
                 "second_peak_cycle_fraction": float(cycle_time[first + i2] / (2 * duration))}
        peaks["two_peaks_with_lower_midstance"] = bool(
            peaks["midstance_minimum_bw"] is not None and i2 - i1 > 1
            and peaks["midstance_minimum_bw"] < min(peaks["first_peak_bw"],
                                                    peaks["second_peak_bw"]))
    # sagittal angles vs subject01 over the full cycle (right over the half, then left)
    predicted, measured = right_leg_angle_cycle(ap, solution, SAGITTAL)
    sagittal = {}
    for name in SAGITTAL:
        fit = agreement(predicted[name].to_numpy(), measured[name].to_numpy())
        sagittal[name] = {"correlation": fit["correlation"], "rms_degrees": fit["rms"]}
    passive, axes = passive_torques_function(model)
    speeds = solution.states[[n for n in layout.state_names[model.n_coordinates:
                                                              2 * model.n_coordinates]]]
    ligament = np.array([np.asarray(passive(qi, qdi)[1]).ravel()
                         for qi, qdi in zip(q, speeds.to_numpy(), strict=True)])
    worst = int(np.unravel_index(np.argmax(np.abs(ligament)), ligament.shape)[1])
    return {
        "speed_m_per_s": speed,
        "stride_length_m": 2.0 * progression,
        "com_progression_m": progression,
        "cost_of_transport_j_per_kg_m": float(terms.get("met", float("nan"))),
        "stance_fraction": stance,
        "vertical_grf": peaks,
        "sagittal_vs_subject01": sagittal,
        "ligament_torque_peak_n_m": float(np.abs(ligament).max()),
        "ligament_torque_peak_axis": axes[worst],
        "regularization": regularization,
        "regularization_share": float(sum(regularization.values()) / objective)
        if objective else None,
        "objective_shares": {k: float(v / objective) for k, v in terms.items()}
        if objective else {},
        "guess_solve_seconds": ap.guess_solve_seconds,
        "stages": {"feasibility": (solution.solver_statistics or {}).get("stage1"),
                   "predictive": {"iterations": solution.iterations}}
        if "stage1" in (getattr(solution, "solver_statistics", None) or {}) else None,
    }


def write_ap_outputs(ap: AndersonPandy3D, solution, directory) -> dict[str, Any]:
    """The tracking problem's own files (``full_cycle.mot``, ``ground_reactions.mot``) and
    summary entries, plus :func:`gait_metrics`."""
    summary = write_outputs(ap.tracking, solution, directory, common=False)
    for key in ("tracking_rms_degrees", "pelvis_speed", "belt_speed"):
        summary.pop(key, None)
    summary["joint_rms_vs_subject01_degrees"] = _tracking_rms(ap, solution)
    summary.update(gait_metrics(ap, solution))
    return summary


def _tracking_rms(ap: AndersonPandy3D, solution) -> dict[str, float]:
    from staticdyn.gait.tracking3d import tracking_errors

    return tracking_errors(ap.tracking, solution)
