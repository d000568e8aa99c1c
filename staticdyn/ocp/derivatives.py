"""Derivatives of a transcription assembled from per-node derivatives: the constraint
Jacobian, the objective gradient and the Lagrangian Hessian that IPOPT is given
(:meth:`staticdyn.ocp.transcription.Transcription.derivative_functions`).

What it assembles: the program is rebuilt in SX with a symbol matrix standing for each mapped
model function's values (:mod:`staticdyn.ocp.program`); the derivatives of the program
with respect to those values are cheap and exact, and the model functions are differentiated
once per node symbolically (one SX function for the value and the Jacobian nonzeros, one for the
Hessian of μ · value, common subexpressions shared) and mapped over the nodes
(:class:`NodeDerivatives` gives the chain rule).

Why: the same values as CasADi's own derivatives of the whole NLP, several times cheaper to
evaluate (measured per problem in benchmarks/README.md and docs/moco_2d_walking.md), which is
where most of a solve's function time goes.

What guards it: tests/test_transcription.py `test_assembled_derivatives_equal_casadis_*` compare
jac_g, grad_f and hess_lag with CasADi's AD on a toy problem (with parameters, time, free final
time and a given dynamics Jacobian) and on the gait problems (explicit/implicit, rigid/compliant
tendons, every scheme); any change here must keep them passing.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any, NamedTuple

import casadi
import numpy as np

from staticdyn.ocp.program import as_sx, decision_parts, program_expressions
from staticdyn.ocp.schemes import collocation_grid


def _dense_nonzeros(matrix):
    """The nonzeros of a sparse matrix as a dense column, in CasADi's (column-major) order."""
    return casadi.sparsity_cast(matrix, casadi.Sparsity.dense(matrix.nnz(), 1))


def _scatter(rows: np.ndarray, columns: np.ndarray, factors: np.ndarray,
             shape: tuple[int, int], values: casadi.SX) -> casadi.SX:
    """The sparse (shape) matrix whose entry (i, j) is the sum of ``factors[t] * values[t]``
    over the t with ``rows[t] == i`` and ``columns[t] == j`` (``values`` a column)."""
    rows = np.asarray(rows, dtype=np.int64).ravel(order="F")
    columns = np.asarray(columns, dtype=np.int64).ravel(order="F")
    factors = np.asarray(factors, dtype=float).ravel(order="F")
    if rows.size == 0:
        return casadi.SX(*shape)
    sparsity, mapping = casadi.Sparsity.triplet(shape[0], shape[1], rows.tolist(),
                                                columns.tolist(), True)
    gather = casadi.DM.triplet(list(mapping), list(range(rows.size)), casadi.DM(factors),
                               sparsity.nnz(), rows.size)
    return casadi.SX(sparsity, casadi.mtimes(gather, values))


class NodeFunction:
    """The stacked outputs of model functions at one node and their derivatives, as functions
    of the node vector ``v = [x; u; p; t]`` (n_x + n_u + n_p + 1; a function without
    parameters ignores p).

    ``jacobian`` maps v to (value, nonzeros of ∂value/∂v_d) and ``hessian`` maps (v, μ) to the
    nonzeros of the upper triangle of ∇²_{v_d}(μ · value), v_d the differentiated entries of v:
    x, u, p, and t when the final time is free (otherwise t is a constant of the node). Both
    are built on first use. Several functions evaluated at the same nodes are differentiated
    together, after eliminating their common subexpressions (e.g. the kinematics and contact
    forces that a skeletal residual and a ground-reaction goal share), and the derivatives'
    common subexpressions are eliminated too: 30-40 % fewer instructions. The Jacobian is by
    forward mode, as CasADi's own for the mapped functions, except for a scalar value.
    """

    def __init__(self, functions: Sequence[casadi.Function], sizes: tuple[int, int, int],
                 free_final_time: bool,
                 jacobians: Sequence[casadi.Function | None] | None = None) -> None:
        self.functions = tuple(functions)
        # given Jacobian functions (x, u, p, t) -> d value/d [x; u; p; t], per function or None
        self.jacobians = tuple(jacobians) if jacobians is not None else \
            (None,) * len(self.functions)
        sx = all(function.is_a("SXFunction") for function in self.functions)
        self.kind = kind = casadi.SX if sx else casadi.MX
        n_x, n_u, n_p = sizes
        self.v = v = kind.sym("v", n_x + n_u + n_p + 1)
        pieces = (v[:n_x], v[n_x: n_x + n_u], v[n_x + n_u: n_x + n_u + n_p], v[-1])
        outputs, given = [], []
        for function, jacobian in zip(self.functions, self.jacobians, strict=True):
            arguments = [casadi.reshape(piece[:function.numel_in(i)], *function.size_in(i))
                         if function.numel_in(i) else kind(*function.size_in(i))
                         for i, piece in enumerate(pieces)]
            outputs.append(casadi.vec(function.call(arguments)[0]))
            if jacobian is None or kind is not casadi.SX:
                given.append(None)
                continue
            arguments = [piece[:jacobian.numel_in(i)] if jacobian.numel_in(i)
                         else kind(*jacobian.size_in(i)) for i, piece in enumerate(pieces)]
            block = jacobian.call(arguments)[0]
            k = jacobian.numel_in(2)
            if k < n_p:  # the first k parameters only: zero columns for the others
                block = casadi.horzcat(block[:, :n_x + n_u + k], kind(block.size1(), n_p - k),
                                       block[:, -1])
            given.append(block)
        self._outputs, self._given = outputs, given
        self.n_outs = [output.numel() for output in outputs]
        self.offsets = np.cumsum([0, *self.n_outs])
        value = casadi.vertcat(*outputs)
        self.value = casadi.cse(value) if sx else value
        self.n_out = int(self.offsets[-1])
        self.differentiated = np.arange(n_x + n_u + n_p + int(free_final_time))
        self._jacobian: tuple[casadi.Function, casadi.Sparsity] | None = None
        self._hessian: tuple[casadi.Function, casadi.Sparsity] | None = None

    @property
    def name(self) -> str:
        return "_".join(function.name() for function in self.functions)

    @property
    def jacobian(self) -> tuple[casadi.Function, casadi.Sparsity]:
        if self._jacobian is None:
            index = self.differentiated.tolist()
            if self.kind is casadi.SX:
                # forward mode, as CasADi's own for the mapped functions, except for a lone
                # scalar value (one integrand at its nodes, e.g. the predictive effort): one
                # reverse sweep. Integrands at the same nodes are stacked (several outputs) and
                # stay forward (reverse would save ~1 ms per gradient on moco-2d-metabolics).
                options = {} if self.n_out == 1 else {"allow_reverse": False}
                if any(block is not None for block in self._given):
                    jacobian = self._with_given_jacobians(index, options)
                else:
                    jacobian = casadi.jacobian(self.value, self.v[index], options)
                # value and derivative together: a given Jacobian recomputes what the value
                # computes (e.g. the mass-matrix factorization; 21 % fewer instructions)
                value, nonzeros = casadi.cse([self.value, _dense_nonzeros(jacobian)])
            else:  # MX: with respect to the whole symbol, then select
                jacobian = casadi.jacobian(self.value, self.v)[:, index]
                value, nonzeros = self.value, _dense_nonzeros(jacobian)
            self._jacobian = (casadi.Function(f"{self.name}_node_jacobian", [self.v],
                                              [value, nonzeros]), jacobian.sparsity())
        return self._jacobian

    def _with_given_jacobians(self, index: list[int], options: dict) -> casadi.SX:
        """The stacked Jacobian: the given blocks, AD (together) for the other functions."""
        derived = [k for k, block in enumerate(self._given) if block is None]
        ad = casadi.jacobian(casadi.vertcat(*[self._outputs[k] for k in derived]),
                             self.v[index], options) if derived else None
        rows, start = [], 0
        for k, block in enumerate(self._given):
            if block is None:
                rows.append(ad[start:start + self.n_outs[k], :])
                start += self.n_outs[k]
            else:
                rows.append(block[:, index])
        return casadi.vertcat(*rows)

    @property
    def hessian(self) -> tuple[casadi.Function, casadi.Sparsity]:
        if self._hessian is None:
            index = self.differentiated.tolist()
            multiplier = self.kind.sym("multiplier", self.n_out)
            lagrangian = casadi.dot(multiplier, self.value)
            if self.kind is casadi.SX:
                hessian = casadi.cse(casadi.triu(casadi.hessian(lagrangian, self.v[index])[0]))
            else:
                hessian = casadi.triu(casadi.hessian(lagrangian, self.v)[0][index, index])
            self._hessian = (casadi.Function(f"{self.name}_node_hessian",
                                             [self.v, multiplier], [_dense_nonzeros(hessian)]),
                             hessian.sparsity())
        return self._hessian


class NodeTerm(NamedTuple):
    """A mapped evaluation in the program: ``function`` at the grid ``indices`` (``columns``),
    stood for by the symbols ``values`` (n_out, count) in the SX program; ``source`` is the
    problem's function (``function`` may be its SX expansion)."""

    function: casadi.Function
    columns: slice
    indices: np.ndarray
    values: casadi.SX
    source: casadi.Function


class NodeDerivatives:
    """Builds the ``jac_g`` and ``hess_lag`` functions of a transcription from per-node
    derivatives (see :meth:`Transcription.derivative_functions`).

    The program is rebuilt in SX with a symbol matrix Y_j standing for each mapped function's
    values: ``g = G(w, Y)``, ``f = F(w, Y)``. With D_j = dY_j/dw (the node Jacobians, placed
    at the node's variables with the variable scales) and L = σ F + λᵀ G, μ_j = ∂L/∂Y_j:

    - ∂g/dw = ∂G/∂w + Σ_j ∂G/∂Y_j D_j;
    - ∇²(σ f + λᵀ g) = ∇²_ww L + Σ_j (C_jᵀ D_j + D_jᵀ C_j) + Σ_jk D_jᵀ ∂μ_j/∂Y_k D_k
      + Σ_j Σ_nodes ∇²(μ_j,node · f_j)(node), with C_j = ∂μ_j/∂w.

    G and F are cheap (linear in Y except through the duration and endpoint functions), so
    all but the node derivatives is one SX function; the terms that vanish structurally
    (e.g. C_j for a fixed final time) are left out, with the inputs they would need. Terms at
    the same nodes are differentiated together (:class:`NodeFunction`).
    """

    def __init__(self, transcription: Any) -> None:
        # transcription: a staticdyn.ocp.transcription.Transcription (which imports this
        # module, so it is not imported here)
        self.transcription = transcription
        problem = transcription.problem
        grid = transcription.grid
        n = grid.size
        self.n_w = transcription.variables.numel()
        self.n_g = transcription.constraints.numel()
        self.sizes = (problem.n_states, problem.n_controls, problem.n_parameters)
        self.w = casadi.SX.sym("w", self.n_w)
        self.terms: list[NodeTerm] = []

        def stand_in(source, columns, x, u, p, t):
            function = as_sx(source, transcription.expand_functions)
            indices = np.arange(n)[columns]
            values = casadi.SX.sym(f"y{len(self.terms)}", function.numel_out(0), indices.size)
            self.terms.append(NodeTerm(function, columns, indices, values, source))
            return values

        quadrature = transcription.quadrature
        if quadrature is None:
            quadrature = collocation_grid(transcription.method, transcription.mesh)[2]
        self.objective, self.constraints, _, _ = program_expressions(
            problem, transcription.method, transcription.mesh, grid, quadrature, self.w,
            casadi.SX, stand_in)
        self._single: dict[int, NodeFunction] = {}

    # -- placing node derivatives in the decision vector -----------------------------------

    def _placement(self, indices: np.ndarray, n_differentiated: int
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(n_d, count) decision-vector index and d(node variable)/dw factor of each
        differentiated node variable at each of the grid nodes ``indices``."""
        transcription = self.transcription
        n = transcription.n_grid
        n_x, n_u, n_p = self.sizes
        state_scale, control_scale, parameter_scale = transcription._scales()
        nodes = indices[None, :]
        count = indices.size
        index = [nodes * n_x + np.arange(n_x)[:, None],
                 n_x * n + nodes * n_u + np.arange(n_u)[:, None],
                 np.repeat((n_x + n_u) * n + np.arange(n_p)[:, None], count, 1),
                 np.full((1, count), self.n_w - 1)]
        factor = [np.repeat(state_scale[:, None], count, 1),
                  np.repeat(control_scale[:, None], count, 1),
                  np.repeat(parameter_scale[:, None], count, 1),
                  transcription.grid[nodes]]  # t = t0 + (tf - t0) τ: dt/dtf = τ
        return (np.vstack(index)[:n_differentiated].astype(np.int64),
                np.vstack(factor)[:n_differentiated])

    def _jacobian_matrix(self, node: NodeFunction, indices: np.ndarray
                         ) -> tuple[casadi.SX, casadi.SX]:
        """(nonzero symbols (nnz, count), d vec(value)/dw as an SX sparse matrix of them)."""
        count = indices.size
        sparsity = node.jacobian[1]
        symbols = casadi.SX.sym("jnz", sparsity.nnz(), count)
        rows, columns = (np.asarray(a, dtype=np.int64) for a in sparsity.get_triplet())
        index, factor = self._placement(indices, node.differentiated.size)
        global_rows = np.arange(count)[None, :] * node.n_out + rows[:, None]
        matrix = _scatter(global_rows, index[columns], factor[columns],
                          (node.n_out * count, self.n_w), casadi.vec(symbols))
        return symbols, matrix

    def _hessian_matrix(self, node: NodeFunction, indices: np.ndarray
                        ) -> tuple[casadi.SX, casadi.SX]:
        """(nonzero symbols (nnz, count), Σ_nodes of the placed node Hessians, upper)."""
        count = indices.size
        sparsity = node.hessian[1]
        symbols = casadi.SX.sym("hnz", sparsity.nnz(), count)
        rows, columns = (np.asarray(a, dtype=np.int64) for a in sparsity.get_triplet())
        index, factor = self._placement(indices, node.differentiated.size)
        matrix = _scatter(index[rows], index[columns], factor[rows] * factor[columns],
                          (self.n_w, self.n_w), casadi.vec(symbols))
        return symbols, matrix

    def _groups(self, members: Sequence[int]) -> list[tuple[list[int], NodeFunction]]:
        """The terms ``members`` grouped by their grid nodes, each group with its node
        function (the members' functions stacked, in order)."""
        groups: dict[tuple[int, ...], list[int]] = {}
        for j in members:
            groups.setdefault(tuple(self.terms[j].indices.tolist()), []).append(j)
        free = self.transcription.problem.free_final_time
        return [(group, NodeFunction([self.terms[j].function for j in group], self.sizes,
                                      free, [self._given_jacobian(j) for j in group]))
                for group in groups.values()]

    def _given_jacobian(self, j: int) -> casadi.Function | None:
        """The problem's own Jacobian of term j's function (the dynamics'), if it has one."""
        problem = self.transcription.problem
        if problem.dynamics_jacobian is not None and \
                self.terms[j].source is problem.dynamics:
            return problem.dynamics_jacobian
        return None

    def _single_node(self, j: int) -> NodeFunction:
        if j not in self._single:
            self._single[j] = NodeFunction([self.terms[j].function], self.sizes,
                                            self.transcription.problem.free_final_time,
                                            [self._given_jacobian(j)])
        return self._single[j]

    # -- the MX functions for nlpsol --------------------------------------------------------

    def _map(self, function: casadi.Function, count: int) -> casadi.Function:
        parallelization = self.transcription.parallelization
        if parallelization == "thread":  # one thread per CPU, not one per node
            return function.map(count, parallelization, min(count, os.cpu_count() or 1))
        return function.map(count, parallelization)

    def functions(self, hessian: bool = True) -> dict[str, casadi.Function]:
        transcription = self.transcription
        x = casadi.MX.sym("x", self.n_w)
        p = casadi.MX.sym("p", 0)
        parts = decision_parts(transcription.problem, transcription.grid, x, casadi.MX)
        node_vectors: dict[tuple[int, ...], casadi.MX] = {}

        def node_vector(indices: np.ndarray, columns: slice) -> casadi.MX:
            key = tuple(indices.tolist())
            if key not in node_vectors:
                node_vectors[key] = casadi.vertcat(
                    parts.states[:, columns], parts.controls[:, columns],
                    casadi.repmat(parts.parameters, 1, indices.size), parts.time[:, columns])
            return node_vectors[key]

        result = {"jac_g": self._jacobian_function(x, p, node_vector),
                  "grad_f": self._gradient_function(x, p, node_vector)}
        if hessian:
            result["hess_lag"] = self._hessian_function(x, p, node_vector)
        return result

    def _jacobian_function(self, x, p, node_vector) -> casadi.Function:
        g_value, jacobian_value = self._first_derivatives(self.constraints, x, node_vector)
        return casadi.Function("nlp_jac_g", [x, p], [g_value, jacobian_value], ["x", "p"],
                               ["g", "jac_g_x"])

    def _gradient_function(self, x, p, node_vector) -> casadi.Function:
        f_value, jacobian_value = self._first_derivatives(self.objective, x, node_vector)
        # dense: CasADi's IPOPT interface copies grad_f_x's nonzeros as the dense gradient
        return casadi.Function("nlp_grad_f", [x, p], [f_value, casadi.densify(jacobian_value.T)],
                               ["x", "p"], ["f", "grad_f_x"])

    def _first_derivatives(self, g: casadi.SX, x: casadi.MX, node_vector
                           ) -> tuple[casadi.MX, casadi.MX]:
        """Value and Jacobian dg/dw of ``g`` (the constraints or the objective) at ``x``: the
        program's own derivative plus the mapped node Jacobians through the chain rule."""
        jacobian = casadi.jacobian(g, self.w)
        used = [j for j, term in enumerate(self.terms)
                if casadi.depends_on(g, casadi.vec(term.values))]
        groups = self._groups(used)
        symbols, values, nonzeros = [], [], []
        for group, node in groups:
            indices, columns = self.terms[group[0]].indices, self.terms[group[0]].columns
            group_symbols, matrix = self._jacobian_matrix(node, indices)
            value, nonzero = self._map(node.jacobian[0], indices.size)(
                node_vector(indices, columns))
            symbols.append(group_symbols)
            nonzeros.append(nonzero)
            for k, j in enumerate(group):
                term = self.terms[j]
                start, size = int(node.offsets[k]), node.n_outs[k]
                rows = (np.arange(indices.size)[:, None] * node.n_out + start
                        + np.arange(size)[None, :]).ravel().tolist()
                jacobian = jacobian + casadi.mtimes(casadi.jacobian(g, term.values),
                                                    matrix[rows, :])
                values.append(value[start: start + size, :])
        inputs = [self.w] + [self.terms[j].values for group, _ in groups for j in group]
        assembly = casadi.Function("first_derivative_assembly", inputs + symbols,
                                   [g, jacobian])
        g_value, jacobian_value = assembly(x, *values, *nonzeros)
        return g_value, jacobian_value

    def _hessian_function(self, x, p, node_vector) -> casadi.Function:
        w = self.w
        sigma = casadi.SX.sym("lam_f")
        lam = casadi.SX.sym("lam_g", self.n_g)
        lagrangian = sigma * self.objective + casadi.dot(lam, self.constraints)
        values_all = casadi.vertcat(*[casadi.vec(term.values) for term in self.terms])
        offsets = np.cumsum([0] + [term.values.numel() for term in self.terms]).tolist()
        gradient = casadi.gradient(lagrangian, values_all)  # all μ_j at once
        multipliers = [casadi.reshape(gradient[offsets[j]: offsets[j + 1]], *term.values.shape)
                       for j, term in enumerate(self.terms)]
        outer = casadi.hessian(lagrangian, w)[0]
        jacobians: dict[int, tuple[casadi.SX, casadi.SX]] = {}

        def jacobian_of(j: int) -> casadi.SX:
            if j not in jacobians:
                jacobians[j] = self._jacobian_matrix(self._single_node(j), self.terms[j].indices)
            return jacobians[j][1]

        cross = casadi.jacobian(gradient, w)  # ∂μ/∂w: the duration, endpoint divisors
        curvature = casadi.jacobian(gradient, values_all)  # ∂μ/∂Y: nonlinear in Y
        for j in range(len(self.terms)):
            rows = slice(offsets[j], offsets[j + 1])
            if cross[rows, :].nnz():
                product = casadi.mtimes(cross[rows, :].T, jacobian_of(j))
                outer = outer + product + product.T
            for k in range(len(self.terms)):
                block = curvature[rows, offsets[k]: offsets[k + 1]]
                if block.nnz():
                    outer = outer + casadi.mtimes([jacobian_of(j).T, block, jacobian_of(k)])
        total = casadi.triu(outer)
        curved = [j for j in range(len(self.terms)) if multipliers[j].nnz()]
        groups = self._groups(curved)
        hessian_symbols = []
        for group, node in groups:
            group_symbols, matrix = self._hessian_matrix(node, self.terms[group[0]].indices)
            hessian_symbols.append(group_symbols)
            total = total + matrix
        base = [w, sigma, lam]
        value_inputs = [j for j, term in enumerate(self.terms)
                        if casadi.depends_on(total, casadi.vec(term.values))
                        or casadi.depends_on(gradient, casadi.vec(term.values))]
        jacobian_inputs = sorted(jacobians)
        multiplier_function = casadi.Function(
            "node_multipliers", base + [self.terms[j].values for j in value_inputs],
            [multipliers[j] for j in curved])
        assembly = casadi.Function(
            "hess_lag_assembly",
            base + [self.terms[j].values for j in value_inputs]
            + [jacobians[j][0] for j in jacobian_inputs] + hessian_symbols, [total])

        lam_f = casadi.MX.sym("lam_f")
        lam_g = casadi.MX.sym("lam_g", self.n_g)
        values, nonzeros = {}, {}
        for j in sorted(set(value_inputs) | set(jacobian_inputs)):
            term = self.terms[j]
            vector = node_vector(term.indices, term.columns)
            if j in jacobian_inputs:
                values[j], nonzeros[j] = self._map(self._single_node(j).jacobian[0],
                                                   term.indices.size)(vector)
            else:
                values[j] = self._map(self._single_node(j).jacobian[0].slice(
                    "value", [0], [0]), term.indices.size)(vector)
        node_multipliers = dict(zip(curved, multiplier_function.call(
            [x, lam_f, lam_g] + [values[j] for j in value_inputs]), strict=True))
        node_hessians = []
        for group, node in groups:
            term = self.terms[group[0]]
            node_hessians.append(self._map(node.hessian[0], term.indices.size)(
                node_vector(term.indices, term.columns),
                casadi.vertcat(*[node_multipliers[j] for j in group])))
        hessian = assembly(x, lam_f, lam_g, *[values[j] for j in value_inputs],
                           *[nonzeros[j] for j in jacobian_inputs], *node_hessians)
        return casadi.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hessian],
                               ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


