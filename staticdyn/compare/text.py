"""The comparison report's generated text: numbers formatted, and the "what this shows"
paragraphs written from the numbers (:func:`what_this_shows`), as plain text.

:mod:`staticdyn.compare.report` renders them into HTML.
"""

from __future__ import annotations

import math

import numpy as np

from staticdyn.compare import figures
from staticdyn.compare.anderson_pandy_2001 import (
    COST_RATIO,
    DIFFERENCE_WINDOW_NAMES,
    DIFFERENCE_WINDOWS,
    PEAK_CONTACT_BW,
)
from staticdyn.compare.inputs import ComparisonInputs
from staticdyn.compare.timeline import Timeline, timeline_of
from staticdyn.gait.mirror import mirror_name

SOLUTION_NAMES = {"dynamic": "dynamic", "ideal": "static, ideal", "flv": "static, FLV"}


def format_number(value: object, digits: int = 3) -> str:
    """A number with ``digits`` significant digits, in plain notation from 1e-3 to 1e6 and in
    scientific notation outside; integers as they are; other values as text."""
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if not math.isfinite(x):
            return "—" if math.isnan(x) else ("∞" if x > 0 else "−∞")
        if x == 0.0:
            return "0"
        rounded = float(f"{x:.{digits}g}")
        exponent = math.floor(math.log10(abs(rounded)))
        if -3 <= exponent < 6:
            return f"{rounded:.{max(0, digits - 1 - exponent)}f}"
        return f"{x:.{digits - 1}e}"
    return str(value)


def _pct(value: float) -> str:
    """A percent of the gait cycle, to the nearest percent."""
    return f"{float(value):.0f}"


def cost_ratio(inputs: ComparisonInputs) -> float | None:
    ratio = inputs.summary.get("cost_ratio")
    if isinstance(ratio, dict):
        values = [float(v) for v in ratio.values() if isinstance(v, int | float)]
        return min(values) if values else None
    return None if ratio is None else float(ratio)


def _base_name(name: str) -> str:
    return name[:-2] if mirror_name(name) is not None and name[-2:] in ("_r", "_l") \
        else name


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> float:
    return max(0.0, min(a[1], b[1]) - max(a[0], b[0]))


def _succeeded(status: object) -> bool:
    text = str(status).lower()
    return any(word in text for word in ("succe", "optimal", "solved", "converged")) \
        or text in ("ok", "0", "true")


def _near_events(timeline: Timeline, first: float, last: float) -> str:
    """The gait event a stretch [first, last] s of a trial lies at: ``, around LTO (0.79 s)``
    (an event inside it) or ``, 0.05 s after RHS (0.62 s)`` (the last one before it, within
    0.3 s); empty when none is near."""
    inside = [(label, t) for label, t in timeline.events if first <= t <= last]
    if inside:
        return ", around " + join([f"{label} ({t:.2f} s)" for label, t in inside])
    before = [(label, t) for label, t in timeline.events if first - 0.3 <= t < first]
    if not before:
        return ""
    label, t = before[-1]
    return f", {first - t:.2f} s after {label} ({t:.2f} s)"


def join(items: list[str]) -> str:
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def what_this_shows(inputs: ComparisonInputs) -> list[str]:
    """The "what this shows" section as paragraphs of plain text, generated from the numbers:
    cost, which static solution is closer to the dynamic one, FLV-vs-ideal against
    static-vs-dynamic differences, where in the cycle they differ (against A&P's 0–30 % and
    55–62 %; on a measured trial: when, and next to which gait events), contact peaks against
    A&P's 4.0 / 2.7 / 6.0 BW, and the lead's notes."""
    f = format_number
    paragraphs = []
    timeline = timeline_of(inputs)

    # -- cost
    timing = inputs.timing_table
    sentences = []
    ratio = cost_ratio(inputs)
    if "dynamic" in timing.index and "solve_seconds" in timing.columns:
        seconds = float(timing.loc["dynamic", "solve_seconds"])
        statics = [f"{f(float(timing.loc[s, 'solve_seconds']))} s ({SOLUTION_NAMES[s]})"
                   for s in ("ideal", "flv") if s in timing.index]
        text = f"The dynamic solution took {f(seconds)} s"
        if statics:
            text += f" against {join(statics)}"
        if ratio is not None:
            relation = "in line with" if ratio >= COST_RATIO else "less than"
            text += (f": {f(ratio)}× the cost of static optimization, {relation} the ≥ 1000× "
                     "Anderson & Pandy reported")
        sentences.append(text + ".")
    failed = [f"{SOLUTION_NAMES.get(str(s), s)} ({timing.loc[s, 'status']})"
              for s in timing.index if "status" in timing.columns
              and not _succeeded(timing.loc[s, "status"])]
    if failed:
        sentences.append(f"Caution: not every solver reported success: {join(failed)}.")

    # -- muscle forces: which static solution is closer
    table = inputs.muscle_table
    rms_ideal = float(table["rms_over_f0_ideal"].mean())
    rms_flv = float(table["rms_over_f0_flv"].mean())
    r_ideal = float(np.nanmean(table["correlation_ideal"].to_numpy(dtype=float)))
    r_flv = float(np.nanmean(table["correlation_flv"].to_numpy(dtype=float)))
    text = (f"Over the {len(table)} muscles, static optimization reproduces the dynamic muscle "
            f"forces with a mean RMS difference of {f(rms_ideal)} F0 with ideal muscles and "
            f"{f(rms_flv)} F0 with force–length–velocity (FLV) muscles (mean correlation "
            f"{f(r_ideal)} and {f(r_flv)})")
    larger, smaller = max(rms_ideal, rms_flv), min(rms_ideal, rms_flv)
    if larger == 0.0 or (larger - smaller) / larger < 0.05:
        text += "; the two static solutions are equally close to the dynamic one (within 5 %)."
    else:
        closer = "FLV" if rms_flv < rms_ideal else "ideal-muscle"
        text += (f"; the {closer} solution is closer to the dynamic one "
                 f"({100 * (larger - smaller) / larger:.0f} % smaller mean RMS).")
    sentences.append(text)
    worst = (table[["rms_over_f0_ideal", "rms_over_f0_flv"]].max(axis=1)
             .groupby(lambda name: _base_name(str(name)), sort=False).mean()
             .sort_values(ascending=False).head(3))
    sentences.append("The largest RMS differences are in "
                     + join([f"{name} ({f(float(value))} F0)" for name, value in worst.items()])
                     + "; A&P's were in medial gluteus maximus and the hamstrings after heel "
                     "strike.")

    # -- FLV vs ideal against static vs dynamic
    between = float(figures.static_rms_between(inputs).mean())
    reference = smaller
    if reference > 0:
        share = between / reference
        if share < 1.0:
            sentences.append(
                f"The two static solutions differ from each other by {f(between)} F0 (mean RMS), "
                f"{f(share)}× the closer one's difference from the dynamic solution: the muscle "
                "model "
                "(force–length–velocity or ideal) matters less than the choice between static "
                "and dynamic optimization, as A&P found.")
        else:
            sentences.append(
                f"The two static solutions differ from each other by {f(between)} F0 (mean RMS), "
                f"{f(share)}× the closer one's difference from the dynamic solution: unlike in "
                "A&P, "
                "the force–length–velocity properties change the static solution as much as "
                "static versus dynamic optimization does.")
    paragraphs.append(" ".join(sentences))

    # -- where in the cycle
    sentences = []
    windows = inputs.difference_windows.sort_values("mean_abs_difference_over_f0",
                                                    ascending=False)
    if len(windows) and not timeline.is_cycle:
        described = [f"{timeline.between(row['start_s'], row['end_s'])} {label} (mean |ΔF| "
                     f"{f(float(row['mean_abs_difference_over_f0']))} F0"
                     f"{_near_events(timeline, row['start_s'], row['end_s'])})"
                     for label, row in windows.iterrows()]
        sentences.append("Static and dynamic forces differ most at " + "; and at ".join(described)
                         + ".")
    elif len(windows):
        described, matched = [], set()
        for label, row in windows.iterrows():
            span = (float(row["start_pct"]), float(row["end_pct"]))
            hits = [w for w in DIFFERENCE_WINDOWS if _overlap(span, w) > 0]
            matched.update(hits)
            where = (f"overlapping A&P's {join([DIFFERENCE_WINDOW_NAMES[w] for w in hits])}" if hits
                     else "a window A&P did not report")
            described.append(f"{_pct(span[0])}–{_pct(span[1])} % {label} (mean |ΔF| "
                             f"{f(float(row['mean_abs_difference_over_f0']))} F0), {where}")
        sentences.append("Static and dynamic forces differ most at " + "; and at ".join(described)
                         + ".")
        missed = [DIFFERENCE_WINDOW_NAMES[w] for w in DIFFERENCE_WINDOWS if w not in matched]
        if missed:
            sentences.append(f"A&P's {join(missed)} is not among them here.")
        else:
            sentences.append("Both of A&P's windows are reproduced.")
    curves = figures.difference_curves(inputs)
    sentences.append(
        f"Averaged over the muscles, the difference peaks at "
        f"{timeline.where(curves['ideal'].idxmax())} for the ideal and "
        f"{timeline.where(curves['flv'].idxmax())} for the FLV solution "
        f"({f(float(curves['ideal'].max()))} and {f(float(curves['flv'].max()))} F0).")
    paragraphs.append(" ".join(sentences))

    # -- contact forces
    sentences = []
    contact = inputs.contact_table
    joints = [j for j in figures.CONTACT_JOINTS if j in contact.index]
    if joints:
        peaks = [f"{f(float(contact.loc[j, 'peak_dynamic_bw']))} BW at the {j}" for j in joints]
        references = [f"{PEAK_CONTACT_BW[j]:.1f}" for j in joints]
        shares = [100 * float(contact.loc[j, "peak_dynamic_bw"]) / PEAK_CONTACT_BW[j]
                  for j in joints]
        sentences.append(
            f"The dynamic solution's peak contact forces are {join(peaks)}, against A&P's "
            f"{' / '.join(references)} BW ({' / '.join(f'{v:.0f} %' for v in shares)} of theirs).")
        deltas = {(j, s): float(contact.loc[j, f"peak_{s}_bw"] - contact.loc[j, "peak_dynamic_bw"])
                  for j in joints for s in ("ideal", "flv")}
        (joint, solution), delta = max(deltas.items(), key=lambda item: abs(item[1]))
        rms = contact.loc[joints, ["rms_ideal_bw", "rms_flv_bw"]].max(axis=1)
        worst_joint = str(rms.idxmax())
        at = float(contact.loc[worst_joint, f"largest_difference_{timeline.suffix}"])
        sentences.append(
            f"The static peaks lie within {f(abs(delta))} BW of the dynamic ones (largest: "
            f"{SOLUTION_NAMES[solution]} at the {joint}, {'+' if delta >= 0 else '−'}"
            f"{f(abs(delta))} BW); over the {'cycle' if timeline.is_cycle else 'trial'} the "
            f"largest RMS difference is at the {worst_joint} ({f(float(rms.max()))} BW), "
            f"peaking at {timeline.where(at)}"
            + (" (A&P: knee 10–30 %, static ≈ 0.5 BW above dynamic; hip 55–62 %)."
               if timeline.is_cycle else
               f"{_near_events(timeline, at, at)} (A&P, over a gait cycle: knee 10–30 %, "
               "static ≈ 0.5 BW above dynamic; hip 55–62 %)."))
    if inputs.notes:
        sentences.append(("Model differences: " if timeline.is_cycle else "Notes: ")
                         + " ".join(n.strip() for n in inputs.notes))
    if sentences:
        paragraphs.append(" ".join(sentences))
    return paragraphs


__all__ = ["SOLUTION_NAMES", "cost_ratio", "format_number", "join", "what_this_shows"]
