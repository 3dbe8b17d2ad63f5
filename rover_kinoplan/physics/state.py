"""Dynamic rover state (MuJoCo's Data): two flat arrays plus named views.

The whole simulation state — rigid bodies, wheel spins, sticky-contact anchors and per-wheel
outputs — lives in one float64 vector ``xs`` and one int64 vector ``xi`` (layout in
:mod:`.layout`), so :meth:`RoverState.copy` is two small array copies.  The terrain holds no
simulation state (soil is a per-wheel model, :mod:`.contact`), so search branches share it.
"""

from __future__ import annotations

import numpy as np

from rover_kinoplan.physics import layout as L


class RoverState:
    """One simulated state of the rover.

    :param model: the :class:`~.model.RoverModel` the arrays belong to
    :param xs: float state (XS_SIZE,)
    :param xi: int state (XI_SIZE,)
    """

    __slots__ = ('model', 'xs', 'xi')

    def __init__(self, model, xs: np.ndarray, xi: np.ndarray):
        self.model = model
        self.xs = xs
        self.xi = xi

    def copy(self) -> 'RoverState':
        """Independent copy (two array copies)."""
        return RoverState(self.model, self.xs.copy(), self.xi.copy())

    @property
    def nbytes(self) -> int:
        """Memory of the state arrays [bytes]."""
        return int(self.xs.nbytes + self.xi.nbytes)

    # ---- body -------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return float(self.xs[L.S_T])

    def _bout(self, k: int) -> float:
        return float(self.xs[self.model.sizes['bout'] + k])

    def pose(self) -> tuple[float, float, float, float, float, float]:
        """(x, y, z, yaw, roll, pitch) of frame F_A [m, rad]."""
        p = self.xs[L.S_BODY + L.RB_P:L.S_BODY + L.RB_P + 3]
        return (float(p[0]), float(p[1]), float(p[2]), self._bout(L.B_YAW),
                self._bout(L.B_ROLL), self._bout(L.B_PITCH))

    @property
    def position(self) -> np.ndarray:
        """Body reference point C_A (3,) [m]."""
        return self.xs[L.S_BODY + L.RB_P:L.S_BODY + L.RB_P + 3].copy()

    @property
    def quaternion(self) -> np.ndarray:
        """Body orientation (w, x, y, z)."""
        return self.xs[L.S_BODY + L.RB_Q:L.S_BODY + L.RB_Q + 4].copy()

    @property
    def velocity(self) -> np.ndarray:
        """Body linear velocity, world axes (3,) [m/s]."""
        return self.xs[L.S_BODY + L.RB_V:L.S_BODY + L.RB_V + 3].copy()

    @property
    def v(self) -> float:
        """Forward speed of C_A along the body x axis [m/s]."""
        return self._bout(L.B_V)

    @property
    def omega(self) -> float:
        """Yaw rate θ̇ (world z component of the body angular velocity) [rad/s]."""
        return self._bout(L.B_OMEGA)

    def axle(self, a: int) -> np.ndarray:
        """The 13 rigid-body slots of axle ``a`` (copy)."""
        o = L.S_AXLE + L.RB * a
        return self.xs[o:o + L.RB].copy()

    # ---- wheels -----------------------------------------------------------------------
    def _wheel(self, k: int) -> np.ndarray:
        nw = self.model.n_wheels
        o = self.model.sizes['wout']
        return self.xs[o + k:o + L.W_SIZE * nw:L.W_SIZE].copy()

    @property
    def normal_force(self) -> np.ndarray:
        """Normal force N_j per wheel (2·n_a,) [N]."""
        return self._wheel(L.W_N)

    @property
    def in_contact(self) -> np.ndarray:
        """Contact flag per wheel (2·n_a,) bool."""
        return self._wheel(L.W_CONTACT) > 0.5

    @property
    def slip_long(self) -> np.ndarray:
        """Longitudinal slip velocity of each wheel patch (2·n_a,) [m/s]."""
        return self._wheel(L.W_SLIP_LONG)

    @property
    def slip_lat(self) -> np.ndarray:
        """Lateral slip velocity of each wheel patch (2·n_a,) [m/s]."""
        return self._wheel(L.W_SLIP_LAT)

    @property
    def terrain_torque(self) -> np.ndarray:
        """Terrain torque about each wheel axle T_j,y (2·n_a,) [N·m]."""
        return self._wheel(L.W_TY)

    @property
    def mu_static(self) -> np.ndarray:
        """Static friction under each patch (2·n_a,) [-]."""
        return self._wheel(L.W_MU_S)

    @property
    def mu_kinetic(self) -> np.ndarray:
        """Kinetic friction under each patch (2·n_a,) [-]."""
        return self._wheel(L.W_MU_K)

    @property
    def friction_force(self) -> np.ndarray:
        """Tangential friction force magnitude per wheel (2·n_a,) [N]."""
        return self._wheel(L.W_FT)

    @property
    def patch_point(self) -> np.ndarray:
        """Contact patch point per wheel (2·n_a, 3) [m] (zeros without contact)."""
        return np.stack([self._wheel(L.W_PX + k) for k in range(3)], axis=1)

    @property
    def wheel_rate(self) -> np.ndarray:
        """Wheel spin rates θ̇_j (2·n_a,) [rad/s]; positive drives forward."""
        o = self.model.sizes['spin']
        return self.xs[o + 1:o + 2 * self.model.n_wheels:2].copy()

    @property
    def wheel_angle(self) -> np.ndarray:
        """Wheel spin angles θ_j (2·n_a,) [rad]."""
        o = self.model.sizes['spin']
        return self.xs[o:o + 2 * self.model.n_wheels:2].copy()

    @property
    def brakes(self) -> np.ndarray:
        """Per-wheel brake flags (2·n_a,) bool (True: held at zero rate)."""
        return self.xi[L.I_BRAKE:L.I_BRAKE + self.model.n_wheels] != 0

    def set_brakes(self, on) -> None:
        """Set the brake flag of every wheel (bool or (2·n_a,) bools)."""
        self.xi[L.I_BRAKE:L.I_BRAKE + self.model.n_wheels] = np.broadcast_to(
            np.asarray(on, dtype=bool), (self.model.n_wheels,)).astype(np.int64)

    def __repr__(self) -> str:
        x, y, z, yaw, roll, pitch = self.pose()
        return (f'RoverState(t={self.t:.3f}, x={x:.3f}, y={y:.3f}, z={z:.3f}, yaw={yaw:.3f}, '
                f'roll={roll:.3f}, pitch={pitch:.3f}, v={self.v:.3f}, omega={self.omega:.3f})')
