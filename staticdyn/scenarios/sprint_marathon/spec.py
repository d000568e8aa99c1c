"""The sprint vs marathon specialization study as data: the seed's ten simulations and every
choice where it is silent.

Seed: "Musculoskeletal specialization for sprinting and distance running"
(``sprint_marathon_specialization.txt``, methods only; reading note
``scenarios/sprint_marathon.md``). docs/scenarios/sprint_marathon.md lists each gap and the
choice made; nothing else in :mod:`staticdyn.scenarios.sprint_marathon` holds a modelling
number.

Units: kg, m, s, W.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from staticdyn.scenarios.running.spec import RunningSpec

__all__ = ["DESIGNS", "SIMULATIONS", "TASKS", "Simulation", "SprintMarathonSpec"]

#: The two tasks: maximise the mean speed, or run 3.33 m/s at least energy per distance.
TASKS = ("sprint", "marathon")
#: What a simulation may change of the body: nothing (the generic body), the skeleton's
#: per-segment scale factors, the muscles' PCSA factors.
DESIGNS = ("GEN", "SKEL", "MUSC")


@dataclass(frozen=True)
class Simulation:
    """One row of the seed's table.

    Attributes
    ----------
    number : the seed's SIM number, 1-10.
    task : ``"sprint"`` or ``"marathon"``.
    design : ``"GEN"``, ``"SKEL"`` or ``"MUSC"`` — which design parameters are not 1.
    design_from : None: the design is optimized with the motion (within its box; GEN: none);
        else the SIM number whose optimized design this one is fixed at (a crossed design).
    start_from : the simulation whose solution is the guess (None: the common guess).
    label : the seed's model name (GEN, SPRINT_SKEL, ...).
    """

    number: int
    task: str
    design: str
    design_from: int | None
    start_from: int | None
    label: str

    @property
    def free_design(self) -> bool:
        """True when the design parameters are decision variables of this simulation."""
        return self.design != "GEN" and self.design_from is None


#: The seed's table (reading note), in its order. Warm starts: SIM 1 and 2 from the common
#: guess; every other sprint from SIM 1, every other marathon from SIM 2 (the generic body's
#: solution of the same task: a feasible point of each box).
SIMULATIONS: tuple[Simulation, ...] = (
    Simulation(1, "sprint", "GEN", None, None, "GEN"),
    Simulation(2, "marathon", "GEN", None, None, "GEN"),
    Simulation(3, "sprint", "SKEL", None, 1, "SPRINT_SKEL"),
    Simulation(4, "marathon", "SKEL", None, 2, "MARATHON_SKEL"),
    Simulation(5, "sprint", "SKEL", 4, 1, "MARATHON_SKEL"),
    Simulation(6, "marathon", "SKEL", 3, 2, "SPRINT_SKEL"),
    Simulation(7, "sprint", "MUSC", None, 1, "SPRINT_MUSC"),
    Simulation(8, "marathon", "MUSC", None, 2, "MARATHON_MUSC"),
    Simulation(9, "sprint", "MUSC", 8, 1, "MARATHON_MUSC"),
    Simulation(10, "marathon", "MUSC", 7, 2, "SPRINT_MUSC"),
)


@dataclass(frozen=True)
class SprintMarathonSpec:
    """The study on the running scenario's planar model (its :class:`RunningSpec`), as data.

    Attributes
    ----------
    running : the running scenario's model and problem settings (moco_2d_gait, compliant
        tendons, three contact spheres per foot, Umberger 2003 + 1.93 W/kg, the two-stage
        solve); its ``speed``, ``step_time_range`` and ``mesh_intervals`` are set per task
        from the fields below.
    marathon_speed : the marathon's imposed mean speed, m/s (seed: 3.33).
    guess_speed : the speed of the synthetic running step and of the common guess (MinAct on
        ``running.guess_mesh_intervals``), m/s.
    sprint_step_time_range, marathon_step_time_range : free step (half-cycle) duration, s.
        The seed: "half-cycle duration free"; wide, around a sprint's 0.2-0.25 s and a
        distance runner's 0.3-0.4 s.
    energy_weight : the sprint's small energy term: J = −v̄ / v_ref + energy_weight ·
        CoT / CoT(guess) (reading note: 1e-3), v_ref = ``guess_speed``.
    mesh_intervals : Hermite-Simpson intervals of the ten simulations.
    scale_bounds : per-segment scale factor box (seed: [0.8, 1.2]).
    pcsa_bounds : per-muscle PCSA factor box (seed: [1, 1.2]).
    volume_increase : bound on the total muscle volume increase (seed: 5 %).
    """

    running: RunningSpec = field(default_factory=lambda: RunningSpec(speed=3.33))
    marathon_speed: float = 3.33
    guess_speed: float = 3.33
    sprint_step_time_range: tuple[float, float] = (0.15, 0.40)
    marathon_step_time_range: tuple[float, float] = (0.25, 0.45)
    energy_weight: float = 1e-3
    mesh_intervals: int = 30
    scale_bounds: tuple[float, float] = (0.8, 1.2)
    pcsa_bounds: tuple[float, float] = (1.0, 1.2)
    volume_increase: float = 0.05

    def task_spec(self, task: str) -> RunningSpec:
        """The running spec of ``task``'s problem: the sprint's speed free, the marathon's
        imposed; each its step-time range and the study's mesh."""
        if task == "sprint":
            return replace(self.running, speed=None,
                           step_time_range=tuple(self.sprint_step_time_range),
                           mesh_intervals=self.mesh_intervals)
        if task == "marathon":
            return replace(self.running, speed=self.marathon_speed,
                           step_time_range=tuple(self.marathon_step_time_range),
                           mesh_intervals=self.mesh_intervals)
        raise ValueError(f"task must be one of {TASKS}, not {task!r}")

    def guess_spec(self) -> RunningSpec:
        """The running spec of the common guess (the running scenario's, at ``guess_speed``)."""
        return replace(self.running, speed=self.guess_speed)

    def describe(self) -> dict[str, Any]:
        """The spec as JSON-ready data (``summary.json``'s ``spec``)."""
        import dataclasses

        return dataclasses.asdict(self)
