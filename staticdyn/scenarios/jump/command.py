"""``staticdyn scenario jump [--body-mass KG] --out DIR``: the CLI of the jump scenario (its
parser and its run; :mod:`staticdyn.cli` only registers them)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_jump_parser", "command_jump"]


def add_jump_parser(scenarios) -> None:
    """Add the ``jump`` subcommand to the ``scenario`` command's subparsers."""
    from staticdyn.scenarios.jump.spec import (
        DEFAULT_GUESSES,
        DEFAULT_MESH_INTERVALS,
        EXCITATIONS,
        GUESSES,
    )

    p = scenarios.add_parser("jump", help="maximum-height jump of the seed's one-leg model "
                                          "(docs/scenarios/jump.md)")
    p.add_argument("--body-mass", type=float, default=None, metavar="KG",
                   help="total body mass; above the leg's 24.85 kg the rest is a point mass at "
                        "the hip (default: the seed's leg alone)")
    p.add_argument("--guesses", default=",".join(DEFAULT_GUESSES),
                   help=f"comma-separated initial guesses, of {', '.join(GUESSES)}")
    p.add_argument("--excitations", choices=EXCITATIONS, default="continuous",
                   help="free excitations, or the seed's 6 equal intervals (piecewise-constant)")
    p.add_argument("--mesh", type=int, default=None,
                   help=f"mesh intervals (default {DEFAULT_MESH_INTERVALS}, Hermite-Simpson; "
                        "36, Radau-3, for piecewise-constant excitations)")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(run=command_jump)


def command_jump(args: argparse.Namespace) -> int:
    """Run the scenario and print its headline numbers."""
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from staticdyn.errors import DataError
    from staticdyn.scenarios.jump.problem import GUESSES
    from staticdyn.scenarios.jump.report import run_jump
    from staticdyn.scenarios.jump.spec import JumpSpec

    guesses = [g.strip() for g in args.guesses.split(",") if g.strip()]
    unknown = [g for g in guesses if g not in GUESSES]
    if unknown or not guesses:
        raise DataError(f"--guesses {args.guesses!r}: expected names of {', '.join(GUESSES)}")
    summary = run_jump(JumpSpec().with_body_mass(args.body_mass), args.out, guesses=guesses,
                       mesh_intervals=args.mesh, excitations=args.excitations)
    print(f"jump height {summary['jump_height_m']:.4f} m (seed hand-set baseline "
          f"{summary['baseline_jump_height_m']:.4f} m), lift-off {summary['lift_off_time_s']:.3f}"
          f" s, {summary['status']}; written to {args.out}")
    return 0 if summary["status"] == "Solve_Succeeded" else 1
