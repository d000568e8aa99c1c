"""The ``staticdyn`` command line.

Every command prints one readable line and exits non-zero on bad input; outputs are written
atomically, and a command refused for bad input leaves no output behind. One exception by
design: ``staticdyn dynamic`` keeps a failed solve's last iterate, named as such
(``last_iterate.sto``, ``diagnostics.json``, ``summary.json`` with ``"outcome": "failed"``;
exit 4), so the failure can be inspected.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from staticdyn.atomic import staged_directory
from staticdyn.errors import StaticdynError


def version() -> str:
    """The installed distribution's version (``importlib.metadata``), else the source tree's
    ``staticdyn.__version__`` (run from a checkout without installing)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as distribution_version

    try:
        return distribution_version("staticdyn")
    except PackageNotFoundError:
        from staticdyn import __version__

        return __version__


def _model(name: str):
    from staticdyn.model.builtin import load_model

    return load_model(name)


# ----------------------------------------------------------------------------------------------
def command_models(args: argparse.Namespace) -> int:
    from staticdyn.model.builtin import list_models, load_model

    names = list_models()  # DataError (exit 2) before any output if the data are missing
    print(f"{'model':28s} {'DOF':>4s} {'muscles':>8s} {'bodies':>7s} {'mass kg':>8s}")
    for name in names:
        model = load_model(name)
        print(f"{name:28s} {model.n_coordinates:4d} {model.n_muscles:8d} "
              f"{len(model.bodies):7d} {model.total_mass:8.2f}")
    return 0


def command_export_osim(args: argparse.Namespace) -> int:
    from staticdyn.model.osim import write_osim

    model = _model(args.name)
    write_osim(model, args.out)
    print(f"wrote {args.out} ({model.summary()})")
    return 0


def command_cache(args: argparse.Namespace) -> int:
    from staticdyn.cache import cache_summary, clear_cache

    summary = cache_summary()
    if args.clear:
        print(f"removed {clear_cache()} files from {summary['directory']}")
        return 0
    state = "on" if summary["enabled"] else "off (STATICDYN_CACHE=0)"
    print(f"{summary['directory']}: {state}; {summary['functions']['files']} model functions "
          f"({summary['functions']['bytes'] / 1e6:.1f} MB), {summary['compiled']['files']} "
          f"compiled files ({summary['compiled']['bytes'] / 1e6:.1f} MB)")
    return 0


def command_inverse_dynamics(args: argparse.Namespace) -> int:
    from staticdyn.inverse_dynamics import inverse_dynamics

    model = _model(args.model)
    solution = inverse_dynamics(model, args.coordinates, args.loads, lowpass=args.lowpass,
                                start=args.start, end=args.end)
    solution.to_sto(args.out)
    n = len(solution.generalized_forces)
    print(f"wrote {args.out}: {n} frames × {model.n_coordinates} generalized forces "
          f"({solution.solve_seconds * 1e3:.1f} ms)")
    return 0


def command_muscle_analysis(args: argparse.Namespace) -> int:
    from staticdyn.fiber_equilibrium import unsupported_muscle
    from staticdyn.muscle_analysis import muscle_analysis

    model = _model(args.model)
    analysis = muscle_analysis(model, args.coordinates, lowpass=args.lowpass, start=args.start,
                               end=args.end, activations=args.activations)
    with staged_directory(args.out) as staging:
        analysis.to_sto(staging)
    fibers = (", fiber and tendon states" if analysis.fibers is not None else "")
    print(f"wrote {args.out}/lengths.sto, moment_arms/{fibers} ({len(analysis.lengths)} frames "
          f"× {model.n_muscles} muscles × {model.n_coordinates} coordinates)")
    if analysis.fibers is None:
        print(f"note: no fiber states: muscle {unsupported_muscle(model)} (only "
              "Thelen2003Muscle's tendon equilibrium is implemented)", file=sys.stderr)
    if analysis.unequilibrated:
        muscle, at = analysis.unequilibrated[0]
        print(f"note: {len(analysis.unequilibrated)} muscle-frame(s) did not reach fiber-tendon "
              f"equilibrium (first {muscle} at {at:.4g} s; OpenSim's AnalyzeTool warns there "
              "too); their states are the last iterate", file=sys.stderr)
    return 0


def command_static(args: argparse.Namespace) -> int:
    import time as wallclock

    from staticdyn.io.muscle_outputs import check_load_arguments
    from staticdyn.joint_contact import joint_contact_forces
    from staticdyn.static.solve import static_optimization

    check_load_arguments(args.loads, args.moments, args.contact)
    model = _model(args.model)
    started = wallclock.perf_counter()
    solution = static_optimization(
        model, args.coordinates, moments=args.moments, loads=args.loads, muscles=args.muscles,
        criterion=args.criterion, exponent=args.exponent, reserves=args.reserves,
        backend=args.backend, start=args.start, end=args.end, lowpass=args.lowpass,
        moment_arms=args.moment_arms)
    contact = None
    if args.contact:  # on the kinematics the solution was solved on (not processed again)
        contact = joint_contact_forces(model, solution.kinematics, solution.forces, args.loads,
                                       reserves=solution.problem.reserves)
    from staticdyn.io.muscle_outputs import write_muscle_outputs

    write_muscle_outputs(args.out, solution, contact, started)
    print(f"wrote {args.out}: {solution.message}; solve {solution.solve_seconds * 1e3:.1f} ms "
          f"({solution.backend})")
    return 0 if solution.success else 3


def command_dynamic(args: argparse.Namespace) -> int:
    """``staticdyn dynamic``: solve a named problem into ``--out``.

    Converged: ``solution.sto``, the mechanical outputs and ``summary.json`` (exit 0). Failed
    (iteration limit, restoration failure, invalid number, ...): the last iterate as
    ``last_iterate.sto``, ``diagnostics.json`` and ``summary.json`` with ``"outcome":
    "failed"`` (exit 4); ``ipopt.log`` in both cases. See
    :func:`staticdyn.gait.run.write_solution_directory`.
    """
    import os

    # One BLAS thread: MUMPS is faster that way on small machines (docs/solver_settings.md).
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from staticdyn.errors import DataError
    from staticdyn.gait.problems import check_problem_options, problem_catalogue
    from staticdyn.gait.run import solve_named_problem, write_solution_directory

    if args.list:
        for name, line in problem_catalogue().items():
            print(f"{name:24s} {line}")
        return 0
    if args.problem is None or args.out is None:
        raise DataError("give --problem NAME and --out DIR (or --list)")

    # Options the problem does not take are refused here, before any solve (PROBLEM_OPTIONS).
    options = {"metabolics": args.metabolics, "tendon": args.tendon,
               "skeletal_dynamics": args.skeletal_dynamics,
               "initial_joint_states": args.initial_joint_states}
    check_problem_options(args.problem, options,
                          spell=lambda option: "--" + option.replace("_", "-"))
    _note_deprecated_metabolics(args.metabolics)
    from staticdyn.ocp.solve import ipopt_assignments

    ipopt_options = ipopt_assignments(args.ipopt)
    out = Path(args.out)  # created by the solve's log; bad input leaves nothing behind
    named = solve_named_problem(
        args.problem, args.mesh, method=args.transcription, build_options=options,
        guess_file=args.guess, progress=not args.quiet, log_file=out / "ipopt.log",
        say=lambda line: print(line, file=sys.stderr), max_iterations=args.max_iterations,
        ipopt_options=ipopt_options)
    solution = named.solution
    written = write_solution_directory(out, named)
    if solution.success and not args.no_figures:
        _write_figures(out)
    if not solution.success:
        print(f"wrote {out}: {solution.message}")
        print(f"staticdyn dynamic: error: IPOPT did not converge ({solution.status}); the last "
              f"iterate is in {written}, diagnostics in {out}/diagnostics.json; worst "
              f"constraint: {solution.worst_constraint}", file=sys.stderr)
        return 4
    if solution.status == "Solved_To_Acceptable_Level":
        print(f"wrote {out}: {solution.message}")
        print(f"note: IPOPT stopped at its acceptable level (Solved_To_Acceptable_Level), not "
              f"at the requested tolerance; max constraint violation "
              f"{solution.max_constraint_violation:.2e}")
        return 0
    print(f"wrote {out}: {solution.message}")
    return 0


def _write_figures(directory: Path) -> None:
    """The stick-figure strip and the animation beside a solution (``staticdyn animate``)."""
    from staticdyn.animation import solution_motion, write_motion_figures

    written = write_motion_figures(solution_motion(directory), directory)
    print(f"wrote {', '.join(str(p) for p in written.values())}", file=sys.stderr)


def command_animate(args: argparse.Namespace) -> int:
    """``staticdyn animate SOURCE``: the stick-figure strip and the GIF animation of a solution
    directory, or of a ``.mot``/``.sto`` on ``--model`` (:mod:`staticdyn.animation`)."""
    from staticdyn.animation import file_motion, solution_motion, write_motion_figures
    from staticdyn.errors import DataError

    if args.frames < 2:
        raise DataError(f"--frames {args.frames}: an animation needs at least 2 frames")
    if not args.fps > 0:
        raise DataError(f"--fps {args.fps}: must be positive")
    source = Path(args.source)
    if source.is_dir():
        if args.grf is not None:
            raise DataError("--grf is for a motion file; a solution directory carries its own "
                            "ground reactions")
        motion = solution_motion(source, args.model)
        out, prefix = (args.out or source), ""
    else:
        if not source.is_file():
            raise DataError(f"{source}: no such solution directory or motion file")
        if args.model is None:
            raise DataError(f"{source}: give --model (the model this motion moves)")
        motion = file_motion(source, args.model, args.grf)
        out, prefix = (args.out or source.parent), f"{source.stem}_"
    written = write_motion_figures(motion, out, frames=args.frames, fps=args.fps,
                                   prefix=prefix)
    print(f"wrote {', '.join(str(p) for p in written.values())} ({motion.description}; "
          f"{args.frames} frames)")
    return 0


def _note_deprecated_metabolics(kind: str | None) -> None:
    """One stderr line when ``kind`` is a deprecated metabolic-model name."""
    from staticdyn.model.metabolics import METABOLIC_ALIASES

    if kind in METABOLIC_ALIASES:
        print(f"note: {METABOLIC_ALIASES[kind][1]}", file=sys.stderr)


def command_report(args: argparse.Namespace) -> int:
    """``staticdyn report``: the built-in predictive comparison, or with ``--coordinates`` the
    report on a measured trial (:mod:`staticdyn.compare.command`)."""
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from staticdyn.compare.command import check_report_arguments, run_trial_report

    if check_report_arguments(args):
        return run_trial_report(args)
    from staticdyn.compare.pipeline import comparison_report

    _note_deprecated_metabolics(args.metabolics)
    started = time.perf_counter()
    index = comparison_report(args.out or Path("reports/default"), model_name=args.model,
                              mesh=args.mesh, frames=172 if args.frames is None else args.frames,
                              metabolics=args.metabolics,
                              dynamic_solution=args.dynamic_solution, progress=print)
    print(f"report written to {index} in {time.perf_counter() - started:.0f} s")
    return 0


# ----------------------------------------------------------------------------------------------
def _add_motion_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", required=True, help="built-in model name or .osim path")
    parser.add_argument("--coordinates", required=True, type=Path,
                        help="coordinates .mot (e.g. inverse kinematics output)")
    parser.add_argument("--lowpass", type=float, default=None,
                        help="low-pass cutoff frequency for the coordinates, Hz")
    parser.add_argument("--start", type=float, default=None, help="start time, s")
    parser.add_argument("--end", type=float, default=None, help="end time, s")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``staticdyn``."""
    parser = argparse.ArgumentParser(
        prog="staticdyn",
        description="Muscle forces and joint contact loads by static and dynamic optimization.")
    parser.add_argument("--version", action="version", version=f"staticdyn {version()}")
    commands = parser.add_subparsers(dest="command", required=True)

    p = commands.add_parser("models", help="list the built-in models")
    p.set_defaults(run=command_models)

    p = commands.add_parser("export-osim", help="write a built-in model as an OpenSim .osim")
    p.add_argument("name", help="built-in model name (see `staticdyn models`)")
    p.add_argument("out", type=Path, help="output .osim path")
    p.set_defaults(run=command_export_osim)

    p = commands.add_parser("cache", help="where the cache of built model functions is "
                                          "(STATICDYN_CACHE_DIR), its size; --clear empties it")
    p.add_argument("--clear", action="store_true", help="remove every cached file")
    p.set_defaults(run=command_cache)

    p = commands.add_parser("inverse-dynamics",
                            help="generalized forces from coordinates and external loads")
    _add_motion_arguments(p)
    p.add_argument("--loads", type=Path, default=None, help="ExternalLoads .xml (GRF)")
    p.add_argument("--out", required=True, type=Path, help="output .sto")
    p.set_defaults(run=command_inverse_dynamics)

    p = commands.add_parser("muscle-analysis",
                            help="muscle-tendon lengths, moment arms, fiber and tendon states "
                                 "along a motion")
    _add_motion_arguments(p)
    p.add_argument("--activations", type=Path, default=None,
                   help="activations .sto (muscle-name columns, e.g. staticdyn static's "
                        "activations.sto) the fiber states are at; default: each muscle's "
                        "default_activation, as OpenSim's AnalyzeTool")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.set_defaults(run=command_muscle_analysis)

    p = commands.add_parser("static", help="static optimization (ideal or FLV muscles)")
    _add_motion_arguments(p)
    p.add_argument("--loads", type=Path, default=None,
                   help="ExternalLoads .xml; joint moments by inverse dynamics")
    p.add_argument("--moments", type=Path, default=None,
                   help="generalized forces .sto (instead of --loads; not with --contact)")
    p.add_argument("--muscles", choices=("ideal", "flv", "flv-compliant"), default="flv")
    p.add_argument("--criterion", choices=("activation", "stress"), default="activation")
    p.add_argument("--exponent", type=float, default=2.0)
    p.add_argument("--reserves", type=Path, default=None,
                   help="OpenSim actuator .xml (reserves and residuals)")
    p.add_argument("--moment-arms", type=Path, default=None, metavar="CSV",
                   help="constant moment arms instead of the paths' (a 'muscle' column, then "
                        "a column per coordinate, m)")
    p.add_argument("--backend", choices=("auto", "daqp", "osqp", "cvxpy"), default="auto",
                   help="auto (default): daqp for --exponent 2, cvxpy otherwise (daqp and osqp "
                        "solve exponent 2 only); summary.json records the backend used")
    p.add_argument("--contact", action="store_true",
                   help="also joint contact forces (joint_contact.sto); needs --loads (the "
                        "ground reactions enter the joint reactions)")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.set_defaults(run=command_static)

    p = commands.add_parser(
        "dynamic", help="dynamic optimization (direct collocation, IPOPT)",
        description="Dynamic optimization of a named problem. An option the problem does not "
                    "take (e.g. --metabolics on Moco's problems) is refused before any solve.")
    p.add_argument("--problem", default=None,
                   help="a named problem (see --list)")
    p.add_argument("--list", action="store_true", help="list the named problems and exit")
    p.add_argument("--metabolics", default=None,
                   choices=("umberger_anderson", "bhargava2004", "umberger2003",
                            "anderson1999"),
                   help="ap2001-2d only: its metabolic model (default umberger_anderson: "
                        "Umberger 2003's heat rates with Anderson 1999's shortening heat; "
                        "anderson1999 is its deprecated alias)")
    p.add_argument("--mesh", type=int, default=None,
                   help="mesh intervals (default: the problem's own, see --list)")
    p.add_argument("--tendon", choices=("rigid", "compliant"), default=None,
                   help="tendon model (default: rigid for Moco's problems, compliant for "
                        "ap2001-2d)")
    p.add_argument("--skeletal-dynamics", choices=("implicit", "explicit"), default=None,
                   help="q̈ as controls with the inverse-dynamics residual as a constraint, "
                        "scaled variables (implicit), or Moco's own program: q̈ from forward "
                        "dynamics, unscaled variables, goals divided by the displacement "
                        "itself (explicit); default: implicit (the program that lands on "
                        "one optimum under rounding-level perturbations); ap2001-2d: "
                        "implicit only")
    p.add_argument("--initial-joint-states", choices=("reference", "free"), default=None,
                   help="ap2001-2d only: hip, knee, ankle and lumbar angles and velocities at "
                        "t = 0 fixed to the reference gait (A&P's protocol, default) or free")
    p.add_argument("--transcription", default=None,
                   choices=("hermite-simpson", "trapezoidal", "radau3"),
                   help="collocation scheme (default: the problem's own)")
    p.add_argument("--guess", type=Path, default=None, help="a solution.sto to start from")
    p.add_argument("--max-iterations", type=int, default=1000)
    p.add_argument("--ipopt", action="append", metavar="NAME=VALUE", default=None,
                   help="an IPOPT option overriding the problem's settings (repeatable), "
                        "e.g. --ipopt max_cpu_time=600")
    p.add_argument("--quiet", action="store_true", help="no IPOPT progress lines")
    p.add_argument("--no-figures", action="store_true",
                   help="no stick-figure strip and animation beside a converged solution "
                        "(`staticdyn animate DIR` makes them later)")
    p.add_argument("--out", type=Path, default=None, help="output directory")
    p.set_defaults(run=command_dynamic)

    from staticdyn.inverse.command import add_dynamic_inverse_parser

    add_dynamic_inverse_parser(commands)

    p = commands.add_parser(
        "animate", help="stick-figure strip and GIF animation of a solution or a motion",
        description="The motion as a stick figure: a PNG strip and a GIF animation with the "
                    "ground reaction vectors. A solution directory (staticdyn dynamic, a "
                    "scenario) gets stick_figure.png and animation.gif, a half gait cycle "
                    "shown as the full cycle; a .mot/.sto on --model gets "
                    "<stem>_stick_figure.png and <stem>_animation.gif.")
    p.add_argument("source", type=Path,
                   help="a solution directory, or a .mot/.sto of coordinates")
    p.add_argument("--model", default=None,
                   help="built-in model name or .osim/.json (needed with a motion file; a "
                        "solution directory names its own)")
    p.add_argument("--grf", type=Path, default=None,
                   help="ground reactions .mot for a motion file (ExternalLoads columns "
                        "ground_force_v[xyz], ground_force_p[xyz], left with a 1_ prefix); "
                        "default: from the model's contact spheres, if it has any")
    p.add_argument("--frames", type=int, default=60, help="images in the GIF")
    p.add_argument("--fps", type=float, default=15.0, help="images per second when played")
    p.add_argument("--out", type=Path, default=None,
                   help="output directory (default: the solution directory or the motion "
                        "file's folder)")
    p.set_defaults(run=command_animate)

    p = commands.add_parser(
        "report", help="the Anderson & Pandy 2001 static-vs-dynamic comparison, as a report: "
                       "built-in predictive gait, or your measured trial (--coordinates)",
        description="The static-vs-dynamic optimization comparison of Anderson & Pandy (2001) "
                    "as a report (index.html, figures, tables, summary.json). Without "
                    "--coordinates: the built-in predictive gait problem (3-D ap2001-3d, or "
                    "--model moco_2d_gait the planar one). With --coordinates: static "
                    "optimization (ideal, FLV) and dynamic optimization (dynamic-inverse) of "
                    "the measured trial, e.g. staticdyn report --model subject01_gait2354 "
                    "--coordinates ik.mot --loads grf.xml --reserves actuators.xml --lowpass 6 "
                    "--out DIR.")
    p.add_argument("--model", default=None,
                   help="built-in comparison: subject01_gait2354_3d_gait (default: the 3-D, "
                        "54-muscle ap2001-3d problem) or moco_2d_gait (the planar ap2001-2d "
                        "problem); with --coordinates: the trial's model (built-in name or "
                        ".osim path)")
    p.add_argument("--mesh", type=int, default=None,
                   help="mesh intervals of the dynamic solve (default: the problem's own, "
                        "25 in 3-D, 50 planar)")
    p.add_argument("--frames", type=int, default=None,
                   help="instants of the static solutions (default 172)")
    p.add_argument("--metabolics", default=None,
                   choices=("umberger_anderson", "bhargava2004", "umberger2003",
                            "anderson1999"),
                   help="metabolic model of the planar dynamic solve (default "
                        "umberger_anderson; anderson1999: deprecated alias of it); the 3-D "
                        "problem's is fixed")
    p.add_argument("--dynamic-solution", type=Path, default=None,
                   help="a directory written by `staticdyn dynamic` to use instead of solving")
    from staticdyn.compare.command import add_trial_arguments, command_trial_report

    add_trial_arguments(p)
    p.add_argument("--out", type=Path, default=None,
                   help="output directory (default reports/default for the built-in "
                        "comparison; required with --coordinates)")
    p.set_defaults(run=command_report)

    p = commands.add_parser("trial-report",
                            help="deprecated: `staticdyn report --coordinates` on a built-in "
                                 "trial")
    p.add_argument("--model", default="subject01_gait2354")
    p.add_argument("--trial", default="subject01_walk1")
    p.add_argument("--start", type=float, default=0.5, help="start time, s (default 0.5)")
    p.add_argument("--end", type=float, default=1.6, help="end time, s (default 1.6)")
    p.add_argument("--out", type=Path, default=Path("reports/subject01_walk1"))
    p.set_defaults(run=command_trial_report)

    from staticdyn.batches.command import add_batch_parser

    add_batch_parser(commands)

    p = commands.add_parser("scenario", help="a study of a seed paper (docs/scenarios/)")
    from staticdyn.scenarios.gait2d.command import add_gait2d_parser
    from staticdyn.scenarios.jump.command import add_jump_parser
    from staticdyn.scenarios.running.command import add_running_parser
    from staticdyn.scenarios.sprint_marathon.command import add_sprint_marathon_parser

    scenarios = p.add_subparsers(dest="scenario", required=True)
    add_jump_parser(scenarios)
    add_gait2d_parser(scenarios)
    add_running_parser(scenarios)
    add_sprint_marathon_parser(scenarios)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``staticdyn`` console script."""
    return run_command(build_parser().parse_args(argv))


def run_command(args: argparse.Namespace) -> int:
    """Run a parsed command (of :func:`build_parser`) as ``staticdyn`` does: its exit code, and
    bad input (a :class:`~staticdyn.errors.StaticdynError`, a missing file) printed as one
    ``staticdyn COMMAND: error: ...`` line on stderr, exit 2."""
    try:
        return int(args.run(args) or 0)
    except StaticdynError as error:
        print(f"staticdyn {args.command}: error: {error}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as error:
        print(f"staticdyn {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
