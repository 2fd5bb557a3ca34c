"""Task 1 of the paper: hold a depth and an attitude (section 5.1, eq. 27).

Target ``[z_exp, phi_exp, theta_exp]`` (m, rad, rad); absolute errors ``d = |s - s_exp|``.
Reward (eq. 27), with ``Lambda = diag(1.5, 5, 5)`` on (z, phi, theta)::

    case 1 (d_z <= 0.05 and d_phi <= 0.01 and d_theta <= 0.01):
        r = -0.01 sum|F| - 0.1 (w^2 + p^2 + q^2) - 0.001 ||F_{t-1} - F_t||
    case 2 (d_z >= 4.5 and d_phi >= 0.2 and d_theta >= 0.2):
        r = -100   (the episode ends when early termination is on)
    otherwise:
        r = -(e Lambda e^T) - 0.01 sum|F| - 0.1 (w^2 + p^2 + q^2) - 0.001 ||F_{t-1} - F_t||

F is in newtons by default (see ``docs/envs.md`` for why), F_{-1} = 0 at reset.
``tracking_error="absolute"`` (not the paper's) prices the errors as ``Lambda . d`` instead of
``e Lambda e^T`` in the third case, so small errors are not almost free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numba
import numpy as np

from uuvrl.tasks.base import (
    CASE_NEAR,
    CASE_OTHER,
    CASE_TERMINAL,
    PHI,
    THETA,
    Episode,
    FloatArray,
    Task,
    TaskKernels,
    Z,
    finish_row,
    invalid_attitude,
    rows_of,
    store_observation,
    thrust_terms,
)

# layout of DepthAttitudeTask.settings
_LAMBDA, _W_THRUST, _W_VEL, _W_SMOOTH, _NEAR, _FAR, _TERMINAL, _NORMALISED, _PITCH, _ABSOLUTE = (
    0, 3, 4, 5, 6, 9, 12, 13, 14, 15)
TRACKING_ERRORS = ("squared", "absolute")
"""How the third case prices the errors: the paper's ``e Lambda e^T`` or ``Lambda . |e|``."""


@dataclass(frozen=True)
class DepthAttitudeTask(Task):
    """Constant depth and attitude (eq. 27); settings default to the paper and PAPER_NOTES."""

    name: ClassVar[str] = "depth-attitude"
    observation_sets: ClassVar[dict[str, tuple[str, ...]]] = {
        "errors": ("z_err", "phi_err", "theta_err", "w", "p", "q"),
        "paper": ("z", "phi", "theta", "w", "p", "q"),
        "errors+target": ("z_err", "phi_err", "theta_err", "w", "p", "q",
                          "z_exp", "phi_exp", "theta_exp"),
    }
    default_observation: ClassVar[str] = "errors"
    goal_dim: ClassVar[int] = 3
    reference_names: ClassVar[tuple[str, ...]] = ("z", "phi", "theta")

    tracking_weights: tuple[float, float, float] = (1.5, 5.0, 5.0)
    """Lambda on the (z, phi, theta) errors, per m^2 / rad^2 (per m / rad when absolute)."""
    tracking_error: str = "squared"
    """``squared``: the paper's ``e Lambda e^T``; ``absolute``: ``Lambda . |e|`` (not the paper's:
    a 1 cm depth error then costs 1/100 of a 1 m error, where the square makes it 1/10,000)."""
    thrust_weight: float = 0.01
    """Weight of sum |F|."""
    velocity_weight: float = 0.1
    """Weight of w^2 + p^2 + q^2."""
    smoothness_weight: float = 0.001
    """Weight of ||F_{t-1} - F_t||."""
    near_tolerance: tuple[float, float, float] = (0.05, 0.01, 0.01)
    """Case 1 holds when every |error| is at or below these (m, rad, rad)."""
    far_tolerance: tuple[float, float, float] = (4.5, 0.2, 0.2)
    """Case 2 holds when every |error| is at or above these (m, rad, rad)."""
    terminal_reward: float = -100.0
    """Reward of case 2."""
    start_depth_range_m: tuple[float, float] = (0.0, 5.0)
    """``random`` scenario: start depth ~ U[lo, hi], m."""
    start_angle_range_rad: tuple[float, float] = (-1.0, 1.0)
    """``random`` scenario: start roll and pitch ~ U[lo, hi], rad (velocities start at 0)."""
    target_depth_range_m: tuple[float, float] = (0.0, 5.0)
    """``random`` scenario: target depth ~ U[lo, hi], m."""
    target_angle_range_rad: tuple[float, float] = (-0.2, 0.2)
    """``random`` scenario: target roll and pitch ~ U[lo, hi], rad."""
    far_start_probability: float = 0.0
    """``random`` scenario: chance that an episode starts far from its target, the region of the
    paper's test (a descent or climb of ``far_start_depth_m`` or more, roll and pitch of
    ``far_start_angle_rad`` or more in magnitude). That region lies in the reward's terminal case,
    which uniform draws reach in about 1 % of episodes (and, with early termination, end
    at once), so a policy trained on them never practises it. 0: uniform draws only."""
    far_start_depth_m: float = 4.0
    far_start_angle_rad: float = 0.5
    paper_start: tuple[float, ...] = (0.2, 1.0, -1.0, 0.0, 0.0, 0.0)
    """``paper`` scenario start ``s1`` = [z, phi, theta, w, p, q]."""
    paper_target: tuple[float, float, float] = (5.0, 0.0, 0.0)
    """``paper`` scenario target [z, phi, theta]."""

    def __post_init__(self) -> None:
        super().__post_init__()
        for label in ("start_depth_range_m", "start_angle_range_rad", "target_depth_range_m",
                      "target_angle_range_rad"):
            lo, hi = getattr(self, label)
            if not lo <= hi:
                raise ValueError(f"task {self.name!r}: {label} must be (lo, hi) with lo <= hi")
        for label in ("tracking_weights", "near_tolerance", "far_tolerance"):
            if len(getattr(self, label)) != 3:
                raise ValueError(f"task {self.name!r}: {label} needs 3 values (z, phi, theta)")
        if self.tracking_error not in TRACKING_ERRORS:
            raise ValueError(f"task {self.name!r}: tracking_error {self.tracking_error!r} is not one "
                             f"of {list(TRACKING_ERRORS)}")
        if len(self.paper_start) != 6 or len(self.paper_target) != 3:
            raise ValueError(f"task {self.name!r}: paper_start needs 6 values, paper_target 3")
        if not 0.0 <= self.far_start_probability <= 1.0:
            raise ValueError(f"task {self.name!r}: far_start_probability must be in [0, 1], "
                             f"got {self.far_start_probability!r}")

    def sample_episode(self, rng: np.random.Generator, n: int, scenario: str) -> Episode:
        """``random``: 5 uniform draws per episode in the order z0, phi0, theta0 | z_exp,
        (phi_exp, theta_exp); ``paper``: s1 and s_exp of the paper (no draws)."""
        if self.check_scenario(scenario) == "paper":
            state = np.tile(np.asarray(self.paper_start, dtype=np.float64), (n, 1))
            goal = np.tile(np.asarray(self.paper_target, dtype=np.float64), (n, 1))
            return Episode(state, goal)
        state = np.zeros((n, 6))
        goal = np.zeros((n, 3))
        draws = rng.random((n, 6))
        state[:, Z] = _scale(draws[:, 0], self.start_depth_range_m)
        state[:, PHI] = _scale(draws[:, 1], self.start_angle_range_rad)
        state[:, THETA] = _scale(draws[:, 2], self.start_angle_range_rad)
        goal[:, 0] = _scale(draws[:, 3], self.target_depth_range_m)
        goal[:, 1] = _scale(draws[:, 4], self.target_angle_range_rad)
        goal[:, 2] = _scale(draws[:, 5], self.target_angle_range_rad)
        if self.far_start_probability > 0:  # extra draws only when on: the uniform stream is kept
            self._far_starts(rng, state, goal)
        return Episode(state, goal)

    def _far_starts(self, rng: np.random.Generator, state: FloatArray, goal: FloatArray) -> None:
        """Move the rows drawn as far starts (``far_start_probability``) into the far region:
        start and target depth at opposite ends of their ranges (at least ``far_start_depth_m``
        apart where the ranges allow), roll and pitch of magnitude ``far_start_angle_rad`` up
        to the range's edge, random signs."""
        n = state.shape[0]
        u = rng.random((n, 6))
        far = u[:, 0] < self.far_start_probability
        lo, hi = self.start_depth_range_m
        t_lo, t_hi = self.target_depth_range_m
        down = u[:, 1] < 0.5
        gap = self.far_start_depth_m
        z0 = np.where(down, lo + u[:, 2] * max(0.0, (t_hi - gap) - lo),
                      hi - u[:, 2] * max(0.0, hi - (t_lo + gap)))
        zt = np.where(down, np.maximum(z0 + gap, t_lo), np.minimum(z0 - gap, t_hi))
        zt = np.clip(zt, t_lo, t_hi)
        a_max = max(abs(self.start_angle_range_rad[0]), abs(self.start_angle_range_rad[1]))
        a_min = min(self.far_start_angle_rad, a_max)
        mags = a_min + u[:, 3:5] * (a_max - a_min)
        signs = np.where(rng.random((n, 2)) < 0.5, -1.0, 1.0)
        state[far, Z] = z0[far]
        goal[far, 0] = zt[far]
        state[far, PHI] = (mags[:, 0] * signs[:, 0])[far]
        state[far, THETA] = (mags[:, 1] * signs[:, 1])[far]

    def goal_from_target(self, target: Any, n: int) -> FloatArray:
        """Target [z, phi, theta] (m, rad, rad), one row for all or (n, 3)."""
        return rows_of(target, n, 3, "target")

    def _pack(self) -> FloatArray:
        return np.array([*self.tracking_weights, self.thrust_weight, self.velocity_weight,
                         self.smoothness_weight, *self.near_tolerance, *self.far_tolerance,
                         self.terminal_reward, float(self.thrust_unit == "normalised"),
                         self.pitch_limit_rad, float(self.tracking_error == "absolute")],
                        dtype=np.float64)


@numba.njit(cache=True)
def _reference_kernel(t, goal, s, out):  # type: ignore[no-untyped-def]
    for i in range(goal.shape[0]):
        for j in range(3):
            out[i, j] = goal[i, j]


@numba.njit(cache=True)
def _observe_kernel(state, idx, t, goal, s, code, noise_std, noise, steps, out):  # type: ignore[no-untyped-def]
    """Sets 0 ``errors`` [z - z_exp, phi - phi_exp, theta - theta_exp, w, p, q], 1 ``paper``
    [z, phi, theta, w, p, q], 2 ``errors+target`` (errors, then the target)."""
    for i in range(state.shape[0]):
        for j in range(3):
            v = state[i, idx[j]]
            store_observation(out, i, j, v if code == 1 else v - goal[i, j], noise_std, noise, steps)
        for j in range(3, 6):
            store_observation(out, i, j, state[i, idx[j]], noise_std, noise, steps)
        if code == 2:
            for j in range(3):
                store_observation(out, i, 6 + j, goal[i, j], noise_std, noise, steps)


@numba.njit(cache=True)
def _reward_kernel(state, idx, t, goal, thrust, prev, limit, s, terms, reward, case):  # type: ignore[no-untyped-def]
    """Eq. 27 per row (see the module docstring); terms in the order of ``REWARD_TERMS``."""
    for i in range(state.shape[0]):
        e0 = state[i, idx[Z]] - goal[i, 0]
        e1 = state[i, idx[PHI]] - goal[i, 1]
        e2 = state[i, idx[THETA]] - goal[i, 2]
        d0, d1, d2 = abs(e0), abs(e1), abs(e2)
        near = d0 <= s[_NEAR] and d1 <= s[_NEAR + 1] and d2 <= s[_NEAR + 2]
        far = d0 >= s[_FAR] and d1 >= s[_FAR + 1] and d2 >= s[_FAR + 2]
        sum_f, d_f = thrust_terms(thrust, prev, limit, i, s[_NORMALISED] > 0.0)
        if far:
            row_case = CASE_TERMINAL
            for k in range(4):
                terms[k, i] = 0.0
            terms[4, i] = s[_TERMINAL]
        else:
            row_case = CASE_NEAR if near else CASE_OTHER
            if near:
                terms[0, i] = 0.0
            elif s[_ABSOLUTE] > 0.0:
                terms[0, i] = -(d0 * s[_LAMBDA] + d1 * s[_LAMBDA + 1] + d2 * s[_LAMBDA + 2])
            else:
                terms[0, i] = -(e0 * e0 * s[_LAMBDA] + e1 * e1 * s[_LAMBDA + 1]
                                + e2 * e2 * s[_LAMBDA + 2])
            terms[1, i] = -s[_W_THRUST] * sum_f
            w, p, q = state[i, idx[3]], state[i, idx[4]], state[i, idx[5]]
            terms[2, i] = -s[_W_VEL] * (w * w + p * p + q * q)
            terms[3, i] = -s[_W_SMOOTH] * d_f
            terms[4, i] = 0.0
        finish_row(terms, reward, case, i, invalid_attitude(state, idx, i, s[_PITCH]), row_case,
                   s[_TERMINAL])


DepthAttitudeTask.kernels = TaskKernels(_reward_kernel, _observe_kernel, _reference_kernel)


def _scale(u: FloatArray, bounds: tuple[float, float]) -> FloatArray:
    lo, hi = bounds
    return lo + (hi - lo) * u
