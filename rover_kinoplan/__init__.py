"""rover_kinoplan: kinodynamic motion planning for all-terrain wheeled rovers.

A two-level planner (Cherif, ICRA 1999) that simulates the rover's physics on uneven,
slippery and deformable terrain while it searches.  Layers (docs/DESIGN.md §2), nothing importing
upwards: :mod:`rover_kinoplan.config` / :mod:`rover_kinoplan.types` -> ``terrain`` ->
``physics`` -> ``planning`` -> ``ros``.
"""

__version__ = '0.1.0'

from rover_kinoplan.numba_cache import configure as _configure_numba_cache

# before any subpackage defines a kernel (see rover_kinoplan.numba_cache)
_configure_numba_cache()
