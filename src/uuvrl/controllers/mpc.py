"""Nonlinear MPC on ODIN's eq. 25 or the BlueROV2 Heavy's 6-DOF model with thrust bounds
(CasADi), warm-started every step.

Problem solved at each control step (single shooting over the heave-thruster commands):

    min_u  sum_{k=1..H} |W_x (x_k - x_ref)|^2 (x terminal_weight at k = H)
           + sum_{k=0..H-1} r |u_k - u_eq|^2 + s |u_k - u_{k-1}|^2      (u_{-1}: last command)
    s.t.   x_{k+1} = Phi(x_k, F = limit * u_k, d),  -1 <= u_k <= 1

- ``x`` the model's state (ODIN: its whole state ``[z, phi, theta, w, p, q]``; a 6-DOF vehicle:
  ``[z, phi, theta, u, v, w, p, q, r]``, below), of which the cost weighs the six loop states
  ``z, phi, theta, w, p, q`` (``W_x``); ``u`` the normalised commands of the heave
  thrusters (action units: thrust = u x limit, 60 N on ODIN, 39.9 N on the BlueROV2 Heavy),
  ``H`` = ``horizon`` intervals of one control period each (default 20 at task 1's 0.1 s: 2 s
  ahead; 8 at task 2's 0.5 s: 4 s);
- ``Phi``: the vehicle's own model with its own parameters (below), integrated by RK4 with
  sub-steps of at most 25 ms on ODIN (its roll and pitch have a 20 ms velocity time constant:
  RK4 at a full 0.1 s step would be unstable) and 50 ms on a 6-DOF vehicle (below); every
  ``|v| v`` is smoothed as ``v sqrt(v^2 + 1e-6)`` for the solver's derivatives;
- the thrust bounds are bounds of the decision variables, so every solution respects them;
- ``d`` (Z, K, M) is an estimated constant disturbance force (offset-free MPC): after each step
  the gap between the measured state and the model's one-step prediction is mapped to a force
  through ``dPhi/dd`` and low-pass filtered (gain ``disturbance_gain``). A current (the paper's
  are forces) or an unknown fault therefore leaves no steady offset;
- fault-aware (``fault_aware=True``): the model's thrust is ``eff * F`` with the env's known
  thruster efficiencies; otherwise the model assumes healthy thrusters and the disturbance
  estimate absorbs what the fault takes away.

Solver (``solver``): ``gauss-newton`` (default) is real-time-iteration SQP: the cost is a sum of
squares ``|r(u)|^2``, each iteration solves the box-constrained Gauss-Newton QP
``min |r + J du|^2 + lm |du|^2`` with :func:`box_qp` (projected Newton; it reaches the minimum
of scipy's ``lsq_linear(method="bvls")``, tests/test_baselines.py, an order of magnitude faster
on task 1's 80 variables, and CasADi's ``qrqp`` was slower still, docs/baselines.md), at most
``max_iter`` iterations per step (default 2) from the shifted previous solution. It needs no Hessian of the
dynamics and has a bounded cost per step, which is what a 10 ms budget at 10 Hz asks for.
``ipopt`` solves the same NLP to convergence with IPOPT (exact Hessian, warm start), for
checking the Gauss-Newton answer; it is several times slower.

Models (chosen by the vehicle, :func:`model_kind`):

- ODIN (``vehicle.name == "odin"``): eq. 25 from ``vehicle.params``.
- A Fossen 6-DOF vehicle (``vehicle.deriv`` is :func:`uuvrl.vehicles.rigid_body.rigid_body_deriv`,
  e.g. the BlueROV2 Heavy): :func:`rigid_body_casadi`, the same equations as the compiled
  derivative (``M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau``, ``eta_dot = J(eta) nu``), read
  from the same packed parameter vector, so a scaled vehicle (:mod:`uuvrl.vehicles.perturb`) is
  modelled as it is. The MPC acts on the vertical thrusters only (the horizontal ones stay at 0,
  as in the env and the LQR); ``E`` is their six rows ``X..N``.

  The state is ``[z, phi, theta, u, v, w, p, q, r]``: every 6-DOF state but x, y and psi, which
  no other state's equation reads without a current (the model carries none; the disturbance
  estimate takes a current's force). Why not the heave/roll/pitch block the LQR linearises (the
  loop states with ``u = v = r = 0``): from task 1's start (roll 1 rad, pitch -1 rad) the
  vertical thrust pushes the vehicle sideways while it rights itself. Along the MPC's own
  task-1 episode on the BlueROV2 ``|u|, |v|`` reach 0.20 and 0.15 m/s and ``|r|`` 0.24 rad/s,
  and the block is off by up to 3.0 rad/s^2 in ``p_dot`` and 5.5 rad/s^2 in ``q_dot`` (Munk
  moments such as ``K = (Z_wdot - Y_vdot) v w``, 11.6 v w N m) and by 0.10 m/s in the depth
  rate (``u`` and ``v`` on a tilted vehicle); along the LQR's gentler episode, which drifts 5 m
  sideways, by 4.4 rad/s^2, 5.6 rad/s^2 and 0.14 m/s. The LQR needs the model only at rest,
  where the block is exact; a nonlinear MPC predicting the 1 rad transient would carry that
  error as a fast-changing disturbance. With the three extra velocities the model is exact for
  its nine states (tested against ``Vehicle.deriv_numpy``), at about 1.5x ODIN's compute per
  step (docs/baselines.md).

  RK4 sub-steps of 50 ms (two per 0.1 s step): the fastest mode of the BlueROV2 along the
  MPC's task-1 episode is 15.6 1/s (roll-rate damping at |p| = 3.0 rad/s), so h |lambda| = 0.78
  (ODIN's 25 ms: 1.24). The one-step prediction then differs from the simulator's (12 RK4
  sub-steps) by at most 5.2e-3 rad/s in p and q during the transient, against 3e-4 with 25 ms
  sub-steps at 2-3x the compute per step and 0.12 rad/s with one sub-step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import cho_factor, cho_solve

from uuvrl.controllers.base import check_info
from uuvrl.controllers.lqr import linearise
from uuvrl.controllers.mixing import PLANT_STATES, HeaveAttitudePlant, RestartClock, targets
from uuvrl.thrusters import FaultModel
from uuvrl.vehicles.base import Vehicle
from uuvrl.vehicles.rigid_body import (
    _P_B,
    _P_DLIN,
    _P_DQUAD,
    _P_M,
    _P_MINV,
    _P_RB,
    _P_RG,
    _P_W,
    STATE_NAMES,
    restoring_terms,
    rigid_body_deriv,
)

FloatArray = NDArray[np.float64]
Solver = Literal["gauss-newton", "ipopt"]
SOLVERS: tuple[str, ...] = ("gauss-newton", "ipopt")
ModelKind = Literal["odin", "rigid-body"]
MPC_VEHICLES: tuple[str, ...] = ("odin", "bluerov2-heavy")
"""The registry vehicles the MPC has a model of (any Fossen 6-DOF vehicle works, see
:func:`model_kind`)."""
MAX_SUBSTEP_S = 0.025
"""Longest RK4 sub-step of ODIN's model: its roll and pitch velocity modes are at 49.7 1/s
(``K_p / I_xx``), so h |lambda| = 1.24."""
RIGID_BODY_SUBSTEP_S = 0.05
"""Longest RK4 sub-step of the 6-DOF model: the BlueROV2 Heavy's fastest mode along task 1's
episode is 15.6 1/s (roll-rate damping at |p| = 3.0 rad/s), so h |lambda| = 0.78 (module docstring)."""
RIGID_BODY_MODEL_STATES: tuple[str, ...] = ("z", "phi", "theta", "u", "v", "w", "p", "q", "r")
"""The 6-DOF states the MPC predicts: all but x, y and psi, which no other state's equation
reads when there is no current (see the module docstring)."""
ABS_SMOOTHING = 1e-6
"""``|v|`` in the damping is ``sqrt(v^2 + ABS_SMOOTHING)`` in the solver's model."""


@dataclass(frozen=True)
class MPCConfig:
    """Horizon, weights and solver of :class:`MPCController`."""

    horizon: int | None = None
    """Prediction intervals of one control period (None: 20 at dt <= 0.1 s, else
    ``max(8, round(4 s / dt))``)."""
    x_scale: tuple[float, float, float, float, float, float] = (0.1, 0.05, 0.05, 0.5, 1.0, 1.0)
    """Error scales of ``[z, phi, theta, w, p, q]``: W_x = diag(1 / x_scale)."""
    effort: float = 0.02
    """r: weight of |u - u_eq|^2 per thruster (u in action units)."""
    smoothness: float = 0.2
    """s: weight of |u_k - u_{k-1}|^2 per thruster (the chatter term)."""
    terminal_weight: float = 5.0
    """Extra weight of the last predicted state."""
    solver: Solver = "gauss-newton"
    """``gauss-newton`` (RTI SQP, qrqp) or ``ipopt`` (see the module docstring)."""
    max_iter: int = 2
    """Gauss-Newton iterations per step (IPOPT: its iteration limit x 10)."""
    levenberg: float = 1e-4
    """lm: damping of the Gauss-Newton step."""
    disturbance_gain: float = 0.3
    """Filter gain of the disturbance-force estimate (0: no estimate)."""
    fault_aware: bool = False
    """Predict with the env's known thruster efficiencies."""
    preview: bool = True
    """Extrapolate the reference linearly over the horizon from its last change (task 2's moving
    reference); False: hold it constant."""

    def __post_init__(self) -> None:
        for flag in ('fault_aware', 'preview'):
            if not isinstance(getattr(self, flag), bool):
                raise ValueError(f"MPC {flag} must be true or false, got {getattr(self, flag)!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"MPC solver {self.solver!r} is not one of {list(SOLVERS)}")
        if self.horizon is not None and (isinstance(self.horizon, bool) or not isinstance(self.horizon, int)
                                         or self.horizon < 1):
            raise ValueError(f"MPC horizon must be an integer >= 1, got {self.horizon!r}")
        if (not isinstance(self.x_scale, tuple | list) or len(self.x_scale) != 6
                or not all(isinstance(v, int | float) and math.isfinite(v) and v > 0 for v in self.x_scale)):
            raise ValueError(f"MPC x_scale must be 6 finite numbers > 0, got {self.x_scale!r}")
        for name in ("effort", "smoothness", "terminal_weight", "levenberg"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"MPC {name} must be a finite number >= 0, got {v!r}")
        if not (isinstance(self.disturbance_gain, int | float) and 0 <= self.disturbance_gain <= 1):
            raise ValueError(f"MPC disturbance_gain must be in [0, 1], got {self.disturbance_gain!r}")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) or self.max_iter < 1:
            raise ValueError(f"MPC max_iter must be an integer >= 1, got {self.max_iter!r}")


def _odin_model(ca: Any, vehicle: Vehicle, layout: FloatArray, limit: FloatArray, dt: float) -> Any:
    """CasADi ``Phi(x (6), u (n_act), d (3), eff (n_act)) -> x_next`` over one control period."""
    m, ixx, iyy, bw, zw, zww, kp, kpp, mq, mqq = (float(v) for v in vehicle.params)
    n_act = layout.shape[1]
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", n_act)
    d = ca.SX.sym("d", 3)
    eff = ca.SX.sym("eff", n_act)
    tau = ca.mtimes(ca.DM(layout), eff * u * ca.DM(limit)) + d

    def sabs(v: Any) -> Any:
        return ca.sqrt(v * v + ABS_SMOOTHING)

    def f(s: Any) -> Any:
        _, phi, th, w, p, q = (s[i] for i in range(6))
        cphi, sphi, cth, sth = ca.cos(phi), ca.sin(phi), ca.cos(th), ca.sin(th)
        return ca.vertcat(
            cth * cphi * w, p + q * sth / cth * sphi, cphi * q,
            (tau[0] - bw * cth * cphi - zw * w - zww * w * sabs(w)) / m,
            (tau[1] - kp * p - kpp * p * sabs(p)) / ixx,
            (tau[2] - mq * q - mqq * q * sabs(q)) / iyy,
        )

    return ca.Function("Phi", [x, u, d, eff], [_rk4(f, x, dt, MAX_SUBSTEP_S)])


def _rk4(f: Callable[[Any], Any], x: Any, dt: float, max_substep: float) -> Any:
    """``x`` after ``dt`` of classical RK4 on ``x_dot = f(x)``, sub-steps of at most ``max_substep``."""
    n_sub = max(1, math.ceil(dt / max_substep - 1e-9))
    h = dt / n_sub
    s = x
    for _ in range(n_sub):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def model_kind(vehicle: Vehicle) -> ModelKind:
    """Which of the MPC's models describes ``vehicle``; a ValueError names it otherwise."""
    if vehicle.name == "odin":
        return "odin"
    if vehicle.deriv is rigid_body_deriv:
        return "rigid-body"
    raise ValueError(f"the MPC has a model of {list(MPC_VEHICLES)} only (ODIN's eq. 25 and the Fossen "
                     f"6-DOF rigid body of uuvrl.vehicles.rigid_body), not of vehicle "
                     f"{vehicle.name!r}; use 'lqr' or 'pid' there")


def rigid_body_casadi(ca: Any, vehicle: Vehicle, smoothing: float = ABS_SMOOTHING) -> Any:
    """CasADi ``f(x (12), tau (6)) -> x_dot`` of a 6-DOF vehicle without current: the equations
    of :func:`uuvrl.vehicles.rigid_body.rigid_body_deriv` on the vehicle's packed parameters,
    with ``|v|`` in the quadratic damping as ``sqrt(v^2 + smoothing)`` (0: exact)."""
    if model_kind(vehicle) != "rigid-body":
        raise ValueError(f"vehicle {vehicle.name!r} is not a Fossen 6-DOF rigid body (its derivative "
                         "must be uuvrl.vehicles.rigid_body.rigid_body_deriv)")
    if not (math.isfinite(smoothing) and smoothing >= 0):
        raise ValueError(f"smoothing must be a finite number >= 0, got {smoothing!r}")
    prm = np.asarray(vehicle.params, dtype=np.float64)
    m_inv = ca.DM(prm[_P_MINV:_P_MINV + 36].reshape(6, 6))
    mass = prm[_P_M:_P_M + 36].reshape(6, 6)  # M_RB + M_A, symmetrised
    d_lin = ca.DM(prm[_P_DLIN:_P_DLIN + 6])
    d_quad = ca.DM(prm[_P_DQUAD:_P_DQUAD + 6])
    W, B = float(prm[_P_W]), float(prm[_P_B])
    xg, yg, zg = (float(v) for v in prm[_P_RG:_P_RG + 3])
    xb, yb, zb = (float(v) for v in prm[_P_RB:_P_RB + 3])
    x = ca.SX.sym("x", 12)
    tau = ca.SX.sym("tau", 6)
    phi, th, psi = x[3], x[4], x[5]
    nu = x[6:12]
    vel, omega = nu[0:3], nu[3:6]
    cphi, sphi, cth, sth = ca.cos(phi), ca.sin(phi), ca.cos(th), ca.sin(th)
    cpsi, spsi = ca.cos(psi), ca.sin(psi)
    # R(Theta), Fossen 2011 eq. 2.18, and T(Theta), eq. 2.29
    R = ca.vertcat(
        ca.horzcat(cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth),
        ca.horzcat(spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi),
        ca.horzcat(-sth, cth * sphi, cth * cphi),
    )
    euler_rates = ca.vertcat(
        omega[0] + (sphi * omega[1] + cphi * omega[2]) * sth / cth,
        cphi * omega[1] - sphi * omega[2],
        (sphi * omega[1] + cphi * omega[2]) / cth,
    )
    # C(nu) nu with C = m2c(M_RB + M_A) (Theorem 3.2): a = M[0:3] nu, b = M[3:6] nu
    a = ca.mtimes(ca.DM(mass[0:3]), nu)
    b = ca.mtimes(ca.DM(mass[3:6]), nu)
    coriolis = ca.vertcat(-ca.cross(a, omega), -ca.cross(a, vel) - ca.cross(b, omega))
    # g(eta), eq. 4.6
    restoring = ca.vertcat(*restoring_terms(cphi, sphi, cth, sth, W, B, (xg, yg, zg), (xb, yb, zb)))
    speed = ca.sqrt(nu * nu + smoothing)
    damping = (d_lin + d_quad * speed) * nu
    nu_dot = ca.mtimes(m_inv, tau - coriolis - damping - restoring)
    x_dot = ca.vertcat(ca.mtimes(R, vel), euler_rates, nu_dot)
    return ca.Function("f", [x, tau], [x_dot])


def _rigid_body_model(ca: Any, vehicle: Vehicle, thrusters: NDArray[np.intp], tau_rows: NDArray[np.intp],
                      limit: FloatArray, dt: float) -> Any:
    """CasADi ``Phi(x (9), u (n_act), d (3), eff (n_act)) -> x_next`` over one control period on
    the states :data:`RIGID_BODY_MODEL_STATES`: the thrusters ``thrusters`` at ``eff * u * limit``
    through their six rows of ``E``, the disturbance ``d`` on the force rows ``tau_rows`` (Z, K, M)."""
    f = rigid_body_casadi(ca, vehicle)
    rows = [STATE_NAMES.index(n) for n in RIGID_BODY_MODEL_STATES]
    n_act = thrusters.size
    x = ca.SX.sym("x", len(rows))
    u = ca.SX.sym("u", n_act)
    d = ca.SX.sym("d", 3)
    eff = ca.SX.sym("eff", n_act)
    place = np.zeros((6, 3))
    place[tau_rows, np.arange(3)] = 1.0
    tau = ca.mtimes(ca.DM(vehicle.layout[:, thrusters]), eff * u * ca.DM(limit)) + ca.mtimes(ca.DM(place), d)

    def f_model(s: Any) -> Any:
        # x, y, psi at 0: the kept states' derivatives do not depend on them
        full = [ca.SX(0.0)] * len(STATE_NAMES)
        for j, row in enumerate(rows):
            full[row] = s[j]
        return f(ca.vertcat(*full), tau)[rows]

    return ca.Function("Phi", [x, u, d, eff], [_rk4(f_model, x, dt, RIGID_BODY_SUBSTEP_S)])


class MPCController:
    """Nonlinear MPC for depth, roll and pitch on the heave thrusters (see the module docstring)."""

    def __init__(self, vehicle: Vehicle, dt: float, config: MPCConfig | None = None,
                 action_thrusters: Sequence[int] | None = None, faults: FaultModel | None = None) -> None:
        import casadi as ca

        kind = model_kind(vehicle)
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"MPC dt must be a finite number > 0 (s), got {dt!r}")
        self.config = cfg = config or MPCConfig()
        self.dt = float(dt)
        self.vehicle = vehicle
        self.plant = p = HeaveAttitudePlant(vehicle, action_thrusters, faults if cfg.fault_aware else None)
        self.horizon = cfg.horizon or (20 if dt <= 0.1 + 1e-9 else max(8, round(4.0 / dt)))
        na, H = p.n_act, self.horizon
        self.n_act = na
        names = vehicle.state_names if kind == "odin" else RIGID_BODY_MODEL_STATES
        self.model_idx = np.array([vehicle.state_index(s) for s in names], dtype=np.intp)
        """Vehicle-state rows of the model's state."""
        self.n_x = nx = len(names)
        self.loop = np.array([names.index(s) for s in PLANT_STATES], dtype=np.intp)
        """Model-state rows of the loop states [z, phi, theta, w, p, q] (the cost's)."""
        self.angles = np.array([i for i, s in enumerate(names)
                                if vehicle.state_units[vehicle.state_index(s)] == "rad"], dtype=np.intp)
        if kind == "odin":
            self.step_fn = _odin_model(ca, vehicle, p.layout, p.limit_n, self.dt)
        else:
            self.step_fn = _rigid_body_model(ca, vehicle, p.thruster_idx, p.tau_rows, p.limit_n, self.dt)
        self.n_u = na * H
        xm, um, dm, em = ca.SX.sym("x", nx), ca.SX.sym("u", na), ca.SX.sym("d", 3), ca.SX.sym("e", na)
        xn = self.step_fn(xm, um, dm, em)
        # one step with its sensitivities: x_next, dx_next/dx, dx_next/du, dx_next/dd
        self.step_jac = ca.Function("PJ", [xm, um, dm, em],
                                    [xn, ca.jacobian(xn, xm), ca.jacobian(xn, um), ca.jacobian(xn, dm)])
        # the whole horizon in one call: states and per-step sensitivities A_k, B_k
        x0s, Us = ca.SX.sym("x0", nx), ca.SX.sym("U", na, H)
        xs, As, Bs, xk = [], [], [], x0s
        for k in range(H):
            xk, A_k, B_k, _ = self.step_jac(xk, Us[:, k], dm, em)
            xs.append(xk)
            As.append(A_k)
            Bs.append(B_k)
        self.rollout = ca.Function("roll", [x0s, Us, dm, em],
                                   [ca.horzcat(*xs), ca.horzcat(*As), ca.horzcat(*Bs)])
        self.wx = 1.0 / np.asarray(cfg.x_scale)
        self.w_last = math.sqrt(cfg.terminal_weight + 1.0)
        # u_k - u_{k-1} as D @ U - [u_prev; 0]
        self.D = np.eye(self.n_u) - np.eye(self.n_u, k=-na)
        self.nlp = None
        if cfg.solver == "ipopt":
            self.nlp = self._ipopt(ca)
        self.clock = RestartClock()
        self._eq: dict[bytes, FloatArray] = {}
        self.reset(1)

    def u_eq(self, target: FloatArray) -> FloatArray:
        """Thruster commands (n_act,) in action units that hold ``target`` (healthy thrusters)."""
        key = np.round(target, 9).tobytes()
        hit = self._eq.get(key)
        if hit is None:
            p = self.plant
            _, tau_eq, _, _ = linearise(self.vehicle, target, p.tau_rows, p.state_idx, with_a=False)
            hit = (p.pinv(np.ones(p.n_act)) @ tau_eq) / p.limit_n
            self._eq[key] = hit
        return hit

    def reset(self, n_envs: int) -> None:
        self.clock.reset(n_envs)
        self.U = np.zeros((n_envs, self.n_u))
        self.u_prev = np.zeros((n_envs, self.n_act))
        self.d_hat = np.zeros((n_envs, 3))
        self.x_last: list[FloatArray | None] = [None] * n_envs
        self.ref_last: list[FloatArray | None] = [None] * n_envs
        self.eff_last = np.ones((n_envs, self.n_act))
        self.u_raw = np.zeros((n_envs, self.n_act))
        """The solver's first command of the last step before any clipping (for checks)."""
        self.iterations = np.zeros(n_envs, dtype=np.int64)

    def act(self, obs: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        """Actions (N, n_act) in [-1, 1] from batched ``info`` (``obs`` is not used)."""
        n = self.U.shape[0]
        state, ref, t = check_info(info, n, self.vehicle.n_state)
        restart = self.clock.restarts(t)
        x = state[:, self.model_idx]
        goal = targets(ref)
        eff = self.plant.efficiency(t)
        out = np.empty((n, self.n_act))
        for i in range(n):
            if restart[i]:
                self.U[i] = 0.0
                self.u_prev[i] = 0.0
                self.d_hat[i] = 0.0
                self.x_last[i] = None
            self._estimate(i, x[i])
            ueq = self.u_eq(goal[i])
            if self.x_last[i] is None:
                self.U[i] = np.tile(ueq, self.horizon)
            xr = self._reference(i, goal[i], bool(restart[i]))
            self.U[i] = self._solve(self.U[i], x[i], xr, self.u_prev[i], ueq, self.d_hat[i], eff[i])
            u0 = self.U[i][:self.n_act].copy()
            self.u_raw[i] = u0
            out[i] = np.clip(u0, -1.0, 1.0)
            self.u_prev[i] = out[i]
            self.x_last[i] = x[i].copy()
            self.eff_last[i] = eff[i]
            # warm start of the next step: shift by one interval, repeat the last command
            self.U[i] = np.concatenate([self.U[i][self.n_act:], self.U[i][-self.n_act:]])
        return self.plant.actions(out * self.plant.limit_n)

    def _reference(self, i: int, goal: FloatArray, restart: bool) -> FloatArray:
        """Predicted states to track (H, 6): the set-point, moved on at its last rate (preview)."""
        H = self.horizon
        rate = np.zeros(3)
        last = self.ref_last[i]
        if self.config.preview and not restart and last is not None:
            rate = (goal - last) / self.dt
        self.ref_last[i] = goal.copy()
        steps = np.arange(1, H + 1)[:, None] * self.dt
        xr = np.zeros((H, 6))
        xr[:, :3] = goal + steps * rate
        xr[:, 3] = rate[0]
        return xr

    def _estimate(self, i: int, x: FloatArray) -> None:
        gain = self.config.disturbance_gain
        last = self.x_last[i]
        if last is None or gain <= 0:
            return
        pred, _, _, jac = self.step_jac(last, self.u_prev[i], self.d_hat[i], self.eff_last[i])
        gap = x - np.asarray(pred).reshape(-1)
        gap[self.angles] = (gap[self.angles] + math.pi) % (2 * math.pi) - math.pi
        step = np.linalg.lstsq(np.asarray(jac)[self.loop], gap[self.loop], rcond=None)[0]
        cap = self.plant.capacity
        self.d_hat[i] = np.clip(self.d_hat[i] + gain * step, -cap, cap)

    def _residuals(self, u: FloatArray, x0: FloatArray, xr: FloatArray, up: FloatArray, ueq: FloatArray,
                   d: FloatArray, eff: FloatArray, jac: bool = True) -> tuple[FloatArray, FloatArray | None]:
        """Residual vector r(u) of the cost |r|^2 and (``jac``) its Jacobian, condensed from the
        per-step sensitivities (x_k+1 = Phi(x_k, u_k): dx_k+1/du_j = A_k dx_k/du_j, B_k at j = k)."""
        cfg, na, nx, H = self.config, self.n_act, self.n_x, self.horizon
        X_dm, A_dm, B_dm = self.rollout(x0, u.reshape(H, na).T, d, eff)
        X = np.asarray(X_dm).T  # (H, n_x): x_1..x_H
        w = np.tile(self.wx, (H, 1))
        w[-1] *= self.w_last
        rx = w * (X[:, self.loop] - xr)
        Jx = np.empty((H, 6, self.n_u)) if jac else None
        if Jx is not None:
            A_all, B_all = np.asarray(A_dm), np.asarray(B_dm)
            S = np.zeros((nx, self.n_u))  # dx_k / dU
            for k in range(H):
                S = A_all[:, nx * k:nx * (k + 1)] @ S
                S[:, k * na:(k + 1) * na] = B_all[:, na * k:na * (k + 1)]
                Jx[k] = w[k][:, None] * S[self.loop]
        rs = self.D @ u
        rs[:na] -= up
        r = np.concatenate([rx.reshape(-1), math.sqrt(cfg.effort) * (u - np.tile(ueq, H)),
                            math.sqrt(cfg.smoothness) * rs])
        if Jx is None:
            return r, None
        J = np.vstack([Jx.reshape(H * 6, self.n_u), math.sqrt(cfg.effort) * np.eye(self.n_u),
                       math.sqrt(cfg.smoothness) * self.D])
        return r, J

    def _ipopt(self, ca: Any) -> Any:
        na, H = self.n_act, self.horizon
        U = ca.SX.sym("U", na * H)
        x0, xr = ca.SX.sym("x0", self.n_x), ca.SX.sym("xr", 6, H)
        up, ueq = ca.SX.sym("up", na), ca.SX.sym("ueq", na)
        d, eff = ca.SX.sym("d", 3), ca.SX.sym("eff", na)
        cfg = self.config
        f, x, prev = 0, x0, up
        for k in range(H):
            uk = U[k * na:(k + 1) * na]
            x = self.step_fn(x, uk, d, eff)
            w = ca.DM(self.wx * (self.w_last if k == H - 1 else 1.0))
            f += (ca.sumsqr(w * (x[self.loop.tolist()] - xr[:, k])) + cfg.effort * ca.sumsqr(uk - ueq)
                  + cfg.smoothness * ca.sumsqr(uk - prev))
            prev = uk
        nlp = {"x": U, "p": ca.vertcat(x0, ca.vec(xr), up, ueq, d, eff), "f": 0.5 * f}
        return ca.nlpsol("mpc", "ipopt", nlp, {
            "print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
            "ipopt.max_iter": 10 * cfg.max_iter, "ipopt.tol": 1e-6, "ipopt.warm_start_init_point": "yes"})

    def _solve(self, u: FloatArray, x0: FloatArray, xr: FloatArray, up: FloatArray, ueq: FloatArray,
               d: FloatArray, eff: FloatArray) -> FloatArray:
        cfg = self.config
        if self.nlp is not None:
            par = np.concatenate([x0, xr.reshape(-1), up, ueq, d, eff])  # xr (H, 6) = vec of (6, H)
            sol = self.nlp(x0=u, p=par, lbx=-1.0, ubx=1.0)
            self.iterations[:] = int(self.nlp.stats().get("iter_count", 0))
            return np.clip(np.asarray(sol["x"]).reshape(-1), -1.0, 1.0)
        it = 0
        for it in range(1, cfg.max_iter + 1):  # noqa: B007
            r, J = self._residuals(u, x0, xr, up, ueq, d, eff)
            assert J is not None
            H = J.T @ J + cfg.levenberg * np.eye(self.n_u)
            du = box_qp(H, J.T @ r, -1.0 - u, 1.0 - u)
            u = np.clip(u + du, -1.0, 1.0)
            if np.max(np.abs(du)) < 1e-4:
                break
        self.iterations[:] = it
        return u


def box_qp(H: FloatArray, g: FloatArray, lb: FloatArray, ub: FloatArray, max_iter: int = 30,
           tol: float = 1e-9) -> FloatArray:
    """``argmin 0.5 x'Hx + g'x`` s.t. ``lb <= x <= ub`` (H positive definite) by projected Newton:
    fix the variables at a bound whose gradient pushes outward, solve the rest by Cholesky, project,
    backtrack on the objective; stops when the active set no longer changes."""
    x = np.clip(np.zeros_like(g), lb, ub)

    def cost(v: FloatArray) -> float:
        return float(0.5 * v @ H @ v + g @ v)

    active_prev: NDArray[np.bool_] | None = None
    for _ in range(max_iter):
        grad = H @ x + g
        active = ((x <= lb + tol) & (grad > 0)) | ((x >= ub - tol) & (grad < 0))
        free = ~active
        if not free.any():
            break
        step = np.zeros_like(x)
        Hf = H[np.ix_(free, free)]
        try:
            step[free] = -cho_solve(cho_factor(Hf, check_finite=False), grad[free], check_finite=False)
        except np.linalg.LinAlgError:
            step[free] = -grad[free] / np.maximum(np.diag(Hf), 1e-12)
        c0, alpha = cost(x), 1.0
        for _ in range(20):
            cand = np.clip(x + alpha * step, lb, ub)
            if cost(cand) <= c0 + 1e-12:
                break
            alpha *= 0.5
        moved = float(np.max(np.abs(cand - x)))
        x = cand
        if active_prev is not None and np.array_equal(active, active_prev) and moved < 1e-10:
            break
        active_prev = active
    return x
