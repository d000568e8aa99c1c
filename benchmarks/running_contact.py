"""Foot-contact variants of the running scenario: what do they do to the landing? (issue 14)

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/running_contact.py \
        [--variants falisse2022 ...] [--criteria minact mincot minstress] \
        [--out benchmarks/results/running_contact.json]

Per variant (:data:`VARIANTS`, each a set of :class:`RunningSpec` overrides): the common guess,
then each criterion from it, as ``staticdyn scenario running`` solves them; per solve the
status, iterations, IPOPT and wall seconds, CoT, stance, peak stance vasti activation, peak
vertical GRF (body weights) and the deepest sphere indentation (mm), with the machine and load.
Results are merged into ``--out`` by variant.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from rounding_robustness import cpu_model  # benchmarks/: the lscpu model name

from staticdyn.scenarios.running.metrics import running_metrics
from staticdyn.scenarios.running.problem import _lowest_sphere, build_running_model
from staticdyn.scenarios.running.solve import common_guess, solve_criterion
from staticdyn.scenarios.running.spec import CRITERIA, RunningSpec

#: name → RunningSpec overrides.
VARIANTS = {
    "default": {},
    "falisse2022": {"contact": "falisse2022", "contact_stiffness_factor": 1.0,
                    "toe_sphere": None},
    "falisse2022_x10": {"contact": "falisse2022", "contact_stiffness_factor": 10.0,
                        "toe_sphere": None},
}


def _indentation_mm(running, solution) -> float:
    layout = running.layout
    q = np.asarray(solution.states)[:, :layout.n_coordinates]
    lowest = min(float(np.min(_lowest_sphere(running.model, q, side))) for side in ("_r", "_l"))
    return -1000.0 * lowest


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--variants", nargs="+", choices=sorted(VARIANTS),
                        default=["falisse2022"])
    parser.add_argument("--criteria", nargs="+", choices=CRITERIA, default=list(CRITERIA))
    parser.add_argument("--out", type=Path,
                        default=Path("benchmarks/results/running_contact.json"))
    args = parser.parse_args()
    record = json.loads(args.out.read_text()) if args.out.is_file() else {}
    for variant in args.variants:
        load_before = os.getloadavg()
        running = build_running_model(RunningSpec(**VARIANTS[variant]))
        started = time.perf_counter()
        common = common_guess(running)
        rows = {"common_guess": {"status": common.solution.status,
                                 "iterations": common.solution.iterations,
                                 "wall_seconds": time.perf_counter() - started}}
        print(variant, "guess", rows["common_guess"], flush=True)
        for criterion in args.criteria:
            started, cpu = time.perf_counter(), time.process_time()
            solution = solve_criterion(running, criterion, common).solution
            metrics = running_metrics(running, solution)
            rows[criterion] = {
                "status": solution.status, "iterations": solution.iterations,
                "objective": solution.objective,
                "max_constraint_violation": solution.max_constraint_violation,
                "wall_seconds": time.perf_counter() - started,
                "cpu_seconds": time.process_time() - cpu,
                "indentation_mm": _indentation_mm(running, solution),
                **{k: metrics[k] for k in ("cost_of_transport_j_per_kg_m", "stance_fraction",
                                           "peak_vasti_activation", "peak_vertical_grf_bw",
                                           "step_time_s")}}
            print(variant, criterion, rows[criterion], flush=True)
            _write(args.out, record, variant, rows, load_before)
        _write(args.out, record, variant, rows, load_before)
    print(f"written {args.out}")


def _write(path: Path, record: dict, variant: str, rows: dict, load_before) -> None:
    """Merge one variant's solves so far into ``path`` (written after every solve)."""
    record[variant] = {"overrides": dict(VARIANTS[variant]), "solves": rows,
                       "date": time.strftime("%Y-%m-%d %H:%M"),
                       "machine": {"cpu": cpu_model(), "cpus": os.cpu_count(),
                                   "load_average_before": load_before,
                                   "load_average_after": os.getloadavg()}}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=2) + "\n")

if __name__ == "__main__":
    main()
