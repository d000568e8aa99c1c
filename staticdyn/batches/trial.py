"""One batch trial on a worker: the single-trial command run into the trial's folder, atomically.

:func:`run_trial` parses the trial's arguments with ``staticdyn``'s own parser and runs the
command as ``staticdyn`` does (:func:`staticdyn.cli.run_command`), into a staged directory that
replaces ``DIR/T`` when done (:func:`staticdyn.atomic.staged_directory`), so ``DIR/T`` holds
exactly what the command writes, plus :data:`RECORD` (what ran, its digest, status, one-line
error, seconds, the command's printed lines and the trial's key numbers). A trial that fails
(an unreadable file, an infeasible frame, IPOPT not converging) returns its record with status
``failed``; only a dead worker loses one.

Models are loaded once per worker process and kept (:func:`worker_model`): a model's CasADi
functions are built on its first trial in that process and reused by the next ones. Trials in
one worker process run one at a time (:data:`_ONE_AT_A_TIME`): the commands print to the
process's standard streams, which a trial captures, and share the cached model's functions.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import socket
import threading
import time as wallclock
import traceback
from collections import OrderedDict
from pathlib import Path
from typing import Any

from staticdyn.batches.manifest import TrialSpec

#: The record a batch keeps in each trial folder.
RECORD = "batch_trial.json"
#: Model files kept loaded per worker process (each with its built CasADi functions).
MODELS_KEPT = 4

_ONE_AT_A_TIME = threading.Lock()
_MODELS: OrderedDict[tuple[str, int, int], Any] = OrderedDict()


def worker_model(name_or_path: str) -> Any:
    """The model of ``--model``, loaded once in this process: built-in models are shared by
    :func:`staticdyn.model.builtin.load_model`; a model file is kept by its resolved path, time
    and size (the last :data:`MODELS_KEPT`)."""
    from staticdyn.model.builtin import load_model

    path = Path(name_or_path)
    if not path.is_file():
        return load_model(name_or_path)
    status = path.stat()
    key = (str(path.resolve()), status.st_mtime_ns, status.st_size)
    if key not in _MODELS:
        _MODELS[key] = load_model(path)
        while len(_MODELS) > MODELS_KEPT:
            _MODELS.popitem(last=False)
    _MODELS.move_to_end(key)
    return _MODELS[key]


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _error_line(log: str, code: int) -> str:
    """The command's own error line (``staticdyn static: error: ...`` without the prefix), else
    its last printed line, with the exit code."""
    lines = [line for line in log.splitlines() if line.strip()]
    errors = [line.split(": error: ", 1)[1] for line in lines if ": error: " in line]
    if errors:
        return _one_line(errors[-1])
    return f"exit {code}" + (f": {_one_line(lines[-1])}" if lines else "")


def key_numbers(directory: Path, analysis: str) -> list[dict[str, Any]]:
    """The trial's numbers for ``batch_results.csv``, a row per solution written in
    ``directory`` (``static`` or ``dynamic-inverse``; a report's ``dynamic``, ``static_ideal``
    and ``static_flv``): peak contact (BW) per joint, max moment residual (N m), infeasible
    frames (static solutions), solve seconds."""
    folders = ({"dynamic": "dynamic", "static_ideal": "static_ideal",
                "static_flv": "static_flv"} if analysis == "report" else {analysis: "."})
    rows = []
    for label, folder in folders.items():
        path = directory / folder / "summary.json"
        if not path.is_file():
            continue
        summary = json.loads(path.read_text(encoding="utf-8"))
        row: dict[str, Any] = {"solution": label, "success": summary.get("success")}
        for joint, peak in summary.get("contact_peak_bw", {}).items():
            row[f"{joint}_contact_peak_bw"] = peak
        infeasible = summary.get("infeasible_frames")
        row.update(max_moment_residual=summary.get("max_moment_residual"),
                   infeasible_frames=None if infeasible is None else len(infeasible),
                   solve_seconds=summary.get("solve_seconds"))
        rows.append(row)
    return rows


def _run_command(argv: list[str], log: io.StringIO) -> tuple[int | None, str | None]:
    """(exit code, one-line error or None) of ``staticdyn ARGV`` with its model from
    :func:`worker_model`; the command's printed lines go to ``log``."""
    from staticdyn.cli import build_parser, run_command

    with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as refused:  # checked with the manifest; a worker of another version
            code = refused.code if isinstance(refused.code, int) else 2
            return code, _error_line(log.getvalue(), code)
        with contextlib.suppress(Exception):  # else the command loads it and says what is wrong
            args.model = worker_model(args.model)
        code = run_command(args)
    return code, (None if code == 0 else _error_line(log.getvalue(), code))


def run_trial(spec: TrialSpec, out: str | Path) -> dict[str, Any]:
    """Run ``spec``'s command into ``out/<trial>`` (replaced atomically) and return its record.

    Parameters
    ----------
    spec : the trial (:class:`~staticdyn.batches.manifest.TrialSpec`).
    out : the batch's output directory.

    Returns
    -------
    dict
        ``trial``, ``digest``, ``status`` (``ok`` or ``failed``), ``error`` (one line or None),
        ``exit_code``, ``seconds`` (wall), ``cpu_seconds`` (of the worker process),
        ``command`` (the equivalent single-trial command line),
        ``files`` (written, relative), ``results`` (:func:`key_numbers`), ``log`` (the
        command's lines), ``worker``, ``finished`` (Unix time); also written as :data:`RECORD`
        in the trial folder.
    """
    from staticdyn.atomic import atomic_write_json, staged_directory

    final = Path(out) / spec.trial
    with _ONE_AT_A_TIME:
        started, cpu_started = wallclock.perf_counter(), wallclock.process_time()
        with staged_directory(final) as staging:
            log = io.StringIO()
            try:
                code, error = _run_command([*spec.argv, "--out", str(staging)], log)
            except Exception as failure:  # a bug, not bad input: the trial fails, others go on
                code, error = None, _one_line(f"{type(failure).__name__}: {failure}")
                log.write(traceback.format_exc())
            seconds = wallclock.perf_counter() - started
            cpu_seconds = wallclock.process_time() - cpu_started
            files = sorted(p.relative_to(staging).as_posix() for p in staging.rglob("*")
                           if p.is_file())
            record = {
                "trial": spec.trial, "analysis": spec.analysis, "manifest_line": spec.line,
                "digest": spec.digest, "status": "ok" if code == 0 else "failed",
                "error": error and error.replace(str(staging), str(final)),
                "exit_code": code, "seconds": seconds, "cpu_seconds": cpu_seconds,
                "command": spec.command_line(final), "files": files,
                "results": key_numbers(staging, spec.analysis),
                "log": log.getvalue().replace(str(staging), str(final)).splitlines(),
                "worker": f"{socket.gethostname()}:{os.getpid()}", "finished": wallclock.time(),
            }
            atomic_write_json(staging / RECORD, record)
    return record


def finished_record(out: Path, spec: TrialSpec) -> dict[str, Any] | None:
    """The record of a successful earlier run of ``spec`` in ``out`` (same digest, every file
    it wrote still there), else None (the trial runs again)."""
    path = out / spec.trial / RECORD
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("status") != "ok" \
            or record.get("digest") != spec.digest:
        return None
    if not all((out / spec.trial / name).is_file() for name in record.get("files", [])):
        return None
    return record


__all__ = ["RECORD", "finished_record", "key_numbers", "run_trial", "worker_model"]
