"""A learner is one module: a toy learner registered from this test file trains through
``uuvrl train`` (one seed, several seeds, resume) with no other file of uuvrl changed."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import torch

from uuvrl.cli import main
from uuvrl.learning import registry
from uuvrl.learning.config import AlgoConfig, Config, config_from_dict
from uuvrl.learning.export import load_actor
from uuvrl.learning.networks import Actor
from uuvrl.learning.protocol import Learner
from uuvrl.learning.replay import ReplayBuffer

ROOT = Path(__file__).resolve().parents[1]


class CloneOnly:
    """The smallest useful learner: the expert always acts, and after each episode the actor
    regresses onto the expert's actions in the buffer (behaviour cloning, no RL)."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: Config, seed: int) -> None:
        torch.manual_seed(seed)
        self.cfg = cfg.algo
        self._actor = Actor(obs_dim, act_dim, (16,))
        self.opt = torch.optim.Adam(self._actor.parameters(), lr=cfg.algo.bc_lr)
        self.generator = torch.Generator().manual_seed(seed + 1)
        self.n_updates = 0
        self._losses: list[float] = []

    @property
    def actor(self) -> torch.nn.Module:
        return self._actor

    def begin_episode(self, replay: ReplayBuffer) -> str:
        return "clone"

    def act(self, obs: torch.Tensor) -> torch.Tensor:  # never called: the expert always acts
        raise AssertionError("CloneOnly never acts itself")

    def learn_step(self, replay: ReplayBuffer, next_obs: torch.Tensor | None = None) -> None:
        pass

    def end_episode(self, replay: ReplayBuffer) -> dict[str, float]:
        for _ in range(self.cfg.bc_iterations):
            idx = torch.randint(len(replay), (self.cfg.bc_batch_size,), generator=self.generator)
            loss = (self._actor(replay.obs[idx]) - replay.actions[idx]).square().mean()
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            self.n_updates += 1
            self._losses.append(float(loss.detach()))
        mean = sum(self._losses) / len(self._losses)
        self._losses = []
        return {"bc_loss": mean, "critic_loss": math.nan, "actor_loss": math.nan, "mean_q": math.nan}

    def modules(self) -> dict[str, torch.nn.Module]:
        return {"actor": self._actor}

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {"opt": self.opt}

    def generators(self) -> dict[str, torch.Generator]:
        return {"clone": self.generator}

    def counters(self) -> dict[str, Any]:
        return {"n_updates": self.n_updates}

    def load_counters(self, c: dict[str, Any]) -> None:
        self.n_updates = int(c["n_updates"])


def no_big_batches(algo: AlgoConfig) -> None:
    if algo.bc_batch_size > 512:
        raise ValueError(f"algo.bc_batch_size={algo.bc_batch_size}: clone-only takes at most 512")


@pytest.fixture
def clone_only() -> Iterator[registry.LearnerSpec]:
    spec = registry.register(registry.LearnerSpec(
        name="clone-only", label="Clone", make=CloneOnly, summary="BC of the expert, no RL",
        expert_phases=frozenset({"clone"}), validate=no_big_batches))
    yield spec
    registry.unregister("clone-only")


def _config(tmp_path: Path, **train: Any) -> Path:
    path = tmp_path / "clone.yaml"
    lines = ["env: {task: task1, max_steps: 30}",
             "algo: {name: clone-only, bc_batch_size: 32, bc_iterations: 20, bc_lr: 0.003,",
             "       buffer_size: 2000}",
             "train: {episodes: 4, checkpoint_every: 2, tensorboard: false, progress_bar: false"
             + "".join(f", {k}: {v}" for k, v in train.items()) + "}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _rows(run: Path) -> list[dict[str, str]]:
    with (run / "progress.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_a_registered_toy_learner_trains_through_uuvrl_train(tmp_path: Path, clone_only: Any) -> None:
    assert isinstance(CloneOnly(6, 4, Config(), 0), Learner)
    assert "clone-only" in registry.names() and registry.label("clone-only") == "Clone"
    run = tmp_path / "run"
    assert main(["train", str(_config(tmp_path)), "--out", str(run)]) == 0
    rows = _rows(run)
    assert [r["phase"] for r in rows] == ["clone"] * 4
    losses = [float(r["bc_loss"]) for r in rows]
    assert losses[-1] < losses[0]  # it learns the expert
    actor = load_actor(run / "actor.safetensors")
    assert actor.hidden == (16,)
    for name in ("actor.onnx", "policy.json", "checkpoint.safetensors", "config.yaml"):
        assert (run / name).exists(), name
    assert '"algorithm": "clone-only"' in (run / "policy.json").read_text()

    # resumed from its checkpoint of episode 2 it writes the same numbers as the straight run
    assert main(["train", "--resume", "--out", str(run), "--episodes", "6"]) == 0
    resumed = tmp_path / "straight"
    assert main(["train", str(_config(tmp_path)), "--episodes", "6", "--out", str(resumed)]) == 0
    assert [r["bc_loss"] for r in _rows(run)] == [r["bc_loss"] for r in _rows(resumed)]


def test_any_learner_trains_several_seeds_and_checks_its_own_settings(tmp_path: Path,
                                                                      clone_only: Any) -> None:
    run = tmp_path / "seeds"
    assert main(["train", str(_config(tmp_path, n_seeds=2, seed=3)), "--out", str(run)]) == 0
    one = tmp_path / "one"
    assert main(["train", str(_config(tmp_path, seed=4)), "--out", str(one)]) == 0
    assert [r["bc_loss"] for r in _rows(run / "seed-4")] == [r["bc_loss"] for r in _rows(one)]
    assert _rows(run / "seed-3") != _rows(run / "seed-4")
    with pytest.raises(ValueError, match=r"algo\.bc_batch_size=1000: clone-only takes at most 512"):
        config_from_dict({"algo": {"name": "clone-only", "bc_batch_size": 1000}})


def test_unknown_learners_and_double_registration_are_refused(clone_only: Any) -> None:
    with pytest.raises(ValueError, match=r"algo\.name.*'sac'.*(?=.*'clone-only')(?=.*'td3')"):
        registry.get("sac")
    with pytest.raises(ValueError, match="already registered"):
        registry.register(registry.LearnerSpec(name="clone-only", label="X", make=lambda *a: None))  # type: ignore[arg-type,return-value]
    assert registry.campaign_order(["il-td3", "clone-only", "td3", "ddpg"]) == [
        "td3", "ddpg", "il-td3", "clone-only"]
