"""The trial report (``staticdyn trial-report``): the static half of the pipeline on a built-in
trial.

Inverse dynamics, muscle analysis (muscle-tendon lengths, moment arms), static optimization
(ideal and FLV muscles) and joint contact forces of a built-in trial (subject01 walk1 by
default), with their figures, tables and timings, in one self-contained page. The
static-vs-dynamic comparison of Anderson & Pandy (2001) is the other report
(:mod:`staticdyn.compare.report`, ``staticdyn report``); a later issue folds this one into the
report of a user's trial.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.atomic import atomic_write_json, staged_directory
from staticdyn.compare.page import embed_png
from staticdyn.inverse_dynamics import inverse_dynamics
from staticdyn.io.trials import load_trial
from staticdyn.model.builtin import load_model
from staticdyn.muscle_analysis import muscle_analysis, summary

JOINT_MOMENTS = ("hip_flexion_r_moment", "hip_adduction_r_moment", "knee_angle_r_moment",
                 "ankle_angle_r_moment", "lumbar_extension_moment", "pelvis_ty_force")


def _figure_moments(table: pd.DataFrame, body_mass: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = [c for c in JOINT_MOMENTS if c in table.columns]
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), sharex=True, constrained_layout=True)
    for ax, column in zip(axes.flat, columns, strict=False):
        unit = "N m/kg" if column.endswith("_moment") else "N/kg"
        ax.plot(table.index, table[column] / body_mass, color="C0", lw=1.8)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_title(column.replace("_", " "), fontsize=10)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle("Inverse dynamics, subject01 walk1 (per kg body mass)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _figure_moment_arms(moment_arms: dict[str, pd.DataFrame], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    coordinates = [c for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")
                   if c in moment_arms]
    fig, axes = plt.subplots(1, len(coordinates), figsize=(12, 4), constrained_layout=True)
    for ax, coordinate in zip(np.atleast_1d(axes), coordinates, strict=False):
        table = moment_arms[coordinate]
        spanning = [m for m in table.columns if np.abs(table[m]).max() > 1e-4]
        for muscle in spanning:
            ax.plot(table.index, table[muscle] * 100, lw=1.2, label=muscle)
        ax.set_title(f"moment arms about {coordinate}", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("moment arm (cm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=2)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _figure_contact(contact: dict[str, pd.DataFrame], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    joints = ("hip", "knee", "ankle")
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), sharey=True, constrained_layout=True)
    styles = {"flv": ("C0", "-"), "ideal": ("C1", "--")}
    for ax, joint in zip(axes, joints, strict=True):
        for muscles, table in contact.items():
            color, line = styles[muscles]
            for side, alpha in (("r", 1.0), ("l", 0.45)):
                column = f"{joint}_{side}"
                if column in table.columns:
                    ax.plot(table.index, table[column], color=color, ls=line, alpha=alpha,
                            label=f"{muscles}, {'right' if side == 'r' else 'left'}")
        ax.set_title(f"{joint} contact force", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("resultant (body weights)")
    axes[-1].legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _embed(path: Path) -> str:
    return embed_png(path, path.stem, style="max-width:100%")


def trial_report(out: str | Path, *, model_name: str = "subject01_gait2354",
                   trial_name: str = "subject01_walk1", lowpass: float = 6.0,
                   start: float = 0.5, end: float = 1.6,
                   progress: Callable[[str], None] | None = None) -> Path:
    """Run inverse dynamics, muscle analysis, static optimization and joint contact forces on a
    built-in trial and write the report into ``out`` (replaced atomically).

    Returns the path of ``index.html``.
    """
    say = progress or (lambda _: None)
    out = Path(out)
    say(f"[1/5] loading model {model_name} and trial {trial_name}")
    model = load_model(model_name)
    trial = load_trial(trial_name)
    say(f"[2/5] inverse dynamics, {start}-{end} s, low-pass {lowpass} Hz")
    started = time.perf_counter()
    dynamics = inverse_dynamics(model, trial.coordinates, trial.external_loads, lowpass=lowpass,
                                start=start, end=end)
    id_seconds = time.perf_counter() - started
    say("[3/5] muscle analysis (lengths, moment arms)")
    started = time.perf_counter()
    analysis = muscle_analysis(model, trial.coordinates, lowpass=lowpass, start=start, end=end,
                               fibers=False)  # the page shows lengths and moment arms only
    ma_seconds = time.perf_counter() - started

    say("[4/5] static optimization (ideal and FLV muscles) and joint contact forces")
    from staticdyn.joint_contact import joint_contact_forces
    from staticdyn.static.solve import static_optimization

    static = {}
    contact = {}
    for muscles in ("ideal", "flv"):
        static[muscles] = static_optimization(
            model, trial.coordinates, loads=trial.external_loads, muscles=muscles,
            reserves=trial.reserves, lowpass=lowpass, start=start, end=end)
        contact[muscles] = joint_contact_forces(
            model, static[muscles].kinematics, static[muscles].forces, trial.external_loads,
            reserves=static[muscles].problem.reserves).fig7()
    say("[5/5] writing figures, tables and index.html")
    with staged_directory(out) as staging:
        (staging / "figures").mkdir()
        (staging / "tables").mkdir()
        dynamics.to_sto(staging / "tables" / "inverse_dynamics.sto")
        dynamics.generalized_forces.to_csv(staging / "tables" / "inverse_dynamics.csv")
        muscles = summary(analysis)
        muscles.to_csv(staging / "tables" / "muscle_summary.csv")
        analysis.lengths.to_csv(staging / "tables" / "muscle_tendon_lengths.csv")
        _figure_moments(dynamics.generalized_forces, model.total_mass,
                        staging / "figures" / "joint_moments.png")
        _figure_moment_arms(analysis.moment_arms, staging / "figures" / "moment_arms.png")
        _figure_contact(contact, staging / "figures" / "joint_contact.png")
        for muscles, solution in static.items():
            solution.forces.to_csv(staging / "tables" / f"static_{muscles}_forces.csv")
            contact[muscles].to_csv(staging / "tables" / f"joint_contact_{muscles}_bw.csv")
        peaks = dynamics.generalized_forces.abs().max().sort_values(ascending=False)
        document = {
            "kind": "trial",
            "model": model_name,
            "trial": trial_name,
            "frames": len(dynamics.generalized_forces),
            "time_range_s": [float(dynamics.kinematics.time[0]),
                             float(dynamics.kinematics.time[-1])],
            "inverse_dynamics_seconds": id_seconds,
            "muscle_analysis_seconds": ma_seconds,
            "peak_generalized_forces": {k: float(v) for k, v in peaks.items()},
            "static": {m: sol.summary() for m, sol in static.items()},
            "contact_peak_bw": {m: {k: float(v) for k, v in c.max().items()}
                                for m, c in contact.items()},
        }
        atomic_write_json(staging / "summary.json", document)
        rows = "".join(f"<tr><td>{k}</td><td>{v:.2f}</td></tr>" for k, v in peaks.head(12).items())
        html = f"""<!doctype html><html><head><meta charset="utf-8">
<title>staticdyn trial report: {trial_name}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto}}
td{{padding:2px 10px}}</style></head><body>
<h1>staticdyn — trial report</h1>
<p>The static half of the pipeline on a built-in trial (the static-vs-dynamic comparison of
Anderson &amp; Pandy (2001) is <code>staticdyn report</code>):
inverse dynamics, muscle analysis, static optimization and joint contact forces of
<code>{trial_name}</code> with model
<code>{model_name}</code> ({model.summary()}), {start}–{end} s, coordinates low-pass filtered
at {lowpass} Hz as OpenSim's tools do.</p>
<p>{len(dynamics.generalized_forces)} frames. Inverse dynamics took {id_seconds:.2f} s and
muscle analysis {ma_seconds:.2f} s in this run (including building the model functions).</p>
<h2>Generalized forces</h2>{_embed(staging / "figures" / "joint_moments.png")}
<h3>Largest |generalized force| over the trial</h3>
<table><tr><th>coordinate</th><th>peak (N m or N)</th></tr>{rows}</table>
<h2>Joint contact forces (static optimization)</h2>
{_embed(staging / "figures" / "joint_contact.png")}
<p>Static optimization (Σ a², OpenSim's CMC reserves and residuals):
ideal muscles {static["ideal"].message}; FLV muscles {static["flv"].message}.
Peak resultants (FLV): {", ".join(f"{k} {v:.2f} BW" for k, v in contact["flv"].max().items())}.</p>
<h2>Moment arms</h2>{_embed(staging / "figures" / "moment_arms.png")}
<p>Tables: <code>tables/inverse_dynamics.sto</code>, <code>tables/muscle_summary.csv</code>,
<code>tables/muscle_tendon_lengths.csv</code>.</p>
</body></html>
"""
        (staging / "index.html").write_text(html)
    return out / "index.html"
