"""Run OpenSim 4.6 reference computations in a subprocess and read their results.

``opensim`` and ``casadi`` cannot be imported in one Python process, so tests and benchmarks
never import ``opensim``: they describe a computation as a task dict, and
:func:`run_opensim` runs ``tests/opensim_worker.py`` (which imports only opensim and numpy) on
it with the same interpreter, exchanging files. See the worker's docstring for the tasks, their
parameters and outputs.

Example::

    result = run_opensim({"task": "model_info", "model": "data/model.osim"}, tmp_path)
    result["info"]["total_mass"]
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

WORKER = Path(__file__).resolve().with_name("opensim_worker.py")

#: Task keys holding file paths; relative ones are resolved against the caller's directory.
PATH_KEYS = (
    "model",
    "coordinates_sto",
    "speeds_sto",
    "q_sto",
    "qdot_sto",
    "qddot_sto",
    "coordinates_mot",
    "external_loads_xml",
    "actuators_xml",
    "forces_sto",
    "output_dir",
)


class OpenSimWorkerError(RuntimeError):
    """The OpenSim worker failed, timed out or wrote no result."""


def opensim_available() -> bool:
    """Whether the ``opensim`` package is installed (checked without importing it)."""
    return importlib.util.find_spec("opensim") is not None


#: Set to 1 (``make test``, hence CI) to make a missing OpenSim fail the tests that need it
#: instead of skipping them.
REQUIRE_OPENSIM = "STATICDYN_REQUIRE_OPENSIM"


def opensim_required() -> bool:
    """Whether :data:`REQUIRE_OPENSIM` is set (to anything but empty or ``0``)."""
    return os.environ.get(REQUIRE_OPENSIM, "") not in ("", "0")


def skip_without_opensim(reason: str = "opensim is not installed") -> None:
    """Skip the calling test or fixture when OpenSim is missing, or fail it when
    :data:`REQUIRE_OPENSIM` is set. Tests marked ``@pytest.mark.opensim`` get this from
    ``conftest.py``; fixtures and tests that need OpenSim for part of their work call it."""
    if opensim_available():
        return
    import pytest

    if opensim_required():
        pytest.fail(f"{reason}, and {REQUIRE_OPENSIM}=1 requires it (make test, CI); install "
                    "the test extras (opensim 4.6) or unset it to skip", pytrace=False)
    pytest.skip(reason)


def _tail(text: str, limit: int = 4000) -> str:
    return text if len(text) <= limit else "...\n" + text[-limit:]


def run_opensim_script(script: Path, task: dict[str, Any], directory: Path,
                       timeout: float = 300) -> dict[str, Any]:
    """Run an OpenSim-only helper ``script TASK.json RESULT.json`` in a subprocess (opensim and
    casadi cannot share a process) and return the result it wrote; fail with its stderr."""
    (directory / "task.json").write_text(json.dumps(task))
    completed = subprocess.run(
        [sys.executable, str(script), str(directory / "task.json"),
         str(directory / "result.json")], capture_output=True, text=True, timeout=timeout)
    assert completed.returncode == 0, completed.stderr[-4000:]
    return json.loads((directory / "result.json").read_text())


def compliant_states_task(model, model_path: Path, states: dict[str, np.ndarray]
                          ) -> dict[str, Any]:
    """The task of tests/opensim_compliant_tendon.py: the model file and, per state, q, q̇,
    activations, normalized tendon forces and their derivatives by name (``states``: arrays
    (n_states, n) under ``q``, ``qd``, ``activation``, ``tendon_force``,
    ``tendon_force_derivative``)."""
    def by_name(names, values):
        return dict(zip(names, map(float, values), strict=True))

    coordinates, muscles = model.coordinate_names, model.muscle_names
    return {"model": str(model_path), "states": [
        {"q": by_name(coordinates, states["q"][i]), "qd": by_name(coordinates, states["qd"][i]),
         "activation": by_name(muscles, states["activation"][i]),
         "normalized_tendon_force": by_name(muscles, states["tendon_force"][i]),
         "normalized_tendon_force_derivative": by_name(muscles,
                                                       states["tendon_force_derivative"][i])}
        for i in range(len(states["q"]))]}


def run_opensim(task: dict[str, Any], workdir: Path, timeout: float = 600) -> dict[str, Any]:
    """Run one OpenSim task in a subprocess and return its result.

    Parameters
    ----------
    task : dict
        ``{"task": name, ...parameters}``; path values may be ``str`` or ``Path``.
    workdir : Path
        Directory for the task file, the outputs (unless ``task["output_dir"]`` is given), the
        worker's captured stdout/stderr and ``opensim.log``. Created if missing.
    timeout : float
        Seconds before the worker is killed.

    Returns
    -------
    dict
        The worker's result: ``task``, ``opensim_version``, ``wall_time_s``, ``load_time_s``,
        ``outputs`` (name → absolute path) and task-specific entries.

    Raises
    ------
    OpenSimWorkerError
        If the worker exits non-zero, times out or writes no result; the message holds the
        worker's error and the tail of its stderr.
    """
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    name = task.get("task")
    if not name:
        raise ValueError("task dict needs a 'task' key")
    spec: dict[str, Any] = {}
    for key, value in task.items():
        if key in PATH_KEYS and value is not None:
            value = str(Path(value).resolve())
        elif isinstance(value, Path):
            value = str(value)
        spec[key] = value
    spec.setdefault("output_dir", str(workdir))
    task_file = workdir / f"{name}_task.json"
    result_file = workdir / f"{name}_result.json"
    spec["result_file"] = str(result_file)
    task_file.write_text(json.dumps(spec, indent=1))
    result_file.unlink(missing_ok=True)
    command = [sys.executable, str(WORKER), str(task_file)]
    try:
        done = subprocess.run(
            command, cwd=workdir, capture_output=True, text=True, timeout=timeout, check=False
        )
    except subprocess.TimeoutExpired as error:
        stderr = error.stderr.decode() if isinstance(error.stderr, bytes) else error.stderr or ""
        raise OpenSimWorkerError(
            f"OpenSim task {name!r} timed out after {timeout} s ({task_file}).\n"
            f"stderr:\n{_tail(stderr)}"
        ) from error
    (workdir / f"{name}_stdout.txt").write_text(done.stdout)
    (workdir / f"{name}_stderr.txt").write_text(done.stderr)
    result = json.loads(result_file.read_text()) if result_file.exists() else None
    if done.returncode != 0 or result is None or "error" in result:
        message = result.get("error") if result else "no result file written"
        raise OpenSimWorkerError(
            f"OpenSim task {name!r} failed (exit {done.returncode}): {message}\n"
            f"task: {task_file}\nstderr:\n{_tail(done.stderr)}"
        )
    return result


def read_sto(path: str | Path) -> pd.DataFrame:
    """Read an OpenSim Storage file (.sto/.mot) into a DataFrame.

    Returns
    -------
    DataFrame
        One row per frame; columns as in the file, ``time`` first. ``df.attrs`` holds
        ``name`` (first header line), ``in_degrees`` (bool) and ``header`` (the header lines).
        Values are as in the file (no degree conversion).
    """
    lines = Path(path).read_text().splitlines()
    end = next((i for i, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
    if end is None:
        raise ValueError(f"{path}: no 'endheader' line; not an OpenSim Storage file")
    header = lines[:end]
    start = end + 1
    while start < len(lines) and not lines[start].strip():
        start += 1
    labels = [label.strip() for label in lines[start].split("\t")]
    rows = [line.split() for line in lines[start + 1 :] if line.strip()]
    data = np.array(rows, dtype=float).reshape(len(rows), -1)
    if data.shape[1] != len(labels):
        raise ValueError(f"{path}: {len(labels)} labels but {data.shape[1]} numbers per row")
    frame = pd.DataFrame(data, columns=labels)
    flags = [h.replace(" ", "").lower() for h in header]
    frame.attrs["name"] = header[0].strip() if header else ""
    frame.attrs["in_degrees"] = "indegrees=yes" in flags
    frame.attrs["header"] = header
    return frame


def write_sto(
    path: str | Path,
    time: np.ndarray,
    columns: dict[str, np.ndarray] | pd.DataFrame,
    name: str = "Coordinates",
    in_degrees: bool = False,
) -> Path:
    """Write an OpenSim Storage file that the worker (and OpenSim's tools) can read.

    Parameters
    ----------
    path : str or Path
    time : (n_frames,) s
    columns : mapping of label → (n_frames,) values, or a DataFrame (its ``time`` column, if
        any, is skipped)
    name : str
        First header line.
    in_degrees : bool
        Written as ``inDegrees=yes|no``; the worker then converts rotational columns.
    """
    path = Path(path)
    time = np.asarray(time, dtype=float).ravel()
    items = [(k, np.asarray(v, dtype=float).ravel()) for k, v in dict(columns).items()]
    items = [(k, v) for k, v in items if k != "time"]
    for label, values in items:
        if values.shape != time.shape:
            raise ValueError(f"column {label!r} has {values.size} values for {time.size} times")
    out = [
        name,
        "version=1",
        f"nRows={time.size}",
        f"nColumns={len(items) + 1}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
        "endheader",
        "\t".join(["time", *(k for k, _ in items)]),
    ]
    for k in range(time.size):
        out.append("\t".join(repr(float(x)) for x in (time[k], *(v[k] for _, v in items))))
    path.write_text("\n".join(out) + "\n")
    return path


def read_npz(path: str | Path) -> dict[str, np.ndarray]:
    """Load a worker ``.npz`` output into a plain dict of arrays."""
    with np.load(Path(path), allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def read_moment_arms(result: dict[str, Any]) -> dict[str, pd.DataFrame]:
    """Moment-arm tables of a ``muscle_paths`` result (``moment_arm_<coord>`` outputs) or a
    ``muscle_analysis`` result (``MomentArm_<coord>`` outputs), keyed by coordinate name."""
    tables = {}
    for key, path in result["outputs"].items():
        for prefix in ("moment_arm_", "MomentArm_"):
            if key.startswith(prefix):
                tables[key[len(prefix) :]] = read_sto(path)
    return tables
