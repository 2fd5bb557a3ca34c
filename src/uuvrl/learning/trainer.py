"""The training loop behind ``uuvrl train``: envs + expert + learner -> run folders.

One loop for one seed and for several: ``train.n_seeds`` seeds (``train.seed``,
``train.seed + 1``, ...) are lanes stepped together, each with its own env, expert and replay
buffer, its run folder (:mod:`uuvrl.learning.run_folder`) and its episodes. The learner comes
from the registry by ``algo.name`` (:mod:`uuvrl.learning.registry`): several seeds run as
:class:`~uuvrl.learning.protocol.LearnerLanes` of separate learners, or as the learner family's
stacked seed batch where it registers one (the TD3 family's fast path, :mod:`.seeds`).

Per env step: each lane's phase (:meth:`SeedLanes.acting_phases`), the expert's action in an
expert phase and the learner's otherwise, the env steps, the transition goes to the lane's
replay buffer, then the learner's ``learn_step``. When a lane's episode ends its statistics
become a row of its ``progress.csv``; the next episode begins at the next step.

Determinism: every episode's env reset is seeded from (seed, episode index), and every other
random stream is seeded from the seed and checkpointed, so an interrupted single-seed run
resumed from its checkpoint writes the same numbers as a straight run (``tests/test_train.py``).

A run of several seeds checkpoints each time the seed with the fewest episodes passes a multiple
of ``train.checkpoint_every``: every seed's learner and buffer, episode counters, best
validated actor and (for a seed already done) final actor. The episodes then in progress are not
in it: resumed, such a seed plays that episode again from its start (the same env reset; its
steps before the checkpoint stay in the buffer). So a resumed batch equals a straight one where
every seed was between episodes at its checkpoint (fixed-length episodes), and is otherwise
a batch that replayed a partial episode per seed: the same kind of run, other numbers.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import random
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch

import uuvrl  # noqa: F401  (registers the env ids)
from uuvrl.controllers.base import Controller, batch_info
from uuvrl.learning import checkpoint as ckpt
from uuvrl.learning import registry
from uuvrl.learning.config import Config, config_to_dict, migrate_legacy_keys
from uuvrl.learning.episodes import episode_seed, make_env, make_expert, make_learner_env
from uuvrl.learning.export import (
    export_onnx,
    load_actor,
    onnx_checksums,
    policy_metadata,
    save_actor,
    write_policy_json,
)
from uuvrl.learning.process import set_process_threads
from uuvrl.learning.protocol import Learner, LearnerLanes, SeedLanes
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.run_folder import (
    CHECKPOINT_FILE,
    CONFIG_FILE,
    PROGRESS_COLUMNS,
    PROGRESS_FILE,
    TENSORBOARD_DIR,
    ProgressRow,
    append_progress,
    kept_progress,
    read_run_config,
    seed_dir,
    start_progress,
    write_progress_rows,
    write_run_config,
)
from uuvrl.learning.validation import LAST_DIR, Validator, best_actor_path
from uuvrl.simulator import SimulationError

__all__ = ["CHECKPOINT_FILE", "EpisodeEnd", "ProgressRow", "Trainer", "episode_seed", "evaluate_actor",
           "export_run", "make_env", "make_expert", "make_lanes", "make_learner_env",
           "read_run_config"]

RESUMABLE_KEYS = (
    "train.episodes", "train.checkpoint_every", "train.progress_bar", "train.tensorboard",
    "train.torch_threads", "train.sim_threads",
    *(f"speed.{f.name}" for f in dataclasses.fields(Config().speed)),
)
"""Config keys a resumed run may change (everything else must match the checkpoint)."""


def make_lanes(obs_dim: int, act_dim: int, cfg: Config, seeds: Sequence[int]) -> SeedLanes:
    """The learner of ``algo.name`` for ``seeds``: the family's stacked seed batch where it has
    one (and offers it for this config), else one learner and replay buffer per seed."""
    stacked = registry.seed_batch(cfg.algo.name) if len(seeds) > 1 else None
    lanes = stacked(obs_dim, act_dim, cfg, seeds) if stacked is not None else None
    if lanes is not None:
        return lanes
    spec = registry.get(cfg.algo.name)
    learners = [spec.make(obs_dim, act_dim, cfg, s) for s in seeds]
    replays = [ReplayBuffer(cfg.algo.buffer_size, obs_dim, act_dim, s + 2) for s in seeds]
    return LearnerLanes(learners, replays)


def export_run(actor: torch.nn.Module, env: gymnasium.Env, cfg: Config, run_dir: Path, episodes: int,
               env_steps: int) -> None:
    """Write actor.safetensors, actor.onnx (thrust in N) and policy.json into ``run_dir`` (with
    the learner's ``LearnerSpec.policy_fields`` for ``env``, the env it acted in)."""
    u: Any = env.unwrapped
    actuated = np.asarray(u.actuated_thrusters)
    thrust_limit_n = np.asarray(u.vehicle.thrust_limit_n, dtype=np.float64)[actuated]
    save_actor(actor, run_dir / "actor.safetensors")  # type: ignore[arg-type]
    onnx_sha256 = export_onnx(actor, thrust_limit_n, run_dir / "actor.onnx")  # type: ignore[arg-type]
    engine = u.engine
    fields = registry.get(cfg.algo.name).policy_fields
    meta = policy_metadata(
        observation_names=getattr(env, "actor_observation_names", engine.observation_names),
        thruster_names=[u.vehicle.thruster_names[i] for i in actuated],
        thrust_limit_n=thrust_limit_n, dt=u.dt, task=u.task.name,
        env_id=cfg.env.env_id, env_options=cfg.env.make_kwargs(),
        algorithm=cfg.algo.name,
        extra={"observation_set": engine.observation, "vehicle": u.vehicle.name,
               "actuated_thrusters": [int(i) + 1 for i in actuated],
               "episodes": episodes, "env_steps": env_steps, "seed": cfg.train.seed,
               **onnx_checksums("actor.onnx", onnx_sha256),
               **(fields(env, cfg) if fields is not None else {})},
    )
    write_policy_json(meta, run_dir / "policy.json")


def _diff_keys(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """The keys where checkpoint config ``a`` and config ``b`` differ, but the resumable ones and
    a key ``a`` lacks (added to uuvrl since it was written) where ``b`` holds its default."""
    defaults = config_to_dict(Config())
    out = []
    for section in a.keys() | b.keys():
        sa, sb = a.get(section, {}), b.get(section, {})
        for key in sa.keys() | sb.keys():
            dotted = f"{section}.{key}"
            if key not in sa and key in sb and sb[key] == defaults.get(section, {}).get(key, object()):
                continue
            if dotted not in RESUMABLE_KEYS and sa.get(key) != sb.get(key):
                out.append(f"{dotted} (checkpoint {sa.get(key)!r}, now {sb.get(key)!r})")
    return sorted(out)


@dataclass
class Lane:
    """One seed's side of the loop: its env, expert, folder and episode in progress."""

    seed: int
    cfg: Config
    """The config of this seed's own run (``train.seed`` = seed, ``n_seeds`` 1)."""
    env: gymnasium.Env
    expert: Controller | None
    run_dir: Path
    episodes: int = 0
    """Episodes completed (played on past ``train.episodes`` in a lockstep batch, unrecorded)."""
    env_steps: int = 0
    """Env steps of the recorded episodes."""
    phase: str = ""
    obs: Any = None
    obs_t: torch.Tensor | None = None
    """The observation as the tensor the learner acts on next (None in an expert phase)."""
    info: Any = None
    ret: float = 0.0
    steps: int = 0
    in_episode: bool = False
    final_actor: torch.nn.Module | None = None
    """The actor when the lane recorded its last episode."""
    writer: Any = None
    validator: Validator | None = None


@dataclass(frozen=True)
class EpisodeEnd:
    """An episode that ended in :meth:`Trainer.run_episode`."""

    lane: int
    phase: str
    episode_return: float
    steps: int


class Trainer:
    """Runs ``cfg`` into ``run_dir`` (see the module docstring)."""

    def __init__(self, cfg: Config, run_dir: str | Path, resume: bool = False) -> None:
        self.cfg = cfg
        self.run_dir = Path(run_dir)
        self.resume = resume
        n = cfg.train.n_seeds
        self.checkpoint_path = self.run_dir / CHECKPOINT_FILE
        seeds = [cfg.train.seed + k for k in range(n)]
        dirs = [self.run_dir] if n == 1 else [seed_dir(self.run_dir, s) for s in seeds]
        for d in dirs:
            if not resume and ((d / CHECKPOINT_FILE).exists() or (d / PROGRESS_FILE).exists()):
                raise ValueError(
                    f"run folder {d} already holds a run; pass --resume to continue it "
                    "or --out to choose another folder"
                )
        self.spec = registry.get(cfg.algo.name)
        set_process_threads(cfg)
        seed = cfg.train.seed
        random.seed(seed)
        np.random.seed(seed % 2**32)  # noqa: NPY002 (legacy global stream, for third-party code)
        torch.manual_seed(seed)
        self.lanes_state: list[Lane] = []
        for s, d in zip(seeds, dirs):
            own = cfg if n == 1 else dataclasses.replace(
                cfg, train=dataclasses.replace(cfg.train, seed=s, n_seeds=1))
            env = make_learner_env(own)
            expert = make_expert(env, cfg.train.expert) if self.spec.expert_phases else None
            validator = Validator(own, d) if cfg.train.validate_every else None
            self.lanes_state.append(Lane(s, own, env, expert, d, validator=validator))
        env0 = self.lanes_state[0].env
        self.obs_dim = int(np.prod(env0.observation_space.shape or (1,)))
        self.act_dim = int(np.prod(env0.action_space.shape or (1,)))
        self.lanes: SeedLanes = make_lanes(self.obs_dim, self.act_dim, cfg, seeds)
        self.wall_offset_s = 0.0
        """Wall time of the run before this process (resumed runs)."""
        self._kept_rows: dict[int, list[list[str]]] = {}
        """A resumed run's progress rows per seed up to its checkpoint (written back when it goes on)."""
        self._kept_best: dict[int, tuple[dict[str, torch.Tensor], dict[str, str]]] = {}
        """A resumed batch's best validated actor per seed as of its checkpoint (written back too)."""
        self._checkpoint_level = 0
        """A batch's last checkpoint, in multiples of ``train.checkpoint_every`` episodes."""
        self._files_written = False
        """Whether :meth:`_write_run_files` has run (a resumed run writes nothing before)."""
        self._t0 = time.perf_counter()
        if resume:
            self._load_checkpoint()

    # ---- one seed's view (single-seed runs, checkpoints, tests and benchmarks) --------------
    @property
    def agent(self) -> Learner:
        """The learner of a single-seed run."""
        if not isinstance(self.lanes, LearnerLanes) or self.lanes.n_seeds != 1:
            raise AttributeError("Trainer.agent is the learner of a single-seed run")
        return self.lanes.learners[0]

    @property
    def replay(self) -> ReplayBuffer:
        return self.lanes.replay(0)

    @property
    def env(self) -> gymnasium.Env:
        return self.lanes_state[0].env

    @property
    def expert(self) -> Controller | None:
        return self.lanes_state[0].expert

    @property
    def episode(self) -> int:
        """Episodes completed (the first seed's)."""
        return self.lanes_state[0].episodes

    @episode.setter
    def episode(self, value: int) -> None:
        self.lanes_state[0].episodes = value

    @property
    def env_steps(self) -> int:
        return self.lanes_state[0].env_steps

    # ---- checkpoints -------------------------------------------------------------------
    def _load_checkpoint(self) -> None:
        """Restore the checkpoint and read the progress rows to keep; nothing is written here
        (the run folder changes only once :meth:`run` records an episode or exports)."""
        path = self.checkpoint_path
        tensors, meta = ckpt.load(path)
        saved = meta.get("config", {})
        if not isinstance(saved, dict):
            raise ckpt.CheckpointError(f"{path}: its config record is not a mapping")
        diff = _diff_keys(migrate_legacy_keys(saved), config_to_dict(self.cfg))
        if diff:
            raise ckpt.CheckpointError(f"{path} was written by a different config: " + "; ".join(diff))
        if self.lanes.n_seeds > 1:
            self._load_batch_checkpoint(tensors, meta)
            return
        try:
            episodes, env_steps = int(meta["episode"]), int(meta["env_steps"])
            wall_s = float(meta["wall_s"])
            ckpt.restore(self.agent, self.replay, tensors, meta)
        except (KeyError, TypeError, ValueError) as err:
            raise ckpt.CheckpointError(f"{path}: {err}") from None
        lane = self.lanes_state[0]
        self._kept_rows = {0: kept_progress(lane.run_dir / PROGRESS_FILE, episodes)}
        if lane.validator is not None:
            lane.validator.resume_from(episodes)
        lane.episodes, lane.env_steps = episodes, env_steps
        self.wall_offset_s = wall_s

    def _load_batch_checkpoint(self, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
        """:meth:`_load_checkpoint` of a run of several seeds (see the module docstring)."""
        path = self.checkpoint_path
        try:
            lanes = meta["lanes"]
            seeds = [int(x["seed"]) for x in lanes]
            if seeds != [lane.seed for lane in self.lanes_state]:
                raise ValueError(f"it holds seeds {seeds}, this run {[x.seed for x in self.lanes_state]}")
            self.lanes.load_state(tensors, meta["lanes_state"])
            ckpt.load_rng(tensors, meta["rng"])
            for s, (lane, rec) in enumerate(zip(self.lanes_state, lanes)):
                lane.episodes, lane.env_steps = int(rec["episodes"]), int(rec["env_steps"])
                if rec["final"]:
                    final = copy.deepcopy(self.lanes.actor_of(s))
                    final.load_state_dict(_prefixed(tensors, f"final.{s}."))
                    lane.final_actor = final
                if rec["best"] is not None:
                    self._kept_best[s] = (_prefixed(tensors, f"best.{s}."), dict(rec["best"]))
            wall_s = float(meta["wall_s"])
        except (KeyError, TypeError, ValueError, RuntimeError, IndexError) as err:
            raise ckpt.CheckpointError(f"{path} does not fit this run: {type(err).__name__}: {err}") from None
        for s, lane in enumerate(self.lanes_state):
            self._kept_rows[s] = kept_progress(lane.run_dir / PROGRESS_FILE, lane.episodes)
            if lane.validator is not None:
                lane.validator.resume_from(lane.episodes)
        self._checkpoint_level = self._batch_level()
        self.wall_offset_s = wall_s

    def save_checkpoint(self, wall_s: float) -> None:
        """Write ``checkpoint.safetensors`` (atomically: a kill leaves the previous one whole)."""
        if self.lanes.n_seeds > 1:
            self._save_batch_checkpoint(wall_s)
            return
        tensors, meta = ckpt.capture(
            self.agent, self.replay,
            {"config": config_to_dict(self.cfg), "episode": self.episode,
             "env_steps": self.env_steps, "wall_s": wall_s},
        )
        ckpt.save(self.checkpoint_path, tensors, meta)

    def _save_batch_checkpoint(self, wall_s: float) -> None:
        tensors, lanes_meta = self.lanes.state()
        rng_t, rng_m = ckpt.rng_parts()
        tensors.update(rng_t)
        records = []
        for s, lane in enumerate(self.lanes_state):
            if lane.final_actor is not None:
                tensors.update({f"final.{s}.{k}": v.detach().clone().contiguous()
                                for k, v in lane.final_actor.state_dict().items()})
            best_meta = None
            best = best_actor_path(lane.run_dir)
            if lane.validator is not None and best.exists():
                best_t, best_meta = ckpt.read_safetensors(best, ckpt.CheckpointError, "actor file")
                tensors.update({f"best.{s}.{k}": v for k, v in best_t.items()})
            # a seed done and playing on in lockstep counts train.episodes (what its rows hold)
            episodes = min(lane.episodes, self.cfg.train.episodes)
            records.append({"seed": lane.seed, "episodes": episodes, "env_steps": lane.env_steps,
                            "final": lane.final_actor is not None, "best": best_meta})
        meta = {"format": ckpt.CHECKPOINT_FORMAT, "config": config_to_dict(self.cfg),
                "lanes_state": lanes_meta, "rng": rng_m, "lanes": records, "wall_s": wall_s}
        ckpt.save(self.checkpoint_path, tensors, meta)

    def _batch_level(self) -> int:
        every = self.cfg.train.checkpoint_every
        return min(lane.episodes for lane in self.lanes_state) // every if every else 0

    def _checkpoint_batch(self) -> None:
        """A batch's checkpoint once the seed with the fewest episodes passes the next multiple
        of ``train.checkpoint_every`` (the end's is :meth:`run`'s)."""
        level = self._batch_level()
        fewest = min(x.episodes for x in self.lanes_state)
        if level > self._checkpoint_level and fewest < self.cfg.train.episodes:
            self._checkpoint_level = level
            self.save_checkpoint(self.wall_offset_s + time.perf_counter() - self._t0)

    # ---- stepping ------------------------------------------------------------------------
    def _begin(self, s: int) -> None:
        lane = self.lanes_state[s]
        lane.phase = self.lanes.begin_episode(s)
        lane.obs, lane.info = lane.env.reset(seed=episode_seed(lane.seed, lane.episodes))
        lane.ret, lane.steps, lane.in_episode = 0.0, 0, True
        expert_acts = lane.phase in self.spec.expert_phases
        if expert_acts:
            assert lane.expert is not None
            lane.expert.reset(1)
        # the tensor the learner acts on; handed to the update before (its graph may compute
        # the action). An expert phase acts on numpy and has no update: no tensor there.
        lane.obs_t = None if expert_acts else torch.from_numpy(np.asarray(lane.obs, np.float32))[None]

    def _active(self) -> list[int]:
        """Lanes that step: all of a lockstep batch, else those with episodes left to record."""
        return [s for s, lane in enumerate(self.lanes_state)
                if self.lanes.lockstep or lane.episodes < self.cfg.train.episodes]

    def _step(self, active: Sequence[int]) -> list[EpisodeEnd]:
        """One env step of every lane in ``active``; returns the episodes that ended."""
        lanes, states = self.lanes, self.lanes_state
        phases = lanes.acting_phases()
        experts = self.spec.expert_phases
        learning = [s for s in active if phases[s] not in experts]
        actions: dict[int, Any] = {}
        if learning:
            single = states[learning[0]].obs_t if len(learning) == 1 else None
            if single is not None:
                obs_t = single
            else:
                obs_t = torch.from_numpy(np.stack([np.asarray(states[s].obs, np.float32) for s in learning]))
            acts = lanes.act(obs_t, learning).numpy()
            actions = {s: acts[k] for k, s in enumerate(learning)}
        ended: list[EpisodeEnd] = []
        next_obs: list[torch.Tensor | None] = []
        for s in active:
            lane = states[s]
            if s in actions:
                action = actions[s]
            else:
                assert lane.expert is not None
                action = lane.expert.act(lane.obs[None], batch_info(lane.info))[0]
            nxt, reward, terminated, truncated, lane.info = lane.env.step(action)
            lanes.replay(s).add(lane.obs, action, float(reward), nxt, bool(terminated))
            done = terminated or truncated
            if lane.obs_t is not None:
                lane.obs_t = torch.from_numpy(np.asarray(nxt, np.float32))[None]
            next_obs.append(None if done else lane.obs_t)
            lane.ret += float(reward)
            lane.steps += 1
            lane.obs = nxt
            if done:
                lane.in_episode = False
                ended.append(EpisodeEnd(s, lane.phase, lane.ret, lane.steps))
        lanes.learn_step(active, next_obs)
        return ended

    def run_episode(self) -> list[EpisodeEnd]:
        """Step every active lane until at least one episode ends; returns the episodes that
        ended (a single-seed run: exactly one). Their statistics are :meth:`SeedLanes.end_episode`'s
        to collect (:meth:`run` does)."""
        active = self._active()
        if not active:
            raise RuntimeError(f"every seed has played its train.episodes = {self.cfg.train.episodes}")
        for s in active:
            if not self.lanes_state[s].in_episode:
                self._begin(s)
        while True:
            try:
                ended = self._step(active)
            except SimulationError as err:  # name the run, seed, episode and the config behind it
                lanes = [self.lanes_state[s] for s in active]
                where = ", ".join(f"seed {x.seed} episode {x.episodes + 1} step {x.steps}" for x in lanes)
                raise SimulationError(f"training {self.cfg.algo.name} on {self.cfg.env.env_id} "
                                      f"({self.run_dir}; {where}): {err}") from None
            if ended:
                return ended

    # ---- the run --------------------------------------------------------------------------
    def _record(self, end: EpisodeEnd, bar: Any) -> ProgressRow | None:
        """Close lane ``end.lane``'s episode: its statistics, and (while it has episodes left to
        record) a progress row, TensorBoard scalars, the bar, checkpoint and final actor."""
        cfg, lane = self.cfg, self.lanes_state[end.lane]
        stats = self.lanes.end_episode(end.lane)
        recording = lane.episodes < cfg.train.episodes
        lane.episodes += 1
        if not recording:
            return None
        lane.env_steps += end.steps
        wall = self.wall_offset_s + time.perf_counter() - self._t0
        row = ProgressRow(lane.episodes, lane.env_steps, end.phase, end.episode_return / end.steps,
                          end.episode_return, stats["bc_loss"], stats["critic_loss"],
                          stats["actor_loss"], stats["mean_q"], wall)
        self._write_run_files(writers=True)
        append_progress(lane.run_dir / PROGRESS_FILE, row)
        if lane.writer is not None:
            for k in PROGRESS_COLUMNS[3:9]:
                v = getattr(row, k)
                if not math.isnan(v):
                    lane.writer.add_scalar(f"train/{k}", v, row.episode)
        if bar is not None:
            loss = row.bc_loss if end.phase in self.spec.expert_phases else row.critic_loss
            bar.set_postfix(phase=end.phase, R=f"{row.mean_step_reward:.3g}", loss=f"{loss:.3g}")
            bar.update(1)
        if lane.validator is not None and (lane.episodes % cfg.train.validate_every == 0
                                           or lane.episodes == cfg.train.episodes):
            self._validate(lane, end)
        every = cfg.train.checkpoint_every
        if self.lanes.n_seeds == 1 and (
                (every and lane.episodes % every == 0) or lane.episodes == cfg.train.episodes):
            self.save_checkpoint(wall)
        if lane.episodes == cfg.train.episodes:
            lane.final_actor = self.lanes.actor_of(end.lane)
        return row

    def _validate(self, lane: Lane, end: EpisodeEnd) -> None:
        """Score lane ``end.lane``'s actor on its validation episodes (TensorBoard: validation/*)."""
        assert lane.validator is not None
        actor = self.lanes.actor_of(end.lane)
        training = actor.training
        try:
            lane.validator(actor, lane.episodes, lane.env_steps, end.phase)
        finally:
            actor.train(training)
        if lane.writer is not None:
            lane.writer.add_scalar("validation/score", lane.validator.last_score, lane.episodes)

    def run(self) -> list[ProgressRow]:
        """Train every seed to ``train.episodes``; returns the rows written by this call (with
        several seeds: in the order their episodes ended)."""
        cfg = self.cfg
        if not self.resume:
            self._write_run_files(writers=True)
            for s, lane in enumerate(self.lanes_state):  # the untrained actor is a candidate too
                if lane.validator is not None and lane.episodes == 0:
                    self._validate(lane, EpisodeEnd(s, "init", 0.0, 0))
        bar = self._progress_bar()
        self._t0 = time.perf_counter()
        rows: list[ProgressRow] = []
        try:
            while self._active() and any(lane.episodes < cfg.train.episodes for lane in self.lanes_state):
                for end in self.run_episode():
                    row = self._record(end, bar)
                    if row is not None:
                        rows.append(row)
                if self.lanes.n_seeds > 1:  # after every episode that ended on this step is recorded
                    self._checkpoint_batch()
            if self.lanes.n_seeds > 1 and rows:  # as a single-seed run's last: --resume trains on
                self.save_checkpoint(self.wall_offset_s + time.perf_counter() - self._t0)
        finally:
            if bar is not None:
                bar.close()
            for lane in self.lanes_state:
                if lane.writer is not None:
                    lane.writer.close()
        self.export()
        return rows

    def _write_run_files(self, writers: bool) -> None:
        """``config.yaml`` of the run (and of each seed) and ``progress.csv``: a header for a new
        run, the rows up to the checkpoint for a resumed one; each written atomically, once, and
        with ``writers`` the TensorBoard writers opened (closed by :meth:`run`). A resumed run
        calls this when its first episode ends (or it exports), so a resume that fails before
        leaves the run folder as it was."""
        if self._files_written:
            return
        self.run_dir.mkdir(parents=True, exist_ok=True)
        write_run_config(self.cfg, self.run_dir / CONFIG_FILE)
        for s, lane in enumerate(self.lanes_state):
            lane.run_dir.mkdir(parents=True, exist_ok=True)
            if lane.run_dir != self.run_dir:
                write_run_config(lane.cfg, lane.run_dir / CONFIG_FILE)
            path = lane.run_dir / PROGRESS_FILE
            if self.resume:
                write_progress_rows(path, self._kept_rows[s])
                if s in self._kept_best:
                    best_actor_path(lane.run_dir).parent.mkdir(exist_ok=True)
                    ckpt.write_safetensors(best_actor_path(lane.run_dir), *self._kept_best[s])
            else:
                start_progress(path)
            if lane.validator is not None:
                lane.validator.start()
            if writers:
                lane.writer = self._tensorboard(lane)
        self._files_written = True

    def _tensorboard(self, lane: Lane) -> Any:
        if not self.cfg.train.tensorboard:
            return None
        from torch.utils.tensorboard import SummaryWriter

        return SummaryWriter(str(lane.run_dir / TENSORBOARD_DIR),
                             purge_step=lane.episodes + 1 if self.resume else None)

    def _progress_bar(self) -> Any:
        if not self.cfg.train.progress_bar:
            return None
        from tqdm import tqdm

        n = self.lanes.n_seeds
        seeds = f" x {n} seeds" if n > 1 else ""
        return tqdm(total=self.cfg.train.episodes * n, initial=sum(x.episodes for x in self.lanes_state),
                    unit="ep", desc=f"{self.cfg.algo.name} {self.cfg.env.task}{seeds}", dynamic_ncols=True)

    # ---- export ----------------------------------------------------------------------------
    def export(self) -> None:
        """Write each seed's actor.safetensors, actor.onnx and policy.json into its run folder."""
        self._write_run_files(writers=False)
        for s, lane in enumerate(self.lanes_state):
            actor = lane.final_actor if lane.final_actor is not None else self.lanes.actor_of(s)
            best = best_actor_path(lane.run_dir)
            if lane.validator is not None and best.exists():
                (lane.run_dir / LAST_DIR).mkdir(exist_ok=True)
                export_run(actor, lane.env, lane.cfg, lane.run_dir / LAST_DIR, lane.episodes, lane.env_steps)
                actor = load_actor(best)
            export_run(actor, lane.env, lane.cfg, lane.run_dir, lane.episodes, lane.env_steps)


def _prefixed(tensors: dict[str, torch.Tensor], prefix: str) -> dict[str, torch.Tensor]:
    """The tensors named ``prefix...``, without the prefix."""
    return {k[len(prefix):]: v for k, v in tensors.items() if k.startswith(prefix)}


def evaluate_actor(actor: torch.nn.Module, cfg: Config, episodes: int = 1, seed: int = 10_000,
                   **env_overrides: Any) -> float:
    """Mean undiscounted return of the deterministic actor over ``episodes`` (env options of
    ``cfg`` with ``env_overrides``; the env the learner acts in, :func:`make_learner_env`)."""
    env = make_learner_env(cfg, **env_overrides)
    total = 0.0
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done = False
        while not done:
            with torch.no_grad():
                a = actor(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()
            obs, r, term, trunc, _ = env.step(a)
            total += float(r)
            done = term or trunc
    env.close()
    return total / episodes
