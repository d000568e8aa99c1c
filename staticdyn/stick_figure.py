"""One stick-figure renderer for every motion a user looks at (dynamic solutions, scenarios,
trials): the model's bodies as segments between joint centres, seen from the side (sagittal:
x forward, y up) or from behind (frontal: z right, y up), by the model's own forward
kinematics.

A segment joins each body's origin (its joint centre with the parent, as OpenSim places body
frames) to its parent body's origin; right-side bodies (``_r``) are drawn in one colour, left
ones in another, the rest in black.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.model.model import GROUND, Model

__all__ = ["VIEWS", "body_origins", "segments", "stick_figure_strip", "draw_stick_figure"]

#: Ground axes (horizontal, vertical) of each view: x forward, y up, z to the right.
VIEWS = {"sagittal": (0, 1), "frontal": (2, 1)}
_COLOURS = {"r": "tab:red", "l": "tab:blue", "": "black"}


def body_origins(model: Model, coordinates: np.ndarray) -> np.ndarray:
    """Body origins in ground.

    Parameters
    ----------
    model : the model.
    coordinates : (n_frames, n_coordinates) rad or m, model coordinate order.

    Returns
    -------
    (n_frames, n_bodies, 3) m, :attr:`Model.body_names` order.
    """
    from staticdyn.model.multibody import evaluate_frames, forward_kinematics_function

    q = np.atleast_2d(np.asarray(coordinates, dtype=float))
    origin = evaluate_frames(forward_kinematics_function(model), q)[0]
    return origin.reshape(q.shape[0], len(model.body_names), 3)


def segments(model: Model) -> list[tuple[int, int, str]]:
    """(parent body index, child body index, side ``"r"``/``"l"``/``""``) of every joint
    between two bodies (joints to ground have no segment)."""
    index = {name: k for k, name in enumerate(model.body_names)}
    result = []
    for joint in model.joints:
        parent, child = joint.parent_body, joint.child_body
        if parent == GROUND or parent not in index:
            continue
        side = child[-1] if child.endswith(("_r", "_l")) else ""
        result.append((index[parent], index[child], side))
    return result


def draw_stick_figure(ax, model: Model, origins: np.ndarray, *, view: str = "sagittal",
                      offset: float = 0.0, alpha: float = 1.0) -> None:
    """Draw one pose (``origins``: (n_bodies, 3) m, :func:`body_origins`) on ``ax``, shifted
    by ``offset`` m along the view's horizontal axis."""
    horizontal, vertical = VIEWS[view]
    for parent, child, side in segments(model):
        ax.plot([origins[parent, horizontal] + offset, origins[child, horizontal] + offset],
                [origins[parent, vertical], origins[child, vertical]],
                color=_COLOURS[side], linewidth=2, alpha=alpha, solid_capstyle="round")


def stick_figure_strip(model: Model, coordinates: pd.DataFrame, path: str | Path, *,
                       frames: int = 8, views: Sequence[str] = ("sagittal", "frontal"),
                       title: str | None = None) -> Path:
    """A strip of ``frames`` poses evenly spaced in time, one row per view, written as PNG.

    Parameters
    ----------
    model : the model.
    coordinates : DataFrame (n_times, n_coordinates) rad or m with the model's coordinate
        names as columns and time (s) as index (e.g. a dynamic solution's coordinates or a
        full cycle).
    path : the PNG to write (atomically).
    frames : poses in the strip.
    views : rows, from :data:`VIEWS`.

    Returns
    -------
    The written path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from staticdyn.atomic import atomic_path

    missing = [c for c in model.coordinate_names if c not in coordinates.columns]
    if missing:
        from staticdyn.errors import DataError

        raise DataError(f"stick figure: no column for coordinates {', '.join(missing[:3])}")
    q = coordinates[list(model.coordinate_names)].to_numpy(dtype=float)
    time = coordinates.index.to_numpy(dtype=float)
    picks = np.unique(np.linspace(0, len(time) - 1, frames).round().astype(int))
    origins = body_origins(model, q[picks])
    figure, axes = plt.subplots(len(views), 1, figsize=(1.6 * len(picks) + 1, 3.2 * len(views)),
                                squeeze=False)
    for row, view in enumerate(views):
        ax = axes[row, 0]
        horizontal, _ = VIEWS[view]
        # poses side by side: each shifted so that its own pelvis sits in its own slot
        width = max(float(np.ptp(pose[:, horizontal])) for pose in origins)
        spacing = max(1.3 * width, 0.6)
        for k, pose in enumerate(origins):
            shift = k * spacing - pose[0, horizontal]
            draw_stick_figure(ax, model, pose, view=view, offset=shift)
            ax.text(k * spacing, pose[:, 1].max() + 0.08, f"{time[picks[k]]:.2f} s",
                    ha="center", fontsize=8)
        ax.axhline(0.0, color="0.6", linewidth=1)
        ax.set_aspect("equal")
        ax.set_ylabel(f"{view}\nheight (m)")
        ax.set_xticks([])
        for spine in ("top", "right", "bottom"):
            ax.spines[spine].set_visible(False)
    figure.suptitle(title or model.name)
    sided = any(side for _, _, side in segments(model))
    axes[-1, 0].set_xlabel(("right side red, left side blue; " if sided else "")
                           + "poses evenly spaced in time")
    figure.tight_layout()
    path = Path(path)
    with atomic_path(path) as temporary:
        figure.savefig(temporary, format="png", dpi=100)
    plt.close(figure)
    return path
