"""Benchmark: the default ``ap2001-3d`` solve (issue 11: ≤ 10 min wall on 2 cores from the
tracking guess, which itself takes ≤ 5 min).

    PYTHONPATH=. .venv/bin/python benchmarks/ap2001_3d.py [--mesh 25] [--out DIR]

Solves the problem as ``staticdyn dynamic --problem ap2001-3d`` does
(:func:`staticdyn.gait.run.solve_named_problem`: the ``subject01-3d-tracking`` guess first, then
the feasibility stage and Eq. 9), writes the solution directory into DIR and prints, per IPOPT
run (tracking, stage 1, stage 2): status, iterations, s/iteration, the function-evaluation /
MUMPS + IPOPT split and the problem size, with the walk's measures (speed, stance, GRF peaks,
sagittal agreement with subject01). The machine may be shared: the load average is printed at
start and end, the CPU model beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

SUMMARY_KEYS = ("status", "objective", "max_constraint_violation", "max_skeletal_residual",
                "speed_m_per_s", "stride_length_m", "stance_fraction", "vertical_grf",
                "sagittal_vs_subject01", "ligament_torque_peak_n_m", "regularization_share",
                "cost_of_transport_j_per_kg_m", "acceptable_only")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", type=int, default=None)
    parser.add_argument("--out", type=Path, default=Path("ap2001_3d_out"))
    args = parser.parse_args()
    from gait3d_tracking import solve_split  # benchmarks/
    from rounding_robustness import cpu_model

    from staticdyn.gait.run import solve_named_problem, write_solution_directory

    load = os.getloadavg()
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    named = solve_named_problem("ap2001-3d", args.mesh, progress=True, say=print,
                                log_file=args.out / "ipopt.log")
    wall = time.perf_counter() - started
    write_solution_directory(args.out, named)
    summary = json.loads((args.out / "summary.json").read_text())
    guess, solution = named.guess_solution, named.solution
    stage1 = dict((solution.solver_statistics or {}).get("stage1") or {})
    stage2_seconds = solution.solve_seconds - float(stage1.get("solve_seconds", 0.0))
    runs = {
        "tracking (guess)": solve_split(guess.solve_seconds, guess.iterations,
                                        guess.solver_statistics or {},
                                        args.out / "ipopt_guess.log"),
        "stage 1 (feasibility)": solve_split(float(stage1.get("solve_seconds", 0.0)),
                                             int(stage1.get("iterations", 0)), stage1,
                                             args.out / "ipopt_stage1.log"),
        "stage 2 (Eq. 9)": solve_split(stage2_seconds, solution.iterations,
                                       solution.solver_statistics or {},
                                       args.out / "ipopt.log"),
    }
    runs["tracking (guess)"]["status"] = guess.status
    runs["stage 1 (feasibility)"]["status"] = stage1.get("status")
    runs["stage 2 (Eq. 9)"]["status"] = solution.status
    result = {
        "mesh_intervals": solution.mesh_intervals,
        "wall_seconds (tracking, both stages, setups)": wall,
        "guess_solve_seconds": guess.solve_seconds,
        "solve_seconds (both stages)": solution.solve_seconds,
        "setup_seconds (both stages)": solution.setup_seconds,
        "runs": runs, "load_average": [load, os.getloadavg()], "cpu": cpu_model(),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        **{k: summary.get(k) for k in SUMMARY_KEYS},
    }
    (args.out / "benchmark.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
