"""Where the node's terrain comes from: received maps, else the default built-in scenario.

The node holds one :class:`TerrainSnapshot` reference at a time.  Maps are decoded and the
terrain model (spheres, disc covers) is built in the map callback thread, then the
reference is swapped; a running plan keeps the snapshot it started with, so it never sees its
terrain change.  Nothing here imports rclpy message packages except through
:mod:`rover_kinoplan.ros.conversions`.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from dataclasses import dataclass, field

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.errors import ErrorCode, KinoplanError
from rover_kinoplan.ros.conversions import (CloudGrid, CloudLimits, OccupancyMask,
                                            cloud_to_arrays, occupancy_to_mask)


@dataclass(frozen=True)
class TerrainSnapshot:
    """An immutable terrain in use, with where it came from.

    :param terrain: the :class:`~rover_kinoplan.terrain.Terrain`
    :param source: ``"cloud"`` or ``"scenario:NAME"``
    :param stamp: ``sec.nanosec`` of the map message, or the scenario name
    :param received: ``time.monotonic()`` when it became current [s]
    :param arrays: the decoded cloud (to re-apply a later traversability grid), or None
    :param scenario_config: the scenario's own configuration (scenario terrains only)
    :param start: the scenario's start pose (scenario terrains only)
    :param goal: the scenario's goal pose (scenario terrains only)
    """

    terrain: object
    source: str
    stamp: str
    received: float
    arrays: CloudGrid | None = None
    scenario_config: KinoplanConfig | None = None
    start: object = None
    goal: object = None

    def planning_config(self, node_config: KinoplanConfig,
                        explicit: frozenset[str] = frozenset()) -> KinoplanConfig:
        """The configuration a plan on this terrain uses.

        A built-in scenario brings its own rover/physics/terrain/planner sections (as
        ``rover-kinoplan plan NAME`` uses them); on top of them apply the node's budget
        (``planner.time_limit``, ``max_iterations``), its whole ``node`` section and every
        ``rover.*``, ``physics.*`` and ``planner.*`` parameter named in ``explicit`` (the
        parameters the user set: :func:`rover_kinoplan.ros.params.explicit`).  The
        ``terrain`` section stays the scenario's: it shaped the terrain model when the
        scenario was loaded.  Received maps use the node's parameters.

        :raises ConfigError: when the scenario's settings and the set parameters together
            break a cross-field constraint
        """
        if self.scenario_config is None:
            return node_config
        p = node_config.planner
        over: dict = {'planner': {'time_limit': p.time_limit, 'max_iterations': p.max_iterations}}
        for name in explicit:
            section, _, key = name.partition('.')
            if section in ('rover', 'physics', 'planner'):
                over.setdefault(section, {})[key] = getattr(getattr(node_config, section), key)
        cfg = self.scenario_config.with_overrides(**over)
        return dataclasses.replace(cfg, node=node_config.node)


def _stamp(stamp) -> str:
    return f'{int(stamp[0])}.{int(stamp[1]):09d}'


@dataclass
class MapCounters:
    """Ingest statistics for /diagnostics."""

    accepted: int = 0
    rejected: int = 0
    last_rejection: str = ''
    last_ingest_s: float = 0.0
    lock: threading.Lock = field(default_factory=threading.Lock)


class TerrainSource:
    """Current terrain of the node: received cloud (+ traversability) or the default scenario.

    :param get_config: returns the node's current configuration
    :param log: ``log(level, text)`` with level ``'info'``, ``'warn'`` or ``'error'``
    """

    def __init__(self, get_config, log):
        self._get_config = get_config
        self._log = log
        self._cloud: TerrainSnapshot | None = None
        self._mask: OccupancyMask | None = None
        self._default: TerrainSnapshot | None = None
        self._default_base: TerrainSnapshot | None = None    # as loaded, without a mask
        self._default_error = ''
        self._default_name = None
        self._default_ready = threading.Event()
        self._default_lock = threading.Lock()
        self.counters = MapCounters()

    # -- default scenario ---------------------------------------------------------------------
    def start_default(self) -> None:
        """Load ``node.default_scenario`` in a background thread (start-up stays fast)."""
        name = self._get_config().node.default_scenario
        with self._default_lock:
            self._default_name = name
            self._default, self._default_base, self._default_error = None, None, ''
            self._default_ready.clear()
        if not name:
            self._default_ready.set()
            return
        threading.Thread(target=self._load_default, args=(name,), daemon=True,
                         name='default-scenario').start()

    def _load_default(self, name: str) -> None:
        try:
            from rover_kinoplan.scenario import load_scenario
            sc = load_scenario(name)
            base = TerrainSnapshot(sc.terrain, f'scenario:{sc.name}', sc.name, time.monotonic(),
                                   scenario_config=sc.config, start=sc.start, goal=sc.goal)
            snap, err = base, ''
            if self._mask is not None:
                snap = dataclasses.replace(base, terrain=self._masked(sc.terrain, self._mask))
            self._log('info', f'default scenario {name!r} loaded '
                              f'({sc.terrain.grid.shape[0]} x {sc.terrain.grid.shape[1]} cells)')
        except KinoplanError as exc:
            base = snap = None
            err = exc.message
        except Exception as exc:   # a thread must not die silently
            base = snap = None
            err = f'{type(exc).__name__}: {exc}'
        if err:
            self._log('error', f'default scenario {name!r} failed to load: {err}')
        with self._default_lock:
            if self._default_name == name:
                self._default, self._default_base, self._default_error = snap, base, err
                self._default_ready.set()

    def default_snapshot(self, timeout: float | None = None,
                         cancel=None) -> TerrainSnapshot | None:
        """The loaded default scenario (waits for the loader), or None.

        :param cancel: callable; when it returns True the wait ends early (result None)
        """
        if cancel is None:
            self._default_ready.wait(timeout)
        else:
            end = None if timeout is None else time.monotonic() + timeout
            while not self._default_ready.wait(0.05):
                if cancel() or (end is not None and time.monotonic() > end):
                    break
        return self._default

    # -- current terrain ----------------------------------------------------------------------
    def current(self, cancel=None) -> TerrainSnapshot:
        """The terrain a new plan uses.

        :param cancel: callable; while the default scenario still loads, True ends the wait
            with code 253 (CANCELED)
        :raises KinoplanError: code 251 when no map arrived and no default scenario is usable
        """
        snap = self._cloud
        if snap is not None:
            return snap
        name = self._get_config().node.default_scenario
        if not name:
            raise KinoplanError('no terrain received on ~/terrain and node.default_scenario is '
                                'empty', ErrorCode.NO_TERRAIN)
        snap = self.default_snapshot(cancel=cancel)
        if snap is None and cancel is not None and cancel():
            raise KinoplanError('cancelled on request (while the default scenario loaded)',
                                ErrorCode.CANCELED)
        if snap is None:
            raise KinoplanError(f'no terrain received and the default scenario {name!r} is '
                                f'unusable: {self._default_error}', ErrorCode.NO_TERRAIN)
        return snap

    def peek(self) -> TerrainSnapshot | None:
        """The current terrain without waiting or raising (for diagnostics)."""
        return self._cloud or (self._default if self._default_ready.is_set() else None)

    # -- maps ---------------------------------------------------------------------------------
    def limits(self) -> CloudLimits:
        """Decoding limits from the current configuration."""
        c = self._get_config()
        return CloudLimits(frame=c.node.global_frame, bin_resolution=c.node.terrain_resolution,
                           max_cells=min(c.node.max_terrain_cells, c.terrain.max_cells),
                           mu_static=c.terrain.mu_static,
                           mu_kinetic=c.terrain.mu_kinetic,
                           max_classes=c.node.max_region_classes)

    def _build(self, arrays: CloudGrid, mask: OccupancyMask | None):
        from rover_kinoplan.terrain import build_terrain
        trav = None
        if mask is not None:
            trav = mask.on_grid(arrays.elevation.shape, arrays.resolution, arrays.origin)
        terrain = build_terrain(arrays.elevation, arrays.resolution, arrays.origin,
                                labels=arrays.labels, classes=arrays.classes or None,
                                traversability=trav, config=self._get_config().terrain)
        # no fcl world here: a received map carries no obstacles (the traversability mask is
        # occupancy, which the search handles), so the plan's body check never builds one
        return terrain

    def _guarded(self, what: str, fn) -> bool:
        t0 = time.perf_counter()
        try:
            fn()
        except KinoplanError as exc:
            return self._reject(f'{what} rejected: {exc.message}')
        except MemoryError:
            return self._reject(f'{what} rejected: out of memory while building the terrain')
        except Exception as exc:     # keep the node alive and the previous terrain in use
            return self._reject(f'{what} rejected: internal error {type(exc).__name__}: {exc}')
        with self.counters.lock:
            self.counters.accepted += 1
            self.counters.last_ingest_s = time.perf_counter() - t0
        return True

    def _reject(self, text: str) -> bool:
        with self.counters.lock:
            self.counters.rejected += 1
            self.counters.last_rejection = text
        self._log('error', text + ' (previous terrain kept)')
        return False

    def on_cloud(self, msg) -> bool:
        """Decode, build and swap in a terrain cloud.

        :return: True when accepted; False when rejected (error logged, counter raised)
        """
        def work():
            arrays = cloud_to_arrays(msg, self.limits())
            terrain = self._build(arrays, self._mask)
            self._cloud = TerrainSnapshot(terrain, 'cloud', _stamp(arrays.stamp),
                                          time.monotonic(), arrays)
            ny, nx = arrays.elevation.shape
            self._log('info', f'terrain accepted: {ny} x {nx} cells at {arrays.resolution:g} m '
                              f'({"organised" if arrays.organised else "binned"})')
        return self._guarded('terrain cloud', work)

    @staticmethod
    def _masked(terrain, mask: OccupancyMask):
        """Rebuild a terrain (e.g. a built-in scenario) with a traversability mask."""
        from rover_kinoplan.terrain import build_terrain
        from rover_kinoplan.terrain.regions import DEFAULT_LABEL
        g, reg = terrain.grid, terrain.regions
        out = build_terrain(g.elevation, g.resolution, g.origin, labels=reg.labels,
                            classes={k: c for k, c in reg.classes.items() if k != DEFAULT_LABEL},
                            default=reg.classes[DEFAULT_LABEL], obstacles=terrain.obstacles,
                            traversability=mask.on_grid(g.shape, g.resolution, g.origin),
                            config=terrain.config)
        # no fcl pre-build: the plan's final body check builds ``obstacle_world`` from the
        # scenario's obstacles alone on first use, well under a millisecond per obstacle
        # (0.2 ms for narrow_passage's three; the first ``import fcl`` of the process adds
        # ~10 ms) against plans of seconds, so it may as well happen on the planning thread;
        # the terrain-sphere world is never needed here
        return out

    def on_traversability(self, msg) -> bool:
        """Decode a traversability grid; rebuild the current terrain with it.

        The grid applies to the received cloud (and to later clouds), else to the loaded
        default scenario; a new grid replaces the previous one (it is applied to the terrain
        as it came, never on top of an earlier mask).

        :return: True when accepted
        """
        def work():
            c = self._get_config()
            mask = occupancy_to_mask(msg, c.node.global_frame,
                                     min(c.node.max_terrain_cells, c.terrain.max_cells))
            snap = self._cloud
            if snap is not None and snap.arrays is not None:
                terrain = self._build(snap.arrays, mask)
                self._cloud = TerrainSnapshot(terrain, 'cloud', snap.stamp, time.monotonic(),
                                              snap.arrays)
            elif self._default_base is not None:
                base = self._default_base
                masked = dataclasses.replace(base, terrain=self._masked(base.terrain, mask),
                                             received=time.monotonic())
                with self._default_lock:
                    if self._default_base is base:
                        self._default = masked
            self._mask = mask
        return self._guarded('traversability grid', work)

