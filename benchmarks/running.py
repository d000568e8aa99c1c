"""The running scenario's solve times: the common guess, then each criterion from it (issue 14:
each criterion ≤ 10 minutes on this machine; the seed: 500-600 CPU-hours each).

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/running.py \
        [--out benchmarks/results/running.json] [--report reports/running] \
        [--model gait10dof18musc|moco_2d_gait]

Runs ``staticdyn scenario running --criterion all`` (:func:`run_running`) once, writing its
directory to ``--report``, and records per solve the status, iterations, IPOPT seconds, the
wall time of the whole solve (transcription included), the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from rounding_robustness import cpu_model  # benchmarks/: the lscpu model name

from staticdyn.scenarios.running.report import run_running
from staticdyn.scenarios.running.spec import RunningSpec

LIMIT_SECONDS = 600.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/running.json"))
    parser.add_argument("--report", type=Path, default=Path("reports/running"))
    parser.add_argument("--model", choices=("gait10dof18musc", "moco_2d_gait"),
                        default="gait10dof18musc")
    args = parser.parse_args()
    load_before = os.getloadavg()
    started, cpu = time.perf_counter(), time.process_time()
    summary = run_running(RunningSpec(model=args.model), args.report, progress=False)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    guess = summary["common_guess"]
    rows = {"common_guess": {k: guess[k] for k in ("status", "iterations", "solve_seconds",
                                                   "wall_seconds", "mesh_intervals")}}
    for criterion, entry in summary["criteria"].items():
        rows[criterion] = {k: entry[k] for k in (
            "status", "iterations", "solve_seconds", "wall_seconds", "setup_seconds",
            "max_constraint_violation", "cost_of_transport_j_per_kg_m", "mesh_intervals")}
        rows[criterion]["within_10_minutes"] = entry["wall_seconds"] <= LIMIT_SECONDS
        print(f"{criterion}: {entry['status']}, {entry['iterations']} it, IPOPT "
              f"{entry['solve_seconds']:.1f} s, solve wall {entry['wall_seconds']:.1f} s, "
              f"CoT {entry['cost_of_transport_j_per_kg_m']:.2f}")
    result = {"machine": {"cpu": cpu_model(), "cpus": os.cpu_count(),
                          "load_average_before": load_before,
                          "load_average_after": os.getloadavg(),
                          "python": platform.python_version()},
              "date": time.strftime("%Y-%m-%d %H:%M"),
              "model": args.model, "whole_run_wall_seconds": wall,
              "whole_run_cpu_seconds": cpu, "solves": rows,
              "seed_cpu_hours_per_simulation": [500, 600]}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"whole run {wall:.0f} s; written {args.out}")


if __name__ == "__main__":
    main()
