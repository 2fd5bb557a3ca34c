"""What a vehicle's sensors report and when its commands arrive: the env's measured state and
control delay (:mod:`uuvrl.envs` options ``obs_noise_std``, ``sensor_bias``, ``control_delay_steps``).

- The measured state is the physical state with, on each task-state entry (``z, phi, theta, w,
  p, q``), the constant ``sensor_bias`` of that entry and the very noise sample the observation
  entry that reads it received at this step. So a controller reading ``info["measured_state"]``
  (the PID, LQR, MPC) and one reading the observation (a learned policy) see one measurement.
- An observation entry reads task-state entry ``k`` when its name is ``k`` or ``k_err``
  (``z_err = z - z_exp``); target entries (``z_exp``) read none and get no bias or noise here.
- A control delay of ``d`` steps applies at step ``k`` the action computed at step ``k - d``
  (zero thrust for the first ``d`` steps of an episode).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.tasks.base import TASK_STATE_NAMES

FloatArray = NDArray[np.float64]


def observation_state_index(observation_names: Sequence[str]) -> NDArray[np.intp]:
    """Task-state entry (0..5 in :data:`TASK_STATE_NAMES`) each observation entry reads, -1 for none."""
    out = []
    for name in observation_names:
        base = name[:-4] if name.endswith("_err") else name
        out.append(TASK_STATE_NAMES.index(base) if base in TASK_STATE_NAMES else -1)
    return np.array(out, dtype=np.intp)


def sensor_bias(value: Any) -> FloatArray:
    """The option ``sensor_bias`` as 6 offsets ``[z, phi, theta, w, p, q]`` (m, rad, m/s, rad/s)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(len(TASK_STATE_NAMES), float(arr))
    if arr.shape != (len(TASK_STATE_NAMES),) or not np.isfinite(arr).all():
        raise ValueError(f"option 'sensor_bias' must be a finite number or 6 of them "
                         f"{list(TASK_STATE_NAMES)}, got {value!r}")
    return arr


def delay_steps(value: Any) -> int:
    """The option ``control_delay_steps``, checked: an integer >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"option 'control_delay_steps' must be an integer >= 0, got {value!r}")
    return int(value)


class Sensors:
    """Bias and noise of the measured state for ``n`` vehicles (see the module docstring)."""

    def __init__(self, observation_names: Sequence[str], state_idx: NDArray[np.intp],
                 noise_std: FloatArray, bias: FloatArray) -> None:
        reads = observation_state_index(observation_names)
        self.obs_entries = np.flatnonzero(reads >= 0)
        """Observation entries that read a task-state entry."""
        self.state_cols = np.asarray(state_idx)[reads[self.obs_entries]]
        """Column of the vehicle state each of those entries reads."""
        self.noise_std = noise_std[self.obs_entries]
        self._reads = reads
        self._state_idx = np.asarray(state_idx)
        self.set_bias(bias)

    def set_bias(self, bias: FloatArray) -> None:
        """Replace the offset on ``[z, phi, theta, w, p, q]`` (6,) (a new episode's draw)."""
        bias = np.asarray(bias, dtype=np.float64)
        self.bias = bias
        self.obs_bias = np.zeros(len(self._reads), dtype=np.float32)
        self.obs_bias[self.obs_entries] = bias[self._reads[self.obs_entries]]
        self.biased = bool(np.any(bias != 0))
        self._bias_cols = self._state_idx[np.flatnonzero(bias)]
        self._bias_vals = bias[np.flatnonzero(bias)]

    def add_bias(self, obs: NDArray[np.float32]) -> None:
        """Add the sensor bias to observations (n, obs_dim) in place."""
        if self.biased:
            obs += self.obs_bias

    def measured(self, x: FloatArray, noise: FloatArray | None, steps: NDArray[np.int64]) -> FloatArray:
        """Measured states (n, n_x) (new) for true states ``x`` at step counts ``steps``."""
        out = x.copy()
        if self.biased:
            out[:, self._bias_cols] += self._bias_vals
        if noise is not None and self.obs_entries.size:
            rows = np.arange(x.shape[0])
            sample = noise[rows[:, None], steps[:, None], self.obs_entries[None, :]]
            out[:, self.state_cols] += self.noise_std * sample
        return out


class DelayLine:
    """Actions of ``n`` vehicles held back ``d`` control periods (``d = 0``: passed through)."""

    def __init__(self, n: int, n_act: int, d: int) -> None:
        self.d = d
        self._buf = np.zeros((n, d, n_act))
        self._head = 0

    def set_delay(self, d: int) -> None:
        """Hold actions ``d`` periods from now on, pending ones dropped (a new episode's draw)."""
        n, _, n_act = self._buf.shape
        self.d = int(d)
        self._buf = np.zeros((n, self.d, n_act))
        self._head = 0

    def push(self, actions: FloatArray) -> FloatArray:
        """The actions to apply now (new) after storing ``actions`` for ``d`` steps later."""
        if self.d == 0:
            return actions
        out = self._buf[:, self._head].copy()
        self._buf[:, self._head] = actions
        self._head = (self._head + 1) % self.d
        return out

    def clear(self, rows: NDArray[np.intp]) -> None:
        """Drop the pending actions of ``rows`` (a new episode starts with zero thrust)."""
        self._buf[rows] = 0.0
