"""OpenSim Moco's usual ``MocoInverse`` set-up, named, so that a ``dynamic_inverse`` solve can be
compared with Moco's on the same formulation.

Moco's examples (``exampleMocoInverse``) prepare the model with ``ModOpIgnoreTendonCompliance``,
``ModOpReplaceMusclesWithDeGrooteFregly2016``, ``ModOpIgnorePassiveFiberForcesDGF``,
``ModOpScaleActiveFiberForceCurveWidthDGF(1.5)`` and ``ModOpAddReserves(1)``, minimize
∫ Σ (excitations² + reserve controls²) dt (``MocoControlGoal``) with DeGrooteFregly2016's
activation dynamics at each muscle's own time constants and the initial activation equal to the
initial excitation (``MocoInitialActivationGoal``), on a mesh interval of 0.02 s. Its solver
(``MocoInverse::initializeInternal``) leaves the controls free at the Hermite–Simpson interval
midpoints (``interpolate_control_midpoints`` false) and meets the multibody residuals at every
grid point, midpoints included; ``free_midpoint_excitations`` does the same (the reserves are
free at the midpoints in every set-up).
With ``method="hermite-simpson"`` this is Moco's discrete problem; solve it to
``tolerance=1e-6`` or tighter to compare muscle terms: at the default 1e-4 the muscle term (0.06 %
of an objective dominated by the pelvis reserves) stops ~3 % above its optimum
(docs/dynamic_inverse.md).
"""

from __future__ import annotations

from dataclasses import replace

from staticdyn.model.model import Model

#: ``dynamic_inverse`` options of Moco's formulation (with :func:`moco_inverse_model` and
#: :func:`moco_reserves`).
MOCO_INVERSE_OPTIONS = {"muscles": "flv", "activation": "de_groote", "criterion": "excitation",
                        "exponent": 2.0, "mesh_interval": 0.02, "excitation_smoothing": 0.0,
                        "initial_activation_from_excitation": True,
                        "free_midpoint_excitations": True}
#: ``ModOpScaleActiveFiberForceCurveWidthDGF`` of Moco's examples.
ACTIVE_FORCE_WIDTH_SCALE = 1.5
#: The transcription of Moco's discrete problem (with ``free_midpoint_excitations``).
MOCO_INVERSE_METHOD = "hermite-simpson"
#: IPOPT tolerance that brings the muscle term to its optimum (docs/dynamic_inverse.md).
MOCO_INVERSE_TOLERANCE = 1e-6
#: ``ModOpAddReserves`` optimal force of Moco's examples (N m or N).
RESERVE_OPTIMAL_FORCE = 1.0


def moco_inverse_model(model: Model, width_scale: float = ACTIVE_FORCE_WIDTH_SCALE) -> Model:
    """``model`` with Moco's usual muscle preparation: DeGrooteFregly2016 muscles (property by
    property as OpenSim's converter, :func:`staticdyn.model.preparation.degroote_muscles`),
    rigid tendons, passive fiber forces ignored, active force–length curve width × 1.5."""
    from staticdyn.model.preparation import degroote_muscles

    converted = degroote_muscles(model, tendon="rigid")
    muscles = tuple(replace(m, parameters={**m.parameters, "ignore_passive_fiber_force": True,
                                           "active_force_width_scale": float(width_scale)})
                    for m in converted.muscles)
    return replace(converted, muscles=muscles)


def moco_reserves(model: Model, optimal_force: float = RESERVE_OPTIMAL_FORCE) -> dict[str, float]:
    """``ModOpAddReserves(optimal_force)``: an unbounded reserve on every coordinate, as the
    ``reserves=`` of :func:`staticdyn.dynamic_inverse` (``{coordinate: optimal_force}``)."""
    return {coordinate: float(optimal_force) for coordinate in model.coordinate_names}
