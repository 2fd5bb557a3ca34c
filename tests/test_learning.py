"""Unit tests of the learning pieces on tiny networks: each against hand-computed values."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import torch
from torch import nn

from uuvrl.learning.bc import BehaviourCloning, bc_regression_loss, l2_penalty
from uuvrl.learning.config import AlgoConfig, algo_and_speed
from uuvrl.learning.il_td3 import ILTD3, make_agent
from uuvrl.learning.networks import Actor, Critic, EnsembleCritic
from uuvrl.learning.replay import Batch, ReplayBuffer
from uuvrl.learning.td3 import TD3, TD3Agent, clipped_noise

TINY = {"actor_hidden": (), "critic_hidden": (), "fused_adam": False}
"""Single affine layers: outputs computable by hand."""
DDPG = {"name": "ddpg", "twin_critics": False, "target_smoothing": False, "policy_delay": 1}


def _set_linear(lin: nn.Linear, w: list[list[float]], b: list[float]) -> None:
    with torch.no_grad():
        lin.weight.copy_(torch.tensor(w))
        lin.bias.copy_(torch.tensor(b))


def _tiny_td3(**kw: object) -> TD3:
    """obs_dim 2, act_dim 1: actor_target a = tanh(0.5 s0 - s1 + 0.1), critics Q_j = w_j . [s, a] + b_j."""
    algo, speed = algo_and_speed(**{**TINY, **kw})
    agent = TD3(2, 1, algo, seed=0, speed=speed)
    _set_linear(agent.actor_target.net[0], [[0.5, -1.0]], [0.1])
    with torch.no_grad():
        w = agent.qf_target.weights[0]  # (n, 3, 1)
        b = agent.qf_target.biases[0]  # (n, 1, 1)
        w[0, :, 0] = torch.tensor([1.0, 2.0, -3.0])
        b[0, 0, 0] = 0.5
        if agent.qf_target.n_critics == 2:
            w[1, :, 0] = torch.tensor([-1.0, 1.0, 4.0])
            b[1, 0, 0] = -0.2
    return agent


def _batch(next_obs: list[list[float]], rewards: list[float], terminated: list[float]) -> Batch:
    n = len(rewards)
    return Batch(torch.zeros(n, 2), torch.zeros(n, 1), torch.tensor(rewards),
                 torch.tensor(next_obs), torch.tensor(terminated))


def _hand_target(next_obs, rewards, terminated, eps, sigma, clip, gamma, twin, smoothing):  # type: ignore[no-untyped-def]
    out = []
    for s, r, d, e in zip(next_obs, rewards, terminated, eps):
        a = math.tanh(0.5 * s[0] - 1.0 * s[1] + 0.1)
        if smoothing:
            a = min(1.0, max(-1.0, a + min(clip, max(-clip, sigma * e))))
        q1 = 1.0 * s[0] + 2.0 * s[1] - 3.0 * a + 0.5
        q2 = -1.0 * s[0] + 1.0 * s[1] + 4.0 * a - 0.2
        q = min(q1, q2) if twin else q1
        out.append(r + gamma * (1.0 - d) * q)
    return out


def test_td3_target_clipped_noise_min_of_twins_and_done_mask() -> None:
    agent = _tiny_td3()
    next_obs = [[0.3, -0.2], [1.0, 0.5], [-2.0, 1.0], [0.0, 0.0]]
    rewards = [1.0, -0.5, 2.0, 0.25]
    terminated = [0.0, 0.0, 1.0, 0.0]
    eps = [3.0, -0.5, 0.2, -4.0]  # 3 and -4: 0.3 * eps beyond the clip 0.5
    y = agent.target(_batch(next_obs, rewards, terminated), torch.tensor(eps)[:, None])
    ref = _hand_target(next_obs, rewards, terminated, eps, 0.3, 0.5, 0.99, True, True)
    np.testing.assert_allclose(y.numpy(), ref, rtol=1e-6, atol=1e-6)
    # a terminated transition does not bootstrap
    assert y[2].item() == pytest.approx(2.0)
    # with no noise clip the answer changes: the clip above was active
    unclipped = _hand_target(next_obs, rewards, terminated, eps, 0.3, 10.0, 0.99, True, True)
    assert not np.allclose(ref, unclipped)


def test_clipped_noise_bounds() -> None:
    eps = torch.tensor([-10.0, -1.0, 0.0, 1.0, 10.0])
    np.testing.assert_allclose(clipped_noise(eps, 0.3, 0.5).numpy(), [-0.5, -0.3, 0.0, 0.3, 0.5])


def test_ddpg_target_is_single_critic_without_smoothing() -> None:
    agent = _tiny_td3(**DDPG)
    assert agent.qf.n_critics == 1
    next_obs = [[0.3, -0.2], [1.0, 0.5]]
    rewards = [1.0, -0.5]
    term = [0.0, 1.0]
    state = agent.generator.get_state()
    y = agent.target(_batch(next_obs, rewards, term))
    ref = _hand_target(next_obs, rewards, term, [0.0, 0.0], 0.3, 0.5, 0.99, False, False)
    np.testing.assert_allclose(y.numpy(), ref, rtol=1e-6)
    assert torch.equal(agent.generator.get_state(), state)  # no noise drawn


def test_ddpg_config_rejects_td3_switches() -> None:
    with pytest.raises(ValueError, match=r"algo\.twin_critics"):
        AlgoConfig(name="ddpg", target_smoothing=False, policy_delay=1)
    with pytest.raises(ValueError, match=r"algo\.policy_delay"):
        AlgoConfig(name="ddpg", twin_critics=False, target_smoothing=False)


def _filled_replay(n: int = 256, seed: int = 0) -> ReplayBuffer:
    g = np.random.default_rng(seed)
    rb = ReplayBuffer(n, 2, 1, seed=seed)
    rb.add(g.normal(size=(n, 2)), g.uniform(-1, 1, (n, 1)), g.normal(size=n), g.normal(size=(n, 2)),
           g.random(n) < 0.1)
    return rb


def _params(m: nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in m.parameters()]


def test_delayed_actor_update_and_soft_targets() -> None:
    algo, speed = algo_and_speed(actor_hidden=(8,), critic_hidden=(8,), batch_size=16, tau=0.1,
                                 fused_adam=False)
    agent = TD3(2, 1, algo, seed=0, speed=speed)
    rb = _filled_replay()
    actor0, qf0 = _params(agent.actor), _params(agent.qf)
    actor_t0, qf_t0 = _params(agent.actor_target), _params(agent.qf_target)
    agent.update(rb.sample(16))  # critic update 1: no actor, no target move
    assert all(torch.equal(a, b) for a, b in zip(actor0, agent.actor.parameters()))
    assert not all(torch.equal(a, b) for a, b in zip(qf0, agent.qf.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(actor_t0, agent.actor_target.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(qf_t0, agent.qf_target.parameters()))
    agent.update(rb.sample(16))  # critic update 2: actor update and soft update by tau
    assert agent.n_actor_updates == 1 and agent.n_critic_updates == 2
    assert not all(torch.equal(a, b) for a, b in zip(actor0, agent.actor.parameters()))
    for old_t, online, new_t in zip(actor_t0 + qf_t0,
                                    [*agent.actor.parameters(), *agent.qf.parameters()],
                                    [*agent.actor_target.parameters(), *agent.qf_target.parameters()]):
        torch.testing.assert_close(new_t, 0.9 * old_t + 0.1 * online.detach())


def test_ddpg_updates_actor_every_step() -> None:
    algo, speed = algo_and_speed(actor_hidden=(8,), critic_hidden=(8,), fused_adam=False, **DDPG)
    agent = TD3(2, 1, algo, seed=0, speed=speed)
    rb = _filled_replay()
    agent.train(rb, 3)
    assert agent.n_actor_updates == 3


def test_batched_twin_critic_equals_two_separate_critics() -> None:
    torch.manual_seed(3)
    c1, c2 = Critic(5, 3, (16, 12)), Critic(5, 3, (16, 12))
    ens = EnsembleCritic.from_critics([c1, c2])
    obs, act = torch.randn(7, 5), torch.rand(7, 3) * 2 - 1
    q = ens(obs, act)
    torch.testing.assert_close(q, torch.stack([c1(obs, act), c2(obs, act)]))
    torch.testing.assert_close(q, ens.forward_reference(obs, act))
    torch.testing.assert_close(ens(obs, act, members=1)[0], c1(obs, act))
    # gradients of the batched loss equal each critic's own
    (ens(obs, act) ** 2).sum().backward()
    (c1(obs, act) ** 2).sum().backward()
    (c2(obs, act) ** 2).sum().backward()
    torch.testing.assert_close(ens.weights[0].grad[1], c2.net[0].weight.grad.T)  # type: ignore[index]
    torch.testing.assert_close(ens.biases[-1].grad[0, 0], c1.net[-1].bias.grad)  # type: ignore[index]
    back = ens.member(1)
    torch.testing.assert_close(back(obs, act), c2(obs, act))


def test_actor_outputs_in_unit_box_and_paper_shapes() -> None:
    actor = Actor(6, 4)
    sizes = [m.out_features for m in actor.net if isinstance(m, nn.Linear)]
    assert sizes == [300, 200, 100, 4]
    out = actor(torch.randn(50, 6) * 100)
    assert out.abs().max() <= 1.0
    ens = EnsembleCritic(6, 4)
    assert [w.shape[-1] for w in ens.weights] == [400, 300, 200, 1]


def test_bc_loss_eq13_and_penalty_gradient() -> None:
    actor = Actor(2, 1, hidden=())
    _set_linear(actor.net[0], [[0.5, -1.0]], [0.1])
    obs = torch.tensor([[1.0, 0.0], [0.0, 1.0], [2.0, 2.0]])
    target = torch.tensor([[0.2], [-0.8], [0.0]])
    pred = [math.tanh(0.6), math.tanh(-0.9), math.tanh(-0.9)]
    hand = sum((t - p) ** 2 for t, p in zip([0.2, -0.8, 0.0], pred)) / (2 * 3)
    assert bc_regression_loss(actor, obs, target).item() == pytest.approx(hand, rel=1e-6)
    assert l2_penalty(actor).item() == pytest.approx(0.25 + 1.0 + 0.01, rel=1e-6)
    # eq. 14: with the literal c = 0.5 the penalty adds exactly theta to the gradient
    actor.zero_grad()
    bc_regression_loss(actor, obs, target).backward()
    g_reg = [p.grad.clone() for p in actor.parameters()]  # type: ignore[union-attr]
    actor.zero_grad()
    (bc_regression_loss(actor, obs, target) + 0.5 * l2_penalty(actor)).backward()
    for p, g in zip(actor.parameters(), g_reg):
        torch.testing.assert_close(p.grad, g + p.detach())


def test_bc_logs_regression_loss_without_penalty() -> None:
    actor = Actor(2, 1, hidden=())
    obs, target = torch.randn(8, 2), torch.rand(8, 1)
    expected = bc_regression_loss(actor, obs, target).item()
    bc = BehaviourCloning(actor, lr=1e-3, l2_coef=0.5, batch_size=8, fused=False)
    bc.update(obs, target)
    assert bc.pop_loss() == pytest.approx(expected, rel=1e-6)
    assert math.isnan(bc.pop_loss())


def test_bc_fits_a_linear_expert() -> None:
    torch.manual_seed(0)
    g = np.random.default_rng(0)
    rb = ReplayBuffer(2000, 3, 2, seed=1)
    obs = g.normal(size=(2000, 3))
    acts = np.tanh(obs @ np.array([[0.5, -0.2], [0.1, 0.4], [-0.3, 0.2]]))
    rb.add(obs, acts, np.zeros(2000), obs, np.zeros(2000))
    bc = BehaviourCloning(Actor(3, 2, (32, 32)), lr=3e-3, l2_coef=0.0, batch_size=64, fused=False)
    bc.train(rb, 10)
    first = bc.pop_loss()
    bc.train(rb, 400)
    bc.train(rb, 20)
    bc.pop_loss()
    bc.train(rb, 20)
    assert bc.pop_loss() < 0.1 * first


def test_replay_fifo_at_capacity() -> None:
    rb = ReplayBuffer(5, 1, 1, seed=0)

    def add(vals: list[float]) -> None:
        v = np.array(vals)[:, None]
        rb.add(v, v, np.array(vals), v + 100, np.zeros(len(vals)))

    add([0, 1, 2])
    assert len(rb) == 3 and rb.ptr == 3
    add([3, 4, 5, 6])  # wraps: 5 and 6 overwrite the oldest, 0 and 1
    assert len(rb) == 5 and rb.ptr == 2
    assert rb.obs[:, 0].tolist() == [5, 6, 2, 3, 4]
    assert rb.next_obs[:, 0].tolist() == [105, 106, 102, 103, 104]
    assert sorted(rb.rewards.tolist()) == [2, 3, 4, 5, 6]
    with pytest.raises(ValueError, match="capacity 5"):
        add([0.0] * 6)
    idx = rb.sample_indices(1000)
    assert idx.min() >= 0 and idx.max() <= 4


def test_replay_single_transitions_equal_the_batched_add_and_follow_rebound_storage() -> None:
    """One transition at a time (numpy stores) == the same rows added as a batch (torch)."""
    rng = np.random.default_rng(0)
    n, cap = 9, 7  # wraps around
    obs, act, nxt = rng.normal(size=(n, 3)), rng.normal(size=(n, 2)), rng.normal(size=(n, 3))
    rew, term = rng.normal(size=n), rng.random(n) < 0.5
    one, batch = ReplayBuffer(cap, 3, 2), ReplayBuffer(cap, 3, 2)
    for i in range(n):  # float64 inputs, a Python float reward and a bool flag, as the trainer
        one.add(obs[i], act[i], float(rew[i]), nxt[i], bool(term[i]))
    batch.add(obs[:cap], act[:cap], rew[:cap], nxt[:cap], term[:cap])
    batch.add(obs[cap:], act[cap:], rew[cap:], nxt[cap:], term[cap:])
    for name in ReplayBuffer.FIELDS:
        assert torch.equal(getattr(one, name), getattr(batch, name)), name
    assert (one.ptr, one.size) == (batch.ptr, batch.size) == (n % cap, cap)
    storage = torch.zeros(cap, 3)
    one.obs = storage  # rebinding a field (as seeds.SeedBatchAgent does) moves the writes there
    one.add(obs[0], act[0], 0.0, nxt[0], False)
    assert torch.equal(storage[n % cap], torch.as_tensor(obs[0], dtype=torch.float32))
    with pytest.raises(ValueError, match="reshape"):
        one.add(obs[0][:2], act[0], 0.0, nxt[0], False)


def test_replay_sampling_is_seeded_and_partial_fill_bounded() -> None:
    a, b = ReplayBuffer(100, 1, 1, seed=7), ReplayBuffer(100, 1, 1, seed=7)
    for rb in (a, b):
        rb.add(np.arange(10.0)[:, None], np.zeros((10, 1)), np.zeros(10), np.zeros((10, 1)), np.zeros(10))
    ia, ib = a.sample_indices(50), b.sample_indices(50)
    assert torch.equal(ia, ib) and ia.max() < 10
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(3, 1, 1).sample(2)


def test_il_td3_phases_bc_then_switch_copies_actor_to_target() -> None:
    cfg, speed = algo_and_speed(actor_hidden=(8,), critic_hidden=(8,), m_min=50, buffer_size=100,
                                batch_size=8, bc_batch_size=8, bc_iterations=3, fused_adam=False)
    agent = make_agent(2, 1, cfg, seed=0, speed=speed)
    assert isinstance(agent, ILTD3)
    rb = ReplayBuffer(100, 2, 1, seed=0)
    assert agent.begin_episode(rb) == "imitation"
    rb.add(np.ones((40, 2)), np.full((40, 1), 0.5), np.zeros(40), np.ones((40, 2)), np.zeros(40))
    agent.learn_step(rb)
    assert agent.td3.n_critic_updates == 0  # no TD3 while imitating
    stats = agent.end_episode(rb)
    assert agent.bc.n_updates == 3 and not math.isnan(stats["bc_loss"])
    assert math.isnan(stats["critic_loss"])
    assert agent.begin_episode(rb) == "imitation"  # 40 < m_min
    rb.add(np.ones((10, 2)), np.full((10, 1), 0.5), np.zeros(10), np.ones((10, 2)), np.zeros(10))
    agent.end_episode(rb)
    assert agent.begin_episode(rb) == "rl"
    def same() -> bool:
        return all(torch.equal(a, b) for a, b in zip(agent.actor.parameters(),
                                                     agent.td3.actor_target.parameters()))

    assert not same()
    agent.switch_to_rl(rb)
    assert same()
    agent.learn_step(rb)
    assert agent.td3.n_critic_updates == cfg.updates_per_step
    assert agent.td3.n_actor_updates == cfg.updates_per_step // cfg.policy_delay
    assert agent.bc.n_updates == 6  # BC stopped with the imitation phase


def test_td3_agent_warms_up_with_uniform_actions() -> None:
    cfg, speed = algo_and_speed(actor_hidden=(8,), critic_hidden=(8,), warmup_steps=20, fused_adam=False,
                                name="td3")
    agent = make_agent(2, 3, cfg, seed=0, speed=speed)
    assert isinstance(agent, TD3Agent)
    rb = ReplayBuffer(100, 2, 3)
    assert agent.begin_episode(rb) == "warmup"
    a = agent.act(torch.zeros(4000, 2)).numpy()
    assert a.min() >= -1 and a.max() <= 1 and abs(a.mean()) < 0.05 and a.std() > 0.55  # uniform: 0.577
    agent.learn_step(rb)
    assert agent.td3.n_critic_updates == 0


@pytest.mark.parametrize("fast_update", [False, True])
def test_critic_warmup_trains_only_the_critics_and_counts_no_update(fast_update: bool) -> None:
    base, speed = algo_and_speed(actor_hidden=(8,), critic_hidden=(8,), batch_size=8, m_min=40,
                                 fused_adam=False, fast_update=fast_update, matmul_dtype="float32",
                                 critic_warmup_updates=700)
    agent = make_agent(2, 1, base, seed=0, speed=speed)
    assert isinstance(agent, ILTD3)
    rb = ReplayBuffer(100, 2, 1)
    rb.add(np.ones((50, 2)), np.full((50, 1), 0.5), np.ones(50), np.ones((50, 2)), np.zeros(50))
    actor = [p.detach().clone() for p in agent.actor.parameters()]
    critic = [p.detach().clone() for p in agent.td3.qf.parameters()]
    agent.switch_to_rl(rb)
    assert all(torch.equal(a, p) for a, p in zip(actor, agent.actor.parameters()))  # no actor step
    assert not all(torch.equal(c, p) for c, p in zip(critic, agent.td3.qf.parameters()))
    # seven rounds of 100, the target critics copied after the last
    assert all(torch.equal(t, p) for t, p in zip(agent.td3.qf_target.parameters(), agent.td3.qf.parameters()))
    assert (agent.td3.n_critic_updates, agent.td3.n_actor_updates) == (0, 0)
    # reward 1 every step, never terminal: each round adds at most one discounted step to Q, so
    # after 7 rounds Q lies above 2 (two rounds' worth: the target copies carry value) and below
    # sum_{j<7} 0.99^j = 6.8 (the limit of 7 perfectly fitted rounds)
    with torch.no_grad():
        q = agent.td3.qf(torch.ones(1, 2), torch.full((1, 1), 0.5))
    assert 2.0 < float(q.min()) <= float(q.max()) < 6.8
    assert agent.end_episode(rb)["critic_loss"] > 0  # the warm-up's losses are logged


def test_lr_decay_is_linear_to_its_final_fraction() -> None:
    from uuvrl.learning.td3 import lr_scale

    algo, _ = algo_and_speed(lr_decay_updates=100, lr_final_fraction=0.1)
    assert [lr_scale(algo, n) for n in (0, 50, 100, 1000)] == pytest.approx([1.0, 0.55, 0.1, 0.1])
    assert lr_scale(algo_and_speed()[0], 10**6) == 1.0  # off by default


def _small_td3_with_data(fast_update: bool, seeds: int, **algo: Any) -> tuple[Any, Callable[[int], None]]:
    """A tiny TD3 (one seed) or seed batch with 50 random transitions per seed, and a function
    making ``n`` updates on them (the learning-rate schedule tests' set-up)."""
    from uuvrl.learning.seeds import SeedBatchAgent

    cfg, speed = algo_and_speed(name="td3", actor_hidden=(8,), critic_hidden=(8,), batch_size=8,
                                fused_adam=False, fast_update=fast_update, matmul_dtype="float32", **algo)
    agent = (TD3(2, 1, cfg, seed=0, speed=speed) if seeds == 1
             else SeedBatchAgent(2, 1, cfg, list(range(seeds)), speed=speed))
    buffers = [agent.replays[s] for s in range(seeds)] if isinstance(agent, SeedBatchAgent) \
        else [ReplayBuffer(100, 2, 1)]
    rng = np.random.default_rng(0)
    for rb in buffers:
        rb.add(rng.normal(size=(50, 2)), rng.uniform(-1, 1, (50, 1)), rng.normal(size=50),
               rng.normal(size=(50, 2)), np.zeros(50))

    def train(n: int) -> None:
        agent.train(buffers[0], n) if isinstance(agent, TD3) else agent.train(n)
    return agent, train


@pytest.mark.parametrize(("fast_update", "seeds"), [(False, 1), (True, 1), (True, 2)])
def test_lr_decayed_to_zero_stops_learning(fast_update: bool, seeds: int) -> None:
    """lr_decay_updates=1, final fraction 0: the first counted update moves the networks, every
    later one leaves them as they are (one-seed reference and fast paths, and a seed batch)."""
    from uuvrl.learning.seeds import SeedBatchAgent

    def nets(agent: object) -> list[torch.Tensor]:
        if isinstance(agent, SeedBatchAgent):
            return [t.clone() for t in (*agent.actor, *agent.qf)]
        assert isinstance(agent, TD3)
        return [p.detach().clone() for p in (*agent.actor.parameters(), *agent.qf.parameters())]

    for decay, moves in ((1, False), (0, True)):
        agent, train = _small_td3_with_data(fast_update, seeds, lr_decay_updates=decay,
                                            lr_final_fraction=0.0)
        before = nets(agent)
        train(2)  # lr, then 0
        after_first = nets(agent)
        assert not all(torch.equal(a, b) for a, b in zip(before, after_first))
        train(4)
        still = all(torch.equal(a, b) for a, b in zip(after_first, nets(agent)))
        assert still != moves, (decay, fast_update, seeds)


def test_actor_lr_warmup_rises_linearly_from_zero() -> None:
    from uuvrl.learning.td3 import actor_lr_ramp

    algo, _ = algo_and_speed(actor_lr_warmup_updates=100)
    assert [actor_lr_ramp(algo, n) for n in (0, 50, 100, 1000)] == pytest.approx([0.0, 0.5, 1.0, 1.0])
    assert actor_lr_ramp(algo_and_speed()[0], 0) == 1.0  # off by default


@pytest.mark.parametrize(("fast_update", "seeds"), [(False, 1), (True, 1), (True, 2)])
def test_actor_lr_warmup_holds_the_actor_while_the_critics_learn(fast_update: bool, seeds: int) -> None:
    """At the first counted updates the warm-up's actor rate is 0: the critics move, the actor
    stays where it started (one-seed reference and fast paths, and a seed batch); later it moves."""
    from uuvrl.learning.seeds import SeedBatchAgent

    def parts(agent: object) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
        if isinstance(agent, SeedBatchAgent):
            return [t.clone() for t in agent.actor], [t.clone() for t in agent.qf]
        assert isinstance(agent, TD3)
        return ([p.detach().clone() for p in agent.actor.parameters()],
                [p.detach().clone() for p in agent.qf.parameters()])

    agent, train = _small_td3_with_data(fast_update, seeds, actor_lr_warmup_updates=4)
    actor0, qf0 = parts(agent)
    train(2)  # actor rate 0
    actor1, qf1 = parts(agent)
    assert all(torch.equal(a, b) for a, b in zip(actor0, actor1))
    assert not all(torch.equal(a, b) for a, b in zip(qf0, qf1))
    train(2)  # rate 2/4 of actor_lr
    assert not all(torch.equal(a, b) for a, b in zip(actor1, parts(agent)[0]))


def test_docs_config_table_matches_the_config_classes() -> None:
    """docs/learning.md quotes keys_table(); a changed default or doc line must reach the docs."""
    from pathlib import Path

    from uuvrl.learning.config import keys_table

    docs = (Path(__file__).resolve().parents[1] / "docs" / "learning.md").read_text(encoding="utf-8")
    assert keys_table() in docs, "regenerate the table in docs/learning.md from keys_table()"
