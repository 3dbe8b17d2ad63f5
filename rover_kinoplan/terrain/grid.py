"""Elevation grid (docs/DESIGN.md §3) and its loaders.

Index convention: ``elevation[i, j]`` is the height at world
``(origin_x + j * r, origin_y + i * r)`` — row index along +y, column index along +x.
Images store pixel row 0 at the TOP (max y), so the image loader flips rows.
NaN marks unknown (not traversable) samples.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from rover_kinoplan.errors import TerrainError


class ElevationGrid:
    """Regular grid of heights with bilinear interpolation.

    :param elevation: heights, array (ny, nx) [m]; NaN = unknown
    :param resolution: sample spacing r [m], > 0
    :param origin: world (x0, y0) of sample [0, 0] [m]
    :raises TerrainError: on a non-2D or too small array, or a bad resolution/origin
    """

    def __init__(self, elevation, resolution: float, origin=(0.0, 0.0)):
        elev = np.asarray(elevation)
        if elev.ndim != 2:
            raise TerrainError(f'elevation: expected a 2-D array, got {elev.ndim}-D')
        if (not np.issubdtype(elev.dtype, np.number)
                or np.issubdtype(elev.dtype, np.complexfloating)):
            raise TerrainError(f'elevation: expected a real numeric array, got dtype {elev.dtype}')
        if min(elev.shape) < 2:
            raise TerrainError(f'elevation: need at least 2 x 2 samples, got {elev.shape}')
        if np.isinf(elev).any():
            raise TerrainError('elevation: contains inf (use NaN for unknown samples)')
        res = float(resolution)
        if not math.isfinite(res) or res <= 0.0:
            raise TerrainError(f'resolution: must be a positive number of metres, '
                               f'got {resolution!r}')
        org = tuple(float(v) for v in origin)
        if len(org) != 2 or not all(math.isfinite(v) for v in org):
            raise TerrainError(f'origin: expected two finite numbers, got {origin!r}')
        self.elevation = np.ascontiguousarray(elev, dtype=np.float64)
        self.elevation.setflags(write=False)
        self.resolution = res
        self.origin = org

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx) number of samples along y and x."""
        return self.elevation.shape

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the sample positions [m]."""
        ny, nx = self.shape
        x0, y0 = self.origin
        return (x0, x0 + (nx - 1) * self.resolution, y0, y0 + (ny - 1) * self.resolution)

    def world_to_index(self, x, y):
        """Fractional (row, column) indices of world points.

        :param x: world x, scalar or array [m]
        :param y: world y, same shape as ``x`` [m]
        :return: ``(i, j)`` float arrays (i along y, j along x) [-]
        """
        return ((np.asarray(y, dtype=np.float64) - self.origin[1]) / self.resolution,
                (np.asarray(x, dtype=np.float64) - self.origin[0]) / self.resolution)

    def index_to_world(self, i, j):
        """World (x, y) of (possibly fractional) indices [m]."""
        return (self.origin[0] + np.asarray(j, dtype=np.float64) * self.resolution,
                self.origin[1] + np.asarray(i, dtype=np.float64) * self.resolution)

    def contains(self, x, y):
        """True where (x, y) lies inside the sampled rectangle (edges included)."""
        xmin, xmax, ymin, ymax = self.extent
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        out = (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)
        return bool(out) if out.ndim == 0 else out

    def _cell(self, x, y):
        """Cell indices (i0, j0) and in-cell fractions (fy, fx) of points, clipped to the grid."""
        fi, fj = self.world_to_index(x, y)
        ny, nx = self.shape
        i0 = np.clip(np.floor(fi), 0, ny - 2).astype(np.int64)
        j0 = np.clip(np.floor(fj), 0, nx - 2).astype(np.int64)
        return i0, j0, fi - i0, fj - j0

    def height(self, x, y):
        """Bilinear height of the surface.

        :param x: world x, scalar or array [m]
        :param y: world y, same shape [m]
        :return: heights of the same shape [m]; NaN outside the map or next to unknown samples
        """
        i0, j0, fy, fx = self._cell(x, y)
        e = self.elevation
        h = ((1 - fy) * ((1 - fx) * e[i0, j0] + fx * e[i0, j0 + 1])
             + fy * ((1 - fx) * e[i0 + 1, j0] + fx * e[i0 + 1, j0 + 1]))
        h = np.where(self.contains(x, y), h, np.nan)
        return float(h) if h.ndim == 0 else h

    def gradient(self, x, y):
        """Gradient (dz/dx, dz/dy) of the bilinear surface, array (..., 2) [-]."""
        i0, j0, fy, fx = self._cell(x, y)
        e = self.elevation
        r = self.resolution
        dzdx = ((1 - fy) * (e[i0, j0 + 1] - e[i0, j0])
                + fy * (e[i0 + 1, j0 + 1] - e[i0 + 1, j0])) / r
        dzdy = ((1 - fx) * (e[i0 + 1, j0] - e[i0, j0])
                + fx * (e[i0 + 1, j0 + 1] - e[i0, j0 + 1])) / r
        g = np.stack([dzdx, dzdy], axis=-1)
        inside = np.asarray(self.contains(x, y))
        return np.where(inside[..., None], g, np.nan)

    def normal(self, x, y):
        """Upward unit normal of the bilinear surface, array (..., 3) [-]."""
        g = self.gradient(x, y)
        n = np.concatenate([-g, np.ones(g.shape[:-1] + (1,))], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def slope(self, x, y):
        """Slope angle of the surface from horizontal [rad]."""
        g = self.gradient(x, y)
        s = np.arctan(np.hypot(g[..., 0], g[..., 1]))
        return float(s) if s.ndim == 0 else s

    def sample_gradient(self) -> np.ndarray:
        """Gradient at every sample by central differences (one-sided at edges / unknown).

        :return: array (ny, nx, 2) of (dz/dx, dz/dy) [-]; 0 where no finite neighbour exists
        """
        return np.stack([_axis_diff(self.elevation, 1), _axis_diff(self.elevation, 0)],
                        axis=-1) / self.resolution

    def is_known(self, x, y):
        """True where the point is inside the map and its cell's four samples are known."""
        h = np.asarray(self.height(x, y))
        out = np.isfinite(h)
        return bool(out) if out.ndim == 0 else out


def _axis_diff(e: np.ndarray, axis: int) -> np.ndarray:
    """Per-sample difference along one axis [m per sample]; central where possible."""
    e = np.moveaxis(e, axis, 0)
    fwd = np.full_like(e, np.nan)
    bwd = np.full_like(e, np.nan)
    fwd[:-1] = e[1:] - e[:-1]
    bwd[1:] = e[1:] - e[:-1]
    d = np.where(np.isfinite(fwd) & np.isfinite(bwd), 0.5 * (fwd + bwd),
                 np.where(np.isfinite(fwd), fwd, bwd))
    return np.moveaxis(np.nan_to_num(d, nan=0.0), 0, axis)


IMAGE_SUFFIXES = ('.png', '.pgm', '.tif', '.tiff')


def load_npy(path, *, what: str = 'elevation', integer: bool = False) -> np.ndarray:
    """Load a 2-D ``.npy`` array and check its dtype.

    :param path: file path
    :param what: name used in error messages
    :param integer: True for label arrays (integer dtype required), False for float heights
    :return: the array (ny, nx)
    :raises TerrainError: missing/unreadable file, wrong dtype or ndim
    """
    p = pathlib.Path(path)
    if not p.is_file():
        raise TerrainError(f'{what}: file not found: {p}')
    try:
        arr = np.load(p, allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise TerrainError(f'{what}: cannot read {p.name}: {exc}') from None
    if not isinstance(arr, np.ndarray):
        raise TerrainError(f'{what}: {p.name} does not hold a single array')
    if arr.ndim != 2:
        raise TerrainError(f'{what}: {p.name} must be a 2-D array, got shape {arr.shape}')
    if integer and not np.issubdtype(arr.dtype, np.integer):
        raise TerrainError(f'{what}: {p.name} must hold integers, got dtype {arr.dtype}')
    if not integer and not np.issubdtype(arr.dtype, np.floating):
        raise TerrainError(f'{what}: {p.name} must hold floats [m], got dtype {arr.dtype}')
    return arr


def load_image(path, *, what: str = 'elevation') -> tuple[np.ndarray, int]:
    """Load a gray image as an array in grid order (row 0 = min y).

    :param path: PNG/PGM/TIFF file, 8- or 16-bit gray (colour images are rejected)
    :param what: name used in error messages
    :return: ``(values (ny, nx) int64, max_gray)`` where max_gray is 255 or 65535
    :raises TerrainError: missing/unreadable file or unsupported pixel mode
    """
    from PIL import Image   # heavy; only images need it

    p = pathlib.Path(path)
    if not p.is_file():
        raise TerrainError(f'{what}: file not found: {p}')
    try:
        with Image.open(p) as img:
            mode = img.mode
            arr = np.array(img)
    except OSError as exc:
        raise TerrainError(f'{what}: cannot read image {p.name}: {exc}') from None
    if arr.ndim != 2 or mode not in ('L', 'I;16', 'I;16B', 'I;16L', 'I', 'P'):
        raise TerrainError(f'{what}: {p.name} must be a single-channel gray image, got mode {mode}')
    max_gray = 255 if mode in ('L', 'P') else 65535
    if mode == 'I' and arr.size and int(arr.max()) > 65535:
        raise TerrainError(f'{what}: {p.name} has gray values above 65535')
    return np.flipud(arr).astype(np.int64), max_gray


def load_elevation(path, elevation_range=None) -> np.ndarray:
    """Load heights from ``.npy`` (float [m]) or a gray image mapped onto ``elevation_range``.

    :param path: ``.npy``, ``.png``, ``.pgm``, ``.tif``/``.tiff``
    :param elevation_range: images only: ``(zmin, zmax)`` [m]; gray 0 -> zmin, max gray -> zmax
    :return: heights (ny, nx) float64 [m], row 0 = min y
    :raises TerrainError: on any malformed input
    """
    p = pathlib.Path(path)
    suffix = p.suffix.lower()
    if suffix == '.npy':
        return load_npy(p).astype(np.float64)
    if suffix not in IMAGE_SUFFIXES:
        raise TerrainError(f'elevation: unsupported file type {suffix!r} '
                           '(use .npy, .png, .pgm, .tif)')
    if elevation_range is None:
        raise TerrainError(f'elevation_range: required for image {p.name}')
    zmin, zmax = _range_pair(elevation_range)
    gray, max_gray = load_image(p)
    return zmin + gray.astype(np.float64) * ((zmax - zmin) / max_gray)


def _range_pair(value) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise TerrainError(f'elevation_range: expected [min, max] in metres, '
                           f'got {value!r}') from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
        raise TerrainError(f'elevation_range: need finite min <= max, got {value!r}')
    return lo, hi


def load_labels(path) -> np.ndarray:
    """Load region labels from an integer ``.npy`` or a gray image (gray value = label).

    :return: labels (ny, nx) int64, row 0 = min y
    :raises TerrainError: on any malformed input
    """
    p = pathlib.Path(path)
    suffix = p.suffix.lower()
    if suffix == '.npy':
        return load_npy(p, what='regions.labels', integer=True).astype(np.int64)
    if suffix not in IMAGE_SUFFIXES:
        raise TerrainError(f'regions.labels: unsupported file type {suffix!r}')
    return load_image(p, what='regions.labels')[0]
