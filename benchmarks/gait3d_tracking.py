"""Benchmark: the default ``subject01-3d-tracking`` solve (issue 10: ≤ 5 min wall on 2 cores).

    PYTHONPATH=. .venv/bin/python benchmarks/gait3d_tracking.py [--mesh 25] [--out DIR]
        [--ipopt NAME=VALUE ...]

Builds the problem (IK + static-optimization guess), solves it at the spec's mesh (25
Hermite–Simpson intervals), writes the outputs (``solution.sto``, ``summary.json``,
``full_cycle.mot``, ``ground_reactions.mot``, ``ipopt.log``) into DIR and prints the summary with
the wall time split: build, setup (transcription, per-node derivatives, nlpsol), solve; inside
the solve IPOPT's function evaluations (f, g, ∇f, Jacobian, Hessian) and the rest (MUMPS and
IPOPT's own work); iterations, s/iteration, problem size (from IPOPT's log). The machine may
be shared: the load average is printed at start and end.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def solve_split(solve_seconds: float, iterations: int, statistics: dict, log: Path) -> dict:
    """One IPOPT run's time split: iterations, s/iteration, function evaluations (f, g, ∇f,
    Jacobian, Hessian, from CasADi's statistics), the rest (MUMPS + IPOPT) and the problem
    size (from IPOPT's log)."""
    evaluations = {k[len("t_wall_nlp_"):]: float(v) for k, v in statistics.items()
                   if k.startswith("t_wall_nlp_") and v}
    text = log.read_text() if log.is_file() else ""
    size = {m["name"].strip(): int(m["value"]) for m in re.finditer(
        r"^(?P<name>Total number of variables|Total number of equality constraints|"
        r"Number of nonzeros in equality constraint Jacobian|"
        r"Number of nonzeros in Lagrangian Hessian)\.*:\s+(?P<value>\d+)", text, re.M)}
    return {"iterations": iterations, "solve_seconds": solve_seconds,
            "seconds_per_iteration": solve_seconds / max(1, iterations),
            "function_evaluation_seconds": evaluations,
            "other_seconds (MUMPS + IPOPT)": solve_seconds - sum(evaluations.values()),
            "size": size}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", type=int, default=None)
    parser.add_argument("--out", type=Path, default=Path("gait3d_tracking_out"))
    parser.add_argument("--ipopt", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args()
    from staticdyn.ocp.solve import ipopt_assignments

    ipopt = ipopt_assignments(args.ipopt)

    from rounding_robustness import cpu_model  # benchmarks/: the lscpu model name

    from staticdyn.gait.tracking3d import tracking_problem, write_outputs

    load = os.getloadavg()
    start = time.perf_counter()
    tracking = tracking_problem()
    build = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    log = args.out / "ipopt.log"
    solution = tracking.solve(args.mesh, log_file=log, ipopt_options=ipopt, progress=False)
    summary = write_outputs(tracking, solution, args.out)
    result = {
        "build_seconds": build, "setup_seconds": solution.setup_seconds,
        "wall_seconds": build + solution.setup_seconds + solution.solve_seconds,
        **solve_split(solution.solve_seconds, solution.iterations,
                      solution.solver_statistics, log),
        "load_average": [load, os.getloadavg()], "cpu": cpu_model(), **summary,
    }
    (args.out / "benchmark.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
