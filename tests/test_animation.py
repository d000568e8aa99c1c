"""Seeing a motion (``staticdyn animate``, :mod:`staticdyn.animation`): a dynamic solution's half
gait cycle shown as the full cycle, its feet on the floor in stance, the GIF and the strip
written by the CLI, bad input refused in one line with nothing written."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from staticdyn.animation import resample, solution_motion
from staticdyn.io.storage import read_storage, write_storage
from staticdyn.model.contact import contact_spheres
from staticdyn.stick_figure import motion_frames, side_of

MESH = 10  # as tests/test_dynamic_gait.py's CI mesh
FRAMES = 60


@pytest.fixture(scope="module")
def solution_directory(tmp_path_factory):
    """moco-2d-tracking on the CI mesh, written as ``staticdyn dynamic`` writes it."""
    from staticdyn.gait.run import solve_named_problem, write_solution_directory

    directory = tmp_path_factory.mktemp("animate") / "tracking"
    named = solve_named_problem("moco-2d-tracking", MESH, progress=False)
    assert named.solution.success, named.solution.message
    write_solution_directory(directory, named)
    return directory


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "staticdyn.cli", *args], capture_output=True,
                          text=True, timeout=600)


def _main(capsys, *args) -> tuple[int, str, str]:
    """``staticdyn ARGS`` in this process (the console script's ``main``): exit code, stdout,
    stderr."""
    from staticdyn.cli import main

    code = main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_half_cycle_becomes_the_full_cycle_with_the_solutions_own_contact_forces(
        solution_directory):
    motion = solution_motion(solution_directory)
    half = read_storage(solution_directory / "kinematics.sto")
    n = len(half)
    assert "full gait cycle" in motion.description
    assert len(motion.coordinates) == 2 * n - 1  # the mirrored first row is not repeated
    time = motion.coordinates.index.to_numpy()
    np.testing.assert_allclose(time[n - 1:] - time[n - 1], time[:n] - time[0], atol=1e-12)
    # second half = first with right and left swapped, pelvis_tx continued
    first, second = motion.coordinates.iloc[:n], motion.coordinates.iloc[n - 1:]
    np.testing.assert_allclose(second["hip_flexion_l"].to_numpy(),
                               first["hip_flexion_r"].to_numpy(), atol=1e-3)
    assert second["pelvis_tx"].iloc[-1] > first["pelvis_tx"].iloc[-1] + 0.3
    # the per-foot loads over the first half are the solution's contact_forces.sto, summed
    written = read_storage(solution_directory / "contact_forces.sto")
    for foot in ("right", "left"):
        for k, axis in enumerate("xyz"):
            columns = [c for c in written.columns
                       if c.endswith(f"_f{axis}") and side_of(c[:-3]) == foot[0]]
            assert len(columns) == 2
            np.testing.assert_allclose(motion.loads[foot].force[:n, k],
                                       written[columns].sum(axis=1).to_numpy(), atol=1e-6,
                                       err_msg=f"{foot} f{axis}")
    # and over the second half the other foot's: the mirror of the first
    np.testing.assert_allclose(motion.loads["left"].force[n - 1:, 1],
                               motion.loads["right"].force[:n, 1], rtol=1e-3, atol=0.5)


def test_stance_foot_stays_on_the_floor_in_every_animated_frame(solution_directory):
    """The acceptance check of issue 19: in stance (the foot carries > 10 % body weight), the
    foot's lowest contact-sphere bottom is within its contact penetration + 1 cm of the floor:
    at most 1 cm above it (not floating) and at most the penetration + 1 cm below it. The
    penetration is not the drawn geometry itself but the Hertz indentation at which the foot's
    smallest sphere alone would carry the foot's peak vertical force (deeper than any of its
    spheres needs without damping; per-frame forces are not a bound: Hunt-Crossley damping lets
    a rising foot's spheres sit deeper than their force alone implies)."""
    motion = resample(solution_motion(solution_directory), FRAMES)
    model = motion.model
    drawn = motion_frames(model, motion.coordinates, motion.loads)
    assert drawn.n_frames == FRAMES
    spheres = contact_spheres(model, motion.coordinates.to_numpy())
    np.testing.assert_allclose(spheres["centre"], drawn.sphere_centres, atol=1e-12)
    floor = 0.0  # the moco model's ContactHalfSpace: ground's y = 0 plane
    stiffness = min(float(f.parameters["stiffness"]) for f in model.contact_forces)
    radius = float(spheres["radius"].min())
    k = 0.5 * stiffness ** (2.0 / 3.0)
    hertz = (4.0 / 3.0) * k * np.sqrt(radius * k)  # f = hertz δ^1.5
    stance_frames = 0
    for foot, load in drawn.loads.items():
        members = [i for i, side in enumerate(drawn.sphere_sides) if side == foot[0]]
        bottom = (drawn.sphere_centres[:, members, 1] - drawn.sphere_radii[members]).min(axis=1)
        vertical = load.force[:, 1]
        stance = vertical > 0.1 * model.body_weight
        assert stance.any() and (~stance).any(), foot  # each foot has stance and swing
        penetration = (vertical.max() / hertz) ** (2.0 / 3.0)
        height = bottom[stance] - floor
        assert (height <= 0.01).all(), (foot, height.max())
        assert (height >= -(penetration + 0.01)).all(), (foot, height.min(), penetration)
        stance_frames += int(stance.sum())
    assert stance_frames >= FRAMES  # stance covers over half the cycle per foot, double support
    # in swing the foot leaves the floor somewhere
    right = [i for i, side in enumerate(drawn.sphere_sides) if side == "r"]
    bottom = (drawn.sphere_centres[:, right, 1] - drawn.sphere_radii[right]).min(axis=1)
    assert bottom.max() > 0.02


def test_animate_cli_writes_the_gif_and_the_strip_of_a_solution_and_of_a_motion_file(
        solution_directory, tmp_path, capsys):
    out = tmp_path / "figures"
    result = _cli("animate", str(solution_directory), "--frames", "12", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "full gait cycle" in result.stdout
    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames == 12
        first = np.asarray(gif.convert("RGB"))
        gif.seek(6)
        middle = np.asarray(gif.convert("RGB"))
    assert np.abs(first.astype(int) - middle).sum() > 0  # the figure moves
    assert (out / "stick_figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # a .mot on a model: the coordinates of the solution, in degrees as a user's file
    motion = solution_motion(solution_directory)
    table = motion.coordinates.copy()
    for coordinate in motion.model.coordinates:
        if coordinate.is_rotational:
            table[coordinate.name] = np.rad2deg(table[coordinate.name])
    mot = write_storage(table.reset_index(), tmp_path / "walk.mot", in_degrees=True,
                        name="walk")
    code, _, err = _main(capsys, "animate", str(mot), "--model", "moco_2d_gait", "--frames", "5")
    assert code == 0, err
    with Image.open(tmp_path / "walk_animation.gif") as gif:
        assert gif.n_frames == 5
    assert (tmp_path / "walk_stick_figure.png").is_file()


def test_animate_refuses_bad_input_in_one_line_and_writes_nothing(solution_directory,
                                                                   tmp_path, capsys):
    table = read_storage(solution_directory / "kinematics.sto").drop(columns="knee_angle_r")
    bad = write_storage(table, tmp_path / "bad.mot", in_degrees=False, name="bad")
    code, _, err = _main(capsys, "animate", str(bad), "--model", "moco_2d_gait")
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "bad.mot" in lines[0] and "knee_angle_r" in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.mot"]

    empty = tmp_path / "empty"
    empty.mkdir()
    code, _, err = _main(capsys, "animate", str(empty), "--model", "moco_2d_gait")
    assert code == 2 and "no kinematics.sto" in err
    assert list(empty.iterdir()) == []
    code, _, err = _main(capsys, "animate", str(bad))
    assert code == 2 and "give --model" in err
    failed = tmp_path / "failed"
    failed.mkdir()
    (failed / "summary.json").write_text('{"outcome": "failed", "model": "moco_2d_gait"}')
    code, _, err = _main(capsys, "animate", str(failed))
    assert code == 2 and "the solve failed" in err
    assert sorted(p.name for p in failed.iterdir()) == ["summary.json"]
    code, _, err = _main(capsys, "animate", str(solution_directory), "--frames", "1", "--out",
                         str(tmp_path / "one"))
    assert code == 2 and "--frames 1" in err
    assert not (tmp_path / "one").exists()


def test_report_shows_the_dynamic_solutions_animation(solution_directory, tmp_path):
    """The comparison report of a solution directory embeds its animation and strip, made
    there as ``staticdyn animate`` makes them (the directory had none)."""
    import base64
    import dataclasses
    import re

    from test_report_rendering import synthetic_inputs

    from staticdyn.compare.report import write_report

    inputs = dataclasses.replace(synthetic_inputs(), dynamic_directory=solution_directory)
    index = write_report(inputs, tmp_path / "report")
    figures = index.parent / "figures"
    with Image.open(figures / "animation.gif") as gif:
        assert gif.n_frames == FRAMES
    assert (index.parent / "dynamic" / "animation.gif").read_bytes() == \
        (figures / "animation.gif").read_bytes()
    page = index.read_text(encoding="utf-8")
    gifs = re.findall(r'src="data:image/gif;base64,([A-Za-z0-9+/=]+)"', page)
    assert [base64.b64decode(g) for g in gifs] == [(figures / "animation.gif").read_bytes()]
    assert "The predicted walk" in page and (figures / "stick_figure.png").is_file()
    assert not (solution_directory / "animation.gif").exists()  # the report's copy only


def test_version_is_the_projects(capsys):
    import tomllib
    from pathlib import Path

    import staticdyn

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert staticdyn.__version__ == pyproject["project"]["version"]
    from staticdyn.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"staticdyn {pyproject['project']['version']}"
