"""Many trials on ``dask.distributed``: :func:`batch`, behind ``staticdyn batch``.

The manifest is read and every row checked first (:func:`staticdyn.batches.manifest.
read_manifest`): a bad manifest raises before anything is written. Trials whose folder holds a
successful run with the row's digest are skipped (an interrupted batch resumes); the others
are submitted to a Dask cluster — a ``LocalCluster`` of single-threaded worker processes by
default, or a running scheduler by address — and run there by
:func:`staticdyn.batches.trial.run_trial`, each into its own folder, atomically. A failing trial
is recorded and the others go on. ``DIR/batch_summary.csv`` (``trial,status,error,seconds``) is
rewritten as trials finish, ``DIR/batch_results.csv`` (each solution's key numbers) at the end;
progress (trials done, failed, left, time left) goes through :class:`staticdyn.progress.Progress`.

Dask is imported here only when a batch runs: ``import staticdyn`` does not import it.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from staticdyn.batches.manifest import TrialSpec, read_manifest
from staticdyn.errors import DataError

SUMMARY_FILE = "batch_summary.csv"
RESULTS_FILE = "batch_results.csv"
SUMMARY_COLUMNS = ["trial", "status", "error", "seconds"]


@dataclass
class BatchResult:
    """What a batch did.

    Attributes
    ----------
    out : the output directory.
    summary : ``batch_summary.csv``: a row per trial (manifest order), ``trial``, ``status``
        (``ok`` / ``failed``), ``error`` (one line), ``seconds`` (the trial's run; of the
        earlier run for a skipped trial).
    results : ``batch_results.csv``: a row per solution written (``trial``, ``analysis``,
        ``solution``, ``success``, ``<joint>_contact_peak_bw``, ``max_moment_residual`` N m,
        ``infeasible_frames``, ``solve_seconds``).
    ran : trials run by this call; skipped : trials already done (same digest), not run again.
    """

    out: Path
    summary: pd.DataFrame
    results: pd.DataFrame
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)

    @property
    def success(self) -> bool:
        """Whether every trial succeeded."""
        return bool((self.summary["status"] == "ok").all())

    @property
    def failed(self) -> list[str]:
        """The trials that failed."""
        return self.summary.loc[self.summary["status"] != "ok", "trial"].tolist()


@contextlib.contextmanager
def dask_client(scheduler: Any = "local", workers: int | None = None,
                tasks: int = 1) -> Iterator[Any]:
    """A ``distributed.Client``: on a new ``LocalCluster`` of ``workers`` single-threaded
    processes (default: one per CPU, at most ``tasks``) for ``"local"`` or None, else on the
    running scheduler at the address ``scheduler`` (``tcp://HOST:PORT``) or the given client.
    A cluster made here is closed on exit."""
    import logging

    from distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        yield scheduler
        return
    if scheduler in (None, "local"):
        count = workers or max(1, min(os.cpu_count() or 1, tasks))
        with LocalCluster(n_workers=count, threads_per_worker=1, processes=True,
                          dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
                Client(cluster) as client:
            yield client
        return
    if workers is not None:
        raise DataError(f"--workers is for the local cluster; the scheduler at {scheduler} "
                        "has its own workers")
    try:
        client = Client(str(scheduler), timeout="20s")
    except (OSError, TimeoutError, ValueError) as error:
        raise DataError(f"cannot reach the Dask scheduler at {scheduler}: {error}") from None
    with client:
        yield client


def _remove_stale_staging(out: Path, specs: list[TrialSpec]) -> None:
    """Remove the staging folders an interrupted batch left (``.T.*``, ``..T.*``)."""
    for spec in specs:
        for pattern in (f".{spec.trial}.*", f"..{spec.trial}.*"):
            for stale in out.glob(pattern):
                if stale.is_dir():
                    shutil.rmtree(stale, ignore_errors=True)


def _write_tables(out: Path, specs: list[TrialSpec], records: dict[str, dict],
                  final: bool) -> tuple[pd.DataFrame, pd.DataFrame]:
    from staticdyn.atomic import atomic_path

    done = [spec for spec in specs if spec.trial in records]
    summary = pd.DataFrame([{key: records[s.trial].get(key) for key in SUMMARY_COLUMNS}
                            for s in done], columns=SUMMARY_COLUMNS)
    with atomic_path(out / SUMMARY_FILE) as temporary:
        summary.to_csv(temporary, index=False)
    rows = [{"trial": s.trial, "analysis": s.analysis, **row}
            for s in done for row in records[s.trial].get("results", [])]
    results = pd.DataFrame(rows, columns=None if rows else ["trial", "analysis", "solution"])
    if "infeasible_frames" in results:  # a count, empty for a dynamic solution
        results["infeasible_frames"] = results["infeasible_frames"].astype("Int64")
    if final:
        with atomic_path(out / RESULTS_FILE) as temporary:
            results.to_csv(temporary, index=False)
    return summary, results


def _lost(spec: TrialSpec, error: BaseException) -> dict[str, Any]:
    """The record of a trial whose task did not return (a worker died, the cluster went)."""
    return {"trial": spec.trial, "status": "failed", "seconds": None, "results": [],
            "error": " ".join(f"{type(error).__name__}: {error}".split())}


def batch(manifest: str | Path, out: str | Path, *, scheduler: Any = "local",
          workers: int | None = None, progress: bool = True) -> BatchResult:
    """Run every trial of ``manifest`` on Dask into ``out`` (module docstring).

    Parameters
    ----------
    manifest : the CSV manifest (:mod:`staticdyn.batches.manifest`).
    out : the output directory: ``out/<trial>/`` per trial (what the single-trial command
        writes, and ``batch_trial.json``), ``batch_summary.csv``, ``batch_results.csv``.
    scheduler : ``"local"`` (default: a ``LocalCluster``), a scheduler address
        (``tcp://HOST:PORT``) or a ``distributed.Client``.
    workers : worker processes of the local cluster (default: one per CPU, at most one per
        trial to run).
    progress : show trials done / failed / left and the time left on stderr.

    Returns
    -------
    BatchResult

    Raises
    ------
    ManifestError, FileNotFoundError
        A bad manifest, before anything is written.
    DataError
        ``out`` is a file, a scheduler that cannot be reached, ``workers`` with an address.
    """
    from staticdyn.batches.trial import finished_record, run_trial
    from staticdyn.progress import Progress

    specs = read_manifest(manifest)
    out = Path(out).expanduser().resolve()
    if out.exists() and not out.is_dir():
        raise DataError(f"--out {out}: exists and is not a directory")
    if workers is not None and workers < 1:
        raise DataError(f"--workers {workers}: must be at least 1")
    records: dict[str, dict] = {}
    for spec in specs:
        record = finished_record(out, spec)
        if record is not None:
            records[spec.trial] = record
    skipped = [spec.trial for spec in specs if spec.trial in records]
    pending = [spec for spec in specs if spec.trial not in records]
    with contextlib.ExitStack() as stack:  # the cluster closes after the tables are written
        # the scheduler reached (or the cluster started) before anything is written
        client = stack.enter_context(dask_client(scheduler, workers, len(pending))) \
            if pending else None
        out.mkdir(parents=True, exist_ok=True)
        _remove_stale_staging(out, specs)
        display = Progress("batch", total=len(pending), unit="trial",
                           stream=None if progress else io.StringIO())
        if skipped:
            print(f"[batch] {len(skipped)} of {len(specs)} trials already done with the same "
                  f"inputs, skipped", file=display.stream, flush=True)
        try:
            if client is not None:
                from distributed import as_completed

                futures = {client.submit(run_trial, spec, str(out), pure=False): spec
                           for spec in pending}
                failed = 0
                for future in as_completed(futures):
                    spec = futures[future]
                    try:
                        record = future.result()
                    except Exception as error:  # the task itself was lost
                        record = _lost(spec, error)
                    records[spec.trial] = record
                    failed += record["status"] != "ok"
                    done = display.count + 1
                    display.update(ok=done - failed, failed=failed, left=len(pending) - done)
                    _write_tables(out, specs, records, final=False)
        finally:
            summary, results = _write_tables(out, specs, records, final=True)
            display.close()
    return BatchResult(out=out, summary=summary, results=results,
                       ran=[spec.trial for spec in pending], skipped=skipped)


__all__ = ["BatchResult", "RESULTS_FILE", "SUMMARY_FILE", "batch", "dask_client"]
