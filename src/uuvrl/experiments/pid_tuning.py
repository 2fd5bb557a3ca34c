"""Tune the PID's gains with Optuna on training scenarios, never on the evaluation ones.

Training scenarios (:func:`training_scenarios`): drawn from a tuning seed; each is the task's
``random`` scenario (random start and target / reference phase, as in training), with a random
sinusoidal current force (amplitudes up to the paper's, random period and phase) in half of them
and a random thruster fault (one thruster at efficiency U[0, 0.8]) in a third of them. The
validation scenarios are drawn the same way from another seed; the paper's six evaluation
scenarios (fixed start, the paper's currents and faults) are never used.

Objective of one episode (lower is better), averaged over the scenarios::

    J = mean_t( |e_z| / 0.1 m + (|e_phi| + |e_theta|) / 0.05 rad )        tracking
        + 1.0 * mean_t( sum|F| ) / sum(limit)                               thrust
        + 2.0 * mean_t( sum|F_t - F_t-1| ) / sum(limit)                     chatter

(task 2 has only the depth term of the tracking part). The PID keeps the paper's structure
(:class:`uuvrl.controllers.pid.PIDController`, eq. 11, attitude priority, anti-windup) in the
``newton`` reading; Optuna's TPE sampler (seeded) searches the depth gains and one set of
attitude gains (roll = pitch) on log scales.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import uuvrl  # noqa: F401
from uuvrl.controllers.pid import PIDConfig, PIDController, PIDGains
from uuvrl.experiments.metrics import thruster_chatter, thruster_usage
from uuvrl.rollout import run_episode
from uuvrl.tasks.ids import task_spec

W_THRUST = 1.0
W_CHATTER = 2.0
SCALES = {"z": 0.1, "phi": 0.05, "theta": 0.05}
RANGES = {
    "depth_kp": (10.0, 5000.0), "depth_ki": (0.1, 500.0), "depth_kd": (1.0, 3000.0),
    "att_kp": (1.0, 500.0), "att_ki": (0.1, 200.0), "att_kd": (0.1, 100.0),
}
"""Search ranges (log-uniform), newton reading: N/m, N/(m s), N s/m; N m/rad, ..."""


@dataclass(frozen=True)
class TrainingScenario:
    """One tuning episode: env options and the reset seed."""

    options: Mapping[str, Any]
    seed: int


def training_scenarios(task: str, n: int, seed: int, n_steps: int = 600) -> list[TrainingScenario]:
    """``n`` random tuning scenarios of ``task`` from ``seed`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    out = []
    t1 = task_spec(task).name == "depth-attitude"
    for _ in range(n):
        opts: dict[str, Any] = {"scenario": "random", "early_termination": False, "max_steps": n_steps}
        if rng.random() < 0.5:
            amp = rng.uniform(0, 1, 3) * np.array([30.0, 15.0, 15.0] if t1 else [30.0, 0.0, 0.0])
            opts["current"] = "sinusoidal"
            opts["current_params"] = {"amplitude": [float(a) for a in amp],
                                      "omega": float(2 * math.pi / rng.uniform(40.0, 200.0)),
                                      "phase": float(rng.uniform(0, 2 * math.pi))}
        if rng.random() < 1 / 3:
            opts["faults"] = [f"{int(rng.integers(1, 5))}:{rng.uniform(0.0, 0.8):.3f}"]
        out.append(TrainingScenario(opts, int(rng.integers(0, 2**31 - 1))))
    return out


def episode_objective(record: Any, capacity_n: float) -> float:
    """J of one episode record (module docstring); ``capacity_n`` = sum of the thrust limits."""
    e = np.abs(record.errors()[:-1])
    track = sum(float(np.mean(e[:, j])) / SCALES[name] for j, name in enumerate(record.reference_names))
    return (track + W_THRUST * thruster_usage(record.thrust_applied_n) / capacity_n
            + W_CHATTER * thruster_chatter(record.thrust_applied_n) / capacity_n)


def objective(config: PIDConfig, task: str, scenarios: Sequence[TrainingScenario]) -> float:
    """Mean J of the PID ``config`` over ``scenarios``."""
    spec = task_spec(task)
    env_id = spec.env_ids["odin"]
    vals = []
    for sc in scenarios:
        env = gym.make(env_id, **sc.options)
        base: Any = env.unwrapped
        pid = PIDController(base.vehicle, float(base.dt), config, base.actuated_thrusters)
        rec = run_episode(pid, env, seed=sc.seed)
        env.close()
        capacity = float(np.sum(base.vehicle.thrust_limit_n[base.actuated_thrusters]))
        vals.append(episode_objective(rec, capacity))
    return float(np.mean(vals))


def config_of(params: Mapping[str, float], task: str) -> PIDConfig:
    """The newton-reading PID of a parameter set."""
    att = PIDGains(params["att_kp"], params["att_ki"], params["att_kd"])
    depth = PIDGains(params["depth_kp"], params["depth_ki"], params["depth_kd"])
    return PIDConfig(depth, att, att, "newton")


def tune(task: str, trials: int = 60, seed: int = 0, n_train: int = 8, n_valid: int = 8,
         n_steps: int = 600) -> dict[str, Any]:
    """Run the search; returns the tuned gains, the objectives (train and validation, tuned and
    paper PID) and the settings."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    name = task_spec(task).name
    train = training_scenarios(name, n_train, seed, n_steps)
    valid = training_scenarios(name, n_valid, seed + 1000, n_steps)

    def fn(trial: Any) -> float:
        params = {k: trial.suggest_float(k, lo, hi, log=True) for k, (lo, hi) in RANGES.items()}
        return objective(config_of(params, name), name, train)

    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.optimize(fn, n_trials=trials)
    best = config_of(study.best_params, name)
    paper = PIDConfig.paper(name)
    return {
        "task": name,
        "reading": "newton",
        "depth": [best.depth.kp, best.depth.ki, best.depth.kd],
        "roll": [best.roll.kp, best.roll.ki, best.roll.kd],
        "pitch": [best.pitch.kp, best.pitch.ki, best.pitch.kd],
        "objective": {
            "train_tuned": float(study.best_value),
            "train_paper": objective(paper, name, train),
            "validation_tuned": objective(best, name, valid),
            "validation_paper": objective(paper, name, valid),
        },
        "settings": {"trials": trials, "seed": seed, "validation_seed": seed + 1000, "n_train": n_train,
                     "n_valid": n_valid, "n_steps": n_steps, "w_thrust": W_THRUST,
                     "w_chatter": W_CHATTER, "scales": SCALES, "ranges": RANGES},
    }
