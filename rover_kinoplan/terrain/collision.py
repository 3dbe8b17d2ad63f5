"""3-D collision world of the terrain (docs/DESIGN.md §3); the only python-fcl importer.

Obstacles become fcl shapes standing on the terrain (cylinders, boxes, and convex prisms — a
non-convex polygon prism is split into triangular prisms by ear clipping).  Two users:

- :class:`ObstacleWorld` (the obstacles alone, ``Terrain.obstacle_world``): the planner's final
  check of a plan's body poses against the obstacles' true shapes
  (:mod:`rover_kinoplan.planning.body_check`), many boxes at once through
  :meth:`ObstacleWorld.first_penetration`.
- :class:`CollisionWorld` (``Terrain.collision``): the obstacles plus the terrain sphere model
  ST, one fcl sphere per known sample in a dynamic AABB tree built on first use; the tests'
  independent distance oracle for the compiled body clearance.

Queries take an oriented box (a non-wheel rover part) and return its signed distance: positive
clearance, or minus the deepest penetration reported by fcl's contacts.
"""

from __future__ import annotations

import threading

import fcl
import numpy as np

from rover_kinoplan.terrain.obstacles import Obstacle, polygon_area
from rover_kinoplan.terrain.spheres import SphereModel

_MAX_CONTACTS = 10_000


def _is_convex(poly: np.ndarray) -> bool:
    d = np.roll(poly, -1, axis=0) - poly
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool((cross >= -1e-12).all())


def ear_clip(poly: np.ndarray) -> list[np.ndarray]:
    """Split a simple counter-clockwise polygon into triangles.

    :param poly: (k, 2) ccw vertices [m]
    :return: list of (3, 2) ccw triangles
    """
    idx = list(range(len(poly)))
    tris = []
    while len(idx) > 3:
        for n in range(len(idx)):
            a, b, c = idx[n - 1], idx[n], idx[(n + 1) % len(idx)]
            pa, pb, pc = poly[a], poly[b], poly[c]
            if (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]) <= 1e-12:
                continue   # reflex or flat corner: not an ear
            others = [poly[k] for k in idx if k not in (a, b, c)]
            if any(_in_triangle(p, pa, pb, pc) for p in others):
                continue
            tris.append(np.array([pa, pb, pc]))
            del idx[n]
            break
        else:   # numerically degenerate remainder: fan it (still inside the footprint hull)
            break
    tris.extend(np.array([poly[idx[0]], poly[idx[k]], poly[idx[k + 1]]])
                for k in range(1, len(idx) - 1))
    return tris


def _in_triangle(p, a, b, c) -> bool:
    def s(u, v, w):
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])
    return s(a, b, p) >= 0 and s(b, c, p) >= 0 and s(c, a, p) >= 0


def _prism(poly: np.ndarray, z0: float, z1: float) -> fcl.CollisionObject:
    """Convex prism over a ccw convex polygon between heights z0 < z1."""
    k = len(poly)
    verts = np.concatenate([np.column_stack([poly, np.full(k, z0)]),
                            np.column_stack([poly, np.full(k, z1)])])
    faces = [k, *range(k - 1, -1, -1), k, *range(k, 2 * k)]
    for i in range(k):
        faces += [4, i, (i + 1) % k, k + (i + 1) % k, k + i]
    geom = fcl.Convex(verts, 2 + k, np.array(faces, dtype=np.int64))
    return fcl.CollisionObject(geom, fcl.Transform())


def obstacle_parts(ob: Obstacle) -> list[tuple[fcl.CollisionObject, np.ndarray, np.ndarray]]:
    """fcl objects of one obstacle (one, or several prisms for a non-convex polygon), each
    with its world AABB ``(object, lo (3,), hi (3,))`` [m]."""
    zc = ob.base_z + 0.5 * ob.height
    zlo, zhi = ob.base_z, ob.top_z
    if ob.shape == 'cylinder':
        (cx, cy), r = ob.params['center'], ob.params['radius']
        obj = fcl.CollisionObject(fcl.Cylinder(r, ob.height),
                                  fcl.Transform(np.array([cx, cy, zc])))
        return [(obj, np.array([cx - r, cy - r, zlo]), np.array([cx + r, cy + r, zhi]))]
    if ob.shape == 'box':
        (cx, cy), (sx, sy), yaw = ob.params['center'], ob.params['size'], ob.params['yaw']
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        obj = fcl.CollisionObject(fcl.Box(sx, sy, ob.height),
                                  fcl.Transform(rot, np.array([cx, cy, zc])))
        parts = [(obj, ob.footprint)]     # a box's footprint is its exact rectangle
    else:
        poly = ob.footprint
        parts = [(_prism(p, zlo, zhi), p)
                 for p in ([poly] if _is_convex(poly) else ear_clip(poly))
                 if polygon_area(p) > 1e-12]
    return [(obj, np.array([*fp.min(axis=0), zlo]), np.array([*fp.max(axis=0), zhi]))
            for obj, fp in parts]


def _signed(mgr, box: fcl.CollisionObject) -> float:
    cdata = fcl.CollisionData(request=fcl.CollisionRequest(num_max_contacts=_MAX_CONTACTS,
                                                           enable_contact=True))
    mgr.collide(box, cdata, fcl.defaultCollisionCallback)
    if cdata.result.is_collision:
        depth = max((c.penetration_depth for c in cdata.result.contacts), default=0.0)
        return -float(depth)
    ddata = fcl.DistanceData()
    mgr.distance(box, ddata, fcl.defaultDistanceCallback)
    return float(ddata.result.min_distance)


def _box(center, rotation, half_extents) -> fcl.CollisionObject:
    center = np.asarray(center, dtype=np.float64).reshape(3)
    rotation = np.asarray(rotation, dtype=np.float64).reshape(3, 3)
    h = 2.0 * np.asarray(half_extents, dtype=np.float64).reshape(3)
    return fcl.CollisionObject(fcl.Box(*h), fcl.Transform(rotation, center))


class ObstacleWorld:
    """The obstacles alone as fcl shapes, each with its world AABB and its obstacle's index.

    Built from obstacles only (no terrain spheres: terrain clearance is the physics' job), so
    it is cheap (well under a millisecond per obstacle) and terrains without obstacles never
    need one.

    :param obstacles: the terrain's obstacles
    """

    def __init__(self, obstacles):
        objects, owner, lo, hi = [], [], [], []
        for n, ob in enumerate(obstacles):
            for obj, a, b in obstacle_parts(ob):
                objects.append(obj)
                owner.append(n)
                lo.append(a)
                hi.append(b)
        self.objects = objects
        #: (n_shapes,) index into the terrain's obstacles of each fcl shape
        self.owner = np.array(owner, dtype=np.int64)
        #: (n_shapes, 3) world AABB corners of each fcl shape [m]
        self.aabb_lo = np.array(lo, dtype=np.float64).reshape(-1, 3)
        self.aabb_hi = np.array(hi, dtype=np.float64).reshape(-1, 3)
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        if objects:
            self.manager.registerObjects(objects)
        self.manager.setup()

    @property
    def n_shapes(self) -> int:
        """Number of fcl shapes standing for obstacles."""
        return len(self.objects)

    def box_distance(self, center, rotation, half_extents) -> float:
        """Signed distance of one oriented box to the obstacles.

        :param center: (3,) box centre in the world [m]
        :param rotation: (3, 3) rotation matrix, box frame -> world
        :param half_extents: (3,) half sizes along the box axes [m]
        :return: clearance [m] (> 0), or minus the penetration depth [m]; inf without obstacles
        """
        if not self.objects:
            return float('inf')
        return _signed(self.manager, _box(center, rotation, half_extents))

    def first_penetration(self, centers, rotations, half_extents,
                          tolerance: float) -> tuple[int, int, float] | None:
        """First of a sequence of equal boxes that penetrates an obstacle deeper than
        ``tolerance``.

        Broad phase: the world AABB of every box (|R|·h about its centre) against every
        shape's AABB, vectorised over the whole sequence — a pose whose AABB overlaps no
        shape's is clear of every obstacle, so fcl never sees it.  Narrow phase: fcl
        collision with contacts for the overlapping (box, shape) pairs only, in sequence
        order, stopping at the first box found too deep.  The depth of a non-convex polygon
        is the largest over its convex prisms (a lower bound on the depth in their union).

        :param centers: (n, 3) box centres [m]
        :param rotations: (n, 3, 3) rotation matrices, box frame -> world
        :param half_extents: (3,) half sizes of every box [m]
        :param tolerance: depth [m] up to which a contact counts as touching, not penetrating
        :return: ``(box index, obstacle index, depth [m])`` of the first box penetrating
            deeper than ``tolerance`` (its deepest obstacle), or None
        """
        centers = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
        rotations = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
        h = np.asarray(half_extents, dtype=np.float64).reshape(3)
        if not self.objects or not len(centers):
            return None
        reach = np.abs(rotations) @ h                                   # (n, 3)
        overlap = ((centers - reach)[:, None, :] < self.aabb_hi[None]) \
            & ((centers + reach)[:, None, :] > self.aabb_lo[None])
        rows, shapes = np.nonzero(overlap.all(axis=2))                  # row-major: in order
        geom = fcl.Box(*(2.0 * h))
        request = fcl.CollisionRequest(num_max_contacts=16, enable_contact=True)
        k = 0
        while k < len(rows):
            r = rows[k]
            box = fcl.CollisionObject(geom, fcl.Transform(rotations[r], centers[r]))
            best, who = 0.0, -1
            while k < len(rows) and rows[k] == r:
                result = fcl.CollisionResult()
                if fcl.collide(box, self.objects[shapes[k]], request, result):
                    depth = max((c.penetration_depth for c in result.contacts), default=0.0)
                    if depth > best:
                        best, who = float(depth), int(self.owner[shapes[k]])
                k += 1
            if best > tolerance:
                return int(r), who, best
        return None


class CollisionWorld:
    """Obstacles and terrain spheres as fcl objects; signed distance of oriented boxes.

    :param obstacles: the terrain's obstacles, or their :class:`ObstacleWorld` (shared)
    :param spheres: the terrain's sphere model (its valid spheres are collision geometry)
    """

    def __init__(self, obstacles, spheres: SphereModel):
        self._obstacle_world = (obstacles if isinstance(obstacles, ObstacleWorld)
                                else ObstacleWorld(obstacles))
        self._spheres_model = spheres
        self._sphere_manager = None
        self._lock = threading.Lock()

    @property
    def n_obstacle_shapes(self) -> int:
        """Number of fcl shapes standing for obstacles."""
        return self._obstacle_world.n_shapes

    def _terrain(self) -> fcl.DynamicAABBTreeCollisionManager:
        # built on first use: 40k spheres take ~0.15 s, which terrains never queried skip
        with self._lock:
            if self._sphere_manager is None:
                sm = self._spheres_model
                geom = fcl.Sphere(sm.radius)
                objs = [fcl.CollisionObject(geom, fcl.Transform(c))
                        for c in sm.centers[sm.valid]]
                mgr = fcl.DynamicAABBTreeCollisionManager()
                if objs:
                    mgr.registerObjects(objs)
                mgr.setup()
                self._sphere_objects = objs
                self._sphere_manager = mgr
            return self._sphere_manager

    def box_distance(self, center, rotation, half_extents, *, terrain: bool = True,
                     obstacles: bool = True) -> float:
        """Signed distance of an oriented box to the obstacles and terrain spheres.

        :param center: (3,) box centre in the world [m]
        :param rotation: (3, 3) rotation matrix, box frame -> world
        :param half_extents: (3,) half sizes along the box axes [m]
        :param terrain: include the terrain spheres
        :param obstacles: include the obstacles
        :return: clearance [m] (> 0), or minus the penetration depth [m] (< 0); inf if the
            world holds nothing to collide with
        """
        best = float('inf')
        if obstacles:
            best = min(best, self._obstacle_world.box_distance(center, rotation, half_extents))
        if terrain and self._spheres_model.valid.any():
            best = min(best, _signed(self._terrain(), _box(center, rotation, half_extents)))
        return best

    def box_collides(self, center, rotation, half_extents, **kwargs) -> bool:
        """True when the box touches or penetrates an obstacle or a terrain sphere."""
        return self.box_distance(center, rotation, half_extents, **kwargs) <= 0.0
