"""Running optimality criteria as data: the seed's numbers and every choice where it is silent.

Seed: Miller, Umberger, Hamill & Caldwell (2012) Proc R Soc B 279:1498 ("Evaluation of the
minimum energy hypothesis and other potential optimality criteria for human running",
``miller_2012_running_optimality.txt``; reading note ``scenarios/running_criteria.md``).
docs/scenarios/running.md lists each gap and the choice made; nothing else in
:mod:`staticdyn.scenarios.running` holds a modelling number.

Units: kg, m, rad, N, s, W.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["CRITERIA", "RunningSpec", "SEED_TABLE", "running_bounds_degrees"]

#: The seed's three optimality criteria (§2c), by CLI name.
CRITERIA = ("mincot", "minact", "minstress")

#: The seed's results (§3, reading note's table): human mean ± SD and the three predictions.
#: None where the seed gives no number for that column.
SEED_TABLE: dict[str, dict[str, Any]] = {
    "cost_of_transport_j_per_kg_m": {"human": (4.24, 0.90), "mincot": 3.6, "minact": 4.4,
                                     "minstress": 4.7},
    "speed_m_per_s": {"human": (3.80, 0.50), "mincot": (3.64, 3.67), "minact": (3.64, 3.67),
                      "minstress": (3.64, 3.67)},
    "stride_length_m": {"human": (2.61, 0.27), "mincot": None, "minact": None,
                        "minstress": None},  # "all within 1 SD"
    "stride_frequency_hz": {"human": (1.45, 0.08), "mincot": None, "minact": None,
                            "minstress": None},  # "all within 1 SD"
    "stance_fraction": {"human": (0.38, 0.05), "mincot": 0.31, "minact": 0.31,
                        "minstress": 0.31},  # "predictive stance 31 % of stride"
    "peak_vasti_activation": {"human": None, "mincot": 0.49, "minact": 0.62,
                              "minstress": 0.24},
}


def running_bounds_degrees() -> dict[str, tuple[float, float]]:
    """Coordinate bounds of the running problem, degrees (m for the pelvis translations).

    Moco's walking bounds (``staticdyn.gait.problems.MOCO_BOUNDS_DEGREES``) cut running's
    swing knee flexion (≈ 110°), toe-off plantarflexion (≈ 25°) and hip extension; these are
    the model's coordinate ranges where running needs them, the walking bounds elsewhere
    widened by 10-20°.
    """
    return {"pelvis_tilt": (-35.0, 5.0),
            "hip_flexion_l": (-40.0, 80.0), "hip_flexion_r": (-40.0, 80.0),
            "knee_angle_l": (-120.0, 0.0), "knee_angle_r": (-120.0, 0.0),
            "ankle_angle_l": (-40.0, 30.0), "ankle_angle_r": (-40.0, 30.0)}


@dataclass(frozen=True)
class RunningSpec:
    """The running study (seed §2b-c) on a planar nine-muscles-per-leg model, as data.

    Attributes
    ----------
    model : ``"gait10dof18musc"`` (default): OpenSim's planar model (75.2 kg) with its
        Millard2012 muscles converted to DeGrooteFregly2016 muscles by
        :func:`staticdyn.model.preparation.degroote_muscles` (the 3-D gait work's conversion),
        a lumbar actuator and ``moco_2d_gait``'s heel and MTP spheres scaled to its foot
        (:mod:`staticdyn.scenarios.running.model`); or ``"moco_2d_gait"``: Moco's 2-D gait
        model (gait10dof18musc scaled to 62 kg, DeGroote muscles whose fibre and tendon slack
        lengths Moco tuned, two contact spheres per foot), the first version's model.
    speed : mean forward speed imposed on every criterion, m/s (seed: 3.64-3.67 emerged);
        None: free (no speed constraint; e.g. a sprint maximising it,
        :func:`~staticdyn.scenarios.running.problem.running_problem`'s ``speed_weight``).
    step_time, step_time_sd : the step (half stride) duration's free range is
        ``step_time ± step_time_sd`` s: half of 1/(1.45 ± 0.08 Hz) (seed §3).
    step_time_range : (lower, upper) s of the free step duration instead of
        ``step_time ± step_time_sd``; None: that.
    standing_rate : W/kg added to the muscles' metabolic rate (seed §2b: standing and arm
        swing, 1.93 W/kg), replacing the metabolic model's own basal rate.
    metabolics : the muscle energy model (Umberger et al. 2003, seed ref. 20), tanh-smoothed
        with ``metabolic_smoothing``.
    specific_tension : σ of PCSA = F_max/σ in OC3 (Pa; the reading note's 0.25 MPa).
    passive_weight : the seed's 0.001 on ε_pas (the passive joint moments' penalty).
    tendon : ``"compliant"`` (De Groote 2016's implicit tendon dynamics, as ap2001-2d; the
        seed's Hill muscles have series-elastic tendons) or ``"rigid"`` (as Moco's 2-D
        examples run the model).
    contact : ``"falisse2022"``: PredSim's six spheres per foot (Falisse et al. 2022: four on
        calcn, two on the toes, r 32 mm, stiffness 1e6 N/m², dissipation 2 s/m;
        :mod:`staticdyn.scenarios.running.model`), scaled to the model's foot, as they are;
        ``"moco"``: the heel and MTP ("front") spheres of ``moco_2d_gait`` (scaled to the
        model's foot) with ``contact_stiffness_factor`` and ``toe_sphere``. None: by the model
        — ``"falisse2022"`` on gait10dof18musc (measured: peak vertical GRF 2.6-3.0 BW where
        the moco set gave 12-13 BW; docs/scenarios/running.md), ``"moco"`` on moco_2d_gait
        (its first-version results).
    contact_stiffness_factor : (``contact="moco"`` only) the model's contact-sphere stiffness
        is multiplied by this:
        Moco's walking spheres (3.07e6 N/m²) sink 6 cm at the 7 BW the first running solves
        reached, a ground spring storing the stride's energy for free (a pogo-stick gait with
        21 % stance); ×10 sinks 1.3 cm.
    toe_sphere : (``contact="moco"`` only) a third sphere per foot on ``calcn`` at this
        location (m, the right foot's in ``moco_2d_gait``'s calcn frame, scaled to the
        model's foot; the left's z mirrored) beside the heel and MTP ("front") ones, the
        seed's toe element (the model's toes are welded to calcn); None: two spheres.
    toe_sphere_radius : m.
    lumbar_angle : where ``lock_lumbar`` locks the lumbar joint, deg (the walking reference's
        mean); the guess's lumbar angle.
    lock_lumbar : lock the lumbar joint at ``lumbar_angle`` (the seed's trunk is one segment
        with the pelvis). Off by default: locked, MinAct did not converge (3000 iterations in
        restoration, measured); unlocked it moves within Moco's walking bounds, 0-20°, its
        actuator's torque penalised by ``lumbar_effort`` ∫ T² dt / t_stride.
    lumbar_torque_bound : bound on the lumbar actuator (that holds the lock), N m.
    acceleration_regularization : weight of ∫ Σ q̈² dt (as ap2001-2d: damps oscillating
        iterates), the same for every criterion.
    excitation_regularization : weight of ∫ Σ u² dt / t_stride, the same for every criterion
        (keeps excitations from chattering where the criterion does not see them).
    mesh_intervals, guess_mesh_intervals : Hermite-Simpson intervals of the criteria's solves
        and of the common guess's.
    guess_criterion : the criterion whose coarse solve from the synthetic running guess is the
        common guess of all three.
    tolerance : IPOPT ``tol`` and ``constr_viol_tol``.
    max_iterations : per solve.
    ipopt : IPOPT settings of every solve.
    quasi_newton_stage : each criterion is solved in two stages from the common guess: first
        ``max_iterations`` IPOPT iterations with these settings (L-BFGS Hessian, a small initial
        barrier: a warm start), then to convergence with the exact Hessian (``ipopt``) and
        ``polish_ipopt`` from there (:class:`staticdyn.gait.staging.SolveStage`); None: one
        exact-Hessian solve. Measured (compliant tendons, 50 intervals): with the exact
        Hessian alone MinAct and MinCoT diverged from the common guess (infeasibility 7-370
        after 60-150 iterations: the smoothed Umberger terms' Hessian is strongly indefinite,
        as moco-2d-metabolics' Bhargava terms); with L-BFGS alone MinCoT crawled (dual
        infeasibility 4e-4 after 950 iterations); L-BFGS then exact converged (MinCoT 250 + 34
        iterations) and to a lower optimum (1.0524 against 1.0692 where L-BFGS alone was).
    accept_quasi_newton_optimum : when the quasi-Newton stage converges (IPOPT's tolerances
        met), its solution is the result and the exact-Hessian stage is not run. None: True on
        gait10dof18musc, False on moco_2d_gait (its results were measured with the exact stage
        after a converged L-BFGS one). Measured on gait10dof18musc: after L-BFGS converged
        (MinAct, 190 iterations) the exact-Hessian stage oscillated at an infeasibility of
        3e-5 to 2e-3 for 105 iterations (stopped) without changing the objective (1.35550).
    polish_ipopt : IPOPT settings of the exact-Hessian stage over ``ipopt``.
    criterion_ipopt : per criterion, IPOPT settings over ``ipopt`` for its solve(s).
    """

    model: str = "gait10dof18musc"
    speed: float | None = 3.65
    contact: str | None = None
    step_time: float = 0.345
    step_time_sd: float = 0.019
    step_time_range: tuple[float, float] | None = None
    standing_rate: float = 1.93
    metabolics: str = "umberger2003"
    metabolic_smoothing: float = 10.0
    specific_tension: float = 0.25e6
    passive_weight: float = 0.001
    tendon: str = "compliant"
    contact_stiffness_factor: float = 10.0
    toe_sphere: tuple[float, float, float] | None = (0.235, -0.0157, 0.0)
    toe_sphere_radius: float = 0.015
    lumbar_angle: float = 10.0
    lock_lumbar: bool = False
    lumbar_effort: float = 1e-3
    lumbar_torque_bound: float = 400.0
    acceleration_regularization: float = 1e-5
    excitation_regularization: float = 1e-3
    mesh_intervals: int = 50
    guess_mesh_intervals: int = 15
    guess_criterion: str = "minact"
    tolerance: float = 1e-4
    max_iterations: int = 3000
    ipopt: dict[str, Any] = field(default_factory=lambda: {"mu_strategy": "adaptive"})
    quasi_newton_stage: dict[str, Any] | None = field(default_factory=lambda: {
        "max_iterations": 250,
        "ipopt": {"hessian_approximation": "limited-memory",
                  "limited_memory_aug_solver": "extended", "mu_init": 1e-4}})
    accept_quasi_newton_optimum: bool | None = None
    polish_ipopt: dict[str, Any] = field(default_factory=lambda: {"mu_init": 1e-6})
    criterion_ipopt: dict[str, dict[str, Any]] = field(default_factory=dict)
    bounds_degrees: dict[str, tuple[float, float]] = field(
        default_factory=running_bounds_degrees)

    def __post_init__(self) -> None:
        from staticdyn.errors import DataError
        from staticdyn.scenarios.running.model import CONTACTS, lumbar_coordinate

        lumbar_coordinate(self.model)  # a clear error naming the models
        if self.contact is not None and self.contact not in CONTACTS:
            raise DataError(f"RunningSpec.contact must be one of {CONTACTS}, not "
                            f"{self.contact!r}")

    @property
    def contact_set(self) -> str:
        """``contact``, its None resolved by the model."""
        if self.contact is None:
            return "moco" if self.model == "moco_2d_gait" else "falisse2022"
        return self.contact

    @property
    def accepts_quasi_newton_optimum(self) -> bool:
        """``accept_quasi_newton_optimum``, its None resolved by the model."""
        if self.accept_quasi_newton_optimum is None:
            return self.model != "moco_2d_gait"
        return bool(self.accept_quasi_newton_optimum)

    @property
    def step_time_bounds(self) -> tuple[float, float]:
        """(lower, upper) of the free step duration, s."""
        if self.step_time_range is not None:
            return float(self.step_time_range[0]), float(self.step_time_range[1])
        return self.step_time - self.step_time_sd, self.step_time + self.step_time_sd

    def coordinate_bounds(self) -> dict[str, tuple[float, float]]:
        """rad (m for translations), for :func:`staticdyn.gait.elements.gait_variables`."""
        bounds = {k: (math.radians(a), math.radians(b))
                  for k, (a, b) in self.bounds_degrees.items()}
        bounds["pelvis_tx"] = (0.0, 3.0)
        bounds["pelvis_ty"] = (0.7, 1.3)
        lumbar = math.radians(self.lumbar_angle)
        bounds["lumbar"] = (lumbar, lumbar) if self.lock_lumbar else (0.0, math.radians(20.0))
        return bounds
