"""uuvrl: motion control of unmanned underwater vehicles by imitation + deep reinforcement learning.

Importing the package registers the Gymnasium environments (``uuvrl/DepthAttitude-v0``,
``uuvrl/DepthTracking-v0``, ``uuvrl/BlueROV2DepthAttitude-v0``).
"""

from __future__ import annotations

import os

# Idle OpenMP workers must sleep, not spin: Numba's parallel simulator kernel and PyTorch share
# the cores, and with spinning workers every torch op next to the simulator ran ~30x slower
# (measured: a BC step 28 ms instead of 2 ms). Set before any OpenMP runtime starts; a user's own
# setting wins. See docs/simulator.md, "Threads".
OMP_POLICY_FROM_USER = "OMP_WAIT_POLICY" in os.environ
"""Whether the process started with an ``OMP_WAIT_POLICY`` of its own (else uuvrl set PASSIVE)."""
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"


from uuvrl.envs import register_envs  # noqa: E402 (after the OpenMP policy above)

register_envs()
