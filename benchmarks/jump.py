"""The max-height jump's solve time (seed model, default mesh) and the --body-mass 75
sensitivity table (which modelling choice sets the height).

    OMP_NUM_THREADS=1 python benchmarks/jump.py [--out benchmarks/results/jump.json]

Prints one line per solve and writes the numbers as JSON; benchmarks/README.md holds them.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from dataclasses import replace
from pathlib import Path

from staticdyn.errors import DataError
from staticdyn.scenarios.jump.model import jump_model
from staticdyn.scenarios.jump.problem import solve_jump
from staticdyn.scenarios.jump.spec import JumpSpec


def _scaled(spec: JumpSpec, force: float = 1.0, arms: float = 1.0) -> JumpSpec:
    muscles = tuple(replace(m, max_isometric_force=m.max_isometric_force * force,
                            ankle_moment_arm=m.ankle_moment_arm * arms,
                            knee_moment_arm=m.knee_moment_arm * arms) for m in spec.muscles)
    return replace(spec, muscles=muscles)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/jump.json"))
    args = parser.parse_args()
    seed = JumpSpec()
    body = seed.with_body_mass(75.0)
    cases = [
        ("seed leg (24.85 kg)", seed),
        ("seed leg, piecewise-constant excitations", seed),
        ("75 kg", body),
        ("75 kg, F0M x2 (two legs' muscles)", _scaled(body, force=2.0)),
        ("75 kg, moment arms x1.25", _scaled(body, arms=1.25)),
        ("75 kg, F0M x2 and arms x1.25", _scaled(body, force=2.0, arms=1.25)),
        ("75 kg, crouch knee 60 deg", replace(body, crouch_knee_flexion=math.radians(60.0))),
        ("75 kg, F0M x2, crouch knee 60 deg",
         replace(_scaled(body, force=2.0), crouch_knee_flexion=math.radians(60.0))),
        ("75 kg, F0M x2, optimal lengths at knee -30 deg",
         replace(_scaled(body, force=2.0), reference_knee_angle=math.radians(-30.0))),
        ("75 kg, F0M x2, v_max 15 L0M/s",
         replace(_scaled(body, force=2.0), max_contraction_velocity=15.0)),
        ("75 kg, F0M x3", _scaled(body, force=3.0)),
        ("75 kg, F0M x2, v_max 15 L0M/s, arms x0.75",
         replace(_scaled(body, force=2.0, arms=0.75), max_contraction_velocity=15.0)),
        ("seed leg, optimal lengths at knee -30 deg",
         replace(seed, reference_knee_angle=math.radians(-30.0))),
        ("seed leg, moment arms x1.25", _scaled(seed, arms=1.25)),
        ("seed leg, moment arms x0.75", _scaled(seed, arms=0.75)),
        ("seed leg, v_max 15 L0M/s", replace(seed, max_contraction_velocity=15.0)),
        ("seed leg, crouch knee 60 deg", replace(seed, crouch_knee_flexion=math.radians(60.0))),
    ]
    rows = []
    for label, spec in cases:
        started = time.perf_counter()
        excitations = "piecewise-constant" if "piecewise" in label else "continuous"
        try:
            result = solve_jump(jump_model(spec), "crouch", progress=False,
                                excitations=excitations,
                                mesh_intervals=36 if excitations != "continuous" else 40)
        except DataError as error:  # e.g. no activations hold the crouch
            rows.append({"case": label, "status": str(error)})
            print(f"{label:48s} {error}", flush=True)
            continue
        wall = time.perf_counter() - started
        rows.append({"case": label, "status": result.solution.status,
                     "jump_height_m": result.jump_height, "lift_off_time_s": result.lift_off_time,
                     "iterations": result.solution.iterations,
                     "solve_seconds": result.solution.solve_seconds, "wall_seconds": wall})
        print(f"{label:48s} {result.solution.status:16s} height {result.jump_height:8.4f} m, "
              f"lift-off {result.lift_off_time:.3f} s, {result.solution.iterations} it, "
              f"IPOPT {result.solution.solve_seconds:.1f} s, wall {wall:.1f} s", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    model_name = next((line.split(":", 1)[1].strip() for line in
                       Path("/proc/cpuinfo").read_text().splitlines()
                       if line.startswith("model name")), platform.machine()) \
        if Path("/proc/cpuinfo").exists() else platform.machine()
    args.out.write_text(json.dumps({"cpu": model_name, "load_average": os.getloadavg(),
                                    "date": time.strftime("%Y-%m-%d"), "cases": rows},
                                   indent=2) + "\n")


if __name__ == "__main__":
    main()
