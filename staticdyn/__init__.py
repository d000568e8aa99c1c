"""staticdyn: muscle forces and joint contact loads by static and dynamic optimization.

The public API, re-exported::

    import staticdyn as sd
    model = sd.load_model("subject01_gait2354")
    trial = sd.load_trial("subject01_walk1")
    so = sd.static_optimization(model, trial.coordinates, loads=trial.external_loads,
                                reserves=trial.reserves, lowpass=6, start=0.5, end=1.6)
    do = sd.dynamic_inverse(model, trial.coordinates, loads=trial.external_loads,
                            reserves=trial.reserves, lowpass=6, start=0.5, end=1.6,
                            muscles="flv-compliant", activation="anderson_pandy")

Public names never shadow a subpackage or module: ``staticdyn.compare`` is the comparison
subpackage (its functions are ``compare_solutions``, ``comparison_report`` and
``trial_comparison_report``, the report on a measured trial).
"""

import importlib
import sys
import types

#: Public name → the module defining it. Imported on first use (PEP 562), so that
#: ``import staticdyn`` and a command costs only what it uses (the comparison report's
#: matplotlib, CVXPY, the dynamic optimization are not imported by ``staticdyn static``).
_EXPORTS = {
    "BatchResult": "staticdyn.batches.run",
    "batch": "staticdyn.batches.run",
    "compare_solutions": "staticdyn.compare",
    "comparison_report": "staticdyn.compare",
    "trial_comparison_report": "staticdyn.compare",
    "DataError": "staticdyn.errors",
    "FileFormatError": "staticdyn.errors",
    "StaticdynError": "staticdyn.errors",
    "UnsupportedModelError": "staticdyn.errors",
    "DynamicInverseSolution": "staticdyn.inverse.solve",
    "dynamic_inverse": "staticdyn.inverse.solve",
    "inverse_dynamics": "staticdyn.inverse_dynamics",
    "process_kinematics": "staticdyn.inverse_dynamics",
    "read_external_loads": "staticdyn.io.external_loads",
    "read_storage": "staticdyn.io.storage",
    "write_storage": "staticdyn.io.storage",
    "list_trials": "staticdyn.io.trials",
    "load_trial": "staticdyn.io.trials",
    "joint_contact_forces": "staticdyn.joint_contact",
    "list_models": "staticdyn.model.builtin",
    "load_model": "staticdyn.model.builtin",
    "Model": "staticdyn.model.model",
    "read_osim": "staticdyn.model.osim",
    "write_osim": "staticdyn.model.osim",
    "muscle_analysis": "staticdyn.muscle_analysis",
    "StaticProblem": "staticdyn.static.problem",
    "StaticSolution": "staticdyn.static.solve",
    "static_optimization": "staticdyn.static.solve",
}
#: Modules whose main function is exported under the module's own name.
_FUNCTION_NAMED_LIKE_MODULE = ("inverse_dynamics", "muscle_analysis")


def __getattr__(name: str):
    """Import a public name's module when the name is first used."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'staticdyn' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


class _Package(types.ModuleType):
    """``staticdyn`` itself: importing ``staticdyn.inverse_dynamics`` (the module) binds it as
    the package's attribute, over the function ``staticdyn.inverse_dynamics``; here the
    function stays bound instead, whichever is imported first."""

    def __setattr__(self, name: str, value) -> None:
        if name in _FUNCTION_NAMED_LIKE_MODULE and isinstance(value, types.ModuleType):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

__version__ = "0.1.0"

__all__ = [
    "BatchResult", "DataError", "DynamicInverseSolution", "FileFormatError", "Model",
    "StaticProblem", "StaticSolution", "StaticdynError",
    "batch", "compare_solutions", "comparison_report", "dynamic_inverse",
    "UnsupportedModelError", "inverse_dynamics", "joint_contact_forces", "list_models",
    "list_trials", "load_model", "load_trial", "muscle_analysis", "process_kinematics",
    "read_external_loads", "read_osim", "read_storage", "static_optimization",
    "trial_comparison_report", "write_osim",
    "write_storage",
]
