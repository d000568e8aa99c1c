"""Anderson & Pandy (2001)'s claims as tests on their own model class: ``ap2001-3d`` (subject01's
gait2354, 54 muscles, 19 DOF) and the comparison ``staticdyn report`` runs.

Reduced problem: ``ap2001-3d`` on 6 mesh intervals (Hermite–Simpson) instead of its default
25, the whole named path (the tracking guess, the feasibility stage, Eq. 9), static solutions at
A&P's 172 instants. The one solve also checks what ``staticdyn dynamic`` writes for the problem
(the report copies that directory). Each bound is stated beside the value measured on this
reduced mesh ("6", 2026-12-21; on 5 intervals stage 2 does not meet its acceptable test from
the early-ending feasibility stage, docs/ap2001_3d.md) and at the default mesh ("25"), both on
an AMD EPYC.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from paper_claims import (
    assert_muscle_forces_close,
    assert_physiology_matters_less,
    assert_static_meets_dynamic_moments,
)

from staticdyn.compare.pipeline import run_comparison

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
MESH = 6  # the default mesh is 25
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    return run_comparison(mesh=MESH, frames=172,
                          work_directory=tmp_path_factory.mktemp("ap2001_3d"))


def test_the_3d_comparison_is_the_default(comparison):
    assert comparison.model_name == "subject01_gait2354_3d_gait"
    assert comparison.summary["problem"] == "ap2001-3d"
    assert comparison.summary["mesh_intervals"] == MESH
    assert len(comparison.dynamic_muscle_forces.columns) == 54


def test_dynamic_solution_converged_and_is_written(comparison):
    directory = comparison.dynamic_directory
    summary = json.loads((directory / "summary.json").read_text())
    assert summary["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert summary["max_constraint_violation"] <= 1e-4
    for key in ("speed_m_per_s", "stride_length_m", "cost_of_transport_j_per_kg_m",
                "stance_fraction", "guess_solve_seconds", "regularization_share"):
        assert summary[key] is not None, key
    # 6: residual 3.0e-6 N m, regularization 4.5 %; 25: 3e-7 N m, 0.98 %
    assert summary["max_skeletal_residual"] < 1.0
    assert summary["regularization_share"] < 0.05
    assert 0.0 < summary["stance_fraction"] < 1.0
    for name in ("full_cycle.mot", "ground_reactions.mot", "solution.sto", "ipopt.log"):
        assert (directory / name).is_file(), name


def test_static_solutions_meet_the_dynamic_muscle_moments_on_13_axes(comparison):
    # Eq. 13 on the 13 axes crossed by muscles (A&P's 17 less subtalar and mtp x 2)
    assert len(comparison.summary["static_coordinates"]) == 13
    assert not any(c.startswith("pelvis") for c in comparison.summary["static_coordinates"])
    # 6: 4.2e-13 N m (ideal), 4.2e-13 N m (FLV)
    assert_static_meets_dynamic_moments(comparison)


def test_static_and_dynamic_muscle_forces_are_close(comparison):
    # 6: mean RMS/F0 0.104 (ideal), 0.094 (FLV); 25: 0.077 / 0.070; the planar model's
    # 0.053 / 0.044 (20 intervals); A&P: "remarkably similar"
    assert_muscle_forces_close(comparison, 0.12)


def test_muscle_physiology_matters_less_than_static_vs_dynamic(comparison):
    # A&P: FLV and ideal static solutions differ less than either differs from the dynamic one.
    # 5 intervals: 0.025 F0 between them against 0.069 / 0.077
    assert_physiology_matters_less(comparison)


def test_contact_force_peaks_of_static_and_dynamic_agree(comparison):
    peaks = comparison.summary["contact_peak_bw"]
    # 6: |static − dynamic| peak (ideal / FLV): hip 0.19 / 0.03, knee 0.05 / 0.03 BW: the
    # claim holds at the hip and knee.
    for joint in ("hip", "knee"):
        for label in ("ideal", "flv"):
            assert abs(peaks[joint][label] - peaks[joint]["dynamic"]) < 0.5, (joint, label)
    # Not at the ankle on this mesh: dynamic 6.55 BW against 4.78 / 4.94 (1.8 / 1.6 BW apart,
    # the dynamic solution's plantarflexors and dorsiflexors co-contract at push-off where the
    # static ones do not); documented, with its full-mesh value, in docs/ap2001_3d.md.
    for label in ("ideal", "flv"):
        assert abs(peaks["ankle"][label] - peaks["ankle"]["dynamic"]) < 2.5, label


def test_findings_table_states_every_anderson_pandy_number(comparison):
    findings = comparison.findings
    assert {"peak hip contact force (BW)", "peak knee contact force (BW)",
            "peak ankle contact force (BW)",
            "knee contact, static − dynamic, mean over 0–30 % (BW)",
            "GMAXM force / F0, mean over 0–30 %", "HAMS force / F0, mean over 0–30 %",
            "cost ratio (dynamic ÷ static solve time)"} <= set(findings.index)
    assert findings.loc["peak hip contact force (BW)", "anderson_pandy_2001"] == 4.0
    assert np.isfinite(findings.loc["peak knee contact force (BW)", "dynamic"])


def test_dynamic_optimization_costs_far_more_than_static(comparison):
    timing = comparison.timing_table["solve_seconds"]
    # A&P: >= 1000x. 6: 9 430x against the ideal static solution, 100x against the FLV one with
    # tendon compliance (172 frames in 0.87 s; dynamic 88 s, load 2); 25: docs/ap2001_3d.md.
    # A finding, not a target: against the FLV solution it does not reach A&P's 1000.
    assert timing["dynamic"] / timing["ideal"] > 1000
    assert comparison.summary["cost_ratio"] > 30


def test_the_walk_is_compared_with_subject01(comparison):
    measured = comparison.measured
    assert measured is not None
    assert {"hip_flexion_r", "knee_angle_r", "ankle_angle_r", "vertical",
            "fore_aft"} <= set(measured.table.index)
    # the report's agreement numbers are the dynamic summary's (one computation)
    for name, fit in comparison.dynamic_summary["sagittal_vs_subject01"].items():
        assert measured.table.loc[name, "correlation"] == pytest.approx(fit["correlation"])
        assert measured.table.loc[name, "rms"] == pytest.approx(fit["rms_degrees"])
    # 6: r 0.93 / 0.98 / 0.81 (hip / knee / ankle flexion), vertical GRF r 0.91; 25: 0.96 /
    # 0.97 / 0.92 (docs/ap2001_3d.md)
    assert measured.table.loc["knee_angle_r", "correlation"] > 0.8
    assert measured.table.loc["vertical", "correlation"] > 0.8
    for name in ("hip_flexion_r", "ankle_angle_r"):
        assert measured.table.loc[name, "correlation"] > 0.5, name


def test_the_3d_report_is_written(comparison, tmp_path):
    from staticdyn.compare.report import write_report

    index = write_report(comparison, tmp_path / "report")
    figures = {p.name for p in (tmp_path / "report" / "figures").iterdir()}
    assert {"joint_angles.png", "ground_reactions.png", "muscle_groups_hip_knee.png",
            "muscle_groups_ankle.png", "contact_forces.png"} <= figures
    tables = {p.name for p in (tmp_path / "report" / "tables").iterdir()}
    assert {"findings.csv", "muscle_groups.csv", "against_subject01.csv"} <= tables
    assert (tmp_path / "report" / "dynamic" / "solution.sto").is_file()
    page = index.read_text(encoding="utf-8")
    for text in ("The predicted walk", "findings beside ours", "Muscle groups", "GMAXM"):
        assert text in page, text
