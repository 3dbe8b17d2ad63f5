"""Index constants of the packed arrays shared by every physics kernel.

Compiled code sees the rover model, the terrain and the state only as numpy arrays; this
module names the slots of those arrays.  Everything is a plain ``int`` so numba folds it into
the machine code as a constant.

Model parameter vector ``P`` (float64, length :data:`P_SIZE`): scalar ``P_*`` slots, then
per-axle slots ``P_AXLE_X + a`` (a < :data:`MAX_AXLES`).

State = one float64 vector ``xs`` and one int64 vector ``xi``; their lengths depend on the number
of axles and on the particle capacity, so offsets are computed per model by :func:`state_sizes`
and stored in ``P`` (``P_OFF_*``).  Fixed-position float slots:

====================  ===================================================================
``S_T``               simulated time [s]
``S_BODY`` + 0..12    main body: position (3) [m], quaternion w,x,y,z (4), velocity (3)
                      [m/s], angular velocity in world axes (3) [rad/s]
``S_AXLE`` + 13·a     axle a (front first), same 13-slot rigid-body layout
====================  ===================================================================

After the axles (offsets ``P_OFF_*``): wheel spin angle/rate (2 per wheel), sticky tangential
spring elongation (3 per wheel, world axes [m]), per-wheel outputs (``W_*``, :data:`W_SIZE`
per wheel), body outputs (``B_*``), particle table (:data:`PT_SIZE` floats per slot:
position (3), velocity (3)).

Int slots: ``I_NACTIVE`` active particles, ``I_OVERFLOW`` particles refused for lack of
capacity, ``I_GRACE_L``/``I_GRACE_R`` steps without left/right contact, then per wheel
``I_BRAKE + w`` (1 = wheel held at zero rate), ``I_SLIDE + w`` (1 = sticky contact sliding),
then particle indices of the active slots.
"""

from __future__ import annotations

MAX_AXLES = 4
MAX_WHEELS = 2 * MAX_AXLES
RB = 13            # floats per rigid body

# ---- model parameter vector P ------------------------------------------------------------
_names = ['N_AXLES', 'N_WHEELS', 'DT', 'G',
          'BODY_M', 'BODY_IXX', 'BODY_IYY', 'BODY_IZZ',
          'AXLE_M', 'AXLE_IXX', 'AXLE_IYY', 'AXLE_IZZ', 'AXLE_Z', 'HALF_TRACK',
          'WHEEL_R', 'WHEEL_I',
          'K_CONTACT', 'C_CONTACT', 'K_STICKY', 'C_STICKY', 'V_STICK', 'V_REG',
          'K_PIV_H', 'C_PIV_H', 'K_PIV_V', 'C_PIV_V', 'PRELOAD',
          'K_ROLL', 'C_ROLL', 'K_PITCH', 'C_PITCH', 'K_YAW', 'C_YAW', 'K_STEER', 'C_STEER',
          'LIM_ROLL', 'LIM_PITCH', 'PHI_MAX', 'K_LIMIT',
          'BOX_HX', 'BOX_HY', 'BOX_HZ',
          'ROLL_MAX', 'PITCH_MAX', 'V_MAX', 'V_TOL', 'YAW_RATE_MAX', 'SLIP_LONG_MAX',
          'SLIP_LAT_MAX', 'U_MAX', 'GRACE_STEPS',
          'CAPACITY', 'WAKE_FORCE', 'REST_DISP', 'REST_SPEED', 'STEPS_PER_TICK',
          'OFF_SPIN', 'OFF_STICK', 'OFF_WOUT', 'OFF_BOUT', 'OFF_PART', 'XS_SIZE', 'XI_SIZE']
for _i, _n in enumerate(_names):
    globals()['P_' + _n] = _i
P_AXLE_X = len(_names)              # body-frame x of axle a's pivot [m], a = 0 (front) ...
P_SIZE = P_AXLE_X + MAX_AXLES

# ---- float state xs --------------------------------------------------------------------
S_T = 0
S_BODY = 1
S_AXLE = S_BODY + RB
# rigid-body sub-offsets
RB_P, RB_Q, RB_V, RB_W = 0, 3, 7, 10

# per-wheel outputs (W_SIZE floats per wheel, at OFF_WOUT + W_SIZE*w)
W_N = 0          # normal force magnitude [N]
W_CONTACT = 1    # 1.0 in contact, else 0.0
W_SLIP_LONG = 2  # longitudinal slip velocity of the patch [m/s]
W_SLIP_LAT = 3   # lateral slip velocity of the patch [m/s]
W_TY = 4         # terrain torque about the wheel axle T_y [N*m]
W_MU_S = 5       # static friction under the patch [-]
W_MU_K = 6       # kinetic friction under the patch [-]
W_PX = 7         # patch point x, y, z [m] (7, 8, 9)
W_FT = 10        # tangential friction force magnitude [N]
W_SIZE = 11

# body outputs (at OFF_BOUT)
B_V = 0          # forward speed of C_A along the body x axis [m/s]
B_OMEGA = 1      # yaw rate (world z component of the body angular velocity) [rad/s]
B_YAW = 2
B_ROLL = 3
B_PITCH = 4
B_SIZE = 5

PT_SIZE = 6      # particle slot: position (3), velocity (3)

# ---- int state xi ------------------------------------------------------------------------
I_NACTIVE = 0
I_OVERFLOW = 1
I_GRACE_L = 2
I_GRACE_R = 3
I_BRAKE = 4
I_SLIDE = I_BRAKE + MAX_WHEELS
I_PART = I_SLIDE + MAX_WHEELS

# ---- terrain scalar vector tp -------------------------------------------------------------
T_X0, T_Y0, T_RES, T_NX, T_NY, T_SPHERE_R, T_NPART, T_NOBS, T_BOUND_W = range(9)
T_SIZE = 9
# sphere rows sph (n, 7): centre x, y, z, mu_s, mu_k, then two bounds over the (2W+1)^2
# samples around this one (W = tp[T_BOUND_W]): the highest sphere centre z (+inf where a
# particle may move) and the largest horizontal offset of a sphere centre from its sample;
# sphi (n, 3): valid, sticky, particle
SPH_MU_S, SPH_MU_K, SPH_ZB, SPH_OFFB = 3, 4, 5, 6
SPH_SIZE = 7
SPI_VALID, SPI_STICKY, SPI_PART = 0, 1, 2
# particle rows part (p, 6): rest x, y, z, mass, anchor stiffness, anchor damping
PA_M, PA_K, PA_C = 3, 4, 5
# obstacle rows obs (n, 8): coarse disc cx, cy, r, top z, first fine disc, number of fine discs,
# first footprint vertex, number of vertices (vertices are rows of obs_fine after the discs)
OB_TOP, OB_FIRST, OB_COUNT, OB_POLY, OB_NPOLY = 3, 4, 5, 6, 7
OB_SIZE = 8

# ---- violation codes (order = evaluation order) ------------------------------------------
VIOLATION_NAMES = ('off_map', 'collision', 'roll', 'pitch', 'contact_left', 'contact_right',
                   'speed', 'yaw_rate', 'slip_long', 'slip_lat', 'torque')
V_OFF_MAP, V_COLLISION, V_ROLL, V_PITCH, V_CONTACT_L, V_CONTACT_R, V_SPEED, V_YAW_RATE, \
    V_SLIP_LONG, V_SLIP_LAT, V_TORQUE = range(len(VIOLATION_NAMES))
N_VIOLATIONS = len(VIOLATION_NAMES)


def state_sizes(n_axles: int, capacity: int) -> dict[str, int]:
    """Offsets and lengths of the state vectors for a rover.

    :param n_axles: number of axles (2..4)
    :param capacity: particle slots
    :return: ``{'spin', 'stick', 'wout', 'bout', 'part', 'xs', 'xi'}`` offsets / sizes
    """
    nw = 2 * n_axles
    spin = S_AXLE + RB * n_axles
    stick = spin + 2 * nw
    wout = stick + 3 * nw
    bout = wout + W_SIZE * nw
    part = bout + B_SIZE
    xs = part + PT_SIZE * capacity
    xi = I_PART + capacity
    return dict(spin=spin, stick=stick, wout=wout, bout=bout, part=part, xs=xs, xi=xi)
