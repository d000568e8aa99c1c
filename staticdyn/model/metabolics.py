"""Muscle metabolic energy rates (W) as CasADi-compatible functions of the muscle state.

Three models, each a function of per-muscle excitation u, activation a, normalized fiber length
l̃ = l_M/l_opt, fiber velocity v_M (m/s, < 0 shortening), fiber force components (N) and muscle
parameters (arrays broadcast against the inputs, e.g. (n_muscles,) against
(n_frames, n_muscles) or an SX column of n_muscles):

**Bhargava et al. 2004, smoothed as OpenSim Moco's Bhargava2004SmoothedMuscleMetabolics**
(opensim-core ``OpenSim/Simulation/Model/Bhargava2004SmoothedMuscleMetabolics.cpp``, 4.6), see
:func:`bhargava2004_smoothed_rates`. With slow-twitch ratio r (0.5) the recruited fractions are
u_ST = r sin(π u/2) and u_FT = (1 − r)(1 − cos(π u/2)), and for muscle mass m (kg):

* activation Ȧ = m φ (A_ST u_ST + A_FT u_FT), φ = 1, A_ST = 40, A_FT = 133 W/kg;
* maintenance Ṁ = m g(l̃) (M_ST u_ST + M_FT u_FT), M_ST = 74, M_FT = 111 W/kg, g piecewise
  linear through (0, 0.5), (0.5, 0.5), (1, 1), (1.5, 0), (10, 0);
* shortening Ṡ = −α (v_M + ε), ε = 1e-16, with α = 0.25 F_M for v_M ≤ 0 and 0 otherwise
  (Anderson 1999), or, if ``use_force_dependent_shortening_prop_constant``,
  α = 0.16 F_iso + 0.18 F_M (v_M ≤ 0) and 0.157 F_M (v_M > 0) (Bhargava 2004); F_M = active +
  passive fiber force, F_iso = a f_L F0;
* mechanical work Ẇ = −F_CE v_M (F_CE the active fiber force; only v_M ≤ 0 if negative work is
  excluded);
* if ``forbid_negative_total_power``: Ṡ −= min(Ȧ + Ṁ + Ṡ + Ẇ, 0); the heat rate Ȧ + Ṁ + Ṡ is not
  allowed below 1 W/kg × m (``enforce_minimum_heat_rate_per_muscle``); Ė_m = heat + Ẇ;
* basal Ḃ = 1.2 W/kg × (body mass)^1, added only to the total.

With ``use_smoothing`` every switch "x if c ≤ 0 else y" becomes x + (y − x)(½ + ½ tanh(b c)),
b = 10 for the velocity (c in m/s, not normalized), power and heat-rate switches (c in W).
Moco's ``example2DWalkingMetabolics`` sets ``use_smoothing`` true and leaves everything else at
its default, in particular ``use_force_dependent_shortening_prop_constant`` false; those are the
defaults of :class:`Bhargava2004Settings`. Muscle mass is (F0/σ) ρ l_opt with specific tension
σ = 0.25 MPa and density ρ = 1059.7 kg/m³ (:func:`muscle_mass`).

**Umberger et al. 2003** (Comput Methods Biomech Biomed Eng 6:99), see :func:`umberger2003_rates`,
with aerobic factor S = 1.5, A = u if u > a else (u + a)/2, h_AM = 1.28·%FT + 25 W/kg,
ṽ = v_M/l_opt, ṽ_max,FT = ``max_contraction_velocity``, ṽ_max,ST = ṽ_max,FT/2.5,
α_S,FT = 153/ṽ_max,FT, α_S,ST = 100/ṽ_max,ST, α_L = 4 α_S,ST; all per kg of muscle:

* Ḣ_AM = S A^0.6 h_AM for l̃ ≤ 1, S A^0.6 (0.4 h_AM + 0.6 h_AM f_L) for l̃ > 1;
* Ḣ_SL = S A² [min(−α_S,ST ṽ, 100) %ST − α_S,FT ṽ %FT] for ṽ ≤ 0, S A α_L ṽ for ṽ > 0, times
  f_L for l̃ > 1 (the 100 W/kg limit on the slow-twitch term as OpenSim's
  Umberger2010MuscleMetabolicsProbe applies it);
* Ẇ = −F_CE v_M/m (negative work included in 2003); Ḣ_AM + Ḣ_SL ≥ 1 W/kg.

The Umberger 2010 variant (α_L = 0.3 α_S,ST, negative work excluded) is the same function with
``lengthening_coefficient=0.3, include_negative_mechanical_work=False``. OpenSim 4.6's
Umberger2010MuscleMetabolicsProbe ties α_L to its ``include_negative_mechanical_work``
property (true, the default: 4 α_S,ST and all work, i.e. Umberger 2003; false: 0.3 α_S,ST and
positive work only) and by default also turns on Bhargava recruitment and non-negative total
power (Uchida et al. 2016): both are options of :class:`Umberger2003Settings` (off by default).

**Umberger 2003 heat rates with Anderson 1999's shortening heat** (``"umberger_anderson"``,
:func:`umberger_anderson_rates`), our stand-in for the model Anderson & Pandy 2001 used. A&P 2001
(J Biomech 34:153, Eq. 7: Ė = Ḃ + Σ_m (Ȧ_m + Ṁ_m + Ṡ_m + Ẇ_m)) took it from Anderson 1999 /
Anderson & Pandy 2001 (J Biomech Eng 123:381), developed after Hatze & Buys 1977 and Mommaerts
1969. It is named for what it implements: the name ``"anderson1999"`` it carried before is a
deprecated alias (:func:`canonical_metabolics`). The equations of Anderson's dissertation
(Anderson 1999, "A dynamic optimization solution for a complete cycle of normal gait", Univ. of
Texas at Austin) and of the 2001 J Biomech Eng paper could NOT be found (searched: public code,
documentation and web pages). What was found, and used:

* shortening heat Ṡ = −0.25 F_M v_M for v_M ≤ 0, 0 for lengthening: OpenSim's Bhargava
  implementations state "this simpler value of alpha comes from Frank Anderson's 1999
  dissertation" (Bhargava2004SmoothedMuscleMetabolics.cpp, Bhargava2004MuscleMetabolicsProbe.h);
* the activation-heat decay function φ = 1 "as used by Anderson & Pandy (1999)" (same sources);
  the rest of the activation heat equation was not found.

Not found, replaced by the Umberger 2003 form: the activation and maintenance heat rates (Ȧ + Ṁ
is Umberger's combined Ḣ_AM, reported as ``activation_maintenance``), the mechanical work rate's
treatment of negative work (included, as Umberger 2003), and the basal rate's value (1.2 W/kg,
the standing value OpenSim attributes to Umberger 2003 p. 105). Umberger's 1 W/kg minimum heat
rate is off by default for this model (A&P Eq. 7 has no such clamp).

This module stays whole: the three models share the muscle parameters, the smoothed switches
and the documentation of their equations above, and the model-level function dispatches among
them.

Every ``*_rates`` function returns a dict of per-muscle rates in W with the shape of the
broadcast inputs (NumPy for numeric inputs, CasADi expressions for symbolic ones); ``total`` is
the muscle's Ė_m (no basal). :func:`metabolic_rate_function` builds a ``casadi.Function`` for a
model's muscle set that also returns the whole-body total (W, basal included).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import casadi
import numpy as np

from staticdyn.model.activation import elementwise
from staticdyn.model.model import Model
from staticdyn.model.parametric import design_inputs, is_symbolic, muscle_values, total_mass

__all__ = [
    "UmbergerAndersonSettings",
    "Bhargava2004Settings",
    "MetabolicMuscleParameters",
    "Umberger2003Settings",
    "umberger_anderson_rates",
    "basal_rate",
    "bhargava2004_smoothed_rates",
    "fiber_length_dependence",
    "metabolic_rate_function",
    "muscle_mass",
    "umberger2003_rates",
    "UmbergerAndersonSettings",
    "umberger_anderson_rates",
]

#: Specific tension of mammalian muscle, Pa (OpenSim metabolics default).
SPECIFIC_TENSION = 0.25e6
#: Density of mammalian muscle, kg/m³ (OpenSim metabolics default).
MUSCLE_DENSITY = 1059.7
#: Small velocity added in Bhargava2004SmoothedMuscleMetabolics, m/s.
_EPSILON = 1e-16


# ----------------------------------------------------------------------------------------------
# parameters
# ----------------------------------------------------------------------------------------------
def muscle_mass(max_isometric_force: Any, optimal_fiber_length: Any,
                specific_tension: float = SPECIFIC_TENSION,
                density: float = MUSCLE_DENSITY) -> Any:
    """Muscle mass (F0/σ) ρ l_opt, kg (PCSA × density × optimal fiber length).

    Parameters
    ----------
    max_isometric_force : F0, N, any shape.
    optimal_fiber_length : l_opt, m, same shape.
    specific_tension : σ, Pa.
    density : ρ, kg/m³.
    """
    if is_symbolic(max_isometric_force) or is_symbolic(optimal_fiber_length):
        return max_isometric_force / specific_tension * density * optimal_fiber_length
    return np.asarray(max_isometric_force) / specific_tension * density * np.asarray(
        optimal_fiber_length)


@dataclass(frozen=True)
class MetabolicMuscleParameters:
    """Per-muscle metabolic parameters, each an (n_muscles,) array.

    ``muscle_mass`` (kg), ``max_isometric_force`` (N), ``optimal_fiber_length`` (m),
    ``max_contraction_velocity`` (l_opt/s), ``ratio_slow_twitch_fibers`` (0-1) and Bhargava's
    activation/maintenance constants (W/kg).
    """

    names: tuple[str, ...]
    muscle_mass: np.ndarray
    max_isometric_force: np.ndarray
    optimal_fiber_length: np.ndarray
    max_contraction_velocity: np.ndarray
    ratio_slow_twitch_fibers: np.ndarray
    activation_constant_slow_twitch: np.ndarray = field(default=None)  # type: ignore[assignment]
    activation_constant_fast_twitch: np.ndarray = field(default=None)  # type: ignore[assignment]
    maintenance_constant_slow_twitch: np.ndarray = field(default=None)  # type: ignore[assignment]
    maintenance_constant_fast_twitch: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = len(self.names)
        defaults = {"activation_constant_slow_twitch": 40.0,
                    "activation_constant_fast_twitch": 133.0,
                    "maintenance_constant_slow_twitch": 74.0,
                    "maintenance_constant_fast_twitch": 111.0}
        for item in fields(self):
            if item.name == "names":
                continue
            value = getattr(self, item.name)
            if value is None:
                value = defaults[item.name]
            if is_symbolic(value):  # a designed model's (n,) SX of its design parameters
                continue
            array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
            object.__setattr__(self, item.name, array)

    @classmethod
    def from_model(cls, model: Model, ratio_slow_twitch_fibers: Any = 0.5,
                   specific_tension: Any = SPECIFIC_TENSION,
                   density: float = MUSCLE_DENSITY) -> MetabolicMuscleParameters:
        """Parameters of every muscle of ``model`` with OpenSim's defaults (mass from
        specific tension and density, as ``Bhargava2004SmoothedMuscleMetabolics::addMuscle``)."""
        force = muscle_values(model, "max_isometric_force")
        length = muscle_values(model, "optimal_fiber_length")
        velocity = np.array([float(m.parameters.get("max_contraction_velocity", 10.0))
                             for m in model.muscles])
        mass = muscle_mass(force, length, np.asarray(specific_tension, dtype=float), density)
        return cls(model.muscle_names, mass, force, length, velocity,
                   np.asarray(ratio_slow_twitch_fibers, dtype=float))

    def bhargava_arguments(self) -> dict[str, np.ndarray]:
        """Keyword arguments of :func:`bhargava2004_smoothed_rates`."""
        return {"muscle_mass": self.muscle_mass,
                "max_isometric_force": self.max_isometric_force,
                "ratio_slow_twitch_fibers": self.ratio_slow_twitch_fibers,
                "activation_constant_slow_twitch": self.activation_constant_slow_twitch,
                "activation_constant_fast_twitch": self.activation_constant_fast_twitch,
                "maintenance_constant_slow_twitch": self.maintenance_constant_slow_twitch,
                "maintenance_constant_fast_twitch": self.maintenance_constant_fast_twitch}

    def umberger_arguments(self) -> dict[str, np.ndarray]:
        """Keyword arguments of :func:`umberger2003_rates` and :func:`umberger_anderson_rates`."""
        return {"muscle_mass": self.muscle_mass,
                "optimal_fiber_length": self.optimal_fiber_length,
                "max_contraction_velocity": self.max_contraction_velocity,
                "ratio_slow_twitch_fibers": self.ratio_slow_twitch_fibers}


@dataclass(frozen=True)
class Bhargava2004Settings:
    """Properties of OpenSim's Bhargava2004SmoothedMuscleMetabolics (names as there).

    Defaults are OpenSim 4.6's except ``use_smoothing`` (True, as Moco's
    ``example2DWalkingMetabolics`` sets it; OpenSim's default is False). Smoothing constants:
    ``velocity_smoothing`` 1/(m/s), ``power_smoothing`` and ``heat_rate_smoothing`` 1/W; basal
    rate ``basal_coefficient`` × mass^``basal_exponent`` (W, mass in kg). Only the ``tanh``
    smoothing type is implemented (OpenSim's alternative ``huber`` is not).
    """

    use_smoothing: bool = True
    velocity_smoothing: float = 10.0
    power_smoothing: float = 10.0
    heat_rate_smoothing: float = 10.0
    use_force_dependent_shortening_prop_constant: bool = False
    include_negative_mechanical_work: bool = True
    forbid_negative_total_power: bool = True
    enforce_minimum_heat_rate_per_muscle: bool = True
    basal_coefficient: float = 1.2
    basal_exponent: float = 1.0
    muscle_effort_scaling_factor: float = 1.0


@dataclass(frozen=True)
class Umberger2003Settings:
    """Options of :func:`umberger2003_rates`.

    ``aerobic_factor`` S (1.5 aerobic, 1.0 anaerobic); ``lengthening_coefficient`` α_L/α_S,ST
    (4.0 in Umberger 2003, 0.3 in Umberger 2010); ``include_negative_mechanical_work`` (2003:
    True, 2010: False); ``enforce_minimum_heat_rate`` (Ḣ_AM + Ḣ_SL ≥ 1 W/kg);
    ``slow_twitch_shortening_limit`` W/kg (``None``: no limit); ``smoothing``: ``None`` for the
    exact switches, or b for tanh switches ½ + ½ tanh(b x) on u − a, l̃ − 1 and ṽ (1/(l_opt/s))
    and on the heat-rate minimum and power clamp (1/(W/kg)); basal rate as in
    Bhargava2004Settings. Two later additions (Uchida et al. 2016, as OpenSim's
    Umberger2010MuscleMetabolicsProbe has them, both on by default there, off here):
    ``use_bhargava_recruitment_model`` (%ST/100 replaced by u_ST/(u_ST + u_FT) with Bhargava's
    recruitment, 1 at u = 0) and ``forbid_negative_total_power`` (Ḣ_SL −= min(Ḣ_AM + Ḣ_SL + Ẇ,
    0), before the heat-rate minimum).
    """

    aerobic_factor: float = 1.5
    lengthening_coefficient: float = 4.0
    include_negative_mechanical_work: bool = True
    enforce_minimum_heat_rate: bool = True
    slow_twitch_shortening_limit: float | None = 100.0
    smoothing: float | None = None
    use_bhargava_recruitment_model: bool = False
    forbid_negative_total_power: bool = False
    basal_coefficient: float = 1.2
    basal_exponent: float = 1.0


@dataclass(frozen=True)
class UmbergerAndersonSettings:
    """Options of :func:`umberger_anderson_rates` (see the module doc for what is Anderson's).

    ``shortening_coefficient`` 0.25 (Anderson 1999, via OpenSim); the rest as
    :class:`Umberger2003Settings` (Umberger 2003 forms), minimum heat rate (1 W/kg) off.
    ``smoothing`` b: tanh switches on u − a and l̃ − 1 (Ḣ_AM), on v_M in m/s (shortening heat,
    negative work) and on the heat minimum (1/W); ``None`` for exact switches.
    """

    shortening_coefficient: float = 0.25
    aerobic_factor: float = 1.5
    include_negative_mechanical_work: bool = True
    enforce_minimum_heat_rate: bool = False
    smoothing: float | None = None
    basal_coefficient: float = 1.2
    basal_exponent: float = 1.0


def basal_rate(body_mass: float, coefficient: float = 1.2, exponent: float = 1.0) -> float:
    """Whole-body basal metabolic rate Ḃ = coefficient × body_mass^exponent, W (mass in kg)."""
    return coefficient * body_mass**exponent


# ----------------------------------------------------------------------------------------------
# switches
# ----------------------------------------------------------------------------------------------
def _conditional(condition: Any, left: Any, right: Any, smoothing: float | None) -> Any:
    """``left if condition <= 0 else right``, or its tanh blend (OpenSim m_conditional)."""
    if smoothing is None:
        return casadi.if_else(condition <= 0, left, right)
    step = 0.5 + 0.5 * casadi.tanh(smoothing * condition)  # smoothed binary
    return left + (right - left) * step


def _fiber_length_dependence(x: Any) -> Any:
    return (0.5 + (casadi.fmin(casadi.fmax(x, 0.5), 1.0) - 0.5)
            - 2.0 * (casadi.fmin(casadi.fmax(x, 1.0), 1.5) - 1.0))


@elementwise
def fiber_length_dependence(normalized_fiber_length: Any) -> Any:
    """Bhargava's maintenance-heat fiber-length factor g(l̃): OpenSim's PiecewiseLinearFunction
    through (0, 0.5), (0.5, 0.5), (1, 1), (1.5, 0), (10, 0), flat beyond the ends."""
    return _fiber_length_dependence(normalized_fiber_length)


# ----------------------------------------------------------------------------------------------
# Bhargava 2004 (Moco smoothed)
# ----------------------------------------------------------------------------------------------
@elementwise
def bhargava2004_smoothed_rates(
    excitation: Any,
    activation: Any,
    normalized_fiber_length: Any,
    fiber_velocity: Any,
    active_fiber_force: Any,
    passive_fiber_force: Any,
    active_force_length_multiplier: Any,
    *,
    muscle_mass: Any,
    max_isometric_force: Any,
    ratio_slow_twitch_fibers: Any = 0.5,
    activation_constant_slow_twitch: Any = 40.0,
    activation_constant_fast_twitch: Any = 133.0,
    maintenance_constant_slow_twitch: Any = 74.0,
    maintenance_constant_fast_twitch: Any = 111.0,
    settings: Bhargava2004Settings | None = None,
) -> dict[str, Any]:
    """Per-muscle rates of Bhargava et al. 2004 as Moco's Bhargava2004SmoothedMuscleMetabolics.

    Parameters
    ----------
    excitation, activation : u, a (dimensionless), any shape.
    normalized_fiber_length : l̃ = l_M/l_opt.
    fiber_velocity : v_M, m/s (negative when shortening).
    active_fiber_force : F_CE = a f_L f_V F0 along the fiber, N.
    passive_fiber_force : passive fiber force along the fiber (elastic + damping), N.
    active_force_length_multiplier : f_L.
    muscle_mass : m, kg; max_isometric_force : F0, N; ratio_slow_twitch_fibers : r;
        activation/maintenance constants, W/kg (each broadcast against the inputs).
    settings : :class:`Bhargava2004Settings` (Moco example's by default).

    Returns
    -------
    dict of ``activation``, ``maintenance``, ``shortening`` (after the non-negative-power
    adjustment), ``mechanical_work`` and ``total`` (heat, after the minimum, + work), W.
    """
    settings = settings or Bhargava2004Settings()
    smoothing = settings.use_smoothing
    velocity_b = settings.velocity_smoothing if smoothing else None
    power_b = settings.power_smoothing if smoothing else None
    heat_b = settings.heat_rate_smoothing if smoothing else None
    scale = settings.muscle_effort_scaling_factor
    a = scale * activation
    u = scale * excitation
    active = scale * active_fiber_force
    total_fiber_force = active + passive_fiber_force
    v = fiber_velocity
    r = ratio_slow_twitch_fibers
    slow = r * casadi.sin(0.5 * math.pi * u)  # slow-twitch recruitment
    fast = (1 - r) * (1 - casadi.cos(0.5 * math.pi * u))  # fast-twitch recruitment
    isometric_force = a * active_force_length_multiplier * max_isometric_force  # F_iso

    activation_heat = muscle_mass * 1.0 * (activation_constant_slow_twitch * slow
                                           + activation_constant_fast_twitch * fast)  # φ = 1
    maintenance_heat = muscle_mass * _fiber_length_dependence(normalized_fiber_length) * (
        maintenance_constant_slow_twitch * slow + maintenance_constant_fast_twitch * fast)
    if settings.use_force_dependent_shortening_prop_constant:
        # always tanh-smoothed when smoothing is on (OpenSim m_tanh_conditional)
        alpha = _conditional(v + _EPSILON, 0.16 * isometric_force + 0.18 * total_fiber_force,
                             0.157 * total_fiber_force, velocity_b)  # Bhargava 2004
    else:
        alpha = _conditional(v + _EPSILON, 0.25 * total_fiber_force, 0.0,
                             velocity_b)  # Anderson 1999
    shortening_heat = -alpha * (v + _EPSILON)
    if settings.include_negative_mechanical_work:
        work = -active * v
    else:
        work = _conditional(v + _EPSILON, -active * v, 0.0, velocity_b)
    if settings.forbid_negative_total_power:
        before = activation_heat + maintenance_heat + shortening_heat + work
        shortening_heat = shortening_heat - _conditional(-before, 0.0, before, power_b)
    heat = activation_heat + maintenance_heat + shortening_heat
    if settings.enforce_minimum_heat_rate_per_muscle:
        heat = _conditional(-heat + muscle_mass, heat, muscle_mass, heat_b)  # ≥ 1 W/kg
    return {"activation": activation_heat, "maintenance": maintenance_heat,
            "shortening": shortening_heat, "mechanical_work": work, "total": heat + work}


# ----------------------------------------------------------------------------------------------
# Umberger 2003
# ----------------------------------------------------------------------------------------------
def _step(x: Any, smoothing: float | None) -> Any:
    """1 where x > 0 else 0, or ½ + ½ tanh(b x)."""
    if smoothing is None:
        return casadi.if_else(x > 0, 1.0, 0.0)
    return 0.5 + 0.5 * casadi.tanh(smoothing * x)


def _umberger_activation_maintenance(u: Any, a: Any, lengths: Any, fl: Any, r: Any,
                                     aerobic_factor: float, smoothing: float | None) -> Any:
    """Ḣ_AM (W/kg), the activation scaling A and the l̃ > 1 switch (Umberger 2003)."""
    scaling = (u + a) / 2 + (u - (u + a) / 2) * _step(u - a, smoothing)  # A
    rate = 128.0 * (1 - r) + 25.0  # h_AM = 1.28 %FT + 25, W/kg
    descending = _step(lengths - 1.0, smoothing)
    factor = 1.0 + descending * (0.4 + 0.6 * fl - 1.0)  # 0.4 + 0.6 F_iso for l̃ > 1
    return aerobic_factor * scaling**0.6 * rate * factor, scaling, descending


@elementwise
def umberger2003_rates(
    excitation: Any,
    activation: Any,
    normalized_fiber_length: Any,
    fiber_velocity: Any,
    active_fiber_force: Any,
    active_force_length_multiplier: Any,
    *,
    muscle_mass: Any,
    optimal_fiber_length: Any,
    max_contraction_velocity: Any = 10.0,
    ratio_slow_twitch_fibers: Any = 0.5,
    settings: Umberger2003Settings | None = None,
) -> dict[str, Any]:
    """Per-muscle rates of Umberger et al. 2003, W.

    Parameters
    ----------
    excitation, activation, normalized_fiber_length, fiber_velocity (m/s),
    active_fiber_force (N), active_force_length_multiplier (f_L = F_iso of Umberger) :
        any shape.
    muscle_mass : kg; optimal_fiber_length : m; max_contraction_velocity : l_opt/s (the
        fast-twitch maximum); ratio_slow_twitch_fibers : %ST/100.
    settings : :class:`Umberger2003Settings`.

    Returns
    -------
    dict of ``activation_maintenance``, ``shortening`` (shortening/lengthening heat),
    ``mechanical_work`` and ``total`` (heat after the minimum + work), W.
    """
    settings = settings or Umberger2003Settings()
    b = settings.smoothing
    r = ratio_slow_twitch_fibers
    if settings.use_bhargava_recruitment_model:  # Uchida 2016, as OpenSim's probe
        slow = r * casadi.sin(0.5 * math.pi * excitation)
        fast = (1 - r) * (1 - casadi.cos(0.5 * math.pi * excitation))
        resting = excitation == 0
        r = casadi.if_else(resting, 1.0, slow / (slow + fast + resting))
    am, scaling, descending = _umberger_activation_maintenance(
        excitation, activation, normalized_fiber_length, active_force_length_multiplier, r,
        settings.aerobic_factor, b)
    velocity = fiber_velocity / optimal_fiber_length  # ṽ, l_opt/s
    fast_max = max_contraction_velocity
    slow_max = fast_max / 2.5
    alpha_fast = 153.0 / fast_max  # Umberger 2003: α_S(FT)
    alpha_slow = 100.0 / slow_max  # α_S(ST) = 4 × 25 / ṽ_max(ST)
    slow_term = -alpha_slow * velocity
    if settings.slow_twitch_shortening_limit is not None:
        slow_term = casadi.fmin(slow_term, settings.slow_twitch_shortening_limit)
    shortening = settings.aerobic_factor * scaling**2 * (
        slow_term * r - alpha_fast * velocity * (1 - r))  # ṽ ≤ 0
    lengthening = (settings.aerobic_factor * scaling
                   * settings.lengthening_coefficient * alpha_slow * velocity)  # ṽ > 0
    lengthens = _step(velocity, b)
    heat_sl = shortening + (lengthening - shortening) * lengthens
    heat_sl = heat_sl * (1.0 + descending * (active_force_length_multiplier - 1.0))
    work = -active_fiber_force * fiber_velocity / muscle_mass  # W/kg
    if not settings.include_negative_mechanical_work:
        work = work * (1.0 - lengthens)
    if settings.forbid_negative_total_power:
        before = am + heat_sl + work
        heat_sl = heat_sl - before * _step(-before, b)
    heat = am + heat_sl
    if settings.enforce_minimum_heat_rate:
        heat = heat + (1.0 - heat) * _step(1.0 - heat, b)  # Umberger 2003 p. 104: ≥ 1 W/kg
    return {"activation_maintenance": am * muscle_mass, "shortening": heat_sl * muscle_mass,
            "mechanical_work": work * muscle_mass, "total": (heat + work) * muscle_mass}


# ----------------------------------------------------------------------------------------------
# Anderson 1999 / Anderson & Pandy 2001
# ----------------------------------------------------------------------------------------------
@elementwise
def umberger_anderson_rates(
    excitation: Any,
    activation: Any,
    normalized_fiber_length: Any,
    fiber_velocity: Any,
    active_fiber_force: Any,
    passive_fiber_force: Any,
    active_force_length_multiplier: Any,
    *,
    muscle_mass: Any,
    optimal_fiber_length: Any = 1.0,
    max_contraction_velocity: Any = 10.0,
    ratio_slow_twitch_fibers: Any = 0.5,
    settings: UmbergerAndersonSettings | None = None,
) -> dict[str, Any]:
    """Per-muscle Ȧ + Ṁ, Ṡ and Ẇ of A&P 2001 Eq. 7, W (see the module doc for sources).

    Parameters
    ----------
    excitation, activation, normalized_fiber_length, fiber_velocity (m/s),
    active_fiber_force (N), passive_fiber_force (N), active_force_length_multiplier :
        any shape.
    muscle_mass : kg; ratio_slow_twitch_fibers : %ST/100 (for the Umberger Ḣ_AM);
        optimal_fiber_length, max_contraction_velocity : accepted for a common signature with
        :func:`umberger2003_rates`, unused.
    settings : :class:`UmbergerAndersonSettings`.

    Returns
    -------
    dict of ``activation_maintenance`` (NOT FOUND for Anderson: Umberger 2003's Ḣ_AM × m),
    ``shortening`` (Anderson 1999: −0.25 (F_CE + F_PE) v_M when shortening), ``mechanical_work``
    (−F_CE v_M, negative work included as Umberger 2003) and ``total``, W.
    """
    settings = settings or UmbergerAndersonSettings()
    b = settings.smoothing
    am, _, _ = _umberger_activation_maintenance(
        excitation, activation, normalized_fiber_length, active_force_length_multiplier,
        ratio_slow_twitch_fibers, settings.aerobic_factor, b)
    activation_maintenance = am * muscle_mass
    shortens = 1.0 - _step(fiber_velocity, b)
    total_fiber_force = active_fiber_force + passive_fiber_force
    shortening = -settings.shortening_coefficient * total_fiber_force * fiber_velocity * shortens
    work = -active_fiber_force * fiber_velocity
    if not settings.include_negative_mechanical_work:
        work = work * shortens
    heat = activation_maintenance + shortening
    if settings.enforce_minimum_heat_rate:
        heat = heat + (muscle_mass - heat) * _step(muscle_mass - heat, b)
    return {"activation_maintenance": activation_maintenance, "shortening": shortening,
            "mechanical_work": work, "total": heat + work}


# ----------------------------------------------------------------------------------------------
# model-level function
# ----------------------------------------------------------------------------------------------
#: Deprecated names of metabolic models → the model they name, with why.
METABOLIC_ALIASES = {
    "anderson1999": ("umberger_anderson",
                     "'anderson1999' is a deprecated alias of 'umberger_anderson': Umberger "
                     "2003's heat rates with Anderson 1999's shortening heat; Anderson's own "
                     "activation and maintenance equations are not public"),
}
#: The metabolic models, by name.
METABOLIC_MODELS = ("bhargava2004", "umberger2003", "umberger_anderson")


def canonical_metabolics(kind: str, *, warn: bool = True) -> str:
    """The model ``kind`` names (a deprecated alias gives its model and, with ``warn``, a
    DeprecationWarning saying so); an unknown name raises ValueError."""
    if kind in METABOLIC_ALIASES:
        model, why = METABOLIC_ALIASES[kind]
        if warn:
            import warnings

            warnings.warn(why, DeprecationWarning, stacklevel=2)
        return model
    if kind not in METABOLIC_MODELS:
        raise ValueError(f"unknown metabolics model {kind!r}; expected one of "
                         f"{', '.join(METABOLIC_MODELS)}")
    return kind


def metabolic_rate_function(
    model: Model,
    kind: str = "bhargava2004",
    settings: Bhargava2004Settings | Umberger2003Settings | UmbergerAndersonSettings | None = None,
    muscles: MetabolicMuscleParameters | None = None,
    body_mass: float | None = None,
) -> casadi.Function:
    """``casadi.Function`` of a model's muscle set → whole-body and per-muscle rates.

    Inputs (each (n_muscles,), model muscle order): ``excitation``, ``activation``,
    ``normalized_fiber_length``, ``fiber_velocity`` m/s, ``active_fiber_force`` N,
    ``passive_fiber_force`` N, ``active_force_length_multiplier``. Outputs: ``total`` (1,) W =
    basal + Σ muscles; ``muscle_rates`` (n_muscles,) W (no basal); ``basal`` (1,) W.

    Parameters
    ----------
    model : the model (its muscles and total mass).
    kind : ``"bhargava2004"``, ``"umberger2003"`` or ``"umberger_anderson"`` (the deprecated
        alias ``"anderson1999"`` too).
    settings : the matching settings dataclass (defaults if None).
    muscles : per-muscle parameters (``MetabolicMuscleParameters.from_model(model)`` if None).
    body_mass : kg for the basal rate (``model.total_mass`` if None).

    A designed model's function (muscle masses and body mass expressions of its design
    parameters) takes ``design`` (n_design,) last.
    """
    defaults = {"bhargava2004": Bhargava2004Settings, "umberger2003": Umberger2003Settings,
                "umberger_anderson": UmbergerAndersonSettings}
    kind = canonical_metabolics(kind)
    settings = settings or defaults[kind]()
    muscles = muscles or MetabolicMuscleParameters.from_model(model)
    n = len(muscles.names)
    names = ["excitation", "activation", "normalized_fiber_length", "fiber_velocity",
             "active_fiber_force", "passive_fiber_force", "active_force_length_multiplier"]
    symbols = [casadi.SX.sym(name, n) for name in names]
    u, a, lengths, velocity, active, passive, fl = symbols
    if kind == "bhargava2004":
        rates = bhargava2004_smoothed_rates(u, a, lengths, velocity, active, passive, fl,
                                            settings=settings, **muscles.bhargava_arguments())
    elif kind == "umberger2003":
        rates = umberger2003_rates(u, a, lengths, velocity, active, fl, settings=settings,
                                   **muscles.umberger_arguments())
    else:
        rates = umberger_anderson_rates(u, a, lengths, velocity, active, passive, fl,
                                   settings=settings, **muscles.umberger_arguments())
    mass = total_mass(model) if body_mass is None else body_mass
    basal = basal_rate(mass, settings.basal_coefficient, settings.basal_exponent)
    per_muscle = rates["total"]
    total = basal + casadi.sum1(per_muscle)
    extra, extra_names = design_inputs(model)
    return casadi.Function(f"metabolic_rate_{kind}", [*symbols, *extra],
                           [total, per_muscle, casadi.SX(basal)],
                           [*names, *extra_names], ["total", "muscle_rates", "basal"])
