"""What a gait solution means mechanically: muscle forces, muscle joint moments, contact forces
and metabolic rate at every node, a full stride from a symmetric half cycle, and a forward
simulation check of the transcription."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.gait.elements import GaitLayout, coordinate_paths
from staticdyn.gait.mirror import Mirror, mirror_name, swap_sides
from staticdyn.gait.musculoskeletal import node_function, solve_for_accelerations
from staticdyn.model.multibody import evaluate_frames
from staticdyn.ocp.solution import DynamicSolution


@dataclass(frozen=True)
class GaitOutputs:
    """Mechanical outputs of a gait solution, per node (time index).

    Attributes
    ----------
    coordinates, speeds, accelerations : DataFrames (rad, rad/s, rad/s²; m for translations),
        coordinate-name columns.
    activations, excitations : DataFrames, muscle-name columns.
    muscle_forces : DataFrame N (tendon force).
    muscle_moments : DataFrame of Σ_m F_m r_mj per coordinate, OpenSim generalized-force names
        (``<coordinate>_moment``): the input of static optimization (A&P 2001 §2.3).
    contact_forces : DataFrame N, ``<contact>_fx|fy|fz`` in ground, on the foot.
    metabolic_rate : Series W (whole body, basal included).
    skeletal_residual : Series, max |ID residual| per node (N m or N): the problem's own
        skeletal-dynamics residual (ligament torques included) when the solution carries its
        problem, else the model's (muscles, actuators, contact). With explicit skeletal
        dynamics q̈ is the forward dynamics, so this is zero up to rounding by construction:
        a consistency check of the outputs, not of the solve (whose accuracy is in the
        dynamics defects).
    normalized_fiber_lengths, normalized_fiber_velocities : DataFrames, muscle-name columns
        (l_M/l_opt; v_M/(v_max l_opt)).
    tendon_equilibrium_residual : Series, max |fiber-tendon force balance| per node (units of
        F0; 0 with rigid tendons).
    """

    coordinates: pd.DataFrame
    speeds: pd.DataFrame
    accelerations: pd.DataFrame
    activations: pd.DataFrame
    excitations: pd.DataFrame
    actuator_controls: pd.DataFrame
    muscle_forces: pd.DataFrame
    muscle_moments: pd.DataFrame
    contact_forces: pd.DataFrame
    metabolic_rate: pd.Series
    skeletal_residual: pd.Series
    normalized_fiber_lengths: pd.DataFrame
    normalized_fiber_velocities: pd.DataFrame
    tendon_equilibrium_residual: pd.Series

    def to_sto(self, directory: str | Path) -> dict[str, Path]:
        """Write ``muscle_forces.sto``, ``muscle_moments.sto``, ``contact_forces.sto``,
        ``kinematics.sto`` (q, q̇, q̈) into ``directory``."""
        from staticdyn.io.storage import write_storage

        directory = Path(directory)
        kinematics = pd.concat([self.coordinates,
                                self.speeds.add_suffix("_speed"),
                                self.accelerations.add_suffix("_acceleration")], axis=1)
        tables = {"muscle_forces": self.muscle_forces, "muscle_moments": self.muscle_moments,
                  "contact_forces": self.contact_forces, "kinematics": kinematics,
                  "activations": self.activations}
        written = {}
        for name, table in tables.items():
            path = directory / f"{name}.sto"
            write_storage(table.reset_index(), path, in_degrees=False, name=name)
            written[name] = path
        return written


def gait_outputs(layout: GaitLayout, solution: DynamicSolution,
                 metabolics: str | None = "bhargava2004") -> GaitOutputs:
    """Evaluate the model along ``solution`` (every grid node)."""
    model = layout.model
    x = solution.states[list(layout.state_names)].to_numpy()
    u = solution.controls[list(layout.control_names)].to_numpy()
    # (explicit dynamics: q̈ comes back from the forward-dynamics function as a casadi.DM)
    arguments = [np.asarray(a_, dtype=float).T for a_ in layout.node_arguments(x.T, u.T)]
    q, qd, qdd, a, excitation, control = arguments[:6]
    function, node_layout = node_function(model, metabolics=metabolics, tendon=layout.tendon)
    (residual, force, moments, contact, rate, _, _, fiber_length, fiber_velocity,
     equilibrium) = evaluate_frames(function, *arguments)
    problem = getattr(solution, "problem", None)
    skeletal = {c.name: c for c in getattr(problem, "path_constraints", ())}.get(
        "skeletal_dynamics")
    if skeletal is not None:
        # the problem's own residual: ligament and other passive torques included
        # at the solution's parameters (its design, when the problem has one: p[:n_design])
        values = np.array(list(solution.parameters.values()), dtype=float)
        p = np.tile(values[:skeletal.function.numel_in(2)], (len(x), 1))
        (residual,) = evaluate_frames(skeletal.function, x, u, p,
                                      np.asarray(solution.time, dtype=float)[:, None])[:1]
    index = pd.Index(solution.time, name="time")
    coordinates = list(model.coordinate_names)
    muscles = list(model.muscle_names)
    moment_names = [f"{c.name}_{'moment' if c.is_rotational else 'force'}"
                    for c in model.coordinates]
    contact_names = [f"{c}_{axis}" for c in node_layout.contacts for axis in ("fx", "fy", "fz")]
    return GaitOutputs(
        coordinates=pd.DataFrame(q, columns=coordinates, index=index),
        speeds=pd.DataFrame(qd, columns=coordinates, index=index),
        accelerations=pd.DataFrame(qdd, columns=coordinates, index=index),
        activations=pd.DataFrame(a, columns=muscles, index=index),
        excitations=pd.DataFrame(excitation, columns=muscles, index=index),
        actuator_controls=pd.DataFrame(control, columns=[a_.name for a_ in model.actuators],
                                       index=index),
        muscle_forces=pd.DataFrame(force, columns=muscles, index=index),
        muscle_moments=pd.DataFrame(moments, columns=moment_names, index=index),
        contact_forces=pd.DataFrame(contact, columns=contact_names, index=index),
        metabolic_rate=pd.Series(rate[:, 0], index=index, name="metabolic_rate"),
        skeletal_residual=pd.Series(np.abs(residual).max(axis=1), index=index,
                                    name="skeletal_residual"),
        normalized_fiber_lengths=pd.DataFrame(fiber_length, columns=muscles, index=index),
        normalized_fiber_velocities=pd.DataFrame(fiber_velocity, columns=muscles, index=index),
        tendon_equilibrium_residual=pd.Series(
            np.abs(equilibrium).max(axis=1) if equilibrium.size else np.zeros(len(index)),
            index=index, name="tendon_equilibrium_residual"),
    )


def full_cycle(table: pd.DataFrame, *, translation_columns: tuple[str, ...] = (),
               mirror: Mirror | None = None) -> pd.DataFrame:
    """A full stride from a symmetric half cycle: the second half is the first with right and
    left swapped (names with ``_r``/``_l``), time shifted by the half-cycle duration, and the
    ``translation_columns`` (e.g. pelvis_tx) continued by their half-cycle displacement.

    With a sign-aware :class:`~staticdyn.gait.mirror.Mirror` (3-D models) the second half
    is :meth:`~staticdyn.gait.mirror.Mirror.mirror_table` of the first (partners swapped,
    out-of-plane coordinates negated) and its advancing coordinates are continued as well.

    The last row of the half cycle equals the mirrored first row (the symmetry constraint), so
    it is not repeated.
    """
    time = table.index.to_numpy()
    duration = time[-1] - time[0]
    second = swap_sides(table, mirror).iloc[1:].copy()
    if mirror is not None:
        translation_columns = tuple(translation_columns) + tuple(
            c for c in table.columns if mirror.is_advancing(str(c))
            and c not in translation_columns)
    for column in translation_columns:
        if column in table.columns:
            second[column] = second[column] + (table[column].iloc[-1] - table[column].iloc[0])
    second.index = pd.Index(time[1:] + duration, name=table.index.name)
    return pd.concat([table, second])


def symmetric_pairs_of(layout: GaitLayout) -> dict[str, str]:
    """The right/left pairs found among the coordinates and muscles (for checks)."""
    pairs = {}
    for name in list(layout.model.coordinate_names) + list(layout.model.muscle_names):
        mirror = mirror_name(name)
        if mirror is not None:
            pairs[name] = mirror
    return pairs


def forward_simulation(layout: GaitLayout, solution: DynamicSolution, *, method: str = "BDF",
                       rtol: float = 1e-6, atol: float = 1e-8) -> pd.DataFrame:
    """Integrate the model forward from the solution's initial state under its excitations and
    actuator controls (linearly interpolated between nodes) with a stiff SciPy solver.

    Returns the coordinates (rad/m) at the solution's node times, coordinate-name columns.
    Rigid tendons only (with compliant tendons the tendon-force derivative is not a given
    input but follows from the fiber-tendon equilibrium, a differential-algebraic system).
    """
    if layout.compliant_tendons:
        raise ValueError("forward_simulation: the solution has compliant tendons; forward "
                         "simulation supports rigid-tendon solutions only")
    import casadi
    from scipy.integrate import solve_ivp

    model = layout.model
    problem = solution.problem
    n, m, k = model.n_coordinates, model.n_muscles, len(model.actuators)
    x = casadi.SX.sym("x", problem.n_states)
    excitation, control = casadi.SX.sym("e", m), casadi.SX.sym("c", k)
    if layout.explicit:  # the problem's dynamics are the forward dynamics already
        xdot = problem.dynamics(x, casadi.vertcat(excitation, control), casadi.SX(0, 1), 0)
    else:
        skeletal = {c.name: c for c in problem.path_constraints}.get("skeletal_dynamics")
        if skeletal is None:
            raise ValueError(f"forward_simulation: problem {problem.name!r} has no "
                             "skeletal_dynamics path constraint")
        qdd = casadi.SX.sym("qdd", n)
        u = casadi.vertcat(excitation, control, qdd)
        # The problem's ID residual (ligaments included) is M(q) q̈ + r(q, q̇, q̈ = 0): solve
        # it for the explicit accelerations, then the problem's own state derivative.
        residual = skeletal.function(x, u, casadi.SX(0, 1), 0)
        explicit = solve_for_accelerations(residual, qdd)
        xdot = problem.dynamics(x, casadi.vertcat(excitation, control, explicit),
                                casadi.SX(0, 1), 0)
    rhs = casadi.Function("forward_dynamics", [x, excitation, control], [xdot])
    time = solution.time
    controls = solution.controls[list(layout.control_names)].to_numpy()
    states0 = solution.states[list(layout.state_names)].to_numpy()[0]

    def derivative(t, state):
        e = np.array([np.interp(t, time, controls[:, i]) for i in range(m)])
        c = np.array([np.interp(t, time, controls[:, m + i]) for i in range(k)])
        return np.asarray(rhs(state, e, c)).ravel()

    result = solve_ivp(derivative, (time[0], time[-1]), states0, method=method, t_eval=time,
                       rtol=rtol, atol=atol)
    if not result.success:
        raise RuntimeError(f"forward simulation failed: {result.message}")
    return pd.DataFrame(result.y[:n].T, columns=list(model.coordinate_names),
                        index=pd.Index(result.t, name="time"))


__all__ = ["GaitOutputs", "coordinate_paths", "forward_simulation", "full_cycle",
           "gait_outputs", "symmetric_pairs_of"]
