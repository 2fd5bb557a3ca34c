"""Training runs end to end: configs, determinism, resume == straight run, export, learning."""

from __future__ import annotations

import csv
import glob
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from uuvrl.cli import main
from uuvrl.controllers.policy import OnnxPolicy
from uuvrl.learning.checkpoint import CheckpointError
from uuvrl.learning.config import (
    Config,
    apply_overrides,
    config_from_dict,
    config_to_dict,
    load_config,
)
from uuvrl.learning.export import load_actor, torch_thrust
from uuvrl.learning.policy import TorchPolicy
from uuvrl.learning.run_folder import PROGRESS_COLUMNS as CSV_COLUMNS
from uuvrl.learning.trainer import Trainer, make_env

ROOT = Path(__file__).resolve().parents[1]
SMALL = [
    "env.max_steps=20", "algo.actor_hidden=[16, 16]", "algo.critic_hidden=[16, 16]",
    "algo.batch_size=16", "algo.bc_batch_size=16", "algo.buffer_size=200", "algo.m_min=20",
    "algo.warmup_steps=20", "algo.updates_per_step=2", "train.checkpoint_every=2",
    "train.progress_bar=false", "train.tensorboard=false",
]
"""A run small enough for the default test run (20-step episodes, 16-unit networks)."""


def small_config(*extra: str) -> Config:
    return apply_overrides(load_config(ROOT / "configs/paper/task1-il-td3.yaml"), [*SMALL, *extra])


def read_csv(run: Path) -> list[dict[str, str]]:
    with (run / "progress.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def numbers(rows: list[dict[str, str]]) -> list[list[str]]:
    """CSV rows without the wall time (the only column allowed to differ between runs)."""
    return [[r[c] for c in CSV_COLUMNS if c != "wall_s"] for r in rows]


# ---- configs ------------------------------------------------------------------------------
def test_presets_hold_the_paper_numbers() -> None:
    files = sorted(glob.glob(str(ROOT / "configs/paper/*.yaml")))
    assert len(files) == 6
    for f in files:
        cfg = load_config(f)
        a = cfg.algo
        assert (a.gamma, a.tau, a.actor_lr, a.critic_lr, a.batch_size) == (0.99, 0.005, 1e-3, 1e-3, 100)
        assert (a.buffer_size, a.m_min, a.bc_batch_size, a.bc_iterations) == (120_000, 60_000, 64, 10)
        assert a.exploration_noise == 0.1 and a.updates_per_step == 4
        assert cfg.train.episodes == (400 if cfg.env.task == "task1" else 200)
        assert cfg.algo.name in Path(f).name
        if a.name == "ddpg":
            assert (a.twin_critics, a.target_smoothing, a.policy_delay) == (False, False, 1)
        else:
            assert (a.policy_noise, a.noise_clip, a.policy_delay) == (0.3, 0.5, 2)


def test_config_errors_name_the_key(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"algo\.batchsize.*valid keys in 'algo':.*batch_size"):
        config_from_dict({"algo": {"batchsize": 100}})
    with pytest.raises(ValueError, match=r"algo\.batch_size.*expected an integer.*'many'"):
        config_from_dict({"algo": {"batch_size": "many"}})
    with pytest.raises(ValueError, match=r"unknown config section 'agent'.*env, algo, train"):
        config_from_dict({"agent": {}})
    with pytest.raises(ValueError, match=r"algo\.name.*'sac'.*one of (?=.*'il-td3')(?=.*'td3')(?=.*'ddpg')"):
        config_from_dict({"algo": {"name": "sac"}})
    with pytest.raises(ValueError, match=r"train\.tensorboard.*a boolean"):
        apply_overrides(Config(), ["train.tensorboard=3"])
    with pytest.raises(ValueError, match=r"section\.key=value"):
        apply_overrides(Config(), ["batch_size=3"])
    bad = tmp_path / "bad.yaml"
    bad.write_text("env:\n  curent: paper-task1\n")
    with pytest.raises(ValueError, match=r"bad\.yaml.*'env\.curent'.*current"):
        load_config(bad)


def test_a_config_file_sets_the_reward_unit_and_weights(tmp_path: Path) -> None:
    path = tmp_path / "normalised.yaml"
    path.write_text("env:\n  task: task1\n  task_params: {thrust_unit: normalised}\n")
    cfg = load_config(path)
    assert cfg.env.task_params == {"thrust_unit": "normalised"}
    assert cfg.env.make_kwargs()["task_params"] == {"thrust_unit": "normalised"}
    env = make_env(cfg)
    assert env.unwrapped.task.thrust_unit == "normalised"  # type: ignore[attr-defined]
    # --set reaches one entry; a config without task_params leaves the task's defaults alone
    cfg2 = apply_overrides(Config(), ["env.task_params.thrust_unit=normalised"])
    assert cfg2.env.task_params == {"thrust_unit": "normalised"}
    assert "task_params" not in Config().env.make_kwargs()
    assert config_from_dict(config_to_dict(cfg2)) == cfg2
    with pytest.raises(ValueError, match=r"env\.task_params.*unknown task_params \['thrust_units'\]"):
        apply_overrides(Config(), ["env.task_params.thrust_units=N"])
    with pytest.raises(ValueError, match=r"env\.task_params.*thrust_unit 'kg' is not one of"):
        apply_overrides(Config(), ["env.task_params.thrust_unit=kg"])
    with pytest.raises(ValueError, match=r"env\.task_params.*not a finite number"):
        apply_overrides(Config(), ["env.task_params.thrust_weight=.nan"])


def test_overrides_and_round_trip() -> None:
    cfg = apply_overrides(Config(), ["algo.batch_size=50", "env.current=paper-task1",
                                     "env.faults=4:0.5", "algo.actor_hidden=[8, 8]"])
    assert cfg.algo.batch_size == 50 and cfg.env.current == "paper-task1"
    assert cfg.env.faults == ("4:0.5",) and cfg.algo.actor_hidden == (8, 8)
    assert config_from_dict(config_to_dict(cfg)) == cfg
    assert cfg.env.make_kwargs()["faults"] == ["4:0.5"]


# ---- runs ---------------------------------------------------------------------------------
def test_resume_equals_straight_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = small_config("train.episodes=4")
    straight = tmp_path / "straight"
    Trainer(cfg, straight).run()

    # interrupted: dies during episode 4, after the checkpoint of episode 2 and the row of 3
    broken = tmp_path / "broken"
    trainer = Trainer(cfg, broken)
    real = trainer.run_episode
    calls = {"n": 0}

    def dying() -> tuple[str, float, int]:
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return real()

    monkeypatch.setattr(trainer, "run_episode", dying)
    with pytest.raises(KeyboardInterrupt):
        trainer.run()
    assert [r["episode"] for r in read_csv(broken)] == ["1", "2", "3"]
    assert not (broken / "actor.onnx").exists()

    resumed = Trainer(cfg, broken, resume=True)
    assert resumed.episode == 2
    resumed.run()
    rows_a, rows_b = read_csv(straight), read_csv(broken)
    assert [r["phase"] for r in rows_a] == ["imitation", "rl", "rl", "rl"]
    assert numbers(rows_a) == numbers(rows_b)
    a, b = load_actor(straight / "actor.safetensors"), load_actor(broken / "actor.safetensors")
    for pa, pb in zip(a.parameters(), b.parameters()):
        assert torch.equal(pa, pb)

    # another seed gives other numbers (the comparison above can fail)
    other = tmp_path / "other"
    Trainer(small_config("train.episodes=2", "train.seed=1"), other).run()
    assert numbers(read_csv(other)) != numbers(rows_a[:2])


class _KilledAfter(Trainer):
    """A trainer killed (KeyboardInterrupt) once seed ``train.seed`` has recorded ``kill_at``
    episodes: the rows after the last checkpoint are on disk, its actor is not."""

    kill_at = 3

    def _record(self, end, bar):  # type: ignore[no-untyped-def]
        row = super()._record(end, bar)
        if row is not None and end.lane == 0 and row.episode == self.kill_at:
            raise KeyboardInterrupt
        return row


@pytest.mark.parametrize(("preset", "lanes"), [
    ("paper/task2-il-td3.yaml", "speed.fast_update=true"),  # the stacked batch
    ("residual/task2-residual-td3.yaml", "speed.fast_update=true"),
    ("paper/task2-td3.yaml", "speed.fast_update=false"),  # one learner per seed (LearnerLanes)
])
def test_a_seed_batch_resumed_from_its_checkpoint_equals_a_straight_one(tmp_path: Path, preset: str,
                                                                         lanes: str) -> None:
    """Two seeds stacked, 20-step episodes (every seed between episodes at each checkpoint),
    killed after episode 3 with a checkpoint at 2: resumed, every seed's progress, validation,
    best and exported actor equal the uninterrupted batch's. (Task 2: its validation scores the
    whole episode, so 20 steps give scores.)"""
    def config(*extra: str) -> Config:
        return apply_overrides(load_config(ROOT / "configs" / preset), [
            *SMALL, "train.episodes=5", "train.validate_every=2", "train.validation_episodes=2",
            "algo.actor_burn_in_steps=0", *extra])  # a preset burn-in would hold the actor all 100 steps

    cfg = config("train.n_seeds=2", lanes)
    straight, broken = tmp_path / "straight", tmp_path / "broken"
    Trainer(cfg, straight).run()
    with pytest.raises(KeyboardInterrupt):
        _KilledAfter(cfg, broken).run()
    assert (broken / "checkpoint.safetensors").exists()
    assert [r["episode"] for r in read_csv(broken / "seed-0")] == ["1", "2", "3"]
    # a best actor saved after the checkpoint is rolled back to the checkpoint's
    shutil.copy(broken / "seed-1/best/actor.safetensors", broken / "seed-0/best/actor.safetensors")
    resumed = Trainer(cfg, broken, resume=True)
    assert [lane.episodes for lane in resumed.lanes_state] == [2, 2]
    resumed.run()
    for seed in ("seed-0", "seed-1"):
        a, b = straight / seed, broken / seed
        assert len(read_csv(a)) == 5
        assert numbers(read_csv(a)) == numbers(read_csv(b))
        assert (a / "validation.csv").read_text() == (b / "validation.csv").read_text()
        assert "1" in [r["best"] for r in csv.DictReader((a / "validation.csv").open())]
        for name in ("actor.safetensors", "best/actor.safetensors", "last/actor.safetensors"):
            pa, pb = load_actor(a / name), load_actor(b / name)
            assert all(torch.equal(x, y) for x, y in zip(pa.parameters(), pb.parameters())), name
    # the checkpoint is the batch's: another seed count is refused, naming the mismatch
    with pytest.raises(CheckpointError, match=r"different config: train\.n_seeds"):
        Trainer(config("train.n_seeds=3", lanes), broken, resume=True)
    # a finished batch trains on from its end, as a single-seed run does
    Trainer(config("train.n_seeds=2", lanes, "train.episodes=6"), straight, resume=True).run()
    assert [r["episode"] for r in read_csv(straight / "seed-1")] == ["1", "2", "3", "4", "5", "6"]


def test_a_seed_batch_resumed_mid_episode_replays_that_episode(tmp_path: Path) -> None:
    """A runaway bound that ends seed 0's second episode after one step: at the checkpoint (the
    slowest seed's episode 2) seed 0 is inside episode 3. Resumed, seed 0 plays episode 3 again
    from its start, every seed ends with all its episodes, and the rows up to the checkpoint
    are the straight run's."""
    cfg = apply_overrides(load_config(ROOT / "configs/residual/task1-residual-td3-abs.yaml"), [
        *SMALL, "train.episodes=6", "train.n_seeds=2", "env.runaway=[3.0, 1.4]"])
    straight, broken = tmp_path / "straight", tmp_path / "broken"
    Trainer(cfg, straight).run()
    assert [r["env_steps"] for r in read_csv(straight / "seed-0")][:3] == ["20", "21", "41"]
    killer = _KilledAfter(cfg, broken)
    killer.kill_at = 4
    with pytest.raises(KeyboardInterrupt):
        killer.run()
    resumed = Trainer(cfg, broken, resume=True)
    assert [lane.episodes for lane in resumed.lanes_state] == [2, 2]
    assert [len(resumed.lanes.replay(s)) for s in (0, 1)] == [40, 40]  # seed 0's partial episode kept
    resumed.run()
    for seed in ("seed-0", "seed-1"):
        a, b = read_csv(straight / seed), read_csv(broken / seed)
        assert [r["episode"] for r in b] == ["1", "2", "3", "4", "5", "6"]
        assert numbers(a[:2]) == numbers(b[:2])
        assert (broken / seed / "actor.onnx").exists()
    assert int(read_csv(broken / "seed-1")[-1]["env_steps"]) == 120


def test_td3_and_ddpg_runs_warm_up_then_learn(tmp_path: Path) -> None:
    for name, extra in (("td3", []), ("ddpg", ["algo.twin_critics=false",
                                              "algo.target_smoothing=false", "algo.policy_delay=1"])):
        cfg = small_config(f"algo.name={name}", "train.episodes=2", *extra)
        rows = read_csv(_run(Trainer(cfg, tmp_path / name)))
        assert [r["phase"] for r in rows] == ["warmup", "rl"]
        assert rows[0]["critic_loss"] == "nan" and rows[1]["critic_loss"] != "nan"
        assert all(r["bc_loss"] == "nan" for r in rows)


def _run(trainer: Trainer) -> Path:
    trainer.run()
    return trainer.run_dir


def test_bad_checkpoint_or_config_is_refused_and_nothing_is_lost(tmp_path: Path) -> None:
    run = _run(Trainer(small_config("train.episodes=2"), tmp_path / "run"))
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    with pytest.raises(ValueError, match="already holds a run"):
        Trainer(small_config("train.episodes=2"), run)
    with pytest.raises(CheckpointError, match=r"different config: algo\.batch_size"):
        Trainer(small_config("train.episodes=4", "algo.batch_size=8"), run, resume=True)
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before
    (run / "checkpoint.safetensors").write_bytes(b"\x00garbage" * 10)
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        Trainer(small_config("train.episodes=4"), run, resume=True)
    assert (run / "progress.csv").read_bytes() == before["progress.csv"]


def test_a_checkpoint_without_a_key_added_since_resumes_at_its_default(tmp_path: Path) -> None:
    from uuvrl.learning import checkpoint as ckpt

    run = _run(Trainer(small_config("train.episodes=2"), tmp_path / "run"))
    tensors, meta = ckpt.load(run / "checkpoint.safetensors")
    del meta["config"]["algo"]["lr_decay_updates"]  # as written before the key existed
    ckpt.save(run / "checkpoint.safetensors", tensors, meta)
    assert Trainer(small_config("train.episodes=3"), run, resume=True).episode == 2
    with pytest.raises(CheckpointError, match=r"algo\.lr_decay_updates \(checkpoint None, now 5\)"):
        Trainer(small_config("train.episodes=3", "algo.lr_decay_updates=5"), run, resume=True)


def test_export_onnx_matches_torch_and_policies_act(tmp_path: Path) -> None:
    run = _run(Trainer(small_config("train.episodes=2"), tmp_path / "run"))
    onnx_policy = OnnxPolicy.from_run(run)
    torch_policy = TorchPolicy.from_run(run)
    obs = np.random.default_rng(0).normal(size=(64, 6)) * [2.0, 0.5, 0.5, 0.5, 1.0, 1.0]
    expected = torch_thrust(load_actor(run / "actor.safetensors"), obs, onnx_policy.thrust_limit_n)
    np.testing.assert_allclose(onnx_policy.thrust_n(obs), expected, rtol=1e-5, atol=1e-4)
    assert np.abs(expected).max() <= 60.0
    np.testing.assert_allclose(onnx_policy.act(obs, {}), torch_policy.act(obs, {}), atol=1e-6)
    assert onnx_policy.dt == 0.1 and onnx_policy.observation_names[0] == "z_err"
    with pytest.raises(ValueError, match=r"shape \(N, 6\)"):
        onnx_policy.act(np.zeros((2, 5)), {})


def test_cli_train_and_key_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    preset = str(ROOT / "configs/paper/task2-td3.yaml")
    sets = [a for s in SMALL for a in ("--set", s)]
    out = tmp_path / "cli"
    assert main(["train", preset, *sets, "--episodes", "1", "--seed", "3", "--out", str(out)]) == 0
    assert (out / "policy.json").exists() and (out / "config.yaml").exists()
    saved = load_config(out / "config.yaml")
    assert saved.train.seed == 3 and saved.env.task == "task2" and saved.algo.name == "td3"
    assert main(["train", "--resume", "--out", str(out), "--episodes", "2"]) == 0
    assert len(read_csv(out)) == 2
    assert main(["train", preset, "--set", "algo.nope=1", "--out", str(tmp_path / "x")]) == 2
    assert "'algo.nope'" in capsys.readouterr().err


# ---- learning (slow) ----------------------------------------------------------------------
def _closed_loop_errors(policy, scenario: str = "paper") -> np.ndarray:  # type: ignore[no-untyped-def]
    """|z - 5|, |phi|, |theta| per step over the paper's task-1 test (60 s)."""
    import gymnasium

    env = gymnasium.make("uuvrl/DepthAttitude-v0", scenario=scenario)
    obs, info = env.reset(seed=0)
    errs, done = [], False
    while not done:
        obs, _, term, trunc, info = env.step(policy(obs, info))
        s = info["state"]
        errs.append([abs(s[0] - info["reference"][0]), abs(s[1]), abs(s[2])])
        done = term or trunc
    return np.asarray(errs)


def test_behaviour_cloning_of_the_pid_tracks_depth_like_the_pid() -> None:
    import gymnasium

    from uuvrl.controllers.base import batch_info
    from uuvrl.controllers.pid import PIDController
    from uuvrl.learning.bc import BehaviourCloning
    from uuvrl.learning.networks import Actor
    from uuvrl.learning.replay import ReplayBuffer

    torch.set_num_threads(1)
    # demonstrations that visit the test's region: with early termination and uniform starts the
    # paper's start (deep descent, roll and pitch of 1 rad) is almost never seen, and a clone that
    # never saw it may or may not get there (it depended on library versions' rounding)
    env = gymnasium.make("uuvrl/DepthAttitude-v0", scenario="random", max_steps=300,
                         early_termination=False, task_params={"far_start_probability": 0.3})
    pid = PIDController.for_env(env)
    rb = ReplayBuffer(12_000, 6, 4, seed=0)
    for ep in range(40):
        obs, info = env.reset(seed=ep)
        pid.reset(1)
        done = False
        while not done:
            a = pid.act(obs[None], batch_info(info))[0]
            nxt, r, term, trunc, info = env.step(a)
            rb.add(obs, a, r, nxt, term)
            obs, done = nxt, term or trunc
    torch.manual_seed(0)
    actor = Actor(6, 4)
    bc = BehaviourCloning(actor, lr=1e-3, l2_coef=1e-4, batch_size=64)
    bc.train(rb, 10)
    first = bc.pop_loss()
    bc.train(rb, 3000)
    bc.pop_loss()
    bc.train(rb, 100)
    assert bc.pop_loss() < 0.2 * first

    def pid_policy(o, i):  # type: ignore[no-untyped-def]
        return pid.act(o[None], batch_info(i))[0]

    def actor_policy(o, i):  # type: ignore[no-untyped-def]
        with torch.no_grad():
            return actor(torch.as_tensor(o, dtype=torch.float32)[None])[0].numpy()

    pid.reset(1)
    e_pid = _closed_loop_errors(pid_policy)
    e_bc = _closed_loop_errors(actor_policy)
    assert e_bc[:, 0].mean() <= 1.5 * e_pid[:, 0].mean() + 0.1
    assert e_bc[300:, 0].mean() < 0.5  # second half: near the 5 m target


def test_short_td3_run_improves_the_evaluation_return(tmp_path: Path) -> None:
    """Five seeds as one stacked batch, 10 episodes of 200 steps: the median seed's evaluation
    return improves by more than 25 %, and at least four of the five improve. One seed, or all of
    three, is not a test of learning: how far 10 short episodes get depends on float rounding that
    differs between CPUs and batch sizes (measured: 3 seeds on AVX-512 improve 9 %, 45 %, 75 %;
    the same 3 on an AMD EPYC +4 %, +38 %, -28 %; 5 seeds there +36 % to +66 %, every one)."""
    from uuvrl.learning.trainer import evaluate_actor

    n = 5
    cfg = apply_overrides(load_config(ROOT / "configs/paper/task1-td3.yaml"), [
        "env.max_steps=200", "algo.warmup_steps=400", "algo.updates_per_step=2",
        "train.episodes=10", "train.progress_bar=false", "train.tensorboard=false", f"train.n_seeds={n}",
    ])
    trainer = Trainer(cfg, tmp_path / "td3")
    before = [evaluate_actor(trainer.lanes.actor_of(k), cfg, episodes=3, scenario="random") for k in range(n)]
    trainer.run()
    after = [evaluate_actor(trainer.lanes.actor_of(k), cfg, episodes=3, scenario="random") for k in range(n)]
    gains = sorted((a - b) / abs(b) for a, b in zip(after, before))
    assert gains[1] > 0, (before, after)
    assert gains[n // 2] > 0.25, (before, after)


def test_process_threads_keep_numba_idle_and_torch_at_its_setting() -> None:
    """In a fresh process whose torch thread pool already runs: one torch thread after
    set_process_threads (Numba's set_num_threads used to reset it to every core), Numba's pool
    not started (the training env steps with the serial kernel), and a warning for several
    torch threads under OMP_WAIT_POLICY=PASSIVE."""
    import subprocess
    import sys

    code = (
        "import warnings, torch, uuvrl\n"
        "from numba.np.ufunc import parallel\n"
        "from uuvrl.learning.config import config_from_dict\n"
        "from uuvrl.learning.process import set_process_threads\n"
        "torch.get_num_threads()\n"  # starts torch's pool first
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    set_process_threads(config_from_dict({'train': {'torch_threads': 1}}))\n"
        "    one = torch.get_num_threads(), parallel._is_initialized, len(w)\n"
        "    set_process_threads(config_from_dict({'train': {'torch_threads': 2}}))\n"
        "print(one, torch.get_num_threads(), [str(x.message)[:50] for x in w])\n"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "OMP_WAIT_POLICY"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True).stdout.strip()
    assert out.startswith("(1, False, 0) 2 ['train.torch_threads=2 with OMP_WAIT_POLICY=PASSIVE']"), out


def test_cli_train_restarts_with_spinning_workers_for_several_torch_threads(tmp_path: Path) -> None:
    """`uuvrl train --set train.torch_threads=2` under the PASSIVE policy that `import uuvrl`
    chose starts itself again with OMP_WAIT_POLICY=ACTIVE (no warning, one restart, the run
    done); a policy the user set is kept (and warned about); one thread never restarts."""
    import os
    import subprocess
    import sys

    preset = str(ROOT / "configs/paper/task2-td3.yaml")
    sets = [a for s in SMALL for a in ("--set", s)]
    base_env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}

    def train(out: str, threads: int, **env: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "uuvrl", "train", preset, *sets, "--episodes", "1",
             "--set", f"train.torch_threads={threads}", "--set", "train.progress_bar=false",
             "--out", str(tmp_path / out)],
            capture_output=True, text=True, env={**base_env, **env}, timeout=600)

    two = train("two", 2)
    assert two.returncode == 0, two.stderr
    assert two.stderr.count("restarting with OMP_WAIT_POLICY=ACTIVE") == 1, two.stderr
    assert "OMP_WAIT_POLICY=PASSIVE" not in two.stderr and (tmp_path / "two/policy.json").exists()
    users = train("users", 2, OMP_WAIT_POLICY="PASSIVE")
    assert users.returncode == 0 and "restarting" not in users.stderr
    assert "train.torch_threads=2 with OMP_WAIT_POLICY=PASSIVE" in users.stderr
    one = train("one", 1)
    assert one.returncode == 0 and "restarting" not in one.stderr and "PASSIVE" not in one.stderr


def test_keep_freed_memory_applies_on_glibc_and_follows_its_switch(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """glibc takes both mallopt settings; a C library without mallopt is reported, not an error;
    set_process_threads applies the setting only when speed.keep_freed_memory asks for it."""
    import ctypes
    import platform

    from uuvrl.learning import process
    from uuvrl.learning.config import config_from_dict

    if platform.system() == "Linux" and platform.libc_ver()[0] == "glibc":
        assert process.keep_freed_memory() is True

    def no_libc(*_: object, **__: object) -> None:
        raise OSError("no C library here")

    with monkeypatch.context() as m:
        m.setattr(ctypes, "CDLL", no_libc)
        assert process.keep_freed_memory() is False
    calls: list[int] = []
    monkeypatch.setattr(process, "keep_freed_memory", lambda: calls.append(1) or True)
    process.set_process_threads(config_from_dict({"speed": {"keep_freed_memory": False}}))
    assert calls == []
    process.set_process_threads(config_from_dict({"speed": {"keep_freed_memory": True}}))
    assert calls == [1]
