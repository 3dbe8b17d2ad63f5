"""Pictures: terrain, regions, obstacles and poses (matplotlib, headless-safe).

:func:`draw_terrain` and :func:`draw_pose` draw into a given Axes so that ``show`` and the
planner's ``plan.png`` share one look; :func:`terrain_figure` makes a complete scenario figure.
"""

from rover_kinoplan.plotting.terrain import (draw_pose, draw_terrain, hillshade_rgb,
                                             region_overlay, terrain_figure)

__all__ = ['draw_terrain', 'draw_pose', 'hillshade_rgb', 'region_overlay', 'terrain_figure']
