"""What a ``uuvrl reproduce`` campaign is, readable without running one: its algorithms (names,
labels, training order), its classical baselines, the task -> scenarios table,
:class:`CampaignSettings` and the ``campaign.json`` it leaves in its folder
(:func:`campaign_record`, :func:`settings_of`).

Both the campaign runner (:mod:`uuvrl.experiments.campaign`) and the report
(:mod:`uuvrl.experiments.report`) import this module; it imports neither. Learner names, labels
and costs come from the learner registry (:mod:`uuvrl.learning.registry`). Baselines are
controller specs of :mod:`uuvrl.controllers.registry`, which the campaign runner checks and
labels when it plans the runs (:func:`uuvrl.experiments.campaign.baseline_label`); the report
reads each baseline's label from its result, so reading a campaign back needs no controller.

Baselines: the paper's PID (:data:`PAPER_BASELINE`) is in every campaign, because the report's
claims are the paper's and compare IL-TD3 with that PID; a ``--baselines`` list without it gets
it added in front rather than refused, so ``--baselines lqr`` reads as "the LQR beside the PID".
The others (tuned PID, LQR, MPC by default) are columns beside the PID in the report's tables
and enter no verdict. A ``campaign.json`` written before baselines were a setting holds no
``baselines`` key: those campaigns ran the paper's PID only, and read back so.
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
PAPER_BASELINE = "pid"
"""The paper's PID: the baseline of every claim, in every campaign."""
BASELINES = (PAPER_BASELINE, "pid-tuned", "lqr", "mpc")
"""The campaign's default baselines (controller specs, :mod:`uuvrl.controllers.registry`), in the
report's column order."""
BASELINES_BEFORE_SETTING = (PAPER_BASELINE,)
"""What a ``campaign.json`` without a ``baselines`` key ran: the paper's PID only."""
CAMPAIGN_FILE = "campaign.json"
"""The file that marks a campaign folder: ``{"settings": CampaignSettings.to_dict(), "command": str}``."""


def algorithm_label(algo: str) -> str:
    """Display name of a learner (``il-td3`` -> ``IL-TD3``; unregistered ones upper-cased)."""
    return registry.label(algo)


def baseline_order(specs: Sequence[str]) -> list[str]:
    """The report's column order of baselines: :data:`BASELINES` first, then any others as given."""
    return [b for b in BASELINES if b in specs] + [b for b in specs if b not in BASELINES]


def with_paper_baseline(specs: Sequence[str]) -> tuple[str, ...]:
    """``--baselines`` as the campaign runs them: no spec twice, and the paper's PID in front when
    it is missing (see the module docstring). Whether each spec names a registered controller is
    the campaign runner's check (:func:`uuvrl.experiments.campaign.baseline_label`)."""
    twice = sorted({s for s in specs if list(specs).count(s) > 1})
    if twice:
        raise ValueError(f"--baselines lists {twice} more than once")
    return tuple(specs) if PAPER_BASELINE in specs else (PAPER_BASELINE, *specs)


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
    baselines: tuple[str, ...] = BASELINES
    """Controller specs evaluated on each task's scenarios without training; the paper's PID is
    added in front when missing (:func:`with_paper_baseline`)."""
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
    process (on every backend): about twice the seed-steps per second of one run per seed. An
    interrupted batch resumes from its last checkpoint (the episodes then in progress are played
    again, :mod:`uuvrl.learning.trainer`). Each seed keeps its own run folder and result either way."""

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
        object.__setattr__(self, "baselines", with_paper_baseline(self.baselines))

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["tasks"], d["algorithms"] = list(self.tasks), list(self.algorithms)
        d["baselines"] = list(self.baselines)
        d["overrides"] = [list(kv) for kv in self.overrides]
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CampaignSettings:
        kw = dict(data)
        kw["tasks"] = tuple(kw.get("tasks", ()))
        kw["algorithms"] = tuple(kw.get("algorithms", ALGORITHMS))
        kw["baselines"] = tuple(kw.get("baselines", BASELINES_BEFORE_SETTING))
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
    "BASELINES",
    "BASELINES_BEFORE_SETTING",
    "CAMPAIGN_FILE",
    "PAPER_BASELINE",
    "TASK_SCENARIOS",
    "CampaignSettings",
    "algorithm_label",
    "baseline_order",
    "campaign_record",
    "report_order",
    "settings_of",
    "training_order",
    "with_paper_baseline",
]
