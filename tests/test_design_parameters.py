"""Design parameters (issue 16): segment scale factors and PCSA factors through the model
functions, on the running model (moco_2d_gait with toe spheres).

* at the nominal design the designed model's functions are the generic model's;
* ``model_at(values)`` (the numeric scaled model) equals the designed model at ``values``;
* ∂/∂p of kinematics, paths, mass matrix, inverse dynamics, contact and the node function's
  residual, muscle forces and metabolic rate equals central finite differences;
* the scaling rules and the volume by hand;
* OpenSim 4.6 poses a scaled model exported by ``write_osim`` as staticdyn does.
"""

from __future__ import annotations

import casadi
import numpy as np
import pytest

from staticdyn.gait.elements import design_variables, design_volume_constraint, gait_variables
from staticdyn.gait.musculoskeletal import node_function
from staticdyn.model.contact import contact_forces_function
from staticdyn.model.design import DesignSpace, designed_model, model_at
from staticdyn.model.metabolics import SPECIFIC_TENSION
from staticdyn.model.multibody import (
    forward_kinematics_function,
    inverse_dynamics_function,
    mass_matrix_function,
)
from staticdyn.model.parametric import is_designed
from staticdyn.model.paths import path_function
from staticdyn.scenarios.running.problem import running_musculoskeletal_model
from staticdyn.scenarios.running.spec import RunningSpec

DM = casadi.DM


@pytest.fixture(scope="module")
def generic():
    return running_musculoskeletal_model(RunningSpec())


@pytest.fixture(scope="module")
def space(generic):
    return DesignSpace(segments=DesignSpace.skeleton(generic).segments,
                       muscles=DesignSpace.strength(generic).muscles)


@pytest.fixture(scope="module")
def designed(generic, space):
    return designed_model(generic, space)


@pytest.fixture(scope="module")
def design(space):
    return np.random.default_rng(16).uniform(0.8, 1.2, space.size)


@pytest.fixture(scope="module")
def pose(generic):
    """A non-trivial running-like pose (rad, m) and its speeds and accelerations."""
    rng = np.random.default_rng(4)
    q = np.deg2rad([-10.0, 0.0, 0.0, 30.0, -5.0, -60.0, -15.0, 10.0, -20.0, 12.0])
    q[generic.coordinate_index("pelvis_tx")] = 0.3
    q[generic.coordinate_index("pelvis_ty")] = 0.92  # the right foot's spheres in the floor
    qd = rng.uniform(-2.0, 2.0, q.size)
    qdd = rng.uniform(-20.0, 20.0, q.size)
    return q, qd, qdd


def _node_inputs(node, q, qd, qdd, rng):
    """Inputs of a node function (without the design): the pose, then activations etc."""
    values = [q, qd, qdd]
    for i in range(3, 8):
        values.append(rng.uniform(0.6, 0.8, node.size_in(i)) if i == 6
                      else rng.uniform(0.1, 0.5, node.size_in(i)))
    return values


def _functions(model):
    """name → (function, the inputs it takes before the design) at ``pose``."""
    contact, bodies = contact_forces_function(model)
    return {
        "kinematics": forward_kinematics_function(model),
        "paths": path_function(model),
        "mass_matrix": mass_matrix_function(model),
        "inverse_dynamics": inverse_dynamics_function(model, ("calcn_r",)),
        "contact": contact,
        "node": node_function(model, metabolics="umberger2003", tendon="compliant")[0],
    }


def _arguments(name, function, pose):
    q, qd, qdd = pose
    rng = np.random.default_rng(7)
    if name in ("kinematics", "mass_matrix"):
        return [q]
    if name in ("paths", "contact"):
        return [q, qd]
    if name == "inverse_dynamics":
        return [q, qd, qdd, np.array([30.0, 700.0, 5.0]), np.array([0.4, 0.0, 0.08]),
                np.array([0.0, 0.0, 1.5])]
    return _node_inputs(function, q, qd, qdd, rng)


def _outputs(function, arguments):
    result = function(*arguments)
    result = result if isinstance(result, list | tuple) else [result]
    return [np.asarray(value, dtype=float) for value in result]


def test_the_design_space_names_groups_and_bounds(generic, space):
    assert space.size == len(space.names) == 7 * 3 + 9
    assert space.names[:4] == ("scale/pelvis/x", "scale/pelvis/y", "scale/pelvis/z",
                               "scale/femur/x")
    assert sorted(dict(space.segments)["femur"]) == ["femur_l", "femur_r"]
    assert dict(space.muscles)["vasti"] == ("vasti_r", "vasti_l")
    assert space.lower[0] == 0.8 and space.upper[0] == 1.2
    assert space.lower[-1] == 1.0 and space.upper[-1] == 1.2
    np.testing.assert_array_equal(space.nominal, np.ones(space.size))
    with pytest.raises(Exception, match="no body 'femur_x'"):
        DesignSpace(segments=(("femur", ("femur_x",)),)).validate(generic)
    with pytest.raises(ValueError, match="two groups"):
        DesignSpace(segments=(("a", ("femur_r",)), ("b", ("femur_r",))))


def test_nominal_design_gives_the_generic_functions(generic, designed, space, pose):
    assert is_designed(designed.model) and not is_designed(generic)
    ours = _functions(designed.model)
    theirs = _functions(generic)
    for name, function in theirs.items():
        arguments = _arguments(name, function, pose)
        assert ours[name].n_in() == function.n_in() + 1
        assert ours[name].name_in(ours[name].n_in() - 1) == "design"
        for a, b in zip(_outputs(ours[name], [*arguments, space.nominal]),
                        _outputs(function, arguments), strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, err_msg=name)
    mass = designed.function()(space.nominal)
    assert float(mass[0]) == pytest.approx(generic.total_mass, rel=1e-14)
    assert float(mass[1]) == pytest.approx(designed.nominal_muscle_volume, rel=1e-14)


def test_model_at_equals_the_designed_model_at_the_same_design(generic, designed, design,
                                                               pose):
    numeric = model_at(generic, designed.space, design)
    assert not is_designed(numeric)
    ours = _functions(designed.model)
    for name, function in _functions(numeric).items():
        arguments = _arguments(name, function, pose)
        for a, b in zip(_outputs(ours[name], [*arguments, design]),
                        _outputs(function, arguments), strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-10, err_msg=name)
    body_mass, volume = designed.function()(design)
    assert float(body_mass) == pytest.approx(numeric.total_mass, rel=1e-13)
    by_hand = sum(m.max_isometric_force / SPECIFIC_TENSION * m.optimal_fiber_length
                  for m in numeric.muscles)
    assert float(volume) == pytest.approx(by_hand, rel=1e-13)
    for muscle in designed.model.muscles:
        other = numeric.muscle(muscle.name)
        for key in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length"):
            value = casadi.Function("v", [designed.parameters], [muscle.parameters[key]])
            assert float(value(design)) == pytest.approx(other.parameters[key], rel=1e-13)


def test_design_derivatives_match_central_finite_differences(designed, design, pose):
    """∂/∂p of every function's outputs by AD against (f(p + h e_i) − f(p − h e_i))/2h."""
    step = 1e-6
    functions = _functions(designed.model)
    p = casadi.SX.sym("p", designed.space.size)
    checked = []
    for name, function in functions.items():
        arguments = _arguments(name, function, pose)
        outputs = function(*arguments, p)
        outputs = outputs if isinstance(outputs, list | tuple) else [outputs]
        stacked = casadi.vertcat(*[casadi.vec(o) for o in outputs])
        values = casadi.Function("f", [p], [stacked])
        jacobian = casadi.Function("j", [p], [casadi.jacobian(stacked, p)])
        exact = np.asarray(jacobian(design), dtype=float)
        for i in range(designed.space.size):
            e = np.zeros(designed.space.size)
            e[i] = step
            difference = (np.asarray(values(design + e), float)
                          - np.asarray(values(design - e), float)).ravel() / (2 * step)
            # truncation ~h² and rounding ~ε|terms|/h (sums of large terms): relative to the
            # entry and to the column's largest entry
            column = np.abs(exact[:, i])
            np.testing.assert_array_less(np.abs(difference - exact[:, i]),
                                         1e-5 * column + 1e-6 * column.max() + 1e-9,
                                         err_msg=f"{name}: d/d {designed.space.names[i]}")
        assert np.abs(exact).max() > 0, name
        checked.append(name)
    assert checked == ["kinematics", "paths", "mass_matrix", "inverse_dynamics", "contact",
                       "node"]


def test_the_scaling_rules_by_hand(generic):
    """A femur scaled (1.1, 0.9, 1.2), vasti PCSA × 1.15: mass, COM, inertia, joint offsets,
    path points, muscle lengths and F0 as the rules in staticdyn.model.design say."""
    space = DesignSpace(segments=(("femur", ("femur_r", "femur_l")),),
                        muscles=(("vasti", ("vasti_r", "vasti_l")),))
    s = np.array([1.1, 0.9, 1.2])
    numeric = model_at(generic, space, [*s, 1.15])
    before, after = generic.body("femur_r"), numeric.body("femur_r")
    factor = np.prod(s)
    assert after.mass == pytest.approx(before.mass * factor, rel=1e-14)
    np.testing.assert_allclose(after.mass_center, np.asarray(before.mass_center) * s)
    xx, yy, zz = before.inertia[:3]
    second = 0.5 * np.array([yy + zz - xx, xx + zz - yy, xx + yy - zz]) * factor * s**2
    np.testing.assert_allclose(after.inertia[:3], [second[1] + second[2], second[0] + second[2],
                                                   second[0] + second[1]], rtol=1e-14)
    assert numeric.total_mass == pytest.approx(
        generic.total_mass + 2 * before.mass * (factor - 1), rel=1e-14)
    knee, hip = numeric.joint_of_body("tibia_r"), numeric.joint_of_body("femur_r")
    np.testing.assert_allclose(knee.parent_frame.translation,
                               np.asarray(generic.joint_of_body("tibia_r").parent_frame
                                          .translation) * s)
    assert hip.parent_frame.translation == generic.joint_of_body("femur_r").parent_frame \
        .translation  # on the pelvis: not scaled
    vasti, old = numeric.muscle("vasti_r"), generic.muscle("vasti_r")
    for point, original in zip(vasti.path, old.path, strict=True):
        if point.body == "femur_r" and point.kind != "moving":
            np.testing.assert_allclose(point.location, np.asarray(original.location) * s)
        elif point.body != "femur_r":
            assert point == original
    from staticdyn.model.paths import muscle_paths

    geometry_only = model_at(generic, DesignSpace(segments=space.segments), s)
    zero = np.zeros((1, generic.n_coordinates))
    ratio = (muscle_paths(geometry_only, zero)["length"]
             / muscle_paths(generic, zero)["length"])[0]
    k = generic.muscle_names.index("vasti_r")
    assert vasti.optimal_fiber_length == pytest.approx(old.optimal_fiber_length * ratio[k])
    assert vasti.tendon_slack_length == pytest.approx(old.tendon_slack_length * ratio[k])
    assert vasti.max_isometric_force == pytest.approx(old.max_isometric_force * 1.15)
    soleus = numeric.muscle("soleus_r")  # spans no femur point: lengths unchanged
    assert soleus.optimal_fiber_length == generic.muscle("soleus_r").optimal_fiber_length
    assert ratio[k] != 1.0


def test_volume_constraint_and_design_variables_by_hand(generic):
    space = DesignSpace.strength(generic)
    states, controls, layout = gait_variables(generic, {}, tendon="rigid", design=space)
    variables = design_variables(layout)
    assert [v.name for v in variables] == [f"/design/{n}" for n in space.names]
    assert layout.n_design == 9 and (variables[0].lower, variables[0].upper) == (1.0, 1.2)
    constraint = design_volume_constraint(layout, 0.05)
    assert constraint.upper == (0.05,)
    factors = np.linspace(1.0, 1.2, 9)
    volume = sum(m.max_isometric_force * m.optimal_fiber_length
                 * factors[[g for g, (_, members) in enumerate(space.muscles)
                            if m.name in members][0]] for m in generic.muscles)
    nominal = sum(m.max_isometric_force * m.optimal_fiber_length for m in generic.muscles)
    n_x, n_u = len(states), len(controls)
    value = constraint.function(np.zeros(n_x), np.zeros(n_x), np.zeros(n_u), np.zeros(n_u),
                                factors, 0.0, 1.0)
    assert float(value) == pytest.approx(volume / nominal - 1.0, rel=1e-12)


@pytest.mark.opensim
def test_opensim_poses_a_scaled_model_as_model_at(generic, tmp_path):
    """A femur and tibia uniformly scaled 1.1 and 0.9, exported with write_osim and loaded
    by OpenSim 4.6: the same body origins, centres of mass and muscle-tendon lengths."""
    from opensim_reference import read_sto, run_opensim, write_sto

    from staticdyn.model.multibody import evaluate_frames
    from staticdyn.model.osim import write_osim
    from staticdyn.model.paths import muscle_paths

    space = DesignSpace(segments=(("femur", ("femur_r", "femur_l")),
                                  ("tibia", ("tibia_r", "tibia_l"))))
    numeric = model_at(generic, space, [1.1, 1.1, 1.1, 0.9, 0.9, 0.9])
    osim = write_osim(numeric, tmp_path / "scaled.osim")
    rng = np.random.default_rng(3)
    pose = {"pelvis_tilt": -10.0, "hip_flexion_r": 30.0, "knee_angle_r": -60.0,
            "ankle_angle_r": 10.0, "hip_flexion_l": -15.0, "knee_angle_l": -20.0,
            "ankle_angle_l": -5.0}
    q = np.tile([np.deg2rad(pose.get(name, 0.0)) for name in numeric.coordinate_names],
                (4, 1)) + rng.uniform(-0.3, 0.3, (4, numeric.n_coordinates))
    # inside every coordinate's range: beyond it OpenSim clamps moving points' coordinates
    # and staticdyn does not (staticdyn/model/paths.py)
    low, high = np.array([c.range for c in numeric.coordinates]).T
    q = np.clip(q, low + 1e-3, high - 1e-3)
    q[:, numeric.coordinate_index("pelvis_ty")] = 0.95
    time = np.arange(4) * 0.01
    sto = write_sto(tmp_path / "q.sto", time,
                    {name: q[:, k] for k, name in enumerate(numeric.coordinate_names)})
    kinematics = run_opensim({"task": "body_kinematics", "model": str(osim),
                              "coordinates_sto": str(sto)}, tmp_path / "kinematics")
    data = np.load(kinematics["outputs"]["body_kinematics"])
    origin, _, com, _ = evaluate_frames(forward_kinematics_function(numeric), q)
    for body in numeric.body_names:
        b = list(data["body_names"]).index(body)
        k = numeric.body_names.index(body)
        np.testing.assert_allclose(data["position"][:, b], origin[:, 3 * k:3 * k + 3],
                                   atol=1e-9, err_msg=body)
        np.testing.assert_allclose(data["mass_center_position"][:, b], com[:, 3 * k:3 * k + 3],
                                   atol=1e-9, err_msg=body)
    paths = run_opensim({"task": "muscle_paths", "model": str(osim), "coordinates_sto": str(sto),
                         "moment_arms": "none"}, tmp_path / "paths")
    lengths = read_sto(paths["outputs"]["lengths"])
    ours = muscle_paths(numeric, q)["length"]
    for k, muscle in enumerate(numeric.muscle_names):
        np.testing.assert_allclose(lengths[muscle].to_numpy(), ours[:, k], atol=1e-9,
                                   err_msg=muscle)


def test_the_running_problem_at_the_nominal_design_is_the_generic_problem(generic):
    """The running problem with PCSA factors free, evaluated at the nominal design: the same
    dynamics, path constraints, endpoint constraints and weighted goal integrands (MinCoT per
    kg) as the problem without a design; the design first in p, the displacement after it;
    a fixed design fixes their bounds; the volume constraint is there."""
    from staticdyn.scenarios.running.problem import (
        build_running_model,
        running_problem,
        synthetic_guess,
    )

    spec = RunningSpec()
    plain = build_running_model(spec)
    space = DesignSpace.strength(generic)
    with_design = build_running_model(spec, design=space)
    guess = synthetic_guess(plain)
    one = running_problem(plain, "mincot", 2.0, guess, staged=False).problem
    two = running_problem(with_design, "mincot", 2.0, guess, staged=False).problem
    assert two.parameter_names == (*(f"/design/{n}" for n in space.names), "displacement")
    assert "muscle_volume" in [c.name for c in two.endpoint_constraints]
    k = 40
    x, u, t = two.guess.states[k], two.guess.controls[k], two.guess.time[k]
    p1 = np.array([one.guess.parameters[-1]])
    p2 = np.concatenate([space.nominal, p1])

    def call(function, *arguments):
        """function(x, u, p, t) or (x0, xf, u0, uf, p, t0, tf) with the p it takes (the first
        k parameters, as the transcription passes them)."""
        index = 2 if len(arguments) == 4 else 4
        arguments = list(arguments)
        arguments[index] = arguments[index][:function.numel_in(index)]
        return np.asarray(function(*arguments), dtype=float)

    np.testing.assert_allclose(call(two.dynamics, x, u, p2, t), call(one.dynamics, x, u, p1, t),
                               rtol=1e-12, atol=1e-12)
    for a, b in zip(two.path_constraints, one.path_constraints, strict=True):
        np.testing.assert_allclose(call(a.function, x, u, p2, t), call(b.function, x, u, p1, t),
                                   rtol=1e-11, atol=1e-9, err_msg=a.name)
    for a, b in zip(two.goals, one.goals, strict=True):
        np.testing.assert_allclose(a.weight * call(a.integrand, x, u, p2, t),
                                   b.weight * call(b.integrand, x, u, p1, t), rtol=1e-12,
                                   err_msg=a.name)
    x0, xf = two.guess.states[0], two.guess.states[-1]
    u0, uf = two.guess.controls[0], two.guess.controls[-1]
    for a in two.endpoint_constraints:
        b = next((c for c in one.endpoint_constraints if c.name == a.name), None)
        if b is None:
            assert a.name == "muscle_volume"
            assert call(a.function, x0, xf, u0, uf, p2, 0.0, t).item() == pytest.approx(0.0,
                                                                                       abs=1e-15)
            continue
        np.testing.assert_allclose(call(a.function, x0, xf, u0, uf, p2, 0.0, t),
                                   call(b.function, x0, xf, u0, uf, p1, 0.0, t),
                                   rtol=1e-12, atol=1e-12, err_msg=a.name)
    values = np.linspace(1.0, 1.2, space.size)
    fixed = running_problem(with_design, "minact", 1.0, guess, staged=False,
                            design_values=values).problem
    bounds = [(v.lower, v.upper) for v in fixed.parameters[:space.size]]
    assert bounds == [(v, v) for v in values]
    np.testing.assert_allclose(fixed.guess.parameters[:space.size], values)


@pytest.fixture(scope="module")
def gait2354():
    from staticdyn.model.builtin import load_model

    return load_model("subject01_gait2354")


def test_custom_joint_translations_scale_with_the_parent(gait2354):
    """gait2354's knee (a CustomJoint whose translations are functions of the knee angle):
    with the femur scaled (1.1, 0.9, 1.05) the knee's p_FM is s ∘ p_FM at every angle; the
    pelvis' translations are degrees of freedom (identity functions) and stay unscaled."""
    from staticdyn.model.multibody import joint_transform

    s = (1.1, 0.9, 1.05)
    space = DesignSpace(segments=(("femur", ("femur_r", "femur_l")),
                                  ("pelvis", ("pelvis",))))
    numeric = model_at(gait2354, space, [*s, 1.2, 1.2, 1.2])
    knee, scaled = gait2354.joint_of_body("tibia_r"), numeric.joint_of_body("tibia_r")
    for angle in np.deg2rad([-100.0, -45.0, -5.0, 0.0]):
        q = {"knee_angle_r": casadi.SX(angle)}
        before = np.asarray(casadi.evalf(joint_transform(knee, q)[1])).ravel()
        after = np.asarray(casadi.evalf(joint_transform(scaled, q)[1])).ravel()
        np.testing.assert_allclose(after, before * np.array(s), rtol=1e-14, atol=1e-15)
        assert np.abs(before[:2]).min() > 0  # the knee translates in x and y
    pelvis = numeric.joint_of_body("pelvis")
    assert pelvis.transform_axes == gait2354.joint_of_body("pelvis").transform_axes


@pytest.mark.opensim
def test_opensim_poses_a_scaled_gait2354_as_model_at(gait2354, tmp_path):
    """The 3-D gait2354 with its femurs, tibias and pelvis scaled non-uniformly, exported
    with write_osim: OpenSim 4.6 puts every body origin where staticdyn does (the knee's
    scaled translation functions included)."""
    from opensim_reference import run_opensim, write_sto

    from staticdyn.model.multibody import evaluate_frames
    from staticdyn.model.osim import write_osim

    space = DesignSpace(segments=(("femur", ("femur_r", "femur_l")),
                                  ("tibia", ("tibia_r", "tibia_l")), ("pelvis", ("pelvis",))))
    numeric = model_at(gait2354, space, [1.1, 0.9, 1.05, 0.85, 1.15, 1.0, 1.2, 0.8, 1.1])
    osim = write_osim(numeric, tmp_path / "scaled.osim")
    rng = np.random.default_rng(5)
    q = rng.uniform(-0.4, 0.4, (3, numeric.n_coordinates))
    for k, c in enumerate(numeric.coordinates):
        low, high = c.range
        q[:, k] = np.clip(q[:, k], low, high)
    sto = write_sto(tmp_path / "q.sto", np.arange(3) * 0.01,
                    {name: q[:, k] for k, name in enumerate(numeric.coordinate_names)})
    result = run_opensim({"task": "body_kinematics", "model": str(osim),
                          "coordinates_sto": str(sto)}, tmp_path / "kinematics")
    data = np.load(result["outputs"]["body_kinematics"])
    origin, _, com, _ = evaluate_frames(forward_kinematics_function(numeric), q)
    for body in numeric.body_names:
        b, k = list(data["body_names"]).index(body), numeric.body_names.index(body)
        np.testing.assert_allclose(data["position"][:, b], origin[:, 3 * k:3 * k + 3],
                                   atol=1e-9, err_msg=body)
        np.testing.assert_allclose(data["mass_center_position"][:, b], com[:, 3 * k:3 * k + 3],
                                   atol=1e-9, err_msg=body)


@pytest.mark.parametrize("name", ["gait10dof18musc", "subject01_gait2354"])
def test_millard_and_thelen_muscles_take_designed_parameters(name):
    """The rigid-tendon node function with Bhargava metabolics of a Millard2012 model and of a
    Thelen2003 model: the nominal design gives the generic function, a random design the
    function of model_at."""
    from staticdyn.model.builtin import load_model

    model = load_model(name)
    space = DesignSpace(segments=DesignSpace.skeleton(model).segments,
                        muscles=DesignSpace.strength(model).muscles)
    designed = designed_model(model, space).model
    values = np.random.default_rng(1).uniform(0.8, 1.2, space.size)
    ours = node_function(designed, metabolics="bhargava2004", tendon="rigid")[0]
    generic = node_function(model, metabolics="bhargava2004", tendon="rigid")[0]
    numeric = node_function(model_at(model, space, values), metabolics="bhargava2004",
                            tendon="rigid")[0]
    rng = np.random.default_rng(0)
    arguments = [rng.uniform(0.1, 0.5, generic.size_in(i)) for i in range(generic.n_in())]
    for a, b in zip(_outputs(ours, [*arguments, space.nominal]), _outputs(generic, arguments),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-11)
    for a, b in zip(_outputs(ours, [*arguments, values]), _outputs(numeric, arguments),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-10)
