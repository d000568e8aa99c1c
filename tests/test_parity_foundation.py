"""Parity of the model engine with OpenSim 4.6, run live on the same inputs.

OpenSim runs in a subprocess (``opensim`` and ``casadi`` cannot share a process) on files that
staticdyn writes from its own built-in data: the exported .osim of each built-in model and the
subject01 walking trial. Tolerances are those of the foundation issue.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from opensim_reference import read_moment_arms, read_npz, read_sto, run_opensim

from staticdyn.inverse_dynamics import inverse_dynamics, process_kinematics
from staticdyn.io.storage import write_storage
from staticdyn.io.trials import load_trial
from staticdyn.model.builtin import list_models, load_model
from staticdyn.model.multibody import (
    evaluate_frames,
    forward_kinematics_function,
    inverse_dynamics_function,
    mass_matrix_function,
)
from staticdyn.model.osim import write_osim
from staticdyn.model.paths import muscle_paths
from staticdyn.motion import normalize_coordinate_columns

pytestmark = pytest.mark.opensim

START, END, LOWPASS = 0.5, 1.6, 6.0


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("opensim_parity")


@pytest.fixture(scope="module")
def subject01_files(workdir: Path) -> dict[str, Path]:
    """The built-in subject01 model and walking trial, written as OpenSim files."""
    files = load_trial("subject01_walk1").write_opensim_files(workdir / "trial")
    files["model"] = write_osim(load_model("subject01_gait2354"), workdir / "subject01.osim")
    return files


def _coordinates_sto(model, time: np.ndarray, q: np.ndarray, path: Path) -> Path:
    table = pd.DataFrame(q, columns=list(model.coordinate_names))
    table.insert(0, "time", time)
    write_storage(table, path, in_degrees=False, name="coordinates")
    return path


# ----------------------------------------------------------------------------------------------
def test_inverse_dynamics_matches_opensim_inverse_dynamics_tool(subject01_files, workdir):
    result = run_opensim({
        "task": "inverse_dynamics", "model": subject01_files["model"],
        "coordinates_mot": subject01_files["coordinates"],
        "external_loads_xml": subject01_files["external_loads"],
        "lowpass": LOWPASS, "start": START, "end": END,
        "output_dir": workdir / "id"}, workdir / "id")
    reference = read_sto(result["outputs"]["inverse_dynamics"])
    trial = load_trial("subject01_walk1")
    ours = inverse_dynamics(load_model("subject01_gait2354"), trial.coordinates,
                            trial.external_loads, lowpass=LOWPASS, start=START, end=END)
    table = ours.generalized_forces
    np.testing.assert_allclose(table.index.to_numpy(), reference["time"].to_numpy(), atol=1e-7)
    assert len(table) == 67
    for column in table.columns:
        expected = reference[column].to_numpy()
        rms = np.sqrt(np.mean((table[column].to_numpy() - expected) ** 2))
        tolerance = max(0.02 * np.abs(expected).max(),
                        0.5 if column.endswith("_moment") else 2.0)
        assert rms <= tolerance, f"{column}: RMS {rms:.3g} > {tolerance:.3g}"
        # In practice the agreement is at the level of the file's printed digits.
        assert rms < 1e-6, f"{column}: RMS {rms:.3g}"


@pytest.mark.parametrize("model_name", ["subject01_gait2354", "gait2354", "gait10dof18musc",
                                        "moco_2d_gait"])
def test_generalized_forces_match_opensim_inverse_dynamics_solver(model_name, workdir):
    model = load_model(model_name)
    rng = np.random.default_rng(7)
    n = model.n_coordinates
    q = rng.uniform(-0.6, 0.6, (5, n))
    qd = rng.uniform(-2, 2, (5, n))
    qdd = rng.uniform(-5, 5, (5, n))
    time = np.arange(5) * 0.01
    folder = workdir / f"gf_{model_name}"
    folder.mkdir()
    paths = {name: _coordinates_sto(model, time, values, folder / f"{name}.sto")
             for name, values in (("q", q), ("qdot", qd), ("qddot", qdd))}
    osim = write_osim(model, folder / "model.osim")
    result = run_opensim({"task": "generalized_forces", "model": osim, "q_sto": paths["q"],
                          "qdot_sto": paths["qdot"], "qddot_sto": paths["qddot"],
                          "mass_matrix": True, "output_dir": folder}, folder)
    reference = read_npz(result["outputs"]["npz"])
    function = inverse_dynamics_function(model)
    empty = np.zeros((5, 0))
    (tau,) = evaluate_frames(function, q, qd, qdd, empty, empty, empty)
    np.testing.assert_allclose(tau, reference["generalized_forces"], atol=1e-9, rtol=1e-9)
    (mass,) = evaluate_frames(mass_matrix_function(model), q)
    n = model.n_coordinates
    np.testing.assert_allclose(mass.reshape(5, n, n), reference["mass_matrix"], atol=1e-10)


@pytest.mark.parametrize("model_name", list_models())
def test_exported_model_round_trips_through_opensim(model_name, workdir):
    model = load_model(model_name)
    osim = write_osim(model, workdir / f"roundtrip_{model_name}.osim")
    info = run_opensim({"task": "model_info", "model": osim,
                        "output_dir": workdir / f"info_{model_name}"},
                       workdir / f"info_{model_name}")["info"]
    assert abs(info["total_mass"] - model.total_mass) <= 1e-9
    default_q = np.array([c.default_value for c in model.coordinates])
    origin, rotation, _, _ = (np.asarray(v).ravel() for v in
                              forward_kinematics_function(model)(default_q))
    bodies = {b["name"]: b for b in info["bodies"]}
    for i, name in enumerate(model.body_names):
        np.testing.assert_allclose(origin[3 * i:3 * i + 3], bodies[name]["origin_in_ground"],
                                   atol=1e-9, err_msg=name)
        np.testing.assert_allclose(rotation[9 * i:9 * i + 9],
                                   np.ravel(bodies[name]["rotation_in_ground"]), atol=1e-9)
    assert [c["name"] for c in info["coordinates"]] == list(model.coordinate_names)
    assert sorted(m["name"] for m in info["muscles"]) == sorted(model.muscle_names)


def _compare_paths(model, time, q, folder: Path):
    """Lengths and moment arms of all muscles × coordinates at exactly ``q``, both ways."""
    folder.mkdir(exist_ok=True)
    path = _coordinates_sto(model, time, q, folder / "q.sto")
    osim = write_osim(model, folder / "model.osim")
    result = run_opensim({"task": "muscle_paths", "model": osim, "coordinates_sto": path,
                          "moment_arms": "all", "output_dir": folder}, folder, timeout=900)
    lengths = read_sto(result["outputs"]["lengths"])
    arms = read_moment_arms(result)
    ours = muscle_paths(model, q)
    muscles = list(model.muscle_names)
    length_error = np.abs(ours["length"] - lengths[muscles].to_numpy()).max()
    arm_error = 0.0
    for j, coordinate in enumerate(model.coordinate_names):
        expected = arms[coordinate][muscles].to_numpy()
        arm_error = max(arm_error, np.abs(ours["moment_arms"][:, :, j] - expected).max())
    return length_error, arm_error


def test_muscle_lengths_and_moment_arms_match_opensim_along_walking(workdir):
    model = load_model("subject01_gait2354")
    kinematics = process_kinematics(model, load_trial("subject01_walk1").coordinates,
                                    lowpass=LOWPASS, start=START, end=END, tool="analyze")
    length_error, arm_error = _compare_paths(model, kinematics.time, kinematics.q,
                                             workdir / "paths_subject01")
    # Issue tolerance 1e-4 m for both; no frames near conditional-point switches are excluded.
    assert length_error <= 1e-4 and arm_error <= 1e-4
    assert length_error < 1e-9 and arm_error < 1e-9, (length_error, arm_error)


@pytest.mark.parametrize("model_name", ["gait10dof18musc", "moco_2d_gait"])
def test_planar_model_paths_match_opensim_along_moco_reference(model_name, workdir):
    model = load_model(model_name)
    reference = normalize_coordinate_columns(load_trial("moco_2d_walking").coordinates)
    time = reference["time"].to_numpy()
    assert {"hip_flexion_r", "knee_angle_l", "pelvis_ty"} <= set(reference.columns)
    q = np.column_stack([
        reference[c].to_numpy() if c in reference.columns else np.full(len(time), d)
        for c, d in ((c.name, c.default_value) for c in model.coordinates)])
    length_error, arm_error = _compare_paths(model, time, q, workdir / f"paths_{model_name}")
    assert length_error <= 1e-4 and arm_error <= 1e-4
    assert length_error < 1e-9 and arm_error < 1e-9, (length_error, arm_error)

