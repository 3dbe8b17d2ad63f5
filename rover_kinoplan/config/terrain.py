"""Terrain-model parameters (docs/DESIGN.md §3): sphere model, default friction, size limits."""

from __future__ import annotations

from dataclasses import dataclass

from rover_kinoplan.config.schema import param


@dataclass(frozen=True)
class TerrainConfig:
    """How an elevation grid is turned into the sphere model, and the default friction."""

    sphere_radius: float = param(0.25, 'm', 'radius of the terrain spheres (one per sample, '
                                 'tangent below the surface)', lo=0.01, hi=5.0)
    gap_oversample: int = param(4, '-', 'fine samples per grid interval when measuring the '
                                'sphere-envelope gap', lo=1, hi=16)
    mu_static: float = param(0.8, '-', 'static friction of cells outside any region class',
                             lo=0.0, hi=3.0)
    mu_kinetic: float = param(0.6, '-', 'kinetic friction of cells outside any region class',
                              lo=0.0, hi=3.0)
    max_cells: int = param(4_000_000, '-', 'largest accepted grid (rows x columns)', lo=1,
                           hi=100_000_000)
    disc_levels: int = param(4, '-', 'levels of the hierarchical obstacle disc cover (level l '
                             '>= 1 has up to 4^l discs)', lo=1, hi=8)
    cylinder_segments: int = param(32, '-', 'sides of the polygon footprint of a cylinder',
                                   lo=6, hi=512)
