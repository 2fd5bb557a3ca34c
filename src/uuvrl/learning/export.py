"""What a finished run hands on: ``actor.safetensors``, ``actor.onnx`` and ``policy.json``.

- ``actor.safetensors``: the actor's weights, with its shape (obs_dim, act_dim, hidden) and a
  SHA-256 of the content in the file's metadata, loadable without pickle (:func:`load_actor`,
  which checks the checksum where the file has one).
- ``actor.onnx``: the actor with the scaling to newtons inside: input ``obs`` (B, obs_dim)
  float32, output ``thrust_n`` (B, n_thr) = tanh(MLP(obs)) * limit. The graph is written
  directly with ``onnx.helper`` (Gemm/Relu/Tanh/Mul), so it needs no torch exporter. Its
  SHA-256 goes into ``policy.json`` (``"sha256": {"actor.onnx": HEX}``), checked on load.
- ``policy.json``: what a user of the policy needs besides the weights: observation names and
  layout, thruster names and limits, dt, task and env options. The file belongs to
  :mod:`uuvrl.policy_file`; :func:`policy_metadata` and :func:`write_policy_json` are the
  trainer's entry points to it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from uuvrl.io import FileFormatError, atomic_write_bytes, sha256_hex
from uuvrl.learning.checkpoint import read_safetensors, write_safetensors
from uuvrl.learning.networks import Actor
from uuvrl.policy_file import POLICY_FORMAT, PolicyFile

__all__ = ["POLICY_FORMAT", "actor_onnx_model", "export_onnx", "load_actor", "onnx_checksums",
           "policy_metadata", "save_actor", "torch_thrust", "write_policy_json"]


def _linears(actor: Actor) -> list[nn.Linear]:
    return [m for m in actor.net if isinstance(m, nn.Linear)]


def save_actor(actor: Actor, path: str | Path) -> None:
    """Write the actor's weights and shape to a safetensors file, with its checksum, atomically."""
    tensors = {k: v.detach().contiguous().clone() for k, v in actor.state_dict().items()}
    meta = {"obs_dim": str(actor.obs_dim), "act_dim": str(actor.act_dim),
            "hidden": json.dumps(list(actor.hidden))}
    write_safetensors(path, tensors, meta)


def load_actor(path: str | Path) -> Actor:
    """Rebuild an :class:`Actor` from :func:`save_actor`'s file; a damaged file (checksum,
    truncation, header) or one that is no actor raises :class:`~uuvrl.io.FileFormatError` naming
    it, a missing one FileNotFoundError."""
    state, meta = read_safetensors(path, FileFormatError, "actor file")
    try:
        actor = Actor(int(meta["obs_dim"]), int(meta["act_dim"]), json.loads(meta["hidden"]))
    except KeyError as err:
        raise FileFormatError(f"{path}: not an actor file (metadata lacks {err.args[0]!r})") from None
    except (TypeError, ValueError) as err:
        raise FileFormatError(f"{path}: not an actor file (bad shape metadata: {err})") from None
    try:
        actor.load_state_dict(state)
    except RuntimeError as err:
        raise FileFormatError(f"{path}: the weights do not fit the shape in its metadata ({err})") from None
    return actor.eval()


def actor_onnx_model(actor: Actor, thrust_limit_n: Sequence[float]) -> Any:
    """The ONNX model (opset 17) of ``obs -> tanh(MLP(obs)) * thrust_limit_n``."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    limit = np.asarray(thrust_limit_n, dtype=np.float32).reshape(-1)
    if limit.shape[0] != actor.act_dim:
        raise ValueError(f"thrust_limit_n has {limit.shape[0]} entries, the actor {actor.act_dim}")
    nodes, inits = [], []
    x = "obs"
    linears = _linears(actor)
    for i, lin in enumerate(linears):
        w = numpy_helper.from_array(lin.weight.detach().numpy().astype(np.float32), f"W{i}")
        b = numpy_helper.from_array(lin.bias.detach().numpy().astype(np.float32), f"b{i}")
        inits += [w, b]
        nodes.append(helper.make_node("Gemm", [x, f"W{i}", f"b{i}"], [f"h{i}"], transB=1))
        x = f"h{i}"
        if i < len(linears) - 1:
            nodes.append(helper.make_node("Relu", [x], [f"r{i}"]))
            x = f"r{i}"
    nodes.append(helper.make_node("Tanh", [x], ["action"]))
    inits.append(numpy_helper.from_array(limit, "thrust_limit_n"))
    nodes.append(helper.make_node("Mul", ["action", "thrust_limit_n"], ["thrust_n"]))
    graph = helper.make_graph(
        nodes, "uuvrl_actor",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", actor.obs_dim])],
        [helper.make_tensor_value_info("thrust_n", TensorProto.FLOAT, ["batch", actor.act_dim])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)],
                              producer_name="uuvrl")
    model.ir_version = 8  # readable by onnxruntime >= 1.11
    onnx.checker.check_model(model)
    return model


def export_onnx(actor: Actor, thrust_limit_n: Sequence[float], path: str | Path) -> str:
    """Write :func:`actor_onnx_model` to ``path`` atomically; returns the file's SHA-256 (what
    ``policy.json`` records under ``sha256``, :func:`onnx_checksums`)."""
    data = actor_onnx_model(actor, thrust_limit_n).SerializeToString()
    atomic_write_bytes(path, data)
    return sha256_hex(data)


def onnx_checksums(path: str | Path, sha256: str) -> dict[str, Any]:
    """The ``policy.json`` entry that lets a reader check the ONNX file beside it:
    ``{"sha256": {FILE_NAME: HEX}}`` (checked by :class:`uuvrl.controllers.policy.OnnxPolicy`)."""
    return {"sha256": {Path(path).name: sha256}}


def policy_metadata(
    *, observation_names: Sequence[str], thruster_names: Sequence[str],
    thrust_limit_n: Sequence[float], dt: float, task: str, env_id: str,
    env_options: Mapping[str, Any], algorithm: str, extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The ``policy.json`` record of a trained actor, as a JSON-ready dict (validated by
    :class:`~uuvrl.policy_file.PolicyFile`). ``extra`` holds the optional fields
    (``observation_set``, ``vehicle``, ``actuated_thrusters``, ``episodes``, ``env_steps``,
    ``seed``, ``residual``) and any further keys."""
    known = {"observation_set", "vehicle", "actuated_thrusters", "episodes", "env_steps", "seed",
             "residual"}
    more = dict(extra or {})
    fields = {k: more.pop(k) for k in list(more) if k in known}
    policy = PolicyFile(
        observation_names=tuple(observation_names), thruster_names=tuple(thruster_names),
        thrust_limit_n=tuple(float(v) for v in thrust_limit_n), dt_s=float(dt), task=task,
        env_id=env_id, env_options=dict(env_options), algorithm=algorithm, extra=more, **fields,
    )
    return policy.to_dict()


def write_policy_json(meta: Mapping[str, Any], path: str | Path) -> None:
    """Validate ``meta`` (a :func:`policy_metadata` dict) and write it to ``path`` atomically."""
    PolicyFile.from_dict(meta, source=path).write(path)


def torch_thrust(actor: Actor, obs: np.ndarray, thrust_limit_n: Sequence[float]) -> np.ndarray:
    """Reference: the torch actor's thrust (N) for obs (B, obs_dim), as the ONNX graph computes."""
    with torch.no_grad():
        a = actor(torch.as_tensor(obs, dtype=torch.float32)).numpy()
    return a * np.asarray(thrust_limit_n, dtype=np.float32)
