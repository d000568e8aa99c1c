"""Comparison of static and dynamic solutions: metrics, figures and the report.

Its modules (``metrics``, ``figures``, ``report``, ``pipeline``, ``trial``, ``timeline``, ...)
are attributes of the package as imported; the functions re-exported here have names of their
own, so none shadows a module: ``comparison_report`` (the built-in predictive comparison) and
``trial_comparison_report`` (the same comparison on a measured trial).

Names and modules are imported on first use (PEP 562): the command line's parser imports
:mod:`staticdyn.compare.command` without the report's matplotlib and solvers.
"""

import importlib

_EXPORTS = {
    "compare_solutions": "staticdyn.compare.pipeline",
    "comparison_report": "staticdyn.compare.pipeline",
    "run_comparison": "staticdyn.compare.pipeline",
    "run_trial_comparison": "staticdyn.compare.trial",
    "trial_comparison_report": "staticdyn.compare.trial",
}


def __getattr__(name: str):
    """A re-exported function, or a module of the package, imported when first used."""
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(importlib.import_module(module), name)
        globals()[name] = value
        return value
    try:
        return importlib.import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as error:
        if error.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


__all__ = ["compare_solutions", "comparison_report", "run_comparison", "run_trial_comparison",
           "trial_comparison_report"]
