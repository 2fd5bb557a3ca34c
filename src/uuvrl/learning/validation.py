"""Validation during training: score the actor every K episodes, keep the best (``train.validate_every``).

Like Stable-Baselines3's ``EvalCallback``, but scored against the PID the learners are meant to
beat. Every ``train.validate_every`` episodes the deterministic actor flies
``train.validation_episodes`` episodes of the env the learner trains in (so a residual actor
flies with its PID), with:

- starts and targets of the ``random`` scenario, drawn from ``train.validation_seed`` (never the
  training episodes' seeds, never the paper's six scenarios);
- a current, a thruster fault and model mismatch drawn per episode from ``train.validation_domain``
  (:mod:`uuvrl.domain`; ``{}``: :data:`VALIDATION_DOMAIN`), whatever the training draws;
- full-length episodes: no early termination, no runaway truncation; the task's own start
  draws, with ``train.validation_far_start_probability`` of them in the far region (task 1; a
  training ``far_start_probability`` is not carried over).

**Score** (lower is better): the tracking error summed over the episodes, divided by the paper
PID's on the same episodes (computed once per run). A episode's tracking error is its mean
absolute depth error, plus for task 1 its mean absolute roll and pitch errors (m + rad, as the
paper's tables list them), over the scenario window (task 1: from 10 s, task 2: the whole run).
So the PID scores 1 and a score below 1 beats it. Thrust is not in the score; the mean sum of
|thrust| is recorded beside it, so a win bought with thrust shows.

Each validation is a row of ``validation.csv`` in the run folder (:data:`VALIDATION_COLUMNS`);
each new best score writes ``best/actor.safetensors``. The untrained actor is validated first
(episode 0, phase ``init``): a residual actor starts as its PID (score 1), so the exported
controller is the PID itself unless a trained checkpoint beat it on the validation episodes.
At the end the run exports the best actor as ``actor.onnx`` / ``policy.json`` (what
``uuvrl evaluate`` loads) and the last one in ``last/``. With ``train.keep_validated_actors``
every validated actor stays in ``validated/`` too, so selection rules (another validation set,
a longer one) can be compared afterwards on the very same training.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch

from uuvrl.learning.config import Config

VALIDATION_FILE = "validation.csv"
BEST_DIR = "best"
LAST_DIR = "last"
VALIDATED_DIR = "validated"
"""With ``train.keep_validated_actors``: every validated actor, by episode (:func:`validated_actor_path`)."""


def best_actor_path(run_dir: str | Path) -> Path:
    """Where validation keeps the best-scoring actor of a run so far (exported at its end)."""
    return Path(run_dir) / BEST_DIR / "actor.safetensors"


def validated_actor_path(run_dir: str | Path, episode: int) -> Path:
    """Where ``train.keep_validated_actors`` keeps the actor validated after ``episode``."""
    return Path(run_dir) / VALIDATED_DIR / f"episode-{episode:04d}.safetensors"


VALIDATION_COLUMNS: tuple[str, ...] = (
    "episode", "env_steps", "phase", "score", "depth_mae_m", "attitude_mae_rad", "thrust_abs_n",
    "pid_depth_mae_m", "pid_attitude_mae_rad", "pid_thrust_abs_n", "best",
)
VALIDATION_DOMAIN: dict[str, Any] = {
    "current_probability": 0.6, "fault_probability": 0.4, "fault_efficiency": [0.0, 0.8],
    "model_spread": {"mass": 0.15, "added_mass": 0.15, "damping": 0.15, "buoyancy": 0.005},
}
"""What validation episodes draw when ``train.validation_domain`` is ``{}``."""
TASK1_WINDOW_S = 10.0


@dataclasses.dataclass(frozen=True)
class Errors:
    """Mean over episodes of one controller's per-episode errors."""

    depth_mae_m: float
    attitude_mae_rad: float
    thrust_abs_n: float
    total: float
    """Sum over episodes of depth + attitude error (the score's numerator or denominator)."""


def validation_env_options(cfg: Config) -> dict[str, Any]:
    """Env overrides of the validation episodes (see the module docstring)."""
    domain = dict(cfg.train.validation_domain) or dict(VALIDATION_DOMAIN)
    out: dict[str, Any] = {"scenario": "random", "early_termination": False, "runaway": None,
                           "domain": domain}
    far = cfg.train.validation_far_start_probability
    if far or cfg.env.task_params.get("far_start_probability"):  # training's share is not validation's
        out["task_params"] = {**cfg.env.task_params, "far_start_probability": far}
    return out


def _fly(env: Any, act: Any, seeds: list[int], attitude: bool) -> Errors:
    """Run ``act(obs, info) -> action`` for one episode per seed; the mean errors."""
    depth, att, thrust, total = [], [], [], 0.0
    u = env.unwrapped
    idx = u.engine.state_idx
    window = TASK1_WINDOW_S if attitude else 0.0
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        dz, da, f = [], [], []
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(act(obs, info))
            done = term or trunc
            if info["t"] + 1e-9 < window:
                continue
            x, ref = info["state"], info["reference"]
            dz.append(abs(x[idx[0]] - ref[0]))
            if attitude:
                da.append(abs(x[idx[1]] - ref[1]) + abs(x[idx[2]] - ref[2]))
            f.append(float(np.abs(info["thrust_applied_n"]).sum()))
        depth.append(float(np.mean(dz)) if dz else math.inf)
        att.append(float(np.mean(da)) if da else 0.0)
        thrust.append(float(np.mean(f)) if f else 0.0)
        total += depth[-1] + att[-1]
    return Errors(float(np.mean(depth)), float(np.mean(att)), float(np.mean(thrust)), total)


class Validator:
    """One seed's validation: the episodes, the PID's errors on them, the best score so far."""

    def __init__(self, cfg: Config, run_dir: Path) -> None:
        from uuvrl.learning.episodes import make_env, make_expert, make_learner_env

        self.cfg = cfg
        self.run_dir = run_dir
        self.path = run_dir / VALIDATION_FILE
        options = validation_env_options(cfg)
        self.env = make_learner_env(cfg, **options)
        self.attitude = self.env.unwrapped.task.name == "depth-attitude"  # type: ignore[attr-defined]
        base = cfg.train.validation_seed
        self.seeds = [int(np.random.SeedSequence([base, k]).generate_state(1)[0])
                      for k in range(cfg.train.validation_episodes)]
        pid_env = make_env(cfg, **options)
        pid = make_expert(pid_env, "paper")

        def pid_act(obs: Any, info: Any) -> Any:
            from uuvrl.controllers.base import batch_info

            if info["t"] == 0.0:
                pid.reset(1)
            return pid.act(np.asarray(obs)[None], batch_info(info))[0]

        pid.reset(1)
        self.pid = _fly(pid_env, pid_act, self.seeds, self.attitude)
        pid_env.close()
        self.best_score = math.inf
        self.best_episode = -1
        self.last_score = math.nan
        self._kept: list[dict[str, str]] | None = None

    def resume_from(self, episodes: int) -> None:
        """On resume, before anything is written: keep the rows up to ``episodes`` (the
        checkpoint's) and the best score among them; :meth:`start` writes them back."""
        self._kept = []
        if self.path.exists():
            self._kept = [r for r in read_validation(self.path) if int(r["episode"]) <= episodes]
        for r in self._kept:
            if float(r["score"]) < self.best_score:
                self.best_score, self.best_episode = float(r["score"]), int(r["episode"])

    def start(self) -> None:
        """Write the file's header (a new run) or the kept rows (a resumed one)."""
        if self._kept is not None:
            write_validation(self.path, self._kept)
        elif not self.path.exists():
            write_validation(self.path, [])

    def __call__(self, actor: torch.nn.Module, episode: int, env_steps: int, phase: str) -> bool:
        """Validate ``actor`` after ``episode``; append the row; True when it is a new best."""
        actor = actor.eval()

        def act(obs: Any, info: Any) -> Any:
            with torch.no_grad():
                return actor(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()

        errs = _fly(self.env, act, self.seeds, self.attitude)
        score = errs.total / max(self.pid.total, 1e-12)
        self.last_score = score
        best = score < self.best_score
        from uuvrl.learning.export import save_actor

        if best:
            self.best_score, self.best_episode = score, episode
            (self.run_dir / BEST_DIR).mkdir(exist_ok=True)
            save_actor(actor, best_actor_path(self.run_dir))  # type: ignore[arg-type]
        if self.cfg.train.keep_validated_actors:
            (self.run_dir / VALIDATED_DIR).mkdir(exist_ok=True)
            save_actor(actor, validated_actor_path(self.run_dir, episode))  # type: ignore[arg-type]
        row = {"episode": episode, "env_steps": env_steps, "phase": phase, "score": score,
               "depth_mae_m": errs.depth_mae_m, "attitude_mae_rad": errs.attitude_mae_rad,
               "thrust_abs_n": errs.thrust_abs_n, "pid_depth_mae_m": self.pid.depth_mae_m,
               "pid_attitude_mae_rad": self.pid.attitude_mae_rad, "pid_thrust_abs_n": self.pid.thrust_abs_n,
               "best": int(best)}
        with self.path.open("a", newline="", encoding="utf-8") as fh:
            csv.writer(fh).writerow([_cell(row[c]) for c in VALIDATION_COLUMNS])
        return best


def _cell(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def write_validation(path: Path, rows: list[dict[str, str]]) -> None:
    """(Re)write ``validation.csv`` with ``rows`` (atomically)."""
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(VALIDATION_COLUMNS)
        for r in rows:
            w.writerow([r[c] for c in VALIDATION_COLUMNS])
    tmp.replace(path)


def read_validation(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``validation.csv`` (as strings), checking its header."""
    with Path(path).open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if tuple(reader.fieldnames or ()) != VALIDATION_COLUMNS:
            raise ValueError(f"{path}: not a validation.csv (columns {reader.fieldnames}, "
                             f"expected {list(VALIDATION_COLUMNS)})")
        return list(reader)


def episodes_to_beat_pid(run_dir: str | Path, expert_phases: frozenset[str] = frozenset({"imitation"}),
                         ) -> int | None:
    """RL episodes of a run (counted from its first episode outside ``expert_phases``) until the
    validation score first drops below the PID's (1): the episode count of that validation,
    minus the expert episodes before it. None when it never does or the run has no validation."""
    from uuvrl.learning.run_folder import PROGRESS_FILE, read_progress

    run_dir = Path(run_dir)
    if not (run_dir / VALIDATION_FILE).exists():
        return None
    progress = read_progress(run_dir / PROGRESS_FILE)
    rl = [int(e) for e, ph in zip(progress["episode"], progress["phase"]) if str(ph) not in expert_phases]
    if not rl:
        return None
    expert_before = min(rl) - 1
    for r in read_validation(run_dir / VALIDATION_FILE):
        if int(r["episode"]) > expert_before and float(r["score"]) < 1.0:
            return int(r["episode"]) - expert_before
    return None


def burn_in_episodes(cfg: Config, progress: Mapping[str, Any],
                     expert_phases: frozenset[str] = frozenset({"imitation", "warmup"})) -> int:
    """The RL episodes of a run (its ``progress.csv`` columns) that end within the actor burn-in
    (``algo.warmup_steps + algo.actor_burn_in_steps`` env steps): their actor is still the
    untrained one (for a residual learner, the PID plus exploration noise). 0 without burn-in."""
    if cfg.algo.actor_burn_in_steps <= 0:
        return 0
    limit = cfg.algo.warmup_steps + cfg.algo.actor_burn_in_steps
    return sum(1 for ph, steps in zip(progress["phase"], progress["env_steps"])
               if str(ph) not in expert_phases and int(steps) <= limit)


def handover(run_dir: str | Path, first: int = 20,
             expert_phases: frozenset[str] = frozenset({"imitation", "warmup"}),
             skip: int | Literal["burn-in"] = 0) -> dict[str, float]:
    """Does learning start from the PID's level? The mean reward per step of a run's first
    ``first`` RL episodes (progress.csv) beside the paper PID's on the very same episodes (the
    run's reset seeds, so the same starts, targets and drawn worlds), and their ratio
    ``learner / pid`` (rewards are negative: 1.1 is 10 % worse than the PID). ``skip``: start
    after that many RL episodes, or with ``"burn-in"`` after those of the actor burn-in
    (:func:`burn_in_episodes`), so the window holds the first episodes whose actor acts; the
    result's ``skipped`` says how many."""
    from uuvrl.controllers.base import batch_info
    from uuvrl.learning.episodes import episode_seed, make_env, make_expert
    from uuvrl.learning.run_folder import PROGRESS_FILE, read_progress, read_run_config

    if first < 1 or (skip != "burn-in" and (isinstance(skip, str) or skip < 0)):
        raise ValueError(f"handover: first must be >= 1 and skip >= 0 or 'burn-in', got first={first}, "
                         f"skip={skip!r}")
    run_dir = Path(run_dir)
    cfg = read_run_config(run_dir)
    progress = read_progress(run_dir / PROGRESS_FILE)
    n_skip = burn_in_episodes(cfg, progress, expert_phases) if skip == "burn-in" else int(skip)
    rl = [(int(e), float(r)) for e, ph, r in zip(progress["episode"], progress["phase"],
                                                progress["mean_step_reward"])
          if str(ph) not in expert_phases][n_skip:n_skip + first]
    if not rl:
        raise ValueError(f"{run_dir}: no RL episodes in {PROGRESS_FILE}")
    env = make_env(cfg)
    pid = make_expert(env, "paper")
    pid_means = []
    for episode, _ in rl:
        obs, info = env.reset(seed=episode_seed(cfg.train.seed, episode - 1))
        pid.reset(1)
        total, steps, done = 0.0, 0, False
        while not done:
            obs, r, term, trunc, info = env.step(pid.act(np.asarray(obs)[None], batch_info(info))[0])
            total, steps, done = total + float(r), steps + 1, term or trunc
        pid_means.append(total / steps)
    learner, pid_level = float(np.mean([r for _, r in rl])), float(np.mean(pid_means))
    return {"episodes": len(rl), "skipped": n_skip, "learner_step_reward": learner,
            "pid_step_reward": pid_level, "ratio": learner / pid_level if pid_level else math.nan}


__all__ = ["BEST_DIR", "LAST_DIR", "VALIDATED_DIR", "VALIDATION_COLUMNS", "VALIDATION_DOMAIN",
           "VALIDATION_FILE", "Validator", "best_actor_path", "burn_in_episodes", "episodes_to_beat_pid",
           "handover", "read_validation",
           "validated_actor_path", "validation_env_options"]
