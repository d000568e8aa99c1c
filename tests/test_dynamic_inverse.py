"""Dynamic optimization on prescribed kinematics (``dynamic_inverse``): the known equivalences
with static optimization (issue 12, item 4), and a reduced-length solve of the built-in trial."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from staticdyn.errors import DataError
from staticdyn.inverse.solve import dynamic_inverse
from staticdyn.io.trials import load_trial
from staticdyn.model.activation import (
    ANDERSON_PANDY_FALL_TIME_CONSTANT as TAU_FALL,
)
from staticdyn.model.activation import (
    ANDERSON_PANDY_RISE_TIME_CONSTANT as TAU_RISE,
)
from staticdyn.model.builtin import load_model
from staticdyn.model.paths import muscle_paths
from staticdyn.model.preparation import lock_coordinates
from staticdyn.static.problem import StaticProblem
from staticdyn.static.solve import solve_static_problem

#: Moments met at every collocation point, N m (unscaled): issue 12's bound.
MOMENT_TOLERANCE = 1e-3


@pytest.fixture(scope="module")
def subject():
    return load_model("subject01_gait2354"), load_trial("subject01_walk1")


def knee_model(muscles: tuple[str, ...]):
    """subject01_gait2354 with every coordinate but the right knee locked at its default and
    only ``muscles`` kept: a one-degree-of-freedom model with real Thelen2003 muscles."""
    model = load_model("subject01_gait2354")
    locked = {c.name: c.default_value for c in model.coordinates if c.name != "knee_angle_r"}
    knee = lock_coordinates(model, locked)
    return replace(knee, muscles=tuple(m for m in knee.muscles if m.name in muscles),
                   name="knee_" + "_".join(muscles))


def knee_motion(time: np.ndarray, angle: np.ndarray, moment: np.ndarray):
    """(coordinates, moments) tables of a knee motion in radians and its knee moment, N m."""
    coordinates = pd.DataFrame({"time": time, "knee_angle_r": angle})
    coordinates.attrs["in_degrees"] = False
    return coordinates, pd.DataFrame({"time": time, "knee_angle_r_moment": moment})


def static_at_nodes(solution, muscles: str):
    """Static optimization at the dynamic solution's grid points, same kinematics and moments
    (the exact per-frame QP, DAQP)."""
    problem = StaticProblem(solution.problem.model, muscles=muscles,
                            reserves=solution.problem.reserves)
    return solve_static_problem(problem, solution.kinematics,
                                solution.target_moments.to_numpy(), backend="daqp")


def test_kinematics_at_collocation_points_are_inverse_dynamics_spline(subject):
    """``process_kinematics(times=)`` evaluates InverseDynamicsTool's quintic spline: at the
    tool's own frames it gives the tool's q, q̇, q̈; between them, values inside the range."""
    from staticdyn.inverse_dynamics import process_kinematics

    model, trial = subject
    frames = process_kinematics(model, trial.coordinates, lowpass=6, start=0.6, end=0.8)
    # the tool's frames start at the last (resampled) frame at or before 0.6 s
    start, end = float(frames.time[0]), float(frames.time[-1])
    at = process_kinematics(model, trial.coordinates, lowpass=6, start=start, end=end,
                            times=frames.time)
    for name in ("q", "qd", "qdd"):
        np.testing.assert_allclose(getattr(at, name), getattr(frames, name), rtol=0,
                                   atol=1e-12)
    between = process_kinematics(model, trial.coordinates, lowpass=6, start=start, end=end,
                                 times=0.5 * (frames.time[1:] + frames.time[:-1]))
    low = np.minimum(frames.q[1:], frames.q[:-1]) - 1e-3
    high = np.maximum(frames.q[1:], frames.q[:-1]) + 1e-3
    assert np.all((between.q >= low) & (between.q <= high))
    with pytest.raises(DataError, match="outside"):
        process_kinematics(model, trial.coordinates, lowpass=6, start=0.6, end=0.8,
                           times=np.array([0.55, 0.7]))


@pytest.mark.parametrize("muscles", ["ideal", "flv"])
def test_instantaneous_activation_equals_static_optimization(subject, muscles):
    """Activation as the control (no activation dynamics), rigid tendons, the activation
    criterion: each grid point is the static problem, so the solution is static optimization's
    frame by frame (A&P 2001's identity), activations and reserve controls within 1e-4."""
    model, trial = subject
    solution = dynamic_inverse(model, trial.coordinates, loads=trial.external_loads,
                               reserves=trial.reserves, lowpass=6, start=0.6, end=0.8,
                               muscles=muscles, activation="none", criterion="activation",
                               tolerance=1e-10, constraint_tolerance=1e-10)
    assert solution.success, solution.message
    static = static_at_nodes(solution, muscles)
    assert static.success
    difference = (solution.activations - static.activations).abs().to_numpy()
    assert difference.max() <= 1e-4, difference.max()
    assert solution.moment_residual.max() <= MOMENT_TOLERANCE
    # the comparison can fail: static optimization on other moments is another solution
    other = solve_static_problem(static.problem, solution.kinematics,
                                 1.05 * solution.target_moments.to_numpy(), backend="daqp")
    assert (solution.activations - other.activations).abs().to_numpy().max() > 1e-3


def inverted_anderson_pandy(activation: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """The excitation u ≥ 0 for which A&P 2001 Eq. 2 gives ȧ = ``rate`` at ``activation``:
    u²/τ_r + u (1/τ_f − a/τ_r) − (a/τ_f + ȧ) = 0."""
    a = 1.0 / TAU_RISE
    b = 1.0 / TAU_FALL - activation / TAU_RISE
    c = -(activation / TAU_FALL + rate)
    return (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)


def test_one_muscle_activation_is_static_and_excitation_leads_by_equation_2():
    """One muscle on a moving knee: the moment fixes the activation, so it is static
    optimization's; the excitation is Eq. 2 inverted at that activation and its rate, above
    the activation while it rises and below while it falls, and its peak comes first."""
    model = knee_model(("vas_int_r",))
    time = np.linspace(0.0, 1.0, 1001)
    angle = -0.6 + 0.3 * np.sin(2 * np.pi * time)
    target_activation = 0.3 + 0.1 * np.sin(2 * np.pi * 1.5 * time)
    target_rate = 0.1 * 2 * np.pi * 1.5 * np.cos(2 * np.pi * 1.5 * time)
    paths = muscle_paths(model, angle[:, None], np.gradient(angle, time)[:, None])
    moment = paths["moment_arms"][:, 0, 0] * model.muscles[0].max_isometric_force \
        * target_activation  # ideal muscle, F = a F0
    coordinates, moments = knee_motion(time, angle, moment)
    # A knee reserve (optimal force 1 N m) takes what the midpoints cannot meet exactly.
    solution = dynamic_inverse(model, coordinates, moments=moments, muscles="ideal",
                               activation="anderson_pandy", reserves={"knee_angle_r": 1.0},
                               mesh_interval=0.02, tolerance=1e-8, constraint_tolerance=1e-8)
    assert solution.success, solution.message
    assert solution.moment_residual.max() <= MOMENT_TOLERANCE
    static = static_at_nodes(solution, "ideal")
    activation = solution.muscle_activations["vas_int_r"].to_numpy()
    assert np.abs(activation - static.activations["vas_int_r"].to_numpy()).max() <= 1e-3
    assert solution.reserve_forces.abs().to_numpy().max() <= 0.05  # N m, of ~20 N m
    t = solution.time
    expected = inverted_anderson_pandy(np.interp(t, time, target_activation),
                                       np.interp(t, time, target_rate))
    excitation = solution.excitations["vas_int_r"].to_numpy()
    assert np.abs(excitation - expected).max() <= 5e-3, np.abs(excitation - expected).max()
    rate = np.interp(t, time, target_rate)
    fast = np.abs(rate) > 0.2
    assert np.all(np.sign(excitation - activation)[fast] == np.sign(rate)[fast])
    first_cycle = t < 0.6
    lead = t[first_cycle][np.argmax(activation[first_cycle])] - \
        t[first_cycle][np.argmax(excitation[first_cycle])]
    assert 0.02 <= lead <= 0.2, lead  # a first-order lag of ~20-200 ms


def test_two_muscles_differ_from_static_where_the_moment_drops_fast():
    """Extensor and flexor at the knee; the extension moment falls from 8 N m to 0 within
    ~50 ms. Static optimization drops the extensor at once; with Eq. 2 (τ_fall = 200 ms) the
    extensor cannot, so the flexor co-contracts: the solutions differ there, and agree while
    the moment is steady."""
    model = knee_model(("vas_int_r", "bifemsh_r"))
    time = np.linspace(0.0, 1.0, 1001)
    moment = 8.0 * 0.5 * (1.0 - np.tanh((time - 0.5) / 0.015))
    coordinates, moments = knee_motion(time, np.full_like(time, -0.5), moment)
    solution = dynamic_inverse(model, coordinates, moments=moments, muscles="flv",
                               activation="anderson_pandy", reserves={"knee_angle_r": 1.0},
                               mesh_interval=0.01, tolerance=1e-8, constraint_tolerance=1e-8)
    assert solution.success, solution.message
    assert solution.moment_residual.max() <= MOMENT_TOLERANCE
    static = static_at_nodes(solution, "flv")
    t = solution.time
    difference = (solution.muscle_activations
                  - static.activations[list(model.muscle_names)]).abs()
    steady, drop = t < 0.4, (t > 0.45) & (t < 0.7)
    assert difference[steady].to_numpy().max() <= 0.005
    assert difference["bifemsh_r"][drop].max() >= 0.1
    flexor = solution.muscle_activations["bifemsh_r"]
    assert flexor[drop].max() > 2 * static.activations["bifemsh_r"][drop].max()


def test_reduced_trial_compliant_solve(subject):
    """0.2 s of the built-in walk: 54 DeGroote muscles with compliant tendons, Eq. 2, CMC
    reserves; IPOPT succeeds, the moments are met, activations stay in their bounds, forces
    are tendon forces, and the summary holds the CLI's fields."""
    model, trial = subject
    solution = dynamic_inverse(model, trial.coordinates, loads=trial.external_loads,
                               reserves=trial.reserves, lowpass=6, start=0.6, end=0.8,
                               muscles="flv-compliant", activation="anderson_pandy")
    assert solution.success, solution.message
    assert solution.moment_residual.max() <= MOMENT_TOLERANCE
    activation = solution.muscle_activations.to_numpy()
    assert activation.min() >= 0.01 - 1e-8 and activation.max() <= 1 + 1e-8
    assert solution.muscle_forces.to_numpy().min() >= 0.0
    assert all(m.kind == "DeGrooteFregly2016Muscle" for m in solution.problem.model.muscles)
    summary = solution.summary()
    for key in ("frames", "solve_seconds", "iterations", "status", "objective",
                "max_constraint_violation", "max_moment_residual", "muscles", "activation"):
        assert key in summary
    assert summary["frames"] == len(solution.activations) == 11  # trapezoidal, 10 intervals
    assert summary["objective"] == pytest.approx(sum(solution.objective_terms.values()))


def test_free_midpoint_excitations_relax_hermite_simpson_as_moco_inverse(subject):
    """Moco's discrete problem (``free_midpoint_excitations``, MocoInverse's
    ``interpolate_control_midpoints`` false) on 0.1 s of the walk, Moco's set-up,
    Hermite–Simpson: a relaxation of the interpolated problem (objective not larger), the
    midpoint excitations leave the mean of their mesh values, the moments are still met at
    every grid point (midpoints too)."""
    from staticdyn.inverse.moco import MOCO_INVERSE_OPTIONS, moco_inverse_model, moco_reserves

    _, trial = subject
    model = moco_inverse_model(load_model("subject01_gait2354"))
    solutions = [dynamic_inverse(model, trial.coordinates, loads=trial.external_loads,
                                 reserves=moco_reserves(model), lowpass=6, start=0.6, end=0.7,
                                 method="hermite-simpson",
                                 **{**MOCO_INVERSE_OPTIONS, "free_midpoint_excitations": free})
                 for free in (False, True)]
    interpolated, free = solutions
    assert interpolated.success and free.success, (interpolated.message, free.message)
    assert free.objective <= interpolated.objective * (1 + 1e-6)
    for solution in solutions:
        assert solution.moment_residual.max() <= MOMENT_TOLERANCE
        assert len(solution.excitations) == 11  # 5 intervals, midpoints included
    excitation = free.excitations.to_numpy()
    off_mean = excitation[1::2] - 0.5 * (excitation[:-2:2] + excitation[2::2])
    assert np.abs(off_mean).max() > 1e-3
    excitation = interpolated.excitations.to_numpy()
    off_mean = excitation[1::2] - 0.5 * (excitation[:-2:2] + excitation[2::2])
    assert np.abs(off_mean).max() <= 1e-6


@pytest.mark.parametrize("options, message", [
    ({"muscles": "hill"}, "muscles must be one of"),
    ({"activation": "fast"}, "activation must be one of"),
    ({"criterion": "stress"}, "criterion must be one of"),
    ({"mesh_interval": 0.0}, "mesh_interval must be > 0"),
    ({"start": 0.8, "end": 0.7}, "before start time"),
    ({"method": "radau3"}, "method must be"),
])
def test_bad_options_raise_one_readable_error(subject, options, message):
    model, trial = subject
    arguments = {"loads": trial.external_loads, "start": 0.6, "end": 0.7, **options}
    with pytest.raises(DataError, match=message):
        dynamic_inverse(model, trial.coordinates, **arguments)
