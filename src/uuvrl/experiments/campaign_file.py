"""What a ``uuvrl reproduce`` campaign is, readable without running one: its algorithms (names,
labels, training order), the task -> scenarios table, :class:`CampaignSettings` and the
``campaign.json`` it leaves in its folder (:func:`campaign_record`, :func:`settings_of`).

Both the campaign runner (:mod:`uuvrl.experiments.campaign`) and the report
(:mod:`uuvrl.experiments.report`) import this module; it imports neither. Learner names, labels
and costs come from the learner registry (:mod:`uuvrl.learning.registry`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvrl.io import read_json
from uuvrl.learning import registry
from uuvrl.tasks.ids import TASK_SPECS

ALGORITHMS = ("il-td3", "td3", "ddpg")
"""The paper's learners: the campaign's default, in the report's column order."""
TASK_SCENARIOS: dict[str, tuple[str, ...]] = {t.key: t.paper_scenarios for t in TASK_SPECS}
"""Each task key's paper scenarios (normal, current, fault), from :mod:`uuvrl.tasks.ids`."""
CAMPAIGN_FILE = "campaign.json"
"""The file that marks a campaign folder: ``{"settings": CampaignSettings.to_dict(), "command": str}``."""


def algorithm_label(algo: str) -> str:
    """Display name of a learner (``il-td3`` -> ``IL-TD3``; unregistered ones upper-cased)."""
    return registry.label(algo)


def training_order(algorithms: Sequence[str]) -> list[str]:
    """``algorithms`` with the costlier learners first (``LearnerSpec.cost_rank``), so that two
    workers end together; equal ranks keep the given order."""
    return registry.campaign_order(algorithms)


def report_order(algorithms: Sequence[str]) -> list[str]:
    """The report's column order: the paper's learners first, then any others as given."""
    return [a for a in ALGORITHMS if a in algorithms] + [a for a in algorithms if a not in ALGORITHMS]


@dataclass(frozen=True)
class CampaignSettings:
    """What ``uuvrl reproduce`` runs."""

    seeds: int = 5
    """Training seeds per (task, algorithm): ``train.seed`` 0..seeds-1."""
    tasks: tuple[str, ...] = ("task1", "task2")
    algorithms: tuple[str, ...] = ALGORITHMS
    quick: bool = False
    """Minutes-long version (:data:`uuvrl.experiments.campaign.QUICK_OVERRIDES`)."""
    episodes: int | None = None
    """Override ``train.episodes`` (None: the presets' 400 / 200, or 12 with ``quick``)."""
    eval_episodes: int = 1
    """Evaluation episodes per scenario (the paper's scenarios are deterministic: 1)."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Further dotted config overrides for every training run."""
    batch_seeds: bool = True
    """Train each (task, algorithm)'s seeds together as one seed batch (``train.n_seeds``) in one
    process (on every backend): about twice the seed-steps per second of one run per seed, but a
    batch keeps no checkpoints (an interrupted batch starts again). Each seed keeps its own run
    folder and result either way."""

    def __post_init__(self) -> None:
        if self.seeds < 1:
            raise ValueError(f"--seeds must be >= 1, got {self.seeds}")
        bad = [t for t in self.tasks if t not in TASK_SCENARIOS]
        if bad or not self.tasks:
            raise ValueError(f"--tasks {bad or list(self.tasks)}: allowed are {list(TASK_SCENARIOS)}")
        if not self.algorithms:
            raise ValueError(f"--algorithms: give at least one of {registry.names()}")
        for a in self.algorithms:
            try:
                registry.get(a)
            except registry.LearnerUnavailable:
                pass  # a campaign folder read back for its report on a machine without torch
            except ValueError:
                raise ValueError(f"--algorithms {a!r} is not a registered learner; allowed are "
                                 f"{registry.names()}") from None
        if self.episodes is not None and self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["tasks"], d["algorithms"] = list(self.tasks), list(self.algorithms)
        d["overrides"] = [list(kv) for kv in self.overrides]
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CampaignSettings:
        kw = dict(data)
        kw["tasks"] = tuple(kw.get("tasks", ()))
        kw["algorithms"] = tuple(kw.get("algorithms", ALGORITHMS))
        kw["overrides"] = tuple((str(k), v) for k, v in kw.get("overrides", ()))
        return cls(**kw)


def campaign_record(settings: CampaignSettings, command: str) -> dict[str, Any]:
    """The contents of ``campaign.json``: the settings and the command that ran them."""
    return {"settings": settings.to_dict(), "command": command}


def settings_of(out_dir: str | Path) -> tuple[CampaignSettings, str]:
    """The settings and command stored in a campaign folder's ``campaign.json``."""
    path = Path(out_dir) / CAMPAIGN_FILE
    if not path.exists():
        raise FileNotFoundError(f"{out_dir} holds no {CAMPAIGN_FILE}: not a uuvrl reproduce folder")
    data = read_json(path)
    if not isinstance(data, Mapping) or not isinstance(data.get("settings"), Mapping):
        raise ValueError(f"{path}: expected an object with a 'settings' object")
    return CampaignSettings.from_dict(data["settings"]), str(data.get("command", ""))


__all__ = [
    "ALGORITHMS",
    "CAMPAIGN_FILE",
    "TASK_SCENARIOS",
    "CampaignSettings",
    "algorithm_label",
    "campaign_record",
    "report_order",
    "settings_of",
    "training_order",
]
