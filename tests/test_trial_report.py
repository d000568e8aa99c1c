"""``staticdyn report --coordinates``: the static-vs-dynamic comparison on a measured trial
(issue 12 item 3), on a short window of the built-in subject01 walk1 with the real solvers, and
bad input refused as ``staticdyn static`` refuses it (one readable line, non-zero exit, no
output left behind). The commands run in this process (``staticdyn.cli.main``, the console
script's entry point) so that the model functions are built once."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from staticdyn.cli import main
from staticdyn.io.storage import read_storage
from staticdyn.io.trials import load_trial

WINDOW = ("--start", "0.6", "--end", "0.8")
"""Right heel strike (0.618 s) to just after left toe off (0.788 s): both feet loaded."""


@pytest.fixture(scope="module")
def trial_files(tmp_path_factory) -> dict[str, Path]:
    return load_trial("subject01_walk1").write_opensim_files(tmp_path_factory.mktemp("trial"))


def trial_arguments(files: dict[str, Path]) -> list[str]:
    return ["--model", "subject01_gait2354", "--coordinates", str(files["coordinates"]),
            "--loads", str(files["external_loads"]), "--reserves", str(files["actuators"]),
            "--lowpass", "6"]


@pytest.fixture(scope="module")
def report(trial_files, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report") / "trial"
    assert main(["report", *trial_arguments(trial_files), *WINDOW, "--out", str(out)]) == 0
    return out


def test_report_on_a_measured_trial_writes_the_comparison(report):
    """index.html with the figures embedded, summary.json, the figures as PNG, the tables as
    CSV, and the three solutions as ``staticdyn dynamic-inverse`` / ``static --contact`` write
    them."""
    for name in ("index.html", "summary.json"):
        assert (report / name).is_file(), name
    figures = {p.name for p in (report / "figures").glob("*.png")}
    assert {"joint_moments.png", "contact_forces.png", "differences.png",
            "muscle_groups_hip_knee.png", "muscle_groups_ankle.png"} <= figures
    tables = {p.stem for p in (report / "tables").glob("*.csv")}
    assert {"muscle_table", "contact_table", "timing_table", "difference_windows", "events",
            "contact_bw_dynamic", "contact_bw_ideal", "contact_bw_flv"} <= tables
    assert sorted(p.name for p in (report / "dynamic").iterdir()) == [
        "activations.sto", "excitations.sto", "forces.sto", "joint_contact.sto",
        "summary.json"]
    for static in ("static_ideal", "static_flv"):
        assert sorted(p.name for p in (report / static).iterdir()) == [
            "activations.sto", "forces.sto", "joint_contact.sto", "summary.json"]
    # the same instants and columns in every solution
    forces = {d: read_storage(report / d / "forces.sto")
              for d in ("dynamic", "static_ideal", "static_flv")}
    assert len({len(f) for f in forces.values()}) == 1
    assert len({tuple(f.columns) for f in forces.values()}) == 1
    page = (report / "index.html").read_text(encoding="utf-8")
    assert page.count("data:image/png;base64,") >= len(figures)
    assert "measured trial" in page and "differ most at" in page and "time (s)" in page


def test_report_numbers_are_sane(report):
    """Contact peaks in body weights of a walk, the static solutions different from the
    dynamic one but close, the dynamic solve converged with the moments met (N m), dearer than
    static optimization."""
    summary = json.loads((report / "summary.json").read_text())
    assert summary["kind"] == "measured_trial" and summary["muscles"] == "flv-compliant"
    assert summary["time_range_s"] == pytest.approx([0.6, 0.8], abs=1e-3)
    dynamic = summary["dynamic"]
    assert dynamic["success"] is True and dynamic["status"] == "Solve_Succeeded"
    assert dynamic["max_moment_residual"] <= 1e-3
    assert dynamic["activation"] == "anderson_pandy" and dynamic["muscles"] == "flv-compliant"
    for static in ("static_ideal", "static_flv"):
        assert summary[static]["success"] is True
        assert summary[static]["max_moment_residual"] <= 1e-6
    assert summary["cost_ratio"] > 1
    for joint in ("hip", "knee", "ankle"):
        peaks = summary["contact_peak_bw"][joint]
        for label in ("dynamic", "ideal", "flv"):
            assert 1.0 < peaks[label] < 10.0, (joint, label, peaks)
        rms = summary["contact_rms_bw"][joint]
        assert 0 < rms["ideal"] < 2 and 0 < rms["flv"] < 2, (joint, rms)
    for label in ("ideal", "flv"):
        assert 0 < summary["mean_rms_over_f0"][label] < 0.3
    assert summary["difference_windows_s"]
    events = summary["gait_events_s"]
    assert events["heel_strike_right_s"] == pytest.approx(0.618, abs=2e-3)
    assert events["toe_off_left_s"] == pytest.approx(0.788, abs=2e-3)
    # the tables say the same as the summary
    contact = pd.read_csv(report / "tables" / "contact_table.csv", index_col=0)
    assert contact.loc["knee", "peak_dynamic_bw"] == pytest.approx(
        summary["contact_peak_bw"]["knee"]["dynamic"])
    assert "largest_difference_s" in contact.columns
    timing = pd.read_csv(report / "tables" / "timing_table.csv", index_col=0)
    assert timing.loc["dynamic", "solve_seconds"] / timing.loc["flv", "solve_seconds"] == \
        pytest.approx(summary["cost_ratio"])


def test_report_without_a_time_range_takes_the_whole_file(tmp_path):
    """No --start/--end: the whole motion, although OpenSim's low-pass filter resamples it
    and its first and last frames then lie ~1e-7 s outside the file's times (which
    dynamic_inverse's grid once took, and refused as outside the data)."""
    import dataclasses

    trial = load_trial("subject01_walk1")
    time = trial.coordinates["time"]
    short = trial.coordinates[(time > 0.6 - 1e-9) & (time < 0.72)].reset_index(drop=True)
    short.attrs.update(trial.coordinates.attrs)
    files = dataclasses.replace(trial, coordinates=short).write_opensim_files(tmp_path / "in")
    out = tmp_path / "whole"
    assert main(["report", *trial_arguments(files), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["time_range_s"] == pytest.approx([short["time"].iloc[0],
                                                    short["time"].iloc[-1]], abs=1e-6)
    assert summary["dynamic"]["success"] is True


def test_trial_report_is_a_deprecated_alias_of_the_report(tmp_path, capsys):
    """``staticdyn trial-report`` prints one deprecation line on stderr and runs the report on
    the built-in trial's files."""
    out = tmp_path / "alias"
    assert main(["trial-report", "--start", "0.6", "--end", "0.66", "--out", str(out)]) == 0
    error = capsys.readouterr().err
    notes = [line for line in error.splitlines() if line.startswith("note:")]
    assert len(notes) == 1 and "deprecated" in notes[0] and "staticdyn report" in notes[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == "measured_trial" and summary["trial"] == "subject01_walk1"
    assert (out / "index.html").is_file() and (out / "dynamic" / "summary.json").is_file()


def _refused(capsys, out: Path, arguments: list[str], *fragments: str) -> None:
    code = main(["report", *arguments, "--out", str(out)] if "--out" not in arguments
                else ["report", *arguments])
    assert code != 0
    message = capsys.readouterr().err.strip()
    assert len(message.splitlines()) == 1, message
    assert message.startswith("staticdyn report: error: "), message
    for fragment in fragments:
        assert fragment in message, message
    assert not out.exists()


@pytest.mark.parametrize("change, fragments", [
    (lambda a, f: [x for x in a if x not in ("--model", "subject01_gait2354")],
     ("--coordinates needs --model",)),
    (lambda a, f: [x if x != str(f["coordinates"]) else str(f["coordinates"].with_name("no.mot"))
                   for x in a], ("no.mot: no such file",)),
    (lambda a, f: [x if x != str(f["external_loads"]) else
                   str(f["external_loads"].with_name("no.xml")) for x in a],
     ("no.xml: no such file",)),
    (lambda a, f: [x if x != str(f["actuators"]) else str(f["actuators"].with_name("none.xml"))
                   for x in a], ("none.xml: no such file",)),
    (lambda a, f: [x if x != "subject01_gait2354" else "/nowhere/subject.osim" for x in a],
     ("subject.osim",)),
    (lambda a, f: [*a, "--moments", str(f["coordinates"])], ("either --loads or --moments",)),
    (lambda a, f: [x for x in a if x not in ("--loads", str(f["external_loads"]))]
     + ["--moments", str(f["coordinates"])], ("--loads", "--moments does not carry")),
    (lambda a, f: [x for x in a if x not in ("--loads", str(f["external_loads"]))],
     ("give --loads",)),
    (lambda a, f: [*a, "--mesh", "20"], ("--mesh is for the built-in",)),
    (lambda a, f: [*a, "--dynamic-solution", "somewhere"], ("--dynamic-solution",)),
    (lambda a, f: [*a, "--start", "0.1", "--end", "0.8"], ("coordinates.mot", "outside")),
    (lambda a, f: [*a, "--mesh-interval", "0"], ("mesh_interval must be > 0",)),
], ids=["no-model", "missing-coordinates", "missing-loads", "missing-reserves",
        "missing-osim", "loads-and-moments", "moments-only", "no-loads", "mesh",
        "dynamic-solution", "time-range", "mesh-interval"])
def test_bad_trial_input_fails_in_one_line_leaving_nothing(trial_files, tmp_path, capsys,
                                                          change, fragments):
    _refused(capsys, tmp_path / "out", change(trial_arguments(trial_files), trial_files),
             *fragments)


def test_trial_options_without_coordinates_are_refused(trial_files, tmp_path, capsys):
    """--loads (or any measured-trial option) without --coordinates would be ignored by the
    built-in comparison: refused."""
    _refused(capsys, tmp_path / "out", ["--loads", str(trial_files["external_loads"])],
             "--loads is for the report on a measured trial", "--coordinates")
    _refused(capsys, tmp_path / "out", ["--model", "subject01_gait2354"],
             "no built-in Anderson & Pandy comparison", "--coordinates")


def test_coordinates_without_out_are_refused(trial_files, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["report", *trial_arguments(trial_files)]) != 0
    message = capsys.readouterr().err.strip()
    assert message == ("staticdyn report: error: --coordinates needs --out DIR (where the "
                       "report of the trial goes)")
    assert not any(tmp_path.iterdir())
