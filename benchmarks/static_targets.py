"""The speed targets of issue 19 item 2, measured by ``static_vs_opensim.py`` in the same run as
OpenSim (this module holds that part; ``static_vs_opensim.py`` calls it).

1. **10 000 frames end to end** (flv, daqp; the 67-frame trial tiled): ≤ 2 s.
2. **The 67-frame built-in trial, whole warm call** (``static_optimization``, the model's
   functions built) vs OpenSim's Static Optimization ``tool.run()``: ≥ 300×. The warm call
   is repeated ``--warm-repeat`` times (default 30) and its spread reported.
3. **The ``staticdyn static`` CLI process** (a fresh Python process, the cache warm) vs a Python
   process that imports OpenSim, loads the model and the setup and runs its AnalyzeTool (the
   worker of ``tests/opensim_worker.py``): faster. Both are timed as whole processes, from
   start to exit, on the same files (the ``.osim`` OpenSim reads, the same coordinates,
   ground reactions and actuators), ``--repeat`` times.

The run uses its own function cache (``<workdir>/staticdyn_cache``, through
``STATICDYN_CACHE_DIR``; ``--cache-dir`` to choose one), filled first by a process that
builds and compiles everything (``STATICDYN_COMPILE=wait``); that first, cold-cache call is
timed too. The load average is recorded at each step: on a shared machine the seconds move
with it, the ratios less.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

#: The targets: (name, what, limit, direction).
TARGETS = {
    "end_to_end_10000_s": ("10 000 frames end to end (flv, daqp)", 2.0, "<="),
    "warm_call_speedup": ("67-frame warm call vs OpenSim tool.run()", 300.0, ">="),
    "cli_process_speedup": ("staticdyn static process vs OpenSim AnalyzeTool process", 1.0,
                            ">"),
}


def spread(samples: list[float]) -> dict[str, Any]:
    """Minimum, median, 90th percentile, maximum and count of ``samples``."""
    ordered = sorted(samples)
    if not ordered:
        return {"n": 0}
    p90 = ordered[min(len(ordered) - 1, int(round(0.9 * (len(ordered) - 1))))]
    return {"n": len(ordered), "min": ordered[0], "median": float(statistics.median(ordered)),
            "p90": p90, "max": ordered[-1]}


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages."""
    return [round(value, 2) for value in os.getloadavg()]


def cpu_model() -> str | None:
    """``lscpu``'s model name."""
    try:
        text = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    for line in text.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return None


def children_cpu_s() -> float:
    """User + system CPU seconds of this process's finished children (``getrusage``)."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def use_cache(folder: Path) -> Path:
    """Point this process and its subprocesses at the function cache ``folder``."""
    folder = folder.resolve()
    os.environ["STATICDYN_CACHE_DIR"] = str(folder)
    os.environ.pop("STATICDYN_CACHE", None)
    return folder


def cli_command(files: dict[str, Path], out: Path, problem: dict[str, Any]) -> list[str]:
    """``staticdyn static`` on the benchmark files (the console script's ``main``, run with
    this interpreter so that it is this checkout's staticdyn)."""
    return [sys.executable, "-m", "staticdyn.cli", "static", "--model", str(files["model"]),
            "--coordinates", str(files["coordinates"]), "--loads", str(files["external_loads"]),
            "--reserves", str(files["actuators"]), "--lowpass", f"{problem['lowpass']:g}",
            "--start", f"{problem['start']:g}", "--end", f"{problem['end']:g}",
            "--muscles", "flv", "--out", str(out)]


def time_process(command: list[str], environment: dict[str, str] | None = None,
                 cpu: list[float] | None = None) -> float:
    """Wall time (s) of ``command`` as a whole process (its CPU seconds appended to ``cpu``);
    fails loudly on a non-zero exit."""
    cpu_started = children_cpu_s()
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=environment)
    seconds = time.perf_counter() - started
    if cpu is not None:
        cpu.append(children_cpu_s() - cpu_started)
    if done.returncode != 0:
        raise RuntimeError(f"{command[:4]} failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return seconds


def warm_the_cache(script: Path, files: dict[str, Path], problem: dict[str, Any],
                   workdir: Path) -> dict[str, Any]:
    """Fill the cache: a fresh process builds and compiles the functions of the built-in model
    (``--warm-probe``: the first call timed), then one CLI run does it for the ``.osim`` the
    CLI is timed on. Both wait for the compiler (``STATICDYN_COMPILE=wait``)."""
    environment = {**os.environ, "STATICDYN_COMPILE": "wait"}
    started = time.perf_counter()
    done = subprocess.run([sys.executable, str(script), "--warm-probe"], capture_output=True,
                          text=True, env=environment)
    if done.returncode != 0:
        raise RuntimeError(f"warm probe failed:\n{done.stderr[-3000:]}")
    import json

    probe = json.loads(done.stdout.strip().splitlines()[-1])
    probe["process_s"] = time.perf_counter() - started
    cli_s = time_process(cli_command(files, workdir / "cli_warmup", problem), environment)
    return {"probe": probe, "cli_first_run_s": cli_s, "load_average": load_average()}


def probe_warm_cache(load_inputs, run_static) -> dict[str, Any]:
    """In a fresh process with an empty cache: the first flv and ideal calls (building the
    functions, saving them, compiling them) and a second call."""
    model, trial = load_inputs()
    result: dict[str, Any] = {}
    for muscles in ("flv", "ideal"):
        started = time.perf_counter()
        run_static(model, trial, muscles, "daqp")
        first = time.perf_counter() - started
        started = time.perf_counter()
        run_static(model, trial, muscles, "daqp")
        result[muscles] = {"first_call_s": first, "second_call_s": time.perf_counter() - started}
    return result


def warm_call_samples(model, trial, run_static, count: int) -> dict[str, Any]:
    """The whole 67-frame ``static_optimization`` call (flv, daqp) ``count`` times, after an
    untimed one."""
    run_static(model, trial, "flv", "daqp")
    before = load_average()
    samples, solve, cpu = [], [], []
    for _ in range(count):
        cpu_started = time.process_time()
        started = time.perf_counter()
        solution = run_static(model, trial, "flv", "daqp")
        samples.append(time.perf_counter() - started)
        cpu.append(time.process_time() - cpu_started)
        solve.append(float(solution.solve_seconds))
    return {"samples_s": samples, **{f"{k}_s": v for k, v in spread(samples).items()
                                     if k != "n"},
            "cpu_samples_s": cpu, "cpu_median_s": float(statistics.median(cpu)),
            "n": count, "qp_solve_s_median": float(statistics.median(solve)),
            "load_average_before": before, "load_average_after": load_average()}


def cli_process_samples(files: dict[str, Path], problem: dict[str, Any], workdir: Path,
                        repeat: int) -> dict[str, Any]:
    """``staticdyn static`` as a whole process, ``repeat`` times (cache warm)."""
    before = load_average()
    cpu: list[float] = []
    samples = [time_process(cli_command(files, workdir / f"cli_run{k + 1}", problem), cpu=cpu)
               for k in range(repeat)]
    return {"samples_s": samples, **{f"{k}_s": v for k, v in spread(samples).items()
                                     if k != "n"},
            "cpu_samples_s": cpu, "cpu_median_s": float(statistics.median(cpu)),
            "command": " ".join(cli_command(files, workdir / "cli_runN", problem)[1:]),
            "load_average_before": before, "load_average_after": load_average()}


def targets(report: dict[str, Any]) -> dict[str, Any]:
    """The three targets from a report: value, limit, met; with the spread behind them."""
    opensim = report["opensim"]["flv"]
    tool = spread(opensim["wall_time_s"])
    opensim_process = spread(opensim["subprocess_total_s"])
    warm = report["warm_call"]
    cli = report["cli_process"]
    out: dict[str, Any] = {}
    e2e = report.get("scaling", {}).get("end_to_end")
    if e2e:
        totals = [run["total_s"] for run in e2e["runs"]]
        out["end_to_end_10000_s"] = {"value": float(statistics.median(totals)),
                                     "spread": spread(totals),
                                     "cpu_s_median": float(statistics.median(
                                         [run["total_cpu_s"] for run in e2e["runs"]])),
                                     "frames": report["scaling"]["frames"]}
    out["warm_call_speedup"] = {
        "value": tool["median"] / warm["median_s"],
        "cpu_ratio": float(statistics.median(opensim["cpu_time_s"])) / warm["cpu_median_s"],
        "conservative": tool["min"] / warm["p90_s"],
        "opensim_tool_run_s": tool, "warm_call_s": {k: warm[f"{k}_s"] for k in
                                                   ("min", "median", "p90", "max")}}
    out["cli_process_speedup"] = {
        "value": opensim_process["median"] / cli["median_s"],
        "cpu_ratio": float(statistics.median(opensim["subprocess_cpu_s"])) / cli["cpu_median_s"],
        "conservative": opensim_process["min"] / cli["max_s"],
        "opensim_process_s": opensim_process, "cli_process_s": {k: cli[f"{k}_s"] for k in
                                                                ("min", "median", "max")}}
    for name, entry in out.items():
        _, limit, direction = TARGETS[name]
        value = entry["value"]
        entry["limit"] = limit
        entry["met"] = bool(value <= limit if direction == "<=" else
                            value >= limit if direction == ">=" else value > limit)
    return out


def print_targets(report: dict[str, Any]) -> None:
    """The targets table."""
    found = report["targets"]
    machine = report["machine"]
    print()
    print(f"Targets (issue 19, item 2); {machine.get('cpu_model')}, {machine['cpu_count']} CPUs, "
          f"load average {machine['load_average_start'][0]:.1f} at start, "
          f"{machine['load_average_end'][0]:.1f} at end")
    if "end_to_end_10000_s" in found:
        e = found["end_to_end_10000_s"]
        s = e["spread"]
        print(f"  {e['frames']} frames end to end: median {e['value']:.2f} s (min {s['min']:.2f}, "
              f"max {s['max']:.2f}, {s['n']} runs; CPU {e['cpu_s_median']:.2f} s); target <= 2 s: "
              f"{'met' if e['met'] else 'NOT met'}")
    e = found["warm_call_speedup"]
    w, t = e["warm_call_s"], e["opensim_tool_run_s"]
    print(f"  67-frame warm call: median {1e3 * w['median']:.1f} ms (min {1e3 * w['min']:.1f}, "
          f"p90 {1e3 * w['p90']:.1f}, max {1e3 * w['max']:.1f}; "
          f"{report['warm_call']['n']} runs; CPU "
          f"{1e3 * report['warm_call']['cpu_median_s']:.1f} ms) vs OpenSim tool.run() median "
          f"{t['median']:.2f} s "
          f"(min {t['min']:.2f}, max {t['max']:.2f}): {e['value']:.0f}x (OpenSim fastest / "
          f"staticdyn p90: {e['conservative']:.0f}x; CPU seconds {e['cpu_ratio']:.0f}x); "
          f"target >= 300x: "
          f"{'met' if e['met'] else 'NOT met'}")
    e = found["cli_process_speedup"]
    c, o = e["cli_process_s"], e["opensim_process_s"]
    print(f"  staticdyn static process (cache warm): median {c['median']:.2f} s (min "
          f"{c['min']:.2f}, max {c['max']:.2f}) vs OpenSim process median {o['median']:.2f} s "
          f"(min {o['min']:.2f}, max {o['max']:.2f}): {e['value']:.1f}x (OpenSim fastest / "
          f"staticdyn slowest: {e['conservative']:.1f}x; CPU seconds {e['cpu_ratio']:.1f}x); "
          f"target > 1x: "
          f"{'met' if e['met'] else 'NOT met'}")
    warm = report["cache_warmup"]
    print(f"  (cold cache, once per model: first call {warm['probe']['flv']['first_call_s']:.1f} s "
          f"building, saving and compiling the functions; the CLI's first run on the .osim "
          f"{warm['cli_first_run_s']:.1f} s)")
