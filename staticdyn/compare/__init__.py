"""Comparison of static and dynamic solutions: metrics, figures and the report.

Its modules (``metrics``, ``figures``, ``report``, ``pipeline``, ``trial``, ``timeline``, ...)
are attributes of the package as imported; the functions re-exported here have names of their
own, so none shadows a module: ``comparison_report`` (the built-in predictive comparison) and
``trial_comparison_report`` (the same comparison on a measured trial).
"""

from staticdyn.compare.pipeline import compare_solutions, comparison_report, run_comparison
from staticdyn.compare.trial import run_trial_comparison, trial_comparison_report

__all__ = ["compare_solutions", "comparison_report", "run_comparison", "run_trial_comparison",
           "trial_comparison_report"]
