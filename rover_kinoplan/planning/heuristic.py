"""Cost-to-go of the high-level search: Reeds–Shepp, with a price on getting there backwards.

The A* over sub-goals (:mod:`.high_level`) ranks a sub-goal q by g + arc + w·h(q) with the
weight w = ``planner.heuristic_weight`` (3). With h the plain Reeds–Shepp length (paper
§4.1), a pose just past the goal and facing the goal's heading looks almost there: a short
backward S reaches the goal, while the search itself charges ``planner.reversal_penalty``
(4.8 m) for the cusp it takes. So once the goal attempts from in front failed, the search
ran past the goal and backed into it (fig6_large_slippery 27.9 m, overshooting to x ≈ 19 m
for a goal at x = 17 m), and a plan that had started to reverse kept doing so
(low_friction-02 of the suite: two needless reversals, 18.3 m for a 10 m task).

Here a route that drives backward anywhere is charged c = ``planner.heuristic_reversal_cost``
on top of its length:

    h(q) = min(D(q, q_g), RS(q, q_g) + c)

with D the shortest forward-only (Dubins) length and RS the Reeds–Shepp one, both at ρ_min.
RS ≤ D always, so RS ≤ h ≤ RS + c: c = 0 gives the plain Reeds–Shepp heuristic, and no
pose's estimate exceeds its Reeds–Shepp length by more than c (a pose the rover must
back out of is not priced out of the search). Why c is 1.8 m and not the search's own
4.8 m: measured in BENCHMARKS.md "Cost-to-go with a reversal price" (1.2 m keeps
low_friction-02's two reversals; 2.1 m and more make side_slope process 3–6× the sub-goals
for a different plan; 0.6 m mends fig6 and keeps fig7's earlier plan, which runs farther from
a μ = 0 patch and verifies better, but keeps low_friction-02's reversals).
"""

from __future__ import annotations

import math

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.planning.ompl_adapter import CurveSpace


class CostToGo:
    """h(q, q_g) = min(Dubins, Reeds–Shepp + c) at one turning radius (not thread-safe).

    :param rho: minimum turning radius ρ_min [m], > 0
    :param reversal_cost: c, the price of a route that drives backward [m], ≥ 0 (0: the
        Reeds–Shepp length alone, and no Dubins length is computed)
    :raises KinoplanError: on a negative or non-finite ``reversal_cost`` (and on a bad radius,
        from :class:`.ompl_adapter.CurveSpace`)
    """

    def __init__(self, rho: float, reversal_cost: float):
        if not (math.isfinite(reversal_cost) and reversal_cost >= 0.0):
            raise KinoplanError(f'heuristic reversal cost must be finite and >= 0, got '
                                f'{reversal_cost!r}')
        # own spaces, not the shared ``curve_space`` ones: a CurveSpace keeps scratch OMPL
        # states, and this object must not depend on who else uses a shared one (it lives
        # for one search and is called from the search's thread only)
        self.reeds_shepp = CurveSpace(rho, 'reeds_shepp')
        self.dubins = CurveSpace(rho, 'dubins') if reversal_cost > 0.0 else None
        self.reversal_cost = float(reversal_cost)

    def __call__(self, q, goal) -> float:
        """Estimated cost from q to the goal [m].

        :param q: pose (x [m], y [m], θ [rad])
        :param goal: goal pose (x, y, θ)
        :return: min(D(q, goal), RS(q, goal) + c) [m]
        """
        rs = self.reeds_shepp.length(q, goal)
        if self.dubins is None:
            return rs
        return min(self.dubins.length(q, goal), rs + self.reversal_cost)
