"""The static-optimization problem per frame (Anderson & Pandy 2001, Eqs. 10-16), as data.

For every frame k the unknowns are the muscle activations ``a`` (n_muscles) and the reserve
controls ``c`` (n_reserves). The moments of the muscles and reserves must equal the joint
moments (A&P 2001 Eq. 13)::

    Σ_m r_jm (a_m f_m + p_m) + Σ_r b_jr c_r = T_j      for every coordinate j

with ``f_m`` the force per unit activation (``F0`` for ideal muscles, A&P Eq. 11;
``F0 f_L f_V cos α`` with force-length-velocity, Eq. 12), ``p_m`` the passive force along the
tendon (FLV only), ``b_jr`` the generalized force of reserve r per unit control (its optimal
force), and bounds ``a_min ≤ a ≤ a_max``. The criterion is ``Σ w_m a_m^p + Σ c_r^p``
(Eq. 14; with ``criterion="stress"`` the muscle weights make it Σ (F/PCSA)^p, footnote 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from staticdyn.errors import DataError
from staticdyn.io.actuators import CoordinateActuatorSpec, PointActuatorSpec, TorqueActuatorSpec
from staticdyn.model.model import Model
from staticdyn.model.multibody import evaluate_frames, inverse_dynamics_function

MUSCLE_MODELS = ("ideal", "flv", "flv-compliant")
CRITERIA = ("activation", "stress")
# Specific tension σ turning F0 into PCSA = F0/σ for the stress criterion (A&P 2001 Eq. 15 and
# footnote 1). Stress enters the criterion in units of σ, so σ's value does not change the
# solution; 0.25 MPa is recorded for reporting stresses in Pa.
SPECIFIC_TENSION = 0.25e6


@dataclass(frozen=True)
class StaticProblem:
    """What to solve: muscle model, criterion and exponent, reserve actuators.

    Attributes
    ----------
    model : the musculoskeletal model.
    muscles : ``ideal`` (F = a F0, Eq. 11), ``flv`` (rigid tendon, Eq. 12 as OpenSim's
        use_muscle_physiology) or ``flv-compliant`` (tendon compliance and pennation in the
        fiber kinematics, as A&P).
    criterion : ``activation`` (Σ a^p, Eq. 14) or ``stress`` (Σ (F/PCSA)^p, footnote 1).
    exponent : p ≥ 1; 2 makes the problem a QP.
    reserves : reserve / residual actuators (their control^p enters the criterion, as in
        OpenSim).
    specific_tension : N/m² for ``stress``.
    coordinates : the coordinates whose moments are met (A&P Eq. 13 meets those the muscles
        cross, j = 7..23); None for all, as OpenSim (then pelvis residuals need reserves).
    passive_forces : include the passive fiber forces (along the tendon) as known forces in
        the moment balance. Off by default, as in OpenSim 4.6's Static Optimization (its
        ``use_muscle_physiology`` scales activation by the active fiber force only) and in A&P
        Eq. 12 (F = a f(F0, l, v)).
    moment_arms : None (the muscle paths' moment arms at every frame, as OpenSim), or
        constant moment arms R, m: a (n_coordinates, n_muscles) nested tuple in model order
        (:func:`constant_moment_arms` builds it from a table), used at every frame instead of
        the paths' (a model whose moment matrix is given, e.g. the constant R of a
        predictive-dynamics paper). The muscle-tendon lengths and speeds that FLV muscles need
        still come from the paths.
    """

    model: Model
    muscles: str = "flv"
    criterion: str = "activation"
    exponent: float = 2.0
    reserves: tuple = ()
    specific_tension: float = SPECIFIC_TENSION
    passive_forces: bool = False
    coordinates: tuple[str, ...] | None = None
    moment_arms: tuple[tuple[float, ...], ...] | None = None

    def __post_init__(self) -> None:
        if self.muscles not in MUSCLE_MODELS:
            raise DataError(f"muscles must be one of {MUSCLE_MODELS}, got {self.muscles!r}")
        if self.criterion not in CRITERIA:
            raise DataError(f"criterion must be one of {CRITERIA}, got {self.criterion!r}")
        if not self.exponent >= 1:
            raise DataError(f"exponent must be ≥ 1 (a convex criterion), got {self.exponent}")
        if self.moment_arms is not None:
            arms = np.asarray(self.moment_arms, dtype=float)
            expected = (self.model.n_coordinates, self.model.n_muscles)
            if arms.shape != expected or not np.all(np.isfinite(arms)):
                raise DataError(f"moment_arms must be {expected} finite values (coordinates × "
                                f"muscles of model {self.model.name!r}), got {arms.shape}")
            object.__setattr__(self, "moment_arms", tuple(map(tuple, arms.tolist())))
        names = set(self.model.coordinate_names)
        unknown = [c for c in self.coordinates or () if c not in names]
        if unknown:
            raise DataError(f"coordinates not in model {self.model.name!r}: {unknown}")
        for reserve in self.reserves:
            if isinstance(reserve, CoordinateActuatorSpec) and reserve.coordinate not in names:
                raise DataError(f"reserve {reserve.name!r} drives coordinate "
                                f"{reserve.coordinate!r}, which model {self.model.name!r} lacks")
            body = getattr(reserve, "body", None)
            if body is not None and body not in self.model.body_names:
                raise DataError(f"reserve {reserve.name!r} acts on body {body!r}, which model "
                                f"{self.model.name!r} lacks")

    @property
    def moment_arm_matrix(self) -> np.ndarray | None:
        """(n_coordinates, n_muscles) m of :attr:`moment_arms`, or None."""
        return None if self.moment_arms is None else np.array(self.moment_arms, dtype=float)

    @property
    def reserve_names(self) -> list[str]:
        """Reserve actuator names, in order."""
        return [r.name for r in self.reserves]


def constant_moment_arms(model: Model, arms) -> tuple[tuple[float, ...], ...]:
    """Constant moment arms for :attr:`StaticProblem.moment_arms` from a table.

    Parameters
    ----------
    arms : DataFrame with one row per muscle (index, or a ``muscle`` column, of muscle names)
        and a column per coordinate (m; every muscle of the model needs a row, coordinates
        without a column get 0); a mapping ``{muscle: {coordinate: m}}``; or a
        (n_coordinates, n_muscles) array in model order.

    Raises
    ------
    DataError
        For a muscle or coordinate the model lacks, a model muscle without a row, or a
        non-finite value.
    """
    import pandas as pd

    if isinstance(arms, np.ndarray | list | tuple):
        matrix = np.asarray(arms, dtype=float)
    else:
        table = pd.DataFrame(arms).T if isinstance(arms, dict) else arms
        if "muscle" in table.columns:
            table = table.set_index("muscle")
        unknown = [m for m in table.index if m not in model.muscle_names]
        missing = [m for m in model.muscle_names if m not in table.index]
        bad = [c for c in table.columns if c not in model.coordinate_names]
        if unknown or missing or bad:
            raise DataError(f"moment arms: muscles not in model {model.name!r}: {unknown}; "
                            f"muscles without a row: {missing}; columns not coordinates: {bad}")
        matrix = np.zeros((model.n_coordinates, model.n_muscles))
        for j, muscle in enumerate(model.muscle_names):
            for coordinate in table.columns:
                matrix[model.coordinate_index(coordinate), j] = float(
                    table.loc[muscle, coordinate])
    expected = (model.n_coordinates, model.n_muscles)
    if matrix.shape != expected or not np.all(np.isfinite(matrix)):
        raise DataError(f"moment arms: expected {expected} finite values (coordinates × muscles)"
                        f", got {matrix.shape}")
    return tuple(map(tuple, matrix.tolist()))


@dataclass(frozen=True)
class FrameData:
    """The assembled per-frame problem (all frames stacked).

    Attributes
    ----------
    time : (n_frames,) s.
    moment_arms : (n_frames, n_coordinates, n_muscles) m.
    force_per_activation : (n_frames, n_muscles) N.
    passive_force : (n_frames, n_muscles) N (along the tendon).
    reserve_columns : (n_frames, n_coordinates, n_reserves) N m (or N) per unit control.
    target : (n_frames, n_coordinates) N m or N, the joint moments T to meet.
    lower, upper : (n_variables,) bounds on [a, c].
    weights : (n_frames, n_variables) criterion weights w in Σ w x^p.
    """

    time: np.ndarray
    moment_arms: np.ndarray
    force_per_activation: np.ndarray
    passive_force: np.ndarray
    reserve_columns: np.ndarray
    target: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    weights: np.ndarray
    extras: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return self.time.size

    def constraint_matrices(self) -> np.ndarray:
        """(n_frames, n_coordinates, n_variables): A_k = [R_k diag(f_k), B_k]."""
        n_muscles = self.force_per_activation.shape[1]
        matrices = np.empty(self.moment_arms.shape[:2] + (n_muscles
                                                          + self.reserve_columns.shape[2],))
        # written in place: no second copy of the muscle part (10 000 frames: 100 MB)
        np.multiply(self.moment_arms, self.force_per_activation[:, None, :],
                    out=matrices[:, :, :n_muscles])
        matrices[:, :, n_muscles:] = self.reserve_columns
        return matrices

    def right_hand_sides(self) -> np.ndarray:
        """(n_frames, n_coordinates): b_k = T_k − R_k p_k."""
        return self.target - np.einsum("kjm,km->kj", self.moment_arms, self.passive_force)


def body_load_jacobian_function(model: Model, bodies: tuple[str, ...]):
    """``casadi.Function`` (q, point (3 k,)) → (n_coordinates, 6 k): generalized force per unit
    force (columns 6i..6i+2) and unit torque (6i+3..6i+5), in ground, applied to ``bodies[i]``
    at ``point_i``; the transposed Jacobians, from the linearity of inverse dynamics."""
    import casadi

    from staticdyn.model.multibody import cached, symbolic

    def build():
        s = symbolic(model)
        k = len(bodies)
        force = casadi.SX.sym("force", 3 * k)
        torque = casadi.SX.sym("torque", 3 * k)
        point = casadi.SX.sym("point", 3 * k)
        tau = inverse_dynamics_function(model, bodies)(s.q, s.qd, s.qdd, force, point, torque)
        loads = casadi.vertcat(*[casadi.vertcat(force[3 * i:3 * i + 3], torque[3 * i:3 * i + 3])
                                 for i in range(k)])
        # ID(q, q̇, q̈, load) = ID(q, q̇, q̈) − Jᵀ load, so Jᵀ = −∂ID/∂load.
        jacobian = -casadi.jacobian(tau, loads)
        jacobian = casadi.substitute(jacobian, casadi.vertcat(s.qd, s.qdd, force, torque),
                                     casadi.SX.zeros(2 * model.n_coordinates + 6 * k))
        return casadi.Function("body_load_jacobian", [s.q, point], [jacobian])
    return cached(model, f"body_load_jacobian:{','.join(bodies)}", build, persist=True)


def reserve_generalized_forces(model: Model, reserves: tuple, q: np.ndarray) -> np.ndarray:
    """Generalized force per unit control of each reserve, per frame.

    Coordinate actuators act on their coordinate; point and torque actuators (pelvis residuals)
    are mapped to generalized forces through the model's Jacobians.

    Returns
    -------
    (n_frames, n_coordinates, n_reserves) N m or N per unit control.
    """
    n_frames = q.shape[0]
    columns = np.zeros((n_frames, model.n_coordinates, len(reserves)))
    body_reserves = [r for r in range(len(reserves))
                     if not isinstance(reserves[r], CoordinateActuatorSpec)]
    for r, reserve in enumerate(reserves):
        if isinstance(reserve, CoordinateActuatorSpec):
            columns[:, model.coordinate_index(reserve.coordinate), r] = reserve.optimal_force
    if not body_reserves:
        return columns
    from staticdyn.model.multibody import forward_kinematics_function

    origin, rotation, _, _ = evaluate_frames(forward_kinematics_function(model), q)
    loads = [body_actuator_load(model, reserves[r], q, origin, rotation) for r in body_reserves]
    bodies = tuple(reserves[r].body for r in body_reserves)
    points = np.hstack([load[1] for load in loads])
    (jacobian,) = evaluate_frames(body_load_jacobian_function(model, bodies), q, points)
    jacobian = jacobian.reshape(n_frames, 6 * len(bodies), model.n_coordinates)
    for i, r in enumerate(body_reserves):
        force, _, torque = loads[i]
        wrench = np.hstack([force, torque])  # (n_frames, 6)
        columns[:, :, r] = np.einsum("kcj,kc->kj", jacobian[:, 6 * i:6 * i + 6, :], wrench)
    return columns


def body_actuator_load(model: Model, reserve, q: np.ndarray, origin: np.ndarray | None = None,
                       rotation: np.ndarray | None = None):
    """Force, point and torque in ground (each (n_frames, 3)) of a point or torque actuator at
    unit control (force = optimal force along its direction)."""
    if origin is None or rotation is None:
        from staticdyn.model.multibody import forward_kinematics_function

        origin, rotation, _, _ = evaluate_frames(forward_kinematics_function(model), q)
    n_frames = q.shape[0]
    i = model.body_names.index(reserve.body)
    body_rotation = rotation[:, 9 * i:9 * i + 9].reshape(-1, 3, 3)
    body_origin = origin[:, 3 * i:3 * i + 3]
    force = np.zeros((n_frames, 3))
    point = body_origin.copy()
    torque = np.zeros((n_frames, 3))
    if isinstance(reserve, PointActuatorSpec):
        direction = np.asarray(reserve.direction, dtype=float)
        direction = direction / np.linalg.norm(direction)
        force = (np.broadcast_to(direction, (n_frames, 3)) if reserve.force_is_global
                 else body_rotation @ direction) * reserve.optimal_force
        location = np.asarray(reserve.point, dtype=float)
        point = (np.broadcast_to(location, (n_frames, 3)).copy() if reserve.point_is_global
                 else body_origin + body_rotation @ location)
    elif isinstance(reserve, TorqueActuatorSpec):
        axis = np.asarray(reserve.axis, dtype=float)
        axis = axis / np.linalg.norm(axis)
        torque = (np.broadcast_to(axis, (n_frames, 3)) if reserve.torque_is_global
                  else body_rotation @ axis) * reserve.optimal_force
    else:
        raise DataError(f"reserve {reserve!r}: unsupported actuator type")
    return np.asarray(force, dtype=float), point, np.asarray(torque, dtype=float)


def reserve_bounds(reserves: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Control bounds of the reserves (−inf/inf when unbounded)."""
    lower = np.array([r.min_control for r in reserves], dtype=float)
    upper = np.array([r.max_control for r in reserves], dtype=float)
    return lower, upper
