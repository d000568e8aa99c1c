"""Anderson & Pandy (2001)'s claims as tests, on a reduced problem that fits CI.

Reduced problem: ``ap2001-2d`` on the planar moco_2d_gait model (compliant tendons, Anderson
1999 metabolics, initial joint states of the reference gait: the report's defaults) on 20 mesh
intervals (Hermite–Simpson) instead of the
report's 50, static solutions at A&P's 172 instants. Each bound is stated with the numbers
measured on this reduced problem and on the full 50-interval problem beside it.
"""

from __future__ import annotations

import os

import pytest
from paper_claims import (
    assert_muscle_forces_close,
    assert_physiology_matters_less,
    assert_static_meets_dynamic_moments,
)

from staticdyn.compare.pipeline import run_comparison

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
MESH = 20  # the report's default is 50 (numbers "full" below)


@pytest.fixture(scope="module")
def comparison():
    return run_comparison(model_name="moco_2d_gait", mesh=MESH, frames=172,
                          metabolics="umberger_anderson")


def test_dynamic_solution_converged(comparison):
    assert comparison.summary["dynamic"]["status"] == "Solve_Succeeded"


def test_static_solutions_meet_the_dynamic_muscle_moments(comparison):
    # measured: 4e-14 N m (ideal), 5e-14 N m (FLV); full: 4e-14, 4e-14
    assert_static_meets_dynamic_moments(comparison)


def test_static_and_dynamic_muscle_forces_are_close(comparison):
    # measured mean RMS/F0: 0.053 (ideal), 0.044 (FLV); full: 0.057, 0.048 (solved coarse to
    # fine, 2026-12-20: 0.057, 0.049); A&P: "remarkably
    # similar"
    assert_muscle_forces_close(comparison, 0.10)


def test_muscle_physiology_matters_less_than_static_vs_dynamic(comparison):
    # A&P: FLV and ideal static solutions differ less than either differs from the dynamic one.
    # measured: 0.019 F0 between them against 0.044 / 0.053; full: 0.018 against 0.048 / 0.057
    assert_physiology_matters_less(comparison)


def test_contact_force_peaks_of_static_and_dynamic_agree(comparison):
    peaks = comparison.summary["contact_peak_bw"]
    # measured |static − dynamic| peak (ideal / FLV): hip 0.30 / 0.26, knee 0.22 / 0.79, ankle
    # 0.17 / 0.17 BW; full: hip 0.27 / 0.23, knee 0.37 / 0.81, ankle 0.18 / 0.17 BW (solved
    # coarse to fine, 2026-12-20: hip 0.30 / 0.27, knee 0.54 / 0.63, ankle 0.18 / 0.18). Static
    # above dynamic at the knee, as A&P found (≈ 0.5 BW).
    for joint in ("hip", "knee", "ankle"):
        for label in ("ideal", "flv"):
            assert abs(peaks[joint][label] - peaks[joint]["dynamic"]) < 0.9, (joint, label)
    for label in ("ideal", "flv"):
        assert peaks["knee"][label] > peaks["knee"]["dynamic"], label


def test_dynamic_optimization_costs_far_more_than_static(comparison):
    timing = comparison.timing_table["solve_seconds"]
    # A&P: >= 1000x. Measured: 26 900x against the ideal static solution, 456x against the FLV
    # solution with tendon compliance (QP iterated with the fiber equilibrium, 0.12 s for 172
    # frames; dynamic 54 s); full: 95 000x and 1380x (dynamic 156 s; solved coarse to fine,
    # 2026-12-20: 42 000x and 595x, dynamic 125 s with the tracking guess, load 2-3).
    assert timing["dynamic"] / timing["ideal"] > 100
    assert comparison.summary["cost_ratio"] > 100
