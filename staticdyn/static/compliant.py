"""Static optimization with tendon compliance and pennation in the fiber kinematics (A&P 2001).

Anderson & Pandy computed "muscle lengths and shortening velocities ... with tendon compliance
and muscle pennation angle taken into account" (§2.3). With a compliant tendon the fiber length
depends on the tendon force, hence on the activation being solved for, so this module solves
the static problem by **fixed-point iteration of the QP with the tendon-force / fiber-length
equilibrium**:

1. start from the rigid-tendon FLV solution;
2. from the current muscle forces, the tendon force-length curve gives the tendon length and
   the path length and pennation model the fiber length (:func:`tendon_equilibrium`: Newton
   on f_T(l~_M) = F / F0, safeguarded by a bracket between the shortest fiber and the
   rigid-tendon fiber length, where the tendon is slack, and started from the previous
   iteration's fiber lengths; converged to 1e-13 in l~_M, as the 44-halving bisection it
   replaced, whose forces it reproduces to ~1e-11 relative or better, in a few evaluations
   instead of 44; counts in ``benchmarks/README.md``);
3. rebuild force per activation ``F0 f_L f_V cos α`` and passive force ``F0 f_PE cos α`` at
   those fiber states and solve the QP again; repeat until activations change by less than
   ``tolerance`` (the map contracts on gait; its measured rate is in ``benchmarks/README.md``);
4. the first pass uses rigid-tendon fiber velocities; a second pass holds the fiber
   velocities at the time derivative (cubic spline) of the first pass's fiber lengths and
   re-converges. Iterating the velocities further is not attempted: on measured gait the
   force-velocity feedback makes that outer fixed point diverge (checked on subject01 walk1:
   the velocity change grows from pass to pass; numbers in ``benchmarks/README.md``).

The muscle force reported is the tendon force, passive part included (it is what the tendon
transmits); the moment balance therefore includes passive forces in this mode.

Cost: every step is evaluated for all frames and muscles at once (the CasADi functions are
built once per model and mapped over the frames), so the time goes to a few mapped CasADi
evaluations and one QP per frame per iteration (measured times in ``benchmarks/README.md``).
"""

from __future__ import annotations

import casadi
import numpy as np
from scipy.interpolate import CubicSpline

from staticdyn.model.evaluation import evaluate_frames
from staticdyn.model.multibody import cached
from staticdyn.model.muscles import muscle_model, parameters_from_opensim
from staticdyn.static.problem import FrameData


def _muscle_parameters(model) -> list:
    """Each muscle's parameters and implementation, in model order."""
    pairs = []
    for muscle in model.muscles:
        parameters = parameters_from_opensim(muscle.kind, muscle.parameters)
        pairs.append((parameters, muscle_model(parameters)))
    return pairs


def _tendon_function(model) -> casadi.Function:
    """``casadi.Function`` (l_MT, l~_M) per muscle (n_muscles,) → normalized tendon force
    f_T and its derivative ∂f_T/∂l~_M (the path length held); built once per model."""

    def build():
        n = model.n_muscles
        lmt, lm = casadi.SX.sym("lmt", n), casadi.SX.sym("lm", n)
        force, slope = [], []
        for i, (parameters, impl) in enumerate(_muscle_parameters(model)):
            _, tendon_length = impl.compliant_tendon_kinematics(parameters, lmt[i], lm[i])
            value = impl.tendon_force_length_multiplier(parameters, tendon_length)
            force.append(value)
            slope.append(casadi.jacobian(value, lm[i]))
        return casadi.Function("compliant_tendon", [lmt, lm],
                               [casadi.vertcat(*force), casadi.vertcat(*slope)])
    return cached(model, "compliant_tendon", build)


def _fiber_function(model) -> casadi.Function:
    """``casadi.Function`` (l_MT, l~_M, v~_M) per muscle → F0 f_L f_V cos α, F0 f_PE cos α,
    cos α; built once per model."""

    def build():
        n = model.n_muscles
        lmt, lm, vm = (casadi.SX.sym(name, n) for name in ("lmt", "lm", "vm"))
        outputs = [[] for _ in range(3)]
        for i, (parameters, impl) in enumerate(_muscle_parameters(model)):
            f0 = parameters.max_isometric_force
            cos_pennation, _ = impl.compliant_tendon_kinematics(parameters, lmt[i], lm[i])
            values = (
                f0 * impl.active_force_length_multiplier(parameters, lm[i])
                * impl.force_velocity_multiplier(parameters, vm[i]) * cos_pennation,
                f0 * impl.passive_force_length_multiplier(parameters, lm[i]) * cos_pennation,
                cos_pennation,
            )
            for output, value in zip(outputs, values, strict=True):
                output.append(value)
        return casadi.Function("compliant_fibers", [lmt, lm, vm],
                               [casadi.vertcat(*o) for o in outputs])
    return cached(model, "compliant_fibers", build)


def _rigid_function(model) -> casadi.Function:
    """``casadi.Function`` (l_MT, v_MT) per muscle → rigid-tendon l~_M, v~_M; built once per
    model."""

    def build():
        n = model.n_muscles
        lmt, speed = casadi.SX.sym("lmt", n), casadi.SX.sym("speed", n)
        length, velocity = [], []
        for i, (parameters, impl) in enumerate(_muscle_parameters(model)):
            lm, vm, _ = impl.rigid_tendon_fiber_state(parameters, lmt[i], speed[i])
            length.append(lm)
            velocity.append(vm)
        return casadi.Function("compliant_rigid", [lmt, speed],
                               [casadi.vertcat(*length), casadi.vertcat(*velocity)])
    return cached(model, "compliant_rigid", build)


def _over_frames(model, function: casadi.Function, n_frames: int):
    """``function`` over frames, taking and returning (n_frames, n_muscles) arrays
    (:func:`staticdyn.model.evaluation.evaluate_frames`)."""

    def evaluate(*arrays):
        return evaluate_frames(function, *arrays)
    return evaluate


def tendon_equilibrium(tendon, target: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       guess: np.ndarray | None = None, *, tolerance: float = 1e-13,
                       max_iterations: int = 200) -> np.ndarray:
    """Normalized fiber lengths at which the tendon carries ``target``, by safeguarded Newton.

    Solves ``f_T(l~_M) = target`` elementwise, f_T falling as the fiber lengthens (the tendon
    shortens), keeping a bracket ``lower ≤ l~_M ≤ upper`` that every evaluation narrows. A
    Newton step is taken where it stays inside the bracket and shrinks the residual fast
    enough; elsewhere the bracket is halved (Press et al., *Numerical Recipes*, ``rtsafe``).
    Iterates until every step (or bracket) is below ``tolerance``, the precision of the
    44-halving bisection this replaces. The bracket ends are inclusive for the Newton step:
    at the root the step rounds to zero onto a bracket end and must be accepted, else the
    bracket is halved away from the root and the iteration crawls back by bisection.

    Parameters
    ----------
    tendon : callable l~_M (n_frames, n_muscles) → (f_T, ∂f_T/∂l~_M), same shapes.
    target : normalized tendon forces (≥ 0).
    lower, upper : bracket (f_T(lower) ≥ target ≥ f_T(upper)).
    guess : starting fiber lengths (e.g. the previous iteration's), or None for ``upper``.

    Returns
    -------
    Normalized fiber lengths, shape of ``target``.
    """
    lower, upper = lower.copy(), upper.copy()
    fiber = upper.copy() if guess is None else np.where((guess >= lower) & (guess <= upper),
                                                        guess, upper)
    previous_step = upper - lower
    active = np.ones(target.shape, dtype=bool)
    for _ in range(max_iterations):
        force, slope = tendon(fiber)
        residual = force - target
        stretched = residual > 0.0
        lower = np.where(active & stretched, fiber, lower)
        upper = np.where(active & ~stretched, fiber, upper)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = fiber - residual / slope
        # Inclusive bracket (see above): newton == fiber == a bracket end at the root.
        newton_ok = ((slope < 0.0) & (newton >= lower) & (newton <= upper)
                     & (np.abs(2.0 * residual) <= np.abs(previous_step * slope)))
        candidate = np.where(newton_ok, newton, 0.5 * (lower + upper))
        step = np.where(active, candidate - fiber, 0.0)
        fiber = np.where(active, candidate, fiber)
        previous_step = np.where(active, step, previous_step)
        active &= (np.abs(step) > tolerance) & (upper - lower > tolerance)
        if not active.any():
            break
    return fiber


def rigid_fiber_states(model, length: np.ndarray,
                       speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rigid-tendon normalized fiber lengths and velocities (tendon at slack length), each
    (n_frames, n_muscles), from path lengths (m) and lengthening speeds (m/s) of that shape."""
    return tuple(_over_frames(model, _rigid_function(model), length.shape[0])(length, speed))


def compliant_fiber_states(model, time: np.ndarray, length: np.ndarray, speed: np.ndarray,
                           tendon_force: np.ndarray, fiber_velocity: np.ndarray | None,
                           guess: np.ndarray | None = None,
                           rigid: tuple[np.ndarray, np.ndarray] | None = None):
    """Fiber states consistent with given tendon forces.

    The tendon force fixes the tendon length (inverse tendon force-length curve), hence the
    fiber length through the path length and pennation; fiber velocities are the time
    derivative of the fiber lengths.

    Parameters
    ----------
    model : the Model.
    time : (n_frames,) s.
    length, speed : (n_frames, n_muscles) muscle-tendon length (m) and lengthening speed (m/s).
    tendon_force : (n_frames, n_muscles) N.
    fiber_velocity : (n_frames, n_muscles) normalized fiber velocities to use, or None for
        the rigid-tendon ones.
    guess : (n_frames, n_muscles) normalized fiber lengths to start the equilibrium solve from
        (the previous iteration's), or None.
    rigid : the rigid-tendon ``(l~_M, v~_M)`` of :func:`rigid_fiber_states`, or None to
        compute them.

    Returns
    -------
    dict of (n_frames, n_muscles) arrays: ``force_per_activation`` N, ``passive_force`` N,
    ``normalized_fiber_length``, ``normalized_fiber_velocity``, ``cos_pennation``,
    ``max_contraction_velocity`` (1/s, in optimal fiber lengths).
    """
    n_frames = time.size
    rigid_length, rigid_velocity = (rigid_fiber_states(model, length, speed) if rigid is None
                                    else rigid)
    tendon = _over_frames(model, _tendon_function(model), n_frames)
    f0 = np.array([m.max_isometric_force for m in model.muscles])
    target = np.maximum(tendon_force, 0.0) / f0
    # Bracket: the shortest fiber, and the rigid-tendon fiber (tendon at slack length, no
    # tendon force).
    fiber = tendon_equilibrium(lambda lm: tendon(length, lm), target,
                               np.full_like(length, 0.05), rigid_length, guess)
    # No tendon force: the tendon is slack and the fiber takes the whole path (as bisection
    # would converge to), not an arbitrary point of the flat toe region.
    fiber = np.where(target <= 1e-9, rigid_length, fiber)
    velocity = rigid_velocity if fiber_velocity is None else fiber_velocity
    per_activation, passive, cos_pennation = _over_frames(model, _fiber_function(model),
                                                          n_frames)(length, fiber, velocity)
    max_velocity = cached(model, "compliant_max_velocity", lambda: np.array(
        [parameters.max_contraction_velocity for parameters, _ in _muscle_parameters(model)]))
    return {"force_per_activation": per_activation, "passive_force": passive,
            "normalized_fiber_length": fiber, "normalized_fiber_velocity": velocity,
            "cos_pennation": cos_pennation,
            "max_contraction_velocity": np.broadcast_to(max_velocity, fiber.shape).copy()}


def iterate_compliant(data: FrameData, solve, model, length: np.ndarray, speed: np.ndarray,
                      *, tolerance: float = 1e-6, max_iterations: int = 50,
                      outer_passes: int = 2, velocity_tolerance: float = 1e-4,
                      verbose: bool = False):
    """Fixed-point iteration of QP and fiber equilibrium (see module doc).

    Parameters
    ----------
    data : the rigid-tendon FLV problem (starting point).
    solve : callable FrameData → QPResult.
    length, speed : (n_frames, n_muscles) path lengths (m) and lengthening speeds (m/s).

    Returns
    -------
    (FrameData, QPResult, iterations, converged)
    """
    n_muscles = model.n_muscles
    result = solve(data)
    force = result.x[:, :n_muscles] * data.force_per_activation + data.passive_force
    previous = result.x[:, :n_muscles]
    velocity = None
    guess = None
    rigid = rigid_fiber_states(model, length, speed)
    iteration = 0
    for outer in range(outer_passes):
        converged = False
        for _ in range(max_iterations):
            iteration += 1
            states = compliant_fiber_states(model, data.time, length, speed, force, velocity,
                                            guess, rigid)
            guess = states["normalized_fiber_length"]
            data = FrameData(
                time=data.time, moment_arms=data.moment_arms,
                force_per_activation=states["force_per_activation"],
                passive_force=states["passive_force"], reserve_columns=data.reserve_columns,
                target=data.target, lower=data.lower, upper=data.upper, weights=data.weights,
                extras={**data.extras, **{k: v for k, v in states.items()
                                          if k not in ("force_per_activation",
                                                       "passive_force")}})
            result = solve(data)
            activation = result.x[:, :n_muscles]
            force = activation * data.force_per_activation + data.passive_force
            change = float(np.abs(activation - previous).max())
            previous = activation
            if verbose:
                print(f"compliant pass {outer} iteration {iteration}: max activation change "
                      f"{change:.3g}")
            if change < tolerance:
                converged = True
                break
        if not converged or data.time.size < 4:
            return data, result, iteration, converged
        # Outer pass: fiber velocities from the time derivative of the converged fiber
        # lengths, held fixed while the inner loop re-converges.
        fiber = states["normalized_fiber_length"]
        new_velocity = CubicSpline(data.time, fiber, axis=0)(data.time, 1) / \
            states["max_contraction_velocity"]
        velocity_change = (np.inf if velocity is None
                           else float(np.abs(new_velocity - velocity).max()))
        if verbose:
            print(f"compliant pass {outer}: max fiber velocity change {velocity_change:.3g}")
        if velocity_change < velocity_tolerance or outer == outer_passes - 1:
            return data, result, iteration, True
        velocity = new_velocity
    return data, result, iteration, True
