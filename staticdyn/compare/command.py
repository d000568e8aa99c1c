"""``staticdyn report``'s measured-trial half: ``--coordinates`` switches the report from the
built-in predictive comparison to the user's trial (:mod:`staticdyn.compare.trial`).

The options of one half are refused in the other with one line, before anything is solved or
written (:func:`check_report_arguments`); ``staticdyn trial-report`` is the deprecated alias of
the measured-trial report on a built-in trial (:func:`command_trial_report`).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time as wallclock
from pathlib import Path

from staticdyn.errors import DataError

#: Options of the built-in predictive comparison only.
BUILTIN_OPTIONS = ("mesh", "frames", "metabolics", "dynamic_solution")
#: Options of the measured-trial report only (besides --coordinates).
TRIAL_OPTIONS = ("loads", "moments", "reserves", "lowpass", "start", "end", "muscles",
                 "activation", "mesh_interval")


def _spelled(option: str) -> str:
    return "--" + option.replace("_", "-")


def add_trial_arguments(parser: argparse.ArgumentParser) -> None:
    """The measured-trial options of ``staticdyn report`` (all default None, so that
    :func:`check_report_arguments` sees which were given)."""
    from staticdyn.compare.trial_options import TRIAL_ACTIVATIONS, TRIAL_MUSCLES

    group = parser.add_argument_group(
        "a measured trial (--coordinates)",
        "static optimization (ideal, FLV) and dynamic optimization (dynamic-inverse) of your "
        "trial, compared")
    group.add_argument("--coordinates", type=Path, default=None,
                       help="coordinates .mot (inverse kinematics) of the trial: the report "
                            "on it instead of the built-in comparison; needs --model, --loads, "
                            "--out")
    group.add_argument("--loads", type=Path, default=None,
                       help="ExternalLoads .xml (ground reactions: inverse dynamics and the "
                            "joint contact forces)")
    group.add_argument("--moments", type=Path, default=None, help=argparse.SUPPRESS)
    group.add_argument("--reserves", type=Path, default=None,
                       help="OpenSim actuator .xml (reserves and residuals, e.g. CMC's), the "
                            "same for every solution")
    group.add_argument("--lowpass", type=float, default=None,
                       help="low-pass cutoff frequency for the coordinates, Hz")
    group.add_argument("--start", type=float, default=None, help="start time, s")
    group.add_argument("--end", type=float, default=None, help="end time, s")
    group.add_argument("--muscles", choices=TRIAL_MUSCLES, default=None,
                       help="muscles of the dynamic and the FLV static solution: flv-compliant "
                            "(default; De Groote 2016 tendon force states) or flv (rigid "
                            "tendons)")
    group.add_argument("--activation", choices=TRIAL_ACTIVATIONS, default=None,
                       help="activation dynamics of the dynamic solution: anderson_pandy "
                            "(A&P 2001 Eq. 2, default) or de_groote")
    group.add_argument("--mesh-interval", type=float, default=None,
                       help="s, the dynamic solution's mesh (default 0.02)")


def check_report_arguments(args: argparse.Namespace) -> bool:
    """Refuse the option combinations ``staticdyn report`` cannot run (one-line
    :class:`~staticdyn.errors.DataError`, before any solve or output).

    Returns
    -------
    bool
        True for the measured-trial report (``--coordinates``), False for the built-in one.
    """
    if args.coordinates is None:
        given = [_spelled(o) for o in TRIAL_OPTIONS if getattr(args, o) is not None]
        if given:
            raise DataError(f"{given[0]} is for the report on a measured trial: give "
                            "--coordinates ik.mot (with --model, --loads and --out)")
        return False
    given = [_spelled(o) for o in BUILTIN_OPTIONS if getattr(args, o) is not None]
    if given:
        raise DataError(f"{given[0]} is for the built-in predictive comparison; with "
                        "--coordinates the report solves the measured trial (its options: "
                        "--loads, --reserves, --lowpass, --start, --end, --muscles, "
                        "--activation, --mesh-interval)")
    if args.model is None:
        raise DataError("--coordinates needs --model (the built-in model name or .osim file "
                        "the trial moves)")
    if args.loads is None:
        raise DataError("give --loads (ExternalLoads .xml): the report's inverse dynamics and "
                        "joint contact forces take the ground reactions"
                        + (", which --moments does not carry" if args.moments else ""))
    from staticdyn.io.muscle_outputs import check_load_arguments

    check_load_arguments(args.loads, args.moments, True)  # --loads and --moments both
    if args.out is None:
        raise DataError("--coordinates needs --out DIR (where the report of the trial goes)")
    return True


def run_trial_report(args: argparse.Namespace, command: str = "report") -> int:
    """Write the measured-trial report of ``args`` (checked by :func:`check_report_arguments`)
    and print where, in how long, and its headline numbers.

    Returns
    -------
    int
        0, or 4 when IPOPT did not converge (the report is written, on its last iterate).
    """
    from staticdyn.compare.trial import trial_comparison_report

    options = {k: getattr(args, k) for k in ("start", "end", "lowpass", "muscles",
                                             "activation", "mesh_interval")
               if getattr(args, k) is not None}
    started = wallclock.perf_counter()
    index = trial_comparison_report(args.out, args.model, args.coordinates, args.loads,
                                    reserves=args.reserves, progress=print,
                                    name=getattr(args, "name", None), **options)
    seconds = wallclock.perf_counter() - started
    summary = json.loads((Path(index).parent / "summary.json").read_text(encoding="utf-8"))
    peaks = summary["contact_peak_bw"]
    print("contact peaks (BW, dynamic / static ideal / static FLV): " + "; ".join(
        f"{joint} {v['dynamic']:.2f} / {v['ideal']:.2f} / {v['flv']:.2f}"
        for joint, v in peaks.items()))
    print(f"report written to {index} in {seconds:.1f} s (cost ratio dynamic / static "
          f"{summary['cost_ratio']:.0f}×)")
    if not summary["dynamic"]["success"]:
        print(f"staticdyn {command}: error: IPOPT did not converge "
              f"({summary['dynamic']['status']}); the report shows its last iterate",
              file=sys.stderr)
        return 4
    return 0


def command_trial_report(args: argparse.Namespace) -> int:
    """``staticdyn trial-report`` (deprecated): ``staticdyn report --coordinates`` on a
    built-in trial's files (its coordinates, ground reactions and CMC actuators), 6 Hz,
    ``--start`` to ``--end`` (0.5–1.6 s by default, as before)."""
    from staticdyn.io.trials import load_trial

    trial = load_trial(args.trial)  # DataError naming the trials when unknown
    print(f"note: `staticdyn trial-report` is deprecated; it runs `staticdyn report --model "
          f"{args.model} --coordinates <{args.trial}>/coordinates.mot --loads grf.xml "
          f"--reserves actuators.xml --lowpass 6 --start {args.start:g} --end {args.end:g} "
          f"--out {args.out}`",
          file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="staticdyn-trial-files-") as directory:
        files = trial.write_opensim_files(directory)
        report = argparse.Namespace(
            model=args.model, coordinates=files["coordinates"], loads=files["external_loads"],
            reserves=files["actuators"], lowpass=6.0, start=args.start, end=args.end,
            muscles=None,
            activation=None, mesh_interval=None, out=args.out, name=args.trial)
        return run_trial_report(report, command="trial-report")


__all__ = ["add_trial_arguments", "check_report_arguments", "command_trial_report",
           "run_trial_report"]
