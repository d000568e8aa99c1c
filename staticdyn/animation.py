"""Seeing a motion: the stick-figure strip and a GIF animation of a dynamic solution, or of a
``.mot`` on a model, with the ground reaction vectors (``staticdyn animate``).

Where the motion and its ground reactions come from (:func:`solution_motion`,
:func:`file_motion`):

- a solution directory written by ``staticdyn dynamic``: the coordinates and speeds of
  ``kinematics.sto`` (else ``solution.sto``, else ``full_cycle.mot``). A symmetric half cycle
  (its last row is its first seen in the model's mirror, :mod:`staticdyn.gait.mirror`) is made
  the full cycle the one way the project does it (:func:`staticdyn.gait.outputs.full_cycle`,
  as ``full_cycle.mot`` of the 3-D problems), speeds mirrored alongside; a scenario's
  directory (the jump) carries its own ``skeleton.osim`` and ``ground_reactions.mot``;
- the ground reactions from the model's own contact spheres
  (:func:`staticdyn.model.contact.contact_forces`, the functions the solution was solved
  with) at the motion's coordinates and speeds, summed per foot, at the centre of pressure;
  for a model without contact spheres, from the directory's ``ground_reactions.mot`` or the
  motion file's ``--grf``.

The animation resamples the motion to evenly spaced instants (linear interpolation) and draws
each through :func:`staticdyn.stick_figure.draw_frame`, the strip's renderer; headless (Agg),
written with Pillow.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from staticdyn.errors import DataError
from staticdyn.model.model import Model
from staticdyn.stick_figure import GroundReaction, side_of

__all__ = ["Motion", "ANIMATION_FILE", "STRIP_FILE", "contact_loads", "read_ground_reactions",
           "solution_motion", "file_motion", "resample", "animate", "write_motion_figures"]

#: The files :func:`write_motion_figures` writes.
ANIMATION_FILE, STRIP_FILE = "animation.gif", "stick_figure.png"
#: How close (rad or m) a half cycle's last row must be to its mirrored first row to be taken
#: for a symmetric half cycle (IPOPT meets the symmetry constraint to ~1e-6).
HALF_CYCLE_TOLERANCE = 1e-3


@dataclass(frozen=True)
class Motion:
    """A motion to look at.

    Attributes
    ----------
    model : the model it moves.
    coordinates : DataFrame (n_times, n_coordinates) rad or m, coordinate-name columns, time
        (s) index.
    loads : foot (``right``/``left``, or ``ground``) → ground reaction, n_times rows; may be
        empty.
    description : what the motion is, for titles and the CLI line (e.g. "full gait cycle, its
        second half the first mirrored").
    """

    model: Model
    coordinates: pd.DataFrame
    loads: Mapping[str, GroundReaction] = field(default_factory=dict)
    description: str = ""


# ----------------------------------------------------------------------------------------------
def contact_loads(model: Model, q: np.ndarray, qd: np.ndarray) -> dict[str, GroundReaction]:
    """Ground reactions of the model's contact spheres, per foot (side of the sphere's body).

    Parameters
    ----------
    q, qd : (n_frames, n_coordinates) rad or m, rad/s or m/s, model order.

    Returns
    -------
    ``right``/``left`` (``ground`` for spheres on bodies without a side) → the summed force the
    ground applies to the foot's spheres, at the centre of pressure (the spheres' points
    weighted by their vertical force; their mean where the foot carries none).
    Empty for a model without contact spheres.
    """
    from staticdyn.model.contact import contact_forces

    if not model.contact_forces:
        return {}
    result = contact_forces(model, q, qd)
    feet: dict[str, list[int]] = {}
    for k, body in enumerate(result["bodies"]):
        feet.setdefault({"r": "right", "l": "left"}.get(side_of(body), "ground"), []).append(k)
    loads = {}
    for foot, members in feet.items():
        force = result["force"][:, members, :]  # what the ground applies to the foot
        point = result["point"][:, members, :]
        weight = np.clip(force[:, :, 1], 0.0, None)
        total = weight.sum(axis=1, keepdims=True)
        share = np.where(total > 1e-9, weight / np.where(total > 1e-9, total, 1.0),
                         1.0 / len(members))
        loads[foot] = GroundReaction(force.sum(axis=1),
                                     np.einsum("fk,fkc->fc", share, point))
    return loads


def read_ground_reactions(path: str | Path, time: np.ndarray) -> dict[str, GroundReaction]:
    """Ground reactions from a ``.mot`` in the ExternalLoads column convention (right
    ``ground_force_v[xyz]``, ``ground_force_p[xyz]``; left with the ``1_`` prefix; a file with
    only the unprefixed columns gives one ``ground`` load), interpolated at ``time`` (s).

    Raises
    ------
    DataError
        Naming the file and the missing column, or a time range not covering ``time``.
    """
    from staticdyn.io.storage import read_storage

    table = read_storage(path)
    if "time" not in table.columns:
        raise DataError(f"{path}: no 'time' column")
    source = table["time"].to_numpy(dtype=float)
    if time[0] < source[0] - 1e-9 or time[-1] > source[-1] + 1e-9:
        raise DataError(f"{path}: ground reactions cover {source[0]:g}-{source[-1]:g} s, the "
                        f"motion {time[0]:g}-{time[-1]:g} s")
    prefixes = {"": "right", "1_": "left"} if "1_ground_force_vx" in table.columns else {
        "": "ground"}
    loads = {}
    for prefix, foot in prefixes.items():
        columns = [f"{prefix}ground_force_{kind}{axis}" for kind in "vp" for axis in "xyz"]
        missing = [c for c in columns if c not in table.columns]
        if missing:
            raise DataError(f"{path}: no column {missing[0]!r} (ground reactions need "
                            "ground_force_v[xyz] and ground_force_p[xyz], left with a 1_ prefix)")
        values = np.column_stack([np.interp(time, source, table[c].to_numpy(dtype=float))
                                  for c in columns])
        if not np.isfinite(values).all():
            raise DataError(f"{path}: NaN or inf in the ground reactions")
        loads[foot] = GroundReaction(values[:, :3], values[:, 3:])
    return loads


def _coordinate_table(model: Model, table: pd.DataFrame, source: str) -> pd.DataFrame:
    """Time-indexed coordinates (rad, m) of ``model`` from a storage table, degrees converted;
    other columns ignored; a missing coordinate is a DataError naming ``source``."""
    from staticdyn.motion import coordinate_matrix, normalize_coordinate_columns

    table = normalize_coordinate_columns(table)
    missing = [c for c in model.coordinate_names if c not in table.columns]
    if missing:
        raise DataError(f"{source}: no column for coordinates {', '.join(missing[:3])} of model "
                        f"{model.name!r}")
    picked = table[["time", *model.coordinate_names]].copy()
    picked.attrs = dict(table.attrs)
    time, q = coordinate_matrix(model, picked, source=source)
    return pd.DataFrame(q, columns=list(model.coordinate_names),
                        index=pd.Index(time, name="time"))


def _speeds(model: Model, table: pd.DataFrame, coordinates: pd.DataFrame) -> pd.DataFrame:
    """Coordinate speeds: the table's ``<coordinate>_speed`` or ``/jointset/.../speed`` columns
    when it has them all, else the time derivative of a cubic spline of the coordinates."""
    from scipy.interpolate import CubicSpline

    names = list(model.coordinate_names)
    by_name = {}
    for column in table.columns:
        text = str(column)
        if text.endswith("_speed"):
            by_name[text[: -len("_speed")]] = column
        elif text.startswith("/jointset/") and text.endswith("/speed"):
            by_name[text.split("/")[-2]] = column
    if all(n in by_name for n in names):
        values = table[[by_name[n] for n in names]].to_numpy(dtype=float)
    else:
        values = CubicSpline(coordinates.index.to_numpy(), coordinates.to_numpy())(
            coordinates.index.to_numpy(), 1)
    return pd.DataFrame(values, columns=names, index=coordinates.index)


def _full_cycle(model: Model, coordinates: pd.DataFrame, speeds: pd.DataFrame
                ) -> tuple[pd.DataFrame, pd.DataFrame, bool]:
    """(coordinates, speeds, mirrored): the full cycle of a symmetric half cycle, or the
    motion as it is."""
    from staticdyn.gait.mirror import model_mirror
    from staticdyn.gait.outputs import full_cycle

    if not any(side_of(c) for c in model.coordinate_names) or len(coordinates) < 3:
        return coordinates, speeds, False
    mirror = model_mirror(model)
    compared = [c for c in coordinates.columns if not mirror.is_advancing(c)]
    mirrored_first = mirror.mirror_table(coordinates.iloc[[0]])[compared].to_numpy()
    if np.abs(mirrored_first - coordinates[compared].iloc[[-1]].to_numpy()).max() \
            > HALF_CYCLE_TOLERANCE:
        return coordinates, speeds, False
    cycle = full_cycle(coordinates, mirror=mirror)
    second = mirror.mirror_table(speeds).iloc[1:]  # speeds: mirrored, nothing continued
    second.index = cycle.index[len(speeds):]
    return cycle, pd.concat([speeds, second]), True


def _model_of(directory: Path, summary: Mapping, model: Model | str | None) -> Model:
    from staticdyn.model.builtin import load_model

    if model is not None:
        return load_model(model)
    if (directory / "skeleton.osim").is_file():  # a scenario's own model (the jump)
        return load_model(directory / "skeleton.osim")
    name = summary.get("model")
    if not name:
        raise DataError(f"{directory}: summary.json names no model; give --model")
    return load_model(name)


def solution_motion(directory: str | Path, model: Model | str | None = None) -> Motion:
    """The motion of a solution directory (``staticdyn dynamic``, a scenario): see the module
    docstring for the files read.

    Raises
    ------
    DataError
        No readable motion in the directory, a model that does not fit it (naming the file and
        the column).
    """
    from staticdyn.io.storage import read_storage

    directory = Path(directory)
    if not directory.is_dir():
        raise DataError(f"{directory}: not a solution directory")
    summary_path = directory / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    if summary.get("outcome") == "failed":
        raise DataError(f"{directory}: the solve failed (summary.json outcome 'failed'); "
                        "nothing to animate")
    model = _model_of(directory, summary, model)
    for name in ("kinematics.sto", "solution.sto", "full_cycle.mot"):
        if (directory / name).is_file():
            source = directory / name
            break
    else:
        raise DataError(f"{directory}: no kinematics.sto, solution.sto or full_cycle.mot")
    table = read_storage(source)
    coordinates = _coordinate_table(model, table, str(source))
    speeds = _speeds(model, table, coordinates)
    label = summary.get("problem") or summary.get("scenario") or directory.name
    mirrored = False
    if source.name != "full_cycle.mot":
        coordinates, speeds, mirrored = _full_cycle(model, coordinates, speeds)
    description = (f"{label}: full gait cycle, its second half the first mirrored" if mirrored
                   else label)
    grf = directory / "ground_reactions.mot"
    if model.contact_forces or not grf.is_file():
        loads = contact_loads(model, coordinates.to_numpy(), speeds.to_numpy())
    else:  # a model without contact spheres whose solution wrote its ground reactions
        loads = read_ground_reactions(grf, coordinates.index.to_numpy())
    return Motion(model, coordinates, loads, description)


def file_motion(path: str | Path, model: Model | str, ground_reactions: str | Path | None = None
                ) -> Motion:
    """The motion of a ``.mot``/``.sto`` on ``model``: ground reactions from
    ``ground_reactions`` (ExternalLoads columns, :func:`read_ground_reactions`) or else from the
    model's contact spheres (speeds from a spline of the coordinates)."""
    from staticdyn.io.storage import read_storage
    from staticdyn.model.builtin import load_model

    model = load_model(model)
    table = read_storage(path)
    coordinates = _coordinate_table(model, table, str(path))
    if ground_reactions is not None:
        loads = read_ground_reactions(ground_reactions, coordinates.index.to_numpy())
    else:
        loads = contact_loads(model, coordinates.to_numpy(),
                              _speeds(model, table, coordinates).to_numpy())
    return Motion(model, coordinates, loads, Path(path).name)


# ----------------------------------------------------------------------------------------------
def resample(motion: Motion, frames: int) -> Motion:
    """The motion at ``frames`` evenly spaced instants over its time range (coordinates and
    loads linearly interpolated)."""
    if frames < 2:
        raise ValueError(f"an animation needs at least 2 frames, not {frames}")
    time = motion.coordinates.index.to_numpy(dtype=float)
    if len(time) < 2:
        raise DataError("the motion has fewer than 2 instants: nothing to animate")
    instants = np.linspace(time[0], time[-1], frames)

    def at(values: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(instants, time, v) for v in values.T])

    coordinates = pd.DataFrame(at(motion.coordinates.to_numpy()),
                               columns=motion.coordinates.columns,
                               index=pd.Index(instants, name="time"))
    loads = {name: GroundReaction(at(load.force), at(load.point))
             for name, load in motion.loads.items()}
    return Motion(motion.model, coordinates, loads, motion.description)


def animate(motion: Motion, path: str | Path, *, frames: int = 60, fps: float = 15.0,
            views: Sequence[str] | None = None, title: str | None = None) -> Path:
    """A GIF of the motion: ``frames`` evenly spaced instants, one panel per view, the floor,
    the contact spheres and the ground reaction arrows, written atomically.

    Parameters
    ----------
    frames : images in the GIF.
    fps : images per second when played (the clock in the title gives the motion's time).
    views : panels (:data:`staticdyn.stick_figure.VIEWS`); None: sagittal, and frontal for a
        motion out of the sagittal plane.

    Returns
    -------
    The written path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    from staticdyn.atomic import atomic_path
    from staticdyn.stick_figure import (
        ARROW_PER_BODY_WEIGHT,
        VIEWS,
        _legend,
        default_views,
        draw_frame,
        motion_frames,
    )

    sampled = resample(motion, frames)
    model = motion.model
    drawn = motion_frames(model, sampled.coordinates, sampled.loads)
    views = default_views(drawn) if views is None else tuple(views)
    extents = []
    for view in views:
        horizontal, _ = VIEWS[view]
        points = [drawn.origins[..., horizontal].ravel()]
        points += [load.point[:, horizontal] for load in drawn.loads.values()]
        extents.append((min(p.min() for p in points) - 0.3, max(p.max() for p in points) + 0.3))
    scale = ARROW_PER_BODY_WEIGHT / drawn.body_weight  # the arrows' tips stay in the frame
    tips = [load.point[:, 1] + load.force[:, 1] * scale for load in drawn.loads.values()]
    top = max([float(drawn.origins[..., 1].max())] + [float(t.max()) for t in tips]) + 0.25
    widths = [high - low for low, high in extents]
    figure, axes = plt.subplots(1, len(views), figsize=(min(2.6 * sum(widths), 14) + 1, 4.2),
                                squeeze=False, gridspec_kw={"width_ratios": widths}, dpi=80)
    axes = axes[0]
    header = figure.suptitle("", fontsize=10)
    figure.subplots_adjust(bottom=0.16, top=0.84, left=0.08, right=0.98, wspace=0.15)

    for ax, view, (low, high) in zip(axes, views, extents, strict=True):
        ax.axhline(0.0, color="0.6", linewidth=1)
        ax.set_xlim(low, high)
        ax.set_ylim(-0.1, top)
        ax.set_aspect("equal")
        ax.set_title(view, fontsize=9)
        ax.set_xlabel("forward (m)" if view == "sagittal" else "right (m)", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].set_ylabel("height (m)", fontsize=8)
    figure.text(0.5, 0.01, _legend(model, drawn).rstrip("; "), ha="center", fontsize=7)
    # The axes, floor and caption are drawn once; each frame restores them and draws only its
    # figure and clock on top (matplotlib's blitting), then hands the image to Pillow.
    canvas = figure.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)
    images = []
    for k in range(drawn.n_frames):
        canvas.restore_region(background)
        header.set_text(f"{title or motion.description or model.name}\nt = "
                        f"{drawn.time[k]:.3f} s")
        artists = []
        for ax, view in zip(axes, views, strict=True):
            artists += draw_frame(ax, model, drawn, k, view=view)
        for artist in artists:
            artist.axes.draw_artist(artist)
        figure.draw_artist(header)
        images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())).convert("RGB"))
        for artist in artists:
            artist.remove()
    # one palette for the whole GIF, from a few frames side by side (quantizing each frame on
    # its own was most of the time)
    picks = images[:: max(1, len(images) // 6)]
    montage = Image.new("RGB", (picks[0].width * len(picks), picks[0].height))
    for i, image in enumerate(picks):
        montage.paste(image, (i * image.width, 0))
    palette = montage.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
    images = [image.quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    plt.close(figure)
    path = Path(path)
    with atomic_path(path) as temporary:
        images[0].save(temporary, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(round(1000.0 / fps)), loop=0)
    return path


def write_motion_figures(motion: Motion, directory: str | Path, *, frames: int = 60,
                         fps: float = 15.0, strip_frames: int = 8, title: str | None = None,
                         prefix: str = "") -> dict[str, Path]:
    """The strip (:data:`STRIP_FILE`) and the animation (:data:`ANIMATION_FILE`) of
    ``motion`` in ``directory``, names preceded by ``prefix``; returns name → path. Each file
    is written atomically; the animation is rendered before either is written, so an error
    leaves neither."""
    from staticdyn.atomic import atomic_path
    from staticdyn.stick_figure import stick_figure_strip

    directory = Path(directory)
    title = title or motion.description or motion.model.name
    gif_path = directory / f"{prefix}{ANIMATION_FILE}"
    strip_path = directory / f"{prefix}{STRIP_FILE}"
    with atomic_path(gif_path) as temporary_gif:
        animate(motion, temporary_gif, frames=frames, fps=fps, title=title)
        stick_figure_strip(motion.model, motion.coordinates, strip_path, frames=strip_frames,
                           views=None, title=title, loads=motion.loads)
    return {f"{prefix}{STRIP_FILE}": strip_path, f"{prefix}{ANIMATION_FILE}": gif_path}
