"""Terrain clouds <-> arrays: ``sensor_msgs/PointCloud2`` (grids: :mod:`.occupancy`).

Decoding validates everything a map message can get wrong and raises
:class:`~rover_kinoplan.errors.TerrainError` with one line naming the problem; the node then
keeps its previous terrain.  Arrays follow docs/DESIGN.md §3: ``elevation[i, j]`` is the height at
world ``(origin_x + j*r, origin_y + i*r)`` (row <-> +y, column <-> +x), whatever row/column
order the sender used, so an asymmetric ramp arrives unmirrored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from rover_kinoplan.errors import TerrainError

REQUIRED_FIELDS = ('x', 'y', 'z')
OPTIONAL_FIELDS = ('mu_static', 'mu_kinetic', 'stiffness', 'damping', 'region')

#: largest accepted |x|, |y|, |z| of a terrain point and |x|, |y| of a grid origin [m]
#: (float32 still resolves 6 cm there; a planetary or UTM map is published in a local frame)
COORD_LIMIT = 1.0e6
#: accepted cell sizes of terrain clouds and traversability grids [m]
RESOLUTION_RANGE = (1.0e-3, 100.0)
#: an unorganised point lies on a detected lattice when it is within this fraction of the
#: spacing of a lattice node (plus float32 rounding of its coordinates)
LATTICE_TOL = 1.0e-3
#: a detected lattice is used only when at least this fraction of its bounding box carries
#: points (sparser clouds, e.g. sensor data quantised to millimetres, are binned)
LATTICE_MIN_FILL = 0.1


@dataclass
class CloudGrid:
    """A decoded terrain message, ready for :func:`rover_kinoplan.terrain.build_terrain`.

    :param elevation: (ny, nx) float64 heights [m], NaN = unknown
    :param resolution: grid spacing [m]
    :param origin: world (x, y) of sample [0, 0] [m]
    :param labels: (ny, nx) int32 region labels, or None when the cloud had no property fields
    :param classes: ``{label: {name, mu_static, mu_kinetic, deformable?}}`` for ``labels``
    :param stamp: header stamp ``(sec, nanosec)`` of the message
    :param organised: True when decoded by the organised-grid fast path
    :param lattice: True when an unorganised cloud's points lay on a regular lattice, whose
        spacing and offset became the grid (False: binned at the node's bin size)
    """

    elevation: np.ndarray
    resolution: float
    origin: tuple[float, float]
    labels: np.ndarray | None = None
    classes: dict = field(default_factory=dict)
    stamp: tuple[int, int] = (0, 0)
    organised: bool = True
    lattice: bool = False

    @property
    def cells(self) -> int:
        """Number of grid samples [-]."""
        return int(self.elevation.size)


@dataclass(frozen=True)
class CloudLimits:
    """What the node accepts (values from the ``node`` / ``terrain`` config sections).

    :param frame: required header.frame_id
    :param bin_resolution: bin size of unorganised clouds [m]
    :param max_cells: largest accepted grid [-]
    :param mu_static: static friction where the cloud has no ``mu_static`` field [-]
    :param mu_kinetic: kinetic friction where the cloud has no ``mu_kinetic`` field [-]
    :param max_classes: most distinct property combinations (region classes) [-]
    """

    frame: str
    bin_resolution: float
    max_cells: int
    mu_static: float = 0.8
    mu_kinetic: float = 0.6
    max_classes: int = 256


def check_frame(frame_id: str, frame: str, what: str) -> None:
    """Reject an empty or foreign frame_id.

    :raises TerrainError: naming ``what``
    """
    if not frame_id:
        raise TerrainError(f'{what}: header.frame_id is empty (expected {frame!r})')
    if frame_id != frame:
        raise TerrainError(f'{what}: frame_id {frame_id!r} differs from the global frame '
                           f'{frame!r}')


def check_bound(what: str, name: str, values) -> None:
    """Reject finite values beyond :data:`COORD_LIMIT` (NaNs are left to the caller).

    :raises TerrainError: naming ``what``, the field and the bound
    """
    v = np.abs(np.asarray(values, dtype=np.float64))
    with np.errstate(invalid='ignore'):
        big = v[v > COORD_LIMIT]
    if big.size:
        raise TerrainError(f'{what}: |{name}| = {float(big.max()):.6g} m exceeds the bound '
                           f'{COORD_LIMIT:.6g} m')


def check_resolution(what: str, name: str, r: float) -> None:
    """Reject a cell size that is not finite or lies outside :data:`RESOLUTION_RANGE` (by more
    than the float32 rounding of a spacing measured on the points, ``LATTICE_TOL``).

    :raises TerrainError: naming ``what``, ``name`` and the range
    """
    lo, hi = RESOLUTION_RANGE
    slack = 1.0 + LATTICE_TOL               # a spacing measured on float32 coordinates
    if not (math.isfinite(r) and lo / slack <= r <= hi * slack):
        raise TerrainError(f'{what}: {name} {float(r):.6g} m must be finite and within '
                           f'[{lo:.6g}, {hi:.6g}] m')


def _fields(msg: PointCloud2) -> dict[str, PointField]:
    out = {}
    for f in msg.fields:
        if f.name in out:
            raise TerrainError(f'terrain cloud: field {f.name!r} appears twice')
        out[f.name] = f
    for name in REQUIRED_FIELDS:
        if name not in out:
            raise TerrainError(f'terrain cloud: required field {name!r} missing')
    for name, f in out.items():
        if name in REQUIRED_FIELDS or name in OPTIONAL_FIELDS:
            if f.datatype != PointField.FLOAT32 or f.count != 1:
                raise TerrainError(f'terrain cloud: field {name!r} must be one FLOAT32 '
                                   f'(datatype {PointField.FLOAT32}), got datatype '
                                   f'{f.datatype} count {f.count}')
            if f.offset + 4 > msg.point_step:
                raise TerrainError(f'terrain cloud: field {name!r} at offset {f.offset} does '
                                   f'not fit point_step {msg.point_step}')
    return {k: v for k, v in out.items() if k in REQUIRED_FIELDS or k in OPTIONAL_FIELDS}


def _layout(msg: PointCloud2, max_cells: int) -> dict[str, PointField]:
    if msg.height == 0 or msg.width == 0:
        raise TerrainError(f'terrain cloud: zero size (height {msg.height}, width {msg.width})')
    if msg.is_bigendian:
        raise TerrainError('terrain cloud: big-endian data is not supported (is_bigendian '
                           'must be false)')
    n = int(msg.height) * int(msg.width)
    if msg.height > 1 and msg.width > 1 and n > max_cells:
        raise TerrainError(f'terrain cloud: {msg.height} x {msg.width} = {n} cells exceed '
                           f'the limit node.max_terrain_cells = {max_cells}')
    fields = _fields(msg)
    if msg.row_step < msg.width * msg.point_step:
        raise TerrainError(f'terrain cloud: row_step {msg.row_step} < width {msg.width} x '
                           f'point_step {msg.point_step}')
    if len(msg.data) != msg.row_step * msg.height:
        raise TerrainError(f'terrain cloud: data length {len(msg.data)} != row_step '
                           f'{msg.row_step} x height {msg.height}')
    return fields


def _column(msg: PointCloud2, f: PointField) -> np.ndarray:
    """Zero-copy strided (height, width) float32 view of one field."""
    buf = np.frombuffer(msg.data, dtype=np.uint8)
    return np.ndarray((msg.height, msg.width), dtype='<f4', buffer=buf, offset=f.offset,
                      strides=(msg.row_step, msg.point_step))


def _orient(x: np.ndarray, y: np.ndarray, arrays: dict[str, np.ndarray]):
    """Bring an organised lattice into docs/DESIGN.md §3 order (columns +x, rows +y)."""
    cx, cy = x[0, 1] - x[0, 0], y[0, 1] - y[0, 0]
    if abs(cy) > abs(cx):                       # columns run along y: transpose
        x, y = x.T, y.T
        arrays = {k: v.T for k, v in arrays.items()}
    if x[0, -1] < x[0, 0]:
        x, y = x[:, ::-1], y[:, ::-1]
        arrays = {k: v[:, ::-1] for k, v in arrays.items()}
    if y[-1, 0] < y[0, 0]:
        x, y = x[::-1, :], y[::-1, :]
        arrays = {k: v[::-1, :] for k, v in arrays.items()}
    return x, y, arrays


def _organised(msg: PointCloud2, fields: dict, limits: CloudLimits) -> CloudGrid:
    x = _column(msg, fields['x']).astype(np.float64)
    y = _column(msg, fields['y']).astype(np.float64)
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise TerrainError('terrain cloud: non-finite values in x/y')
    arrays = {k: _column(msg, f) for k, f in fields.items() if k not in ('x', 'y')}
    x, y, arrays = _orient(x, y, arrays)
    ny, nx = x.shape
    r = float(x[0, -1] - x[0, 0]) / (nx - 1)
    ry = float(y[-1, 0] - y[0, 0]) / (ny - 1)
    if r > RESOLUTION_RANGE[1]:         # too coarse: say so before the coordinates it causes
        check_resolution('terrain cloud', 'lattice resolution (x)', r)
    _check_xy(x, y)                     # e.g. +-3e38 collapses the spacing to 0 in float32
    check_resolution('terrain cloud', 'lattice resolution (x)', r)
    # float32 coordinates: allow their rounding plus 1 % of a cell
    tol = 0.01 * r + 4e-7 * max(float(np.abs(x).max()), float(np.abs(y).max()), 1.0)
    if abs(ry - r) > tol:
        raise TerrainError(f'terrain cloud: cell size differs along x ({r:.6g} m) and y '
                           f'({ry:.6g} m)')
    x0, y0 = float(x[0, 0]), float(y[0, 0])
    jj = np.arange(nx)[None, :]
    ii = np.arange(ny)[:, None]
    if np.abs(x - (x0 + jj * r)).max() > tol or np.abs(y - (y0 + ii * r)).max() > tol:
        raise TerrainError('terrain cloud: organised points do not form a regular lattice')
    z = np.array(arrays.pop('z'), dtype=np.float64)
    props = {k: np.asarray(v, dtype=np.float64) for k, v in arrays.items()}
    return _finish(z, float(r), (x0, y0), props, msg, limits, organised=True)


def _check_xy(x: np.ndarray, y: np.ndarray) -> None:
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise TerrainError('terrain cloud: non-finite values in x/y')
    check_bound('terrain cloud', 'x', x)
    check_bound('terrain cloud', 'y', y)


def _nodes(v: np.ndarray, eps: float) -> np.ndarray:
    """Sorted distinct values of ``v``, values closer than ``eps`` merged (their mean)."""
    u = np.unique(v)
    if u.size < 2:
        return u
    lab = np.concatenate(([0], np.cumsum(np.diff(u) > eps)))
    return np.bincount(lab, weights=u) / np.bincount(lab)


def _lattice(x: np.ndarray, y: np.ndarray, max_cells: int):
    """Spacing and offset of the square lattice the points lie on, or None.

    The spacing is the smallest gap between distinct x coordinates, which must equal that of
    the y coordinates (square cells), refined by least squares over the lattice indices of
    both axes; every point must then lie within
    ``LATTICE_TOL`` x spacing (plus float32 rounding) of a node, the spacing within
    :data:`RESOLUTION_RANGE`, the lattice's bounding box within ``max_cells`` and at least
    :data:`LATTICE_MIN_FILL` of it occupied.  grid_map's ``toPointCloud`` output (cell
    centres at (k + 0.5) r from the map's corner, valid cells only) is such a cloud.

    :return: ``(r, ox, oy)``: spacing [m] and world (x, y) of lattice node [0, 0] [m]
    """
    # float32 coordinates: a few units in the last place of the largest one
    eps = 4e-7 * max(float(np.abs(x).max()), float(np.abs(y).max()), 1.0)
    cx, cy = _nodes(x, eps), _nodes(y, eps)
    if cx.size < 2 or cy.size < 2:
        return None
    rx, ry = float(np.diff(cx).min()), float(np.diff(cy).min())
    r = min(rx, ry)
    lo, hi = RESOLUTION_RANGE[0] / (1 + LATTICE_TOL), RESOLUTION_RANGE[1] * (1 + LATTICE_TOL)
    if not lo <= r <= hi or eps > 0.01 * r:
        return None
    if abs(rx - ry) > 2 * (LATTICE_TOL * r + eps):      # rectangular cells: bin them
        return None
    for _ in range(2):          # indices from the current spacing, then refit the spacing
        kx, ky = np.rint((cx - cx[0]) / r), np.rint((cy - cy[0]) / r)
        dkx, dky = kx - kx.mean(), ky - ky.mean()
        den = float(dkx @ dkx + dky @ dky)
        r = float(dkx @ (cx - cx.mean()) + dky @ (cy - cy.mean())) / den
        if not lo <= r <= hi:
            return None
    ox, oy = float(np.mean(cx - kx * r)), float(np.mean(cy - ky * r))
    tol = LATTICE_TOL * r + eps
    j, i = np.rint((x - ox) / r), np.rint((y - oy) / r)
    if np.abs(x - (ox + j * r)).max() > tol or np.abs(y - (oy + i * r)).max() > tol:
        return None
    if j.min() < 0 or i.min() < 0:
        return None
    nx, ny = int(j.max()) + 1, int(i.max()) + 1
    if nx * ny > max_cells:
        return None
    filled = np.count_nonzero(np.bincount(i.astype(np.int64) * nx + j.astype(np.int64),
                                          minlength=nx * ny))
    if filled < LATTICE_MIN_FILL * nx * ny:
        return None
    return r, ox, oy


def _unorganised(msg: PointCloud2, fields: dict, limits: CloudLimits) -> CloudGrid:
    x = _column(msg, fields['x']).astype(np.float64).ravel()
    y = _column(msg, fields['y']).astype(np.float64).ravel()
    _check_xy(x, y)
    found = _lattice(x, y, limits.max_cells)
    if found is not None:           # every point in its own cell, at the sender's spacing
        r, ox, oy = found
    else:
        r = float(limits.bin_resolution)
        check_resolution('terrain cloud', 'bin resolution node.terrain_resolution', r)
        ox = math.floor(x.min() / r + 0.5) * r
        oy = math.floor(y.min() / r + 0.5) * r
    j = np.rint((x - ox) / r).astype(np.int64)
    i = np.rint((y - oy) / r).astype(np.int64)
    nx, ny = int(j.max()) + 1, int(i.max()) + 1
    if nx * ny > limits.max_cells:
        raise TerrainError(f'terrain cloud: binning at {r:.6g} m gives {ny} x {nx} = '
                           f'{nx * ny} cells, more than node.max_terrain_cells = '
                           f'{limits.max_cells}')
    if nx < 2 or ny < 2:
        raise TerrainError(f'terrain cloud: binning at {r:.6g} m gives {ny} x {nx} cells, '
                           f'need at least 2 x 2 (points span {float(np.ptp(x)):.6g} m in x, '
                           f'{float(np.ptp(y)):.6g} m in y)')
    flat = i * nx + j
    z = _column(msg, fields['z']).astype(np.float64).ravel()
    ok = np.isfinite(z)
    count = np.bincount(flat[ok], minlength=nx * ny)
    with np.errstate(invalid='ignore', divide='ignore'):
        zc = np.bincount(flat[ok], weights=z[ok], minlength=nx * ny) / count
        props = {}
        for k, f in fields.items():
            if k in REQUIRED_FIELDS:
                continue
            v = _column(msg, f).astype(np.float64).ravel()
            if k == 'region':       # a label: keep the largest one binned into the cell
                out = np.full(nx * ny, -np.inf)
                np.maximum.at(out, flat[ok], v[ok])
                out[count == 0] = np.nan
            else:
                out = np.bincount(flat[ok], weights=v[ok], minlength=nx * ny) / count
            props[k] = out.reshape(ny, nx)
    zc[count == 0] = np.nan
    out = _finish(zc.reshape(ny, nx), float(r), (ox, oy), props, msg, limits,
                  organised=False)
    out.lattice = found is not None
    return out


def _regions(props: dict[str, np.ndarray], known: np.ndarray, limits: CloudLimits,
             resolution: float):
    """Turn per-cell property fields into labels + classes for build_terrain."""
    if not props:
        return None, {}
    shape = known.shape
    present = [k for k in OPTIONAL_FIELDS if k in props]
    cols = []
    for k in present:
        v = props[k][known]
        if not np.isfinite(v).all():
            raise TerrainError(f'terrain cloud: non-finite values in field {k!r} at known '
                               'cells')
        if k != 'region' and (v < 0).any():
            raise TerrainError(f'terrain cloud: negative values in field {k!r}')
        cols.append(np.round(v, 4))      # 1e-4 resolution keeps the class count bounded
    keys, inverse = np.unique(np.stack(cols, axis=1), axis=0, return_inverse=True)
    if len(keys) > limits.max_classes:
        raise TerrainError(f'terrain cloud: {len(keys)} distinct property combinations exceed '
                           f'the limit of {limits.max_classes} region classes')
    labels = np.zeros(shape, dtype=np.int32)
    labels[known] = inverse.ravel().astype(np.int32) + 1
    classes = {}
    for n, row in enumerate(keys, start=1):
        v = dict(zip(present, (float(a) for a in row)))
        mu_s = v.get('mu_static', limits.mu_static)
        mu_k = v.get('mu_kinetic', min(limits.mu_kinetic, mu_s))
        name = f'region{int(v["region"])}' if 'region' in v else f'cloud{n}'
        spec = {'name': name, 'mu_static': mu_s, 'mu_kinetic': mu_k}
        if v.get('stiffness', 0.0) > 0:
            # the fields are per cell: a cell stands for an area r² of soil
            area = resolution * resolution
            spec['deformable'] = {'modulus': v['stiffness'] / area,
                                  'damping': v.get('damping', 0.0) / area}
        classes[n] = spec
    return labels, classes


def _finish(z, r, origin, props, msg, limits, *, organised) -> CloudGrid:
    if np.isinf(z).any():
        raise TerrainError('terrain cloud: z contains +-inf (use NaN for unknown cells)')
    known = np.isfinite(z)
    if not known.any():
        raise TerrainError('terrain cloud: every z is NaN (no known cell)')
    check_bound('terrain cloud', 'z', z[known])
    labels, classes = _regions(props, known, limits, r)
    return CloudGrid(np.ascontiguousarray(z), r, (float(origin[0]), float(origin[1])),
                         labels, classes, (int(msg.header.stamp.sec),
                                           int(msg.header.stamp.nanosec)), organised)


def cloud_to_arrays(msg: PointCloud2, limits: CloudLimits) -> CloudGrid:
    """Decode and validate a terrain cloud.

    Organised clouds (height > 1 and width > 1) must be a regular lattice in x, y; any
    row/column order is accepted.  Unorganised clouds whose points lie on a regular square
    lattice (:func:`_lattice`, e.g. grid_map's ``toPointCloud``) take that lattice as the
    grid; other clouds are binned at ``limits.bin_resolution`` (mean z, mean properties,
    largest region label per cell).  Coordinates must be finite with magnitude at most
    :data:`COORD_LIMIT`, cell sizes within :data:`RESOLUTION_RANGE`; fields other than x, y,
    z and the property fields (``variance``, ``rgb``, ...) are ignored.

    :param msg: the message
    :param limits: frame, resolution and size limits
    :return: the decoded arrays
    :raises TerrainError: one line naming the problem
    """
    check_frame(msg.header.frame_id, limits.frame, 'terrain cloud')
    try:
        fields = _layout(msg, limits.max_cells)
        if msg.height > 1 and msg.width > 1:
            return _organised(msg, fields, limits)
        return _unorganised(msg, fields, limits)
    except (ValueError, OverflowError, FloatingPointError, IndexError) as exc:
        # a message the checks above did not foresee: still one line, never an internal error
        text = str(exc).splitlines()[0][:100] if str(exc) else ''
        raise TerrainError(f'terrain cloud: malformed data ({type(exc).__name__}: '
                           f'{text})') from None


def grid_to_cloud(elevation: np.ndarray, resolution: float, origin=(0.0, 0.0), *,
                  frame: str = 'map', stamp=(0, 0), extra: dict | None = None,
                  transpose: bool = False, flip_rows: bool = False) -> PointCloud2:
    """Encode a grid (docs/DESIGN.md §3) as an organised FLOAT32 cloud (the fast path's inverse).

    :param elevation: (ny, nx) heights [m]
    :param resolution: grid spacing [m]
    :param origin: world (x, y) of sample [0, 0] [m]
    :param frame: header.frame_id
    :param stamp: header stamp (sec, nanosec)
    :param extra: optional per-cell fields ``{name: (ny, nx)}`` (e.g. ``mu_static``)
    :param transpose: send column-major (rows along x), as some mappers do
    :param flip_rows: send the top row (max y) first, as images are stored
    :return: the message
    """
    z = np.asarray(elevation, dtype=np.float64)
    ny, nx = z.shape
    xs = origin[0] + resolution * np.arange(nx)
    ys = origin[1] + resolution * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys)
    planes = {'x': gx, 'y': gy, 'z': z}
    planes.update(extra or {})
    if flip_rows:
        planes = {k: v[::-1, :] for k, v in planes.items()}
    if transpose:
        planes = {k: v.T for k, v in planes.items()}
    return _pack(planes, frame, stamp)


def points_to_cloud(points: np.ndarray, *, frame: str = 'map', stamp=(0, 0),
                    extra: dict | None = None) -> PointCloud2:
    """Encode an (n, 3) point list as an unorganised cloud (height 1).

    :param points: (n, 3) x, y, z [m]
    :param extra: optional per-point fields ``{name: (n,)}``
    """
    p = np.asarray(points, dtype=np.float64)
    planes = {'x': p[None, :, 0], 'y': p[None, :, 1], 'z': p[None, :, 2]}
    planes.update({k: np.asarray(v)[None, :] for k, v in (extra or {}).items()})
    return _pack(planes, frame, stamp)


def _pack(planes: dict[str, np.ndarray], frame: str, stamp) -> PointCloud2:
    names = list(planes)
    h, w = planes['x'].shape
    dtype = np.dtype({'names': names, 'formats': ['<f4'] * len(names)})
    rec = np.empty((h, w), dtype=dtype)
    with np.errstate(over='ignore'):        # values beyond float32 become inf, as on the wire
        for k in names:
            rec[k] = planes[k]
    msg = PointCloud2()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp[0]), int(stamp[1])
    msg.height, msg.width = h, w
    msg.fields = [PointField(name=k, offset=4 * n, datatype=PointField.FLOAT32, count=1)
                  for n, k in enumerate(names)]
    msg.is_bigendian = False
    msg.point_step = dtype.itemsize
    msg.row_step = dtype.itemsize * w
    msg.is_dense = bool(np.isfinite(planes['z']).all())
    msg.data = rec.tobytes()      # bytes: assigning an ndarray is ~40x slower in rclpy
    return msg
