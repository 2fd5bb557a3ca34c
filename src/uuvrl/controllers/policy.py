"""The ONNX policy behind the :class:`~uuvrl.controllers.base.Controller` protocol.

- :class:`OnnxPolicy`: ``actor.onnx`` + ``policy.json`` run by onnxruntime only. This module does
  not import torch, so the ONNX policy works where torch is not installed (the ``deploy`` extra).
- :class:`PolicyController`: what every learned policy shares (observation width, batch
  bookkeeping, ``dt`` and thrust limits from ``policy.json``); the torch actor's controller,
  :class:`uuvrl.learning.policy.TorchPolicy`, builds on it.

``policy.json`` is read by :func:`uuvrl.policy_file.read_policy_file` only. Policies are
stateless (``reset`` only records N) and return actions in [-1, 1]: the ONNX graph outputs
thrust in newtons, which is divided back by the limits from ``policy.json``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.policy_file import PolicyFile, read_policy_file

FloatArray = NDArray[np.float64]


class PolicyController:
    """Shared checks of a learned policy: obs width, batch bookkeeping, dt and limits from
    ``policy.json`` (a :class:`~uuvrl.policy_file.PolicyFile`, or its dict, validated)."""

    def __init__(self, policy: PolicyFile | Mapping[str, Any]) -> None:
        self.policy_file = policy if isinstance(policy, PolicyFile) else PolicyFile.from_dict(policy)
        self.dt = self.policy_file.dt_s
        self.observation_names: list[str] = list(self.policy_file.observation_names)
        self.thruster_names: list[str] = list(self.policy_file.thruster_names)
        self.thrust_limit_n = np.asarray(self.policy_file.thrust_limit_n, dtype=np.float64)
        self.n_envs = 1

    @property
    def obs_dim(self) -> int:
        return len(self.observation_names)

    def reset(self, n_envs: int) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs!r}")
        self.n_envs = int(n_envs)

    def _check_obs(self, obs: Any) -> NDArray[np.float32]:
        x = np.asarray(obs, dtype=np.float32)
        if x.ndim == 1:
            x = x[None, :]
        if x.ndim != 2 or x.shape[1] != self.obs_dim:
            raise ValueError(
                f"observation must have shape (N, {self.obs_dim}) ({', '.join(self.observation_names)}),"
                f" got {np.shape(obs)}"
            )
        return x


class OnnxPolicy(PolicyController):
    """``actor.onnx`` under onnxruntime as a Controller (actions in [-1, 1]; no torch needed)."""

    def __init__(self, onnx_path: str | Path, policy: PolicyFile | Mapping[str, Any]) -> None:
        super().__init__(policy)
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(str(onnx_path), opts, providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime's own error types: a damaged or foreign file
            raise ValueError(f"{onnx_path}: not a readable ONNX model "
                             f"({' '.join(str(err).split())[:200]})") from None
        inputs = self.session.get_inputs()
        if len(inputs) != 1 or inputs[0].shape[-1] != self.obs_dim:
            raise ValueError(
                f"{onnx_path}: expected one input of width {self.obs_dim}, got "
                f"{[(i.name, i.shape) for i in inputs]}"
            )
        self._input = inputs[0].name
        outputs = self.session.get_outputs()
        width = outputs[0].shape[-1] if outputs and outputs[0].shape else None
        if len(outputs) != 1 or (isinstance(width, int) and width != len(self.thruster_names)):
            raise ValueError(
                f"{onnx_path}: expected one output of width {len(self.thruster_names)} (the "
                f"thrusters of policy.json), got {[(o.name, o.shape) for o in outputs]}"
            )

    @classmethod
    def from_run(cls, run_dir: str | Path) -> OnnxPolicy:
        """Load ``actor.onnx`` (the file ``policy.json`` names) and ``policy.json`` from a run (or
        deployment) folder."""
        run = Path(run_dir)
        policy = read_policy_file(run)
        path = run / policy.onnx_file
        if not path.exists():
            raise FileNotFoundError(f"no {policy.onnx_file} in {run}")
        return cls(path, policy)

    def thrust_n(self, obs: FloatArray) -> FloatArray:
        """The graph's own output: thrust (N, n_thr) in newtons."""
        out = self.session.run(None, {self._input: self._check_obs(obs)})[0]
        return np.asarray(out, dtype=np.float64)

    def act(self, obs: FloatArray, info: Mapping[str, Any] | None = None) -> FloatArray:
        return np.clip(self.thrust_n(obs) / self.thrust_limit_n, -1.0, 1.0)
