"""Throughput of ``staticdyn batch`` on a 2-worker local Dask cluster, against a serial loop of
the same trials and against OpenSim 4.6's Static Optimization run serially.

Usage::

    .venv/bin/python benchmarks/batch_throughput.py [--trials 20] [--opensim-trials 20]

The trial: the built-in ``subject01_walk1`` on ``subject01_gait2354`` as in
``static_vs_opensim.py`` (0.5–1.6 s, coordinates low-pass filtered at 6 Hz, the trial's CMC
reserve/residual actuators, FLV muscles; 67 frames), copied ``--trials`` times (each copy its own
files, written by ``Trial.write_opensim_files``). Timed, each as whole processes:

1. **batch**: ``staticdyn batch --manifest trials.csv --out DIR --workers 2`` (static rows; the
   batch runs ``staticdyn static --contact``): interpreter start, imports, the manifest, the
   LocalCluster's start (2 single-threaded worker processes) and stop, every trial.
2. **serial, one process**: a Python process that runs ``staticdyn static ... --contact`` for
   each trial in a loop (``staticdyn.cli.main``, the model loaded and its CasADi functions built
   once): the best a serial loop does.
3. **serial, a process per trial**: ``staticdyn static ... --contact`` as a shell loop would
   run it, ``--trials`` processes one after the other.
4. **OpenSim**: Static Optimization through the AnalyzeTool (task ``static_optimization`` of
   ``tests/opensim_worker.py``, a subprocess per trial, as ``static_vs_opensim.py`` runs it; its
   defaults, ``use_muscle_physiology`` true), ``--opensim-trials`` times one after the other:
   the whole process (Python, ``import opensim``, loading the model, the tool's run) and its
   ``tool.run()`` alone (the worker's ``wall_time_s``).

Trials per minute = trials / wall time × 60. Per trial, the wall and CPU seconds (the batch's
from each trial's ``batch_trial.json``, the serial loop's from ``time.process_time``) show how
much CPU each worker got on a shared machine. The load average (1 min) is recorded before and
after each part; results in ``benchmarks/results/batch_throughput.json``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

MODEL = "subject01_gait2354"
TRIAL = "subject01_walk1"
START, END, LOWPASS = 0.5, 1.6, 6.0
OPENSIM_SETTINGS = {"convergence": 1e-4, "max_iterations": 100, "activation_exponent": 2}
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "batch_throughput.json"
RECORD = "batch_trial.json"  # staticdyn.batches.trial.RECORD
HEADER = "trial,model,coordinates,loads,reserves,start,end,lowpass,analysis,muscles"


def cpu_model() -> str | None:
    """``lscpu``'s model name."""
    try:
        text = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return next((line.split(":", 1)[1].strip() for line in text.splitlines()
                 if line.startswith("Model name")), None)


def environment() -> dict[str, str]:
    """The environment of the subprocesses: this checkout first on the path."""
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + path if path else "")}


def timed(command: list[str], **kwargs: Any) -> tuple[float, subprocess.CompletedProcess]:
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=environment(),
                          **kwargs)
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command[:4])} ...: exit {done.returncode}\n"
                         f"{done.stderr[-3000:]}")
    return seconds, done


def part(label: str, trials: int, measure) -> dict[str, Any]:
    """Run ``measure()`` (returns wall seconds and extras), with the load before and after."""
    load_before = os.getloadavg()[0]
    print(f"{label}: {trials} trials ...", flush=True)
    seconds, extra = measure()
    load_after = os.getloadavg()[0]
    result = {"trials": trials, "wall_s": seconds, "trials_per_minute": trials / seconds * 60,
              "load_average_1min": [load_before, load_after], **extra}
    cpu = extra.get("trial_cpu_seconds")
    if cpu:
        result["trial_cpu_seconds_median"] = sorted(cpu)[len(cpu) // 2]
    print(f"    {seconds:.1f} s, {result['trials_per_minute']:.1f} trials/min (load "
          f"{load_before:.1f} → {load_after:.1f})"
          + (f"; CPU per trial, median {result['trial_cpu_seconds_median']:.2f} s, first "
             f"{cpu[0]:.2f} s" if cpu else ""), flush=True)
    return result


def write_trials(workdir: Path, count: int) -> tuple[Path, list[dict[str, Path]]]:
    """``count`` copies of the built-in trial's files and their manifest."""
    from staticdyn.io.trials import load_trial

    trial = load_trial(TRIAL)
    first = trial.write_opensim_files(workdir / "trial_00")
    copies = [first]
    for k in range(1, count):
        folder = workdir / f"trial_{k:02d}"
        shutil.copytree(workdir / "trial_00", folder)
        copies.append({key: folder / path.name for key, path in first.items()})
    rows = [f"walk_{k:02d},{MODEL},{files['coordinates'].relative_to(workdir)},"
            f"{files['external_loads'].relative_to(workdir)},"
            f"{files['actuators'].relative_to(workdir)},{START},{END},{LOWPASS},static,"
            for k, files in enumerate(copies)]
    manifest = workdir / "trials.csv"
    manifest.write_text("\n".join([HEADER, *rows]) + "\n")
    return manifest, copies


def static_arguments(files: dict[str, Path], out: Path) -> list[str]:
    return ["static", "--model", MODEL, "--coordinates", str(files["coordinates"]), "--loads",
            str(files["external_loads"]), "--reserves", str(files["actuators"]), "--start",
            str(START), "--end", str(END), "--lowpass", str(LOWPASS), "--contact", "--out",
            str(out)]


SERIAL_LOOP = """
import json, sys, time
from staticdyn import cli
runs = json.loads(sys.argv[1])
seconds, cpu = [], []
for arguments in runs:
    started, cpu_started = time.perf_counter(), time.process_time()
    assert cli.main(arguments) == 0
    seconds.append(time.perf_counter() - started)
    cpu.append(time.process_time() - cpu_started)
print(json.dumps([seconds, cpu]))
"""


def measure_batch(manifest: Path, out: Path):
    def measure():
        seconds, _ = timed([sys.executable, "-m", "staticdyn.cli", "batch", "--manifest",
                            str(manifest), "--out", str(out), "--workers", "2", "--quiet"])
        records = [json.loads(path.read_text()) for path in sorted(out.glob("*/" + RECORD))]
        return seconds, {"trial_seconds": [r["seconds"] for r in records],
                         "trial_cpu_seconds": [r["cpu_seconds"] for r in records],
                         "failed": sum(r["status"] != "ok" for r in records)}
    return measure


def measure_serial_loop(copies: list[dict[str, Path]], out: Path):
    def measure():
        runs = [static_arguments(files, out / f"walk_{k:02d}") for k, files in enumerate(copies)]
        seconds, done = timed([sys.executable, "-c", SERIAL_LOOP, json.dumps(runs)])
        each, cpu = json.loads(done.stdout.strip().splitlines()[-1])
        return seconds, {"trial_seconds": each, "trial_cpu_seconds": cpu}
    return measure


def measure_serial_processes(copies: list[dict[str, Path]], out: Path):
    def measure():
        each = []
        for k, files in enumerate(copies):
            seconds, _ = timed([sys.executable, "-m", "staticdyn.cli",
                                *static_arguments(files, out / f"walk_{k:02d}")])
            each.append(seconds)
        return sum(each), {"trial_seconds": each}
    return measure


def measure_opensim(copies: list[dict[str, Path]], workdir: Path):
    from opensim_reference import run_opensim

    from staticdyn.model.builtin import load_model
    from staticdyn.model.osim import write_osim

    model = write_osim(load_model(MODEL), workdir / f"{MODEL}.osim")

    def measure():
        process, tool = [], []
        for k, files in enumerate(copies):
            task = {"task": "static_optimization", "model": model,
                    "coordinates_mot": files["coordinates"],
                    "external_loads_xml": files["external_loads"],
                    "actuators_xml": files["actuators"], "lowpass": LOWPASS, "start": START,
                    "end": END, "use_muscle_physiology": True, **OPENSIM_SETTINGS}
            started = time.perf_counter()
            result = run_opensim(task, workdir / "opensim" / f"walk_{k:02d}")
            process.append(time.perf_counter() - started)
            tool.append(float(result["wall_time_s"]))
        return sum(process), {"trial_seconds": process, "tool_run_seconds": tool,
                              "tool_run_trials_per_minute": len(tool) / sum(tool) * 60,
                              "opensim_version": result.get("opensim_version")}
    return measure


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--opensim-trials", type=int, default=None,
                        help="OpenSim runs (default: --trials)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--workdir", type=Path, default=None,
                        help="keep the trials and outputs here (default: a temporary folder)")
    args = parser.parse_args()
    opensim_trials = args.trials if args.opensim_trials is None else args.opensim_trials
    with tempfile.TemporaryDirectory(prefix="staticdyn-batch-bench-") as temporary:
        workdir = args.workdir or Path(temporary)
        manifest, copies = write_trials(workdir, args.trials)
        report: dict[str, Any] = {
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "machine": {"cpu": cpu_model(), "cpu_count": os.cpu_count(),
                        "platform": platform.platform(), "python": platform.python_version()},
            "problem": {"model": MODEL, "trial": TRIAL, "start": START, "end": END,
                        "lowpass": LOWPASS, "muscles": "flv", "frames": 67},
        }
        report["batch"] = part("staticdyn batch, 2-worker LocalCluster", args.trials,
                               measure_batch(manifest, workdir / "batch"))
        report["serial_one_process"] = part(
            "staticdyn static, serial loop in one process", args.trials,
            measure_serial_loop(copies, workdir / "serial"))
        report["serial_processes"] = part(
            "staticdyn static, one process per trial", args.trials,
            measure_serial_processes(copies, workdir / "processes"))
        if opensim_trials:
            report["opensim"] = part("OpenSim Static Optimization, one process per trial",
                                     opensim_trials,
                                     measure_opensim(copies[:opensim_trials], workdir))
            print(f"    tool.run() alone: "
                  f"{report['opensim']['tool_run_trials_per_minute']:.1f} trials/min")
    batch = report["batch"]["trials_per_minute"]
    report["speedups"] = {name: batch / report[name]["trials_per_minute"]
                          for name in ("serial_one_process", "serial_processes", "opensim")
                          if name in report}
    if "opensim" in report:
        report["speedups"]["opensim_tool_run"] = (
            batch / report["opensim"]["tool_run_trials_per_minute"])
    print("batch throughput ÷ " + ", ".join(f"{k} {v:.2f}×" for k, v in
                                              report["speedups"].items()))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
