"""Training checkpoints: one safetensors file, tensors in the body, JSON in its metadata.

A single-seed checkpoint holds everything a run needs to continue bit-for-bit: networks and
targets, optimiser states, the replay buffer, every random stream (python, numpy, torch, the
agent's and the buffer's generators) and the counters. A seed batch's checkpoint holds the same
for every seed (the lanes' ``state``) and each seed's episode counters
(:meth:`uuvrl.learning.trainer.Trainer.save_checkpoint`). There is no pickle anywhere: tensors are stored by
safetensors and the rest is JSON in the file's ``__metadata__`` under ``"uuvrl"``. The file is
written to a temporary name and moved into place with ``os.replace``, so a crash leaves the
previous checkpoint whole. The file's metadata also holds a SHA-256 of its whole content
(``"sha256"``, :func:`content_sha256`), checked on load: a checkpoint with flipped bytes is
refused, naming the file, instead of resuming into different numbers.
"""

from __future__ import annotations

import hashlib
import json
import random
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from safetensors import safe_open
from safetensors.torch import save_file

from uuvrl.io import FileFormatError, atomic_path
from uuvrl.learning.replay import ReplayBuffer

CHECKPOINT_FORMAT = "uuvrl-checkpoint-1"
CHECKSUM_KEY = "sha256"
"""The metadata key of a safetensors file's :func:`content_sha256` (checkpoints and actors)."""


class CheckpointError(FileFormatError):
    """A checkpoint cannot be used: unreadable, of another format, or of another config."""


class Agent(Protocol):
    """What an agent exposes for checkpointing (``ILTD3`` and ``TD3Agent`` do)."""

    def modules(self) -> dict[str, torch.nn.Module]: ...
    def optimizers(self) -> dict[str, torch.optim.Optimizer]: ...
    def generators(self) -> dict[str, torch.Generator]: ...
    def counters(self) -> dict[str, Any]: ...
    def load_counters(self, c: dict[str, Any]) -> None: ...


def _optimizer_parts(
    name: str, opt: torch.optim.Optimizer
) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    sd = opt.state_dict()
    tensors = {}
    keys: dict[str, list[str]] = {}
    for idx, state in sd["state"].items():
        keys[str(idx)] = []
        for k, v in state.items():
            t = v if isinstance(v, torch.Tensor) else torch.tensor(v)
            tensors[f"optim.{name}.{idx}.{k}"] = t.detach().clone().contiguous()
            keys[str(idx)].append(k)
    return tensors, {"param_groups": sd["param_groups"], "state_keys": keys}


def _load_optimizer(name: str, opt: torch.optim.Optimizer, tensors: dict[str, torch.Tensor],
                    meta: dict[str, Any]) -> None:
    groups = meta["param_groups"]
    for g in groups:
        if "betas" in g:
            g["betas"] = tuple(g["betas"])
    state = {int(idx): {k: tensors[f"optim.{name}.{idx}.{k}"] for k in ks}
             for idx, ks in meta["state_keys"].items()}
    opt.load_state_dict({"state": state, "param_groups": groups})


def agent_parts(agent: Agent, replay: ReplayBuffer, prefix: str = ""
                ) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """(tensors, JSON record) of one learner and its buffer: networks, optimiser states,
    generators, the buffer's rows and counters. ``prefix`` goes in front of every tensor name
    (one prefix per seed when a checkpoint holds several)."""
    tensors: dict[str, torch.Tensor] = {}
    for name, module in agent.modules().items():
        for k, v in module.state_dict().items():
            tensors[f"{prefix}module.{name}.{k}"] = v.detach().clone().contiguous()
    optim_meta = {}
    for name, opt in agent.optimizers().items():
        t, m = _optimizer_parts(name, opt)
        tensors.update({prefix + k: v for k, v in t.items()})
        optim_meta[name] = m
    for name, gen in agent.generators().items():
        tensors[f"{prefix}generator.{name}"] = gen.get_state()
    tensors.update({prefix + k: v for k, v in replay.tensors().items()})
    return tensors, {"agent": agent.counters(), "optimizers": optim_meta, "replay": replay.counters()}


def load_agent_parts(agent: Agent, replay: ReplayBuffer, tensors: Mapping[str, torch.Tensor],
                     meta: Mapping[str, Any], prefix: str = "") -> None:
    """Put what :func:`agent_parts` recorded (under ``prefix``) back into ``agent`` and ``replay``."""
    own = {k[len(prefix):]: v for k, v in tensors.items() if k.startswith(prefix)}
    for name, module in agent.modules().items():
        head = f"module.{name}."
        module.load_state_dict({k[len(head):]: v for k, v in own.items() if k.startswith(head)})
    for name, opt in agent.optimizers().items():
        _load_optimizer(name, opt, own, meta["optimizers"][name])
    for name, gen in agent.generators().items():
        gen.set_state(own[f"generator.{name}"].clone())
    replay.load(own, meta["replay"])
    agent.load_counters(meta["agent"])


def rng_parts() -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """(tensors, JSON record) of the process-wide random streams: torch, python, numpy."""
    py_state = random.getstate()
    np_state: Any = np.random.get_state()  # noqa: NPY002 (the legacy global stream, for third-party code)
    return {"rng.torch": torch.get_rng_state()}, {
        "python": [py_state[0], list(py_state[1]), py_state[2]],
        "numpy": [np_state[0], np_state[1].tolist(), *np_state[2:]],
    }


def load_rng(tensors: Mapping[str, torch.Tensor], meta: Mapping[str, Any]) -> None:
    """Put what :func:`rng_parts` recorded back into the process-wide random streams."""
    torch.set_rng_state(tensors["rng.torch"].clone())
    py = meta["python"]
    random.setstate((py[0], tuple(py[1]), py[2]))
    npst = meta["numpy"]
    np.random.set_state((str(npst[0]), np.asarray(npst[1], dtype=np.uint32),  # noqa: NPY002
                         int(npst[2]), int(npst[3]), float(npst[4])))


def capture(
    agent: Agent, replay: ReplayBuffer, extra: dict[str, Any]
) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """(tensors, JSON record) of a single-seed run: the agent, buffer, global RNGs and ``extra``
    counters."""
    tensors, parts = agent_parts(agent, replay)
    rng_t, rng_m = rng_parts()
    tensors.update(rng_t)
    return tensors, {"format": CHECKPOINT_FORMAT, **parts, "rng": rng_m, **extra}


def restore(agent: Agent, replay: ReplayBuffer, tensors: dict[str, torch.Tensor],
            meta: dict[str, Any]) -> None:
    """Put what :func:`capture` recorded back into ``agent``, ``replay`` and the global RNGs."""
    try:
        load_agent_parts(agent, replay, tensors, meta)
        load_rng(tensors, meta["rng"])
    except (KeyError, RuntimeError, ValueError, TypeError, IndexError) as err:
        raise CheckpointError(f"checkpoint does not fit this run: {type(err).__name__}: {err}") from None


def content_sha256(tensors: Mapping[str, torch.Tensor], metadata: Mapping[str, str]) -> str:
    """SHA-256 of a safetensors file's content, independent of its byte layout: every metadata
    entry except :data:`CHECKSUM_KEY`, then every tensor's name, dtype, shape and bytes, each in
    name order."""
    h = hashlib.sha256()
    for key in sorted(metadata):
        if key != CHECKSUM_KEY:
            h.update(json.dumps([key, metadata[key]]).encode())
    for name in sorted(tensors):
        t = tensors[name].detach().cpu().contiguous()
        h.update(json.dumps([name, str(t.dtype), list(t.shape)]).encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().data)
    return h.hexdigest()


def write_safetensors(path: str | Path, tensors: Mapping[str, torch.Tensor],
                      metadata: Mapping[str, str]) -> None:
    """Write ``tensors`` and ``metadata`` with their :func:`content_sha256` under
    :data:`CHECKSUM_KEY`, atomically (a temporary file in the same folder, then a rename)."""
    meta = {**metadata, CHECKSUM_KEY: content_sha256(tensors, metadata)}
    with atomic_path(path) as tmp:
        save_file(dict(tensors), str(tmp), metadata=meta)


def read_safetensors(path: str | Path, error: type[ValueError] = FileFormatError,
                     kind: str = "safetensors file") -> tuple[dict[str, torch.Tensor], dict[str, str]]:
    """(tensors, metadata) of a safetensors file, its checksum verified where it has one (files
    written before checksums have none and load as they are). A missing file raises
    FileNotFoundError; anything unreadable (truncated, a damaged header, tensor bytes that no
    longer match the checksum) raises ``error`` naming the file (and ``kind``, what it should be)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such file: {path}")
    if not path.is_file():
        raise error(f"{path}: is a folder, not a {kind}")
    try:
        with safe_open(str(path), framework="pt") as fh:
            metadata = dict(fh.metadata() or {})
            tensors = {k: fh.get_tensor(k) for k in fh.keys()}  # noqa: SIM118 (safe_open is no dict)
    except Exception as err:  # safetensors, OS and torch errors alike: the file is unreadable
        raise error(f"{path}: not a readable {kind} ({type(err).__name__}: {err})") from None
    recorded = metadata.get(CHECKSUM_KEY)
    if recorded is not None and recorded != content_sha256(tensors, metadata):
        raise error(f"{path}: damaged: its content does not match the SHA-256 recorded in the "
                    "file (tensor data or metadata changed since it was written)")
    return tensors, metadata


def save(path: str | Path, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
    """Write a checkpoint atomically, with its checksum (:func:`write_safetensors`)."""
    write_safetensors(path, tensors, {"uuvrl": json.dumps(meta)})


def load(path: str | Path) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Read a checkpoint; :class:`CheckpointError` naming the file if it is missing, truncated,
    damaged (checksum), or of another format."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"no checkpoint at {path}")
    tensors, metadata = read_safetensors(path, CheckpointError, "checkpoint")
    raw = metadata.get("uuvrl")
    if raw is None:
        raise CheckpointError(f"{path} is a safetensors file but not a uuvrl checkpoint")
    try:
        meta = json.loads(raw)
    except json.JSONDecodeError as err:
        raise CheckpointError(f"{path}: checkpoint metadata is not valid JSON ({err})") from None
    if not isinstance(meta, dict) or meta.get("format") != CHECKPOINT_FORMAT:
        found = meta.get("format") if isinstance(meta, dict) else meta
        raise CheckpointError(f"{path}: checkpoint format {found!r}, expected {CHECKPOINT_FORMAT!r}")
    return tensors, meta
