"""Design parameters of a model: segment scale factors and muscle PCSA factors (issue 16).

A :class:`DesignSpace` names the design variables: per segment group three scale factors
(s_x, s_y, s_z) of its bodies' frames, per muscle group one PCSA factor. The left and right
bodies (muscles) of a segment (muscle) share one group, so a design is left/right symmetric.
:func:`designed_model` returns the model with its numbers as CasADi SX expressions of the
design vector ``p`` (registered in :mod:`staticdyn.model.parametric`): every model builder
(kinematics, dynamics, paths, contact, metabolics, the gait node function) then takes ``p``
as its last input ``design``, and every derivative with respect to ``p`` is CasADi's AD of
the same expressions; :func:`model_at` gives the plain numeric model of one design (the same
code with floats: for figures, ``write_osim``, evaluation).

Scaling rules (``s = (s_x, s_y, s_z)`` of the body whose frame a quantity is expressed in,
``∘`` componentwise; docs/design_parameters.md):

* locations: joint frame translations on a body (the parent frame's on the parent, the child
  frame's on the child), the body's centre of mass, its path points (fixed and conditional
  locations; moving points' x, y, z functions times s_x, s_y, s_z), its contact spheres'
  centres: r' = s ∘ r. Contact sphere radii are kept. CustomJoint translation functions are
  in the parent frame: each is multiplied by Σ_i |d_i| s_i of the parent body (d the unit
  axis; s_x for an x axis), except a translation that is a degree of freedom (the identity
  LinearFunction), as OpenSim's ``SpatialTransform::scale``. Frame orientations, coordinate
  ranges and the PlanarJoint's translations (coordinates) are not scaled.
* mass m' = m s_x s_y s_z (a solid of the same density);
* inertia about the centre of mass as that solid: the second moments J = ∫ r rᵀ dm (J_xx =
  (I_yy + I_zz − I_xx)/2, J_xy = −I_xy, ...) become J'_ij = s_x s_y s_z s_i s_j J_ij, and
  I'_xx = J'_yy + J'_zz, I'_xy = −J'_xy, ...;
* muscles: optimal fibre length and tendon slack length ∝ the muscle–tendon length at the
  anatomical pose q0 (every coordinate at its default value): l' = l · L_MT(q0, s)/L_MT(q0, 1)
  (as the ``extendPostScale`` of OpenSim's muscle classes, at the ScaleTool's pose);
  F0' = F0 · f_PCSA (F0 = σ PCSA); the muscle mass of the metabolic models is (F0/σ) ρ l_opt
  (:func:`staticdyn.model.metabolics.muscle_mass`), so it follows F0' and l_opt';
* body mass (for costs per kg): Σ m' (:attr:`DesignedModel.body_mass`); muscle volume
  Σ PCSA' l_opt' = Σ F0' l_opt'/σ (:attr:`DesignedModel.muscle_volume`).

Units: m, kg, kg m², N; factors dimensionless.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import casadi
import numpy as np

from staticdyn.errors import DataError
from staticdyn.model.metabolics import SPECIFIC_TENSION
from staticdyn.model.model import GROUND, Body, Model, PathPoint
from staticdyn.model.parametric import register_design, total_mass
from staticdyn.model.paths import muscle_tendon_length_expression

SX = casadi.SX

__all__ = ["AXES", "DesignSpace", "DesignedModel", "designed_model", "model_at",
           "symmetric_groups"]

AXES = "xyz"
#: Suffixes of the right and left bodies and muscles (one group per pair).
SIDES = ("_r", "_l")

Groups = tuple[tuple[str, tuple[str, ...]], ...]


def symmetric_groups(names: tuple[str, ...] | list[str]) -> Groups:
    """``((group, members), ...)``: ``femur_r`` and ``femur_l`` in group ``femur``, a name
    without a side suffix alone in its own group; in order of first appearance."""
    groups: dict[str, list[str]] = {}
    for name in names:
        base = next((name[:-len(s)] for s in SIDES if name.endswith(s) and len(name) > len(s)),
                    name)
        groups.setdefault(base, []).append(name)
    return tuple((group, tuple(members)) for group, members in groups.items())


@dataclass(frozen=True)
class DesignSpace:
    """Which numbers of a model are design variables, with their bounds.

    Attributes
    ----------
    segments : ``((group, body names), ...)``: each group has one scale factor per axis in
        ``axes`` for all its bodies (left and right together), in ``scale_bounds``.
    muscles : ``((group, muscle names), ...)``: each group one PCSA factor, in ``pcsa_bounds``.
    scale_bounds, pcsa_bounds : (lower, upper) of every factor.
    axes : the scaled body axes (``"xyz"``; e.g. ``"xy"`` for the planar axes only, z kept 1).

    The design vector is ``[scale/<group>/<axis> for each group and axis,
    pcsa/<group> for each muscle group]`` (:attr:`names`).
    """

    segments: Groups = ()
    muscles: Groups = ()
    scale_bounds: tuple[float, float] = (0.8, 1.2)
    pcsa_bounds: tuple[float, float] = (1.0, 1.2)
    axes: str = AXES

    def __post_init__(self) -> None:
        if not self.axes or any(a not in AXES for a in self.axes) or \
                len(set(self.axes)) != len(self.axes):
            raise ValueError(f"DesignSpace axes {self.axes!r}: a subset of 'xyz'")
        for label, groups in (("segments", self.segments), ("muscles", self.muscles)):
            seen: set[str] = set()
            for group, members in groups:
                if not members:
                    raise ValueError(f"DesignSpace {label}: group {group!r} is empty")
                twice = seen.intersection(members)
                if twice:
                    raise ValueError(f"DesignSpace {label}: {sorted(twice)[0]!r} is in two "
                                     "groups")
                seen.update(members)
        for label, (low, high) in (("scale_bounds", self.scale_bounds),
                                   ("pcsa_bounds", self.pcsa_bounds)):
            if not 0 < low <= high:
                raise ValueError(f"DesignSpace {label} {(low, high)}: need 0 < lower <= upper")

    @classmethod
    def skeleton(cls, model: Model, bodies: tuple[str, ...] | None = None,
                 scale_bounds: tuple[float, float] = (0.8, 1.2),
                 axes: str = AXES) -> DesignSpace:
        """Scale factors of every body (or of ``bodies``), left/right pairs together."""
        names = model.body_names if bodies is None else tuple(bodies)
        return cls(segments=symmetric_groups(names), scale_bounds=scale_bounds, axes=axes)

    @classmethod
    def strength(cls, model: Model, muscles: tuple[str, ...] | None = None,
                 pcsa_bounds: tuple[float, float] = (1.0, 1.2)) -> DesignSpace:
        """PCSA factors of every muscle (or of ``muscles``), left/right pairs together."""
        names = model.muscle_names if muscles is None else tuple(muscles)
        return cls(muscles=symmetric_groups(names), pcsa_bounds=pcsa_bounds)

    @property
    def names(self) -> tuple[str, ...]:
        """Design variable names, design-vector order."""
        return tuple([f"scale/{group}/{axis}" for group, _ in self.segments
                      for axis in self.axes] + [f"pcsa/{group}" for group, _ in self.muscles])

    @property
    def size(self) -> int:
        """Number of design variables."""
        return len(self.segments) * len(self.axes) + len(self.muscles)

    @property
    def lower(self) -> np.ndarray:
        """(size,) lower bounds."""
        return np.array([self.scale_bounds[0]] * (len(self.segments) * len(self.axes))
                        + [self.pcsa_bounds[0]] * len(self.muscles), dtype=float)

    @property
    def upper(self) -> np.ndarray:
        """(size,) upper bounds."""
        return np.array([self.scale_bounds[1]] * (len(self.segments) * len(self.axes))
                        + [self.pcsa_bounds[1]] * len(self.muscles), dtype=float)

    @property
    def nominal(self) -> np.ndarray:
        """(size,) ones: the generic model."""
        return np.ones(self.size)

    def validate(self, model: Model) -> None:
        """Raise DataError naming the first body or muscle the model lacks."""
        bodies, muscles = set(model.body_names), set(model.muscle_names)
        for group, members in self.segments:
            for name in members:
                if name not in bodies:
                    raise DataError(f"DesignSpace segment {group!r}: model {model.name!r} has "
                                    f"no body {name!r}")
        for group, members in self.muscles:
            for name in members:
                if name not in muscles:
                    raise DataError(f"DesignSpace muscle group {group!r}: model "
                                    f"{model.name!r} has no muscle {name!r}")

    def scale_factors(self, values: Any) -> dict[str, tuple[Any, Any, Any]]:
        """body → (s_x, s_y, s_z) of a design vector (floats or SX), for the scaled bodies;
        the axes not in :attr:`axes` are 1."""
        values = _entries(values, self.size)
        factors: dict[str, tuple[Any, Any, Any]] = {}
        k = 0
        for _, members in self.segments:
            triple: list[Any] = [1.0, 1.0, 1.0]
            for axis in self.axes:
                triple[AXES.index(axis)] = values[k]
                k += 1
            for body in members:
                factors[body] = tuple(triple)  # type: ignore[assignment]
        return factors

    def pcsa_factors(self, values: Any) -> dict[str, Any]:
        """muscle → PCSA factor of a design vector (floats or SX), for the designed muscles."""
        values = _entries(values, self.size)
        k = len(self.segments) * len(self.axes)
        return {muscle: values[k + i] for i, (_, members) in enumerate(self.muscles)
                for muscle in members}

    def table(self, values: Any) -> dict[str, float]:
        """name → value of a numeric design vector."""
        return dict(zip(self.names, map(float, np.asarray(values, float).ravel()), strict=True))


def _entries(values: Any, size: int) -> list[Any]:
    if isinstance(values, SX):
        if values.numel() != size:
            raise ValueError(f"design vector has {values.numel()} entries, expected {size}")
        return [values[i] for i in range(size)]
    array = np.asarray(values, dtype=float).ravel()
    if array.size != size:
        raise ValueError(f"design vector has {array.size} entries, expected {size}")
    return [float(v) for v in array]


# ----------------------------------------------------------------------------------------------
# the scaling rules, written once for floats and SX
# ----------------------------------------------------------------------------------------------
_ONE = (1.0, 1.0, 1.0)


def _scaled(location: Any, s: tuple[Any, Any, Any]) -> tuple[Any, Any, Any]:
    if s is _ONE:
        return location
    return tuple(r * f for r, f in zip(location, s, strict=True))  # type: ignore[return-value]


def _scaled_body(body: Body, s: tuple[Any, Any, Any]) -> Body:
    if s is _ONE:
        return body
    sx, sy, sz = s
    mass_factor = sx * sy * sz  # m' = m s_x s_y s_z
    xx, yy, zz, xy, xz, yz = body.inertia
    # second moments J = ∫ r rᵀ dm about the COM, scaled as a solid of the same density
    jxx, jyy, jzz = 0.5 * (yy + zz - xx), 0.5 * (xx + zz - yy), 0.5 * (xx + yy - zz)
    jxx, jyy, jzz = (mass_factor * sx * sx * jxx, mass_factor * sy * sy * jyy,
                     mass_factor * sz * sz * jzz)
    inertia = (jyy + jzz, jxx + jzz, jxx + jyy, mass_factor * sx * sy * xy,
               mass_factor * sx * sz * xz, mass_factor * sy * sz * yz)
    return dataclasses.replace(body, mass=body.mass * mass_factor,
                               mass_center=_scaled(body.mass_center, s), inertia=inertia)


def _multiplied(function: dict[str, Any], factor: Any) -> dict[str, Any]:
    """An OpenSim function times ``factor`` (a MultiplierFunction)."""
    return {"type": "MultiplierFunction", "scale": factor, "function": function}


def _scaled_point(point: PathPoint, s: tuple[Any, Any, Any]) -> PathPoint:
    if s is _ONE:
        return point
    if point.kind == "moving":
        functions = tuple(_multiplied(f, factor) for f, factor in zip(point.functions, s,
                                                                      strict=True))
        return dataclasses.replace(point, functions=functions)  # type: ignore[arg-type]
    return dataclasses.replace(point, location=_scaled(point.location, s))


def _scaled_geometry(model: Model, factors: dict[str, tuple[Any, Any, Any]]) -> Model:
    """The model with the segment scale factors applied (muscle parameters unchanged)."""
    def of(body: str) -> tuple[Any, Any, Any]:
        return factors.get(body, _ONE) if body != GROUND else _ONE

    joints = []
    for joint in model.joints:
        parent, child = of(joint.parent_body), of(joint.child_body)
        axes = joint.transform_axes
        if parent is not _ONE and joint.kind == "CustomJoint":
            axes = tuple(axis if index < 3 or _is_degree_of_freedom(axis.function)
                         else dataclasses.replace(axis, function=_multiplied(
                             axis.function, _axis_factor(axis.axis, parent)))
                         for index, axis in enumerate(axes))
        joints.append(dataclasses.replace(
            joint, transform_axes=axes,
            parent_frame=dataclasses.replace(
                joint.parent_frame, translation=_scaled(joint.parent_frame.translation, parent)),
            child_frame=dataclasses.replace(
                joint.child_frame, translation=_scaled(joint.child_frame.translation, child))))
    muscles = tuple(dataclasses.replace(muscle, path=tuple(_scaled_point(point, of(point.body))
                                                           for point in muscle.path))
                    for muscle in model.muscles)
    geometry = tuple(dataclasses.replace(g, location=_scaled(g.location, of(g.frame)))
                     for g in model.contact_geometry)
    return dataclasses.replace(model, bodies=tuple(_scaled_body(b, of(b.name))
                                                   for b in model.bodies),
                               joints=tuple(joints), muscles=muscles, contact_geometry=geometry)


def _axis_factor(axis: Any, s: tuple[Any, Any, Any]) -> Any:
    """Σ |d_i| s_i of a unit axis d: s_x for an x axis (a CustomJoint translation's factor,
    OpenSim's ``SpatialTransform::scale``)."""
    d = np.abs(np.asarray(axis, dtype=float))
    d = d / np.linalg.norm(d)
    return sum(float(w) * f for w, f in zip(d, s, strict=True) if w != 0.0)


def _is_degree_of_freedom(function: dict[str, Any]) -> bool:
    """A translation equal to its coordinate (LinearFunction 1, 0): not scaled (OpenSim)."""
    return function.get("type") == "LinearFunction" and \
        [float(c) for c in function["coefficients"]] == [1.0, 0.0]


def anatomical_lengths(model: Model) -> list[Any]:
    """L_MT(q0) of every muscle (m): floats for a numeric model, SX of the design parameters
    for a scaled-geometry one; q0 the coordinates' default values, exact conditional points."""
    from staticdyn.model.multibody import symbolic

    q = symbolic(model).q
    q0 = SX(np.array([c.default_value for c in model.coordinates], dtype=float))
    lengths = []
    for muscle in model.muscles:
        value = casadi.substitute(muscle_tendon_length_expression(model, muscle), q, q0)
        lengths.append(value if casadi.symvar(value) else float(casadi.evalf(value)))
    return lengths


def _scaled_model(model: Model, space: DesignSpace, values: Any,
                  generic_lengths: list[float]) -> Model:
    """Both rules (geometry, then muscles) for one design vector (floats or SX)."""
    factors = space.scale_factors(values)
    scaled = _scaled_geometry(model, factors) if factors else model
    pcsa = space.pcsa_factors(values)
    if factors:
        lengths = anatomical_lengths(scaled)
    muscles = []
    for i, muscle in enumerate(scaled.muscles):
        parameters = dict(muscle.parameters)
        if factors:
            ratio = lengths[i] / generic_lengths[i]  # L_MT(q0, s) / L_MT(q0, 1)
            for key in ("optimal_fiber_length", "tendon_slack_length"):
                parameters[key] = float(parameters[key]) * ratio
        if muscle.name in pcsa:
            parameters["max_isometric_force"] = float(parameters["max_isometric_force"]) \
                * pcsa[muscle.name]  # F0 = σ PCSA
        muscles.append(dataclasses.replace(muscle, parameters=parameters))
    return dataclasses.replace(scaled, muscles=tuple(muscles))


def _generic_lengths(model: Model) -> list[float]:
    from staticdyn.model.multibody import cached

    return cached(model, "design:anatomical_lengths", lambda: anatomical_lengths(model))


# ----------------------------------------------------------------------------------------------
# public
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class DesignedModel:
    """A model whose numbers are expressions of design parameters.

    Attributes
    ----------
    model : the model with SX numbers; its functions take ``parameters`` as a last input
        ``design``.
    generic : the model it was made from (design = :attr:`DesignSpace.nominal`).
    space : the design space.
    parameters : SX (n_design,), the design vector.
    body_mass : SX, kg: Σ of the scaled body masses.
    muscle_volume : SX, m³: Σ PCSA' l_opt' = Σ F0' l_opt' / σ.
    nominal_muscle_volume : m³, the generic model's.
    specific_tension : σ, Pa, of the volumes.
    """

    model: Model
    generic: Model
    space: DesignSpace
    parameters: SX
    body_mass: SX
    muscle_volume: SX
    nominal_muscle_volume: float
    specific_tension: float

    def volume_increase(self) -> SX:
        """Relative muscle volume change V(p)/V(1) − 1 (the ≤ 5 % constraint's left side)."""
        return self.muscle_volume / self.nominal_muscle_volume - 1.0

    def at(self, values: Any) -> Model:
        """The numeric model of one design (:func:`model_at`)."""
        return model_at(self.generic, self.space, values)

    def function(self) -> casadi.Function:
        """``casadi.Function`` design → (body_mass kg, muscle_volume m³)."""
        return casadi.Function("design_measures", [self.parameters],
                               [self.body_mass, self.muscle_volume], ["design"],
                               ["body_mass", "muscle_volume"])


def muscle_volume(model: Model, specific_tension: float = SPECIFIC_TENSION) -> Any:
    """Σ PCSA l_opt = Σ F0 l_opt / σ, m³ (float, or SX for a designed model)."""
    total: Any = 0.0
    for muscle in model.muscles:
        total = total + muscle.parameters["max_isometric_force"] / specific_tension \
            * muscle.parameters["optimal_fiber_length"]
    return total


_DESIGNED: dict[tuple[int, DesignSpace, float], tuple[Model, DesignedModel]] = {}


def designed_model(model: Model, space: DesignSpace,
                   specific_tension: float = SPECIFIC_TENSION) -> DesignedModel:
    """The model with the design parameters of ``space`` flowing through it (memoized per
    model object and space, so its functions are built once).

    Parameters
    ----------
    model : a numeric model.
    space : its design space (validated against the model).
    specific_tension : σ (Pa) of the muscle volumes.
    """
    key = (id(model), space, float(specific_tension))
    entry = _DESIGNED.get(key)
    if entry is not None and entry[0] is model:
        return entry[1]
    space.validate(model)
    parameters = SX.sym("design", space.size)
    scaled = _scaled_model(model, space, parameters, _generic_lengths(model))
    register_design(scaled, parameters)
    designed = DesignedModel(scaled, model, space, parameters, total_mass(scaled),
                             muscle_volume(scaled, specific_tension),
                             float(muscle_volume(model, specific_tension)),
                             float(specific_tension))
    _DESIGNED[key] = (model, designed)
    return designed


def model_at(model: Model, space: DesignSpace, values: Any) -> Model:
    """The numeric model of the design ``values`` ((n_design,), :attr:`DesignSpace.names`
    order): the same rules as :func:`designed_model`, with floats."""
    space.validate(model)
    return _scaled_model(model, space, np.asarray(values, dtype=float).ravel(),
                         _generic_lengths(model))
