"""OpenSim 4.6 reference values of a model's Millard2012EquilibriumMuscles (gait10dof18musc).

Usage::

    python tests/opensim_running_muscles.py TASK.json RESULT.json

Imports only ``opensim`` and ``json`` (``opensim`` and ``casadi`` cannot share a process). The
task holds ``model`` (an .osim path with Millard2012EquilibriumMuscles), the curve grids
``fiber_lengths``, ``fiber_velocities`` (normalized) and ``tendon_lengths`` (normalized), and
``states``: a list of objects with ``q``, ``qd`` (coordinate name → value) and ``activation``
(muscle name → value).

Per muscle the result holds the four curves of the loaded muscle sampled on the grids
(``active``, ``passive``, ``force_velocity``, ``tendon``: ``calcValue`` of its
ActiveForceLength, FiberForceLength, ForceVelocity and TendonForceLength curve objects) and, at
each state with every muscle's ``ignore_tendon_compliance`` set (a rigid tendon: OpenSim's
fibre state follows from the path alone), the muscle-tendon ``length`` (m) and
``lengthening_speed`` (m/s), ``normalized_fiber_length``, ``normalized_fiber_velocity`` and
``tendon_force`` (N).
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
    muscle_set = model.getMuscles()
    names = [muscle_set.get(i).getName() for i in range(muscle_set.getSize())]
    curves = {}
    for name in names:
        muscle = osim.Millard2012EquilibriumMuscle.safeDownCast(muscle_set.get(name))
        muscle.set_ignore_tendon_compliance(True)
        curves[name] = {
            "class": muscle.getConcreteClassName(),
            "active": [muscle.getActiveForceLengthCurve().calcValue(x)
                       for x in task["fiber_lengths"]],
            "passive": [muscle.getFiberForceLengthCurve().calcValue(x)
                        for x in task["fiber_lengths"]],
            "force_velocity": [muscle.getForceVelocityCurve().calcValue(v)
                               for v in task["fiber_velocities"]],
            "tendon": [muscle.getTendonForceLengthCurve().calcValue(x)
                       for x in task["tendon_lengths"]],
        }
    state = model.initSystem()
    coordinates = model.getCoordinateSet()
    states = []
    for values in task["states"]:
        for name, value in values["q"].items():
            coordinates.get(name).setValue(state, float(value), False)
        for name, value in values["qd"].items():
            coordinates.get(name).setSpeedValue(state, float(value))
        for name in names:
            muscle = osim.Millard2012EquilibriumMuscle.safeDownCast(model.getMuscles().get(name))
            muscle.setActivation(state, float(values["activation"][name]))
        model.realizeDynamics(state)
        entry = {}
        for name in names:
            muscle = osim.Millard2012EquilibriumMuscle.safeDownCast(model.getMuscles().get(name))
            entry[name] = {
                "activation": muscle.getActivation(state),
                "length": muscle.getLength(state),
                "lengthening_speed": muscle.getLengtheningSpeed(state),
                "normalized_fiber_length": muscle.getNormalizedFiberLength(state),
                "normalized_fiber_velocity": muscle.getNormalizedFiberVelocity(state),
                "tendon_force": muscle.getTendonForce(state),
            }
        states.append(entry)
    with open(result_path, "w") as handle:
        json.dump({"order": names, "curves": curves, "states": states}, handle)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
