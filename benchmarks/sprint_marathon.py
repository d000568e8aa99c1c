"""The sprint vs marathon scenario's ten simulations at the default mesh (issue 16: the ten
together ≤ 30 minutes on this machine; the seed reports no times).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/sprint_marathon.py \
        [--out benchmarks/results/sprint_marathon.json] [--report reports/sprint_marathon] \
        [--sims 1,2,...] [--mesh N] [--perturb-seed K]

Runs ``staticdyn scenario sprint-marathon`` (:func:`run_sprint_marathon`) once, writing its
directory to ``--report``, and records per simulation the status, iterations (every stage),
IPOPT seconds, the wall time of its solve (transcription included), the total against the
30-minute target, the process's CPU seconds, the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from rounding_robustness import cpu_model  # benchmarks/: the lscpu model name

from staticdyn.scenarios.sprint_marathon.command import parse_simulations
from staticdyn.scenarios.sprint_marathon.report import run_sprint_marathon
from staticdyn.scenarios.sprint_marathon.spec import SprintMarathonSpec

LIMIT_SECONDS = 1800.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path,
                        default=Path("benchmarks/results/sprint_marathon.json"))
    parser.add_argument("--report", type=Path, default=Path("reports/sprint_marathon"))
    parser.add_argument("--sims", type=parse_simulations, default=None)
    parser.add_argument("--mesh", type=int, default=None)
    parser.add_argument("--perturb-seed", type=int, default=None,
                        help="multiply the common guess by (1 + 1e-9 ε), ε standard normal "
                             "of this seed (the rounding-level check)")
    args = parser.parse_args()
    load_before = os.getloadavg()
    started, cpu_started = time.perf_counter(), time.process_time()
    summary = run_sprint_marathon(SprintMarathonSpec(), args.report, args.sims,
                                  mesh_intervals=args.mesh, progress=False,
                                  guess_perturbation=None if args.perturb_seed is None
                                  else (1e-9, args.perturb_seed))
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    guess = summary["common_guess"]
    rows = {"common_guess": {k: guess[k] for k in ("status", "iterations", "solve_seconds",
                                                   "wall_seconds", "mesh_intervals")}}
    for number, entry in summary["sims"].items():
        rows[number] = {k: entry[k] for k in (
            "task", "design", "status", "iterations", "solve_seconds", "wall_seconds",
            "setup_seconds", "max_constraint_violation", "speed_m_per_s", "cost_j_per_kg_m",
            "body_mass_kg", "mesh_intervals", "stages")}
        print(f"SIM {number} {entry['task']} {entry['design']}: {entry['status']}, "
              f"{entry['iterations']} it, IPOPT {entry['solve_seconds']:.1f} s, wall "
              f"{entry['wall_seconds']:.1f} s, {entry['speed_m_per_s']:.3f} m/s, CoT "
              f"{entry['cost_j_per_kg_m']:.3f} J/(kg m)")
    simulations_wall = summary["simulations_wall_seconds"]
    result = {"machine": {"cpu": cpu_model(), "cpus": os.cpu_count(),
                          "load_average_before": load_before,
                          "load_average_after": os.getloadavg(),
                          "python": platform.python_version()},
              "date": time.strftime("%Y-%m-%d %H:%M"),
              "mesh_intervals": summary["mesh_intervals"],
              "whole_run_wall_seconds": wall, "whole_run_cpu_seconds": cpu,
              "simulations_wall_seconds": simulations_wall,
              "simulations_solve_seconds": summary["simulations_solve_seconds"],
              "within_30_minutes": simulations_wall <= LIMIT_SECONDS,
              "guess_perturbation": summary["guess_perturbation"],
              "checks": summary["checks"], "solves": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"simulations {simulations_wall:.0f} s wall (limit {LIMIT_SECONDS:.0f}), whole run "
          f"{wall:.0f} s wall, {cpu:.0f} s CPU; written {args.out}")


if __name__ == "__main__":
    main()
