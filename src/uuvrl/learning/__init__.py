"""Learning controllers: a learner protocol and registry, networks, replay, BC, TD3 (DDPG =
switches off), IL-TD3, residual TD3 on the PID, and the one training loop.

Read in this order: :mod:`.protocol` (what a learner is) and :mod:`.registry` (how
``algo.name`` finds it), :mod:`.networks`, :mod:`.replay`, :mod:`.td3`, :mod:`.ddpg`, :mod:`.bc`,
:mod:`.il_td3`, :mod:`.residual`, then :mod:`.trainer` (the loop behind ``uuvrl train``) with :mod:`.config`,
:mod:`.run_folder`, :mod:`.checkpoint` and :mod:`.export`; :mod:`.fast` and :mod:`.seeds` are
the TD3 family's fast path. Needs the ``learn`` extra (torch, safetensors, onnx); the names
below are imported on first use, so ``import uuvrl.learning`` (and the torch-free
:mod:`.config`, :mod:`.registry`, :mod:`.run_folder`) does not load torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "AlgoConfig": "config", "Config": "config", "EnvConfig": "config", "SpeedConfig": "config",
    "TrainConfig": "config", "load_config": "config",
    "ILTD3": "il_td3", "make_agent": "il_td3", "ResidualTD3": "residual",
    "Actor": "networks", "Critic": "networks", "EnsembleCritic": "networks",
    "Batch": "replay", "ReplayBuffer": "replay",
    "TD3": "td3", "TD3Agent": "td3",
    "Learner": "protocol", "LearnerLanes": "protocol", "SeedLanes": "protocol",
    "LearnerSpec": "registry", "register": "registry",
    "Trainer": "trainer",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'uuvrl.learning' has no attribute {name!r}")
    return getattr(importlib.import_module(f"uuvrl.learning.{module}"), name)
