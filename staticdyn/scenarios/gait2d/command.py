"""``staticdyn scenario gait2d --out DIR [--ground zmp|contact] [--mesh N]``: the CLI of the
predictive 2-D gait scenario (its parser and its run; :mod:`staticdyn.cli` only registers
them)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_gait2d_parser", "command_gait2d"]


def add_gait2d_parser(scenarios) -> None:
    """Add the ``gait2d`` subcommand to the ``scenario`` command's subparsers."""
    from staticdyn.scenarios.gait2d.spec import GROUNDS, Gait2DSpec

    default = Gait2DSpec()
    p = scenarios.add_parser(
        "gait2d", help="predictive 2-D gait step with muscle forces as design variables "
                       "(docs/scenarios/gait2d.md)")
    p.add_argument("--ground", choices=GROUNDS, default=default.ground,
                   help="the ground reaction: the seed's zero-moment point (default) or the "
                        "model's contact spheres")
    p.add_argument("--mesh", type=int, default=None,
                   help=f"Hermite-Simpson intervals of the step (default "
                        f"{default.mesh_intervals}; a multiple of 5 for --ground zmp)")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(run=command_gait2d)


def command_gait2d(args: argparse.Namespace) -> int:
    """Run the scenario and print its headline numbers."""
    import os
    from dataclasses import replace

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from staticdyn.scenarios.gait2d.report import run_gait2d
    from staticdyn.scenarios.gait2d.spec import Gait2DSpec

    spec = Gait2DSpec(ground=args.ground)
    if args.mesh is not None:
        spec = replace(spec, mesh_intervals=args.mesh)
    summary = run_gait2d(spec, args.out)
    grf = summary["left_vertical_grf"]
    print(f"{summary['status']}: {summary['iterations']} iterations, "
          f"{summary['solve_seconds']:.2f} s (seed ~{summary['seed_solve_seconds']:g} s), "
          f"objective {summary['objective']:.6g}; vertical GRF peaks "
          f"{grf['first_peak_bw']:.2f} / {grf['second_peak_bw']:.2f} BW, trough "
          f"{grf['trough_bw']:.2f} BW; written to {args.out}")
    return 0 if summary["status"] == "Solve_Succeeded" else 1
