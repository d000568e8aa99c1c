"""The running-criteria scenario (issue 14, seed ``miller_2012_running_optimality.txt``): the
three criteria against hand computation on a given state, the spec's choices, the model's
relation to gait10dof18musc, and a reduced solve (whole file well under 90 s)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from staticdyn.gait.musculoskeletal import centre_of_mass_function, node_function
from staticdyn.model.builtin import load_model
from staticdyn.model.metabolics import MUSCLE_DENSITY, SPECIFIC_TENSION
from staticdyn.model.multibody import evaluate_frames
from staticdyn.model.muscles import muscle_model, parameters_from_opensim
from staticdyn.scenarios.running.problem import (
    build_running_model,
    criterion_values,
    synthetic_guess,
)
from staticdyn.scenarios.running.spec import CRITERIA, SEED_TABLE, RunningSpec


@pytest.fixture(scope="module")
def running():
    """The default model (gait10dof18musc) with rigid tendons: its muscle forces follow from
    the state by hand."""
    return build_running_model(RunningSpec(tendon="rigid"))


@pytest.fixture(scope="module")
def compliant():
    """The default model: compliant tendons (normalized tendon forces are states)."""
    return build_running_model(RunningSpec())


@pytest.fixture(scope="module")
def given(running):
    """A given state held for 0.3 s (every frame the same pose, zero speeds, constant
    activations = excitations), the pelvis displaced by 1.1 m between the first and last
    frames: integrals of constants, by hand."""
    model, layout = running.model, running.layout
    n, m = model.n_coordinates, model.n_muscles
    rng = np.random.default_rng(14)
    q = np.zeros(n)
    q[model.coordinate_index("pelvis_ty")] = 0.95
    q[model.coordinate_index("pelvis_tilt")] = math.radians(-12)
    for side in ("_r", "_l"):
        q[model.coordinate_index(f"hip_flexion{side}")] = math.radians(20)
        q[model.coordinate_index(f"knee_angle{side}")] = math.radians(-30)
        q[model.coordinate_index(f"ankle_angle{side}")] = math.radians(5)
    a = rng.uniform(0.05, 0.6, m)
    time = np.linspace(0.0, 0.3, 7)
    states = np.tile(np.concatenate([q, np.zeros(n), a]), (time.size, 1))
    states[:, model.coordinate_index("pelvis_tx")] = np.linspace(0.0, 1.1, time.size)
    controls = np.zeros((time.size, len(layout.control_names)))
    controls[:, :m] = a
    return time, states, controls, q, a


def test_minact_is_the_stride_mean_of_the_summed_squared_activations(running, given):
    time, states, controls, _, a = given
    values = criterion_values(running, time, states, controls)
    # (1/t_stride) ∫_stride Σ_R a² = (1/(2 T)) ∫_step Σ_R+L a² = Σ a² T / (2 T)
    assert values["minact"] == pytest.approx(np.sum(a**2) / 2, rel=1e-12)


def test_minstress_is_the_stride_mean_of_squared_stress_over_pcsa(running, given):
    time, states, controls, q, a = given
    model = running.model
    # F by hand from the DeGroote-Fregly muscle at the pose's path lengths, zero speed
    node, _ = node_function(model, metabolics=None)
    lengths = np.asarray(node(q, np.zeros_like(q), np.zeros_like(q), a, a, [0.0],
                              np.zeros(0), np.zeros(0))[6]).ravel()
    force = []
    for i, muscle in enumerate(model.muscles):
        parameters = parameters_from_opensim(muscle.kind, muscle.parameters)
        force.append(float(muscle_model(parameters).muscle_tendon_force(
            parameters, a[i], lengths[i], 0.0)))
    pcsa = np.array([mu.max_isometric_force for mu in model.muscles]) / 0.25e6  # m²
    stress_mpa = np.array(force) / pcsa / 1e6
    values = criterion_values(running, time, states, controls)
    assert values["minstress"] == pytest.approx(np.sum(stress_mpa**2) / 2, rel=1e-9)


def test_minstress_with_compliant_tendons_reads_the_tendon_force_states(compliant, given):
    time, states, controls, _, a = given
    model = compliant.model
    m = model.n_muscles
    tendon = np.random.default_rng(1).uniform(0.0, 1.2, m)  # F̃_T = F_T / F0
    full = np.hstack([states, np.tile(tendon, (time.size, 1))])
    controls = np.hstack([controls, np.zeros((time.size, m))])  # dF̃_T/dt
    assert full.shape[1] == len(compliant.layout.state_names)
    values = criterion_values(compliant, time, full, controls)
    # σ F / PCSA = σ F̃_T in MPa
    assert values["minstress"] == pytest.approx(np.sum((0.25 * tendon) ** 2) / 2, rel=1e-12)
    assert values["minact"] == pytest.approx(np.sum(a**2) / 2, rel=1e-12)


def test_mincot_is_gross_energy_over_mass_and_displacement(running, given):
    """Isometric (zero speeds): Umberger 2003's heat is its activation-maintenance rate,
    S A^0.6 h_AM (0.4 + 0.6 f_L on the descending limb), A = a (u = a), h_AM = 1.28·50 + 25
    W/kg at 50 % fast twitch, no work; + 1.93 W/kg for the whole body."""
    time, states, controls, q, a = given
    model = running.model
    node, _ = node_function(model, metabolics=None)
    outputs = node(q, np.zeros_like(q), np.zeros_like(q), a, a, [0.0], np.zeros(0),
                   np.zeros(0))
    fiber = np.asarray(outputs[7]).ravel()
    rate = 0.0
    for i, muscle in enumerate(model.muscles):
        parameters = parameters_from_opensim(muscle.kind, muscle.parameters)
        f_l = float(muscle_model(parameters).active_force_length_multiplier(parameters,
                                                                            fiber[i]))
        descending = 0.5 + 0.5 * math.tanh(10.0 * (fiber[i] - 1.0))  # the smoothed switch
        factor = 1.0 + descending * (0.4 + 0.6 * f_l - 1.0)
        mass = muscle.max_isometric_force / SPECIFIC_TENSION * MUSCLE_DENSITY \
            * muscle.optimal_fiber_length
        heat = 1.5 * a[i] ** 0.6 * (1.28 * 50 + 25) * factor  # W/kg, well above 1 W/kg
        rate += heat * mass
    rate += 1.93 * model.total_mass
    com = centre_of_mass_function(model)
    n = model.n_coordinates
    displacement = float(np.linalg.norm(np.asarray(com(states[-1, :n]) - com(states[0, :n]))))
    assert displacement == pytest.approx(1.1, rel=1e-12)
    values = criterion_values(running, time, states, controls)
    assert values["energy"] == pytest.approx(rate * 0.3, rel=1e-6)
    assert values["mincot"] == pytest.approx(rate * 0.3 / (model.total_mass * 1.1), rel=1e-6)


def test_passive_penalty_vanishes_inside_the_joint_ranges(running, given):
    time, states, controls, _, _ = given
    assert criterion_values(running, time, states, controls)["passive"] < 1e-3


def test_spec_holds_the_seeds_numbers():
    spec = RunningSpec()
    assert spec.tendon == "compliant"
    assert spec.speed == 3.65 and spec.standing_rate == 1.93
    assert spec.step_time_bounds == pytest.approx((0.326, 0.364))
    assert 0.5 / spec.step_time == pytest.approx(1.45, abs=0.01)  # half a 1.45 Hz stride
    assert spec.passive_weight == 0.001 and spec.metabolics == "umberger2003"
    assert SEED_TABLE["cost_of_transport_j_per_kg_m"]["human"] == (4.24, 0.90)
    assert set(CRITERIA) == {"mincot", "minact", "minstress"}


def test_the_model_is_gait10dof18musc_with_degroote_muscles_and_predsim_contact(running):
    """The default model is gait10dof18musc itself: its 18 Millard muscles converted to
    DeGrooteFregly2016 muscles with every length unchanged (not moco_2d_gait's tuned ones),
    its 75.2 kg, a lumbar actuator, and PredSim's six spheres per foot scaled by the feet's
    size ratio; ``contact="moco"``: moco_2d_gait's heel and MTP spheres plus the toe sphere,
    scaled the same way, stiffness ×10."""
    from staticdyn.scenarios.running.model import FALISSE_2022_SPHERES
    from staticdyn.scenarios.running.problem import running_musculoskeletal_model

    converted, original = running.model, load_model("gait10dof18musc")
    assert running.spec.model == "gait10dof18musc" and running.spec.contact_set == "falisse2022"
    assert converted.muscle_names == original.muscle_names
    assert converted.total_mass == pytest.approx(original.total_mass, rel=1e-15)
    for muscle, other in zip(original.muscles, converted.muscles, strict=True):
        assert muscle.kind == "Millard2012EquilibriumMuscle"
        assert other.kind == "DeGrooteFregly2016Muscle"
        for attribute in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                          "pennation_angle_at_optimal"):
            assert getattr(other, attribute) == getattr(muscle, attribute), attribute
        assert other.path == muscle.path
    assert [(a.name, a.coordinate) for a in converted.actuators] == [("lumbarAct",
                                                                      "lumbar_extension")]
    ratio = 0.1788 / 0.163409678774199  # calcn → MTP, gait10dof18musc / moco_2d_gait (x ≫ y, z)
    spheres = {g.name: g for g in converted.contact_geometry if g.radius is not None}
    assert len(spheres) == 12 and {g.radius for g in spheres.values()} == {0.032}
    (_, body, location), = [entry for entry in FALISSE_2022_SPHERES if entry[0] == "s5"]
    assert spheres["s5_r"].frame == f"{body}_r"
    assert spheres["s5_r"].location[0] == pytest.approx(ratio * location[0], rel=1e-4)
    assert spheres["s5_l"].location[2] == pytest.approx(-spheres["s5_r"].location[2])
    assert {f.parameters["stiffness"] for f in converted.contact_forces} == {1e6}
    moco_set = running_musculoskeletal_model(RunningSpec(contact="moco"))
    spheres = {g.name: g for g in moco_set.contact_geometry if g.radius is not None}
    assert sorted(spheres) == ["front_l", "front_r", "heel_l", "heel_r", "toe_l", "toe_r"]
    moco = load_model("moco_2d_gait")
    heel = next(g for g in moco.contact_geometry if g.name == "heel_r")
    assert spheres["heel_r"].location[0] == pytest.approx(ratio * heel.location[0], rel=1e-4)
    assert spheres["heel_r"].radius == heel.radius
    assert spheres["toe_r"].location[0] == pytest.approx(ratio * 0.235, rel=1e-4)
    base = moco.contact_forces[0].parameters["stiffness"]
    assert moco_set.contact_forces[0].parameters["stiffness"] == pytest.approx(
        base * RunningSpec().contact_stiffness_factor)
    moco_running = running_musculoskeletal_model(RunningSpec(model="moco_2d_gait"))
    assert len([g for g in moco_running.contact_geometry if g.radius]) == 6  # unchanged


def test_model_options_and_bad_input():
    from staticdyn.errors import DataError
    from staticdyn.scenarios.running.model import running_base_model

    assert running_base_model("moco_2d_gait") == load_model("moco_2d_gait")  # unchanged
    with pytest.raises(DataError, match="gait10dof18musc"):
        RunningSpec(model="gait2354")
    with pytest.raises(DataError, match="falisse2022"):
        RunningSpec(contact="soft")
    predsim = running_base_model("gait10dof18musc", "falisse2022")
    spheres = [g for g in predsim.contact_geometry if g.radius is not None]
    assert len(spheres) == 12 and {g.radius for g in spheres} == {0.032}
    assert {g.frame for g in spheres} == {"calcn_r", "toes_r", "calcn_l", "toes_l"}
    assert {f.parameters["stiffness"] for f in predsim.contact_forces} == {1e6}


def test_synthetic_guess_runs_with_a_flight_phase(running):
    guess = synthetic_guess(running)
    model = running.model
    tx = guess.states[:, model.coordinate_index("pelvis_tx")]
    assert (tx[-1] - tx[0]) / guess.time[-1] == pytest.approx(3.65)
    node, layout = node_function(model, metabolics=None)
    x, u = guess.states, guess.controls
    args = [np.asarray(v, float).T for v in running.layout.node_arguments(x.T, u.T)]
    contact = evaluate_frames(node, *args)[3]
    vertical = contact[:, 1::3].sum(axis=1)
    assert np.any(vertical < 1.0)  # some frames with both feet off the floor


def test_reduced_minact_solve_converges_and_runs(running):
    """MinAct on 15 intervals from the synthetic guess (the common guess's solve, with rigid
    tendons: 4 times faster than compliant ones): it converges, keeps the imposed speed and
    has a flight phase."""
    from staticdyn.scenarios.running.metrics import running_metrics
    from staticdyn.scenarios.running.problem import running_problem
    from staticdyn.scenarios.running.solve import _scales

    guess = synthetic_guess(running)
    scale = _scales(running, guess)["minact"]
    gait = running_problem(running, "minact", scale, guess, staged=False)
    solution = gait.solve(15, max_iterations=500, progress=False)
    assert solution.success, solution.message
    assert solution.max_constraint_violation <= 1e-4
    metrics = running_metrics(running, solution)
    assert metrics["speed_m_per_s"] == pytest.approx(3.65, rel=1e-6)
    assert 0.326 - 1e-6 <= metrics["step_time_s"] <= 0.364 + 1e-6
    assert metrics["flight_fraction"] > 0.05
    assert metrics["cost_of_transport_j_per_kg_m"] > 1.93 / 3.65  # at least the standing rate
    # the objective's criterion term is the criterion recomputed with the solver's quadrature
    assert solution.objective_terms["criterion"] == pytest.approx(
        metrics["criteria_values"]["minact"] / scale, rel=1e-6)


def test_cli_lists_the_scenario():
    from staticdyn.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["scenario", "running", "--criterion", "minact", "--out", "x"])
    assert args.criterion == "minact" and args.model == "gait10dof18musc"
    args = parser.parse_args(["scenario", "running", "--model", "moco_2d_gait", "--out", "x"])
    assert args.model == "moco_2d_gait"


def test_report_text_from_a_summary():
    from staticdyn.scenarios.running.report import findings, own_criterion_lowest, seed_table_rows

    def entry(cot, act, stress, vasti):
        return {"cost_of_transport_j_per_kg_m": cot, "peak_vasti_activation": vasti,
                "status": "Solve_Succeeded", "max_constraint_violation": 1e-8,
                "criteria_values": {"mincot": cot, "minact": act, "minstress": stress},
                "speed_m_per_s": 3.65, "stride_length_m": 2.4, "stride_frequency_hz": 1.5,
                "stance_fraction": 0.3}

    criteria = {"mincot": entry(4.0, 0.9, 0.03, 0.1), "minact": entry(4.5, 0.6, 0.02, 0.2),
                "minstress": entry(5.5, 0.7, 0.01, 0.05)}
    assert own_criterion_lowest(criteria) == {"mincot": True, "minact": True,
                                              "minstress": True}
    lines = findings({"criteria": criteria})
    assert lines[0].startswith("CoT order: MinCoT 4.00 < MinAct 4.50 < MinStress 5.50")
    assert "MinStress CoT 5.50: +1.4 SD from the human mean (outside 1 SD)" in lines
    assert lines[-1] == "all criteria converged from the same guess (violation ≤ 1e-4)"
    rows = {row[0]: row for row in seed_table_rows({"criteria": criteria})}
    assert rows["cost_of_transport_j_per_kg_m"][1:] == ["4.24 ± 0.90", "3.60 / 4.00",
                                                        "4.40 / 4.50", "4.70 / 5.50"]
    assert rows["speed_m_per_s"][2] == "3.64–3.67 / 3.65"


@pytest.mark.opensim
def test_running_contact_matches_opensim(running, tmp_path):
    """The scenario's contact (PredSim's six spheres per foot on calcn and toes) exported to
    .osim: OpenSim 4.6's SmoothSphereHalfSpaceForce gives the same forces at stance postures
    with the feet 2-15 mm into the floor and moving."""
    from pathlib import Path

    from opensim_reference import run_opensim_script

    from staticdyn.model.contact import contact_forces
    from staticdyn.model.osim import write_osim

    model = running.model
    names = model.coordinate_names
    rng = np.random.default_rng(3650)
    q = np.zeros((6, model.n_coordinates))
    qd = rng.uniform(-1.0, 1.0, q.shape)
    for i in range(q.shape[0]):
        q[i, names.index("pelvis_tilt")] = math.radians(rng.uniform(-20, -5))
        for side in ("_r", "_l"):
            q[i, names.index(f"hip_flexion{side}")] = math.radians(rng.uniform(-10, 30))
            q[i, names.index(f"knee_angle{side}")] = math.radians(rng.uniform(-40, -5))
            q[i, names.index(f"ankle_angle{side}")] = math.radians(rng.uniform(-30, 20))
        q[i, names.index("pelvis_ty")] = 0.0
        from staticdyn.scenarios.running.problem import _lowest_sphere

        lowest = min(_lowest_sphere(model, q[i:i + 1], s)[0] for s in ("_r", "_l"))
        q[i, names.index("pelvis_ty")] = -lowest - rng.uniform(0.002, 0.015)
    osim = write_osim(model, tmp_path / "running.osim")
    helper = Path(__file__).resolve().with_name("opensim_contact_metabolics.py")
    task = {"model": str(osim), "metabolics": False, "states": [
        {"q": dict(zip(names, q[i].tolist(), strict=True)),
         "qd": dict(zip(names, qd[i].tolist(), strict=True))} for i in range(q.shape[0])]}
    result = run_opensim_script(helper, task, tmp_path)
    ours = contact_forces(model, q, qd)
    frames = {f.name: next(g.frame for g in model.contact_geometry if g.name == f.sphere)
              for f in model.contact_forces}
    toes = [k for k, name in enumerate(ours["names"]) if frames[name].startswith("toes")]
    assert len(toes) == 4
    loaded = 0
    for i, entry in enumerate(result["states"]):
        for k, name in enumerate(ours["names"]):
            record = np.asarray(entry["contact"][name]["record"])
            scale = max(np.abs(record[:3]).max(), 1e-9)
            np.testing.assert_allclose(ours["force"][i, k], record[:3], rtol=0,
                                       atol=1e-8 * max(scale, 1.0))
            loaded += np.linalg.norm(record[:3]) > 100.0
    assert loaded >= 4  # real loads (hundreds of N to kN)
    assert np.abs(ours["force"][:, toes, 1]).max() > 100.0  # the toe spheres carry load too
