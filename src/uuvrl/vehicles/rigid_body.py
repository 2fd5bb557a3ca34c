"""General 6-DOF marine-craft model (Fossen 2011, "Handbook of Marine Craft Hydrodynamics and
Motion Control"; equation numbers below are that edition's).

State ``x = [eta, nu] = [x, y, z, phi, theta, psi, u, v, w, p, q, r]`` (12,): NED position (m),
zyx Euler angles (rad), body linear velocity (m/s) and body angular velocity (rad/s).
Generalised force ``tau = [X, Y, Z, K, M, N]`` (N, N m) in body axes about the body origin CO.

Equations::

    eta_dot = J(eta) nu                                            (eq. 2.40, zyx Euler angles)
    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau        (ch. 7 and 8.3, relative velocity)
    M = M_RB + M_A,  C = C_RB + C_A,  D(nu_r) = D_lin + D_quad |nu_r|
    nu_r = nu - nu_c,  nu_c = [R(Theta)^T v_c_ned, 0, 0, 0]

Current: ``v_c_ned`` is irrotational (it has no angular part) and is treated as constant in the
NED frame at each derivative evaluation (its NED time derivative is neglected; the simulator
re-evaluates a time-varying profile at every RK4 stage, so slow variation is quasi-steady).
Its body-frame components still change as the vehicle turns, ``d/dt (R^T v_c) = -omega x (R^T v_c)``
(from ``R_dot = R S(omega)``). For such a current
``M_RB nu_dot + C_RB(nu) nu = M_RB nu_r_dot + C_RB(nu_r) nu_r`` holds exactly (Fossen 2011
Property 8.1, irrotational constant current; the identity holds for the product
``C_RB(nu) nu``, whatever parametrisation of C_RB), so the whole model is solved for ``nu_r_dot`` and
``nu_dot = nu_r_dot + [-omega x (R^T v_c), 0]``.

Signs: added mass, damping and inertia are given as positive magnitudes (``M_A = diag(-X_udot,
...)`` in Fossen's notation, so a ``Z_wdot`` entry here is ``-Z_wdot`` there, as in the paper's
Table 2 where it enters as ``m + Z_wdot``). Body axes x forward, y starboard, z down.

The small term functions (:func:`Smtrx`, :func:`J_eta`, :func:`M_RB_matrix`, :func:`m2c`,
:func:`D_matrix`, :func:`g_eta`) are plain numpy, one per term, for reading, building the packed
parameters and for tests. :func:`rigid_body_deriv` is the allocation-free compiled version the
simulator integrates; ``C_RB(nu_r) + C_A(nu_r) = m2c(M_RB + M_A, nu_r)`` because m2c is linear in
its matrix, so it evaluates one m2c on the total mass matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from uuvrl.vehicles.base import Vehicle

FloatArray = NDArray[np.float64]

STATE_NAMES: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
STATE_UNITS: tuple[str, ...] = ("m", "m", "m", "rad", "rad", "rad",
                                "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
TAU_NAMES: tuple[str, ...] = ("X", "Y", "Z", "K", "M", "N")


# ---------------------------------------------------------------------------------------------
# Term functions (numpy; one per term of the equations of motion)
# ---------------------------------------------------------------------------------------------


def Smtrx(a: FloatArray) -> FloatArray:
    """Skew-symmetric cross-product matrix, ``S(a) b = a x b`` (Fossen 2011 sec. 2.1). (3,) -> (3, 3)."""
    a = np.asarray(a, dtype=np.float64)
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def Rzyx(phi: float, theta: float, psi: float) -> FloatArray:
    """Body-to-NED rotation ``R(Theta) = Rz(psi) Ry(theta) Rx(phi)`` (Fossen 2011 eq. 2.18). (3, 3)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return np.array([
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi],
    ])


def Tzyx(phi: float, theta: float) -> FloatArray:
    """Euler-rate transform ``Theta_dot = T(Theta) omega`` (Fossen 2011 eq. 2.29); singular at
    theta = +/- pi/2. (3, 3)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    return np.array([
        [1.0, sphi * sth / cth, cphi * sth / cth],
        [0.0, cphi, -sphi],
        [0.0, sphi / cth, cphi / cth],
    ])


def J_eta(eta: FloatArray) -> FloatArray:
    """Kinematic transform ``eta_dot = J(eta) nu = diag(R, T) nu`` (Fossen 2011 eq. 2.40). (6,) -> (6, 6)."""
    out = np.zeros((6, 6))
    out[:3, :3] = Rzyx(eta[3], eta[4], eta[5])
    out[3:, 3:] = Tzyx(eta[3], eta[4])
    return out


def inertia_matrix(I_diag: Sequence[float], I_products: Sequence[float] = (0.0, 0.0, 0.0)) -> FloatArray:
    """Inertia tensor from ``(Ixx, Iyy, Izz)`` and ``(Ixy, Ixz, Iyz)`` (Fossen 2011 sec. 3.3), kg m^2."""
    ix, iy, iz = I_diag
    ixy, ixz, iyz = I_products
    return np.array([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]], dtype=np.float64)


def M_RB_matrix(m: float, r_g: FloatArray, I_g: FloatArray) -> FloatArray:
    """Rigid-body mass matrix about CO (Fossen 2011 eq. 3.44).

    ``m`` kg, ``r_g`` (3,) CG in body axes from CO (m), ``I_g`` (3, 3) inertia about CG (kg m^2);
    the inertia about CO is ``I_g - m S(r_g)^2`` (parallel-axis theorem). Returns (6, 6).
    """
    S = Smtrx(r_g)
    out = np.zeros((6, 6))
    out[:3, :3] = m * np.eye(3)
    out[:3, 3:] = -m * S
    out[3:, :3] = m * S
    out[3:, 3:] = np.asarray(I_g, dtype=np.float64) - m * S @ S
    return out


def m2c(M: FloatArray, nu: FloatArray) -> FloatArray:
    """Coriolis-centripetal matrix of a 6x6 mass matrix ("m2c": Fossen 2011 Theorem 3.2 for
    C_RB, sec. 6.3 for C_A).

    ``C(nu) = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]]``
    with M symmetrised first; skew-symmetric, so ``nu^T C(nu) nu = 0``. Used for both
    ``C_RB = m2c(M_RB, nu)`` and ``C_A = m2c(M_A, nu_r)``. (6, 6), (6,) -> (6, 6).
    """
    M = 0.5 * (np.asarray(M, dtype=np.float64) + np.asarray(M, dtype=np.float64).T)
    nu = np.asarray(nu, dtype=np.float64)
    a = M[:3, :3] @ nu[:3] + M[:3, 3:] @ nu[3:]
    b = M[3:, :3] @ nu[:3] + M[3:, 3:] @ nu[3:]
    out = np.zeros((6, 6))
    out[:3, 3:] = -Smtrx(a)
    out[3:, :3] = -Smtrx(a)
    out[3:, 3:] = -Smtrx(b)
    return out


def D_matrix(D_lin: FloatArray, D_quad: FloatArray, nu_r: FloatArray) -> FloatArray:
    """Damping ``D(nu_r) = diag(D_lin) + diag(D_quad) |nu_r|`` (Fossen 2011 sec. 6.4),
    positive magnitudes (``D_lin = -[X_u, ..., N_r]``, ``D_quad = -[X_u|u|, ..., N_r|r|]``). (6, 6)."""
    return np.diag(np.asarray(D_lin, np.float64) + np.asarray(D_quad, np.float64) * np.abs(nu_r))


def g_eta(eta: FloatArray, W: float, B: float, r_g: FloatArray, r_b: FloatArray) -> FloatArray:
    """Restoring forces (Fossen 2011 eq. 4.6), W weight and B buoyancy in N,
    ``r_g``/``r_b`` CG and CB in body axes from CO (m). (6,)."""
    phi, theta = eta[3], eta[4]
    return np.array(restoring_terms(math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                    W, B, r_g, r_b))


def restoring_terms(cphi: Any, sphi: Any, cth: Any, sth: Any, W: float, B: float,
                    r_g: Any, r_b: Any) -> tuple[Any, ...]:
    """The six entries of ``g(eta)`` (Fossen 2011 eq. 4.6) from the roll and pitch cosines and
    sines (``r_g``, ``r_b``: three numbers each): arithmetic only, so numbers and symbols (the
    MPC's CasADi model) share it."""
    xg, yg, zg = r_g
    xb, yb, zb = r_b
    return (
        (W - B) * sth,
        -(W - B) * cth * sphi,
        -(W - B) * cth * cphi,
        -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi,
        (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi,
        -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth,
    )


def thruster_layout(positions_m: FloatArray, directions: FloatArray) -> FloatArray:
    """Layout ``E`` (6, n): column i is ``[d_i; r_i x d_i]`` (Fossen 2011 sec. 12.3, ``tau = E F``).

    ``positions_m`` (n, 3) thruster positions in body axes from CO (m); ``directions`` (n, 3)
    unit vectors along which a positive thrust pushes the vehicle.
    """
    r = np.asarray(positions_m, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 3 or d.shape != r.shape:
        raise ValueError(
            f"thruster positions and directions must both have shape (n, 3), got {r.shape} and {d.shape}"
        )
    norms = np.linalg.norm(d, axis=1)
    bad = np.flatnonzero(~np.isfinite(norms) | (np.abs(norms - 1.0) > 1e-6))
    if bad.size:
        raise ValueError(
            f"thruster direction {int(bad[0]) + 1} must be a unit vector, got {d[bad[0]].tolist()} "
            f"(norm {norms[bad[0]]})"
        )
    if not np.isfinite(r).all():
        raise ValueError(f"thruster positions must be finite, got {r.tolist()}")
    return np.vstack([d.T, np.cross(r, d).T])


# ---------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------

# packed-vector offsets (private layout consumed by rigid_body_deriv)
_P_MINV = 0  # (M_RB + M_A)^-1, 36, row-major
_P_M = 36  # M_RB + M_A, 36, row-major (for C_RB + C_A = m2c(M))
_P_DLIN = 72  # 6
_P_DQUAD = 78  # 6
_P_W = 84
_P_B = 85
_P_RG = 86  # 3
_P_RB = 89  # 3
_P_SIZE = 92


def _as_vector(name: str, value: object, n: int) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"RigidBodyParams.{name} must have {n} entries, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"RigidBodyParams.{name}[{int(bad[0])}] must be finite, got {arr[bad[0]]}")
    return arr


@dataclass(frozen=True)
class RigidBodyParams:
    """Parameters of the 6-DOF model; SI units, body axes from the body origin CO.

    Every field is validated on construction; a bad value raises ``ValueError`` naming it.
    """

    m: float
    """Mass, kg (> 0)."""
    I_g: tuple[float, float, float]
    """Principal moments ``(Ixx, Iyy, Izz)`` about the centre of gravity, kg m^2 (> 0)."""
    added_mass: tuple[float, ...]
    """Added mass: the diagonal ``(-X_udot, -Y_vdot, -Z_wdot, -K_pdot, -M_qdot, -N_rdot)`` (kg,
    kg m^2, >= 0), or a full symmetric (6, 6) ``M_A`` as 36 row-major numbers."""
    D_lin: tuple[float, float, float, float, float, float]
    """Linear damping ``(-X_u, -Y_v, -Z_w, -K_p, -M_q, -N_r)``: N s/m (surge, sway, heave) and
    N m s/rad (roll, pitch, yaw), >= 0."""
    D_quad: tuple[float, float, float, float, float, float]
    """Quadratic damping ``(-X_u|u|, ..., -N_r|r|)``: N s^2/m^2 and N m s^2/rad^2, >= 0."""
    W: float
    """Weight ``m g``, N (>= 0)."""
    B: float
    """Buoyancy ``rho g V``, N (>= 0)."""
    r_g: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Centre of gravity from CO in body axes, m."""
    r_b: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Centre of buoyancy from CO in body axes, m (z < 0: above CO)."""
    I_products: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Products of inertia ``(Ixy, Ixz, Iyz)`` about CG, kg m^2 (Fossen 2011 sec. 3.3 signs:
    the tensor's off-diagonals are -Ixy, -Ixz, -Iyz)."""
    _packed: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("m", "W", "B"):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.floating)) or not math.isfinite(float(value)):
                raise ValueError(f"RigidBodyParams.{name} must be a finite number, got {value!r}")
        if self.m <= 0:
            raise ValueError(f"RigidBodyParams.m must be > 0 kg, got {self.m!r}")
        for name in ("W", "B"):
            if getattr(self, name) < 0:
                raise ValueError(f"RigidBodyParams.{name} must be >= 0 N, got {getattr(self, name)!r}")
        I_g = _as_vector("I_g", self.I_g, 3)
        if np.any(I_g <= 0):
            raise ValueError(f"RigidBodyParams.I_g must be > 0 kg m^2, got {I_g.tolist()}")
        _as_vector("I_products", self.I_products, 3)
        _as_vector("r_g", self.r_g, 3)
        _as_vector("r_b", self.r_b, 3)
        for name in ("D_lin", "D_quad"):
            arr = _as_vector(name, getattr(self, name), 6)
            if np.any(arr < 0):
                raise ValueError(
                    f"RigidBodyParams.{name} must be >= 0 (positive magnitudes, Fossen's "
                    f"derivatives negated), got {arr.tolist()}"
                )
        ma = np.asarray(self.added_mass, dtype=np.float64).ravel()
        if ma.shape not in ((6,), (36,)):
            raise ValueError(
                f"RigidBodyParams.added_mass must have 6 (diagonal) or 36 (full 6x6) entries, "
                f"got {ma.size}"
            )
        _as_vector("added_mass", ma, ma.size)
        M_A = self.M_A()
        if ma.size == 6 and np.any(ma < 0):
            raise ValueError(f"RigidBodyParams.added_mass must be >= 0, got {ma.tolist()}")
        if not np.allclose(M_A, M_A.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(M_A).max())):
            raise ValueError("RigidBodyParams.added_mass: a full M_A must be symmetric")
        I_full = inertia_matrix(self.I_g, self.I_products)
        if np.linalg.eigvalsh(I_full).min() <= 0:
            raise ValueError(
                f"RigidBodyParams.I_products {self.I_products} make the inertia tensor indefinite"
            )
        M = self.M_RB() + M_A
        if np.linalg.eigvalsh(0.5 * (M + M.T)).min() <= 0:
            raise ValueError("RigidBodyParams.added_mass makes M_RB + M_A not positive definite")
        object.__setattr__(self, "_packed", self._pack(M))

    def M_RB(self) -> FloatArray:
        """Rigid-body mass matrix about CO (6, 6), eq. 3.44."""
        return M_RB_matrix(self.m, np.asarray(self.r_g, np.float64),
                           inertia_matrix(self.I_g, self.I_products))

    def M_A(self) -> FloatArray:
        """Added-mass matrix (6, 6), positive semi-definite."""
        ma = np.asarray(self.added_mass, dtype=np.float64).ravel()
        return np.diag(ma) if ma.size == 6 else ma.reshape(6, 6).copy()

    def M(self) -> FloatArray:
        """Total mass matrix ``M_RB + M_A`` (6, 6)."""
        return self.M_RB() + self.M_A()

    def _pack(self, M: FloatArray) -> FloatArray:
        out = np.zeros(_P_SIZE)
        out[_P_MINV:_P_MINV + 36] = np.linalg.inv(M).ravel()
        out[_P_M:_P_M + 36] = (0.5 * (M + M.T)).ravel()
        out[_P_DLIN:_P_DLIN + 6] = self.D_lin
        out[_P_DQUAD:_P_DQUAD + 6] = self.D_quad
        out[_P_W] = self.W
        out[_P_B] = self.B
        out[_P_RG:_P_RG + 3] = self.r_g
        out[_P_RB:_P_RB + 3] = self.r_b
        return out

    def vector(self) -> FloatArray:
        """The flat float64 vector consumed by :func:`rigid_body_deriv` (a copy)."""
        return self._packed.copy()


# ---------------------------------------------------------------------------------------------
# Compiled derivative
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True, error_model="numpy")
def rigid_body_deriv(x, tau, v_current_ned, prm, out):  # type: ignore[no-untyped-def]
    """``x_dot`` of the 6-DOF model for one vehicle (module docstring); writes ``out`` (12,).

    ``out`` is also the scratch space (no allocation): ``out[6:12]`` first holds ``nu_r``, then
    ``out[0:6]`` the right-hand side, then the final derivative is written.
    """
    phi = x[3]
    theta = x[4]
    psi = x[5]
    u = x[6]
    v = x[7]
    w = x[8]
    p = x[9]
    q = x[10]
    r = x[11]
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cth = math.cos(theta)
    sth = math.sin(theta)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    # R(Theta), eq. 2.18
    R00 = cpsi * cth
    R01 = -spsi * cphi + cpsi * sth * sphi
    R02 = spsi * sphi + cpsi * cphi * sth
    R10 = spsi * cth
    R11 = cpsi * cphi + sphi * sth * spsi
    R12 = -cpsi * sphi + sth * spsi * cphi
    R20 = -sth
    R21 = cth * sphi
    R22 = cth * cphi
    # body-frame current R^T v_c (irrotational)
    vcx = R00 * v_current_ned[0] + R10 * v_current_ned[1] + R20 * v_current_ned[2]
    vcy = R01 * v_current_ned[0] + R11 * v_current_ned[1] + R21 * v_current_ned[2]
    vcz = R02 * v_current_ned[0] + R12 * v_current_ned[1] + R22 * v_current_ned[2]
    ur = u - vcx
    vr = v - vcy
    wr = w - vcz
    out[6] = ur
    out[7] = vr
    out[8] = wr
    out[9] = p
    out[10] = q
    out[11] = r
    # C(nu_r) nu_r with C = m2c(M_RB + M_A): a = M[0:3] nu_r, b = M[3:6] nu_r (Theorem 3.2)
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    b0 = 0.0
    b1 = 0.0
    b2 = 0.0
    for j in range(6):
        nj = out[6 + j]
        a0 += prm[36 + j] * nj
        a1 += prm[42 + j] * nj
        a2 += prm[48 + j] * nj
        b0 += prm[54 + j] * nj
        b1 += prm[60 + j] * nj
        b2 += prm[66 + j] * nj
    # force: -a x omega ; moment: -a x v_r - b x omega
    c0 = -(a1 * r - a2 * q)
    c1 = -(a2 * p - a0 * r)
    c2 = -(a0 * q - a1 * p)
    c3 = -(a1 * wr - a2 * vr) - (b1 * r - b2 * q)
    c4 = -(a2 * ur - a0 * wr) - (b2 * p - b0 * r)
    c5 = -(a0 * vr - a1 * ur) - (b0 * q - b1 * p)
    # g(eta), eq. 4.6
    W = prm[84]
    B = prm[85]
    xg = prm[86]
    yg = prm[87]
    zg = prm[88]
    xb = prm[89]
    yb = prm[90]
    zb = prm[91]
    g0 = (W - B) * sth
    g1 = -(W - B) * cth * sphi
    g2 = -(W - B) * cth * cphi
    g3 = -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi
    g4 = (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi
    g5 = -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth
    # right-hand side tau - C nu_r - D(nu_r) nu_r - g, stored in out[0:6]
    out[0] = tau[0] - c0 - g0
    out[1] = tau[1] - c1 - g1
    out[2] = tau[2] - c2 - g2
    out[3] = tau[3] - c3 - g3
    out[4] = tau[4] - c4 - g4
    out[5] = tau[5] - c5 - g5
    for j in range(6):
        nj = out[6 + j]
        out[j] -= (prm[72 + j] + prm[78 + j] * abs(nj)) * nj
    # nu_r_dot = M^-1 rhs; nu_dot = nu_r_dot + d/dt(nu_c), d/dt(R^T v_c) = -omega x (R^T v_c)
    for k in range(6):
        acc = 0.0
        for j in range(6):
            acc += prm[6 * k + j] * out[j]
        out[6 + k] = acc
    out[6] -= q * vcz - r * vcy
    out[7] -= r * vcx - p * vcz
    out[8] -= p * vcy - q * vcx
    # eta_dot = J(eta) nu, eq. 2.40 (absolute velocity; T(Theta) eq. 2.29)
    out[0] = R00 * u + R01 * v + R02 * w
    out[1] = R10 * u + R11 * v + R12 * w
    out[2] = R20 * u + R21 * v + R22 * w
    out[3] = p + (sphi * q + cphi * r) * sth / cth
    out[4] = cphi * q - sphi * r
    out[5] = (sphi * q + cphi * r) / cth


def rigid_body_vehicle(
    name: str,
    params: RigidBodyParams,
    thruster_positions: FloatArray,
    thruster_directions: FloatArray,
    thrust_limit_n: float | FloatArray,
    thruster_names: tuple[str, ...] = (),
    description: str = "",
) -> Vehicle:
    """A :class:`~uuvrl.vehicles.base.Vehicle` for the 6-DOF model.

    ``thruster_positions`` (n, 3) m and ``thruster_directions`` (n, 3) unit vectors in body axes
    give the layout ``E`` (6, n) by :func:`thruster_layout`; ``thrust_limit_n`` is a symmetric
    per-thruster limit, N (scalar or (n,)).
    """
    if not isinstance(params, RigidBodyParams):
        raise TypeError(f"params must be a RigidBodyParams, got {type(params).__name__}")
    layout = thruster_layout(thruster_positions, thruster_directions)
    limits = np.broadcast_to(np.asarray(thrust_limit_n, dtype=np.float64), (layout.shape[1],)).copy()
    return Vehicle(
        name=name,
        state_names=STATE_NAMES,
        state_units=STATE_UNITS,
        tau_names=TAU_NAMES,
        layout=layout,
        thrust_limit_n=limits,
        params=params.vector(),
        deriv=rigid_body_deriv,
        thruster_names=thruster_names,
        description=description or "Fossen 6-DOF rigid body with added mass, damping, restoring",
    )


__all__ = [
    "STATE_NAMES",
    "TAU_NAMES",
    "D_matrix",
    "J_eta",
    "M_RB_matrix",
    "RigidBodyParams",
    "Rzyx",
    "Smtrx",
    "Tzyx",
    "g_eta",
    "inertia_matrix",
    "m2c",
    "rigid_body_deriv",
    "rigid_body_vehicle",
    "thruster_layout",
]
