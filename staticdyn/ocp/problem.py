"""An optimal-control problem as data: variables, dynamics, constraints, goals, initial guess.

The problem is declared here and solved elsewhere (:func:`staticdyn.ocp.transcribe` turns
it into a nonlinear program by direct collocation, :func:`staticdyn.ocp.solve` hands that
to IPOPT). Nothing in this module knows about muscles or gait.

Conventions shared by every function in a problem (all are :class:`casadi.Function`):

- ``x`` (n_states,), ``u`` (n_controls,), ``p`` (n_parameters,), ``t`` scalar (s), all
  column vectors in physical units (the transcription undoes its own variable scaling before
  calling them);
- ``dynamics (x, u, p, t) -> xdot (n_states,)`` is an explicit ODE. Implicit formulations put
  the derivatives (accelerations, tendon-force derivatives) among the controls, name them in
  :attr:`OptimalControlProblem.derivative_controls`, and state the algebraic residuals
  (e.g. inverse dynamics minus muscle moments) as :class:`PathConstraint` s;
- endpoint functions take ``(x0, xf, p, t0, tf)``; endpoint constraints also take the
  controls ``(x0, xf, u0, uf, p, t0, tf)``.

A function whose ``p`` input has no elements may be used in a problem with parameters; it is
called with an empty ``p`` (so helpers such as :func:`symmetry_constraint` need not know the
parameters). One whose ``p`` has k < n_parameters elements is called with the first k
parameters (so a model's design parameters, first in ``p``, reach the model functions, and a
problem may append its own parameters after them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi
import numpy as np

from staticdyn.errors import DataError

__all__ = [
    "Variable",
    "PathConstraint",
    "EndpointFunction",
    "IntegralGoal",
    "EndpointGoal",
    "EndpointConstraint",
    "Guess",
    "OptimalControlProblem",
    "duration",
    "displacement",
    "symmetry_constraint",
]


def _bound(value: float | None, default: float) -> float:
    return default if value is None else float(value)


@dataclass(frozen=True)
class Variable:
    """A state, control or static parameter: name, bounds and scale.

    Attributes
    ----------
    name : unique among the problem's states, controls or parameters.
    lower, upper : bounds over the whole time range (physical units; ±inf for none).
    initial_lower, initial_upper : bounds at the initial time; default to ``lower``/``upper``.
        They are intersected with ``lower``/``upper``.
    final_lower, final_upper : bounds at the final time, likewise.
    scale : positive; the decision variable is ``value / scale``, so pick the magnitude the
        variable takes (e.g. 1000 for a force in N). The dynamics defects of a state are
        divided by its scale too. Parameters are scaled the same way.
    """

    name: str
    lower: float = -math.inf
    upper: float = math.inf
    initial_lower: float | None = None
    initial_upper: float | None = None
    final_lower: float | None = None
    final_upper: float | None = None
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"variable name {self.name!r} must be a non-empty string")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"variable {self.name!r}: scale {self.scale} must be finite and > 0")
        for label, (low, high) in (("bounds", (self.lower, self.upper)),
                                   ("initial bounds", self.initial_bounds),
                                   ("final bounds", self.final_bounds)):
            if math.isnan(low) or math.isnan(high) or low > high:
                raise ValueError(f"variable {self.name!r}: {label} [{low}, {high}] are empty "
                                 "(initial/final bounds are intersected with the bounds)")

    @property
    def bounds(self) -> tuple[float, float]:
        """(lower, upper) over the whole time range."""
        return float(self.lower), float(self.upper)

    @property
    def initial_bounds(self) -> tuple[float, float]:
        """(lower, upper) at the initial time, intersected with :attr:`bounds`."""
        return (max(float(self.lower), _bound(self.initial_lower, -math.inf)),
                min(float(self.upper), _bound(self.initial_upper, math.inf)))

    @property
    def final_bounds(self) -> tuple[float, float]:
        """(lower, upper) at the final time, intersected with :attr:`bounds`."""
        return (max(float(self.lower), _bound(self.final_lower, -math.inf)),
                min(float(self.upper), _bound(self.final_upper, math.inf)))


def _check_function(function: object, owner: str, input_sizes: Sequence[tuple[str, int]],
                    output_size: int | None = None) -> None:
    """Raise ValueError unless ``function`` is a casadi.Function with these input sizes."""
    if not isinstance(function, casadi.Function):
        raise ValueError(f"{owner}: expected a casadi.Function, got {type(function).__name__}")
    if function.n_in() != len(input_sizes):
        names = ", ".join(name for name, _ in input_sizes)
        raise ValueError(f"{owner}: function {function.name()!r} takes {function.n_in()} "
                         f"inputs, expected {len(input_sizes)} ({names})")
    for index, (name, size) in enumerate(input_sizes):
        actual = function.numel_in(index)
        if actual != size and not (name == "p" and actual < size):
            raise ValueError(f"{owner}: input {index} ({name}) of {function.name()!r} has "
                             f"{actual} elements, expected {size}")
        if function.size2_in(index) > 1:
            raise ValueError(f"{owner}: input {index} ({name}) of {function.name()!r} must be "
                             f"a column vector, it is {function.size_in(index)}")
    if function.n_out() < 1:
        raise ValueError(f"{owner}: function {function.name()!r} has no output")
    if output_size is not None and function.numel_out(0) != output_size:
        raise ValueError(f"{owner}: output of {function.name()!r} has "
                         f"{function.numel_out(0)} elements, expected {output_size}")


def _broadcast_bounds(owner: str, value: float | Sequence[float], size: int) -> tuple[float, ...]:
    array = np.broadcast_to(np.asarray(value, dtype=float), (size,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{owner}: bounds have {array.size} elements, expected {size}")
    return tuple(float(v) for v in array)


@dataclass(frozen=True)
class _BoundedFunction:
    """Shared fields of path and endpoint constraints: g(...) within [lower, upper]."""

    name: str
    function: casadi.Function
    lower: float | Sequence[float] = 0.0
    upper: float | Sequence[float] = 0.0
    labels: Sequence[str] | None = None
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.function, casadi.Function):
            raise ValueError(f"constraint {self.name!r}: function must be a casadi.Function")
        size = self.function.numel_out(0)
        lower = _broadcast_bounds(f"constraint {self.name!r}", self.lower, size)
        upper = _broadcast_bounds(f"constraint {self.name!r}", self.upper, size)
        if any(low > high for low, high in zip(lower, upper, strict=True)):
            raise ValueError(f"constraint {self.name!r}: a lower bound exceeds its upper bound")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        labels = tuple(self.labels) if self.labels is not None else \
            tuple(str(index) for index in range(size))
        if len(labels) != size:
            raise ValueError(f"constraint {self.name!r}: {len(labels)} labels for {size} outputs")
        object.__setattr__(self, "labels", labels)
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"constraint {self.name!r}: scale must be finite and > 0")

    @property
    def size(self) -> int:
        """Number of scalar constraints per evaluation."""
        return int(self.function.numel_out(0))


#: Fractions of the duration within which a grid point still counts as inside a
#: :attr:`PathConstraint.window` (the grid's fractions are k/N up to rounding).
WINDOW_TOLERANCE = 1e-9


@dataclass(frozen=True)
class PathConstraint(_BoundedFunction):
    """``lower <= function(x, u, p, t) <= upper`` at every grid point of the transcription, or
    at those inside its ``window``.

    Attributes
    ----------
    function : (x, u, p, t) -> g (n_g,).
    lower, upper : scalar or (n_g,); equal for an equality (default 0, i.e. a residual).
    labels : (n_g,) names of the components, used in diagnostics (default "0", "1", ...).
    scale : g is divided by it (and so are the bounds); the magnitude g takes.
    window : None (every grid point), or (start, end) fractions of the duration, 0 ≤ start ≤
        end ≤ 1: the constraint holds at the grid points inside, ends included (to
        :data:`WINDOW_TOLERANCE`), and nowhere else — a phase of a motion (a foot flat on the
        floor in single support only). Put the window's ends on mesh points (a fraction k/N of
        an N-interval mesh) so that each phase owns whole intervals; a window holding no grid
        point is refused when the problem is transcribed.
    mesh_points_only : enforce it at the mesh points only, not at the scheme's interior
        points (Hermite–Simpson midpoints, Radau collocation points): a holonomic constraint
        on the coordinates (a foot pinned to the floor) imposed at every grid point of a scheme
        whose controls are interpolated within an interval asks more of each interval than
        its controls can give (locking).
    """

    window: tuple[float, float] | None = None
    mesh_points_only: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.window is None:
            return
        try:
            start, end = (float(value) for value in self.window)
        except (TypeError, ValueError):
            raise ValueError(f"constraint {self.name!r}: window must be (start, end) fractions "
                             f"of the duration, got {self.window!r}") from None
        if not (0.0 <= start <= end <= 1.0):
            raise ValueError(f"constraint {self.name!r}: window ({start}, {end}) must satisfy "
                             "0 <= start <= end <= 1 (fractions of the duration)")
        object.__setattr__(self, "window", (start, end))

    def grid_columns(self, grid: np.ndarray, is_mesh_point: np.ndarray | None = None) -> slice:
        """The grid points (``grid``: fractions of the duration, increasing; ``is_mesh_point``
        which of them are mesh points, needed with :attr:`mesh_points_only`) the constraint
        holds at, as a slice of the grid's indices.

        Raises
        ------
        ValueError
            If the window holds no grid point.
        """
        grid = np.asarray(grid, dtype=float)
        selected = np.ones(grid.size, dtype=bool)
        if self.mesh_points_only:
            if is_mesh_point is None:
                raise ValueError(f"constraint {self.name!r}: mesh_points_only needs the mesh "
                                 "points of the grid")
            selected &= np.asarray(is_mesh_point, dtype=bool)
        if self.window is not None:
            start, end = self.window
            selected &= (grid >= start - WINDOW_TOLERANCE) & (grid <= end + WINDOW_TOLERANCE)
        inside = np.flatnonzero(selected)
        if inside.size == 0:
            raise ValueError(f"constraint {self.name!r}: window {self.window} holds no grid "
                             "point of the transcription")
        step = int(inside[1] - inside[0]) if inside.size > 1 else 1
        if np.any(np.diff(inside) != step):  # the mesh points of a scheme are equally spaced
            raise ValueError(f"constraint {self.name!r}: its grid points are not equally "
                             "spaced in the grid")
        return slice(int(inside[0]), int(inside[-1]) + 1, step)


@dataclass(frozen=True)
class EndpointConstraint(_BoundedFunction):
    """``lower <= function(x0, xf, u0, uf, p, t0, tf) <= upper``, once per problem.

    Same attributes as :class:`PathConstraint`; see :func:`symmetry_constraint`.
    """


@dataclass(frozen=True)
class EndpointFunction:
    """A scalar of the endpoints, ``function(x0, xf, p, t0, tf)``, e.g. a duration or a
    displacement to divide an integral by (see :func:`duration`, :func:`displacement`)."""

    name: str
    function: casadi.Function


@dataclass(frozen=True)
class IntegralGoal:
    """``weight * ∫ integrand(x, u, p, t) dt / divide_by`` by the scheme's own quadrature.

    Attributes
    ----------
    integrand : (x, u, p, t) -> scalar.
    weight : multiplies the term in the objective.
    divide_by : optional endpoint function (e.g. :func:`displacement` for "per distance",
        :func:`duration` for a time average) or a positive constant.
    """

    name: str
    integrand: casadi.Function
    weight: float = 1.0
    divide_by: EndpointFunction | float | None = None


@dataclass(frozen=True)
class EndpointGoal:
    """``weight * function(x0, xf, p, t0, tf)``, e.g. the final time for minimum time."""

    name: str
    function: casadi.Function
    weight: float = 1.0


@dataclass(frozen=True, eq=False)
class Guess:
    """An initial trajectory, interpolated (linearly, in normalized time) onto the grid.

    Attributes
    ----------
    time : (n_times,) s, strictly increasing; its span is the guess of the duration.
    states : (n_times, n_states) physical units.
    controls : (n_times, n_controls).
    parameters : (n_parameters,) or None (then the default guess).
    state_names, control_names, parameter_names : when given, columns are matched to the
        problem's variables by name (unknown names are ignored, missing variables get the
        default guess); when None the columns must be in the problem's order.
    """

    time: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    parameters: np.ndarray | None = None
    state_names: tuple[str, ...] | None = None
    control_names: tuple[str, ...] | None = None
    parameter_names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=float).reshape(-1)
        if time.size < 2 or np.any(np.diff(time) <= 0) or not np.all(np.isfinite(time)):
            raise DataError("guess: time must hold >= 2 finite, strictly increasing values")
        object.__setattr__(self, "time", time)
        for attribute, names in (("states", "state_names"), ("controls", "control_names")):
            array = np.asarray(getattr(self, attribute), dtype=float)
            if array.ndim == 1 and array.size == 0:
                array = array.reshape(time.size, 0)
            if array.ndim != 2 or array.shape[0] != time.size:
                raise DataError(f"guess: {attribute} must be (n_times={time.size}, n), got "
                                 f"{array.shape}")
            if not np.all(np.isfinite(array)):
                row, column = map(int, np.argwhere(~np.isfinite(array))[0])
                labels = getattr(self, names)
                label = labels[column] if labels is not None and column < len(labels) else column
                raise DataError(f"guess: {attribute} hold NaN or infinite values (first: "
                                f"{label} at t = {time[row]:.6g} s)")
            object.__setattr__(self, attribute, array)
            label_values = getattr(self, names)
            if label_values is not None:
                if len(label_values) != array.shape[1]:
                    raise DataError(f"guess: {len(label_values)} {names} for "
                                     f"{array.shape[1]} columns")
                object.__setattr__(self, names, tuple(label_values))
        if self.parameters is not None:
            object.__setattr__(self, "parameters",
                               np.asarray(self.parameters, dtype=float).reshape(-1))
            if self.parameter_names is not None:
                object.__setattr__(self, "parameter_names", tuple(self.parameter_names))

    def perturbed(self, relative: float, seed: int = 0) -> Guess:
        """This guess with every state, control and parameter value multiplied by
        (1 + relative · ε), ε standard normal (seeded): a rounding-level perturbation for
        robustness checks (``benchmarks/rounding_robustness.py``)."""
        rng = np.random.default_rng(seed)

        def scaled(array):
            return None if array is None else array * (1.0 + relative
                                                       * rng.standard_normal(array.shape))

        return Guess(self.time, scaled(self.states), scaled(self.controls),
                     scaled(self.parameters), self.state_names, self.control_names,
                     self.parameter_names)


@dataclass(frozen=True, eq=False)
class OptimalControlProblem:
    """What to solve: variables, dynamics, constraints, composable goals, time range, guess.

    Attributes
    ----------
    name : used in logs and output files.
    states, controls, parameters : sequences of :class:`Variable` (n_states >= 1).
    dynamics : casadi.Function (x, u, p, t) -> xdot (n_states,).
    path_constraints : :class:`PathConstraint` s, enforced at every grid point (or within
        their windows).
    goals : :class:`IntegralGoal` / :class:`EndpointGoal` s; the objective is their sum.
    endpoint_constraints : :class:`EndpointConstraint` s.
    initial_time : s, fixed.
    final_time : s, fixed (a number) or free within ``(lower, upper)``.
    guess : initial trajectory, or None for the default (midpoints of the bounds, linear from
        the initial-bound midpoint to the final-bound midpoint).
    derivative_controls : names of controls that stand for time derivatives in an implicit
        formulation (accelerations, tendon-force derivatives). Hermite–Simpson leaves their
        midpoint values free (like Moco's derivative variables) instead of interpolating them,
        and Radau-3 leaves their value at the initial time to the path constraints instead of
        extrapolating it from the first interval.
    dynamics_jacobian : optional casadi.Function (x, u, p, t) -> ∂xdot/∂[x; u; p; t]
        (n_states, n_states + n_controls + n_parameters + 1), used by the transcription's
        derivatives instead of AD of ``dynamics`` when the problem knows a cheaper form (e.g.
        implicit differentiation of forward dynamics); it must equal AD's values. SX functions
        only (an MX dynamics is differentiated by AD). Without a parameter input, its
        parameter columns are zero (the dynamics must not take parameters then).
    """

    name: str
    states: Sequence[Variable]
    controls: Sequence[Variable]
    parameters: Sequence[Variable]
    dynamics: casadi.Function
    path_constraints: Sequence[PathConstraint] = ()
    goals: Sequence[IntegralGoal | EndpointGoal] = ()
    endpoint_constraints: Sequence[EndpointConstraint] = ()
    initial_time: float = 0.0
    final_time: float | tuple[float, float] = 1.0
    guess: Guess | None = None
    derivative_controls: Sequence[str] = field(default=())
    dynamics_jacobian: casadi.Function | None = None

    def __post_init__(self) -> None:
        for attribute in ("states", "controls", "parameters", "path_constraints", "goals",
                          "endpoint_constraints", "derivative_controls"):
            object.__setattr__(self, attribute, tuple(getattr(self, attribute)))
        if not self.states:
            raise ValueError(f"problem {self.name!r}: at least one state is required")
        for kind in ("states", "controls", "parameters"):
            names = [variable.name for variable in getattr(self, kind)]
            repeated = sorted({name for name in names if names.count(name) > 1})
            if repeated:
                raise ValueError(f"problem {self.name!r}: repeated {kind} {repeated}")
        unknown = set(self.derivative_controls) - set(self.control_names)
        if unknown:
            raise ValueError(f"problem {self.name!r}: derivative_controls {sorted(unknown)} "
                             "are not controls")
        lower, upper = self.final_time_bounds
        if not (math.isfinite(lower) and math.isfinite(upper)) or lower > upper \
                or lower <= self.initial_time:
            raise ValueError(f"problem {self.name!r}: final time bounds [{lower}, {upper}] "
                             f"must be finite, ordered and after the initial time "
                             f"{self.initial_time}")
        self._check_functions()

    def _check_functions(self) -> None:
        n_x, n_u, n_p = self.n_states, self.n_controls, self.n_parameters
        node_inputs = [("x", n_x), ("u", n_u), ("p", n_p), ("t", 1)]
        endpoint_inputs = [("x0", n_x), ("xf", n_x), ("p", n_p), ("t0", 1), ("tf", 1)]
        owner = f"problem {self.name!r}"
        _check_function(self.dynamics, f"{owner}, dynamics", node_inputs, n_x)
        if self.dynamics_jacobian is not None:
            jacobian = self.dynamics_jacobian
            _check_function(jacobian, f"{owner}, dynamics_jacobian", node_inputs)
            if jacobian.numel_in(2) < self.dynamics.numel_in(2):
                raise ValueError(f"{owner}: dynamics_jacobian takes no parameters but the "
                                 "dynamics do; it must differentiate with respect to them")
            expected = (n_x, n_x + n_u + jacobian.numel_in(2) + 1)
            if tuple(jacobian.size_out(0)) != expected:
                raise ValueError(f"{owner}: dynamics_jacobian output is "
                                 f"{jacobian.size_out(0)}, expected {expected} "
                                 "(d xdot / d [x; u; p; t])")
        names: list[str] = []
        for constraint in self.path_constraints:
            _check_function(constraint.function, f"{owner}, path constraint "
                            f"{constraint.name!r}", node_inputs)
            names.append(constraint.name)
        for constraint in self.endpoint_constraints:
            _check_function(constraint.function, f"{owner}, endpoint constraint "
                            f"{constraint.name!r}",
                            [("x0", n_x), ("xf", n_x), ("u0", n_u), ("uf", n_u), ("p", n_p),
                             ("t0", 1), ("tf", 1)])
            names.append(constraint.name)
        goal_names: list[str] = []
        for goal in self.goals:
            if isinstance(goal, IntegralGoal):
                _check_function(goal.integrand, f"{owner}, goal {goal.name!r}", node_inputs, 1)
                if isinstance(goal.divide_by, EndpointFunction):
                    _check_function(goal.divide_by.function, f"{owner}, goal {goal.name!r} "
                                    f"divide_by {goal.divide_by.name!r}", endpoint_inputs, 1)
                elif goal.divide_by is not None and not float(goal.divide_by) > 0:
                    raise ValueError(f"{owner}, goal {goal.name!r}: divide_by must be > 0")
            elif isinstance(goal, EndpointGoal):
                _check_function(goal.function, f"{owner}, goal {goal.name!r}",
                                endpoint_inputs, 1)
            else:
                raise ValueError(f"{owner}: goal {goal!r} is neither an IntegralGoal nor an "
                                 "EndpointGoal")
            goal_names.append(goal.name)
        for kind, values in (("constraint", names), ("goal", goal_names)):
            repeated = sorted({name for name in values if values.count(name) > 1})
            if repeated:
                raise ValueError(f"{owner}: repeated {kind} names {repeated}")

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_controls(self) -> int:
        return len(self.controls)

    @property
    def n_parameters(self) -> int:
        return len(self.parameters)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(variable.name for variable in self.states)

    @property
    def control_names(self) -> tuple[str, ...]:
        return tuple(variable.name for variable in self.controls)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(variable.name for variable in self.parameters)

    @property
    def free_final_time(self) -> bool:
        """True when the final time is a decision variable."""
        return np.ndim(self.final_time) != 0

    @property
    def final_time_bounds(self) -> tuple[float, float]:
        """(lower, upper) of the final time, s (equal when fixed)."""
        if np.ndim(self.final_time) == 0:
            return float(self.final_time), float(self.final_time)
        lower, upper = self.final_time
        return float(lower), float(upper)


# --------------------------------------------------------------------------------------------
# helpers building endpoint functions
# --------------------------------------------------------------------------------------------


def _endpoint_symbols(n_states: int) -> list[casadi.SX]:
    return [casadi.SX.sym("x0", n_states), casadi.SX.sym("xf", n_states), casadi.SX.sym("p", 0),
            casadi.SX.sym("t0"), casadi.SX.sym("tf")]


def _state_index(states: Sequence[Variable], state: int | str) -> int:
    if isinstance(state, str):
        names = [variable.name for variable in states]
        if state not in names:
            raise ValueError(f"unknown state {state!r}; states are {names}")
        return names.index(state)
    if not 0 <= int(state) < len(states):
        raise ValueError(f"state index {state} out of range for {len(states)} states")
    return int(state)


def duration(states: Sequence[Variable]) -> EndpointFunction:
    """The endpoint function ``tf - t0`` (s) for a problem with these states."""
    x0, xf, p, t0, tf = _endpoint_symbols(len(states))
    return EndpointFunction("duration", casadi.Function("duration", [x0, xf, p, t0, tf],
                                                        [tf - t0]))


def displacement(states: Sequence[Variable], state: int | str) -> EndpointFunction:
    """The endpoint function ``xf[state] - x0[state]`` (e.g. distance walked, m)."""
    index = _state_index(states, state)
    name = f"displacement_{states[index].name}"
    x0, xf, p, t0, tf = _endpoint_symbols(len(states))
    return EndpointFunction(name, casadi.Function(name, [x0, xf, p, t0, tf],
                                                  [xf[index] - x0[index]]))


def symmetry_constraint(states: Sequence[Variable], controls: Sequence[Variable],
                        pairs_x: Sequence[tuple[int | str, int | str, float]],
                        pairs_u: Sequence[tuple[int | str, int | str, float]] = (),
                        name: str = "symmetry") -> EndpointConstraint:
    """Equalities ``x_f[i] = sign * x_0[j]`` and ``u_f[i] = sign * u_0[j]``.

    Parameters
    ----------
    states, controls : the problem's variables (only their number and names are used).
    pairs_x : (i, j, sign) triples; i, j are indices or names of states, sign is ±1 (a
        periodic state is (i, i, 1); a left/right swap for a half gait cycle is (r, l, 1) and
        (l, r, 1); a pelvis list or rotation is (i, i, -1)).
    pairs_u : the same for controls.
    name : of the constraint; its labels read ``"x_f[hip_r] = +x_0[hip_l]"``.

    Returns
    -------
    EndpointConstraint
        Residuals ``x_f[i] - sign * x_0[j]`` (then the controls), bounds 0.
    """
    n_x, n_u = len(states), len(controls)
    x0, xf = casadi.SX.sym("x0", n_x), casadi.SX.sym("xf", n_x)
    u0, uf = casadi.SX.sym("u0", n_u), casadi.SX.sym("uf", n_u)
    residuals, labels = [], []
    for kind, pairs, variables, start, end in (("x", pairs_x, states, x0, xf),
                                               ("u", pairs_u, controls, u0, uf)):
        for i, j, sign in pairs:
            index_final = _state_index(variables, i)
            index_initial = _state_index(variables, j)
            residuals.append(end[index_final] - float(sign) * start[index_initial])
            labels.append(f"{kind}_f[{variables[index_final].name}] = "
                          f"{'+' if sign >= 0 else '-'}{kind}_0[{variables[index_initial].name}]")
    function = casadi.Function(name, [x0, xf, u0, uf, casadi.SX.sym("p", 0),
                                      casadi.SX.sym("t0"), casadi.SX.sym("tf")],
                               [casadi.vertcat(*residuals) if residuals else casadi.SX(0, 1)])
    return EndpointConstraint(name, function, 0.0, 0.0, labels=labels)

