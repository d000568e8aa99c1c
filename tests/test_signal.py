"""staticdyn.signal against OpenSim 4.6's own Storage, GCVSplineSet, tools and ExternalForce.

OpenSim runs in a subprocess (``opensim`` and ``casadi`` cannot share a process) on synthetic
data written here: a 60 Hz coordinates .mot with 8-decimal times (so ``Storage::lowpassIIR``
resamples), a 64 Hz one with exact binary times (no resampling), 600 Hz ground reactions and a
toy model whose generalized forces are ``inertia * qddot``, for InverseDynamicsTool and
AnalyzeTool (StaticOptimization + StatesReporter).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from opensim_reference import skip_without_opensim
from scipy.signal import butter

from staticdyn.errors import DataError
from staticdyn.signal import (
    CoordinateSpline,
    interpolate_external_loads,
    lowpass_iir,
    opensim_lowpass,
    opensim_pad,
    process_coordinates,
    select_frames,
)
from staticdyn.signal.filters import _butterworth3_coefficients

COORDINATES = ("slide_a", "slide_b", "spin")
# Generalized inertia of each coordinate in the toy model (kg, kg, kg m^2); no gravity.
INERTIA = np.array([2.0, 3.0, 0.7])
# convertDegreesToRadians: only the rotational coordinate is scaled.
TO_RADIANS = np.array([1.0, 1.0, math.pi / 180.0])
GRF_COLUMNS = [f"ground_{kind}{axis}" for kind in ("force_v", "force_p", "torque_")
               for axis in "xyz"]


# ---------------------------------------------------------------------------------------------
# Synthetic data
# ---------------------------------------------------------------------------------------------
def _coordinates(time: np.ndarray, seed: int) -> np.ndarray:
    """(n, 3) two translations (m) and a rotation (deg): a few sines plus noise."""
    rng = np.random.default_rng(seed)
    n = time.size
    return np.column_stack([
        0.3 * np.sin(2 * np.pi * 1.1 * time) + 0.05 * np.cos(2 * np.pi * 3.3 * time)
        + 0.002 * rng.standard_normal(n),
        0.9 + 0.1 * np.sin(2 * np.pi * 0.7 * time + 0.4) + 0.002 * rng.standard_normal(n),
        40 * np.sin(2 * np.pi * 0.9 * time) + 10 * np.sin(2 * np.pi * 4.0 * time)
        + 0.5 * rng.standard_normal(n),
    ])


def _write_mot(path: Path, time: np.ndarray, values: np.ndarray, labels: list[str],
               in_degrees: bool) -> tuple[np.ndarray, np.ndarray]:
    """Write a version-1 .mot with 8 decimals; return the numbers as they read back."""
    rows = ["\t".join(f"{v:.8f}" for v in (t, *row)) for t, row in zip(time, values,
                                                                         strict=True)]
    path.write_text(
        f"{path.stem}\nversion=1\nnRows={time.size}\nnColumns={len(labels) + 1}\n"
        f"inDegrees={'yes' if in_degrees else 'no'}\nendheader\n"
        + "\t".join(["time", *labels]) + "\n" + "\n".join(rows) + "\n")
    table = np.array([[float(v) for v in row.split("\t")] for row in rows])
    return table[:, 0], table[:, 1:]


def _grf(time: np.ndarray) -> np.ndarray:
    """(n, 9) force (N), centre of pressure (m), torque (N m) of one foot."""
    rng = np.random.default_rng(7)
    stance = np.clip(np.sin(np.pi * (time - 0.1) / 0.7), 0.0, None)
    force = np.column_stack([80 * np.sin(2 * np.pi * time / 0.7) * stance,
                             700 * stance * (1 + 0.2 * np.sin(2 * np.pi * 2.5 * time)),
                             -30 * stance])
    point = np.column_stack([0.2 + 0.25 * time, np.zeros_like(time), 0.1 + 0.01 * time])
    torque = np.column_stack([np.zeros_like(time), 8 * stance * np.cos(3 * time),
                              np.zeros_like(time)])
    out = np.hstack([force, point, torque])
    return out + 0.5 * rng.standard_normal(out.shape) * (np.abs(out) > 0)


# ---------------------------------------------------------------------------------------------
# OpenSim side (runs in its own interpreter)
# ---------------------------------------------------------------------------------------------
OPENSIM_SCRIPT = textwrap.dedent(r'''
    import json, math, os, sys
    import opensim as osim

    work = sys.argv[1]
    os.chdir(work)
    plan = json.load(open("plan.json"))
    out = {}

    def times(storage):
        a = osim.ArrayDouble(); storage.getTimeColumn(a)
        return [a.get(i) for i in range(a.getSize())]

    def columns(storage):
        cols = []
        for j in range(storage.getSmallestNumberOfStates()):
            a = osim.ArrayDouble(); storage.getDataColumn(j, a)
            cols.append([a.get(i) for i in range(a.getSize())])
        return cols

    def spline_eval(storage, query):
        splines = osim.GCVSplineSet(5, storage)
        return {d: [[splines.evaluate(j, d, x) for x in query]
                    for j in range(splines.getSize())] for d in (0, 1, 2)}

    # Storage::pad + lowpassIIR, and GCVSplineSet(5) of the result and of the raw data.
    for name, fc in plan["lowpass"]:
        st = osim.Storage(name + ".mot")
        raw = osim.Storage(name + ".mot")
        st.pad(st.getSize() // 2)
        padded = times(st)
        st.lowpassIIR(fc)
        t = times(st)
        query = t + [0.5 * (a + b) for a, b in zip(t[:-1], t[1:])] + plan["outside"][name]
        t_raw = times(raw)
        query_raw = t_raw + [0.5 * (a + b) for a, b in zip(t_raw[:-1], t_raw[1:])]
        query_raw += plan["outside_raw"][name]
        out["lowpass_" + name] = dict(
            padded_time=padded, time=t, values=columns(st), query=query,
            spline=spline_eval(st, query), raw_query=query_raw,
            raw_spline=spline_eval(raw, query_raw))

    # Toy model: generalized force = inertia * acceleration for every coordinate.
    model = osim.Model(); model.setName("toy"); model.setGravity(osim.Vec3(0))
    inertia = plan["inertia"]
    bodies = [osim.Body("body_a", inertia[0], osim.Vec3(0), osim.Inertia(1)),
              osim.Body("body_b", inertia[1], osim.Vec3(0), osim.Inertia(1)),
              osim.Body("body_c", 5.0, osim.Vec3(0), osim.Inertia(inertia[2]))]
    for b in bodies:
        model.addBody(b)
    zero = osim.Vec3(0)
    joints = [osim.SliderJoint("j_a", model.getGround(), zero, zero, bodies[0], zero, zero),
              osim.SliderJoint("j_b", model.getGround(), zero, zero, bodies[1], zero, zero),
              osim.PinJoint("j_c", model.getGround(), zero, zero, bodies[2], zero, zero)]
    for j, name in zip(joints, plan["coordinates"]):
        j.upd_coordinates(0).setName(name)
        model.addJoint(j)
    for name in plan["coordinates"]:
        act = osim.CoordinateActuator(name)
        act.setName("act_" + name); act.setOptimalForce(100.0)
        act.setMinControl(-1e4); act.setMaxControl(1e4)
        model.addForce(act)
    model.finalizeConnections()
    model.printToXML("toy.osim")
    osim.IO.SetPrecision(16)

    def read(path):
        st = osim.Storage(path)
        return dict(time=times(st), values=columns(st))

    for run in plan["inverse_dynamics"]:
        tool = osim.InverseDynamicsTool()
        tool.setName(run["tag"]); tool.setModelFileName("toy.osim")
        tool.setCoordinatesFileName(run["file"] + ".mot")
        tool.setLowpassCutoffFrequency(run["cutoff"])
        tool.setStartTime(run["start"]); tool.setEndTime(run["end"])
        tool.setOutputGenForceFileName(run["tag"] + ".sto"); tool.setResultsDir(".")
        tool.printToXML(run["tag"] + "_setup.xml")
        osim.InverseDynamicsTool(run["tag"] + "_setup.xml").run()
        out[run["tag"]] = read(run["tag"] + ".sto")

    for run in plan["analyze"]:
        window = (f"<on>true</on><start_time>{run['start']}</start_time>"
                  f"<end_time>{run['end']}</end_time><step_interval>1</step_interval>")
        setup = f"""<?xml version="1.0" encoding="UTF-8"?>
    <OpenSimDocument Version="40000"><AnalyzeTool name="{run['tag']}">
      <model_file>toy.osim</model_file><results_directory>.</results_directory>
      <output_precision>16</output_precision>
      <initial_time>{run['start']}</initial_time><final_time>{run['end']}</final_time>
      <AnalysisSet name="Analyses"><objects>
        <StaticOptimization name="so">{window}<use_model_force_set>true</use_model_force_set>
          <activation_exponent>2</activation_exponent>
          <optimizer_convergence_criterion>1e-10</optimizer_convergence_criterion>
          <optimizer_max_iterations>200</optimizer_max_iterations></StaticOptimization>
        <StatesReporter name="sr">{window}<in_degrees>false</in_degrees></StatesReporter>
      </objects><groups/></AnalysisSet>
      <coordinates_file>{run['file']}.mot</coordinates_file>
      <lowpass_cutoff_frequency_for_coordinates>{run['cutoff']}</lowpass_cutoff_frequency_for_coordinates>
    </AnalyzeTool></OpenSimDocument>"""
        open(run["tag"] + "_setup.xml", "w").write(setup)
        osim.AnalyzeTool(run["tag"] + "_setup.xml").run()
        out[run["tag"]] = dict(force=read(run["tag"] + "_so_force.sto"),
                               states=read(run["tag"] + "_sr_states.sto"))

    # ExternalForce on a one-body model: from a file, and from 1-, 2-, 3- and 5-row storages.
    def external_force(storage, query):
        m = osim.Model()
        body = osim.Body("b", 1.0, osim.Vec3(0), osim.Inertia(1)); m.addBody(body)
        m.addJoint(osim.FreeJoint("free", m.getGround(), body))
        force = osim.ExternalForce(storage, "ground_force_v", "ground_force_p",
                                   "ground_torque_", "b", "ground", "ground")
        force.setName("foot"); m.addForce(force)
        m.initSystem()
        rows = []
        for x in query:
            rows.append([v.get(i) for v in (force.getForceAtTime(x), force.getPointAtTime(x),
                                             force.getTorqueAtTime(x)) for i in range(3)])
        return rows

    out["grf"] = external_force(osim.Storage("grf.mot"), plan["grf_query"])
    out["grf_small"] = {}
    for key, small in plan["grf_small"].items():
        st = osim.Storage()
        labels = osim.ArrayStr()
        for lab in ["time"] + plan["grf_columns"]:
            labels.append(lab)
        st.setColumnLabels(labels)
        for t, row in zip(small["time"], small["values"]):
            v = osim.Vector(len(row), 0.0)
            for i, x in enumerate(row):
                v.set(i, x)
            st.append(t, v)
        out["grf_small"][key] = external_force(st, small["query"])

    json.dump(out, open("reference.json", "w"))
''')


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The synthetic inputs (as read back from the files) and OpenSim's results on them."""
    skip_without_opensim()
    work = tmp_path_factory.mktemp("opensim_signal")
    out: dict = {}
    n = 70
    out["coords"] = _write_mot(work / "coords.mot", np.arange(n) / 60.0,
                               _coordinates(np.arange(n) / 60.0, 0), list(COORDINATES), True)
    out["uniform"] = _write_mot(work / "uniform.mot", np.arange(n) / 64.0,
                                _coordinates(np.arange(n) / 64.0, 1), list(COORDINATES), True)
    grf_time = np.arange(721) / 600.0
    out["grf"] = _write_mot(work / "grf.mot", grf_time, _grf(grf_time), GRF_COLUMNS, False)
    rng = np.random.default_rng(3)
    small = {}
    for rows in (1, 2, 3, 5):
        t_small = np.sort(rng.uniform(0.0, 1.0, rows))
        small[str(rows)] = dict(time=t_small.tolist(),
                                values=rng.standard_normal((rows, 9)).tolist(),
                                query=[-0.3, *t_small.tolist(), *np.linspace(0, 1, 9), 1.4])
    out["grf_small"] = small
    out["grf_query"] = [*grf_time[::37], *(grf_time[:-1:23] + 1 / 1200), -0.05, 1.25]
    outside = {name: [float(out[name][0][0]) - 0.7, float(out[name][0][-1]) + 0.7]
               for name in ("coords", "uniform")}
    outside_raw = {name: [float(out[name][0][0]) - 0.05, float(out[name][0][-1]) + 0.05]
                   for name in ("coords", "uniform")}
    plan = dict(
        coordinates=list(COORDINATES), inertia=INERTIA.tolist(), grf_columns=GRF_COLUMNS,
        lowpass=[["coords", 6.0], ["uniform", 6.0]], outside=outside, outside_raw=outside_raw,
        inverse_dynamics=[
            dict(tag="id_filtered", file="coords", cutoff=6.0, start=0.3, end=0.9),
            dict(tag="id_whole", file="uniform", cutoff=6.0, start=-5.0, end=5.0),
            dict(tag="id_raw", file="coords", cutoff=-1.0, start=0.25, end=0.95)],
        analyze=[dict(tag="an_filtered", file="coords", cutoff=6.0, start=0.3, end=0.9)],
        grf_query=out["grf_query"], grf_small=small)
    (work / "plan.json").write_text(json.dumps(plan))
    (work / "reference.py").write_text(OPENSIM_SCRIPT)
    proc = subprocess.run([sys.executable, str(work / "reference.py"), str(work)],
                          capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"OpenSim reference run failed:\n{proc.stderr[-3000:]}")
    out["opensim"] = json.loads((work / "reference.json").read_text())
    return out


def _relative(mine: np.ndarray, ref: np.ndarray) -> float:
    """Largest error relative to each column's largest magnitude."""
    mine, ref = np.atleast_2d(mine), np.atleast_2d(ref)
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
    return float((np.abs(mine - ref) / scale).max())


# ---------------------------------------------------------------------------------------------
# Against OpenSim
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["coords", "uniform"])
def test_pad_and_lowpass_match_opensim_storage(data: dict, name: str) -> None:
    time, values = data[name]
    ref = data["opensim"]["lowpass_" + name]
    t_pad, _ = opensim_pad(time, values, time.size // 2)
    np.testing.assert_array_equal(t_pad, ref["padded_time"])
    for exact, tol in ((False, 1e-12), (True, 1e-14)):
        t_out, filtered = opensim_lowpass(time, values, 6.0, exact=exact)
        np.testing.assert_allclose(t_out, ref["time"], rtol=0, atol=1e-14)
        assert _relative(filtered, np.array(ref["values"]).T) < tol


def test_lowpass_resamples_only_nonuniform_times(data: dict) -> None:
    ref_60 = data["opensim"]["lowpass_coords"]
    ref_64 = data["opensim"]["lowpass_uniform"]
    # 8-decimal 60 Hz times: resampled on the smallest step from the first padded time.
    assert not np.array_equal(ref_60["time"], ref_60["padded_time"])
    # Exact binary 64 Hz times: the padded frames are kept as they are.
    np.testing.assert_array_equal(ref_64["time"], ref_64["padded_time"])
    assert len(ref_64["time"]) == 70 + 2 * 35


@pytest.mark.parametrize("name", ["coords", "uniform"])
@pytest.mark.parametrize("source", ["filtered", "raw"])
def test_coordinate_spline_matches_gcvsplineset(data: dict, name: str, source: str) -> None:
    ref = data["opensim"]["lowpass_" + name]
    if source == "filtered":
        time, values = np.array(ref["time"]), np.array(ref["values"]).T
        query, expected = np.array(ref["query"]), ref["spline"]
    else:
        time, values = data[name]
        query, expected = np.array(ref["raw_query"]), ref["raw_spline"]
    fast = CoordinateSpline(time, values, degree=5)
    exact = CoordinateSpline(time, values, degree=5, exact=True)
    for order, tol in ((0, 1e-12), (1, 1e-7), (2, 1e-6)):
        target = np.array(expected[str(order)]).T
        assert _relative(fast.derivative(query, order), target) < tol
        assert _relative(exact.derivative(query, order), target) < 1e-13


def test_inverse_dynamics_frames_and_accelerations_match_idtool(data: dict) -> None:
    runs = {"id_filtered": ("coords", 6.0, 0.3, 0.9), "id_whole": ("uniform", 6.0, -5.0, 5.0),
            "id_raw": ("coords", None, 0.25, 0.95)}
    for tag, (name, cutoff, start, end) in runs.items():
        ref = data["opensim"][tag]
        time, values = data[name]
        for exact, tol in ((False, 1e-9), (True, 1e-13)):
            t_out, _, _, qddot = process_coordinates(time, values, cutoff, start, end,
                                                     column_scale=TO_RADIANS, exact=exact)
            np.testing.assert_allclose(t_out, ref["time"], rtol=0, atol=1e-12)
            assert _relative(qddot * INERTIA, np.array(ref["values"]).T) < tol, (tag, exact)
    # Frames: the last storage frame at or before the start (0.29999965 s, not 0.3 s) ...
    assert data["opensim"]["id_filtered"]["time"][0] < 0.3
    # ... and a range wider than the data reports the padded frames too.
    assert len(data["opensim"]["id_whole"]["time"]) == 140


def test_analyze_states_and_static_optimization_accelerations_match_analyzetool(
        data: dict) -> None:
    ref = data["opensim"]["an_filtered"]
    time, values = data["coords"]
    states = np.array(ref["states"]["values"]).T
    forces = np.array(ref["force"]["values"]).T
    for exact, tol in ((False, 1e-9), (True, 1e-12)):
        t_out, q, qdot, qddot = process_coordinates(time, values, 6.0, 0.3, 0.9,
                                                    tool="analyze", column_scale=TO_RADIANS,
                                                    exact=exact)
        np.testing.assert_allclose(t_out, ref["states"]["time"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(t_out, ref["force"]["time"], rtol=0, atol=1e-12)
        assert _relative(q, states[:, 0::2]) < 1e-14
        assert _relative(qdot, states[:, 1::2]) < tol
        assert _relative(qddot * INERTIA, forces) < tol
    # StaticOptimization's accelerations are not InverseDynamicsTool's.
    _, _, _, qddot_id = process_coordinates(time, values, 6.0, 0.3, 0.9,
                                            column_scale=TO_RADIANS)
    assert _relative(qddot_id * INERTIA, forces) > 1e-5


def test_external_loads_match_externalforce(data: dict) -> None:
    time, values = data["grf"]
    ref = np.array(data["opensim"]["grf"])
    query = np.array(data["grf_query"])
    assert _relative(interpolate_external_loads(time, values, query), ref) < 1e-12
    for rows, small in data["grf_small"].items():
        mine = interpolate_external_loads(np.array(small["time"]), np.array(small["values"]),
                                          np.array(small["query"]), exact=rows == "5")
        np.testing.assert_allclose(mine, data["opensim"]["grf_small"][rows], rtol=1e-13,
                                   atol=1e-14, err_msg=f"{rows} rows")


# ---------------------------------------------------------------------------------------------
# Behaviour without OpenSim
# ---------------------------------------------------------------------------------------------
def test_iir_coefficients_are_a_third_order_butterworth() -> None:
    a, b = _butterworth3_coefficients(1 / 60.0, 6.0)
    num, den = butter(3, 6.0 / 30.0)
    np.testing.assert_allclose(a, num, rtol=1e-12)
    np.testing.assert_allclose(b, den, rtol=1e-12, atol=1e-14)


def test_lowpass_iir_scipy_path_equals_recursion() -> None:
    rng = np.random.default_rng(0)
    x = np.cumsum(rng.standard_normal((200, 4)), axis=0)
    np.testing.assert_allclose(lowpass_iir(x, 0.01, 6.0), lowpass_iir(x, 0.01, 6.0, exact=True),
                               rtol=0, atol=1e-12 * np.abs(x).max())
    # A constant passes unchanged (unity DC gain, outputs start from the inputs).
    np.testing.assert_allclose(lowpass_iir(np.full(50, 3.0), 0.01, 6.0), 3.0, rtol=1e-13)


def test_cutoff_at_or_above_nyquist_is_clamped_with_a_warning() -> None:
    x = np.sin(np.arange(40) / 3.0)
    with pytest.warns(RuntimeWarning, match="0.49"):
        clamped = lowpass_iir(x, 0.01, 80.0)
    np.testing.assert_allclose(clamped, lowpass_iir(x, 0.01, 49.0), rtol=1e-13)


def test_pad_reflects_and_negates_about_the_end_samples() -> None:
    t = np.arange(6.0)
    y = np.array([1.0, 2.0, 4.0, 7.0, 11.0, 16.0])
    t_pad, y_pad = opensim_pad(t, y, 3)
    np.testing.assert_array_equal(t_pad, np.arange(-3.0, 9.0))
    np.testing.assert_array_equal(y_pad[:3], 2 * 1.0 - y[3:0:-1])
    np.testing.assert_array_equal(y_pad[-3:], 2 * 16.0 - y[-2:-5:-1])
    # A pad longer than the signal pads repeatedly, as Signal::Pad does.
    assert opensim_pad(t, y, 9)[0].size == 6 + 18


def test_select_frames_takes_last_frame_at_or_before_each_end() -> None:
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(select_frames(t, 0.15, 0.35), [1, 2, 3])
    np.testing.assert_array_equal(select_frames(t, 0.1, 0.3), [1, 2, 3])
    np.testing.assert_array_equal(select_frames(t, -1.0, 9.0), [0, 1, 2, 3, 4])


def test_spline_is_natural_interpolating_and_continues_quadratically() -> None:
    t = np.sort(np.random.default_rng(1).uniform(0, 1, 25))
    y = np.column_stack([np.sin(5 * t), t**3])
    spline = CoordinateSpline(t, y)
    np.testing.assert_allclose(spline.value(t), y, rtol=0, atol=1e-13)
    for order in (3, 4):
        np.testing.assert_allclose(spline.derivative(t[[0, -1]], order), 0.0, atol=1e-6)
    outside = np.array([t[-1] + 0.1, t[-1] + 0.3])
    np.testing.assert_allclose(spline.derivative(outside, 2),
                               np.repeat(spline.derivative(t[-1:], 2), 2, axis=0), atol=1e-9)
    assert np.all(spline.derivative(outside, 3) == 0.0)
    assert spline.value(0.5).shape == (2,)
    assert CoordinateSpline(t, y[:, 0]).derivative(t, 1).shape == (25,)


def test_external_loads_switch_on_the_number_of_rows() -> None:
    query = np.array([-1.0, 0.25, 2.0])
    np.testing.assert_array_equal(interpolate_external_loads([0.5], [[3.0]], query),
                                  [[3.0]] * 3)
    np.testing.assert_allclose(interpolate_external_loads([0.0, 1.0], [1.0, 3.0], query),
                               [-1.0, 1.5, 5.0])


def test_bad_inputs_fail_loudly() -> None:
    t = np.arange(10) / 60.0
    with pytest.raises(DataError, match="strictly increasing"):
        CoordinateSpline(t[::-1], t)
    with pytest.raises(DataError, match="at least 6"):
        CoordinateSpline(t[:5], t[:5])
    with pytest.raises(DataError, match="tool"):
        process_coordinates(t, t, None, tool="cmc")  # type: ignore[arg-type]
    with pytest.raises(DataError, match="shape"):
        opensim_lowpass(t, np.zeros((9, 2)), 6.0)


def test_filter_recursion_equals_scipy_lfilter_bit_for_bit():
    """staticdyn's recursion (a CasADi map over chunks of samples, so that ``scipy.signal``
    need not be imported) and its per-column initial state give scipy.signal.lfilter's and
    lfiltic's numbers exactly, on chunk-boundary lengths, one sample, many columns."""
    from scipy.signal import lfilter, lfiltic

    from staticdyn.signal.filters import _butterworth3_coefficients, _initial_state, _lfilter

    generator = np.random.default_rng(19)
    for n, m in [(1, 1), (63, 3), (64, 23), (65, 23), (146, 23), (300, 40)]:
        numerator, denominator = _butterworth3_coefficients(generator.uniform(0.001, 0.02),
                                                            generator.uniform(2.0, 15.0))
        x = generator.normal(size=(n + 3, m)) * 10.0 ** generator.uniform(-3, 3, size=m)
        y = generator.normal(size=(3, m))
        state = _initial_state(numerator, denominator, y[::-1], x[2::-1])
        expected_state = np.column_stack([lfiltic(numerator, denominator, y=y[::-1, j],
                                                  x=x[2::-1, j]) for j in range(m)])
        assert np.array_equal(state, expected_state)
        expected, _ = lfilter(numerator, denominator, x[3:], axis=0, zi=state)
        assert np.array_equal(_lfilter(numerator, denominator, x[3:], state), expected)
