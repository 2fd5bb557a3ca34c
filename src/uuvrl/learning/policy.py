"""The torch actor behind the :class:`~uuvrl.controllers.base.Controller` protocol.

:class:`TorchPolicy` runs an :class:`~uuvrl.learning.networks.Actor` (from a run folder's
``actor.safetensors`` + ``policy.json``, or in memory) and returns actions in [-1, 1]. It shares
its checks with the ONNX policy (:class:`uuvrl.controllers.policy.PolicyController`); the ONNX
one needs no torch and stays in :mod:`uuvrl.controllers.policy`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from uuvrl.controllers.policy import PolicyController
from uuvrl.learning.export import load_actor
from uuvrl.learning.networks import Actor
from uuvrl.policy_file import PolicyFile, read_policy_file

FloatArray = NDArray[np.float64]
ACTOR_FILE = "actor.safetensors"


class TorchPolicy(PolicyController):
    """The torch actor as a Controller: ``act(obs (N, d), info) -> (N, n_thr)`` in [-1, 1]."""

    def __init__(self, actor: Actor, policy: PolicyFile | Mapping[str, Any]) -> None:
        super().__init__(policy)
        if actor.obs_dim != self.obs_dim or actor.act_dim != len(self.thruster_names):
            raise ValueError(
                f"actor is ({actor.obs_dim} -> {actor.act_dim}), policy.json says "
                f"({self.obs_dim} -> {len(self.thruster_names)})"
            )
        self.actor = actor.eval()

    @classmethod
    def from_run(cls, run_dir: str | Path) -> TorchPolicy:
        """Load ``actor.safetensors`` and ``policy.json`` from a run folder."""
        run = Path(run_dir)
        path = run / ACTOR_FILE
        if not path.exists():
            raise FileNotFoundError(f"no {ACTOR_FILE} in {run}")
        return cls(load_actor(path), read_policy_file(run))

    def act(self, obs: FloatArray, info: Mapping[str, Any] | None = None) -> FloatArray:
        x = self._check_obs(obs)
        with torch.no_grad():
            a = self.actor(torch.from_numpy(x)).numpy()
        return a.astype(np.float64)


__all__ = ["ACTOR_FILE", "TorchPolicy"]
