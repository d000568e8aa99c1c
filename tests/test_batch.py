"""``staticdyn batch`` / :func:`staticdyn.batch` on a 2-worker Dask ``LocalCluster``: a manifest
of short windows of the built-in subject01 walk (static, one dynamic-inverse, one model given as
an ``.osim`` file, one broken coordinates file). The summary and the results table, each trial
folder identical to the single-trial command's, resume after an interruption, exit codes, and a
bad manifest refused with one line before anything is written."""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from staticdyn import cli
from staticdyn.batches.manifest import read_manifest
from staticdyn.batches.trial import RECORD
from staticdyn.io.storage import read_storage

HEADER = "trial,model,coordinates,loads,reserves,start,end,lowpass,analysis,muscles"
FILES = "trial/coordinates.mot,trial/grf.xml,trial/actuators.xml"
ROWS = [
    f"walk_a,subject01_gait2354,{FILES},0.5,0.8,6,static,",
    f"walk_b,subject01_gait2354,{FILES},0.8,1.1,6,static,ideal",
    f"walk_c,model.osim,{FILES},1.0,1.3,6,static,",
    f"walk_d,model.osim,{FILES},0.6,0.9,,static,flv",
    f"walk_di,subject01_gait2354,{FILES},0.6,0.7,6,dynamic-inverse,",
    f"walk_e,subject01_gait2354,{FILES},1.2,1.5,6,static,",
    f"walk_report,subject01_gait2354,{FILES},0.6,0.8,6,report,flv",
    "broken,subject01_gait2354,trial/broken.mot,trial/grf.xml,trial/actuators.xml,,,6,static,",
]
#: Keys of summary.json that are wall times (differ between any two runs).
TIMES = ("solve_seconds", "assembly_seconds", "setup_seconds", "total_seconds")


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    """A folder with the built-in trial's files, a model file, a broken motion, the manifest."""
    from staticdyn import load_model, load_trial, write_osim

    root = tmp_path_factory.mktemp("batch")
    files = load_trial("subject01_walk1").write_opensim_files(root / "trial")
    text = files["coordinates"].read_text()
    (root / "trial" / "broken.mot").write_text(text[: len(text) // 3])  # cut mid-row
    write_osim(load_model("subject01_gait2354"), root / "model.osim")
    (root / "trials.csv").write_text("\n".join([HEADER, *ROWS]) + "\n")
    return root


@pytest.fixture(scope="module")
def client():
    """The batch's own local cluster (2 single-threaded worker processes), kept for the module."""
    from staticdyn.batches.run import dask_client

    with dask_client("local", workers=2) as client:
        yield client


@pytest.fixture(scope="module")
def first_run(project, client) -> tuple[int, str, Path]:
    """``staticdyn batch`` on the manifest, with the cluster by its address: (exit code,
    stderr, output directory)."""
    out = project / "out"
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        code = cli.main(["batch", "--manifest", str(project / "trials.csv"), "--out", str(out),
                         "--scheduler", client.scheduler.address])
    return code, stderr.getvalue(), out


def staticdyn_batch(manifest: Path, out: Path, client):
    """:func:`staticdyn.batch` on the module's cluster, quietly."""
    import staticdyn

    return staticdyn.batch(manifest, out, scheduler=client, progress=False)


def _single_run(project: Path, trial: str) -> Path:
    """The trial run alone by its single-trial command (as the manifest row says)."""
    spec = next(s for s in read_manifest(project / "trials.csv") if s.trial == trial)
    out = project / "single" / trial
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert cli.main([*spec.argv, "--out", str(out)]) == 0
    return out


def test_batch_summary_reports_the_broken_trial_and_exits_1(first_run):
    code, stderr, out = first_run
    assert code == 1
    summary = pd.read_csv(out / "batch_summary.csv", keep_default_na=False)
    assert list(summary.columns) == ["trial", "status", "error", "seconds"]
    assert summary["trial"].tolist() == [row.split(",")[0] for row in ROWS]
    status = dict(zip(summary["trial"], summary["status"], strict=True))
    assert status.pop("broken") == "failed" and set(status.values()) == {"ok"}
    error = summary.set_index("trial").loc["broken", "error"]
    assert "broken.mot" in error and "\n" not in error
    assert (summary.set_index("trial").drop("broken")["error"] == "").all()
    assert "trial broken failed" in stderr and "broken.mot" in stderr
    assert "[batch]" in stderr and "left" in stderr  # the progress lines
    # the broken trial's folder holds its record only; no staging folder is left
    assert sorted(p.name for p in (out / "broken").iterdir()) == [RECORD]
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_batch_results_hold_each_trials_key_numbers(first_run):
    _, _, out = first_run
    results = pd.read_csv(out / "batch_results.csv")
    trials = [r.split(",")[0] for r in ROWS[:-2]]
    assert results["trial"].tolist() == [*trials, *["walk_report"] * 3]  # manifest order
    assert results["solution"].tolist()[-3:] == ["dynamic", "static_ideal", "static_flv"]
    for joint in ("hip_r", "knee_r", "ankle_l"):
        assert results[f"{joint}_contact_peak_bw"].between(0.1, 10).all(), joint
    assert (results["max_moment_residual"] < 1e-6).all()
    row = results.set_index("trial").loc["walk_a"]
    summary = json.loads((out / "walk_a" / "summary.json").read_text())
    assert row["knee_r_contact_peak_bw"] == pytest.approx(summary["contact_peak_bw"]["knee_r"])
    assert row["infeasible_frames"] == 0 and row["solve_seconds"] > 0
    assert results.set_index("trial").loc["walk_di", "solution"] == "dynamic-inverse"
    report = json.loads((out / "walk_report" / "summary.json").read_text())
    flv = results[results["solution"] == "static_flv"].iloc[0]
    both = max(flv["hip_r_contact_peak_bw"], flv["hip_l_contact_peak_bw"])
    assert both == pytest.approx(report["contact_peak_bw"]["hip"]["flv"])  # the report's: max


@pytest.mark.parametrize("trial", ["walk_a", "walk_b", "walk_d", "walk_di"])
def test_batch_trial_is_identical_to_the_single_trial_command(project, first_run, trial):
    """Each folder holds what the command alone writes (and the batch record); the tables are
    the same bytes (static) or the same numbers to 1e-9 (the dynamic solve, whose BLAS thread
    count may differ between the test process and a worker); the summaries agree but for the
    wall times."""
    _, _, out = first_run
    single = _single_run(project, trial)
    names = sorted(p.name for p in single.iterdir())
    assert sorted(p.name for p in (out / trial).iterdir()) == sorted([*names, RECORD])
    for name in names:
        if name.endswith(".sto"):
            batch, alone = (out / trial / name).read_bytes(), (single / name).read_bytes()
            if trial != "walk_di":
                assert batch == alone, name
            else:
                a, b = read_storage(out / trial / name), read_storage(single / name)
                assert list(a.columns) == list(b.columns)
                np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=1e-9, atol=1e-9)
    batch, alone = (json.loads((d / "summary.json").read_text()) for d in (out / trial, single))
    for key in TIMES:
        batch.pop(key, None), alone.pop(key, None)
    if trial == "walk_di":
        assert batch["iterations"] == alone["iterations"]
        np.testing.assert_allclose(batch.pop("objective"), alone.pop("objective"), rtol=1e-9)
        for key in ("max_constraint_violation", "max_moment_residual", "message",
                    "objective_terms"):
            batch.pop(key), alone.pop(key)
    assert batch == alone
    record = json.loads((out / trial / RECORD).read_text())
    assert record["status"] == "ok" and record["command"].startswith("staticdyn ")


def test_each_worker_loads_a_model_file_once(first_run, client):
    """The two trials on ``model.osim`` share the model (and its CasADi functions) in a worker
    process: no worker holds it twice."""
    from staticdyn.batches import trial

    held = client.run(lambda: [key[0] for key in trial._MODELS])
    paths = [path for paths in held.values() for path in paths]
    assert paths and all(path.endswith("model.osim") for path in paths)
    assert all(len(paths) == len(set(paths)) for paths in held.values())


def test_rerun_resumes_an_interrupted_batch(project, first_run, client):
    """Run again after an interruption (a trial's folder gone, its staging folder left
    half-written) and a changed row: only that trial, the changed one and the failed one run;
    the others are skipped, their folders untouched."""
    _, _, out = first_run
    records = {t: (out / t / RECORD).read_bytes() for t in ("walk_a", "walk_c", "walk_di")}
    shutil.rmtree(out / "walk_b")
    stale = out / ".walk_b.interrupted"
    stale.mkdir()
    (stale / "forces.sto").write_text("half")
    manifest = project / "trials_changed.csv"
    rows = [row.replace("1.2,1.5,6", "1.2,1.4,6") for row in ROWS]  # walk_e: another window
    manifest.write_text("\n".join([HEADER, *rows]) + "\n")
    result = staticdyn_batch(manifest, out, client)
    assert sorted(result.ran) == ["broken", "walk_b", "walk_e"]
    assert sorted(result.skipped) == ["walk_a", "walk_c", "walk_d", "walk_di", "walk_report"]
    assert result.failed == ["broken"] and not result.success
    assert not stale.exists() and (out / "walk_b" / "forces.sto").is_file()
    for trial, before in records.items():
        assert (out / trial / RECORD).read_bytes() == before, trial
    assert json.loads((out / "walk_e" / "summary.json").read_text())["frames"] == 13
    summary = pd.read_csv(out / "batch_summary.csv")
    assert summary["trial"].tolist() == [row.split(",")[0] for row in ROWS]
    assert len(pd.read_csv(out / "batch_results.csv")) == len(ROWS) - 2 + 3


def test_batch_of_successful_trials_exits_0(project, client):
    manifest = project / "ok.csv"
    manifest.write_text("\n".join([HEADER, ROWS[0]]) + "\n")
    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(["batch", "--manifest", str(manifest), "--out", str(project / "ok"),
                         "--scheduler", client.scheduler.address, "--quiet"])
    assert code == 0


def test_workers_with_a_scheduler_address_is_refused_before_anything_is_written(project):
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        code = cli.main(["batch", "--manifest", str(project / "trials.csv"), "--out",
                         str(project / "refused"), "--scheduler", "tcp://127.0.0.1:9",
                         "--workers", "2"])
    assert code == 2 and "--workers is for the local cluster" in stderr.getvalue()
    assert not (project / "refused").exists()


BAD_MANIFESTS = {
    "missing column": (HEADER.replace(",loads", ""), ["walk_a,subject01_gait2354,"
                       "trial/coordinates.mot,trial/actuators.xml,0.5,0.8,6,static,"],
                       "line 1, column loads: missing column"),
    "unknown analysis": (HEADER, [ROWS[0], ROWS[1].replace(",static,", ",statics,")],
                         "line 3 (trial 'walk_b'), column analysis: unknown analysis 'statics'"),
    "missing file": (HEADER, [ROWS[0].replace("grf.xml", "nowhere.xml")],
                     "line 2 (trial 'walk_a'), column loads: no such file"),
    "refused option": (HEADER, [ROWS[0].replace(",static,", ",report,ideal")],
                       "column muscles: invalid choice: 'ideal'"),
    "not a number": (HEADER, [ROWS[0].replace("0.5,0.8", "0.5,late")],
                     "column end: invalid float value: 'late'"),
    "repeated trial": (HEADER, [ROWS[0], ROWS[0]], "column trial: 'walk_a' repeats line 2"),
    "unknown model": (HEADER, [ROWS[0].replace("subject01_gait2354", "subject02")],
                      "column model: 'subject02' is neither a built-in model"),
}


@pytest.mark.parametrize("case", sorted(BAD_MANIFESTS))
def test_bad_manifest_is_one_line_naming_the_row_and_column_and_writes_nothing(project, case):
    header, rows, expected = BAD_MANIFESTS[case]
    manifest = project / f"bad_{case.replace(' ', '_')}.csv"
    manifest.write_text("\n".join([header, *rows]) + "\n")
    out = project / f"refused_{case.replace(' ', '_')}"
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        code = cli.main(["batch", "--manifest", str(manifest), "--out", str(out)])
    assert code == 2
    lines = stderr.getvalue().strip().splitlines()
    assert len(lines) == 1 and str(manifest) in lines[0] and expected in lines[0], lines
    assert not out.exists()


def test_import_staticdyn_does_not_import_dask():
    code = "import sys, staticdyn; print(sorted(m for m in ('dask', 'distributed') " \
           "if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_batch_interrupted_by_ctrl_c_resumes_where_it_stopped(project, client):
    """``staticdyn batch`` (its own local cluster, one worker) stopped by SIGINT once a trial
    is done: the summary holds the finished trials, no half-written trial folder is left; run
    again, the batch runs only the others."""
    manifest = project / "long.csv"
    # trials that the batch cannot finish before the signal reaches it: with the functions
    # cached by earlier tests a worker runs an ideal-muscle trial in ~0.05 s and the results
    # can reach the client in a burst (8, 30 and 120 of them ended before the signal in
    # whole-suite runs on a loaded machine); FLV muscles with compliant tendons take ~1 s each
    rows = [f"whole_{k},subject01_gait2354,{FILES},,,6,static,flv-compliant" for k in range(60)]
    manifest.write_text("\n".join([HEADER, *rows]) + "\n")
    out = project / "interrupted"
    process = subprocess.Popen([sys.executable, "-m", "staticdyn.cli", "batch", "--manifest",
                                str(manifest), "--out", str(out), "--workers", "1", "--quiet"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONUNBUFFERED": "1"},
                               # a suite started in the background of a non-interactive shell
                               # ignores SIGINT, and a child inherits that: Python then never
                               # raises KeyboardInterrupt (the batch ran to its end, exit 0)
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    summary = out / "batch_summary.csv"
    deadline = time.monotonic() + 240
    while not (summary.is_file() and len(summary.read_text().splitlines()) >= 2):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode != 0, stderr
    finished = pd.read_csv(summary)["trial"].tolist()
    assert 1 <= len(finished) < len(rows), finished
    folders = [p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")]
    assert all(json.loads((p / RECORD).read_text())["status"] == "ok" for p in folders)
    result = staticdyn_batch(manifest, out, client)
    # the trials in the summary, and any whose folder the worker completed as the client
    # stopped, are skipped; the rest run
    assert set(finished) <= set(result.skipped) and result.ran
    assert sorted(result.skipped + result.ran) == sorted(r.split(",")[0] for r in rows)
    assert result.success and len(result.summary) == len(rows)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
