"""Fiber and tendon states along a motion at given activations, as OpenSim's MuscleAnalysis
reports them after ``equilibrateMuscles`` (the AnalyzeTool with
``solve_for_equilibrium_for_auxiliary_states``).

For a muscle with a compliant tendon the fiber length is where the fiber force along the
tendon equals the tendon force at the activation, and the path's lengthening speed is shared
between fiber and tendon by their stiffnesses. That sharing is a heuristic, OpenSim's own
(``Thelen2003Muscle::initMuscleState``), and the fiber length depends on it through the
force-velocity curve; this module runs that algorithm step for step, for all frames and muscles
at once:

1. start with the tendon at 1.01 slack lengths (``calcFiberLength``) and f_V = 1;
2. stiffnesses k_M = ∂(F_M cos α)/∂l_M · cos α (f_V held) and k_T = ∂F_T/∂l_T; the tendon
   takes v_T = k_M / (k_M + k_T) · v_MT of the path speed when stretched (else all of it), the
   fiber v_M = (v_MT − v_T) cos α, and f_V follows from v_M (``velocityFunc``);
3. a Newton step on the force error F_M cos α − F_T at fixed f_V, halved until the error
   falls (``h`` down to √eps); the fiber length is kept above its minimum;
4. back to 2 until |error| ≤ 1e-8 F0 (the tolerance of ``computeInitialFiberEquilibrium``).

The reported fiber velocity is then OpenSim's ``calcFiberVelocityInfo``: the force-velocity
curve inverted at the equilibrium forces (f_V = (f_T / cos α − f_PE) / (a f_L)), zero when the
fiber sits at its minimum length and would shorten; the tendon velocity is v_MT − v_M / cos α.
A muscle that ignores tendon compliance (``ignore_tendon_compliance``) has the rigid-tendon
state (tendon at slack length, fiber along the path), its tendon force the fiber force along it.

The algorithm is Thelen2003Muscle's, on its own curves (``staticdyn.model.muscles``); parity
with OpenSim is tested in ``tests/test_parity_muscle_analysis.py``. Millard2012 and
DeGrooteFregly2016 muscles with compliant tendons have their own initializers in OpenSim (fiber
damping, other heuristics), not written here: :func:`fiber_states` refuses them
(:func:`unsupported_muscle`) rather than give other numbers than OpenSim's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi
import numpy as np

from staticdyn.errors import DataError
from staticdyn.model.evaluation import evaluate_frames
from staticdyn.model.model import Model
from staticdyn.model.multibody import cached
from staticdyn.model.muscles import muscle_model, parameters_from_opensim
from staticdyn.model.muscles.numeric import SIMTK_EPS, SIMTK_SIGNIFICANT_REAL

__all__ = ["FiberStates", "DEFAULT_ACTIVATION", "default_activations", "fiber_states"]

#: OpenSim's ``default_activation`` of a muscle whose model file does not set it.
DEFAULT_ACTIVATION = 0.05
#: Newton iterations allowed (Thelen2003Muscle::computeInitialFiberEquilibrium: 20).
MAX_ITERATIONS = 20
_SQRT_EPS = math.sqrt(SIMTK_EPS)


@dataclass(frozen=True)
class FiberStates:
    """Fiber and tendon states, each (n_frames, n_muscles), model muscle order.

    Attributes
    ----------
    fiber_length : m.
    normalized_fiber_length : l_M / l_opt.
    pennation_angle : rad.
    fiber_velocity : m/s (lengthening +).
    normalized_fiber_velocity : v_M / (v_max l_opt).
    tendon_length : m.
    tendon_velocity : m/s.
    tendon_force : N.
    iterations : (n_frames, n_muscles) Newton iterations the equilibrium took (0: rigid).
    converged : (n_frames, n_muscles) bool; False where the force error stayed above
        1e-8 F0 after :data:`MAX_ITERATIONS` iterations (OpenSim's MuscleCannotEquilibrate,
        on which its AnalyzeTool warns and goes on): the states there are the last iterate.
    """

    fiber_length: np.ndarray
    normalized_fiber_length: np.ndarray
    pennation_angle: np.ndarray
    fiber_velocity: np.ndarray
    normalized_fiber_velocity: np.ndarray
    tendon_length: np.ndarray
    tendon_velocity: np.ndarray
    tendon_force: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray


def default_activations(model: Model) -> np.ndarray:
    """(n_muscles,) each muscle's ``default_activation`` (OpenSim's 0.05 where unset): the
    activation OpenSim's AnalyzeTool equilibrates muscles at when no states are given."""
    return np.array([float(m.parameters.get("default_activation", DEFAULT_ACTIVATION))
                     for m in model.muscles])


def _muscles(model: Model) -> list:
    return [(parameters_from_opensim(m.kind, m.parameters), muscle_model(m.kind))
            for m in model.muscles]


def _rigid(parameters) -> bool:
    return bool(getattr(parameters, "ignore_tendon_compliance", False))


def unsupported_muscle(model: Model) -> str | None:
    """The first muscle whose fiber states this module does not compute (a compliant tendon on
    a class other than Thelen2003Muscle), or None."""
    for muscle, (parameters, _) in zip(model.muscles, _muscles(model), strict=True):
        if not _rigid(parameters) and muscle.kind != "Thelen2003Muscle":
            return f"{muscle.name} ({muscle.kind} with a compliant tendon)"
    return None


def _functions(model: Model) -> dict[str, casadi.Function]:
    """The per-muscle pieces of the algorithm as CasADi functions of (n_muscles,) vectors,
    built once per model: ``force_error``, ``partials`` (∂error/∂l_M), ``velocity``
    (``velocityFunc``: v~_M and f_V), ``start``, ``report`` (the six reported states) and
    ``minimum`` (the minimum fiber lengths)."""

    def build():
        n = model.n_muscles
        ml, dml, a, lce, fv = (casadi.SX.sym(name, n) for name in ("ml", "dml", "a", "lce", "fv"))
        out: dict[str, list] = {key: [] for key in (
            "error", "derror", "dlceN", "fv", "start", "minimum", "report")}
        for i, (p, impl) in enumerate(_muscles(model)):
            ofl, tsl, fiso = p.optimal_fiber_length, p.tendon_slack_length, p.max_isometric_force
            vmax = p.max_contraction_velocity
            pennation = impl._pennation(p)
            height, lmin = pennation.parallelogram_height, pennation.minimum_fiber_length
            out["minimum"].append(lmin)
            out["start"].append(pennation.fiber_length(ml[i], 1.01 * tsl))
            if _rigid(p):  # rigid tendon: no equilibrium to solve (error 0, state reported)
                for key in ("error", "dlceN"):
                    out[key].append(casadi.SX(0.0))
                out["derror"].append(casadi.SX(1.0))
                out["fv"].append(casadi.SX(1.0))
                length_n, velocity_n, cos_r = impl.rigid_tendon_fiber_state(p, ml[i], dml[i])
                length = length_n * ofl
                out["report"].append([
                    length, casadi.acos(casadi.fmin(cos_r, 1.0)), velocity_n * vmax * ofl,
                    ml[i] - length * cos_r, casadi.SX(0.0),
                    impl.muscle_tendon_force(p, a[i], ml[i], dml[i])])
                continue
            tendon = casadi.SX.sym("tendon_length")
            tendon_force = casadi.Function(
                "tendon_force", [tendon],
                [impl.tendon_force_length_multiplier(p, tendon / tsl) * fiso,
                 casadi.jacobian(impl.tendon_force_length_multiplier(p, tendon / tsl) * fiso,
                                 tendon)])

            def state(length, i=i, p=p, impl=impl, pennation=pennation, ofl=ofl,
                      tendon_force=tendon_force):
                """positionFunc and multipliersFunc at fiber length ``length`` (m)."""
                cos_phi = pennation.cos_pennation_angle(length)
                tl = ml[i] - length * cos_phi
                ft, dft_dtl = tendon_force(tl)
                return (cos_phi, tl, ft, dft_dtl,
                        impl.active_force_length_multiplier(p, length / ofl),
                        impl.passive_force_length_multiplier(p, length / ofl))

            cos_phi, tl, ft, dft_dtl, fal, fpe = state(lce[i])
            fm = (a[i] * fal * fv[i] + fpe) * fiso  # ferrFunc
            out["error"].append(fm * cos_phi - ft)
            # partialsFunc: f_V held; the pennation's parallelogram of constant height
            dfm = casadi.jacobian(fm, lce[i])
            dcos = height**2 / (lce[i] ** 3 * casadi.sqrt(casadi.fmax(
                1.0 - height**2 / lce[i] ** 2, SIMTK_EPS)))
            dfm_at = dfm * cos_phi + fm * dcos
            out["derror"].append(dfm_at + dft_dtl / cos_phi)  # ∂F_T/∂l_M = −k_T / cos α
            # velocityFunc: the path speed shared by stiffness, f_V from the fiber's share
            k_m = dfm_at * cos_phi
            share = casadi.if_else(casadi.logic_and(
                casadi.fabs(k_m + dft_dtl) > SIMTK_SIGNIFICANT_REAL, tl > tsl),
                k_m / (k_m + dft_dtl), 1.0)
            dlce_n = (dml[i] - share * dml[i]) * cos_phi / (vmax * ofl)
            out["dlceN"].append(dlce_n)
            out["fv"].append(impl.force_velocity_multiplier(p, dlce_n, a[i]))
            # calcFiberVelocityInfo at the equilibrium
            length = casadi.fmax(lce[i], lmin)
            cos_e, tl_e, ft_e, _, fal_e, fpe_e = state(length)
            activation = impl._clamped_activation(p, a[i])
            multiplier = (ft_e / fiso / cos_e - fpe_e) / (activation * casadi.fmax(fal_e,
                                                                                    SIMTK_EPS))
            velocity_n = impl.normalized_fiber_velocity(p, multiplier, activation)
            velocity = casadi.if_else(casadi.logic_and(lce[i] <= lmin, velocity_n <= 0.0),
                                      0.0, velocity_n * vmax * ofl)
            out["report"].append([length, casadi.acos(casadi.fmin(cos_e, 1.0)), velocity,
                                  tl_e, dml[i] - velocity / cos_e, ft_e])
        v = casadi.vertcat
        reports = [v(*[row[j] for row in out["report"]]) for j in range(6)]
        return {
            "force_error": casadi.Function("force_error", [ml, a, lce, fv], [v(*out["error"])]),
            "partials": casadi.Function("partials", [ml, a, lce, fv], [v(*out["derror"])]),
            "velocity": casadi.Function("velocity", [ml, dml, a, lce, fv],
                                        [v(*out["dlceN"]), v(*out["fv"])]),
            "start": casadi.Function("start", [ml], [v(*out["start"])]),
            "report": casadi.Function("report", [ml, dml, a, lce], reports),
            "minimum": np.array([float(x) for x in out["minimum"]]),
        }
    return cached(model, "fiber_equilibrium", build)


def _mapped(model: Model, functions: dict, name: str, n_frames: int):
    """``functions[name]`` over frames: (n_frames, n_muscles) arrays in and out; with
    ``rows`` (a boolean mask of frames) only those frames are evaluated (the others' outputs
    are NaN), so the iterations left to a few stubborn muscles stay cheap."""

    def call(arrays) -> list[np.ndarray]:
        return evaluate_frames(functions[name], *arrays)

    def evaluate(*arrays, rows: np.ndarray | None = None):
        arrays = [np.asarray(x, dtype=float) for x in arrays]
        if rows is None or rows.all():
            return call(arrays)
        outputs = [np.full((n_frames, model.n_muscles), np.nan)
                   for _ in range(functions[name].n_out())]
        if rows.any():
            for output, values in zip(outputs, call([x[rows] for x in arrays]), strict=True):
                output[rows] = values
        return outputs
    return evaluate


def fiber_states(model: Model, length: np.ndarray, speed: np.ndarray,
                 activation: np.ndarray | None = None) -> FiberStates:
    """Fiber and tendon states at equilibrium (see the module docstring).

    Parameters
    ----------
    length, speed : (n_frames, n_muscles) muscle-tendon lengths (m) and lengthening speeds
        (m/s), model muscle order.
    activation : (n_frames, n_muscles) or (n_muscles,) activations; None for each muscle's
        ``default_activation`` (:func:`default_activations`).

    Raises
    ------
    DataError
        A compliant-tendon muscle of a class other than Thelen2003Muscle.
    """
    unsupported = unsupported_muscle(model)
    if unsupported is not None:
        raise DataError(f"fiber states: muscle {unsupported}: only Thelen2003Muscle's "
                        "tendon equilibrium (OpenSim's algorithm) is implemented")
    length = np.atleast_2d(np.asarray(length, dtype=float))
    speed = np.atleast_2d(np.asarray(speed, dtype=float))
    n_frames = length.shape[0]
    a = default_activations(model) if activation is None else np.asarray(activation, float)
    a = np.broadcast_to(a, length.shape).copy()
    functions = _functions(model)
    error_of = _mapped(model, functions, "force_error", n_frames)
    partials_of = _mapped(model, functions, "partials", n_frames)
    velocity_of = _mapped(model, functions, "velocity", n_frames)
    minimum = np.broadcast_to(functions["minimum"], length.shape)
    tolerance = np.maximum(1e-8 * np.array([m.max_isometric_force for m in model.muscles]),
                           SIMTK_SIGNIFICANT_REAL * 10)

    lce = _mapped(model, functions, "start", n_frames)(length)[0]
    fv = np.ones_like(lce)
    derror = partials_of(length, a, lce, fv)[0]
    _, fv = velocity_of(length, speed, a, lce, fv)
    error = error_of(length, a, lce, fv)[0]
    derror = partials_of(length, a, lce, fv)[0]
    iterations = np.zeros(lce.shape, dtype=int)
    active = np.abs(error) > tolerance
    for _ in range(MAX_ITERATIONS):
        if not active.any():
            break
        previous_error, previous_lce = error.copy(), lce.copy()
        h = np.ones_like(lce)
        searching = active.copy()
        while searching.any():  # the halving line search of initMuscleState
            with np.errstate(divide="ignore", invalid="ignore"):
                delta = -h * previous_error / derror
            stalled = np.abs(delta) <= SIMTK_SIGNIFICANT_REAL
            trial = np.where(stalled, previous_lce - np.sign(delta) * _SQRT_EPS,
                             previous_lce + delta)
            h = np.where(searching & stalled, 0.0, h)
            trial = np.maximum(trial, minimum)
            lce = np.where(searching, trial, lce)
            rows = searching.any(axis=1)
            error = np.where(searching, error_of(length, a, lce, fv, rows=rows)[0], error)
            done = (h <= _SQRT_EPS) | (np.abs(error) < np.abs(previous_error))
            h = np.where(searching & ~done, 0.5 * h, h)
            searching &= ~done
        rows = active.any(axis=1)
        new_derror = partials_of(length, a, lce, fv, rows=rows)[0]
        _, new_fv = velocity_of(length, speed, a, lce, fv, rows=rows)
        derror = np.where(active, new_derror, derror)
        fv = np.where(active, new_fv, fv)
        iterations += active
        active &= np.abs(error) > tolerance
    converged = (np.abs(error) <= tolerance) | (lce <= minimum)
    report = _mapped(model, functions, "report", n_frames)(length, speed, a, lce)
    fiber, pennation, velocity, tendon, tendon_velocity, force = report
    optimal = np.array([m.parameters["optimal_fiber_length"] for m in model.muscles])
    vmax = np.array([p.max_contraction_velocity for p, _ in _muscles(model)])
    return FiberStates(
        fiber_length=fiber, normalized_fiber_length=fiber / optimal,
        pennation_angle=pennation, fiber_velocity=velocity,
        normalized_fiber_velocity=velocity / (vmax * optimal), tendon_length=tendon,
        tendon_velocity=tendon_velocity, tendon_force=force, iterations=iterations,
        converged=converged)
