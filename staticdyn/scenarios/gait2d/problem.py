"""The predictive 2-D gait step as an :class:`~staticdyn.ocp.OptimalControlProblem` (direct
collocation, :mod:`staticdyn.ocp`), its initial guess and its solve.

One symmetric step of T = L/v = 0.5 s from right heel strike to left heel strike: states
q, q̇ (10 each), controls q̈ (10; the dynamics ẋ = [q̇; q̈] are exact) and the 16 muscle forces
f (the seed's design variables, §4.1; 0 ≤ f ≤ f_max, Eq. 8). Joint torques by inverse dynamics
with the ground reaction (Eq. 1); R f = τ on the hip, knee and ankle rows (Eq. 9); |τ| within
the torque limits (Eq. 7); q within the model's ranges, the trunk's within Moco's (Eq. 6).
Objective, Eq. 5 as printed: Σ_joints ∫ (τ / (τᵁ − τᴸ))² dt + Σ_muscles ∫ (f / f_max)² dt
(hips, knees, ankles and lumbar: the pelvis's DOF carry no actuator and their residuals are
zero).

Symmetry (the seed's task constraints): q, q̇ and q̈ at T equal those at 0 with right and left
swapped and pelvis_tx advanced by L. The muscle forces' symmetry follows: they enter only the
objective and R f = τ, node by node, so each node's forces are the static optimum of its
torques, and symmetric torques have symmetric optima (reported in the summary). q̈ is
interpolated linearly within each Hermite–Simpson interval (continuous, piecewise linear: the
smoothness of the seed's 4th-order B-spline joint angles); the forces are free at every grid
point.

Ground ``zmp`` (the seed's): the phases of the step, with t_d = double_support_fraction × T:

- double support [0, t_d]: the right heel (struck at x = 0) pivots on the floor, the left toe
  (at x = flat foot length − L) pivots on the floor; the ground reaction is shared linearly,
  the right foot's share t/t_d, the left's the rest (the seed's linear transfer), each share at
  its foot's pivot, so the ZMP moves linearly from the left toe to the right heel (an equality
  on the motion); at t = 0 the left foot is flat and carries it all at the ZMP;
- single support [t_d, T]: the right foot flat (heel and toe on the floor), the whole load on
  it at the ZMP, between its heel and toe (exact, Eq. 2); the left foot swings, its toe above
  ``swing_clearance`` sin(π s);
- everywhere: |F_x| ≤ μ F_y (so F_y ≥ 0), no foot point below the floor.

The foot placements hold at the mesh points only, and a constraint at t = 0 that the symmetry
with t = T imposes already is left out there (docs/scenarios/gait2d.md says why).

Ground ``contact``: the model's four Hunt–Crossley contact spheres give the ground reaction
(:mod:`staticdyn.model.contact`, as moco_2d_gait's own problems); the pelvis residuals of the
inverse dynamics are path constraints (= 0) and no phase is imposed.
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import dataclass

import casadi
import numpy as np

from staticdyn.ocp import (
    DynamicSolution,
    EndpointConstraint,
    Guess,
    IntegralGoal,
    OptimalControlProblem,
    PathConstraint,
    Variable,
    solve,
    symmetry_constraint,
)
from staticdyn.scenarios.gait2d.model import GaitModel

__all__ = ["CONTACT_GUESS_SINK", "GaitSolve", "Phases", "contact_guess", "gait_guess",
           "gait_problem", "ground_reaction_function", "node_torques", "phases", "solve_gait"]

#: s, times this close to toe-off count as single support (the grid's rounding).
_PHASE_TOLERANCE = 1e-9
#: A window's start (fraction of the step) that leaves out the grid point at t = 0 only.
_AFTER_START = 1e-6


@dataclass(frozen=True)
class Phases:
    """The ZMP ground's phases and foot placements (m, s; the right heel struck at x = 0).

    Attributes
    ----------
    step_time, toe_off : s (T, t_d).
    right_heel, right_toe : m, x of the right foot's heel and toe contact points (flat).
    left_toe : m, x of the left toe in double support (the previous step's right toe).
    """

    step_time: float
    toe_off: float
    right_heel: float
    right_toe: float
    left_toe: float

    def share_right(self, t):
        """The right foot's share of the ground reaction at ``t`` (s): t/t_d in double
        support, 1 after (numbers or SX)."""
        if isinstance(t, casadi.SX):
            return casadi.fmin(1.0, t / self.toe_off)
        return np.minimum(1.0, np.asarray(t, dtype=float) / self.toe_off)

    def transfer(self, t):
        """Whether ``t`` (s) is inside the double support's load transfer (0 < t < t_d): the
        right foot's share acts at its heel, the left's at its toe."""
        if isinstance(t, casadi.SX):
            return casadi.logic_and(t > _PHASE_TOLERANCE, t < self.toe_off - _PHASE_TOLERANCE)
        t = np.asarray(t, dtype=float)
        return (t > _PHASE_TOLERANCE) & (t < self.toe_off - _PHASE_TOLERANCE)

    def transfer_point(self, t):
        """m, where the feet's shares put the ground reaction in the transfer: the left toe
        moving linearly to the right heel, s x_heel + (1 − s) x_toe."""
        share = self.share_right(t)
        return share * self.right_heel + (1 - share) * self.left_toe

    def foot_loads(self, load, t):
        """(6,) SX [F_x, F_y, M_z] of the right, then the left foot (N, N m about the
        origin) from the ground reaction ``load`` (F_x, F_y, M_z) at ``t``: shared s, 1 − s;
        in the transfer each share acts at its foot's pivot (heel, toe), else the whole
        reaction acts at the zero-moment point on the one loaded foot (the left at t = 0,
        the right in single support)."""
        fx, fy, mz = load[0], load[1], load[2]
        share = self.share_right(t)
        transfer = self.transfer(t)
        right_moment = casadi.if_else(transfer, share * fy * self.right_heel, share * mz)
        left_moment = casadi.if_else(transfer, (1 - share) * fy * self.left_toe,
                                     (1 - share) * mz)
        return casadi.vertcat(share * fx, share * fy, right_moment, (1 - share) * fx,
                              (1 - share) * fy, left_moment)


def phases(model: GaitModel) -> Phases:
    """The phases of ``model.spec``'s step."""
    spec = model.spec
    right_toe = model.flat_foot_length
    return Phases(spec.step_time, spec.double_support_time, 0.0, right_toe,
                  right_toe - spec.step_length)


def _node_symbols(model: GaitModel):
    n, m = len(model.coordinates), len(model.muscles)
    x, u = casadi.SX.sym("x", 2 * n), casadi.SX.sym("u", n + m)
    p, t = casadi.SX.sym("p", 0), casadi.SX.sym("t")
    return x, u, p, t, x[:n], x[n:], u[:n], u[n:]


def node_torques(model: GaitModel, q, qd, qdd, t) -> casadi.SX:
    """τ (10,) at a node: inverse dynamics with the spec's ground reaction."""
    if model.spec.ground == "zmp":
        return model.loaded_torques(q, qd, qdd,
                                    phases(model).foot_loads(model.ground(q, qd, qdd), t))
    return model.contact_torques(q, qd, qdd)


def ground_reaction_function(model: GaitModel) -> casadi.Function:
    """``casadi.Function`` (x, u, p, t) → the feet's ground reactions (6,): [F_x, F_y, M_z]
    of the right, then the left foot (N; N m about the ground origin, so the centre of
    pressure on the floor is M_z / F_y)."""
    if model.spec.ground == "zmp":
        return _function(model, "foot_loads", lambda q, qd, qdd, f, t: phases(model).foot_loads(
            model.ground(q, qd, qdd), t))
    return _function(model, "foot_loads", lambda q, qd, qdd, f, t: model.contact_loads(q, qd))


def _function(model: GaitModel, name: str, expression_of) -> casadi.Function:
    x, u, p, t, q, qd, qdd, f = _node_symbols(model)
    return casadi.Function(f"gait2d_{name}", [x, u, p, t], [expression_of(q, qd, qdd, f, t)])


def gait_problem(model: GaitModel) -> OptimalControlProblem:
    """The step's optimal-control problem (see the module docstring)."""
    spec, skeleton = model.spec, model.skeleton
    n = len(model.coordinates)
    weight = skeleton.total_mass * float(np.linalg.norm(skeleton.gravity))
    states, speeds, accelerations = [], [], []
    bounds = {name: tuple(np.radians(value)) for name, value in spec.trunk_bounds_degrees}
    bounds.update({"pelvis_tx": (-1.0, 2.0), "pelvis_ty": (0.5, 1.3)})
    for coordinate in skeleton.coordinates:
        low, high = bounds.get(coordinate.name, coordinate.range)  # Eq. 6
        states.append(Variable(coordinate.name, low, high))
        speeds.append(Variable(f"{coordinate.name}_speed", -spec.speed_bound, spec.speed_bound,
                               scale=2.0))
        accelerations.append(Variable(f"{coordinate.name}_acceleration",
                                      -spec.acceleration_bound, spec.acceleration_bound,
                                      scale=20.0))
    forces = [Variable(f"{name}_force", 0.0, float(f_max), scale=float(f_max))
              for name, f_max in zip(model.muscles, model.max_forces, strict=True)]
    joint_rows = [model.index(c) for c in model.joints]
    muscle_rows = [model.index(c) for c in model.muscle_joints]
    arms = casadi.DM(model.moment_arms)
    limits = np.array([spec.torque_limit(c) for c in model.joints])
    ranges = casadi.DM(2.0 * limits)
    max_forces = casadi.DM(model.max_forces)

    dynamics = _function(model, "xdot", lambda q, qd, qdd, f, t: casadi.vertcat(qd, qdd))

    def torques(q, qd, qdd, t):
        return node_torques(model, q, qd, qdd, t)

    path = [
        PathConstraint("muscle torques (Eq. 9)", _function(
            model, "muscle_torques",
            lambda q, qd, qdd, f, t: casadi.mtimes(arms, f) - torques(q, qd, qdd, t)[
                muscle_rows]),
            0.0, 0.0, labels=[f"R f - tau [{c}]" for c in model.muscle_joints], scale=100.0),
        PathConstraint("torque limits (Eq. 7)", _function(
            model, "torque_limits", lambda q, qd, qdd, f, t: torques(q, qd, qdd, t)[joint_rows]),
            -limits, limits, labels=list(model.joints), scale=100.0,
            window=(_AFTER_START, 1.0)),  # at t = 0: the symmetry with t = T
    ]
    if spec.ground == "contact":
        pelvis = [model.index(c) for c in ("pelvis_tilt", "pelvis_tx", "pelvis_ty")]
        path.append(PathConstraint("pelvis residuals", _function(
            model, "pelvis_residuals", lambda q, qd, qdd, f, t: torques(q, qd, qdd, t)[pelvis]),
            0.0, 0.0, labels=["pelvis_tilt", "pelvis_tx", "pelvis_ty"], scale=weight / 10.0,
            window=(_AFTER_START, 1.0)))  # at t = 0: the symmetry with t = T
    else:
        path += _zmp_constraints(model, weight)

    mirror = model.mirror_index()
    names = [v.name for v in states]
    pairs_x = [(names[i], names[mirror[i]], 1.0) for i in range(n)
               if names[i] != "pelvis_tx"]
    pairs_x += [(f"{names[i]}_speed", f"{names[mirror[i]]}_speed", 1.0) for i in range(n)]
    pairs_u = [(f"{names[i]}_acceleration", f"{names[mirror[i]]}_acceleration", 1.0)
               for i in range(n)]
    controls = accelerations + forces
    all_states = states + speeds
    symmetry = symmetry_constraint(all_states, controls, pairs_x, pairs_u)
    advance = _advance_constraint(all_states, controls, model.index("pelvis_tx"),
                                  spec.step_length)

    goals = [
        IntegralGoal("joint torques (Eq. 5)", _function(
            model, "torque_effort",
            lambda q, qd, qdd, f, t: casadi.sumsqr(torques(q, qd, qdd, t)[joint_rows]
                                                   / ranges))),
        IntegralGoal("muscle forces (Eq. 5)", _function(
            model, "muscle_effort", lambda q, qd, qdd, f, t: casadi.sumsqr(f / max_forces))),
    ]
    return OptimalControlProblem(
        name=f"gait2d-{spec.ground}", states=all_states, controls=controls, parameters=[],
        dynamics=dynamics, path_constraints=path, goals=goals,
        endpoint_constraints=[symmetry, advance], final_time=spec.step_time,
        # the forces free at the Hermite–Simpson midpoints, so that every grid point carries
        # its own static optimum (Eq. 9 there); q̈ interpolated (free midpoint accelerations
        # leave a mesh-to-midpoint oscillation the quadrature cannot see)
        derivative_controls=[v.name for v in forces])


def _advance_constraint(states, controls, index: int, step_length: float) -> EndpointConstraint:
    x0, xf = casadi.SX.sym("x0", len(states)), casadi.SX.sym("xf", len(states))
    u0, uf = casadi.SX.sym("u0", len(controls)), casadi.SX.sym("uf", len(controls))
    function = casadi.Function("gait2d_advance", [x0, xf, u0, uf, casadi.SX.sym("p", 0),
                                                  casadi.SX.sym("t0"), casadi.SX.sym("tf")],
                               [xf[index] - x0[index] - step_length])
    return EndpointConstraint("step length", function, 0.0, 0.0,
                              labels=["pelvis_tx(T) - pelvis_tx(0) - L"])


def _zmp_constraints(model: GaitModel, weight: float) -> list[PathConstraint]:
    """The ZMP ground's task constraints (see the module docstring)."""
    spec, phase = model.spec, phases(model)
    mu = spec.friction_coefficient
    swing = phase.step_time - phase.toe_off

    def load(q, qd, qdd):
        values = model.ground(q, qd, qdd)
        return values[0], values[1], values[2]

    def support(q, qd, qdd, f, t):  # single support: heel ≤ x_zmp = M/F_y ≤ toe
        _, fy, mz = load(q, qd, qdd)
        return casadi.vertcat(mz - phase.right_heel * fy, phase.right_toe * fy - mz)

    def transfer(q, qd, qdd, f, t):  # double support: x_zmp = s x_heel + (1 − s) x_toe
        _, fy, mz = load(q, qd, qdd)
        return mz - phase.transfer_point(t) * fy

    def friction(q, qd, qdd, f, t):
        fx, fy, _ = load(q, qd, qdd)
        return casadi.vertcat(mu * fy - fx, mu * fy + fx)

    def points(q):
        return model.foot_point_function(q)  # heel_r, toe_r, heel_l, toe_l (x, y)

    def clearance(t):
        s = (t - phase.toe_off) / swing
        return casadi.if_else(s > 0, spec.swing_clearance * casadi.sin(math.pi * s), 0.0)

    fraction = spec.double_support_fraction
    return [
        PathConstraint("ZMP on the stance foot (single support)", _function(
            model, "zmp_support", support), 0.0, np.inf,
            labels=["x_zmp - heel", "toe - x_zmp"], scale=0.1 * weight,
            window=(fraction, 1.0)),
        # the transfer's interior only: at t = 0 the symmetry with T puts the ZMP on the flat
        # left foot, at t_d the single-support bounds take over
        PathConstraint("ZMP of the load transfer (double support)", _function(
            model, "zmp_transfer", transfer), 0.0, 0.0, labels=["M - x_transfer F_y"],
            scale=0.1 * weight, window=(_AFTER_START, fraction - _AFTER_START)),
        PathConstraint("friction", _function(model, "zmp_friction", friction), 0.0, np.inf,
                       labels=["mu F_y - F_x", "mu F_y + F_x"], scale=weight,
                       window=(_AFTER_START, 1.0)),
        PathConstraint("right heel on the floor", _function(
            model, "right_heel", lambda q, qd, qdd, f, t: points(q)[0:2]
            - casadi.DM([phase.right_heel, 0.0])), 0.0, 0.0, labels=["x", "y"], scale=0.01,
            mesh_points_only=True),
        # the inequalities leave out the grid points where an equality (a foot flat, a toe on
        # the floor, or the symmetry with such a point) holds already: an inequality active
        # beside an equality of the same point would make the Jacobian rank-deficient
        PathConstraint("right toe above the floor (double support)", _function(
            model, "right_toe_height", lambda q, qd, qdd, f, t: points(q)[3]), 0.0, np.inf,
            labels=["toe_r y"], scale=0.01, window=(0.0, fraction - _AFTER_START)),
        PathConstraint("left heel above the floor", _function(
            model, "left_heel_height", lambda q, qd, qdd, f, t: points(q)[5]), 0.0, np.inf,
            labels=["heel_l y"], scale=0.01, window=(_AFTER_START, 1.0 - _AFTER_START)),
        PathConstraint("swing toe clearance", _function(
            model, "left_toe_clearance", lambda q, qd, qdd, f, t: points(q)[7] - clearance(t)),
            0.0, np.inf, labels=["toe_l y - clearance"], scale=0.01,
            window=(fraction + _AFTER_START, 1.0 - _AFTER_START)),
        PathConstraint("right foot flat (single support)", _function(
            model, "right_flat", lambda q, qd, qdd, f, t: points(q)[3]), 0.0, 0.0,
            labels=["toe_r y"], scale=0.01, window=(fraction, 1.0), mesh_points_only=True),
        PathConstraint("left toe on the floor (double support)", _function(
            model, "left_toe", lambda q, qd, qdd, f, t: points(q)[6:8]
            - casadi.DM([phase.left_toe, 0.0])), 0.0, 0.0, labels=["x", "y"], scale=0.01,
            # after t = 0, where the symmetry with the flat right foot at T places it already
            # (the constraint there would repeat it: a rank-deficient Jacobian)
            window=(_AFTER_START, fraction), mesh_points_only=True),
    ]


#: Harmonics of the guess's Fourier fit (:func:`gait_guess`).
GUESS_HARMONICS = 5


def gait_guess(model: GaitModel) -> Guess:
    """The initial guess: the half cycle of OpenSim Moco's example2DWalking reference (the
    same skeleton, right heel strike to left heel strike) stretched to the step time, its
    pelvis_tx scaled to the step length and shifted so that the right heel is at x = 0 at the
    start, fitted by least squares with a Fourier series that is exactly symmetric: pelvis,
    lumbar and the half-sum of each right/left pair periodic over the step, their half
    difference changing sign over it (:data:`GUESS_HARMONICS` terms each). q̇ and q̈ are the
    series' own derivatives, so they meet the symmetry constraints too. Every muscle force
    5 % of its maximum."""
    from staticdyn.io.trials import load_trial
    from staticdyn.motion import normalize_coordinate_columns

    spec = model.spec
    period = spec.step_time
    table = normalize_coordinate_columns(load_trial("moco_2d_walking").coordinates)
    time = table["time"].to_numpy(dtype=float)
    q = table[list(model.coordinates)].to_numpy(dtype=float, copy=True)
    tx = model.index("pelvis_tx")
    q[:, tx] = (q[:, tx] - q[0, tx]) * spec.step_length / (q[-1, tx] - q[0, tx])
    q[:, tx] -= model.foot_positions(q[0])["heel_r"][0] + spec.speed * period * time / time[-1]
    time = time * period / time[-1]

    def basis(t, odd):
        """(len(t), 3, n_terms): value, first and second derivative of each term."""
        orders = (np.arange(GUESS_HARMONICS) + (0.5 if odd else 1.0)) * 2.0 * math.pi / period
        columns = [[np.ones_like(t), np.zeros_like(t), np.zeros_like(t)]] if not odd else []
        for w in orders:
            c, s_ = np.cos(w * t), np.sin(w * t)
            columns += [[c, -w * s_, -w * w * c], [s_, w * c, -w * w * s_]]
        return np.transpose(np.array(columns), (2, 1, 0))

    def fitted(values, odd):
        terms = basis(time, odd)
        coefficients, *_ = np.linalg.lstsq(terms[:, 0, :], values, rcond=None)
        return terms @ coefficients  # (n_times, 3): value, rate, acceleration

    mirror = model.mirror_index()
    result = np.zeros((time.size, 3, q.shape[1]))
    for i, j in enumerate(mirror):
        if i == j:
            result[:, :, i] = fitted(q[:, i], odd=False)
        elif i < j:
            half_sum = fitted(0.5 * (q[:, i] + q[:, j]), odd=False)
            half_difference = fitted(0.5 * (q[:, i] - q[:, j]), odd=True)
            result[:, :, i] = half_sum + half_difference
            result[:, :, j] = half_sum - half_difference
    q, qd, qdd = result[:, 0], result[:, 1], result[:, 2]
    q[:, tx] += spec.speed * time
    qd[:, tx] += spec.speed
    forces = np.broadcast_to(0.05 * model.max_forces, (time.size, len(model.muscles)))
    names = list(model.coordinates)
    return Guess(time, np.hstack([q, qd]), np.hstack([qdd, forces]),
                 state_names=tuple(names + [f"{c}_speed" for c in names]),
                 control_names=tuple([f"{c}_acceleration" for c in names]
                                     + [f"{m}_force" for m in model.muscles]))


#: m, how far the contact guess lowers the pelvis below the ZMP step's (whose foot points
#: touch the floor): about the contact spheres' indentation under body weight.
CONTACT_GUESS_SINK = 0.004


def contact_guess(solution: DynamicSolution, sink: float = CONTACT_GUESS_SINK) -> Guess:
    """A guess for the contact ground from a ZMP step's solution: its trajectories, the pelvis
    lowered by ``sink`` so that the spheres under the loaded feet press into the floor."""
    states = solution.states.copy()
    states["pelvis_ty"] -= sink
    return Guess(solution.time.copy(), states.to_numpy(), solution.controls.to_numpy(),
                 state_names=tuple(states.columns),
                 control_names=tuple(solution.controls.columns))


@dataclass(frozen=True)
class GaitSolve:
    """A solved step.

    Attributes
    ----------
    solution : the IPOPT result (the last iterate).
    problem : the problem solved.
    wall_seconds : s, problem construction, transcription and solve.
    """

    solution: DynamicSolution
    problem: OptimalControlProblem
    wall_seconds: float


def solve_gait(model: GaitModel, *, guess: Guess | None = None, progress: bool = True,
               max_iterations: int = 3000, log_file=None,
               ipopt_options: dict | None = None) -> GaitSolve:
    """Transcribe (Hermite–Simpson, ``spec.mesh_intervals``) and solve the step with IPOPT.

    Raises
    ------
    DataError
        When toe-off is not a mesh point (the ZMP ground's phases need whole intervals).
    """
    spec = model.spec
    if spec.ground == "zmp" and not spec.toe_off_on_mesh():
        from staticdyn.errors import DataError

        raise DataError(f"--mesh {spec.mesh_intervals}: toe-off at "
                        f"{spec.double_support_fraction:g} of the step must be a mesh point "
                        f"(use a multiple of {_mesh_multiple(spec.double_support_fraction)})")
    started = wallclock.perf_counter()
    problem = gait_problem(model)
    solution = solve(problem, spec.mesh_intervals, "hermite-simpson", tolerance=spec.tolerance,
                     constraint_tolerance=spec.tolerance, max_iterations=max_iterations,
                     progress=progress, guess=guess if guess is not None else gait_guess(model),
                     log_file=log_file, ipopt_options=ipopt_options)
    return GaitSolve(solution, problem, wallclock.perf_counter() - started)


def _mesh_multiple(fraction: float) -> int:
    for k in range(1, 1001):
        if math.isclose(fraction * k, round(fraction * k), abs_tol=1e-9):
            return k
    return 1
