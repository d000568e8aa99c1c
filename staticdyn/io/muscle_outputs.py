"""What ``staticdyn static`` and ``staticdyn dynamic-inverse`` share for a muscle solution: the
check of their ``--loads`` / ``--moments`` / ``--contact`` arguments, and the files they write
(its tables, ``joint_contact.sto`` with ``--contact``, ``summary.json``), all into the output
directory at once (:func:`staticdyn.atomic.staged_directory`: nothing is left behind on an
error)."""

from __future__ import annotations

import time as wallclock
from pathlib import Path
from typing import Any


def check_load_arguments(loads: Any, moments: Any, contact: bool) -> None:
    """Refuse the ``--loads`` / ``--moments`` / ``--contact`` combinations a muscle command
    cannot use (:class:`staticdyn.errors.DataError`, one readable line)."""
    from staticdyn.errors import DataError

    if loads is None and moments is None:
        raise DataError("give --loads (ExternalLoads .xml, for inverse dynamics) or --moments "
                        "(generalized forces .sto)")
    if loads is not None and moments is not None:
        raise DataError("give either --loads or --moments, not both")
    if contact and loads is None:
        raise DataError("--contact needs --loads: the joint reactions take the ground "
                        "reactions, which --moments does not carry")


def write_muscle_outputs(out: str | Path, solution: Any, contact: Any | None,
                         started: float) -> dict[str, Any]:
    """Write ``solution`` (a static or dynamic-inverse solution: ``to_sto``, ``summary``) and,
    when given, its joint ``contact`` forces (:func:`staticdyn.joint_contact.joint_contact_forces`:
    the force columns to ``joint_contact.sto``, the peaks in body weights to the summary) into
    ``out``; ``started`` is the command's ``perf_counter`` start (``total_seconds``).

    Returns
    -------
    dict
        The summary written.
    """
    from staticdyn.atomic import atomic_write_json, staged_directory

    with staged_directory(out) as staging:
        solution.to_sto(staging)
        summary = solution.summary()
        if contact is not None:
            from staticdyn.io.storage import write_storage

            forces_only = contact.reactions[[c for c in contact.reactions.columns
                                             if c[-2:] in ("fx", "fy", "fz")]]
            write_storage(forces_only.reset_index(), staging / "joint_contact.sto",
                          in_degrees=False, name="Joint reaction forces")
            summary["contact_peak_bw"] = {k: float(v) for k, v in
                                          contact.fig7().max().items()}
        summary["total_seconds"] = wallclock.perf_counter() - started
        atomic_write_json(staging / "summary.json", summary)
    return summary
