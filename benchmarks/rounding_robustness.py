"""Do the named dynamic problems land on the same optimum under rounding-level perturbations?

    .venv/bin/python benchmarks/rounding_robustness.py [--problems NAME ...] [--mesh 50]
        [--perturbations KEY ...] [--out FILE]

Each named problem is solved as ``staticdyn dynamic`` solves it
(:func:`staticdyn.gait.run.solve_named_problem`: its guess problem first where it has one,
then the problem with its own IPOPT settings) once per perturbation, each run in a fresh
Python process (so BLAS thread counts take effect when the library loads). Perturbations:

- ``baseline``: nothing changed;
- ``guess-1``, ``guess-2``: every value of each solve's initial guess multiplied by
  (1 + 1e-9 ε), ε standard normal, seeds 1 and 2 (:meth:`Guess.perturbed`);
- ``blas-2``: CasADi's OpenBLAS (MUMPS's dense kernels) with 2 threads instead of 1;
- ``mumps-amd``: MUMPS with the AMD ordering instead of METIS (another elimination order);
- ``casadi-derivatives``: derivatives by CasADi's own differentiation of the whole NLP instead
  of the assembled per-node derivatives (the same values, another evaluation order).

Every perturbation applies to the guess problem's solve too, and to every stage of a staged
solve (ap2001-2d's coarse-mesh stage); iterations are the final solve's (all stages' in
brackets), seconds every stage's. The script prints, per problem,
objective, iterations, status and seconds of every run, and the spread of the objectives
(max − min) / min; the acceptance bounds of the reliability issue are checked and printed
(moco-2d-metabolics: every run ≤ Moco's 1.39272 + 0.1 %; moco-2d-tracking and
moco-2d-predictive: spread ≤ 0.1 %; ap2001-2d: spread ≤ 0.5 %). Results, with the machine
(``lscpu`` model name) and load averages, go to ``benchmarks/results/rounding_robustness.json``,
merged into what it holds: the problems solved replace their entries, each stamped with its own
machine, load, date and commit; the other problems' entries stay.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ("moco-2d-tracking", "moco-2d-metabolics", "moco-2d-predictive", "ap2001-2d")
#: Also accepted by ``--problems`` (not run by default: ~10 minutes a run; use ``--mesh 25``).
OPTIONAL_PROBLEMS = ("ap2001-3d",)
PERTURBATIONS = {
    "baseline": {},
    "guess-1": {"guess_noise": 1e-9, "seed": 1},
    "guess-2": {"guess_noise": 1e-9, "seed": 2},
    "blas-2": {"blas_threads": 2},
    "mumps-amd": {"ipopt": {"mumps_pivot_order": 0}},
    "casadi-derivatives": {"node_derivatives": False},
}
MOCO_METABOLICS = 1.39272  # Moco 4.6's objective on example2DWalkingMetabolics (50 intervals)
BOUNDS = {"moco-2d-tracking": ("spread", 0.001), "moco-2d-predictive": ("spread", 0.001),
          "ap2001-2d": ("spread", 0.005), "ap2001-3d": ("spread", 0.005),
          "moco-2d-metabolics": ("max", MOCO_METABOLICS * 1.001)}


def cpu_model() -> str:
    """``lscpu``'s model name (platform.processor() as a fallback)."""
    try:
        text = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return platform.processor() or "unknown"
    for line in text.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def worker(problem: str, mesh: int, perturbation: dict, ipopt: dict | None = None) -> dict:
    """One run (in this process): solve ``problem`` under ``perturbation`` (``ipopt``: IPOPT
    options of the problem's own solve, not of its guess problem's, e.g. to try a setting)."""
    sys.path.insert(0, str(ROOT))
    from staticdyn.gait.run import solve_named_problem

    options = {}
    if "blas_threads" in perturbation:
        options["blas_threads"] = perturbation["blas_threads"]
    if "node_derivatives" in perturbation:
        options["node_derivatives"] = perturbation["node_derivatives"]
    guess_options = dict(options)
    if "ipopt" in perturbation:
        options["ipopt_options"] = guess_options["ipopt_options"] = dict(perturbation["ipopt"])
    if ipopt:
        options["ipopt_options"] = {**options.get("ipopt_options", {}), **ipopt}
    transform = None
    if perturbation.get("guess_noise"):
        noise, seed = perturbation["guess_noise"], perturbation.get("seed", 0)

        def transform(guess):
            return guess.perturbed(noise, seed)

    started = time.perf_counter()
    named = solve_named_problem(problem, mesh, progress=False, guess_transform=transform,
                                guess_solve_options=guess_options, **options)
    solution = named.solution
    return {"objective": solution.objective, "objective_terms": solution.objective_terms,
            "iterations": solution.iterations, "status": solution.status,
            "success": solution.success, "solve_seconds": solution.solve_seconds,
            "max_constraint_violation": solution.max_constraint_violation,
            "guess_objective": None if named.guess_solution is None
            else named.guess_solution.objective,
            "guess_solve_seconds": named.strategy.get("guess_solve_seconds"),
            "wall_seconds": time.perf_counter() - started, "strategy": named.strategy,
            # a problem's own first stage (ap2001-3d's feasibility stage)
            "stage1": (solution.solver_statistics or {}).get("stage1")}


def run_one(problem: str, mesh: int, key: str, ipopt: dict | None = None) -> dict:
    """A run in a fresh process (its result as JSON on the last stdout line)."""
    environment = dict(os.environ)
    environment.pop("OPENBLAS_NUM_THREADS", None)  # the solve sets CasADi's BLAS threads
    command = [sys.executable, __file__, "--worker", json.dumps(
        {"problem": problem, "mesh": mesh, "perturbation": PERTURBATIONS[key],
         "ipopt": ipopt or {}})]
    result = subprocess.run(command, capture_output=True, text=True, env=environment,
                            cwd=ROOT)
    if result.returncode != 0:
        return {"error": result.stderr.strip().splitlines()[-1:]}
    return json.loads(result.stdout.strip().splitlines()[-1])


def check(problem: str, runs: dict[str, dict]) -> dict:
    """Spread and the acceptance bound of ``problem`` over its runs."""
    objectives = [r["objective"] for r in runs.values() if "objective" in r]
    if not objectives:
        return {"spread": None, "holds": False}
    low, high = min(objectives), max(objectives)
    spread = (high - low) / abs(low)
    kind, bound = BOUNDS[problem]
    holds = (spread <= bound) if kind == "spread" else (high <= bound)
    holds = holds and all(r.get("success") for r in runs.values())
    return {"min": low, "max": high, "spread": spread, "bound": {kind: bound}, "holds": holds,
            "iterations": [r.get("iterations") for r in runs.values()]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS),
                        choices=PROBLEMS + OPTIONAL_PROBLEMS)
    parser.add_argument("--perturbations", nargs="+", default=list(PERTURBATIONS),
                        choices=list(PERTURBATIONS))
    parser.add_argument("--mesh", type=int, default=50)
    parser.add_argument("--out", type=Path,
                        default=ROOT / "benchmarks" / "results" / "rounding_robustness.json")
    parser.add_argument("--ipopt", action="append", default=[], metavar="NAME=VALUE",
                        help="IPOPT option of each problem's own solve (to try a setting)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        spec = json.loads(args.worker)
        print(json.dumps(worker(spec["problem"], spec["mesh"], spec["perturbation"],
                                spec.get("ipopt"))))
        return 0
    record = {"machine": {"cpu": cpu_model(), "cpus": os.cpu_count(),
                          "platform": platform.platform(),
                          "load_average_start": os.getloadavg()},
              "mesh": args.mesh, "date": time.strftime("%Y-%m-%d %H:%M"),
              "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                       capture_output=True, text=True).stdout.strip(),
              "problems": {}}
    sys.path.insert(0, str(ROOT))
    from staticdyn.ocp.solve import ipopt_assignments

    ipopt = ipopt_assignments(args.ipopt)
    record["ipopt"] = ipopt
    print(f"machine: {record['machine']['cpu']}, {record['machine']['cpus']} CPUs")
    for problem in args.problems:
        runs = {}
        for key in args.perturbations:
            runs[key] = run_one(problem, args.mesh, key, ipopt)
            r = runs[key]
            if "error" in r:
                print(f"{problem:20s} {key:20s} error: {r['error']}", flush=True)
            else:
                staged = r["strategy"].get("iterations_all_stages")
                print(f"{problem:20s} {key:20s} {r['objective']:.6f} {r['iterations']:5d} it "
                      + (f"({staged} all stages) " if staged else "")
                      + f"{r['solve_seconds']:7.1f} s  {r['status']}", flush=True)
        record["problems"][problem] = {"runs": runs, "check": check(problem, runs)}
        c = record["problems"][problem]["check"]
        if c["spread"] is not None:
            print(f"{problem:20s} spread {100 * c['spread']:.4f} %, min {c['min']:.6f}, max "
                  f"{c['max']:.6f}, bound {c['bound']}: {'holds' if c['holds'] else 'FAILS'}",
                  flush=True)
        record["machine"]["load_average_end"] = os.getloadavg()
        record["problems"][problem].update(
            machine=dict(record["machine"]), date=record["date"], commit=record["commit"],
            ipopt=ipopt)
        merge_results(args.out, record)
    return 0 if all(p["check"]["holds"] for p in record["problems"].values()) else 1


def merge_results(path: Path, record: dict) -> None:
    """Write ``record`` into ``path``, keeping the entries of problems it does not hold.

    An entry kept from an earlier file without its own ``machine``/``date``/``commit`` gets
    that file's, so every entry says where and when it was measured."""
    merged = dict(record)
    if path.is_file():
        earlier = json.loads(path.read_text())
        problems = {}
        for name, entry in earlier.get("problems", {}).items():
            entry = dict(entry)
            for key in ("machine", "date", "commit", "ipopt"):
                if key not in entry and key in earlier:
                    entry[key] = earlier[key]
            if "runs_note" in earlier and "date" not in earlier["problems"][name]:
                entry.setdefault("note", earlier["runs_note"])
            problems[name] = entry
        problems.update(record["problems"])
        merged["problems"] = problems
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(merged, indent=1))


if __name__ == "__main__":
    sys.exit(main())
