"""``staticdyn batch``: the command line of :func:`staticdyn.batch`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_batch_parser(commands) -> None:
    """Register ``batch`` on the ``staticdyn`` subcommands."""
    p = commands.add_parser(
        "batch", help="many trials from a CSV manifest, on Dask (a local cluster or a "
                      "scheduler)",
        description="Run a manifest of trials (CSV, a row per trial: trial, model, "
                    "coordinates, loads, reserves, start, end, lowpass, analysis, muscles; "
                    "analysis static, dynamic-inverse or report; empty cells take the "
                    "single-trial defaults; relative paths from the manifest's folder) on "
                    "dask.distributed. Trial T writes DIR/T/ as the single-trial command "
                    "would (static and dynamic-inverse with --contact), and "
                    "DIR/T/batch_trial.json; DIR/batch_summary.csv (trial, status, error, "
                    "seconds) and DIR/batch_results.csv (peak contact in BW, max moment "
                    "residual, infeasible frames, solve seconds). Run again, it skips the "
                    "trials already done with the same inputs. Exit 0 when every trial "
                    "succeeded, 1 when one failed, 2 for a bad manifest (nothing written).")
    p.add_argument("--manifest", required=True, type=Path, help="the trials, a CSV file")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.add_argument("--scheduler", default="local",
                   help="local (default: a LocalCluster on this machine) or the address of a "
                        "running Dask scheduler, tcp://HOST:PORT (its workers need staticdyn "
                        "and the files' paths)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes of the local cluster (default: one per CPU, at "
                        "most one per trial)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(run=command_batch)


def command_batch(args: argparse.Namespace) -> int:
    """Run the batch; exit 0 when every trial succeeded, 1 when any failed."""
    from staticdyn.batches.run import RESULTS_FILE, SUMMARY_FILE, batch

    result = batch(args.manifest, args.out, scheduler=args.scheduler, workers=args.workers,
                   progress=not args.quiet)
    failed = result.failed
    total = len(result.summary)
    skipped = f", {len(result.skipped)} skipped (already done)" if result.skipped else ""
    print(f"batch: {total - len(failed)} of {total} trials ok{skipped}; wrote "
          f"{result.out / SUMMARY_FILE}, {result.out / RESULTS_FILE}")
    for trial in failed:
        row = result.summary.set_index("trial").loc[trial]
        print(f"staticdyn batch: error: trial {trial} failed: {row['error']}", file=sys.stderr)
    return 0 if not failed else 1


__all__ = ["add_batch_parser", "command_batch"]
