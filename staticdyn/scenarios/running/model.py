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

__all__ = ["CONTACTS", "FALISSE_2022_SPHERES", "RUNNING_MODELS", "foot_scale", "lumbar_coordinate",
           "running_base_model"]

#: The models ``RunningSpec.model`` accepts, with the name of their lumbar coordinate.
RUNNING_MODELS = {"gait10dof18musc": "lumbar_extension", "moco_2d_gait": "lumbar"}

#: The model whose contact spheres (and lumbar actuator) the converted model receives.
CONTACT_SOURCE = "moco_2d_gait"

#: PredSim's contact (KULeuvenNeuromechanics/PredSim, commit a50fb31,
#: ``Subjects/Falisse_et_al_2022/Falisse_et_al_2022.osim``; Falisse et al. 2019, 2022): six
#: SmoothSphereHalfSpaceForces per foot, four on calcn and two on the toes, radius 32 mm,
#: stiffness 1e6 N/m², dissipation 2 s/m, friction 0.8 / 0.8 / 0.5, transition velocity
#: 0.2 m/s. Right foot's sphere centres (m, in the body's frame; the left's z mirrored), on a
#: foot of ``moco_2d_gait``'s size (calcn → MTP 0.1634 m, the same as Falisse 2022's).
FALISSE_2022_SPHERES = (
    ("s1", "calcn", (0.0019011578840796601, -0.01, -0.00382630379623308)),
    ("s2", "calcn", (0.14838639994206301, -0.01, -0.028713422052654002)),
    ("s3", "calcn", (0.13300117060705099, -0.01, 0.051636247344956601)),
    ("s4", "calcn", (0.066234666199163503, -0.01, 0.026364160674169801)),
    ("s5", "toes", (0.059999999999999998, -0.01, -0.018760308461917698)),
    ("s6", "toes", (0.044999999999999998, -0.01, 0.061856956754965199)),
)
FALISSE_2022_RADIUS = 0.032
FALISSE_2022_PARAMETERS = {"stiffness": 1e6, "dissipation": 2.0, "static_friction": 0.8,
                           "dynamic_friction": 0.8, "viscous_friction": 0.5,
                           "transition_velocity": 0.2}

#: The contact sets ``running_base_model`` places: the running scenario's (moco_2d_gait's heel
#: and front spheres) or PredSim's six per foot.
CONTACTS = ("moco", "falisse2022")


def _falisse_contact(scale: float, template) -> tuple[tuple, tuple]:
    """PredSim's spheres at ``scale`` × their locations, on ``template``'s floor, with
    ``template``'s smoothing constants (the same as PredSim's: b_d 300, b_v 50)."""
    from staticdyn.model.model import ContactGeometry, SmoothSphereHalfSpaceForce

    floor = next(g for g in template.contact_geometry if g.radius is None)
    smoothing = {k: v for k, v in template.contact_forces[0].parameters.items()
                 if k not in FALISSE_2022_PARAMETERS}
    geometry, forces = [floor], []
    for side, sign in (("r", 1.0), ("l", -1.0)):
        for name, body, (x, y, z) in FALISSE_2022_SPHERES:
            sphere = f"{name}_{side}"
            geometry.append(ContactGeometry(sphere, "ContactSphere", f"{body}_{side}",
                                            (scale * x, scale * y, sign * scale * z),
                                            (0.0, 0.0, 0.0), FALISSE_2022_RADIUS))
            forces.append(SmoothSphereHalfSpaceForce(
                f"contact_{sphere}", sphere, floor.name,
                {**smoothing, **FALISSE_2022_PARAMETERS}))
    return tuple(geometry), tuple(forces)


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


def running_base_model(name: str, contact: str = "moco") -> Model:
    """The running scenario's base model ``name`` (:data:`RUNNING_MODELS`), before the spec's
    contact changes.

    ``moco_2d_gait``: the built-in model. ``gait10dof18musc``: DeGroote muscles by
    :func:`~staticdyn.model.preparation.degroote_muscles`, ``lumbarAct`` on
    ``lumbar_extension``, the floor and ``moco_2d_gait``'s heel and front spheres scaled to
    its foot (module docstring). ``contact="falisse2022"``: PredSim's six spheres per foot
    (:data:`FALISSE_2022_SPHERES`) instead, scaled to the model's foot.
    """
    lumbar_coordinate(name)
    if contact not in CONTACTS:
        raise DataError(f"contact must be one of {CONTACTS}, not {contact!r}")
    source = load_model(CONTACT_SOURCE)
    if name == CONTACT_SOURCE and contact == "moco":
        return source
    if name == CONTACT_SOURCE:
        model = source
    else:
        from staticdyn.model.preparation import degroote_muscles

        model = degroote_muscles(load_model(name))
    scale = foot_scale(model, source)
    if contact == "falisse2022":
        geometry, forces = _falisse_contact(scale, source)
    else:
        geometry = tuple(g if g.radius is None else
                         replace(g, location=tuple(scale * float(v) for v in g.location))
                         for g in source.contact_geometry)
        forces = source.contact_forces
    if name == CONTACT_SOURCE:
        return replace(model, contact_geometry=geometry, contact_forces=forces)
    missing = {g.frame for g in geometry} - {*model.body_names, "ground"}
    if missing:
        raise DataError(f"model {name!r} has no bodies {sorted(missing)} for the contact spheres")
    (template,) = source.actuators
    lumbar = CoordinateActuator(template.name, RUNNING_MODELS[name], template.optimal_force,
                                template.min_control, template.max_control)
    spheres = (f"contact spheres of {CONTACT_SOURCE}" if contact == "moco"
               else "PredSim's (Falisse et al. 2022) contact spheres")
    credits = (f"{model.credits} Running model (staticdyn): Millard2012 muscles converted to "
               f"DeGrooteFregly2016 (degroote_muscles), the lumbar actuator of "
               f"{CONTACT_SOURCE}, {spheres} (locations ×{scale:.4f}, the foot's scale).")
    return replace(model, name=f"{name}_running", actuators=(*model.actuators, lumbar),
                   contact_geometry=geometry, contact_forces=forces, credits=credits)
