"""Controllers behind one protocol: the PID experts, LQR and nonlinear MPC baselines (by name
through :mod:`uuvrl.controllers.registry`) and the ONNX policy (torch-free); the torch policy is
:class:`uuvrl.learning.policy.TorchPolicy`."""

from __future__ import annotations

from uuvrl.controllers.base import CONTROLLER_INFO_KEYS, Controller, batch_info
from uuvrl.controllers.lqr import LQRConfig, LQRController
from uuvrl.controllers.mpc import MPCConfig, MPCController
from uuvrl.controllers.pid import PIDConfig, PIDController, PIDGains, PIDLoop, PIDTerms
from uuvrl.controllers.registry import build_controller, controller_for_env, controller_names

__all__ = [
    "CONTROLLER_INFO_KEYS", "Controller", "LQRConfig", "LQRController", "MPCConfig", "MPCController",
    "PIDConfig", "PIDController", "PIDGains", "PIDLoop", "PIDTerms", "batch_info", "build_controller",
    "controller_for_env", "controller_names",
]
