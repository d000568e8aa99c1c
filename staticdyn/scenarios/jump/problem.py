"""The maximum-height jump as an :class:`~staticdyn.ocp.OptimalControlProblem`, its initial
guesses, and its solve.

From the static crouch (fixed initial state) to lift-off at a free final time: maximise the
apex height of the centre of mass, y + ẏ²/2g at lift-off (seed Eq. 15, Pandy et al. 1990's
form), subject to the dynamics (seed Eqs. 1, 11, 12: explicit skeletal dynamics, A&P 2001 Eq. 2
activation, the fiber velocity an implicit control), the tendon-equilibrium residuals, a
non-negative vertical ground force and, at the final time, a zero one (seed Eq. 17); with the
spec's defaults also a toe that only pushes and a squat jump (the COM never descends, the knee
only extends). Every choice is in :class:`~staticdyn.scenarios.jump.spec.JumpSpec`.
"""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass

import casadi
import numpy as np

from staticdyn.ocp import (
    DynamicSolution,
    EndpointConstraint,
    EndpointGoal,
    Guess,
    OptimalControlProblem,
    PathConstraint,
    Variable,
    solve,
)
from staticdyn.scenarios.jump.model import COORDINATES, JumpModel
from staticdyn.scenarios.jump.simulate import Simulation
from staticdyn.scenarios.jump.spec import (  # noqa: F401  (re-exported: the CLI's choices)
    DEFAULT_GUESSES,
    DEFAULT_MESH_INTERVALS,
    EXCITATIONS,
    GUESSES,
)

__all__ = ["GUESSES", "DEFAULT_GUESSES", "EXCITATIONS", "SEED_INTERVALS", "JumpSolve",
           "jump_problem", "jump_guess", "solve_jump", "DEFAULT_MESH_INTERVALS"]

#: Equal intervals of the piecewise-constant excitations (seed §3).
SEED_INTERVALS = 6
#: m: a baseline whose COM sinks more than this below the crouch's collapsed (at 75 kg the
#: seed's sequence lets the leg fold, −0.41 m): the ``baseline`` guess then takes its time and
#: excitations but holds the crouch's states (a squat jump's COM never descends).
COLLAPSE = 0.01
#: Steepness (per unit normalized time) of the interval indicators; see
#: :func:`_piecewise_constraint`.
_INDICATOR_STEEPNESS = 1.0e4


def _node_function(model: JumpModel, name: str, expression_of) -> casadi.Function:
    x = casadi.SX.sym("x", len(model.state_names))
    u = casadi.SX.sym("u", len(model.control_names))
    p = casadi.SX.sym("p", 0)
    t = casadi.SX.sym("t")
    return casadi.Function(name, [x, u, p, t], [expression_of(x, u)])


def _piecewise_constraint(model: JumpModel, mesh_intervals: int) -> PathConstraint:
    """Excitations = the parameter of their interval: e_m(t) − Σ_k χ_k(t/T) p_mk = 0.

    Parameters p = [T (the duration, s), p_m1 … p_m6 per muscle]. χ_k are logistic indicators
    of the k-th sixth of [0, T] whose edges sit half a Radau point spacing after k/6, so that
    the node at k/6 (the last collocation point of the interval ending there) belongs to the
    interval before it, and every node's indicator is 0 or 1 to rounding.
    """
    n, k = model.n_muscles, SEED_INTERVALS
    x = casadi.SX.sym("x", len(model.state_names))
    u = casadi.SX.sym("u", len(model.control_names))
    p = casadi.SX.sym("p", 1 + n * k)
    t = casadi.SX.sym("t")
    tau = t / p[0]
    shift = 0.5 * 0.155 / mesh_intervals  # half the first Radau point, (4 − √6)/10 ≈ 0.155

    def step(edge):
        return 0.5 * (1.0 + casadi.tanh(0.5 * _INDICATOR_STEEPNESS * (tau - edge)))  # logistic

    edges = [j / k + shift for j in range(1, k)]
    indicators = [1 - step(edges[0])] + [step(edges[j - 1]) - step(edges[j])
                                         for j in range(1, k - 1)] + [step(edges[-1])]
    residual = casadi.vertcat(*[u[m] - sum(indicators[j] * p[1 + m * k + j] for j in range(k))
                                for m in range(n)])
    return PathConstraint("piecewise-constant excitations",
                          casadi.Function("jump_piecewise", [x, u, p, t], [residual]),
                          0.0, 0.0, labels=list(model.spec.muscle_names))


def jump_problem(model: JumpModel, excitations: str = "continuous",
                 mesh_intervals: int = DEFAULT_MESH_INTERVALS) -> OptimalControlProblem:
    """The optimal-control problem of the jump (states, controls as in :mod:`.model`).

    Parameters
    ----------
    model : the jump model.
    excitations : ``continuous`` (free at every grid point) or ``piecewise-constant`` (the
        seed's 6 equal intervals of the free duration; solve it with ``radau3`` on a mesh of a
        multiple of 6 intervals).
    mesh_intervals : the mesh the problem will be transcribed on (piecewise-constant only).

    Returns
    -------
    OptimalControlProblem with free final time in ``spec.final_time_bounds`` s.
    """
    if excitations not in EXCITATIONS:
        raise ValueError(f"excitations must be one of {EXCITATIONS}, got {excitations!r}")
    spec, n = model.spec, model.n_muscles
    x0 = model.initial_state()
    weight = spec.total_mass * spec.gravity
    free = spec.free_crouch  # the start: fixed (x0), or any static crouch at x0's knee

    def start(i):  # initial bounds of state i: x0's value, or (free) the variable's own
        return (None, None) if free and i != 2 else (x0[i], x0[i])

    states = []
    bounds = {"foot_angle": (-0.2, 1.6), "ankle_angle": (-1.0, 1.2), "knee_angle": (-2.6, 0.3)}
    for i, name in enumerate(COORDINATES):
        low, high = bounds[name]
        states.append(Variable(name, low, high, *start(i), scale=1.0))
    for name in COORDINATES:  # a squat jump's knee only extends
        lowest = 0.0 if spec.squat_jump and name == "knee_angle" else -40.0
        states.append(Variable(f"{name}_speed", lowest, 40.0, 0.0, 0.0, scale=10.0))
    for i, muscle in enumerate(spec.muscle_names):
        states.append(Variable(f"{muscle}_activation", spec.minimum_activation, 1.0,
                               *start(6 + i)))
    for i, muscle in enumerate(spec.muscles):
        lowest = max(0.2, np.sin(muscle.pennation_angle_at_optimal) + 0.02)
        states.append(Variable(f"{muscle.name}_fiber_length", lowest, 1.8, *start(6 + n + i)))
    controls = ([Variable(f"{m}_excitation", 0.0, 1.0) for m in spec.muscle_names]
                + [Variable(f"{m}_fiber_velocity", -1.0, 1.0) for m in spec.muscle_names])

    dynamics = _node_function(model, "jump_xdot", model.dynamics)
    residual = _node_function(model, "jump_equilibrium", model.residual)
    force = _node_function(model, "jump_vertical_force", lambda x, u: model.outputs(x, u)[0])
    path = [PathConstraint("tendon equilibrium", residual, 0.0, 0.0,
                           labels=list(spec.muscle_names)),
            PathConstraint("vertical ground force", force, 0.0, np.inf, labels=["F_y"],
                           scale=weight)]
    if spec.unilateral_toe:  # the toe pushes, never pulls (the heel spring only pushes)
        toe = _node_function(model, "jump_toe_force", lambda x, u: model.outputs(x, u)[2])
        path.append(PathConstraint("toe vertical force", toe, 0.0, np.inf, labels=["F_y,toe"],
                                   scale=weight))
    if spec.squat_jump:  # no countermovement: the centre of mass never moves down
        rising = _node_function(model, "jump_com_rising",
                                lambda x, u: model.com_vertical_velocity(x))
        path.append(PathConstraint("no countermovement", rising, 0.0, np.inf,
                                   labels=["COM vertical velocity"]))

    end = [casadi.SX.sym(name, size) for name, size in
           (("x0", len(states)), ("xf", len(states)), ("u0", len(controls)),
            ("uf", len(controls)), ("p", 0), ("t0", 1), ("tf", 1))]
    lift_off = casadi.Function("jump_lift_off", end,
                               [model.outputs(end[1], end[3])[0]])
    goal_inputs = [end[0], end[1], end[4], end[5], end[6]]
    apex = casadi.Function("jump_apex_goal", goal_inputs, [-model.apex(end[1])])
    endpoint = [EndpointConstraint("lift-off", lift_off, 0.0, 0.0, labels=["F_y(t_f)"],
                                   scale=weight)]
    if free:  # the free crouch is static: q̈ = 0, ȧ = 0 (e = a), ṽM = 0 at t0 (q̇0 = 0: bounds)
        static = casadi.Function("jump_static_start", end, [model.dynamics(end[0], end[2])[3:]])
        endpoint.append(EndpointConstraint(
            "static crouch", static, 0.0, 0.0,
            labels=[f"{name}_acceleration" for name in COORDINATES]
            + [f"{m}_activation_rate" for m in spec.muscle_names]
            + [f"{m}_fiber_velocity" for m in spec.muscle_names]))
    parameters: list[Variable] = []
    if excitations == "piecewise-constant":
        if mesh_intervals % SEED_INTERVALS:
            raise ValueError(f"piecewise-constant excitations need a mesh of a multiple of "
                             f"{SEED_INTERVALS} intervals, got {mesh_intervals}")
        parameters = [Variable("duration", *spec.final_time_bounds)] + [
            Variable(f"{m}_excitation_{j + 1}", 0.0, 1.0)
            for m in spec.muscle_names for j in range(SEED_INTERVALS)]
        path.append(_piecewise_constraint(model, mesh_intervals))
        symbols = [casadi.SX.sym(name, size) for name, size in
                   (("x0", len(states)), ("xf", len(states)), ("u0", len(controls)),
                    ("uf", len(controls)), ("p", len(parameters)), ("t0", 1), ("tf", 1))]
        endpoint.append(EndpointConstraint("duration", casadi.Function(
            "jump_duration", symbols, [symbols[6] - symbols[5] - symbols[4][0]]), 0.0, 0.0,
            labels=["t_f - t_0 - T"]))
    return OptimalControlProblem(
        name="max-height-jump", states=states, controls=controls, parameters=parameters,
        dynamics=dynamics, path_constraints=path,
        goals=[EndpointGoal("apex height", apex, weight=10.0)],
        endpoint_constraints=endpoint,
        final_time=spec.final_time_bounds,
        derivative_controls=[f"{m}_fiber_velocity" for m in spec.muscle_names])


def jump_guess(model: JumpModel, kind: str, baseline: Simulation | None = None) -> Guess:
    """One of :data:`GUESSES`.

    ``crouch``: the crouch held for 0.4 s, excitations 0.3; ``crouch-strong``: held for
    0.25 s, excitations 0.9; ``linear``: q from the crouch to
    upright (ankle 20° plantarflexed) in 0.35 s, extensors' excitations 0.8, flexors' 0.1;
    ``baseline``: the seed's hand-set simulation up to its lift-off (``baseline`` required);
    when it collapses (COM more than :data:`COLLAPSE` below the crouch's) its excitations with
    the crouch's states held.
    """
    spec, n = model.spec, model.n_muscles
    x0 = model.initial_state()
    names = tuple(model.state_names)
    controls = tuple(model.control_names)
    if kind in ("crouch", "crouch-strong"):
        time = np.array([0.0, 0.4 if kind == "crouch" else 0.25])
        states = np.vstack([x0, x0])
        u = np.zeros((2, 2 * n))
        u[:, :n] = 0.3 if kind == "crouch" else 0.9
        return Guess(time, states, u, state_names=names, control_names=controls)
    if kind == "linear":
        time = np.linspace(0.0, 0.35, 11)
        target = np.array([0.3, -0.35, 0.0])
        fraction = time[:, None] / time[-1]
        q = model.crouch + fraction * (target - model.crouch)
        qd = np.broadcast_to((target - model.crouch) / time[-1], q.shape)
        extensor = np.array([m.ankle_moment_arm < 0 or m.knee_moment_arm > 0
                             for m in spec.muscles])
        excitation = np.where(extensor, 0.8, 0.1)
        a = spec.minimum_activation + fraction * (excitation - spec.minimum_activation)
        fibers = np.broadcast_to(x0[6 + n:], (time.size, n))
        states = np.hstack([q, qd, a, fibers])
        u = np.hstack([np.broadcast_to(excitation, (time.size, n)), np.zeros((time.size, n))])
        return Guess(time, states, u, state_names=names, control_names=controls)
    if kind == "baseline":
        if baseline is None:
            raise ValueError("the 'baseline' guess needs the baseline simulation")
        keep = np.concatenate([[True], np.diff(baseline.time) > 1e-6])
        time = baseline.time[keep]
        states = baseline.states.to_numpy()[keep]
        collapse = float(model.com_height(x0[:3])) - min(
            float(model.com_height(x[:3])) for x in states)
        if spec.squat_jump and collapse > COLLAPSE:  # a fall is no squat-jump guess: its
            states = np.broadcast_to(x0, states.shape)  # excitations on the held crouch
        velocity = np.array([np.asarray(model.solved_velocity(x)).reshape(-1) for x in states])
        u = np.hstack([baseline.excitations.to_numpy()[keep], np.clip(velocity, -1, 1)])
        return Guess(time, states, u, state_names=names, control_names=controls)
    raise ValueError(f"unknown guess {kind!r}; expected one of {', '.join(GUESSES)}")


def _with_interval_parameters(model: JumpModel, guess: Guess) -> Guess:
    """``guess`` with the piecewise-constant parameters: its duration and, per muscle and
    interval, the mean of its excitations there."""
    n, k = model.n_muscles, SEED_INTERVALS
    fraction = (guess.time - guess.time[0]) / (guess.time[-1] - guess.time[0])
    block = np.minimum((fraction * k).astype(int), k - 1)
    values = [guess.time[-1] - guess.time[0]]
    for m in range(n):
        for j in range(k):
            inside = guess.controls[block == j, m]
            values.append(float((inside if inside.size else guess.controls[:, m]).mean()))
    names = ["duration"] + [f"{name}_excitation_{j + 1}" for name in model.spec.muscle_names
                            for j in range(k)]
    return Guess(guess.time, guess.states, guess.controls, np.array(values),
                 guess.state_names, guess.control_names, tuple(names))


@dataclass(frozen=True)
class JumpSolve:
    """A solved jump: the solution, its guess and the derived numbers.

    Attributes
    ----------
    solution : the IPOPT result (always the last iterate).
    guess : name of the initial guess.
    apex_height, jump_height : m (jump height = apex − upright standing COM height).
    lift_off_time : s.
    """

    solution: DynamicSolution
    guess: str
    apex_height: float
    jump_height: float
    lift_off_time: float
    wall_seconds: float


def solve_jump(model: JumpModel, guess: str = "crouch", *, baseline: Simulation | None = None,
               mesh_intervals: int = DEFAULT_MESH_INTERVALS, method: str = "hermite-simpson",
               max_iterations: int = 1000, progress: bool = True,
               tolerance: float = 1e-6, excitations: str = "continuous") -> JumpSolve:
    """Solve the jump from one named guess.

    Parameters
    ----------
    model : the jump model.
    guess : one of :data:`GUESSES`.
    baseline : the seed baseline simulation (for the ``baseline`` guess).
    mesh_intervals, method : the transcription.
    max_iterations, tolerance : IPOPT's (the constraint tolerance is 1e-6 as well).
    excitations : ``continuous`` or ``piecewise-constant`` (then ``method`` radau3 and the
        guess's parameters from its excitations: the interval means).

    Returns
    -------
    JumpSolve
    """
    start = wallclock.perf_counter()
    problem = jump_problem(model, excitations, mesh_intervals)
    initial = jump_guess(model, guess, baseline)
    if excitations == "piecewise-constant":
        method = "radau3"
        initial = _with_interval_parameters(model, initial)
    solution = solve(problem, mesh_intervals, method, tolerance=tolerance,
                     constraint_tolerance=tolerance, max_iterations=max_iterations,
                     progress=progress, guess=initial)
    final = solution.states.iloc[-1].to_numpy()
    apex = float(model.apex(final))
    return JumpSolve(solution, guess, apex, apex - model.standing_com_height,
                     solution.final_time, wallclock.perf_counter() - start)
