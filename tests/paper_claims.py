"""A&P 2001's claims as checks on a :class:`~staticdyn.compare.inputs.ComparisonInputs`, shared
by the planar (``test_paper_claims.py``) and the 3-D (``test_paper_claims_3d.py``) tests, which
state their own bounds beside the values measured on their models."""

from __future__ import annotations


def assert_static_meets_dynamic_moments(comparison, tolerance: float = 1e-6) -> None:
    """Eqs. 13–14: both static solutions reproduce the dynamic muscle moments (N m)."""
    assert comparison.summary["static_ideal"]["max_moment_residual"] <= tolerance
    assert comparison.summary["static_flv"]["max_moment_residual"] <= tolerance


def assert_muscle_forces_close(comparison, bound: float) -> None:
    """Mean over muscles of RMS(F_static − F_dynamic)/F0 below ``bound`` for both."""
    table = comparison.muscle_table
    assert table["rms_over_f0_ideal"].mean() < bound
    assert table["rms_over_f0_flv"].mean() < bound


def assert_physiology_matters_less(comparison) -> float:
    """FLV and ideal static solutions differ less than either differs from the dynamic one
    (A&P); returns the mean RMS(F_flv − F_ideal)/F0."""
    from staticdyn.compare.figures import static_rms_between

    between = float(static_rms_between(comparison).mean())
    table = comparison.muscle_table
    assert between < table["rms_over_f0_ideal"].mean()
    assert between < table["rms_over_f0_flv"].mean()
    return between
