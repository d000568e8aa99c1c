"""The running scenario's muscles (issue 14): gait10dof18musc's Millard2012 muscles, and their
conversion to DeGrooteFregly2016 muscles by ``degroote_muscles``, against OpenSim 4.6, live.

Three OpenSim subprocesses (importing only opensim):

* ``tests/opensim_preparation.py`` (task ``convert``) applies Moco's
  ``ModOpReplaceMusclesWithDeGrooteFregly2016`` to the exported gait10dof18musc: every
  property of its 18 DeGroote muscles equals ours, and its curves ours;
* ``tests/opensim_compliant_tendon.py`` evaluates the exported running model's DeGroote
  muscles (compliant tendons, implicit mode) at running poses with random activations,
  tendon forces and their derivatives: fibre lengths, velocities, tendon forces and
  equilibrium residuals equal the node function's;
* ``tests/opensim_running_muscles.py`` evaluates the source Millard2012 muscles of
  gait10dof18musc: their four curve objects and, with rigid tendons, fibre states and tendon
  forces at those poses equal ours.

What the conversion changes is measured here too (Millard's quintic-Bézier curves against De
Groote's analytic ones, the same strains at F0): printed, and bounded so a change shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from opensim_reference import compliant_states_task, run_opensim_script

from staticdyn.gait.musculoskeletal import node_function
from staticdyn.model.builtin import load_model
from staticdyn.model.multibody import evaluate_frames
from staticdyn.model.muscles import (
    muscle_model,
    parameters_from_opensim,
    rigid_tendon_fiber_state,
    rigid_tendon_muscle_force,
)
from staticdyn.model.osim import write_osim
from staticdyn.scenarios.running.model import running_base_model

TESTS = Path(__file__).resolve().parent
FIBER_LENGTHS = np.linspace(0.4, 1.6, 49)
FIBER_VELOCITIES = np.linspace(-1.0, 1.0, 41)
TENDON_LENGTHS = np.linspace(1.0, 1.049, 15)  # slack to the strain at F0 (4.9 %)
N_STATES = 6


@pytest.fixture(scope="module")
def millard():
    return load_model("gait10dof18musc")


@pytest.fixture(scope="module")
def running():
    return running_base_model("gait10dof18musc")


@pytest.fixture(scope="module")
def states(millard):
    """Running poses (stance to swing ranges) with random speeds and muscle states."""
    rng = np.random.default_rng(1418)
    names = millard.coordinate_names
    q = np.zeros((N_STATES, len(names)))
    q[:, names.index("pelvis_ty")] = 0.95
    q[:, names.index("pelvis_tilt")] = np.radians(rng.uniform(-20, 0, N_STATES))
    q[:, names.index("lumbar_extension")] = np.radians(rng.uniform(0, 20, N_STATES))
    for side in ("_r", "_l"):
        q[:, names.index(f"hip_flexion{side}")] = np.radians(rng.uniform(-30, 70, N_STATES))
        q[:, names.index(f"knee_angle{side}")] = np.radians(rng.uniform(-110, -5, N_STATES))
        q[:, names.index(f"ankle_angle{side}")] = np.radians(rng.uniform(-35, 25, N_STATES))
    m = millard.n_muscles
    return {"q": q, "qd": rng.uniform(-3.0, 3.0, q.shape),
            "activation": rng.uniform(0.02, 1.0, (N_STATES, m)),
            "tendon_force": rng.uniform(0.05, 1.5, (N_STATES, m)),
            "tendon_force_derivative": rng.uniform(-5.0, 5.0, (N_STATES, m))}


def _by_name(names, values):
    return dict(zip(names, map(float, values), strict=True))


def _grids():
    return {"fiber_lengths": FIBER_LENGTHS.tolist(),
            "fiber_velocities": FIBER_VELOCITIES.tolist(),
            "tendon_lengths": TENDON_LENGTHS.tolist()}


@pytest.fixture(scope="module")
def converted_by_opensim(millard, tmp_path_factory):
    directory = tmp_path_factory.mktemp("convert_gait10dof18musc")
    path = write_osim(millard, directory / "gait10dof18musc.osim")
    return run_opensim_script(TESTS / "opensim_preparation.py",
                              {"task": "convert", "model": str(path), **_grids()}, directory)


@pytest.fixture(scope="module")
def millard_by_opensim(millard, states, tmp_path_factory):
    directory = tmp_path_factory.mktemp("millard_gait10dof18musc")
    path = write_osim(millard, directory / "gait10dof18musc.osim")
    coordinates, muscles = millard.coordinate_names, millard.muscle_names
    task = {"model": str(path), **_grids(), "states": [
        {"q": _by_name(coordinates, states["q"][i]), "qd": _by_name(coordinates, states["qd"][i]),
         "activation": _by_name(muscles, states["activation"][i])} for i in range(N_STATES)]}
    return run_opensim_script(TESTS / "opensim_running_muscles.py", task, directory)


@pytest.fixture(scope="module")
def compliant_by_opensim(running, states, tmp_path_factory):
    directory = tmp_path_factory.mktemp("compliant_gait10dof18musc")
    path = write_osim(running, directory / "gait10dof18musc_running.osim")
    task = compliant_states_task(running, path, states)
    return run_opensim_script(TESTS / "opensim_compliant_tendon.py", task, directory)["states"]


def _curves(muscle):
    params = parameters_from_opensim(muscle.kind, muscle.parameters)
    model = muscle_model(params)
    return {"active": model.active_force_length_multiplier(params, FIBER_LENGTHS),
            "passive": model.passive_force_length_multiplier(params, FIBER_LENGTHS),
            "force_velocity": model.force_velocity_multiplier(params, FIBER_VELOCITIES),
            "tendon": model.tendon_force_length_multiplier(params, TENDON_LENGTHS)}


@pytest.mark.opensim
def test_conversion_equals_opensims_converter_on_the_millard_muscles(running,
                                                                       converted_by_opensim):
    """Every property OpenSim's converter sets on the 18 muscles is ours, and the curves."""
    assert converted_by_opensim["order"] == list(running.muscle_names)
    compared = set()
    for muscle in running.muscles:
        reference = converted_by_opensim["muscles"][muscle.name]
        assert reference["class"] == muscle.kind == "DeGrooteFregly2016Muscle"
        for key, value in reference["properties"].items():
            if key in muscle.parameters:
                assert muscle.parameters[key] == pytest.approx(value, rel=1e-15, abs=0), \
                    (muscle.name, key)
                compared.add(key)
        for key, values in _curves(muscle).items():
            np.testing.assert_allclose(np.asarray(values, float), reference[key], rtol=0,
                                       atol=1e-9, err_msg=f"{muscle.name} {key}")
    assert {"max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
            "pennation_angle_at_optimal", "max_contraction_velocity", "fiber_damping",
            "activation_time_constant", "deactivation_time_constant", "default_activation",
            "passive_fiber_strain_at_one_norm_force", "tendon_strain_at_one_norm_force",
            "ignore_tendon_compliance"} <= compared


@pytest.mark.opensim
def test_converted_compliant_muscles_match_opensim_degroote(running, states,
                                                             compliant_by_opensim):
    function, _ = node_function(running, metabolics=None, tendon="compliant")
    zeros = np.zeros((N_STATES, running.n_coordinates))
    outputs = evaluate_frames(function, states["q"], states["qd"], zeros, states["activation"],
                              states["activation"], np.zeros((N_STATES, len(running.actuators))),
                              states["tendon_force"], states["tendon_force_derivative"])
    named = dict(zip(function.name_out(), outputs, strict=True))

    def reference(key):
        return np.array([[entry[m][key] for m in running.muscle_names]
                         for entry in compliant_by_opensim])

    np.testing.assert_allclose(named["normalized_fiber_length"],
                               reference("normalized_fiber_length"), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(named["normalized_fiber_velocity"],
                               reference("normalized_fiber_velocity"), rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(named["muscle_force"], reference("tendon_force"), rtol=1e-12)
    theirs = reference("equilibrium_residual")
    sign = np.sign(np.sum(named["equilibrium_residual"] * theirs))
    np.testing.assert_allclose(named["equilibrium_residual"], sign * theirs, rtol=1e-9,
                               atol=1e-11)
    assert np.abs(theirs).max() > 0.1  # random states are far from equilibrium


@pytest.mark.opensim
def test_source_millard_muscles_match_opensim_millard(millard, states, millard_by_opensim):
    """The 18 Millard2012EquilibriumMuscles as loaded: curves, and rigid-tendon fibre states
    and tendon forces at the running poses (the model's muscle-tendon lengths and speeds,
    which tests/test_parity_foundation.py checks against OpenSim's paths)."""
    assert millard_by_opensim["order"] == list(millard.muscle_names)
    for k, muscle in enumerate(millard.muscles):
        reference = millard_by_opensim["curves"][muscle.name]
        assert reference["class"] == muscle.kind == "Millard2012EquilibriumMuscle"
        for key, values in _curves(muscle).items():
            np.testing.assert_allclose(np.asarray(values, float), reference[key], rtol=1e-6,
                                       atol=1e-7, err_msg=f"{muscle.name} {key}")
        params = parameters_from_opensim(muscle.kind, muscle.parameters)
        rows = [entry[muscle.name] for entry in millard_by_opensim["states"]]
        length = np.array([r["length"] for r in rows])
        speed = np.array([r["lengthening_speed"] for r in rows])
        activation = np.array([r["activation"] for r in rows])
        np.testing.assert_allclose(activation, states["activation"][:, k], rtol=1e-12)
        fiber, velocity, _ = rigid_tendon_fiber_state(params, length, speed)
        np.testing.assert_allclose(np.asarray(fiber, float).ravel(),
                                   [r["normalized_fiber_length"] for r in rows], rtol=1e-9)
        np.testing.assert_allclose(np.asarray(velocity, float).ravel(),
                                   [r["normalized_fiber_velocity"] for r in rows], rtol=1e-9,
                                   atol=1e-12)
        force = np.asarray(rigid_tendon_muscle_force(params, activation, length, speed),
                           float).ravel()
        np.testing.assert_allclose(force, [r["tendon_force"] for r in rows], rtol=1e-6,
                                   atol=1e-6 * muscle.max_isometric_force)


def test_what_the_conversion_changes(millard, running):
    """Same F0, lengths, pennation, time constants and strains at F0 (tendon 4.9 %, passive
    fibre 70 %); the curve shapes change (Millard's quintic Béziers → De Groote's analytic
    curves). Measured maxima over the working ranges, per curve, of |Millard − De Groote|."""
    differences = {"active": 0.0, "passive": 0.0, "force_velocity": 0.0, "tendon": 0.0}
    for source, converted in zip(millard.muscles, running.muscles, strict=True):
        assert source.name == converted.name
        for attribute in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                          "pennation_angle_at_optimal"):
            assert getattr(converted, attribute) == getattr(source, attribute)
        assert converted.parameters["tendon_strain_at_one_norm_force"] == 0.049
        assert converted.parameters["passive_fiber_strain_at_one_norm_force"] == 0.7
        ours, theirs = _curves(source), _curves(converted)
        for key in differences:
            differences[key] = max(differences[key], float(np.max(np.abs(
                np.asarray(ours[key], float) - np.asarray(theirs[key], float)))))
        # both tendons reach F0 at 4.9 % strain
        assert float(np.asarray(ours["tendon"])[-1]) == pytest.approx(1.0, abs=1e-6)
        assert float(np.asarray(theirs["tendon"])[-1]) == pytest.approx(1.0, abs=1e-3)
    print("max |Millard - De Groote| over 18 muscles:", differences)
    # measured 2026-12-21 (l̃_M 0.4-1.6, ṽ_M ±1, l̃_T 1-1.049), in units of F0
    measured = {"active": 0.179, "passive": 0.159, "force_velocity": 0.394, "tendon": 0.088}
    assert differences == pytest.approx(measured, abs=0.0015), differences
