"""OpenSim ``Millard2012EquilibriumMuscle``: four quintic-Bezier curves, OpenSim's
finalize-time adjustments and its StaticOptimization quirks."""

from __future__ import annotations

import functools
from typing import Any

import casadi as ca

from staticdyn.model.muscles.base import MuscleModel
from staticdyn.model.muscles.curves import SmoothSegmentedFunction
from staticdyn.model.muscles.numeric import SIMTK_SIGNIFICANT_REAL, Numeric, _clamp, _method
from staticdyn.model.muscles.parameters import Millard2012EquilibriumMuscleParameters
from staticdyn.model.muscles.pennation import FixedWidthPennation


@functools.lru_cache(maxsize=256)
def _cached_curve(kind: str, parameters: Any) -> SmoothSegmentedFunction:
    if kind == "inverse":
        return parameters.inverse_curve()
    return parameters.curve()


class Millard2012EquilibriumModel(MuscleModel):
    """OpenSim ``Millard2012EquilibriumMuscle`` (quintic Bezier curves).

    All methods use the curve parameters *after* OpenSim's finalize-time
    adjustments (:meth:`Millard2012EquilibriumMuscleParameters.effective`).
    """

    opensim_class_name = "Millard2012EquilibriumMuscle"
    parameters_type = Millard2012EquilibriumMuscleParameters

    @staticmethod
    def curves(
        params: Millard2012EquilibriumMuscleParameters,
    ) -> dict[str, SmoothSegmentedFunction]:
        """The effective curves: active/passive force-length, f_V, its inverse, tendon."""
        effective = params.effective()
        return {
            "active_force_length": _cached_curve("curve", effective.active_force_length_curve),
            "force_velocity": _cached_curve("curve", effective.force_velocity_curve),
            "force_velocity_inverse": _cached_curve(
                "inverse", params.inverse_force_velocity_parameters()
            ),
            "fiber_force_length": _cached_curve("curve", effective.fiber_force_length_curve),
            "tendon_force_length": _cached_curve("curve", effective.tendon_force_length_curve),
        }

    def _damping(self, params: Millard2012EquilibriumMuscleParameters) -> float:
        return params.effective().fiber_damping

    @_method
    def active_force_length_multiplier(
        self, params: Millard2012EquilibriumMuscleParameters, normalized_fiber_length: Numeric
    ) -> Numeric:
        """``ActiveForceLengthCurve::calcValue`` (Millard 2013 Fig. 2)."""
        return self.curves(params)["active_force_length"].value(normalized_fiber_length)

    @_method
    def passive_force_length_multiplier(
        self, params: Millard2012EquilibriumMuscleParameters, normalized_fiber_length: Numeric
    ) -> Numeric:
        """``FiberForceLengthCurve::calcValue``."""
        return self.curves(params)["fiber_force_length"].value(normalized_fiber_length)

    @_method
    def force_velocity_multiplier(
        self,
        params: Millard2012EquilibriumMuscleParameters,
        normalized_fiber_velocity: Numeric,
        activation: Numeric = 1.0,
    ) -> Numeric:
        """``ForceVelocityCurve::calcValue`` (activation is not used)."""
        return self.curves(params)["force_velocity"].value(
            normalized_fiber_velocity + 0.0 * activation
        )

    @_method
    def normalized_fiber_velocity(
        self,
        params: Millard2012EquilibriumMuscleParameters,
        force_velocity_multiplier: Numeric,
        activation: Numeric = 1.0,
    ) -> Numeric:
        """The muscle's ``fvInvCurve`` (``ForceVelocityInverseCurve`` with slopes at
        vmax of half the near-vmax slopes); the exact inverse of f_V only between
        the near-vmax points (v~ in [-0.9, 0.9])."""
        return self.curves(params)["force_velocity_inverse"].value(
            force_velocity_multiplier + 0.0 * activation
        )

    @_method
    def tendon_force_length_multiplier(
        self, params: Millard2012EquilibriumMuscleParameters, normalized_tendon_length: Numeric
    ) -> Numeric:
        """``TendonForceLengthCurve::calcValue``."""
        return self.curves(params)["tendon_force_length"].value(normalized_tendon_length)

    @staticmethod
    def minimum_fiber_length(params: Millard2012EquilibriumMuscleParameters) -> float:
        """``m_minimumFiberLength``: max(SignificantReal, l_min,active l_opt, pennation min)."""
        pennation = FixedWidthPennation(
            params.optimal_fiber_length,
            params.pennation_angle_at_optimal,
            params.maximum_pennation_angle,
        )
        active_minimum = (
            params.active_force_length_curve.min_norm_active_fiber_length
            * params.optimal_fiber_length
        )
        candidates = (SIMTK_SIGNIFICANT_REAL, active_minimum, pennation.minimum_fiber_length)
        if any(isinstance(c, ca.SX | ca.MX) for c in candidates):  # a designed model's l_opt
            return ca.fmax(ca.fmax(candidates[0], candidates[1]), candidates[2])
        return max(candidates)

    @_method
    def rigid_tendon_fiber_state(
        self,
        params: Millard2012EquilibriumMuscleParameters,
        muscle_tendon_length: Numeric,
        lengthening_speed: Numeric,
    ) -> tuple[Numeric, Numeric, Numeric]:
        """Rigid-tendon fiber state of ``calcMuscleLengthInfo``/``calcFiberVelocityInfo``.

        l_M = clampFiberLength(calcFiberLength(l_MT, l_s)); v_M = v_MT cos(alpha),
        set to zero if the tendon buckles (l_T < l_s) or the fiber is clamped
        at its minimum length while shortening (``isFiberStateClamped``).

        Returns
        -------
        normalized_fiber_length, normalized_fiber_velocity, cos_pennation : same shape
        """
        pennation = self._pennation(params)
        minimum = self.minimum_fiber_length(params)
        fiber_length = ca.fmax(
            pennation.fiber_length(muscle_tendon_length, params.tendon_slack_length), minimum
        )
        cos_pennation = pennation.cos_pennation_angle(fiber_length)
        tendon_length = muscle_tendon_length - fiber_length * cos_pennation
        velocity = (
            lengthening_speed
            * cos_pennation
            / (params.optimal_fiber_length * params.max_contraction_velocity)
        )
        buckling = tendon_length < params.tendon_slack_length - SIMTK_SIGNIFICANT_REAL
        clamped = ca.logic_or(
            ca.logic_and(fiber_length <= minimum, velocity <= 0.0), fiber_length < minimum
        )
        velocity = ca.if_else(ca.logic_or(buckling, clamped), 0.0, velocity)
        return fiber_length / params.optimal_fiber_length, velocity, cos_pennation

    @_method
    def muscle_tendon_force(
        self,
        params: Millard2012EquilibriumMuscleParameters,
        activation: Numeric,
        muscle_tendon_length: Numeric,
        lengthening_speed: Numeric,
    ) -> Numeric:
        """Rigid-tendon tendon force; the fiber force is floored at zero by saturating
        the damping force, as ``calcMuscleDynamicsInfo`` does for a rigid tendon (N)."""
        length, velocity, cos_pennation = self.rigid_tendon_fiber_state(
            params, muscle_tendon_length, lengthening_speed
        )
        fiber_force = params.max_isometric_force * (
            _clamp(activation, params.minimum_activation, 1.0)
            * self.active_force_length_multiplier(params, length)
            * self.force_velocity_multiplier(params, velocity)
            + self.passive_force_length_multiplier(params, length)
            + self._damping(params) * velocity
        )
        return ca.fmax(fiber_force, 0.0) * cos_pennation

    @_method
    def static_optimization_force_per_activation(
        self,
        params: Millard2012EquilibriumMuscleParameters,
        muscle_tendon_length: Numeric,
        lengthening_speed: Numeric,
    ) -> Numeric:
        """``calcInextensibleTendonActiveFiberForce(s, 1.0)`` as OpenSim 4.6 computes it.

        l_M = calcFiberLength(l_MT, l_s) (not clamped), v_M = v_MT cos(alpha(l_M));
        result F0 f_L(l~_M) f_V(v~_M) cos(alpha*), zero if l_M <= minimum fiber
        length.  OpenSim's ``calcActiveFiberForceAlongTendon`` evaluates the
        pennation angle alpha* at the *normalized* fiber length passed as metres
        (``calcPennationAngle(lceN)``), which is reproduced here.
        """
        pennation = self._pennation(params)
        fiber_length = pennation.fiber_length(muscle_tendon_length, params.tendon_slack_length)
        cos_pennation = pennation.cos_pennation_angle(fiber_length)
        normalized_length = fiber_length / params.optimal_fiber_length
        normalized_velocity = (
            lengthening_speed
            * cos_pennation
            / (params.optimal_fiber_length * params.max_contraction_velocity)
        )
        cos_reported = pennation.cos_pennation_angle(normalized_length)
        force = (
            params.max_isometric_force
            * self.active_force_length_multiplier(params, normalized_length)
            * self.force_velocity_multiplier(params, normalized_velocity)
            * cos_reported
        )
        return ca.if_else(fiber_length <= self.minimum_fiber_length(params), 0.0, force)
