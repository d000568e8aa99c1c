"""The seed's one-leg jumping model as a project :class:`~staticdyn.model.model.Model` plus its
muscles, contact and dynamics as CasADi functions (built once per spec and cached).

Skeleton (seed §2.1, Fig. 2): toe pinned to the ground (``foot_angle``, heel rise +), ankle
(``ankle_angle``, dorsiflexion +), knee (``knee_angle``, extension +, flexion −, as OpenSim's
``knee_angle_r``); a ``pelvis`` body welded at the hip carries the rest of the body as a point
mass (0 kg for the seed's leg alone). The mechanics (mass matrix, gravity and velocity terms,
centres of mass) come from :mod:`staticdyn.model.multibody`; the person faces +x.

Muscles: DeGroote–Fregly 2016 curves (:class:`~staticdyn.model.muscles.degroote2016.
DeGrooteFregly2016Model`) with Table 2's parameters and compliant tendons; constant moment
arms (the reading note's choice for the lost Scott et al. geometry). States per muscle: the
activation and the normalized fiber length; the normalized fiber velocity is an implicit
control with the tendon-equilibrium residual as a path constraint in the optimal control
problem, and the explicit root of that residual in the forward simulation.

Vectors: x = [q (3) rad, q̇ (3) rad/s, a (6), l̃M (6)]; u = [e (6), ṽM (6)] (excitation,
normalized fiber velocity in optimal lengths × v_max).
"""

from __future__ import annotations

import functools
import math

import casadi
import numpy as np

from staticdyn.model.activation import anderson_pandy_activation_rate
from staticdyn.model.model import Body, Coordinate, Joint, Model, OffsetFrame
from staticdyn.model.multibody import inverse_dynamics_function, mass_matrix_function, symbolic
from staticdyn.model.muscles.degroote2016 import DeGrooteFregly2016Model
from staticdyn.model.muscles.parameters import DeGrooteFregly2016MuscleParameters
from staticdyn.scenarios.jump.spec import JumpSpec

__all__ = ["COORDINATES", "JumpModel", "jump_model", "skeleton_model"]

COORDINATES = ("foot_angle", "ankle_angle", "knee_angle")
_MUSCLE = DeGrooteFregly2016Model()
_FLIP = (0.0, math.pi, 0.0)  # the toe joint's parent frame: its z is ground's −z (faces +x)


def skeleton_model(spec: JumpSpec) -> Model:
    """The bodies and joints of seed Table 1 (COM at mid-length, I = m l²/12), as a Model.

    The coordinates' default values are the crouch's knee and the spec's ankle angle (0 when
    it is solved, see :attr:`JumpModel.crouch`).

    Returns
    -------
    Model with bodies foot, shank, thigh, pelvis and coordinates :data:`COORDINATES`.
    """
    foot, shank, thigh = spec.segments

    def segment_body(segment, along):
        com = tuple(0.5 * segment.length * value for value in along)
        inertia = segment.mass * segment.length ** 2 / 12.0  # reading note: uniform rod
        return Body(segment.name, segment.mass, com, (inertia, inertia, inertia, 0.0, 0.0, 0.0))

    def pin(name, parent, translation, child, coordinate, value, orientation=(0.0, 0.0, 0.0)):
        return Joint(name, "PinJoint", OffsetFrame(f"{parent}_offset", parent, translation,
                                                   orientation),
                     OffsetFrame(f"{child}_offset", child),
                     (Coordinate(coordinate, default_value=value, range=(-math.pi, math.pi)),))

    bodies = (segment_body(foot, (1.0, 0.0, 0.0)), segment_body(shank, (0.0, 1.0, 0.0)),
              segment_body(thigh, (0.0, 1.0, 0.0)),
              Body("pelvis", spec.point_mass, (0.0, 0.0, 0.0), (0.0,) * 6))
    joints = (
        pin("toe", "ground", (0.0, 0.0, 0.0), "foot", "foot_angle", 0.0, _FLIP),
        pin("ankle", "foot", (foot.length, 0.0, 0.0), "shank", "ankle_angle",
            spec.crouch_ankle_dorsiflexion or 0.0),
        pin("knee", "shank", (0.0, shank.length, 0.0), "thigh", "knee_angle",
            -spec.crouch_knee_flexion),
        Joint("hip", "WeldJoint", OffsetFrame("thigh_hip", "thigh", (0.0, thigh.length, 0.0)),
              OffsetFrame("pelvis_offset", "pelvis")),
    )
    mass = "seed leg alone" if spec.body_mass is None else f"{spec.body_mass:g} kg in total"
    return Model(name=f"max_height_jump ({mass})", gravity=(0.0, -spec.gravity, 0.0),
                 bodies=bodies, joints=joints,
                 credits="Planar one-leg model of the max-height jump seed (student report, "
                         "Tables 1-2); geometry choices in docs/scenarios/jump.md.")


def muscle_parameters(spec: JumpSpec) -> list[DeGrooteFregly2016MuscleParameters]:
    """Table 2 as DeGroote–Fregly parameters (v_max = 10 L0M/s, compliant tendon)."""
    return [DeGrooteFregly2016MuscleParameters(
        max_isometric_force=m.max_isometric_force, optimal_fiber_length=m.optimal_fiber_length,
        tendon_slack_length=m.tendon_slack_length,
        pennation_angle_at_optimal=m.pennation_angle_at_optimal,
        max_contraction_velocity=spec.max_contraction_velocity,
        passive_fiber_strain_at_one_norm_force=spec.passive_fiber_strain_at_one_norm_force,
        tendon_strain_at_one_norm_force=m.tendon_strain_at_one_norm_force, name=m.name)
        for m in spec.muscles]


class JumpModel:
    """The jump's functions, built once from a :class:`JumpSpec` (use :func:`jump_model`).

    Attributes
    ----------
    spec, skeleton : the spec and its Model.
    moment_arms : (3, 6) m, generalized moment arms R (τ = R F_T).
    reference_lengths : (6,) m, l_ref of every muscle-tendon unit.
    functions (casadi.Function, SX):
        ``dynamics`` (x, u) → ẋ; ``residual`` (x, u) → tendon-equilibrium residuals (6,)
        in F0M; ``explicit`` (x, e) → ẋ with the fiber velocity solved;
        ``outputs`` (x, u) → dict: vertical GRF N, heel force N, toe vertical force N,
        COM height m and vertical velocity m/s, tendon forces (6,) N, joint torques (3,) N m,
        q̈ (3,);
        ``apex`` (x) → COM height + ẏ²/2g, m.
    """

    def __init__(self, spec: JumpSpec) -> None:
        self.spec = spec
        self.skeleton = skeleton_model(spec)
        self.parameters = muscle_parameters(spec)
        self.n_muscles = len(spec.muscles)
        self.moment_arms = np.array([[0.0] * self.n_muscles,
                                     [m.ankle_moment_arm for m in spec.muscles],
                                     [m.knee_moment_arm for m in spec.muscles]])
        self.reference_pose = np.array([0.0, spec.reference_ankle_angle,
                                        spec.reference_knee_angle])
        self._initial: np.ndarray | None = None
        self._crouch: np.ndarray | None = None
        self.reference_lengths = np.array([
            m.tendon_slack_length + m.optimal_fiber_length * math.cos(m.pennation_angle_at_optimal)
            for m in spec.muscles])
        self._build()

    # -- pieces --------------------------------------------------------------------------
    def muscle_tendon_lengths(self, q):
        """(6,) m: l_MT = l_ref − Rᵀ (q − q_ref) (constant-arm paths; reading note)."""
        return self.reference_lengths - casadi.mtimes(self.moment_arms.T, q - self.reference_pose)

    def _tendon(self, length, fiber):
        """cos α (6,), normalized tendon force (6,) from path lengths and l̃M (SX)."""
        cosines, forces = [], []
        for i, params in enumerate(self.parameters):
            cos_alpha, tendon = _MUSCLE.compliant_tendon_kinematics(params, length[i], fiber[i])
            cosines.append(cos_alpha)
            forces.append(_MUSCLE.tendon_force_length_multiplier(params, tendon))
        return casadi.vertcat(*cosines), casadi.vertcat(*forces)

    def _build(self) -> None:
        spec, n = self.spec, self.n_muscles
        s = symbolic(self.skeleton)
        q, qd = casadi.SX.sym("q", 3), casadi.SX.sym("qd", 3)
        a, fiber = casadi.SX.sym("a", n), casadi.SX.sym("fiber", n)
        e, velocity = casadi.SX.sym("e", n), casadi.SX.sym("fiber_velocity", n)
        x, u = casadi.vertcat(q, qd, a, fiber), casadi.vertcat(e, velocity)

        length = self.muscle_tendon_lengths(q)
        cos_alpha, tendon_force = self._tendon(length, fiber)
        force = casadi.DM([p.max_isometric_force for p in self.parameters]) * tendon_force
        muscle_torque = casadi.mtimes(casadi.DM(self.moment_arms), force)

        # heel = the ankle end of the foot (seed Fig. 2: the foot segment toe → ankle)
        heel = casadi.substitute(s.origin["shank"], s.q, q)
        heel_y = heel[1]
        heel_vy = casadi.jtimes(heel_y, q, qd)
        w = spec.heel_smoothing
        penetration = 0.5 * (-heel_y + casadi.sqrt(heel_y ** 2 + w ** 2))  # smooth max(0, −y)
        heel_force = spec.heel_stiffness * penetration ** 2 * (1 - spec.heel_damping * heel_vy)
        heel_torque = casadi.jacobian(heel_y, q).T * heel_force

        k, steep = spec.limit_stiffness, spec.limit_steepness
        low, high = spec.ankle_limits
        limit_torque = casadi.vertcat(
            0.0,
            k * (casadi.exp(-steep * (q[1] - low)) - casadi.exp(steep * (q[1] - high))),
            -k * casadi.exp(steep * (q[2] - spec.knee_extension_limit)))
        torque = muscle_torque + heel_torque + limit_torque

        mass = casadi.substitute(mass_matrix_function(self.skeleton)(s.q), s.q, q)
        bias = inverse_dynamics_function(self.skeleton)(q, qd, casadi.SX.zeros(3),
                                                         casadi.SX(0, 1), casadi.SX(0, 1),
                                                         casadi.SX(0, 1))
        qdd = casadi.solve(mass, torque - bias)

        effective = spec.minimum_activation + (1 - spec.minimum_activation) * e  # seed Eq. 12
        activation_rate = anderson_pandy_activation_rate(effective, a, spec.rise_time_constant,
                                                         spec.fall_time_constant)
        vmax = spec.max_contraction_velocity
        xdot = casadi.vertcat(qd, qdd, activation_rate, vmax * velocity)

        residuals = []
        explicit_velocity = []
        for i, params in enumerate(self.parameters):
            residuals.append(_MUSCLE.equilibrium_residual(params, a[i], length[i], fiber[i],
                                                          velocity[i]))
            active = a[i] * _MUSCLE.active_force_length_multiplier(params, fiber[i])
            passive = _MUSCLE.passive_force_length_multiplier(params, fiber[i])
            multiplier = (tendon_force[i] / cos_alpha[i] - passive) / active
            explicit_velocity.append(_MUSCLE.normalized_fiber_velocity(params, multiplier))
        residual = casadi.vertcat(*residuals)
        solved = casadi.vertcat(*explicit_velocity)

        com = casadi.substitute(sum(self.skeleton.body(b).mass * s.com[b]
                                    for b in self.skeleton.body_names), s.q, q)
        com = com / self.skeleton.total_mass
        com_y = com[1]
        com_vy = casadi.jtimes(com_y, q, qd)
        state_qdd = casadi.vertcat(qd, qdd)
        com_ay = casadi.jtimes(com_vy, casadi.vertcat(q, qd), state_qdd)
        vertical_force = spec.total_mass * (com_ay + spec.gravity)  # seed Eq. 17: Σ m(ÿ + g)
        apex = com_y + com_vy ** 2 / (2 * spec.gravity)  # seed Eq. 15 (Pandy 1990's form)

        self.dynamics = casadi.Function("jump_dynamics", [x, u], [xdot], ["x", "u"], ["xdot"])
        self.residual = casadi.Function("jump_tendon_equilibrium", [x, u], [residual],
                                        ["x", "u"], ["residual"])
        xdot_explicit = casadi.substitute(xdot, velocity, solved)
        self.explicit = casadi.Function("jump_explicit_dynamics", [x, e], [xdot_explicit],
                                        ["x", "e"], ["xdot"])
        self.explicit_jacobian = casadi.Function("jump_explicit_jacobian", [x, e],
                                                 [casadi.jacobian(xdot_explicit, x)])
        self.solved_velocity = casadi.Function("jump_fiber_velocity", [x], [solved])
        names = ["vertical_force", "heel_force", "toe_vertical_force", "com_height",
                 "com_vertical_velocity", "tendon_force", "muscle_torque", "qdd",
                 "muscle_tendon_length", "apex"]
        values = [vertical_force, heel_force, vertical_force - heel_force, com_y, com_vy,
                  force, muscle_torque, qdd, length, apex]
        self.outputs = casadi.Function("jump_outputs", [x, u], values, ["x", "u"], names)
        self.apex = casadi.Function("jump_apex", [x], [apex], ["x"], ["apex"])
        self.com_vertical_velocity = casadi.Function("jump_com_velocity", [x], [com_vy], ["x"],
                                                     ["com_vy"])
        self.com_height = casadi.Function("jump_com_height", [q], [com_y], ["q"], ["com_y"])
        self._com_x = casadi.Function("jump_com_x", [q], [com[0]])
        self.state_names = ([*COORDINATES] + [f"{c}_speed" for c in COORDINATES]
                            + [f"{m}_activation" for m in spec.muscle_names]
                            + [f"{m}_fiber_length" for m in spec.muscle_names])
        self.control_names = ([f"{m}_excitation" for m in spec.muscle_names]
                              + [f"{m}_fiber_velocity" for m in spec.muscle_names])

    # -- postures ------------------------------------------------------------------------
    @property
    def crouch(self) -> np.ndarray:
        """(3,) rad, the initial posture with the foot flat: the spec's ankle angle, or (None)
        the one that puts the COM ``crouch_com_margin`` in front of the heel once the heel
        spring has taken the static load (the foot sinks, tilting the leg back). Cached."""
        if self._crouch is None:
            spec = self.spec
            if spec.crouch_ankle_dorsiflexion is not None:
                ankle = float(spec.crouch_ankle_dorsiflexion)
            else:
                from scipy.optimize import brentq

                from staticdyn.errors import DataError

                try:
                    ankle = float(brentq(self._com_margin, 0.0, math.radians(44.0),
                                         xtol=1e-10))
                except ValueError as error:
                    raise DataError("jump: no ankle angle in 0-44 deg puts the COM "
                                    f"{spec.crouch_com_margin} m in front of the heel at "
                                    f"{math.degrees(spec.crouch_knee_flexion):.0f} deg of "
                                    "knee flexion") from error
            self._crouch = np.array([0.0, ankle, -spec.crouch_knee_flexion])
        return self._crouch.copy()

    def _static_foot_angle(self, ankle: float, knee: float) -> float:
        """rad, the foot angle at which the heel spring balances the toe coordinate at rest
        (no muscle crosses the toe: the 1-D root of its generalized force)."""
        from scipy.optimize import brentq

        n = self.n_muscles
        rest = np.concatenate([np.zeros(3), np.full(n, self.spec.minimum_activation),
                               np.ones(n)])

        def toe(foot: float) -> float:
            return float(self._static_torque(np.concatenate([[foot, ankle, knee], rest]))[0])

        return float(brentq(toe, -0.2, 0.0, xtol=1e-14))

    def _com_margin(self, ankle: float) -> float:
        """m, COM ahead of the heel minus the wanted margin, in the static crouch."""
        knee = -self.spec.crouch_knee_flexion
        try:
            foot = self._static_foot_angle(ankle, knee)
        except ValueError:  # no heel load at all: the COM is ahead of the toe
            return 1.0
        q = np.array([foot, ankle, knee])
        com_x = float(self._com_x(q))
        heel_x = -self.spec.segments[0].length * math.cos(q[0])
        return com_x - heel_x - self.spec.crouch_com_margin

    @property
    def standing_com_height(self) -> float:
        """m, COM height upright (knee straight, foot flat, shank vertical): jump height's zero."""
        return float(self.com_height(np.zeros(3)))

    def equilibrium_fiber_lengths(self, q: np.ndarray, activation: np.ndarray) -> np.ndarray:
        """(6,) l̃M with tendon and fiber in isometric equilibrium (ṽM = 0) at pose ``q``."""
        from scipy.optimize import brentq

        fiber = np.ones(self.n_muscles)
        x = np.concatenate([q, np.zeros(3), activation, fiber])
        for i in range(self.n_muscles):
            def residual(value, i=i):
                trial = x.copy()
                trial[6 + self.n_muscles + i] = value
                return float(self.residual(trial, np.zeros(2 * self.n_muscles))[i])

            fiber[i] = brentq(residual, 0.25, 1.79, xtol=1e-12)
            x[6 + self.n_muscles + i] = fiber[i]
        return fiber

    def initial_state(self) -> np.ndarray:
        """(18,) the static crouch: ankle and knee at :attr:`crouch`, q̇ = 0 and q̈ = 0, the
        heel spring carrying its share (foot angle solved), the activations of least Σ a²
        that hold the posture (static optimization of the crouch, A&P 2001 Eq. 14's
        criterion, on this model's own compliant-tendon muscles), fibers in isometric
        equilibrium (ṽM = 0). Cached."""
        if self._initial is None:
            self._initial = self._static_crouch()
        return self._initial.copy()

    def _static_crouch(self) -> np.ndarray:

        from staticdyn.errors import DataError

        n, spec = self.n_muscles, self.spec
        # 1. the foot: the heel spring alone balances the toe coordinate
        foot = self._static_foot_angle(self.crouch[1], self.crouch[2])
        # 2. ankle and knee: least Σ a² whose tendon forces, in isometric equilibrium, balance
        #    the static moments (A&P 2001 Eqs. 13-14 on this model's compliant muscles)
        a, fiber = casadi.SX.sym("a", n), casadi.SX.sym("fiber", n)
        x = casadi.vertcat(foot, self.crouch[1:], casadi.SX.zeros(3), a, fiber)
        u = casadi.vertcat(a, casadi.SX.zeros(n))
        balance = self._static_torque(x)[1:]
        w = casadi.vertcat(a, fiber)
        solver = casadi.nlpsol("jump_static_crouch", "ipopt",
                               {"x": w, "f": casadi.sumsqr(a),
                                "g": casadi.vertcat(balance / 100.0, self.residual(x, u))},
                               {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                                "ipopt.tol": 1e-12, "error_on_fail": False})
        start_activation = np.full(n, 0.2)
        q0 = np.concatenate([[foot], self.crouch[1:]])
        start = np.concatenate([start_activation,
                                self.equilibrium_fiber_lengths(q0, start_activation)])
        lower = np.concatenate([np.full(n, spec.minimum_activation), np.full(n, 0.3)])
        upper = np.concatenate([np.ones(n), np.full(n, 1.8)])
        result = solver(x0=start, lbx=lower, ubx=upper, lbg=0.0, ubg=0.0)
        if not solver.stats()["success"]:
            raise DataError("jump: no activations hold the crouch statically "
                            f"({solver.stats()['return_status']}); change the crouch posture")
        values = np.asarray(result["x"]).reshape(-1)
        values[:n] = np.clip(values[:n], spec.minimum_activation, 1.0)  # IPOPT's bound slack
        return np.concatenate([q0, np.zeros(3), values])

    def _static_torque(self, x):
        """(3,) generalized force left unbalanced at rest: M q̈ of the explicit dynamics with
        q̇ = 0 (zero exactly when the state is static)."""
        q = x[0:3]
        mass = mass_matrix_function(self.skeleton)(q)
        u = casadi.vertcat(x[6:6 + self.n_muscles], casadi.SX.zeros(self.n_muscles)) \
            if isinstance(x, casadi.SX) else np.concatenate([x[6:6 + self.n_muscles],
                                                              np.zeros(self.n_muscles)])
        qdd = self.dynamics(x, u)[3:6]
        return casadi.mtimes(mass, qdd) if isinstance(x, casadi.SX) else \
            np.asarray(mass @ np.asarray(qdd)).reshape(-1)


@functools.lru_cache(maxsize=8)
def jump_model(spec: JumpSpec) -> JumpModel:
    """The cached :class:`JumpModel` of ``spec``."""
    return JumpModel(spec)
