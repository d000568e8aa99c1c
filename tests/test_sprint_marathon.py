"""The sprint vs marathon scenario (issue 16, seed ``sprint_marathon_specialization.txt``):
the seed's table as data, the two tasks' problems (the sprint's speed term, the marathon's
imposed speed), the checks and the table from a summary, the CLI, and a reduced end-to-end
chain of SIM 1 and SIM 7 (rigid tendons, coarse meshes)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from staticdyn.scenarios.running.spec import RunningSpec
from staticdyn.scenarios.sprint_marathon.report import CHECKS, checks, table_rows
from staticdyn.scenarios.sprint_marathon.solve import required_simulations
from staticdyn.scenarios.sprint_marathon.spec import SIMULATIONS, SprintMarathonSpec


def test_the_ten_simulations_are_the_seeds_table():
    rows = [(s.number, s.task, s.design, s.design_from, s.label) for s in SIMULATIONS]
    assert rows == [(1, "sprint", "GEN", None, "GEN"), (2, "marathon", "GEN", None, "GEN"),
                    (3, "sprint", "SKEL", None, "SPRINT_SKEL"),
                    (4, "marathon", "SKEL", None, "MARATHON_SKEL"),
                    (5, "sprint", "SKEL", 4, "MARATHON_SKEL"),
                    (6, "marathon", "SKEL", 3, "SPRINT_SKEL"),
                    (7, "sprint", "MUSC", None, "SPRINT_MUSC"),
                    (8, "marathon", "MUSC", None, "MARATHON_MUSC"),
                    (9, "sprint", "MUSC", 8, "MARATHON_MUSC"),
                    (10, "marathon", "MUSC", 7, "SPRINT_MUSC")]
    # warm starts: the generic body's solution of the same task, or for a crossed
    # skeleton the solution on that skeleton
    for s in SIMULATIONS[2:]:
        crossed_skeleton = s.design == "SKEL" and s.design_from is not None
        assert s.start_from == (s.design_from if crossed_skeleton
                                else 1 if s.task == "sprint" else 2)
    assert [s.free_design for s in SIMULATIONS] == [False, False, True, True, False, False,
                                                   True, True, False, False]


def test_required_simulations_close_over_warm_starts_and_crossed_designs():
    assert required_simulations([5]) == [2, 4, 5]
    assert required_simulations([6]) == [1, 3, 6]
    assert required_simulations([10]) == [1, 2, 7, 10]
    assert required_simulations([1]) == [1]
    with pytest.raises(ValueError, match="unknown simulations \\[11\\]"):
        required_simulations([11])


def test_task_specs():
    study = SprintMarathonSpec()
    sprint, marathon = study.task_spec("sprint"), study.task_spec("marathon")
    assert sprint.speed is None and marathon.speed == 3.33
    assert sprint.step_time_bounds == (0.15, 0.40)
    assert marathon.step_time_bounds == (0.25, 0.45)
    assert sprint.mesh_intervals == marathon.mesh_intervals == study.mesh_intervals
    assert study.guess_spec().speed == study.guess_speed
    # the running scenario's own bounds are unchanged by the new option
    assert RunningSpec().step_time_bounds == pytest.approx((0.326, 0.364))
    with pytest.raises(ValueError, match="task must be one of"):
        study.task_spec("jog")


@pytest.fixture(scope="module")
def reduced():
    """The study with rigid tendons (4 times faster solves than compliant), coarse meshes."""
    study = SprintMarathonSpec()
    running = replace(study.running, tendon="rigid", guess_mesh_intervals=8)
    return replace(study, running=running, mesh_intervals=8)


def test_sprint_problem_maximises_the_mean_speed_and_frees_it(reduced):
    from staticdyn.scenarios.running.problem import build_running_model, synthetic_guess
    from staticdyn.scenarios.sprint_marathon.problem import task_problem

    running = build_running_model(reduced.guess_spec())
    guess = synthetic_guess(running)
    sprint_model = build_running_model(reduced.task_spec("sprint"))
    sprint = task_problem(reduced, sprint_model, "sprint", 4.0, guess).problem
    marathon = task_problem(reduced, build_running_model(reduced.task_spec("marathon")),
                            "marathon", 4.0, guess).problem
    sprint_goals = {g.name: g for g in sprint.goals}
    marathon_goals = {g.name: g for g in marathon.goals}
    assert "speed" in sprint_goals and "speed" not in marathon_goals
    assert [c.name for c in sprint.endpoint_constraints if c.name == "speed"] == []
    assert [c.name for c in marathon.endpoint_constraints if c.name == "speed"] == ["speed"]
    assert sprint.final_time_bounds == (0.15, 0.40)
    # the speed term: − (1/v_ref) p_displacement / (tf − t0)
    goal = sprint_goals["speed"]
    x = np.zeros(sprint.n_states)
    value = float(goal.function(x, x, [1.2], 0.0, 0.3)) * goal.weight
    assert value == pytest.approx(-(1.2 / 0.3) / reduced.guess_speed, rel=1e-12)
    # the energy term: CoT / (CoT(guess) / w_E), the marathon's CoT / CoT(guess)
    assert sprint_goals["criterion"].weight == pytest.approx(
        marathon_goals["criterion"].weight * reduced.energy_weight, rel=1e-12)


def _entry(speed, cost):
    return {"speed_m_per_s": speed, "cost_j_per_kg_m": cost, "body_mass_kg": 62.0,
            "status": "Solve_Succeeded", "max_constraint_violation": 1e-6,
            "iterations": 100, "solve_seconds": 60.0}


def test_checks_and_table_from_a_summary():
    sims = {"1": _entry(5.0, 6.0), "2": _entry(3.33, 4.0), "3": _entry(5.2, 6.1),
            "4": _entry(3.33, 3.9), "5": _entry(5.1, 6.0), "6": _entry(3.33, 3.95),
            "7": _entry(5.0, 6.0), "8": _entry(3.33, 4.1)}
    result = checks(sims)
    assert result["sim3_speed_ge_sim1"] and result["sim7_speed_ge_sim1"]
    assert result["sim4_cost_le_sim2"] and not result["sim8_cost_le_sim2"]
    assert result["sim3_speed_gt_sim5"] and result["sim4_cost_lt_sim6"]
    assert result["sim7_speed_gt_sim9"] is None and result["sim8_cost_lt_sim10"] is None
    assert result["all_converged"]
    sims["6"]["max_constraint_violation"] = 2e-4
    assert not checks(sims)["all_converged"]
    assert set(CHECKS) <= set(result)
    from staticdyn.scenarios.sprint_marathon.report import findings

    sims["8"].update(started_from=2, objective=0.96)
    sims["2"]["objective"] = 0.95
    lines = findings({"sims": sims, "checks": checks(sims)})
    assert ("SIM 8 cost 4.100 <= SIM 2 4.000 J/(kg m): FAILS — its objective 0.96000 is above "
            "SIM 2's 0.95000, its starting point: a worse local optimum") in lines
    assert lines[-1] == "NOT all simulations converged"
    rows = table_rows(sims)
    assert rows[4][:5] == ["5", "sprint", "from SIM 4", "1", "MARATHON_SKEL"]
    assert rows[6][:5] == ["7", "sprint", "1", "[1, 1.2]", "SPRINT_MUSC"]
    assert rows[0][5:7] == ["5.00", "6.00"]
    assert rows[9][5:] == ["—"] * 6  # SIM 10 not in the summary


def test_cli_lists_the_scenario_and_rejects_bad_simulations(capsys):
    from staticdyn.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["scenario", "sprint-marathon", "--sims", "1,2", "--out", "x"])
    assert args.sims == [1, 2] and args.model == "moco_2d_gait"
    with pytest.raises(SystemExit):
        parser.parse_args(["scenario", "sprint-marathon", "--sims", "0,12", "--out", "x"])
    assert "SIM numbers are 1-10" in capsys.readouterr().err


def test_reduced_sprint_then_the_stronger_sprint(reduced, tmp_path):
    """SIM 7 (PCSA free) and the SIM 1 it starts from, on 8 intervals with rigid tendons:
    both converge; SIM 7 starts at SIM 1's solution, a feasible point of its box, so its
    objective is no higher; its PCSA factors are in [1, 1.2] with the muscle volume ≤ +5 %;
    the directory has the summary the issue specifies."""
    from staticdyn.model.builtin import load_model
    from staticdyn.scenarios.sprint_marathon.report import run_sprint_marathon

    out = tmp_path / "sprint"
    summary = run_sprint_marathon(reduced, out, [7], progress=False)
    written = json.loads((out / "summary.json").read_text())
    assert written["sims"].keys() == {"1", "7"}
    keys = {"task", "design", "speed_m_per_s", "cost_j_per_kg_m", "body_mass_kg", "status",
            "iterations", "solve_seconds", "max_constraint_violation", "scale_factors",
            "pcsa_factors"}
    for entry in written["sims"].values():
        assert keys <= entry.keys()
        assert entry["status"] == "Solve_Succeeded"
        assert entry["max_constraint_violation"] <= 1e-4
        assert entry["cost_j_per_kg_m"] > 0
    generic, strong = written["sims"]["1"], written["sims"]["7"]
    assert strong["objective"] <= generic["objective"] + 1e-6
    assert 0.15 - 1e-6 <= generic["step_time_s"] <= 0.40 + 1e-6
    assert generic["speed_m_per_s"] > 3.33  # faster than the common guess it started from
    factors = strong["pcsa_factors"]
    assert len(factors) == 9 and all(1 - 1e-8 <= f <= 1.2 + 1e-8 for f in factors.values())
    muscles = load_model("moco_2d_gait").muscles
    volume = [m.max_isometric_force * m.parameters["optimal_fiber_length"] for m in muscles]
    changed = [v * factors[m.name[:-2]] for v, m in zip(volume, muscles, strict=True)]
    assert sum(changed) / sum(volume) - 1 <= reduced.volume_increase + 1e-6
    assert strong["body_mass_kg"] == pytest.approx(generic["body_mass_kg"], rel=1e-12)
    assert summary["checks"]["sim7_speed_ge_sim1"] is not None
    for name in ("index.html", "speed_and_cost.png", "skeletons.png", "pcsa_changes.png",
                 "sim1/solution.sto", "sim7/solution.sto", "guess/solution.sto"):
        assert (out / name).exists(), name


def test_designs_free_in_their_box_or_fixed_at_a_crossed_value(reduced):
    """MUSC free: the PCSA factors in [1, 1.2] with the volume constraint; a crossed SKEL
    design: every scale factor's bounds collapsed onto the given values, the guess at them."""
    from staticdyn.scenarios.running.problem import (
        build_running_model,
        running_musculoskeletal_model,
        synthetic_guess,
    )
    from staticdyn.scenarios.sprint_marathon.problem import task_problem

    guess = synthetic_guess(build_running_model(reduced.guess_spec()))
    spec = reduced.task_spec("marathon")
    base = running_musculoskeletal_model(spec)
    muscles = reduced.design_space("MUSC", base)
    assert muscles.names[:2] == ("pcsa/hamstrings", "pcsa/bifemsh") and muscles.size == 9
    free = task_problem(reduced, build_running_model(spec, design=muscles), "marathon", 4.0,
                        guess).problem
    design = [v for v in free.parameters if v.name.startswith("/design/")]
    assert [(v.lower, v.upper) for v in design] == [(1.0, 1.2)] * 9
    assert "muscle_volume" in [c.name for c in free.endpoint_constraints]

    skeleton = reduced.design_space("SKEL", base)
    assert skeleton.size == 21  # 7 segments (left and right together) × (x, y, z)
    values = np.linspace(0.85, 1.15, skeleton.size)
    crossed = task_problem(reduced, build_running_model(reduced.task_spec("sprint"),
                                                        design=skeleton), "sprint", 4.0,
                           guess, fixed_design=values).problem
    design = [v for v in crossed.parameters if v.name.startswith("/design/")]
    assert [v.lower for v in design] == pytest.approx(values, abs=0)
    assert [v.upper for v in design] == pytest.approx(values, abs=0)
    given = dict(zip(crossed.guess.parameter_names, crossed.guess.parameters, strict=True))
    assert [given[v.name] for v in design] == pytest.approx(values, abs=0)
    assert "muscle_volume" not in [c.name for c in crossed.endpoint_constraints]
    with pytest.raises(ValueError, match="fixed_design: 3 values"):
        task_problem(reduced, build_running_model(reduced.task_spec("sprint"),
                                                  design=skeleton), "sprint", 4.0, guess,
                     fixed_design=np.ones(3))
