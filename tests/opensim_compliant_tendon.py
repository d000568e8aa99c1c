"""OpenSim 4.6 reference values of DeGrooteFregly2016Muscle with compliant tendons (implicit).

Usage::

    python tests/opensim_compliant_tendon.py TASK.json RESULT.json

Imports only ``opensim`` and ``json`` (``opensim`` and ``casadi`` cannot share a process). The
task holds ``model`` (an .osim path) and ``states``: a list of objects with ``q`` and ``qd``
(coordinate name → value) and ``activation``, ``normalized_tendon_force`` and
``normalized_tendon_force_derivative`` (muscle name → value). Every muscle is switched to
``ignore_tendon_compliance`` false and ``tendon_compliance_dynamics_mode`` "implicit" (as Moco
runs compliant DeGrooteFregly2016 muscles); the derivative is set through the muscle's discrete
variable ``implicitderiv_normalized_tendon_force``.

For each state and muscle the result holds ``normalized_fiber_length``,
``normalized_fiber_velocity``, ``cos_pennation``, ``tendon_force`` (N) and
``equilibrium_residual`` (``calcEquilibriumResidual``, units of F0).
"""

from __future__ import annotations

import json
import sys

import opensim as osim


def main(task_path: str, result_path: str) -> int:
    with open(task_path) as handle:
        task = json.load(handle)
    osim.Logger.setLevelString("error")
    model = osim.Model(task["model"])
    muscles = model.getMuscles()
    names = [muscles.get(i).getName() for i in range(muscles.getSize())]
    for name in names:
        muscle = osim.DeGrooteFregly2016Muscle.safeDownCast(muscles.get(name))
        muscle.set_ignore_tendon_compliance(False)
        muscle.set_tendon_compliance_dynamics_mode("implicit")
    state = model.initSystem()
    coordinates = model.getCoordinateSet()
    results = []
    for values in task["states"]:
        for name, value in values["q"].items():
            coordinates.get(name).setValue(state, float(value), False)
        for name, value in values["qd"].items():
            coordinates.get(name).setSpeedValue(state, float(value))
        for name in names:
            muscle = osim.DeGrooteFregly2016Muscle.safeDownCast(model.getMuscles().get(name))
            muscle.setActivation(state, float(values["activation"][name]))
            muscle.setNormalizedTendonForce(state, float(values["normalized_tendon_force"][name]))
            muscle.setDiscreteVariableValue(
                state, "implicitderiv_normalized_tendon_force",
                float(values["normalized_tendon_force_derivative"][name]))
        model.realizeDynamics(state)
        entry = {}
        for name in names:
            muscle = osim.DeGrooteFregly2016Muscle.safeDownCast(model.getMuscles().get(name))
            entry[name] = {
                "normalized_fiber_length": muscle.getNormalizedFiberLength(state),
                "normalized_fiber_velocity": muscle.getNormalizedFiberVelocity(state),
                "cos_pennation": muscle.getCosPennationAngle(state),
                "tendon_force": muscle.getTendonForce(state),
                "equilibrium_residual": muscle.calcEquilibriumResidual(
                    muscle.getLength(state), muscle.getLengtheningSpeed(state),
                    muscle.getActivation(state), muscle.getNormalizedTendonForce(state),
                    float(values["normalized_tendon_force_derivative"][name])),
            }
        results.append(entry)
    with open(result_path, "w") as handle:
        json.dump({"states": results}, handle)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
