"""Solve subject01 walk1 with OpenSim Moco's ``MocoInverse``, the reference for
``staticdyn.dynamic_inverse`` (``benchmarks/dynamic_inverse_vs_moco.py`` runs it).

Opensim-only: imports ``opensim`` (never ``casadi`` nor ``staticdyn``) plus the standard library.
The set-up is Moco's usual one (``exampleMocoInverse``): ``ModOpAddExternalLoads``,
``ModOpIgnoreTendonCompliance``, ``ModOpReplaceMusclesWithDeGrooteFregly2016``,
``ModOpIgnorePassiveFiberForcesDGF``, ``ModOpScaleActiveFiberForceCurveWidthDGF(1.5)``,
``ModOpAddReserves(1)``; kinematics low-pass filtered at 6 Hz (``TabOpLowPassFilter``),
mesh interval 0.02 s, MocoInverse's default tolerances (convergence and constraint 1e-3;
``--convergence-tolerance`` / ``--constraint-tolerance`` set
``MocoInverse::set_convergence_tolerance`` / ``set_constraint_tolerance``), one thread
(``parallel`` 0)::

    .venv/bin/python benchmarks/moco_inverse.py --model M.osim --coordinates ik.mot \\
        --loads grf.xml --start 0.5 --end 1.59 [--convergence-tolerance 1e-4] --out DIR

Writes ``DIR/moco_solution.sto`` and ``DIR/summary.json`` (wall and CPU time of the solve,
iterations, status, objective, OpenSim version, load average).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(variable, "1")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, type=Path)
    parser.add_argument("--coordinates", required=True, type=Path)
    parser.add_argument("--loads", required=True, type=Path)
    parser.add_argument("--start", type=float, default=0.5)
    parser.add_argument("--end", type=float, default=1.59)
    parser.add_argument("--mesh-interval", type=float, default=0.02)
    parser.add_argument("--lowpass", type=float, default=6.0)
    parser.add_argument("--convergence-tolerance", type=float, default=None,
                        help="MocoInverse convergence_tolerance (IPOPT tol); default Moco's 1e-3")
    parser.add_argument("--constraint-tolerance", type=float, default=None,
                        help="MocoInverse constraint_tolerance (IPOPT constr_viol_tol); default "
                             "Moco's 1e-3")
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args(argv)

    import opensim as osim

    args.out.mkdir(parents=True, exist_ok=True)
    os.chdir(args.out)  # opensim.log and Moco's files land here
    processor = osim.ModelProcessor(str(args.model.resolve()))
    processor.append(osim.ModOpAddExternalLoads(str(args.loads.resolve())))
    processor.append(osim.ModOpIgnoreTendonCompliance())
    processor.append(osim.ModOpReplaceMusclesWithDeGrooteFregly2016())
    processor.append(osim.ModOpIgnorePassiveFiberForcesDGF())
    processor.append(osim.ModOpScaleActiveFiberForceCurveWidthDGF(1.5))
    processor.append(osim.ModOpAddReserves(1.0))
    kinematics = osim.TableProcessor(str(args.coordinates.resolve()))
    kinematics.append(osim.TabOpLowPassFilter(args.lowpass))
    kinematics.append(osim.TabOpUseAbsoluteStateNames())
    inverse = osim.MocoInverse()
    inverse.setName("subject01_walk1_inverse")
    inverse.setModel(processor)
    inverse.setKinematics(kinematics)
    inverse.set_initial_time(args.start)
    inverse.set_final_time(args.end)
    inverse.set_mesh_interval(args.mesh_interval)
    inverse.set_kinematics_allow_extra_columns(True)
    if args.convergence_tolerance is not None:
        inverse.set_convergence_tolerance(args.convergence_tolerance)
    if args.constraint_tolerance is not None:
        inverse.set_constraint_tolerance(args.constraint_tolerance)
    study = inverse.initialize()
    solver = osim.MocoCasADiSolver.safeDownCast(study.updSolver())
    solver.set_parallel(0)  # one thread (MocoCasADiSolver::createCasOCProblem)
    load_start = list(os.getloadavg())
    wall, cpu = time.perf_counter(), time.process_time()
    solution = study.solve()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    solution.unseal()
    solution.write(str(args.out / "moco_solution.sto"))
    terms = {}
    try:
        for name in solution.getObjectiveTermNames():
            terms[name] = float(solution.getObjectiveTerm(name))
    except (AttributeError, RuntimeError):
        pass
    summary = {
        "solve_wall_seconds": wall, "solve_cpu_seconds": cpu,
        "solver_duration_seconds": float(solution.getSolverDuration()),
        "iterations": int(solution.getNumIterations()),
        "status": solution.getStatus(), "success": bool(solution.success()),
        "objective": float(solution.getObjective()), "objective_terms": terms,
        "opensim_version": osim.GetVersionAndDate(),
        "load_average_start": load_start, "load_average_end": list(os.getloadavg()),
        "set_up": {"start": args.start, "end": args.end, "mesh_interval": args.mesh_interval,
                   "lowpass_hz": args.lowpass, "reserves_optimal_force": 1.0,
                   "active_force_width_scale": 1.5, "tendon": "rigid",
                   "passive_fiber_forces": "ignored", "threads": 1,
                   "convergence_tolerance": float(inverse.get_convergence_tolerance()),
                   "constraint_tolerance": float(inverse.get_constraint_tolerance())},
    }
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps({k: summary[k] for k in ("solve_wall_seconds", "iterations", "status",
                                               "objective")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
