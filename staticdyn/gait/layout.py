"""Where each quantity of a gait problem sits: the state and control vectors (named as Moco
names them), their bounds, and the design parameters (issue 16).

``gait_variables(..., design=space)`` makes the layout's model the designed model of
:func:`staticdyn.model.design.designed_model`; the design vector is then the first
``n_design`` static parameters of the problem (:func:`design_variables`, named
``/design/<name>``): the functions of (x, u, p, t) of :mod:`staticdyn.gait.elements` take p
(n_design,) and pass it to the model functions, and a problem may append its own parameters
after it (a function with a shorter p gets the first entries,
:mod:`staticdyn.ocp.problem`). Without a design nothing changes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import casadi
import numpy as np

from staticdyn.gait.musculoskeletal import forward_dynamics_function
from staticdyn.model.design import DesignedModel, DesignSpace, designed_model
from staticdyn.model.model import Model
from staticdyn.ocp.problem import EndpointConstraint, Variable

SX = casadi.SX

__all__ = ["SKELETAL_DYNAMICS", "GaitLayout", "coordinate_paths", "design_variables",
           "design_volume_constraint", "gait_variables"]


# ----------------------------------------------------------------------------------------------
# names
# ----------------------------------------------------------------------------------------------
def coordinate_paths(model: Model, suffix: str) -> list[str]:
    """``/jointset/<joint>/<coordinate>/<suffix>`` for every coordinate, model order."""
    return [f"/jointset/{joint.name}/{c.name}/{suffix}" for joint in model.joints
            for c in joint.coordinates]


@dataclass(frozen=True)
class GaitLayout:
    """Where each quantity sits in the state and control vectors.

    States: q, q̇ (n_coordinates each), activations (n_muscles), and with compliant tendons
    the normalized tendon forces (n_muscles). Controls: excitations (n_muscles), actuator
    controls, q̈ (n_coordinates; implicit skeletal dynamics only), and with compliant tendons
    the tendon-force derivatives.

    ``skeletal_dynamics``: ``"implicit"`` (q̈ controls and the inverse-dynamics residual as a
    path constraint, Moco's ``multibody_dynamics_mode`` "implicit") or ``"explicit"`` (q̈ =
    M⁻¹(τ − b) inside the dynamics, Moco's default "explicit").

    ``designed``: with design parameters, the :class:`~staticdyn.model.design.DesignedModel`
    whose ``model`` is :attr:`model`; the design vector is ``p[:n_design]``.
    """

    model: Model
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    tendon: str = "rigid"
    skeletal_dynamics: str = "implicit"
    designed: DesignedModel | None = None

    @property
    def n_design(self) -> int:
        """Number of design parameters (0 without a design), first in p."""
        return self.designed.space.size if self.designed is not None else 0

    @property
    def design_names(self) -> tuple[str, ...]:
        """``/design/<name>`` of each design parameter, p order."""
        if self.designed is None:
            return ()
        return tuple(f"/design/{name}" for name in self.designed.space.names)

    def design_arguments(self, p) -> tuple:
        """``(p[:n_design],)`` to pass to the model functions, ``()`` without a design."""
        if self.designed is None:
            return ()
        return (p[:self.n_design],)

    def numeric_model(self, design_values=None) -> Model:
        """The plain model of one design (``design_values`` (n_design,), default the nominal
        design): :attr:`model` itself without a design."""
        if self.designed is None:
            return self.model
        values = self.designed.space.nominal if design_values is None else design_values
        return self.designed.at(values)

    def of_design(self, expression, p):
        """A designed model's number (an SX of its own design symbols, e.g. a muscle's F0) as
        an expression of the problem's ``p`` (its first n_design entries); unchanged without a
        design."""
        if self.designed is None:
            return expression
        return casadi.substitute(expression, self.designed.parameters, p[:self.n_design])

    def body_mass(self, p):
        """The body mass (kg) of the design ``p[:n_design]``: the model's total mass without a
        design (a float, as before)."""
        if self.designed is None:
            return self.model.total_mass
        return self.of_design(self.designed.body_mass, p)

    def at(self, design_values) -> GaitLayout:
        """The plain layout of one design (the same names, :meth:`numeric_model` as the
        model, no design parameters): to evaluate a solution's outputs numerically, e.g.
        ``staticdyn.gait.outputs.gait_outputs(layout.at(values), solution)``."""
        if self.designed is None:
            return self
        return dataclasses.replace(self, model=self.numeric_model(design_values),
                                   designed=None)

    def design_values_of(self, guess) -> np.ndarray:
        """A guess's design parameters by name (the nominal design where it has none)."""
        values = self.designed.space.nominal.copy() if self.designed is not None \
            else np.zeros(0)
        names = list(getattr(guess, "parameter_names", None) or ())
        given = getattr(guess, "parameters", None)
        for k, name in enumerate(self.design_names):
            if given is not None and name in names:
                values[k] = float(given[names.index(name)])
        return values

    @property
    def n_coordinates(self) -> int:
        """Number of coordinates."""
        return self.model.n_coordinates

    @property
    def n_muscles(self) -> int:
        """Number of muscles."""
        return self.model.n_muscles

    @property
    def compliant_tendons(self) -> bool:
        """Whether tendon forces are states (De Groote 2016 implicit tendon dynamics)."""
        return self.tendon == "compliant"

    def split_states(self, x):
        """q, q̇, activation from a state vector."""
        n, m = self.n_coordinates, self.n_muscles
        return x[:n], x[n:2 * n], x[2 * n:2 * n + m]

    @property
    def explicit(self) -> bool:
        """Whether q̈ follows from forward dynamics (no q̈ controls, no residual constraint)."""
        return self.skeletal_dynamics == "explicit"

    @property
    def n_acceleration_controls(self) -> int:
        """Number of q̈ controls: n_coordinates (implicit) or 0 (explicit)."""
        return 0 if self.explicit else self.n_coordinates

    def split_controls(self, u):
        """excitation, actuator controls, q̈ controls ((0,) with explicit dynamics)."""
        m, k = self.n_muscles, len(self.model.actuators)
        return u[:m], u[m:m + k], u[m + k:m + k + self.n_acceleration_controls]

    def tendon_forces(self, x):
        """Normalized tendon forces F̃_T (n_muscles,), or (0,) with rigid tendons."""
        start = 2 * self.n_coordinates + self.n_muscles
        return x[start:start + (self.n_muscles if self.compliant_tendons else 0)]

    def tendon_force_derivatives(self, u):
        """dF̃_T/dt (n_muscles,), or (0,) with rigid tendons."""
        start = self.n_muscles + len(self.model.actuators) + self.n_acceleration_controls
        return u[start:start + (self.n_muscles if self.compliant_tendons else 0)]

    def accelerations(self, x, u, p=None):
        """q̈: the controls (implicit) or the forward dynamics of (x, u[, p]) (explicit)."""
        excitation, control, qdd = self.split_controls(u)
        if not self.explicit:
            return qdd
        q, qd, a = self.split_states(x)
        forward = forward_dynamics_function(self.model, tendon=self.tendon)
        return forward(q, qd, a, excitation, control, self.tendon_forces(x),
                       self.tendon_force_derivatives(u), *self.design_arguments(p))

    def node_arguments(self, x, u, p=None):
        """The node function's inputs (q, q̇, q̈, a, e, actuator controls, F̃_T, dF̃_T/dt, and
        the design p[:n_design] with a design)."""
        q, qd, a = self.split_states(x)
        excitation, control, _ = self.split_controls(u)
        return (q, qd, self.accelerations(x, u, p), a, excitation, control,
                self.tendon_forces(x), self.tendon_force_derivatives(u),
                *self.design_arguments(p))


SKELETAL_DYNAMICS = ("implicit", "explicit")


def gait_variables(model: Model, coordinate_bounds: dict[str, tuple[float, float]],
                   speed_bound: float = 50.0, acceleration_bound: float = 1000.0,
                   tendon: str = "rigid", skeletal_dynamics: str = "implicit",
                   scale_variables: bool = True, design: DesignSpace | None = None):
    """States and controls of a gait problem with Moco's default bounds.

    Coordinates: ``coordinate_bounds`` (rad or m) or the coordinate range; speeds ±50;
    activations and excitations in [min_control, max_control] of each muscle; actuator controls
    in their control bounds; accelerations ±``acceleration_bound`` (controls with
    ``skeletal_dynamics="implicit"``, none with ``"explicit"``). With
    ``tendon="compliant"``, normalized tendon forces in [0, 5] and their derivatives in
    [-50, 50] 1/s (Moco's DeGrooteFregly2016Muscle bounds, ``/forceset/<muscle>/
    normalized_tendon_force`` and ``.../implicitderiv_normalized_tendon_force``).

    Variables are scaled (coordinates by their bound, speeds by 5, accelerations by 50,
    actuator controls by their bound, tendon-force derivatives by 10) unless
    ``scale_variables`` is False (all scales 1, as Moco's default
    ``scale_variables_using_bounds`` false).

    With ``design`` (a :class:`~staticdyn.model.design.DesignSpace` of ``model``) the layout's
    model is the designed model and the design vector is p[:n_design]; its variables are
    :func:`design_variables`.
    """
    if skeletal_dynamics not in SKELETAL_DYNAMICS:
        raise ValueError(f"skeletal_dynamics must be one of {SKELETAL_DYNAMICS}, not "
                         f"{skeletal_dynamics!r}")
    states, controls = [], []
    values = coordinate_paths(model, "value")
    for path, coordinate in zip(values, model.coordinates, strict=True):
        low, high = coordinate_bounds.get(coordinate.name, coordinate.range)
        scale = max(abs(low), abs(high), 0.1) if math.isfinite(low) and math.isfinite(high) \
            else 1.0
        states.append(Variable(path, low, high, scale=scale))
    for path in coordinate_paths(model, "speed"):
        states.append(Variable(path, -speed_bound, speed_bound, scale=5.0))
    for muscle in model.muscles:
        states.append(Variable(f"/forceset/{muscle.name}/activation", muscle.min_control,
                               muscle.max_control))
    if tendon == "compliant":
        for muscle in model.muscles:
            states.append(Variable(f"/forceset/{muscle.name}/normalized_tendon_force", 0.0, 5.0))
    for muscle in model.muscles:
        controls.append(Variable(f"/forceset/{muscle.name}", muscle.min_control,
                                 muscle.max_control))
    for actuator in model.actuators:
        bound = max(abs(actuator.min_control), abs(actuator.max_control))
        controls.append(Variable(f"/forceset/{actuator.name}", actuator.min_control,
                                 actuator.max_control,
                                 scale=bound if math.isfinite(bound) and bound > 0 else 1.0))
    for path in coordinate_paths(model, "acceleration") if skeletal_dynamics == "implicit" \
            else ():
        controls.append(Variable(path, -acceleration_bound, acceleration_bound, scale=50.0))
    if tendon == "compliant":
        for muscle in model.muscles:
            controls.append(Variable(
                f"/forceset/{muscle.name}/implicitderiv_normalized_tendon_force", -50.0, 50.0,
                scale=10.0))
    if not scale_variables:
        states = [dataclasses.replace(v, scale=1.0) for v in states]
        controls = [dataclasses.replace(v, scale=1.0) for v in controls]
    designed = designed_model(model, design) if design is not None else None
    layout = GaitLayout(designed.model if designed is not None else model,
                        tuple(v.name for v in states), tuple(v.name for v in controls),
                        tendon, skeletal_dynamics, designed)
    return states, controls, layout


def design_variables(layout: GaitLayout, fixed=None) -> list[Variable]:
    """The design parameters as static parameters ``/design/<name>`` in their bounds (the
    first n_design of the problem's parameters; none without a design), or, with ``fixed``
    ((n_design,) values), fixed at those values (a design taken from another solve)."""
    if layout.designed is None:
        return []
    space = layout.designed.space
    if fixed is not None:
        values = np.asarray(fixed, dtype=float).ravel()
        if values.size != space.size:
            raise ValueError(f"design_variables: {values.size} fixed values for "
                             f"{space.size} design parameters")
        return [Variable(name, float(v), float(v))
                for name, v in zip(layout.design_names, values, strict=True)]
    return [Variable(name, float(low), float(high))
            for name, low, high in zip(layout.design_names, space.lower, space.upper,
                                       strict=True)]


def design_volume_constraint(layout: GaitLayout, max_increase: float = 0.05
                             ) -> EndpointConstraint:
    """Σ PCSA' l_opt' ≤ (1 + max_increase) Σ PCSA l_opt: V(p)/V(1) − 1 ≤ max_increase."""
    if layout.designed is None:
        raise ValueError("design_volume_constraint: the layout has no design parameters")
    designed = layout.designed
    n_x, n_u = len(layout.state_names), len(layout.control_names)
    x0, xf = SX.sym("x0", n_x), SX.sym("xf", n_x)
    u0, uf = SX.sym("u0", n_u), SX.sym("uf", n_u)
    t0, tf = SX.sym("t0"), SX.sym("tf")
    increase = casadi.Function("volume_increase", [designed.parameters],
                               [designed.volume_increase()])
    p = SX.sym("p", layout.n_design)
    return EndpointConstraint(
        "muscle_volume", casadi.Function("muscle_volume", [x0, xf, u0, uf, p, t0, tf],
                                         [increase(p)]),
        -math.inf, max_increase, labels=["muscle volume increase"])
