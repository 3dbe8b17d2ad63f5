"""Reusable drawing of terrains and poses (used by ``show`` and the planner's ``plan.png``).

Conventions follow the paper's figures: hill-shaded relief, slippery regions dark, obstacles
filled with their disc covers outlined.  All functions draw into a given matplotlib ``Axes``
in world coordinates [m] (x right, y up, equal aspect).
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colors
from matplotlib.collections import PatchCollection
from matplotlib.patches import Circle, Patch, Polygon, Rectangle
from matplotlib.transforms import Affine2D

SLIPPERY_RGBA = (0.05, 0.05, 0.10, 0.90)   # dark, as the paper draws slippery areas
DEFORMABLE_RGBA = (0.90, 0.62, 0.15, 0.45)  # sand/mud tint
OTHER_RGBA = (0.20, 0.45, 0.85, 0.30)      # any other declared class
BLOCKED_RGBA = (0.55, 0.0, 0.0, 0.55)      # traversability mask / unknown heights
OBSTACLE_FACE = (0.35, 0.35, 0.38)
COVER_EDGE = (0.85, 0.10, 0.10)


def _extent(grid) -> tuple[float, float, float, float]:
    """Image extent with each sample at the centre of its pixel [m]."""
    xmin, xmax, ymin, ymax = grid.extent
    h = 0.5 * grid.resolution
    return (xmin - h, xmax + h, ymin - h, ymax + h)


def hillshade_rgb(elevation: np.ndarray, resolution: float) -> np.ndarray:
    """Hill-shaded colour image of a height grid (row 0 = min y), array (ny, nx, 3) in [0, 1]."""
    from matplotlib import colormaps
    from matplotlib.colors import LightSource

    z = np.asarray(elevation, dtype=np.float64)
    known = np.isfinite(z)
    zf = np.where(known, z, np.nanmin(z) if known.any() else 0.0)
    ls = LightSource(azdeg=315, altdeg=40)
    lo, hi = float(zf.min()), float(zf.max())
    norm = colors.Normalize(lo, hi if hi > lo else lo + 1.0)
    # flipud: LightSource assumes image rows top-down, our row 0 is the bottom (min y)
    # a light colormap (the upper part of 'terrain': greens -> browns -> white), so that only
    # slippery regions are drawn dark, as in the paper's figures
    light = colors.ListedColormap(colormaps['terrain'](np.linspace(0.3, 0.95, 256)))
    rgb = ls.shade(np.flipud(zf), cmap=light, norm=norm, blend_mode='soft',
                   vert_exag=1.0, dx=resolution, dy=resolution)[..., :3]
    rgb = np.flipud(rgb)
    rgb[~known] = 0.5
    return rgb


def region_overlay(terrain) -> np.ndarray:
    """RGBA overlay (ny, nx, 4): slippery dark, deformable tinted, other classes light blue."""
    rg = terrain.regions
    out = np.zeros(rg.labels.shape + (4,))
    for label, cls in rg.classes.items():
        if label == 0:
            continue
        mask = rg.labels == label
        if cls.slippery:
            out[mask] = SLIPPERY_RGBA
        elif cls.deformable is not None:
            out[mask] = DEFORMABLE_RGBA
        else:
            out[mask] = OTHER_RGBA
    out[terrain.blocked] = BLOCKED_RGBA
    return out


def draw_terrain(ax, terrain, *, shade: bool = True, regions: bool = True,
                 obstacles: bool = True, covers: bool = True, contours: float | None = 0.25,
                 legend: bool = True):
    """Draw a terrain into ``ax``.

    :param ax: matplotlib Axes
    :param terrain: :class:`~rover_kinoplan.terrain.Terrain`
    :param shade: hill-shaded relief
    :param regions: overlay of region classes (slippery dark, deformable tinted)
    :param obstacles: filled obstacle footprints
    :param covers: outlines of the finest disc-cover level of each obstacle
    :param contours: contour interval [m], or None for no contour lines
    :param legend: add a legend of the region kinds present
    :return: the Axes
    """
    g = terrain.grid
    ext = _extent(g)
    if shade:
        ax.imshow(hillshade_rgb(g.elevation, g.resolution), origin='lower', extent=ext,
                  interpolation='bilinear', zorder=0)
    if contours and np.isfinite(g.elevation).any():
        zmin, zmax = np.nanmin(g.elevation), np.nanmax(g.elevation)
        if zmax - zmin > contours:
            xs = g.origin[0] + np.arange(g.shape[1]) * g.resolution
            ys = g.origin[1] + np.arange(g.shape[0]) * g.resolution
            levels = contours * np.arange(math.ceil(zmin / contours),
                                          math.floor(zmax / contours) + 1)
            ax.contour(xs, ys, g.elevation, levels=levels, colors='k', linewidths=0.3,
                       alpha=0.35, zorder=1)
    handles = []
    if regions:
        ax.imshow(region_overlay(terrain), origin='lower', extent=ext, interpolation='nearest',
                  zorder=2)
        for label, cls in terrain.regions.classes.items():
            if label == 0 or not (terrain.regions.labels == label).any():
                continue
            rgba = SLIPPERY_RGBA if cls.slippery else (DEFORMABLE_RGBA if cls.deformable
                                                       else OTHER_RGBA)
            kind = ', deformable' if cls.deformable else ''
            handles.append(Patch(color=rgba, label=f'{cls.name} (mu={cls.mu_static:g}{kind})'))
    if obstacles and terrain.obstacles:
        polys = [Polygon(ob.footprint, closed=True) for ob in terrain.obstacles]
        ax.add_collection(PatchCollection(polys, facecolor=OBSTACLE_FACE, edgecolor='k',
                                          linewidth=0.8, zorder=3))
        handles.append(Patch(color=OBSTACLE_FACE, label='obstacle'))
    if covers and terrain.obstacles:
        discs = [Circle(tuple(c), r) for ob in terrain.obstacles
                 for c, r in zip(*ob.cover.finest)]
        ax.add_collection(PatchCollection(discs, facecolor='none', edgecolor=COVER_EDGE,
                                          linewidth=0.4, alpha=0.8, zorder=4))
        handles.append(Patch(facecolor='none', edgecolor=COVER_EDGE, label='disc cover'))
    ax.set_xlim(ext[0], ext[1])
    ax.set_ylim(ext[2], ext[3])
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    if legend and handles:
        ax.legend(handles=handles, loc='upper right', fontsize=7, framealpha=0.8)
    return ax


def draw_pose(ax, pose, *, color: str = 'white', label: str | None = None,
              length: float = 1.6, width: float = 0.92, arrow: float = 1.2, zorder: int = 6):
    """Draw a planar pose as a rover outline and a heading arrow.

    :param ax: matplotlib Axes
    :param pose: object with ``x``, ``y``, ``theta`` (e.g. :class:`~rover_kinoplan.types.Pose2D`)
    :param color: colour of the outline and arrow
    :param label: text written next to the pose, or None
    :param length: outline length along the heading [m] (0 for none; default: the default
        rover over its wheels, 1.2 m axle span + 2 x 0.2 m wheel radius)
    :param width: outline width [m]
    :param arrow: arrow length [m]
    :param zorder: matplotlib drawing order
    """
    x, y, th = float(pose.x), float(pose.y), float(pose.theta)
    if length > 0:
        rect = Rectangle((-0.5 * length, -0.5 * width), length, width, fill=False,
                         edgecolor=color, linewidth=1.3, zorder=zorder,
                         transform=Affine2D().rotate(th).translate(x, y) + ax.transData)
        ax.add_patch(rect)
    ax.annotate('', xy=(x + arrow * math.cos(th), y + arrow * math.sin(th)), xytext=(x, y),
                arrowprops=dict(arrowstyle='-|>', color=color, lw=1.8, mutation_scale=14),
                zorder=zorder + 1)
    ax.plot([x], [y], 'o', color=color, markersize=4, markeredgecolor='k', zorder=zorder + 1)
    if label:
        ax.annotate(label, (x, y), xytext=(6, -12), textcoords='offset points', color=color,
                    fontsize=9, fontweight='bold', zorder=zorder + 1,
                    bbox=dict(boxstyle='round,pad=0.15', fc=(0, 0, 0, 0.35), ec='none'))


def terrain_figure(scenario, *, covers: bool = True, title: str | None = None):
    """A complete figure of a scenario: terrain, regions, obstacles, start and goal.

    :param scenario: :class:`~rover_kinoplan.scenario.Scenario`
    :param covers: outline the finest disc cover of every obstacle
    :param title: figure title (default: name and sphere-fit error)
    :return: the matplotlib Figure
    """
    from matplotlib.figure import Figure

    t = scenario.terrain
    fig = Figure(figsize=(7.0, 7.0), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    draw_terrain(ax, t, covers=covers)
    draw_pose(ax, scenario.start, color='white', label='start')
    draw_pose(ax, scenario.goal, color='yellow', label='goal')
    if title is None:
        title = (f'{scenario.name}: sphere fit max gap {t.spheres.max_gap_m * 100:.2f} cm '
                 f'(r = {t.spheres.radius:g} m)')
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
