"""Dynamic optimization of 2-D walking (Moco's example problems) on a CI-sized mesh."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from staticdyn.gait.elements import symmetry_pairs
from staticdyn.gait.outputs import (
    forward_simulation,
    full_cycle,
    gait_outputs,
    symmetric_pairs_of,
)
from staticdyn.gait.problems import build_problem
from staticdyn.io.storage import read_storage

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
MESH = 10  # CI mesh; the full problems use 50 (benchmarks/dynamic_vs_moco.py)


@pytest.fixture(scope="module")
def tracking():
    gait = build_problem("moco-2d-tracking")
    solution = gait.solve(MESH, progress=False)
    return gait, solution


def test_symmetry_pairs_cover_every_right_left_coordinate_and_muscle():
    gait = build_problem("moco-2d-tracking")
    pairs = symmetric_pairs_of(gait.layout)
    model = gait.layout.model
    for name in list(model.coordinate_names) + list(model.muscle_names):
        if name.endswith("_r"):
            assert pairs[name] == name[:-2] + "_l"
        if name.endswith("_l"):
            assert pairs[name] == name[:-2] + "_r"
    constraint = gait.problem.endpoint_constraints[0]
    # Moco's symmetryGoal of example2DWalking: 12 + 6 + 1 coordinate pairs, 18 activations,
    # the lumbar actuator control: 38 equations.
    assert constraint.size == 38
    assert "x_f[/jointset/hip_l/hip_flexion_l/value] = +x_0[/jointset/hip_r/hip_flexion_r/value]" \
        in constraint.labels
    state_pairs = symmetry_pairs(gait.layout.state_names,
                                 free=["/jointset/groundPelvis/pelvis_tx/value"])
    assert ("/forceset/soleus_l/activation", "/forceset/soleus_r/activation", 1.0) in state_pairs


def _inverse_dynamics_imbalance(gait, outputs) -> np.ndarray:
    """max |ID(q, q̇, q̈; gravity, foot contact) − muscle moments − actuator forces| per
    coordinate (N m or N), inverse dynamics recomputed from the outputs' kinematics and
    contact forces with the model's inverse-dynamics function (the one checked against
    OpenSim's)."""
    from staticdyn.model.contact import contact_forces_function
    from staticdyn.model.multibody import evaluate_frames, inverse_dynamics_function

    model = gait.layout.model
    q, qd, qdd = (t.to_numpy() for t in (outputs.coordinates, outputs.speeds,
                                         outputs.accelerations))
    contact, bodies = contact_forces_function(model)
    force, point = evaluate_frames(contact, q, qd)
    np.testing.assert_allclose(force, outputs.contact_forces.to_numpy(), atol=1e-9)
    (tau,) = evaluate_frames(inverse_dynamics_function(model, tuple(bodies)), q, qd, qdd,
                             force, point, np.zeros_like(force))
    actuators = np.zeros_like(tau)
    for k, actuator in enumerate(model.actuators):
        actuators[:, model.coordinate_index(actuator.coordinate)] += \
            actuator.optimal_force * outputs.actuator_controls.iloc[:, k].to_numpy()
    return np.abs(tau - outputs.muscle_moments.to_numpy() - actuators).max(axis=0)


def test_tracking_problem_converges_on_a_coarse_mesh(tracking):
    gait, solution = tracking
    assert solution.success, solution.message
    assert solution.max_constraint_violation < 1e-4
    assert set(solution.objective_terms) == {"state_tracking", "control_effort", "contact"}
    outputs = gait_outputs(gait.layout, solution)
    assert outputs.skeletal_residual.max() < 1e-2  # constr_viol_tol 1e-4 x residual scale 100
    # The muscle moments balance inverse dynamics (they are the static problem's input).
    assert _inverse_dynamics_imbalance(gait, outputs).max() < 1e-2  # N m, as the residual
    crossed = outputs.muscle_moments.filter(regex="^(hip|knee|ankle)")
    assert crossed.shape[1] == 6 and (crossed.abs().max() > 10).all()  # not trivially zero
    assert outputs.contact_forces.filter(like="_fy").max().max() > 300  # stance on the floor
    assert 100 < outputs.metabolic_rate.mean() < 2000


FORWARD_MESH = 100  # fine enough that the open-loop drift stays small over the half cycle


@pytest.fixture(scope="module")
def tracking_fine():
    gait = build_problem("moco-2d-tracking")
    return gait, gait.solve(FORWARD_MESH, progress=False)


def _forward_error_deg(gait, solution):
    outputs = gait_outputs(gait.layout, solution, metabolics=None)
    simulated = forward_simulation(gait.layout, solution)
    rotational = [c.name for c in gait.layout.model.coordinates if c.is_rotational]
    return np.rad2deg(simulated[rotational].to_numpy() - outputs.coordinates[rotational].to_numpy())


def _rms(values):
    return float(np.sqrt(np.mean(np.square(values))))


@pytest.mark.slow
def test_forward_simulation_reproduces_the_collocated_motion(tracking_fine):
    """Transcription check (issue acceptance): the optimal excitations and lumbar control,
    integrated from the initial state by SciPy's stiff BDF solver, reproduce the collocated
    joint angles within 2° RMS over the whole half cycle. Open-loop walking is unstable, so
    the check needs a mesh whose collocation error is small: measured 0.08° RMS over the half
    cycle with 100 Hermite-Simpson intervals, 4.2° with 50 and 27° with 10 (0.007°, 0.03° and
    2.4° over the first half)."""
    gait, solution = tracking_fine
    assert solution.success, solution.message
    assert _rms(_forward_error_deg(gait, solution)) < 2.0


def test_forward_simulation_on_a_coarse_mesh_holds_early_on(tracking):
    gait, solution = tracking
    error = _forward_error_deg(gait, solution)
    # 10 intervals: 0.31° RMS over the first quarter of the half cycle (then it drifts).
    assert _rms(error[: len(error) // 4 + 1]) < 1.0


def test_full_cycle_mirrors_the_half_cycle(tracking):
    gait, solution = tracking
    outputs = gait_outputs(gait.layout, solution)
    stride = full_cycle(outputs.coordinates, translation_columns=("pelvis_tx",))
    half = outputs.coordinates
    assert len(stride) == 2 * len(half) - 1
    duration = half.index[-1] - half.index[0]
    np.testing.assert_allclose(stride.index[-1], half.index[-1] + duration)
    np.testing.assert_allclose(stride["hip_flexion_l"].iloc[len(half):].to_numpy(),
                               half["hip_flexion_r"].iloc[1:].to_numpy())
    assert stride["pelvis_tx"].is_monotonic_increasing


def test_solution_round_trips_to_sto(tracking, tmp_path):
    _, solution = tracking
    path = solution.to_sto(tmp_path)
    table = read_storage(path)
    assert "/jointset/knee_r/knee_angle_r/value" in table.columns
    np.testing.assert_allclose(table["/forceset/soleus_r"].to_numpy(),
                               solution.controls["/forceset/soleus_r"].to_numpy())


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "staticdyn.cli", *args], capture_output=True,
                          text=True, timeout=900)


def test_dynamic_cli_contract(tmp_path):
    out = tmp_path / "tracking"
    result = _cli("dynamic", "--problem", "moco-2d-tracking", "--mesh", str(MESH), "--quiet",
                  "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in ("problem", "objective", "objective_terms", "iterations", "solve_seconds",
                "status", "max_constraint_violation"):
        assert key in summary
    assert summary["status"] == "Solve_Succeeded"
    assert (out / "solution.sto").is_file() and (out / "ipopt.log").is_file()
    assert read_storage(out / "muscle_moments.sto").shape[1] == 11
    # beside the solution, its stick-figure strip and animation (staticdyn animate's defaults)
    from PIL import Image

    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames == 60
    assert (out / "stick_figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_problem_is_rejected():
    from staticdyn.errors import DataError

    with pytest.raises(DataError, match="unknown problem"):
        build_problem("moco-3d-sprint")


def test_compliant_tendon_tracking_converges_with_tendon_equilibrium(tracking):
    """De Groote 2016 implicit tendon dynamics: tendon forces are states, the fiber-tendon
    balance a path constraint; the motion stays close to the rigid-tendon one."""
    gait_rigid, rigid = tracking
    gait = build_problem("moco-2d-tracking", tendon="compliant")
    assert "/forceset/soleus_r/normalized_tendon_force" in gait.layout.state_names
    assert "/forceset/soleus_r/implicitderiv_normalized_tendon_force" in \
        gait.problem.derivative_controls
    solution = gait.solve(MESH, progress=False)
    assert solution.success, solution.message
    outputs = gait_outputs(gait.layout, solution, metabolics=None)
    assert outputs.tendon_equilibrium_residual.max() < 1e-4  # IPOPT constr_viol_tol (F0 units)
    assert outputs.skeletal_residual.max() < 1e-2  # constr_viol_tol 1e-4 x residual scale 100
    tendon_force = solution.states.filter(like="normalized_tendon_force").to_numpy()
    assert tendon_force.max() > 0.2  # the tendons carry load (measured max 0.30 F0)
    rigid_angles = gait_outputs(gait_rigid.layout, rigid, metabolics=None).coordinates
    rotational = [c.name for c in gait.layout.model.coordinates if c.is_rotational]
    difference = np.rad2deg(outputs.coordinates[rotational] - rigid_angles[rotational])
    assert np.sqrt(np.mean(difference.to_numpy() ** 2)) < 5.0
    with pytest.raises(ValueError, match="compliant tendons"):
        forward_simulation(gait.layout, solution)


def test_per_distance_goals_divide_by_a_displacement_parameter():
    """moco-2d-metabolics, implicit program: the cost of transport divides by a parameter tied
    to the centre-of-mass displacement by an endpoint constraint; the guess satisfies it."""
    from staticdyn.gait.elements import displacement_of
    from staticdyn.gait.problems import complete_guess
    from staticdyn.ocp.problem import Guess
    from staticdyn.ocp.transcription import transcribe

    gait = build_problem("moco-2d-metabolics", skeletal_dynamics="implicit")
    assert gait.problem.parameter_names == ("displacement",)
    guess = gait.problem.guess
    assert 0.5 < guess.parameters[0] < 0.7  # the reference walks ~0.6 m in the half cycle
    transcription = transcribe(gait.problem, 5)
    w = transcription.initial_guess()
    import casadi

    g = np.asarray(casadi.Function("g", [transcription.variables],
                                   [transcription.constraints])(w)).ravel()
    block = next(b for b in transcription.blocks if "displacement_definition" in b.name)
    assert abs(g[block.offset]) < 1e-12
    # a guess read from a file (no parameters) is completed with its own displacement
    bare = Guess(guess.time, guess.states, guess.controls, state_names=guess.state_names,
                 control_names=guess.control_names)
    completed = complete_guess(gait, bare)
    assert completed.parameter_names == ("displacement",)
    assert completed.parameters[0] == pytest.approx(displacement_of(gait.layout, bare))


def test_forward_dynamics_zero_the_inverse_dynamics_residual():
    """Explicit skeletal dynamics: q̈ = M⁻¹(τ − b) puts the node's ID residual at zero."""
    from staticdyn.gait.musculoskeletal import forward_dynamics_function, node_function
    from staticdyn.model.builtin import load_model

    model = load_model("moco_2d_gait")
    forward = forward_dynamics_function(model)
    node, _ = node_function(model, metabolics=None)
    rng = np.random.default_rng(3)
    q = np.array([-0.25, 0.4, 0.95, 0.5, -0.1, -0.6, -0.2, 0.1, -0.1, 0.05])
    qd, a, control = rng.normal(0, 1, 10), rng.uniform(0.01, 1, 18), [0.2]
    qdd = forward(q, qd, a, a, control, [], [])
    residual = np.asarray(node(q, qd, qdd, a, a, control, [], [])[0]).ravel()
    assert np.abs(residual).max() < 1e-8
    assert np.abs(np.asarray(qdd)).max() > 1.0  # a real motion, not a trivial zero


@pytest.mark.parametrize("tendon", ["rigid", "compliant"])
def test_explicit_dynamics_jacobian_equals_automatic_differentiation(tendon):
    """The implicit-differentiation Jacobian of the forward dynamics equals CasADi's AD."""
    import casadi

    from staticdyn.gait.elements import gait_dynamics, gait_dynamics_jacobian

    gait = build_problem("moco-2d-metabolics", tendon=tendon, skeletal_dynamics="explicit")
    dynamics, given = gait_dynamics(gait.layout), gait_dynamics_jacobian(gait.layout)
    x = casadi.SX.sym("x", dynamics.size1_in(0))
    u = casadi.SX.sym("u", dynamics.size1_in(1))
    p, t = casadi.SX.sym("p", 0), casadi.SX.sym("t")
    automatic = casadi.Function("automatic", [x, u, p, t], [casadi.jacobian(
        dynamics(x, u, p, t), casadi.vertcat(x, u, p, t))])
    guess = gait.problem.guess
    states = guess.states[7, :x.numel()]
    controls = guess.controls[7, :u.numel()]
    ours = np.asarray(given(states, controls, [], 0.1))
    reference = np.asarray(automatic(states, controls, [], 0.1))
    assert np.abs(ours - reference).max() <= 1e-12 * np.abs(reference).max()
    assert gait_dynamics_jacobian(build_problem("moco-2d-tracking").layout) is None


def test_metabolics_explicit_program_is_mocos_and_the_default_is_the_implicit_one():
    """moco-2d-metabolics with explicit skeletal dynamics is Moco's own NLP (no q̈ controls,
    no residual constraint), unscaled variables, the cost of transport divided by the
    displacement itself; it converges on a coarse mesh with a zero ID residual. The default is
    the scaled implicit program (the one that lands on one optimum under rounding-level
    perturbations: docs/robust_optima.md)."""
    assert build_problem("moco-2d-metabolics").layout.skeletal_dynamics == "implicit"
    gait = build_problem("moco-2d-metabolics", skeletal_dynamics="explicit")
    problem = gait.problem
    assert gait.layout.skeletal_dynamics == "explicit"
    assert not any(name.endswith("/acceleration") for name in problem.control_names)
    assert problem.path_constraints == () and problem.parameters == ()
    assert {v.scale for v in (*problem.states, *problem.controls)} == {1.0}
    # 38 states and 19 controls per node, as Moco's 5757 variables on 50 intervals
    from staticdyn.ocp.transcription import transcribe

    assert transcribe(problem, 50).variables.numel() == 5757
    solution = gait.solve(MESH, progress=False)
    assert solution.success, solution.message
    assert set(solution.objective_terms) == {"state_tracking", "control_effort", "met"}
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", FutureWarning)  # no casadi values left in the outputs
        outputs = gait_outputs(gait.layout, solution)
    assert outputs.skeletal_residual.max() < 1e-6
    implicit = build_problem("moco-2d-metabolics")
    assert "skeletal_dynamics" in [c.name for c in implicit.problem.path_constraints]
    from staticdyn.errors import DataError

    with pytest.raises(DataError, match="skeletal_dynamics implicit only"):
        build_problem("ap2001-2d", skeletal_dynamics="explicit")


def test_ap2001_initial_joint_states_fixed_or_free():
    """A&P fixed the initial joint angles and velocities to averaged data (default);
    ``initial_joint_states="free"`` leaves them to the optimizer. The pelvis is free in both."""
    hip = "/jointset/hip_r/hip_flexion_r/value"
    pelvis = "/jointset/groundPelvis/pelvis_tilt/value"
    for choice, fixed in (("reference", True), ("free", False)):
        states = {v.name: v for v in build_problem(
            "ap2001-2d", tendon="rigid", initial_joint_states=choice).problem.states}
        def is_fixed(variable):
            return variable.initial_lower is not None and \
                bool(variable.initial_lower == variable.initial_upper)

        assert is_fixed(states[hip]) is fixed, choice
        assert not is_fixed(states[pelvis])
