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

from staticdyn.batches.run import BatchResult, batch
from staticdyn.compare import compare_solutions, comparison_report, trial_comparison_report
from staticdyn.errors import DataError, FileFormatError, StaticdynError, UnsupportedModelError
from staticdyn.inverse.solve import DynamicInverseSolution, dynamic_inverse
from staticdyn.inverse_dynamics import inverse_dynamics, process_kinematics
from staticdyn.io.external_loads import read_external_loads
from staticdyn.io.storage import read_storage, write_storage
from staticdyn.io.trials import list_trials, load_trial
from staticdyn.joint_contact import joint_contact_forces
from staticdyn.model.builtin import list_models, load_model
from staticdyn.model.model import Model
from staticdyn.model.osim import read_osim, write_osim
from staticdyn.muscle_analysis import muscle_analysis
from staticdyn.static.problem import StaticProblem
from staticdyn.static.solve import StaticSolution, static_optimization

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
