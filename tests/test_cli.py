"""The ``staticdyn`` command line: contracts used by outside checks, and bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from staticdyn.io.storage import read_storage
from staticdyn.io.trials import load_trial


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "staticdyn.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


@pytest.fixture(scope="module")
def trial_files(tmp_path_factory) -> dict[str, Path]:
    return load_trial("subject01_walk1").write_opensim_files(tmp_path_factory.mktemp("trial"))


def test_models_lists_the_builtins_with_dof_and_muscles():
    result = run("models")
    assert result.returncode == 0, result.stderr
    lines = {line.split()[0]: line.split() for line in result.stdout.splitlines()[1:]}
    assert lines["subject01_gait2354"][1:3] == ["23", "54"]
    assert lines["gait2354"][1:3] == ["23", "54"]
    assert lines["gait10dof18musc"][1:3] == ["10", "18"]
    assert lines["moco_2d_gait"][1:3] == ["10", "18"]


def test_export_osim_writes_a_model_that_reads_back(tmp_path):
    from staticdyn.model.builtin import load_model
    from staticdyn.model.osim import read_osim

    out = tmp_path / "m.osim"
    result = run("export-osim", "gait10dof18musc", str(out))
    assert result.returncode == 0, result.stderr
    original = load_model("gait10dof18musc")
    again = read_osim(out)
    assert again.joints == original.joints and again.muscles == original.muscles


def test_inverse_dynamics_contract(trial_files, tmp_path):
    out = tmp_path / "id.sto"
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--loads", str(trial_files["external_loads"]),
                 "--lowpass", "6", "--start", "0.5", "--end", "1.6", "--out", str(out))
    assert result.returncode == 0, result.stderr
    table = read_storage(out)
    assert len(table) == 67
    assert "knee_angle_r_moment" in table.columns and "pelvis_ty_force" in table.columns


def test_muscle_analysis_contract(trial_files, tmp_path):
    out = tmp_path / "ma"
    result = run("muscle-analysis", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--lowpass", "6", "--start", "0.5", "--end",
                 "1.6", "--out", str(out))
    assert result.returncode == 0, result.stderr
    lengths = read_storage(out / "lengths.sto")
    assert lengths.shape == (67, 55)
    arms = sorted(p.stem for p in (out / "moment_arms").glob("*.sto"))
    assert len(arms) == 23 and "knee_angle_r" in arms


def test_static_contract_with_contact(trial_files, tmp_path):
    out = tmp_path / "so"
    result = run("static", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--loads", str(trial_files["external_loads"]),
                 "--lowpass", "6", "--start", "0.5", "--end", "1.6", "--muscles", "flv",
                 "--reserves", str(trial_files["actuators"]), "--contact", "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in ("frames", "solve_seconds", "max_moment_residual", "infeasible_frames",
                "backend", "muscles"):
        assert key in summary
    assert summary["frames"] == 67 and summary["infeasible_frames"] == []
    forces = read_storage(out / "forces.sto")
    # time, the model's muscles in its order, then every actuator of the file in its order
    from staticdyn.io.actuators import read_actuators
    from staticdyn.model.builtin import load_model

    muscles = list(load_model("subject01_gait2354").muscle_names)
    reserves = [a.name for a in read_actuators(trial_files["actuators"])]
    assert list(forces.columns[1:4]) == ["glut_med1_r", "glut_med2_r", "glut_med3_r"]
    assert list(forces.columns) == ["time", *muscles, *reserves]
    assert reserves[:6] == ["FX", "FY", "FZ", "MX", "MY", "MZ"]
    assert reserves[-1] == "lumbar_rotation_reserve"
    contact = read_storage(out / "joint_contact.sto")
    assert "hip_r_on_femur_r_in_ground_fx" in contact.columns
    assert np.isfinite(contact.to_numpy()).all()


# ----------------------------------------------------------------------------------------------
# bad input: non-zero exit, one readable line, no output left behind
# ----------------------------------------------------------------------------------------------
def _assert_clean_failure(result: subprocess.CompletedProcess, *fragments: str) -> None:
    assert result.returncode != 0
    message = result.stderr.strip()
    assert len(message.splitlines()) == 1, message
    assert message.startswith("staticdyn ")
    for fragment in fragments:
        assert fragment in message, message


def test_time_range_outside_the_data_fails_cleanly(trial_files, tmp_path):
    out = tmp_path / "id.sto"
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--lowpass", "6", "--start", "0.1",
                 "--out", str(out))
    _assert_clean_failure(result, "coordinates.mot", "outside the data")
    assert not out.exists()


def test_unknown_model_fails_cleanly(trial_files, tmp_path):
    result = run("inverse-dynamics", "--model", "nosuchmodel", "--coordinates",
                 str(trial_files["coordinates"]), "--out", str(tmp_path / "x.sto"))
    _assert_clean_failure(result, "nosuchmodel")


def test_motion_with_extra_coordinate_fails_cleanly(trial_files, tmp_path):
    text = trial_files["coordinates"].read_text().splitlines()
    header_end = text.index("endheader")
    # a consistent file with one more column: the header's column count says so too
    assert "nColumns=24" in text[:header_end]
    header = [line.replace("nColumns=24", "nColumns=25") for line in text[:header_end + 1]]
    labels = text[header_end + 1] + "\televator_height"
    rows = [row + "\t0" for row in text[header_end + 2:]]
    broken = tmp_path / "extra.mot"
    broken.write_text("\n".join(header + [labels] + rows) + "\n")
    out = tmp_path / "ma"
    result = run("muscle-analysis", "--model", "subject01_gait2354", "--coordinates",
                 str(broken), "--out", str(out))
    _assert_clean_failure(result, "extra.mot", "elevator_height")
    assert not out.exists()


def test_motion_missing_a_model_coordinate_fails_cleanly(trial_files, tmp_path):
    table = read_storage(trial_files["coordinates"])
    from staticdyn.io.storage import write_storage

    path = tmp_path / "missing.mot"
    write_storage(table.drop(columns="knee_angle_l"), path, in_degrees=True)
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(path), "--out", str(tmp_path / "id.sto"))
    _assert_clean_failure(result, "missing.mot", "knee_angle_l")
    assert not (tmp_path / "id.sto").exists()


def test_nan_in_coordinates_fails_cleanly(trial_files, tmp_path):
    text = trial_files["coordinates"].read_text().splitlines()
    row = text.index("endheader") + 10
    cells = text[row].split("\t")
    cells[5] = "NaN"
    text[row] = "\t".join(cells)
    path = tmp_path / "nan.mot"
    path.write_text("\n".join(text) + "\n")
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(path), "--out", str(tmp_path / "id.sto"))
    _assert_clean_failure(result, "nan.mot")
    assert not (tmp_path / "id.sto").exists()


def test_missing_in_degrees_fails_cleanly(trial_files, tmp_path):
    text = [line for line in trial_files["coordinates"].read_text().splitlines()
            if not line.startswith("inDegrees")]
    path = tmp_path / "nodegrees.mot"
    path.write_text("\n".join(text) + "\n")
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(path), "--out", str(tmp_path / "id.sto"))
    _assert_clean_failure(result, "nodegrees.mot", "inDegrees")


def test_truncated_motion_fails_cleanly(trial_files, tmp_path):
    text = trial_files["coordinates"].read_text()
    path = tmp_path / "cut.mot"
    path.write_text(text[: len(text) // 2 + 7])
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(path), "--out", str(tmp_path / "id.sto"))
    _assert_clean_failure(result, "cut.mot")


def test_malformed_osim_fails_cleanly(trial_files, tmp_path):
    from staticdyn.model.builtin import load_model
    from staticdyn.model.osim import write_osim

    path = write_osim(load_model("gait10dof18musc"), tmp_path / "m.osim")
    text = path.read_text()
    (tmp_path / "broken.osim").write_text(text[: len(text) // 3])
    result = run("muscle-analysis", "--model", str(tmp_path / "broken.osim"), "--coordinates",
                 str(trial_files["coordinates"]), "--out", str(tmp_path / "ma"))
    _assert_clean_failure(result, "broken.osim", "malformed XML")
    assert not (tmp_path / "ma").exists()


def test_static_without_loads_or_moments_fails_cleanly(trial_files, tmp_path):
    result = run("static", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--out", str(tmp_path / "so"))
    _assert_clean_failure(result, "--loads", "--moments")
    assert not (tmp_path / "so").exists()


def test_malformed_external_loads_fails_cleanly(trial_files, tmp_path):
    broken = tmp_path / "grf.xml"
    broken.write_text(trial_files["external_loads"].read_text().replace("</ExternalLoads>", ""))
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--loads", str(broken), "--out",
                 str(tmp_path / "id.sto"))
    _assert_clean_failure(result, "grf.xml")
    assert not (tmp_path / "id.sto").exists()


def test_static_contact_with_moments_only_is_refused(trial_files, tmp_path):
    """Joint reactions need the ground reactions: --contact with --moments (no --loads) would
    compute stance-phase contact forces without them, so it is refused before solving."""
    moments = tmp_path / "id.sto"
    result = run("inverse-dynamics", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--loads", str(trial_files["external_loads"]),
                 "--lowpass", "6", "--start", "0.5", "--end", "1.6", "--out", str(moments))
    assert result.returncode == 0, result.stderr
    out = tmp_path / "so"
    result = run("static", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--moments", str(moments), "--lowpass", "6",
                 "--start", "0.5", "--end", "1.6", "--reserves", str(trial_files["actuators"]),
                 "--contact", "--out", str(out))
    _assert_clean_failure(result, "--contact", "--loads")
    assert not out.exists()


def test_static_exponent_3_chooses_a_backend_that_solves_it(trial_files, tmp_path):
    """The default backend (auto) is one that solves the criterion asked for (daqp solves
    exponent 2 only), and summary.json says which."""
    out = tmp_path / "so3"
    result = run("static", "--model", "subject01_gait2354", "--coordinates",
                 str(trial_files["coordinates"]), "--loads", str(trial_files["external_loads"]),
                 "--lowpass", "6", "--start", "0.5", "--end", "0.56", "--muscles", "ideal",
                 "--reserves", str(trial_files["actuators"]), "--exponent", "3",
                 "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["exponent"] == 3.0 and summary["success"] is True
    assert summary["backend"] == "cvxpy" and summary["backend_requested"] == "auto"
    assert "(cvxpy)" in result.stdout


def test_report_refuses_an_option_the_3d_problem_does_not_take(tmp_path):
    # the default comparison is 3-D (ap2001-3d), whose metabolic model is fixed by its spec:
    # refused in one line before any solve, nothing written
    out = tmp_path / "report"
    result = run("report", "--metabolics", "bhargava2004", "--out", str(out))
    _assert_clean_failure(result, "ap2001-3d takes no metabolic model option")
    assert not out.exists()


def test_report_refuses_a_solution_of_another_model(tmp_path):
    # a solution directory is read on its own model; an explicit --model that disagrees fails
    directory = tmp_path / "dyn"
    directory.mkdir()
    (directory / "summary.json").write_text(json.dumps(
        {"problem": "moco-2d-tracking", "success": True, "tendon": "rigid",
         "skeletal_dynamics": "implicit"}))
    from staticdyn.gait.problems import build_problem
    from staticdyn.io.storage import write_storage

    gait = build_problem("moco-2d-tracking")
    guess = gait.problem.guess
    import pandas as pd

    table = pd.concat([pd.DataFrame({"time": guess.time}),
                       pd.DataFrame(guess.states, columns=list(guess.state_names)),
                       pd.DataFrame(guess.controls, columns=list(guess.control_names))], axis=1)
    write_storage(table, directory / "solution.sto", in_degrees=False, name="x")
    result = run("report", "--model", "subject01_gait2354_3d_gait", "--dynamic-solution",
                 str(directory), "--out", str(tmp_path / "report"))
    _assert_clean_failure(result, "not on --model subject01_gait2354_3d_gait")
    assert not (tmp_path / "report").exists()
