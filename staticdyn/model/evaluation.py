"""Evaluating a model's CasADi functions over many frames, straight into NumPy arrays.

:func:`evaluate_frames` maps a function over frames (``Function.map``, serial) in chunks of
:data:`CHUNK` frames and has CasADi write its dense outputs directly into preallocated NumPy
arrays (``Function.buffer``): no per-frame Python, and no conversion of CasADi matrices to
NumPy (``DM.full`` of a 10 000-frame moment-arm matrix takes longer than computing it). The
maps are built once per function and chunk size (building a map costs about as much as
evaluating it, growing with the frame count, hence fixed-size chunks).

A function registered with :func:`register` (the model's functions cached on disk, see
:mod:`staticdyn.cache`) is evaluated by its compiled C version once one is available
(:mod:`staticdyn.model.compiled`); the numbers are the same, operation for operation.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any

import casadi
import numpy as np

#: Frames per mapped call.
CHUNK = 64
#: Mapped (and densified) functions kept per process (the oldest dropped first).
_MAPS_KEPT = 256

_lock = threading.Lock()
_maps: OrderedDict[tuple[int, int], tuple[casadi.Function, casadi.Function]] = OrderedDict()
_dense: OrderedDict[int, tuple[casadi.Function, casadi.Function]] = OrderedDict()
#: id(function) → (function, cache key) of functions with a disk-cache entry.
_registered: dict[int, tuple[casadi.Function, str]] = {}


def register(function: casadi.Function, key: str) -> None:
    """Record that ``function`` is stored in the disk cache under ``key``, so that its
    compiled version (same key) can stand in for it in :func:`evaluate_frames`."""
    with _lock:
        _registered[id(function)] = (function, key)


def registered_key(function: casadi.Function) -> str | None:
    """The disk-cache key ``function`` was registered under (:func:`register`), or None."""
    with _lock:
        entry = _registered.get(id(function))
    return entry[1] if entry is not None and entry[0] is function else None


def dense_function(function: casadi.Function) -> casadi.Function:
    """``function`` with every output dense (structural zeros written as 0), the same inputs;
    ``function`` itself when its outputs are all dense already."""
    if all(function.sparsity_out(i).is_dense() for i in range(function.n_out())):
        return function
    with _lock:
        entry = _dense.get(id(function))
    if entry is not None and entry[0] is function:
        return entry[1]
    symbols = function.mx_in()
    outputs = function.call(symbols)
    dense = casadi.Function(f"{function.name()}_dense", symbols,
                            [casadi.densify(o) for o in outputs],
                            function.name_in(), function.name_out())
    with _lock:
        _dense[id(function)] = (function, dense)
        while len(_dense) > _MAPS_KEPT:
            _dense.popitem(last=False)
    return dense


def _mapped(function: casadi.Function, n_frames: int) -> casadi.Function:
    """``function.map(n_frames, "serial")``, built once per process."""
    key = (id(function), n_frames)
    with _lock:
        entry = _maps.get(key)
        if entry is not None and entry[0] is function:
            _maps.move_to_end(key)
            return entry[1]
    mapped = function.map(n_frames, "serial")
    with _lock:
        _maps[key] = (function, mapped)
        while len(_maps) > _MAPS_KEPT:
            _maps.popitem(last=False)
    return mapped


def _evaluator(function: casadi.Function) -> casadi.Function:
    """What evaluates ``function`` over frames: its compiled version when there is one (see
    :func:`staticdyn.model.compiled.compiled_function`), else its dense form."""
    key = registered_key(function)
    if key is not None:
        from staticdyn.model.compiled import compiled_function

        compiled = compiled_function(function, key)
        if compiled is not None:
            return compiled
    return dense_function(function)


def evaluate_frames(function: casadi.Function, *arrays: Any) -> list[np.ndarray]:
    """Evaluate ``function`` at every frame.

    Parameters
    ----------
    function : a casadi.Function whose inputs are column vectors (outputs of any shape).
    arrays : one per input, each (n_frames, input_size) (or (input_size,) to broadcast).

    Returns
    -------
    list of (n_frames, output_size) arrays, one per output (matrix outputs flattened column by
    column, CasADi's order, structural zeros included).
    """
    n_frames = max((np.shape(a)[0] for a in arrays if np.ndim(a) == 2), default=1)
    inputs = []
    for i, array in enumerate(arrays):
        array = np.asarray(array, dtype=float)
        size = function.size1_in(i)
        if array.ndim == 1:
            array = np.broadcast_to(array, (n_frames, size)) if size else np.zeros((n_frames, 0))
        if array.shape != (n_frames, size):
            raise ValueError(f"input {function.name_in(i)!r}: expected shape "
                             f"({n_frames}, {size}), got {array.shape}")
        inputs.append(np.ascontiguousarray(array))
    evaluator = _evaluator(function)
    outputs = [np.empty((n_frames, function.numel_out(i))) for i in range(function.n_out())]
    start = 0
    while start < n_frames:
        count = min(CHUNK, n_frames - start)
        buffer, run = _mapped(evaluator, count).buffer()
        # the slices are views into C-contiguous rows: frame-major, as the map lays them out
        views = [a[start:start + count] for a in inputs + outputs]
        for i, view in enumerate(views[:len(inputs)]):
            buffer.set_arg(i, memoryview(view))
        for i, view in enumerate(views[len(inputs):]):
            buffer.set_res(i, memoryview(view))
        run()
        start += count
    return outputs
