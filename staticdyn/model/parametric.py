"""Model numbers that may be CasADi expressions of design parameters.

A *designed* model (:func:`staticdyn.model.design.designed_model`) is an ordinary
:class:`~staticdyn.model.model.Model` whose geometry, inertial and muscle numbers (joint frame
translations, centres of mass, masses, inertias, path points, contact sphere locations,
max isometric forces, optimal fibre and tendon slack lengths) are ``casadi.SX`` expressions of
one design vector ``p`` instead of floats; :func:`register_design` records ``p`` for it. The
builders (:mod:`~staticdyn.model.multibody`, :mod:`~staticdyn.model.paths`,
:mod:`~staticdyn.model.contact`, :mod:`~staticdyn.model.metabolics`,
:mod:`staticdyn.gait.musculoskeletal`) read those numbers through the helpers here, so the
one code builds both:

* for a plain model the helpers return the constants exactly as before (the same SX
  expressions, the same instruction counts, the same function signatures);
* for a designed model every ``casadi.Function`` they build takes ``p`` as one more, last,
  input named ``design`` (:func:`design_inputs`), and calls between builders pass it on
  (:func:`design_arguments`).

Designed models are not written to the disk cache (their content is symbolic).
"""

from __future__ import annotations

from typing import Any

import casadi
import numpy as np

from staticdyn.model.model import Model

SX = casadi.SX

__all__ = ["design_arguments", "design_inputs", "design_parameters", "inertia_tensor",
           "is_designed", "is_symbolic", "muscle_values", "register_design", "total_mass",
           "vector"]

#: id(model) → (model, p): the design vector of each designed model (the model is kept so
#: that its id is not reused).
_DESIGNS: dict[int, tuple[Model, SX]] = {}


def register_design(model: Model, parameters: SX) -> None:
    """Record ``parameters`` (SX (n_design,)) as the design vector ``model``'s numbers are
    expressions of."""
    _DESIGNS[id(model)] = (model, parameters)


def design_parameters(model: Model) -> SX | None:
    """The design vector (SX (n_design,)) of a designed model, None for a plain model."""
    entry = _DESIGNS.get(id(model))
    return entry[1] if entry is not None and entry[0] is model else None


def is_designed(model: Model) -> bool:
    """Whether ``model``'s numbers are expressions of design parameters."""
    return design_parameters(model) is not None


def design_inputs(model: Model) -> tuple[list[SX], list[str]]:
    """The extra inputs (and their names) of a model function: ``[p], ["design"]`` for a
    designed model, nothing for a plain one."""
    p = design_parameters(model)
    return ([p], ["design"]) if p is not None else ([], [])


def design_arguments(model: Model, parameters: Any = None) -> tuple[Any, ...]:
    """The trailing arguments of a call to a model function: ``(parameters,)`` (default: the
    model's own design symbols) for a designed model, ``()`` for a plain one."""
    p = design_parameters(model)
    if p is None:
        return ()
    return (p if parameters is None else parameters,)


def is_symbolic(value: Any) -> bool:
    """Whether ``value`` (a number, or a sequence of them) holds a casadi expression."""
    if isinstance(value, SX | casadi.MX):
        return True
    if isinstance(value, tuple | list):
        return any(isinstance(item, SX | casadi.MX) for item in value)
    return False


def vector(values: Any) -> SX:
    """Column SX of a location or other tuple of numbers: ``SX(np.asarray(values))`` for
    floats (as the builders always wrote it), ``vertcat`` of the expressions otherwise."""
    if is_symbolic(values):
        return casadi.vertcat(*values)
    return SX(np.asarray(values, dtype=float))


def inertia_tensor(inertia: Any) -> SX:
    """(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) → symmetric (3, 3) SX, kg m²."""
    if not is_symbolic(inertia):
        xx, yy, zz, xy, xz, yz = (float(v) for v in inertia)
        return SX(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    xx, yy, zz, xy, xz, yz = inertia
    return casadi.vertcat(casadi.horzcat(xx, xy, xz), casadi.horzcat(xy, yy, yz),
                          casadi.horzcat(xz, yz, zz))


def total_mass(model: Model) -> Any:
    """Σ body masses, kg: :attr:`Model.total_mass` (float), an SX of p for a designed model."""
    if is_designed(model):
        return casadi.sum1(casadi.vertcat(*[body.mass for body in model.bodies]))
    return model.total_mass


def muscle_values(model: Model, key: str, default: float | None = None) -> Any:
    """A muscle parameter of every muscle, model order: (n_muscles,) float array, or an SX
    column of the expressions for a designed model (``default`` where a muscle lacks it)."""
    values = [muscle.parameters.get(key, default) for muscle in model.muscles]
    if any(value is None for value in values):
        missing = [m.name for m, v in zip(model.muscles, values, strict=True) if v is None]
        raise KeyError(f"muscles {', '.join(missing[:3])} have no parameter {key!r}")
    if is_symbolic(values):
        return casadi.vertcat(*values)
    return np.array([float(value) for value in values])
