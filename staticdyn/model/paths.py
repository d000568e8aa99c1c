"""Muscle paths: muscle-tendon lengths, moment arms and lengthening speeds as CasADi functions.

The length is the sum of straight segments between the active path points in ground
(fixed points; conditional points while their coordinate lies in range, with OpenSim's 1e-5
tolerance; moving points at their spline locations). Beyond a coordinate's range OpenSim 4.6
evaluates a moving point's functions at the coordinate clamped to the range
(``MovingPathPoint::getLocation``); staticdyn does not (the splines extrapolate): a clamp is a
kink at the range end, where running and sprinting problems have their knee bound active, and
it moved their optima (docs/scenarios/running.md). Inside the ranges the two agree to
rounding. Moment arms are ``-∂l/∂q`` by automatic differentiation and the lengthening speed is
``(∂l/∂q)·q̇``. A smoothed variant of conditional
points (a product of two logistic functions of the coordinate blends each point in) is there for
use inside NLPs, where a switch would break the derivatives; it is off by default.
"""

from __future__ import annotations

import casadi
import numpy as np

from staticdyn.model.evaluation import evaluate_frames
from staticdyn.model.functions import evaluate
from staticdyn.model.model import Model, Muscle, PathPoint
from staticdyn.model.multibody import cached, symbolic
from staticdyn.model.parametric import design_inputs, vector

SX = casadi.SX

# ConditionalPathPoint::isActive: range widened by 1e-5 on both sides.
CONDITIONAL_TOLERANCE = 1.0e-5


def _point_in_ground(model: Model, point: PathPoint, q_by_name: dict[str, SX]) -> SX:
    s = symbolic(model)
    if point.kind == "moving":
        local = casadi.vertcat(*[
            evaluate(function, q_by_name[coordinate] if coordinate else SX(0))
            for function, coordinate in zip(point.functions, point.function_coordinates,
                                            strict=True)])
    else:
        local = vector(point.location)
    return s.origin[point.body] + casadi.mtimes(s.rotation[point.body], local)


def _activity(point: PathPoint, q_by_name: dict[str, SX], smoothing: float | None) -> SX | None:
    """1 where a conditional point is active, 0 elsewhere (or a smooth blend); None if fixed."""
    if point.kind != "conditional":
        return None
    value = q_by_name[point.coordinate]
    low, high = point.range
    if smoothing is None:
        return casadi.logic_and(value >= low - CONDITIONAL_TOLERANCE,
                                value <= high + CONDITIONAL_TOLERANCE)
    rise = 1 / (1 + casadi.exp(-(value - low) / smoothing))
    fall = 1 / (1 + casadi.exp(-(high - value) / smoothing))
    return rise * fall


def muscle_tendon_length_expression(model: Model, muscle: Muscle,
                                    smoothing: float | None = None) -> SX:
    """SX expression of a muscle's path length (m) in the model's coordinates ``q``.

    Parameters
    ----------
    smoothing : None for OpenSim's exact switching of conditional points; otherwise the width
        (rad or m) of the logistic blend used instead.
    """
    s = symbolic(model)
    q_by_name = {name: s.q[i] for i, name in enumerate(model.coordinate_names)}
    length = SX(0)
    last = None
    for point in muscle.path:
        position = _point_in_ground(model, point, q_by_name)
        active = _activity(point, q_by_name, smoothing)
        if last is None:
            last = position
            continue
        segment = casadi.norm_2(position - last)
        if active is None:
            length = length + segment
            last = position
        elif smoothing is None:
            length = length + casadi.if_else(active, segment, 0)
            last = casadi.if_else(active, position, last)
        else:
            length = length + active * segment
            last = active * position + (1 - active) * last
    return length


def path_function(model: Model, smoothing: float | None = None) -> casadi.Function:
    """``casadi.Function`` (q, qd) → length (n_muscles,) m, moment_arms (n_muscles, n_coords) m,
    lengthening_speed (n_muscles,) m/s.

    Moment arms are ``-∂l/∂q`` (m for rotational coordinates, dimensionless for translations),
    as OpenSim's ``Muscle::computeMomentArm``. A designed model's function takes ``design``
    (n_design,) last.
    """
    def build():
        s = symbolic(model)
        lengths = casadi.vertcat(*[muscle_tendon_length_expression(model, m, smoothing)
                                   for m in model.muscles]) if model.muscles else SX(0, 1)
        jacobian = casadi.jacobian(lengths, s.q)
        extra, extra_names = design_inputs(model)
        return casadi.Function(
            "muscle_paths", [s.q, s.qd, *extra],
            [lengths, -jacobian, casadi.mtimes(jacobian, s.qd)],
            ["q", "qd", *extra_names], ["length", "moment_arms", "lengthening_speed"])
    return cached(model, f"paths:{smoothing}", build, persist=True)


def muscle_paths(model: Model, q: np.ndarray, qd: np.ndarray | None = None,
                 smoothing: float | None = None) -> dict[str, np.ndarray]:
    """Evaluate muscle paths over frames.

    Parameters
    ----------
    q : (n_frames, n_coordinates) rad or m, in :attr:`Model.coordinate_names` order.
    qd : (n_frames, n_coordinates) rad/s or m/s; zeros if omitted.

    Returns
    -------
    dict with ``length`` (n_frames, n_muscles) m, ``moment_arms`` (n_frames, n_muscles,
    n_coordinates) m, ``lengthening_speed`` (n_frames, n_muscles) m/s.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qd = np.zeros_like(q) if qd is None else np.atleast_2d(np.asarray(qd, dtype=float))
    length, moment_arms, speed = evaluate_frames(path_function(model, smoothing), q, qd)
    # each frame's (n_muscles, n_coordinates) moment arms come column by column
    moment_arms = moment_arms.reshape(q.shape[0], model.n_coordinates, model.n_muscles)
    return {
        "length": length,
        "moment_arms": np.transpose(moment_arms, (0, 2, 1)),
        "lengthening_speed": speed,
    }
