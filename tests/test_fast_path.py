"""The fast TD3 update (uuvrl.learning.fast) computes the reference update (TD3.update)."""

from __future__ import annotations

import math

import pytest
import torch

from uuvrl.learning.config import algo_and_speed
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3 import TD3

OBS, ACT = 6, 4


def filled_replay(n: int = 400, seed: int = 0) -> ReplayBuffer:
    g = torch.Generator().manual_seed(seed)
    rb = ReplayBuffer(2 * n, OBS, ACT, seed=seed + 1)
    rb.add(torch.randn(n, OBS, generator=g), torch.rand(n, ACT, generator=g) * 2 - 1,
           torch.randn(n, generator=g) * 5, torch.randn(n, OBS, generator=g),
           (torch.rand(n, generator=g) < 0.1).float())
    return rb


def pair(**kw: object) -> tuple[TD3, TD3]:
    """The same agent twice: reference path and fast path."""
    base = dict(actor_hidden=(32, 24), critic_hidden=(40, 30), batch_size=50, matmul_dtype="float32")
    a_ref, s_ref = algo_and_speed(**{**base, **kw, "fast_update": False})
    a_fst, s_fst = algo_and_speed(**{**base, **kw, "fast_update": True})
    return TD3(OBS, ACT, a_ref, seed=3, speed=s_ref), TD3(OBS, ACT, a_fst, seed=3, speed=s_fst)


def state(agent: TD3) -> dict[str, torch.Tensor]:
    out = {}
    for name, m in agent.modules().items():
        for k, v in m.state_dict().items():
            out[f"{name}.{k}"] = v.detach().clone()
    for name, opt in agent.optimizers().items():
        for i, st in opt.state_dict()["state"].items():  # ordered by parameter, not by first use
            for k, v in st.items():
                out[f"{name}.{i}.{k}"] = torch.as_tensor(v).detach().clone().float()
    return out


@pytest.mark.parametrize("kw", [
    {}, {"name": "ddpg", "twin_critics": False, "target_smoothing": False, "policy_delay": 1},
    {"fused_adam": False, "policy_delay": 3},
    # the whole-update function (Adam in torch ops), eager; compiled in the slow test below
    {"compile_whole_update": True},
    {"compile_whole_update": True, "fused_adam": False, "policy_delay": 3},
    {"compile_whole_update": True, "name": "ddpg", "twin_critics": False,
     "target_smoothing": False, "policy_delay": 1},
])
def test_fast_update_equals_reference_update(kw: dict[str, object]) -> None:
    ref, fst = pair(**kw)
    rb_ref, rb_fst = filled_replay(), filled_replay()
    for n in (1, 1, 4, 3):  # single updates and several per call, across the policy delay
        ref.train(rb_ref, n)
        fst.train(rb_fst, n)
    a, b = state(ref), state(fst)
    assert a.keys() == b.keys()
    for k in a:
        torch.testing.assert_close(b[k], a[k], rtol=1e-5, atol=1e-6, msg=k)
    assert (ref.n_critic_updates, ref.n_actor_updates) == (fst.n_critic_updates, fst.n_actor_updates)
    sa, sb = ref.pop_stats(), fst.pop_stats()
    for k in sa:
        assert sb[k] == pytest.approx(sa[k], rel=1e-5, abs=1e-6), k


def test_bf16_update_stays_close_and_keeps_float32_state() -> None:
    ref, low = pair()[0], pair(matmul_dtype="bfloat16")[1]
    assert low.lowp
    rb_ref, rb_low = filled_replay(), filled_replay()
    before = state(ref)
    for n in (2, 4):
        ref.train(rb_ref, n)
        low.train(rb_low, n)
    a, b = state(ref), state(low)
    for k in a:
        assert b[k].dtype == torch.float32, k  # master weights and Adam moments stay float32
        if "optimizer" in k or k not in before:
            continue
        # bf16 rounding flips Adam's near-sign steps for a few tiny gradients: compare the
        # whole update (L2 norm) with what the float32 update moved
        moved = (a[k] - before[k]).norm().item()
        assert moved > 0, k
        assert (b[k] - a[k]).norm().item() <= 0.3 * moved, k
    # the TD target the fast path regresses onto is float32 and matches the reference target
    from uuvrl.learning import fast
    x = torch.randn(3, 50, 40)
    layers = [(torch.randn(3, 40, 30) * 0.2, torch.zeros(3, 1, 30)),
              (torch.randn(3, 30, 20) * 0.2, torch.zeros(3, 1, 20)),
              (torch.randn(3, 20, 1) * 0.2, torch.zeros(3, 1, 1))]
    out32, _ = fast.mlp_forward(x, layers, lowp=False)
    out16, saved = fast.mlp_forward(x, layers, lowp=True)
    assert out16.dtype == torch.float32 and saved.lowp[1] is not None and saved.lowp[0] is None
    torch.testing.assert_close(out16, out32, rtol=0.02, atol=0.02)


def test_matmul_dtype_auto_falls_back_without_native_bf16(monkeypatch: pytest.MonkeyPatch) -> None:
    from uuvrl.learning import fast
    monkeypatch.setattr(fast, "bf16_supported", lambda: False)
    assert fast.resolve_matmul_dtype("auto") is False
    assert fast.resolve_matmul_dtype("bfloat16") is True
    monkeypatch.setattr(fast, "bf16_supported", lambda: True)
    assert fast.resolve_matmul_dtype("auto") is True
    assert fast.resolve_matmul_dtype("float32") is False
    with pytest.raises(ValueError, match=r"speed\.matmul_dtype 'fp16'.*allowed"):
        fast.resolve_matmul_dtype("fp16")


def test_manual_bc_step_equals_autograd_bc() -> None:
    from uuvrl.learning import fast
    from uuvrl.learning.bc import BehaviourCloning
    from uuvrl.learning.networks import Actor
    torch.manual_seed(0)
    a_ref = Actor(OBS, ACT, (32, 16))
    a_fast = copy_actor(a_ref)
    bc = BehaviourCloning(a_ref, lr=1e-3, l2_coef=0.01, batch_size=64, fused=True)
    fbc = BehaviourCloning(a_fast, lr=1e-3, l2_coef=0.01, batch_size=64, fused=True)
    params = list(a_fast.parameters())
    adam = fast.adam_state(fbc.optimizer, params)
    g = torch.Generator().manual_seed(1)
    for _ in range(3):
        obs, act = torch.randn(64, OBS, generator=g), torch.rand(64, ACT, generator=g) * 2 - 1
        bc.update(obs, act)
        reg = fast.bc_step(params, adam, obs[None], act[None], actor_linear=True, l2_coef=0.01,
                           lr=1e-3, fused_adam=True)
    for p, q in zip(a_ref.parameters(), a_fast.parameters()):
        torch.testing.assert_close(q, p, rtol=1e-5, atol=1e-6)
    with torch.no_grad():
        expected = (act - a_fast(obs)).square().sum() / 128  # eq. 13 data term, before the step
    assert reg.shape == (1,) and abs(reg.item() - expected.item()) < 0.05 * expected.item()


def copy_actor(a: torch.nn.Module) -> torch.nn.Module:
    import copy
    return copy.deepcopy(a)


@pytest.mark.parametrize("whole", [None, True])
def test_seed_batch_equals_separate_fast_runs(whole: bool | None) -> None:
    from uuvrl.learning.seeds import SeedBatchAgent
    cfg, speed = algo_and_speed(name="td3", actor_hidden=(32, 24), critic_hidden=(40, 30), batch_size=50,
                     matmul_dtype="float32", compile_whole_update=whole)
    seeds = [3, 7]
    batch = SeedBatchAgent(OBS, ACT, cfg, seeds, speed=speed)
    singles = [TD3(OBS, ACT, cfg, seed=s, speed=speed) for s in seeds]
    rbs = [filled_replay(seed=s) for s in seeds]
    for s, rb in enumerate(rbs):  # same transitions and sampling stream as the single runs
        batch.replays[s].add(rb.obs[: rb.size], rb.actions[: rb.size], rb.rewards[: rb.size],
                             rb.next_obs[: rb.size], rb.terminated[: rb.size])
        batch.replays[s].generator.set_state(rb.generator.get_state())
    for n in (1, 4, 3):
        batch.train(n)
        for t, rb in zip(singles, rbs):
            t.train(rb, n)
    for s, t in enumerate(singles):
        for p, q in zip(t.actor.parameters(), batch.actor_module(s).parameters()):
            torch.testing.assert_close(q, p, rtol=1e-5, atol=1e-6)
        for layer in range(len(t.qf.weights)):
            torch.testing.assert_close(batch.qf[2 * layer][2 * s: 2 * s + 2], t.qf.weights[layer],
                                       rtol=1e-5, atol=1e-6)
            torch.testing.assert_close(batch.qf_target[2 * layer + 1][2 * s: 2 * s + 2],
                                       t.qf_target.biases[layer], rtol=1e-5, atol=1e-6)
        st = t.pop_stats()
        bs = batch.pop_stats(s)
        assert bs["critic_loss"] == pytest.approx(st["critic_loss"], rel=1e-5)
        assert bs["actor_loss"] == pytest.approx(st["actor_loss"], rel=1e-5)


def test_seed_batch_critic_warmup_equals_separate_il_td3_runs() -> None:
    from uuvrl.learning.il_td3 import ILTD3
    from uuvrl.learning.seeds import SeedBatchAgent
    cfg, speed = algo_and_speed(name="il-td3", actor_hidden=(32, 24), critic_hidden=(40, 30), batch_size=50,
                     matmul_dtype="float32", m_min=100, critic_warmup_updates=150, updates_per_step=2)
    seeds = [3, 7]
    batch = SeedBatchAgent(OBS, ACT, cfg, seeds, speed=speed)
    singles = [ILTD3(OBS, ACT, cfg, seed=s, speed=speed) for s in seeds]
    rbs = [filled_replay(seed=s) for s in seeds]
    for s, rb in enumerate(rbs):
        batch.replays[s].add(rb.obs[: rb.size], rb.actions[: rb.size], rb.rewards[: rb.size],
                             rb.next_obs[: rb.size], rb.terminated[: rb.size])
        batch.replays[s].generator.set_state(rb.generator.get_state())
    batch.train(2)  # switch (150 critic-only updates in 2 rounds), then 2 TD3 updates
    for il, rb in zip(singles, rbs):
        il.phase = "rl"
        il.learn_step(rb)  # the same, one seed
    assert batch.n_critic_updates == 2
    for s, il in enumerate(singles):
        assert il.td3.n_critic_updates == 2
        for layer in range(len(il.td3.qf.weights)):
            torch.testing.assert_close(batch.qf[2 * layer][2 * s: 2 * s + 2], il.td3.qf.weights[layer],
                                       rtol=1e-5, atol=1e-6)
        for p, q in zip(il.actor.parameters(), batch.actor_module(s).parameters()):
            torch.testing.assert_close(q, p, rtol=1e-5, atol=1e-6)


SMALL = [
    "env.max_steps=20", "algo.actor_hidden=[16, 16]", "algo.critic_hidden=[16, 16]",
    "algo.batch_size=16", "algo.bc_batch_size=16", "algo.buffer_size=200", "algo.m_min=40",
    "algo.warmup_steps=40", "algo.updates_per_step=2", "train.episodes=4",
    "train.progress_bar=false", "train.tensorboard=false",
]


@pytest.mark.parametrize("algo", ["il-td3", "td3"])
def test_seed_batch_trainer_writes_one_run_folder_per_seed(tmp_path, algo: str) -> None:  # type: ignore[no-untyped-def]
    import csv
    from pathlib import Path

    from uuvrl.learning.config import apply_overrides, load_config
    from uuvrl.learning.trainer import Trainer, read_run_config
    root = Path(__file__).resolve().parents[1]
    cfg = apply_overrides(load_config(root / f"configs/paper/task1-{algo}.yaml"),
                          [*SMALL, "train.n_seeds=2", "train.seed=5"])
    Trainer(cfg, tmp_path).run()
    for seed in (5, 6):
        d = tmp_path / f"seed-{seed}"
        for name in ("config.yaml", "progress.csv", "actor.safetensors", "actor.onnx", "policy.json"):
            assert (d / name).exists(), f"{d}/{name}"
        sub = read_run_config(d)
        assert (sub.train.seed, sub.train.n_seeds) == (seed, 1)
        with (d / "progress.csv").open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert [int(r["episode"]) for r in rows] == [1, 2, 3, 4]
        first = "imitation" if algo == "il-td3" else "warmup"
        assert [r["phase"] for r in rows] == [first, first, "rl", "rl"]
        assert math.isfinite(float(rows[-1]["critic_loss"]))  # a plain float, not "np.float64(...)"
    again = Trainer(cfg, tmp_path, resume=True)  # a finished batch resumes at its end
    assert [lane.episodes for lane in again.lanes_state] == [4, 4]
    with pytest.raises(ValueError, match="already holds a run"):
        Trainer(cfg, tmp_path)


def test_compile_auto_follows_the_planned_number_of_updates() -> None:
    from pathlib import Path

    from uuvrl.learning.config import COMPILE_AUTO_UPDATES, apply_overrides, load_config
    root = Path(__file__).resolve().parents[1]
    paper = load_config(root / "configs/paper/task1-il-td3.yaml")
    assert paper.speed.compile is None
    assert paper.planned_updates() == (400 * 600 - 60_000) * 4  # 300 RL episodes x 600 x 4
    assert paper.resolved_speed().compile is True
    small = apply_overrides(paper, SMALL)
    assert small.planned_updates() < COMPILE_AUTO_UPDATES and small.resolved_speed().compile is False
    forced = apply_overrides(small, ["speed.compile=true"])
    assert forced.resolved_speed().compile is True


@pytest.mark.parametrize("kw", [{"compile_whole_update": True},
                                {"compile_whole_update": True, "name": "ddpg", "twin_critics": False,
                                 "target_smoothing": False, "policy_delay": 1}])
def test_actions_computed_in_the_update_equal_a_separate_forward_pass(kw: dict[str, object]) -> None:
    """The one-graph update, given the next observation, returns the updated actor's actions for
    it: act() on that same tensor uses them (and the exploration draw that follows is the one a
    separate forward pass would get); another tensor, or a second call, runs the forward pass."""
    import dataclasses

    _, fst = pair(**kw)
    plain = TD3(OBS, ACT, fst.cfg, seed=3, speed=dataclasses.replace(fst.speed, act_in_update=False))
    rb_a, rb_b = filled_replay(), filled_replay()
    nxt = torch.randn(1, OBS, generator=torch.Generator().manual_seed(9))
    fst.train(rb_a, 1, next_obs=nxt)
    plain.train(rb_b, 1, next_obs=nxt)
    assert fst._prepared is not None and fst._prepared[0] is nxt and plain._prepared is None
    prepared = fst._prepared[1]
    assert fst.act(nxt, explore=False) is prepared  # used, not recomputed
    torch.testing.assert_close(prepared, plain.act(nxt, explore=False), rtol=0, atol=1e-6)
    for n in (1, 2, 1):
        fst.train(rb_a, n, next_obs=nxt)
        plain.train(rb_b, n, next_obs=nxt)
        assert fst._prepared is not None and fst._prepared[0] is nxt and plain._prepared is None
        a, b = fst.act(nxt, explore=True), plain.act(nxt, explore=True)
        torch.testing.assert_close(a, b, rtol=0, atol=1e-6)
        assert fst._prepared is None  # used once
    fst.train(rb_a, 1, next_obs=nxt)
    plain.train(rb_b, 1)
    assert fst._prepared is not None
    prepared = fst._prepared[1]
    other = nxt.clone()  # equal values, another tensor: not the one the update was given
    out = fst.act(other, explore=False)
    assert out is not prepared and fst._prepared is None
    torch.testing.assert_close(out, plain.act(other, explore=False), rtol=0, atol=1e-6)
    for name, t in state(fst).items():
        torch.testing.assert_close(t, state(plain)[name], msg=name)


def test_trainer_acts_with_the_update_s_actions_and_learns_the_same() -> None:
    """A run whose updates compute the next action gives the run of separate forward passes."""
    import tempfile

    from uuvrl.learning.config import apply_overrides, config_from_dict
    from uuvrl.learning.trainer import Trainer

    base = config_from_dict({
        "env": {"task": "task1", "scenario": "random", "max_steps": 60},
        "algo": {"name": "td3", "actor_hidden": [32, 24], "critic_hidden": [40, 30],
                 "batch_size": 32, "warmup_steps": 60},
        "speed": {"compile": False, "compile_whole_update": True, "matmul_dtype": "float32"},
        "train": {"episodes": 4, "progress_bar": False, "tensorboard": False,
                  "checkpoint_every": 0},
    })
    def run(on: bool) -> tuple[list[tuple[float, float]], int]:
        with tempfile.TemporaryDirectory() as tmp:
            tr = Trainer(apply_overrides(base, [f"speed.act_in_update={str(on).lower()}"]), tmp)
            td3, used = tr.agent.td3, []
            act = td3.act

            def counting_act(obs: torch.Tensor, explore: bool) -> torch.Tensor:
                used.append(td3._prepared is not None and td3._prepared[0] is obs)
                return act(obs, explore)

            td3.act = counting_act  # type: ignore[method-assign]
            return [(r.episode_return, r.critic_loss) for r in tr.run()], sum(used)

    (with_graph, n_used), (separate, n_none) = run(True), run(False)
    assert n_used == 3 * 59 and n_none == 0  # every RL step but each episode's first
    torch.testing.assert_close(torch.tensor(with_graph), torch.tensor(separate), rtol=1e-4,
                               atol=1e-5, equal_nan=True)


def test_compiled_graphs_are_kept_per_thread_count() -> None:
    """Inductor builds the thread count into its kernels: a graph compiled on one thread must
    not serve a call on two (it ran the update's elementwise kernels on one thread)."""
    from uuvrl.learning import fast

    def scale(x: torch.Tensor, *, k: float) -> torch.Tensor:
        return x * k

    before = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        one = fast.compiled(scale, k=2.0)
        assert fast.compiled(scale, k=2.0) is one
        assert fast.compiled(scale, k=3.0) is not one
        torch.set_num_threads(2)
        two = fast.compiled(scale, k=2.0)
        assert two is not one and fast.compiled(scale, k=2.0) is two
    finally:
        torch.set_num_threads(before)


@pytest.mark.slow
def test_more_compiled_variants_than_dynamo_s_default_cache_holds() -> None:
    """All compiled partials share Dynamo's wrapper code object: a process with more than its
    default 8 variants (update patterns, thread counts, with and without the next action)
    must still compile them (it was a hard error with fullgraph=True)."""
    from uuvrl.learning import fast

    def shift(x: torch.Tensor, *, k: float) -> torch.Tensor:
        return x + k

    x = torch.zeros(3)
    for k in range(12):
        assert float(fast.compiled(shift, k=float(k))(x)[0]) == k


@pytest.mark.slow
@pytest.mark.parametrize("cpp_wrapper,whole", [(False, False), (True, False), (True, True)])
def test_compiled_update_equals_reference_update(cpp_wrapper: bool, whole: bool) -> None:
    ref, fst = pair(compile=True, compile_cpp_wrapper=cpp_wrapper, compile_whole_update=whole)
    rb_ref, rb_fst = filled_replay(), filled_replay()
    nxt = torch.randn(3, OBS)
    for n in (1, 4):
        ref.train(rb_ref, n)
        fst.train(rb_fst, n, next_obs=nxt)
    a, b = state(ref), state(fst)
    for k in a:
        torch.testing.assert_close(b[k], a[k], rtol=1e-4, atol=1e-5, msg=k)
    # the one graph also computed the next actions (the actor's, in float32)
    assert (fst._prepared is not None) == whole
    torch.testing.assert_close(fst.act(nxt, explore=False), ref.act(nxt, explore=False),
                               rtol=1e-4, atol=1e-5)


def test_fast_path_follows_optimiser_state_replaced_by_a_load() -> None:
    ref, fst = pair()
    rb_ref, rb_fst = filled_replay(), filled_replay()
    ref.train(rb_ref, 2)
    fst.train(rb_fst, 2)
    for agent in (ref, fst):  # what a checkpoint restore does: new state tensors, same values
        for opt in agent.optimizers().values():
            sd = opt.state_dict()
            opt.load_state_dict({"state": {k: {n: v.clone() for n, v in st.items()}
                                           for k, st in sd["state"].items()},
                                 "param_groups": sd["param_groups"]})
    ref.train(rb_ref, 3)
    fst.train(rb_fst, 3)
    a, b = state(ref), state(fst)
    for k in a:
        torch.testing.assert_close(b[k], a[k], rtol=1e-5, atol=1e-6, msg=k)
