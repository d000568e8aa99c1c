"""``static_optimization``: per-frame muscle redundancy over a whole motion in one call."""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.errors import DataError
from staticdyn.inverse_dynamics import Kinematics, generalized_forces, process_kinematics
from staticdyn.io.actuators import CoordinateActuatorSpec, read_actuators
from staticdyn.model.model import Model
from staticdyn.model.paths import muscle_paths
from staticdyn.motion import generalized_force_names
from staticdyn.static.physiology import muscle_force_factors
from staticdyn.static.problem import (
    FrameData,
    StaticProblem,
    constant_moment_arms,
    reserve_bounds,
    reserve_generalized_forces,
)
from staticdyn.static.qp import QPResult, choose_backend, solve_frames


@dataclass(frozen=True)
class StaticSolution:
    """Activations and forces per frame, with the solver's account of itself.

    Attributes
    ----------
    activations : DataFrame (n_frames, n_muscles + n_reserves): muscle activations (0-1) and
        reserve controls, OpenSim column names, time index.
    forces : DataFrame: muscle forces (N, along the tendon) then reserve forces (N m or N).
    moment_residual : Series (n_frames,) max |Σ moments − T| per frame, N m.
    status : Series (n_frames,) ``solved`` / ``infeasible`` / ``inaccurate``.
    target_moments : DataFrame of the joint moments T that were met.
    solve_seconds : wall time of the solve (assembly of the per-frame problem excluded).
    assembly_seconds : wall time of building the per-frame problem (paths, muscle factors).
    backend : the backend that solved it; backend_requested : the one asked for (``auto``:
        chosen by the exponent, :func:`staticdyn.static.qp.choose_backend`).
    """

    problem: StaticProblem
    activations: pd.DataFrame
    forces: pd.DataFrame
    moment_residual: pd.Series
    status: pd.Series
    target_moments: pd.DataFrame
    solve_seconds: float
    assembly_seconds: float
    backend: str
    iterations: int
    data: FrameData = field(repr=False)
    kinematics: Kinematics | None = field(default=None, repr=False)
    backend_requested: str = "auto"

    @property
    def success(self) -> bool:
        """True when every frame was solved."""
        return bool((self.status == "solved").all())

    @property
    def infeasible_frames(self) -> list[float]:
        """Times (s) of frames that could not meet the moments."""
        return [float(t) for t in self.status.index[self.status != "solved"]]

    @property
    def message(self) -> str:
        """One line on the outcome."""
        bad = self.infeasible_frames
        if not bad:
            return (f"all {len(self.status)} frames solved; max moment residual "
                    f"{self.moment_residual.max():.2e} N m")
        return (f"{len(bad)} of {len(self.status)} frames not solved (t = "
                f"{', '.join(f'{t:.4f}' for t in bad[:8])}{' ...' if len(bad) > 8 else ''} s); "
                f"worst residual {self.moment_residual.max():.3g} N m")

    @property
    def muscle_forces(self) -> pd.DataFrame:
        """Muscle forces only (N)."""
        return self.forces[list(self.problem.model.muscle_names)]

    @property
    def reserve_forces(self) -> pd.DataFrame:
        """Reserve forces only (N m or N)."""
        return self.forces[self.problem.reserve_names]

    def to_sto(self, directory: str | Path) -> dict[str, Path]:
        """Write ``activations.sto`` and ``forces.sto`` (OpenSim names) into ``directory``."""
        from staticdyn.io.storage import write_storage

        directory = Path(directory)
        paths = {"activations": directory / "activations.sto",
                 "forces": directory / "forces.sto"}
        write_storage(self.activations.reset_index(), paths["activations"], in_degrees=False,
                      name="Static Optimization activations")
        write_storage(self.forces.reset_index(), paths["forces"], in_degrees=False,
                      name="Static Optimization forces")
        return paths

    def summary(self) -> dict:
        """The JSON summary of the CLI."""
        return {
            "frames": int(len(self.status)),
            "solve_seconds": self.solve_seconds,
            "assembly_seconds": self.assembly_seconds,
            "max_moment_residual": float(self.moment_residual.max()),
            "infeasible_frames": self.infeasible_frames,
            "backend": self.backend,
            "backend_requested": self.backend_requested,
            "muscles": self.problem.muscles,
            "criterion": self.problem.criterion,
            "exponent": self.problem.exponent,
            "moment_arms": "paths" if self.problem.moment_arms is None else "constant",
            "iterations": self.iterations,
            "success": self.success,
            "message": self.message,
        }


def load_reserves(model: Model, reserves) -> tuple:
    """Reserve specs from None, an actuator .xml path, a tuple of specs, or a dict
    ``{coordinate: optimal_force}``."""
    if reserves is None:
        return ()
    if isinstance(reserves, str | Path):
        return tuple(read_actuators(reserves))
    if isinstance(reserves, dict):
        return tuple(CoordinateActuatorSpec(name=f"{coordinate}_reserve", coordinate=coordinate,
                                            optimal_force=float(force))
                     for coordinate, force in reserves.items())
    return tuple(reserves)


def _moments_at_frames(model: Model, moments: pd.DataFrame | str | Path,
                       time: np.ndarray) -> np.ndarray:
    """Generalized forces from a table (columns ``<coord>_moment``/``_force`` or coordinate
    names), at the frame times (interpolated by cubic spline when the times differ)."""
    from scipy.interpolate import CubicSpline

    from staticdyn.io.storage import read_storage

    table = moments if isinstance(moments, pd.DataFrame) else read_storage(moments)
    source = str(table.attrs.get("source", "moments"))
    if "time" not in table.columns:
        table = table.reset_index()
    if "time" not in table.columns:
        raise DataError(f"{source}: no 'time' column")
    names = generalized_force_names(model)
    by_coordinate = {}
    for column in table.columns:
        if column == "time":
            continue
        coordinate = column.removesuffix("_moment").removesuffix("_force")
        if coordinate not in model.coordinate_names:
            raise DataError(f"{source}: column {column!r} is not a generalized force of a "
                            f"coordinate of model {model.name!r}")
        by_coordinate[coordinate] = column
    missing = [n for n, c in zip(names, model.coordinate_names, strict=True)
               if c not in by_coordinate]
    if missing:
        raise DataError(f"{source}: moments missing for {', '.join(missing)}")
    moment_time = table["time"].to_numpy(dtype=float)
    values = np.column_stack([table[by_coordinate[c]].to_numpy(dtype=float)
                              for c in model.coordinate_names])
    bad = ~np.isfinite(values)
    if bad.any():
        row, column = np.argwhere(bad)[0]
        raise DataError(f"{source}: NaN/inf in {names[column]} at time {moment_time[row]:g} s")
    tolerance = 1e-6
    if time[0] < moment_time[0] - tolerance or time[-1] > moment_time[-1] + tolerance:
        raise DataError(f"{source}: moments span {moment_time[0]:g}–{moment_time[-1]:g} s, "
                        f"frames requested {time[0]:g}–{time[-1]:g} s")
    if moment_time.size == time.size and np.allclose(moment_time, time, atol=1e-9):
        return values
    return CubicSpline(moment_time, values, axis=0)(time)


def assemble(problem: StaticProblem, kinematics: Kinematics,
             target: np.ndarray) -> FrameData:
    """Build the per-frame matrices of ``problem`` along ``kinematics``."""
    model = problem.model
    paths = muscle_paths(model, kinematics.q, kinematics.qd)
    if problem.moment_arms is None:
        moment_arms = np.transpose(paths["moment_arms"], (0, 2, 1))
    else:  # constant: the same matrix at every frame
        moment_arms = np.broadcast_to(problem.moment_arm_matrix,
                                      (kinematics.time.size, model.n_coordinates,
                                       model.n_muscles)).copy()
    factors = muscle_force_factors(problem, paths["length"], paths["lengthening_speed"])
    reserves = problem.reserves
    reserve_columns = reserve_generalized_forces(model, reserves, kinematics.q)
    reserve_lower, reserve_upper = reserve_bounds(reserves)
    muscle_lower = np.array([m.min_control for m in model.muscles])
    muscle_upper = np.array([m.max_control for m in model.muscles])
    n_frames = kinematics.time.size
    force_per_activation = factors["force_per_activation"]
    muscle_weights = np.ones((n_frames, model.n_muscles))
    if problem.criterion == "stress":
        # Σ (F/(PCSA σ))^p with PCSA = F0/σ (A&P footnote 1): stress in units of the specific
        # tension, (a f / F0)^p, so the weight on a^p is (f / F0)^p; σ itself drops out.
        f0 = np.array([m.max_isometric_force for m in model.muscles])
        muscle_weights = (force_per_activation / f0) ** problem.exponent
    weights = np.concatenate([muscle_weights, np.ones((n_frames, len(reserves)))], axis=1)
    rows = (slice(None) if problem.coordinates is None
            else [model.coordinate_index(c) for c in problem.coordinates])
    moment_arms = moment_arms[:, rows, :]
    reserve_columns = reserve_columns[:, rows, :]
    target = np.asarray(target)[:, rows]
    return FrameData(
        time=kinematics.time,
        moment_arms=moment_arms,
        force_per_activation=force_per_activation,
        passive_force=factors["passive_force"],
        reserve_columns=reserve_columns,
        target=target,
        lower=np.concatenate([muscle_lower, reserve_lower]),
        upper=np.concatenate([muscle_upper, reserve_upper]),
        weights=weights,
        extras={**{k: v for k, v in factors.items()
                   if k not in ("force_per_activation", "passive_force")},
                "muscle_tendon_length": paths["length"],
                "lengthening_speed": paths["lengthening_speed"]},
    )


def solve_static_problem(problem: StaticProblem, kinematics: Kinematics, target: np.ndarray, *,
                         backend: str = "auto") -> StaticSolution:
    """Assemble and solve ``problem`` at the frames of ``kinematics`` for joint moments
    ``target`` (n_frames, n_coordinates) with ``backend`` (``auto``: :func:`choose_backend`
    of the problem's exponent)."""
    model = problem.model
    requested = backend
    backend = choose_backend(problem.exponent, backend)
    started = wallclock.perf_counter()
    data = assemble(problem, kinematics, target)
    assembly_seconds = wallclock.perf_counter() - started
    iterations_compliant = 0
    solve_started = wallclock.perf_counter()
    if problem.muscles == "flv-compliant":
        from staticdyn.static.compliant import iterate_compliant

        length = data.extras["muscle_tendon_length"]
        speed = data.extras["lengthening_speed"]
        data, result, iterations_compliant, converged = iterate_compliant(
            data, lambda d: solve_frames(d, exponent=problem.exponent, backend=backend),
            model, length, speed)
        if not converged:
            result = QPResult(result.x, np.where(result.status == "solved", "not converged",
                                                 result.status).astype(object),
                              result.residual, result.iterations, result.solve_seconds,
                              result.backend)
    else:
        result = solve_frames(data, exponent=problem.exponent, backend=backend)
    solve_seconds = (wallclock.perf_counter() - solve_started
                     if problem.muscles == "flv-compliant" else result.solve_seconds)
    index = pd.Index(kinematics.time, name="time")
    names = list(model.muscle_names) + problem.reserve_names
    n_muscles = model.n_muscles
    activations = pd.DataFrame(result.x, columns=names, index=index)
    muscle_force = (result.x[:, :n_muscles] * data.force_per_activation + data.passive_force)
    reserve_force = result.x[:, n_muscles:] * np.array(
        [r.optimal_force for r in problem.reserves])
    forces = pd.DataFrame(np.hstack([muscle_force, reserve_force]), columns=names, index=index)
    return StaticSolution(
        problem=problem,
        activations=activations,
        forces=forces,
        moment_residual=pd.Series(result.residual, index=index, name="moment_residual"),
        status=pd.Series(result.status, index=index, name="status"),
        target_moments=pd.DataFrame(
            data.target, index=index,
            columns=[n for n, c in zip(generalized_force_names(model), model.coordinate_names,
                                       strict=True)
                     if problem.coordinates is None or c in problem.coordinates]),
        solve_seconds=solve_seconds,
        assembly_seconds=assembly_seconds,
        backend=result.backend,
        iterations=result.iterations + iterations_compliant,
        data=data,
        kinematics=kinematics,
        backend_requested=requested,
    )


def _read_moment_arms(path: str | Path) -> pd.DataFrame:
    """A moment-arm table from CSV: a ``muscle`` column, then a column per coordinate (m)."""
    path = Path(path)
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as error:
        if isinstance(error, FileNotFoundError):
            raise
        raise DataError(f"{path}: not a moment-arm table ({error})") from None
    if "muscle" not in table.columns:
        raise DataError(f"{path}: no 'muscle' column (a row per muscle, a column per "
                        "coordinate, m)")
    return table


def static_optimization(model: Model, coordinates: pd.DataFrame | str | Path,
                        moments: pd.DataFrame | str | Path | None = None, loads=None, *,
                        muscles: str = "flv", criterion: str = "activation",
                        exponent: float = 2, reserves=None, backend: str = "auto",
                        start: float | None = None, end: float | None = None,
                        lowpass: float | None = None, moment_arms=None) -> StaticSolution:
    """Static optimization over a motion, as OpenSim's Static Optimization tool.

    Parameters
    ----------
    model : the model.
    coordinates : coordinates table or .mot path (time + coordinates).
    moments : generalized forces per frame (table or .sto with ``<coord>_moment`` columns);
        when omitted, computed by inverse dynamics with ``loads``.
    loads : ExternalLoads or .xml path (ground reactions) for the inverse dynamics.
    muscles : ``ideal`` (Eq. 11), ``flv`` (Eq. 12, rigid tendon) or ``flv-compliant``.
    criterion : ``activation`` (Σ a^p) or ``stress`` (Σ (F/PCSA)^p).
    exponent : p.
    reserves : actuator .xml (e.g. CMC actuators), specs, or ``{coordinate: optimal_force}``.
    backend : ``auto`` (default: ``daqp``, the fastest measured, for exponent 2, ``cvxpy``
        otherwise), ``daqp``, ``osqp`` (exponent 2 only) or ``cvxpy`` (any exponent ≥ 1).
    start, end : time range (s); lowpass : cutoff frequency for the coordinates (Hz).
    moment_arms : constant moment arms instead of the paths' at every frame: a table (a row
        per muscle, a column per coordinate, m), a CSV path of one (a ``muscle`` column), or
        anything :func:`~staticdyn.static.problem.constant_moment_arms` takes.

    Returns
    -------
    StaticSolution (frames are AnalyzeTool's: q from the filtered samples, q̇ and q̈ from
    quintic splines, as OpenSim's Static Optimization).
    """
    if moment_arms is not None:
        if isinstance(moment_arms, str | Path):
            moment_arms = _read_moment_arms(moment_arms)
        moment_arms = constant_moment_arms(model, moment_arms)
    problem = StaticProblem(model, muscles=muscles, criterion=criterion,
                            exponent=float(exponent), reserves=load_reserves(model, reserves),
                            moment_arms=moment_arms)
    kinematics = process_kinematics(model, coordinates, lowpass=lowpass, start=start, end=end,
                                    tool="analyze")
    if moments is not None:
        target = _moments_at_frames(model, moments, kinematics.time)
    else:
        target = generalized_forces(model, kinematics, loads)
    return solve_static_problem(problem, kinematics, target, backend=backend)
