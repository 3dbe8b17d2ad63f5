"""Terrain and workspace model (paper §2.1, docs/DESIGN.md §3).

:func:`build_terrain` turns an elevation grid, region labels/classes, obstacle specifications
and an optional traversability mask into an immutable :class:`Terrain`: bilinear
:class:`ElevationGrid`, :class:`RegionTable` (friction and soil per sample), tangent-sphere
:class:`SphereModel` with measured fidelity, :class:`Obstacle` s with hierarchical
:class:`DiscCover` s, an occupancy grid and (lazily) the fcl obstacle and collision worlds.
"""

from rover_kinoplan.terrain.grid import (ElevationGrid, load_elevation, load_image,
                                         load_labels, load_npy)
from rover_kinoplan.terrain.model import Terrain, build_terrain
from rover_kinoplan.terrain.obstacles import DiscCover, Obstacle, disc_cover, footprint_of
from rover_kinoplan.terrain.regions import Deformable, RegionClass, RegionTable
from rover_kinoplan.terrain.spheres import SphereModel, build_spheres, envelope_gap

__all__ = ['ElevationGrid', 'load_elevation', 'load_image', 'load_labels', 'load_npy',
           'Terrain', 'build_terrain', 'DiscCover', 'Obstacle', 'disc_cover', 'footprint_of',
           'Deformable', 'RegionClass', 'RegionTable',
           'SphereModel', 'build_spheres', 'envelope_gap']
