"""The predictive 2-D gait scenario (seed predictive_2d_gait.txt): the model's ZMP of a static
pose is its centre of mass's projection, static optimization with constant moment arms, and a
reduced solve whose muscle forces equal static optimization's on its motion, frame by frame."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from staticdyn.errors import DataError
from staticdyn.scenarios.gait2d.model import gait_model
from staticdyn.scenarios.gait2d.spec import Gait2DSpec

#: The CI's reduced solve: 10 Hermite–Simpson intervals (toe-off at the 2nd mesh point).
REDUCED = Gait2DSpec(mesh_intervals=10)


def test_zmp_of_a_static_pose_is_the_centre_of_mass_projection():
    model = gait_model(Gait2DSpec())
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = np.zeros(len(model.coordinates))
        q[model.index("pelvis_tx")] = rng.uniform(-1.0, 1.0)
        q[model.index("pelvis_ty")] = rng.uniform(0.8, 1.0)
        q[model.index("pelvis_tilt")] = rng.uniform(-0.3, 0.1)
        for name in ("hip_flexion_r", "hip_flexion_l", "knee_angle_r", "knee_angle_l",
                     "ankle_angle_r", "ankle_angle_l", "lumbar"):
            q[model.index(name)] = rng.uniform(-0.5, 0.3)
        force, x_zmp = model.zmp_of(q, np.zeros_like(q), np.zeros_like(q))
        assert force[0] == pytest.approx(0.0, abs=1e-9)
        assert force[1] == pytest.approx(model.skeleton.body_weight, rel=1e-12)
        assert x_zmp == pytest.approx(model.centre_of_mass(q)[0], abs=1e-12)


def test_model_has_the_seeds_eight_muscle_groups_per_leg_and_standing_moment_arms():
    model = gait_model(Gait2DSpec())
    assert len(model.muscles) == 16 and not any("bifemsh" in m for m in model.muscles)
    assert {m.min_control for m in model.skeleton.muscles} == {0.0}
    arms = dict(zip(model.muscles, model.moment_arms.T, strict=True))
    rows = {c: i for i, c in enumerate(model.muscle_joints)}
    # hamstrings: hip extensor and knee flexor; vasti knee extensor; soleus plantarflexor
    assert arms["hamstrings_r"][rows["hip_flexion_r"]] < 0
    assert arms["hamstrings_r"][rows["knee_angle_r"]] < 0
    assert arms["vasti_l"][rows["knee_angle_l"]] > 0
    assert arms["soleus_l"][rows["ankle_angle_l"]] < 0
    assert arms["tib_ant_r"][rows["ankle_angle_r"]] > 0
    assert arms["soleus_r"][rows["ankle_angle_l"]] == 0.0  # a right muscle, a left joint


def test_static_optimization_takes_constant_moment_arms(tmp_path):
    from staticdyn.inverse_dynamics import Kinematics
    from staticdyn.static.problem import StaticProblem, constant_moment_arms
    from staticdyn.static.solve import solve_static_problem

    model = gait_model(Gait2DSpec())
    skeleton = model.skeleton
    arms = model.moment_arms_full
    table = pd.DataFrame(arms.T, index=list(model.muscles), columns=list(model.coordinates))
    assert np.array_equal(np.array(constant_moment_arms(skeleton, table)), arms)
    with pytest.raises(DataError, match="muscles without a row"):
        constant_moment_arms(skeleton, table.iloc[1:])
    with pytest.raises(DataError, match="moment_arms"):
        StaticProblem(skeleton, moment_arms=((0.0,),))
    # three poses far apart get the same matrix (the paths' would differ)
    q = np.zeros((3, len(model.coordinates)))
    q[:, model.index("knee_angle_r")] = [0.0, -0.8, -1.5]
    kinematics = Kinematics(skeleton, np.arange(3.0), q, np.zeros_like(q), np.zeros_like(q))
    target = np.zeros_like(q)
    target[:, model.index("knee_angle_r")] = 40.0
    problem = StaticProblem(skeleton, muscles="ideal", coordinates=model.muscle_joints,
                            moment_arms=constant_moment_arms(skeleton, table))
    solution = solve_static_problem(problem, kinematics, target)
    assert solution.success
    forces = solution.muscle_forces.to_numpy()
    assert np.allclose(forces, forces[0], atol=1e-9)  # no pose dependence
    assert np.allclose(forces @ arms[model.index("knee_angle_r")], 40.0, atol=1e-8)


def test_a_mesh_that_splits_the_double_support_is_refused():
    from staticdyn.scenarios.gait2d.problem import solve_gait

    with pytest.raises(DataError, match="multiple of 5"):
        solve_gait(gait_model(Gait2DSpec(mesh_intervals=12)), progress=False)


@pytest.fixture(scope="module")
def reduced():
    from staticdyn.scenarios.gait2d.problem import solve_gait

    model = gait_model(REDUCED)
    return model, solve_gait(model, progress=False)


def test_reduced_solve_converges_to_a_symmetric_step(reduced):
    from staticdyn.scenarios.gait2d.report import step_outputs

    model, solve = reduced
    solution = solve.solution
    assert solution.status == "Solve_Succeeded"
    assert solution.max_constraint_violation <= 1e-4
    outputs = step_outputs(model, solve)
    tx = model.index("pelvis_tx")
    assert outputs.q[-1, tx] - outputs.q[0, tx] == pytest.approx(0.6, abs=1e-6)
    mirror = model.mirror_index()
    others = [i for i in range(len(mirror)) if i != tx]
    assert np.allclose(outputs.q[-1, others], outputs.q[0, mirror][others], atol=1e-6)
    # the ZMP ground's loads add up to what the motion needs: no pelvis residual
    assert np.abs(outputs.torques[:, :3]).max() < 1e-6
    # the muscle forces' symmetry follows from the torques' (node-wise static optima)
    forces = outputs.forces
    assert np.abs(forces[-1] - forces[0, model.muscle_mirror_index()]).max() < 1.0


def test_muscle_forces_equal_static_optimization_frame_by_frame(reduced):
    from staticdyn.scenarios.gait2d.report import step_outputs
    from staticdyn.scenarios.gait2d.static_comparison import (
        compare_with_static,
        external_loads,
        ground_reaction_table,
    )

    model, solve = reduced
    outputs = step_outputs(model, solve)
    loads = external_loads(ground_reaction_table(outputs.time, outputs.loads))
    comparison = compare_with_static(model, solve.solution, loads)
    assert comparison["static_success"]
    assert comparison["max_moment_residual_n_m"] < 1e-8
    # IPOPT's tolerance 1e-8 against DAQP's exact active set: within 0.1 % of f_max
    assert comparison["max_abs_difference_of_f_max"] < 1e-3
    dynamic, static = comparison["tables"]["dynamic"], comparison["tables"]["static"]
    assert dynamic.shape == static.shape == (solve.solution.time.size, 16)


def test_cli_writes_the_summary_ground_reactions_and_figures(tmp_path):
    from staticdyn.cli import main
    from staticdyn.io.external_loads import read_external_loads
    from staticdyn.io.storage import read_storage

    out = tmp_path / "gait2d"
    assert main(["scenario", "gait2d", "--mesh", "10", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scenario", "status", "iterations", "solve_seconds", "objective",
                "max_constraint_violation", "speed_m_per_s", "step_length_m", "step_time_s",
                "ground"):
        assert key in summary
    assert summary["scenario"] == "gait2d" and summary["ground"] == "zmp"
    assert summary["status"] == "Solve_Succeeded"
    assert summary["speed_m_per_s"] == 1.2 and summary["step_length_m"] == 0.6
    assert summary["step_time_s"] == pytest.approx(0.5)
    table = read_storage(out / "ground_reactions.mot")
    for foot in ("right", "left"):
        for column in ("force_vx", "force_vy", "force_vz", "force_px", "force_py",
                       "force_pz", "torque_x", "torque_y", "torque_z"):
            assert f"{foot}_{column}" in table.columns
    assert table["time"].iloc[-1] == pytest.approx(2.0)  # two strides
    loads = read_external_loads(out / "ground_reactions.xml")
    assert loads.names == ("right", "left")
    for name in ("solution.sto", "stick_figure.png", "joint_torques.png",
                 "ground_reactions.png", "muscle_forces.png", "static_vs_dynamic.csv"):
        assert (out / name).is_file(), name


def test_static_optimization_reads_constant_moment_arms_from_csv(tmp_path):
    from staticdyn.static.solve import static_optimization

    model = gait_model(Gait2DSpec())
    skeleton = model.skeleton
    table = pd.DataFrame(model.moment_arms_full.T, columns=list(model.coordinates))
    table.insert(0, "muscle", list(model.muscles))
    path = tmp_path / "arms.csv"
    table.to_csv(path, index=False)
    time = np.linspace(0.0, 0.4, 8)
    coordinates = pd.DataFrame({"time": time, **{c: np.zeros(8) for c in model.coordinates}})
    coordinates["pelvis_ty"] = 0.9
    coordinates["knee_angle_r"] = np.linspace(0.0, -1.2, 8)
    coordinates.attrs["in_degrees"] = False
    moments = pd.DataFrame({"time": time, **{c: np.zeros(8) for c in model.coordinates}})
    moments["knee_angle_r"] = 30.0
    solution = static_optimization(skeleton, coordinates, moments=moments, muscles="ideal",
                                   moment_arms=path)
    assert solution.success and solution.summary()["moment_arms"] == "constant"
    forces = solution.muscle_forces.to_numpy()
    assert np.allclose(forces, forces[0], atol=1e-9)
    table.drop(columns="muscle").to_csv(path, index=False)
    with pytest.raises(DataError, match="'muscle' column"):
        static_optimization(skeleton, coordinates, moments=moments, muscles="ideal",
                            moment_arms=path)
