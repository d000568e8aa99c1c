"""The predictive 2-D gait step's solve time beside the seed's ~30 s (issue 15's target: ≤ 10 s),
repeated, with the machine's load; and the contact-sphere alternative's solve and difference.

    OMP_NUM_THREADS=1 python benchmarks/gait2d.py [--repeats 3] [--contact]
        [--out benchmarks/results/gait2d.json]

The solve time is IPOPT's wall time (the scenario's ``solve_seconds``); the CPU seconds of the
same call (``time.process_time``) are beside it, since the wall time of a shared machine
depends on what else runs (the 1-minute load average is recorded before each solve).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from rounding_robustness import cpu_model  # benchmarks/: the lscpu model name

from staticdyn.scenarios.gait2d.model import gait_model
from staticdyn.scenarios.gait2d.problem import solve_gait
from staticdyn.scenarios.gait2d.report import SEED_SOLVE_SECONDS, step_outputs
from staticdyn.scenarios.gait2d.spec import Gait2DSpec


def _solve(spec: Gait2DSpec, guess=None) -> tuple[dict, object]:
    model = gait_model(spec)
    load = os.getloadavg()[0]
    cpu = time.process_time()
    solve = solve_gait(model, progress=False, guess=guess)
    cpu = time.process_time() - cpu
    solution = solve.solution
    record = {"ground": spec.ground, "mesh_intervals": spec.mesh_intervals,
              "status": solution.status, "iterations": solution.iterations,
              "solve_seconds": solution.solve_seconds, "setup_seconds": solution.setup_seconds,
              "cpu_seconds_with_setup": cpu, "load_average_1min": load,
              "objective": solution.objective,
              "max_constraint_violation": solution.max_constraint_violation}
    print(f"{spec.ground:8s} {spec.mesh_intervals:3d} intervals: {solution.status}, "
          f"{solution.iterations} iterations, {solution.solve_seconds:.2f} s (CPU {cpu:.2f} s "
          f"with setup), objective {solution.objective:.6g}, load {load:.1f}", flush=True)
    return record, solve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--contact", action="store_true",
                        help="also the contact-sphere ground (warm-started from the ZMP step)")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/gait2d.json"))
    args = parser.parse_args()
    spec = Gait2DSpec()
    runs, best = [], None
    for _ in range(args.repeats):
        record, solve = _solve(spec)
        runs.append(record)
        best = solve
    result = {"machine": {"cpu": cpu_model(), "cpus": os.cpu_count(),
                          "python": platform.python_version()},
              "date": time.strftime("%Y-%m-%d %H:%M"),
              "seed_solve_seconds": SEED_SOLVE_SECONDS, "target_seconds": 10.0,
              "zmp": runs,
              "zmp_median_solve_seconds": float(np.median([r["solve_seconds"] for r in runs]))}
    if args.contact:
        from staticdyn.scenarios.gait2d.problem import contact_guess
        from staticdyn.scenarios.gait2d.report import ground_difference

        contact_spec = replace(spec, ground="contact")
        contact = gait_model(contact_spec)
        record, solve = _solve(contact_spec, contact_guess(best.solution))
        record["difference_to_zmp"] = ground_difference(gait_model(spec), best, contact,
                                                        step_outputs(contact, solve))
        result["contact"] = record
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"median ZMP solve {result['zmp_median_solve_seconds']:.2f} s (seed ~"
          f"{SEED_SOLVE_SECONDS:g} s); written to {args.out}")


if __name__ == "__main__":
    main()
