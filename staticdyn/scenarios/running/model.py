"""The running scenario's base models: gait10dof18musc made ready for running (the default) or
Moco's ``moco_2d_gait`` as it is.

``gait10dof18musc`` (OpenSim's planar 10-DOF, 18-muscle model, 75.2 kg, Millard2012 muscles, no
contact, no actuators) becomes the running model by three steps:

1. its Millard2012EquilibriumMuscles → DeGrooteFregly2016Muscles by
   :func:`staticdyn.model.preparation.degroote_muscles`, the conversion of the 3-D gait work
   (OpenSim's ``DeGrooteFregly2016Muscle::replaceMuscles`` property by property: F0, l_opt,
   l_s^T, pennation, v_max, time constants, fibre damping, the Millard passive-fibre and tendon
   curves' strains at F0 — 0.7 and 0.049 — on De Groote's curve shapes);
2. the lumbar joint's ideal actuator ``lumbarAct`` (±150 N m, as ``moco_2d_gait``'s);
3. the floor and the running scenario's heel, MTP ("front") and toe spheres with their
   Hunt-Crossley parameters, placed at ``moco_2d_gait``'s calcn locations scaled to this
   model's foot: Moco's model is gait10dof18musc scaled (its calcn → MTP offset is 0.914 of
   gait10dof18musc's), so every sphere location is multiplied by the ratio of the two models'
   calcn → MTP distances (1.094) and every radius kept.

The stiffness factor and toe sphere of :class:`~staticdyn.scenarios.running.spec.RunningSpec`
are applied afterwards by :func:`staticdyn.scenarios.running.problem.running_musculoskeletal_model`
to either model, so ``moco_2d_gait``'s numbers are unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from staticdyn.errors import DataError
from staticdyn.model.builtin import load_model
from staticdyn.model.model import CoordinateActuator, Model

__all__ = ["RUNNING_MODELS", "foot_scale", "lumbar_coordinate", "running_base_model"]

#: The models ``RunningSpec.model`` accepts, with the name of their lumbar coordinate.
RUNNING_MODELS = {"gait10dof18musc": "lumbar_extension", "moco_2d_gait": "lumbar"}

#: The model whose contact spheres (and lumbar actuator) the converted model receives.
CONTACT_SOURCE = "moco_2d_gait"


def lumbar_coordinate(model_name: str) -> str:
    """The lumbar coordinate of a running model (``lumbar_extension`` or ``lumbar``)."""
    if model_name not in RUNNING_MODELS:
        raise DataError(f"running model must be one of {sorted(RUNNING_MODELS)}, not "
                        f"{model_name!r}")
    return RUNNING_MODELS[model_name]


def _mtp_offset(model: Model, side: str = "r") -> np.ndarray:
    joint = next(j for j in model.joints if j.name == f"mtp_{side}")
    return np.asarray(joint.parent_frame.translation, dtype=float)


def foot_scale(model: Model, source: Model) -> float:
    """Ratio of ``model``'s calcn → MTP distance to ``source``'s (dimensionless)."""
    return float(np.linalg.norm(_mtp_offset(model)) / np.linalg.norm(_mtp_offset(source)))


def running_base_model(name: str) -> Model:
    """The running scenario's base model ``name`` (:data:`RUNNING_MODELS`), before the spec's
    contact changes.

    ``moco_2d_gait``: the built-in model. ``gait10dof18musc``: DeGroote muscles by
    :func:`~staticdyn.model.preparation.degroote_muscles`, ``lumbarAct`` on
    ``lumbar_extension``, the floor and ``moco_2d_gait``'s heel and front spheres scaled to
    its foot (module docstring).
    """
    lumbar_coordinate(name)
    if name == CONTACT_SOURCE:
        return load_model(name)
    from staticdyn.model.preparation import degroote_muscles

    model = degroote_muscles(load_model(name))
    source = load_model(CONTACT_SOURCE)
    scale = foot_scale(model, source)
    geometry = tuple(g if g.radius is None else
                     replace(g, location=tuple(scale * float(v) for v in g.location))
                     for g in source.contact_geometry)
    missing = {g.frame for g in geometry} - {*model.body_names, "ground"}
    if missing:
        raise DataError(f"model {name!r} has no bodies {sorted(missing)} for the contact spheres")
    (template,) = source.actuators
    lumbar = CoordinateActuator(template.name, RUNNING_MODELS[name], template.optimal_force,
                                template.min_control, template.max_control)
    credits = (f"{model.credits} Running model (staticdyn): Millard2012 muscles converted to "
               f"DeGrooteFregly2016 (degroote_muscles), lumbar actuator and contact spheres "
               f"of {CONTACT_SOURCE} (locations ×{scale:.4f}, the foot's scale).")
    return replace(model, name=f"{name}_running", actuators=(*model.actuators, lumbar),
                   contact_geometry=geometry, contact_forces=source.contact_forces,
                   credits=credits)
