"""Fiber and tendon states at equilibrium (:mod:`staticdyn.fiber_equilibrium`) and what
``muscle-analysis`` writes of them; OpenSim's own numbers are in
``tests/test_parity_muscle_analysis.py``."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from staticdyn.errors import DataError
from staticdyn.fiber_equilibrium import default_activations, fiber_states
from staticdyn.inverse_dynamics import process_kinematics
from staticdyn.io.storage import read_storage, write_storage
from staticdyn.io.trials import load_trial
from staticdyn.model.builtin import load_model
from staticdyn.model.muscles import equilibrium_residual, parameters_from_opensim
from staticdyn.model.paths import muscle_paths

START, END, LOWPASS = 0.5, 1.6, 6.0


@pytest.fixture(scope="module")
def walk():
    """subject01's muscle paths along walk1, the fiber states at default activation."""
    model = load_model("subject01_gait2354")
    kinematics = process_kinematics(model, load_trial("subject01_walk1").coordinates,
                                    lowpass=LOWPASS, start=START, end=END, tool="analyze")
    paths = muscle_paths(model, kinematics.q, kinematics.qd)
    states = fiber_states(model, paths["length"], paths["lengthening_speed"])
    return model, kinematics, paths, states


def test_states_balance_tendon_and_fiber_force_by_the_muscle_models_own_residual(walk):
    model, _, paths, states = walk
    activation = default_activations(model)
    assert np.allclose(activation, 0.05)  # subject01's muscles set none: OpenSim's default
    assert states.converged.mean() > 0.999
    worst = 0.0
    for j, muscle in enumerate(model.muscles):
        parameters = parameters_from_opensim(muscle.kind, muscle.parameters)
        ok = states.converged[:, j]
        residual = equilibrium_residual(parameters, activation[j], paths["length"][ok, j],
                                        states.normalized_fiber_length[ok, j],
                                        states.normalized_fiber_velocity[ok, j])
        worst = max(worst, float(np.abs(np.asarray(residual)).max()))
        # the tendon force is the tendon curve at the reported tendon length
        np.testing.assert_allclose(
            states.tendon_length[:, j] + states.fiber_length[:, j]
            * np.cos(states.pennation_angle[:, j]), paths["length"][:, j], atol=1e-12)
    assert worst < 1e-7, worst  # units of F0 (OpenSim's tolerance is 1e-8 F0 in force)
    # the path speed is the tendon's plus the fiber's along the tendon (v_M / cos α)
    np.testing.assert_allclose(
        states.tendon_velocity + states.fiber_velocity / np.cos(states.pennation_angle),
        paths["lengthening_speed"], atol=1e-12)


def test_given_activations_are_used_and_the_default_reproduced(walk, tmp_path):
    from staticdyn.muscle_analysis import muscle_analysis

    model, kinematics, _, states = walk
    muscles = list(model.muscle_names)
    time = kinematics.time
    table = pd.DataFrame({"time": time, **{m: np.full(time.size, 0.05) for m in muscles}})
    same = write_storage(table, tmp_path / "same.sto", in_degrees=False, name="activations")
    coordinates = load_trial("subject01_walk1").coordinates
    analysis = muscle_analysis(model, coordinates, lowpass=LOWPASS, start=START, end=END,
                               activations=same)
    np.testing.assert_allclose(analysis.fibers["tendon_forces"].to_numpy(), states.tendon_force,
                               rtol=0, atol=1e-9)
    table[muscles] = 0.5
    stronger = muscle_analysis(model, coordinates, lowpass=LOWPASS, start=START, end=END,
                               activations=table)
    force = stronger.fibers["tendon_forces"]
    assert (force.median() > pd.Series(np.median(states.tendon_force, axis=0),
                                       index=muscles)).all()
    with pytest.raises(DataError, match="no activation column for muscle 'soleus_r'"):
        muscle_analysis(model, coordinates, lowpass=LOWPASS, start=START, end=END,
                        activations=table.drop(columns="soleus_r"))
    with pytest.raises(DataError, match="not in \\[0, 1\\]"):
        muscle_analysis(model, coordinates, lowpass=LOWPASS, start=START, end=END,
                        activations=table.assign(soleus_r=1.5))


def test_rigid_tendons_keep_the_tendon_at_slack_length():
    model = load_model("moco_2d_gait")  # DeGrooteFregly2016, ignore_tendon_compliance
    reference = load_trial("moco_2d_walking").coordinates
    from staticdyn.motion import coordinate_matrix, normalize_coordinate_columns

    table = normalize_coordinate_columns(reference)
    table = table[["time", *[c for c in model.coordinate_names if c in table.columns]]]
    time, q = coordinate_matrix(model, table, fill_missing=True)
    qd = np.gradient(q, time, axis=0)
    paths = muscle_paths(model, q, qd)
    states = fiber_states(model, paths["length"], paths["lengthening_speed"])
    slack = np.array([m.parameters["tendon_slack_length"] for m in model.muscles])
    np.testing.assert_allclose(states.tendon_length, np.broadcast_to(slack, q.shape[:1]
                                                                     + slack.shape), atol=1e-12)
    assert (states.tendon_velocity == 0).all() and (states.iterations == 0).all()
    assert (states.tendon_force > 0).all()


def test_cli_writes_the_states_and_says_when_a_model_has_none(tmp_path, capsys):
    from staticdyn.cli import main

    files = load_trial("subject01_walk1").write_opensim_files(tmp_path / "trial")
    out = tmp_path / "ma"
    assert main(["muscle-analysis", "--model", "subject01_gait2354", "--coordinates",
                 str(files["coordinates"]), "--lowpass", "6", "--start", "0.5", "--end", "1.6",
                 "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "bifemlh_l at 1.267 s" in err  # where OpenSim's equilibrium fails too
    for name in ("fiber_lengths", "fiber_velocities", "tendon_lengths", "tendon_velocities",
                 "tendon_forces", "pennation_angles", "normalized_fiber_lengths"):
        assert read_storage(out / f"{name}.sto").shape == (67, 55), name
    # --activations: a file without one muscle's column is refused in one line, nothing written
    forces = read_storage(out / "tendon_forces.sto")
    bad = write_storage(forces.drop(columns="soleus_r").assign(
        **{m: 0.2 for m in forces.columns if m not in ("time", "soleus_r")}),
        tmp_path / "activations.sto", in_degrees=False, name="activations")
    assert main(["muscle-analysis", "--model", "subject01_gait2354", "--coordinates",
                 str(files["coordinates"]), "--lowpass", "6", "--start", "0.5", "--end", "1.6",
                 "--activations", str(bad), "--out", str(tmp_path / "refused")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "activations.sto" in lines[0] and "soleus_r" in lines[0], lines
    assert not (tmp_path / "refused").exists()


def test_a_compliant_millard_model_gets_path_quantities_only():
    from staticdyn.muscle_analysis import muscle_analysis

    model = load_model("gait10dof18musc")  # Millard2012 muscles with compliant tendons
    time = np.linspace(0.0, 0.5, 11)
    table = pd.DataFrame({"time": time, **{c.name: np.full(time.size, c.default_value)
                                           for c in model.coordinates}})
    table["knee_angle_r"] = np.linspace(-0.2, -1.0, time.size)
    table.attrs["in_degrees"] = False
    analysis = muscle_analysis(model, table)
    assert analysis.fibers is None and len(analysis.lengths) == time.size
    with pytest.raises(DataError, match="Millard2012EquilibriumMuscle with a compliant tendon"):
        fiber_states(model, analysis.lengths.to_numpy(), analysis.lengthening_speeds.to_numpy())
    with pytest.raises(DataError, match="--activations: no fiber states"):
        muscle_analysis(model, table, activations=table)
