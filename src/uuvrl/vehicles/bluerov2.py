"""BlueROV2 Heavy (the paper's tank vehicle, section 6) on the general 6-DOF model.

Parameters: von Benzon, Sorensen, Uth, Jouffroy, Liniger, Pedersen (2022), "An Open-Source
Benchmark Simulator: Control of a BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 10(12):1898,
Table A1 (cited below as [vB22]). The public ports of that benchmark carry the same numbers and
were used to check each one: [P1] the MATLAB script "BlueROV2 Heavy Configuration
Specifications" (the benchmark's parameter block), [P2] ViktorNfa/bluerov2_dynamics
``BlueROV2.py`` ("from the paper's Table A1"), [P3] AndreasKing-Goks/0_THESIS
``RESULTS/Util/BlueROV2_param.m`` (cites [vB22]). Where they differ it is said at the number.
Table and reasons: ``docs/vehicles.md``.

Thrusters: ArduSub "vectored 6DOF" frame (BlueROV2 Heavy) motor numbering; motors 1-4
horizontal at 45 deg, 5-8 vertical. Positions and directions are those of [vB22] (as in [P2]).
Positive thrust pushes along the direction vector; the vertical thrusters push the vehicle up
(body -z) for positive thrust. ArduSub's mixer (``AP_Motors6DOF.cpp``, ``SUB_FRAME_VECTORED_6DOF``)
uses the opposite sign on every motor: its positive motor output is our negative thrust
(:data:`ARDUSUB_MOTOR_SIGN`), which the tests check against its factor table.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from uuvrl.thrusters import T200Curve
from uuvrl.vehicles.base import Vehicle
from uuvrl.vehicles.rigid_body import RigidBodyParams, rigid_body_vehicle

# --- environment of [vB22] Table A1 -----------------------------------------------------------
G_MPS2 = 9.82
"""Gravity used by [vB22] Table A1 (and [P1], [P2]; [P3] uses 9.81), m/s^2."""
RHO_KGPM3 = 1000.0
"""Water density of [vB22] (fresh water, tank; [P1], [P2]; [P3] uses 999.7), kg/m^3."""

# --- rigid body -------------------------------------------------------------------------------
MASS_KG = 13.5  # [vB22] Table A1 m; [P1], [P2], [P3] agree
VOLUME_M3 = 0.0134  # [vB22] Table A1 displaced volume; [P1], [P2], [P3] agree
INERTIA_KGM2 = (0.26, 0.23, 0.37)  # [vB22] Table A1 Ix, Iy, Iz; [P1], [P2], [P3] agree
R_G_M = (0.0, 0.0, 0.0)  # [vB22] Table A1 r_g (CG at the body origin); [P1], [P2], [P3] agree
R_B_M = (0.0, 0.0, -0.01)  # [vB22] Table A1 r_b (CB 1 cm above CG); [P1], [P2], [P3] agree

# --- hydrodynamics (positive magnitudes: -X_udot, -X_u, -X_u|u|, ...) -------------------------
# [vB22] Table A1 added mass X_udot..N_rdot = 6.36, 7.12, 18.68, 0.189, 0.135, 0.222 (kg, kg m^2);
# [P1] and [P2] give the same; [P3] gives more digits, 6.3567, 7.1206, 18.6863, 0.1858, 0.1348,
# 0.2215, which round to the same numbers except K_pdot (0.186 vs 0.189). We take the published
# table's 0.189 (two of three ports; the paper is the reference, [P3]'s digits are unexplained).
ADDED_MASS = (6.36, 7.12, 18.68, 0.189, 0.135, 0.222)
# [vB22] Table A1 linear damping X_u..N_r (N s/m, N m s/rad); [P1], [P2], [P3] agree
D_LIN = (13.7, 0.0, 33.0, 0.0, 0.8, 0.0)
# [vB22] Table A1 quadratic damping X_u|u|..N_r|r| (N s^2/m^2, N m s^2/rad^2); [P1], [P2] agree,
# [P3] writes K_p|p| = 1.192, M_q|q| = 0.470, N_r|r| = 1.500 (same to the table's digits)
D_QUAD = (141.0, 217.0, 190.0, 1.19, 0.47, 1.5)

# --- thrusters (ArduSub motor order) ----------------------------------------------------------
# [vB22] places the horizontal thrusters at Rz(a) [0.156, 0.111, 0.085] m and the vertical ones at
# Rz(a) [0.12, 0.218, 0] m with rotation angles a = (0, 5.05, 1.91, pi) and (0, 4.15, 1.01, pi) rad
# ([P2]). Those angles are the mirror images of the first thruster rounded to 2 decimals
# (e.g. 2 pi - 2 atan2(0.111, 0.156) = 5.047), so we write the exact mirror positions: the layout
# is then exactly symmetric (equal vertical thrusts give pure heave, to rounding).
_H = (0.156, 0.111, 0.085)
_V = (0.12, 0.218, 0.0)
THRUSTER_POSITIONS_M = np.array([
    [_H[0], _H[1], _H[2]],  # 1 front right (horizontal)
    [_H[0], -_H[1], _H[2]],  # 2 front left
    [-_H[0], _H[1], _H[2]],  # 3 rear right
    [-_H[0], -_H[1], _H[2]],  # 4 rear left
    [_V[0], _V[1], _V[2]],  # 5 front right (vertical)
    [_V[0], -_V[1], _V[2]],  # 6 front left
    [-_V[0], _V[1], _V[2]],  # 7 rear right
    [-_V[0], -_V[1], _V[2]],  # 8 rear left
])
_S = 1.0 / math.sqrt(2.0)
# [vB22] / [P2]: e1 = [1, -1, 0]/sqrt 2 rotated by (0, pi/2, 3 pi/2, pi) for motors 1-4; 5-8 up.
THRUSTER_DIRECTIONS = np.array([
    [_S, -_S, 0.0],
    [_S, _S, 0.0],
    [-_S, -_S, 0.0],
    [-_S, _S, 0.0],
    [0.0, 0.0, -1.0],
    [0.0, 0.0, -1.0],
    [0.0, 0.0, -1.0],
    [0.0, 0.0, -1.0],
])

ARDUSUB_MOTOR_SIGN = np.full(8, -1.0)
"""ArduSub's normalised motor output (before ``MOT_n_DIRECTION``) per unit of our thrust sign:
ArduSub output = ``ARDUSUB_MOTOR_SIGN * sign(thrust)`` for each motor."""

ARDUSUB_VECTORED_6DOF_FACTORS = np.array([
    # roll, pitch, yaw, throttle, forward, lateral (ArduSub AP_Motors6DOF.cpp,
    # SUB_FRAME_VECTORED_6DOF, add_motor_raw_6dof arguments; throttle > 0 is climb)
    [0.0, 0.0, 1.0, 0.0, -1.0, 1.0],
    [0.0, 0.0, -1.0, 0.0, -1.0, -1.0],
    [0.0, 0.0, -1.0, 0.0, 1.0, 1.0],
    [0.0, 0.0, 1.0, 0.0, 1.0, -1.0],
    [1.0, -1.0, 0.0, -1.0, 0.0, 0.0],
    [-1.0, -1.0, 0.0, -1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, -1.0, 0.0, 0.0],
    [-1.0, 1.0, 0.0, -1.0, 0.0, 0.0],
])
"""ArduSub's mixer factors for the Heavy, rows = motors 1-8 (reference data for tests and the
hardware layer)."""


def bluerov2_heavy_params(
    g_mps2: float = G_MPS2, rho_kgpm3: float = RHO_KGPM3, mass_kg: float = MASS_KG,
    volume_m3: float = VOLUME_M3,
) -> RigidBodyParams:
    """[vB22] Table A1 as :class:`RigidBodyParams` (W = m g, B = rho g V).

    With the table's numbers W = 132.57 N and B = 131.59 N: the model is 0.98 N heavy (it sinks
    slowly), as the sources say; pass ``volume_m3`` (or ``mass_kg``) to trim it otherwise.
    """
    return RigidBodyParams(
        m=mass_kg,
        I_g=INERTIA_KGM2,
        added_mass=ADDED_MASS,
        D_lin=D_LIN,
        D_quad=D_QUAD,
        W=mass_kg * g_mps2,
        B=rho_kgpm3 * g_mps2 * volume_m3,
        r_g=R_G_M,
        r_b=R_B_M,
    )


def bluerov2_thrust_limit_n(volts: float = 16.0) -> float:
    """Symmetric per-thruster limit, N: the smaller magnitude of the T200's reverse and forward
    bollard thrust at ``volts`` (at 16 V: 39.9 N reverse vs 51.5 N forward, so 39.9 N)."""
    lo, hi = _t200().max_thrust_n(volts)
    return float(min(abs(lo), abs(hi)))


@functools.lru_cache(maxsize=1)
def _t200() -> T200Curve:
    return T200Curve()  # read once: the limit is asked for at every episode of a battery draw


def bluerov2_heavy(volts: float = 16.0, params: RigidBodyParams | None = None) -> Vehicle:
    """The BlueROV2 Heavy: [vB22] parameters, 8 thrusters in ArduSub order, T200 limit at ``volts``."""
    if not (math.isfinite(volts) and volts > 0):
        raise ValueError(f"volts must be a finite number > 0, got {volts!r}")
    return rigid_body_vehicle(
        name="bluerov2-heavy",
        params=params or bluerov2_heavy_params(),
        thruster_positions=THRUSTER_POSITIONS_M,
        thruster_directions=THRUSTER_DIRECTIONS,
        thrust_limit_n=bluerov2_thrust_limit_n(volts),
        description=(
            f"BlueROV2 Heavy, Fossen 6-DOF, von Benzon et al. 2022 Table A1, T200 at {volts:g} V"
        ),
    )


__all__ = [
    "ARDUSUB_MOTOR_SIGN",
    "ARDUSUB_VECTORED_6DOF_FACTORS",
    "THRUSTER_DIRECTIONS",
    "THRUSTER_POSITIONS_M",
    "bluerov2_heavy",
    "bluerov2_heavy_params",
    "bluerov2_thrust_limit_n",
]
