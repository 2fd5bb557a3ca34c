"""The one table of task ids: the paper's keys (``task1``, ``task2``), the task names the envs
and scenarios use (``depth-attitude``, ``depth-tracking``), their Gymnasium ids per vehicle, their
default control periods, evaluation windows and the paper's named scenarios.

Every place that turns one vocabulary into another (configs, scenarios, evaluation, sweeps,
campaigns, the envs' registration) reads this table; :func:`task_spec` accepts any spelling.
Pure data, no imports of the physics: safe to import anywhere.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class TaskSpec:
    """One of the paper's control tasks under all of its names."""

    key: str
    """The paper's key, as configs and campaigns spell it (``task1``)."""
    name: str
    """The task's name in the envs and scenarios (``depth-attitude``)."""
    title: str
    """Human-readable title."""
    dt_s: float
    """Default control period, s (paper: 0.1 task 1, 0.5 task 2)."""
    window_start_s: float
    """Start of the error-averaging window of an evaluation, s (task 1 from 10 s, task 2 whole)."""
    env_ids: Mapping[str, str]
    """Gymnasium id per vehicle name; the first entry is the task's default env."""
    paper_scenarios: tuple[str, ...]
    """The paper's three named evaluation scenarios (normal, current, fault)."""

    @property
    def default_env_id(self) -> str:
        return next(iter(self.env_ids.values()))

    def env_id(self, vehicle: str = "odin") -> str:
        """The Gymnasium id of this task on ``vehicle``; raises naming the vehicles allowed."""
        try:
            return self.env_ids[vehicle]
        except KeyError:
            raise ValueError(f"task {self.key} ({self.name}) has no env for vehicle {vehicle!r}; "
                             f"allowed: {', '.join(self.env_ids)}") from None


TASK_SPECS: tuple[TaskSpec, ...] = (
    TaskSpec("task1", "depth-attitude", "depth and attitude holding", 0.1, 10.0,
             {"odin": "uuvrl/DepthAttitude-v0", "bluerov2-heavy": "uuvrl/BlueROV2DepthAttitude-v0"},
             ("task1-normal", "task1-current", "task1-fault")),
    TaskSpec("task2", "depth-tracking", "depth trajectory tracking", 0.5, 0.0,
             {"odin": "uuvrl/DepthTracking-v0"},
             ("task2-normal", "task2-current", "task2-fault")),
)
TASK_KEYS: tuple[str, ...] = tuple(t.key for t in TASK_SPECS)
TASK_NAMES: tuple[str, ...] = tuple(t.name for t in TASK_SPECS)
ENV_VEHICLES: tuple[str, ...] = tuple(dict.fromkeys(v for t in TASK_SPECS for v in t.env_ids))
"""Vehicle names with an env for at least one task (``odin``, ``bluerov2-heavy``)."""


def task_spec(task: str) -> TaskSpec:
    """The task for any of its spellings: ``task1``, ``1``, ``depth-attitude``; raises a
    ValueError listing the allowed ones."""
    text = str(task).strip()
    for t in TASK_SPECS:
        if text in (t.key, t.name, t.key.removeprefix("task")):
            return t
    raise ValueError(f"task {task!r} is not known; allowed: "
                     + ", ".join(f"{t.key} ({t.name})" for t in TASK_SPECS))


def env_task(env_id: str) -> tuple[TaskSpec, str]:
    """(task, vehicle name) of a registered uuvrl Gymnasium id; raises listing the known ids."""
    for t in TASK_SPECS:
        for vehicle, eid in t.env_ids.items():
            if eid == env_id:
                return t, vehicle
    known = [eid for t in TASK_SPECS for eid in t.env_ids.values()]
    raise ValueError(f"env id {env_id!r} is not a uuvrl env; known: {', '.join(known)}")


def env_registrations() -> dict[str, dict[str, str]]:
    """Every uuvrl Gymnasium id with the env options it is registered with (task, vehicle)."""
    return {eid: {"task": t.name, "vehicle": vehicle}
            for t in TASK_SPECS for vehicle, eid in t.env_ids.items()}
