"""Evaluate any controller (PID, a run folder, an ONNX file) on a scenario: metrics, series, plots.

One path for every controller: the scenario gives the env (``Scenario.env_id`` and
``env_kwargs``), the controller spec gives a :class:`~uuvrl.controllers.Controller`, and
:func:`run_episode` records each episode. A learned policy brings its own observation set and
control period (``policy.json``); they must fit the scenario's task, or the error says why.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import uuvrl  # noqa: F401  (registers the env ids)
from uuvrl.controllers.base import Controller
from uuvrl.experiments.episode import EpisodeRecord, run_episode
from uuvrl.experiments.metrics import episode_metrics
from uuvrl.experiments.scenarios import Scenario
from uuvrl.tasks.ids import env_task


@dataclass(frozen=True)
class LoadedController:
    """A controller ready to run, with what the env must look like for it."""

    controller: Controller | None
    """None for ``pid``: it is built for the env (it needs the env's vehicle and layout)."""
    label: str
    env_options: Mapping[str, Any]
    """Env options the controller depends on (observation set, control period)."""
    source: str


def load_controller(spec: str | Path) -> LoadedController:
    """``pid``, a training run folder (``actor.safetensors``/``actor.onnx`` + ``policy.json``) or an
    ``.onnx`` file with its ``policy.json`` beside it."""
    from uuvrl.controllers.policy import OnnxPolicy, read_policy_json

    text = str(spec)
    if text == "pid":
        return LoadedController(None, "PID", {}, "pid")
    path = Path(text)
    if path.suffix == ".onnx":
        if not path.exists():
            raise FileNotFoundError(f"--controller {text}: no such file")
        meta = read_policy_json(path.parent)
        ctrl: Controller = OnnxPolicy(path, meta)
    elif path.is_dir():
        meta = read_policy_json(path)
        ctrl = _run_policy(path)
    else:
        raise ValueError(f"--controller {text!r}: give 'pid', a run folder or an .onnx file")
    opts = dict(meta.get("env_options", {}))
    env_options = {k: opts[k] for k in ("observation",) if opts.get(k) is not None}
    env_options["dt"] = float(meta["dt_s"])
    label = str(meta.get("algorithm", "policy")).upper()
    task: str | None
    try:
        task = env_task(str(meta.get("env_id")))[0].name
    except ValueError:
        task = meta.get("task")
    return LoadedController(ctrl, label, {"task": task, **env_options}, str(path))


def _run_policy(run: Path) -> Controller:
    from uuvrl.controllers.policy import OnnxPolicy, TorchPolicy

    try:
        import torch  # noqa: F401
    except ImportError:
        return OnnxPolicy.from_run(run)
    if (run / "actor.safetensors").exists():
        return TorchPolicy.from_run(run)
    return OnnxPolicy.from_run(run)


def _env_for(loaded: LoadedController, scenario: Scenario) -> Any:
    kwargs = scenario.env_kwargs()
    opts = dict(loaded.env_options)
    task = opts.pop("task", None)
    if task is not None and task != scenario.task:
        raise ValueError(
            f"controller {loaded.source} was trained for task {task!r}, scenario {scenario.name!r} "
            f"is task {scenario.task!r}"
        )
    if "dt" in opts and scenario.dt is not None and not math.isclose(opts["dt"], scenario.dt):
        raise ValueError(
            f"controller {loaded.source} runs at dt = {opts['dt']} s, scenario {scenario.name!r} "
            f"at {scenario.dt} s"
        )
    if "dt" in opts and scenario.duration_s is None:
        # keep the scenario's duration (its default 600 steps at the task's own period)
        kwargs["max_steps"] = max(1, round(scenario.n_steps * scenario.control_period_s / opts["dt"]))
    kwargs.update(opts)
    return gym.make(scenario.env_id, **kwargs)


def evaluate(
    loaded: LoadedController, scenario: Scenario, episodes: int = 1, seed: int = 0,
    label: str | None = None,
) -> tuple[list[EpisodeRecord], dict[str, Any]]:
    """Run ``episodes`` episodes (seeds ``seed + k``); return the records and a metrics dict."""
    from uuvrl.controllers.pid import PIDController

    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    env = _env_for(loaded, scenario)
    ctrl = loaded.controller or PIDController.for_env(env, task=scenario.task)
    name = label or loaded.label
    records = [run_episode(ctrl, env, seed=seed + k, label=name) for k in range(episodes)]
    env.close()
    per = [episode_metrics(r, windows={"scenario": scenario.window}) for r in records]
    return records, {
        "controller": loaded.source,
        "label": name,
        "scenario": scenario.to_dict(),
        "window_s": list(scenario.window),
        "episodes": per,
        "mean": summarise(per),
    }


def summarise(per_episode: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Mean over episodes of the headline numbers (scenario-window MAE per channel, settling
    time, overshoot, thruster usage, return); settling is None if any episode never settled."""
    first = per_episode[0]
    out: dict[str, Any] = {
        "return": float(np.mean([m["return"] for m in per_episode])),
        "thruster_usage_n": float(np.mean([m["thruster_usage_n"] for m in per_episode])),
        "channels": {},
    }
    for ch in first["channels"]:
        rows = [m["channels"][ch] for m in per_episode]
        settle = [r["settling_time_s"] for r in rows]
        out["channels"][ch] = {
            # NaN when an episode ended (terminated) before the window began
            "mae_window": float(np.mean([np.nan if r["mae"]["scenario"] is None else r["mae"]["scenario"]
                                         for r in rows])),
            "settling_time_s": None if any(s is None for s in settle) else float(np.mean(settle)),
            "overshoot": float(np.mean([r["overshoot"] for r in rows])),
        }
    return out


def comparison_table(results: Mapping[str, Mapping[str, Any]]) -> str:
    """A Markdown table of ``{scenario: {label: metrics}}`` with the reduction vs PID."""
    lines = ["| scenario | controller | channel | MAE (window) | reduction vs PID | settling [s] | "
             "overshoot | usage [N] |", "|---|---|---|---|---|---|---|---|"]
    for sc, by_label in results.items():
        pid = by_label.get("PID")
        for label, m in by_label.items():
            for ch, v in m["mean"]["channels"].items():
                red = ""
                if pid is not None and label != "PID":
                    base = pid["mean"]["channels"][ch]["mae_window"]
                    red = f"{1 - v['mae_window'] / base:+.0%}" if base > 0 else ""
                st = "never" if v["settling_time_s"] is None else f"{v['settling_time_s']:.1f}"
                lines.append(f"| {sc} | {label} | {ch} | {v['mae_window']:.3f} | {red} | {st} | "
                             f"{v['overshoot']:.3f} | {m['mean']['thruster_usage_n']:.1f} |")
    return "\n".join(lines)
