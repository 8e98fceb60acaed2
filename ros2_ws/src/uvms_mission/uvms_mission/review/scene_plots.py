"""Pictures of the scene: paths, the scene at several instants, and the animation of the run (GIF)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from PIL import Image

from uvms_core.scene_builder import BuiltScene
from uvms_core.scene_geometry import SceneGeometry, scenario_obstacles, scene_geometry, task_chain
from uvms_mission.review.data import Run
from uvms_mission.review.figures import FIGURE_DPI, ROW_LEGEND_WIDTH, save_figure, set_margins
from uvms_mission.review.kinematics import Kinematics, matched_rows, scene_columns, set_row
from uvms_ros.topics import TASK_REFERENCE

SCENE_SNAPSHOTS = 6
SCENE_START_COLOUR, SCENE_END_COLOUR = "tab:cyan", "0.2"   # the scene under the paths: start wide, end thin on it
ANIMATION_FRAMES = 60
ANIMATION_FPS = 10
ANIMATION_DPI = 80
ANIMATION_WIDTH = 8.0         # inches (640 pixels at ANIMATION_DPI)


def desired_task_path(run: Run, kinematics: Kinematics, rows: Sequence[int]) -> np.ndarray | None:
    """(len(rows), 3) position of the task frame (end of the task chain) with the task chain at q_d (m).

    NaN where the task reference lacks the instant; None without a task chain or task reference.
    """
    built, desired = run.built, run.series.get(TASK_REFERENCE)
    name = task_chain(built) if built is not None else None
    if name is None or desired is None:
        return None
    scene_cols, series_cols = scene_columns(built, desired.names)
    matched = matched_rows(kinematics.times[list(rows)], desired.stamps)
    out = np.full((len(rows), 3), np.nan)
    start = built.scene.positions.copy()
    try:
        for k, (row, source) in enumerate(zip(rows, matched)):
            if source < 0:
                continue
            q = kinematics.positions[row].copy()
            set_row(q, scene_cols, desired.positions[source, series_cols])
            built.scene.set_positions(q)
            out[k] = built.scene.end_pose(name)[:3, 3]
    finally:
        built.scene.set_positions(start)
    return out


def plot_trajectories(run: Run, kinematics: Kinematics | None, path: Path) -> Path | None:
    """Vehicle, end-effector and desired task-frame paths (plane, or a 3D view for spatial scenes)."""
    if kinematics is None or run.built is None:
        return None
    built = run.built
    spatial = built.scenario.spec.screw_system == "spatial"
    rows = _subsample(kinematics.times.size, 400)
    geometry = [scene_geometry(built, q) for q in kinematics.positions[rows]]
    figure = plt.figure(figsize=(8 + ROW_LEGEND_WIDTH, 7))
    ax = figure.add_subplot(projection="3d" if spatial else None)
    dims = 3 if spatial else 2
    _draw_scene(ax, geometry[0], dims, 0.5, SCENE_START_COLOUR, label="scene at start (wide, light)", width=4.0)
    _draw_scene(ax, geometry[-1], dims, 0.9, SCENE_END_COLOUR, label="scene at end (thin, dark)", width=1.0)
    colours = iter(plt.get_cmap("tab10")(np.arange(10)))
    for name, poses in kinematics.vehicles.items():
        colour = next(colours, None)
        ax.plot(*poses[rows, :3, 3].T[:dims], lw=2.5, color=colour, label=f"vehicle {name} reference point")
        ax.plot(*poses[rows[-1], :3, 3, None][:dims], "o", color=colour, ms=6)
    arms = [c.name for c in built.scenario.chains if built.scene.chain(c.name).role.value == "arm"]
    for k, arm in enumerate(arms):
        ends = np.array([g.arms[k].points[-1] for g in geometry])
        ax.plot(*ends.T[:dims], lw=1.4, color=next(colours, None), label=f"end effector of {arm}")
    wanted = desired_task_path(run, kinematics, rows)
    if wanted is not None:
        task = task_chain(built)
        label = "task frame, desired q_d" if task in kinematics.closing else "object, desired q_d (imposed)"
        ax.plot(*wanted.T[:dims], ":", color="k", lw=1.5, label=label)
    _draw_obstacles(ax, built, dims)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if spatial:
        ax.set_zlabel("z [m]")
    else:
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    ax.set_title(f"paths over {kinematics.times[0]:.1f}–{kinematics.times[-1]:.1f} s (dot: vehicle at the end)",
                 fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    set_margins(figure, top=0.4, right=ROW_LEGEND_WIDTH + 0.3)
    return save_figure(figure, path)


def _subsample(count: int, wanted: int) -> list[int]:
    """At most ``wanted`` evenly spread row indices of ``count`` rows, first and last included."""
    if count <= wanted:
        return list(range(count))
    return sorted(set(np.linspace(0, count - 1, wanted).round().astype(int).tolist()))


def _draw_scene(ax: Axes, geometry: SceneGeometry, dims: int, alpha: float, colour: Any = None,
                label: str | None = None, width: float = 1.5) -> list[Any]:
    """Draw one configuration with lines ``width`` points wide; returns the artists (for animation).

    Vehicles are outlines, arms lines with joint dots, the object (task frame) a square with its grasps;
    by default each kind in its own colour, with ``colour`` everything in that colour.
    """
    artists = []
    vehicle, arm_colour, grasp_colour = ("tab:blue", "tab:orange", "tab:green") if colour is None else (colour,) * 3
    for vehicle_box in geometry.vehicles:
        artists += ax.plot(*vehicle_box.outline().T[:dims], color=vehicle, lw=width, alpha=alpha)
    for arm in geometry.arms:
        artists += ax.plot(*arm.points.T[:dims], "-o", color=arm_colour, lw=width + 0.5, ms=2 + width, alpha=alpha)
    task = geometry.task_position
    if task is not None:
        artists += ax.plot(*task[:dims, None], "s", color=grasp_colour, ms=4 + width, alpha=alpha)
        for grasp in geometry.grasps:
            segment = np.array([task, grasp])
            artists += ax.plot(*segment.T[:dims], color=grasp_colour, lw=width, alpha=alpha)
    if label and artists:
        artists[0].set_label(label)
    return artists


def _draw_obstacles(ax: Axes, built: BuiltScene, dims: int) -> None:
    for obstacle in scenario_obstacles(built):
        centre = obstacle.centre
        angle = np.linspace(0, 2 * np.pi, 60)
        ring = centre + obstacle.safe_distance * np.stack([np.cos(angle), np.sin(angle), 0 * angle], axis=1)
        ax.plot(*centre[:dims, None], "x", color="tab:red")
        ax.plot(*ring.T[:dims], ":", color="tab:red", lw=1)


def _scene_bounds(run: Run, geometry: list[SceneGeometry]) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) corners (m) of a box holding every configuration of ``geometry`` and every obstacle."""
    assert run.built is not None
    parts = [np.concatenate([a.points for a in g.arms] + [v.outline() for v in g.vehicles] +
                            [np.reshape(g.grasps, (-1, 3))] +
                            [np.reshape(g.task_position if g.task_position is not None else [], (-1, 3))])
             for g in geometry]
    for obstacle in scenario_obstacles(run.built):
        parts.append(np.array([obstacle.centre - obstacle.safe_distance, obstacle.centre + obstacle.safe_distance]))
    points = np.concatenate(parts)
    return points.min(axis=0) - 0.5, points.max(axis=0) + 0.5


def _scene_axes(figure: Figure, run: Run, low: np.ndarray, high: np.ndarray,
                position: tuple[int, int, int] = (1, 1, 1)) -> Axes:
    """Axes of ``figure`` at subplot (rows, columns, index) ``position`` spanning [low, high] with equal
    scales, obstacles drawn."""
    assert run.built is not None
    spatial = run.built.scenario.spec.screw_system == "spatial"
    ax = figure.add_subplot(*position, projection="3d" if spatial else None)
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if spatial:
        ax.set_zlim(low[2], high[2])
        ax.set_zlabel("z [m]")
        ax.set_box_aspect(high - low)   # equal scales on the three axes
    else:
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    _draw_obstacles(ax, run.built, 3 if spatial else 2)
    return ax


def _panel_height(run: Run, low: np.ndarray, high: np.ndarray, width: float) -> float:
    """Height (inches) of a scene panel ``width`` inches wide: the plane's aspect, within bounds."""
    assert run.built is not None
    if run.built.scenario.spec.screw_system == "spatial":
        return width * 0.8
    ratio = (high[1] - low[1]) / (high[0] - low[0])
    return min(max(width * ratio, 0.35 * width), 1.2 * width)


SCENE_COLUMNS = 3             # panels per row of the scene picture


def plot_scene(run: Run, kinematics: Kinematics | None, path: Path, count: int = SCENE_SNAPSHOTS) -> Path | None:
    """The scene at ``count`` evenly spread instants, one panel per instant on common axes.

    Separate panels keep every instant visible: on one axes the last configuration hides the first
    wherever the run returns to where it started.
    """
    if run.built is None or kinematics is None:
        return None
    rows = _subsample(kinematics.times.size, count)
    geometry = [scene_geometry(run.built, q) for q in kinematics.positions[rows]]
    low, high = _scene_bounds(run, geometry)
    columns = min(SCENE_COLUMNS, len(rows))
    grid_rows = -(-len(rows) // columns)
    panel_width = 4.2
    panel_height = _panel_height(run, low, high, panel_width)
    figure = plt.figure(figsize=(panel_width * columns, panel_height * grid_rows + 1.0), dpi=FIGURE_DPI)
    dims = 3 if run.built.scenario.spec.screw_system == "spatial" else 2
    for k, (row, g) in enumerate(zip(rows, geometry)):
        ax = _scene_axes(figure, run, low, high, (grid_rows, columns, k + 1))
        _draw_scene(ax, g, dims, 0.9)
        ax.set_title(f"t = {kinematics.times[row]:.1f} s", fontsize=10)
    figure.suptitle("scene at several instants: vehicle outlines (blue), arms with joints (orange), "
                    "square: task frame / object (green lines to it: grasps)", fontsize=10)
    set_margins(figure, top=0.6, left=0.7)
    figure.subplots_adjust(hspace=0.45)   # room for each panel's instant above it
    return save_figure(figure, path)


def animate(run: Run, kinematics: Kinematics | None, path: Path, frames: int = ANIMATION_FRAMES) -> Path | None:
    """A GIF of the whole run: ``frames`` subsampled instants at ANIMATION_FPS.

    The axes are drawn once; each frame blits the scene onto that background (Pillow writes the GIF).
    """
    if run.built is None or kinematics is None:
        return None
    rows = _subsample(kinematics.times.size, frames)
    geometry = [scene_geometry(run.built, q) for q in kinematics.positions[rows]]
    low, high = _scene_bounds(run, geometry)
    figure = plt.figure(figsize=(ANIMATION_WIDTH, _panel_height(run, low, high, ANIMATION_WIDTH) + 0.4),
                        dpi=ANIMATION_DPI)
    ax = _scene_axes(figure, run, low, high)
    dims = 3 if run.built.scenario.spec.screw_system == "spatial" else 2
    set_margins(figure, top=0.4, bottom=0.5, left=0.7)
    clock = figure.text(0.5, 1 - 0.25 / figure.get_size_inches()[1], "", ha="center", va="center")
    canvas = figure.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)
    images: list[Image.Image] = []
    palette: Image.Image | None = None   # the first frame's colours, shared by every frame
    for row, g in zip(rows, geometry):
        canvas.restore_region(background)
        artists = _draw_scene(ax, g, dims, 1.0)
        clock.set_text(f"sim time {kinematics.times[row]:.2f} s")
        for artist in artists + [clock]:
            ax.draw_artist(artist)
        width, height = canvas.get_width_height()
        frame = Image.frombuffer("RGBA", (width, height), bytes(canvas.buffer_rgba()), "raw", "RGBA", 0, 1)
        frame = frame.convert("RGB")
        palette = palette or frame.quantize(colors=64, method=Image.Quantize.FASTOCTREE)
        images.append(frame.quantize(palette=palette, dither=Image.Dither.NONE))
        for artist in artists:
            artist.remove()
    plt.close(figure)
    images[0].save(path, save_all=True, append_images=images[1:], duration=1000 // ANIMATION_FPS, loop=0)
    return path
