"""``staticdyn dynamic-inverse``: the output contract, and bad input as for ``staticdyn static``
(one readable line, non-zero exit, no output left behind)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from staticdyn.io.storage import read_storage
from staticdyn.io.trials import load_trial


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "staticdyn.cli", *args], capture_output=True,
                          text=True, timeout=600)


@pytest.fixture(scope="module")
def trial_files(tmp_path_factory) -> dict[str, Path]:
    return load_trial("subject01_walk1").write_opensim_files(tmp_path_factory.mktemp("trial"))


def motion_arguments(files: dict[str, Path], start: str = "0.6", end: str = "0.7") -> list[str]:
    return ["--model", "subject01_gait2354", "--coordinates", str(files["coordinates"]),
            "--lowpass", "6", "--start", start, "--end", end]


def test_dynamic_inverse_contract_with_contact(trial_files, tmp_path):
    """The files and summary fields issue 12 lists; forces and contact columns as
    ``staticdyn static`` writes them; the moments met in N m."""
    out = tmp_path / "di"
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), "--reserves",
                 str(trial_files["actuators"]), "--muscles", "flv", "--contact", "--quiet",
                 "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "activations.sto", "excitations.sto", "forces.sto", "joint_contact.sto",
        "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    for key in ("frames", "solve_seconds", "iterations", "status", "objective",
                "max_constraint_violation", "max_moment_residual", "muscles", "activation"):
        assert key in summary, key
    assert summary["status"] == "Solve_Succeeded"
    assert summary["frames"] == 6  # 5 mesh intervals of 0.02 s, trapezoidal
    assert summary["max_moment_residual"] <= 1e-3
    assert summary["muscles"] == "flv" and summary["activation"] == "anderson_pandy"
    static_out = tmp_path / "so"
    result = run("static", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), "--reserves",
                 str(trial_files["actuators"]), "--contact", "--out", str(static_out))
    assert result.returncode == 0, result.stderr
    for name in ("forces.sto", "joint_contact.sto"):
        dynamic, static = read_storage(out / name), read_storage(static_out / name)
        assert list(dynamic.columns) == list(static.columns), name
        assert np.isfinite(dynamic.to_numpy()).all()
    excitations = read_storage(out / "excitations.sto")
    assert list(excitations.columns[1:]) == list(read_storage(out / "forces.sto").columns[
        1:1 + excitations.shape[1] - 1])


def test_moco_set_up_names_moco_inverse_formulation(trial_files, tmp_path):
    """``--moco``: DeGroote activation dynamics, the excitation criterion, a reserve of
    optimal force 1 on each of the 23 coordinates, rigid FLV muscles, Moco's transcription
    (Hermite–Simpson with free midpoint excitations)."""
    out = tmp_path / "moco"
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), "--moco", "--quiet", "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["activation"] == "de_groote" and summary["criterion"] == "excitation"
    assert summary["muscles"] == "flv" and len(summary["reserves"]) == 23
    assert set(summary["objective_terms"]) == {"muscle_excitation", "reserves"}
    assert summary["max_moment_residual"] <= 1e-3
    assert summary["method"] == "hermite-simpson"


def test_tolerance_must_be_positive(trial_files, tmp_path):
    out = tmp_path / "di"
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), "--tolerance", "-1", "--quiet",
                 "--out", str(out))
    assert result.returncode != 0 and "--tolerance" in result.stderr
    assert not out.exists()


def test_unconverged_solve_keeps_its_last_iterate_and_exits_4(trial_files, tmp_path):
    """IPOPT stopped by --max-iterations: the files are written, the summary says so, exit 4."""
    out = tmp_path / "di"
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), "--max-iterations", "1", "--quiet",
                 "--out", str(out))
    assert result.returncode == 4, result.stderr
    assert "did not converge" in result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is False
    assert summary["status"] == "Maximum_Iterations_Exceeded" and summary["iterations"] == 1
    assert (out / "activations.sto").is_file()


def _assert_clean_failure(result: subprocess.CompletedProcess, out: Path,
                          *fragments: str) -> None:
    assert result.returncode != 0
    message = result.stderr.strip()
    assert len(message.splitlines()) == 1, message
    assert message.startswith("staticdyn dynamic-inverse: error: "), message
    for fragment in fragments:
        assert fragment in message, message
    assert not out.exists()


def test_without_loads_or_moments_fails_cleanly(trial_files, tmp_path):
    out = tmp_path / "di"
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--out", str(out))
    _assert_clean_failure(result, out, "--loads", "--moments")


def test_contact_with_moments_only_is_refused(trial_files, tmp_path):
    out = tmp_path / "di"
    moments = tmp_path / "id.sto"
    result = run("inverse-dynamics", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), "--out", str(moments))
    assert result.returncode == 0, result.stderr
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--moments", str(moments),
                 "--contact", "--out", str(out))
    _assert_clean_failure(result, out, "--contact needs --loads")


def test_time_range_outside_the_data_fails_cleanly(trial_files, tmp_path):
    out = tmp_path / "di"
    result = run("dynamic-inverse", *motion_arguments(trial_files, "0.1", "0.7"), "--loads",
                 str(trial_files["external_loads"]), "--out", str(out))
    _assert_clean_failure(result, out, "coordinates.mot", "outside the data")


def test_nan_in_coordinates_fails_cleanly(trial_files, tmp_path):
    text = trial_files["coordinates"].read_text().splitlines()
    row = text.index("endheader") + 10
    cells = text[row].split("\t")
    cells[5] = "NaN"
    text[row] = "\t".join(cells)
    path = tmp_path / "nan.mot"
    path.write_text("\n".join(text) + "\n")
    out = tmp_path / "di"
    result = run("dynamic-inverse", "--model", "subject01_gait2354", "--coordinates",
                 str(path), "--loads", str(trial_files["external_loads"]), "--out", str(out))
    _assert_clean_failure(result, out, "nan.mot")


def test_reserve_on_an_unknown_coordinate_fails_cleanly(trial_files, tmp_path):
    text = trial_files["actuators"].read_text().replace("<coordinate>knee_angle_r</coordinate>",
                                                        "<coordinate>knee_angle_x</coordinate>")
    path = tmp_path / "actuators.xml"
    path.write_text(text)
    out = tmp_path / "di"
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), "--reserves", str(path), "--out", str(out))
    _assert_clean_failure(result, out, "knee_angle_x")


@pytest.mark.parametrize("arguments, fragment", [
    (["--mesh-interval", "0"], "mesh_interval must be > 0"),
    (["--ipopt", "max_iter"], "NAME=VALUE"),
    (["--exponent", "0.5"], "exponent must be"),
])
def test_bad_options_fail_cleanly(trial_files, tmp_path, arguments, fragment):
    out = tmp_path / "di"
    result = run("dynamic-inverse", *motion_arguments(trial_files), "--loads",
                 str(trial_files["external_loads"]), *arguments, "--out", str(out))
    _assert_clean_failure(result, out, fragment)
