"""``staticdyn dynamic-inverse``: the command line of :func:`staticdyn.dynamic_inverse`.

Writes ``activations.sto``, ``excitations.sto``, ``forces.sto``, (with ``--contact``)
``joint_contact.sto`` with the columns of ``staticdyn static --contact``, and ``summary.json``
into ``--out``, all at once (a staged directory): bad input leaves nothing behind. A solve that
IPOPT does not converge still writes its last iterate, with ``"success": false`` in the
summary, and exits 4.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _positive_number(text: str) -> float:
    """argparse type: a number > 0 (an IPOPT tolerance)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def add_dynamic_inverse_parser(commands) -> None:
    """Register ``dynamic-inverse`` on the ``staticdyn`` subcommands."""
    p = commands.add_parser(
        "dynamic-inverse",
        help="dynamic optimization on your own kinematics (MocoInverse, De Groote 2016)",
        description="Muscle excitations, activations and forces over a measured motion by "
                    "direct collocation: the joint moments of inverse dynamics are met at "
                    "every collocation point, with activation dynamics and (flv-compliant) "
                    "De Groote 2016's tendon dynamics.")
    p.add_argument("--model", required=True, help="built-in model name or .osim path")
    p.add_argument("--coordinates", required=True, type=Path,
                   help="coordinates .mot (e.g. inverse kinematics output)")
    p.add_argument("--loads", type=Path, default=None,
                   help="ExternalLoads .xml; joint moments by inverse dynamics")
    p.add_argument("--moments", type=Path, default=None,
                   help="generalized forces .sto (instead of --loads; not with --contact)")
    p.add_argument("--lowpass", type=float, default=None,
                   help="low-pass cutoff frequency for the coordinates, Hz")
    p.add_argument("--start", type=float, default=None, help="start time, s")
    p.add_argument("--end", type=float, default=None, help="end time, s")
    p.add_argument("--muscles", choices=("ideal", "flv", "flv-compliant"), default="flv",
                   help="ideal (F = a F0), flv (rigid tendon; default) or flv-compliant "
                        "(De Groote 2016 tendon force states; DeGroote muscles)")
    p.add_argument("--activation", choices=("anderson_pandy", "de_groote", "none"),
                   default="anderson_pandy",
                   help="A&P 2001 Eq. 2 (22/200 ms; default), De Groote 2016 (each "
                        "muscle's time constants) or none (activation as the control)")
    p.add_argument("--criterion", choices=("excitation", "activation"), default=None,
                   help="∫ Σ excitation^p dt or activation^p dt; default excitation with "
                        "--activation de_groote (MocoInverse's), activation otherwise")
    p.add_argument("--exponent", type=float, default=2.0)
    p.add_argument("--reserves", type=Path, default=None,
                   help="OpenSim actuator .xml (reserves and residuals)")
    p.add_argument("--moco", action="store_true",
                   help="OpenSim Moco's usual MocoInverse set-up: DeGroote muscles, rigid "
                        "tendons, passive fiber forces ignored, active force-length width x1.5, "
                        "De Groote activation dynamics, excitation criterion, reserves of "
                        "optimal force 1 on every coordinate unless --reserves, free "
                        "excitations at the interval midpoints, Hermite-Simpson and IPOPT "
                        "tolerance 1e-6 unless --transcription/--tolerance; overrides "
                        "--muscles, --activation, --criterion, --exponent")
    p.add_argument("--mesh-interval", type=float, default=0.02, help="s (default 0.02)")
    p.add_argument("--transcription", choices=("trapezoidal", "hermite-simpson"),
                   default=None,
                   help="collocation scheme (default trapezoidal, hermite-simpson with --moco: "
                        "trapezoidal's collocation points are the mesh points; hermite-simpson "
                        "also meets the moments at the midpoints)")
    p.add_argument("--tolerance", type=_positive_number, default=None,
                   help="IPOPT tolerance (default 1e-4, 1e-6 with --moco)")
    p.add_argument("--contact", action="store_true",
                   help="also joint contact forces (joint_contact.sto); needs --loads")
    p.add_argument("--max-iterations", type=int, default=500)
    p.add_argument("--ipopt", action="append", metavar="NAME=VALUE", default=None,
                   help="an IPOPT option (repeatable), e.g. --ipopt max_cpu_time=600")
    p.add_argument("--quiet", action="store_true", help="no IPOPT progress lines")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.set_defaults(run=command_dynamic_inverse)


def command_dynamic_inverse(args: argparse.Namespace) -> int:
    """Solve and write ``--out`` (exit 0; 4 when IPOPT does not converge)."""
    import os
    import time as wallclock

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from staticdyn.inverse.solve import dynamic_inverse
    from staticdyn.io.muscle_outputs import check_load_arguments
    from staticdyn.model.builtin import load_model
    from staticdyn.ocp.solve import ipopt_assignments

    check_load_arguments(args.loads, args.moments, args.contact)
    ipopt_options = ipopt_assignments(args.ipopt)
    model = load_model(args.model)
    reserves = args.reserves
    options = {"muscles": args.muscles, "activation": args.activation,
               "criterion": args.criterion, "exponent": args.exponent,
               "mesh_interval": args.mesh_interval}
    # the scheme and tolerance given; dynamic_inverse's own defaults otherwise
    solver = {key: value for key, value in (("method", args.transcription),
                                            ("tolerance", args.tolerance)) if value is not None}
    if args.moco:
        from staticdyn.inverse.moco import (
            MOCO_INVERSE_METHOD,
            MOCO_INVERSE_OPTIONS,
            MOCO_INVERSE_TOLERANCE,
            moco_inverse_model,
            moco_reserves,
        )

        model = moco_inverse_model(model)
        reserves = moco_reserves(model) if reserves is None else reserves
        options = {**MOCO_INVERSE_OPTIONS, "mesh_interval": args.mesh_interval}
        solver = {"method": MOCO_INVERSE_METHOD, "tolerance": MOCO_INVERSE_TOLERANCE, **solver}
    started = wallclock.perf_counter()
    solution = dynamic_inverse(
        model, args.coordinates, moments=args.moments, loads=args.loads, reserves=reserves,
        start=args.start, end=args.end, lowpass=args.lowpass, **solver,
        max_iterations=args.max_iterations, progress=not args.quiet,
        ipopt_options=ipopt_options, **options)
    contact = None
    if args.contact:
        from staticdyn.joint_contact import joint_contact_forces

        contact = joint_contact_forces(solution.problem.model, solution.kinematics,
                                       solution.forces, args.loads,
                                       reserves=solution.problem.reserves)
    from staticdyn.io.muscle_outputs import write_muscle_outputs

    write_muscle_outputs(args.out, solution, contact, started)
    print(f"wrote {args.out}: {solution.message}; max moment residual "
          f"{solution.moment_residual.max():.2e} N m")
    if not solution.success:
        print(f"staticdyn dynamic-inverse: error: IPOPT did not converge ({solution.status}); "
              f"the last iterate is in {args.out}", file=sys.stderr)
        return 4
    return 0
