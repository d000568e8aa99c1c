"""One stick-figure renderer for every motion a user looks at (dynamic solutions, scenarios,
trials): the model's bodies as segments between joint centres, seen from the side (sagittal:
x forward, y up) or from behind (frontal: z right, y up), by the model's own forward
kinematics; the contact spheres where the model has them, and the ground reaction vectors.

A segment joins each body's origin (its joint centre with the parent, as OpenSim places body
frames) to its parent body's origin; right-side bodies (``_r``) are drawn in one colour, left
ones in another, the rest in black. A ground reaction is an arrow from its point of application
(centre of pressure), 1 body weight drawn :data:`ARROW_PER_BODY_WEIGHT` long.

:func:`motion_frames` computes what is drawn (poses, spheres, loads) once for a motion;
:func:`draw_frame` draws one of its frames; the PNG strip (:func:`stick_figure_strip`) and the
animation (:mod:`staticdyn.animation`) both go through them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.model.model import GROUND, Model

__all__ = ["VIEWS", "ARROW_PER_BODY_WEIGHT", "GroundReaction", "MotionFrames", "body_origins",
           "segments", "side_of", "motion_frames", "default_views", "draw_frame",
           "stick_figure_strip", "draw_stick_figure"]

#: Ground axes (horizontal, vertical) of each view: x forward, y up, z to the right.
VIEWS = {"sagittal": (0, 1), "frontal": (2, 1)}
#: m of arrow per body weight of ground reaction.
ARROW_PER_BODY_WEIGHT = 0.5
_COLOURS = {"r": "tab:red", "l": "tab:blue", "": "black"}
_LOAD_COLOURS = {"r": "darkred", "l": "darkblue", "": "darkgreen"}


def side_of(name: str) -> str:
    """``"r"``, ``"l"`` or ``""``: the side a body, force or foot name (``calcn_r``,
    ``contactHeel_l``, ``right``) belongs to."""
    if name.endswith("_r") or name == "right":
        return "r"
    if name.endswith("_l") or name == "left":
        return "l"
    return ""


@dataclass(frozen=True)
class GroundReaction:
    """One ground reaction over a motion's frames (the resultant under one foot).

    Attributes
    ----------
    force : (n_frames, 3) N, in ground, the force the ground applies.
    point : (n_frames, 3) m, in ground, its point of application (centre of pressure).
    """

    force: np.ndarray
    point: np.ndarray

    def at(self, rows: np.ndarray) -> GroundReaction:
        """The reaction at frames ``rows`` (indices)."""
        return GroundReaction(self.force[rows], self.point[rows])


@dataclass(frozen=True)
class MotionFrames:
    """What a stick figure of a motion draws, frame by frame.

    Attributes
    ----------
    time : (n_frames,) s.
    origins : (n_frames, n_bodies, 3) m, body origins in ground (:func:`body_origins`).
    sphere_centres : (n_frames, n_spheres, 3) m, contact sphere centres in ground.
    sphere_radii : (n_spheres,) m.
    sphere_sides : side (``"r"``/``"l"``/``""``) of each sphere's body.
    loads : name (``right``, ``left``, ...) → its ground reaction; may be empty.
    body_weight : N (scales the arrows).
    """

    time: np.ndarray
    origins: np.ndarray
    sphere_centres: np.ndarray
    sphere_radii: np.ndarray
    sphere_sides: tuple[str, ...]
    loads: Mapping[str, GroundReaction] = field(default_factory=dict)
    body_weight: float = 1.0

    @property
    def n_frames(self) -> int:
        return len(self.time)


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
        result.append((index[parent], index[child], side_of(child)))
    return result


def coordinate_array(model: Model, coordinates: pd.DataFrame) -> np.ndarray:
    """(n_times, n_coordinates) rad or m in model order from a table with coordinate-name
    columns; a missing coordinate is a :class:`~staticdyn.errors.DataError`."""
    missing = [c for c in model.coordinate_names if c not in coordinates.columns]
    if missing:
        from staticdyn.errors import DataError

        raise DataError(f"stick figure: no column for coordinates {', '.join(missing[:3])}")
    return coordinates[list(model.coordinate_names)].to_numpy(dtype=float)


def motion_frames(model: Model, coordinates: pd.DataFrame,
                  loads: Mapping[str, GroundReaction] | None = None) -> MotionFrames:
    """The poses, contact spheres and ground reactions of a motion, per row of ``coordinates``.

    Parameters
    ----------
    coordinates : DataFrame (n_times, n_coordinates) rad or m, coordinate-name columns, time
        (s) as index.
    loads : ground reactions with n_times rows each, or None.
    """
    from staticdyn.model.contact import contact_spheres

    q = coordinate_array(model, coordinates)
    for name, load in (loads or {}).items():
        if load.force.shape != (len(q), 3) or load.point.shape != (len(q), 3):
            raise ValueError(f"ground reaction {name!r}: {load.force.shape} forces for "
                             f"{len(q)} frames")
    spheres = contact_spheres(model, q)
    return MotionFrames(
        time=coordinates.index.to_numpy(dtype=float), origins=body_origins(model, q),
        sphere_centres=spheres["centre"], sphere_radii=spheres["radius"],
        sphere_sides=tuple(side_of(b) for b in spheres["bodies"]), loads=dict(loads or {}),
        body_weight=model.body_weight)


def default_views(motion: MotionFrames) -> tuple[str, ...]:
    """``("sagittal",)`` for a planar motion (no body origin moves along z), else sagittal
    and frontal."""
    planar = (float(np.ptp(motion.origins[..., 2], axis=0).max()) < 1e-9
              if motion.origins.size else True)
    return ("sagittal",) if planar else ("sagittal", "frontal")


def draw_frame(ax, model: Model, motion: MotionFrames, frame: int, *, view: str = "sagittal",
               offset: float = 0.0) -> list:
    """Draw frame ``frame`` of ``motion`` on ``ax`` (segments, contact spheres, ground
    reaction arrows), shifted by ``offset`` m along the view's horizontal axis; returns the
    artists drawn."""
    from matplotlib.patches import Circle, FancyArrow

    horizontal, vertical = VIEWS[view]
    artists = draw_stick_figure(ax, model, motion.origins[frame], view=view, offset=offset)
    for centre, radius, side in zip(motion.sphere_centres[frame], motion.sphere_radii,
                                    motion.sphere_sides, strict=True):
        circle = Circle((centre[horizontal] + offset, centre[vertical]), radius, fill=False,
                        color=_COLOURS[side], linewidth=0.8, alpha=0.8)
        ax.add_patch(circle)
        artists.append(circle)
    scale = ARROW_PER_BODY_WEIGHT / motion.body_weight
    for name, load in motion.loads.items():
        force, point = load.force[frame], load.point[frame]
        if np.hypot(force[horizontal], force[vertical]) < 0.02 * motion.body_weight:
            continue  # no arrow for a foot in the air
        length = np.hypot(force[horizontal], force[vertical]) * scale
        head = min(0.04, 0.4 * length)  # a short arrow keeps a head shorter than itself
        arrow = FancyArrow(point[horizontal] + offset, point[vertical],
                           force[horizontal] * scale, force[vertical] * scale,
                           width=0.006, head_width=0.75 * head, head_length=head,
                           length_includes_head=True, color=_LOAD_COLOURS[side_of(name)],
                           alpha=0.85)
        ax.add_patch(arrow)
        artists.append(arrow)
    return artists


def draw_stick_figure(ax, model: Model, origins: np.ndarray, *, view: str = "sagittal",
                      offset: float = 0.0, alpha: float = 1.0) -> list:
    """Draw one pose (``origins``: (n_bodies, 3) m, :func:`body_origins`) on ``ax``, shifted
    by ``offset`` m along the view's horizontal axis; returns the lines drawn."""
    horizontal, vertical = VIEWS[view]
    lines = []
    for parent, child, side in segments(model):
        lines += ax.plot([origins[parent, horizontal] + offset,
                          origins[child, horizontal] + offset],
                         [origins[parent, vertical], origins[child, vertical]],
                         color=_COLOURS[side], linewidth=2, alpha=alpha,
                         solid_capstyle="round")
    return lines


def _legend(model: Model, motion: MotionFrames) -> str:
    """The strip's and the animation's caption: what the colours and arrows are."""
    sided = any(side for _, _, side in segments(model))
    text = "right side red, left side blue; " if sided else ""
    if motion.loads:
        text += f"arrows: ground reaction ({ARROW_PER_BODY_WEIGHT:g} m per body weight); "
    return text


def stick_figure_strip(model: Model, coordinates: pd.DataFrame, path: str | Path, *,
                       frames: int = 8, views: Sequence[str] | None = ("sagittal", "frontal"),
                       title: str | None = None,
                       loads: Mapping[str, GroundReaction] | None = None) -> Path:
    """A strip of ``frames`` poses evenly spaced in time, one row per view, written as PNG.

    Parameters
    ----------
    model : the model.
    coordinates : DataFrame (n_times, n_coordinates) rad or m with the model's coordinate
        names as columns and time (s) as index (e.g. a dynamic solution's coordinates or a
        full cycle).
    path : the PNG to write (atomically).
    frames : poses in the strip.
    views : rows, from :data:`VIEWS`; None: :func:`default_views` (frontal only for a motion
        out of the sagittal plane).
    loads : ground reactions (n_times rows each) drawn as arrows, or None.

    Returns
    -------
    The written path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from staticdyn.atomic import atomic_path

    coordinate_array(model, coordinates)  # a missing column: DataError before any work
    picks = np.unique(np.linspace(0, len(coordinates) - 1, frames).round().astype(int))
    motion = motion_frames(model, coordinates.iloc[picks],
                           {name: load.at(picks) for name, load in (loads or {}).items()})
    views = default_views(motion) if views is None else tuple(views)
    figure, axes = plt.subplots(len(views), 1, figsize=(1.6 * len(picks) + 1, 3.2 * len(views)),
                                squeeze=False)
    for row, view in enumerate(views):
        ax = axes[row, 0]
        horizontal, _ = VIEWS[view]
        # poses side by side: each shifted so that its own pelvis sits in its own slot
        width = max(float(np.ptp(pose[:, horizontal])) for pose in motion.origins)
        spacing = max(1.3 * width, 0.6)
        for k, pose in enumerate(motion.origins):
            shift = k * spacing - pose[0, horizontal]
            draw_frame(ax, model, motion, k, view=view, offset=shift)
            ax.text(k * spacing, pose[:, 1].max() + 0.08, f"{motion.time[k]:.2f} s",
                    ha="center", fontsize=8)
        ax.axhline(0.0, color="0.6", linewidth=1)
        ax.set_aspect("equal")
        ax.set_ylabel(f"{view}\nheight (m)")
        ax.set_xticks([])
        for spine in ("top", "right", "bottom"):
            ax.spines[spine].set_visible(False)
    figure.suptitle(title or model.name)
    axes[-1, 0].set_xlabel(_legend(model, motion) + "poses evenly spaced in time")
    figure.tight_layout()
    path = Path(path)
    with atomic_path(path) as temporary:
        figure.savefig(temporary, format="png", dpi=100)
    plt.close(figure)
    return path
