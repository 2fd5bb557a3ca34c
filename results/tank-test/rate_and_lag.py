"""Why the BlueROV2 presets train and fly at 20 Hz: the tuned and the paper's PID under a
thruster lag, in the env, at 10 and 20 Hz.

    python results/tank-test/rate_and_lag.py > results/tank-test/rate_and_lag.txt

Table 1: fixed lags, 4 random episodes (seeds 0-3) of 60 s, no other condition; error = mean
|roll| + mean |pitch| from 10 s. Table 2: the presets' sim-to-real draws (lag 20-60 ms, battery,
control delay 0-1 period, sensor bias and noise, model +/-20 %, current in half the episodes),
10 random episodes (seeds 0-9); error = the larger of mean |roll| and mean |pitch| from 10 s.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import uuvrl  # noqa: F401  (registers the envs)
from uuvrl.controllers.registry import controller_for_env
from uuvrl.rollout import run_episode

DOMAIN = dict(thruster_lag_s=[0.02, 0.06], battery_volts=[13.5, 16.8], control_delay_steps=[0, 1],
              sensor_bias=[0.02, 0.01, 0.01, 0, 0, 0],
              model_spread=dict(mass=0.2, added_mass=0.2, damping=0.2, buoyancy=0.2),
              current_probability=0.5, current_scale=[0, 0.5])
NOISE = [0.005, 0.003, 0.003, 0.02, 0.01, 0.01]
CONTROLLERS = {"pid-tuned": "pid-tuned", "pid (newton)": "pid:reading=newton"}


def errors(spec: str, dt: float, seeds: range,
           **options: object) -> tuple[list[float], list[float], list[float]]:
    env = gym.make("uuvrl/BlueROV2DepthAttitude-v0", scenario="random", early_termination=False, dt=dt,
                   max_steps=round(60 / dt), **options)
    ctrl = controller_for_env(spec, env.unwrapped)
    depth, total, worst = [], [], []
    for seed in seeds:
        rec = run_episode(ctrl, env, seed=seed)
        sel = rec.t >= 10.0
        e = np.abs(rec.errors()[sel])
        depth.append(float(e[:, 0].mean()))
        total.append(float(e[:, 1].mean() + e[:, 2].mean()))
        worst.append(float(max(e[:, 1].mean(), e[:, 2].mean())))
    return depth, total, worst


def main() -> None:
    print("Table 1: fixed thruster lag; mean |roll| + mean |pitch| (rad) per episode")
    for name, spec in CONTROLLERS.items():
        for dt in (0.1, 0.05):
            for lag in (0.0, 0.03, 0.1):
                _, total, _ = errors(spec, dt, range(4), thruster_lag_s=lag)
                print(f"  {name:13s} {1 / dt:4.0f} Hz lag {lag * 1000:3.0f} ms: "
                      f"{np.round(total, 3).tolist()}")
    print("Table 2: the presets' sim-to-real draws; max(mean |roll|, mean |pitch|) (rad), depth (m)")
    for name, spec in CONTROLLERS.items():
        for dt in (0.1, 0.05):
            depth, _, worst = errors(spec, dt, range(10), domain=DOMAIN, obs_noise_std=NOISE)
            print(f"  {name:13s} {1 / dt:4.0f} Hz attitude {np.round(worst, 3).tolist()}")
            print(f"  {'':13s} {'':7s} depth    {np.round(depth, 3).tolist()}")


if __name__ == "__main__":
    main()
