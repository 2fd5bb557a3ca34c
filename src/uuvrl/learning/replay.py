"""Replay buffer RB of Algorithm 1: preallocated contiguous tensors, FIFO at capacity.

Holds transitions ``(s_t, F_t, r_t, s_{t+1}, terminated_t)`` with actions normalised to [-1, 1].
When full, each new transition overwrites the oldest (paper: "the oldest tuple is removed",
m_max = 120,000). Sampling draws uniform indices with the buffer's own ``torch.Generator``, so a
run is reproducible and its sampling stream can be checkpointed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

Data = np.ndarray | torch.Tensor | float | bool
"""What :meth:`ReplayBuffer.add` takes: arrays, tensors or (for n = 1) scalars."""


@dataclass(frozen=True)
class Batch:
    """A sampled mini-batch, each (B, ...) float32: obs, actions in [-1, 1], rewards (B,),
    next_obs, terminated (B,) as 0/1 (truncation is not termination)."""

    obs: torch.Tensor
    actions: torch.Tensor
    rewards: torch.Tensor
    next_obs: torch.Tensor
    terminated: torch.Tensor


class ReplayBuffer:
    """FIFO replay of ``capacity`` transitions in preallocated tensors (see the module docstring)."""

    FIELDS = ("obs", "actions", "rewards", "next_obs", "terminated")

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, seed: int = 0) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.obs = torch.zeros(self.capacity, self.obs_dim)
        self.actions = torch.zeros(self.capacity, self.act_dim)
        self.rewards = torch.zeros(self.capacity)
        self.next_obs = torch.zeros(self.capacity, self.obs_dim)
        self.terminated = torch.zeros(self.capacity)
        self.ptr = 0
        """Index the next transition is written to."""
        self.size = 0
        """Number of transitions held (<= capacity)."""
        self.generator = torch.Generator().manual_seed(int(seed))
        self._rows = self._views()
        """numpy views of the buffers (same memory), for :meth:`add` of one transition."""

    def _views(self) -> tuple[np.ndarray, ...]:
        return tuple(getattr(self, name).numpy() for name in self.FIELDS)

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: Data,
        actions: Data,
        rewards: Data,
        next_obs: Data,
        terminated: Data,
    ) -> None:
        """Append n transitions: obs (n, obs_dim), actions (n, act_dim), rewards (n,), next_obs,
        terminated (n,) bool/0-1; the oldest are overwritten when full. One transition (a 1-D
        ``obs``, the training loop's case) is written through numpy views: five stores instead
        of fifteen torch ops, the same float32 values."""
        if np.ndim(obs) == 1 and not isinstance(obs, torch.Tensor):
            i = self.ptr
            if self._rows[0].ctypes.data != self.obs.data_ptr():  # the buffers were rebound
                self._rows = self._views()
            o1, a1, r1, n1, t1 = self._rows
            o1[i] = np.reshape(obs, self.obs_dim)
            a1[i] = np.reshape(actions, self.act_dim)
            r1[i] = rewards
            n1[i] = np.reshape(next_obs, self.obs_dim)
            t1[i] = terminated
            self.ptr = (i + 1) % self.capacity
            self.size = min(self.size + 1, self.capacity)
            return
        o = torch.as_tensor(obs, dtype=torch.float32).reshape(-1, self.obs_dim)
        n = o.shape[0]
        if n > self.capacity:
            raise ValueError(f"cannot add {n} transitions to a buffer of capacity {self.capacity}")
        values = (
            o,
            torch.as_tensor(actions, dtype=torch.float32).reshape(n, self.act_dim),
            torch.as_tensor(rewards, dtype=torch.float32).reshape(n),
            torch.as_tensor(next_obs, dtype=torch.float32).reshape(n, self.obs_dim),
            torch.as_tensor(terminated, dtype=torch.float32).reshape(n),
        )
        end = self.ptr + n
        if end <= self.capacity:
            for name, v in zip(self.FIELDS, values):
                getattr(self, name)[self.ptr:end] = v
        else:
            first = self.capacity - self.ptr
            for name, v in zip(self.FIELDS, values):
                dst = getattr(self, name)
                dst[self.ptr:] = v[:first]
                dst[: n - first] = v[first:]
        self.ptr = end % self.capacity
        self.size = min(self.size + n, self.capacity)

    def sample_indices(self, batch_size: int) -> torch.Tensor:
        """Uniform indices into the held transitions (batch_size,), int64."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return torch.randint(0, self.size, (batch_size,), generator=self.generator)

    def sample(self, batch_size: int) -> Batch:
        """A uniform mini-batch of held transitions (with replacement)."""
        idx = self.sample_indices(batch_size)
        return Batch(
            self.obs[idx], self.actions[idx], self.rewards[idx], self.next_obs[idx],
            self.terminated[idx],
        )

    # ---- checkpointing: tensors for safetensors, counters for JSON -------------------------
    def tensors(self) -> dict[str, torch.Tensor]:
        """Held rows of every field and the generator state (uint8), for a checkpoint."""
        out = {f"replay.{name}": getattr(self, name)[: self.size].contiguous() for name in self.FIELDS}
        out["replay.generator"] = self.generator.get_state()
        return out

    def counters(self) -> dict[str, int]:
        return {"ptr": self.ptr, "size": self.size, "capacity": self.capacity}

    def load(self, tensors: dict[str, torch.Tensor], counters: dict[str, int]) -> None:
        """Restore what :meth:`tensors` and :meth:`counters` saved."""
        if int(counters["capacity"]) != self.capacity:
            raise ValueError(
                f"checkpoint replay capacity {counters['capacity']} != configured {self.capacity}"
            )
        size = int(counters["size"])
        for name in self.FIELDS:
            t = tensors[f"replay.{name}"]
            dst = getattr(self, name)
            if t.shape[0] != size or t.shape[1:] != dst.shape[1:]:
                raise ValueError(f"checkpoint replay field {name} has shape {tuple(t.shape)}")
            dst.zero_()
            dst[:size] = t
        self.size = size
        self.ptr = int(counters["ptr"])
        self.generator.set_state(tensors["replay.generator"].clone())
