"""Final check of a plan's body poses against the obstacles' true shapes (python-fcl).

The search keeps the body box off the obstacles through their disc covers
(:func:`rover_kinoplan.physics.obstacle_contact.body_clearance`, the ``collision`` constraint): a
cover contains its footprint, but the test is an approximation all the same — it places the
box footprint by yaw alone (a rolled or pitched box reaches up to ``hz·|sin(tilt)|`` farther
out), it trusts the cover it is given, and a change of the cover code or of the compiled
test could break it unnoticed.  Before the planner answers SUCCESS, this
module re-checks every row of the final trajectory with fcl against the obstacles as solids
(cylinders, boxes, convex prisms; :class:`~rover_kinoplan.terrain.collision.ObstacleWorld`).
Only obstacles: terrain clearance is the physics' job (its sphere model is the terrain).

Body box of a row (the same as the physics', :mod:`rover_kinoplan.physics.model`): centred at
the row's (x, y, z) — the body reference point C_A is the box centre — rotated by
R = Rz(yaw)·Ry(pitch)·Rx(roll) (the ZYX angles the rollout log writes,
:func:`rover_kinoplan.physics.rigid.euler_zyx`), half extents ``P_BOX_HX/HY/HZ`` =
body length, width, height / 2.

A *penetration* is an fcl contact deeper than :data:`PENETRATION_TOLERANCE` (1 mm): the
search's own constraint accepts any clearance ≥ 0, so a box that merely touches an obstacle
(depth 0 up to solver rounding, ~1e-6 m for fcl's GJK/EPA) is no failure, while 1 mm is far
below every other length the planner resolves (up to 5 mm of travel per control tick at the
default V_max of 0.5 m/s, centimetres of cover slack).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rover_kinoplan.physics.layout import P_BOX_HX, P_BOX_HY, P_BOX_HZ

#: depth [m] up to which a body/obstacle contact counts as touching, not penetrating
PENETRATION_TOLERANCE = 1e-3


@dataclass(frozen=True)
class BodyPenetration:
    """The first trajectory row whose body box penetrates an obstacle.

    :param row: row index in the trajectory
    :param t: the row's time [s] (trajectory column ``t``)
    :param x: body centre x [m]
    :param y: body centre y [m]
    :param obstacle: index into ``terrain.obstacles``
    :param shape: that obstacle's shape (``cylinder``, ``box``, ``polygon``)
    :param depth: penetration depth reported by fcl [m] (> the tolerance)
    """

    row: int
    t: float
    x: float
    y: float
    obstacle: int
    shape: str
    depth: float

    @property
    def message(self) -> str:
        """One line for the planner's answer."""
        return (f'final body check (fcl): the body box penetrates obstacles[{self.obstacle}] '
                f'({self.shape}) by {1000.0 * self.depth:.1f} mm at t = {self.t:.2f} s '
                f'(x {self.x:.2f}, y {self.y:.2f}); the disc-cover search missed it')


def body_rotations(traj: np.ndarray) -> np.ndarray:
    """Body rotation matrices of trajectory rows from their ZYX angles.

    :param traj: (n, 15) rows in ``TRAJECTORY_COLUMNS`` order (yaw, roll, pitch: columns 4-6)
    :return: (n, 3, 3) rotations, body frame -> world
    """
    traj = np.asarray(traj, dtype=np.float64).reshape(-1, 15)
    cy, sy = np.cos(traj[:, 4]), np.sin(traj[:, 4])
    cr, sr = np.cos(traj[:, 5]), np.sin(traj[:, 5])
    cp, sp = np.cos(traj[:, 6]), np.sin(traj[:, 6])
    R = np.empty((len(traj), 3, 3))
    R[:, 0, 0] = cy * cp
    R[:, 0, 1] = cy * sp * sr - sy * cr
    R[:, 0, 2] = cy * sp * cr + sy * sr
    R[:, 1, 0] = sy * cp
    R[:, 1, 1] = sy * sp * sr + cy * cr
    R[:, 1, 2] = sy * sp * cr - cy * sr
    R[:, 2, 0] = -sp
    R[:, 2, 1] = cp * sr
    R[:, 2, 2] = cp * cr
    return R


def body_half_extents(model) -> np.ndarray:
    """Half extents (3,) [m] of the body box of a :class:`~rover_kinoplan.physics.RoverModel`."""
    return np.array([model.P[P_BOX_HX], model.P[P_BOX_HY], model.P[P_BOX_HZ]])


def check_trajectory(terrain, model, traj: np.ndarray, *,
                     tolerance: float = PENETRATION_TOLERANCE) -> BodyPenetration | None:
    """First row of a trajectory whose body box penetrates an obstacle's true shape.

    A terrain without obstacles returns None at once and never builds an fcl object; on
    others ``terrain.obstacle_world`` is built on first use.

    :param terrain: the terrain planned on
    :param model: the rover model planned with (its body box)
    :param traj: (n, 15) trajectory, ``TRAJECTORY_COLUMNS`` order
    :param tolerance: depth [m] a contact may reach and still count as touching
    :return: the first penetrating row (its deepest obstacle), or None when every row clears
    """
    if not terrain.obstacles or not len(traj):
        return None
    traj = np.asarray(traj, dtype=np.float64).reshape(-1, 15)
    hit = terrain.obstacle_world.first_penetration(traj[:, 1:4], body_rotations(traj),
                                                   body_half_extents(model), tolerance)
    if hit is None:
        return None
    row, ob, depth = hit
    return BodyPenetration(row, float(traj[row, 0]), float(traj[row, 1]), float(traj[row, 2]),
                           ob, terrain.obstacles[ob].shape, depth)
