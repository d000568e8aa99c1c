"""staticdyn static optimization against OpenSim 4.6's Static Optimization: speed and agreement.

Usage::

    .venv/bin/python benchmarks/static_vs_opensim.py [--frames 10000] [--repeat 3]

One run does four things on the built-in ``subject01_gait2354`` model and ``subject01_walk1``
trial (0.5-1.6 s, coordinates low-pass filtered at 6 Hz, the trial's CMC reserve/residual
actuators; 67 analysis frames):

1. **OpenSim**: Static Optimization through the AnalyzeTool (task ``static_optimization`` of
   ``tests/opensim_worker.py``, run in a subprocess because ``opensim`` and ``casadi`` cannot
   share a process) with its defaults: convergence 1e-4, 100 iterations, activation exponent 2;
   ``use_muscle_physiology`` true for ``flv`` and false for ``ideal``. Timed by the worker's
   ``wall_time_s``: ``tool.run()`` only (reads, filters and splines the coordinates, applies
   the ground reactions, solves every frame with IPOPT, writes the results), ``--repeat`` times.
2. **staticdyn**: ``static_optimization(...)`` with the same inputs for muscles ``flv`` and
   ``ideal`` and backends ``daqp`` (default), ``osqp`` and ``cvxpy``. Per variant:

   - *solve*: ``solution.solve_seconds``, the QP solve only;
   - *warm*: the whole ``static_optimization`` call once the model's CasADi functions are built
     (kinematics processing, inverse dynamics, assembly, solve, result tables);
   - *cold*: the first ``static_optimization`` call in a fresh Python process (after the
     imports and loading the model and trial, which are reported separately): includes
     building the CasADi functions and importing the backend;

   each also as a ratio to OpenSim's ``tool.run()`` time; and the agreement with OpenSim on the
   same frames: activation RMS and max difference (muscles only) and muscle force RMS / F0.
3. **Scaling** to ``--frames`` frames (default 10 000) by tiling the 67-frame problem:

   - *QP*: the assembled 67-frame ``FrameData`` tiled and solved with ``solve_frames`` per
     backend (a run over 30 s is not repeated; cvxpy runs once in a subprocess, killed after
     ``--cvxpy-timeout`` s of solving, and then also on a tenth of the frames);
   - *end to end*: what ``static_optimization`` runs for that many frames, stage by stage:
     kinematics processing (timed on the raw coordinates tiled to that many rows; those numbers
     are discarded because tile seams are not a motion), inverse dynamics (the processed
     kinematics tiled, with ground reactions sampled at the frames and tiled alike), then
     ``solve_static_problem`` (assembly: muscle paths, force factors, reserve columns; the QP
     solve; result tables). The tiled solution is checked against the 67-frame one.
4. Prints the tables and writes ``benchmarks/results/static_vs_opensim.json`` (all samples,
   medians, machine, versions). ``--profile`` adds a cProfile of the end-to-end tiled
   ``solve_static_problem`` (``benchmarks/results/static_vs_opensim_profile.txt``).

Times are medians over ``--repeat`` runs; the machine's load average is recorded with them.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

import static_targets  # noqa: E402  (benchmarks/static_targets.py: the issue 19 targets)

MODEL = "subject01_gait2354"
TRIAL = "subject01_walk1"
START, END, LOWPASS = 0.5, 1.6, 6.0
MUSCLE_MODELS = ("flv", "ideal")
BACKENDS = ("daqp", "osqp", "cvxpy")
OPENSIM_SETTINGS = {"convergence": 1e-4, "max_iterations": 100, "activation_exponent": 2}
#: OpenSim's per-frame log line: "time = t Performance = J Constraint violation = c".
VIOLATION = re.compile(r"Constraint violation = ([-+0-9.eE]+)")
#: A scaling run longer than this (s) is not repeated.
REPEAT_LIMIT_S = 30.0
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "static_vs_opensim.json"


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def median(values: list[float]) -> float | None:
    """Median of the samples (None when there are none)."""
    return float(statistics.median(values)) if values else None


def ratio(value: float | None, reference: float | None) -> float | None:
    """``value / reference`` or None."""
    if value is None or not reference:
        return None
    return float(value / reference)


def versions() -> dict[str, str | None]:
    """Installed versions of the packages involved (from metadata; nothing is imported)."""
    found: dict[str, str | None] = {}
    for name in ("staticdyn", "opensim", "casadi", "daqp", "osqp", "cvxpy", "clarabel", "numpy",
                 "scipy", "pandas"):
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = None
    return found


def machine() -> dict[str, Any]:
    """The machine the numbers come from."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "load_average_start": list(os.getloadavg()),
    }


def git_revision() -> dict[str, Any]:
    """Commit and whether the work tree differs from it (read-only git queries)."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=ROOT, capture_output=True, text=True, check=True).stdout
        return {"commit": head, "modified_tracked_files": bool(dirty.strip())}
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "modified_tracked_files": None}


def load_inputs():
    """The built-in model and trial (imports staticdyn)."""
    from staticdyn.io.trials import load_trial
    from staticdyn.model.builtin import load_model

    return load_model(MODEL), load_trial(TRIAL)


def run_static(model, trial, muscles: str, backend: str):
    """staticdyn's ``static_optimization`` on the benchmark problem."""
    from staticdyn.static.solve import static_optimization

    return static_optimization(model, trial.coordinates, loads=trial.external_loads,
                               muscles=muscles, reserves=trial.reserves, lowpass=LOWPASS,
                               start=START, end=END, backend=backend)


def frame_index(n_source: int, n_frames: int) -> np.ndarray:
    """Indices ``0 .. n_source-1`` repeated to ``n_frames`` entries."""
    return np.tile(np.arange(n_source), -(-n_frames // n_source))[:n_frames]


def tiled_time(time_values: np.ndarray, n_frames: int) -> np.ndarray:
    """``n_frames`` uniformly spaced times with the frame spacing of ``time_values``."""
    step = float(np.mean(np.diff(time_values)))
    return time_values[0] + step * np.arange(n_frames)


def tile_frame_data(data, n_frames: int):
    """The assembled per-frame problem ``data`` (FrameData) repeated to ``n_frames`` frames."""
    from staticdyn.static.problem import FrameData

    index = frame_index(data.n_frames, n_frames)
    return FrameData(
        time=tiled_time(data.time, n_frames),
        moment_arms=data.moment_arms[index],
        force_per_activation=data.force_per_activation[index],
        passive_force=data.passive_force[index],
        reserve_columns=data.reserve_columns[index],
        target=data.target[index],
        lower=data.lower,
        upper=data.upper,
        weights=data.weights[index],
    )


def solve_tiled(data, n_frames: int, backend: str, reference: np.ndarray,
                daqp_reference: np.ndarray) -> dict[str, Any]:
    """Solve the tiled problem with ``solve_frames``; time it and compare it with the
    solutions of the original frames (n_source, n_variables) by the same backend
    (``reference``) and by DAQP (``daqp_reference``)."""
    from staticdyn.static.qp import solve_frames

    tiled = tile_frame_data(data, n_frames)
    started = time.perf_counter()
    result = solve_frames(tiled, backend=backend)
    wall = time.perf_counter() - started
    index = frame_index(data.n_frames, n_frames)
    return {
        "solve_s": float(result.solve_seconds),
        "solve_frames_wall_s": wall,
        "iterations": int(result.iterations),
        "frames_solved": int(np.sum(result.status == "solved")),
        "max_abs_diff_vs_original_frames": float(np.max(np.abs(result.x - reference[index]))),
        "max_abs_diff_vs_daqp_original_frames": float(
            np.max(np.abs(result.x - daqp_reference[index]))),
        "max_moment_residual": float(np.max(result.residual)),
    }


# --------------------------------------------------------------------------------------------
# subprocess probes (fresh processes: cold calls, the cvxpy scaling run)
# --------------------------------------------------------------------------------------------


def probe_cold(muscles: str, backend: str) -> dict[str, Any]:
    """In a fresh process: time the imports, the loading and the first two calls."""
    started = time.perf_counter()
    import staticdyn.io.trials  # noqa: F401
    import staticdyn.model.builtin  # noqa: F401
    import staticdyn.static.solve  # noqa: F401

    imported = time.perf_counter()
    model, trial = load_inputs()
    loaded = time.perf_counter()
    first = run_static(model, trial, muscles, backend)
    cold = time.perf_counter() - loaded
    second_started = time.perf_counter()
    run_static(model, trial, muscles, backend)
    second = time.perf_counter() - second_started
    return {"import_s": imported - started, "load_s": loaded - imported, "cold_s": cold,
            "cold_solve_s": first.solve_seconds, "cold_assembly_s": first.assembly_seconds,
            "second_call_s": second, "success": first.success}


def probe_scaling(backend: str, n_frames: int, marker: Path) -> dict[str, Any]:
    """In a fresh process: the tiled QP for ``backend``; ``marker`` is written when the solve
    starts so that the parent can time out the solve itself."""
    model, trial = load_inputs()
    solution = run_static(model, trial, "flv", backend)
    reference = run_static(model, trial, "flv", "daqp").activations.to_numpy()
    marker.write_text(repr(time.time()))
    return solve_tiled(solution.data, n_frames, backend, solution.activations.to_numpy(),
                       reference)


def run_probe(arguments: list[str], timeout: float) -> dict[str, Any]:
    """Run this script in probe mode in a fresh process; its JSON result."""
    command = [sys.executable, str(Path(__file__).resolve()), *arguments]
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"probe {arguments} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_scaling_probe(backend: str, n_frames: int, budget: float,
                      workdir: Path) -> dict[str, Any]:
    """The tiled QP of ``backend`` in a subprocess, killed when the solve itself has run for
    ``budget`` s (set-up before the solve is not counted)."""
    marker = workdir / f"scaling_{backend}_{n_frames}.started"
    marker.unlink(missing_ok=True)
    command = [sys.executable, str(Path(__file__).resolve()), "--scaling-probe", backend,
               "--frames", str(n_frames), "--marker", str(marker)]
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        process = subprocess.Popen(command, stdout=out, stderr=err, text=True)
        setup_deadline = time.time() + 300
        while process.poll() is None:
            time.sleep(0.2)
            now = time.time()
            started = float(marker.read_text()) if marker.exists() else None
            if (started is not None and now - started > budget) or now > setup_deadline:
                process.kill()
                process.wait()
                return {"finished": False, "timeout_s": budget,
                        "note": f"killed after {budget:g} s of solving"}
        out.seek(0)
        err.seek(0)
        if process.returncode != 0:
            return {"finished": False, "error": err.read()[-3000:]}
        result = json.loads(out.read().strip().splitlines()[-1])
    result["finished"] = True
    return result


# --------------------------------------------------------------------------------------------
# 1. OpenSim
# --------------------------------------------------------------------------------------------


def opensim_inputs(workdir: Path) -> dict[str, Path]:
    """OpenSim's input files for the benchmark problem, written from the built-in data."""
    from staticdyn.model.osim import write_osim

    model, trial = load_inputs()
    files = trial.write_opensim_files(workdir / "inputs")
    files["model"] = write_osim(model, workdir / "inputs" / f"{MODEL}.osim")
    return files


def run_opensim_variant(files: dict[str, Path], muscles: str, repeat: int,
                        workdir: Path) -> dict[str, Any]:
    """OpenSim Static Optimization ``repeat`` times; timings and the last run's outputs."""
    from opensim_reference import read_sto, run_opensim

    task = {"task": "static_optimization", "model": files["model"],
            "coordinates_mot": files["coordinates"],
            "external_loads_xml": files["external_loads"], "actuators_xml": files["actuators"],
            "lowpass": LOWPASS, "start": START, "end": END,
            "use_muscle_physiology": muscles == "flv", **OPENSIM_SETTINGS}
    wall, cpu, load, process, process_cpu = [], [], [], [], []
    failures, violations = [], []
    result: dict[str, Any] = {}
    for k in range(repeat):
        run_dir = workdir / "opensim" / muscles / f"run{k + 1}"
        cpu_started = static_targets.children_cpu_s()
        started = time.perf_counter()
        result = run_opensim(task, run_dir)
        process.append(time.perf_counter() - started)
        process_cpu.append(static_targets.children_cpu_s() - cpu_started)
        wall.append(float(result["wall_time_s"]))
        cpu.append(float(result.get("cpu_time_s", "nan")))
        load.append(float(result["load_time_s"]))
        log = run_dir / "opensim.log"
        text = log.read_text(errors="replace") if log.exists() else ""
        failures.append(text.lower().count("optimization failed"))
        violations.append(max((float(v) for v in VIOLATION.findall(text)), default=None))
    return {
        "wall_time_s": wall,
        "wall_time_s_median": median(wall),
        "cpu_time_s": cpu,
        "load_time_s": load,
        "subprocess_total_s": process,
        "subprocess_cpu_s": process_cpu,
        "optimization_failed_frames": failures,
        "max_constraint_violation": violations,
        "opensim_version": result.get("opensim_version"),
        "settings": {k: v for k, v in task.items() if k not in ("task",)
                     and not isinstance(v, Path)},
        "activations": read_sto(result["outputs"]["activation"]),
        "forces": read_sto(result["outputs"]["force"]),
    }


# --------------------------------------------------------------------------------------------
# 2. staticdyn on the 67 frames
# --------------------------------------------------------------------------------------------


def agreement(model, solution, reference: dict[str, Any]) -> dict[str, Any]:
    """Activation and force differences to OpenSim, muscles only, on the same frames."""
    names = list(model.muscle_names)
    theirs_a = reference["activations"]
    theirs_f = reference["forces"]
    ours_time = solution.activations.index.to_numpy()
    if len(theirs_a) != len(ours_time) or not np.allclose(theirs_a["time"], ours_time,
                                                          atol=1e-6):
        raise RuntimeError("staticdyn and OpenSim frames differ")
    missing = [n for n in names if n not in theirs_a.columns or n not in theirs_f.columns]
    if missing:
        raise RuntimeError(f"OpenSim outputs lack muscles {missing}")
    difference = solution.activations[names].to_numpy() - theirs_a[names].to_numpy()
    f0 = np.array([m.max_isometric_force for m in model.muscles])
    force = (solution.forces[names].to_numpy() - theirs_f[names].to_numpy()) / f0
    worst = np.unravel_index(np.argmax(np.abs(difference)), difference.shape)
    # The criterion Σ x^2 over all actuators (muscles and reserves) per frame, both solutions.
    actuators = list(solution.activations.columns)
    ours_j = np.sum(solution.activations.to_numpy() ** 2, axis=1)
    theirs_j = np.sum(theirs_a[actuators].to_numpy() ** 2, axis=1)
    objective = (ours_j - theirs_j) / theirs_j
    reserves = [c for c in actuators if c not in names]
    reserve = solution.activations[reserves].to_numpy() - theirs_a[reserves].to_numpy()
    return {
        "activation_rms_diff": float(np.sqrt(np.mean(difference**2))),
        "activation_max_abs_diff": float(np.max(np.abs(difference))),
        "activation_max_at": {"muscle": names[worst[1]], "time": float(ours_time[worst[0]])},
        "force_rms_diff_over_f0": float(np.sqrt(np.mean(force**2))),
        "force_max_abs_diff_over_f0": float(np.max(np.abs(force))),
        "reserve_control_max_abs_diff": float(np.max(np.abs(reserve))) if reserves else None,
        "objective_rel_diff_min": float(np.min(objective)),
        "objective_rel_diff_max": float(np.max(objective)),
        "frames_compared": int(len(ours_time)),
        "muscles_compared": len(names),
    }


def run_staticdyn(model, trial, opensim: dict[str, dict], repeat: int,
                  backends: tuple[str, ...] = BACKENDS) -> dict[str, Any]:
    """Warm timings in this process, cold timings in fresh processes, agreement."""
    results: dict[str, Any] = {}
    for muscles in MUSCLE_MODELS:
        reference_time = opensim[muscles]["wall_time_s_median"]
        results[muscles] = {}
        for backend in backends:
            run_static(model, trial, muscles, backend)  # model functions built, backend imported
            solve, warm, assembly = [], [], []
            solution = None
            for _ in range(repeat):
                started = time.perf_counter()
                solution = run_static(model, trial, muscles, backend)
                warm.append(time.perf_counter() - started)
                solve.append(float(solution.solve_seconds))
                assembly.append(float(solution.assembly_seconds))
            cold = [run_probe(["--cold-probe", muscles, "--backend", backend], 600)
                    for _ in range(repeat)]
            cold_s = [c["cold_s"] for c in cold]
            entry = {
                "solve_s": solve,
                "warm_s": warm,
                "assembly_s": assembly,
                "cold_s": cold_s,
                "cold_runs": cold,
                "solve_s_median": median(solve),
                "warm_s_median": median(warm),
                "assembly_s_median": median(assembly),
                "cold_s_median": median(cold_s),
                "import_s_median": median([c["import_s"] for c in cold]),
                "solve_ratio_to_opensim": ratio(median(solve), reference_time),
                "warm_ratio_to_opensim": ratio(median(warm), reference_time),
                "cold_ratio_to_opensim": ratio(median(cold_s), reference_time),
                "success": solution.success,
                "message": solution.message,
                "max_moment_residual": float(solution.moment_residual.max()),
                "iterations": int(solution.iterations),
                "frames": int(len(solution.status)),
                **agreement(model, solution, opensim[muscles]),
            }
            results[muscles][backend] = entry
            print(f"  staticdyn {muscles:5s} {backend:5s}: warm {entry['warm_s_median']:.4f} s, "
                  f"cold {entry['cold_s_median']:.3f} s, "
                  f"activation RMS diff {entry['activation_rms_diff']:.2e}", flush=True)
    return results


# --------------------------------------------------------------------------------------------
# 3. scaling
# --------------------------------------------------------------------------------------------


def tiled_loads(loads, frame_times: np.ndarray, index: np.ndarray, new_times: np.ndarray):
    """Ground reactions sampled at the original frames, repeated like the frames.

    The inverse dynamics spline-interpolates the load data; at the data times it returns
    the data, so the tiled frames see exactly the loads of the frames they repeat.
    """
    import pandas as pd

    from staticdyn.io.external_loads import ExternalLoads
    from staticdyn.signal import interpolate_external_loads

    columns = [c for c in loads.data.columns if c != "time"]
    sampled = interpolate_external_loads(loads.time, loads.data[columns].to_numpy(dtype=float),
                                         frame_times)
    data = pd.DataFrame(sampled[index], columns=columns)
    data.insert(0, "time", new_times)
    return ExternalLoads(forces=loads.forces, data=data, source="tiled ground reactions")


def tiled_coordinates(table, n_frames: int):
    """The raw coordinates table repeated to ``n_frames`` rows at its sampling rate."""
    index = frame_index(len(table), n_frames)
    out = table.iloc[index].reset_index(drop=True).copy()
    out["time"] = tiled_time(table["time"].to_numpy(dtype=float), n_frames)
    out.attrs = dict(table.attrs)
    return out


def end_to_end(model, trial, n_frames: int, profile_path: Path | None) -> dict[str, Any]:
    """Every stage ``static_optimization`` runs, for ``n_frames`` tiled frames (flv, daqp)."""
    from staticdyn.inverse_dynamics import Kinematics, generalized_forces, process_kinematics
    from staticdyn.static.problem import StaticProblem
    from staticdyn.static.solve import load_reserves, solve_static_problem

    source = process_kinematics(model, trial.coordinates, lowpass=LOWPASS, start=START,
                                end=END, tool="analyze")
    source_target = generalized_forces(model, source, trial.external_loads)
    problem = StaticProblem(model, muscles="flv", reserves=load_reserves(model, trial.reserves))
    small = solve_static_problem(problem, source, source_target)
    index = frame_index(source.time.size, n_frames)
    new_times = tiled_time(source.time, n_frames)
    raw = tiled_coordinates(trial.coordinates, n_frames)
    loads = tiled_loads(trial.external_loads, source.time, index, new_times)

    cpu_started = time.process_time()
    started = time.perf_counter()
    process_kinematics(model, raw, lowpass=LOWPASS, tool="analyze")
    kinematics_s = time.perf_counter() - started

    kinematics = Kinematics(model, new_times, source.q[index], source.qd[index],
                            source.qdd[index], "tiled")
    started = time.perf_counter()
    target = generalized_forces(model, kinematics, loads)
    inverse_dynamics_s = time.perf_counter() - started

    started = time.perf_counter()
    solution = solve_static_problem(problem, kinematics, target)
    solve_static_problem_s = time.perf_counter() - started
    cpu_s = time.process_time() - cpu_started  # this process's CPU time for the three stages
    if profile_path is not None:
        import cProfile
        import io
        import pstats

        profiler = cProfile.Profile()
        profiler.enable()
        solve_static_problem(problem, kinematics, target)
        profiler.disable()
        text = io.StringIO()
        stats = pstats.Stats(profiler, stream=text).sort_stats("cumulative")
        stats.print_stats(40)
        profile_path.parent.mkdir(parents=True, exist_ok=True)
        profile_path.write_text(f"cProfile of solve_static_problem, {n_frames} tiled frames "
                                f"(flv, daqp)\n\n{text.getvalue()}")
    expected = small.activations.to_numpy()[index]
    rest = solve_static_problem_s - solution.assembly_seconds - solution.solve_seconds
    total = kinematics_s + inverse_dynamics_s + solve_static_problem_s
    return {
        "kinematics_processing_s": kinematics_s,
        "inverse_dynamics_s": inverse_dynamics_s,
        "assembly_s": float(solution.assembly_seconds),
        "qp_solve_s": float(solution.solve_seconds),
        "results_and_residuals_s": rest,
        "solve_static_problem_s": solve_static_problem_s,
        "total_s": total,
        "total_cpu_s": cpu_s,
        "ms_per_frame": 1e3 * total / n_frames,
        "success": solution.success,
        "max_abs_moment_diff_vs_original_frames": float(
            np.max(np.abs(target - source_target[index]))),
        "max_abs_activation_diff_vs_original_frames": float(
            np.max(np.abs(solution.activations.to_numpy() - expected))),
    }


def run_scaling(model, trial, n_frames: int, repeat: int, cvxpy_timeout: float,
                workdir: Path, profile_path: Path | None,
                backends: tuple[str, ...] = BACKENDS) -> dict[str, Any]:
    """Tiled QP per backend and the tiled end-to-end run."""
    qp: dict[str, Any] = {}
    daqp_reference = run_static(model, trial, "flv", "daqp").activations.to_numpy()
    for backend in [b for b in ("daqp", "osqp") if b in backends]:
        solution = run_static(model, trial, "flv", backend)
        runs = []
        while len(runs) < repeat:
            runs.append(solve_tiled(solution.data, n_frames, backend,
                                    solution.activations.to_numpy(), daqp_reference))
            if runs[-1]["solve_frames_wall_s"] > REPEAT_LIMIT_S:
                break  # one run of a slow backend is enough
        qp[backend] = {
            "finished": True,
            "runs": runs,
            "solve_s_median": median([r["solve_s"] for r in runs]),
            "solve_frames_wall_s_median": median([r["solve_frames_wall_s"] for r in runs]),
            "max_abs_diff_vs_original_frames": max(r["max_abs_diff_vs_original_frames"]
                                                   for r in runs),
            "max_abs_diff_vs_daqp_original_frames": max(
                r["max_abs_diff_vs_daqp_original_frames"] for r in runs),
            "frames_solved": min(r["frames_solved"] for r in runs),
        }
        print(f"  scaling QP {backend}: {qp[backend]['solve_s_median']:.3f} s", flush=True)
    if "cvxpy" in backends:
        cvxpy = run_scaling_probe("cvxpy", n_frames, cvxpy_timeout, workdir)
        if cvxpy.get("finished"):
            cvxpy["solve_s_median"] = cvxpy["solve_s"]
            cvxpy["solve_frames_wall_s_median"] = cvxpy["solve_frames_wall_s"]
        else:
            smaller = max(67, n_frames // 10)
            cvxpy["smaller_run"] = {"frames": smaller,
                                    **run_scaling_probe("cvxpy", smaller, cvxpy_timeout, workdir)}
        qp["cvxpy"] = cvxpy
        print(f"  scaling QP cvxpy: {cvxpy.get('solve_s', 'not finished')}", flush=True)
    runs = []
    for k in range(repeat):
        runs.append(end_to_end(model, trial, n_frames, profile_path if k == 0 else None))
        print(f"  end to end {n_frames} frames: {runs[-1]['total_s']:.2f} s", flush=True)
    keys = [k for k, v in runs[0].items() if isinstance(v, float)]
    summary = {f"{k}_median": median([r[k] for r in runs]) for k in keys}
    return {"frames": n_frames, "source_frames": 67, "qp": qp,
            "end_to_end": {"muscles": "flv", "backend": "daqp", "runs": runs, **summary}}


# --------------------------------------------------------------------------------------------
# report
# --------------------------------------------------------------------------------------------


def fmt(value: float | None, spec: str) -> str:
    """Format a number, or ``-``."""
    return "-" if value is None else format(value, spec)


def print_report(report: dict[str, Any]) -> None:
    """The tables."""
    problem = report["problem"]
    print()
    print(f"staticdyn vs OpenSim {report['versions']['opensim']} Static Optimization: "
          f"{problem['model']} / {problem['trial']}, {problem['start']}-{problem['end']} s, "
          f"lowpass {problem['lowpass']:g} Hz")
    print(f"{problem['frames']} frames, {problem['muscles']} muscles, {problem['reserves']} "
          f"reserves; median of {report['arguments']['repeat']} runs; machine: "
          f"{report['machine']['cpu_count']} CPUs, load average "
          f"{report['machine']['load_average_start'][0]:.1f} at start")
    print("ratio = staticdyn time / OpenSim tool.run() time (x = OpenSim time / staticdyn time)")
    print()
    header = (f"{'muscles':7s} {'backend':7s} {'OpenSim s':>9s}  {'solve s':>8s} {'ratio':>7s}"
              f"  {'warm s':>7s} {'ratio':>6s} {'(x)':>5s}  {'cold s':>6s} {'ratio':>5s}"
              f"  {'act RMS':>7s} {'act max':>7s} {'F RMS/F0':>8s} {'dJ/J max':>8s} {'resid':>7s}")
    print(header)
    print("-" * len(header))
    for muscles, by_backend in report["staticdyn"].items():
        opensim = report["opensim"][muscles]["wall_time_s_median"]
        for backend, e in by_backend.items():
            print(f"{muscles:7s} {backend:7s} {opensim:9.3f}  {e['solve_s_median']:8.4f} "
                  f"{e['solve_ratio_to_opensim']:7.4f}  {e['warm_s_median']:7.4f} "
                  f"{e['warm_ratio_to_opensim']:6.3f} {1 / e['warm_ratio_to_opensim']:5.0f}  "
                  f"{e['cold_s_median']:6.3f} {e['cold_ratio_to_opensim']:5.3f}  "
                  f"{e['activation_rms_diff']:7.1e} {e['activation_max_abs_diff']:7.1e} "
                  f"{e['force_rms_diff_over_f0']:8.1e} {e['objective_rel_diff_max']:8.1e} "
                  f"{e['max_moment_residual']:7.1e}")
    print()
    print("solve = QP solve only (solution.solve_seconds); warm = whole static_optimization call, "
          "model functions built;")
    imports = report["staticdyn"]["flv"]["daqp"]["import_s_median"]
    print("cold = first call in a fresh process (building the CasADi functions, importing the "
          f"backend; imports of staticdyn, {imports:.2f} s, not included);")
    print("act RMS / act max = activation difference to OpenSim (muscles, same frames); "
          "F RMS/F0 = muscle force RMS difference / F0;")
    print("dJ/J max = max over frames of (J_staticdyn - J_OpenSim) / J_OpenSim, J = sum of "
          "squared activations and reserve controls (< 0: staticdyn lower on every frame);")
    print("resid = staticdyn's max moment residual (N m). OpenSim: frames 'OPTIMIZATION "
          "FAILED' / max constraint violation (its own log): "
          + ", ".join(f"{m} {e['optimization_failed_frames'][0]} / "
                      f"{fmt(e['max_constraint_violation'][0], '.1e')}"
                      for m, e in report["opensim"].items()))
    scaling = report.get("scaling")
    if not scaling:
        return
    n = scaling["frames"]
    print()
    print(f"Scaling: {n} frames (the {scaling['source_frames']}-frame flv problem tiled)")
    print(f"{'backend':8s} {'runs':>4s} {'QP solve s':>10s} {'ms/frame':>9s} "
          f"{'solve_frames s':>14s} {'max |da| vs own 67':>18s} {'vs daqp 67':>10s}")
    for backend, e in scaling["qp"].items():
        if e.get("finished"):
            runs = len(e.get("runs", [e]))
            print(f"{backend:8s} {runs:4d} {e['solve_s_median']:10.3f} "
                  f"{1e3 * e['solve_s_median'] / n:9.4f} {e['solve_frames_wall_s_median']:14.3f} "
                  f"{e['max_abs_diff_vs_original_frames']:18.1e} "
                  f"{e['max_abs_diff_vs_daqp_original_frames']:10.1e}")
        else:
            line = f"{backend:8s} not finished: {e.get('note', e.get('error', '?'))[:60]}"
            small = e.get("smaller_run")
            if small and small.get("finished"):
                line += (f"; {small['frames']} frames: {small['solve_s']:.2f} s "
                         f"({1e3 * small['solve_s'] / small['frames']:.3f} ms/frame)")
            print(line)
    e2e = scaling["end_to_end"]
    opensim = report["opensim"]["flv"]["wall_time_s_median"]
    per_frame = opensim / report["problem"]["frames"]
    print()
    print(f"End to end, {n} tiled frames (flv, daqp), median of {len(e2e['runs'])}:")
    stages = [("kinematics processing (tiled raw coordinates)", "kinematics_processing_s"),
              ("inverse dynamics (tiled kinematics + loads)", "inverse_dynamics_s"),
              ("assembly (paths, force factors, reserves)", "assembly_s"),
              ("QP solve", "qp_solve_s"),
              ("result tables and residuals", "results_and_residuals_s"),
              ("total", "total_s")]
    for label, key in stages:
        print(f"  {label:48s} {e2e[key + '_median']:8.3f} s")
    print(f"  = {e2e['ms_per_frame_median']:.3f} ms/frame; OpenSim's 67-frame rate "
          f"({1e3 * per_frame:.1f} ms/frame) extrapolated to {n} frames: {per_frame * n:.0f} s")


# --------------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------------


def parse_arguments(argv: list[str] | None) -> argparse.Namespace:
    """Command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10000,
                        help="frames of the scaling run (default 10000; 0 skips it)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per timing (default 3)")
    parser.add_argument("--cvxpy-timeout", type=float, default=60.0,
                        help="seconds of solving before the tiled cvxpy run is killed")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="result JSON")
    parser.add_argument("--workdir", type=Path, default=None,
                        help="OpenSim inputs/outputs (default: a temporary directory)")
    parser.add_argument("--profile", action="store_true",
                        help="write a cProfile of the tiled end-to-end solve next to --out")
    parser.add_argument("--warm-repeat", type=int, default=30,
                        help="runs of the 67-frame warm call for the targets (default 30)")
    parser.add_argument("--backends", default=",".join(BACKENDS),
                        help="comma-separated backends to time (default all; daqp always)")
    parser.add_argument("--cache-dir", type=Path, default=None,
                        help="staticdyn's function cache for the run (default: a fresh one in "
                             "the work directory)")
    parser.add_argument("--cold-probe", choices=MUSCLE_MODELS, help=argparse.SUPPRESS)
    parser.add_argument("--warm-probe", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--scaling-probe", choices=BACKENDS, help=argparse.SUPPRESS)
    parser.add_argument("--backend", choices=BACKENDS, default="daqp", help=argparse.SUPPRESS)
    parser.add_argument("--marker", type=Path, help=argparse.SUPPRESS)
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (or one of its probes)."""
    args = parse_arguments(argv)
    if args.cold_probe:
        print(json.dumps(probe_cold(args.cold_probe, args.backend)))
        return 0
    if args.scaling_probe:
        print(json.dumps(probe_scaling(args.scaling_probe, args.frames, args.marker)))
        return 0
    if args.warm_probe:
        print(json.dumps(static_targets.probe_warm_cache(load_inputs, run_static)))
        return 0
    backends = tuple(b for b in BACKENDS if b == "daqp" or b in args.backends.split(","))
    with tempfile.TemporaryDirectory(prefix="static_vs_opensim_") as temporary:
        workdir = (args.workdir or Path(temporary)).resolve()
        workdir.mkdir(parents=True, exist_ok=True)
        report: dict[str, Any] = {
            "benchmark": "static_vs_opensim",
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "arguments": {"frames": args.frames, "repeat": args.repeat,
                          "cvxpy_timeout": args.cvxpy_timeout, "warm_repeat": args.warm_repeat,
                          "backends": list(backends)},
            "machine": {**machine(), "cpu_model": static_targets.cpu_model(),
                        "load_average_steps": {}},
            "versions": versions(),
            "git": git_revision(),
        }
        print("OpenSim Static Optimization ...", flush=True)
        files = opensim_inputs(workdir)
        opensim = {m: run_opensim_variant(files, m, args.repeat, workdir)
                   for m in MUSCLE_MODELS}
        for m, entry in opensim.items():
            print(f"  OpenSim {m}: tool.run() {entry['wall_time_s_median']:.3f} s", flush=True)
        steps = report["machine"]["load_average_steps"]
        steps["after_opensim"] = static_targets.load_average()
        cache = static_targets.use_cache(args.cache_dir or workdir / "staticdyn_cache")
        report["cache"] = {"directory": str(cache),
                           "compile": os.environ.get("STATICDYN_COMPILE", "background")}
        print(f"filling staticdyn's function cache ({cache}) ...", flush=True)
        problem = {"lowpass": LOWPASS, "start": START, "end": END}
        report["cache_warmup"] = static_targets.warm_the_cache(Path(__file__).resolve(), files,
                                                               problem, workdir)
        model, trial = load_inputs()
        print("staticdyn static_optimization ...", flush=True)
        static = run_staticdyn(model, trial, opensim, args.repeat, backends)
        steps["after_staticdyn"] = static_targets.load_average()
        print(f"67-frame warm call x {args.warm_repeat}, staticdyn static process x "
              f"{args.repeat} ...", flush=True)
        report["warm_call"] = static_targets.warm_call_samples(model, trial, run_static,
                                                               args.warm_repeat)
        report["cli_process"] = static_targets.cli_process_samples(files, problem, workdir,
                                                                   args.repeat)
        report["problem"] = {
            "model": MODEL, "trial": TRIAL, "start": START, "end": END, "lowpass": LOWPASS,
            "frames": static["flv"]["daqp"]["frames"], "muscles": model.n_muscles,
            "coordinates": model.n_coordinates, "reserves": len(trial.reserves),
            "opensim_settings": OPENSIM_SETTINGS,
        }
        report["opensim_version_string"] = opensim["flv"]["opensim_version"]
        report["opensim"] = {m: {k: v for k, v in e.items() if k not in ("activations", "forces")}
                             for m, e in opensim.items()}
        report["staticdyn"] = static
        if args.frames > 0:
            print(f"scaling to {args.frames} frames ...", flush=True)
            profile = args.out.with_name(args.out.stem + "_profile.txt") if args.profile else None
            report["scaling"] = run_scaling(model, trial, args.frames, args.repeat,
                                            args.cvxpy_timeout, workdir, profile, backends)
            steps["after_scaling"] = static_targets.load_average()
        report["machine"]["load_average_end"] = list(os.getloadavg())
        report["targets"] = static_targets.targets(report)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print_report(report)
    static_targets.print_targets(report)
    print(f"\nwritten {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
