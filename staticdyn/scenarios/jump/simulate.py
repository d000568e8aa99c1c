"""Forward simulation of the jump (scipy ``solve_ivp``, stiff Radau with the CasADi Jacobian)
of given excitations from the static crouch until lift-off (the vertical ground force reaches
zero, seed Eq. 17): the seed's hand-set baseline (§4.3) and the check of an optimum's
excitations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from staticdyn.scenarios.jump.model import JumpModel

__all__ = ["Simulation", "simulate", "seed_sequence_excitation", "simulate_seed_baseline",
           "interpolated_excitation"]


@dataclass(frozen=True)
class Simulation:
    """A forward simulation.

    Attributes
    ----------
    time : (n,) s; states : DataFrame (n, 18), the model's state names, time index;
    excitations : DataFrame (n, 6).
    lifted_off : whether the vertical ground force reached zero (else it ran to the end).
    lift_off_time : s (the end time when not lifted off).
    apex_height : m, COM height + ẏ²/2g at lift-off (seed Eq. 15).
    jump_height : m, apex minus the upright standing COM height.
    message : the integrator's.
    """

    time: np.ndarray
    states: pd.DataFrame
    excitations: pd.DataFrame
    lifted_off: bool
    lift_off_time: float
    apex_height: float
    jump_height: float
    message: str


def simulate(model: JumpModel, excitation: Callable[[float], np.ndarray], end_time: float,
             *, initial_state: np.ndarray | None = None, breakpoints: tuple[float, ...] = (),
             min_lift_off_time: float = 0.02, max_step: float = 2e-3,
             tolerance: float = 1e-8) -> Simulation:
    """Integrate the explicit dynamics under ``excitation(t)`` until lift-off or ``end_time``.

    Parameters
    ----------
    model : the jump model.
    excitation : t (s) → (6,) excitations in [0, 1].
    end_time : s, last time integrated.
    initial_state : (18,), default the static crouch.
    breakpoints : s, times where the excitation jumps (integration restarts there).
    min_lift_off_time : s, lift-off events before it are ignored.
    max_step : s, largest integrator step.
    tolerance : relative and absolute tolerance of ``solve_ivp``.

    Returns
    -------
    Simulation
    """
    from scipy.integrate import solve_ivp

    x = model.initial_state() if initial_state is None else np.asarray(initial_state, float)
    n = model.n_muscles

    def rate(t, state):
        return np.asarray(model.explicit(state, excitation(t)), dtype=float).reshape(-1)

    def jacobian(t, state):
        return np.asarray(model.explicit_jacobian(state, excitation(t)), dtype=float)

    def vertical_force(t, state):
        if t < min_lift_off_time:
            return 1.0
        return float(model.outputs(state, np.zeros(2 * n))[0])

    vertical_force.terminal, vertical_force.direction = True, -1
    edges = [0.0, *sorted(b for b in breakpoints if 0 < b < end_time), end_time]
    times, states = [np.array([0.0])], [x[None, :]]
    lifted, message = False, ""
    for start, stop in zip(edges[:-1], edges[1:], strict=True):
        result = solve_ivp(rate, (start, stop), x, method="Radau", jac=jacobian,
                           events=vertical_force, rtol=tolerance, atol=tolerance,
                           max_step=max_step)
        message = result.message
        times.append(result.t[1:])
        states.append(result.y[:, 1:].T)
        x = result.y[:, -1]
        if result.status == 1 and result.t_events[0].size:
            lifted = True  # solve_ivp ends its output at the terminal event
            break
        if result.status < 0:
            break
    time = np.concatenate(times)
    table = np.vstack(states)
    index = pd.Index(time, name="time")
    frame = pd.DataFrame(table, index=index, columns=model.state_names)
    excitations = pd.DataFrame(np.array([excitation(t) for t in time]), index=index,
                               columns=list(model.spec.muscle_names))
    apex = float(model.apex(table[-1]))
    return Simulation(time, frame, excitations, lifted, float(time[-1]), apex,
                      apex - model.standing_com_height, str(message))


def seed_sequence_excitation(model: JumpModel) -> tuple[Callable[[float], np.ndarray],
                                                        tuple[float, ...]]:
    """The seed's §4.3 hand-set excitations (on = 1, off = 0) on its 6 equal intervals of
    ``spec.baseline_interval`` s, held at the 6th interval's values after it; with the
    interval edges."""
    spec = model.spec
    names = spec.muscle_names
    on = dict(spec.sequence)
    width = spec.baseline_interval

    def excitation(t: float) -> np.ndarray:
        interval = min(int(t // width) + 1, 6)
        return np.array([1.0 if interval in on.get(name, ()) else 0.0 for name in names])

    return excitation, tuple(width * k for k in range(1, 7))


def simulate_seed_baseline(model: JumpModel) -> Simulation:
    """The seed's hand-set sequence simulated forward from the static crouch (seed §4.3)."""
    excitation, edges = seed_sequence_excitation(model)
    end = 6 * model.spec.baseline_interval + model.spec.baseline_extra_time
    return simulate(model, excitation, end, breakpoints=edges)


def interpolated_excitation(time: np.ndarray, excitations: np.ndarray
                            ) -> Callable[[float], np.ndarray]:
    """t → (n,) linear interpolation of (n_times, n) excitations at ``time`` (held at the
    ends), as the collocation's controls are interpolated."""
    time = np.asarray(time, dtype=float)
    values = np.asarray(excitations, dtype=float)

    def excitation(t: float) -> np.ndarray:
        return np.array([np.interp(t, time, values[:, j]) for j in range(values.shape[1])])

    return excitation
