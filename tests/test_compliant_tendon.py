"""Compliant tendons in the dynamic problem (De Groote 2016 implicit tendon dynamics) against
OpenSim 4.6's DeGrooteFregly2016Muscle in implicit tendon-compliance mode, live.

``tests/opensim_compliant_tendon.py`` (a subprocess, importing only opensim) evaluates the
muscles of the exported ``moco_2d_gait`` at poses of Moco's walking reference with random
activations, normalized tendon forces and tendon-force derivatives; the node function must give
the same fiber lengths, fiber velocities, tendon forces and equilibrium residuals.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from opensim_reference import compliant_states_task, run_opensim_script

from staticdyn.gait.musculoskeletal import node_function
from staticdyn.io.trials import load_trial
from staticdyn.model.builtin import load_model
from staticdyn.model.multibody import evaluate_frames
from staticdyn.model.osim import write_osim
from staticdyn.motion import normalize_coordinate_columns

needs_opensim = pytest.mark.opensim
HELPER = Path(__file__).resolve().with_name("opensim_compliant_tendon.py")
N_STATES = 6


@pytest.fixture(scope="module")
def model():
    return load_model("moco_2d_gait")


@pytest.fixture(scope="module")
def states(model):
    rng = np.random.default_rng(7)
    table = normalize_coordinate_columns(load_trial("moco_2d_walking").coordinates)
    rows = np.linspace(0, len(table) - 1, N_STATES).astype(int)
    q = np.column_stack([table[c].to_numpy()[rows] for c in model.coordinate_names])
    m = model.n_muscles
    return {"q": q, "qd": rng.uniform(-2.0, 2.0, q.shape),
            "activation": rng.uniform(0.02, 1.0, (N_STATES, m)),
            "tendon_force": rng.uniform(0.05, 1.5, (N_STATES, m)),
            "tendon_force_derivative": rng.uniform(-5.0, 5.0, (N_STATES, m))}


@pytest.fixture(scope="module")
def opensim(model, states, tmp_path_factory):
    directory = tmp_path_factory.mktemp("opensim_compliant_tendon")
    model_path = write_osim(model, directory / "moco_2d_gait.osim")
    task = compliant_states_task(model, model_path, states)
    return run_opensim_script(HELPER, task, directory)["states"]


@needs_opensim
def test_compliant_tendon_fiber_state_matches_opensim_implicit_mode(model, states, opensim):
    function, _ = node_function(model, metabolics=None, tendon="compliant")
    n_frames = N_STATES
    zeros = np.zeros((n_frames, model.n_coordinates))
    outputs = evaluate_frames(function, states["q"], states["qd"], zeros, states["activation"],
                              states["activation"], np.zeros((n_frames, len(model.actuators))),
                              states["tendon_force"], states["tendon_force_derivative"])
    named = dict(zip(function.name_out(), outputs, strict=True))

    def reference(key):
        return np.array([[entry[m][key] for m in model.muscle_names] for entry in opensim])

    np.testing.assert_allclose(named["normalized_fiber_length"],
                               reference("normalized_fiber_length"), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(named["normalized_fiber_velocity"],
                               reference("normalized_fiber_velocity"), rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(named["muscle_force"], reference("tendon_force"), rtol=1e-12)
    theirs = reference("equilibrium_residual")
    # OpenSim's residual is the same balance; compare up to its sign convention.
    sign = np.sign(np.sum(named["equilibrium_residual"] * theirs))
    np.testing.assert_allclose(named["equilibrium_residual"], sign * theirs, rtol=1e-9,
                               atol=1e-11)
    assert np.abs(theirs).max() > 0.1  # random states are far from equilibrium


def test_rigid_node_function_has_empty_tendon_inputs(model):
    function, _ = node_function(model, metabolics=None)
    assert function.size1_in("normalized_tendon_force") == 0
    assert function.size1_out("equilibrium_residual") == 0
    with pytest.raises(ValueError, match="tendon must be one of"):
        node_function(model, tendon="elastic")
