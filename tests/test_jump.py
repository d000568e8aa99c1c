"""The max-height jump scenario (seed max_height_jump.txt): the model equals the seed's Tables
1-2, the forward simulation and the optimal-control problem agree, and a reduced solve beats
the seed's hand-set sequence."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from staticdyn.scenarios.jump.model import jump_model
from staticdyn.scenarios.jump.problem import solve_jump
from staticdyn.scenarios.jump.simulate import (
    interpolated_excitation,
    simulate,
    simulate_seed_baseline,
)
from staticdyn.scenarios.jump.spec import JumpSpec

TABLE_1 = {"foot": (2.2, 0.175), "shank": (7.5, 0.435), "thigh": (15.15, 0.400)}
TABLE_2 = {"SOL": (20.0, 0.034, 4235, 0.360, 2.5), "OPF": (10.0, 0.036, 3590, 0.405, 2.6),
           "TA": (5.0, 0.070, 1400, 0.265, 2.7), "GAS": (12.0, 0.062, 2370, 0.411, 3.9),
           "VAS": (10.0, 0.090, 5400, 0.206, 3.0), "HAMS": (9.0, 0.106, 2350, 0.390, 2.6)}


def test_model_masses_and_lengths_equal_seed_table_1():
    model = jump_model(JumpSpec())
    skeleton = model.skeleton
    for name, (mass, _length) in TABLE_1.items():
        assert skeleton.body(name).mass == pytest.approx(mass)
    assert skeleton.total_mass == pytest.approx(24.85)
    # joint-to-joint lengths from the model's own kinematics, upright
    from staticdyn.model.multibody import forward_kinematics_function
    origin = np.asarray(forward_kinematics_function(skeleton)(np.zeros(3))[0]).reshape(-1, 3)
    index = {b: k for k, b in enumerate(skeleton.body_names)}
    points = [origin[index[b]] for b in ("foot", "shank", "thigh", "pelvis")]
    lengths = [np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:], strict=True)]
    assert lengths == pytest.approx([TABLE_1[b][1] for b in ("foot", "shank", "thigh")])


def test_muscle_parameters_equal_seed_table_2():
    model = jump_model(JumpSpec())
    assert [p.name for p in model.parameters] == list(TABLE_2)
    for params in model.parameters:
        alpha, l0, f0, lts, strain = TABLE_2[params.name]
        assert math.degrees(params.pennation_angle_at_optimal) == pytest.approx(alpha)
        assert params.optimal_fiber_length == pytest.approx(l0)
        assert params.max_isometric_force == pytest.approx(f0)
        assert params.tendon_slack_length == pytest.approx(lts)
        assert params.tendon_strain_at_one_norm_force == pytest.approx(strain / 100)


def test_body_mass_adds_a_point_mass_at_the_hip():
    model = jump_model(JumpSpec(body_mass=75.0))
    assert model.skeleton.total_mass == pytest.approx(75.0)
    assert model.skeleton.body("pelvis").mass == pytest.approx(75.0 - 24.85)


def test_explicit_fiber_velocity_is_the_root_of_the_equilibrium_residual():
    model = jump_model(JumpSpec())
    x = model.initial_state()
    x[6:12] = [0.3, 0.5, 0.05, 0.8, 0.9, 0.2]
    x[3:6] = [0.5, -1.0, 2.0]
    velocity = np.asarray(model.solved_velocity(x)).reshape(-1)
    residual = np.asarray(model.residual(x, np.concatenate([np.zeros(6), velocity])))
    assert np.max(np.abs(residual)) < 1e-7  # in units of F0M


@pytest.fixture(scope="module")
def reduced():
    model = jump_model(JumpSpec())
    baseline = simulate_seed_baseline(model)
    return model, baseline, solve_jump(model, "crouch", mesh_intervals=15, progress=False)


def test_reduced_solve_converges_and_beats_the_seed_baseline(reduced):
    model, baseline, result = reduced
    assert result.solution.status == "Solve_Succeeded"
    assert result.solution.max_constraint_violation <= 1e-4
    assert result.jump_height > baseline.jump_height
    assert result.jump_height > 0.0


def test_reduced_optimum_is_a_squat_jump_with_a_pushing_toe(reduced):
    model, _, result = reduced
    solution = result.solution
    x, u = solution.states.to_numpy(), solution.controls.to_numpy()
    rising = np.array([float(model.com_vertical_velocity(xi)) for xi in x])
    toe = np.array([float(model.outputs(xi, ui)[2]) for xi, ui in zip(x, u, strict=True)])
    assert rising.min() > -1e-6  # m/s: the COM never descends
    assert toe.min() > -1e-3 * model.spec.total_mass * model.spec.gravity
    assert solution.states["knee_angle_speed"].min() > -1e-6
    assert solution.states["knee_angle"].iloc[-1] > solution.states["knee_angle"].iloc[0]


def test_free_crouch_starts_static_at_the_crouch_knee():
    """JumpSpec.free_crouch: foot and ankle angles, activations and fibers free at t0 but
    static there (q̈ = ȧ = ṽM = 0, q̇ = 0), the knee at the crouch's flexion."""
    model = jump_model(replace(JumpSpec().with_body_mass(75.0), free_crouch=True))
    result = solve_jump(model, "crouch", mesh_intervals=12, progress=False)
    solution = result.solution
    assert solution.status == "Solve_Succeeded"
    x0, u0 = solution.states.iloc[0].to_numpy(), solution.controls.iloc[0].to_numpy()
    assert x0[2] == pytest.approx(-model.spec.crouch_knee_flexion)
    assert np.abs(x0[3:6]).max() == 0.0
    assert np.abs(np.asarray(model.dynamics(x0, u0))[3:]).max() < 1e-5  # static start
    assert np.abs(x0[[0, 1]] - model.initial_state()[[0, 1]]).max() > 1e-3  # not the fixed one


def test_seed_sequence_follows_section_4_3():
    from staticdyn.scenarios.jump.simulate import seed_sequence_excitation

    model = jump_model(JumpSpec())
    excitation, edges = seed_sequence_excitation(model)
    width = model.spec.baseline_interval
    names = list(model.spec.muscle_names)
    on = {k: {m for m, value in zip(names, excitation((k - 0.5) * width), strict=True) if value}
          for k in range(1, 7)}
    assert on == {1: set(), 2: {"HAMS"}, 3: {"VAS"}, 4: {"VAS", "SOL", "OPF"},
                  5: {"VAS", "SOL", "OPF"}, 6: {"VAS", "SOL", "OPF", "GAS"}}
    assert edges == pytest.approx([width * k for k in range(1, 7)])


def test_forward_simulation_of_the_optimal_excitations_reproduces_the_height(reduced):
    model, _, result = reduced
    solution = result.solution
    excitations = solution.controls.iloc[:, :6].to_numpy()
    check = simulate(model, interpolated_excitation(solution.time, excitations),
                     1.2 * result.lift_off_time, min_lift_off_time=0.5 * result.lift_off_time)
    assert check.lifted_off
    assert check.jump_height == pytest.approx(result.jump_height, rel=0.01)  # issue 13: 1 %


def test_piecewise_constant_excitations_cannot_beat_free_ones():
    model = jump_model(JumpSpec())
    free = solve_jump(model, "crouch", mesh_intervals=12, method="radau3", progress=False)
    seed_like = solve_jump(model, "crouch", mesh_intervals=12, progress=False,
                           excitations="piecewise-constant")
    assert free.solution.success and seed_like.solution.success
    assert seed_like.jump_height <= free.jump_height + 1e-6
    values = seed_like.solution.controls.iloc[:, :6].to_numpy()
    parameters = seed_like.solution.parameters
    first = np.array([parameters[f"{m}_excitation_1"] for m in model.spec.muscle_names])
    assert values[1] == pytest.approx(first, abs=1e-6)  # the first collocation point


def test_extensor_order_verdicts():
    from staticdyn.scenarios.jump.report import extensor_order

    def order(**onsets):
        return [{"muscle": m, "onset_s": t} for m, t in onsets.items()]

    assert extensor_order(order(VAS=0.01, GAS=0.03, SOL=0.04, OPF=0.04)) == "proximal-to-distal"
    assert extensor_order(order(VAS=0.05, GAS=0.01, SOL=0.01, OPF=0.02)) == "distal-to-proximal"
    assert extensor_order(order(VAS=0.006, GAS=0.006, SOL=0.006, OPF=0.006)) == "simultaneous"
    assert extensor_order(order(VAS=0.02, GAS=0.01, SOL=0.04, OPF=0.04)) == "mixed"


def test_cli_writes_the_summary(tmp_path):
    from staticdyn.cli import main

    out = tmp_path / "jump"
    code = main(["scenario", "jump", "--out", str(out), "--mesh", "12", "--guesses", "crouch"])
    summary = json.loads((out / "summary.json").read_text())
    assert code == 0
    for key in ("scenario", "body_mass_kg", "jump_height_m", "baseline_jump_height_m",
                "lift_off_time_s", "status", "iterations", "solve_seconds",
                "max_constraint_violation", "muscle_onset_order"):
        assert key in summary
    assert summary["jump_height_m"] > summary["baseline_jump_height_m"]
    assert (out / "solution.sto").exists() and (out / "index.html").exists()
    assert (out / "skeleton.osim").exists()
    # the motion as staticdyn animate shows it: the foot's ground force from crouch to lift-off
    from staticdyn.io.storage import read_storage

    grf = read_storage(out / "ground_reactions.mot")
    assert grf["ground_force_vy"].iloc[0] > 0 and abs(grf["ground_force_vy"].iloc[-1]) < 1.0
    assert (out / "animation.gif").is_file() and (out / "stick_figure.png").is_file()
    assert summary["extensor_onset_order"] in ("proximal-to-distal", "distal-to-proximal",
                                               "simultaneous", "mixed", "not recruited")


def test_cli_refuses_a_body_mass_below_the_leg_and_writes_nothing(tmp_path, capsys):
    from staticdyn.cli import main

    out = tmp_path / "jump"
    assert main(["scenario", "jump", "--body-mass", "20", "--out", str(out)]) == 2
    assert "24.85" in capsys.readouterr().err
    assert not out.exists()
