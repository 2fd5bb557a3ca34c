"""Nonlinear MPC on ODIN's eq. 25 with thrust bounds (CasADi), warm-started every step.

Problem solved at each control step (single shooting over the heave-thruster commands):

    min_u  sum_{k=1..H} |W_x (x_k - x_ref)|^2 (x terminal_weight at k = H)
           + sum_{k=0..H-1} r |u_k - u_eq|^2 + s |u_k - u_{k-1}|^2      (u_{-1}: last command)
    s.t.   x_{k+1} = Phi(x_k, F = limit * u_k, d),  -1 <= u_k <= 1

- ``x = [z, phi, theta, w, p, q]``, ``u`` the normalised commands of the four thrusters (action
  units: thrust = u x 60 N), ``H`` = ``horizon`` intervals of one control period each (default
  20 at task 1's 0.1 s: 2 s ahead; 8 at task 2's 0.5 s: 4 s);
- ``Phi``: eq. 25 (the vehicle's own parameters) integrated by RK4 with sub-steps of at most
  25 ms (roll and pitch have a 20 ms velocity time constant: RK4 at a full 0.1 s step would be
  unstable); ``|w| w`` is smoothed as ``w sqrt(w^2 + 1e-6)`` for the solver's derivatives;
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

Only ODIN's model is written here (``vehicle.name == "odin"``); the BlueROV2's 6-DOF model is not.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import cho_factor, cho_solve

from uuvrl.controllers.base import check_info
from uuvrl.controllers.lqr import linearise
from uuvrl.controllers.mixing import HeaveAttitudePlant, RestartClock, targets
from uuvrl.thrusters import FaultModel
from uuvrl.vehicles.base import Vehicle

FloatArray = NDArray[np.float64]
Solver = Literal["gauss-newton", "ipopt"]
SOLVERS: tuple[str, ...] = ("gauss-newton", "ipopt")
MPC_VEHICLES: tuple[str, ...] = ("odin",)
MAX_SUBSTEP_S = 0.025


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
        return ca.sqrt(v * v + 1e-6)

    def f(s: Any) -> Any:
        _, phi, th, w, p, q = (s[i] for i in range(6))
        cphi, sphi, cth, sth = ca.cos(phi), ca.sin(phi), ca.cos(th), ca.sin(th)
        return ca.vertcat(
            cth * cphi * w, p + q * sth / cth * sphi, cphi * q,
            (tau[0] - bw * cth * cphi - zw * w - zww * w * sabs(w)) / m,
            (tau[1] - kp * p - kpp * p * sabs(p)) / ixx,
            (tau[2] - mq * q - mqq * q * sabs(q)) / iyy,
        )

    n_sub = max(1, math.ceil(dt / MAX_SUBSTEP_S - 1e-9))
    h = dt / n_sub
    s = x
    for _ in range(n_sub):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("Phi", [x, u, d, eff], [s])


class MPCController:
    """Nonlinear MPC for ODIN's depth, roll and pitch (see the module docstring)."""

    def __init__(self, vehicle: Vehicle, dt: float, config: MPCConfig | None = None,
                 action_thrusters: Sequence[int] | None = None, faults: FaultModel | None = None) -> None:
        import casadi as ca

        if vehicle.name not in MPC_VEHICLES:
            raise ValueError(f"the MPC has a model of {list(MPC_VEHICLES)} only, not of vehicle "
                             f"{vehicle.name!r}; use 'lqr' or 'pid' there")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"MPC dt must be a finite number > 0 (s), got {dt!r}")
        self.config = cfg = config or MPCConfig()
        self.dt = float(dt)
        self.vehicle = vehicle
        self.plant = p = HeaveAttitudePlant(vehicle, action_thrusters, faults if cfg.fault_aware else None)
        self.horizon = cfg.horizon or (20 if dt <= 0.1 + 1e-9 else max(8, round(4.0 / dt)))
        na, H = p.n_act, self.horizon
        self.n_act = na
        self.step_fn = _odin_model(ca, vehicle, p.layout, p.limit_n, self.dt)
        self.n_u = na * H
        xm, um, dm, em = ca.SX.sym("x", 6), ca.SX.sym("u", na), ca.SX.sym("d", 3), ca.SX.sym("e", na)
        xn = self.step_fn(xm, um, dm, em)
        # one step with its sensitivities: x_next, dx_next/dx, dx_next/du, dx_next/dd
        self.step_jac = ca.Function("PJ", [xm, um, dm, em],
                                    [xn, ca.jacobian(xn, xm), ca.jacobian(xn, um), ca.jacobian(xn, dm)])
        # the whole horizon in one call: states and per-step sensitivities A_k, B_k
        x0s, Us = ca.SX.sym("x0", 6), ca.SX.sym("U", na, H)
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
        x = self.plant.loop_state(state)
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
        gap[1:3] = (gap[1:3] + math.pi) % (2 * math.pi) - math.pi
        step = np.linalg.lstsq(np.asarray(jac), gap, rcond=None)[0]
        cap = self.plant.capacity
        self.d_hat[i] = np.clip(self.d_hat[i] + gain * step, -cap, cap)

    def _residuals(self, u: FloatArray, x0: FloatArray, xr: FloatArray, up: FloatArray, ueq: FloatArray,
                   d: FloatArray, eff: FloatArray, jac: bool = True) -> tuple[FloatArray, FloatArray | None]:
        """Residual vector r(u) of the cost |r|^2 and (``jac``) its Jacobian, condensed from the
        per-step sensitivities (x_k+1 = Phi(x_k, u_k): dx_k+1/du_j = A_k dx_k/du_j, B_k at j = k)."""
        cfg, na, H = self.config, self.n_act, self.horizon
        X_dm, A_dm, B_dm = self.rollout(x0, u.reshape(H, na).T, d, eff)
        X = np.asarray(X_dm).T  # (H, 6): x_1..x_H
        w = np.tile(self.wx, (H, 1))
        w[-1] *= self.w_last
        rx = w * (X - xr)
        Jx = np.empty((H, 6, self.n_u)) if jac else None
        if Jx is not None:
            A_all, B_all = np.asarray(A_dm), np.asarray(B_dm)
            S = np.zeros((6, self.n_u))
            for k in range(H):
                S = A_all[:, 6 * k:6 * (k + 1)] @ S
                S[:, k * na:(k + 1) * na] = B_all[:, na * k:na * (k + 1)]
                Jx[k] = w[k][:, None] * S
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
        x0, xr = ca.SX.sym("x0", 6), ca.SX.sym("xr", 6, H)
        up, ueq = ca.SX.sym("up", na), ca.SX.sym("ueq", na)
        d, eff = ca.SX.sym("d", 3), ca.SX.sym("eff", na)
        cfg = self.config
        f, x, prev = 0, x0, up
        for k in range(H):
            uk = U[k * na:(k + 1) * na]
            x = self.step_fn(x, uk, d, eff)
            w = ca.DM(self.wx * (self.w_last if k == H - 1 else 1.0))
            f += (ca.sumsqr(w * (x - xr[:, k])) + cfg.effort * ca.sumsqr(uk - ueq)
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
