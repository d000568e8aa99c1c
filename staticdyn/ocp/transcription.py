"""Direct collocation: an :class:`OptimalControlProblem` becomes one sparse nonlinear program.

The schemes (trapezoidal, Hermite–Simpson, Radau-3) are in :mod:`staticdyn.ocp.schemes`;
the program's expressions (defects, path and endpoint constraints, goals) in
:mod:`staticdyn.ocp.program`; the per-node derivative assembly in
:mod:`staticdyn.ocp.derivatives`.

Path constraints are enforced at **every grid point** (mesh points and midpoints for
Hermite–Simpson, the initial time and all collocation points for Radau), or at those inside a
constraint's window (:attr:`~staticdyn.ocp.problem.PathConstraint.window`). Integral goals use the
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

from staticdyn.ocp.derivatives import NodeDerivatives
from staticdyn.ocp.problem import (
    Guess,
    OptimalControlProblem,
    Variable,
)
from staticdyn.ocp.program import ConstraintBlock, as_sx, program_expressions
from staticdyn.ocp.schemes import METHODS, collocation_grid, normalized_mesh

__all__ = ["METHODS", "ConstraintBlock", "Trajectory", "Transcription", "transcribe"]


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
            self._cache[key] = NodeDerivatives(self).functions(hessian)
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
    mesh = normalized_mesh(mesh_intervals)
    grid, is_mesh_point, quadrature = collocation_grid(method, mesh)
    n = grid.size
    n_x, n_u, n_p = problem.n_states, problem.n_controls, problem.n_parameters
    n_w = (n_x + n_u) * n + n_p + int(problem.free_final_time)
    w = casadi.MX.sym("w", n_w)

    def mapped(function: casadi.Function, columns: slice, x, u, p, t) -> casadi.MX:
        count = len(range(n)[columns])
        return as_sx(function, expand_functions).map(
            f"{function.name()}_map", parallelization, count, [2], [])(x, u, p, t)

    objective, constraints, goal_vector, builder = program_expressions(
        problem, method, mesh, grid, quadrature, w, casadi.MX, mapped)
    lower, upper = _variable_bounds(problem, n)
    constraint_lower = np.concatenate(builder.lower) if builder.lower else np.zeros(0)
    constraint_upper = np.concatenate(builder.upper) if builder.upper else np.zeros(0)
    return Transcription(problem, method, mesh, grid, is_mesh_point, w, objective, constraints,
                         goal_vector, lower, upper, constraint_lower, constraint_upper,
                         tuple(builder.blocks), quadrature, expand_functions, parallelization)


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
