"""The static-vs-dynamic optimization comparison report (Anderson & Pandy 2001).

:func:`write_report` turns a :class:`ComparisonInputs` (computed by the pipeline) into a
directory::

    out_dir/
        index.html        self-contained page (figures embedded as base64 PNG)
        summary.json      ``ComparisonInputs.summary``
        figures/*.png     the same figures as files
        tables/*.csv      muscle_table, contact_table, timing_table, difference_windows, events

The directory is written into a staging sibling and renamed over ``out_dir`` only when complete,
so a failure leaves ``out_dir`` as it was. The "what this shows" section is generated from the
numbers (:func:`what_this_shows`).
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.atomic import atomic_write_json, staged_directory
from staticdyn.compare import figures

AP_COST_RATIO = 1000.0
"""A&P 2001 §4: "Conservatively, the dynamic solution required 1000 times more computation time
than either of the static solutions"."""

AP_WINDOW_NAMES = {(0.0, 30.0): "0–30 % (GMAXM vs HAMS after heel strike)",
                   (55.0, 62.0): "55–62 % (GMEDP/GMEDA before toe off)"}

SOLUTION_NAMES = {"dynamic": "dynamic", "ideal": "static, ideal", "flv": "static, FLV"}

_MUSCLE_HEADERS = {
    "rms_over_f0_ideal": "RMS/F0 ideal", "rms_over_f0_flv": "RMS/F0 FLV",
    "correlation_ideal": "r ideal", "correlation_flv": "r FLV",
    "peak_dynamic_n": "peak dyn. (N)", "peak_ideal_n": "peak ideal (N)",
    "peak_flv_n": "peak FLV (N)", "peak_time_dynamic_pct": "t peak dyn. (%)",
    "peak_time_ideal_pct": "t peak ideal (%)", "peak_time_flv_pct": "t peak FLV (%)",
}
_CONTACT_HEADERS = {
    "peak_dynamic_bw": "peak dyn. (BW)", "peak_ideal_bw": "peak ideal (BW)",
    "peak_flv_bw": "peak FLV (BW)", "ap_2001_peak_bw": "A&P 2001 peak (BW)",
    "rms_ideal_bw": "RMS ideal−dyn. (BW)", "rms_flv_bw": "RMS FLV−dyn. (BW)",
    "largest_difference_pct": "largest diff. at (% cycle)",
}
_TIMING_HEADERS = {"solve_seconds": "solve time (s)", "iterations": "iterations",
                   "status": "status", "max_residual": "max residual",
                   "dynamic_over_this": "dynamic ÷ this"}
_WINDOW_HEADERS = {"start_pct": "start (%)", "end_pct": "end (%)",
                   "mean_abs_difference_over_f0": "mean |ΔF|/F0"}


@dataclass
class ComparisonInputs:
    """Everything the comparison report shows, computed by the pipeline.

    All DataFrames are indexed by time (s) over the solved half cycle, unless stated otherwise;
    percent gait cycle is ``100 (t − t0) / (2 · half-cycle duration)``.

    Attributes
    ----------
    model_name : str
    body_weight : float
        N.
    max_isometric_force : dict
        Muscle → F0 (N).
    dynamic_muscle_forces : DataFrame
        (n_nodes, n_muscles) N, muscle-name columns.
    static_muscle_forces : dict
        ``{"ideal": ..., "flv": ...}``, (n_frames, n_muscles) N.
    dynamic_joint_moments : DataFrame
        (n_nodes, n_coordinates) N m, ``<coordinate>_moment`` columns.
    contact_bw : dict
        ``{"dynamic", "ideal", "flv"}`` → DataFrame with ``hip_r``, ``hip_l``, ``knee_r``,
        ``knee_l``, ``ankle_r``, ``ankle_l``: resultant joint contact force, body weights.
    vertical_grf : DataFrame
        (n_nodes, 2) N, columns ``right``, ``left``.
    muscle_table : DataFrame
        Index muscle; rms_over_f0_ideal, rms_over_f0_flv, correlation_ideal, correlation_flv,
        peak_dynamic_n, peak_ideal_n, peak_flv_n, peak_time_dynamic_pct, peak_time_ideal_pct,
        peak_time_flv_pct.
    contact_table : DataFrame
        Index joint (hip, knee, ankle); peak_dynamic_bw, peak_ideal_bw, peak_flv_bw,
        rms_ideal_bw, rms_flv_bw, largest_difference_pct.
    timing_table : DataFrame
        Index solution (dynamic, ideal, flv); solve_seconds, iterations, status, max_residual.
    events : dict
        ``heel_strike_right_pct``, ``toe_off_left_pct``, ``heel_strike_left_pct``,
        ``toe_off_right_pct`` (% gait cycle).
    difference_windows : DataFrame
        Index window label; start_pct, end_pct, mean_abs_difference_over_f0.
    summary : dict
        The summary.json document.
    notes : list of str
        Sentences for the "what this shows" section (e.g. model caveats).
    """

    model_name: str
    body_weight: float
    max_isometric_force: dict[str, float]
    dynamic_muscle_forces: pd.DataFrame
    static_muscle_forces: dict[str, pd.DataFrame]
    dynamic_joint_moments: pd.DataFrame
    contact_bw: dict[str, pd.DataFrame]
    vertical_grf: pd.DataFrame
    muscle_table: pd.DataFrame
    contact_table: pd.DataFrame
    timing_table: pd.DataFrame
    events: dict[str, float]
    difference_windows: pd.DataFrame
    summary: dict
    notes: list[str]


# --------------------------------------------------------------------------------------------
# numbers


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


def _cost_ratio(inputs: ComparisonInputs) -> float | None:
    ratio = inputs.summary.get("cost_ratio")
    if isinstance(ratio, dict):
        values = [float(v) for v in ratio.values() if isinstance(v, int | float)]
        return min(values) if values else None
    return None if ratio is None else float(ratio)


def _base_name(name: str) -> str:
    return name[:-2] if figures.mirror_name(name) is not None and name[-2:] in ("_r", "_l") \
        else name


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> float:
    return max(0.0, min(a[1], b[1]) - max(a[0], b[0]))


def _succeeded(status: object) -> bool:
    text = str(status).lower()
    return any(word in text for word in ("succe", "optimal", "solved", "converged")) \
        or text in ("ok", "0", "true")


def _join(items: list[str]) -> str:
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def what_this_shows(inputs: ComparisonInputs) -> list[str]:
    """The "what this shows" section as paragraphs of plain text, generated from the numbers:
    cost, which static solution is closer to the dynamic one, FLV-vs-ideal against
    static-vs-dynamic differences, where in the cycle they differ (against A&P's 0–30 % and
    55–62 %), contact peaks against A&P's 4.0 / 2.7 / 6.0 BW, and the lead's notes."""
    f = format_number
    paragraphs = []

    # -- cost
    timing = inputs.timing_table
    sentences = []
    ratio = _cost_ratio(inputs)
    if "dynamic" in timing.index and "solve_seconds" in timing.columns:
        seconds = float(timing.loc["dynamic", "solve_seconds"])
        statics = [f"{f(float(timing.loc[s, 'solve_seconds']))} s ({SOLUTION_NAMES[s]})"
                   for s in ("ideal", "flv") if s in timing.index]
        text = f"The dynamic solution took {f(seconds)} s"
        if statics:
            text += f" against {_join(statics)}"
        if ratio is not None:
            relation = "in line with" if ratio >= AP_COST_RATIO else "less than"
            text += (f": {f(ratio)}× the cost of static optimization, {relation} the ≥ 1000× "
                     "Anderson & Pandy reported")
        sentences.append(text + ".")
    failed = [f"{SOLUTION_NAMES.get(str(s), s)} ({timing.loc[s, 'status']})"
              for s in timing.index if "status" in timing.columns
              and not _succeeded(timing.loc[s, "status"])]
    if failed:
        sentences.append(f"Caution: not every solver reported success: {_join(failed)}.")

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
                     + _join([f"{name} ({f(float(value))} F0)" for name, value in worst.items()])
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
    if len(windows):
        described, matched = [], set()
        for label, row in windows.iterrows():
            span = (float(row["start_pct"]), float(row["end_pct"]))
            hits = [w for w in figures.AP_DIFFERENCE_WINDOWS if _overlap(span, w) > 0]
            matched.update(hits)
            where = (f"overlapping A&P's {_join([AP_WINDOW_NAMES[w] for w in hits])}" if hits
                     else "a window A&P did not report")
            described.append(f"{_pct(span[0])}–{_pct(span[1])} % {label} (mean |ΔF| "
                             f"{f(float(row['mean_abs_difference_over_f0']))} F0), {where}")
        sentences.append("Static and dynamic forces differ most at " + "; and at ".join(described)
                         + ".")
        missed = [AP_WINDOW_NAMES[w] for w in figures.AP_DIFFERENCE_WINDOWS if w not in matched]
        if missed:
            sentences.append(f"A&P's {_join(missed)} is not among them here.")
        else:
            sentences.append("Both of A&P's windows are reproduced.")
    curves = figures.difference_curves(inputs)
    sentences.append(
        f"Averaged over the muscles, the difference peaks at "
        f"{_pct(curves['ideal'].idxmax())} % of the cycle for the ideal and "
        f"{_pct(curves['flv'].idxmax())} % for the FLV solution "
        f"({f(float(curves['ideal'].max()))} and {f(float(curves['flv'].max()))} F0).")
    paragraphs.append(" ".join(sentences))

    # -- contact forces
    sentences = []
    contact = inputs.contact_table
    joints = [j for j in figures.CONTACT_JOINTS if j in contact.index]
    if joints:
        peaks = [f"{f(float(contact.loc[j, 'peak_dynamic_bw']))} BW at the {j}" for j in joints]
        references = [f"{figures.AP_PEAK_CONTACT_BW[j]:.1f}" for j in joints]
        shares = [100 * float(contact.loc[j, "peak_dynamic_bw"]) / figures.AP_PEAK_CONTACT_BW[j]
                  for j in joints]
        sentences.append(
            f"The dynamic solution's peak contact forces are {_join(peaks)}, against A&P's "
            f"{' / '.join(references)} BW ({' / '.join(f'{v:.0f} %' for v in shares)} of theirs).")
        deltas = {(j, s): float(contact.loc[j, f"peak_{s}_bw"] - contact.loc[j, "peak_dynamic_bw"])
                  for j in joints for s in ("ideal", "flv")}
        (joint, solution), delta = max(deltas.items(), key=lambda item: abs(item[1]))
        rms = contact.loc[joints, ["rms_ideal_bw", "rms_flv_bw"]].max(axis=1)
        worst_joint = str(rms.idxmax())
        at = float(contact.loc[worst_joint, "largest_difference_pct"])
        sentences.append(
            f"The static peaks lie within {f(abs(delta))} BW of the dynamic ones (largest: "
            f"{SOLUTION_NAMES[solution]} at the {joint}, {'+' if delta >= 0 else '−'}"
            f"{f(abs(delta))} BW); over the cycle the largest RMS difference is at the "
            f"{worst_joint} ({f(float(rms.max()))} BW), peaking at {_pct(at)} % of the cycle "
            "(A&P: knee 10–30 %, static ≈ 0.5 BW above dynamic; hip 55–62 %).")
    if inputs.notes:
        sentences.append("Model differences: " + " ".join(n.strip() for n in inputs.notes))
    if sentences:
        paragraphs.append(" ".join(sentences))
    return paragraphs


# --------------------------------------------------------------------------------------------
# tables


def _events_table(inputs: ComparisonInputs) -> pd.DataFrame:
    rows = dict(inputs.events)
    return pd.DataFrame({"percent_gait_cycle": list(rows.values())},
                        index=pd.Index(list(rows.keys()), name="event"))


def _contact_display(inputs: ComparisonInputs) -> pd.DataFrame:
    table = inputs.contact_table.copy()
    position = table.columns.get_loc("peak_flv_bw") + 1 if "peak_flv_bw" in table.columns \
        else len(table.columns)
    table.insert(position, "ap_2001_peak_bw",
                 [figures.AP_PEAK_CONTACT_BW.get(str(j), np.nan) for j in table.index])
    return table


def _timing_display(inputs: ComparisonInputs) -> pd.DataFrame:
    table = inputs.timing_table.copy()
    if "dynamic" in table.index and "solve_seconds" in table.columns:
        seconds = table["solve_seconds"].astype(float)
        table["dynamic_over_this"] = [float(seconds["dynamic"] / s) if s > 0 else np.nan
                                      for s in seconds]
        table.loc["dynamic", "dynamic_over_this"] = np.nan
    return table


def _html_table(table: pd.DataFrame, headers: dict[str, str], index_label: str) -> str:
    columns = list(table.columns)
    head = "".join(f"<th>{html.escape(headers.get(c, str(c)))}</th>" for c in columns)
    rows = []
    for label, row in table.iterrows():
        cells = "".join(f"<td>{html.escape(format_number(_python(row[c])))}</td>"
                        for c in columns)
        rows.append(f"<tr><th>{html.escape(str(label))}</th>{cells}</tr>")
    return (f'<table><thead><tr><th>{html.escape(index_label)}</th>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>")


def _python(value: object) -> object:
    """NumPy scalars → Python scalars (integral floats stay floats)."""
    if isinstance(value, np.generic):
        return value.item()
    return value


def _jsonable(value: object) -> object:
    """``value`` with NumPy scalars/arrays as Python ones and non-finite floats as None."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, pd.Series | pd.DataFrame):
        return _jsonable(value.to_dict())
    value = _python(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# --------------------------------------------------------------------------------------------
# the page


_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;color:#222;
max-width:1150px;margin:2em auto;padding:0 1em;line-height:1.45}
h1{font-size:1.55em;margin-bottom:.2em}h2{font-size:1.2em;margin-top:1.6em;
border-bottom:1px solid #ddd;padding-bottom:.2em}
.sub{color:#555;margin-top:0}
table{border-collapse:collapse;font-size:.86em;margin:.6em 0}
th,td{padding:3px 9px;text-align:right;border-bottom:1px solid #e4e4e4}
thead th{border-bottom:2px solid #999;background:#f6f6f6}
tbody th{text-align:left;font-weight:600}
figure{margin:1em 0}figcaption{font-size:.88em;color:#444}
img{max-width:100%;height:auto}
.findings p{max-width:60em}
code{font-size:.92em}
ol.protocol{padding-left:1.4em}ol.protocol li{margin:.15em 0}
"""


def _embed(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _protocol(inputs: ComparisonInputs) -> list[str]:
    summary = inputs.summary
    dynamic = summary.get("dynamic", {})
    objective = dynamic.get("objective")
    objective_text = (f"objective {format_number(_python(objective))}"
                      if isinstance(objective, int | float | np.number) and objective is not None
                      else f"objective: {objective}" if objective else "")
    nodes = len(inputs.dynamic_muscle_forces)
    frames = {s: len(t) for s, t in inputs.static_muscle_forces.items()}
    n_muscles = inputs.dynamic_muscle_forces.shape[1]
    frame_text = _join(sorted({str(v) for v in frames.values()}))
    return [
        f"<b>Dynamic optimization</b> of a symmetric half gait cycle of "
        f"<code>{html.escape(inputs.model_name)}</code> ({n_muscles} muscles, {nodes} nodes"
        + (f", {html.escape(objective_text)}" if objective_text else "") + ")"
        + (f": {html.escape(str(summary['protocol']))}" if summary.get("protocol") else "")
        + ".",
        f"Its kinematics and muscular joint moments are the input of <b>static optimization</b>"
        f" at {frame_text} frames (A&amp;P §2.3): minimize Σ a² subject to Σ F r = T "
        f"(Eqs 13–14), no activation dynamics.",
        "Two static solutions: <b>ideal</b> muscles F = a F0 (Eq. 11) and "
        "<b>force–length–velocity</b> (FLV) muscles F = a f(F0, l, v) (Eq. 12).",
        "Resultant hip, knee and ankle <b>contact forces</b> (body weights) from each "
        "solution's muscle forces.",
        "Compared per muscle (RMS/F0, correlation, peaks) and per joint; the right leg over the "
        "full cycle is the half cycle mirrored (second half = left side, shifted by 50 %).",
    ]


def _render_html(inputs: ComparisonInputs, pictures: list[tuple[str, Path, str]],
                 paragraphs: list[str]) -> str:
    f = format_number
    ratio = _cost_ratio(inputs)
    ratio_text = (f"<p>Cost ratio (dynamic / static solve time): <b>{f(ratio)}×</b>; "
                  f"Anderson &amp; Pandy (2001): ≥ 1000×.</p>" if ratio is not None else "")
    statics = [(label, inputs.summary.get(key, {}))
               for key, label in (("static_ideal", "ideal"), ("static_flv", "FLV"))]
    residuals = "; ".join(
        f"{label}: {f(_python(entry['max_moment_residual']))} N m"
        for label, entry in statics if isinstance(entry, dict) and "max_moment_residual" in entry)
    residual_text = (f"<p>Largest joint-moment residual of static optimization "
                     f"(Σ F r − T): {html.escape(residuals)}.</p>" if residuals else "")
    figure_html = "\n".join(
        f'<figure id="{html.escape(path.stem)}"><h3>{html.escape(title)}</h3>'
        f"{_embed(path, title)}<figcaption>{html.escape(caption)} "
        f'(<a href="figures/{html.escape(path.name)}">figures/{html.escape(path.name)}</a>)'
        f"</figcaption></figure>" for title, path, caption in pictures)
    protocol = "".join(f"<li>{line}</li>" for line in _protocol(inputs))
    findings = "".join(f"<p>{html.escape(p, quote=False)}</p>" for p in paragraphs)
    title = f"Static vs dynamic optimization of gait — {inputs.model_name}"
    links = ", ".join(f'<a href="tables/{n}.csv">{n}.csv</a>'
                      for n in ("muscle_table", "contact_table", "timing_table",
                                "difference_windows", "events"))
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>
<h1>{html.escape(title)}</h1>
<p class="sub">A replication of Anderson &amp; Pandy (2001), <i>Static and dynamic optimization
solutions for gait are practically equivalent</i>, J. Biomech. 34:153–161. Body weight
{f(float(inputs.body_weight))} N.</p>
<h2>Protocol</h2>
<ol class="protocol">{protocol}</ol>
<h2>Solvers and timing</h2>
{_html_table(_timing_display(inputs), _TIMING_HEADERS, "solution")}
{ratio_text}{residual_text}
<h2>Comparison</h2>
<h3>Joint contact forces</h3>
{_html_table(_contact_display(inputs), _CONTACT_HEADERS, "joint")}
<h3>Where static and dynamic muscle forces differ most</h3>
{_html_table(inputs.difference_windows, _WINDOW_HEADERS, "window")}
<h3>Muscle forces (static vs dynamic, per muscle)</h3>
{_html_table(inputs.muscle_table, _MUSCLE_HEADERS, "muscle")}
<h3>Gait events</h3>
{_html_table(_events_table(inputs), {"percent_gait_cycle": "% gait cycle"}, "event")}
<h2>Figures</h2>
{figure_html}
<h2>What this shows</h2>
<div class="findings">{findings}</div>
<p class="sub">Tables as CSV: {links}; <a href="summary.json">summary.json</a>.</p>
</body></html>
"""


def _muscle_groups(inputs: ComparisonInputs, per_figure: int = 12) -> list[list[str]]:
    """Right-leg muscles in figures of at most ``per_figure`` panels, evenly split."""
    muscles = figures.right_leg_muscles(list(inputs.dynamic_muscle_forces.columns))
    count = max(1, math.ceil(len(muscles) / per_figure))
    size = math.ceil(len(muscles) / count)
    return [muscles[i:i + size] for i in range(0, len(muscles), size)]


def _check(inputs: ComparisonInputs) -> None:
    missing = [k for k in ("ideal", "flv") if k not in inputs.static_muscle_forces]
    missing += [f"contact_bw[{k!r}]" for k in ("dynamic", "ideal", "flv")
                if k not in inputs.contact_bw]
    if missing:
        raise ValueError(f"ComparisonInputs lacks {', '.join(missing)}")
    for name, table, columns in (
            ("muscle_table", inputs.muscle_table, _MUSCLE_HEADERS),
            ("contact_table", inputs.contact_table,
             {k: v for k, v in _CONTACT_HEADERS.items() if k != "ap_2001_peak_bw"}),
            ("difference_windows", inputs.difference_windows, _WINDOW_HEADERS)):
        absent = [c for c in columns if c not in table.columns]
        if absent:
            raise ValueError(f"{name} lacks columns {', '.join(absent)}")


def write_report(inputs: ComparisonInputs, out_dir: str | Path) -> Path:
    """Write the comparison report into ``out_dir`` (replaced atomically) and return the path
    of its ``index.html``.

    Writes ``tables/*.csv`` (full precision), ``summary.json``, ``figures/*.png``
    (joint_moments, muscle_forces[_N], contact_forces, differences) and ``index.html``, which
    embeds the figures and shows the tables with 3 significant digits.
    """
    _check(inputs)
    out_dir = Path(out_dir)
    with staged_directory(out_dir) as staging:
        tables = staging / "tables"
        pictures_dir = staging / "figures"
        tables.mkdir()
        pictures_dir.mkdir()
        inputs.muscle_table.rename_axis(inputs.muscle_table.index.name or "muscle").to_csv(
            tables / "muscle_table.csv")
        inputs.contact_table.rename_axis(inputs.contact_table.index.name or "joint").to_csv(
            tables / "contact_table.csv")
        inputs.timing_table.rename_axis(inputs.timing_table.index.name or "solution").to_csv(
            tables / "timing_table.csv")
        inputs.difference_windows.rename_axis(
            inputs.difference_windows.index.name or "window").to_csv(
            tables / "difference_windows.csv")
        _events_table(inputs).to_csv(tables / "events.csv")
        atomic_write_json(staging / "summary.json", _jsonable(inputs.summary))

        pictures: list[tuple[str, Path, str]] = []
        path = figures.joint_moments_figure(inputs, pictures_dir / "joint_moments.png")
        pictures.append(("Joint moments (A&P Figs 3–4)", path,
                         "Muscle moments of the dynamic solution about the right hip, knee and "
                         "ankle, N m per kg body mass; the input of both static problems."))
        groups = _muscle_groups(inputs)
        for i, muscles in enumerate(groups, start=1):
            name = "muscle_forces.png" if len(groups) == 1 else f"muscle_forces_{i}.png"
            path = figures.muscle_forces_figure(inputs, pictures_dir / name, muscles)
            suffix = "" if len(groups) == 1 else f" ({i}/{len(groups)})"
            pictures.append((f"Muscle forces (A&P Figs 5–6){suffix}", path,
                             "Right-leg muscle forces / F0: dynamic solution (line), static "
                             "FLV (circles) and ideal (triangles) solutions."))
        path = figures.contact_forces_figure(inputs, pictures_dir / "contact_forces.png")
        pictures.append(("Joint contact forces (A&P Fig. 7)", path,
                         "Resultant right hip, knee and ankle contact forces in body weights; "
                         "dotted: A&P's peaks (3-D, 54-muscle model)."))
        path = figures.differences_figure(inputs, pictures_dir / "differences.png")
        pictures.append(("Where the solutions differ", path,
                         "Mean over the right-leg muscles of |F_static − F_dynamic| / F0; "
                         "shaded: the largest-difference windows; hatched: A&P's."))
        paragraphs = what_this_shows(inputs)
        (staging / "index.html").write_text(_render_html(inputs, pictures, paragraphs),
                                            encoding="utf-8")
    return out_dir / "index.html"


__all__ = ["AP_COST_RATIO", "ComparisonInputs", "format_number", "what_this_shows",
           "write_report"]
