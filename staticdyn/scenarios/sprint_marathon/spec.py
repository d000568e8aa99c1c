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
from typing import TYPE_CHECKING, Any

from staticdyn.scenarios.running.spec import RunningSpec

if TYPE_CHECKING:
    from staticdyn.model.design import DesignSpace
    from staticdyn.model.model import Model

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
#: guess; the free designs (SIM 3, 4, 7, 8) and the crossed muscles (SIM 9, 10) from the
#: generic body's solution of the same task (SIM 1 for sprints, SIM 2 for marathons: a
#: feasible point of each box, the same geometry); the crossed skeletons from the solution
#: on that skeleton (SIM 5 from SIM 4, SIM 6 from SIM 3): the generic body's motion does not
#: fit another skeleton (SIM 6 from SIM 2 started 7e3 infeasible and was still 23 after 400
#: iterations, measured).
SIMULATIONS: tuple[Simulation, ...] = (
    Simulation(1, "sprint", "GEN", None, None, "GEN"),
    Simulation(2, "marathon", "GEN", None, None, "GEN"),
    Simulation(3, "sprint", "SKEL", None, 1, "SPRINT_SKEL"),
    Simulation(4, "marathon", "SKEL", None, 2, "MARATHON_SKEL"),
    Simulation(5, "sprint", "SKEL", 4, 4, "MARATHON_SKEL"),
    Simulation(6, "marathon", "SKEL", 3, 3, "SPRINT_SKEL"),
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
        from the fields below. Its exact-Hessian stage starts where the L-BFGS stage ended
        (``polish_ipopt``): IPOPT's bound push 1e-8 (with the default 1e-2 the marathon's
        stage started 5 % above the L-BFGS stage's objective) and the adaptive barrier
        capped at ``mu_max`` 1e-4 (uncapped, it rose from 1e-6 to 0.04 in the second
        iteration and the stage diverged: infeasibility 1-180, measured at 30 intervals,
        the marathon with the default bound push, the sprint with 1e-8).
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
    scale_axes : the scaled body axes (seed: x, y, z; on the planar model z changes only the
        segments' masses and inertias).
    pcsa_bounds : per-muscle PCSA factor box (seed: [1, 1.2]).
    volume_increase : bound on the total muscle volume increase (seed: 5 %).
    warm_start_quasi_newton : solve SIM 3-10 (each from a converged solution) in the running
        scenario's two stages (L-BFGS, then exact Hessian); False: one exact-Hessian solve.
    warm_start_ipopt : IPOPT settings of SIM 3-10's solves: a small barrier, capped (as
        ``running.polish_ipopt``), and IPOPT's bound push 1e-8 instead of 1e-2 (the default
        moves a start at its bounds 1 % inside, away from the solution it starts from).
    """

    running: RunningSpec = field(default_factory=lambda: RunningSpec(
        model="moco_2d_gait", speed=3.33,
        polish_ipopt={"mu_init": 1e-6, "mu_max": 1e-4, "bound_push": 1e-8, "bound_frac": 1e-8}))
    marathon_speed: float = 3.33
    guess_speed: float = 3.33
    sprint_step_time_range: tuple[float, float] = (0.15, 0.40)
    marathon_step_time_range: tuple[float, float] = (0.25, 0.45)
    energy_weight: float = 1e-3
    mesh_intervals: int = 30
    scale_bounds: tuple[float, float] = (0.8, 1.2)
    scale_axes: str = "xyz"
    pcsa_bounds: tuple[float, float] = (1.0, 1.2)
    volume_increase: float = 0.05
    warm_start_quasi_newton: bool = False
    warm_start_ipopt: dict[str, Any] = field(default_factory=lambda: {
        "mu_init": 1e-6, "mu_max": 1e-4, "bound_push": 1e-8, "bound_frac": 1e-8})

    def task_spec(self, task: str, warm: bool = False) -> RunningSpec:
        """The running spec of ``task``'s problem: the sprint's speed free, the marathon's
        imposed; each its step-time range and the study's mesh. ``warm``: started from
        a solution of the same task (SIM 3, 4, 7-10): one exact-Hessian solve with
        :attr:`warm_start_ipopt` unless :attr:`warm_start_quasi_newton`; else (SIM 1, 2
        from the common guess, SIM 5, 6 from the other task's solution) the running
        scenario's two stages."""
        if task == "sprint":
            spec = replace(self.running, speed=None,
                           step_time_range=tuple(self.sprint_step_time_range),
                           mesh_intervals=self.mesh_intervals)
        elif task == "marathon":
            spec = replace(self.running, speed=self.marathon_speed,
                           step_time_range=tuple(self.marathon_step_time_range),
                           mesh_intervals=self.mesh_intervals)
        else:
            raise ValueError(f"task must be one of {TASKS}, not {task!r}")
        if warm and not self.warm_start_quasi_newton:
            spec = replace(spec, quasi_newton_stage=None,
                           ipopt={**spec.ipopt, **self.warm_start_ipopt})
        return spec

    def design_space(self, design: str, model: Model) -> DesignSpace | None:
        """The design parameters of ``design`` on ``model`` (the running scenario's model):
        SKEL, three scale factors (x, y, z) per segment of every body, left and right
        together, in :attr:`scale_bounds`; MUSC, one PCSA factor per muscle, left and right
        together, in :attr:`pcsa_bounds`; GEN, None."""
        from staticdyn.model.design import DesignSpace

        if design == "GEN":
            return None
        if design == "SKEL":
            return DesignSpace.skeleton(model, scale_bounds=tuple(self.scale_bounds),
                                        axes=self.scale_axes)
        if design == "MUSC":
            return DesignSpace.strength(model, pcsa_bounds=tuple(self.pcsa_bounds))
        raise ValueError(f"design must be one of {DESIGNS}, not {design!r}")

    def guess_spec(self) -> RunningSpec:
        """The running spec of the common guess (the running scenario's, at ``guess_speed``)."""
        return replace(self.running, speed=self.guess_speed)

    def describe(self) -> dict[str, Any]:
        """The spec as JSON-ready data (``summary.json``'s ``spec``)."""
        import dataclasses

        return dataclasses.asdict(self)
