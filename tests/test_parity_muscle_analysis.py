"""``muscle-analysis``'s fiber and tendon states against OpenSim 4.6's MuscleAnalysis, live, on
subject01 walk1 (the AnalyzeTool equilibrating the muscles at every frame, at their default
activation, as :mod:`staticdyn.fiber_equilibrium` does)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from opensim_reference import read_sto, run_opensim

from staticdyn.io.trials import load_trial
from staticdyn.model.builtin import load_model
from staticdyn.model.osim import write_osim
from staticdyn.muscle_analysis import muscle_analysis

pytestmark = pytest.mark.opensim

START, END, LOWPASS = 0.5, 1.6, 6.0
#: Largest |ours − OpenSim's| allowed; measured (2026-12-21): 4.3e-8 m, 5.5e-8 rad, 2.8e-5 m/s,
#: 4.4e-8 m, 3.5e-5 m/s, 4.2e-3 N (psoas_l, F0 1113 N; OpenSim stops at 1e-8 F0 of force error).
TOLERANCES = {"FiberLength": 1e-6, "PennationAngle": 1e-6, "FiberVelocity": 5e-4,
              "TendonLength": 1e-6, "TendonVelocity": 5e-4, "TendonForce": 0.05}
OURS = {"FiberLength": "fiber_lengths", "PennationAngle": "pennation_angles",
        "FiberVelocity": "fiber_velocities", "TendonLength": "tendon_lengths",
        "TendonVelocity": "tendon_velocities", "TendonForce": "tendon_forces",
        "NormalizedFiberLength": "normalized_fiber_lengths",
        "NormFiberVelocity": "normalized_fiber_velocities"}


@pytest.fixture(scope="module")
def opensim(tmp_path_factory) -> tuple[dict, Path]:
    workdir = tmp_path_factory.mktemp("opensim_muscle_analysis")
    files = load_trial("subject01_walk1").write_opensim_files(workdir / "trial")
    model = write_osim(load_model("subject01_gait2354"), workdir / "subject01.osim")
    result = run_opensim({
        "task": "muscle_analysis", "model": model, "coordinates_mot": files["coordinates"],
        "lowpass": LOWPASS, "start": START, "end": END, "solve_for_equilibrium": True,
        "output_dir": workdir / "ma"}, workdir / "ma")
    return result, workdir / "ma"


def test_fiber_and_tendon_states_match_opensims_muscle_analysis(opensim):
    result, directory = opensim
    model = load_model("subject01_gait2354")
    ours = muscle_analysis(model, load_trial("subject01_walk1").coordinates, lowpass=LOWPASS,
                           start=START, end=END)
    names = list(model.muscle_names)
    reference = {q: read_sto(result["outputs"][q]) for q in
                 ("FiberLength", "PennationAngle", "FiberVelocity", "TendonLength",
                  "TendonForce", "TendonPower", "NormalizedFiberLength", "NormFiberVelocity")}
    time = reference["FiberLength"]["time"].to_numpy()
    np.testing.assert_allclose(ours.lengths.index.to_numpy(), time, atol=1e-7)
    # OpenSim gives up on the same muscle-frames as we do (its log warns, names the muscle)
    log = (directory / "opensim.log").read_text()
    number = r"([0-9]+\.[0-9]+(?:[eE][+-]?[0-9]+)?)"
    warned = [(muscle, float(at)) for at, muscle in re.findall(
        rf"unable to equilibrate muscles at time = {number}.*?In Object '([^']+)'", log,
        flags=re.S)]
    assert [(m, round(t, 4)) for m, t in ours.unequilibrated] == \
        [(m, round(t, 4)) for m, t in warned]
    assert len(warned) == 1  # bifemlh_l at 1.267 s (its force error stalls at ~2 N)
    # where one muscle fails OpenSim stops equilibrating that frame's later muscles: skip it
    keep = ~np.isin(np.round(time, 4), [round(t, 4) for _, t in warned])
    tendon_power = reference["TendonPower"][names].to_numpy()
    tendon_force = reference["TendonForce"][names].to_numpy()
    with np.errstate(divide="ignore", invalid="ignore"):
        reference_tendon_velocity = -tendon_power / tendon_force  # TendonPower = −F_T v_T
    for quantity, name in OURS.items():
        table = ours.fibers[name][names].to_numpy()[keep]
        expected = (reference_tendon_velocity if quantity == "TendonVelocity"
                    else reference[quantity][names].to_numpy())[keep]
        scale = {"NormalizedFiberLength": 1e-6, "NormFiberVelocity": 1e-4}.get(quantity)
        tolerance = TOLERANCES.get(quantity, scale)
        finite = np.isfinite(expected)  # a slack tendon: no tendon power to divide
        error = np.abs(table - expected)[finite]
        assert error.max() <= tolerance, f"{quantity}: {error.max():.3g} > {tolerance:g}"
    assert (ours.fibers["tendon_forces"].to_numpy() >= 0).all()
