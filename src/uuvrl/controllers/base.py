"""The ``Controller`` protocol shared by evaluation, demonstration recording and deployment.

A controller acts on a batch of ``N`` environments at once. It sees what a Gymnasium env hands
out: the observation and the ``info`` dict, batched along a leading axis. The keys a controller
may rely on are:

- ``"state"``: physical state (N, n_x), in the vehicle's ``state_names`` order (ODIN:
  ``[z, phi, theta, w, p, q]`` in m, rad, rad, m/s, rad/s, rad/s);
- ``"reference"``: what the task asks for (N, k) (task 1: ``[z, phi, theta]`` targets; task 2:
  ``[z_ref]``);
- ``"t"``: each environment's time at the start of the step (N,), s;
- ``"measured_state"`` (optional, same shape as ``"state"``): what the sensors report, with the
  observation's noise and the sensor bias (:mod:`uuvrl.sensing`). Where an env gives it, the
  model-based controllers (PID, LQR, MPC) act on it, as a real one would; ``"state"`` stays the
  true state, for metrics and plots.

``act`` returns normalised actions (N, n_thr) in ``[-1, 1]``; the env maps them to newtons with
``uuvrl.envs.action_to_thrust`` (``thrust = action * limit``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

CONTROLLER_INFO_KEYS: tuple[str, ...] = ("state", "reference", "t")
"""The ``info`` entries every controller may read (batched along axis 0)."""
MEASURED_STATE_KEY = "measured_state"
"""The optional ``info`` entry with the sensors' view of ``state`` (used instead of it when given)."""


@runtime_checkable
class Controller(Protocol):
    """Anything that maps batched (observation, info) to normalised thruster actions."""

    dt: float
    """Control period the controller was designed for, s."""

    def reset(self, n_envs: int) -> None:
        """Forget all internal state and prepare for ``n_envs`` environments."""

    def act(self, obs: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        """Actions (N, n_thr) in [-1, 1] for observations (N, obs_dim) and batched ``info``."""


def batch_info(info: Mapping[str, Any]) -> dict[str, Any]:
    """Add a leading batch axis of 1 to a single env's ``info`` entries used by controllers.

    ``state`` (n_x,) -> (1, n_x), ``reference`` (k,) -> (1, k), ``t`` scalar -> (1,); other
    entries are passed through unchanged.
    """
    out = dict(info)
    for key in (*CONTROLLER_INFO_KEYS, MEASURED_STATE_KEY):
        if key not in info:
            continue
        arr = np.asarray(info[key], dtype=np.float64)
        out[key] = arr.reshape(1) if key == "t" else arr.reshape(1, -1)
    return out


def check_info(
    info: Mapping[str, Any], n_envs: int, n_state: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Validated (state (N, n_x), reference (N, k), t (N,)) from a batched ``info``; the state is
    ``info["measured_state"]`` where the info has it, else ``info["state"]``.

    Raises ``KeyError``/``ValueError`` naming the missing key or the bad shape.
    """
    for key in CONTROLLER_INFO_KEYS:
        if key not in info:
            raise KeyError(
                f"controller info is missing {key!r}; it needs {list(CONTROLLER_INFO_KEYS)}"
            )
    state = np.asarray(info.get(MEASURED_STATE_KEY, info["state"]), dtype=np.float64)
    ref = np.asarray(info["reference"], dtype=np.float64)
    t = np.asarray(info["t"], dtype=np.float64)
    if state.shape != (n_envs, n_state):
        raise ValueError(f"info['state'] must have shape ({n_envs}, {n_state}), got {state.shape}")
    if ref.ndim != 2 or ref.shape[0] != n_envs:
        raise ValueError(f"info['reference'] must have shape ({n_envs}, k), got {ref.shape}")
    if t.shape != (n_envs,):
        raise ValueError(f"info['t'] must have shape ({n_envs},), got {t.shape}")
    return state, ref, t
