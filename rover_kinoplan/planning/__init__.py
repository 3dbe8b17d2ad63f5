"""Two-level kinodynamic planner (paper §3–§4, docs/DESIGN.md §5).

:class:`Planner` is the facade (layer 3 of docs/ARCHITECTURE.md), planning within a
:class:`Budget`; :mod:`.high_level` holds the A* over sub-goals (:mod:`.lookahead` its
look-ahead worker threads, :mod:`.progress` its deadline, cancel and progress reports),
:mod:`.low_level` and :mod:`.motion` the local 5D cell search with its compiled
CellExpansion, :mod:`.control` the controller math, :mod:`.csc` the CSC path lengths,
:mod:`.ompl_adapter` the only OMPL user (Reeds–Shepp, Dubins), :mod:`.freespace` the inflated
occupancy, :mod:`.body_check` the final fcl check of a plan's body poses.  Result files are
:mod:`rover_kinoplan.results`, replays :mod:`rover_kinoplan.replay`.
"""

from rover_kinoplan.planning.budget import Budget
from rover_kinoplan.planning.planner import Planner

__all__ = ['Budget', 'Planner']
