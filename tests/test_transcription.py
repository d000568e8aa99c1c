"""Direct collocation engine: orders of accuracy, analytic optimal controls, free final time,
static parameters, implicit formulations, diagnostics of failures, progress and output.

References are closed-form solutions: x' = -x + sin t (x = 1.5 e^-t + (sin t - cos t)/2),
x' = -2 t x² (x = 1/(1 + t²)), the minimum-effort rest-to-rest double integrator
(u = 6 - 12 t, ∫u² = 12 over unit time and distance), its free-time variant with cost
∫u² + T (J(T) = 12/T³ + T, minimal at T⁴ = 36: T = √6, J = 8/√6), and the bang-bang
minimum time (T = 2 for |u| <= 1).
"""

from __future__ import annotations

import re
import time

import casadi
import numpy as np
import pytest

from staticdyn.io.storage import read_storage
from staticdyn.ocp import (
    METHODS,
    EndpointConstraint,
    EndpointGoal,
    Guess,
    IntegralGoal,
    OptimalControlProblem,
    PathConstraint,
    Variable,
    duration,
    solve,
    symmetry_constraint,
    transcribe,
)

TIGHT = {"tolerance": 1e-11, "constraint_tolerance": 1e-12, "progress": False}
EXPECTED_ORDER = {"trapezoidal": (1.8, 2.3), "hermite-simpson": (3.7, 4.3),
                  "radau3": (4.5, 5.6)}


def node_symbols(n_states: int, n_controls: int, n_parameters: int = 0):
    return (casadi.SX.sym("x", n_states), casadi.SX.sym("u", n_controls),
            casadi.SX.sym("p", n_parameters), casadi.SX.sym("t"))


def endpoint_symbols(n_states: int, n_parameters: int = 0):
    return (casadi.SX.sym("x0", n_states), casadi.SX.sym("xf", n_states),
            casadi.SX.sym("p", n_parameters), casadi.SX.sym("t0"), casadi.SX.sym("tf"))


def ode_problem(name: str, right_hand_side, initial_value: float, final_time: float):
    x, u, p, t = node_symbols(1, 0)
    dynamics = casadi.Function(name, [x, u, p, t], [right_hand_side(x, t)])
    state = Variable("x", -10, 10, initial_value, initial_value)
    return OptimalControlProblem(name, [state], [], [], dynamics, final_time=final_time)


ODES = {
    "forced_linear": (lambda x, t: -x + casadi.sin(t), 1.0, 2.0,
                      lambda t: 1.5 * np.exp(-t) + (np.sin(t) - np.cos(t)) / 2),
    "riccati": (lambda x, t: -2 * t * x**2, 1.0, 3.0, lambda t: 1 / (1 + t**2)),
}


def observed_order(mesh_intervals, errors) -> float:
    """Least-squares slope of log(error) against log(h)."""
    return float(-np.polyfit(np.log(mesh_intervals), np.log(errors), 1)[0])


def double_integrator(name="double_integrator", force_bound=50.0, distance=1.0,
                      final_time=1.0, goals=None, scales=(1.0, 1.0, 1.0)):
    x, u, p, t = node_symbols(2, 1)
    dynamics = casadi.Function("double_integrator", [x, u, p, t], [casadi.vertcat(x[1], u)])
    effort = casadi.Function("effort", [x, u, p, t], [u**2])
    states = [Variable("position", -10, 10, 0, 0, distance, distance, scale=scales[0]),
              Variable("speed", -10, 10, 0, 0, 0, 0, scale=scales[1])]
    controls = [Variable("force", -force_bound, force_bound, scale=scales[2])]
    goals = [IntegralGoal("effort", effort)] if goals is None else goals
    return OptimalControlProblem(name, states, controls, [], dynamics, goals=goals,
                                 final_time=final_time)


def final_time_goal(weight=1.0):
    x0, xf, p, t0, tf = endpoint_symbols(2)
    return EndpointGoal("final_time", casadi.Function("tf", [x0, xf, p, t0, tf], [tf]), weight)


# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("ode", sorted(ODES))
def test_integration_error_decreases_with_the_order_of_the_scheme(method, ode):
    right_hand_side, initial_value, final_time, exact = ODES[ode]
    problem = ode_problem(ode, right_hand_side, initial_value, final_time)
    mesh_intervals = [8, 16, 32]
    errors = []
    for n in mesh_intervals:
        solution = solve(problem, n, method, **TIGHT)
        assert solution.success, solution.message
        errors.append(abs(solution.states["x"].iloc[-1] - exact(final_time)))
    # every grid point (midpoints, collocation points) is accurate too
    assert np.max(np.abs(solution.states["x"] - exact(solution.time))) < 2e-3
    low, high = EXPECTED_ORDER[method]
    assert low <= observed_order(mesh_intervals, errors) <= high, errors


def test_minimum_effort_double_integrator_is_exact_for_cubic_schemes():
    for method in ("hermite-simpson", "radau3"):
        solution = solve(double_integrator(), 10, method, **TIGHT)
        assert solution.success
        assert solution.objective == pytest.approx(12.0, abs=1e-8)
        assert solution.objective_terms == {"effort": pytest.approx(12.0, abs=1e-8)}
        np.testing.assert_allclose(solution.controls["force"], 6 - 12 * solution.time,
                                   atol=1e-6)
        np.testing.assert_allclose(solution.states["position"],
                                   3 * solution.time**2 - 2 * solution.time**3, atol=1e-8)


def test_minimum_effort_objective_converges_at_second_order_with_trapezoids():
    mesh_intervals = [10, 20, 40]
    errors = [abs(solve(double_integrator(), n, "trapezoidal", **TIGHT).objective - 12.0)
              for n in mesh_intervals]
    assert 1.8 <= observed_order(mesh_intervals, errors) <= 2.3, errors


def test_non_uniform_mesh_keeps_hermite_simpson_exact():
    mesh = [0.0, 0.05, 0.2, 0.5, 0.55, 0.9, 1.0]
    solution = solve(double_integrator(), mesh, "hermite-simpson", **TIGHT)
    assert solution.objective == pytest.approx(12.0, abs=1e-8)
    assert solution.mesh_intervals == 6
    np.testing.assert_allclose(solution.time[solution.is_mesh_point], mesh)


@pytest.mark.parametrize("method", METHODS)
def test_free_final_time_effort_plus_time_matches_analytic_optimum(method):
    # J(T) = 12 / T³ + T; dJ/dT = 0 gives T⁴ = 36, T = √6, J = 8 / √6
    effort_goal = double_integrator().goals[0]
    problem = double_integrator("effort_and_time", goals=[effort_goal, final_time_goal()],
                                final_time=(0.5, 5.0))
    solution = solve(problem, 10, method, **TIGHT)
    assert solution.success
    tolerance = 5e-2 if method == "trapezoidal" else 1e-7
    assert solution.final_time == pytest.approx(np.sqrt(6), abs=tolerance)
    assert solution.objective == pytest.approx(8 / np.sqrt(6), abs=tolerance)
    assert solution.objective_terms["final_time"] == pytest.approx(solution.final_time)
    assert solution.time[-1] == pytest.approx(solution.final_time)


@pytest.mark.parametrize("method", METHODS)
def test_minimum_time_bang_bang_reaches_analytic_time(method):
    problem = double_integrator("minimum_time", force_bound=1.0, goals=[final_time_goal()],
                                final_time=(0.5, 5.0))
    solution = solve(problem, 20, method, progress=False)
    assert solution.success
    assert solution.final_time == pytest.approx(2.0, abs=1e-2)
    assert solution.controls["force"].iloc[2] == pytest.approx(1.0, abs=1e-2)
    assert solution.controls["force"].iloc[-3] == pytest.approx(-1.0, abs=1e-2)


@pytest.mark.parametrize("method", METHODS)
def test_static_parameter_is_identified_from_the_final_state(method):
    # x' = -rate x, x(0) = 1, x(1) = e^-2  =>  rate = 2
    x, u, p, t = node_symbols(1, 0, 1)
    dynamics = casadi.Function("decay", [x, u, p, t], [-p[0] * x])
    target = np.exp(-2.0)
    problem = OptimalControlProblem(
        "decay_rate", [Variable("x", 0, 2, 1, 1, target, target)], [],
        [Variable("rate", 0, 10, scale=4.0)], dynamics, final_time=1.0)
    solution = solve(problem, 16, method, **TIGHT)
    assert solution.success
    tolerance = {"trapezoidal": 5e-3, "hermite-simpson": 1e-5, "radau3": 1e-6}[method]
    assert solution.parameters["rate"] == pytest.approx(2.0, abs=tolerance)


@pytest.mark.parametrize("method", METHODS)
def test_implicit_formulation_with_derivative_controls_converges(method):
    # states q, q'; controls q'' (a derivative) and torque; residual q'' + q'²/2 - torque = 0
    x, u, p, t = node_symbols(2, 2)
    dynamics = casadi.Function("implicit", [x, u, p, t], [casadi.vertcat(x[1], u[0])])
    residual = casadi.Function("residual", [x, u, p, t], [u[0] + 0.5 * x[1] ** 2 - u[1]])
    effort = casadi.Function("effort", [x, u, p, t], [u[1] ** 2])
    problem = OptimalControlProblem(
        "implicit", [Variable("q", -10, 10, 0, 0, 1, 1), Variable("q_speed", -10, 10, 0, 0, 0, 0)],
        [Variable("q_acceleration", -100, 100), Variable("torque", -100, 100)], [], dynamics,
        path_constraints=[PathConstraint("residual", residual, labels=["q"])],
        goals=[IntegralGoal("effort", effort)], final_time=1.0,
        derivative_controls=["q_acceleration"])
    solution = solve(problem, 20, method, **TIGHT)
    assert solution.success
    # reference: Radau-3 with 40 intervals, 12.51041950 (the cubic schemes agree to 1e-5)
    tolerance = 0.2 if method == "trapezoidal" else 2e-5
    assert solution.objective == pytest.approx(12.5104195, abs=tolerance)
    grid_residual = (solution.controls["q_acceleration"] + 0.5 * solution.states["q_speed"]**2
                     - solution.controls["torque"])
    assert np.max(np.abs(grid_residual)) < 1e-8  # enforced at every grid point


def test_symmetry_constraint_swaps_left_and_right():
    # x_r' = u_r, x_l' = u_l; x_r(0) = 0, x_l(0) = 1; x_r(T) = x_l(0), x_l(T) = x_r(0);
    # minimum ∫u_r² + u_l² => u_r = 1, u_l = -1, objective 2 (T = 1)
    x, u, p, t = node_symbols(2, 2)
    dynamics = casadi.Function("swap", [x, u, p, t], [u])
    effort = casadi.Function("effort", [x, u, p, t], [casadi.sumsqr(u)])
    states = [Variable("x_r", -5, 5, 0, 0), Variable("x_l", -5, 5, 1, 1)]
    controls = [Variable("u_r", -5, 5), Variable("u_l", -5, 5)]
    symmetry = symmetry_constraint(states, controls, [("x_r", "x_l", 1), (1, 0, 1)],
                                   [("u_r", "u_l", -1)])
    assert symmetry.labels[0] == "x_f[x_r] = +x_0[x_l]"
    assert symmetry.labels[2] == "u_f[u_r] = -u_0[u_l]"
    problem = OptimalControlProblem("swap", states, controls, [], dynamics,
                                    goals=[IntegralGoal("effort", effort)],
                                    endpoint_constraints=[symmetry], final_time=1.0)
    for method in METHODS:
        solution = solve(problem, 5, method, **TIGHT)
        assert solution.objective == pytest.approx(2.0, abs=1e-8)
        assert solution.states["x_r"].iloc[-1] == pytest.approx(1.0, abs=1e-9)
        assert solution.states["x_l"].iloc[-1] == pytest.approx(0.0, abs=1e-9)


def test_integral_divided_by_duration_is_a_time_average():
    problem = double_integrator()
    average = IntegralGoal("mean_effort", problem.goals[0].integrand, weight=2.0,
                           divide_by=duration(problem.states))
    stretched = double_integrator("average", goals=[average], final_time=2.0)
    solution = solve(stretched, 10, "hermite-simpson", **TIGHT)
    # ∫u² over T = 2 is 12 / 8 = 1.5; averaged over 2 s and doubled: 1.5
    assert solution.objective_terms["mean_effort"] == pytest.approx(1.5, abs=1e-8)


def test_variable_scaling_changes_the_decision_vector_not_the_solution():
    reference = solve(double_integrator(), 10, "radau3", **TIGHT)
    scaled_problem = double_integrator(scales=(10.0, 0.1, 100.0))
    transcription = transcribe(scaled_problem, 10, "radau3")
    first_control = 2 * transcription.n_grid  # layout: states by node, then controls
    assert transcription.variable_upper[first_control] == pytest.approx(50.0 / 100.0)
    assert transcription.variable_upper[1] == pytest.approx(0.0)  # speed at t0, fixed to 0
    assert transcription.variable_upper[3] == pytest.approx(10.0 / 0.1)
    scaled = solve(scaled_problem, 10, "radau3", **TIGHT)
    np.testing.assert_allclose(scaled.states, reference.states, atol=1e-8)
    np.testing.assert_allclose(scaled.controls, reference.controls, atol=1e-6)


def test_model_functions_are_mapped_not_unrolled():
    sizes = {}
    for method in METHODS:
        for n in (10, 80):
            transcription = transcribe(double_integrator(), n, method)
            graph = casadi.Function("nlp", [transcription.variables],
                                    [transcription.objective, transcription.constraints])
            sizes[method, n] = graph.n_nodes()
        assert sizes[method, 10] == sizes[method, 80], sizes


def test_infeasible_bounds_return_last_iterate_with_worst_constraint():
    # |u| <= 1 in 1 s can move the mass at most 0.25 from rest to rest; 2 is asked
    problem = double_integrator("infeasible", force_bound=1.0, distance=2.0)
    for method in METHODS:
        solution = solve(problem, 10, method, progress=False, max_iterations=200)
        assert not solution.success
        assert solution.status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        assert solution.max_constraint_violation > 1e-2
        worst = solution.worst_constraint
        assert worst is not None and worst.violation == solution.max_constraint_violation
        assert worst.constraint.startswith("dynamics defect")
        assert worst.label in ("position", "speed")
        assert worst.time == pytest.approx(solution.time[worst.node])
        assert str(worst) in solution.message
        assert solution.states.shape == (len(solution.time), 2)  # the last iterate is there


def test_progress_lines_and_log_file(capsys, tmp_path):
    """Off a terminal, progress is plain lines on stderr (the iteration count, objective and
    constraint violation of the iterate, from CasADi's iteration callback) and a final status
    line; IPOPT's own output goes to the log file only."""
    log_file = tmp_path / "logs" / "ipopt.txt"
    solution = solve(double_integrator("progress_check"), 10, "hermite-simpson",
                     progress=True, log_file=log_file)
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    progress = [line for line in lines if re.match(
        r"\[progress_check\] it \d+, objective \S+, violation \S+, elapsed", line)]
    assert progress, captured.err
    # the last progress line is at IPOPT's last iteration
    last = re.match(r"\[progress_check\] it (\d+),", progress[-1])
    assert int(last.group(1)) == solution.iterations
    assert "Solve_Succeeded" in lines[-1]
    log = log_file.read_text()
    assert "This is Ipopt" in log and "EXIT: Optimal Solution Found" in log
    assert "This is Ipopt" not in captured.err


def test_progress_on_a_terminal_is_one_updating_line(tmp_path):
    """On a terminal the display is tqdm's single updating line (carriage returns, no
    newline per iteration)."""
    import io

    from staticdyn.progress import Progress

    stream = io.StringIO()
    with Progress("terminal_check", stream=stream, terminal=True) as display:
        for k in range(5):
            display.update(objective=1.0 / (k + 1), violation=10.0 ** -k)
    text = stream.getvalue()
    assert "\r" in text and text.count("\n") <= 1
    assert "terminal_check" in text and "objective 0.2" in text


def test_plain_progress_estimates_the_time_left_with_a_total():
    import io

    from staticdyn.progress import Progress

    stream = io.StringIO()
    display = Progress("batch_check", total=4, unit="trial", stream=stream, interval=0.0,
                       terminal=False)
    display.update(done="a")
    display.update(done="b")
    display.close("finished")
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("[batch_check] trial 1/4, done a, elapsed")
    assert "left" in lines[1] and lines[-1] == "[batch_check] finished"


def test_solution_round_trips_through_sto(tmp_path):
    solution = solve(double_integrator("round_trip"), 6, "radau3", progress=False)
    path = solution.to_sto(tmp_path / "out")
    assert path == tmp_path / "out" / "solution.sto"
    table = read_storage(path)
    assert list(table.columns) == ["time", "position", "speed", "force"]
    np.testing.assert_array_equal(table["time"], solution.time)
    np.testing.assert_array_equal(table[["position", "speed"]], solution.states)
    np.testing.assert_array_equal(table[["force"]], solution.controls)


def test_warm_start_from_a_solution_converges_in_few_iterations():
    problem = double_integrator("warm", goals=[double_integrator().goals[0], final_time_goal()],
                                final_time=(0.5, 5.0))
    cold = solve(problem, 15, "hermite-simpson", progress=False)
    warm = solve(problem, 15, "radau3", progress=False, guess=cold.to_guess())
    assert warm.success and warm.iterations < cold.iterations
    assert warm.final_time == pytest.approx(cold.final_time, abs=1e-4)


def test_guess_is_interpolated_and_matched_by_name():
    problem = double_integrator()
    transcription = transcribe(problem, 4, "trapezoidal")
    guess = Guess(time=[0.0, 2.0], states=[[0.0], [1.0]], controls=[[7.0, 0.5], [7.0, 0.5]],
                  state_names=("position",), control_names=("unused", "force"))
    trajectory = transcription.unpack(transcription.initial_guess(guess))
    np.testing.assert_allclose(trajectory.states[1:-1, 0], [0.25, 0.5, 0.75])
    np.testing.assert_allclose(trajectory.states[:, 1], 0.0)  # default: bound midpoints
    np.testing.assert_allclose(trajectory.controls[:, 0], 0.5)


def test_declaration_errors_are_loud():
    with pytest.raises(ValueError, match="initial bounds"):
        Variable("x", 0, 1, initial_lower=2)
    with pytest.raises(ValueError, match="repeated states"):
        double_integrator().__class__("bad", [Variable("a"), Variable("a")], [], [],
                                      double_integrator().dynamics)
    x, u, p, t = node_symbols(2, 1)
    wrong = casadi.Function("wrong", [x, u, p, t], [x[0]])
    with pytest.raises(ValueError, match="output of 'wrong' has 1 elements, expected 2"):
        OptimalControlProblem("bad", double_integrator().states, double_integrator().controls,
                              [], wrong)
    bad_endpoint = EndpointConstraint("e", casadi.Function("e", [x], [x]))
    with pytest.raises(ValueError, match="takes 1 inputs"):
        OptimalControlProblem("bad", double_integrator().states, double_integrator().controls,
                              [], double_integrator().dynamics,
                              endpoint_constraints=[bad_endpoint])


def test_expanded_and_threaded_nlps_give_the_same_solution():
    reference = solve(double_integrator(), 10, "hermite-simpson", **TIGHT)
    expanded = solve(double_integrator(), 10, "hermite-simpson", **TIGHT, expand=True)
    np.testing.assert_allclose(expanded.controls, reference.controls, atol=1e-7)
    # the threaded node maps (one thread per CPU) compute every node as the serial map does:
    # the same iterates to the last bit, whatever the number of CPUs
    threaded = solve(double_integrator(), 10, "hermite-simpson", **TIGHT,
                     parallelization="thread")
    assert threaded.iterations == reference.iterations
    np.testing.assert_array_equal(threaded.controls, reference.controls)
    np.testing.assert_array_equal(threaded.states, reference.states)


def test_fifty_interval_solve_is_fast_and_reports_its_timing():
    start = time.perf_counter()
    solution = solve(double_integrator(), 50, "hermite-simpson", progress=False)
    assert solution.success and time.perf_counter() - start < 5.0
    assert 0 < solution.solve_seconds and 0 < solution.setup_seconds
    assert solution.iterations > 0


# -- the derivatives IPOPT receives ------------------------------------------------------------
def _derivative_errors(problem: OptimalControlProblem, mesh: int, method: str,
                       hessian: bool = True) -> dict[str, float]:
    """Max |ours − CasADi's| / max |CasADi's| of the assembled jac_g, grad_f (and hess_lag)
    against CasADi's own derivatives of the NLP, at a perturbed guess."""
    transcription = transcribe(problem, mesh, method)
    nlp = transcription.nlp()
    x = nlp["x"]
    functions = transcription.derivative_functions(hessian=hessian)
    rng = np.random.default_rng(0)
    lower, upper = transcription.variable_lower, transcription.variable_upper
    w0 = transcription.initial_guess()
    spread = np.where(np.isfinite(upper - lower), np.minimum(upper - lower, 1.0), 1.0)
    w = np.clip(w0 + 0.05 * rng.normal(size=w0.size) * spread, lower, upper)

    def error(ours, reference):
        ours, reference = casadi.DM(ours).full(), casadi.DM(reference).full()
        return float(np.abs(ours - reference).max() / max(np.abs(reference).max(), 1e-300))

    reference = casadi.Function("reference", [x], [casadi.jacobian(nlp["g"], x),
                                                   casadi.gradient(nlp["f"], x)])(w)
    gradient = functions["grad_f"](w, [])[1]
    assert gradient.shape == (w.size, 1) and functions["grad_f"].sparsity_out(1).is_dense()
    errors = {"jac_g": error(functions["jac_g"](w, [])[1], reference[0]),
              "grad_f": error(gradient, reference[1])}
    if hessian:
        sigma, lam = 0.7, rng.normal(size=transcription.constraints.numel())
        lf, lg = casadi.MX.sym("lf"), casadi.MX.sym("lg", lam.size)
        exact = casadi.Function("exact", [x, lf, lg], [casadi.triu(casadi.hessian(
            lf * nlp["f"] + casadi.dot(lg, nlp["g"]), x)[0])])(w, sigma, lam)
        errors["hess_lag"] = error(functions["hess_lag"](w, [], sigma, lam), exact)
    return errors


def _toy_with_given_jacobian(parameter_input: bool, free_final_time: bool,
                             scale: float = 1.0, extra_parameter: bool = False
                             ) -> OptimalControlProblem:
    """Dynamics depending on x, u, t (and p when ``parameter_input``), a given Jacobian
    (``scale`` ≠ 1 makes it wrong), a parameter, a path constraint, a time-dependent goal.
    With ``extra_parameter`` a second parameter that only an endpoint goal takes: the
    dynamics, its Jacobian and the path functions take the first parameter only (the first
    k of the problem's parameters, as a model's design parameters)."""
    sx = casadi.SX
    x, u, t = sx.sym("x", 2), sx.sym("u", 1), sx.sym("t")
    p = sx.sym("p", 1 if parameter_input else 0)
    gain = p[0] if parameter_input else 1.3
    xdot = casadi.vertcat(x[1] * casadi.cos(t) * gain, u[0] * gain - x[0] ** 2 * casadi.sin(3 * t))
    dynamics = casadi.Function("dynamics", [x, u, p, t], [xdot])
    jacobian = casadi.Function("dynamics_jacobian", [x, u, p, t],
                               [scale * casadi.jacobian(xdot, casadi.vertcat(x, u, p, t))])
    q = sx.sym("p", 1)
    effort = casadi.Function("effort", [x, u, q, t],
                             [u[0] ** 2 + casadi.sin(t) * x[0] ** 2 + q[0]])
    path = casadi.Function("path", [x, u, q, t], [x[0] * u[0] + t])
    x0, xf, tf = sx.sym("x0", 2), sx.sym("xf", 2), sx.sym("tf")
    goals = [IntegralGoal("effort", effort)]
    parameters = [Variable("k", 0.5, 3.0, scale=2.0)]
    if extra_parameter:
        both = sx.sym("p", 2)
        goals.append(EndpointGoal("extra", casadi.Function(
            "extra", [x0, xf, both, sx.sym("t0"), tf], [(both[1] - xf[1]) ** 2 * both[0]])))
        parameters.append(Variable("extra", -2.0, 2.0, scale=0.5))
    if free_final_time:
        goals.append(EndpointGoal("terminal", casadi.Function(
            "terminal", [x0, xf, q, sx.sym("t0"), tf], [tf * xf[0] ** 2])))
    return OptimalControlProblem(
        "toy", [Variable("a", -10, 10, 0, 0, scale=3.0), Variable("b", -10, 10, scale=0.5)],
        [Variable("f", -50, 50, scale=7.0)], parameters, dynamics,
        goals=goals, path_constraints=[PathConstraint("path", path, -100, 100)],
        final_time=(0.5, 3.0) if free_final_time else 1.5, dynamics_jacobian=jacobian,
        guess=Guess(np.array([0.0, 1.0]), np.array([[0.1, 0.2], [0.5, -0.3]]),
                    np.array([[1.0], [2.0]]),
                    np.array([1.7, 0.3] if extra_parameter else [1.7])))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("parameter_input, free_final_time, extra",
                         [(True, True, False), (False, True, False), (True, False, False),
                          (True, True, True), (False, False, True)])
def test_assembled_derivatives_equal_casadis_with_a_given_dynamics_jacobian(
        method, parameter_input, free_final_time, extra):
    problem = _toy_with_given_jacobian(parameter_input, free_final_time,
                                       extra_parameter=extra)
    for name, value in _derivative_errors(problem, 4, method).items():
        assert value < 1e-12, (name, value)
    # the check sees a wrong given Jacobian
    wrong = _toy_with_given_jacobian(parameter_input, free_final_time, scale=1.0001,
                                     extra_parameter=extra)
    assert _derivative_errors(wrong, 4, method, hessian=False)["jac_g"] > 1e-6


def test_a_given_dynamics_jacobian_must_take_the_parameters_the_dynamics_take():
    problem = _toy_with_given_jacobian(True, False)
    sx = casadi.SX
    x, u, p, t = sx.sym("x", 2), sx.sym("u", 1), sx.sym("p", 0), sx.sym("t")
    without = casadi.Function("no_p", [x, u, p, t], [sx.zeros(2, 4)])
    with pytest.raises(ValueError, match="parameters"):
        OptimalControlProblem(problem.name, problem.states, problem.controls,
                              problem.parameters, problem.dynamics,
                              dynamics_jacobian=without)


@pytest.mark.parametrize("name, skeletal, tendon, method, hessian", [
    ("moco-2d-metabolics", "explicit", "rigid", "hermite-simpson", False),
    ("moco-2d-metabolics", "explicit", "compliant", "trapezoidal", False),
    ("moco-2d-metabolics", "implicit", "rigid", "radau3", False),
    ("moco-2d-predictive", "implicit", "rigid", "hermite-simpson", True),
])
def test_assembled_derivatives_equal_casadis_on_the_gait_problems(name, skeletal, tendon,
                                                                  method, hessian):
    from staticdyn.gait.problems import build_problem

    problem = build_problem(name, skeletal_dynamics=skeletal, tendon=tendon).problem
    for key, value in _derivative_errors(problem, 3, method, hessian).items():
        assert value < 1e-10, (key, value)


def _with_windows(problem: OptimalControlProblem) -> OptimalControlProblem:
    """The toy problem plus two path constraints holding in windows (phases) only."""
    sx = casadi.SX
    x, u, q, t = sx.sym("x", 2), sx.sym("u", 1), sx.sym("p", 1), sx.sym("t")
    early = casadi.Function("early", [x, u, q, t], [casadi.vertcat(x[0] - 0.1 * t, u[0] ** 2)])
    late = casadi.Function("late", [x, u, q, t], [x[1] * x[0]])
    windows = [PathConstraint("early", early, [0.0, -np.inf], [0.0, 40.0], window=(0.0, 0.5)),
               PathConstraint("late", late, -1.0, 1.0, window=(0.5, 1.0))]
    return OptimalControlProblem(
        problem.name, problem.states, problem.controls, problem.parameters, problem.dynamics,
        goals=problem.goals, path_constraints=list(problem.path_constraints) + windows,
        final_time=problem.final_time, dynamics_jacobian=problem.dynamics_jacobian,
        guess=problem.guess)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("free_final_time", [False, True])
def test_windowed_path_constraints_hold_at_their_grid_points_only(method, free_final_time):
    problem = _with_windows(_toy_with_given_jacobian(True, free_final_time))
    transcription = transcribe(problem, 4, method)
    blocks = {block.name: block for block in transcription.blocks}
    grid = transcription.grid
    early, late = blocks["path constraint early"], blocks["path constraint late"]
    assert [grid[k] for k in early.nodes] == [g for g in grid if g <= 0.5 + 1e-9]
    assert [grid[k] for k in late.nodes] == [g for g in grid if g >= 0.5 - 1e-9]
    assert blocks["path constraint path"].nodes == tuple(range(grid.size))
    # the node derivatives of windowed blocks equal CasADi's own
    for name, value in _derivative_errors(problem, 4, method).items():
        assert value < 1e-12, (name, value)


def test_a_window_must_hold_a_grid_point_and_lie_in_the_duration():
    sx = casadi.SX
    x, u, p, t = sx.sym("x", 2), sx.sym("u", 1), sx.sym("p", 0), sx.sym("t")
    function = casadi.Function("g", [x, u, p, t], [x[0]])
    with pytest.raises(ValueError, match="window"):
        PathConstraint("g", function, window=(0.6, 0.4))
    with pytest.raises(ValueError, match="window"):
        PathConstraint("g", function, window=(-0.1, 0.4))
    constraint = PathConstraint("g", function, window=(0.3, 0.4))
    with pytest.raises(ValueError, match="holds no grid point"):
        constraint.grid_columns(np.linspace(0.0, 1.0, 3))
    assert constraint.grid_columns(np.linspace(0.0, 1.0, 11)) == slice(3, 5, 1)


@pytest.mark.parametrize("method", METHODS)
def test_mesh_point_constraints_hold_at_the_mesh_points_only(method):
    problem = _toy_with_given_jacobian(True, False)
    sx = casadi.SX
    x, u, q, t = sx.sym("x", 2), sx.sym("u", 1), sx.sym("p", 1), sx.sym("t")
    pinned = casadi.Function("pinned", [x, u, q, t], [x[0] ** 2 - 0.1 * t])
    constraints = [PathConstraint("pinned", pinned, 0.0, 0.0, mesh_points_only=True),
                   PathConstraint("pinned late", pinned, 0.0, 0.0, mesh_points_only=True,
                                  window=(0.5, 1.0))]
    problem = OptimalControlProblem(
        problem.name, problem.states, problem.controls, problem.parameters, problem.dynamics,
        goals=problem.goals, path_constraints=constraints, final_time=problem.final_time,
        dynamics_jacobian=problem.dynamics_jacobian, guess=problem.guess)
    transcription = transcribe(problem, 4, method)
    blocks = {block.name: block for block in transcription.blocks}
    mesh = [k for k in range(transcription.n_grid) if transcription.is_mesh_point[k]]
    assert list(blocks["path constraint pinned"].nodes) == mesh
    assert list(blocks["path constraint pinned late"].nodes) == [
        k for k in mesh if transcription.grid[k] >= 0.5 - 1e-9]
    for name, value in _derivative_errors(problem, 4, method).items():
        assert value < 1e-12, (name, value)
