"""TD3+BC from demonstrations (uuvrl.learning.td3_bc): the actor loss by hand, the Q filter, the
annealed BC weight, and RL-phase updates that keep the actor on the demonstrations."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from uuvrl.learning import registry
from uuvrl.learning.config import algo_and_speed
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3_bc import TD3BC, TD3WithBC


def _agent(**algo: object) -> TD3BC:
    cfg, speed = algo_and_speed(name="td3-bc", actor_hidden=(16,), critic_hidden=(16,), m_min=50,
                                buffer_size=200, batch_size=32, bc_batch_size=16, bc_iterations=2,
                                fused_adam=False, **algo)
    return TD3BC(2, 1, cfg, seed=0, speed=speed)


def _demos(rb: ReplayBuffer, n: int = 50) -> None:
    obs = np.random.default_rng(0).uniform(-1, 1, (n, 2))
    rb.add(obs, 0.5 * obs[:, :1], -np.abs(obs[:, :1]).ravel(), obs, np.zeros(n))


def test_actor_loss_is_normalised_q_plus_bc_on_demonstrations() -> None:
    agent = _agent(bc_alpha=2.5, bc_weight=0.7)
    td3 = agent.td3
    assert isinstance(td3, TD3WithBC)
    d_obs, d_act = torch.rand(40, 2), torch.rand(40, 1) * 2 - 1
    td3.demos, td3.bc_weight = (d_obs, d_act), 0.7
    obs = torch.rand(32, 2)
    state = td3.demo_generator.get_state()
    loss = td3.actor_loss(obs)
    idx = torch.randint(0, 40, (32,), generator=torch.Generator().set_state(state))
    with torch.no_grad():
        q = td3.qf(obs, td3.actor(obs), members=1)[0]
        bc = (td3.actor(d_obs[idx]) - d_act[idx]).square().sum(dim=1).mean()
    assert float(loss.detach()) == pytest.approx(float(-2.5 * q.mean() / q.abs().mean() + 0.7 * bc), rel=1e-5)


def test_q_filter_clones_only_where_the_expert_scores_higher() -> None:
    agent = _agent(bc_alpha=0.0, q_filter=True)
    td3 = agent.td3
    assert isinstance(td3, TD3WithBC)
    d_obs = torch.zeros(40, 2)
    high, low = torch.full((40, 1), 0.9), torch.full((40, 1), -0.9)
    td3.qf = _FixedCritic()  # type: ignore[assignment]  # prefers larger actions: Q = a
    td3.demos = (d_obs, low)  # the expert's action scores lower: nothing is cloned
    assert float(td3.actor_loss(torch.zeros(32, 2)).detach()) == pytest.approx(0.0, abs=1e-7)
    td3.demos = (d_obs, high)
    assert float(td3.actor_loss(torch.zeros(32, 2)).detach()) > 0.1  # expert better: cloned


class _FixedCritic(torch.nn.Module):
    """Q(s, a) = a: the larger action scores higher."""

    def forward(self, obs: torch.Tensor, act: torch.Tensor, members: int | None = None) -> torch.Tensor:
        return act[:, 0][None]


def test_bc_weight_anneals_linearly_over_rl_episodes() -> None:
    agent = _agent(bc_weight=2.0, bc_anneal_episodes=4)
    rb = ReplayBuffer(200, 2, 1)
    _demos(rb)
    assert agent.begin_episode(rb) == "rl"
    agent.learn_step(rb)
    weights = []
    for _ in range(5):
        agent.end_episode(rb)
        weights.append(agent.td3.bc_weight)  # type: ignore[attr-defined]
    assert weights == pytest.approx([1.5, 1.0, 0.5, 0.0, 0.0])


def test_rl_updates_keep_the_actor_on_the_demonstrations() -> None:
    """With the Q term off (alpha 0), the RL phase's actor updates are BC: the actor's error on
    the demonstrations falls."""
    agent = _agent(bc_alpha=0.0, bc_weight=1.0, updates_per_step=4, policy_delay=1, actor_lr=3e-3)
    rb = ReplayBuffer(200, 2, 1)
    _demos(rb)
    agent.begin_episode(rb)

    def err() -> float:
        with torch.no_grad():
            return float((agent.actor(rb.obs[:50]) - rb.actions[:50]).square().mean())

    before = err()
    for _ in range(100):
        agent.learn_step(rb)
    assert err() < 0.2 * before


def test_td3_bc_is_registered_with_its_checks() -> None:
    spec = registry.get("td3-bc")
    assert spec.label == "TD3+BC" and "imitation" in spec.expert_phases
    with pytest.raises(ValueError, match="bc_anneal_episodes"):
        algo_and_speed(name="td3-bc", bc_anneal_episodes=-1)
