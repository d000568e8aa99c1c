"""``staticdyn scenario sprint-marathon [--model moco_2d_gait] [--sims 1,2,...] --out DIR``:
the CLI of the sprint vs marathon scenario (its parser and its run; :mod:`staticdyn.cli`
only registers them)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_sprint_marathon_parser", "command_sprint_marathon", "parse_simulations"]

#: The models the scenario runs on (the planar running model; the 3-D gait2354 one is not
#: available yet).
MODELS = ("moco_2d_gait",)


def parse_simulations(text: str) -> list[int]:
    """``"1,2,5"`` → [1, 2, 5] (the seed's SIM numbers, 1-10)."""
    try:
        numbers = [int(part) for part in text.split(",") if part.strip()]
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"--sims: {text!r} is not a comma-separated list "
                                         "of SIM numbers 1-10") from error
    bad = [n for n in numbers if not 1 <= n <= 10]
    if bad or not numbers:
        raise argparse.ArgumentTypeError(f"--sims: SIM numbers are 1-10, not {bad or text!r}")
    return numbers


def add_sprint_marathon_parser(scenarios) -> None:
    """Add the ``sprint-marathon`` subcommand to the ``scenario`` command's subparsers."""
    p = scenarios.add_parser("sprint-marathon",
                             help="skeleton and muscle design optimized with the motion for "
                                  "sprinting and distance running, the seed's 10 simulations "
                                  "(docs/scenarios/sprint_marathon.md)")
    p.add_argument("--model", choices=MODELS, default="moco_2d_gait",
                   help="the running model (default: the planar moco_2d_gait, 10 DOF, 18 "
                        "muscles)")
    p.add_argument("--sims", type=parse_simulations, default=None,
                   help="comma-separated SIM numbers (default: all ten; the simulations "
                        "they derive from are solved too)")
    p.add_argument("--mesh", type=int, default=None,
                   help="Hermite-Simpson mesh intervals of the simulations (default 30)")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(run=command_sprint_marathon)


def command_sprint_marathon(args: argparse.Namespace) -> int:
    """Run the scenario and print each simulation's numbers; exit 1 unless all converged."""
    import os
    from dataclasses import replace

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from staticdyn.scenarios.sprint_marathon.report import run_sprint_marathon
    from staticdyn.scenarios.sprint_marathon.spec import SprintMarathonSpec

    study = SprintMarathonSpec()
    study = replace(study, running=replace(study.running, model=args.model))
    summary = run_sprint_marathon(study, args.out, args.sims, mesh_intervals=args.mesh)
    for number, entry in summary["sims"].items():
        print(f"SIM {number} {entry['task']} {entry['design']}: {entry['speed_m_per_s']:.2f} "
              f"m/s, CoT {entry['cost_j_per_kg_m']:.2f} J/(kg m), {entry['body_mass_kg']:.1f} "
              f"kg, {entry['status']} ({entry['iterations']} it, {entry['solve_seconds']:.0f} "
              "s)")
    for name, value in summary["checks"].items():
        print(f"{name}: {'not run' if value is None else value}")
    print(f"written to {args.out}")
    return 0 if summary["checks"]["all_converged"] else 1
