"""The static-vs-dynamic optimization comparison report (Anderson & Pandy 2001).

:func:`write_report` turns a :class:`ComparisonInputs` (computed by the pipeline) into a
directory::

    out_dir/
        index.html        self-contained page (figures embedded as base64 PNG / GIF)
        summary.json      ``ComparisonInputs.summary``
        figures/*.png     the same figures as files (with the dynamic solution's directory
                          also its stick-figure strip and animation.gif, staticdyn.animation)
        dynamic/          that directory, when the pipeline solved it
        tables/*.csv      muscle_table, contact_table, timing_table, difference_windows, events,
                          contact_bw_<solution> (the resultants over time)
        <name>/           a measured trial's solution directories (dynamic, static_ideal,
                          static_flv: what ``staticdyn dynamic-inverse`` / ``static`` write)

The directory is written into a staging sibling and renamed over ``out_dir`` only when complete,
so a failure leaves ``out_dir`` as it was. What it renders: :class:`ComparisonInputs`
(:mod:`.inputs`), the generated text (:mod:`.text`: "what this shows" from the numbers) and the
figures (:mod:`.figures`).
"""

from __future__ import annotations

import html
import math
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.atomic import atomic_write_json, staged_directory
from staticdyn.compare import figures
from staticdyn.compare.anderson_pandy_2001 import PEAK_CONTACT_BW
from staticdyn.compare.inputs import ComparisonInputs
from staticdyn.compare.muscle_groups import (
    ANDERSON_PANDY_GROUPS,
    group_f0,
    group_forces,
    mapping_table,
)
from staticdyn.compare.page import embed_png
from staticdyn.compare.text import cost_ratio, format_number, join, what_this_shows
from staticdyn.compare.timeline import Timeline, timeline_of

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
_FINDING_HEADERS = {"anderson_pandy_2001": "A&P 2001", "dynamic": "dynamic",
                    "ideal": "static ideal", "flv": "static FLV",
                    "ours_vs_theirs": "ours vs A&P", "reason": "why it may differ"}
_GROUP_HEADERS = {"description": "A&P's muscles", "gait2354_muscles": "gait2354 muscles",
                  "anderson_pandy_figure": "A&P figure", "note": "note"}
_MEASURED_HEADERS = {"correlation": "r", "rms": "RMS", "unit": "unit",
                     "peak_predicted": "peak predicted", "peak_subject01": "peak subject01"}
_WINDOW_HEADERS = {"start_pct": "start (%)", "end_pct": "end (%)",
                   "mean_abs_difference_over_f0": "mean |ΔF|/F0"}


# --------------------------------------------------------------------------------------------
# tables


def _on(headers: dict[str, str], timeline: Timeline) -> dict[str, str]:
    """``headers`` for the timeline's position columns: a trial's ``*_s`` in s for the cycle's
    ``*_pct`` in %."""
    if timeline.is_cycle:
        return headers
    return {(k[:-4] + "_s" if k.endswith("_pct") else k):
            v.replace("(% cycle)", "(s)").replace("(%)", "(s)") for k, v in headers.items()}


def _events_table(inputs: ComparisonInputs) -> pd.DataFrame:
    rows = dict(inputs.events)
    return pd.DataFrame({timeline_of(inputs).position_column: list(rows.values())},
                        index=pd.Index(list(rows.keys()), name="event"))


def _contact_display(inputs: ComparisonInputs) -> pd.DataFrame:
    table = inputs.contact_table.copy()
    position = table.columns.get_loc("peak_flv_bw") + 1 if "peak_flv_bw" in table.columns \
        else len(table.columns)
    table.insert(position, "ap_2001_peak_bw",
                 [PEAK_CONTACT_BW.get(str(j), np.nan) for j in table.index])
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


def _protocol(inputs: ComparisonInputs) -> list[str]:
    if inputs.protocol is not None:
        return list(inputs.protocol)
    summary = inputs.summary
    dynamic = summary.get("dynamic", {})
    objective = dynamic.get("objective")
    objective_text = (f"objective {format_number(_python(objective))}"
                      if isinstance(objective, int | float | np.number) and objective is not None
                      else f"objective: {objective}" if objective else "")
    nodes = len(inputs.dynamic_muscle_forces)
    frames = {s: len(t) for s, t in inputs.static_muscle_forces.items()}
    n_muscles = inputs.dynamic_muscle_forces.shape[1]
    frame_text = join(sorted({str(v) for v in frames.values()}))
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
    ratio = cost_ratio(inputs)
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
        f"{embed_png(path, title)}<figcaption>{html.escape(caption)} "
        f'(<a href="figures/{html.escape(path.name)}">figures/{html.escape(path.name)}</a>)'
        f"</figcaption></figure>" for title, path, caption in pictures)
    protocol = "".join(f"<li>{line}</li>" for line in _protocol(inputs))
    findings = "".join(f"<p>{html.escape(p, quote=False)}</p>" for p in paragraphs)
    title = f"Static vs dynamic optimization of gait — {inputs.model_name}"
    names = ["muscle_table", "contact_table", "timing_table", "difference_windows", "events"]
    names += [n for n, present in (("findings", inputs.findings is not None),
                                   ("muscle_groups", bool(inputs.muscle_groups)),
                                   ("against_subject01", inputs.measured is not None))
              if present]
    names += [f"contact_bw_{label}" for label in inputs.contact_bw]
    links = ", ".join(f'<a href="tables/{n}.csv">{n}.csv</a>' for n in names)
    links += "".join(f'; <a href="{html.escape(n)}/">{html.escape(n)}/</a>'
                     for n in inputs.solution_directories)
    extra = _extra_sections(inputs)
    timeline = timeline_of(inputs)
    paper = ("Anderson &amp; Pandy (2001), <i>Static and dynamic optimization solutions for "
             "gait are practically equivalent</i>, J. Biomech. 34:153–161")
    if timeline.is_cycle:
        sub = f"A replication of {paper}."
    else:
        trial = html.escape(str(inputs.summary.get("trial", "the trial")))
        title = f"Static vs dynamic optimization of a measured trial — {inputs.model_name}"
        sub = (f"The comparison of {paper}, on the measured motion <code>{trial}</code> "
               f"({timeline.span}).")
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>
<h1>{html.escape(title)}</h1>
<p class="sub">{sub} Body weight {f(float(inputs.body_weight))} N.</p>
<h2>Protocol</h2>
<ol class="protocol">{protocol}</ol>
<h2>Solvers and timing</h2>
{_html_table(_timing_display(inputs), _TIMING_HEADERS, "solution")}
{ratio_text}{residual_text}
{extra}
<h2>Comparison</h2>
<h3>Joint contact forces</h3>
{_html_table(_contact_display(inputs), _on(_CONTACT_HEADERS, timeline), "joint")}
<h3>Where static and dynamic muscle forces differ most</h3>
{_html_table(inputs.difference_windows, _on(_WINDOW_HEADERS, timeline), "window")}
<h3>Muscle forces (static vs dynamic, per muscle)</h3>
{_html_table(inputs.muscle_table, _on(_MUSCLE_HEADERS, timeline), "muscle")}
<h3>Gait events</h3>
{_html_table(_events_table(inputs), {"percent_gait_cycle": "% gait cycle",
                                     "time_s": "time (s)"}, "event")}
<h2>Figures</h2>
{figure_html}
<h2>What this shows</h2>
<div class="findings">{findings}</div>
<p class="sub">Tables as CSV: {links}; <a href="summary.json">summary.json</a>.</p>
</body></html>
"""


def _extra_sections(inputs: ComparisonInputs) -> str:
    """The predicted walk, A&P's findings beside ours, the walk against subject01 and the
    muscle-group mapping, for the parts the inputs have."""
    parts = []
    walk = _walk_table(inputs)
    if len(walk) and "speed_m_per_s" in inputs.dynamic_summary:
        parts.append("<h2>The predicted walk</h2>\n<p>From the dynamic solution's "
                     "<code>summary.json</code> (in <code>dynamic/</code> when this report "
                     "solved it); speed, stance and ground reactions emerge from the "
                     "optimization, none is imposed.</p>\n"
                     + _html_table(walk, {"value": "value",
                                          "expected": "expected of human walking"}, "measure"))
    if inputs.measured is not None:
        parts.append("<h3>Against subject01 walk1 (full cycle, right leg)</h3>\n"
                     + _html_table(inputs.measured.table, _MEASURED_HEADERS, "quantity"))
    if inputs.findings is not None:
        parts.append("<h2>Anderson &amp; Pandy's findings beside ours</h2>\n"
                     + _html_table(inputs.findings, _FINDING_HEADERS, "finding"))
    if inputs.muscle_groups:
        parts.append("<h2>Muscle groups (A&amp;P Fig. 2) and gait2354's muscles</h2>\n"
                     + _html_table(mapping_table(list(inputs.max_isometric_force)),
                                   _GROUP_HEADERS, "group"))
    return "\n".join(parts)


def _muscle_groups(inputs: ComparisonInputs, per_figure: int = 12) -> list[list[str]]:
    """Right-leg muscles in figures of at most ``per_figure`` panels, evenly split."""
    muscles = figures.right_leg_muscles(list(inputs.dynamic_muscle_forces.columns))
    count = max(1, math.ceil(len(muscles) / per_figure))
    size = math.ceil(len(muscles) / count)
    return [muscles[i:i + size] for i in range(0, len(muscles), size)]


def _walk_table(inputs: ComparisonInputs) -> pd.DataFrame:
    """The dynamic solution's walk (its summary.json) beside what human walking shows
    (subject01's and the ranges of healthy gait), where the summary has them (3-D)."""
    d = inputs.dynamic_summary
    grf = d.get("vertical_grf") or {}
    sagittal = d.get("sagittal_vs_subject01") or {}
    rows = {
        "average speed (m/s)": (d.get("speed_m_per_s"), "1.0–1.6"),
        "stride length (m)": (d.get("stride_length_m"), ""),
        "stance (fraction of the cycle, right vertical > 20 N)": (
            d.get("stance_fraction"), "0.55–0.68 (subject01 ≈ 0.64)"),
        "vertical GRF, first peak (BW)": (grf.get("first_peak_bw"), "1.0–1.4"),
        "vertical GRF, mid-stance minimum (BW)": (grf.get("midstance_minimum_bw"),
                                                  "below both peaks"),
        "vertical GRF, second peak (BW)": (grf.get("second_peak_bw"), "1.0–1.4"),
        "cost of transport (J/(kg m))": (d.get("cost_of_transport_j_per_kg_m"), ""),
        "peak ligament torque (N m)": (d.get("ligament_torque_peak_n_m"),
                                       str(d.get("ligament_torque_peak_axis") or "")),
        "regularization share of the objective": (d.get("regularization_share"), "< 0.05"),
        "max skeletal residual (N m)": (d.get("max_skeletal_residual"), "≤ 1"),
        "max constraint violation": (d.get("max_constraint_violation"), "≤ 1e-4"),
    }
    for name, fit in sagittal.items():
        rows[f"{name} vs subject01: r"] = (fit.get("correlation"), "≥ 0.8")
        rows[f"{name} vs subject01: RMS (deg)"] = (fit.get("rms_degrees"), "≤ 10")
    rows = {k: v for k, v in rows.items() if v[0] is not None}
    return pd.DataFrame({"value": [v[0] for v in rows.values()],
                         "expected": [v[1] for v in rows.values()]},
                        index=pd.Index(list(rows), name="measure"))


def grouped_inputs(inputs: ComparisonInputs) -> ComparisonInputs:
    """``inputs`` with A&P's muscle groups in place of the muscles: each group's force is
    the sum of its muscles', its F0 the sum of theirs (:mod:`.muscle_groups`)."""
    groups = inputs.muscle_groups or {}
    return replace(inputs, max_isometric_force=group_f0(inputs.max_isometric_force, groups),
                   dynamic_muscle_forces=group_forces(inputs.dynamic_muscle_forces, groups),
                   static_muscle_forces={k: group_forces(v, groups)
                                         for k, v in inputs.static_muscle_forces.items()})


def _muscle_figures(inputs: ComparisonInputs, directory: Path
                    ) -> list[tuple[str, Path, str]]:
    """Muscle-force figures: by A&P's groups (Figs 5 and 6, and the trunk) when the model has
    them, else one panel per right-leg muscle."""
    pictures: list[tuple[str, Path, str]] = []
    caption = ("Right-leg muscle forces / F0: dynamic solution (line), static FLV (circles) "
               "and ideal (triangles) solutions.")
    if inputs.muscle_groups:
        grouped = grouped_inputs(inputs)
        for figure, name, title in (
                (5, "muscle_groups_hip_knee", "Muscles spanning the hip and knee (A&P Fig. 5)"),
                (6, "muscle_groups_ankle", "Muscles spanning the ankle (A&P Fig. 6)"),
                (0, "muscle_groups_trunk", "Trunk muscles (not shown by A&P)")):
            names = [f"{g.name}_r" for g in ANDERSON_PANDY_GROUPS
                     if g.figure == figure and f"{g.name}_r" in inputs.muscle_groups]
            if not names:
                continue
            path = figures.muscle_forces_figure(
                grouped, directory / f"{name}.png", names,
                title=f"{title}: force / Σ F0 of the group — {inputs.model_name}")
            pictures.append((title, path, caption + " A group's force is the sum of its "
                             "gait2354 muscles' (the muscle-group table)."))
        return pictures
    groups = _muscle_groups(inputs)
    for i, muscles in enumerate(groups, start=1):
        name = "muscle_forces.png" if len(groups) == 1 else f"muscle_forces_{i}.png"
        path = figures.muscle_forces_figure(inputs, directory / name, muscles)
        suffix = "" if len(groups) == 1 else f" ({i}/{len(groups)})"
        pictures.append((f"Muscle forces (A&P Figs 5–6){suffix}", path, caption))
    return pictures


def _check(inputs: ComparisonInputs) -> None:
    missing = [k for k in ("ideal", "flv") if k not in inputs.static_muscle_forces]
    missing += [f"contact_bw[{k!r}]" for k in ("dynamic", "ideal", "flv")
                if k not in inputs.contact_bw]
    if missing:
        raise ValueError(f"ComparisonInputs lacks {', '.join(missing)}")
    timeline = timeline_of(inputs)
    for name, table, columns in (
            ("muscle_table", inputs.muscle_table, _on(_MUSCLE_HEADERS, timeline)),
            ("contact_table", inputs.contact_table,
             {k: v for k, v in _on(_CONTACT_HEADERS, timeline).items()
              if k != "ap_2001_peak_bw"}),
            ("difference_windows", inputs.difference_windows,
             _on(_WINDOW_HEADERS, timeline))):
        absent = [c for c in columns if c not in table.columns]
        if absent:
            raise ValueError(f"{name} lacks columns {', '.join(absent)}")


def _motion_pictures(dynamic: Path, pictures_dir: Path) -> list[tuple[str, Path, str]]:
    """The dynamic solution's stick-figure strip and animation (made in its directory if the
    solve did not, as ``staticdyn animate`` does), copied among the figures."""
    from staticdyn.animation import (
        ANIMATION_FILE,
        STRIP_FILE,
        solution_motion,
        write_motion_figures,
    )

    if not ((dynamic / STRIP_FILE).is_file() and (dynamic / ANIMATION_FILE).is_file()):
        write_motion_figures(solution_motion(dynamic), dynamic)
    strip = Path(shutil.copy(dynamic / STRIP_FILE, pictures_dir / STRIP_FILE))
    gif = Path(shutil.copy(dynamic / ANIMATION_FILE, pictures_dir / ANIMATION_FILE))
    return [("The predicted walk", gif,
             "The dynamic solution's full gait cycle (a half cycle and its mirror image), "
             "sagittal and, in 3-D, frontal; arrows: each foot's ground reaction at its centre "
             "of pressure; circles: the contact spheres."),
            ("The predicted walk, frame by frame", strip,
             "Eight poses evenly spaced over the cycle, the same drawing.")]


def write_report(inputs: ComparisonInputs, out_dir: str | Path) -> Path:
    """Write the comparison report into ``out_dir`` (replaced atomically) and return the path
    of its ``index.html``.

    Writes ``tables/*.csv`` (full precision), ``summary.json``, ``figures/*.png``
    (joint_moments, muscle_forces[_N], contact_forces, differences; with the dynamic
    solution's directory, its ``stick_figure.png`` and ``animation.gif``), the
    ``solution_directories`` and ``index.html``, which embeds the figures and shows the tables
    with 3 significant digits.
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
        if inputs.findings is not None:
            inputs.findings.to_csv(tables / "findings.csv")
        if inputs.muscle_groups:
            mapping_table(list(inputs.max_isometric_force)).to_csv(tables / "muscle_groups.csv")
        if inputs.measured is not None:
            inputs.measured.table.to_csv(tables / "against_subject01.csv")
        for label, table in inputs.contact_bw.items():
            table.rename_axis(table.index.name or "time").to_csv(
                tables / f"contact_bw_{label}.csv")
        if inputs.dynamic_directory is not None:
            shutil.copytree(inputs.dynamic_directory, staging / "dynamic")
        for name, directory in inputs.solution_directories.items():
            shutil.copytree(directory, staging / name)
        atomic_write_json(staging / "summary.json", _jsonable(inputs.summary))

        cycle = timeline_of(inputs).is_cycle
        pictures: list[tuple[str, Path, str]] = []
        if inputs.dynamic_directory is not None:
            pictures += _motion_pictures(staging / "dynamic", pictures_dir)
        path = figures.joint_moments_figure(inputs, pictures_dir / "joint_moments.png")
        pictures.append(("Joint moments (A&P Figs 3–4)", path,
                         "Muscle moments of the dynamic solution about the right hip, knee and "
                         "ankle, N m per kg body mass; the input of both static problems."
                         if cycle else
                         "Inverse-dynamics moments about the right hip, knee and ankle, N m per "
                         "kg body mass: what the dynamic and both static solutions meet."))
        pictures += _muscle_figures(inputs, pictures_dir)
        path = figures.contact_forces_figure(inputs, pictures_dir / "contact_forces.png")
        pictures.append(("Joint contact forces (A&P Fig. 7)", path,
                         ("Resultant right hip, knee and ankle contact forces in body weights; "
                          if cycle else "Resultant hip, knee and ankle contact forces in body "
                          "weights, right leg (top) and left leg (bottom); ")
                         + "dotted: A&P's peaks (3-D, 54-muscle model)."))
        path = figures.differences_figure(inputs, pictures_dir / "differences.png")
        pictures.append(("Where the solutions differ", path,
                         "Mean over the right-leg muscles of |F_static − F_dynamic| / F0; "
                         "shaded: the largest-difference windows; hatched: A&P's." if cycle
                         else "Mean over all muscles of |F_static − F_dynamic| / F0; shaded: "
                         "the largest-difference windows."))
        if inputs.measured is not None:
            from staticdyn.compare.measured_figures import (
                ground_reactions_figure,
                joint_angles_figure,
            )

            path = joint_angles_figure(inputs, pictures_dir / "joint_angles.png")
            pictures.insert(0, ("Joint angles vs subject01 (A&P Fig. 3)", path,
                                "Right hip, knee and ankle angles of the dynamic solution "
                                "(line) and subject01 walk1's inverse kinematics (dashed), "
                                "degrees, OpenSim conventions."))
            path = ground_reactions_figure(inputs, pictures_dir / "ground_reactions.png")
            pictures.insert(1, ("Ground reactions vs force plates", path,
                                "Right foot's vertical and fore–aft ground reaction of the "
                                "dynamic solution (line) and subject01's force plates "
                                "(dashed), body weights."))
        paragraphs = what_this_shows(inputs)
        (staging / "index.html").write_text(_render_html(inputs, pictures, paragraphs),
                                            encoding="utf-8")
    return out_dir / "index.html"


__all__ = ["ComparisonInputs", "format_number", "what_this_shows", "write_report"]
