"""Index constants of the packed arrays shared by every physics kernel.

Compiled code sees the rover model, the terrain and the state only as numpy arrays; this
module names the slots of those arrays.  Everything is a plain ``int`` so numba folds it into
the machine code as a constant.

Model parameter vector ``P`` (float64, length :data:`P_SIZE`): scalar ``P_*`` slots, then
per-axle slots ``P_AXLE_X + a`` (a < :data:`MAX_AXLES`).

State = one float64 vector ``xs`` and one int64 vector ``xi``; the length of ``xs`` depends on
the number of axles, so offsets are computed per model by :func:`state_sizes`
and stored in ``P`` (``P_OFF_*``).  Fixed-position float slots:

====================  ===================================================================
``S_T``               simulated time [s]
``S_BODY`` + 0..12    main body: position (3) [m], quaternion w,x,y,z (4), velocity (3)
                      [m/s], angular velocity in world axes (3) [rad/s]
``S_AXLE`` + 13·a     axle a (front first), same 13-slot rigid-body layout
====================  ===================================================================

After the axles (offsets ``P_OFF_*``): wheel spin angle/rate (2 per wheel), sticky tangential
spring elongation (3 per wheel, world axes [m]), per-wheel outputs (``W_*``, :data:`W_SIZE`
per wheel), body outputs (``B_*``).

Int slots: ``I_GRACE_L``/``I_GRACE_R`` steps without left/right contact, ``I_HOLD`` (settling:
sticky contacts hold), then per wheel ``I_BRAKE + w`` (1 = wheel held at zero rate),
``I_SLIDE + w`` (1 = sticky contact sliding).
"""

from __future__ import annotations

MAX_AXLES = 4
MAX_WHEELS = 2 * MAX_AXLES
RB = 13            # floats per rigid body

# ---- model parameter vector P ------------------------------------------------------------
P_N_AXLES = 0           # number of axles n_a
P_N_WHEELS = 1          # number of wheels 2 n_a
P_DT = 2                # physics step δt [s]
P_G = 3                 # gravity [m/s²]
P_BODY_M = 4            # body mass [kg]
P_BODY_IXX = 5          # body inertia about x [kg·m²]
P_BODY_IYY = 6          # body inertia about y [kg·m²]
P_BODY_IZZ = 7          # body inertia about z [kg·m²]
P_AXLE_M = 8            # axle mass with its wheels [kg]
P_AXLE_IXX = 9          # axle inertia about x [kg·m²]
P_AXLE_IYY = 10         # axle inertia about y [kg·m²]
P_AXLE_IZZ = 11         # axle inertia about z [kg·m²]
P_AXLE_Z = 12           # body-frame z of the axle centres [m]
P_HALF_TRACK = 13       # half the track d/2 [m]
P_WHEEL_R = 14          # wheel radius R [m]
P_WHEEL_I = 15          # wheel spin inertia [kg·m²]
P_K_CONTACT = 16        # contact stiffness [N/m]
P_C_CONTACT = 17        # contact damping [N·s/m]
P_K_STICKY = 18         # sticky tangential stiffness at the nominal wheel load [N/m]
P_C_STICKY = 19         # sticky tangential damping at the nominal wheel load [N·s/m]
P_V_STRIBECK = 20       # Stribeck speed of sticky friction [m/s]
P_V_REG = 21            # friction regularisation speed [m/s]
P_K_PIV_H = 22          # pivot stiffness, horizontal [N/m]
P_C_PIV_H = 23          # pivot damping, horizontal [N·s/m]
P_K_PIV_V = 24          # pivot stiffness, vertical (suspension) [N/m]
P_C_PIV_V = 25          # pivot damping, vertical [N·s/m]
P_PRELOAD = 26          # pivot preload m_b g / n_a [N]
P_K_ROLL = 27           # axle roll stiffness [N·m/rad]
P_C_ROLL = 28           # axle roll damping [N·m·s/rad]
P_K_PITCH = 29          # axle pitch stiffness [N·m/rad]
P_C_PITCH = 30          # axle pitch damping [N·m·s/rad]
P_K_YAW = 31            # yaw stiffness of the middle/rear axles [N·m/rad]
P_C_YAW = 32            # yaw damping of the middle/rear axles [N·m·s/rad]
P_K_STEER = 33          # centring stiffness of the front axle yaw [N·m/rad]
P_C_STEER = 34          # damping of the front axle yaw [N·m·s/rad]
P_LIM_ROLL = 35         # axle roll travel relative to the body [rad]
P_LIM_PITCH = 36        # axle pitch travel relative to the body [rad]
P_PHI_MAX = 37          # front axle yaw (steering) bound φ_max [rad]
P_K_LIMIT = 38          # stiffness of the joint-limit springs [N·m/rad]
P_BOX_HX = 39           # body box half length [m]
P_BOX_HY = 40           # body box half width [m]
P_BOX_HZ = 41           # body box half height [m]
P_ROLL_MAX = 42         # roll bound [rad]
P_PITCH_MAX = 43        # pitch bound [rad]
P_V_MAX = 44            # speed bound V_max [m/s]
P_V_TOL = 45            # speed tolerance of the check [m/s]
P_YAW_RATE_MAX = 46     # yaw-rate bound [rad/s]
P_SLIP_LONG_MAX = 47    # tick-mean longitudinal slip bound [m/s]
P_SLIP_LAT_MAX = 48     # tick-mean lateral slip bound [m/s]
P_U_MAX = 49            # wheel torque bound [N·m]
P_GRACE_STEPS = 50      # steps a side may lose contact [-]
P_N_REF = 51            # nominal wheel load M g / (2 n_a) [N]: sticky stiffness reference
P_STEPS_PER_TICK = 52   # physics steps per control tick [-]
P_OFF_SPIN = 53         # xs offset: wheel spin angle and rate
P_OFF_STICK = 54        # xs offset: sticky spring elongations
P_OFF_WOUT = 55         # xs offset: per-wheel outputs (W_*)
P_OFF_BOUT = 56         # xs offset: body outputs (B_*)
P_XS_SIZE = 57          # length of xs
P_XI_SIZE = 58          # length of xi
P_WHEEL_W = 59          # wheel width b [m] (soil footprint)
P_CLEAR_MIN = 60        # body clearance bound of the collision constraint [m] (0; > 0 in search)
P_AXLE_X = 61           # body-frame x of axle a's pivot [m] at P_AXLE_X + a, a = 0 (front) ...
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

# ---- int state xi ------------------------------------------------------------------------
I_GRACE_L = 0
I_GRACE_R = 1
I_HOLD = 2       # 1 = sticky contacts cannot break away (only while init() settles a rover)
I_BRAKE = 3
I_SLIDE = I_BRAKE + MAX_WHEELS
XI_SIZE = I_SLIDE + MAX_WHEELS

# ---- terrain scalar vector tp -------------------------------------------------------------
T_X0, T_Y0, T_RES, T_NX, T_NY, T_SPHERE_R, T_NOBS, T_BOUND_W = range(8)
T_SIZE = 8
# sphere rows sph (n, 5): centre x, y, z, then two bounds over the (2W+1)^2 samples around
# this one (W = tp[T_BOUND_W]): the highest sphere centre z and the largest horizontal offset
# of a sphere centre from its sample; sphi (n, 2): valid, sticky
SPH_ZB, SPH_OFFB = 3, 4
SPH_SIZE = 5
SPI_VALID, SPI_STICKY = 0, 1
# surface rows surf (n, 5): elevation z [m] (NaN: unknown), mu_s, mu_k, soil modulus k_s
# [N/m^3] (0: rigid ground), soil damping c_s [N*s/m^3]
SF_Z, SF_MU_S, SF_MU_K, SF_SOIL_K, SF_SOIL_C = range(5)
SF_SIZE = 5
# obstacle rows obs (n, 8): coarse disc cx, cy, r, top z, first fine disc, number of fine discs,
# first footprint vertex, number of vertices (vertices are rows of obs_fine after the discs)
OB_TOP, OB_FIRST, OB_COUNT, OB_POLY, OB_NPOLY = 3, 4, 5, 6, 7
OB_SIZE = 8

# ---- violation codes (order = evaluation order) ------------------------------------------
# 'numerical' (a non-finite state) is judged before the others but numbered last, so that the
# older codes keep their numbers
VIOLATION_NAMES = ('off_map', 'collision', 'roll', 'pitch', 'contact_left', 'contact_right',
                   'speed', 'yaw_rate', 'slip_long', 'slip_lat', 'torque', 'numerical')
V_OFF_MAP, V_COLLISION, V_ROLL, V_PITCH, V_CONTACT_L, V_CONTACT_R, V_SPEED, V_YAW_RATE, \
    V_SLIP_LONG, V_SLIP_LAT, V_TORQUE, V_NUMERICAL = range(len(VIOLATION_NAMES))
N_VIOLATIONS = len(VIOLATION_NAMES)


def state_sizes(n_axles: int) -> dict[str, int]:
    """Offsets and lengths of the state vectors for a rover.

    :param n_axles: number of axles (2..4)
    :return: ``{'spin', 'stick', 'wout', 'bout', 'xs', 'xi'}`` offsets / sizes
    """
    nw = 2 * n_axles
    spin = S_AXLE + RB * n_axles
    stick = spin + 2 * nw
    wout = stick + 3 * nw
    bout = wout + W_SIZE * nw
    xs = bout + B_SIZE
    return dict(spin=spin, stick=stick, wout=wout, bout=bout, xs=xs, xi=XI_SIZE)
