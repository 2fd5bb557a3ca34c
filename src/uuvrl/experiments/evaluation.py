"""Evaluate any controller (PID, LQR, MPC, a run folder, an ONNX file) on a scenario: metrics, series, plots.

One path for every controller: the scenario gives the env (``Scenario.env_id`` and
``env_kwargs``), :func:`load_controller` gives a :class:`~uuvrl.controllers.Controller`, and
:func:`~uuvrl.rollout.run_episode` records each episode. A learned policy brings its own
observation set and control period (``policy.json``); they must fit the scenario's task, or the
error says why.

:func:`load_controller` is the one loader of ``--controller`` specs: ``uuvrl evaluate``, sweeps,
campaigns and ``uuvrl deploy`` (:func:`uuvrl.hardware.deploy.deploy_controller`) all use it, so a
``policy.json`` means the same observation layout, thrusters and control period everywhere.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np

import uuvrl  # noqa: F401  (registers the env ids)
from uuvrl.controllers.base import Controller
from uuvrl.experiments.metrics import episode_metrics
from uuvrl.experiments.scenarios import Scenario
from uuvrl.experiments.stats import reduction
from uuvrl.policy_file import PolicyFile, policy_path, read_policy_file
from uuvrl.rollout import EpisodeRecord, run_episode
from uuvrl.simulator import SimulationError
from uuvrl.tasks import get_task
from uuvrl.tasks.ids import env_task, task_spec

Backend = Literal["auto", "onnx"]
"""How a run folder's policy runs: ``auto`` (the torch actor where torch is installed and the
folder has ``actor.safetensors``, else ONNX) or ``onnx`` (onnxruntime only, as on a vehicle)."""


@dataclass(frozen=True)
class LoadedController:
    """A controller ready to run, with what the env must look like for it."""

    controller: Controller | None
    """None for a named controller (``pid``, ``lqr``, ``mpc``, ...): it is built for the env
    (it needs the env's vehicle, layout, period and faults) by :attr:`build`."""
    label: str
    env_options: Mapping[str, Any]
    """Env options the controller depends on: ``task``, ``observation`` (the observation set)
    and ``dt`` (s); empty for a named controller."""
    source: str
    policy: PolicyFile | None = None
    """The policy's ``policy.json`` (None for a named controller)."""
    build: Callable[[Any, str], Controller] | None = None
    """For a named controller: ``build(env, task) -> Controller``."""

    def for_env(self, env: Any, task: str) -> Controller:
        """The controller to run on ``env`` (task ``task``)."""
        if self.controller is not None:
            return self.controller
        if self.build is None:
            raise ValueError(f"controller {self.source}: nothing to build it with")
        return self.build(env, task)

    @property
    def task(self) -> str | None:
        """The task the controller was made for (None: any, the PID)."""
        return self.env_options.get("task")

    @property
    def observation(self) -> str | None:
        """The observation set the controller reads (None: it reads ``info``, the PID)."""
        return self.env_options.get("observation")


def load_controller(spec: str | Path, backend: Backend = "auto") -> LoadedController:
    """A named controller (``pid``, ``lqr``, ``mpc``, with options as ``NAME:KEY=VALUE,...``;
    :mod:`uuvrl.controllers.registry`), a training run folder (``actor.safetensors``/``actor.onnx``
    + ``policy.json``) or an ``.onnx`` file with its ``policy.json`` beside it.

    A residual policy (``policy.json`` with a ``residual`` entry, :mod:`uuvrl.learning.residual`)
    loads as :class:`~uuvrl.controllers.residual.ResidualController`: the PID the file names plus
    ``scale`` times the actor, so it evaluates and deploys as the controller it was trained as.

    The observation layout is decided here, once: the set ``policy.json`` names
    (:attr:`~uuvrl.policy_file.PolicyFile.observation_set`, else the task's default), checked
    against the file's observation names."""
    from uuvrl.controllers.policy import OnnxPolicy
    from uuvrl.controllers.registry import controller_for_env, controller_names, parse_spec, spec_label

    text = str(spec)
    path = Path(text)
    if not path.exists() and path.suffix != ".onnx":
        if "/" in text or "\\" in text:
            raise ValueError(f"--controller {text!r}: no such run folder; give one of "
                             f"{controller_names()}, a run folder or an .onnx file")
        parse_spec(text)  # a bad name or option fails here, listing the choices

        def build(env: Any, task: str) -> Controller:
            return controller_for_env(text, env, task=task)

        return LoadedController(None, spec_label(text), {}, text, build=build)
    if path.suffix == ".onnx":
        if not path.exists():
            raise FileNotFoundError(f"--controller {text}: no such file")
        policy = read_policy_file(path.parent)
        ctrl: Controller = OnnxPolicy(path, policy)
    elif path.is_dir():
        policy = read_policy_file(path)
        try:
            ctrl = _run_policy(path, policy, backend)
        except ValueError as err:  # the same kind (FileFormatError for a damaged file), named
            kind = type(err) if type(err).__init__ is ValueError.__init__ else ValueError
            raise kind(_naming(path, err)) from None
    else:
        raise ValueError(f"--controller {text!r}: give one of {controller_names()}, a run folder or "
                         "an .onnx file")
    task = policy_task(policy)
    try:
        observation = policy_observation(policy, task)
    except ValueError as err:
        raise ValueError(_naming(policy_path(path), err)) from None
    if policy.residual is not None:  # the actor is a correction: add the PID it corrects
        from uuvrl.controllers.residual import residual_controller

        ctrl = residual_controller(policy, ctrl, task)
    env_options = {"task": task, "observation": observation, "dt": policy.dt_s}
    from uuvrl.learning import registry  # the learner's display label (torch-free lookup)

    return LoadedController(ctrl, registry.label(policy.algorithm), env_options, str(path), policy)


def _naming(path: Path, err: Exception) -> str:
    """``err``'s message led by ``path`` unless it names a file of that folder already."""
    text = str(err).removeprefix("policy.json: ")
    return text if str(path.parent if path.name == "policy.json" else path) in text else f"{path}: {text}"


def policy_task(policy: PolicyFile) -> str:
    """The task name a policy was trained on: from its env id where that is a uuvrl env (the id
    fixes the task), else its ``task`` field (any spelling of a known task, or as written)."""
    try:
        return env_task(policy.env_id)[0].name
    except ValueError:
        pass
    try:
        return task_spec(policy.task).name
    except ValueError:
        return policy.task


def policy_observation(policy: PolicyFile, task: str) -> str:
    """The observation set of ``policy`` on ``task`` (the file's, else the task's default);
    raises if the task has no such set or its entries differ from the file's names."""
    try:
        t = get_task(task)
    except (KeyError, ValueError):
        if policy.observation_set is None:
            raise ValueError(f"policy.json names no observation_set and task {task!r} is not known"
                             ) from None
        return policy.observation_set
    observation = policy.resolved_observation_set(t.default_observation)
    names = t.check_observation(observation)
    if tuple(names) != tuple(policy.env_observation_names):
        raise ValueError(
            f"policy.json: observation set {observation!r} of task {task!r} is {list(names)}, "
            f"but the file's observation names are {list(policy.env_observation_names)}"
        )
    return observation


def _run_policy(run: Path, policy: PolicyFile, backend: Backend) -> Controller:
    from uuvrl.controllers.policy import OnnxPolicy

    if backend == "onnx":
        return OnnxPolicy(_onnx_file(run, policy), policy)
    if backend != "auto":
        raise ValueError(f"backend {backend!r}: choose 'auto' or 'onnx'")
    try:
        import torch  # noqa: F401
    except ImportError:
        return OnnxPolicy(_onnx_file(run, policy), policy)
    if (run / "actor.safetensors").exists():
        from uuvrl.learning.export import load_actor
        from uuvrl.learning.policy import TorchPolicy

        try:
            actor = load_actor(run / "actor.safetensors")
        except (OSError, ValueError):
            raise
        except Exception as err:  # the safetensors reader's own error type: a damaged file
            raise ValueError(f"{run / 'actor.safetensors'}: not a readable actor file ({err})") from None
        return TorchPolicy(actor, policy)
    return OnnxPolicy(_onnx_file(run, policy), policy)


def _onnx_file(run: Path, policy: PolicyFile) -> Path:
    path = run / policy.onnx_file
    if not path.exists():
        raise FileNotFoundError(f"no {policy.onnx_file} in {run}")
    return path


def env_kwargs_for(loaded: LoadedController, scenario: Scenario) -> dict[str, Any]:
    """Options of ``scenario``'s env for ``loaded``: the scenario's, with the controller's
    observation set and period; raises if the controller was made for another task or period."""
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
    return kwargs


def _env_for(loaded: LoadedController, scenario: Scenario) -> Any:
    kwargs = env_kwargs_for(loaded, scenario)
    try:
        env = gym.make(scenario.env_id, **kwargs)
    except ValueError as err:
        raise ValueError(f"scenario {scenario.name!r}: {err}") from None
    if loaded.policy is not None:
        try:
            check_policy_fits_env(loaded.policy, env, loaded.source)
        except ValueError:
            env.close()
            raise
    return env


def check_policy_fits_env(policy: PolicyFile, env: Any, source: str) -> None:
    """Raise ValueError naming ``source``'s policy.json where it does not describe ``env``: the
    observation and action widths, the thrusters the actions drive and their thrust limits (the
    file's limits map actions to newtons, so they must be the vehicle's)."""
    obs_dim = int(np.prod(env.observation_space.shape))
    act_dim = int(np.prod(env.action_space.shape))
    where = f"{source}: policy.json"
    env_obs_dim = len(policy.env_observation_names)  # a residual's base-action inputs are its own
    if (env_obs_dim, policy.act_dim) != (obs_dim, act_dim):
        raise ValueError(f"{where} describes {env_obs_dim} observations -> {policy.act_dim} "
                         f"actions, the env {env.spec.id if env.spec else ''} has {obs_dim} -> {act_dim}")
    u = env.unwrapped
    vehicle = getattr(u, "vehicle", None)
    actuated = getattr(u, "actuated_thrusters", None)
    if vehicle is None or actuated is None:
        return
    names = [vehicle.thruster_names[i] for i in actuated]
    numbers = [int(i) + 1 for i in actuated]
    if policy.actuated_thrusters is not None and list(policy.actuated_thrusters) != numbers:
        raise ValueError(f"{where}: field 'actuated_thrusters' is {list(policy.actuated_thrusters)}, "
                         f"the env drives thrusters {numbers} ({names}) of vehicle {vehicle.name!r}")
    if list(policy.thruster_names) != names:
        raise ValueError(f"{where}: field 'action.names' is {list(policy.thruster_names)}, the env "
                         f"drives thrusters {names} of vehicle {vehicle.name!r}")
    limits = [float(vehicle.thrust_limit_n[i]) for i in actuated]
    if not all(math.isclose(a, b, rel_tol=1e-6) for a, b in zip(policy.thrust_limit_n, limits)):
        raise ValueError(f"{where}: field 'action.thrust_limit_n' is {list(policy.thrust_limit_n)} N, "
                         f"vehicle {vehicle.name!r} has {limits} N for {names}")


def evaluate(
    loaded: LoadedController, scenario: Scenario, episodes: int = 1, seed: int = 0,
    label: str | None = None,
) -> tuple[list[EpisodeRecord], dict[str, Any]]:
    """Run ``episodes`` episodes (seeds ``seed + k``); return the records and a metrics dict."""
    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    env = _env_for(loaded, scenario)
    ctrl = TimedController(loaded.for_env(env, scenario.task))
    name = label or loaded.label
    records = []
    per = []
    for k in range(episodes):
        ctrl.seconds.clear()
        try:
            rec = run_episode(ctrl, env, seed=seed + k, label=name)
        except SimulationError as err:
            env.close()
            raise SimulationError(f"scenario {scenario.name!r}, controller {name}, episode {k + 1} "
                                  f"(seed {seed + k}): {err}") from None
        records.append(rec)
        m = episode_metrics(rec, windows={"scenario": scenario.window})
        m["compute_ms"] = ctrl.percentiles_ms()
        per.append(m)
    env.close()
    return records, {
        "controller": loaded.source,
        "label": name,
        "scenario": scenario.to_dict(),
        "window_s": list(scenario.window),
        "episodes": per,
        "mean": summarise(per),
    }


class TimedController:
    """A controller that records the wall time of each ``act`` call (s), passing everything
    else through (``dt``, ``terms``, ...)."""

    def __init__(self, controller: Controller) -> None:
        self.controller = controller
        self.dt: float = controller.dt
        self.seconds: list[float] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.controller, name)

    def reset(self, n_envs: int) -> None:
        self.controller.reset(n_envs)

    def act(self, obs: Any, info: Mapping[str, Any]) -> Any:
        t0 = time.perf_counter()
        out = self.controller.act(obs, info)
        self.seconds.append(time.perf_counter() - t0)
        return out

    def percentiles_ms(self) -> dict[str, float]:
        """p50, p99 and max of the recorded ``act`` times, ms (NaN when none)."""
        if not self.seconds:
            return {"p50": math.nan, "p99": math.nan, "max": math.nan}
        ms = 1e3 * np.asarray(self.seconds)
        return {"p50": float(np.percentile(ms, 50)), "p99": float(np.percentile(ms, 99)),
                "max": float(ms.max())}


def _mean(per_episode: Sequence[Mapping[str, Any]], key: str) -> float:
    return float(np.mean([m.get(key, math.nan) for m in per_episode]))


def summarise(per_episode: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Mean over episodes of the headline numbers (scenario-window MAE per channel, settling
    time, overshoot, thruster usage, peak and chatter, compute per step, return); settling is
    None if any episode never settled."""
    first = per_episode[0]
    out: dict[str, Any] = {
        "return": float(np.mean([m["return"] for m in per_episode])),
        "thruster_usage_n": float(np.mean([m["thruster_usage_n"] for m in per_episode])),
        "thruster_peak_n": _mean(per_episode, "thruster_peak_n"),
        "thruster_chatter_n": _mean(per_episode, "thruster_chatter_n"),
        "channels": {},
    }
    if all("compute_ms" in m for m in per_episode):
        out["compute_ms"] = {q: float(np.mean([m["compute_ms"][q] for m in per_episode]))
                             for q in ("p50", "p99", "max")}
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
                    red = f"{reduction(v['mae_window'], base):+.0%}" if base > 0 else ""
                st = "never" if v["settling_time_s"] is None else f"{v['settling_time_s']:.1f}"
                lines.append(f"| {sc} | {label} | {ch} | {v['mae_window']:.3f} | {red} | {st} | "
                             f"{v['overshoot']:.3f} | {m['mean']['thruster_usage_n']:.1f} |")
    return "\n".join(lines)
