"""The public API: no re-exported function shadows a subpackage or module."""

from __future__ import annotations

import subprocess
import sys

CHECK = r"""
import importlib
import pkgutil
import types

import staticdyn
import staticdyn.compare.figures as figures

assert staticdyn.compare.figures is figures
assert isinstance(staticdyn.compare, types.ModuleType), staticdyn.compare
assert isinstance(staticdyn.compare.report, types.ModuleType), staticdyn.compare.report
assert callable(staticdyn.compare_solutions) and callable(staticdyn.comparison_report)
# Modules whose own main function is re-exported under the module's name by the parent
# (``sd.inverse_dynamics(...)``, ``sd.muscle_analysis(...)``, ``staticdyn.ocp.solve(...)``,
# the documented API): known, not subpackages; any other shadowing fails.
KNOWN = {"staticdyn.inverse_dynamics", "staticdyn.muscle_analysis", "staticdyn.ocp.solve"}
shadowed = []
for info in pkgutil.walk_packages(staticdyn.__path__, "staticdyn."):
    module = importlib.import_module(info.name)
    parent_name, _, child = info.name.rpartition(".")
    parent = importlib.import_module(parent_name)
    bound = getattr(parent, child, None)
    if bound is not module:
        if info.ispkg or info.name not in KNOWN or bound is not getattr(module, child, None):
            shadowed.append(f"{info.name} is {bound!r}")
assert not shadowed, shadowed
print("ok")
"""


def test_no_public_name_shadows_a_subpackage_or_module():
    """``import staticdyn`` once bound ``staticdyn.compare`` and ``staticdyn.compare.report`` to
    functions, so ``import staticdyn.compare.figures as figures`` failed. Every subpackage and
    module is its parent's attribute after a plain ``import staticdyn`` (in a fresh
    interpreter, where nothing else was imported first), but for the known modules whose main
    function carries the module's name."""
    result = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == "ok"


LAZY = r"""
import sys

import staticdyn

heavy = ("casadi", "cvxpy", "matplotlib", "pandas", "scipy", "osqp", "daqp", "dask")
assert not [m for m in heavy if m in sys.modules], [m for m in heavy if m in sys.modules]
assert "static_optimization" in dir(staticdyn)
import staticdyn.inverse_dynamics  # the module: the function of the same name stays bound

assert callable(staticdyn.inverse_dynamics), staticdyn.inverse_dynamics
assert staticdyn.static_optimization.__module__ == "staticdyn.static.solve"
from staticdyn.cli import build_parser

build_parser()
assert "matplotlib" not in sys.modules and "cvxpy" not in sys.modules
print("ok")
"""


def test_import_staticdyn_imports_no_heavy_package():
    """``import staticdyn`` binds its public names lazily (PEP 562): CasADi, pandas, SciPy,
    matplotlib, CVXPY are imported by what uses them, not by the import, nor by building the
    command line's parser; importing the ``inverse_dynamics`` module leaves the function of
    that name bound on the package."""
    result = subprocess.run([sys.executable, "-c", LAZY], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == "ok"
