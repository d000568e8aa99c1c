"""Dynamic optimization on prescribed kinematics as an optimal-control problem (De Groote et al.
2016's muscle redundancy solver; OpenSim Moco's ``MocoInverse``).

The kinematics are prescribed, so the skeletal dynamics drop out: at every collocation point
the muscle and reserve moments must equal the inverse-dynamics moments (A&P 2001 Eq. 13, as in
static optimization), while the muscles now have states:

- activation ``a`` (n_muscles), driven by the excitation ``e`` (a control; with
  ``excitation_smoothing`` a state whose rate is the control) through A&P 2001 Eq. 2
  (``activation="anderson_pandy"``) or De Groote 2016's tanh blend (``"de_groote"``);
  ``activation="none"`` makes the activation its own control (its rate ȧ is the control, free
  at every grid point, so each grid point is an independent static problem: the identity behind
  A&P 2001's finding);
- with ``muscles="flv-compliant"``, the normalized tendon force ``F̃_T`` (n_muscles) of De
  Groote 2016's implicit formulation: its derivative is a control and the fiber–tendon force
  balance (a f_L f_V + f_PE + β ṽ) cos α − F̃_T = 0 (De Groote 2016 Eq. 1, implicit, the fiber
  velocity from dF̃_T/dt) a path constraint.

What depends on time only (moment arms, path lengths and speeds, force per unit activation for
rigid tendons, reserve columns, joint moments) is computed once, numerically, at the grid points
by the static-optimization assembly (:func:`staticdyn.static.solve.assemble`: the same matrices
``A_k``, ``b_k`` static optimization solves), and enters the CasADi functions through a linear
interpolant of time whose breakpoints are the grid points, so it is exact there.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi
import numpy as np

from staticdyn.errors import DataError
from staticdyn.model.activation import (
    ANDERSON_PANDY_FALL_TIME_CONSTANT,
    ANDERSON_PANDY_RISE_TIME_CONSTANT,
    anderson_pandy_activation_rate,
    de_groote_activation_rate,
)
from staticdyn.model.model import Model
from staticdyn.ocp import (
    EndpointConstraint,
    IntegralGoal,
    OptimalControlProblem,
    PathConstraint,
    Variable,
)
from staticdyn.ocp.problem import Guess
from staticdyn.static.problem import FrameData, StaticProblem

SX = casadi.SX

ACTIVATION_DYNAMICS = ("anderson_pandy", "de_groote", "none")
CRITERIA = ("excitation", "activation")
MUSCLE_MODELS = ("ideal", "flv", "flv-compliant")
#: Scale of the normalized tendon force derivative (De Groote 2016 scale it by 10), 1/s.
TENDON_FORCE_DERIVATIVE_SCALE = 10.0
#: Bounds of the normalized tendon force derivative, 1/s.
TENDON_FORCE_DERIVATIVE_BOUND = 100.0
#: Scale of the activation rate when the activation is its own control (``"none"``), 1/s.
ACTIVATION_RATE_SCALE = 10.0
#: Scale of the excitation rate ė when the excitations are smoothed states, 1/s.
EXCITATION_RATE_SCALE = 10.0
#: λ of λ ∫ Σ ė² dt (s²) that ``dynamic_inverse`` puts on A&P 2001 Eq. 2's excitations by
#: default. With Eq. 2 the excitation is not determined by the activation criterion on a
#: collocation grid: the activations at the grid points pin only the sums of neighbouring
#: slopes (trapezoidal: ȧ_k + ȧ_(k+1) = 2 Δa/h), so the excitations can ring from point to
#: point at no cost; and u² is concave in ȧ where a > τ_rise/τ_fall (Eq. 2: ȧ ≈ u²/τ_rise for
#: large u), so an excitation criterion favours bursts. A small penalty on ė removes both
#: (measured on subject01 walk1: benchmarks/README.md).
DEFAULT_SMOOTHING = 1e-4


@dataclass(frozen=True)
class DynamicInverseProblem:
    """The formulation: muscle model, activation dynamics, criterion, reserves.

    Attributes
    ----------
    model : the model the formulation uses (for ``flv-compliant`` its muscles are
        DeGrooteFregly2016 muscles, :func:`staticdyn.model.preparation.degroote_muscles`).
    muscles : ``ideal`` (F = a F0), ``flv`` (rigid tendon, F = a F0 f_L f_V cos α, each
        muscle's own curves, as static optimization) or ``flv-compliant`` (De Groote 2016's
        implicit tendon dynamics).
    activation : ``anderson_pandy`` (A&P 2001 Eq. 2), ``de_groote`` (De Groote 2016) or
        ``none`` (activation as the control).
    criterion : ``excitation`` (∫ Σ e^p dt, MocoInverse's) or ``activation`` (∫ Σ a^p dt).
    exponent : p ≥ 1, also of the reserves' ∫ Σ c^p dt (as static optimization weights them).
    excitation_smoothing : λ ≥ 0, s²; > 0 makes the excitations states, their rates ė controls,
        and adds λ ∫ Σ ė² dt to the objective (see :data:`DEFAULT_SMOOTHING`).
    initial_activation_from_excitation : constrain a(t0) = e(t0) (Moco's
        ``MocoInitialActivationGoal``, which ``MocoInverse`` adds); otherwise the initial
        activation is free within its bounds.
    free_midpoint_excitations : Hermite–Simpson only: the excitations at the interval
        midpoints are free variables, as ``MocoInverse`` sets them
        (``interpolate_control_midpoints`` false); otherwise (default) they are the mean of the
        two mesh values.
    reserves : reserve/residual actuator specs (as :class:`StaticProblem`).
    activation_time_constants : (n_muscles,) rise (A&P) or activation (De Groote) time
        constants, s.
    deactivation_time_constants : (n_muscles,) fall / deactivation time constants, s.
    """

    model: Model
    muscles: str = "flv"
    activation: str = "anderson_pandy"
    criterion: str = "excitation"
    exponent: float = 2.0
    reserves: tuple = ()
    activation_time_constants: tuple[float, ...] = ()
    deactivation_time_constants: tuple[float, ...] = ()
    excitation_smoothing: float = 0.0
    initial_activation_from_excitation: bool = False
    free_midpoint_excitations: bool = False

    def __post_init__(self) -> None:
        for name, value, allowed in (("muscles", self.muscles, MUSCLE_MODELS),
                                     ("activation", self.activation, ACTIVATION_DYNAMICS),
                                     ("criterion", self.criterion, CRITERIA)):
            if value not in allowed:
                raise DataError(f"{name} must be one of {allowed}, got {value!r}")
        if not self.exponent >= 1:
            raise DataError(f"exponent must be ≥ 1, got {self.exponent}")
        if not self.excitation_smoothing >= 0:
            raise DataError(f"excitation_smoothing must be ≥ 0, got {self.excitation_smoothing}")
        n = self.model.n_muscles
        for name in ("activation_time_constants", "deactivation_time_constants"):
            values = tuple(float(v) for v in getattr(self, name))
            if self.activation != "none" and (len(values) != n or min(values, default=1) <= 0):
                raise DataError(f"{name}: {n} positive values needed, got {values}")
            object.__setattr__(self, name, values)
        if self.muscles == "flv-compliant":
            other = [m.name for m in self.model.muscles if m.kind != "DeGrooteFregly2016Muscle"]
            if other:
                raise DataError("flv-compliant dynamic inverse needs DeGrooteFregly2016 muscles "
                                f"(convert with degroote_muscles); not: {other[:3]}")

    @property
    def smoothed(self) -> bool:
        """True when the excitations are states with a penalized rate."""
        return self.excitation_smoothing > 0 and self.activation != "none"

    @property
    def compliant(self) -> bool:
        """True for De Groote 2016's tendon force states."""
        return self.muscles == "flv-compliant"

    @property
    def static_problem(self) -> StaticProblem:
        """The static-optimization problem with the same muscles (rigid-tendon FLV for the
        compliant case: its matrices give the moment arms and its solution the guess)."""
        return StaticProblem(self.model, muscles="flv" if self.compliant else self.muscles,
                             criterion="activation", exponent=self.exponent,
                             reserves=self.reserves)


def default_time_constants(model: Model, activation: str) -> tuple[np.ndarray, np.ndarray]:
    """Per-muscle time constants: A&P 2001 Eq. 2's 22 ms / 200 ms for ``anderson_pandy``, each
    muscle's own ``activation_time_constant`` / ``deactivation_time_constant`` for
    ``de_groote`` (as Moco), none for ``none``."""
    n = model.n_muscles
    if activation == "anderson_pandy":
        return (np.full(n, ANDERSON_PANDY_RISE_TIME_CONSTANT),
                np.full(n, ANDERSON_PANDY_FALL_TIME_CONSTANT))
    if activation == "de_groote":
        from staticdyn.model.preparation import activation_time_constants

        return activation_time_constants(model)
    return np.zeros(0), np.zeros(0)


@dataclass(frozen=True)
class NodeData:
    """What the prescribed motion fixes at every grid point, for the CasADi functions.

    Attributes
    ----------
    time : (n_grid,) s.
    frames : the static-optimization matrices at the grid points.
    pattern : (n_coordinates, n_variables) bool, the union over the grid of the nonzeros of
        ``A_k`` (rigid) or of [R_k F0, B_k] (compliant).
    values : (n_grid, n_data) the interpolated data: nonzeros of the pattern, then b_k
        (rigid: T − R p; compliant: T), then (compliant) path lengths (m) and speeds (m/s).
    functions : the (moment, equilibrium) functions of :func:`node_functions` once built.
    """

    time: np.ndarray
    frames: FrameData
    pattern: np.ndarray
    values: np.ndarray
    functions: list = field(default_factory=list, repr=False, compare=False)


def along_tendon(problem: DynamicInverseProblem, frames: FrameData) -> FrameData:
    """``frames`` with the rigid-tendon force per unit activation of every muscle along the
    tendon, F0 f_L f_V cos α. Static optimization takes OpenSim's
    ``calcInextensibleTendonActiveFiberForce``, which for DeGrooteFregly2016 muscles is along
    the fiber (no cos α); the muscle's force on the skeleton, which the dynamic problem needs,
    is along the tendon, as Moco's ``MocoInverse`` computes it."""
    if problem.muscles != "flv":
        return frames
    degroote = np.array([m.kind == "DeGrooteFregly2016Muscle" for m in problem.model.muscles])
    if not degroote.any():
        return frames
    factor = np.where(degroote, frames.extras["cos_pennation"], 1.0)
    return replace(frames, force_per_activation=frames.force_per_activation * factor)


def node_data(problem: DynamicInverseProblem, frames: FrameData) -> NodeData:
    """Gather the grid-point data of ``frames`` (assembled at the grid) for ``problem``."""
    if problem.compliant:
        f0 = np.array([m.max_isometric_force for m in problem.model.muscles])
        matrices = np.concatenate([frames.moment_arms * f0, frames.reserve_columns], axis=2)
        rhs = frames.target
        extra = [frames.extras["muscle_tendon_length"], frames.extras["lengthening_speed"]]
    else:
        matrices = frames.constraint_matrices()
        rhs = frames.right_hand_sides()
        extra = []
    pattern = np.any(np.abs(matrices) > 0.0, axis=0)
    rows, columns = _column_major(pattern)
    values = np.hstack([matrices[:, rows, columns], rhs, *extra])
    return NodeData(frames.time, frames, pattern, values)


def _column_major(pattern: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the nonzeros of ``pattern`` in CasADi's (column-major) order."""
    columns, rows = np.nonzero(pattern.T)
    return rows, columns


def _interpolant(time: np.ndarray, values: np.ndarray) -> casadi.Function:
    from staticdyn.gait.elements import dense_interpolant

    if time.size == 1:
        raise DataError("dynamic inverse: at least one mesh interval is needed")
    return dense_interpolant("prescribed_motion", time, values)


def _symbols(n_x: int, n_u: int):
    return (SX.sym("x", n_x), SX.sym("u", n_u), SX.sym("p", 0), SX.sym("t"))


@dataclass(frozen=True)
class Layout:
    """Where each quantity sits in the state and control vectors.

    States: activations, (normalized tendon forces,) (excitations, when they are smoothed).
    Controls: excitations, their rates (smoothed) or activation rates (``activation="none"``);
    (normalized tendon force derivatives;) reserve controls.
    """

    n_muscles: int
    n_reserves: int
    compliant: bool
    smoothed: bool = False

    @property
    def n_states(self) -> int:
        return self.n_muscles * (1 + int(self.compliant) + int(self.smoothed))

    @property
    def n_controls(self) -> int:
        return self.n_muscles * (1 + int(self.compliant)) + self.n_reserves

    def split(self, x, u) -> dict:
        """``activation``, ``tendon_force`` (or None), ``excitation`` (state or control),
        ``drive`` (the first control block: excitation, its rate, or the activation rate),
        ``tendon_force_derivative`` (or None), ``reserves``."""
        m = self.n_muscles
        states = iter(range(0, x.numel(), m))
        activation = x[next(states):][:m]
        tendon_force = x[next(states):][:m] if self.compliant else None
        drive = u[:m]
        excitation = x[next(states):][:m] if self.smoothed else drive
        return {"activation": activation, "tendon_force": tendon_force,
                "excitation": excitation, "drive": drive,
                "tendon_force_derivative": u[m:2 * m] if self.compliant else None,
                "reserves": u[u.numel() - self.n_reserves:] if self.n_reserves else SX(0, 1)}


def layout_of(problem: DynamicInverseProblem) -> Layout:
    """The state/control layout of ``problem``."""
    return Layout(problem.model.n_muscles, len(problem.reserves), problem.compliant,
                  problem.smoothed)


def node_functions(problem: DynamicInverseProblem, data: NodeData
                   ) -> tuple[casadi.Function, casadi.Function | None]:
    """SX functions of (x, u, d) at one node, d the node data (n_data,): the moment residual
    Σ muscle + reserve moments − T (n_coordinates,) N m or N, and (compliant) the fiber–tendon
    equilibrium residual (n_muscles,); built once per ``data``."""
    if data.functions:
        return tuple(data.functions)
    model = problem.model
    m, r = model.n_muscles, len(problem.reserves)
    layout = layout_of(problem)
    x, u, _, _ = _symbols(layout.n_states, layout.n_controls)
    d = SX.sym("d", data.values.shape[1])
    rows, columns = _column_major(data.pattern)
    n_c = data.pattern.shape[0]
    nnz = rows.size
    matrix = SX(casadi.Sparsity.triplet(n_c, m + r, rows.tolist(), columns.tolist()),
                d[:nnz])
    rhs = d[nnz:nnz + n_c]
    parts = layout.split(x, u)
    activation, tendon_force = parts["activation"], parts["tendon_force"]
    derivative, reserves = parts["tendon_force_derivative"], parts["reserves"]
    if problem.compliant:
        # Σ_m r_jm F0_m F̃_T,m + Σ_r b_jr c_r = T_j (A&P 2001 Eq. 13 with tendon forces)
        moments = casadi.mtimes(matrix, casadi.vertcat(tendon_force, reserves)) - rhs
        equilibrium = _equilibrium(problem, activation, tendon_force, derivative,
                                   d[nnz + n_c:nnz + n_c + m], d[nnz + n_c + m:])
        balance = casadi.Function("fiber_tendon_equilibrium", [x, u, d], [equilibrium])
    else:
        # A_k [a; c] = b_k, the static-optimization constraint (A&P 2001 Eq. 13)
        moments = casadi.mtimes(matrix, casadi.vertcat(activation, reserves)) - rhs
        balance = None
    functions = (casadi.Function("moment_residual", [x, u, d], [moments]), balance)
    data.functions[:] = functions
    return functions


def _equilibrium(problem: DynamicInverseProblem, activation, tendon_force, derivative,
                 length, speed) -> casadi.SX:
    """De Groote 2016's implicit fiber–tendon force balance per muscle, in units of F0."""
    from staticdyn.gait.musculoskeletal import compliant_fiber_state
    from staticdyn.model.muscles import muscle_model, parameters_from_opensim

    residuals = []
    for i, muscle in enumerate(problem.model.muscles):
        parameters = parameters_from_opensim(muscle.kind, muscle.parameters)
        impl = muscle_model(parameters)
        lm, vm, cos_alpha = compliant_fiber_state(parameters, length[i], speed[i],
                                                  tendon_force[i], derivative[i])
        fl = impl.active_force_length_multiplier(parameters, lm)
        fv = impl.force_velocity_multiplier(parameters, vm, activation[i])
        passive = (impl.passive_force_length_multiplier(parameters, lm)
                   + impl._damping(parameters) * vm)
        # De Groote 2016 Eq. 1 (implicit): (a f_L f_V + f_PE + β ṽ) cos α − F̃_T = 0
        residuals.append((activation[i] * fl * fv + passive) * cos_alpha - tendon_force[i])
    return casadi.vertcat(*residuals)


def _over_time(core: casadi.Function, interpolant: casadi.Function, n_x: int,
               n_u: int) -> casadi.Function:
    """(x, u, p, t) → core(x, u, d(t)), the node data looked up by time."""
    x, u = casadi.MX.sym("x", n_x), casadi.MX.sym("u", n_u)
    p, t = casadi.MX.sym("p", 0), casadi.MX.sym("t")
    return casadi.Function(core.name(), [x, u, p, t], [core(x, u, interpolant(t))])


def _activation_rates(problem: DynamicInverseProblem, drive, activation) -> casadi.SX:
    if problem.activation == "none":
        return drive  # the control is ȧ itself
    rate = (anderson_pandy_activation_rate if problem.activation == "anderson_pandy"
            else de_groote_activation_rate)
    return casadi.vertcat(*[
        rate(drive[i], activation[i], problem.activation_time_constants[i],
             problem.deactivation_time_constants[i])  # A&P 2001 Eq. 2 / De Groote 2016
        for i in range(problem.model.n_muscles)])


def _power(values, exponent: float):
    if exponent == 2:
        return casadi.sumsqr(values)
    return casadi.sum1(casadi.power(casadi.sqrt(values**2 + 1e-12), exponent))


def optimal_control_problem(problem: DynamicInverseProblem, data: NodeData,
                            guess: Guess | None = None,
                            reserve_scales: np.ndarray | None = None) -> OptimalControlProblem:
    """The :class:`OptimalControlProblem` of ``problem`` on the grid of ``data``.

    States: activations (then normalized tendon forces); controls: excitations (or activation
    rates for ``activation="none"``), (normalized tendon force derivatives,) reserve controls.
    Path constraints: the moment balance at every grid point (and the fiber–tendon
    equilibrium). Goals: ∫ Σ e^p (or a^p) dt and ∫ Σ c^p dt.
    """
    model = problem.model
    r = len(problem.reserves)
    layout = layout_of(problem)
    names = model.muscle_names
    lower = [mu.min_control for mu in model.muscles]
    upper = [mu.max_control for mu in model.muscles]
    states = [Variable(f"{n}/activation", lo, hi) for n, lo, hi in zip(names, lower, upper,
                                                                       strict=True)]
    excitations = [Variable(f"{n}/excitation", lo, hi) for n, lo, hi in zip(names, lower, upper,
                                                                            strict=True)]
    if problem.activation == "none":
        controls = [Variable(f"{n}/activation_rate", scale=ACTIVATION_RATE_SCALE) for n in names]
    elif problem.smoothed:
        controls = [Variable(f"{n}/excitation_rate", scale=EXCITATION_RATE_SCALE)
                    for n in names]
    else:
        controls = excitations
    if problem.compliant:
        states += [Variable(f"{n}/normalized_tendon_force", 0.0, 5.0) for n in names]
        controls += [Variable(f"{n}/normalized_tendon_force_derivative",
                              -TENDON_FORCE_DERIVATIVE_BOUND, TENDON_FORCE_DERIVATIVE_BOUND,
                              scale=TENDON_FORCE_DERIVATIVE_SCALE) for n in names]
    if problem.smoothed:
        states += excitations
    scales = np.ones(r) if reserve_scales is None else np.asarray(reserve_scales, dtype=float)
    for reserve, scale in zip(problem.reserves, scales, strict=True):
        controls.append(Variable(reserve.name, reserve.min_control, reserve.max_control,
                                 scale=float(max(scale, 1.0))))
    reserve_names = {reserve.name for reserve in problem.reserves}
    x, u, p, t = _symbols(layout.n_states, layout.n_controls)
    parts = layout.split(x, u)
    activation, reserves = parts["activation"], parts["reserves"]
    drive = parts["activation"] if problem.activation == "none" else parts["excitation"]
    rates = (parts["drive"] if problem.activation == "none"
             else _activation_rates(problem, parts["excitation"], activation))
    xdot = [rates]
    if problem.compliant:
        xdot.append(parts["tendon_force_derivative"])
    if problem.smoothed:
        xdot.append(parts["drive"])  # ė, the control
    dynamics = casadi.Function("muscle_dynamics", [x, u, p, t], [casadi.vertcat(*xdot)])
    interpolant = _interpolant(data.time, data.values)
    moments, balance = node_functions(problem, data)
    coordinate_labels = list(model.coordinate_names)
    path = [PathConstraint("moments", _over_time(moments, interpolant, layout.n_states,
                                                 layout.n_controls),
                           labels=coordinate_labels)]
    if balance is not None:
        path.append(PathConstraint("tendon_equilibrium",
                                   _over_time(balance, interpolant, layout.n_states,
                                              layout.n_controls),
                                   labels=[f"equilibrium {n}" for n in names]))
    effort = activation if problem.criterion == "activation" else drive
    goals = [IntegralGoal(f"muscle_{problem.criterion}",
                          casadi.Function("muscle_effort", [x, u, p, t],
                                          [_power(effort, problem.exponent)]))]
    if r:
        goals.append(IntegralGoal("reserves", casadi.Function(
            "reserve_effort", [x, u, p, t], [_power(reserves, problem.exponent)])))
    if problem.smoothed:
        goals.append(IntegralGoal("excitation_smoothing", casadi.Function(
            "excitation_smoothing", [x, u, p, t], [casadi.sumsqr(parts["drive"])]),
            problem.excitation_smoothing))
    # Controls whose Hermite–Simpson midpoint values are free (the engine's
    # ``derivative_controls``): the tendon force derivatives, and the reserves, which must
    # meet the pelvis residual forces at every grid point (interpolated at the midpoints they
    # could not: the inverse-dynamics moments are not linear between mesh points). The
    # excitations are interpolated at the midpoints (Moco's ``interpolate_control_midpoints``):
    # free there, an excitation would gain a mode, +δ at mesh points and −δ/2 at midpoints,
    # that leaves every activation unchanged and that the objective hardly determines; but
    # MocoInverse leaves them free, and ``free_midpoint_excitations`` does too.
    free = reserve_names | ({f"{n}/excitation" for n in names}
                            if problem.free_midpoint_excitations else set())
    derivative_controls = [c.name for c in controls
                           if c.name.endswith(("_derivative", "_rate")) or c.name in free]
    if problem.activation == "none":
        # Every grid point its own static problem: no control is interpolated at midpoints.
        derivative_controls = [c.name for c in controls]
    endpoint = []
    if problem.initial_activation_from_excitation and problem.activation != "none":
        x0, xf = SX.sym("x0", layout.n_states), SX.sym("xf", layout.n_states)
        u0, uf = SX.sym("u0", layout.n_controls), SX.sym("uf", layout.n_controls)
        start = layout.split(x0, u0)
        endpoint.append(EndpointConstraint(
            "initial_activation", casadi.Function(
                "initial_activation", [x0, xf, u0, uf, SX.sym("p", 0), SX.sym("t0"),
                                       SX.sym("tf")],
                [start["activation"] - start["excitation"]]),
            labels=[f"{n}: a(t0) = e(t0)" for n in names]))
    return OptimalControlProblem(
        name="dynamic-inverse", states=states, controls=controls, parameters=(),
        dynamics=dynamics, path_constraints=path, goals=goals, endpoint_constraints=endpoint,
        initial_time=float(data.time[0]), final_time=float(data.time[-1]), guess=guess,
        derivative_controls=derivative_controls)
