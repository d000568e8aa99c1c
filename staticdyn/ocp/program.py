"""The nonlinear program of a transcription as expressions of the decision vector: decision
variables unpacked and unscaled, dynamics defects of each scheme (the formulas in
:mod:`staticdyn.ocp.schemes`), midpoint control interpolation, path and endpoint
constraints, goals by the scheme's quadrature. Built once in MX for the NLP
(:func:`staticdyn.ocp.transcription.transcribe`) and once in SX with symbols standing for
the model functions' values (:class:`staticdyn.ocp.derivatives.NodeDerivatives`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import casadi
import numpy as np

from staticdyn.ocp.problem import (
    EndpointFunction,
    IntegralGoal,
    OptimalControlProblem,
    Variable,
)
from staticdyn.ocp.schemes import (
    RADAU_DIFFERENTIATION,
    RADAU_EXTRAPOLATION,
    collocation_grid,
)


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


def as_sx(function: casadi.Function, expand: bool) -> casadi.Function:
    if not expand or function.is_a("SXFunction"):
        return function
    try:
        return function.expand()
    except RuntimeError:  # holds calls that SX cannot represent (external, lookup tables)
        return function


class ConstraintBuilder:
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


class DecisionParts(NamedTuple):
    """The decision vector's parts as expressions (MX or SX) of the scaled vector ``w``."""

    states_scaled: casadi.MX  # (n_x, n_grid)
    controls_scaled: casadi.MX  # (n_u, n_grid)
    states: casadi.MX  # physical
    controls: casadi.MX
    parameters: casadi.MX  # (n_p, 1)
    final_time: casadi.MX
    span: casadi.MX  # tf - t0
    time: casadi.MX  # (1, n_grid)


def decision_parts(problem: OptimalControlProblem, grid: np.ndarray, w, kind) -> DecisionParts:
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
    return DecisionParts(states_scaled, controls_scaled, states, controls, parameters, tf,
                         span, time)


def parameter_argument(function: casadi.Function, index: int, parameters, kind):
    """The ``p`` argument of ``function``: empty, the first k parameters, or all of them."""
    size = function.numel_in(index)
    if size == 0:
        return kind(*function.size_in(index))
    if size < parameters.numel():
        return parameters[:size]
    return parameters


def program_expressions(problem: OptimalControlProblem, method: str, mesh: np.ndarray,
                        grid: np.ndarray, quadrature: np.ndarray, w, kind, node_values):
    """Objective, constraints and goal values of the NLP as expressions of ``w`` (MX or SX),
    with the constraint blocks and bounds.

    ``node_values(function, columns, x, u, p, t)`` returns ``function``'s output at the grid
    ``columns`` (a slice) from the (n, n_columns) argument matrices: a mapped call, or symbols
    standing for the values when the derivatives are assembled per node."""
    steps = np.diff(mesh)
    n = grid.size
    n_intervals = steps.size
    parts = decision_parts(problem, grid, w, kind)
    states, controls, time = parts.states, parts.controls, parts.time
    parameters, span, tf = parts.parameters, parts.span, parts.final_time
    t0 = problem.initial_time

    def at_nodes(function: casadi.Function, columns: slice = slice(None)):
        """function(x, u, p, t) at the grid columns, by one mapped call."""
        return node_values(function, columns, states[:, columns], controls[:, columns],
                           parameter_argument(function, 2, parameters, kind),
                           time[:, columns])

    def at_endpoints(function: casadi.Function, with_controls: bool):
        arguments = [states[:, 0], states[:, n - 1]]
        if with_controls:
            arguments += [controls[:, 0], controls[:, n - 1]]
        p_index = len(arguments)
        return function(*arguments, parameter_argument(function, p_index, parameters, kind),
                        t0, tf)

    is_mesh_point = collocation_grid(method, mesh)[1]
    builder = ConstraintBuilder()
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
            combination = sum(RADAU_DIFFERENTIATION[i, j] * states[:, j: j + 3 * n_intervals - 2: 3]
                              for j in range(4))
            defect(f"dynamics defect (Radau point {i + 1})",
                   combination - casadi.mtimes(derivatives[:, i::3], step_matrix),
                   range(i + 1, n, 3))
        if interpolated:
            rows = controls_scaled[interpolated, :]
            builder.add("initial control extrapolation", interpolated_names, [0],
                        rows[:, 0] - casadi.mtimes(rows[:, 1:4], casadi.DM(RADAU_EXTRAPOLATION)))

    for constraint in problem.path_constraints:
        columns = constraint.grid_columns(grid, is_mesh_point)  # all, or its window's
        values = at_nodes(constraint.function, columns) / constraint.scale
        builder.add(f"path constraint {constraint.name}", constraint.labels,
                    range(n)[columns], values,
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


