"""``dynamic_inverse`` on the whole built-in trial: how long it takes, and how it differs from
static optimization.

Usage::

    .venv/bin/python benchmarks/dynamic_inverse_trial.py [--variants compliant,rigid,none]

The problem (issue 12's acceptance): built-in model ``subject01_gait2354`` (54 muscles) on the
built-in trial ``subject01_walk1`` from 0.5 to 1.6 s (1.1 s), coordinates low-pass filtered at
6 Hz, the trial's CMC reserve/residual actuators (23), mesh interval 0.02 s (55
Hermite–Simpson intervals, 111 grid points). Variants:

- ``compliant``: ``muscles="flv-compliant"`` (DeGrooteFregly2016 muscles, De Groote 2016's
  tendon force states), A&P 2001 Eq. 2 activation (22 / 200 ms): the acceptance figure
  (≤ 20 s);
- ``rigid``: ``muscles="flv"`` (rigid tendon, the model's Thelen2003 curves), Eq. 2;
- ``none``: ``muscles="flv"``, ``activation="none"``, criterion ``activation``: static
  optimization at every grid point (checked against it).

For each: wall time and CPU time (``time.process_time``, this process) of the whole
``dynamic_inverse`` call, of its IPOPT call, the setup (kinematics, inverse dynamics, assembly,
static guess, transcription), iterations, status, objective terms, max moment residual (N m),
and the difference of the activations from static optimization (``flv``) at the same grid
points. The machine (CPU model, load average at start and end) is recorded with them: CPU time
is the figure that another process's load does not inflate. Writes
``benchmarks/results/dynamic_inverse_trial.json``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

VARIANTS = {
    "compliant": {"muscles": "flv-compliant", "activation": "anderson_pandy"},
    "rigid": {"muscles": "flv", "activation": "anderson_pandy"},
    "none": {"muscles": "flv", "activation": "none", "criterion": "activation"},
}


def cpu_model() -> str:
    """``lscpu``'s model name."""
    try:
        text = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return platform.processor()
    for line in text.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def run_variant(name: str, options: dict[str, Any]) -> dict[str, Any]:
    import numpy as np

    import staticdyn as sd
    from staticdyn.static.problem import StaticProblem
    from staticdyn.static.solve import solve_static_problem

    model = sd.load_model("subject01_gait2354")
    trial = sd.load_trial("subject01_walk1")
    wall, cpu = time.perf_counter(), time.process_time()
    solution = sd.dynamic_inverse(model, trial.coordinates, loads=trial.external_loads,
                                  reserves=trial.reserves, lowpass=6, start=0.5, end=1.6,
                                  **options)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    static = solve_static_problem(StaticProblem(model, muscles="flv",
                                                reserves=solution.problem.reserves),
                                  solution.kinematics, solution.target_moments.to_numpy())
    muscles = list(model.muscle_names)
    difference = solution.activations[muscles].to_numpy() - static.activations[muscles].to_numpy()
    statistics = solution.dynamic.solver_statistics
    return {
        "variant": name, "options": options,
        "wall_seconds": wall, "cpu_seconds": cpu,
        "ipopt_wall_seconds": solution.solve_seconds,
        "setup_wall_seconds": solution.setup_seconds,
        "function_wall_seconds": {k.removeprefix("t_wall_"): v for k, v in statistics.items()
                                  if k.startswith("t_wall_nlp")},
        "iterations": solution.iterations, "status": solution.status,
        "objective": solution.objective, "objective_terms": solution.objective_terms,
        "max_moment_residual_N_m": float(solution.moment_residual.max()),
        "grid_points": len(solution.activations),
        "activation_vs_static_flv": {
            "rms": float(np.sqrt(np.mean(difference**2))),
            "max_abs": float(np.abs(difference).max()),
        },
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", default="compliant,rigid,none")
    parser.add_argument("--out", type=Path,
                        default=ROOT / "benchmarks" / "results" / "dynamic_inverse_trial.json")
    args = parser.parse_args(argv)
    report: dict[str, Any] = {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": {"cpu": cpu_model(), "cpu_count": os.cpu_count(),
                    "platform": platform.platform(),
                    "load_average_start": list(os.getloadavg())},
        "results": [],
    }
    for name in args.variants.split(","):
        result = run_variant(name, VARIANTS[name])
        report["results"].append(result)
        print(f"{name:10s} wall {result['wall_seconds']:6.1f} s  cpu {result['cpu_seconds']:6.1f} s"
              f"  ipopt {result['ipopt_wall_seconds']:6.1f} s  {result['iterations']:4d} it  "
              f"{result['status']}  residual {result['max_moment_residual_N_m']:.1e} N m  "
              f"vs static rms {result['activation_vs_static_flv']['rms']:.4f}", flush=True)
    report["machine"]["load_average_end"] = list(os.getloadavg())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
