"""Validation during training (uuvrl.learning.validation): scored against the PID, the best actor
exported, the last kept, resumable."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from uuvrl.learning import registry
from uuvrl.learning.config import Config, config_from_dict
from uuvrl.learning.trainer import Trainer
from uuvrl.learning.validation import (
    VALIDATION_DOMAIN,
    Validator,
    episodes_to_beat_pid,
    read_validation,
    validated_actor_path,
    validation_env_options,
)


def _cfg(**train: Any) -> Config:
    return config_from_dict({
        "env": {"task": "task1", "max_steps": 120},
        "algo": {"name": "residual-td3", "actor_hidden": [16], "critic_hidden": [16],
                 "batch_size": 16, "buffer_size": 4000, "warmup_steps": 0},
        "train": {"episodes": 4, "validate_every": 2, "validation_episodes": 2, "progress_bar": False,
                  "tensorboard": False, "checkpoint_every": 0, **train},
        "speed": {"compile": False},
    })


def test_the_pid_itself_scores_one(tmp_path: Path) -> None:
    """The untrained residual actor (zero output layer) is the PID, so its score is exactly 1."""
    cfg = _cfg()
    v = Validator(cfg, tmp_path)
    v.start()
    actor = registry.get("residual-td3").make(6, 4, cfg, 0).actor
    assert v(actor, 0, 0, "rl")
    rows = read_validation(tmp_path / "validation.csv")
    assert float(rows[0]["score"]) == pytest.approx(1.0, abs=1e-9)
    assert float(rows[0]["depth_mae_m"]) == pytest.approx(float(rows[0]["pid_depth_mae_m"]), rel=1e-4)
    assert (tmp_path / "best" / "actor.safetensors").exists()


def test_validation_episodes_draw_currents_and_faults_and_run_full_length() -> None:
    opts = validation_env_options(_cfg())
    assert opts["domain"] == VALIDATION_DOMAIN and opts["early_termination"] is False
    own = validation_env_options(_cfg(validation_domain={"current_probability": 1.0}))
    assert own["domain"] == {"current_probability": 1.0}
    with pytest.raises(ValueError, match=r"train\.validation_domain"):
        _cfg(validation_domain={"current_probability": 3.0})


def test_far_validation_starts_are_in_the_far_region_and_training_share_is_not_carried(
        tmp_path: Path) -> None:
    """``train.validation_far_start_probability`` 1: every validation episode starts 4 m or more
    from its target depth with roll and pitch of 0.5 rad or more (the far region of task 1's
    start draw); a training ``far_start_probability`` does not reach validation."""
    v = Validator(_cfg(validation_far_start_probability=1.0), tmp_path)
    u = v.env.unwrapped
    idx = u.engine.state_idx
    for seed in v.seeds:
        _, info = v.env.reset(seed=seed)
        x, ref = info["state"], info["reference"]
        assert abs(x[idx[0]] - ref[0]) >= 4.0 - 1e-9
        assert min(abs(x[idx[1]]), abs(x[idx[2]])) >= 0.5 - 1e-9
    cfg = _cfg()
    trained_far = dataclasses.replace(cfg, env=dataclasses.replace(
        cfg.env, task_params={"far_start_probability": 0.3}))
    assert validation_env_options(trained_far)["task_params"]["far_start_probability"] == 0.0
    with pytest.raises(ValueError, match=r"train\.validation_far_start_probability.*\[0, 1\]"):
        _cfg(validation_far_start_probability=1.5)
    with pytest.raises(ValueError, match=r"train\.validation_far_start_probability is a task-1"):
        config_from_dict({"env": {"task": "task2"}, "train": {"validation_far_start_probability": 0.3}})


def _tensors(path: Path) -> dict[str, torch.Tensor]:
    return load_file(str(path))


def test_run_exports_the_best_actor_and_keeps_the_last(tmp_path: Path) -> None:
    run = tmp_path / "run"
    Trainer(_cfg(), run).run()
    rows = read_validation(run / "validation.csv")
    assert [int(r["episode"]) for r in rows] == [0, 2, 4]
    assert rows[0]["phase"] == "init" and float(rows[0]["score"]) == pytest.approx(1.0, abs=1e-9)
    scores = [float(r["score"]) for r in rows]
    best_episode = int(rows[int(np.argmin(scores))]["episode"])  # the first of equal scores
    assert [int(r["best"]) for r in rows] == [1, *(int(x < min(scores[:k + 1])) for k, x in
                                                   enumerate(scores[1:]))]
    exported, best = _tensors(run / "actor.safetensors"), _tensors(run / "best" / "actor.safetensors")
    assert all(torch.equal(exported[k], best[k]) for k in best)
    last = _tensors(run / "last" / "actor.safetensors")
    assert (run / "last" / "actor.onnx").exists() and (run / "last" / "policy.json").exists()
    if best_episode != 4:  # the last actor differs from the best one
        assert not all(torch.equal(last[k], best[k]) for k in best)
    n = episodes_to_beat_pid(run)
    assert n is None or (n in (2, 4) and scores[[0, 2, 4].index(n)] < 1.0)


def test_kept_validated_actors_rescore_to_their_validation_rows(tmp_path: Path) -> None:
    """``train.keep_validated_actors``: every validated actor is kept by episode, the last equals
    last/, the best equals best/, and flying a kept actor again on the same validation episodes
    gives its row's score (so selection rules can be compared after training). Off by default."""
    from uuvrl.learning.export import load_actor

    Trainer(_cfg(), tmp_path / "plain").run()
    assert not (tmp_path / "plain" / "validated").exists()
    run = tmp_path / "run"
    cfg = _cfg(keep_validated_actors=True)
    Trainer(cfg, run).run()
    rows = read_validation(run / "validation.csv")
    kept = sorted(p.name for p in (run / "validated").iterdir())
    assert kept == ["episode-0000.safetensors", "episode-0002.safetensors", "episode-0004.safetensors"]
    last, best = _tensors(run / "last" / "actor.safetensors"), _tensors(run / "best" / "actor.safetensors")
    k4 = _tensors(validated_actor_path(run, 4))
    assert all(torch.equal(k4[k], last[k]) for k in last)
    best_episode = int(rows[int(np.argmin([float(r["score"]) for r in rows]))]["episode"])
    kb = _tensors(validated_actor_path(run, best_episode))
    assert all(torch.equal(kb[k], best[k]) for k in best)
    (tmp_path / "again").mkdir()
    plain = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, keep_validated_actors=False))
    again = Validator(plain, tmp_path / "again")
    again.start()
    for r in rows:
        again(load_actor(validated_actor_path(run, int(r["episode"]))), int(r["episode"]), 0, "rescore")
    rescored = read_validation(tmp_path / "again" / "validation.csv")
    assert [float(r["score"]) for r in rescored] == pytest.approx([float(r["score"]) for r in rows], rel=1e-6)
    assert not (tmp_path / "again" / "validated").exists()


def test_resume_keeps_validation_rows_up_to_the_checkpoint(tmp_path: Path) -> None:
    run = tmp_path / "run"
    cfg = _cfg(checkpoint_every=2)
    t = Trainer(config_from_dict({**_as_dict(cfg), "train": {**_as_dict(cfg)["train"], "episodes": 2}}), run)
    t.run()
    straight = tmp_path / "straight"
    Trainer(cfg, straight).run()
    Trainer(cfg, run, resume=True).run()
    a, b = read_validation(run / "validation.csv"), read_validation(straight / "validation.csv")
    assert a == b


def _as_dict(cfg: Config) -> dict[str, Any]:
    from uuvrl.learning.config import config_to_dict

    return config_to_dict(cfg)


def test_residual_first_rl_episodes_stay_at_the_pid_level(tmp_path: Path) -> None:
    """The handover the paper's IL-TD3 lacks: the residual learner's first RL episodes earn, per
    step, within 10 % of what the PID earns on the same starts (its start is the PID)."""
    from uuvrl.learning.validation import handover

    run = tmp_path / "run"
    cfg = config_from_dict({**_as_dict(_cfg(episodes=5, validate_every=0)),
                            "env": {"task": "task1", "max_steps": 150}})
    Trainer(cfg, run).run()
    h = handover(run)
    assert h["episodes"] == 5 and h["ratio"] <= 1.1, h  # warmup_steps 0: every episode is RL
    from uuvrl.learning.run_folder import read_progress

    later = handover(run, first=2, skip=3)  # episodes 4 and 5 only
    rewards = [float(r) for r in read_progress(run / "progress.csv")["mean_step_reward"]]
    assert later["episodes"] == 2 and later["learner_step_reward"] == pytest.approx(np.mean(rewards[3:5]))
    with pytest.raises(ValueError, match="skip >= 0"):
        handover(run, skip=-1)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the paper-faithful IL-TD3 loses the cloned PID at the handover")
def test_paper_il_td3_first_rl_episodes_stay_at_the_pid_level(tmp_path: Path) -> None:
    from uuvrl.learning.config import load_config
    from uuvrl.learning.validation import handover

    root = Path(__file__).resolve().parents[1]
    cfg = load_config(root / "configs/paper/task1-il-td3.yaml",
                      ["algo.m_min=3000", "train.episodes=10", "train.progress_bar=false",
                       "train.tensorboard=false", "speed.compile=false"])
    Trainer(cfg, tmp_path / "run").run()
    assert handover(tmp_path / "run", first=5)["ratio"] <= 1.1


def test_handover_can_start_after_the_actor_burn_in(tmp_path: Path) -> None:
    """``skip="burn-in"``: the window starts at the first RL episode that does not end inside
    ``warmup_steps + actor_burn_in_steps`` (earlier ones were driven by the untrained actor)."""
    from uuvrl.learning.run_folder import read_progress
    from uuvrl.learning.validation import burn_in_episodes, handover

    run = tmp_path / "run"
    cfg = config_from_dict({**_as_dict(_cfg(episodes=6, validate_every=0)),
                            "env": {"task": "task1", "max_steps": 100}})
    cfg = dataclasses.replace(cfg, algo=dataclasses.replace(cfg.algo, warmup_steps=100,
                                                            actor_burn_in_steps=250))
    Trainer(cfg, run).run()
    progress = read_progress(run / "progress.csv")
    # episode 1 is the warm-up; RL episodes 2 and 3 end at steps 200 and 300 <= 350; 4 ends at 400
    assert [str(p) for p in progress["phase"]][:2] == ["warmup", "rl"]
    assert burn_in_episodes(cfg, progress) == 2
    h = handover(run, first=2, skip="burn-in")
    rewards = [float(r) for r in progress["mean_step_reward"]]
    assert h["skipped"] == 2 and h["learner_step_reward"] == pytest.approx(np.mean(rewards[3:5]))
    assert handover(run, first=2)["skipped"] == 0
    with pytest.raises(ValueError, match="'burn-in'"):
        handover(run, skip="burnin")  # type: ignore[arg-type]
