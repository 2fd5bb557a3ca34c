"""Typed training configuration: ``env``, ``algo`` and ``train`` sections loaded from YAML.

Every field has a default and a doc line (``field metadata["doc"]``). Loading rejects unknown
keys (listing the valid ones) and ill-typed values (naming the expected type); ``--set`` style
overrides use dotted keys (``algo.batch_size=100``, ``env.current=paper-task1``) whose values
are read as YAML scalars. Defaults are the paper's numbers (eq. 26, Table 1) and the gap
readings of PAPER_NOTES; see docs/learning.md for the reasons.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from uuvrl.io import FileFormatError, atomic_write_text, load_yaml
from uuvrl.tasks.ids import TASK_KEYS, task_spec

COMPILE_AUTO_UPDATES = 20_000
"""``speed.compile: null`` compiles when a run plans at least this many TD3 updates."""
TASKS = TASK_KEYS


def _f(default: Any, doc: str, lo: float | None = None, hi: float | None = None, *,
       lo_open: bool = False) -> Any:
    """A dataclass field with a default (copied if mutable), its doc line and, for numbers, its
    allowed range ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``; each entry of a list of numbers)."""
    meta: dict[str, Any] = {"doc": doc}
    if lo is not None or hi is not None:
        meta["range"] = (lo, hi, lo_open)
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: type(d)(d), metadata=meta)  # type: ignore[misc]
    return field(default=default, metadata=meta)


MAX_ENV_STEPS = 10**9
"""Most env steps a run may plan (``train.episodes * env.max_steps * train.n_seeds``)."""
MAX_REPLAY_TRANSITIONS = 5 * 10**7
"""Most replay transitions held at once (``algo.buffer_size * train.n_seeds``)."""


def range_text(spec: tuple[float | None, float | None, bool]) -> str:
    """``(0, 1]``, ``[1, 1000]``, ``>= 0`` for a field's range."""
    lo, hi, lo_open = spec
    if hi is None:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if lo is None:
        return f"<= {hi:g}"
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"


def check_fields(obj: Any, section: str) -> None:
    """Every number of a config section finite and within its field's range; raises ValueError
    naming ``section.key``, the value and the range."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        items = value if isinstance(value, tuple) else (value,)
        spec = f.metadata.get("range")
        for v in items:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            allowed = f"; allowed: {range_text(spec)}" if spec else ""
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"config key '{section}.{f.name}' = {v!r} is not a finite number"
                                 f"{allowed}")
            if spec is None:
                continue
            lo, hi, lo_open = spec
            if (lo is not None and (v <= lo if lo_open else v < lo)) or (hi is not None and v > hi):
                raise ValueError(f"config key '{section}.{f.name}' = {v!r} is out of range; "
                                 f"allowed: {range_text(spec)}")


@dataclass(frozen=True)
class EnvConfig:
    """Which environment the agent trains in (options passed to ``gymnasium.make``)."""

    task: str = _f("task1", "paper task: task1 depth+attitude, task2 depth tracking (uuvrl.tasks.ids)")
    id: str | None = _f(None, "Gymnasium id; null = the task's default env")
    scenario: str = _f("random", "env scenario for training (random initial/target states)")
    current: str | None = _f(None, "ocean current profile name (e.g. paper-task1); null = none")
    faults: tuple[str, ...] = _f((), "thruster faults as THRUSTER:EFFICIENCY[@ONSET_S] (e.g. 4:0.5)")
    observation: str | None = _f(None, "observation layout name; null = the env's default")
    dt: float | None = _f(None, "control period, s; null = the task's default (0.1 / 0.5)", 1e-4, 10)
    max_steps: int = _f(600, "steps per episode M (paper 600)", 1, 100_000)
    early_termination: bool | None = _f(
        None, "end episodes in the reward's terminal case; null = env default (on for random)"
    )
    task_params: dict[str, Any] = field(default_factory=dict, metadata={"doc": (
        "settings of the task's reward and reference (e.g. thrust_unit: normalised, weights; "
        "docs/envs.md); {} = the task's defaults")})
    domain: dict[str, Any] = field(default_factory=dict, metadata={"doc": (
        "per-episode draws of current, thruster fault, model mismatch and sim-to-real conditions "
        "(uuvrl.domain; e.g. current_probability: 0.5, model_spread: {mass: 0.2}, battery_volts: "
        "[13.5, 16.8]); {} = every episode the same")})
    model_scale: dict[str, Any] = field(default_factory=dict, metadata={"doc": (
        "fixed model mismatch: multipliers mass, added_mass, damping, buoyancy; {} = nominal")})
    runaway: tuple[float, float] | None = _f(
        None, "[depth_m, angle_rad]: truncate an episode once an error exceeds these; null = never")
    obs_noise_std: tuple[float, ...] = _f(
        (0.0,), "std of Gaussian noise on the observation: one number, or one per entry (docs/envs.md)",
        0, 100)

    def __post_init__(self) -> None:
        try:  # any spelling of the task (task1, 1, depth-attitude) is stored as its key
            object.__setattr__(self, "task", task_spec(self.task).key)
        except ValueError as err:
            raise ValueError(f"env.task: {err}") from None
        if self.task_params:
            from uuvrl.tasks import get_task  # the task checks names and values itself

            try:
                get_task(task_spec(self.task).name, self.task_params)
            except (TypeError, ValueError) as err:
                raise ValueError(f"env.task_params: {err}") from None
        if self.runaway is not None and not (
                len(self.runaway) == 2 and all(math.isfinite(v) and v > 0 for v in self.runaway)
                and self.runaway[1] <= math.pi):
            raise ValueError(
                f"env.runaway must be [depth_m > 0, angle_rad in (0, pi]], got {list(self.runaway)}")
        from uuvrl.domain import DomainRandomisation
        from uuvrl.vehicles.perturb import ModelScale

        checks = (("domain", DomainRandomisation.from_mapping), ("model_scale", ModelScale.from_mapping))
        for name, check in checks:
            try:
                check(getattr(self, name) or None)
            except (TypeError, ValueError) as err:
                raise ValueError(f"env.{name}: {err}") from None
        check_fields(self, "env")

    def make_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``gymnasium.make`` (nulls left to the env's defaults)."""
        kw: dict[str, Any] = {"scenario": self.scenario, "max_steps": self.max_steps}
        for name in ("current", "observation", "dt", "early_termination"):
            v = getattr(self, name)
            if v is not None:
                kw[name] = v
        if self.faults:
            kw["faults"] = list(self.faults)
        for name in ("task_params", "domain", "model_scale"):
            if getattr(self, name):
                kw[name] = dict(getattr(self, name))
        if self.runaway is not None:
            kw["runaway"] = list(self.runaway)
        if any(self.obs_noise_std):
            noise = list(self.obs_noise_std)
            kw["obs_noise_std"] = noise[0] if len(noise) == 1 else noise
        return kw

    @property
    def env_id(self) -> str:
        return self.id or task_spec(self.task).default_env_id


@dataclass(frozen=True)
class AlgoConfig:
    """Algorithm hyper-parameters (paper eq. 26 / Table 1 unless a doc line says otherwise)."""

    name: str = _f("il-td3", "learner: a name in uuvrl.learning.registry (il-td3, td3, ddpg, ...)")
    actor_hidden: tuple[int, ...] = _f((300, 200, 100), "actor MLP hidden sizes", 1, 4096)
    critic_hidden: tuple[int, ...] = _f((400, 300, 200), "critic MLP hidden sizes", 1, 4096)
    gamma: float = _f(0.99, "discount gamma", 0, 1, lo_open=True)
    tau: float = _f(0.005, "soft target update rate xi", 0, 1, lo_open=True)
    actor_lr: float = _f(1e-3, "actor Adam learning rate in RL, alpha", 0, 1, lo_open=True)
    critic_lr: float = _f(1e-3, "critic Adam learning rate, beta", 0, 1, lo_open=True)
    batch_size: int = _f(100, "RL mini-batch size N", 1, 100_000)
    buffer_size: int = _f(120_000, "replay capacity m_max (FIFO)", 1, 10**7)
    exploration_noise: float = _f(0.1, "std of Gaussian exploration noise sigma on actions in [-1, 1]",
                                   0, 10)
    policy_noise: float = _f(0.3, "std of target policy smoothing noise sigma~ (TD3)", 0, 10)
    noise_clip: float = _f(0.5, "clip c of the target smoothing noise", 0, 10)
    policy_delay: int = _f(2, "critic updates per actor + target update f (DDPG: 1)", 1, 1000)
    twin_critics: bool = _f(True, "clipped double-Q with two critics (DDPG: false)")
    target_smoothing: bool = _f(True, "target policy smoothing noise (DDPG: false)")
    updates_per_step: int = _f(4, "critic updates per env step (paper's 4; actor gets 4/f)", 1, 1000)
    m_min: int = _f(60_000, "IL-TD3: transitions gathered by the PID (with BC) before TD3 starts",
                    0, 10**7)
    critic_warmup_updates: int = _f(
        0, "IL-TD3: critic-only updates on the demonstrations when the RL phase starts, before the "
        "actor's first RL update (0 = the paper's Algorithm 1; docs/learning.md)", 0, 10**7
    )
    warmup_steps: int = _f(6_000, "TD3/DDPG: uniform-random action steps before learning", 0, 10**7)
    actor_burn_in_steps: int = _f(
        0, "TD3 family (td3, ddpg, residual-td3): env steps after the warm-up whose updates train "
        "the critics only, the actor fixed, so its first gradient comes from a critic that has "
        "learnt (0 = off; docs/learning.md)", 0, 10**7)
    lr_decay_updates: int = _f(
        0, "TD3 family: counted critic updates (after any warm-up and burn-in) over which actor_lr "
        "and critic_lr fall linearly to lr_final_fraction of their value, then stay (0 = constant)",
        0, 10**9)
    lr_final_fraction: float = _f(0.1, "TD3 family: the learning rates' share left after "
                                  "lr_decay_updates", 0, 1)
    actor_lr_warmup_updates: int = _f(
        0, "TD3 family: counted critic updates (after any warm-up and burn-in) over which actor_lr "
        "rises linearly from 0 to its value (times any decay), so the actor's first Adam steps, "
        "each about the learning rate per weight, do not take it far from where it starts while "
        "the critic learns the new policy's values (0 = off)", 0, 10**9)
    bc_batch_size: int = _f(64, "BC mini-batch size K", 1, 100_000)
    bc_iterations: int = _f(10, "BC gradient steps per episode (paper's T = 10)", 0, 100_000)
    bc_lr: float = _f(1e-3, "BC Adam learning rate lambda", 0, 1, lo_open=True)
    bc_l2_coef: float = _f(1e-4, "coefficient c of c*||theta||^2 in eq. 13 (paper literal 0.5)", 0, 1000)
    bc_alpha: float = _f(2.5, "td3-bc: weight lambda of the normalised Q term (Fujimoto & Gu 2021)", 0, 1000)
    bc_weight: float = _f(1.0, "td3-bc: weight of the BC term on the PID's demonstrations at the handover",
                          0, 1000)
    bc_anneal_episodes: int = _f(0, "td3-bc: RL episodes over which the BC weight falls to 0 (0 = kept)",
                                 0, 10**6)
    q_filter: bool = _f(False, "td3-bc: clone only where Q(s, a_pid) > Q(s, pi(s)) (Nair et al. 2018)")
    residual_scale: float = _f(
        0.3, "residual-td3: bound of the learned correction, action = clip(base + scale * actor, -1, 1) "
        "(action units; docs/learning.md)", 0, 2, lo_open=True
    )
    residual_gate: tuple[float, ...] | None = _f(
        None, "residual-td3: one scale >= 0 per observation entry (0: not read); the correction is "
        "multiplied by min(1, norm(obs_i / scale_i)), so it is 0 at the set-point and the base "
        "decides where the vehicle settles (null: no gate; docs/learning.md)", 0, 1e6
    )
    residual_base: str = _f(
        "pid", "residual-td3: the controller the actor corrects: pid (the paper's), pid-tuned, lqr or "
        "mpc, with options as NAME:KEY=VALUE,... (docs/baselines.md)"
    )
    residual_observe_base: bool = _f(
        False, "residual-td3: the actor (and critic) also read the base's action of the step, one "
        "entry per thruster after the observation, so they see what the base's hidden state (the "
        "PID's integral) makes it do (docs/learning.md)"
    )
    def __post_init__(self) -> None:
        from uuvrl.learning import registry  # the learners' own checks (e.g. DDPG's switches)

        for key in ("actor_hidden", "critic_hidden"):
            if len(getattr(self, key)) > 16:
                raise ValueError(f"config key 'algo.{key}' = {list(getattr(self, key))}: give at "
                                 "most 16 layer sizes")
        check_fields(self, "algo")

        # without torch the config still reads back (reports); training will say why it cannot
        with contextlib.suppress(registry.LearnerUnavailable):
            registry.get(self.name).validate(self)
        for key in ("batch_size", "buffer_size", "policy_delay", "updates_per_step", "bc_batch_size"):
            if getattr(self, key) < 1:
                raise ValueError(f"algo.{key} must be >= 1, got {getattr(self, key)}")
        if self.critic_warmup_updates < 0:
            raise ValueError(f"algo.critic_warmup_updates must be >= 0, got {self.critic_warmup_updates}")


@dataclass(frozen=True)
class SpeedConfig:
    """How fast the TD3 family trains on this machine: switches that change no result beyond
    float rounding (docs/speed.md). Each default is the setting measured faster here."""

    fused_adam: bool = _f(True, "use torch's fused Adam kernel (3x faster on CPU)")
    fast_update: bool = _f(
        True, "TD3 update with hand-written backward and in-place Adam (same maths; docs/speed.md)"
    )
    compile: bool | None = _f(
        None, "torch.compile the fast update's gradients (~30 s per process); null = auto: "
        f"when a run plans >= {COMPILE_AUTO_UPDATES} updates"
    )
    compile_cpp_wrapper: bool = _f(
        True, "with compile: inductor's C++ wrapper instead of its Python one (fewer Python "
        "calls per update; docs/speed.md)"
    )
    compile_whole_update: bool | None = _f(
        None, "each env step's updates as one function, Adam inside in torch ops: one graph "
        "when compiled (false: two gradient graphs, torch's fused Adam between); null = as compile"
    )
    act_in_update: bool = _f(
        True, "the one-graph update also computes the next env step's action (float32, the "
        "actor just updated, still in cache) instead of a separate forward pass (same actions)"
    )
    matmul_dtype: Literal["float32", "bfloat16", "auto"] = _f(
        "auto", "fast update's hidden products: auto = bf16 where the CPU has AMX/AVX512-BF16"
    )
    flush_denormal: bool = _f(True, "flush float32 denormals to zero (torch.set_flush_denormal)")
    keep_freed_memory: bool = _f(
        True, "glibc malloc keeps freed memory in the process (mmap threshold 32 MiB, no trim): "
        "no page faults for each update's fresh buffers; process-wide (docs/speed.md)"
    )


@dataclass(frozen=True)
class TrainConfig:
    """Run length, seeding, logging and checkpointing."""

    episodes: int = _f(400, "training episodes T (paper: 400 task 1, 200 task 2)", 1, 10**6)
    seed: int = _f(0, "seed of every random stream (python, numpy, torch, env, replay)", 0, 2**32 - 1)
    expert: str = _f("paper", "IL-TD3 expert: 'paper' (the paper's PID for the task) or a named "
                     "controller: pid, pid-tuned, lqr, mpc (options as NAME:KEY=VALUE,...)")
    checkpoint_every: int = _f(10, "episodes between checkpoints (0 = only at the end)", 0, 10**6)
    validate_every: int = _f(0, "episodes between validations of the actor against the PID; the best "
                                "is exported, the last kept in last/ (0 = off; uuvrl.learning.validation)",
                             0, 10**6)
    validation_episodes: int = _f(8, "validation episodes (random starts, targets, currents, faults, model)",
                                  1, 1000)
    validation_seed: int = _f(7_777, "seed of the validation episodes (never a training episode's)",
                              0, 2**63 - 1)
    validation_domain: dict[str, Any] = field(default_factory=dict, metadata={"doc": (
        "what validation episodes draw (uuvrl.domain); {} = VALIDATION_DOMAIN of uuvrl.learning.validation")})
    validation_far_start_probability: float = _f(
        0.0, "task 1: share of validation episodes started in the far region (a large descent or "
             "climb with large roll and pitch, the kind of the paper's test); 0 = the task's uniform "
             "draws", 0.0, 1.0)
    keep_validated_actors: bool = _f(
        False, "also keep every validated actor, as RUN_DIR/validated/episode-NNNN.safetensors "
               "(about 330 kB each; for comparing selection rules after training)")
    torch_threads: int = _f(1, "torch.set_num_threads for this process", 1, 1024)
    sim_threads: int = _f(
        1, "numba.set_num_threads for the simulator (idle OpenMP workers spin and slow torch)", 1, 1024
    )
    n_seeds: int = _f(
        1, "seeds train.seed.. trained in lockstep as one batch, into RUN_DIR/seed-N (docs/speed.md)",
        1, 1000
    )
    tensorboard: bool = _f(True, "write TensorBoard events to RUN_DIR/tb")
    progress_bar: bool = _f(True, "show a tqdm progress bar")

    def __post_init__(self) -> None:
        check_fields(self, "train")
        if self.episodes < 1:
            raise ValueError(f"train.episodes must be >= 1, got {self.episodes}")
        for key in ("torch_threads", "sim_threads", "n_seeds"):
            if getattr(self, key) < 1:
                raise ValueError(f"train.{key} must be >= 1, got {getattr(self, key)}")
        if self.validate_every < 0:
            raise ValueError(f"train.validate_every must be >= 0 (0 = off), got {self.validate_every}")
        if not 1 <= self.validation_episodes <= 1000:
            raise ValueError(
                f"train.validation_episodes must be in [1, 1000], got {self.validation_episodes}")
        if self.validation_domain:
            from uuvrl.domain import DomainRandomisation

            try:
                DomainRandomisation.from_mapping(self.validation_domain)
            except ValueError as err:
                raise ValueError(f"train.validation_domain: {err}") from None


@dataclass(frozen=True)
class Config:
    """A whole training run: env, algorithm and run settings."""

    env: EnvConfig = field(default_factory=EnvConfig, metadata={"doc": "environment"})
    algo: AlgoConfig = field(default_factory=AlgoConfig, metadata={"doc": "algorithm"})
    train: TrainConfig = field(default_factory=TrainConfig, metadata={"doc": "run"})
    speed: SpeedConfig = field(default_factory=SpeedConfig, metadata={"doc": "training speed"})

    def __post_init__(self) -> None:
        steps = self.train.episodes * self.env.max_steps * self.train.n_seeds
        if steps > MAX_ENV_STEPS:
            raise ValueError(
                f"train.episodes * env.max_steps * train.n_seeds = {steps} env steps; at most "
                f"{MAX_ENV_STEPS} (lower train.episodes or env.max_steps)")
        if self.train.validation_far_start_probability and self.env.task != "task1":
            raise ValueError("train.validation_far_start_probability is a task-1 setting (its far "
                             f"region is task 1's start draw); env.task is {self.env.task}: set it to 0")
        held = self.algo.buffer_size * self.train.n_seeds
        if held > MAX_REPLAY_TRANSITIONS:
            raise ValueError(
                f"algo.buffer_size * train.n_seeds = {held} replay transitions; at most "
                f"{MAX_REPLAY_TRANSITIONS} fit in memory")

    def planned_updates(self) -> int:
        """TD3 updates of a full-length run (upper bound: episodes of ``max_steps`` steps, the
        learner's own first steps without updates taken off)."""
        from uuvrl.learning import registry

        a = self.algo
        start = registry.get(a.name).steps_before_updates(a)
        steps = self.train.episodes * self.env.max_steps
        return max(steps - start, 0) * a.updates_per_step * self.train.n_seeds

    def resolved_speed(self) -> SpeedConfig:
        """``speed`` with ``compile: null`` decided by :data:`COMPILE_AUTO_UPDATES`."""
        if self.speed.compile is not None:
            return self.speed
        return dataclasses.replace(self.speed, compile=self.planned_updates() >= COMPILE_AUTO_UPDATES)


def algo_and_speed(**values: Any) -> tuple[AlgoConfig, SpeedConfig]:
    """An :class:`AlgoConfig` and a :class:`SpeedConfig` from keyword values of either (for
    building a learner in code: ``TD3(obs, act, *algo_and_speed(batch_size=50, compile=False))``
    needs the order ``cfg, seed, speed``, so pass them by name)."""
    speed_keys = {f.name for f in dataclasses.fields(SpeedConfig)}
    algo = AlgoConfig(**{k: v for k, v in values.items() if k not in speed_keys})
    return algo, SpeedConfig(**{k: v for k, v in values.items() if k in speed_keys})


SECTIONS: dict[str, type] = {"env": EnvConfig, "algo": AlgoConfig, "train": TrainConfig,
                             "speed": SpeedConfig}
LEGACY_KEYS: dict[str, str] = {
    **{f"algo.{k}": f"speed.{k}" for k in ("fused_adam", "fast_update", "compile",
                                           "compile_cpp_wrapper", "compile_whole_update",
                                           "act_in_update", "matmul_dtype")},
    "train.flush_denormal": "speed.flush_denormal",
    "train.keep_freed_memory": "speed.keep_freed_memory",
}
"""Keys that moved to the ``speed`` section: run folders and checkpoints written with the old
layout read back into the new one."""


def migrate_legacy_keys(data: dict[str, Any]) -> dict[str, Any]:
    """A copy of a nested config mapping with the keys of :data:`LEGACY_KEYS` moved to their
    new place (a key given in both places keeps the new one)."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for old, new in LEGACY_KEYS.items():
        sec, key = old.split(".")
        if isinstance(out.get(sec), dict) and key in out[sec]:
            value = out[sec].pop(key)
            nsec, nkey = new.split(".")
            target = out.setdefault(nsec, {})
            if isinstance(target, dict):
                target.setdefault(nkey, value)
    return out


# ---- validation ---------------------------------------------------------------------------
def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is tuple:
        return f"a list of {_type_name(typing.get_args(tp)[0])}"
    if origin is dict:
        return "a mapping of names to values"
    if tp is type(None):
        return "null"
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}.get(tp, str(tp))


def _plain_list_or_mapping(v: Any) -> bool:
    """A list of numbers or of strings, or a mapping of names to finite numbers (the nested
    values a mapping key such as ``env.domain`` may hold)."""
    def number(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)

    if isinstance(v, list):
        return all(number(x) for x in v) or all(isinstance(x, str) for x in v)
    return isinstance(v, dict) and all(isinstance(k, str) and number(x) for k, x in v.items())


def _coerce(value: Any, tp: Any, key: str) -> Any:
    """``value`` checked against the annotation ``tp``; raises ValueError naming ``key``."""
    origin = typing.get_origin(tp)
    hint = " (quote it in YAML)" if isinstance(value, (int, float)) and "string" in _type_name(tp) else ""
    bad = ValueError(f"config key {key!r}: expected {_type_name(tp)}, got {value!r}{hint}")
    if origin is Literal:
        if value in typing.get_args(tp):
            return value
        raise bad
    if origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(tp):
            try:
                return _coerce(value, arg, key)
            except ValueError:
                continue
        raise bad
    if origin is dict:
        if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
            raise bad
        for k, v in value.items():
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"config key {key!r}: {k} = {v!r} is not a finite number")
            if not isinstance(v, (bool, int, float, str)) and not _plain_list_or_mapping(v):
                raise ValueError(f"config key {key!r}: {k} = {v!r} must be a number, a string, "
                                 "a boolean, a list of numbers or of strings, or a mapping of "
                                 "names to numbers")
        return dict(value)
    if origin is tuple:
        one_number = isinstance(value, (int, float)) and not isinstance(value, bool) \
            and typing.get_args(tp)[-1] is Ellipsis  # one number for all entries
        if isinstance(value, str) or one_number:  # a single fault spec or name: a one-element list
            value = [value]
        if not isinstance(value, (list, tuple)):
            raise bad
        return tuple(_coerce(v, typing.get_args(tp)[0], key) for v in value)
    if tp is type(None):
        if value is None:
            return None
        raise bad
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise bad
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise bad
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            try:
                return float(value)
            except OverflowError:
                raise ValueError(f"config key {key!r}: {value} is too large for a number") from None
        raise bad
    if tp is str:
        if isinstance(value, str):
            return value
        raise bad
    raise bad


def _build_section(cls: type, values: dict[str, Any], section: str) -> Any:
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    kwargs = {}
    for key, value in values.items():
        if key not in names:
            raise ValueError(
                f"unknown config key '{section}.{key}'; valid keys in {section!r}: {', '.join(names)}"
            )
        kwargs[key] = _coerce(value, hints[key], f"{section}.{key}")
    return cls(**kwargs)


def config_from_dict(data: dict[str, Any] | None) -> Config:
    """A validated :class:`Config` from nested mappings (missing keys take defaults)."""
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ValueError(f"a config must be a mapping of sections {list(SECTIONS)}, got {data!r}")
    data = migrate_legacy_keys(data)
    sections = {}
    for name, values in data.items():
        if name not in SECTIONS:
            raise ValueError(f"unknown config section {name!r}; valid sections: {', '.join(SECTIONS)}")
        if values is None:
            values = {}
        if not isinstance(values, dict):
            raise ValueError(f"config section {name!r} must be a mapping, got {values!r}")
        sections[name] = _build_section(SECTIONS[name], values, name)
    return Config(**sections)


def config_to_dict(cfg: Config) -> dict[str, Any]:
    """Plain nested dict (lists for tuples) that :func:`config_from_dict` reads back equal."""
    out: dict[str, Any] = {}
    for name in SECTIONS:
        sec = getattr(cfg, name)
        out[name] = {
            f.name: list(v) if isinstance(v := getattr(sec, f.name), tuple)
            else dict(v) if isinstance(v, dict) else v
            for f in dataclasses.fields(sec)
        }
    return out


def parse_override(text: str) -> tuple[str, Any]:
    """``"section.key=value"`` -> (dotted key, value). The value is read as YAML, except that
    for a string-valued key a plain word stays the text given (``env.faults=4:0.5`` is not the
    YAML 1.1 number 240.5)."""
    key, sep, raw = text.partition("=")
    if not sep or "." not in key:
        raise ValueError(f"override {text!r} must look like section.key=value (e.g. algo.batch_size=100)")
    key, raw = key.strip(), raw.strip()
    section, _, name = key.partition(".")
    cls = SECTIONS.get(section)
    hints = typing.get_type_hints(cls) if cls else {}
    if (name in hints and "string" in _type_name(hints[name]) and raw
            and raw[0] not in "[{'\"" and raw not in ("null", "~")):
        return key, raw
    if not raw:
        return key, None
    try:
        return key, load_yaml(f"--set {text!r}", "value", text=raw, empty_ok=True)
    except FileFormatError as err:
        raise ValueError(f"{err} (the value after '=' is read as YAML; quote text)") from None


def apply_overrides(cfg: Config, overrides: list[str] | tuple[str, ...]) -> Config:
    """``cfg`` with each ``section.key=value`` applied (validated like a YAML file)."""
    data = config_to_dict(cfg)
    for text in overrides:
        key, value = parse_override(text)
        key = LEGACY_KEYS.get(key, key)
        section = key.partition(".")[0]
        if section not in SECTIONS:
            raise ValueError(
                f"unknown config section {section!r} in {text!r}; valid sections: {', '.join(SECTIONS)}"
            )
        set_config_value(data, key, value, f"override {text!r}")
    return config_from_dict(data)


def set_config_value(data: dict[str, Any], key: str, value: Any, where: str = "") -> None:
    """Set the dotted ``section.key`` in a nested config dict (in place), or one entry of a
    mapping key with ``section.key.entry`` (``env.task_params.thrust_unit``: the other entries
    stay). ``data`` is :func:`config_to_dict`'s form; the value is validated later, by
    :func:`config_from_dict`. A third part on a key that is no mapping raises ValueError
    naming ``where`` (default: the key)."""
    section, _, name = key.partition(".")
    name, _, item = name.partition(".")
    values = data.setdefault(section, {})
    if not item:
        values[name] = value
        return
    current = values.get(name)
    if not isinstance(current, dict):
        raise ValueError(f"{where or repr(key)}: {section}.{name} is not a mapping key")
    values[name] = {**current, item: value}


def load_config(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """Read a YAML config file and apply ``overrides``. An empty file, a key given twice, text that
    is not YAML and any value out of its range are refused naming the file and the key."""
    p = Path(path)
    data = load_yaml(p, "config file")
    try:
        cfg = config_from_dict(data)
    except ValueError as err:
        raise ValueError(f"{p}: {err}") from None
    return apply_overrides(cfg, overrides)


def dump_config(cfg: Config, path: str | Path) -> None:
    """Write the resolved config as YAML (what ``config.yaml`` in a run folder holds), atomically."""
    atomic_write_text(path, yaml.safe_dump(config_to_dict(cfg), sort_keys=False))


def keys_table() -> str:
    """Markdown table of every config key, its default and doc line (for docs/learning.md)."""
    rows = ["| key | default | meaning |", "| --- | --- | --- |"]
    for section, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            factory: Any = f.default_factory
            default = f.default if f.default is not dataclasses.MISSING else factory()
            spec = f.metadata.get("range")
            allowed = f" (allowed: {range_text(spec)})" if spec else ""
            rows.append(f"| `{section}.{f.name}` | `{default!r}` | {f.metadata.get('doc', '')}{allowed} |")
    return "\n".join(rows)
