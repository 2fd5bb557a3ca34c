"""Controllers behind one protocol: the PID experts and the ONNX policy (torch-free); the torch
policy is :class:`uuvrl.learning.policy.TorchPolicy`."""

from __future__ import annotations

from uuvrl.controllers.base import CONTROLLER_INFO_KEYS, Controller, batch_info
from uuvrl.controllers.pid import PIDConfig, PIDController, PIDGains, PIDLoop, PIDTerms

__all__ = [
    "CONTROLLER_INFO_KEYS", "Controller", "PIDConfig", "PIDController", "PIDGains", "PIDLoop",
    "PIDTerms", "batch_info",
]
