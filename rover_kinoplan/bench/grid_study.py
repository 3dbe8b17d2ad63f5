"""Grid study of the wheel–terrain contact: the same surfaces sampled at 0.025–0.2 m grids.

``python -m rover_kinoplan.bench.grid_study`` prints one row per grid (BENCHMARKS.md, "Accuracy
on any grid"): on flat rigid ground u = 2 N·m per wheel for 5 s (speed against the closed form
a·t, a = 2n_a·u/R / (M + 2n_a·I_y/R²), and the total wheel load over the last second), then
1 s of coasting; a braked rover sliding 1 s down a frictionless 20° incline (speed against
g·sin α·t); and the same drive on a wavy surface z = 0.05 m · sin(2πx / 2 m), whose bilinear
grid approximates the sine better as the grid gets finer.  Machine-independent: no timing.
"""

from __future__ import annotations

import math

import numpy as np

GRIDS = (0.025, 0.05, 0.1, 0.2)


def _terrain(res: float, size, height, mu: float = 0.8, sticky: bool = True):
    from rover_kinoplan.physics import pack_terrain
    from rover_kinoplan.terrain import build_terrain
    nx, ny = int(round(size[0] / res)) + 1, int(round(size[1] / res)) + 1
    x = np.arange(nx) * res
    el = np.tile(height(x), (ny, 1))
    ground = dict(name='ground', mu_static=mu, mu_kinetic=mu, sticky=sticky)
    return pack_terrain(build_terrain(el, res, default=ground))


def row(res: float) -> dict:
    """The study at one grid.

    :param res: grid resolution [m]
    :return: ``flat_speed_error`` [-], ``flat_load_min``/``max`` [N], ``coast_decel`` [m/s²],
        ``slide_speed_error`` [-], ``wavy_speed`` [m/s], ``wavy_load_min``/``max`` [N]
    """
    from rover_kinoplan.physics import build_model, init, rollout
    from rover_kinoplan.types import Pose2D
    m = build_model()
    rv, g = m.rover, m.physics.gravity
    nw = m.n_wheels
    a = nw * 2.0 / rv.wheel_radius / (rv.total_mass + nw * rv.wheel_inertia / rv.wheel_radius ** 2)
    out = {}
    for name, height in (('flat', lambda x: 0.0 * x),
                         ('wavy', lambda x: 0.05 * np.sin(2.0 * np.pi * x / 2.0))):
        packed = _terrain(res, (24.0, 4.0), height)
        s = init(m, packed, Pose2D(2.0, 2.0, 0.0))
        loads = []
        for k in range(500):
            rollout(m, packed, s, np.full((1, nw), 2.0), check=False, record=False)
            if k >= 400:
                loads.append(float(s.normal_force.sum()))
        out[f'{name}_load_min'], out[f'{name}_load_max'] = min(loads), max(loads)
        if name == 'flat':
            out['flat_speed_error'] = s.v / (5.0 * a) - 1.0
            v0 = s.v
            rollout(m, packed, s, np.zeros((100, nw)), check=False, record=False)
            out['coast_decel'] = v0 - s.v
        else:
            out['wavy_speed'] = s.v
    alpha = math.radians(20.0)
    packed = _terrain(res, (14.0, 3.0), lambda x: math.tan(alpha) * x, mu=0.0, sticky=False)
    s = init(m, packed, Pose2D(12.5, 1.5, 0.0), settle_time=0.3)
    rollout(m, packed, s, np.zeros((100, nw)), check=False, record=False, brake=True)
    out['slide_speed_error'] = float(np.linalg.norm(s.velocity)) / (g * math.sin(alpha)) - 1.0
    return out


def main() -> None:
    print('grid [m] | flat drive v(5 s) vs a t | flat load [N] | coast decel [m/s^2] | '
          '20 deg slide v(1 s) vs g sin a t | wavy v(5 s) [m/s] | wavy load [N]')
    for res in GRIDS:
        r = row(res)
        print(f'{res:g} | {100 * r["flat_speed_error"]:+.3f} % | {r["flat_load_min"]:.1f} .. '
              f'{r["flat_load_max"]:.1f} | {r["coast_decel"]:.5f} | '
              f'{100 * r["slide_speed_error"]:+.3f} % | {r["wavy_speed"]:.3f} | '
              f'{r["wavy_load_min"]:.0f} .. {r["wavy_load_max"]:.0f}', flush=True)


if __name__ == '__main__':
    main()
