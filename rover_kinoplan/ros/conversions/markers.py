"""Search tree -> ``visualization_msgs/MarkerArray`` (and back, for round-trip tests).

Layout: a DELETEALL marker first (clears the previous plan's tree in RViz); then LINE_LIST
markers whose segments start at a pose (x, y) and point along its heading theta
(namespaces ``subgoals``, ``reached``, ``unreached``); then a CUBE_LIST of the cells of
non-default region classes (namespace ``regions``, dark for slippery, tinted for deformable).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

#: heading tick length [m] and line width [m] of tree markers
TICK = 0.3
WIDTH = 0.04
LIFT = 0.05     # drawn this far above the terrain [m]
_COLORS = {'subgoals': (0.2, 0.4, 1.0, 1.0), 'reached': (0.1, 0.8, 0.2, 1.0),
           'unreached': (1.0, 0.2, 0.1, 1.0)}
TREE_KEYS = tuple(_COLORS)


def _poses(tree: dict, key: str) -> np.ndarray:
    a = np.asarray(tree.get(key, np.zeros((0, 3))), dtype=np.float64)
    return a.reshape(-1, 3) if a.size else np.zeros((0, 3))


def tree_to_markers(tree: dict, *, frame: str, stamp, height: Callable | None = None,
                    regions=None, resolution: float = 0.0, origin=(0.0, 0.0),
                    region_limit: int = 20000) -> MarkerArray:
    """Encode a plan's search tree and the terrain regions.

    :param tree: ``{'subgoals': (k, 3), 'reached': (m, 3), 'unreached': (j, 3)}`` (x, y, theta)
    :param frame: frame_id
    :param stamp: header stamp (Time message)
    :param height: terrain ``height(x, y)`` [m] for marker z (None: z = 0)
    :param regions: the terrain's RegionTable, or None
    :param resolution: grid spacing [m] (for region cubes)
    :param origin: grid origin [m]
    :param region_limit: most region cells drawn (the grid is subsampled beyond) [-]
    :return: the MarkerArray (DELETEALL first)
    """
    out = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame
    clear.header.stamp = stamp
    markers = [clear]
    for mid, key in enumerate(TREE_KEYS):
        p = _poses(tree, key)
        m = Marker(ns=key, id=mid, type=Marker.LINE_LIST, action=Marker.ADD)
        m.header.frame_id, m.header.stamp = frame, stamp
        m.pose.orientation.w = 1.0
        m.scale.x = WIDTH
        m.color = ColorRGBA(r=_COLORS[key][0], g=_COLORS[key][1], b=_COLORS[key][2],
                            a=_COLORS[key][3])
        z = np.zeros(len(p))
        if height is not None and len(p):
            hz = np.asarray(height(p[:, 0], p[:, 1]), dtype=np.float64)
            z = np.where(np.isfinite(hz), hz, 0.0)
        z = z + LIFT
        pts = []
        for (x, y, th), zz in zip(p, z):
            pts.append(Point(x=float(x), y=float(y), z=float(zz)))
            pts.append(Point(x=float(x + TICK * math.cos(th)), y=float(y + TICK * math.sin(th)),
                             z=float(zz)))
        m.points = pts
        markers.append(m)
    if regions is not None and resolution > 0:
        markers.append(_region_marker(regions, resolution, origin, frame, stamp, region_limit))
    out.markers = markers
    return out


def _region_marker(regions, r: float, origin, frame, stamp, limit: int) -> Marker:
    m = Marker(ns='regions', id=len(TREE_KEYS), type=Marker.CUBE_LIST, action=Marker.ADD)
    m.header.frame_id, m.header.stamp = frame, stamp
    m.pose.orientation.w = 1.0
    labels = regions.labels
    ii, jj = np.nonzero(labels != 0)
    step = 1
    if limit <= 0:
        ii, jj = ii[:0], jj[:0]
    elif len(ii) > limit:
        step = int(math.ceil(math.sqrt(len(ii) / limit)))
        sel = (ii % step == 0) & (jj % step == 0)
        ii, jj = ii[sel], jj[sel]
    m.scale.x = m.scale.y = r * step
    m.scale.z = 0.02
    pts, cols = [], []
    for i, j in zip(ii, jj):
        c = regions.classes[int(labels[i, j])]
        rgba = (0.1, 0.1, 0.1, 0.8) if c.mu_static < 0.05 else \
            (0.8, 0.6, 0.2, 0.6) if c.deformable is not None else (0.5, 0.5, 0.8, 0.5)
        pts.append(Point(x=float(origin[0] + j * r), y=float(origin[1] + i * r), z=0.0))
        cols.append(ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]))
    m.points, m.colors = pts, cols
    return m


def markers_to_tree(msg: MarkerArray) -> dict[str, np.ndarray]:
    """Decode the tree markers back to ``{key: (k, 3)}`` (x, y, theta) and region cell centres.

    :return: dict with TREE_KEYS -> (k, 3) and ``'regions'`` -> (c, 2) cell centres
    """
    out = {k: np.zeros((0, 3)) for k in TREE_KEYS}
    out['regions'] = np.zeros((0, 2))
    for m in msg.markers:
        if m.ns in TREE_KEYS and m.type == Marker.LINE_LIST:
            a = np.array([(p.x, p.y) for p in m.points], dtype=np.float64).reshape(-1, 2, 2)
            d = a[:, 1] - a[:, 0]
            out[m.ns] = np.column_stack([a[:, 0, 0], a[:, 0, 1], np.arctan2(d[:, 1], d[:, 0])])
        elif m.ns == 'regions':
            out['regions'] = np.array([(p.x, p.y) for p in m.points]).reshape(-1, 2)
    return out
