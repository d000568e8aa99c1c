"""Coordinates of a motion matched to a model: names, units (degrees → rad), time ranges."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.errors import DataError
from staticdyn.model.model import Model

_STATE_PATH = re.compile(r"^/jointset/[^/]+/([^/]+)/value$")


def normalize_coordinate_columns(table: pd.DataFrame) -> pd.DataFrame:
    """Rename Moco/OpenSim state paths ``/jointset/<joint>/<coordinate>/value`` to coordinate
    names and drop the other state columns (``.../speed``, muscle states), so a Moco solution or
    states file can be used as a coordinates table."""
    if not any(str(c).startswith("/") for c in table.columns):
        return table
    renamed = {}
    keep = ["time"] if "time" in table.columns else []
    for column in table.columns:
        match = _STATE_PATH.match(str(column))
        if match:
            renamed[column] = match.group(1)
            keep.append(column)
        elif not str(column).startswith("/") and column != "time":
            keep.append(column)
    result = table[keep].rename(columns=renamed)
    result.attrs = dict(table.attrs)
    return result


def load_coordinates(coordinates: pd.DataFrame | str | Path) -> pd.DataFrame:
    """A coordinates table from a DataFrame or a .mot/.sto file (Moco state paths accepted)."""
    if not isinstance(coordinates, pd.DataFrame):
        from staticdyn.io.storage import read_storage

        coordinates = read_storage(coordinates)
    return normalize_coordinate_columns(coordinates)


def file_values(model: Model, table: pd.DataFrame) -> np.ndarray:
    """(n_frames, n_coordinates) the table's coordinate columns in model order, in the file's
    units (degrees stay degrees); a coordinate the table lacks takes its default value (in
    degrees when the table is), read in one table lookup."""
    in_degrees = bool(table.attrs.get("in_degrees"))
    position = {name: i for i, name in enumerate(table.columns)}
    present = [position[c.name] for c in model.coordinates if c.name in position]
    values = np.empty((len(table), model.n_coordinates))
    index = [i for i, c in enumerate(model.coordinates) if c.name in position]
    # the whole table at once (no sub-table, whose construction costs more than the copy)
    values[:, index] = table.to_numpy(dtype=float)[:, present]
    columns = position
    for i, c in enumerate(model.coordinates):
        if c.name not in columns:
            values[:, i] = (np.rad2deg(c.default_value) if in_degrees and c.is_rotational
                            else c.default_value)
    return values


def coordinate_matrix(model: Model, table: pd.DataFrame, *, fill_missing: bool = False,
                      source: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Time (n_frames,) s and coordinates (n_frames, n_coordinates) in SI units, model order.

    Parameters
    ----------
    table : ``time`` column plus one column per coordinate; ``table.attrs["in_degrees"]`` tells
        whether rotational coordinates are in degrees (True) or radians (False).
    fill_missing : fill coordinates the table lacks with their default values instead of
        raising.
    source : name of the table's file for messages (default ``table.attrs["source"]``).

    Raises
    ------
    DataError
        The table has columns the model lacks, lacks model coordinates, has NaN, or does not
        say whether it is in degrees.
    """
    source = source or str(table.attrs.get("source", "coordinates table"))
    if "time" not in table.columns:
        raise DataError(f"{source}: no 'time' column")
    in_degrees = table.attrs.get("in_degrees")
    if in_degrees is None:
        raise DataError(f"{source}: units unknown: the header has no inDegrees line "
                        "(add inDegrees=yes or inDegrees=no)")
    names = set(model.coordinate_names)
    extra = [c for c in table.columns if c != "time" and c not in names]
    if extra:
        raise DataError(f"{source}: columns not coordinates of model {model.name!r}: "
                        f"{', '.join(extra)}")
    columns = set(table.columns)
    missing = [c for c in model.coordinate_names if c not in columns]
    if missing and not fill_missing:
        raise DataError(f"{source}: model {model.name!r} coordinates missing from the motion: "
                        f"{', '.join(missing)}")
    time = table["time"].to_numpy(dtype=float)
    values = file_values(model, table)
    bad = ~np.isfinite(values)
    if bad.any():
        column = int(np.argmax(bad.any(axis=0)))
        raise DataError(f"{source}: column {model.coordinate_names[column]!r} has NaN/inf at "
                        f"time {time[bad[:, column].argmax()]:g} s")
    q = values.copy()
    for i, coordinate in enumerate(model.coordinates):
        if coordinate.name not in columns:
            q[:, i] = coordinate.default_value
        elif in_degrees and coordinate.is_rotational:
            q[:, i] = np.deg2rad(values[:, i])
    if len(time) > 1 and np.any(np.diff(time) <= 0):
        raise DataError(f"{source}: time is not strictly increasing at row "
                        f"{int(np.argmax(np.diff(time) <= 0)) + 1}")
    return time, q


def check_time_range(time: np.ndarray, start: float | None, end: float | None,
                     source: str) -> tuple[float, float]:
    """Resolve ``start``/``end`` (default: the whole motion) and check they lie in the data."""
    first, last = float(time[0]), float(time[-1])
    start = first if start is None else float(start)
    end = last if end is None else float(end)
    tolerance = 1e-9 * max(1.0, abs(last))
    if start < first - tolerance or end > last + tolerance:
        raise DataError(f"{source}: requested time range {start:g}–{end:g} s lies outside the "
                        f"data ({first:g}–{last:g} s)")
    if end < start:
        raise DataError(f"{source}: end time {end:g} s is before start time {start:g} s")
    return start, end


def generalized_force_names(model: Model) -> list[str]:
    """OpenSim's inverse-dynamics column names: ``<coordinate>_moment`` or ``_force``."""
    return [f"{c.name}_{'moment' if c.is_rotational else 'force'}" for c in model.coordinates]
