"""Tune the PID's gains with Optuna on training scenarios, never on the evaluation ones.

Vehicles: any vehicle that has an env for the task (:data:`uuvrl.tasks.ids.TASK_SPECS`): ODIN
for both tasks, the BlueROV2 Heavy for task 1 (depth-attitude) only.

Training scenarios (:func:`training_scenarios`): drawn from a tuning seed; each is the task's
``random`` scenario on the vehicle's env (random start and target / reference phase, as in
training), with a random sinusoidal current force in half of them and a random thruster fault
(one of the vehicle's heave thrusters at efficiency U[0, 0.8]) in a third of them. The current's
amplitude on Z, K and M is U[0, 1] times the paper's (task 1: 30 N, 15 N m, 15 N m; task 2:
30 N on Z only) scaled by what the vehicle's heave thrusters can give on that channel relative
to ODIN's (``capacity / capacity_odin``: 1 on ODIN, 0.67, 0.54 and 0.30 on the BlueROV2), so a
current takes the same share of the thrust on either vehicle; random period and phase. The
validation scenarios are drawn the same way from another seed; the paper's six evaluation
scenarios (fixed start, the paper's currents and faults) are never used.

Objective of one episode (lower is better), averaged over the scenarios::

    J = mean_t( |e_z| / 0.1 m + (|e_phi| + |e_theta|) / 0.05 rad )        tracking
        + 1.0 * mean_t( sum|F| ) / sum(limit)                               thrust
        + 2.0 * mean_t( sum|F_t - F_t-1| ) / sum(limit)                     chatter

(task 2 has only the depth term of the tracking part; ``sum(limit)`` over the heave thrusters).
The PID keeps the paper's structure (:class:`uuvrl.controllers.pid.PIDController`, eq. 11,
attitude priority, anti-windup) in the ``newton`` reading; Optuna's TPE sampler (seeded)
searches the depth gains and one set of attitude gains (roll = pitch) on log scales.

Search ranges (:func:`search_ranges`): ODIN's (:data:`RANGES`) times the vehicle's effective
inertia relative to ODIN's, ``1 / (d acceleration / d force)`` of its own model at rest (heave
for the depth gains, the mean of roll and pitch for the attitude gains). A PID on a double
integrator ``I e'' = -u`` has closed-loop poles that depend on ``Kp / I``, ``Ki / I`` and
``Kd / I`` only, so the scaled ranges cover the same natural frequencies and damping ratios as
ODIN's: 0.172 (heave, 32.2 kg vs 187.4 kg) and 0.088 (attitude) on the BlueROV2.

Besides the tuned PID, the result holds the objective of the paper's gains in the paper's
default reading (``*_paper``: ``normalized`` for task 1, ``newton`` for task 2) and in the
``newton`` reading (``*_paper_newton``, the tuned PID's own reading; on the BlueROV2 the
normalized one limit-cycles, so that is the baseline to beat there).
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
from uuvrl.envs import actuated_thrusters
from uuvrl.experiments.metrics import thruster_chatter, thruster_usage
from uuvrl.rollout import run_episode
from uuvrl.tasks.ids import ENV_VEHICLES, TASK_SPECS, task_spec
from uuvrl.vehicles import Vehicle, get_vehicle, odin

W_THRUST = 1.0
W_CHATTER = 2.0
SCALES = {"z": 0.1, "phi": 0.05, "theta": 0.05}
RANGES = {
    "depth_kp": (10.0, 5000.0), "depth_ki": (0.1, 500.0), "depth_kd": (1.0, 3000.0),
    "att_kp": (1.0, 500.0), "att_ki": (0.1, 200.0), "att_kd": (0.1, 100.0),
}
"""ODIN's search ranges (log-uniform), newton reading: N/m, N/(m s), N s/m; N m/rad, ..."""
PAPER_CURRENT = {"depth-attitude": (30.0, 15.0, 15.0), "depth-tracking": (30.0, 0.0, 0.0)}
"""The paper's current amplitudes on Z, K, M (N, N m, N m) on ODIN: the largest a training
current reaches there (other vehicles: scaled by their thrust capacity, module docstring)."""
TUNABLE_VEHICLES: tuple[str, ...] = ENV_VEHICLES
"""Vehicles with an env for at least one task (``odin``, ``bluerov2-heavy``)."""


def tunable_tasks(vehicle: str) -> tuple[str, ...]:
    """The tasks that have an env on ``vehicle``; raises naming the vehicles allowed."""
    if vehicle not in TUNABLE_VEHICLES:
        raise ValueError(f"cannot tune the PID on vehicle {vehicle!r}: it has no env; "
                         f"allowed: {list(TUNABLE_VEHICLES)}")
    return tuple(t.name for t in TASK_SPECS if vehicle in t.env_ids)


def check_task(task: str, vehicle: str) -> str:
    """The task's name, if ``vehicle`` has an env for it; raises naming the tasks it has."""
    name = task_spec(task).name
    allowed = tunable_tasks(vehicle)
    if name not in allowed:
        raise ValueError(f"cannot tune the PID for task {name!r} on vehicle {vehicle!r}: it has no "
                         f"env for that task; tasks there: {list(allowed)}")
    return name


@dataclass(frozen=True)
class VehicleScale:
    """How a vehicle's heave, roll and pitch channels compare with ODIN's."""

    inertia: tuple[float, float, float]
    """Effective inertia of Z, K, M at rest: ``1 / (d acceleration / d force)``, kg, kg m^2."""
    capacity: tuple[float, float, float]
    """Largest |Z|, |K|, |M| the heave thrusters give on each channel alone, N, N m."""

    @classmethod
    def of(cls, vehicle: Vehicle) -> VehicleScale:
        """From the vehicle's own derivative at rest and its heave thrusters' layout and limits."""
        from uuvrl.controllers.lqr import linearise
        from uuvrl.controllers.mixing import HeaveAttitudePlant

        plant = HeaveAttitudePlant(vehicle)
        b = linearise(vehicle, np.zeros(3), plant.tau_rows, plant.state_idx, with_a=False)[3]
        inertia = 1.0 / np.diag(b[3:])
        cap = plant.capacity
        return cls((float(inertia[0]), float(inertia[1]), float(inertia[2])),
                   (float(cap[0]), float(cap[1]), float(cap[2])))

    def ratio(self, other: VehicleScale) -> tuple[float, float, list[float]]:
        """(depth-gain factor, attitude-gain factor, current factor per Z, K, M) of this vehicle
        relative to ``other``."""
        depth = self.inertia[0] / other.inertia[0]
        att = (self.inertia[1] + self.inertia[2]) / (other.inertia[1] + other.inertia[2])
        return depth, att, [a / b for a, b in zip(self.capacity, other.capacity)]


def _relative(vehicle: str) -> tuple[float, float, list[float]]:
    return VehicleScale.of(get_vehicle(vehicle)).ratio(VehicleScale.of(odin()))


def search_ranges(vehicle: str = "odin") -> dict[str, tuple[float, float]]:
    """The log-uniform search ranges on ``vehicle``: :data:`RANGES` scaled by its inertia
    relative to ODIN's (module docstring); ODIN's own are :data:`RANGES` exactly."""
    depth, att, _ = _relative(vehicle)
    factor = {k: depth if k.startswith("depth") else att for k in RANGES}
    return {k: (lo * factor[k], hi * factor[k]) for k, (lo, hi) in RANGES.items()}


def current_limits(task: str, vehicle: str = "odin") -> list[float]:
    """Largest training-current amplitude on Z, K, M of ``task`` on ``vehicle`` (N, N m)."""
    scale = _relative(vehicle)[2]
    return [a * s for a, s in zip(PAPER_CURRENT[task_spec(task).name], scale)]


@dataclass(frozen=True)
class TrainingScenario:
    """One tuning episode: env options and the reset seed."""

    options: Mapping[str, Any]
    seed: int


def training_scenarios(task: str, n: int, seed: int, n_steps: int = 600,
                       vehicle: str = "odin") -> list[TrainingScenario]:
    """``n`` random tuning scenarios of ``task`` on ``vehicle`` from ``seed`` (module docstring)."""
    name = check_task(task, vehicle)
    v = get_vehicle(vehicle)
    amp_max = np.array(current_limits(name, vehicle))
    channels = [v.tau_names.index(c) for c in ("Z", "K", "M")]
    heave = actuated_thrusters(v)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        opts: dict[str, Any] = {"scenario": "random", "early_termination": False, "max_steps": n_steps}
        if rng.random() < 0.5:
            amp = rng.uniform(0, 1, 3) * amp_max
            opts["current"] = "sinusoidal"
            opts["current_params"] = {"amplitude": [float(a) for a in amp],
                                      "omega": float(2 * math.pi / rng.uniform(40.0, 200.0)),
                                      "phase": float(rng.uniform(0, 2 * math.pi)), "channels": channels}
        if rng.random() < 1 / 3:
            thruster = int(heave[int(rng.integers(0, heave.size))]) + 1
            opts["faults"] = [f"{thruster}:{rng.uniform(0.0, 0.8):.3f}"]
        out.append(TrainingScenario(opts, int(rng.integers(0, 2**31 - 1))))
    return out


def episode_objective(record: Any, capacity_n: float) -> float:
    """J of one episode record (module docstring); ``capacity_n`` = sum of the thrust limits."""
    e = np.abs(record.errors()[:-1])
    track = sum(float(np.mean(e[:, j])) / SCALES[name] for j, name in enumerate(record.reference_names))
    return (track + W_THRUST * thruster_usage(record.thrust_applied_n) / capacity_n
            + W_CHATTER * thruster_chatter(record.thrust_applied_n) / capacity_n)


def objective(config: PIDConfig, task: str, scenarios: Sequence[TrainingScenario],
              vehicle: str = "odin") -> float:
    """Mean J of the PID ``config`` over ``scenarios`` on ``vehicle``."""
    env_id = task_spec(task).env_id(vehicle)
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
         n_steps: int = 600, vehicle: str = "odin") -> dict[str, Any]:
    """Run the search on ``vehicle``; returns the tuned gains, the objectives (train and
    validation; tuned, paper PID in its default and in the newton reading) and the settings."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    name = check_task(task, vehicle)
    ranges = search_ranges(vehicle)
    train = training_scenarios(name, n_train, seed, n_steps, vehicle)
    valid = training_scenarios(name, n_valid, seed + 1000, n_steps, vehicle)

    def fn(trial: Any) -> float:
        params = {k: trial.suggest_float(k, lo, hi, log=True) for k, (lo, hi) in ranges.items()}
        return objective(config_of(params, name), name, train, vehicle)

    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.optimize(fn, n_trials=trials)
    best = config_of(study.best_params, name)
    paper = PIDConfig.paper(name)
    paper_newton = PIDConfig.paper(name, "newton")
    return {
        "task": name,
        "vehicle": vehicle,
        "reading": "newton",
        "depth": [best.depth.kp, best.depth.ki, best.depth.kd],
        "roll": [best.roll.kp, best.roll.ki, best.roll.kd],
        "pitch": [best.pitch.kp, best.pitch.ki, best.pitch.kd],
        "objective": {
            "train_tuned": float(study.best_value),
            "train_paper": objective(paper, name, train, vehicle),
            "train_paper_newton": objective(paper_newton, name, train, vehicle),
            "validation_tuned": objective(best, name, valid, vehicle),
            "validation_paper": objective(paper, name, valid, vehicle),
            "validation_paper_newton": objective(paper_newton, name, valid, vehicle),
        },
        "settings": {"trials": trials, "seed": seed, "validation_seed": seed + 1000, "n_train": n_train,
                     "n_valid": n_valid, "n_steps": n_steps, "w_thrust": W_THRUST,
                     "w_chatter": W_CHATTER, "scales": SCALES, "ranges": ranges,
                     "current_max": current_limits(name, vehicle)},
    }
