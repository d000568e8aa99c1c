"""Anderson & Pandy (2001)'s claims as tests, on a reduced problem that fits CI.

Reduced problem: ``ap2001-2d`` on the planar moco_2d_gait model (compliant tendons, Anderson
1999 metabolics, the report's defaults) on 20 mesh intervals (Hermite–Simpson) instead of the
report's 50, static solutions at A&P's 172 instants. Each bound is stated with the numbers
measured on this reduced problem and on the full 50-interval problem beside it.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from staticdyn.compare.pipeline import run_comparison

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
MESH = 20  # the report's default is 50 (numbers "full" below)


@pytest.fixture(scope="module")
def comparison():
    return run_comparison(mesh=MESH, frames=172, metabolics="anderson1999")


def test_dynamic_solution_converged(comparison):
    assert comparison.summary["dynamic"]["status"] == "Solve_Succeeded"


def test_static_solutions_meet_the_dynamic_muscle_moments(comparison):
    # measured: 6e-14 N m (ideal), 4e-14 N m (FLV); full: 4e-14, 4e-14
    assert comparison.summary["static_ideal"]["max_moment_residual"] <= 1e-6
    assert comparison.summary["static_flv"]["max_moment_residual"] <= 1e-6


def test_static_and_dynamic_muscle_forces_are_close(comparison):
    table = comparison.muscle_table
    # measured mean RMS/F0: 0.063 (ideal), 0.058 (FLV); full: 0.046, 0.043; A&P: "remarkably
    # similar"
    assert table["rms_over_f0_ideal"].mean() < 0.10
    assert table["rms_over_f0_flv"].mean() < 0.10


def test_muscle_physiology_matters_less_than_static_vs_dynamic(comparison):
    ideal = comparison.static_muscle_forces["ideal"]
    flv = comparison.static_muscle_forces["flv"]
    f0 = np.array([comparison.max_isometric_force[m] for m in ideal.columns])
    between = np.mean(np.sqrt(np.mean(((flv - ideal).to_numpy() / f0) ** 2, axis=0)))
    table = comparison.muscle_table
    # A&P: FLV and ideal static solutions differ less than either differs from the dynamic one.
    # measured: 0.012 F0 between them against 0.058 / 0.063; full: 0.015 against 0.043 / 0.046
    assert between < table["rms_over_f0_ideal"].mean()
    assert between < table["rms_over_f0_flv"].mean()


def test_contact_force_peaks_of_static_and_dynamic_agree(comparison):
    peaks = comparison.summary["contact_peak_bw"]
    # measured |static − dynamic| peak: hip 0.29, knee 0.50, ankle 0.10 BW; full: hip 0.22,
    # knee 0.31, ankle 0.15 BW (static above dynamic at the knee); A&P: static ≈ 0.5 BW above
    # dynamic at the knee.
    for joint in ("hip", "knee", "ankle"):
        for label in ("ideal", "flv"):
            assert abs(peaks[joint][label] - peaks[joint]["dynamic"]) < 0.8, (joint, label)


def test_dynamic_optimization_costs_far_more_than_static(comparison):
    timing = comparison.timing_table["solve_seconds"]
    # A&P: >= 1000x. Measured: 12 700x against the ideal static solution, 222x against the FLV
    # solution with tendon compliance (QP iterated with the fiber equilibrium, 0.11 s for 172
    # frames); full: 56 700x and 1050x (the dynamic solve grows with the mesh, 105 s).
    assert timing["dynamic"] / timing["ideal"] > 100
    assert comparison.summary["cost_ratio"] > 100
