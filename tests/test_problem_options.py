"""What each named dynamic problem takes: options it does not take are refused before any solve,
and a dynamic solution is read only with the summary that says what it is."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from staticdyn.errors import DataError
from staticdyn.gait.problems import PROBLEM_OPTIONS, PROBLEMS, build_problem


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "staticdyn.cli", *args], capture_output=True,
                          text=True, timeout=600)


def test_every_problem_declares_its_options():
    assert set(PROBLEM_OPTIONS) == set(PROBLEMS)
    for name in ("moco-2d-tracking", "moco-2d-metabolics", "moco-2d-predictive"):
        assert set(PROBLEM_OPTIONS[name]) == {"tendon", "skeletal_dynamics"}
    assert PROBLEM_OPTIONS["ap2001-2d"]["skeletal_dynamics"] == ("implicit",)
    assert PROBLEM_OPTIONS["moco-2d-metabolics"]["skeletal_dynamics"] == ("implicit", "explicit")


@pytest.mark.parametrize("problem, option", [
    ("moco-2d-tracking", ("--metabolics", "bhargava2004")),
    ("moco-2d-metabolics", ("--initial-joint-states", "free")),
    ("moco-2d-tracking", ("--initial-joint-states", "reference")),
    ("ap2001-2d", ("--skeletal-dynamics", "explicit")),
])
def test_dynamic_cli_refuses_an_option_the_problem_does_not_take(tmp_path, problem, option):
    """One line, exit 2, nothing written, no solve (the tracking guess of ap2001-2d neither);
    the tiny mesh and iteration limit only bound the run should the option be dropped."""
    out = tmp_path / "dyn"
    result = _cli("dynamic", "--problem", problem, *option, "--mesh", "3", "--max-iterations",
                  "1", "--quiet", "--out", str(out))
    assert result.returncode == 2, result.stderr
    message = result.stderr.strip()
    assert len(message.splitlines()) == 1, message
    assert message.startswith(f"staticdyn dynamic: error: problem {problem}")
    assert option[0] in message
    assert "solving" not in message and not out.exists()


def test_build_problem_refuses_an_option_the_problem_does_not_take():
    with pytest.raises(DataError, match="moco-2d-tracking does not take metabolics"):
        build_problem("moco-2d-tracking", metabolics="bhargava2004")
    with pytest.raises(DataError, match="initial_joint_states"):
        build_problem("moco-2d-predictive", initial_joint_states="free")


def test_build_problem_records_its_options_with_defaults():
    gait = build_problem("moco-2d-metabolics")
    assert dict(gait.options) == {"tendon": "rigid", "skeletal_dynamics": "implicit"}
    gait = build_problem("ap2001-2d", tendon="rigid")
    assert dict(gait.options) == {"metabolics": "umberger_anderson", "tendon": "rigid",
                                  "skeletal_dynamics": "implicit",
                                  "initial_joint_states": "reference"}
    assert gait.layout.tendon == "rigid"


# ----------------------------------------------------------------------------------------------
# reading a dynamic solution (compare/pipeline.py)
# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tracking_directory(tmp_path_factory) -> Path:
    """A solution.sto of moco-2d-tracking: its guess written as a solution (not solved)."""
    from staticdyn.io.storage import write_storage

    gait = build_problem("moco-2d-tracking")
    guess = gait.problem.guess
    import pandas as pd

    table = pd.concat([pd.DataFrame({"time": guess.time}),
                       pd.DataFrame(guess.states, columns=list(guess.state_names)),
                       pd.DataFrame(guess.controls, columns=list(guess.control_names))], axis=1)
    directory = tmp_path_factory.mktemp("tracking")
    write_storage(table, directory / "solution.sto", in_degrees=False, name="moco-2d-tracking")
    return directory


def _summary(directory: Path, **content) -> None:
    (directory / "summary.json").write_text(json.dumps(content))


def test_dynamic_solution_without_summary_is_refused(tracking_directory):
    from staticdyn.compare.pipeline import load_dynamic

    (tracking_directory / "summary.json").unlink(missing_ok=True)
    with pytest.raises(DataError, match="summary.json: no such file"):
        load_dynamic(tracking_directory, "umberger_anderson")


def test_dynamic_solution_of_an_unknown_problem_is_refused(tracking_directory):
    from staticdyn.compare.pipeline import load_dynamic

    _summary(tracking_directory, problem="moco-3d-sprint", success=True)
    with pytest.raises(DataError, match="unknown problem 'moco-3d-sprint'"):
        load_dynamic(tracking_directory, "umberger_anderson")
    _summary(tracking_directory, success=True)
    with pytest.raises(DataError, match="unknown problem None"):
        load_dynamic(tracking_directory, "umberger_anderson")


def test_dynamic_solution_without_success_is_refused(tracking_directory):
    from staticdyn.compare.pipeline import load_dynamic

    _summary(tracking_directory, problem="moco-2d-tracking")
    with pytest.raises(DataError, match="'success'"):
        load_dynamic(tracking_directory, "umberger_anderson")


def test_dynamic_solution_is_read_as_its_summary_says(tracking_directory):
    from staticdyn.compare.pipeline import load_dynamic

    _summary(tracking_directory, problem="moco-2d-tracking", success=False,
             status="Maximum_Iterations_Exceeded", tendon="rigid",
             skeletal_dynamics="implicit", metabolics=None)
    # the report's metabolic model is not an option of moco-2d-tracking: not passed on
    gait, solution, _, _ = load_dynamic(tracking_directory, "bhargava2004")
    assert gait.name == "moco-2d-tracking"
    assert solution.success is False and solution.status == "Maximum_Iterations_Exceeded"


# ----------------------------------------------------------------------------------------------
# staged solves (ap2001-2d: coarse mesh first)
# ----------------------------------------------------------------------------------------------
def test_ap2001_2d_declares_a_coarse_mesh_stage():
    gait = build_problem("ap2001-2d")
    (stage,) = gait.stages
    assert stage.name == "coarse-mesh" and stage.build is None and not stage.changes
    assert stage.mesh(50) == 20 and stage.mesh(60) == 24
    assert stage.mesh(48) is None and stage.mesh(20) is None  # under 20: not solved
    assert dict(gait.continued_ipopt_options) == {"mu_init": 1e-4}
    assert not build_problem("moco-2d-metabolics").stages  # Moco's problems: one solve


def test_a_staged_solve_reports_every_stage_and_its_seconds(tmp_path):
    """summary.json's solver_strategy names each stage; solve_seconds covers them all (2
    iterations per solve: only the bookkeeping is tested)."""
    from staticdyn.gait.run import solve_named_problem, write_solution_directory

    named = solve_named_problem("ap2001-2d", 50, progress=False, max_iterations=2,
                                guess_solve_options={"max_iterations": 2},
                                log_file=tmp_path / "ipopt.log")
    (record,) = named.strategy["stages"]
    assert record["stage"] == "coarse-mesh" and record["mesh_intervals"] == 20
    assert record["iterations"] == 2 and named.solution.mesh_intervals == 50
    assert named.strategy["iterations_all_stages"] == 4
    assert named.strategy["final_stage_ipopt"] == {"mu_init": 1e-4}
    assert named.solution.solve_seconds > record["solve_seconds"] > 0
    assert (tmp_path / "ipopt_coarse-mesh.log").is_file()
    write_solution_directory(tmp_path / "out", named)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["solver_strategy"]["stages"][0]["stage"] == "coarse-mesh"
    assert summary["solve_seconds"] == pytest.approx(named.solution.solve_seconds)


def test_a_mesh_too_coarse_for_the_stage_is_one_solve():
    """ap2001-2d under 50 intervals (e.g. the paper-claims tests' 20): no stage, one solve."""
    from staticdyn.gait.run import solve_named_problem

    named = solve_named_problem("ap2001-2d", 6, progress=False, max_iterations=2,
                                guess_solve_options={"max_iterations": 2})
    assert "stages" not in named.strategy and named.solution.iterations == 2
