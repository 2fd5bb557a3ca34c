"""Gate values in the hold: the tuned PID flies the BlueROV2 preset's env (its obs noise and
sensor-bias draws) from rest on the target; the gate of the observation from 10 s on.

Run from the repository root: python results/tank-test/variants/posthoc-gate/gate_hold.py
> results/tank-test/variants/posthoc-gate/gate_hold.txt"""
import numpy as np

from uuvrl.controllers.base import batch_info
from uuvrl.controllers.residual import residual_gate
from uuvrl.learning.config import load_config
from uuvrl.learning.episodes import make_env, make_expert

cfg = load_config("configs/bluerov2/task1-residual-td3.yaml")
gates = {"narrow": np.array([0.1, 0.05, 0.05, 0.2, 0.2, 0.2]),
         "wide": np.array([0.3, 0.15, 0.15, 0.6, 0.6, 0.6])}
HEAVY = {"mass": 1.2, "added_mass": 1.2, "damping": 0.8, "buoyancy": 1.2}
for label, scale in (("nominal", None), ("heavy", HEAVY)):
    vals = {k: [] for k in gates}
    for seed in range(5):
        lag = [0.06, 0.06] if scale else [0.04, 0.04]
        env = make_env(cfg, model_scale=scale,
                       domain={"thruster_lag_s": lag, "sensor_bias": [0.02, 0.01, 0.01, 0, 0, 0]})
        pid = make_expert(env, "pid-tuned")
        obs, info = env.reset(seed=seed,
                              options={"initial_state": [1.5, 0, 0, 0, 0, 0], "target": [1.5, 0, 0]})
        pid.reset(1)
        for k in range(600):
            a = pid.act(np.asarray(obs)[None], batch_info(info))[0]
            obs, r, term, trunc, info = env.step(a)
            if k >= 200:
                for g, s in gates.items():
                    vals[g].append(float(residual_gate(obs, s)))
            if term or trunc:
                break
    print(label, {g: f"median {np.median(v):.2f}, 90% {np.quantile(v, 0.9):.2f}" for g, v in vals.items()})
