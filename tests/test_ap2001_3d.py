"""``ap2001-3d``: Anderson & Pandy 2001's predictive problem on subject01's 3-D model."""

from __future__ import annotations

import numpy as np
import pytest

from staticdyn.gait.problems import (
    CATALOGUE,
    GUESS_PROBLEM,
    PROBLEM_OPTIONS,
    PROBLEMS,
)


@pytest.fixture(scope="module")
def ap3d():
    from staticdyn.gait.ap2001_3d import anderson_pandy_3d

    return anderson_pandy_3d()


def test_ap2001_3d_is_registered_with_the_tracking_guess():
    assert "ap2001-3d" in PROBLEMS and "ap2001-3d" in CATALOGUE
    assert PROBLEM_OPTIONS["ap2001-3d"] == {}
    assert GUESS_PROBLEM["ap2001-3d"] == "subject01-3d-tracking"


def test_ap2001_3d_is_declared_as_anderson_pandy(ap3d):
    from staticdyn.ocp.problem import Variable  # noqa: F401

    problem, layout = ap3d.problem, ap3d.layout
    model = layout.model
    assert model.n_muscles == 54 and model.n_coordinates == 19
    assert not model.actuators  # no residual or reserve actuators
    assert layout.tendon == "compliant"
    # A&P Eq. 2 time constants on every muscle, Eq. 2 activation dynamics
    for muscle in model.muscles:
        assert muscle.parameters["activation_time_constant"] == pytest.approx(0.022)
        assert muscle.parameters["deactivation_time_constant"] == pytest.approx(0.200)
    # fixed final time: subject01's half cycle
    assert problem.initial_time == pytest.approx(0.6182, abs=1e-3)
    assert problem.final_time == pytest.approx(1.2452, abs=1e-3)
    # goals: Eq. 9 (metabolic energy per distance + ligament penalty) and the regularizations
    names = [g.name for g in problem.goals]
    assert names[:2] == ["met", "ligament_penalty"]
    assert set(names[2:]) <= {"control_effort", "accelerations"}
    assert problem.goals[0].divide_by is not None
    assert problem.goals[1].weight == pytest.approx(0.001 / model.total_mass)
    # no speed constraint: symmetry and the displacement definition only
    constraints = [c.name for c in problem.endpoint_constraints]
    assert constraints == ["symmetry", "displacement_definition"]
    assert [p.name for p in problem.parameters] == ["displacement"]
    # initial joint states fixed to subject01's at right heel strike, pelvis free but tx
    t0 = problem.initial_time
    q0, qd0, _ = ap3d.tracking.reference.at(np.array([t0]))
    by_name = {v.name: v for v in problem.states}
    for coordinate in model.coordinates:
        j = model.coordinate_index(coordinate.name)
        joint = next(jt.name for jt in model.joints
                     if coordinate.name in [c.name for c in jt.coordinates])
        value = by_name[f"/jointset/{joint}/{coordinate.name}/value"]
        speed = by_name[f"/jointset/{joint}/{coordinate.name}/speed"]
        if coordinate.name.startswith("pelvis_") and coordinate.name != "pelvis_tx":
            assert value.initial_lower is None and speed.initial_lower is None
        else:
            assert value.initial_lower == value.initial_upper == pytest.approx(q0[0, j])
        if not coordinate.name.startswith("pelvis_"):
            assert speed.initial_lower == speed.initial_upper == pytest.approx(qd0[0, j])


def test_ap2001_3d_symmetry_covers_states_and_excitations(ap3d):
    layout = ap3d.layout
    symmetry = next(c for c in ap3d.problem.endpoint_constraints if c.name == "symmetry")
    n_q, n_m = layout.n_coordinates, layout.n_muscles
    # q without pelvis_tx, q̇ all, activations, tendon forces, excitations
    assert symmetry.function.numel_out() == (n_q - 1) + n_q + n_m + n_m + n_m


def test_ap2001_3d_guess_solution_is_used(ap3d):
    guess = ap3d.problem.guess
    assert guess is not None and "displacement" in guess.parameter_names
    assert guess.parameters[0] > 0.5  # about 0.7 m of centre-of-mass progression


def test_ap2001_3d_staged_solve_is_the_default(ap3d):
    from staticdyn.gait.ap2001_3d import PREDICTIVE_IPOPT

    assert type(ap3d.gait).__name__ == "StagedGaitProblem"
    for key, value in PREDICTIVE_IPOPT.items():
        assert ap3d.gait.ipopt_options[key] == value
    assert ap3d.gait.guess_completion is not None


def test_anderson_pandy_excitations_invert_eq_2():
    from staticdyn.gait.ap2001_3d import anderson_pandy_excitations
    from staticdyn.model.activation import anderson_pandy_activation_rate

    time = np.linspace(0.0, 0.5, 501)
    a = 0.3 + 0.2 * np.sin(2 * np.pi * time)[:, None] * np.array([1.0, 0.5])
    u = anderson_pandy_excitations(time, a)
    rate = anderson_pandy_activation_rate(u, a)
    np.testing.assert_allclose(rate[1:-1], np.gradient(a, time, axis=0)[1:-1], atol=1e-9)


# The reduced-mesh solve of the whole named path and its outputs: tests/test_paper_claims_3d.py
# (one solve for both).
