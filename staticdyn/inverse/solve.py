"""``dynamic_inverse``: muscle excitations, activations and forces over a prescribed motion by
direct collocation (De Groote et al. 2016; OpenSim Moco's ``MocoInverse``).

The motion is splined as inverse dynamics does (:func:`staticdyn.process_kinematics` at the
collocation points), the joint moments come from inverse dynamics with the ground reactions (or
from a moments table), the problem is :mod:`staticdyn.inverse.problem`'s optimal-control
problem, transcribed and solved by :mod:`staticdyn.ocp` (IPOPT), started from static
optimization's solution at the same grid points.
"""

from __future__ import annotations

import functools
import math
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.errors import DataError
from staticdyn.inverse.problem import (
    DEFAULT_SMOOTHING,
    DynamicInverseProblem,
    NodeData,
    along_tendon,
    default_time_constants,
    node_data,
    node_functions,
    optimal_control_problem,
)
from staticdyn.inverse_dynamics import Kinematics, generalized_forces, process_kinematics
from staticdyn.model.model import Model
from staticdyn.motion import generalized_force_names, load_coordinates
from staticdyn.ocp import DynamicSolution, Guess, solve
from staticdyn.ocp.schemes import collocation_grid, normalized_mesh
from staticdyn.static.compliant import iterate_compliant
from staticdyn.static.qp import solve_frames
from staticdyn.static.solve import _moments_at_frames, assemble, load_reserves

#: Moco's usual mesh interval for MocoInverse, s.
DEFAULT_MESH_INTERVAL = 0.02


@dataclass(frozen=True)
class DynamicInverseSolution:
    """Excitations, activations and forces at every collocation point, with the solver's
    account of itself (the tables of :class:`staticdyn.StaticSolution`, plus excitations).

    Attributes
    ----------
    problem : the formulation solved.
    activations : DataFrame (n_nodes, n_muscles + n_reserves): activations (0–1) and reserve
        controls, OpenSim names, index ``time`` (every grid point: mesh points and midpoints).
    excitations : DataFrame (n_nodes, n_muscles) (the activations for ``activation="none"``).
    forces : DataFrame: muscle forces along the tendon (N), then reserve forces (N m or N).
    moment_residual : Series (n_nodes,) max |Σ moments − T| per node, N m (unscaled).
    target_moments : DataFrame (n_nodes, n_coordinates): the inverse-dynamics moments T.
    kinematics : q, q̇, q̈ at the nodes.
    status : IPOPT's return status; success : it is a success status.
    objective, objective_terms : ∫ Σ e^p dt (or a^p) and the reserves' term.
    iterations, solve_seconds, setup_seconds : IPOPT iterations, wall time of the IPOPT call,
        of assembly, transcription and the static guess.
    max_constraint_violation : of the NLP (its own units; moments in N m).
    dynamic : the raw :class:`staticdyn.ocp.DynamicSolution`.
    """

    problem: DynamicInverseProblem
    activations: pd.DataFrame
    excitations: pd.DataFrame
    forces: pd.DataFrame
    moment_residual: pd.Series
    target_moments: pd.DataFrame
    kinematics: Kinematics = field(repr=False)
    status: str
    success: bool
    message: str
    objective: float
    objective_terms: dict[str, float]
    iterations: int
    solve_seconds: float
    setup_seconds: float
    max_constraint_violation: float
    dynamic: DynamicSolution = field(repr=False)
    data: NodeData = field(repr=False)

    @property
    def time(self) -> np.ndarray:
        """(n_nodes,) s."""
        return self.activations.index.to_numpy()

    @property
    def muscle_activations(self) -> pd.DataFrame:
        """Muscle activations only."""
        return self.activations[list(self.problem.model.muscle_names)]

    @property
    def muscle_forces(self) -> pd.DataFrame:
        """Muscle forces only (N)."""
        return self.forces[list(self.problem.model.muscle_names)]

    @property
    def reserve_forces(self) -> pd.DataFrame:
        """Reserve forces only (N m or N)."""
        return self.forces[[r.name for r in self.problem.reserves]]

    def to_sto(self, directory: str | Path) -> dict[str, Path]:
        """Write ``activations.sto``, ``excitations.sto`` and ``forces.sto`` into
        ``directory`` (atomically each)."""
        from staticdyn.io.storage import write_storage

        directory = Path(directory)
        paths = {}
        for name in ("activations", "excitations", "forces"):
            paths[name] = directory / f"{name}.sto"
            write_storage(getattr(self, name).reset_index(), paths[name], in_degrees=False,
                          name=f"Dynamic inverse {name}")
        return paths

    def summary(self) -> dict:
        """The JSON summary of the CLI."""
        return {
            "frames": int(len(self.activations)),
            "mesh_intervals": int(self.dynamic.mesh_intervals),
            "method": self.dynamic.method,
            "solve_seconds": self.solve_seconds,
            "setup_seconds": self.setup_seconds,
            "iterations": self.iterations,
            "status": self.status,
            "success": self.success,
            "objective": self.objective,
            "objective_terms": self.objective_terms,
            "max_constraint_violation": self.max_constraint_violation,
            "max_moment_residual": float(self.moment_residual.max()),
            "max_moment_residual_units": "N m (N for translations), unscaled",
            "muscles": self.problem.muscles,
            "activation": self.problem.activation,
            "criterion": self.problem.criterion,
            "exponent": self.problem.exponent,
            "reserves": [r.name for r in self.problem.reserves],
            "message": self.message,
        }


def collocation_times(start: float, end: float, mesh_interval: float,
                      method: str) -> tuple[int, np.ndarray]:
    """(number of mesh intervals, (n_grid,) grid times, s) for a uniform mesh of intervals of at
    most ``mesh_interval`` s between ``start`` and ``end``."""
    if not mesh_interval > 0:
        raise DataError(f"mesh_interval must be > 0 s, got {mesh_interval}")
    if not end > start:
        raise DataError(f"end time {end:g} s must be after start time {start:g} s")
    # Moco's count: the fewest intervals no longer than mesh_interval (55 for 1.09 s at 0.02 s).
    intervals = max(1, math.ceil((end - start) / mesh_interval - 1e-9))
    grid, _, _ = collocation_grid(method, normalized_mesh(intervals))
    return intervals, start + grid * (end - start)


def dynamic_inverse(model: Model, coordinates: pd.DataFrame | str | Path,
                    moments: pd.DataFrame | str | Path | None = None, loads=None, *,
                    muscles: str = "flv", activation: str = "anderson_pandy",
                    criterion: str | None = None, exponent: float = 2, reserves=None,
                    start: float | None = None, end: float | None = None,
                    lowpass: float | None = None,
                    mesh_interval: float = DEFAULT_MESH_INTERVAL,
                    method: str = "trapezoidal",
                    activation_time_constants: tuple[float, float] | None = None,
                    excitation_smoothing: float | None = None,
                    initial_activation_from_excitation: bool = False,
                    free_midpoint_excitations: bool = False,
                    tolerance: float = 1e-4, constraint_tolerance: float = 1e-4,
                    max_iterations: int = 500, progress: bool = False,
                    ipopt_options: dict | None = None) -> DynamicInverseSolution:
    """Dynamic optimization of muscle forces on a prescribed motion (MocoInverse).

    Parameters
    ----------
    model : the model (muscles converted to DeGrooteFregly2016 for ``flv-compliant``,
        :func:`staticdyn.model.preparation.degroote_muscles`, each muscle's tendon strain).
    coordinates : coordinates table or .mot path.
    moments : joint moments table / .sto (``<coord>_moment``); default inverse dynamics with
        ``loads``.
    loads : ExternalLoads or .xml path (ground reactions).
    muscles : ``ideal``, ``flv`` (rigid tendon) or ``flv-compliant`` (De Groote 2016 tendon
        force states).
    activation : ``anderson_pandy`` (A&P 2001 Eq. 2, 22 ms / 200 ms), ``de_groote`` (each
        muscle's time constants) or ``none`` (activation as the control: static optimization
        at every grid point).
    criterion : ``excitation`` (∫ Σ e^p dt, as MocoInverse) or ``activation`` (∫ Σ a^p dt);
        default ``excitation`` for ``de_groote`` (MocoInverse's formulation), ``activation``
        otherwise: with A&P Eq. 2 an excitation criterion favours bursts of excitation
        (u² is concave in ȧ where a > τ_rise/τ_fall), see :data:`DEFAULT_SMOOTHING`.
    exponent : p; reserves enter as ∫ Σ c^p dt.
    reserves : actuator .xml (e.g. CMC actuators), specs or ``{coordinate: optimal_force}``.
    start, end : time range (s); default the whole motion. lowpass : Hz.
    mesh_interval : s (the mesh has ceil((end − start)/mesh_interval) intervals, as Moco's).
    method : ``trapezoidal`` (default: collocation points = mesh points; measured faster, with
        fewer iterations, than Hermite–Simpson here) or ``hermite-simpson`` (Moco's default;
        the moments are then met at the interval midpoints too).
    activation_time_constants : (rise, fall) s for every muscle, overriding the defaults.
    excitation_smoothing : λ of λ ∫ Σ ė² dt, s² (excitations become states); default
        :data:`DEFAULT_SMOOTHING` for ``anderson_pandy``, 0 otherwise.
    initial_activation_from_excitation : a(t0) = e(t0) (as MocoInverse); default the initial
        activation is free.
    free_midpoint_excitations : with ``hermite-simpson``, the excitations at the interval
        midpoints are free variables (as MocoInverse: ``interpolate_control_midpoints``
        false); default they are interpolated (the mean of the mesh values).
    tolerance, constraint_tolerance, max_iterations, ipopt_options : IPOPT's (``tol`` and
        ``dual_inf_tol``; ``constr_viol_tol`` and ``compl_inf_tol``: the moments are met to
        ``constraint_tolerance`` N m).
    progress : show IPOPT's iterations on stderr.

    Returns
    -------
    DynamicInverseSolution (``success`` False and the last iterate when IPOPT fails).
    """
    started = wallclock.perf_counter()
    if method not in ("hermite-simpson", "trapezoidal"):
        raise DataError(f"method must be 'hermite-simpson' or 'trapezoidal', got {method!r}")
    if muscles == "flv-compliant" and any(m.kind != "DeGrooteFregly2016Muscle"
                                          for m in model.muscles):
        from staticdyn.model.preparation import degroote_muscles

        model = degroote_muscles(model, tendon="compliant")
    specs = load_reserves(model, reserves)
    if activation in ("anderson_pandy", "de_groote", "none"):
        rise, fall = default_time_constants(model, activation)
        if activation_time_constants is not None and activation != "none":
            rise = np.full(model.n_muscles, float(activation_time_constants[0]))
            fall = np.full(model.n_muscles, float(activation_time_constants[1]))
    else:
        rise = fall = np.zeros(0)
    if criterion is None:
        criterion = "excitation" if activation == "de_groote" else "activation"
    if excitation_smoothing is None:
        excitation_smoothing = DEFAULT_SMOOTHING if activation == "anderson_pandy" else 0.0
    problem = DynamicInverseProblem(model, muscles=muscles, activation=activation,
                                    criterion=criterion, exponent=float(exponent),
                                    reserves=specs, activation_time_constants=tuple(rise),
                                    deactivation_time_constants=tuple(fall),
                                    excitation_smoothing=float(excitation_smoothing),
                                    initial_activation_from_excitation=bool(
                                        initial_activation_from_excitation),
                                    free_midpoint_excitations=bool(free_midpoint_excitations))
    process_kinematics(model, coordinates, lowpass=lowpass, start=start, end=end)  # checks
    # The grid spans the requested range, or the file's times: the spline of the (filtered)
    # coordinates covers them (OpenSim's low-pass filter resamples the motion, so its first
    # and last frames may lie a hair, ~1e-7 s, outside the file's times, where the grid may
    # not go). Not the storage frames within the range: an end between frames (1.59 s on
    # 60 Hz data) would become the last frame before it (1.5833 s).
    recorded = load_coordinates(coordinates)["time"].to_numpy(dtype=float)
    first, last = float(recorded[0]), float(recorded[-1])
    start = first if start is None else max(float(start), first)
    end = last if end is None else min(float(end), last)
    intervals, times = collocation_times(start, end, mesh_interval, method)
    kinematics = process_kinematics(model, coordinates, lowpass=lowpass, start=start, end=end,
                                    times=times)
    target = (_moments_at_frames(model, moments, times) if moments is not None
              else generalized_forces(model, kinematics, loads))
    return solve_dynamic_inverse(problem, kinematics, target, intervals, method=method,
                                 tolerance=tolerance,
                                 constraint_tolerance=constraint_tolerance,
                                 max_iterations=max_iterations, progress=progress,
                                 ipopt_options=ipopt_options,
                                 setup_started=started)


def static_guess(problem: DynamicInverseProblem, data: NodeData, kinematics: Kinematics,
                 target: np.ndarray) -> tuple[Guess, np.ndarray]:
    """The initial guess from static optimization at the grid points, and the reserve scales
    (their largest |control|, at least 1). Compliant tendons: static optimization with the
    same (DeGroote) compliant muscles (:mod:`staticdyn.static.compliant`), whose tendon forces
    meet the moments and nearly satisfy the fiber–tendon equilibrium; otherwise the same
    per-frame QP as the dynamic problem's."""
    frames = data.frames
    backend = "daqp" if problem.exponent == 2 else "cvxpy"
    m = problem.model.n_muscles
    solve = functools.partial(solve_frames, exponent=problem.exponent, backend=backend)
    if problem.compliant:
        # What solve_static_problem does for flv-compliant, on the frames assembled already.
        compliant, result, _, _ = iterate_compliant(
            frames, solve, problem.model, frames.extras["muscle_tendon_length"],
            frames.extras["lengthening_speed"])
        x = result.x
        muscle_force = x[:, :m] * compliant.force_per_activation + compliant.passive_force
    else:
        x = solve(frames).x
        muscle_force = None
    activation = np.clip(x[:, :m], frames.lower[:m], frames.upper[:m])
    reserves = x[:, m:]
    time = data.time
    rate = np.gradient(activation, time, axis=0)
    states, controls = [activation], [rate if problem.activation == "none" else activation]
    if problem.compliant:
        f0 = np.array([mu.max_isometric_force for mu in problem.model.muscles])
        tendon_force = np.clip(muscle_force / f0, 0.0, 5.0)
        states.append(tendon_force)
        controls.append(np.gradient(tendon_force, time, axis=0))
    if problem.smoothed:
        states.append(activation)  # excitation = activation
        controls[0] = rate
    controls.append(reserves)
    scales = np.maximum(np.abs(reserves).max(axis=0, initial=0.0), 1.0)
    return Guess(time, np.hstack(states), np.hstack(controls)), scales


def solve_dynamic_inverse(problem: DynamicInverseProblem, kinematics: Kinematics,
                          target: np.ndarray, mesh_intervals: int, *,
                          method: str = "trapezoidal", tolerance: float = 1e-4,
                          constraint_tolerance: float = 1e-4, max_iterations: int = 500,
                          progress: bool = False, ipopt_options: dict | None = None,
                          setup_started: float | None = None) -> DynamicInverseSolution:
    """Solve ``problem`` on ``kinematics`` (at the grid points of ``mesh_intervals`` uniform
    intervals of ``method``) for the joint moments ``target`` (n_grid, n_coordinates)."""
    setup_started = wallclock.perf_counter() if setup_started is None else setup_started
    frames = along_tendon(problem, assemble(problem.static_problem, kinematics, target))
    data = node_data(problem, frames)
    guess, reserve_scales = static_guess(problem, data, kinematics, target)
    ocp = optimal_control_problem(problem, data, guess, reserve_scales)
    setup = wallclock.perf_counter() - setup_started
    dynamic = solve(ocp, mesh_intervals, method, tolerance=tolerance,
                    constraint_tolerance=constraint_tolerance, max_iterations=max_iterations,
                    progress=progress, ipopt_options=ipopt_options)
    return _solution(problem, kinematics, target, data, dynamic, setup)


def _solution(problem: DynamicInverseProblem, kinematics: Kinematics, target: np.ndarray,
              data: NodeData, dynamic: DynamicSolution, setup: float) -> DynamicInverseSolution:
    model = problem.model
    m, r = model.n_muscles, len(problem.reserves)
    x = dynamic.states.to_numpy()
    u = dynamic.controls.to_numpy()
    activation = x[:, :m]
    reserves = u[:, u.shape[1] - r:] if r else np.zeros((len(x), 0))
    if problem.activation == "none":
        excitation = activation
    elif problem.smoothed:
        excitation = x[:, x.shape[1] - m:]
    else:
        excitation = u[:, :m]
    frames = data.frames
    if problem.compliant:
        f0 = np.array([mu.max_isometric_force for mu in model.muscles])
        muscle_force = x[:, m:2 * m] * f0
    else:
        muscle_force = activation * frames.force_per_activation + frames.passive_force
    optimal = np.array([spec.optimal_force for spec in problem.reserves])
    moments = data.functions[0] if data.functions else node_functions(problem, data)[0]
    residual = np.abs(np.asarray(moments.map(len(x))(x.T, u.T, data.values.T))).max(axis=0)
    index = pd.Index(data.time, name="time")
    muscle_names = list(model.muscle_names)
    reserve_names = [spec.name for spec in problem.reserves]
    force_names = generalized_force_names(model)
    return DynamicInverseSolution(
        problem=problem,
        activations=pd.DataFrame(np.hstack([activation, reserves]),
                                 columns=muscle_names + reserve_names, index=index),
        excitations=pd.DataFrame(excitation, columns=muscle_names, index=index),
        forces=pd.DataFrame(np.hstack([muscle_force, reserves * optimal]),
                            columns=muscle_names + reserve_names, index=index),
        moment_residual=pd.Series(residual, index=index, name="moment_residual"),
        target_moments=pd.DataFrame(np.asarray(target), columns=force_names, index=index),
        kinematics=kinematics,
        status=dynamic.status, success=dynamic.success, message=dynamic.message,
        objective=dynamic.objective, objective_terms=dict(dynamic.objective_terms),
        iterations=dynamic.iterations, solve_seconds=dynamic.solve_seconds,
        setup_seconds=setup + dynamic.setup_seconds,
        max_constraint_violation=dynamic.max_constraint_violation,
        dynamic=dynamic, data=data)
