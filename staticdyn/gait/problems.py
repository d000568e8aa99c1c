"""Named dynamic-optimization problems on the planar ``moco_2d_gait``, as data, and the registry
of every named problem.

Specs (:data:`SPECS`): OpenSim Moco's 2-D walking examples (:class:`MocoWalkingSpec`, the
definitions of docs/moco_2d_walking.md) and Anderson & Pandy 2001's problem
(:class:`AndersonPandy2DSpec`):

- ``moco-2d-tracking``: example2DWalking part 1 — state tracking (weight 1, filtered reference
  coordinates and their speeds), control effort (weight 10), GRF tracking (weight 1, plane
  projection), half-cycle symmetry, final time 0.47008934 s, Moco's bounds.
- ``moco-2d-metabolics``: example2DWalkingMetabolics — state tracking 30, effort 0.1, metabolic
  cost of transport 0.1 (Bhargava 2004 smoothed, per distance and mass).
- ``moco-2d-predictive``: example2DWalking part 2 — average speed 1.2 m/s, effort exponent 3
  divided by displacement (weight 10), final time in [0.4, 0.6] s, guess from tracking.
- ``ap2001-2d``: :func:`anderson_pandy_problem`.

Problems declared in their own modules (3-D) are in :data:`REGISTERED`; :func:`build_problem`
reads both, :data:`PROBLEM_OPTIONS` says which options each takes.

Differences from Moco, by design: implicit skeletal dynamics (q̈ controls plus an
inverse-dynamics residual, scaled variables) by default, the exact Hessian for tracking and
prediction and L-BFGS for metabolics, where Moco's examples use explicit forward dynamics,
finite differences and L-BFGS (``skeletal_dynamics="explicit"`` builds Moco's own program).
Exact first derivatives everywhere. The continuous problems are the same.

This module stays whole: the planar problems share one reference, guess, bounds and
displacement machinery (``_reference``, ``_guess``, ``moco_bounds``, ``with_tendon_force_guess``)
and the registry that dispatches among them; the 3-D problems live in their own modules.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np

from staticdyn.errors import DataError
from staticdyn.gait.elements import (
    GaitLayout,
    average_speed_constraint,
    centre_of_mass_displacement,
    contact_tracking_goal,
    control_effort_goal,
    displacement_of,
    displacement_parameter,
    gait_dynamics,
    gait_dynamics_jacobian,
    gait_variables,
    half_cycle_symmetry,
    metabolic_goal,
    skeletal_residual,
    state_tracking_goal,
    tendon_equilibrium,
    tracked_state_reference,
)
from staticdyn.io.trials import load_trial
from staticdyn.model.builtin import load_model
from staticdyn.motion import normalize_coordinate_columns
from staticdyn.ocp.problem import Guess, OptimalControlProblem

#: Problems declared in their own modules: name → ``module:function`` (name → GaitProblem).
REGISTERED = {"subject01-3d-tracking": "staticdyn.gait.tracking3d:build_problem",
              "ap2001-3d": "staticdyn.gait.ap2001_3d:build_problem"}
PROBLEMS = ("moco-2d-tracking", "moco-2d-metabolics", "moco-2d-predictive",
            "ap2001-2d") + tuple(REGISTERED)

#: The problem whose solution is the initial guess of each problem that starts from another's
#: (:func:`solve_named_problem`; the CLI and the report solve it first).
GUESS_PROBLEM = {"moco-2d-predictive": "moco-2d-tracking", "ap2001-2d": "moco-2d-tracking",
                 "ap2001-3d": "subject01-3d-tracking"}
#: Options of the guess problem's solve, per problem (:func:`build_problem` options):
#: ap2001-3d's guess tracks subject01 with the same initial joint states fixed as ap2001-3d
#: itself, so its solution starts the feasibility stage with no initial-state violation
#: (measured at 5 intervals: the feasibility stage 90 iterations instead of 221;
#: docs/ap2001_3d.md).
GUESS_OPTIONS: dict[str, dict[str, str]] = {"ap2001-3d": {"initial_joint_states": "reference"}}

#: Skeletal dynamics each problem is built with by default (``build_problem``).
#: moco-2d-metabolics is multimodal (optima that differ in co-contraction, 0.7 % apart in the
#: objective) and solved with a quasi-Newton Hessian as Moco's. Moco's own explicit program
#: (unscaled variables) is the faster one per solve, but which optimum it stops at depends on
#: the last bits of rounding (a 1e-9 change of the guess, another CPU); the scaled implicit
#: program lands on the better optimum under every rounding-level perturbation measured
#: (docs/robust_optima.md, benchmarks/rounding_robustness.py), so it is the default.
DEFAULT_SKELETAL_DYNAMICS = {"moco-2d-tracking": "implicit", "moco-2d-metabolics": "implicit",
                             "moco-2d-predictive": "implicit", "ap2001-2d": "implicit"}

#: The options of :func:`build_problem` each named problem takes, with the values it accepts,
#: its default first. An option a problem does not list is refused, never ignored
#: (:func:`check_problem_options`; the CLI consults it before solving anything), so a new
#: problem declares here what it takes.
PROBLEM_OPTIONS: dict[str, dict[str, tuple[str, ...]]] = {
    **{name: {"tendon": ("rigid", "compliant"),
              "skeletal_dynamics": (DEFAULT_SKELETAL_DYNAMICS[name],
                                    *(v for v in ("implicit", "explicit")
                                      if v != DEFAULT_SKELETAL_DYNAMICS[name]))}
       for name in ("moco-2d-tracking", "moco-2d-metabolics", "moco-2d-predictive")},
    # implicit only: its ligament torques enter the inverse-dynamics residual
    # metabolics: "anderson1999" is the deprecated alias of "umberger_anderson"
    "ap2001-2d": {"metabolics": ("umberger_anderson", "bhargava2004", "umberger2003",
                                 "anderson1999"),
                  "tendon": ("compliant", "rigid"), "skeletal_dynamics": ("implicit",),
                  "initial_joint_states": ("reference", "free")},
    # its spec (staticdyn.gait.tracking3d) holds every other choice
    "subject01-3d-tracking": {"initial_joint_states": ("free", "reference")},
    "ap2001-3d": {},  # its spec (staticdyn.gait.ap2001_3d) holds every choice
}


#: One line per named problem: what it is, its default mesh (``staticdyn dynamic --list``).
CATALOGUE = {
    "moco-2d-tracking": "Moco example2DWalking: state + GRF tracking, effort; planar "
                        "18-muscle model; 50 intervals",
    "moco-2d-metabolics": "Moco example2DWalkingMetabolics: tracking, effort, metabolic cost "
                          "of transport; 50 intervals",
    "moco-2d-predictive": "Moco example2DWalking prediction at 1.2 m/s, effort³ per distance; "
                          "guess: moco-2d-tracking; 50 intervals",
    "ap2001-2d": "Anderson & Pandy 2001 on the planar model: metabolic energy per distance "
                 "+ ligaments, compliant tendons; guess: moco-2d-tracking; 50 intervals, "
                 "after a 20-interval stage",
    "subject01-3d-tracking": "subject01 walk1 3-D half cycle (gait2354, 54 DeGroote muscles, "
                             "19 DOF, contact spheres): IK + GRF tracking; 25 intervals",
    "ap2001-3d": "Anderson & Pandy 2001 on subject01's 3-D model: metabolic energy per distance "
                 "+ ligaments, Eq. 2 activation, compliant tendons, speed free; guess: "
                 "subject01-3d-tracking; 25 intervals",
}


def problem_catalogue() -> dict[str, str]:
    """Named problem → its one-line description (every name of :data:`PROBLEMS`)."""
    return {name: CATALOGUE.get(name, "") for name in PROBLEMS}


def check_problem_options(name: str, options: Mapping[str, str | None], *,
                          spell: Callable[[str], str] = str) -> dict[str, str]:
    """The options of problem ``name`` with its defaults filled in; refuses what it does not take.

    Parameters
    ----------
    name : one of :data:`PROBLEMS`.
    options : option name → value; ``None`` means not given (the default).
    spell : how an option is named in the message (the CLI gives ``--metabolics``).

    Returns
    -------
    Every option the problem takes (:data:`PROBLEM_OPTIONS`) → the value given or its default.

    Raises
    ------
    DataError
        For an unknown problem, an option the problem does not take, or a value it does not
        accept (one line, naming the problem and the option).
    """
    if name not in PROBLEM_OPTIONS:
        raise DataError(f"unknown problem {name!r}; available: {', '.join(PROBLEMS)}")
    accepted = PROBLEM_OPTIONS[name]
    for option, value in options.items():
        if value is None:
            continue
        if option not in accepted:
            raise DataError(f"problem {name} does not take {spell(option)} (its options: "
                            f"{', '.join(spell(o) for o in accepted) or 'none'})")
        if value not in accepted[option]:
            only = " only" if len(accepted[option]) == 1 else ""
            raise DataError(f"problem {name} takes {spell(option)} "
                            f"{' or '.join(accepted[option])}{only}, not {value!r}")
    return {option: options.get(option) or values[0] for option, values in accepted.items()}


# example2DWalking.cpp setStateInfo (degrees for rotations, m for translations)
MOCO_BOUNDS_DEGREES = {
    "pelvis_tilt": (-20.0, -10.0), "hip_flexion_l": (-10.0, 60.0),
    "hip_flexion_r": (-10.0, 60.0), "knee_angle_l": (-50.0, 0.0), "knee_angle_r": (-50.0, 0.0),
    "ankle_angle_l": (-15.0, 25.0), "ankle_angle_r": (-15.0, 25.0), "lumbar": (0.0, 20.0),
}
MOCO_BOUNDS_METRES = {"pelvis_tx": (0.0, 1.0), "pelvis_ty": (0.75, 1.25)}
CONTACT_GROUPS = {"Right_GRF": ("contactHeel_r", "contactFront_r"),
                  "Left_GRF": ("contactHeel_l", "contactFront_l")}


#: IPOPT's adaptive barrier update (Nocedal, Wächter & Waltz 2009) instead of its default
#: monotone (Fiacco-McCormick) one, for Moco's problems: they are multimodal, and the adaptive
#: update keeps the iterates central longer and lands in the better optimum (measured:
#: docs/robust_optima.md).
ADAPTIVE_BARRIER = {"mu_strategy": "adaptive"}

#: moco-2d-metabolics: the adaptive barrier with IPOPT's limited-memory (L-BFGS, 6 pairs)
#: Hessian, as Moco solves it: the exact Hessian of the smoothed Bhargava terms is strongly
#: indefinite (inertia corrections in most iterations), lands in a worse optimum and costs
#: more per iteration. On the tracking problem the exact Hessian is the faster.
#: ``limited_memory_aug_solver`` "extended": the L-BFGS update's low-rank terms are rows and
#: columns of the factorized KKT matrix instead of Sherman-Morrison corrections (which cost
#: 2 x 6 extra back-solves per factorization); the same Newton step, a cheaper MUMPS call.
LIMITED_MEMORY = {"mu_strategy": "adaptive", "hessian_approximation": "limited-memory",
                  "limited_memory_aug_solver": "extended"}


@dataclass(frozen=True)
class GaitProblem:
    """An optimal-control problem with its gait layout and where its reference came from.

    ``ipopt_options`` are the IPOPT settings this problem is solved with by default
    (:meth:`solve`, the CLI, the report, the benchmark); ``options`` the options of
    :func:`build_problem` it was built with, defaults filled in (:data:`PROBLEM_OPTIONS`);
    ``mesh_intervals`` and ``method`` its default transcription; ``outputs``, when given,
    writes the problem's own files beside the common ones (``outputs(solution, directory)``
    → summary entries; e.g. the 3-D problems' ``full_cycle.mot`` and
    ``ground_reactions.mot``: :func:`staticdyn.gait.run.write_solution_directory`).
    """

    name: str
    problem: OptimalControlProblem
    layout: GaitLayout
    description: str
    ipopt_options: Mapping[str, Any] = field(default_factory=dict)
    options: Mapping[str, str] = field(default_factory=dict)
    mesh_intervals: int = 50
    method: str = "hermite-simpson"
    outputs: Callable[..., dict[str, Any]] | None = field(default=None, repr=False)
    #: completes a guess read from a file for this problem (:func:`complete_guess`); None: the
    #: generic completion (tendon forces, displacement parameter).
    guess_completion: Callable[[Guess], Guess] | None = field(default=None, repr=False)
    #: IPOPT iterations a solve of this problem is expected to take (measured at its default
    #: mesh): the progress display's estimate of the time left; None: no estimate.
    expected_iterations: int | None = None
    #: preliminary problems solved first, each from the previous end point
    #: (:class:`staticdyn.gait.staging.SolveStage`); empty: one solve.
    stages: tuple[Any, ...] = field(default=(), repr=False)
    #: IPOPT settings of the problem's own solve when it follows its stages (over
    #: ``ipopt_options``; e.g. a small initial barrier parameter).
    continued_ipopt_options: Mapping[str, Any] = field(default_factory=dict)
    #: the passive joint torques in the problem's skeletal residual (ligaments, damping):
    #: a casadi.Function (q, q̇) → (torques (n_coordinates,) N m, ...); None: none. The
    #: comparison's joint reactions apply them as the problem did.
    passive_torques: Any = field(default=None, repr=False)
    #: ``Function.map`` parallelization of the node functions (:func:`staticdyn.ocp.solve`):
    #: ``"thread"`` evaluates the nodes on every CPU with the same iterates as ``"serial"``.
    parallelization: str = "serial"

    def solve(self, mesh_intervals: int | Sequence[float] | None = None, **options: Any):
        """:func:`staticdyn.ocp.solve` of the problem with its IPOPT settings
        (``ipopt_options`` given here override them), on its default mesh and method unless
        given; after its :attr:`stages` where it has any
        (:func:`staticdyn.gait.staging.solve_in_stages`: the seconds are every solve's)."""
        from staticdyn.ocp.solve import solve

        if self.stages:
            from staticdyn.gait.staging import solve_in_stages

            return solve_in_stages(self, self.stages, mesh_intervals, **options)

        ipopt = {**self.ipopt_options, **(options.pop("ipopt_options", None) or {})}
        options.setdefault("method", self.method)
        options.setdefault("expected_iterations", self.expected_iterations)
        options.setdefault("parallelization", self.parallelization)
        return solve(self.problem, mesh_intervals or self.mesh_intervals, ipopt_options=ipopt,
                     **options)


def moco_bounds() -> dict[str, tuple[float, float]]:
    """example2DWalking's coordinate bounds in rad / m."""
    bounds = {k: (np.deg2rad(a), np.deg2rad(b)) for k, (a, b) in MOCO_BOUNDS_DEGREES.items()}
    bounds.update(MOCO_BOUNDS_METRES)
    return bounds


def _reference(model):
    trial = load_trial("moco_2d_walking")
    table = normalize_coordinate_columns(trial.coordinates)
    time = table["time"].to_numpy()
    q = np.column_stack([table[c].to_numpy() for c in model.coordinate_names])
    reference_time, values, speeds, spline = tracked_state_reference(model, time, q, 6.0)
    return trial, reference_time, values, speeds, spline


def _guess(layout: GaitLayout, time: np.ndarray, values: np.ndarray, speeds: np.ndarray,
           spline) -> Guess:
    model = layout.model
    n, m = model.n_coordinates, model.n_muscles
    states = np.hstack([values, speeds, np.full((time.size, m), 0.505)])
    controls = [np.full((time.size, m), 0.505), np.zeros((time.size, len(model.actuators)))]
    if not layout.explicit:
        controls.append(spline.derivative(time, 1)[:, n:2 * n])
    controls = np.hstack(controls)
    return Guess(time, states, controls, state_names=layout.state_names[:states.shape[1]],
                 control_names=layout.control_names[:controls.shape[1]])


def with_tendon_force_guess(layout: GaitLayout, guess: Guess) -> Guess:
    """``guess`` with normalized tendon forces and their derivatives added where it lacks them
    (compliant tendons): the rigid-tendon muscle forces along the guess's q, q̇, a divided by
    F0 (clipped to [0, 5]), and their time derivative (finite differences)."""
    if not layout.compliant_tendons:
        return guess
    model = layout.numeric_model(layout.design_values_of(guess))  # the guess's design
    names = layout.state_names
    tendon_names = [f"/forceset/{m}/normalized_tendon_force" for m in model.muscle_names]
    if guess.state_names is not None and all(n_ in guess.state_names for n_ in tendon_names):
        return guess
    from staticdyn.gait.musculoskeletal import node_function
    from staticdyn.model.multibody import evaluate_frames

    state_names = guess.state_names or names[:guess.states.shape[1]]
    column = {name: k for k, name in enumerate(state_names)}
    n, m = model.n_coordinates, model.n_muscles

    def states_of(prefix_names):
        return np.column_stack([guess.states[:, column[name]] if name in column
                                else np.full(guess.time.size, 0.1) for name in prefix_names])

    q, qd, a = (states_of(names[:n]), states_of(names[n:2 * n]),
                states_of(names[2 * n:2 * n + m]))
    rigid, _ = node_function(model, metabolics=None, tendon="rigid")
    controls0 = np.zeros((guess.time.size, len(model.actuators)))
    force = evaluate_frames(rigid, q, qd, np.zeros_like(q), a, a, controls0,
                            np.zeros((guess.time.size, 0)), np.zeros((guess.time.size, 0)))[1]
    f0 = np.array([mu.max_isometric_force for mu in model.muscles])
    tendon_force = np.clip(force / f0, 0.0, 5.0)
    derivative = np.clip(np.gradient(tendon_force, guess.time, axis=0), -50.0, 50.0)
    derivative_names = [f"/forceset/{m_}/implicitderiv_normalized_tendon_force"
                        for m_ in model.muscle_names]
    control_names = guess.control_names or layout.control_names[:guess.controls.shape[1]]
    return Guess(guess.time, np.hstack([guess.states, tendon_force]),
                 np.hstack([guess.controls, derivative]), guess.parameters,
                 tuple(state_names) + tuple(tendon_names),
                 tuple(control_names) + tuple(derivative_names), guess.parameter_names)


def build_problem(name: str, *, guess_solution=None,
                  metabolics: str | None = None, tendon: str | None = None,
                  skeletal_dynamics: str | None = None,
                  initial_joint_states: str | None = None) -> GaitProblem:
    """One of :data:`PROBLEMS`, as data ready for :func:`staticdyn.ocp.solve`.

    Parameters
    ----------
    name : problem name.
    guess_solution : for ``moco-2d-predictive`` and ``ap2001-2d``, the solution to start from
        (a DynamicSolution); by default the tracked reference.
    metabolics : for ``ap2001-2d``, the metabolic model (default ``"umberger_anderson"``;
        ``"anderson1999"`` is its deprecated alias).
    tendon : ``"rigid"`` or ``"compliant"``; default: rigid for Moco's problems (as Moco's
        examples run the model), compliant for ``ap2001-2d`` (as A&P 2001).
    skeletal_dynamics : ``"implicit"`` or ``"explicit"``; default:
        :data:`DEFAULT_SKELETAL_DYNAMICS` of the problem. ``"explicit"`` builds Moco's own
        program: q̈ from forward dynamics, and also unscaled variables (Moco's
        ``scale_variables_using_bounds`` false) and per-distance goals divided by the
        displacement itself; ``"implicit"``: q̈ controls with the inverse-dynamics residual,
        scaled variables, the displacement as a parameter. ``ap2001-2d`` is implicit only (its
        ligament torques enter the residual).
    initial_joint_states : for ``ap2001-2d``, ``"reference"`` (A&P's: fixed to the reference
        gait, default) or ``"free"`` (see :func:`anderson_pandy_problem`).

    An option the problem does not take (:data:`PROBLEM_OPTIONS`, e.g. ``metabolics`` for
    Moco's problems) raises :class:`DataError`, as does a value it does not accept.
    """
    options = check_problem_options(name, {
        "metabolics": metabolics, "tendon": tendon, "skeletal_dynamics": skeletal_dynamics,
        "initial_joint_states": initial_joint_states})
    if options.get("metabolics") is not None:  # a deprecated alias names its model
        from staticdyn.model.metabolics import canonical_metabolics

        options["metabolics"] = canonical_metabolics(options["metabolics"], warn=False)
    if name in REGISTERED:  # e.g. staticdyn.gait.tracking3d (its own spec)
        import importlib

        module, function = REGISTERED[name].split(":")
        given = {"guess_solution": guess_solution} if guess_solution is not None else {}
        given.update({k: v for k, v in options.items() if v is not None})  # spec fields
        return replace(getattr(importlib.import_module(module), function)(name, **given),
                       options=options)
    spec = SPECS[name]
    if isinstance(spec, AndersonPandy2DSpec):  # implicit skeletal dynamics only (checked above)
        return replace(anderson_pandy_problem(
            spec, guess_solution=guess_solution, metabolics=options["metabolics"],
            tendon=options["tendon"], initial_joint_states=options["initial_joint_states"]),
            options=options)
    return replace(_moco_problem(name, guess_solution=guess_solution, **options),
                   options=options)


@dataclass(frozen=True)
class MocoWalkingSpec:
    """One of OpenSim Moco's 2-D walking examples on ``moco_2d_gait``, as data.

    Attributes
    ----------
    name, description : the problem's name and one line (tendon and dynamics are appended).
    state_tracking_weight : weight of the tracked reference states (0: none).
    effort_weight, effort_exponent : control effort ∫ Σ u^p (Moco's MocoControlGoal).
    effort_per_distance : the effort divided by the centre-of-mass displacement.
    contact_tracking_weight : weight of the GRF tracking (0: none).
    metabolics_weight, metabolics : metabolic cost of transport (weight 0: none).
    speed : average speed imposed by an endpoint constraint, m/s (None: none).
    final_time : None for the reference half cycle's end, or (lower, upper) s (free).
    guess_from_solution : start from the guess problem's solution when one is given.
    ipopt : IPOPT settings; mesh_intervals, method : the default transcription.
    """

    name: str
    description: str
    state_tracking_weight: float = 0.0
    effort_weight: float = 0.0
    effort_exponent: float = 2.0
    effort_per_distance: bool = False
    contact_tracking_weight: float = 0.0
    metabolics_weight: float = 0.0
    metabolics: str = "bhargava2004"
    speed: float | None = None
    final_time: tuple[float, float] | None = None
    guess_from_solution: bool = False
    ipopt: Mapping[str, Any] = field(default_factory=lambda: dict(ADAPTIVE_BARRIER))
    mesh_intervals: int = 50
    method: str = "hermite-simpson"

    @property
    def per_distance(self) -> bool:
        """Whether a goal divides by the displacement."""
        return self.effort_per_distance or self.metabolics_weight > 0


#: Moco's 2-D walking examples (docs/moco_2d_walking.md has the sources of every number).
MOCO_2D_SPECS = {spec.name: spec for spec in (
    MocoWalkingSpec("moco-2d-tracking",
                    "Moco example2DWalking tracking (state 1, effort 10, GRF 1)",
                    state_tracking_weight=1.0, effort_weight=10.0,
                    contact_tracking_weight=1.0),
    MocoWalkingSpec("moco-2d-metabolics",
                    "Moco example2DWalkingMetabolics (state 30, effort 0.1, metabolic cost of "
                    "transport 0.1, Bhargava 2004 smoothed)",
                    state_tracking_weight=30.0, effort_weight=0.1, metabolics_weight=0.1,
                    ipopt=dict(LIMITED_MEMORY)),
    MocoWalkingSpec("moco-2d-predictive",
                    "Moco example2DWalking prediction (1.2 m/s, effort³ per distance, weight "
                    "10, free final time)",
                    effort_weight=10.0, effort_exponent=3, effort_per_distance=True, speed=1.2,
                    final_time=(0.4, 0.6), guess_from_solution=True),
)}


def _moco_problem(name: str, *, guess_solution, tendon: str,
                  skeletal_dynamics: str) -> GaitProblem:
    """The Moco example ``MOCO_2D_SPECS[name]`` built with these tendon and skeletal dynamics."""
    spec = MOCO_2D_SPECS[name]
    model = load_model("moco_2d_gait")
    # explicit: Moco's own program (unscaled variables, goals divided by the displacement
    # itself); implicit: staticdyn's (scaled, the displacement a parameter)
    moco_program = skeletal_dynamics == "explicit"
    states, controls, layout = gait_variables(model, moco_bounds(), tendon=tendon,
                                              skeletal_dynamics=skeletal_dynamics,
                                              scale_variables=not moco_program)
    trial, reference_time, values, speeds, spline = _reference(model)
    reference_end = float(reference_time[-1])  # 0.47008934 s: the filtered table's end (Moco)
    dynamics = gait_dynamics(layout, "de_groote")
    dynamics_jacobian = gait_dynamics_jacobian(layout, "de_groote")
    symmetry = half_cycle_symmetry(
        layout, states, controls, control_names=[f"/forceset/{a.name}" for a in model.actuators],
        free_states=["/jointset/groundPelvis/pelvis_tx/value"])
    guess = _guess(layout, reference_time, values, speeds, spline)
    if spec.guess_from_solution and guess_solution is not None:
        guess = guess_solution.to_guess()
    derivative_controls = _derivative_controls(layout)
    parameter = definition = displacement = None  # no per-distance goal
    if spec.per_distance and moco_program:
        displacement = centre_of_mass_displacement(layout)
    elif spec.per_distance:
        parameter, definition, displacement = displacement_parameter(layout)
    parameters = []
    path_constraints = () if layout.explicit else (skeletal_residual(layout),)
    if layout.compliant_tendons:
        path_constraints += (tendon_equilibrium(layout),)
    goals = []
    if spec.state_tracking_weight:
        goals.append(state_tracking_goal(layout, reference_time, spline,
                                         spec.state_tracking_weight, reference_end))
    if spec.effort_weight:
        goals.append(control_effort_goal(
            layout, spec.effort_weight, **({"exponent": spec.effort_exponent}
                                           if spec.effort_exponent != 2 else {}),
            **({"divide_by": displacement} if spec.effort_per_distance else {})))
    if spec.contact_tracking_weight:
        grf = {group: (trial.external_loads.time, trial.external_loads.force(group))
               for group in CONTACT_GROUPS}
        goals.append(contact_tracking_goal(layout, CONTACT_GROUPS, grf,
                                           spec.contact_tracking_weight))
    if spec.metabolics_weight:
        goals.append(metabolic_goal(layout, spec.metabolics_weight, spec.metabolics,
                                    divide_by=displacement))
    constraints = (symmetry,)
    if spec.speed is not None:
        constraints += (average_speed_constraint(layout, spec.speed),)
    time_bounds = spec.final_time if spec.final_time is not None else reference_end
    description = spec.description
    if definition is not None:  # the displacement parameter
        constraints += (definition,)
        parameters = [parameter]
    if layout.compliant_tendons:
        description += ", compliant tendons"
    description += f", {skeletal_dynamics} skeletal dynamics"
    guess = with_tendon_force_guess(layout, guess)
    if parameters:
        guess = _with_parameters(guess, {parameter.name: displacement_of(layout, guess)})
    problem = OptimalControlProblem(
        name=name, states=states, controls=controls, parameters=parameters, dynamics=dynamics,
        path_constraints=path_constraints, goals=tuple(goals), endpoint_constraints=constraints,
        initial_time=0.0, final_time=time_bounds,
        guess=guess,
        derivative_controls=derivative_controls, dynamics_jacobian=dynamics_jacobian)
    return GaitProblem(name, problem, layout, description, dict(spec.ipopt),
                       mesh_intervals=spec.mesh_intervals, method=spec.method)


def complete_guess(gait: GaitProblem, guess: Guess) -> Guess:
    """``guess`` (e.g. read from a solution file) completed for ``gait``'s problem: tendon
    forces for compliant tendons (:func:`with_tendon_force_guess`) and the displacement
    parameter from the guess's motion."""
    if gait.guess_completion is not None:
        return gait.guess_completion(guess)
    guess = with_tendon_force_guess(gait.layout, guess)
    if "displacement" in gait.problem.parameter_names:
        guess = _with_parameters(guess, {"displacement": displacement_of(gait.layout, guess)})
    return guess


def _with_parameters(guess: Guess, values: dict[str, float]) -> Guess:
    """``guess`` with these parameter values where it has none by those names."""
    names = list(guess.parameter_names or ())
    given = list(guess.parameters) if guess.parameters is not None and names else []
    for name, value in values.items():
        if name not in names:
            names.append(name)
            given.append(value)
    return Guess(guess.time, guess.states, guess.controls, np.array(given, dtype=float),
                 guess.state_names, guess.control_names, tuple(names))


def _derivative_controls(layout: GaitLayout) -> tuple[str, ...]:
    """Controls that are state derivatives (q̈, dF̃_T/dt): not interpolated at midpoints."""
    return tuple(c for c in layout.control_names
                 if c.endswith("/acceleration") or "/implicitderiv_" in c)


#: ap2001-2d is solved coarse to fine (docs/robust_optima.md): first on 0.4 of the mesh
#: (20 of 50 intervals), then on the full mesh from that solution. On the full mesh alone the
#: excitations chatter (single-mesh-point bursts to full excitation; which points burst is a
#: near-tie among many local optima, decided by the last bits of rounding: 0.58 % spread);
#: the coarse mesh has few such bursts, and the fine solve from it is short and lands lower.
#: Not under 20 intervals (so only from 50 up): a coarser stage changes the gait (measured on
#: the paper-claims tests' 20 intervals: an 8-interval stage first put the dynamic knee
#: contact-force peak 2.05 BW from the static solution's, against 0.22 BW in one solve).
AP2001_2D_STAGES: tuple[Mapping[str, Any], ...] = (
    {"name": "coarse-mesh", "mesh_fraction": 0.4, "min_intervals": 20},)
#: IPOPT settings of a solve started from a continuation stage's end point: a small initial
#: barrier parameter, so IPOPT does not push the converged point back to the middle of its
#: bounds (which would make the second solve as long, and as path-dependent, as the first).
CONTINUED_IPOPT = {"mu_init": 1e-4}


@dataclass(frozen=True)
class AndersonPandy2DSpec:
    """Anderson & Pandy (2001)'s dynamic problem on the planar model, as data (built by
    :func:`anderson_pandy_problem`, which documents each choice).

    Attributes
    ----------
    name : the problem's name.
    metabolics : the metabolic model (:data:`staticdyn.model.metabolics.METABOLIC_MODELS`).
    tendon : ``"compliant"`` (A&P's) or ``"rigid"``.
    initial_joint_states : ``"reference"`` (A&P's: fixed to the reference gait) or ``"free"``.
    effort_regularization, acceleration_regularization : weights of the regularizations.
    ipopt : IPOPT settings (IPOPT's defaults: monotone barrier, exact Hessian).
    mesh_intervals, method : the default transcription.
    stages : the stages solved before the problem, each from the previous end point
        (:class:`staticdyn.gait.staging.SolveStage`), each a mapping of its ``name``, its
        ``mesh_fraction`` and ``min_intervals`` (optional) and the spec fields it changes;
        ``()``: one solve.
        Default: :data:`AP2001_2D_STAGES`.
    continued_ipopt : IPOPT settings of the problem's own solve when it follows a stage (over
        ``ipopt``).
    """

    name: str = "ap2001-2d"
    metabolics: str = "umberger_anderson"
    tendon: str = "compliant"
    initial_joint_states: str = "reference"
    effort_regularization: float = 1e-2
    acceleration_regularization: float = 1e-5
    ipopt: Mapping[str, Any] = field(default_factory=dict)
    mesh_intervals: int = 50
    #: typical IPOPT iterations at the default mesh (docs/robust_optima.md): the progress
    #: display's estimate of the time left; 367-512 measured on the 20-interval stage (the
    #: final solve from it, 71-119, has none: solve_in_stages)
    expected_iterations: int | None = 450
    method: str = "hermite-simpson"
    stages: tuple[Mapping[str, Any], ...] = field(default_factory=lambda: AP2001_2D_STAGES)
    continued_ipopt: Mapping[str, Any] = field(default_factory=lambda: dict(CONTINUED_IPOPT))


#: The named problems declared as specs here (the others: :data:`REGISTERED`).
SPECS: dict[str, MocoWalkingSpec | AndersonPandy2DSpec] = {
    **MOCO_2D_SPECS, "ap2001-2d": AndersonPandy2DSpec()}


def anderson_pandy_problem(spec: AndersonPandy2DSpec | None = None, *, guess_solution=None,
                           **fields: Any) -> GaitProblem:
    """Anderson & Pandy (2001)'s dynamic problem on the planar ``moco_2d_gait`` model, from
    ``spec`` (default :class:`AndersonPandy2DSpec`; ``fields`` replace its fields).

    A predictive, symmetric half gait cycle minimising metabolic energy per distance travelled
    plus the ligament penalty (A&P Eq. 9: ∫(Ḃ + Σ(Ȧ + Ṁ + Ṡ + Ẇ)) dt / Δx_com +
    0.001 ∫ Σ T_lig² dt), activation dynamics A&P Eq. 2, terminal symmetry of joint angles,
    velocities, activations and excitations (Eqs. 3-6; pelvis translation excluded), final
    time fixed to the reference half-cycle duration, exponential ligament torques at hip, knee,
    ankle (:data:`staticdyn.model.passive.ANDERSON_1999`), compliant tendons as A&P's (De
    Groote 2016's implicit formulation on the model's DeGrooteFregly2016 muscles;
    ``tendon="rigid"`` as Moco's examples run them). The criterion is divided by body mass as
    well (J/(kg m), the cost of transport), which scales it without changing the solution.

    Initial joint states as A&P (who fixed them to averaged data): with
    ``initial_joint_states="reference"`` (default) the joint angles and angular velocities of
    hip, knee, ankle and lumbar at t = 0 are those of the reference gait (Moco's filtered
    walking data and its spline derivatives); ``"free"`` leaves them to the optimizer.

    Departures, stated: the pelvis's initial position, tilt and velocities are free (fixing
    them too, measured on 10 intervals: converged but at 3.5 times the free-pelvis cost, as the
    reference comes from another model's simulation), the average speed is held at the
    reference's (the displacement of the centre of mass over the half cycle); the
    metabolic model's switches (u > a, l̃ > 1, shortening) are tanh-smoothed
    (:data:`staticdyn.gait.musculoskeletal.METABOLIC_SMOOTHING`); a small effort
    regularization
    ``effort_regularization · ∫ Σ u² dt`` on excitations and the lumbar actuator (the planar
    model's lumbar joint has an ideal actuator, not muscles, and would otherwise be free) and
    ``acceleration_regularization · ∫ Σ q̈² dt`` on the implicit accelerations (without them
    IPOPT's iterates oscillate; measured: mesh 10 still unconverged after 1000 iterations).
    """
    spec = replace(spec or SPECS["ap2001-2d"], **fields)
    metabolics, tendon = spec.metabolics, spec.tendon
    initial_joint_states = spec.initial_joint_states
    effort_regularization = spec.effort_regularization
    acceleration_regularization = spec.acceleration_regularization
    from staticdyn.gait.elements import (
        acceleration_regularization_goal,
        ligament_penalty_goal,
    )
    from staticdyn.model.passive import LIGAMENT_PENALTY_WEIGHT, ligament_torques_function
    from staticdyn.ocp.problem import Variable

    model = load_model("moco_2d_gait")
    states, controls, layout = gait_variables(model, moco_bounds(), tendon=tendon)
    trial, reference_time, values, speeds, spline = _reference(model)
    final_time = float(reference_time[-1])
    ligaments, _ = ligament_torques_function(model, axes=("hip_flexion", "knee_angle",
                                                          "ankle_angle"))
    pelvis_tx = "/jointset/groundPelvis/pelvis_tx/value"
    states[[v.name for v in states].index(pelvis_tx)] = Variable(
        pelvis_tx, 0.0, 1.0, 0.0, 0.0, scale=1.0)
    if initial_joint_states not in ("reference", "free"):
        raise ValueError(f"initial_joint_states must be 'reference' or 'free', not "
                         f"{initial_joint_states!r}")
    if initial_joint_states == "reference":
        for k, variable in enumerate(states):
            coordinate = variable.name.split("/")[-2] if variable.name.startswith(
                "/jointset/") else ""
            if coordinate in model.coordinate_names and not coordinate.startswith("pelvis_"):
                j = model.coordinate_index(coordinate)
                value = (values if variable.name.endswith("/value") else speeds)[0, j]
                states[k] = Variable(variable.name, variable.lower, variable.upper, value,
                                     value, variable.final_lower, variable.final_upper,
                                     variable.scale)
    speed = float((values[-1, model.coordinate_index("pelvis_tx")]
                   - values[0, model.coordinate_index("pelvis_tx")])
                  / (reference_time[-1] - reference_time[0]))
    symmetry = half_cycle_symmetry(
        layout, states, controls,
        control_names=[c for c in layout.control_names
                       if c not in _derivative_controls(layout)],
        free_states=[pelvis_tx])
    parameter, definition, displacement = displacement_parameter(layout)
    goals = (metabolic_goal(layout, 1.0, metabolics, divide_by=displacement,
                            divide_by_mass=True),
             ligament_penalty_goal(layout, ligaments, LIGAMENT_PENALTY_WEIGHT),
             control_effort_goal(layout, effort_regularization),
             acceleration_regularization_goal(layout, acceleration_regularization))
    guess = (guess_solution.to_guess() if guess_solution is not None
             else _guess(layout, reference_time, values, speeds, spline))
    guess = with_tendon_force_guess(layout, guess)
    guess = _with_parameters(guess, {"displacement": displacement_of(layout, guess)})
    path_constraints = (skeletal_residual(layout, ligaments=ligaments),)
    if layout.compliant_tendons:
        path_constraints += (tendon_equilibrium(layout),)
    problem = OptimalControlProblem(
        name=spec.name, states=states, controls=controls, parameters=[parameter],
        dynamics=gait_dynamics(layout, "anderson_pandy"),
        path_constraints=path_constraints, goals=goals,
        endpoint_constraints=(symmetry, average_speed_constraint(layout, speed), definition),
        initial_time=0.0, final_time=final_time,
        guess=guess,
        derivative_controls=_derivative_controls(layout))
    description = (f"Anderson & Pandy 2001 protocol on moco_2d_gait: metabolic energy per "
                   f"distance ({metabolics}) + ligament penalty, Eq. 2 activation dynamics, "
                   f"symmetric half cycle at the reference average speed, {tendon} tendons, "
                   + ("initial joint states of the reference gait"
                      if initial_joint_states == "reference" else "free initial states"))
    stages = tuple(_solve_stage(spec, stage) for stage in spec.stages)
    return GaitProblem(spec.name, problem, layout, description, dict(spec.ipopt),
                       mesh_intervals=spec.mesh_intervals, method=spec.method,
                       expected_iterations=spec.expected_iterations, stages=stages,
                       continued_ipopt_options=dict(spec.continued_ipopt),
                       passive_torques=ligaments)


def _solve_stage(spec: AndersonPandy2DSpec, stage: Mapping[str, Any]):
    """The :class:`~staticdyn.gait.staging.SolveStage` of one of ``spec.stages``: its name,
    mesh fraction and smallest mesh, and the spec fields it changes."""
    from staticdyn.gait.staging import SolveStage

    changes = {k: v for k, v in stage.items()
               if k not in ("name", "mesh_fraction", "min_intervals")}
    build = (partial(anderson_pandy_problem, replace(spec, stages=(), **changes)) if changes
             else None)  # None: the problem itself
    return SolveStage(stage["name"], build, changes, mesh_fraction=stage.get("mesh_fraction"),
                      **({"min_intervals": stage["min_intervals"]}
                         if "min_intervals" in stage else {}))
