"""Muscle force per unit activation and passive force along the tendon, per frame.

``ideal``: ``F = a F0`` (A&P 2001 Eq. 11). ``flv``: rigid tendon, fiber length and velocity
from the path length and lengthening speed, ``F = a F0 f_L f_V cos α`` (Eq. 12) with each
muscle's own curves (Thelen2003, Millard2012, DeGrooteFregly2016), exactly what OpenSim 4.6's
Static Optimization multiplies activation by with ``use_muscle_physiology``
(``calcInextensibleTendonActiveFiberForce(s, 1)``); passive fiber forces ``F_passive cos α``
are added only with ``StaticProblem(passive_forces=True)`` (OpenSim leaves them out).
"""

from __future__ import annotations

import casadi
import numpy as np

from staticdyn.errors import DataError
from staticdyn.model.evaluation import evaluate_frames
from staticdyn.model.multibody import cached
from staticdyn.model.muscles import (
    parameters_from_opensim,
    passive_force,
    rigid_tendon_fiber_state,
    static_optimization_force_per_activation,
)
from staticdyn.static.problem import StaticProblem


def muscle_force_factors(problem: StaticProblem, length: np.ndarray,
                         speed: np.ndarray) -> dict[str, np.ndarray]:
    """Force per unit activation and passive force (N, along the tendon) per frame and muscle.

    Parameters
    ----------
    length : (n_frames, n_muscles) muscle-tendon length, m.
    speed : (n_frames, n_muscles) lengthening speed, m/s.

    Returns
    -------
    dict with ``force_per_activation`` and ``passive_force`` (n_frames, n_muscles) N, and for
    FLV muscles ``normalized_fiber_length``, ``normalized_fiber_velocity``,
    ``cos_pennation``.
    """
    model = problem.model
    n_frames = length.shape[0]
    f0 = np.array([m.max_isometric_force for m in model.muscles])
    if problem.muscles == "ideal":
        return {"force_per_activation": np.broadcast_to(f0, (n_frames, model.n_muscles)).copy(),
                "passive_force": np.zeros((n_frames, model.n_muscles))}
    # "flv-compliant" starts from the rigid-tendon FLV factors; staticdyn.static.compliant
    # then iterates the fiber equilibrium.
    function = _flv_function(model, problem.passive_forces)
    per_activation, passive, fiber_length, fiber_velocity, cos_pennation = evaluate_frames(
        function, length, speed)
    return {"force_per_activation": per_activation, "passive_force": passive,
            "normalized_fiber_length": fiber_length, "normalized_fiber_velocity": fiber_velocity,
            "cos_pennation": cos_pennation}


def _flv_function(model, passive_forces: bool) -> casadi.Function:
    """``casadi.Function`` (l_MT (n_m,), v_MT (n_m,)) → force per activation, passive force,
    l~_M, v~_M, cos α, every muscle with its own curves; built once per model."""

    def build():
        n = model.n_muscles
        length = casadi.SX.sym("length", n)
        speed = casadi.SX.sym("speed", n)
        columns = [[] for _ in range(5)]
        for i, muscle in enumerate(model.muscles):
            try:
                parameters = parameters_from_opensim(muscle.kind, muscle.parameters)
            except (KeyError, TypeError) as error:
                raise DataError(f"muscle {muscle.name!r} ({muscle.kind}): {error}") from None
            lm, vm, cos_alpha = rigid_tendon_fiber_state(parameters, length[i], speed[i])
            per_activation = static_optimization_force_per_activation(parameters, length[i],
                                                                      speed[i])
            passive = (passive_force(parameters, length[i], speed[i]) * cos_alpha
                       if passive_forces else casadi.SX(0))
            for column, value in zip(columns, (per_activation, passive, lm, vm, cos_alpha),
                                     strict=True):
                column.append(value)
        return casadi.Function("flv_factors", [length, speed],
                               [casadi.vertcat(*c) for c in columns])
    return cached(model, f"flv_factors:{passive_forces}", build, persist=True)
