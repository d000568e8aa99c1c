"""Does one running criterion reach the same optimum from a rounding-level perturbation of its
guess? (issue 14; the rule of docs/scenarios/gait2d.md)

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/running_rounding.py \
        [--criterion minact] [--model gait10dof18musc] [--relative 1e-9] [--seed 1] \
        [--out benchmarks/results/running_rounding.json]

In one process: the common guess (:func:`staticdyn.scenarios.running.solve.common_guess`),
then the criterion from it (the baseline, as ``staticdyn scenario running`` solves it) and from
the common guess with every value multiplied by (1 + relative · ε), ε standard normal
(:meth:`staticdyn.ocp.problem.Guess.perturbed`), the criterion scaled by the same value.
Records objective, iterations, status, seconds, the CoT, stance and peak vertical GRF of both,
their relative objective difference, the machine and its load, merged into ``--out`` under
``MODEL/CRITERION/guess-SEED``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

from rounding_robustness import cpu_model  # benchmarks/: the lscpu model name

from staticdyn.scenarios.running.metrics import running_metrics
from staticdyn.scenarios.running.problem import build_running_model
from staticdyn.scenarios.running.solve import common_guess, solve_criterion
from staticdyn.scenarios.running.spec import CRITERIA, RunningSpec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--criterion", choices=CRITERIA, default="minact")
    parser.add_argument("--model", default="gait10dof18musc")
    parser.add_argument("--relative", type=float, default=1e-9)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path,
                        default=Path("benchmarks/results/running_rounding.json"))
    args = parser.parse_args()
    load_before = os.getloadavg()
    running = build_running_model(RunningSpec(model=args.model))
    common = common_guess(running)
    perturbed = dataclasses.replace(common, guess=common.guess.perturbed(args.relative,
                                                                         args.seed))
    rows = {}
    for key, start in (("baseline", common), (f"guess-{args.seed}", perturbed)):
        started, cpu = time.perf_counter(), time.process_time()
        solve = solve_criterion(running, args.criterion, start)
        solution = solve.solution
        metrics = running_metrics(running, solution)
        rows[key] = {"objective": solution.objective, "iterations": solution.iterations,
                     "status": solution.status, "wall_seconds": time.perf_counter() - started,
                     "cpu_seconds": time.process_time() - cpu,
                     "cost_of_transport_j_per_kg_m": metrics["cost_of_transport_j_per_kg_m"],
                     "stance_fraction": metrics["stance_fraction"],
                     "peak_vertical_grf_bw": metrics["peak_vertical_grf_bw"]}
        print(key, rows[key])
    base, other = rows["baseline"]["objective"], rows[f"guess-{args.seed}"]["objective"]
    result = {"criterion": args.criterion, "model": args.model, "relative": args.relative,
              "runs": rows, "relative_objective_difference": abs(other - base) / abs(base),
              "machine": {"cpu": cpu_model(), "cpus": os.cpu_count(),
                          "load_average_before": load_before,
                          "load_average_after": os.getloadavg()},
              "date": time.strftime("%Y-%m-%d %H:%M")}
    record = json.loads(args.out.read_text()) if args.out.is_file() else {}
    record[f"{args.model}/{args.criterion}/guess-{args.seed}"] = result  # merged by run
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=2) + "\n")
    print(f"relative objective difference {result['relative_objective_difference']:.2e}; "
          f"written {args.out}")


if __name__ == "__main__":
    main()
