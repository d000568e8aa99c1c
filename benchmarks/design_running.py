"""A reduced running solve with the skeleton's design parameters free (issue 16's engine part).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/design_running.py \
        [--mesh 15] [--criterion minact] [--design skeleton|strength] [--out FILE]

1. The generic model: ``criterion`` on ``--mesh`` intervals from the running scenario's
   synthetic step (as its common guess, :func:`staticdyn.scenarios.running.solve.common_guess`).
2. The same problem with every body pair's three scale factors free in [0.8, 1.2]
   (``DesignSpace.skeleton``: 7 groups, 21 parameters; ``build_running_model(spec,
   design=...)``), from that solution at the nominal design (its criterion scaled by its
   value there), once as is and once from the guess multiplied by (1 + 1e-9 ε)
   (:meth:`Guess.perturbed`, seed 1: does it land on the same optimum?), and with the
   design fixed at the nominal one (``design_values``: the optimum the design improves). With
   ``--design strength`` the nine muscle pairs' PCSA factors in [1, 1.2] instead, the muscle
   volume at most 5 % up (``benchmarks/results/design_running_strength.json``).

Records per solve the status, iterations, objective, max constraint violation, wall and CPU
seconds, and for the designed solves the design, the body mass and the spread of the two
objectives; with the machine (``lscpu``), load averages, date and commit.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import time
from pathlib import Path

import numpy as np
from rounding_robustness import cpu_model  # benchmarks/: the lscpu model name

from staticdyn.model.design import DesignSpace
from staticdyn.scenarios.running.problem import (
    build_running_model,
    running_musculoskeletal_model,
    running_problem,
    synthetic_guess,
)
from staticdyn.scenarios.running.solve import _scales
from staticdyn.scenarios.running.spec import RunningSpec

ROOT = Path(__file__).resolve().parents[1]


def _solve(gait, mesh: int, spec: RunningSpec) -> tuple[dict, object]:
    started, cpu = time.perf_counter(), time.process_time()
    solution = gait.solve(mesh, max_iterations=spec.max_iterations, tolerance=spec.tolerance,
                          constraint_tolerance=spec.tolerance)
    row = {"status": solution.status, "iterations": solution.iterations,
           "objective": solution.objective,
           "max_constraint_violation": solution.max_constraint_violation,
           "wall_seconds": time.perf_counter() - started,
           "cpu_seconds": time.process_time() - cpu}
    return row, solution


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mesh", type=int, default=15)
    parser.add_argument("--criterion", default="minact")
    parser.add_argument("--design", choices=("skeleton", "strength"), default="skeleton")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    suffix = "" if args.design == "skeleton" else "_strength"
    out = args.out or ROOT / f"benchmarks/results/design_running{suffix}.json"
    spec = RunningSpec()
    load_before = os.getloadavg()
    running = build_running_model(spec)
    synthetic = synthetic_guess(running)
    gait = running_problem(running, args.criterion, _scales(running, synthetic)[args.criterion],
                           synthetic, staged=False)
    rows = {}
    rows["generic"], solution = _solve(gait, args.mesh, spec)
    guess = solution.to_guess()
    model = running_musculoskeletal_model(spec)
    space = DesignSpace.skeleton(model) if args.design == "skeleton" \
        else DesignSpace.strength(model)
    designed = build_running_model(spec, design=space)
    scale = _scales(running, guess)[args.criterion]
    fixed = running_problem(designed, args.criterion, scale, guess, staged=False,
                            design_values=space.nominal)  # the nominal design's optimum
    rows["nominal-fixed"], _ = _solve(fixed, args.mesh, spec)
    for label, start in (("design", guess), ("design-guess-1", guess.perturbed(1e-9, 1))):
        problem = running_problem(designed, args.criterion, scale, start, staged=False)
        rows[label], result = _solve(problem, args.mesh, spec)
        values = np.array([result.parameters[n] for n in designed.layout.design_names])
        rows[label]["design"] = space.table(values)
        rows[label]["body_mass_kg"] = designed.layout.numeric_model(values).total_mass
        rows[label]["muscle_volume_increase"] = float(
            designed.layout.designed.function()(values)[1]) \
            / designed.layout.designed.nominal_muscle_volume - 1.0
    objectives = [rows[k]["objective"] for k in ("design", "design-guess-1")]
    record = {
        "date": datetime.date.today().isoformat(),
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                 capture_output=True, text=True).stdout.strip(),
        "machine": cpu_model(), "cpus": os.cpu_count(),
        "load_before": load_before, "load_after": os.getloadavg(),
        "mesh_intervals": args.mesh, "criterion": args.criterion, "design": args.design,
        "generic_body_mass_kg": running.model.total_mass,
        "design_parameters": len(space.names),
        "objective_spread": (max(objectives) - min(objectives)) / min(objectives),
        "solves": rows,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
