"""``staticdyn scenario running [--criterion mincot|minact|minstress|all] --out DIR``: the CLI
of the running scenario (its parser and its run; :mod:`staticdyn.cli` only registers them)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_running_parser", "command_running"]


def add_running_parser(scenarios) -> None:
    """Add the ``running`` subcommand to the ``scenario`` command's subparsers."""
    from staticdyn.scenarios.running.spec import CRITERIA

    p = scenarios.add_parser("running", help="optimality criteria for running, Miller et al. "
                                             "2012 (docs/scenarios/running.md)")
    p.add_argument("--criterion", choices=(*CRITERIA, "all"), default="all",
                   help="the criterion to solve (default: all three, from the same guess)")
    p.add_argument("--model", choices=("gait10dof18musc", "moco_2d_gait"),
                   default="gait10dof18musc",
                   help="gait10dof18musc (its Millard muscles converted to DeGroote, the "
                        "default) or moco_2d_gait (Moco's 2-D gait model)")
    p.add_argument("--mesh", type=int, default=None,
                   help="Hermite-Simpson mesh intervals of the criteria's solves (default 50)")
    p.add_argument("--no-static", action="store_true",
                   help="skip static optimization on the solutions (and the figures)")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(run=command_running)


def command_running(args: argparse.Namespace) -> int:
    """Run the scenario and print its headline numbers; exit 1 unless every criterion
    converged."""
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from staticdyn.scenarios.running.report import LABELS, run_running
    from staticdyn.scenarios.running.spec import CRITERIA, RunningSpec

    criteria = CRITERIA if args.criterion == "all" else (args.criterion,)
    summary = run_running(RunningSpec(model=args.model), args.out, criteria,
                          mesh_intervals=args.mesh,
                          static=not args.no_static)
    for criterion, entry in summary["criteria"].items():
        print(f"{LABELS[criterion]}: CoT {entry['cost_of_transport_j_per_kg_m']:.2f} J/(kg m), "
              f"stride {entry['stride_length_m']:.2f} m at {entry['stride_frequency_hz']:.2f} "
              f"Hz, stance {100 * entry['stance_fraction']:.0f} %, peak stance vasti "
              f"{100 * entry['peak_vasti_activation']:.0f} %, {entry['status']} "
              f"({entry['iterations']} it, {entry['solve_seconds']:.0f} s)")
    print(f"written to {args.out}")
    ok = all(entry["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
             for entry in summary["criteria"].values())
    return 0 if ok else 1
