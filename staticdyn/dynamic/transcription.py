"""Direct collocation: an :class:`OptimalControlProblem` becomes one sparse nonlinear program.

Three schemes, on a mesh of ``n_intervals`` intervals over the normalized time τ ∈ [0, 1]
(t = t0 + τ (tf − t0), so the step scales with a free final time):

``trapezoidal``
    Grid = mesh points. Defect ``x_{k+1} − x_k − h/2 (f_k + f_{k+1})``. Order 2.
``hermite-simpson`` (separated form, as Moco's)
    Grid = mesh points and interval midpoints, states and controls at both. Defects
    ``x_m − (x_k + x_{k+1})/2 − h/8 (f_k − f_{k+1})`` (Hermite interpolation) and
    ``x_{k+1} − x_k − h/6 (f_k + 4 f_m + f_{k+1})`` (Simpson). Midpoint controls are
    constrained to ``(u_k + u_{k+1})/2`` (Moco's ``interpolate_control_midpoints``) except the
    problem's ``derivative_controls``, whose midpoint values are free. Order 4.
``radau3``
    Legendre–Gauss–Radau (Radau IIA), 3 collocation points per interval at τ = (4 ∓ √6)/10
    and 1; grid = the initial time and every collocation point (the last point of an interval
    is the first of the next). ``Σ_j D_ij x_j = h f(x_i, u_i)`` for i = 1..3 with the 3×4
    differentiation matrix D of the interval's cubic. Controls live at the collocation points;
    the control at t0 (used by path and endpoint constraints only) is extrapolated from the
    first interval's quadratic, except for ``derivative_controls``. Order 5 at mesh points.

Path constraints are enforced at **every grid point** (mesh points and midpoints for
Hermite–Simpson, the initial time and all collocation points for Radau). Integral goals use the
scheme's quadrature (trapezoid, Simpson, Radau weights). Each model function is evaluated once,
by ``Function.map`` over the stacked (n, n_grid) node matrices, with the parameter input
reduced (not repeated); nothing is unrolled per node in Python, so the expression graph has the
same size for any number of intervals.

Decision variables are scaled: ``w = value / scale`` per :class:`Variable`; defects are divided
by the state scales and path/endpoint constraints by their own ``scale``.

Derivatives: :meth:`Transcription.derivative_functions` gives IPOPT the constraint Jacobian and
the Lagrangian Hessian assembled from per-node derivatives. The second derivatives of the
program come only from the mapped model functions (defects, quadratures and scalings are linear
in their values, apart from the free final time and endpoint functions), so the Hessian is a
sum of per-node blocks ∇²(μ · f)(node) with multipliers μ gathered from the constraint and
objective multipliers, plus a few cheap couplings; each block function is built once
symbolically and mapped. The objective gradient is assembled the same way. A problem's
``dynamics_jacobian``, when given, replaces AD of the dynamics in the Jacobian. Same values as
CasADi's own derivatives of :meth:`Transcription.nlp` up to rounding, at a fraction of the
cost.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import casadi
import numpy as np

from staticdyn.dynamic.problem import (
    EndpointFunction,
    Guess,
    IntegralGoal,
    OptimalControlProblem,
    Variable,
)

__all__ = ["METHODS", "ConstraintBlock", "Trajectory", "Transcription", "transcribe"]

METHODS = ("trapezoidal", "hermite-simpson", "radau3")

_RADAU_POINTS = np.array([(4 - np.sqrt(6)) / 10, (4 + np.sqrt(6)) / 10, 1.0])


def _lagrange_basis(nodes: np.ndarray) -> list[np.poly1d]:
    basis = []
    for j in range(nodes.size):
        values = np.zeros(nodes.size)
        values[j] = 1.0
        basis.append(np.poly1d(np.polyfit(nodes, values, nodes.size - 1)))
    return basis


def _radau_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(3, 4) differentiation matrix on τ = [0, c1, c2, 1] at c1, c2, 1; (3,) quadrature weights
    (Radau IIA b); (3,) weights extrapolating the collocation values to τ = 0."""
    nodes = np.concatenate([[0.0], _RADAU_POINTS])
    differentiation = np.array([[basis.deriv()(c) for basis in _lagrange_basis(nodes)]
                                for c in _RADAU_POINTS])
    collocation_basis = _lagrange_basis(_RADAU_POINTS)
    weights = np.array([basis.integ()(1.0) - basis.integ()(0.0) for basis in collocation_basis])
    extrapolation = np.array([basis(0.0) for basis in collocation_basis])
    return differentiation, weights, extrapolation


_RADAU_D, _RADAU_WEIGHTS, _RADAU_EXTRAPOLATION = _radau_tables()


class Trajectory(NamedTuple):
    """A decision vector in physical units.

    time : (n_grid,) s; states : (n_grid, n_states); controls : (n_grid, n_controls);
    parameters : (n_parameters,); final_time : s.
    """

    time: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    parameters: np.ndarray
    final_time: float


@dataclass(frozen=True)
class ConstraintBlock:
    """A block of the NLP constraint vector: ``size = len(labels) * len(nodes)`` entries from
    ``offset``, component-fastest. ``nodes`` are grid indices (None for an endpoint block);
    for an interval defect the node is the interval's last grid point."""

    name: str
    labels: tuple[str, ...]
    nodes: tuple[int, ...] | None
    offset: int

    @property
    def size(self) -> int:
        return len(self.labels) * (1 if self.nodes is None else len(self.nodes))


@dataclass(frozen=True, eq=False)
class Transcription:
    """The nonlinear program of a problem, with the maps to read its vectors.

    Attributes
    ----------
    problem, method : what was transcribed and how.
    mesh : (n_intervals + 1,) mesh points as fractions of the duration.
    grid : (n_grid,) grid points (all nodes carrying states) as fractions of the duration.
    is_mesh_point : (n_grid,) bool.
    variables : MX (n_w, 1) decision vector (scaled).
    objective : MX scalar.
    constraints : MX (n_g, 1).
    goal_values : MX (n_goals, 1) weighted value of each goal, in ``problem.goals`` order.
    variable_lower, variable_upper : (n_w,) bounds of the scaled decision vector.
    constraint_lower, constraint_upper : (n_g,).
    blocks : the constraint blocks, in order, for diagnostics.
    quadrature : (n_grid,) quadrature weights of the integral goals (fractions of the
        duration).
    expand_functions, parallelization : as given to :func:`transcribe`.
    """

    problem: OptimalControlProblem
    method: str
    mesh: np.ndarray
    grid: np.ndarray
    is_mesh_point: np.ndarray
    variables: casadi.MX
    objective: casadi.MX
    constraints: casadi.MX
    goal_values: casadi.MX
    variable_lower: np.ndarray
    variable_upper: np.ndarray
    constraint_lower: np.ndarray
    constraint_upper: np.ndarray
    blocks: tuple[ConstraintBlock, ...]
    quadrature: np.ndarray | None = None
    expand_functions: bool = True
    parallelization: str = "serial"
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_grid(self) -> int:
        return int(self.grid.size)

    @property
    def n_intervals(self) -> int:
        return int(self.mesh.size - 1)

    def nlp(self) -> dict[str, casadi.MX]:
        """The ``{"x", "f", "g"}`` dictionary for :func:`casadi.nlpsol`."""
        return {"x": self.variables, "f": self.objective, "g": self.constraints}

    def derivative_functions(self, hessian: bool = True) -> dict[str, casadi.Function]:
        """The constraint Jacobian, the objective gradient and the Lagrangian Hessian
        assembled from per-node derivatives, as the :func:`casadi.nlpsol` options ``"jac_g"``,
        ``"grad_f"`` and ``"hess_lag"``.

        Every model function mapped over the grid (dynamics, path constraints, integrands) is
        differentiated once, symbolically, at one node: its Jacobian and the upper triangle of
        the Hessian of ``multiplier · function`` with respect to the node's states, controls,
        parameters and (free final time) time. These are mapped over the nodes and their
        values scattered, with the chain rule through the rest of the program (defects,
        quadratures, scalings, the free final time, endpoint functions, all cheap and
        differentiated by CasADi as one SX function), into the sparse global matrices.
        The values are the same derivatives CasADi computes from :meth:`nlp`, up to
        rounding. Built once per transcription and cached.

        ``hessian=False`` leaves ``"hess_lag"`` out (quasi-Newton solves).
        """
        key = ("derivatives", bool(hessian))
        if key not in self._cache:
            self._cache[key] = _NodeDerivatives(self).functions(hessian)
        return dict(self._cache[key])

    # -- layout of the decision vector: [vec(X) (n_x, n_grid); vec(U); p; tf] --------------

    def _scales(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        problem = self.problem
        return tuple(np.array([v.scale for v in variables], dtype=float)
                     for variables in (problem.states, problem.controls, problem.parameters))

    def unpack(self, w: np.ndarray) -> Trajectory:
        """Physical trajectory of a (n_w,) scaled decision vector."""
        problem, n = self.problem, self.n_grid
        w = np.asarray(w, dtype=float).reshape(-1)
        n_x, n_u, n_p = problem.n_states, problem.n_controls, problem.n_parameters
        state_scale, control_scale, parameter_scale = self._scales()
        states = w[: n_x * n].reshape(n, n_x) * state_scale
        controls = w[n_x * n: (n_x + n_u) * n].reshape(n, n_u) * control_scale
        parameters = w[(n_x + n_u) * n: (n_x + n_u) * n + n_p] * parameter_scale
        final_time = float(w[-1]) if problem.free_final_time else problem.final_time_bounds[0]
        time = problem.initial_time + self.grid * (final_time - problem.initial_time)
        return Trajectory(time, states, controls, parameters, final_time)

    def pack(self, states: np.ndarray, controls: np.ndarray, parameters: np.ndarray,
             final_time: float) -> np.ndarray:
        """(n_w,) scaled decision vector of a physical trajectory on the grid."""
        state_scale, control_scale, parameter_scale = self._scales()
        parts = [(np.asarray(states, dtype=float) / state_scale).reshape(-1),
                 (np.asarray(controls, dtype=float) / control_scale).reshape(-1),
                 np.asarray(parameters, dtype=float).reshape(-1) / parameter_scale]
        if self.problem.free_final_time:
            parts.append(np.array([final_time], dtype=float))
        return np.concatenate(parts)

    def initial_guess(self, guess: Guess | None = None) -> np.ndarray:
        """(n_w,) scaled starting point from ``guess`` (default: ``problem.guess``), clipped to
        the bounds; variables the guess lacks get the default guess."""
        problem = self.problem
        guess = guess if guess is not None else problem.guess
        lower, upper = problem.final_time_bounds
        final_time = 0.5 * (lower + upper)
        if guess is not None and problem.free_final_time:
            final_time = float(np.clip(problem.initial_time + guess.time[-1] - guess.time[0],
                                       lower, upper))
        states = _node_guess(problem.states, self.grid, guess, "states")
        controls = _node_guess(problem.controls, self.grid, guess, "controls")
        parameters = np.array([_midpoint(v.lower, v.upper) for v in problem.parameters])
        if guess is not None and guess.parameters is not None:
            if guess.parameter_names is None:
                if guess.parameters.size != problem.n_parameters:
                    raise ValueError(f"guess: {guess.parameters.size} parameters, problem "
                                     f"{problem.name!r} has {problem.n_parameters}")
                parameters = guess.parameters.copy()
            else:
                given = dict(zip(guess.parameter_names, guess.parameters, strict=True))
                parameters = np.array([given.get(v.name, parameters[k])
                                       for k, v in enumerate(problem.parameters)])
        w = self.pack(states, controls, parameters, final_time)
        return np.clip(w, self.variable_lower, self.variable_upper)

    def locate(self, index: int) -> tuple[ConstraintBlock, str, int | None]:
        """(block, component label, grid node or None) of constraint entry ``index``."""
        for block in self.blocks:
            if block.offset <= index < block.offset + block.size:
                local = index - block.offset
                label = block.labels[local % len(block.labels)]
                node = None if block.nodes is None else block.nodes[local // len(block.labels)]
                return block, label, node
        raise IndexError(f"constraint index {index} out of range")


def _midpoint(lower: float, upper: float) -> float:
    if np.isfinite(lower) and np.isfinite(upper):
        return 0.5 * (lower + upper)
    if np.isfinite(lower):
        return float(lower)
    if np.isfinite(upper):
        return float(upper)
    return 0.0


def _node_guess(variables: Sequence[Variable], grid: np.ndarray, guess: Guess | None,
                kind: str) -> np.ndarray:
    """(n_grid, n_variables) physical guess: the guess's columns interpolated on the grid, or
    a line from the initial-bound midpoint to the final-bound midpoint."""
    values = np.empty((grid.size, len(variables)))
    columns: dict[str, int] = {}
    if guess is not None:
        array, names = (guess.states, guess.state_names) if kind == "states" else \
            (guess.controls, guess.control_names)
        if names is None:
            if array.shape[1] != len(variables):
                raise ValueError(f"guess: {array.shape[1]} {kind} columns, problem has "
                                 f"{len(variables)} (give names to match by name)")
            names = tuple(v.name for v in variables)
        columns = {name: k for k, name in enumerate(names)}
        normalized = (guess.time - guess.time[0]) / (guess.time[-1] - guess.time[0])
    for k, variable in enumerate(variables):
        if variable.name in columns:
            values[:, k] = np.interp(grid, normalized, array[:, columns[variable.name]])
        else:
            start = _midpoint(*variable.initial_bounds)
            end = _midpoint(*variable.final_bounds)
            values[:, k] = start + grid * (end - start)
    return values


def _mesh(mesh_intervals: int | Sequence[float]) -> np.ndarray:
    if np.ndim(mesh_intervals) == 0:
        if int(mesh_intervals) != mesh_intervals or int(mesh_intervals) < 1:
            raise ValueError(f"mesh_intervals must be a positive integer, got {mesh_intervals}")
        return np.linspace(0.0, 1.0, int(mesh_intervals) + 1)
    mesh = np.asarray(mesh_intervals, dtype=float)
    if mesh.ndim != 1 or mesh.size < 2 or mesh[0] != 0.0 or mesh[-1] != 1.0 \
            or np.any(np.diff(mesh) <= 0):
        raise ValueError("a mesh given as points must increase strictly from 0 to 1")
    return mesh


def _grid(method: str, mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(grid, is_mesh_point, quadrature weights) in fractions of the duration."""
    steps = np.diff(mesh)
    if method == "trapezoidal":
        weights = np.zeros(mesh.size)
        weights[:-1] += steps / 2
        weights[1:] += steps / 2
        return mesh.copy(), np.ones(mesh.size, bool), weights
    if method == "hermite-simpson":
        grid = np.empty(2 * steps.size + 1)
        grid[0::2], grid[1::2] = mesh, mesh[:-1] + steps / 2
        weights = np.zeros(grid.size)
        weights[0:-1:2] += steps / 6
        weights[1::2] += 4 * steps / 6
        weights[2::2] += steps / 6
        return grid, np.arange(grid.size) % 2 == 0, weights
    grid = np.concatenate([[0.0], (mesh[:-1, None] + steps[:, None] * _RADAU_POINTS).ravel()])
    grid[3::3] = mesh[1:]  # exact mesh points (no round-off)
    weights = np.concatenate([[0.0], (steps[:, None] * _RADAU_WEIGHTS).ravel()])
    return grid, np.arange(grid.size) % 3 == 0, weights


def _as_sx(function: casadi.Function, expand: bool) -> casadi.Function:
    if not expand or function.is_a("SXFunction"):
        return function
    try:
        return function.expand()
    except RuntimeError:  # holds calls that SX cannot represent (external, lookup tables)
        return function


class _Builder:
    """Accumulates constraint blocks and bounds while the NLP is assembled."""

    def __init__(self) -> None:
        self.expressions: list[casadi.MX] = []
        self.lower: list[np.ndarray] = []
        self.upper: list[np.ndarray] = []
        self.blocks: list[ConstraintBlock] = []
        self.offset = 0

    def add(self, name: str, labels: Sequence[str], nodes: Sequence[int] | None,
            expression: casadi.MX, lower: np.ndarray | float = 0.0,
            upper: np.ndarray | float = 0.0) -> None:
        """``expression`` is (n_labels, n_nodes) (or (n_labels, 1) for an endpoint block);
        bounds broadcast to it."""
        if expression.numel() == 0:
            return
        shape = expression.shape
        block = ConstraintBlock(name, tuple(labels), None if nodes is None else tuple(nodes),
                                self.offset)
        if block.size != expression.numel():
            raise ValueError(f"constraint {name!r}: {expression.numel()} values for "
                             f"{block.size} labels x nodes")
        self.expressions.append(casadi.vec(expression))
        for store, bound in ((self.lower, lower), (self.upper, upper)):
            store.append(np.broadcast_to(np.asarray(bound, float).reshape(
                (-1, 1) if np.ndim(bound) else (1, 1)), shape).flatten(order="F"))
        self.blocks.append(block)
        self.offset += block.size


class _Decision(NamedTuple):
    """The decision vector's parts as expressions (MX or SX) of the scaled vector ``w``."""

    states_scaled: casadi.MX  # (n_x, n_grid)
    controls_scaled: casadi.MX  # (n_u, n_grid)
    states: casadi.MX  # physical
    controls: casadi.MX
    parameters: casadi.MX  # (n_p, 1)
    final_time: casadi.MX
    span: casadi.MX  # tf - t0
    time: casadi.MX  # (1, n_grid)


def _decision(problem: OptimalControlProblem, grid: np.ndarray, w, kind) -> _Decision:
    n = grid.size
    n_x, n_u, n_p = problem.n_states, problem.n_controls, problem.n_parameters
    n_w = w.numel()

    def scaled(variables: Sequence[Variable]) -> casadi.DM:
        return casadi.diag(casadi.DM([v.scale for v in variables]))

    def matrix(start: int, rows: int):
        return casadi.reshape(w[start: start + rows * n], rows, n) if rows else kind(0, n)

    states_scaled = matrix(0, n_x)
    controls_scaled = matrix(n_x * n, n_u)
    states = casadi.mtimes(scaled(problem.states), states_scaled)
    controls = casadi.mtimes(scaled(problem.controls), controls_scaled) if n_u else controls_scaled
    parameters = casadi.mtimes(scaled(problem.parameters), w[(n_x + n_u) * n: (n_x + n_u) * n
                                                            + n_p]) if n_p else kind(0, 1)
    t0 = problem.initial_time
    tf = w[n_w - 1] if problem.free_final_time else kind(problem.final_time_bounds[0])
    span = tf - t0
    time = t0 + span * casadi.DM(grid).T
    return _Decision(states_scaled, controls_scaled, states, controls, parameters, tf, span, time)


def _parameter_argument(function: casadi.Function, index: int, parameters, kind):
    if function.numel_in(index) == 0:
        return kind(*function.size_in(index))
    return parameters


def _program(problem: OptimalControlProblem, method: str, mesh: np.ndarray, grid: np.ndarray,
             quadrature: np.ndarray, w, kind, node_values):
    """Objective, constraints and goal values of the NLP as expressions of ``w`` (MX or SX),
    with the constraint blocks and bounds.

    ``node_values(function, columns, x, u, p, t)`` returns ``function``'s output at the grid
    ``columns`` (a slice) from the (n, n_columns) argument matrices: a mapped call, or symbols
    standing for the values when the derivatives are assembled per node."""
    steps = np.diff(mesh)
    n = grid.size
    n_intervals = steps.size
    parts = _decision(problem, grid, w, kind)
    states, controls, time = parts.states, parts.controls, parts.time
    parameters, span, tf = parts.parameters, parts.span, parts.final_time
    t0 = problem.initial_time

    def at_nodes(function: casadi.Function, columns: slice = slice(None)):
        """function(x, u, p, t) at the grid columns, by one mapped call."""
        return node_values(function, columns, states[:, columns], controls[:, columns],
                           _parameter_argument(function, 2, parameters, kind),
                           time[:, columns])

    def at_endpoints(function: casadi.Function, with_controls: bool):
        arguments = [states[:, 0], states[:, n - 1]]
        if with_controls:
            arguments += [controls[:, 0], controls[:, n - 1]]
        p_index = len(arguments)
        return function(*arguments, _parameter_argument(function, p_index, parameters, kind),
                        t0, tf)

    builder = _Builder()
    inverse_state_scale = casadi.diag(casadi.DM([1.0 / v.scale for v in problem.states]))
    step_matrix = span * casadi.diag(casadi.DM(steps))  # (n_intervals, n_intervals) h_k
    state_names = problem.state_names
    interpolated = [k for k, v in enumerate(problem.controls)
                    if v.name not in problem.derivative_controls]
    interpolated_names = [problem.control_names[k] for k in interpolated]
    controls_scaled = parts.controls_scaled

    def defect(name: str, expression, nodes: Sequence[int]) -> None:
        builder.add(name, state_names, nodes, casadi.mtimes(inverse_state_scale, expression))

    if method == "trapezoidal":
        derivatives = at_nodes(problem.dynamics)
        defect("dynamics defect (trapezoidal)",
               states[:, 1:] - states[:, :-1]
               - casadi.mtimes(derivatives[:, :-1] + derivatives[:, 1:], step_matrix) / 2,
               range(1, n))
    elif method == "hermite-simpson":
        derivatives = at_nodes(problem.dynamics)
        start, middle, end = slice(0, n - 1, 2), slice(1, n - 1, 2), slice(2, n, 2)
        defect("dynamics defect (Hermite interpolation)",
               states[:, middle] - (states[:, start] + states[:, end]) / 2
               - casadi.mtimes(derivatives[:, start] - derivatives[:, end], step_matrix) / 8,
               range(1, n - 1, 2))
        defect("dynamics defect (Simpson quadrature)",
               states[:, end] - states[:, start]
               - casadi.mtimes(derivatives[:, start] + 4 * derivatives[:, middle]
                               + derivatives[:, end], step_matrix) / 6,
               range(2, n, 2))
        if interpolated:
            rows = controls_scaled[interpolated, :]
            builder.add("control midpoint interpolation", interpolated_names,
                        range(1, n - 1, 2),
                        rows[:, middle] - (rows[:, start] + rows[:, end]) / 2)
    else:
        derivatives = at_nodes(problem.dynamics, slice(1, n))  # (n_x, 3 n_intervals)
        for i in range(3):
            combination = sum(_RADAU_D[i, j] * states[:, j: j + 3 * n_intervals - 2: 3]
                              for j in range(4))
            defect(f"dynamics defect (Radau point {i + 1})",
                   combination - casadi.mtimes(derivatives[:, i::3], step_matrix),
                   range(i + 1, n, 3))
        if interpolated:
            rows = controls_scaled[interpolated, :]
            builder.add("initial control extrapolation", interpolated_names, [0],
                        rows[:, 0] - casadi.mtimes(rows[:, 1:4], casadi.DM(_RADAU_EXTRAPOLATION)))

    for constraint in problem.path_constraints:
        values = at_nodes(constraint.function) / constraint.scale
        builder.add(f"path constraint {constraint.name}", constraint.labels, range(n), values,
                    np.asarray(constraint.lower) / constraint.scale,
                    np.asarray(constraint.upper) / constraint.scale)
    for constraint in problem.endpoint_constraints:
        values = casadi.vec(at_endpoints(constraint.function, True)) / constraint.scale
        builder.add(f"endpoint constraint {constraint.name}", constraint.labels, None, values,
                    np.asarray(constraint.lower) / constraint.scale,
                    np.asarray(constraint.upper) / constraint.scale)

    goal_values = []
    quadrature_columns = slice(1, n) if method == "radau3" else slice(None)  # Radau: w_0 = 0
    for goal in problem.goals:
        if isinstance(goal, IntegralGoal):
            value = span * casadi.mtimes(at_nodes(goal.integrand, quadrature_columns),
                                         casadi.DM(quadrature[quadrature_columns]))
            if isinstance(goal.divide_by, EndpointFunction):
                value = value / at_endpoints(goal.divide_by.function, False)
            elif goal.divide_by is not None:
                value = value / float(goal.divide_by)
        else:
            value = at_endpoints(goal.function, False)
        goal_values.append(goal.weight * value)
    goal_vector = casadi.vertcat(*goal_values) if goal_values else kind(0, 1)
    objective = casadi.sum1(goal_vector) if goal_values else kind(0.0)
    constraints = casadi.vertcat(*builder.expressions) if builder.expressions else kind(0, 1)
    return objective, constraints, goal_vector, builder


def transcribe(problem: OptimalControlProblem, mesh_intervals: int | Sequence[float] = 50,
               method: str = "hermite-simpson", *, expand_functions: bool = True,
               parallelization: str = "serial") -> Transcription:
    """Transcribe ``problem`` into a nonlinear program by direct collocation.

    Parameters
    ----------
    problem : the optimal-control problem.
    mesh_intervals : number of uniform mesh intervals, or the mesh points as an increasing
        sequence of fractions of the duration from 0 to 1 (a non-uniform mesh).
    method : ``"trapezoidal"``, ``"hermite-simpson"`` or ``"radau3"``.
    expand_functions : turn MX model functions into SX (faster evaluation and derivatives)
        before mapping them; functions that cannot be expanded are kept as they are.
    parallelization : ``Function.map`` parallelization (``"serial"``, ``"openmp"``,
        ``"thread"``).

    Returns
    -------
    Transcription
        The NLP (scaled MX decision vector, objective, constraints and their bounds), the
        grid, and the maps to unpack solutions and name constraints.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {METHODS}")
    mesh = _mesh(mesh_intervals)
    grid, is_mesh_point, quadrature = _grid(method, mesh)
    n = grid.size
    n_x, n_u, n_p = problem.n_states, problem.n_controls, problem.n_parameters
    n_w = (n_x + n_u) * n + n_p + int(problem.free_final_time)
    w = casadi.MX.sym("w", n_w)

    def mapped(function: casadi.Function, columns: slice, x, u, p, t) -> casadi.MX:
        count = len(range(n)[columns])
        return _as_sx(function, expand_functions).map(
            f"{function.name()}_map", parallelization, count, [2], [])(x, u, p, t)

    objective, constraints, goal_vector, builder = _program(
        problem, method, mesh, grid, quadrature, w, casadi.MX, mapped)
    lower, upper = _variable_bounds(problem, n)
    constraint_lower = np.concatenate(builder.lower) if builder.lower else np.zeros(0)
    constraint_upper = np.concatenate(builder.upper) if builder.upper else np.zeros(0)
    return Transcription(problem, method, mesh, grid, is_mesh_point, w, objective, constraints,
                         goal_vector, lower, upper, constraint_lower, constraint_upper,
                         tuple(builder.blocks), quadrature, expand_functions, parallelization)


def _dense_nonzeros(matrix):
    """The nonzeros of a sparse matrix as a dense column, in CasADi's (column-major) order."""
    return casadi.sparsity_cast(matrix, casadi.Sparsity.dense(matrix.nnz(), 1))


def _scatter(rows: np.ndarray, columns: np.ndarray, factors: np.ndarray,
             shape: tuple[int, int], values: casadi.SX) -> casadi.SX:
    """The sparse (shape) matrix whose entry (i, j) is the sum of ``factors[t] * values[t]``
    over the t with ``rows[t] == i`` and ``columns[t] == j`` (``values`` a column)."""
    rows = np.asarray(rows, dtype=np.int64).ravel(order="F")
    columns = np.asarray(columns, dtype=np.int64).ravel(order="F")
    factors = np.asarray(factors, dtype=float).ravel(order="F")
    if rows.size == 0:
        return casadi.SX(*shape)
    sparsity, mapping = casadi.Sparsity.triplet(shape[0], shape[1], rows.tolist(),
                                                columns.tolist(), True)
    gather = casadi.DM.triplet(list(mapping), list(range(rows.size)), casadi.DM(factors),
                               sparsity.nnz(), rows.size)
    return casadi.SX(sparsity, casadi.mtimes(gather, values))


class _NodeFunction:
    """The stacked outputs of model functions at one node and their derivatives, as functions
    of the node vector ``v = [x; u; p; t]`` (n_x + n_u + n_p + 1; a function without
    parameters ignores p).

    ``jacobian`` maps v to (value, nonzeros of ∂value/∂v_d) and ``hessian`` maps (v, μ) to the
    nonzeros of the upper triangle of ∇²_{v_d}(μ · value), v_d the differentiated entries of v:
    x, u, p, and t when the final time is free (otherwise t is a constant of the node). Both
    are built on first use. Several functions evaluated at the same nodes are differentiated
    together, after eliminating their common subexpressions (e.g. the kinematics and contact
    forces that a skeletal residual and a ground-reaction goal share), and the derivatives'
    common subexpressions are eliminated too: 30-40 % fewer instructions. The Jacobian is by
    forward mode, as CasADi's own for the mapped functions, except for a scalar value.
    """

    def __init__(self, functions: Sequence[casadi.Function], sizes: tuple[int, int, int],
                 free_final_time: bool,
                 jacobians: Sequence[casadi.Function | None] | None = None) -> None:
        self.functions = tuple(functions)
        # given Jacobian functions (x, u, p, t) -> d value/d [x; u; p; t], per function or None
        self.jacobians = tuple(jacobians) if jacobians is not None else \
            (None,) * len(self.functions)
        sx = all(function.is_a("SXFunction") for function in self.functions)
        self.kind = kind = casadi.SX if sx else casadi.MX
        n_x, n_u, n_p = sizes
        self.v = v = kind.sym("v", n_x + n_u + n_p + 1)
        pieces = (v[:n_x], v[n_x: n_x + n_u], v[n_x + n_u: n_x + n_u + n_p], v[-1])
        outputs, given = [], []
        for function, jacobian in zip(self.functions, self.jacobians, strict=True):
            arguments = [casadi.reshape(piece, *function.size_in(i)) if function.numel_in(i)
                         else kind(*function.size_in(i)) for i, piece in enumerate(pieces)]
            outputs.append(casadi.vec(function.call(arguments)[0]))
            if jacobian is None or kind is not casadi.SX:
                given.append(None)
                continue
            arguments = [piece if jacobian.numel_in(i) else kind(*jacobian.size_in(i))
                         for i, piece in enumerate(pieces)]
            block = jacobian.call(arguments)[0]
            if not jacobian.numel_in(2):  # no parameter input: zero parameter columns
                block = casadi.horzcat(block[:, :n_x + n_u], kind(block.size1(), n_p),
                                       block[:, -1])
            given.append(block)
        self._outputs, self._given = outputs, given
        self.n_outs = [output.numel() for output in outputs]
        self.offsets = np.cumsum([0, *self.n_outs])
        value = casadi.vertcat(*outputs)
        self.value = casadi.cse(value) if sx else value
        self.n_out = int(self.offsets[-1])
        self.differentiated = np.arange(n_x + n_u + n_p + int(free_final_time))
        self._jacobian: tuple[casadi.Function, casadi.Sparsity] | None = None
        self._hessian: tuple[casadi.Function, casadi.Sparsity] | None = None

    @property
    def name(self) -> str:
        return "_".join(function.name() for function in self.functions)

    @property
    def jacobian(self) -> tuple[casadi.Function, casadi.Sparsity]:
        if self._jacobian is None:
            index = self.differentiated.tolist()
            if self.kind is casadi.SX:
                # forward mode, as CasADi's own for the mapped functions, except for a lone
                # scalar value (one integrand at its nodes, e.g. the predictive effort): one
                # reverse sweep. Integrands at the same nodes are stacked (several outputs) and
                # stay forward (reverse would save ~1 ms per gradient on moco-2d-metabolics).
                options = {} if self.n_out == 1 else {"allow_reverse": False}
                if any(block is not None for block in self._given):
                    jacobian = self._with_given_jacobians(index, options)
                else:
                    jacobian = casadi.jacobian(self.value, self.v[index], options)
                # value and derivative together: a given Jacobian recomputes what the value
                # computes (e.g. the mass-matrix factorization; 21 % fewer instructions)
                value, nonzeros = casadi.cse([self.value, _dense_nonzeros(jacobian)])
            else:  # MX: with respect to the whole symbol, then select
                jacobian = casadi.jacobian(self.value, self.v)[:, index]
                value, nonzeros = self.value, _dense_nonzeros(jacobian)
            self._jacobian = (casadi.Function(f"{self.name}_node_jacobian", [self.v],
                                              [value, nonzeros]), jacobian.sparsity())
        return self._jacobian

    def _with_given_jacobians(self, index: list[int], options: dict) -> casadi.SX:
        """The stacked Jacobian: the given blocks, AD (together) for the other functions."""
        derived = [k for k, block in enumerate(self._given) if block is None]
        ad = casadi.jacobian(casadi.vertcat(*[self._outputs[k] for k in derived]),
                             self.v[index], options) if derived else None
        rows, start = [], 0
        for k, block in enumerate(self._given):
            if block is None:
                rows.append(ad[start:start + self.n_outs[k], :])
                start += self.n_outs[k]
            else:
                rows.append(block[:, index])
        return casadi.vertcat(*rows)

    @property
    def hessian(self) -> tuple[casadi.Function, casadi.Sparsity]:
        if self._hessian is None:
            index = self.differentiated.tolist()
            multiplier = self.kind.sym("multiplier", self.n_out)
            lagrangian = casadi.dot(multiplier, self.value)
            if self.kind is casadi.SX:
                hessian = casadi.cse(casadi.triu(casadi.hessian(lagrangian, self.v[index])[0]))
            else:
                hessian = casadi.triu(casadi.hessian(lagrangian, self.v)[0][index, index])
            self._hessian = (casadi.Function(f"{self.name}_node_hessian",
                                             [self.v, multiplier], [_dense_nonzeros(hessian)]),
                             hessian.sparsity())
        return self._hessian


class _NodeTerm(NamedTuple):
    """A mapped evaluation in the program: ``function`` at the grid ``indices`` (``columns``),
    stood for by the symbols ``values`` (n_out, count) in the SX program; ``source`` is the
    problem's function (``function`` may be its SX expansion)."""

    function: casadi.Function
    columns: slice
    indices: np.ndarray
    values: casadi.SX
    source: casadi.Function


class _NodeDerivatives:
    """Builds the ``jac_g`` and ``hess_lag`` functions of a transcription from per-node
    derivatives (see :meth:`Transcription.derivative_functions`).

    The program is rebuilt in SX with a symbol matrix Y_j standing for each mapped function's
    values: ``g = G(w, Y)``, ``f = F(w, Y)``. With D_j = dY_j/dw (the node Jacobians, placed
    at the node's variables with the variable scales) and L = σ F + λᵀ G, μ_j = ∂L/∂Y_j:

    - ∂g/dw = ∂G/∂w + Σ_j ∂G/∂Y_j D_j;
    - ∇²(σ f + λᵀ g) = ∇²_ww L + Σ_j (C_jᵀ D_j + D_jᵀ C_j) + Σ_jk D_jᵀ ∂μ_j/∂Y_k D_k
      + Σ_j Σ_nodes ∇²(μ_j,node · f_j)(node), with C_j = ∂μ_j/∂w.

    G and F are cheap (linear in Y except through the duration and endpoint functions), so
    all but the node derivatives is one SX function; the terms that vanish structurally
    (e.g. C_j for a fixed final time) are left out, with the inputs they would need. Terms at
    the same nodes are differentiated together (:class:`_NodeFunction`).
    """

    def __init__(self, transcription: Transcription) -> None:
        self.transcription = transcription
        problem = transcription.problem
        grid = transcription.grid
        n = grid.size
        self.n_w = transcription.variables.numel()
        self.n_g = transcription.constraints.numel()
        self.sizes = (problem.n_states, problem.n_controls, problem.n_parameters)
        self.w = casadi.SX.sym("w", self.n_w)
        self.terms: list[_NodeTerm] = []

        def stand_in(source, columns, x, u, p, t):
            function = _as_sx(source, transcription.expand_functions)
            indices = np.arange(n)[columns]
            values = casadi.SX.sym(f"y{len(self.terms)}", function.numel_out(0), indices.size)
            self.terms.append(_NodeTerm(function, columns, indices, values, source))
            return values

        quadrature = transcription.quadrature
        if quadrature is None:
            quadrature = _grid(transcription.method, transcription.mesh)[2]
        self.objective, self.constraints, _, _ = _program(
            problem, transcription.method, transcription.mesh, grid, quadrature, self.w,
            casadi.SX, stand_in)
        self._single: dict[int, _NodeFunction] = {}

    # -- placing node derivatives in the decision vector -----------------------------------

    def _placement(self, indices: np.ndarray, n_differentiated: int
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(n_d, count) decision-vector index and d(node variable)/dw factor of each
        differentiated node variable at each of the grid nodes ``indices``."""
        transcription = self.transcription
        n = transcription.n_grid
        n_x, n_u, n_p = self.sizes
        state_scale, control_scale, parameter_scale = transcription._scales()
        nodes = indices[None, :]
        count = indices.size
        index = [nodes * n_x + np.arange(n_x)[:, None],
                 n_x * n + nodes * n_u + np.arange(n_u)[:, None],
                 np.repeat((n_x + n_u) * n + np.arange(n_p)[:, None], count, 1),
                 np.full((1, count), self.n_w - 1)]
        factor = [np.repeat(state_scale[:, None], count, 1),
                  np.repeat(control_scale[:, None], count, 1),
                  np.repeat(parameter_scale[:, None], count, 1),
                  transcription.grid[nodes]]  # t = t0 + (tf - t0) τ: dt/dtf = τ
        return (np.vstack(index)[:n_differentiated].astype(np.int64),
                np.vstack(factor)[:n_differentiated])

    def _jacobian_matrix(self, node: _NodeFunction, indices: np.ndarray
                         ) -> tuple[casadi.SX, casadi.SX]:
        """(nonzero symbols (nnz, count), d vec(value)/dw as an SX sparse matrix of them)."""
        count = indices.size
        sparsity = node.jacobian[1]
        symbols = casadi.SX.sym("jnz", sparsity.nnz(), count)
        rows, columns = (np.asarray(a, dtype=np.int64) for a in sparsity.get_triplet())
        index, factor = self._placement(indices, node.differentiated.size)
        global_rows = np.arange(count)[None, :] * node.n_out + rows[:, None]
        matrix = _scatter(global_rows, index[columns], factor[columns],
                          (node.n_out * count, self.n_w), casadi.vec(symbols))
        return symbols, matrix

    def _hessian_matrix(self, node: _NodeFunction, indices: np.ndarray
                        ) -> tuple[casadi.SX, casadi.SX]:
        """(nonzero symbols (nnz, count), Σ_nodes of the placed node Hessians, upper)."""
        count = indices.size
        sparsity = node.hessian[1]
        symbols = casadi.SX.sym("hnz", sparsity.nnz(), count)
        rows, columns = (np.asarray(a, dtype=np.int64) for a in sparsity.get_triplet())
        index, factor = self._placement(indices, node.differentiated.size)
        matrix = _scatter(index[rows], index[columns], factor[rows] * factor[columns],
                          (self.n_w, self.n_w), casadi.vec(symbols))
        return symbols, matrix

    def _groups(self, members: Sequence[int]) -> list[tuple[list[int], _NodeFunction]]:
        """The terms ``members`` grouped by their grid nodes, each group with its node
        function (the members' functions stacked, in order)."""
        groups: dict[tuple[int, ...], list[int]] = {}
        for j in members:
            groups.setdefault(tuple(self.terms[j].indices.tolist()), []).append(j)
        free = self.transcription.problem.free_final_time
        return [(group, _NodeFunction([self.terms[j].function for j in group], self.sizes,
                                      free, [self._given_jacobian(j) for j in group]))
                for group in groups.values()]

    def _given_jacobian(self, j: int) -> casadi.Function | None:
        """The problem's own Jacobian of term j's function (the dynamics'), if it has one."""
        problem = self.transcription.problem
        if problem.dynamics_jacobian is not None and \
                self.terms[j].source is problem.dynamics:
            return problem.dynamics_jacobian
        return None

    def _single_node(self, j: int) -> _NodeFunction:
        if j not in self._single:
            self._single[j] = _NodeFunction([self.terms[j].function], self.sizes,
                                            self.transcription.problem.free_final_time,
                                            [self._given_jacobian(j)])
        return self._single[j]

    # -- the MX functions for nlpsol --------------------------------------------------------

    def _map(self, function: casadi.Function, count: int) -> casadi.Function:
        return function.map(count, self.transcription.parallelization)

    def functions(self, hessian: bool = True) -> dict[str, casadi.Function]:
        transcription = self.transcription
        x = casadi.MX.sym("x", self.n_w)
        p = casadi.MX.sym("p", 0)
        parts = _decision(transcription.problem, transcription.grid, x, casadi.MX)
        node_vectors: dict[tuple[int, ...], casadi.MX] = {}

        def node_vector(indices: np.ndarray, columns: slice) -> casadi.MX:
            key = tuple(indices.tolist())
            if key not in node_vectors:
                node_vectors[key] = casadi.vertcat(
                    parts.states[:, columns], parts.controls[:, columns],
                    casadi.repmat(parts.parameters, 1, indices.size), parts.time[:, columns])
            return node_vectors[key]

        result = {"jac_g": self._jacobian_function(x, p, node_vector),
                  "grad_f": self._gradient_function(x, p, node_vector)}
        if hessian:
            result["hess_lag"] = self._hessian_function(x, p, node_vector)
        return result

    def _jacobian_function(self, x, p, node_vector) -> casadi.Function:
        g_value, jacobian_value = self._first_derivatives(self.constraints, x, node_vector)
        return casadi.Function("nlp_jac_g", [x, p], [g_value, jacobian_value], ["x", "p"],
                               ["g", "jac_g_x"])

    def _gradient_function(self, x, p, node_vector) -> casadi.Function:
        f_value, jacobian_value = self._first_derivatives(self.objective, x, node_vector)
        # dense: CasADi's IPOPT interface copies grad_f_x's nonzeros as the dense gradient
        return casadi.Function("nlp_grad_f", [x, p], [f_value, casadi.densify(jacobian_value.T)],
                               ["x", "p"], ["f", "grad_f_x"])

    def _first_derivatives(self, g: casadi.SX, x: casadi.MX, node_vector
                           ) -> tuple[casadi.MX, casadi.MX]:
        """Value and Jacobian dg/dw of ``g`` (the constraints or the objective) at ``x``: the
        program's own derivative plus the mapped node Jacobians through the chain rule."""
        jacobian = casadi.jacobian(g, self.w)
        used = [j for j, term in enumerate(self.terms)
                if casadi.depends_on(g, casadi.vec(term.values))]
        groups = self._groups(used)
        symbols, values, nonzeros = [], [], []
        for group, node in groups:
            indices, columns = self.terms[group[0]].indices, self.terms[group[0]].columns
            group_symbols, matrix = self._jacobian_matrix(node, indices)
            value, nonzero = self._map(node.jacobian[0], indices.size)(
                node_vector(indices, columns))
            symbols.append(group_symbols)
            nonzeros.append(nonzero)
            for k, j in enumerate(group):
                term = self.terms[j]
                start, size = int(node.offsets[k]), node.n_outs[k]
                rows = (np.arange(indices.size)[:, None] * node.n_out + start
                        + np.arange(size)[None, :]).ravel().tolist()
                jacobian = jacobian + casadi.mtimes(casadi.jacobian(g, term.values),
                                                    matrix[rows, :])
                values.append(value[start: start + size, :])
        inputs = [self.w] + [self.terms[j].values for group, _ in groups for j in group]
        assembly = casadi.Function("first_derivative_assembly", inputs + symbols,
                                   [g, jacobian])
        g_value, jacobian_value = assembly(x, *values, *nonzeros)
        return g_value, jacobian_value

    def _hessian_function(self, x, p, node_vector) -> casadi.Function:
        w = self.w
        sigma = casadi.SX.sym("lam_f")
        lam = casadi.SX.sym("lam_g", self.n_g)
        lagrangian = sigma * self.objective + casadi.dot(lam, self.constraints)
        values_all = casadi.vertcat(*[casadi.vec(term.values) for term in self.terms])
        offsets = np.cumsum([0] + [term.values.numel() for term in self.terms]).tolist()
        gradient = casadi.gradient(lagrangian, values_all)  # all μ_j at once
        multipliers = [casadi.reshape(gradient[offsets[j]: offsets[j + 1]], *term.values.shape)
                       for j, term in enumerate(self.terms)]
        outer = casadi.hessian(lagrangian, w)[0]
        jacobians: dict[int, tuple[casadi.SX, casadi.SX]] = {}

        def jacobian_of(j: int) -> casadi.SX:
            if j not in jacobians:
                jacobians[j] = self._jacobian_matrix(self._single_node(j), self.terms[j].indices)
            return jacobians[j][1]

        cross = casadi.jacobian(gradient, w)  # ∂μ/∂w: the duration, endpoint divisors
        curvature = casadi.jacobian(gradient, values_all)  # ∂μ/∂Y: nonlinear in Y
        for j in range(len(self.terms)):
            rows = slice(offsets[j], offsets[j + 1])
            if cross[rows, :].nnz():
                product = casadi.mtimes(cross[rows, :].T, jacobian_of(j))
                outer = outer + product + product.T
            for k in range(len(self.terms)):
                block = curvature[rows, offsets[k]: offsets[k + 1]]
                if block.nnz():
                    outer = outer + casadi.mtimes([jacobian_of(j).T, block, jacobian_of(k)])
        total = casadi.triu(outer)
        curved = [j for j in range(len(self.terms)) if multipliers[j].nnz()]
        groups = self._groups(curved)
        hessian_symbols = []
        for group, node in groups:
            group_symbols, matrix = self._hessian_matrix(node, self.terms[group[0]].indices)
            hessian_symbols.append(group_symbols)
            total = total + matrix
        base = [w, sigma, lam]
        value_inputs = [j for j, term in enumerate(self.terms)
                        if casadi.depends_on(total, casadi.vec(term.values))
                        or casadi.depends_on(gradient, casadi.vec(term.values))]
        jacobian_inputs = sorted(jacobians)
        multiplier_function = casadi.Function(
            "node_multipliers", base + [self.terms[j].values for j in value_inputs],
            [multipliers[j] for j in curved])
        assembly = casadi.Function(
            "hess_lag_assembly",
            base + [self.terms[j].values for j in value_inputs]
            + [jacobians[j][0] for j in jacobian_inputs] + hessian_symbols, [total])

        lam_f = casadi.MX.sym("lam_f")
        lam_g = casadi.MX.sym("lam_g", self.n_g)
        values, nonzeros = {}, {}
        for j in sorted(set(value_inputs) | set(jacobian_inputs)):
            term = self.terms[j]
            vector = node_vector(term.indices, term.columns)
            if j in jacobian_inputs:
                values[j], nonzeros[j] = self._map(self._single_node(j).jacobian[0],
                                                   term.indices.size)(vector)
            else:
                values[j] = self._map(self._single_node(j).jacobian[0].slice(
                    "value", [0], [0]), term.indices.size)(vector)
        node_multipliers = dict(zip(curved, multiplier_function.call(
            [x, lam_f, lam_g] + [values[j] for j in value_inputs]), strict=True))
        node_hessians = []
        for group, node in groups:
            term = self.terms[group[0]]
            node_hessians.append(self._map(node.hessian[0], term.indices.size)(
                node_vector(term.indices, term.columns),
                casadi.vertcat(*[node_multipliers[j] for j in group])))
        hessian = assembly(x, lam_f, lam_g, *[values[j] for j in value_inputs],
                           *[nonzeros[j] for j in jacobian_inputs], *node_hessians)
        return casadi.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hessian],
                               ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def _variable_bounds(problem: OptimalControlProblem, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n_w,) scaled bounds: node bounds (initial/final bounds at the first/last node), then
    parameter bounds, then the final time's."""
    lower_parts, upper_parts = [], []
    for variables in (problem.states, problem.controls):
        if not variables:
            continue
        scale = np.array([v.scale for v in variables])[:, None]
        bounds = np.array([[v.bounds, v.initial_bounds, v.final_bounds] for v in variables])
        lower = np.repeat(bounds[:, 0, 0:1], n, axis=1)
        upper = np.repeat(bounds[:, 0, 1:2], n, axis=1)
        lower[:, 0], upper[:, 0] = bounds[:, 1, 0], bounds[:, 1, 1]
        lower[:, -1], upper[:, -1] = bounds[:, 2, 0], bounds[:, 2, 1]
        lower_parts.append((lower / scale).flatten(order="F"))
        upper_parts.append((upper / scale).flatten(order="F"))
    for variable in problem.parameters:
        lower_parts.append(np.array([variable.lower / variable.scale]))
        upper_parts.append(np.array([variable.upper / variable.scale]))
    if problem.free_final_time:
        final_lower, final_upper = problem.final_time_bounds
        lower_parts.append(np.array([final_lower]))
        upper_parts.append(np.array([final_upper]))
    return np.concatenate(lower_parts), np.concatenate(upper_parts)
