"""``staticdyn.dynamic_inverse`` against OpenSim Moco's ``MocoInverse`` in one run, on the same
formulation (issue 12's benchmark).

Usage::

    .venv/bin/python benchmarks/dynamic_inverse_vs_moco.py \\
        [--methods trapezoidal,hermite-simpson] [--moco-tolerances 1e-3,1e-4,1e-5]

The problem: built-in model ``subject01_gait2354`` and trial ``subject01_walk1`` from 0.5 to
1.59 s (Moco's data end a hair before 1.6 s), coordinates low-pass filtered at 6 Hz, the
trial's ground reactions. Both sides use Moco's usual preparation (DeGrooteFregly2016 muscles,
rigid tendons, passive fiber forces ignored, active force–length width × 1.5, a reserve of
optimal force 1 on every coordinate), DeGroote activation dynamics at each muscle's time
constants, ∫ Σ (excitation² + reserve control²) dt, mesh interval 0.02 s, one thread:
staticdyn through :mod:`staticdyn.inverse.moco`, Moco through ``benchmarks/moco_inverse.py`` in
a subprocess (``opensim`` and ``casadi`` cannot share a process), after staticdyn (not at the
same time). Moco gets the files staticdyn reads (``Trial.write_opensim_files``, ``write_osim``).

Compared: wall and CPU time (staticdyn: the whole ``dynamic_inverse`` call; Moco: its
``study.solve()``), iterations, status, the objective and its muscle and reserve terms (Moco's
from its own trajectory by its Hermite–Simpson quadrature), and, with Moco's solution
interpolated linearly to staticdyn's grid points: RMS differences of activations and
excitations, and the RMS of the reserve moments on each side. Writes
``benchmarks/results/dynamic_inverse_vs_moco.json``.

``--moco-tolerances`` runs Moco once per value (its convergence and constraint tolerance, one
after another, after staticdyn): the first is the reference (``moco``, ``versus_moco``; Moco's
default 1e-3), the others are reported under ``moco_tighter`` with the same comparison, to see
whether Moco's solution moves as its tolerance tightens.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
START, END, LOWPASS = 0.5, 1.59, 6.0


def read_moco(path: Path):
    import pandas as pd

    lines = path.read_text().splitlines()
    return pd.read_csv(path, sep="\t", skiprows=lines.index("endheader") + 1)


def simpson_integral(time, values):
    """∫ values dt over a Hermite–Simpson grid (mesh points and midpoints alternating)."""
    import numpy as np

    h = time[2::2] - time[:-2:2]
    return float(np.sum(h / 6 * (values[:-2:2] + 4 * values[1::2] + values[2::2])))


def run_staticdyn(files: dict[str, Path], method: str,
                  tolerance: float = 1e-4) -> tuple[Any, dict]:
    import staticdyn as sd
    from staticdyn.inverse.moco import MOCO_INVERSE_OPTIONS, moco_inverse_model, moco_reserves

    model = moco_inverse_model(sd.load_model("subject01_gait2354"))
    wall, cpu = time.perf_counter(), time.process_time()
    solution = sd.dynamic_inverse(model, files["coordinates"], loads=files["external_loads"],
                                  reserves=moco_reserves(model), lowpass=LOWPASS, start=START,
                                  end=END, method=method, tolerance=tolerance,
                                  constraint_tolerance=tolerance, **MOCO_INVERSE_OPTIONS)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return solution, {"method": method, "tolerance": tolerance,
                      "wall_seconds": wall, "cpu_seconds": cpu,
                      "ipopt_wall_seconds": solution.solve_seconds,
                      "iterations": solution.iterations, "status": solution.status,
                      "objective": solution.objective,
                      "objective_terms": solution.objective_terms,
                      "grid_points": len(solution.activations),
                      "grid_start": float(solution.time[0]), "grid_end": float(solution.time[-1]),
                      "max_moment_residual_N_m": float(solution.moment_residual.max())}


def compare(solution, moco) -> dict[str, float]:
    import numpy as np

    names = list(solution.problem.model.muscle_names)
    t_moco = moco["time"].to_numpy()
    t = solution.time
    inside = (t >= t_moco[0] - 1e-9) & (t <= t_moco[-1] + 1e-9)

    def at_ours(column: str) -> np.ndarray:
        return np.interp(t[inside], t_moco, moco[column].to_numpy())

    activation = np.column_stack([at_ours(f"/forceset/{n}/activation") for n in names])
    excitation = np.column_stack([at_ours(f"/forceset/{n}") for n in names])
    reserve_columns = {c.removeprefix("/forceset/"): c for c in moco.columns
                       if c.startswith("/forceset/reserve_")}
    ours_reserves, moco_reserves = [], []
    for spec in solution.problem.reserves:
        matches = [c for key, c in reserve_columns.items() if key.endswith(f"_{spec.coordinate}")]
        ours_reserves.append(solution.reserve_forces[spec.name].to_numpy()[inside])
        moco_reserves.append(at_ours(matches[0]) * 1.0)  # optimal force 1
    ours_reserves, moco_reserves = np.column_stack(ours_reserves), np.column_stack(moco_reserves)
    moco_excitations = moco[[f"/forceset/{n}" for n in names]].to_numpy()
    moco_reserve_controls = moco[list(reserve_columns.values())].to_numpy()
    muscle_term = simpson_integral(t_moco, np.sum(moco_excitations**2, axis=1))
    reserve_term = simpson_integral(t_moco, np.sum(moco_reserve_controls**2, axis=1))
    ours_rms = float(np.sqrt(np.mean(ours_reserves**2)))
    moco_rms = float(np.sqrt(np.mean(moco_reserves**2)))
    return {
        "moco_muscle_term": muscle_term, "moco_reserve_term": reserve_term,
        "muscle_term_relative_difference":
            solution.objective_terms["muscle_excitation"] / muscle_term - 1.0,
        "activation_rms": float(np.sqrt(np.mean(
            (solution.muscle_activations.to_numpy()[inside] - activation) ** 2))),
        "excitation_rms": float(np.sqrt(np.mean(
            (solution.excitations.to_numpy()[inside] - excitation) ** 2))),
        "reserve_moment_rms_ours": ours_rms, "reserve_moment_rms_moco": moco_rms,
        "reserve_moment_rms_relative_difference": ours_rms / moco_rms - 1.0,
        "reserve_moment_difference_rms": float(np.sqrt(np.mean(
            (ours_reserves - moco_reserves) ** 2))),
    }


def run_moco(model_path: Path, files: dict[str, Path], tolerance: float, out: Path) -> None:
    """``benchmarks/moco_inverse.py`` in a subprocess, convergence and constraint tolerance
    ``tolerance``, into ``out``."""
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / "moco_inverse.py"),
                    "--model", str(model_path), "--coordinates", str(files["coordinates"]),
                    "--loads", str(files["external_loads"]), "--start", str(START),
                    "--end", str(END), "--lowpass", str(LOWPASS),
                    "--convergence-tolerance", repr(tolerance),
                    "--constraint-tolerance", repr(tolerance), "--out", str(out)], check=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="trapezoidal,hermite-simpson")
    parser.add_argument("--moco-dir", type=Path, default=None,
                        help="reuse a finished benchmarks/moco_inverse.py output directory "
                             "for the first (reference) tolerance")
    parser.add_argument("--tolerance", type=float, default=1e-6,
                        help="staticdyn's IPOPT tol = constr_viol_tol (default 1e-6: at 1e-4 "
                             "the muscle term, 0.06 %% of the objective, is not converged)")
    parser.add_argument("--moco-tolerances", default="1e-3",
                        help="comma-separated Moco convergence = constraint tolerances; the "
                             "first is the reference (Moco's default 1e-3)")
    parser.add_argument("--out", type=Path,
                        default=ROOT / "benchmarks" / "results" / "dynamic_inverse_vs_moco.json")
    args = parser.parse_args(argv)
    import staticdyn as sd
    from benchmarks.dynamic_inverse_trial import cpu_model
    from staticdyn.model.osim import write_osim

    workdir = Path(tempfile.mkdtemp(prefix="dynamic_inverse_vs_moco_"))
    files = sd.load_trial("subject01_walk1").write_opensim_files(workdir / "trial")
    model_path = write_osim(sd.load_model("subject01_gait2354"), workdir / "model.osim")
    report: dict[str, Any] = {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": {"cpu": cpu_model(), "cpu_count": os.cpu_count(),
                    "load_average_start": list(os.getloadavg())},
        "staticdyn": [], "workdir": str(workdir)}
    solutions = []
    for method in args.methods.split(","):
        solution, result = run_staticdyn(files, method, args.tolerance)
        solutions.append(solution)
        report["staticdyn"].append(result)
        print(f"staticdyn {method}: {result['wall_seconds']:.1f} s wall, "
              f"{result['cpu_seconds']:.1f} s CPU, {result['iterations']} it, "
              f"{result['status']}, objective {result['objective']:.2f}", flush=True)
    tolerances = [float(value) for value in args.moco_tolerances.split(",")]
    report["moco_tighter"] = []
    for index, tolerance in enumerate(tolerances):
        moco_dir = args.moco_dir if index == 0 else None
        if moco_dir is None:
            moco_dir = workdir / f"moco_{tolerance:g}"
            run_moco(model_path, files, tolerance, moco_dir)
        summary = json.loads((moco_dir / "summary.json").read_text())
        summary["convergence_tolerance"] = tolerance
        summary["directory"] = str(moco_dir)
        moco = read_moco(moco_dir / "moco_solution.sto")
        print(f"Moco tolerance {tolerance:g}: {summary['solve_wall_seconds']:.1f} s wall, "
              f"{summary['solve_cpu_seconds']:.1f} s CPU, {summary['iterations']} it, "
              f"{summary['status']}, objective {summary['objective']:.4f}", flush=True)
        if index == 0:
            report["moco"] = summary
        else:
            summary["versus_staticdyn"] = {}
            report["moco_tighter"].append(summary)
        for solution, result in zip(solutions, report["staticdyn"], strict=True):
            versus = compare(solution, moco)
            if index == 0:
                result["versus_moco"] = versus
                result["speed_ratio_wall"] = summary["solve_wall_seconds"] / result["wall_seconds"]
                result["speed_ratio_cpu"] = summary["solve_cpu_seconds"] / result["cpu_seconds"]
            else:
                summary["versus_staticdyn"][result["method"]] = versus
            print(result["method"], f"Moco {tolerance:g}", json.dumps(versus, indent=1),
                  flush=True)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=2) + "\n")  # after each Moco solve
    report["machine"]["load_average_end"] = list(os.getloadavg())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
